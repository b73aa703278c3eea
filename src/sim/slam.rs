//! Mapping in the simulator: the navigation stack drives the robot (to given goals, or to the
//! nearest frontier of the map being made) while one mapper per [`Mode`] listens to the same laser
//! and the same drifting odometry; the maps and trajectories are then measured against the true
//! world. The stack plans on the world's map and localises on the simulator's estimate; the
//! mappers see only scans and odometry.

use super::{GoalReport, NavSim, RunError, SensorFrame, Truth, World};
use crate::geometry::{normalize_angle, Point2, Pose2};
use crate::map::OccupancyGrid;
use crate::mapping::{LogOddsModel, MappingError, Mode, Slam, SlamConfig, Update};
use std::time::Instant;

/// Why a mapping run could not be set up.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SlamRunError {
    /// The simulator or the stack.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The mapper's parameters.
    #[error(transparent)]
    Mapping(#[from] MappingError),
}

/// One mapper listening in, with what it cost.
pub struct Listener {
    /// The mapper.
    pub slam: Slam,
    /// Wall seconds spent in its `add_scan`.
    pub wall_s: f64,
    /// Wall seconds of the scans that were no keyframe.
    pub skipped_wall_s: f64,
    /// Scans that were no keyframe.
    pub skipped: usize,
    /// (nodes, wall ms) of each optimisation after a loop closed (the whole `add_scan`).
    pub optimizations: Vec<(usize, f64)>,
    /// (nodes, wall ms, whether the graph was optimised) of every keyframe's `add_scan`.
    pub keyframe_ms: Vec<(usize, f64, bool)>,
    /// Errors the mapper returned (none expected in the simulator).
    pub errors: usize,
}

/// One keyframe of a recorded run (`--record`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct KeyframeRecord {
    /// Stamp, s.
    pub t: f64,
    /// True pose [x, y, yaw].
    pub truth: [f64; 3],
    /// The SLAM's pose, as it stood when the keyframe was made.
    pub estimate: [f64; 3],
    /// The odometry's pose.
    pub odom: [f64; 3],
    /// Whether a loop closed on it and the graph was re-optimised.
    pub optimized: bool,
}

/// The simulator with mappers listening.
pub struct SlamSim {
    /// The simulator and stack that drive the robot.
    pub ns: NavSim,
    /// One per mode, in the order given.
    pub listeners: Vec<Listener>,
    /// (stamp, true pose) of every scan.
    pub truth_poses: Vec<(f64, Pose2)>,
    /// Keyframes of the first mapper, when recording.
    pub record: Option<Vec<KeyframeRecord>>,
    /// The true poses driven.
    pub driven: Vec<Pose2>,
}

/// What one mapper's map and trajectory measure against the truth.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SlamMetrics {
    /// The mapper.
    pub mode: Mode,
    /// Keyframes.
    pub keyframes: usize,
    /// RMS position error of the keyframes after a rigid alignment to the truth, m.
    pub ate_rmse_m: f64,
    /// Largest position error of a keyframe after that alignment, m.
    pub ate_max_m: f64,
    /// Share of the map's known cells whose state (occupied or not) agrees with the true world.
    pub known_agreement: f64,
    /// Share of the map's occupied cells within one cell of a true wall.
    pub walls_near_truth: f64,
    /// Loop closures kept.
    pub loops: usize,
    /// Kept closures whose measurement is off the true relative pose by > 0.2 m or > 0.1 rad.
    pub false_loops: usize,
    /// Loop matches refused by verification.
    pub loops_rejected: usize,
    /// Returns dropped as moving things' (the SLAM's dynamic filter).
    pub moving_returns: usize,
    /// Simulated seconds over the mapper's wall seconds, at the run's scan rate.
    pub real_time_factor: f64,
    /// The same with the scans that were no keyframe counted as if `rate_hz_equivalent` arrived.
    pub real_time_factor_equivalent: f64,
    /// The scan rate of that figure, Hz.
    pub rate_hz_equivalent: f64,
    /// The mapper's keyframe and graph memory per simulated hour, MB.
    pub memory_mb_per_hour: f64,
    /// Graph size and time of the last optimisation (nodes, ms), and the slowest one.
    pub last_optimization: Option<(usize, f64)>,
    /// The slowest optimisation (nodes, ms).
    pub slowest_optimization: Option<(usize, f64)>,
}

