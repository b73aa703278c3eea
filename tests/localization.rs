//! AMCL: motion models against their analytic moments, the likelihood field on a hand-built map,
//! tracking and kidnapping in the simulator, initial poses.

use ferrobase::geometry::{normalize_angle, Pose2};
use ferrobase::localization::*;
use ferrobase::map::{MapInfo, OccupancyGrid};
use ferrobase::sim::{NavSim, World};
use rand::SeedableRng;
use std::path::Path;

fn moments(v: &[f64]) -> (f64, f64) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (m, v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64)
}

fn samples(model: MotionModel, a: [f64; 5], new: Pose2) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let (mut xs, mut ys, mut yaws) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..40_000 {
        let p = sample_motion(model, a, Pose2::default(), Pose2::default(), new, &mut rng);
        xs.push(p.x);
        ys.push(p.y);
        yaws.push(p.yaw);
    }
    (xs, ys, yaws)
}

fn close(got: f64, want: f64, rel: f64) -> bool {
    (got - want).abs() <= rel * want.abs().max(1e-6)
}

#[test]
fn motion_models_match_their_analytic_moments() {
    let a = [0.1, 0.05, 0.02, 0.1, 0.1];
    // diff-corrected, 1 m straight: var(yaw) = 2·a2, var(x) ≈ a3, var(y) ≈ a2 (rot1 noise · 1 m)
    let (xs, ys, yaws) = samples(MotionModel::DiffCorrected, a, Pose2::new(1.0, 0.0, 0.0));
    let ((mx, vx), (_, vy), (_, va)) = (moments(&xs), moments(&ys), moments(&yaws));
    assert!((mx - 1.0).abs() < 0.05, "{mx}");
    assert!(close(va, 2.0 * a[1], 0.05), "{va}");
    assert!(close(vx, a[2], 0.1), "{vx}");
    assert!(close(vy, a[1], 0.1), "{vy}");
    // diff (amcl's code): the variances are used as standard deviations
    let (_, _, yaws) = samples(MotionModel::Diff, a, Pose2::new(1.0, 0.0, 0.0));
    assert!(close(moments(&yaws).1, 2.0 * a[1] * a[1], 0.05));
    // omni-corrected, 1 m forward while turning 0.5 rad
    let (xs, ys, yaws) = samples(MotionModel::OmniCorrected, a, Pose2::new(1.0, 0.0, 0.5));
    let (r, t) = (0.5f64, 1.0f64);
    assert!(close(moments(&yaws).1, a[0] * r * r + a[1] * t * t, 0.05));
    assert!(close(moments(&xs).1, a[2] * t * t + a[3] * r * r, 0.05));
    assert!(close(moments(&ys).1, a[3] * r * r + a[4] * t * t, 0.05));
    assert!((moments(&yaws).0 - 0.5).abs() < 0.01);
}

#[test]
fn likelihood_field_on_a_hand_built_map() {
    let mut data = vec![0i8; 21 * 21];
    data[10 * 21 + 10] = 100;
    data[0] = -1;
    let map = OccupancyGrid {
        info: MapInfo { width: 21, height: 21, resolution: 0.1, origin: Pose2::new(-1.0, -1.0, 0.0) },
        data,
    };
    let f = LikelihoodField::new(&map, 0.8);
    let res = 0.1f32 as f64;
    let at = |i: f64, j: f64| f.at(-1.0 + (i + 0.5) * res, -1.0 + (j + 0.5) * res);
    assert_eq!(at(10.0, 10.0), 0.0);
    assert!((at(13.0, 14.0) - 0.5).abs() < 1e-6, "{}", at(13.0, 14.0));
    assert!((at(10.0, 16.0) - 0.6).abs() < 1e-6);
    assert!((at(0.0, 20.0) - 0.8).abs() < 1e-6, "capped");
    assert!((f.at(50.0, 50.0) - 0.8).abs() < 1e-12, "off the map: the cap");
    assert_eq!(f.free_count, 21 * 21 - 2);
}

/// Drives to the goals with AMCL alongside; `kidnap` carries the robot away after the first goal.
fn drive_with_amcl(world: &str, goals: &[Pose2], cfg: AmclConfig, kidnap: Option<Pose2>) -> (Vec<f64>, Vec<f64>) {
    let mut ns = NavSim::new(World::load(Path::new(world)).unwrap(), 4, &serde_yaml::Value::Null).unwrap();
    let mut amcl = Amcl::new(cfg, &ns.sim.map.grid, 1);
    let (mut errs, mut yaws) = (Vec::new(), Vec::new());
    for (k, &g) in goals.iter().enumerate() {
        if k == 1 {
            if let Some(to) = kidnap {
                // the odometry does not notice: the filter must find out from the scans
                let odom = ns.last_frame().odom;
                ns.sim.teleport(to);
                ns.sim.set_odometry(odom);
                errs.clear();
                yaws.clear();
            }
        }
        ns.exec.set_goal(g, None, ns.sim.time());
        for _ in 0..3000 {
            let o = ns.tick();
            let f = ns.last_frame().clone();
            if let Some(scan) = &f.scan {
                amcl.on_scan(scan, Pose2::default(), f.odom);
                if let Some(e) = amcl.pose(f.odom) {
                    let t = ns.sim.true_pose();
                    errs.push((e.pose.x - t.x).hypot(e.pose.y - t.y));
                    yaws.push(normalize_angle(e.pose.yaw - t.yaw).abs());
                }
            }
            if o.outcome.is_some() {
                break;
            }
        }
    }
    (errs, yaws)
}

