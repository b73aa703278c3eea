//! The static layer: partial map updates, first_map_only, use_maximum, lethal/unknown settings.

use ferrobase::costmap::config::*;
use ferrobase::costmap::cost::*;
use ferrobase::costmap::{CostmapError, LayeredCostmap, MapReception, MapUpdate};
use ferrobase::geometry::Pose2;
use ferrobase::map::{MapInfo, OccupancyGrid};

fn map(w: u32, h: u32, v: i8) -> OccupancyGrid {
    OccupancyGrid {
        info: MapInfo { width: w, height: h, resolution: 0.1, origin: Pose2::new(-1.0, -1.0, 0.0) },
        data: vec![v; (w * h) as usize],
    }
}

fn costmap(st: StaticLayerConfig) -> LayeredCostmap {
    let cfg = CostmapConfig {
        footprint: FootprintSpec::Radius(0.1),
        plugins: vec![PluginConfig::Static("static_layer".into(), st)],
        ..Default::default()
    };
    LayeredCostmap::from_config(&cfg).unwrap()
}

#[test]
fn master_takes_the_map_geometry() {
    let mut lc = costmap(StaticLayerConfig::default());
    assert_eq!(lc.set_map(&map(30, 20, 0)).unwrap(), MapReception::Applied);
    lc.update_map(Pose2::default(), 0.0).unwrap();
    let m = lc.master();
    assert_eq!((m.size_x(), m.size_y(), m.origin()), (30, 20, (-1.0, -1.0)));
    assert_eq!(m.resolution(), 0.1f32 as f64);
}

#[test]
fn partial_updates_touch_only_their_window() {
    let mut lc = costmap(StaticLayerConfig::default());
    lc.set_map(&map(30, 20, 0)).unwrap();
    lc.update_map(Pose2::default(), 0.0).unwrap();
    let update = MapUpdate { x: 5, y: 3, width: 4, height: 2, data: vec![100, -1, 50, 0, 100, 100, 100, 100] };
    lc.apply_map_update(&update).unwrap();
    let window = lc.update_map(Pose2::default(), 1.0).unwrap().unwrap();
    assert!(window.x0 <= 5 && window.xn >= 9 && window.y0 <= 3 && window.yn >= 5);
    assert!(window.cells() < 30 * 20, "only the updated area is redone: {window:?}");
    let m = lc.master();
    assert_eq!(m.cost(5, 3), Some(LETHAL_OBSTACLE));
    assert_eq!(m.cost(6, 3), Some(NO_INFORMATION));
    assert_eq!(m.cost(7, 3), Some(FREE_SPACE), "trinary: 50 is free");
    assert_eq!(m.cost(8, 4), Some(LETHAL_OBSTACLE));
    assert_eq!(m.cost(4, 3), Some(FREE_SPACE));

    for bad in [
        MapUpdate { x: 28, y: 0, width: 4, height: 1, data: vec![0; 4] },
        MapUpdate { x: 0, y: 19, width: 1, height: 2, data: vec![0; 2] },
        MapUpdate { x: 0, y: 0, width: 2, height: 2, data: vec![0; 3] },
    ] {
        assert!(matches!(lc.apply_map_update(&bad), Err(CostmapError::BadMap(_))), "{bad:?}");
    }
    let mut empty = costmap(StaticLayerConfig::default());
    assert!(empty.apply_map_update(&update).is_err(), "an update before any map");
}

#[test]
fn first_map_only_ignores_later_maps() {
    let mut lc = costmap(StaticLayerConfig { first_map_only: true, ..Default::default() });
    assert_eq!(lc.set_map(&map(10, 10, 0)).unwrap(), MapReception::Applied);
    assert_eq!(lc.set_map(&map(12, 12, 100)).unwrap(), MapReception::IgnoredFirstMapOnly);
    lc.update_map(Pose2::default(), 0.0).unwrap();
    assert_eq!(lc.master().size_x(), 10);
    assert!(lc.master().data().iter().all(|&c| c == FREE_SPACE));
}

