//! AMCL: motion models against their analytic moments, the likelihood field on a hand-built map,
//! the three laser models (beam ray casting, max-range readings, beam skipping) on hand-built maps,
//! tracking in the simulator, kidnapped-robot recovery, initial poses, parameters.

use ferrobase::costmap::observation::LaserScan;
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
    drive_with_amcl_in(World::load(Path::new(world)).unwrap(), goals, cfg, kidnap)
}

fn drive_with_amcl_in(world: World, goals: &[Pose2], cfg: AmclConfig, kidnap: Option<Pose2>) -> (Vec<f64>, Vec<f64>) {
    let mut ns = NavSim::new(world, 4, &ferrobase::params::Value::Null).unwrap();
    let mut amcl = Amcl::new(cfg, &ns.stack_map, 1);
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
    let yaml = ferrobase::params::parse_ros_yaml(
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
    let bad = ferrobase::params::parse_ros_yaml("odom_model_type: tank\n").unwrap().value;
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

/// A 6 m × 4 m room (0.05 m cells, walls one cell thick around it) with a pillar at
/// [2.0, 2.4] × [1.5, 1.9]; free space is [0.05, 5.95] × [0.05, 3.95].
fn room() -> OccupancyGrid {
    let (w, h) = (120usize, 80usize);
    let mut data = vec![0i8; w * h];
    for y in 0..h {
        for x in 0..w {
            if x == 0 || y == 0 || x == w - 1 || y == h - 1 || ((40..48).contains(&x) && (30..38).contains(&y)) {
                data[y * w + x] = 100;
            }
        }
    }
    OccupancyGrid {
        info: MapInfo { width: w as u32, height: h as u32, resolution: 0.05, origin: Pose2::default() },
        data,
    }
}

/// The exact range from (x, y) along `a` to the room's walls or the pillar.
fn room_range(x: f64, y: f64, a: f64) -> f64 {
    let (dx, dy) = (a.cos(), a.sin());
    let wall = |p: f64, d: f64, lo: f64, hi: f64| {
        if d > 1e-12 {
            (hi - p) / d
        } else if d < -1e-12 {
            (lo - p) / d
        } else {
            f64::INFINITY
        }
    };
    let mut t = wall(x, dx, 0.05, 5.95).min(wall(y, dy, 0.05, 3.95));
    // slab test against the pillar
    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
    for (p, d, lo, hi) in [(x, dx, 2.0, 2.4), (y, dy, 1.5, 1.9)] {
        if d.abs() < 1e-12 {
            if p < lo || p > hi {
                t0 = f64::INFINITY;
            }
        } else {
            let (a, b) = ((lo - p) / d, (hi - p) / d);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
    }
    if t0 <= t1 && t0 > 0.0 {
        t = t.min(t0);
    }
    t
}

/// A 180-beam, full-circle scan of the room from the laser at `laser` (map frame); no return
/// beyond 8 m reads +∞, as the simulator's.
fn room_scan(laser: Pose2) -> LaserScan {
    let n = 180;
    let inc = std::f64::consts::TAU / n as f64;
    let ranges = (0..n)
        .map(|i| {
            let b = -std::f64::consts::PI + i as f64 * inc;
            let r = room_range(laser.x, laser.y, laser.yaw + (b as f32) as f64);
            if r >= 8.0 {
                f32::INFINITY
            } else {
                r as f32
            }
        })
        .collect();
    LaserScan { angle_min: -std::f32::consts::PI, angle_increment: inc as f32, range_min: 0.05, range_max: 8.0, ranges }
}

/// The likelihood factor of one pose: all particles at `pose`, one sensor update.
fn score(amcl: &mut Amcl, pose: Pose2, scan: &LaserScan, laser: Pose2) -> (f64, usize) {
    amcl.set_pose(pose, [0.0; 3]);
    let (total, prior, beams) = amcl.weigh(scan, laser);
    (total / prior, beams)
}

fn model_config(model: LaserModel) -> AmclConfig {
    AmclConfig { laser_model: model, max_particles: 10, min_particles: 10, ..Default::default() }
}

#[test]
fn every_laser_model_scores_the_true_pose_above_displaced_ones() {
    let map = room();
    let truth = Pose2::new(1.2, 1.0, 0.3);
    // the laser sits ahead of the base, turned a little
    let mount = Pose2::new(0.15, 0.05, 0.1);
    let (s, c) = truth.yaw.sin_cos();
    let laser =
        Pose2::new(truth.x + c * mount.x - s * mount.y, truth.y + s * mount.x + c * mount.y, truth.yaw + mount.yaw);
    let scan = room_scan(laser);
    for model in [LaserModel::Beam, LaserModel::LikelihoodField, LaserModel::LikelihoodFieldProb] {
        let mut amcl = Amcl::new(model_config(model), &map, 1);
        let (best, beams) = score(&mut amcl, truth, &scan, mount);
        assert!(beams >= 25, "{model:?}: {beams} beams");
        for (dx, dy, da) in
            [(0.3, 0.0, 0.0), (-0.3, 0.0, 0.0), (0.0, 0.3, 0.0), (0.0, -0.3, 0.0), (0.0, 0.0, 0.3), (0.0, 0.0, -0.3)]
        {
            let off = Pose2::new(truth.x + dx, truth.y + dy, truth.yaw + da);
            let (worse, _) = score(&mut amcl, off, &scan, mount);
            assert!(best > worse, "{model:?}: true pose {best} vs {off:?} {worse}");
        }
    }
}

/// 4 m × 4 m, 0.1 m cells: a wall along column 30 (x ∈ [3.0, 3.1)), one along row 35 and an
/// unknown cell at (7, 23).
fn walls() -> OccupancyGrid {
    let mut data = vec![0i8; 40 * 40];
    for i in 0..40 {
        data[i * 40 + 30] = 100;
        data[35 * 40 + i] = 100;
    }
    data[23 * 40 + 7] = -1;
    OccupancyGrid { info: MapInfo { width: 40, height: 40, resolution: 0.1, origin: Pose2::default() }, data }
}

#[test]
fn the_beam_models_expected_range_is_amcls_ray_cast() {
    let f = LikelihoodField::new(&walls(), 2.0);
    let res = 0.1f32 as f64;
    // From the centre of cell (10, 20); amcl measures between cell indices.
    let (x, y) = (1.05, 2.05);
    let pi = std::f64::consts::PI;
    let cases = [
        (0.0, 8.0, 20.0 * res, "east to the wall column"),
        (pi / 2.0, 8.0, 15.0 * res, "north to the wall row"),
        (pi / 4.0, 8.0, 15.0 * 2f64.sqrt() * res, "diagonal: cell (25, 35)"),
        (2f64.atan2(1.0), 8.0, 17.0 * res, "steep: Bresenham reaches (18, 35), 8 and 15 cells away"),
        (3.0 * pi / 4.0, 8.0, 3.0 * 2f64.sqrt() * res, "unknown cells stop the ray"),
        (pi, 8.0, 11.0 * res, "west: the map's edge stops the ray"),
        (-pi / 2.0, 8.0, 21.0 * res, "south: the map's edge"),
        (0.0, 1.5, 1.5, "no wall within range_max"),
        (pi, 0.5, 0.5, "no edge within range_max"),
        (0.0, 1.97, 1.97, "the wall in the walk's last cell, beyond range_max: capped"),
    ];
    for (a, max, want, what) in cases {
        let got = map_range(&f, x, y, a, max);
        assert!((got - want).abs() < 1e-9, "{what}: {got} vs {want}");
    }
    assert_eq!(map_range(&f, 3.05, 2.05, 0.0, 8.0), 0.0, "inside an occupied cell");
    assert_eq!(map_range(&f, -1.0, 2.05, 0.0, 8.0), 0.0, "off the map");
}

#[test]
fn max_range_readings_count_in_the_beam_model_only() {
    let map = walls();
    let pose = Pose2::new(1.05, 2.05, 0.0);
    let res = 0.1f32 as f64;
    // Three beams: east (map range 2.0), north (1.5), west (1.1).
    let scan = |ranges: Vec<f32>, range_max: f32| LaserScan {
        angle_min: 0.0,
        angle_increment: std::f32::consts::FRAC_PI_2,
        range_min: 0.05,
        range_max,
        ranges,
    };
    let beam_cfg = AmclConfig { laser_max_beams: 3, ..model_config(LaserModel::Beam) };
    let mut beam = Amcl::new(beam_cfg.clone(), &map, 1);
    let c = &beam_cfg;
    let gauss = |z: f64| c.laser_z_hit * (-(z * z) / (2.0 * c.laser_sigma_hit * c.laser_sigma_hit)).exp();
    // short (z < 0: z_short), long (no z_short), max range (z_max, no z_rand)
    let (r0, r1) = (1.8f32 as f64, 1.6f32 as f64);
    let pz0 = gauss(r0 - 20.0 * res)
        + c.laser_z_short * c.laser_lambda_short * (-c.laser_lambda_short * r0).exp()
        + c.laser_z_rand / 8.0;
    let pz1 = gauss(r1 - 15.0 * res) + c.laser_z_rand / 8.0;
    let pz2 = gauss(8.0 - 11.0 * res) + c.laser_z_max;
    let want = 1.0 + pz0.powi(3) + pz1.powi(3) + pz2.powi(3);
    let (got, beams) = score(&mut beam, pose, &scan(vec![1.8, 1.6, 8.0], 8.0), Pose2::default());
    assert_eq!(beams, 3);
    assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    // A reading below range_min is a max-range reading (amcl_node maps it so); +∞ has pz = 0.
    let (low, _) = score(&mut beam, pose, &scan(vec![1.8, 1.6, 0.01], 8.0), Pose2::default());
    assert!((low - want).abs() < 1e-12);
    let (inf, beams) = score(&mut beam, pose, &scan(vec![1.8, 1.6, f32::INFINITY], 8.0), Pose2::default());
    assert!((inf - (1.0 + pz0.powi(3) + pz1.powi(3))).abs() < 1e-12 && beams == 2);
    // No wall within a 0.5 m range_max: max-range readings are perfect, pz = z_hit + z_max = 1.
    let (free, _) = score(&mut beam, pose, &scan(vec![0.5; 3], 0.5), Pose2::default());
    assert!((free - 4.0).abs() < 1e-12, "{free}");
    // The likelihood-field models ignore max-range readings.
    for model in [LaserModel::LikelihoodField, LaserModel::LikelihoodFieldProb] {
        let mut amcl = Amcl::new(AmclConfig { laser_max_beams: 3, ..model_config(model) }, &map, 1);
        assert_eq!(score(&mut amcl, pose, &scan(vec![8.0, 0.01, 8.0], 8.0), Pose2::default()), (1.0, 0));
        assert_eq!(score(&mut amcl, pose, &scan(vec![1.8, 1.6, 8.0], 8.0), Pose2::default()).1, 2);
    }
}

/// likelihood_field_prob with beam skipping: (weights, beams used) after one update of particles
/// drawn around `truth` with variances `cov`.
fn prob_update(beamskip: bool, cov: [f64; 3], scan: &LaserScan, truth: Pose2) -> (Vec<f64>, usize, bool) {
    let cfg = AmclConfig {
        do_beamskip: beamskip,
        max_particles: 200,
        min_particles: 100,
        initial_pose: truth,
        initial_cov: cov,
        ..model_config(LaserModel::LikelihoodFieldProb)
    };
    let mut amcl = Amcl::new(cfg, &room(), 7);
    let (_, _, beams) = amcl.weigh(scan, Pose2::default());
    (amcl.particles().iter().map(|p| p.1).collect(), beams, amcl.converged())
}

fn same_weights(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * x.abs().max(y.abs()))
}

#[test]
fn beam_skipping_drops_beams_most_particles_disagree_with_and_falls_back_when_too_many_would_go() {
    let truth = Pose2::new(4.0, 2.0, 0.3);
    let tight = [0.0025, 0.0025, 0.0004];
    let clean = room_scan(truth);
    // 180 beams, laser_max_beams 30: slots are beams 0, 6, …, 174. Corrupting a slot puts its
    // endpoint 0.4 m from the robot, > 1 m from any obstacle for every particle.
    let corrupt = |k: usize, with: f32| {
        let mut s = clean.clone();
        for slot in 0..k {
            s.ranges[slot * 6] = with;
        }
        s
    };
    let (w, beams, converged) = prob_update(true, tight, &corrupt(5, 0.4), truth);
    assert!(converged);
    assert_eq!(beams, 25, "5 of 30 beams skipped");
    let (w_ref, beams_ref, _) = prob_update(false, tight, &corrupt(5, f32::NAN), truth);
    assert_eq!(beams_ref, 25);
    assert!(same_weights(&w, &w_ref), "skipped beams weigh nothing");
    // 26 skipped of 30 slots is below 0.9 · 30: still skipping; 27 is not: every beam counts.
    assert_eq!(prob_update(true, tight, &corrupt(26, 0.4), truth).1, 4);
    let (w, beams, _) = prob_update(true, tight, &corrupt(27, 0.4), truth);
    let (w_all, beams_all, _) = prob_update(false, tight, &corrupt(27, 0.4), truth);
    assert_eq!((beams, beams_all), (30, 30));
    assert!(same_weights(&w, &w_all), "fallback: all beams integrated");
    // No skipping before the filter has converged.
    let (w, beams, converged) = prob_update(true, [1.0, 1.0, 0.1], &corrupt(5, 0.4), truth);
    let (w_all, _, _) = prob_update(false, [1.0, 1.0, 0.1], &corrupt(5, 0.4), truth);
    assert!(!converged && beams == 30 && same_weights(&w, &w_all));
    // As amcl, slots beyond the subsampled beams count as skipped: 181 beams give 26 slots
    // (every 7th) of 30, so 23 disagreeing beams already reach the error threshold.
    let mut long = clean.clone();
    long.ranges.push(long.ranges[0]);
    let corrupt7 = |k: usize| {
        let mut s = long.clone();
        for slot in 0..k {
            s.ranges[slot * 7] = 0.4;
        }
        s
    };
    assert_eq!(prob_update(true, tight, &corrupt7(22), truth).1, 4);
    assert_eq!(prob_update(true, tight, &corrupt7(23), truth).1, 26);
}

#[test]
fn laser_model_parameters() {
    let parse = |s: &str| AmclConfig::from_params(&ferrobase::params::parse_ros_yaml(s).unwrap().value);
    for (name, model) in [
        ("beam", LaserModel::Beam),
        ("likelihood_field", LaserModel::LikelihoodField),
        ("likelihood_field_prob", LaserModel::LikelihoodFieldProb),
    ] {
        let (c, w) = parse(&format!("laser_model_type: {name}\n")).unwrap();
        assert_eq!((c.laser_model, w.len()), (model, 0));
    }
    let d = AmclConfig::default();
    assert_eq!(d.laser_model, LaserModel::LikelihoodField);
    assert_eq!(
        (d.laser_z_hit, d.laser_z_short, d.laser_z_max, d.laser_z_rand, d.laser_sigma_hit, d.laser_lambda_short),
        (0.95, 0.1, 0.05, 0.05, 0.2, 0.1)
    );
    assert_eq!(
        (d.do_beamskip, d.beam_skip_distance, d.beam_skip_threshold, d.beam_skip_error_threshold),
        (false, 0.5, 0.3, 0.9)
    );
    let (c, w) = parse(
        "laser_z_short: 0.2\nlaser_z_max: 0.01\nlaser_lambda_short: 0.3\ndo_beamskip: true\nbeam_skip_distance: 0.4\nbeam_skip_threshold: 0.2\nbeam_skip_error_threshold: 0.8\n",
    )
    .unwrap();
    assert!(w.is_empty(), "{w:?}");
    assert_eq!((c.laser_z_short, c.laser_z_max, c.laser_lambda_short), (0.2, 0.01, 0.3));
    assert_eq!(
        (c.do_beamskip, c.beam_skip_distance, c.beam_skip_threshold, c.beam_skip_error_threshold),
        (true, 0.4, 0.2, 0.8)
    );
    let e = parse("laser_model_type: ray_tracing\n").unwrap_err();
    assert_eq!(e.key, "laser_model_type");
    for name in ["beam", "likelihood_field", "likelihood_field_prob", "ray_tracing"] {
        assert!(e.reason.contains(name), "{}", e.reason);
    }
    assert_eq!(parse("laser_model_type: 3\n").unwrap_err().key, "laser_model_type");
    assert_eq!(parse("do_beamskip: 1\n").unwrap_err().key, "do_beamskip");
    assert_eq!(parse("laser_z_short: fast\n").unwrap_err().key, "laser_z_short");
    assert_eq!(parse("beam_skip_threshold: [1]\n").unwrap_err().key, "beam_skip_threshold");
}

#[test]
fn the_beam_model_tracks_the_simulated_robot() {
    let start = Pose2::new(2.0, 11.5, 0.0);
    let cfg = AmclConfig {
        laser_model: LaserModel::Beam,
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
    let worst = errs.iter().cloned().fold(0.0, f64::max);
    eprintln!("beam model: mean {mean:.4} m, worst {worst:.3} m, mean yaw {mean_yaw:.4} rad");
    assert!(errs.len() > 500);
    assert!(mean <= 0.05, "mean position error {mean}");
    assert!(worst <= 0.3, "worst position error {worst}");
    assert!(mean_yaw <= 2f64.to_radians(), "mean yaw error {mean_yaw}");
}

#[test]
fn recovers_from_a_kidnapping_through_recovery_alpha_slow_and_fast() {
    // amcl's recommended recovery rates; the robot is carried 12 m across the office, from the
    // conference room's goal into office 4, while its odometry notices nothing.
    let noise = World::load(Path::new("maps/office.world.yaml")).unwrap().noise;
    let cfg = AmclConfig {
        initial_pose: Pose2::new(2.0, 11.5, 0.0),
        initial_cov: [0.04, 0.04, 0.01],
        odom_model: MotionModel::OmniCorrected,
        odom_alpha: ferrobase::bench::odom_alphas(&noise, 0.2),
        max_particles: 2000,
        recovery_alpha_slow: 0.001,
        recovery_alpha_fast: 0.1,
        ..Default::default()
    };
    let to = Pose2::new(30.0, 4.0, 0.5);
    // The floor as its map shows it: without the tables and objects the fetch scenes add (in the
    // furnished office the recovery is not reliable yet; see the issue notes).
    let mut world = World::load(Path::new("maps/office.world.yaml")).unwrap();
    world.tables.clear();
    world.objects.clear();
    let (errs, _) =
        drive_with_amcl_in(world, &[Pose2::new(24.0, 15.5, 0.0), Pose2::new(20.0, 5.0, -1.57)], cfg, Some(to));
    // errors at 10 Hz from the kidnapping on
    assert!(errs.len() > 300, "{} scans after the kidnapping", errs.len());
    assert!(errs[0] > 5.0, "the estimate starts where the robot was: {}", errs[0]);
    let back = errs.iter().position(|&e| e < 0.1);
    eprintln!(
        "kidnapped: back within 0.1 m after {:?} scans; errors at 5/10/20/30 s: {:.2} {:.2} {:.2} {:.2}",
        back, errs[50], errs[100], errs[200], errs[300]
    );
    let back = back.expect("the estimate came back");
    assert!(back <= 200, "back within 0.1 m only after {back} scans");
    // and stays: the rest of the drive is tracked within the tracking target
    let rest = &errs[back..];
    let mean = rest.iter().sum::<f64>() / rest.len() as f64;
    let worst = rest.iter().cloned().fold(0.0, f64::max);
    eprintln!("after recovery: mean {mean:.3} m, worst {worst:.3} m over {} scans", rest.len());
    assert!(mean <= 0.05 && worst <= 0.3, "after recovery: mean {mean}, worst {worst}");
}