#[test]
fn tracks_the_simulated_robot_within_the_error_target() {
    let start = Pose2::new(2.0, 11.5, 0.0);
    let cfg = AmclConfig {
        initial_pose: start,
        initial_cov: [0.04, 0.04, 0.01],
        odom_model: MotionModel::OmniCorrected,
        odom_alpha: [0.05; 5],
        max_particles: 2000,
        ..Default::default()
    };
    let (errs, yaws) = drive_with_amcl(
        "maps/office.world.yaml",
        &[Pose2::new(24.0, 15.5, 0.0), Pose2::new(20.0, 5.0, -1.57)],
        cfg,
        None,
    );
    let mean = errs.iter().sum::<f64>() / errs.len() as f64;
    let mean_yaw = yaws.iter().sum::<f64>() / yaws.len() as f64;
    assert!(errs.len() > 500);
    assert!(mean <= 0.05, "mean position error {mean}");
    assert!(mean_yaw <= 2f64.to_radians(), "mean yaw error {mean_yaw}");
}

#[test]
fn initial_pose_spreads_particles_with_the_given_covariance() {
    let map = OccupancyGrid {
        info: MapInfo { width: 100, height: 100, resolution: 0.1, origin: Pose2::default() },
        data: vec![0; 10000],
    };
    let mut amcl = Amcl::new(AmclConfig::default(), &map, 3);
    amcl.set_pose(Pose2::new(5.0, 4.0, 1.0), [0.09, 0.01, 0.04]);
    let xs: Vec<f64> = amcl.particles().iter().map(|p| p.0.x).collect();
    let ys: Vec<f64> = amcl.particles().iter().map(|p| p.0.y).collect();
    let ((mx, vx), (my, vy)) = (moments(&xs), moments(&ys));
    assert!((mx - 5.0).abs() < 0.02 && (my - 4.0).abs() < 0.01);
    assert!(close(vx, 0.09, 0.1) && close(vy, 0.01, 0.1));
    let e = amcl.pose(Pose2::default()).unwrap();
    assert_eq!(e.pose, Pose2::new(5.0, 4.0, 1.0));
    amcl.global_localization();
    assert!(amcl.pose(Pose2::default()).is_none());
    let spread = moments(&amcl.particles().iter().map(|p| p.0.x).collect::<Vec<_>>()).1;
    assert!(close(spread, 100.0 / 12.0, 0.05), "uniform over a 10 m square: variance {spread}");
}

#[test]
fn parameters_from_amcl_yaml() {
    let yaml = ferrobase::costmap::rosyaml::parse_ros_yaml(
        "min_particles: 200\nmax_particles: 3000\nodom_model_type: omni-corrected\nodom_alpha5: 0.3\nlaser_model_type: likelihood_field\nfoo: 1\n",
    )
    .unwrap()
    .value;
    let (c, w) = AmclConfig::from_params(&yaml).unwrap();
    assert_eq!(
        (c.min_particles, c.max_particles, c.odom_model, c.odom_alpha[4]),
        (200, 3000, MotionModel::OmniCorrected, 0.3)
    );
    assert_eq!(w.len(), 1);
    let bad = ferrobase::costmap::rosyaml::parse_ros_yaml("odom_model_type: tank\n").unwrap().value;
    assert_eq!(AmclConfig::from_params(&bad).unwrap_err().key, "odom_model_type");
}

#[test]
fn the_estimate_is_the_heaviest_cluster_not_the_mean_of_all_particles() {
    // Two hypotheses 6 m apart, 70 % and 30 % of the weight; one straddles yaw ±180°.
    let mut particles = Vec::new();
    for i in 0..70 {
        let d = (i as f64 / 70.0 - 0.5) * 0.4;
        particles.push((Pose2::new(2.0 + d, 3.0 - d, normalize_angle(std::f64::consts::PI - 0.02 + d * 0.25)), 1.0));
    }
    for i in 0..30 {
        let d = (i as f64 / 30.0 - 0.5) * 0.4;
        particles.push((Pose2::new(8.0 + d, 3.0, 0.5), 1.0));
    }
    let h = hypotheses(&particles);
    assert_eq!(h.len(), 2, "{h:?}");
    assert!((h[0].weight - 0.7).abs() < 1e-9 && (h[1].weight - 0.3).abs() < 1e-9, "{h:?}");
    let e = h[0].estimate;
    assert!((e.pose.x - 2.0).abs() < 0.05 && (e.pose.y - 3.0).abs() < 0.05, "{e:?}");
    // The yaw mean is circular: near ±π, not near 0.
    assert!(e.pose.yaw.abs() > 3.0, "{e:?}");
    assert!(e.cov[0] < 0.05 && e.cov[2] < 0.05, "{e:?}");
    assert!((h[1].estimate.pose.x - 8.0).abs() < 0.05);
    // Zero weights: no hypotheses rather than NaN poses.
    let zero: Vec<_> = particles.iter().map(|(p, _)| (*p, 0.0)).collect();
    assert!(hypotheses(&zero).is_empty());
}