/// The rigid transform that best maps `est` onto `truth` (least squares, no scale).
pub fn align(est: &[Pose2], truth: &[Pose2]) -> Pose2 {
    let n = est.len().min(truth.len()).max(1) as f64;
    let (mut ex, mut ey, mut tx, mut ty) = (0.0, 0.0, 0.0, 0.0);
    for (e, t) in est.iter().zip(truth) {
        (ex, ey, tx, ty) = (ex + e.x, ey + e.y, tx + t.x, ty + t.y);
    }
    (ex, ey, tx, ty) = (ex / n, ey / n, tx / n, ty / n);
    let (mut dot, mut cross) = (0.0, 0.0);
    for (e, t) in est.iter().zip(truth) {
        let (a, b) = ((e.x - ex, e.y - ey), (t.x - tx, t.y - ty));
        dot += a.0 * b.0 + a.1 * b.1;
        cross += a.0 * b.1 - a.1 * b.0;
    }
    let th = cross.atan2(dot);
    let (s, c) = th.sin_cos();
    Pose2::new(tx - (c * ex - s * ey), ty - (s * ex + c * ey), th)
}

/// Known-cell agreement and walls-near-truth of `map` (its frame mapped into the truth's by
/// `align`).
pub fn map_quality(map: &OccupancyGrid, truth: &Truth, align: Pose2) -> (f64, f64) {
    let res = f64::from(map.info.resolution);
    let (w, h) = (map.info.width as usize, map.info.height as usize);
    let (mut known, mut agree, mut occ, mut near) = (0usize, 0usize, 0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            let v = map.data[y * w + x];
            if v < 0 {
                continue;
            }
            let c = Point2::new(map.info.origin.x + (x as f64 + 0.5) * res, map.info.origin.y + (y as f64 + 0.5) * res);
            let p = align.transform_point(c);
            known += 1;
            let solid = truth.solid_at(p.x, p.y);
            if (v >= 50) == solid {
                agree += 1;
            }
            if v >= 50 {
                occ += 1;
                let hit =
                    (-1..=1).any(|dy| (-1..=1).any(|dx| truth.solid_at(p.x + dx as f64 * res, p.y + dy as f64 * res)));
                if hit {
                    near += 1;
                }
            }
        }
    }
    (agree as f64 / known.max(1) as f64, near as f64 / occ.max(1) as f64)
}

/// Hands a frame's scan (if any) to every mapper, timing each.
fn listen(
    listeners: &mut [Listener],
    truth_poses: &mut Vec<(f64, Pose2)>,
    record: &mut Option<Vec<KeyframeRecord>>,
    frame: &SensorFrame,
    truth: Pose2,
) {
    let Some(scan) = &frame.scan else { return };
    truth_poses.push((frame.time, truth));
    for (i, l) in listeners.iter_mut().enumerate() {
        let t0 = Instant::now();
        let r = l.slam.add_scan(frame.time, frame.odom, scan);
        let dt = t0.elapsed().as_secs_f64();
        l.wall_s += dt;
        match r {
            Ok(Update::Skipped) => {
                l.skipped += 1;
                l.skipped_wall_s += dt;
            }
            Ok(Update::Keyframe { optimized, .. }) => {
                l.keyframe_ms.push((l.slam.poses().len(), dt * 1e3, optimized.is_some()));
                if optimized.is_some() {
                    l.optimizations.push((l.slam.poses().len(), dt * 1e3));
                }
                if let (0, Some(rec)) = (i, record.as_mut()) {
                    let e = *l.slam.poses().last().unwrap_or(&Pose2::default());
                    rec.push(KeyframeRecord {
                        t: frame.time,
                        truth: [truth.x, truth.y, truth.yaw],
                        estimate: [e.x, e.y, e.yaw],
                        odom: [frame.odom.x, frame.odom.y, frame.odom.yaw],
                        optimized: optimized.is_some(),
                    });
                }
            }
            Err(_) => l.errors += 1,
        }
    }
}