#[test]
fn scaled_costs_thresholds_and_malformed_maps() {
    let mut m = map(4, 1, 0);
    m.data = vec![0, 40, 80, -1];
    let mut lc = costmap(StaticLayerConfig { trinary_costmap: false, lethal_cost_threshold: 80, ..Default::default() });
    lc.set_map(&m).unwrap();
    lc.update_map(Pose2::default(), 0.0).unwrap();
    assert_eq!(lc.master().data(), &[0, 127, LETHAL_OBSTACLE, NO_INFORMATION]);

    let mut lc = costmap(StaticLayerConfig { unknown_cost_value: 40, track_unknown_space: true, ..Default::default() });
    lc.set_map(&m).unwrap();
    lc.update_map(Pose2::default(), 0.0).unwrap();
    assert_eq!(lc.master().data()[1], NO_INFORMATION, "unknown_cost_value 40 marks 40 as unknown");

    let mut bad = map(4, 4, 0);
    bad.data.pop();
    assert!(matches!(costmap(StaticLayerConfig::default()).set_map(&bad), Err(CostmapError::BadMap(_))));
}

#[test]
fn use_maximum_keeps_higher_costs_below() {
    // Two static layers: the second (use_maximum) never lowers what the first wrote.
    let cfg = CostmapConfig {
        footprint: FootprintSpec::Radius(0.1),
        plugins: vec![
            PluginConfig::Static("a".into(), StaticLayerConfig::default()),
            PluginConfig::Static("b".into(), StaticLayerConfig { use_maximum: true, ..Default::default() }),
        ],
        ..Default::default()
    };
    let mut lc = LayeredCostmap::from_config(&cfg).unwrap();
    let mut m = map(3, 1, 0);
    m.data = vec![100, 0, -1];
    lc.set_map(&m).unwrap();
    lc.update_map(Pose2::default(), 0.0).unwrap();
    assert_eq!(lc.master().data(), &[LETHAL_OBSTACLE, FREE_SPACE, NO_INFORMATION]);
}

#[test]
fn rolling_window_copies_the_map_cell_for_cell() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let (w, h) = (120u32, 90u32);
    let data: Vec<i8> = (0..w * h)
        .map(|_| match rng.gen_range(0..10) {
            0 => 100,
            1 => -1,
            _ => 0,
        })
        .collect();
    let map = OccupancyGrid {
        info: MapInfo { width: w, height: h, resolution: 0.05, origin: Pose2::new(-1.0, -1.0, 0.0) },
        data,
    };
    for (origin_x, origin_y) in [(0.0, 0.0), (0.013, -0.027)] {
        let cfg = CostmapConfig {
            rolling_window: true,
            width: 2.0,
            height: 1.5,
            origin_x,
            origin_y,
            footprint: FootprintSpec::Radius(0.1),
            plugins: vec![PluginConfig::Static("static_layer".into(), StaticLayerConfig::default())],
            ..Default::default()
        };
        let mut lc = LayeredCostmap::from_config(&cfg).unwrap();
        lc.set_map(&map).unwrap();
        for k in 0..25 {
            let robot = Pose2::new(-0.5 + 0.173 * k as f64, 0.1 + 0.087 * k as f64, 0.0);
            lc.update_map(robot, k as f64).unwrap();
            let m = lc.master().clone();
            let st = lc.layer_mut::<ferrobase::costmap::StaticLayer>("static_layer").unwrap().grid().unwrap().clone();
            for y in 0..m.size_y() {
                for x in 0..m.size_x() {
                    let (wx, wy) = m.map_to_world(x, y);
                    let want =
                        st.world_to_map(wx, wy).map(|(a, b)| st.cost(a, b).unwrap()).unwrap_or(m.default_value());
                    assert_eq!(m.cost(x, y), Some(want), "origin ({origin_x}, {origin_y}) step {k} cell ({x}, {y})");
                }
            }
        }
    }
}
