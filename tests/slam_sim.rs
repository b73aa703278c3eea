//! SLAM in the simulator end to end: the stack drives the lab to seeded goals with twice the
//! shipped odometry noise while the SLAM and the odometry-only baseline listen to the same scans;
//! the SLAM's trajectory and map must beat the baseline's and close loops without a false one, and
//! the map must save in map_server's format, load again, and carry the stack (AMCL and the
//! costmaps on it, the world the truth) to goals.

use ferrobase::localization::{AmclConfig, MotionModel};
use ferrobase::mapping::{LogOddsModel, Mode, SlamConfig};
use ferrobase::sim::{goal_rng, NavSim, SlamSim, World};
use std::path::Path;

#[test]
fn slam_beats_odometry_on_the_lab_and_the_stack_navigates_its_map() {
    let world = World::load(Path::new("maps/lab.world.yaml")).unwrap();
    let mut s = SlamSim::new(world, 5, 2.0, None, &[Mode::Graph, Mode::Odometry], &SlamConfig::default()).unwrap();
    let mut rng = goal_rng(5);
    for _ in 0..4 {
        let g = s.ns.random_goal(&mut rng).expect("a reachable goal");
        s.run_goal(g, 120.0);
    }
    let (slam, odom) = (s.metrics(0, 40.0), s.metrics(1, 40.0));
    assert!(slam.keyframes > 50, "{slam:?}");
    assert!(slam.ate_rmse_m < 0.05, "SLAM ATE {:.3} m", slam.ate_rmse_m);
    assert!(
        odom.ate_rmse_m > 2.0 * slam.ate_rmse_m,
        "odometry ATE {:.3} vs SLAM {:.3}",
        odom.ate_rmse_m,
        slam.ate_rmse_m
    );
    assert!(slam.loops > 0 && slam.false_loops == 0, "{slam:?}");
    assert!(slam.known_agreement > odom.known_agreement && slam.walls_near_truth > 0.9, "{slam:?} vs {odom:?}");
    assert_eq!(s.listeners[0].errors, 0);

    let dir = tempfile::tempdir().unwrap();
    let map = s.listeners[0].slam.map(LogOddsModel::default());
    let (_, yaml) = ferrobase::map::save_map(&map, &dir.path().join("lab-slam"), Default::default()).unwrap();
    let loaded = ferrobase::map::load_map(&yaml).unwrap();
    assert_eq!((loaded.grid.info.width, loaded.grid.info.height), (map.info.width, map.info.height));
    let c = loaded.grid.counts();
    assert!(c.free > 10_000 && c.occupied > 500, "{c:?}");

    // Navigating on the SLAM map: the same goals reached as on the true map.
    let world = World::load(Path::new("maps/lab.world.yaml")).unwrap();
    let cfg = ferrobase::sim::stack_config(&world, &ferrobase::params::Value::Null).unwrap();
    let mut ns = NavSim::from_config_with_map(world, 5, &cfg, Some(loaded.grid)).unwrap();
    let (mut amcl, _) = AmclConfig::from_params(&ferrobase::params::Value::Null).unwrap();
    amcl.odom_model = MotionModel::OmniCorrected;
    amcl.odom_alpha = ferrobase::bench::odom_alphas(&ns.sim.world.noise, amcl.update_min_d);
    amcl.initial_cov = [0.01, 0.01, 0.005];
    ns.enable_amcl(amcl, 5);
    let mut rng = goal_rng(5);
    for _ in 0..2 {
        let g = ns.random_goal(&mut rng).expect("a reachable goal");
        let r = ns.run_goal(g, None, 120.0);
        assert!(r.success && r.collisions == 0, "{r:?}");
        assert!(r.spl > 0.8, "{r:?}");
    }
}
