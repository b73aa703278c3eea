use super::*;
use crate::costmap::config::{CostmapConfig, FootprintSpec};
use crate::costmap::cost::INSCRIBED_INFLATED_OBSTACLE;
use crate::costmap::LayeredCostmap;
use crate::geometry::Pose2;

fn person(x: f64, y: f64, vx: f64, vy: f64) -> PersonEstimate {
    PersonEstimate {
        id: 1,
        position: Point2::new(x, y),
        velocity: Point2::new(vx, vy),
        covariance: [0.0; 3],
        radius: 0.25,
    }
}

fn costmap(cfg: PeopleLayerConfig) -> LayeredCostmap {
    LayeredCostmap::from_config(&CostmapConfig {
        width: 10.0,
        height: 10.0,
        footprint: FootprintSpec::Radius(0.2),
        plugins: vec![PluginConfig::People("people".into(), cfg)],
        ..Default::default()
    })
    .unwrap()
}

fn cost_at(c: &LayeredCostmap, x: f64, y: f64) -> u8 {
    let (mx, my) = c.master().world_to_map(x, y).unwrap();
    c.master().cost(mx, my).unwrap()
}

const FAR_ROBOT: Pose2 = Pose2::new(0.5, 0.5, 0.0);

#[test]
fn a_standing_person_is_a_proxemic_gaussian_lethal_only_on_its_disc() {
    let mut c = costmap(PeopleLayerConfig::default());
    assert!(c.set_people(&[person(5.025, 5.025, 0.0, 0.0)], 0.0));
    c.update_map(FAR_ROBOT, 0.0).unwrap();
    assert_eq!(cost_at(&c, 5.0, 5.0), LETHAL_OBSTACLE);
    // The cells 10 east, west, north and south of the person's cell, 0.5 m away:
    // 77 · exp(−0.5² / (2 · 0.25)) = 46.7, the same on every side.
    for (x, y) in [(5.525, 5.025), (4.525, 5.025), (5.025, 5.525), (5.025, 4.525)] {
        assert_eq!(cost_at(&c, x, y), 46, "{x} {y}");
    }
    assert_eq!(cost_at(&c, 7.0, 5.0), 0, "beyond the cutoff");
    let outside_disc_max = (0..200u32)
        .flat_map(|y| (0..200u32).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let (wx, wy) = c.master().map_to_world(x, y);
            (wx - 5.025).hypot(wy - 5.025) > 0.25
        })
        .map(|(x, y)| c.master().cost(x, y).unwrap())
        .max()
        .unwrap();
    assert!(outside_disc_max < INSCRIBED_INFLATED_OBSTACLE, "{outside_disc_max}");
}

#[test]
fn amplitude_is_capped_below_inscribed() {
    let mut c = costmap(PeopleLayerConfig { amplitude: 254.0, mark_footprint: false, ..Default::default() });
    c.set_people(&[person(5.025, 5.025, 0.0, 0.0)], 0.0);
    c.update_map(FAR_ROBOT, 0.0).unwrap();
    assert_eq!(cost_at(&c, 5.0, 5.0), 252);
}

#[test]
fn a_walking_persons_cost_runs_ahead_along_its_predicted_path() {
    let mut c = costmap(PeopleLayerConfig::default());
    c.set_people(&[person(3.0, 5.0, 1.0, 0.0)], 0.0);
    c.update_map(FAR_ROBOT, 0.0).unwrap();
    let (ahead, behind, side) = (cost_at(&c, 4.225, 5.025), cost_at(&c, 1.825, 5.025), cost_at(&c, 3.025, 6.225));
    assert!(ahead > 40 && behind < 10 && side < 10, "ahead {ahead}, behind {behind}, side {side}");
    // Without a horizon the proxemic shape: the front stretched by `factor` only.
    let mut p = costmap(PeopleLayerConfig { prediction_time: 0.0, ..Default::default() });
    p.set_people(&[person(3.0, 5.0, 1.0, 0.0)], 0.0);
    p.update_map(FAR_ROBOT, 0.0).unwrap();
    assert!(cost_at(&p, 4.225, 5.025) < ahead, "the prediction adds cost ahead");
    assert!(cost_at(&p, 4.225, 5.025) > cost_at(&p, 1.825, 5.025), "stretched along the velocity");
}