impl SlamSim {
    /// The world with its odometry noise scaled by `noise_scale` and its laser at `rate_hz` (None:
    /// the world's), one mapper per mode on `cfg` with the odometry edges' noise set to the
    /// world's.
    pub fn new(
        mut world: World,
        seed: u64,
        noise_scale: f64,
        rate_hz: Option<f64>,
        modes: &[Mode],
        cfg: &SlamConfig,
    ) -> Result<Self, SlamRunError> {
        world.noise.odom_translation *= noise_scale;
        world.noise.odom_rotation *= noise_scale;
        if let Some(r) = rate_hz {
            world.laser.rate_hz = r;
        }
        let mut listeners = Vec::new();
        for &mode in modes {
            let c = SlamConfig {
                mode,
                odom_sigma_translation: world.noise.odom_translation.max(1e-3),
                odom_sigma_rotation: world.noise.odom_rotation.max(1e-3),
                max_urange: cfg.max_urange.min(world.laser.range_max),
                ..cfg.clone()
            };
            listeners.push(Listener {
                slam: Slam::new(c)?,
                wall_s: 0.0,
                skipped_wall_s: 0.0,
                skipped: 0,
                optimizations: Vec::new(),
                keyframe_ms: Vec::new(),
                errors: 0,
            });
        }
        let ns = NavSim::new(world, seed, &crate::params::Value::Null)?;
        let start = ns.sim.true_pose();
        let mut s = Self { ns, listeners, truth_poses: Vec::new(), record: None, driven: vec![start] };
        // The scan the stack was set up with is the mappers' first.
        let frame = s.ns.last_frame().clone();
        listen(&mut s.listeners, &mut s.truth_poses, &mut s.record, &frame, start);
        Ok(s)
    }

    /// Drives to `goal`, every scan going to every mapper.
    pub fn run_goal(&mut self, goal: Pose2, timeout: f64) -> GoalReport {
        let Self { ns, listeners, truth_poses, record, driven } = self;
        ns.run_goal_observed(goal, None, timeout, &mut |frame, truth| {
            driven.push(truth);
            listen(listeners, truth_poses, record, frame, truth);
        })
    }

    /// The true pose at a scan's stamp.
    fn truth_at(&self, stamp: f64) -> Option<Pose2> {
        let i = self.truth_poses.partition_point(|(t, _)| *t < stamp);
        self.truth_poses.get(i).filter(|(t, _)| (*t - stamp).abs() < 1e-9).map(|(_, p)| *p)
    }

    /// The nearest frontier of mapper `k`'s map — a free cell beside unknown ones, with at least
    /// 0.35 m to any occupied cell and a few frontier cells around it — at least 1 m from the
    /// robot and 1 m from every goal in `tried`.
    pub fn frontier_goal(&self, k: usize, tried: &[Pose2]) -> Option<Pose2> {
        let slam = &self.listeners.get(k)?.slam;
        let map = slam.map(LogOddsModel::default());
        let (w, h) = (map.info.width as i64, map.info.height as i64);
        let res = f64::from(map.info.resolution);
        let at = |x: i64, y: i64| if x < 0 || y < 0 || x >= w || y >= h { -1 } else { map.data[(y * w + x) as usize] };
        let frontier = |x: i64, y: i64| {
            at(x, y) == 0 && [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|(dx, dy)| at(x + dx, y + dy) == -1)
        };
        let clear = (0.35 / res).ceil() as i64;
        let robot = self.ns.sim.true_pose();
        let mut best: Option<(f64, Pose2)> = None;
        for y in 0..h {
            for x in 0..w {
                if !frontier(x, y) {
                    continue;
                }
                let p =
                    Point2::new(map.info.origin.x + (x as f64 + 0.5) * res, map.info.origin.y + (y as f64 + 0.5) * res);
                let d = (p.x - robot.x).hypot(p.y - robot.y);
                if d < 1.0
                    || best.is_some_and(|(b, _)| d >= b)
                    || tried.iter().any(|g| (g.x - p.x).hypot(g.y - p.y) < 1.0)
                {
                    continue;
                }
                let mut blocked = false;
                let mut neighbours = 0;
                for dy in -clear..=clear {
                    for dx in -clear..=clear {
                        let v = at(x + dx, y + dy);
                        blocked |= v >= 50;
                        if dx.abs() <= 3 && dy.abs() <= 3 && frontier(x + dx, y + dy) {
                            neighbours += 1;
                        }
                    }
                }
                if !blocked && neighbours >= 5 {
                    let yaw = (p.y - robot.y).atan2(p.x - robot.x);
                    best = Some((d, Pose2::new(p.x, p.y, yaw)));
                }
            }
        }
        best.map(|(_, p)| p)
    }

