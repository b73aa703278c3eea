//! `ferrobase bench amcl`: tracking error over a long drive in each shipped world, global
//! localisation from a uniform start on the office world, the sensor update at 500 / 2000 / 5000
//! particles against a straightforward per-beam implementation (same run), and likelihood-field
//! build times.

use super::median_ms;
use crate::geometry::LaserScan;
use crate::geometry::{normalize_angle, Pose2};
use crate::localization::{Amcl, AmclConfig, LikelihoodField, MotionModel};
use crate::map::{MapInfo, OccupancyGrid};
use crate::sim::{goal_rng, NavSim, NoiseSpec, SimError, World, WorldError};
use std::path::Path;

/// What `bench amcl` measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AmclBenchReport {
    /// Mean position error while tracking, m (all worlds).
    pub mean_xy_error_m: f64,
    /// Largest position error while tracking, m.
    pub max_xy_error_m: f64,
    /// Mean heading error while tracking, rad.
    pub mean_yaw_error_rad: f64,
    /// Share of global-localisation trials that ended within 0.5 m / 0.3 rad.
    pub global_success_rate: f64,
    /// Mean simulated seconds until converged, for the trials that converged.
    pub global_time_s: f64,
    /// Sensor-update medians: (particles, ms, baseline_ms).
    pub update_ms: Vec<(usize, f64, f64)>,
    /// Likelihood-field build medians: ("WxH", ms, baseline_ms) — the baseline is the
    /// previous build (lower envelope per row in f64), same run.
    pub field_build_ms: Vec<(String, f64, f64)>,
}