#[test]
fn people_are_extrapolated_to_the_update_time_and_cleared_when_they_die() {
    let mut c = costmap(PeopleLayerConfig { prediction_time: 0.0, ..Default::default() });
    c.set_people(&[person(3.0, 5.0, 1.0, 0.0)], 0.0);
    c.update_map(FAR_ROBOT, 0.5).unwrap();
    assert_eq!(cost_at(&c, 3.525, 5.025), LETHAL_OBSTACLE, "half a second later, half a metre on");
    assert_ne!(cost_at(&c, 3.0 - 0.3, 5.025), LETHAL_OBSTACLE);
    // Not refreshed beyond keep_time (0.75 s): gone, and the cells it had are rewritten.
    c.update_map(FAR_ROBOT, 1.0).unwrap();
    assert!(c.master().data().iter().all(|&v| v == 0));
    // A track that dies is left out of the next list: gone at the next update.
    c.set_people(&[person(3.0, 5.0, 0.0, 0.0)], 2.0);
    c.update_map(FAR_ROBOT, 2.0).unwrap();
    assert_eq!(cost_at(&c, 3.025, 5.025), LETHAL_OBSTACLE);
    c.set_people(&[], 2.1);
    c.update_map(FAR_ROBOT, 2.1).unwrap();
    assert!(c.master().data().iter().all(|&v| v == 0));
}

#[test]
fn a_person_touching_the_robot_is_not_lethal() {
    let mut c = costmap(PeopleLayerConfig::default());
    c.set_people(&[person(5.0, 5.0, 0.0, 0.0)], 0.0);
    c.update_map(Pose2::new(5.4, 5.0, 0.0), 0.0).unwrap();
    assert!(cost_at(&c, 5.025, 5.025) < INSCRIBED_INFLATED_OBSTACLE);
    assert!(cost_at(&c, 5.025, 5.025) > 50);
}

#[test]
fn the_bounded_update_equals_a_brute_force_over_every_cell() {
    let cfg = PeopleLayerConfig::default();
    let people = [person(2.0, 3.0, 0.8, 0.4), person(7.0, 7.0, -1.2, 0.0), person(5.0, 1.0, 0.0, 0.0)];
    let mut c = costmap(cfg.clone());
    c.set_people(&people, 0.0);
    c.update_map(FAR_ROBOT, 0.0).unwrap();
    let m = c.master();
    for y in 0..m.size_y() {
        for x in 0..m.size_x() {
            let (wx, wy) = m.map_to_world(x, y);
            let q = Point2::new(wx, wy);
            let want = people
                .iter()
                .map(|p| {
                    if (wx - p.position.x).hypot(wy - p.position.y) <= p.radius {
                        LETHAL_OBSTACLE
                    } else {
                        let v = person_cost(&cfg, p, q);
                        if v < cfg.cutoff {
                            0
                        } else {
                            v as u8
                        }
                    }
                })
                .max()
                .unwrap();
            assert_eq!(m.cost(x, y).unwrap(), want, "cell {x} {y}");
        }
    }
}

#[test]
fn the_layer_loads_from_costmap_yaml_and_bad_values_are_named() {
    let yaml = "plugins:\n  - {name: people, type: 'ferrobase::PeopleLayer'}\npeople: {amplitude: 100.0, covariance: 0.3, keep_time: 1.0}\n";
    let tree: crate::params::Value = crate::params::from_str(yaml).unwrap();
    let cfg = crate::costmap::params::costmap_config_from_yaml(&tree, "local_costmap").unwrap();
    let PluginConfig::People(name, p) = &cfg.plugins[0] else { panic!("{:?}", cfg.plugins) };
    assert_eq!((name.as_str(), p.amplitude, p.covariance, p.keep_time, p.factor), ("people", 100.0, 0.3, 1.0, 5.0));
    let bad: crate::params::Value = crate::params::from_str(&yaml.replace("0.3", "-1.0")).unwrap();
    let err = crate::costmap::params::costmap_config_from_yaml(&bad, "local_costmap").unwrap_err();
    assert!(err.key.ends_with("people/covariance"), "{err:?}");
    assert!(c_accepts_nan_safely());
}

/// NaN people are refused at the door.
fn c_accepts_nan_safely() -> bool {
    let mut c = costmap(PeopleLayerConfig::default());
    c.set_people(&[person(f64::NAN, 5.0, 0.0, 0.0), person(5.0, 5.0, f64::INFINITY, 0.0)], 0.0);
    c.update_map(FAR_ROBOT, 0.0).unwrap();
    c.master().data().iter().all(|&v| v == 0)
}
