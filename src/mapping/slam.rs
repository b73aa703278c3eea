//! The mapper: keyframes chosen by distance and turn (gmapping's `linearUpdate`/`angularUpdate`),
//! each matched against the local map of recent keyframes with the odometry's prediction as
//! prior; odometry and match edges in a pose graph; loop candidates among older keyframes near the
//! new one, matched over a wide window against the submap around them, verified (score, a match
//! that constrains every direction, a small residual once optimised) and then kept; the occupancy
//! grid rebuilt from the optimised poses on request. The baselines of [`Mode`] share the rest.

use super::beams::{scan_beams, ScanBeams};
use super::config::{Mode, SlamConfig};
use super::dynamic::{drop_moving, local_map};
use super::graph::{Edge, EdgeKind, OptimizeReport, PoseGraph};
use super::grid::{densify, LikelihoodGrid};
use super::matcher::{match_scan, refine, response_covariance, Match, Penalty, SearchWindow};
use super::occupancy::{LogOddsGrid, LogOddsModel};
use super::MappingError;
use crate::geometry::{normalize_angle, LaserScan, Point2, Pose2};
use crate::map::OccupancyGrid;
use nalgebra::{Matrix2, Matrix3, Vector3};

/// A keyframe: when, where the odometry put it, and its scan.
#[derive(Debug, Clone, PartialEq)]
pub struct Keyframe {
    /// The scan's stamp, seconds.
    pub stamp: f64,
    /// Odometry pose of the base at that stamp.
    pub odom: Pose2,
    /// The scan, checked.
    pub scan: ScanBeams,
}

/// A loop closure that passed verification.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LoopClosure {
    /// The older keyframe.
    pub from: usize,
    /// The new keyframe.
    pub to: usize,
    /// Its match score.
    pub score: f64,
    /// `to` in `from`'s frame, as matched.
    pub measurement: Pose2,
    /// The weakest over the strongest direction of the match's position information.
    pub isotropy: f64,
    /// How far the match moved the new keyframe from where the graph had it, m.
    pub correction_m: f64,
}

/// What a scan did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Update {
    /// Not far enough from the last keyframe: only the odometry moved.
    Skipped,
    /// A new keyframe.
    Keyframe {
        /// Its index.
        index: usize,
        /// Whether the scan match succeeded (else the keyframe rests on odometry).
        matched: bool,
        /// A loop closed and the graph was optimised.
        optimized: Option<OptimizeReport>,
    },
}

/// Counters of what the mapper did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct SlamStats {
    /// Scans given.
    pub scans: usize,
    /// Scans refused with an error.
    pub refused: usize,
    /// Keyframes whose match failed.
    pub match_failures: usize,
    /// Loop searches run.
    pub loop_searches: usize,
    /// Loop matches found but refused by verification.
    pub loops_rejected: usize,
    /// Returns dropped as moving things' ([`SlamConfig::dynamic_filter`]).
    pub moving_returns: usize,
}

/// The mapper.
#[derive(Debug, Clone)]
pub struct Slam {
    cfg: SlamConfig,
    graph: PoseGraph,
    keyframes: Vec<Keyframe>,
    travelled: Vec<f64>,
    beams: Option<usize>,
    laser: Pose2,
    loops: Vec<LoopClosure>,
    last_loop: Option<usize>,
    pending_loops: usize,
    stats: SlamStats,
}

/// Information of (x, y, yaw) from standard deviations.
fn diagonal(sxy: f64, sth: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(1.0 / (sxy * sxy), 1.0 / (sxy * sxy), 1.0 / (sth * sth)))
}

/// A map-frame information of a pose turned into the frame of an edge's error at `at`.
fn in_frame(h: &Matrix3<f64>, at: Pose2) -> Matrix3<f64> {
    let (s, c) = at.yaw.sin_cos();
    let r = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    let m = r.transpose() * h * r;
    (m + m.transpose()) * 0.5
}

