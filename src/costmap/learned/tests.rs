use super::*;
use crate::costmap::config::{CostmapConfig, FootprintSpec, InflationLayerConfig, StaticLayerConfig};
use crate::costmap::params::costmap_config_from_yaml;
use crate::costmap::LayeredCostmap;
use crate::geometry::Pose2;
use crate::geometry::TraversabilityCell;

fn obs(stamp: f64, cells: &[(f64, f64, f32, f32)]) -> TraversabilityObservation {
    TraversabilityObservation {
        stamp,
        origin: Point2::new(0.0, 0.0),
        cells: cells.iter().map(|&(x, y, hazard, slow)| TraversabilityCell { x, y, hazard, slow }).collect(),
    }
}

fn costmap(rolling: bool, learned: LearnedLayerConfig) -> LayeredCostmap {
    let mut plugins = Vec::new();
    if !rolling {
        plugins.push(PluginConfig::Static("static_layer".into(), StaticLayerConfig::default()));
    }
    plugins.push(PluginConfig::Learned("learned_layer".into(), learned));
    plugins.push(PluginConfig::Inflation("inflation_layer".into(), InflationLayerConfig::default()));
    LayeredCostmap::from_config(&CostmapConfig {
        width: 6.0,
        height: 6.0,
        resolution: 0.05,
        origin_x: -3.0,
        origin_y: -3.0,
        rolling_window: rolling,
        footprint: FootprintSpec::Radius(0.2),
        plugins,
        ..CostmapConfig::default()
    })
    .unwrap()
}

fn cost(lc: &LayeredCostmap, x: f64, y: f64) -> u8 {
    let m = lc.master();
    let (mx, my) = m.world_to_map(x, y).unwrap();
    m.cost(mx, my).unwrap()
}

#[test]
fn a_confident_hazard_is_lethal_and_inflated_a_free_cell_gets_nothing() {
    let mut lc = costmap(true, LearnedLayerConfig::default());
    assert!(lc.takes_traversability());
    lc.add_traversability(&obs(1.0, &[(1.02, 0.02, 0.95, 0.0), (1.52, 0.52, 0.02, 0.0)]));
    lc.update_map(Pose2::new(0.0, 0.0, 0.0), 1.0).unwrap();
    assert_eq!(cost(&lc, 1.02, 0.02), LETHAL_OBSTACLE);
    // The inflation layer inflates it: a cell 0.1 m away costs more than free.
    assert!(cost(&lc, 1.12, 0.02) > 0);
    assert_eq!(cost(&lc, 1.52, 0.52), 0);
}

#[test]
fn an_uncertain_hazard_is_costed_below_lethal_and_a_slow_zone_gets_slow_cost() {
    let cfg = LearnedLayerConfig { observation_weight: 1.0, ..LearnedLayerConfig::default() };
    let mut layer = LearnedLayer::new("l", cfg.clone());
    layer.add_traversability(&obs(1.0, &[(1.0, 0.0, 0.5, 0.0), (2.0, 0.0, 0.05, 0.9)]));
    let c = layer.cost_at(1.0, 0.0);
    assert!(c > 0 && c < cfg.max_cost, "uncertain hazard cost {c}");
    assert_eq!(layer.cost_at(2.0, 0.0), cfg.slow_cost);
}

#[test]
fn beliefs_fuse_over_frames_and_one_bad_frame_does_not_flip_a_well_seen_cell() {
    let mut layer = LearnedLayer::new("l", LearnedLayerConfig::default());
    for t in 0..10 {
        layer.add_traversability(&obs(t as f64, &[(1.0, 0.0, 0.05, 0.0)]));
    }
    layer.add_traversability(&obs(10.0, &[(1.0, 0.0, 0.95, 0.0)]));
    assert_eq!(layer.cost_at(1.0, 0.0), 0, "one frame overturned ten");
    let (p, _) = layer.belief_at(1.0, 0.0).unwrap();
    assert!(p < 0.35, "{p}");
    // Repeated hazard evidence wins in the end.
    for t in 11..20 {
        layer.add_traversability(&obs(t as f64, &[(1.0, 0.0, 0.95, 0.0)]));
    }
    assert_eq!(layer.cost_at(1.0, 0.0), LETHAL_OBSTACLE);
}

#[test]
fn it_only_raises_costs_and_never_writes_unknown() {
    let mut lc = costmap(false, LearnedLayerConfig::default());
    let info = crate::map::MapInfo { width: 120, height: 120, resolution: 0.05, origin: Pose2::new(-3.0, -3.0, 0.0) };
    let mut map = crate::map::OccupancyGrid { info, data: vec![0; 120 * 120] };
    // A wall cell (lethal) and an unknown cell, both seen as free by the model; and an unknown
    // cell seen as a likely (not lethal) hazard.
    let idx = |x: f64, y: f64| (((y + 3.0) / 0.05) as usize) * 120 + ((x + 3.0) / 0.05) as usize;
    map.data[idx(1.02, 0.02)] = 100;
    map.data[idx(1.52, 0.02)] = -1;
    map.data[idx(-1.52, 0.02)] = -1;
    map.data[idx(-2.02, 0.02)] = -1;
    lc.set_map(&map).unwrap();
    lc.add_traversability(&obs(
        1.0,
        &[(1.02, 0.02, 0.01, 0.0), (1.52, 0.02, 0.01, 0.0), (-1.52, 0.02, 0.5, 0.0), (-2.02, 0.02, 0.99, 0.0)],
    ));
    lc.update_map(Pose2::new(0.0, 0.0, 0.0), 1.0).unwrap();
    assert_eq!(cost(&lc, 1.02, 0.02), LETHAL_OBSTACLE, "a free belief lowered a wall");
    assert_eq!(cost(&lc, 1.52, 0.02), NO_INFORMATION, "a free belief wrote over unknown");
    assert_eq!(cost(&lc, -1.52, 0.02), NO_INFORMATION, "a costed (not lethal) belief wrote over unknown");
    assert_eq!(cost(&lc, -2.02, 0.02), LETHAL_OBSTACLE, "a lethal belief must mark unknown space");
}