impl AmclBenchReport {
    /// The human-readable report.
    pub fn table(&self) -> String {
        let r = self;
        let mut human = format!(
            "tracking: mean {:.3} m, max {:.3} m, mean yaw {:.4} rad; global localisation {:.0} % in {:.1} s mean",
            r.mean_xy_error_m,
            r.max_xy_error_m,
            r.mean_yaw_error_rad,
            r.global_success_rate * 100.0,
            r.global_time_s
        );
        for (n, ms, base) in &r.update_ms {
            human.push_str(&format!(
                "\nupdate {n} particles: {ms:.2} ms (per-beam baseline {base:.2} ms, {:.1}x)",
                base / ms
            ));
        }
        for (size, ms, base) in &r.field_build_ms {
            human.push_str(&format!(
                "\nlikelihood field {size}: {ms:.0} ms (previous build {base:.0} ms, {:.1}x)",
                base / ms
            ));
        }
        human
    }
}

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AmclBenchError {
    /// A world file.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The simulator.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Building the stack.
    #[error(transparent)]
    Run(#[from] crate::sim::RunError),
}

/// amcl's settings for the world's omni robot, the motion-model noise matched to the world's
/// odometry noise (see [`odom_alphas`]).
fn tracking_config(noise: &NoiseSpec) -> AmclConfig {
    let defaults = AmclConfig::default();
    AmclConfig {
        odom_model: MotionModel::OmniCorrected,
        odom_alpha: odom_alphas(noise, defaults.update_min_d),
        max_particles: 2000,
        initial_cov: [0.01, 0.01, 0.005],
        ..defaults
    }
}

/// `odom_alpha1..5` for odometry that drifts as a random walk of σ per √m (rad per √rad): over
/// a filter step of `update_min_d` the drift's variance is σ²·update_min_d, the omni model's
/// α·update_min_d², so α = σ² / update_min_d — times 4 (twice the standard deviation), the
/// margin amcl's tuning guides recommend over the measured noise. The world files' 0.02 gives
/// 0.008, where the earlier fixed 0.05 spread the particles ten times wider than the odometry
/// errs.
pub fn odom_alphas(noise: &NoiseSpec, update_min_d: f64) -> [f64; 5] {
    let sigma = noise.odom_translation.max(noise.odom_rotation);
    [(4.0 * sigma * sigma / update_min_d.max(1e-3)).max(1e-4); 5]
}

/// Drives `goals` random goals with AMCL alongside; returns the per-scan errors.
fn track(world: &Path, goals: usize, seed: u64) -> Result<(Vec<f64>, Vec<f64>), AmclBenchError> {
    let mut ns = NavSim::new(World::load(world)?, seed, &crate::params::Value::Null)?;
    let mut cfg = tracking_config(&ns.sim.world.noise);
    cfg.initial_pose = ns.sim.true_pose();
    let mut amcl = Amcl::new(cfg, &ns.stack_map, seed);
    let mut rng = goal_rng(seed);
    let (mut xy, mut yaw) = (Vec::new(), Vec::new());
    for _ in 0..goals {
        let Some(g) = ns.random_goal(&mut rng) else { break };
        ns.exec.set_goal(g, None, ns.sim.time());
        for _ in 0..(120.0 / ns.dt()) as usize {
            let out = ns.tick();
            let f = ns.last_frame().clone();
            if let Some(scan) = &f.scan {
                amcl.on_scan(scan, Pose2::default(), f.odom);
                if let Some(e) = amcl.pose(f.odom) {
                    let t = ns.sim.true_pose();
                    xy.push((e.pose.x - t.x).hypot(e.pose.y - t.y));
                    yaw.push(normalize_angle(e.pose.yaw - t.yaw).abs());
                }
            }
            if out.outcome.is_some() {
                break;
            }
        }
    }
    Ok((xy, yaw))
}

/// One global-localisation trial: uniform particles, drive to random goals for up to 90 s; the
/// simulated time at which the estimate came (and stayed, to the end) within 0.5 m / 0.3 rad.
fn global_trial(world: &Path, seed: u64) -> Result<Option<f64>, AmclBenchError> {
    let mut ns = NavSim::new(World::load(world)?, seed, &crate::params::Value::Null)?;
    let cfg = AmclConfig {
        max_particles: 5000,
        min_particles: 500,
        recovery_alpha_slow: 0.001,
        recovery_alpha_fast: 0.1,
        ..tracking_config(&ns.sim.world.noise)
    };
    let mut amcl = Amcl::new(cfg, &ns.stack_map, seed);
    amcl.global_localization();
    let mut rng = goal_rng(seed + 100);
    let t0 = ns.sim.time();
    let mut since: Option<f64> = None;
    while ns.sim.time() - t0 < 90.0 {
        let Some(g) = ns.random_goal(&mut rng) else { break };
        ns.exec.set_goal(g, None, ns.sim.time());
        while ns.sim.time() - t0 < 90.0 {
            let out = ns.tick();
            let f = ns.last_frame().clone();
            if let Some(scan) = &f.scan {
                amcl.on_scan(scan, Pose2::default(), f.odom);
                let ok = amcl.pose(f.odom).is_some_and(|e| {
                    let t = ns.sim.true_pose();
                    (e.pose.x - t.x).hypot(e.pose.y - t.y) < 0.5 && normalize_angle(e.pose.yaw - t.yaw).abs() < 0.3
                });
                since = if ok { since.or(Some(ns.sim.time() - t0)) } else { None };
            }
            if out.outcome.is_some() {
                break;
            }
        }
    }
    Ok(since)
}

/// The straightforward sensor update: trig and a divided lookup for every beam of every particle.
fn baseline_weigh(particles: &mut [(Pose2, f64)], scan: &LaserScan, field: &LikelihoodField, cfg: &AmclConfig) -> f64 {
    let n = scan.ranges.len();
    let step = ((n.saturating_sub(1)) / (cfg.laser_max_beams - 1).max(1)).max(1);
    let mut total = 0.0;
    for (p, w) in particles.iter_mut() {
        let mut l = 1.0;
        for i in (0..n).step_by(step) {
            let r = scan.ranges[i] as f64;
            if !r.is_finite() || r >= scan.range_max as f64 || r < scan.range_min as f64 {
                continue;
            }
            let a = p.yaw + scan.angle_min as f64 + i as f64 * scan.angle_increment as f64;
            let (hx, hy) = (p.x + r * a.cos(), p.y + r * a.sin());
            let z = field.at(hx, hy);
            let pz = cfg.laser_z_hit * (-(z * z) / (2.0 * cfg.laser_sigma_hit * cfg.laser_sigma_hit)).exp()
                + cfg.laser_z_rand / scan.range_max as f64;
            l += pz * pz * pz;
        }
        *w *= l;
        total += *w;
    }
    total
}

/// The likelihood field as this crate built it before (the baseline of the field build): the
/// same capped vertical pass, prefilled buffers, then a Felzenszwalb–Huttenlocher lower envelope
/// in f64 along every row (`edt_1d`, one division and one square root per cell), two threads.
fn baseline_field(map: &OccupancyGrid, max_dist: f64) -> Vec<f32> {
    let (w, h) = (map.info.width as usize, map.info.height as usize);
    let res = map.info.resolution as f64;
    // Vertical pass, row-major (cache-friendly and vectorisable): distance in cells to the
    // nearest obstacle of the same column, capped just beyond the field's cap — capping is
    // exact, since any distance built on a capped value is beyond the cap too.
    let cap_cells = (max_dist / res).ceil() as usize + 1;
    let cap = cap_cells.min(u16::MAX as usize - 1) as u16;
    let mut g = vec![cap; w * h];
    for y in 0..h {
        let (prev, cur) = g.split_at_mut(y * w);
        let src = &map.data[y * w..(y + 1) * w];
        let cur = &mut cur[..w];
        if y == 0 {
            for (c, &v) in cur.iter_mut().zip(src) {
                *c = if v >= 65 { 0 } else { cap };
            }
        } else {
            for ((c, &v), &p) in cur.iter_mut().zip(src).zip(&prev[(y - 1) * w..]) {
                *c = if v >= 65 { 0 } else { (p + 1).min(cap) };
            }
        }
    }
    for y in (0..h.saturating_sub(1)).rev() {
        let (cur, next) = g.split_at_mut((y + 1) * w);
        for (c, &n) in cur[y * w..].iter_mut().zip(&next[..w]) {
            *c = (*c).min(n + 1);
        }
    }
    // Horizontal pass: the exact lower envelope along each row, rows split over two threads.
    let capf = max_dist / res;
    let mut dist = vec![max_dist as f32; w * h];
    let threads =
        if w * h >= 1_000_000 { std::thread::available_parallelism().map(|n| n.get().min(2)).unwrap_or(1) } else { 1 };
    let rows_per = h.div_ceil(threads).max(1);
    std::thread::scope(|scope| {
        for (t, band) in dist.chunks_mut(rows_per * w).enumerate() {
            let g = &g;
            let mut job = move || {
                let (mut f, mut d, mut v, mut z) = (vec![0f64; w], vec![0f64; w], vec![0usize; w], vec![0f64; w + 1]);
                for (k, out) in band.chunks_mut(w).enumerate() {
                    let y = t * rows_per + k;
                    let row = &g[y * w..(y + 1) * w];
                    if row.iter().all(|&c| c >= cap) {
                        continue; // nothing within the cap on this row
                    }
                    for (o, &c) in f.iter_mut().zip(row) {
                        *o = (c as f64) * (c as f64);
                    }
                    crate::geometry::edt_1d(&f, &mut d, &mut v, &mut z);
                    for (o, &dd) in out.iter_mut().zip(&d) {
                        *o = (dd.sqrt().min(capf) * res) as f32;
                    }
                }
            };
            if threads == 1 {
                job();
            } else {
                scope.spawn(job);
            }
        }
    });
    dist
}

/// Runs the benchmark; `trials` global-localisation trials, `goals` tracking goals per world.
pub fn bench_amcl(goals: usize, trials: usize, reps: usize) -> Result<AmclBenchReport, AmclBenchError> {
    let (mut xy, mut yaw) = (Vec::new(), Vec::new());
    for w in ["maps/office.world.yaml", "maps/lab.world.yaml"] {
        let (a, b) = track(Path::new(w), goals, 21)?;
        xy.extend(a);
        yaw.extend(b);
    }
    let n = xy.len().max(1) as f64;
    let mut converged = Vec::new();
    for t in 0..trials {
        if let Some(s) = global_trial(Path::new("maps/office.world.yaml"), 300 + t as u64)? {
            converged.push(s);
        }
    }
    // Sensor update timing on a scan from the office world.
    let mut ns = NavSim::new(World::load(Path::new("maps/office.world.yaml"))?, 5, &crate::params::Value::Null)?;
    let mut scan = None;
    while scan.is_none() {
        ns.tick();
        scan = ns.last_frame().scan.clone();
    }
    let scan = scan.unwrap_or_else(|| unreachable!("loop ends with a scan"));
    let start = ns.sim.true_pose();
    let mut update_ms = Vec::new();
    for count in [500usize, 2000, 5000] {
        let cfg = AmclConfig {
            max_particles: count,
            initial_pose: start,
            initial_cov: [0.1, 0.1, 0.05],
            ..Default::default()
        };
        let mut amcl = Amcl::new(cfg.clone(), &ns.stack_map, 1);
        let ours = median_ms(reps, || {
            std::hint::black_box(amcl.weigh(&scan, Pose2::default()));
        });
        let mut particles = amcl.particles().to_vec();
        let field = amcl.field().clone();
        let base = median_ms(reps, || {
            std::hint::black_box(baseline_weigh(&mut particles, &scan, &field, &cfg));
        });
        update_ms.push((count, ours, base));
    }
    let mut field_build_ms = Vec::new();
    for (w, h) in [(2000u32, 2000u32), (10813, 6743)] {
        let big = super::random_rectangles_map(w.max(h), 0.05, 0.10, 3);
        let map = OccupancyGrid {
            info: MapInfo { width: w, height: h, ..big.info },
            data: big.data[..(w * h) as usize].to_vec(),
        };
        drop(big);
        let n = if w > 5000 { 3 } else { reps.min(5) };
        let ms = median_ms(n, || {
            std::hint::black_box(LikelihoodField::new(&map, 2.0));
        });
        let base = median_ms(n, || {
            std::hint::black_box(baseline_field(&map, 2.0));
        });
        field_build_ms.push((format!("{w}x{h}"), ms, base));
    }
    Ok(AmclBenchReport {
        mean_xy_error_m: xy.iter().sum::<f64>() / n,
        max_xy_error_m: xy.iter().copied().fold(0.0, f64::max),
        mean_yaw_error_rad: yaw.iter().sum::<f64>() / n,
        global_success_rate: converged.len() as f64 / trials.max(1) as f64,
        global_time_s: if converged.is_empty() { 0.0 } else { converged.iter().sum::<f64>() / converged.len() as f64 },
        update_ms,
        field_build_ms,
    })
}