/// The information-weighted mean of a prediction (information `omega`, map frame) and a match.
fn fuse(predicted: Pose2, omega: &Matrix3<f64>, m: &Match) -> Pose2 {
    let d = Vector3::new(m.pose.x - predicted.x, m.pose.y - predicted.y, normalize_angle(m.pose.yaw - predicted.yaw));
    let Some(inv) = (omega + m.information).try_inverse() else { return m.pose };
    let step = inv * (m.information * d);
    Pose2::new(predicted.x + step[0], predicted.y + step[1], normalize_angle(predicted.yaw + step[2]))
}

/// The weakest over the strongest eigenvalue of the position block.
fn isotropy(h: &Matrix3<f64>) -> f64 {
    let e = Matrix2::new(h[(0, 0)], h[(0, 1)], h[(1, 0)], h[(1, 1)]).symmetric_eigenvalues();
    let (lo, hi) = (e.min(), e.max());
    if hi > 0.0 {
        (lo / hi).max(0.0)
    } else {
        0.0
    }
}

impl Slam {
    /// A mapper with validated parameters; the laser sits at the base's origin until
    /// [`set_laser_pose`](Self::set_laser_pose).
    pub fn new(cfg: SlamConfig) -> Result<Self, MappingError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            graph: PoseGraph::default(),
            keyframes: Vec::new(),
            travelled: Vec::new(),
            beams: None,
            laser: Pose2::default(),
            loops: Vec::new(),
            last_loop: None,
            pending_loops: 0,
            stats: SlamStats::default(),
        })
    }

    /// The laser's pose on the base (tf base_link → laser frame).
    pub fn set_laser_pose(&mut self, laser: Pose2) {
        self.laser = laser;
    }

    /// The parameters.
    pub fn config(&self) -> &SlamConfig {
        &self.cfg
    }

    /// Keyframes so far.
    pub fn keyframes(&self) -> &[Keyframe] {
        &self.keyframes
    }

    /// Their poses (map frame), optimised.
    pub fn poses(&self) -> &[Pose2] {
        &self.graph.nodes
    }

    /// The graph.
    pub fn graph(&self) -> &PoseGraph {
        &self.graph
    }

    /// Loop closures kept.
    pub fn loop_closures(&self) -> &[LoopClosure] {
        &self.loops
    }

    /// Counters.
    pub fn stats(&self) -> SlamStats {
        self.stats
    }

    /// Bytes held by keyframes and the graph (scans, points, poses, edges).
    pub fn memory_bytes(&self) -> usize {
        let scans: usize = self
            .keyframes
            .iter()
            .map(|k| k.scan.beams.capacity() * std::mem::size_of::<super::Beam>() + k.scan.points.capacity() * 16)
            .sum();
        scans
            + self.keyframes.capacity() * std::mem::size_of::<Keyframe>()
            + self.graph.nodes.capacity() * std::mem::size_of::<Pose2>()
            + self.graph.edges.capacity() * std::mem::size_of::<Edge>()
            + self.travelled.capacity() * 8
    }

    /// The map → odom transform: where the odometry frame lies in the map.
    pub fn map_to_odom(&self) -> Pose2 {
        match (self.keyframes.last(), self.graph.nodes.last()) {
            (Some(k), Some(p)) => p.compose(&k.odom.inverse()),
            _ => Pose2::default(),
        }
    }

    /// The base's pose in the map for an odometry pose.
    pub fn pose(&self, odom: Pose2) -> Pose2 {
        self.map_to_odom().compose(&odom)
    }

    /// Hits of keyframe `k` in the map frame at its current pose.
    fn world_points(&self, k: usize) -> impl Iterator<Item = Point2> + '_ {
        let at = self.graph.nodes[k];
        densify(&self.keyframes[k].scan.points, 0.3, self.cfg.smear_deviation)
            .into_iter()
            .map(move |p| at.transform_point(p))
    }

    /// Takes one scan with the odometry pose of the base at its stamp.
    pub fn add_scan(&mut self, stamp: f64, odom: Pose2, scan: &LaserScan) -> Result<Update, MappingError> {
        self.stats.scans += 1;
        let r = self.add_scan_checked(stamp, odom, scan);
        if r.is_err() {
            self.stats.refused += 1;
        }
        r
    }

    fn add_scan_checked(&mut self, stamp: f64, odom: Pose2, scan: &LaserScan) -> Result<Update, MappingError> {
        if !odom.is_finite() {
            return Err(MappingError::NonFiniteOdometry { x: odom.x, y: odom.y, yaw: odom.yaw });
        }
        match self.beams {
            Some(n) if n != scan.ranges.len() => {
                return Err(MappingError::BeamCountChanged { expected: n, got: scan.ranges.len() })
            }
            _ => {}
        }
        let due = match self.keyframes.last() {
            None => true,
            Some(last) => {
                let rel = last.odom.between(&odom);
                rel.x.hypot(rel.y) >= self.cfg.linear_update
                    || rel.yaw.abs() >= self.cfg.angular_update
                    || (self.cfg.temporal_update > 0.0 && stamp - last.stamp >= self.cfg.temporal_update)
            }
        };
        if !due {
            return Ok(Update::Skipped);
        }
        let mut beams = scan_beams(scan, self.cfg.max_urange)?;
        self.beams.get_or_insert(scan.ranges.len());
        for p in &mut beams.points {
            *p = self.laser.transform_point(*p);
        }
        let Some(last) = self.keyframes.len().checked_sub(1) else {
            self.graph.add_node(odom);
            self.keyframes.push(Keyframe { stamp, odom, scan: beams });
            self.travelled.push(0.0);
            return Ok(Update::Keyframe { index: 0, matched: true, optimized: None });
        };
        let rel = self.keyframes[last].odom.between(&odom);
        let predicted = self.graph.nodes[last].compose(&rel);
        let found = match self.cfg.mode {
            Mode::Odometry => None,
            Mode::ScanToScan => self.match_local(&beams.points, predicted, &[last]),
            Mode::Graph => {
                let near: Vec<usize> = (0..=last)
                    .rev()
                    .take(self.cfg.scan_buffer_size)
                    .filter(|&k| {
                        let p = self.graph.nodes[k];
                        (p.x - predicted.x).hypot(p.y - predicted.y) <= self.cfg.scan_buffer_distance
                    })
                    .collect();
                if let Some(filter) = self.cfg.dynamic_filter {
                    let laser = predicted.compose(&self.laser);
                    let scans = near
                        .iter()
                        .map(|&k| (self.graph.nodes[k].compose(&self.laser), &self.keyframes[k].scan.beams[..]));
                    // As far as this scan's returns reach (not `maxUrange`, 80 m in gmapping), in
                    // whole cells.
                    let far = beams.beams.iter().filter(|b| b.hit).map(|b| f64::from(b.range_m)).fold(0.0, f64::max);
                    let d = self.cfg.delta;
                    let reach = ((far.min(self.cfg.max_urange) + 0.5) / d).ceil() * d;
                    let local = local_map(scans, Point2::new(laser.x, laser.y), reach, d);
                    let moving = filter.moving(&local, laser, &beams.beams);
                    self.stats.moving_returns += drop_moving(&mut beams, &moving);
                }
                self.match_local(&beams.points, predicted, &near)
            }
        };
        let matched = found.is_some() || self.cfg.mode == Mode::Odometry;
        if !matched {
            self.stats.match_failures += 1;
        }
        let dist = rel.x.hypot(rel.y);
        let st = (self.cfg.odom_sigma_translation.powi(2) * dist + 1e-4).sqrt();
        // Heading drifts with distance too (wheel slip turns the base without the encoders seeing it).
        let sr = (self.cfg.odom_sigma_rotation.powi(2) * (rel.yaw.abs() + dist) + 1e-5).sqrt();
        let pose = match (found, self.cfg.mode) {
            // The match and the prediction weighed by their information: along a corridor the
            // match cannot tell where it is and the odometry decides.
            (Some(m), Mode::Graph) => fuse(predicted, &in_frame(&diagonal(st, sr), predicted.inverse()), &m),
            (Some(m), _) => m.pose,
            (None, _) => predicted,
        };
        let index = self.graph.add_node(pose);
        self.travelled.push(self.travelled[last] + dist);
        self.keyframes.push(Keyframe { stamp, odom, scan: beams });
        if self.cfg.mode != Mode::Graph {
            return Ok(Update::Keyframe { index, matched, optimized: None });
        }
        self.graph.add_edge(Edge {
            from: last,
            to: index,
            measurement: rel,
            information: diagonal(st, sr),
            kind: EdgeKind::Odometry,
            huber: None,
        });
        if let Some(m) = found {
            let from = self.graph.nodes[last];
            self.graph.add_edge(Edge {
                from: last,
                to: index,
                measurement: from.between(&m.pose),
                information: in_frame(&m.information, m.pose),
                kind: EdgeKind::Sequential,
                huber: None,
            });
        }
        let mut optimized = None;
        if self.cfg.do_loop_closing && index % self.cfg.loop_every == 0 {
            optimized = self.close_loop(index);
        }
        Ok(Update::Keyframe { index, matched, optimized })
    }

    /// Matches `points` against keyframes `near` around `prior` with Karto's penalty.
    /// The match's information is the inverse of its response covariance.
    fn match_local(&self, points: &[Point2], prior: Pose2, near: &[usize]) -> Option<Match> {
        let map: Vec<Point2> = near.iter().flat_map(|&k| self.world_points(k)).collect();
        let w = SearchWindow { linear_m: self.cfg.search_linear, angular_rad: self.cfg.search_angular };
        let grid = LikelihoodGrid::new(&map, self.cfg.match_resolution, self.cfg.smear_deviation, w.linear_m + 0.3, 4);
        let penalty = Penalty { distance_variance: 0.3, angle_variance: 0.349, min_distance: 0.5, min_angle: 0.9 };
        let mut m = match_scan(&grid, points, prior, w, Some(penalty), self.cfg.min_match_score)?;
        let cov = response_covariance(&grid, points, m.pose, 0.15, 0.025, 0.05);
        m.information = cov.try_inverse()?;
        Some(m)
    }

    /// Looks for a loop from keyframe `k`; keeps a verified one and returns the optimisation.
    fn close_loop(&mut self, k: usize) -> Option<OptimizeReport> {
        let here = self.graph.nodes[k];
        let newest = k.checked_sub(self.cfg.loop_min_chain)?;
        let candidate = (0..newest)
            .filter(|&j| self.travelled[k] - self.travelled[j] >= self.cfg.loop_min_travel)
            .map(|j| (j, (self.graph.nodes[j].x - here.x).hypot(self.graph.nodes[j].y - here.y)))
            .filter(|&(_, d)| d <= self.cfg.loop_search_distance)
            .min_by(|a, b| a.1.total_cmp(&b.1))?
            .0;
        self.stats.loop_searches += 1;
        let chain: Vec<usize> = (candidate.saturating_sub(5)..=(candidate + 5).min(newest)).collect();
        let map: Vec<Point2> = chain.iter().flat_map(|&j| self.world_points(j)).collect();
        // Just after a closure the drift is corrected: a narrow window suffices.
        let recent = self.last_loop.is_some_and(|l| k - l <= 10);
        let w = if recent {
            SearchWindow { linear_m: 0.5, angular_rad: 0.1 }
        } else {
            SearchWindow { linear_m: self.cfg.loop_search_linear, angular_rad: self.cfg.loop_search_angular }
        };
        let coarse = LikelihoodGrid::new(&map, 0.05, 0.05, w.linear_m + 0.1, 6);
        let points = self.keyframes[k].scan.points.clone();
        let m = match_scan(&coarse, &points, here, w, None, self.cfg.loop_min_score * 0.8)?;
        let fine = LikelihoodGrid::new(&map, self.cfg.match_resolution, self.cfg.smear_deviation, 0.5, 0);
        let m = refine(&fine, &points, m.pose, SearchWindow { linear_m: 0.05, angular_rad: 0.05 });
        // Karto's variance test: a match the map cannot pin down (a corridor, a row of doors) is
        // no loop closure.
        let cov = response_covariance(&fine, &points, m.pose, 0.3, 0.03, 0.05);
        let spread = Matrix2::new(cov[(0, 0)], cov[(0, 1)], cov[(1, 0)], cov[(1, 1)]).symmetric_eigenvalues().max();
        if m.score < self.cfg.loop_min_score
            || isotropy(&m.information) < self.cfg.loop_min_isotropy
            || spread > self.cfg.loop_max_variance
        {
            self.stats.loops_rejected += 1;
            return None;
        }
        let Some(information) = cov.try_inverse() else {
            self.stats.loops_rejected += 1;
            return None;
        };
        let from = self.graph.nodes[candidate];
        let measurement = from.between(&m.pose);
        let saved = self.graph.nodes.clone();
        let edge = self.graph.add_edge(Edge {
            from: candidate,
            to: k,
            measurement,
            information: in_frame(&information, m.pose),
            kind: EdgeKind::Loop,
            huber: Some(3.0),
        });
        // A closure that agrees with the graph already is kept without re-optimising: it is
        // part of the next optimisation (most closures on a revisit are such).
        let agrees = {
            let off = measurement.between(&from.between(&here));
            off.x.hypot(off.y) < 0.02 && normalize_angle(off.yaw).abs() < 0.005
        };
        let report = if agrees && self.pending_loops < 10 {
            self.pending_loops += 1;
            OptimizeReport::default()
        } else {
            self.pending_loops = 0;
            self.graph.optimize(15)
        };
        // Verified only if the optimised graph agrees with the closure.
        let e = self.graph.nodes[candidate].between(&self.graph.nodes[k]);
        let off = measurement.between(&e);
        if off.x.hypot(off.y) > 0.1 || normalize_angle(off.yaw).abs() > 0.05 {
            self.graph.edges.remove(edge);
            self.graph.nodes = saved;
            self.stats.loops_rejected += 1;
            return None;
        }
        let correction_m = (m.pose.x - here.x).hypot(m.pose.y - here.y);
        let isotropy = isotropy(&m.information);
        self.loops.push(LoopClosure { from: candidate, to: k, score: m.score, measurement, isotropy, correction_m });
        self.last_loop = Some(k);
        (report.iterations > 0).then_some(report)
    }

    /// The occupancy grid of every keyframe at its current pose, over the configured bounds or
    /// those the keyframes reach.
    pub fn map(&self, model: LogOddsModel) -> OccupancyGrid {
        self.log_odds(model).to_grid()
    }

    /// The log-odds grid behind [`map`](Self::map).
    pub fn log_odds(&self, model: LogOddsModel) -> LogOddsGrid {
        let d = self.cfg.delta;
        let [x0, y0, x1, y1] = self.cfg.bounds.unwrap_or_else(|| {
            let (mut b, reach) = ([f64::MAX, f64::MAX, f64::MIN, f64::MIN], self.cfg.max_urange);
            for (k, p) in self.graph.nodes.iter().enumerate() {
                let r =
                    self.keyframes[k].scan.beams.iter().map(|b| f64::from(b.range_m)).fold(0.0, f64::max).min(reach);
                b = [b[0].min(p.x - r), b[1].min(p.y - r), b[2].max(p.x + r), b[3].max(p.y + r)];
            }
            if self.graph.nodes.is_empty() {
                b = [-1.0, -1.0, 1.0, 1.0];
            }
            b
        });
        let (ox, oy) = ((x0 / d).floor() * d, (y0 / d).floor() * d);
        let (w, h) = (((x1 - ox) / d).ceil() as u32 + 1, ((y1 - oy) / d).ceil() as u32 + 1);
        let mut g = LogOddsGrid::new(w, h, d as f32, (ox, oy), model);
        for (k, p) in self.graph.nodes.iter().enumerate() {
            g.integrate(p.compose(&self.laser), &self.keyframes[k].scan.beams);
        }
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mapping::testing::room_laser;

    #[test]
    fn bad_input_is_refused_with_a_typed_error_and_mapping_goes_on() {
        let mut slam = Slam::new(SlamConfig::default()).unwrap();
        let good = room_laser(Pose2::default());
        assert!(matches!(slam.add_scan(0.0, Pose2::default(), &good), Ok(Update::Keyframe { index: 0, .. })));
        let mut nan = good.clone();
        nan.ranges.iter_mut().for_each(|r| *r = f32::NAN);
        let moved = Pose2::new(0.3, 0.0, 0.0);
        assert!(matches!(slam.add_scan(0.1, moved, &nan), Err(MappingError::TooFewReturns { valid: 0, .. })));
        let mut short = good.clone();
        short.ranges.truncate(90);
        assert_eq!(slam.add_scan(0.2, moved, &short), Err(MappingError::BeamCountChanged { expected: 181, got: 90 }));
        assert!(matches!(
            slam.add_scan(0.3, Pose2::new(f64::NAN, 0.0, 0.0), &good),
            Err(MappingError::NonFiniteOdometry { .. })
        ));
        // a scan with some NaN beams among good ones is used
        let mut some = room_laser(moved);
        some.ranges[10] = f32::NAN;
        assert!(matches!(slam.add_scan(0.4, moved, &some), Ok(Update::Keyframe { index: 1, matched: true, .. })));
        assert_eq!(slam.stats().refused, 3);
        assert_eq!(slam.keyframes().len(), 2);
    }

    #[test]
    fn a_bad_parameter_is_named() {
        let cfg = SlamConfig { delta: -0.05, ..Default::default() };
        assert!(matches!(Slam::new(cfg), Err(MappingError::Config { key: "delta", .. })));
        let cfg = SlamConfig { bounds: Some([1.0, 0.0, 0.0, 1.0]), ..Default::default() };
        assert!(matches!(Slam::new(cfg), Err(MappingError::Config { key: "xmin", .. })));
    }

    /// Where the drive across the room starts (it passes below the pillar, inside the walls).
    const START: Pose2 = Pose2::new(-2.0, -1.2, 0.0);

    /// Driving across the room with odometry that under-reads distance by 5 % and over-reads turns
    /// by 10 % (the mapper told its odometry is that poor: it weighs the prediction by it): the
    /// matched poses stay within 3 cm of the truth, the odometry's drift is several times that.
    #[test]
    fn matching_corrects_odometry_drift() {
        let cfg = SlamConfig { odom_sigma_translation: 0.08, odom_sigma_rotation: 0.08, ..Default::default() };
        let mut slam = Slam::new(cfg).unwrap();
        let (mut truth, mut odom) = (START, START);
        for k in 0..40 {
            slam.add_scan(k as f64 * 0.1, odom, &room_laser(truth)).unwrap();
            let step = Pose2::new(0.1, 0.0, if k % 10 < 5 { 0.04 } else { -0.03 });
            truth = truth.compose(&step);
            odom = odom.compose(&Pose2::new(step.x * 0.95, 0.003, step.yaw * 1.1));
        }
        let last = *slam.poses().last().unwrap();
        let kf = slam.keyframes().last().unwrap();
        let odom_err = {
            let p = kf.odom;
            let t = truth_at(kf.stamp);
            (p.x - t.x).hypot(p.y - t.y)
        };
        let t = truth_at(kf.stamp);
        let err = (last.x - t.x).hypot(last.y - t.y);
        assert!(err < 0.03, "SLAM error {err}");
        assert!(odom_err > 3.0 * err.max(0.01), "odometry error {odom_err}");
        assert_eq!(slam.stats().match_failures, 0);
        // the map has free space and walls
        let map = slam.map(LogOddsModel::default());
        let c = map.counts();
        assert!(c.free > 1000 && c.occupied > 100, "{c:?}");

        fn truth_at(stamp: f64) -> Pose2 {
            let mut truth = START;
            for k in 0..(stamp / 0.1).round() as usize {
                truth = truth.compose(&Pose2::new(0.1, 0.0, if k % 10 < 5 { 0.04 } else { -0.03 }));
            }
            truth
        }
    }
}