    /// Measures mapper `k` against the true world; `rate_hz_equivalent` is the scan rate the
    /// equivalent real-time factor is stated for.
    pub fn metrics(&self, k: usize, rate_hz_equivalent: f64) -> SlamMetrics {
        let l = &self.listeners[k];
        let slam = &l.slam;
        let (mut est, mut tru) = (Vec::new(), Vec::new());
        for (kf, p) in slam.keyframes().iter().zip(slam.poses()) {
            if let Some(t) = self.truth_at(kf.stamp) {
                est.push(*p);
                tru.push(t);
            }
        }
        let a = align(&est, &tru);
        let errs: Vec<f64> = est
            .iter()
            .zip(&tru)
            .map(|(e, t)| {
                let q = a.transform_point(Point2::new(e.x, e.y));
                (q.x - t.x).hypot(q.y - t.y)
            })
            .collect();
        let ate = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len().max(1) as f64).sqrt();
        let map = slam.map(LogOddsModel::default());
        let (agreement, near) = map_quality(&map, &self.ns.sim.truth, a);
        let false_loops = slam
            .loop_closures()
            .iter()
            .filter(|c| {
                let (Some(ti), Some(tj)) =
                    (self.truth_at(slam.keyframes()[c.from].stamp), self.truth_at(slam.keyframes()[c.to].stamp))
                else {
                    return true;
                };
                let off = c.measurement.between(&ti.between(&tj));
                off.x.hypot(off.y) > 0.2 || normalize_angle(off.yaw).abs() > 0.1
            })
            .count();
        let sim_s = self.ns.sim.time().max(1e-9);
        let scans = self.truth_poses.len().max(1) as f64;
        let rate = scans / sim_s;
        let per_skip = l.skipped_wall_s / l.skipped.max(1) as f64;
        let equivalent_wall = (l.wall_s - l.skipped_wall_s)
            + per_skip * (rate_hz_equivalent * sim_s - (scans - l.skipped as f64)).max(0.0);
        SlamMetrics {
            mode: slam.config().mode,
            keyframes: slam.keyframes().len(),
            ate_rmse_m: ate,
            ate_max_m: errs.iter().copied().fold(0.0, f64::max),
            known_agreement: agreement,
            walls_near_truth: near,
            loops: slam.loop_closures().len(),
            false_loops,
            loops_rejected: slam.stats().loops_rejected,
            moving_returns: slam.stats().moving_returns,
            real_time_factor: sim_s / l.wall_s.max(1e-9),
            real_time_factor_equivalent: sim_s / equivalent_wall.max(1e-9),
            rate_hz_equivalent: if rate_hz_equivalent > 0.0 { rate_hz_equivalent } else { rate },
            memory_mb_per_hour: slam.memory_bytes() as f64 / 1e6 / (sim_s / 3600.0),
            last_optimization: l.optimizations.last().copied(),
            slowest_optimization: l.optimizations.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1)),
        }
    }
}