#[test]
fn cells_out_of_view_are_remembered_as_the_window_rolls() {
    let mut lc = costmap(true, LearnedLayerConfig::default());
    lc.add_traversability(&obs(1.0, &[(1.5, 0.0, 0.95, 0.0)]));
    lc.update_map(Pose2::new(0.0, 0.0, 0.0), 1.0).unwrap();
    assert_eq!(cost(&lc, 1.5, 0.0), LETHAL_OBSTACLE);
    // The robot drives on; later frames see other cells, not that one (the blind zone).
    for (t, x) in [(2.0, 0.5), (3.0, 1.0)] {
        lc.add_traversability(&obs(t, &[(x + 2.0, 0.0, 0.02, 0.0)]));
        lc.update_map(Pose2::new(x, 0.0, 0.0), t).unwrap();
    }
    assert_eq!(cost(&lc, 1.5, 0.0), LETHAL_OBSTACLE, "forgot a hazard it no longer sees");
    // Out of the window and back.
    lc.update_map(Pose2::new(6.0, 0.0, 0.0), 4.0).unwrap();
    lc.update_map(Pose2::new(0.0, 0.0, 0.0), 5.0).unwrap();
    assert_eq!(cost(&lc, 1.5, 0.0), LETHAL_OBSTACLE, "the window rolled back without the hazard");
}

#[test]
fn the_cells_under_the_robot_are_no_hazard() {
    let mut lc = costmap(true, LearnedLayerConfig::default());
    lc.add_traversability(&obs(1.0, &[(0.0, 0.0, 0.95, 0.0), (1.0, 0.0, 0.95, 0.0)]));
    lc.update_map(Pose2::new(0.0, 0.0, 0.0), 1.0).unwrap();
    assert_eq!(cost(&lc, 0.0, 0.0), 0);
    assert_eq!(cost(&lc, 1.0, 0.0), LETHAL_OBSTACLE);
}

#[test]
fn memory_is_bounded_forget_time_forgets_and_bad_cells_are_skipped() {
    let cfg = LearnedLayerConfig { max_cells: 100, forget_time: 5.0, ..LearnedLayerConfig::default() };
    let mut layer = LearnedLayer::new("l", cfg);
    for t in 0..50 {
        let cells: Vec<_> = (0..10).map(|i| (i as f64 * 0.05, t as f64 * 0.05, 0.9, 0.0)).collect();
        layer.add_traversability(&obs(t as f64 * 0.01, &cells));
    }
    assert!(layer.remembered() <= 100, "{}", layer.remembered());
    // The newest row is kept.
    assert!(layer.belief_at(0.0, 49.0 * 0.05).is_some());
    layer.add_traversability(&obs(
        1.0,
        &[(f64::NAN, 0.0, 0.9, 0.0), (0.0, f64::INFINITY, 0.9, 0.0), (3.0, 3.0, f32::NAN, 0.0), (30.0, 0.0, 0.9, 0.0)],
    ));
    assert!(layer.belief_at(3.0, 3.0).is_none() && layer.belief_at(30.0, 0.0).is_none());
    let ctx_fp = [Point2::new(50.0, 50.0), Point2::new(50.1, 50.0), Point2::new(50.0, 50.1)];
    let geo = GridGeometry { size_x: 10, size_y: 10, resolution: 0.05, origin_x: 0.0, origin_y: 0.0 };
    let ctx = UpdateContext {
        robot: Pose2::new(50.0, 50.0, 0.0),
        footprint: &ctx_fp,
        rolling_window: false,
        master: geo,
        now: 10.0,
    };
    layer.update_bounds(&ctx, &mut Bounds::empty());
    assert_eq!(layer.remembered(), 0, "cells unseen for 9 s kept with forget_time 5 s");
}

#[test]
fn yaml_reads_the_layer_and_refuses_bad_values() {
    let yaml = |extra: &str| -> crate::params::Value {
        crate::params::from_str(&format!(
            "plugins:\n  - {{name: learned, type: 'ferrobase::LearnedLayer'}}\nlearned:\n  lethal_probability: 0.7\n{extra}"
        ))
        .unwrap()
    };
    let cfg = costmap_config_from_yaml(&yaml(""), "local_costmap").unwrap();
    let PluginConfig::Learned(name, c) = &cfg.plugins[0] else { panic!("{:?}", cfg.plugins) };
    assert_eq!((name.as_str(), c.lethal_probability), ("learned", 0.7));
    for (bad, key) in [
        ("  max_cost: 300\n", "max_cost"),
        ("  cost_probability: 0.9\n", "cost_probability"),
        ("  observation_weight: 0\n", "observation_weight"),
        ("  max_cells: -1\n", "max_cells"),
    ] {
        let e = costmap_config_from_yaml(&yaml(bad), "local_costmap").unwrap_err();
        assert!(e.key.ends_with(key), "{e}");
    }
}
