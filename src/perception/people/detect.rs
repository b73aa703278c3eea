//! One scan to person detections: returns in the tracking frame, cut into clusters where
//! consecutive returns jump apart (or a beam has no return), each cluster classified by its width
//! and its bulge toward the sensor — a leg (paired with a neighbour when close), a torso-sized
//! arc, or nothing (walls and box sides are flat or too wide, a box's corner is two straight runs). Returns on the static map
//! (the caller's predicate) are dropped first.

use super::PeopleTrackerConfig;
use crate::geometry::{LaserScan, Point2, Pose2};

/// Consecutive returns of one object.
#[derive(Debug, Clone, PartialEq)]
pub struct Cluster {
    /// Index of the first beam.
    pub first_beam: usize,
    /// The returns, tracking frame, in beam order.
    pub points: Vec<Point2>,
}

impl Cluster {
    /// Distance between the first and the last return, metres.
    pub fn width(&self) -> f64 {
        match (self.points.first(), self.points.last()) {
            (Some(a), Some(b)) => (b.x - a.x).hypot(b.y - a.y),
            _ => 0.0,
        }
    }

    /// How far the returns bulge from the chord toward `sensor`, metres (negative: away).
    pub fn bulge(&self, sensor: Point2) -> f64 {
        let (Some(a), Some(b)) = (self.points.first(), self.points.last()) else { return 0.0 };
        let (cx, cy) = (b.x - a.x, b.y - a.y);
        let len = cx.hypot(cy);
        if len < 1e-9 {
            return 0.0;
        }
        // Unit normal of the chord pointing toward the sensor.
        let (mut nx, mut ny) = (-cy / len, cx / len);
        if nx * (sensor.x - a.x) + ny * (sensor.y - a.y) < 0.0 {
            (nx, ny) = (-nx, -ny);
        }
        self.points.iter().map(|p| nx * (p.x - a.x) + ny * (p.y - a.y)).fold(f64::NEG_INFINITY, f64::max)
    }

    /// Whether the returns are two straight runs meeting at a corner (a box seen edge-on): some
    /// split into two runs of at least three returns each leaves each run's RMS distance from its
    /// own chord within `tol` metres (RMS, so range noise alone does not break a straight run).
    pub fn is_corner(&self, tol: f64) -> bool {
        let n = self.points.len();
        let straight = |run: &[Point2]| {
            let (p, q) = (run[0], run[run.len() - 1]);
            let sq: f64 = run.iter().map(|r| chord_distance(p, q, *r).powi(2)).sum();
            (sq / run.len() as f64).sqrt() <= tol
        };
        n >= 5 && (2..n - 2).any(|k| straight(&self.points[..=k]) && straight(&self.points[k..]))
    }
}

/// Distance of `p` from the line through `a` and `b`.
fn chord_distance(a: Point2, b: Point2, p: Point2) -> f64 {
    let (cx, cy) = (b.x - a.x, b.y - a.y);
    let len = cx.hypot(cy);
    if len < 1e-9 {
        return (p.x - a.x).hypot(p.y - a.y);
    }
    ((p.x - a.x) * cy - (p.y - a.y) * cx).abs() / len
}

/// What a detection was made from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DetectionKind {
    /// Two legs close together.
    LegPair,
    /// One leg, its pair hidden or merged.
    Leg,
    /// One arc of a person's body.
    Torso,
    /// Given by another source (a camera, an external tracker).
    External,
}

/// A person's centre as one source saw it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Centre, tracking frame, metres.
    pub position: Point2,
    /// Standard deviation of the position, metres.
    pub sigma_m: f64,
    /// What it was made from.
    pub kind: DetectionKind,
}

/// The scan's returns as clusters, in the tracking frame of `sensor`.
pub fn segment_scan(scan: &LaserScan, sensor: Pose2, cfg: &PeopleTrackerConfig) -> Vec<Cluster> {
    let mut out: Vec<Cluster> = Vec::new();
    let mut current: Option<Cluster> = None;
    let inc = f64::from(scan.angle_increment);
    let max_r = cfg.max_range_m.min(f64::from(scan.range_max));
    for (i, &r) in scan.ranges.iter().enumerate() {
        let r = f64::from(r);
        let valid = r.is_finite() && r >= f64::from(scan.range_min) && r < max_r;
        if !valid {
            out.extend(current.take().filter(|c| c.points.len() >= cfg.min_points));
            continue;
        }
        let a = f64::from(scan.angle_min) + inc * i as f64;
        let p = sensor.transform_point(Point2::new(r * a.cos(), r * a.sin()));
        let jump = cfg.cluster_jump_m.max(2.5 * r * inc.abs());
        match &mut current {
            Some(c) if c.points.last().is_some_and(|q| (q.x - p.x).hypot(q.y - p.y) <= jump) => c.points.push(p),
            _ => {
                out.extend(current.take().filter(|c| c.points.len() >= cfg.min_points));
                current = Some(Cluster { first_beam: i, points: vec![p] });
            }
        }
    }
    out.extend(current.filter(|c| c.points.len() >= cfg.min_points));
    out
}

/// Centre of a disc of `radius` whose visible arc spans `c`: behind the chord's midpoint, away
/// from the sensor, by the disc's depth behind that chord.
fn disc_centre(c: &Cluster, sensor: Point2, radius: f64) -> Point2 {
    let (a, b) = (c.points[0], c.points[c.points.len() - 1]);
    let m = Point2::new((a.x + b.x) / 2.0, (a.y + b.y) / 2.0);
    let half = c.width() / 2.0;
    let r = radius.max(half);
    let back = (r * r - half * half).sqrt();
    let (dx, dy) = (m.x - sensor.x, m.y - sensor.y);
    let d = dx.hypot(dy).max(1e-9);
    Point2::new(m.x + back * dx / d, m.y + back * dy / d)
}

/// Person detections in one scan. `is_static(p)` says whether a point lies on the static map;
/// such returns are dropped from their clusters (what is left of a cluster is split there).
pub fn detect_people(
    scan: &LaserScan,
    sensor: Pose2,
    cfg: &PeopleTrackerConfig,
    is_static: &dyn Fn(Point2) -> bool,
) -> Vec<Detection> {
    let origin = Point2::new(sensor.x, sensor.y);
    let sigma = cfg.detection_sigma_m;
    let mut legs: Vec<Point2> = Vec::new();
    let mut out = Vec::new();
    // Returns on the static map are taken out first, so a person standing in a doorway is not
    // lost in one cluster with the door's frame.
    let clusters = segment_scan(scan, sensor, cfg).into_iter().flat_map(|c| {
        let mut runs: Vec<Cluster> = Vec::new();
        let mut run: Vec<Point2> = Vec::new();
        for p in c.points.into_iter().chain(std::iter::once(Point2::new(f64::NAN, f64::NAN))) {
            if p.x.is_finite() && !is_static(p) {
                run.push(p);
            } else if !run.is_empty() {
                let points = std::mem::take(&mut run);
                if points.len() >= cfg.min_points {
                    runs.push(Cluster { first_beam: c.first_beam, points });
                }
            }
        }
        runs
    });
    for c in clusters {
        let (w, bulge) = (c.width(), c.bulge(origin));
        if bulge < cfg.min_bulge * w - 0.01 {
            continue;
        }
        if (cfg.leg_min_width_m..cfg.leg_max_width_m).contains(&w) {
            legs.push(disc_centre(&c, origin, 0.06));
        } else if (cfg.leg_max_width_m..=cfg.torso_max_width_m).contains(&w) && !c.is_corner(cfg.corner_tolerance_m) {
            let position = disc_centre(&c, origin, cfg.person_radius_m);
            out.push(Detection { position, sigma_m: sigma, kind: DetectionKind::Torso });
        }
    }
    // Pair each leg with its nearest unpaired neighbour within reach.
    let mut used = vec![false; legs.len()];
    for i in 0..legs.len() {
        if used[i] {
            continue;
        }
        let best = (i + 1..legs.len())
            .filter(|&j| !used[j])
            .map(|j| (j, (legs[j].x - legs[i].x).hypot(legs[j].y - legs[i].y)))
            .filter(|&(_, d)| d <= cfg.leg_pair_distance_m)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        used[i] = true;
        let det = match best {
            Some((j, _)) => {
                used[j] = true;
                let p = Point2::new((legs[i].x + legs[j].x) / 2.0, (legs[i].y + legs[j].y) / 2.0);
                Detection { position: p, sigma_m: sigma, kind: DetectionKind::LegPair }
            }
            None if cfg.single_legs => Detection { position: legs[i], sigma_m: 2.0 * sigma, kind: DetectionKind::Leg },
            None => continue,
        };
        out.push(det);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scan from the origin facing +x of discs (centre, radius) and a wall at x = `wall`.
    pub(crate) fn scan_of(discs: &[(Point2, f64)], wall: f64) -> LaserScan {
        let n = 361;
        let (amin, inc) = (-std::f64::consts::FRAC_PI_2, std::f64::consts::PI / (n - 1) as f64);
        let ranges = (0..n)
            .map(|i| {
                let a = amin + inc * i as f64;
                let (c, s) = (a.cos(), a.sin());
                let mut r = if c > 1e-6 { wall / c } else { f64::INFINITY };
                for (p, rad) in discs {
                    let t = p.x * c + p.y * s;
                    let d2 = p.x * p.x + p.y * p.y - t * t;
                    if t > 0.0 && d2 <= rad * rad {
                        r = r.min(t - (rad * rad - d2).sqrt());
                    }
                }
                if r < 8.0 {
                    r as f32
                } else {
                    f32::INFINITY
                }
            })
            .collect();
        LaserScan { angle_min: amin as f32, angle_increment: inc as f32, range_min: 0.05, range_max: 8.0, ranges }
    }

    #[test]
    fn clusters_split_at_jumps_and_gaps() {
        let s = scan_of(&[(Point2::new(2.0, 0.0), 0.25), (Point2::new(2.0, 1.0), 0.25)], 6.0);
        let cfg = PeopleTrackerConfig::default();
        let c = segment_scan(&s, Pose2::default(), &cfg);
        // Two discs in front of a wall: wall, disc, wall, disc, wall.
        assert_eq!(c.len(), 5, "{:?}", c.iter().map(Cluster::width).collect::<Vec<_>>());
        let mut nan = s.clone();
        nan.ranges[180] = f32::NAN; // a hole in the middle of the first disc
        assert_eq!(segment_scan(&nan, Pose2::default(), &cfg).len(), 6);
    }

    #[test]
    fn a_disc_is_a_torso_near_its_centre_and_a_wall_is_nothing() {
        let truth = Point2::new(2.0, 0.5);
        let s = scan_of(&[(truth, 0.25)], 6.0);
        let d = detect_people(&s, Pose2::default(), &PeopleTrackerConfig::default(), &|_| false);
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(d[0].kind, DetectionKind::Torso);
        assert!((d[0].position.x - truth.x).hypot(d[0].position.y - truth.y) < 0.05, "{:?}", d[0]);
        // The wall alone (the right half of the scan is a wall 6 m away, too wide for anyone).
        assert!(detect_people(&scan_of(&[], 6.0), Pose2::default(), &Default::default(), &|_| false).is_empty());
    }

    #[test]
    fn two_legs_make_one_person_and_the_static_map_is_dropped() {
        let legs = [(Point2::new(2.0, 0.15), 0.06), (Point2::new(2.1, -0.15), 0.06)];
        let s = scan_of(&legs, 7.0);
        let cfg = PeopleTrackerConfig::default();
        let d = detect_people(&s, Pose2::default(), &cfg, &|_| false);
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(d[0].kind, DetectionKind::LegPair);
        assert!((d[0].position.x - 2.05).abs() < 0.06 && d[0].position.y.abs() < 0.03, "{:?}", d[0]);
        assert!(detect_people(&s, Pose2::default(), &cfg, &|p| p.x < 3.0).is_empty());
        // One leg alone: a detection only when single legs are asked for.
        let one = scan_of(&legs[..1], 7.0);
        assert!(detect_people(&one, Pose2::default(), &cfg, &|_| false).is_empty());
        let single = PeopleTrackerConfig { single_legs: true, ..cfg };
        let d = detect_people(&one, Pose2::default(), &single, &|_| false);
        assert_eq!(d.iter().map(|d| d.kind).collect::<Vec<_>>(), [DetectionKind::Leg]);
    }

    #[test]
    fn a_box_corner_is_not_an_arc() {
        // Two sides of a box, 0.3 and 0.25 m, seen across its corner; and a quarter circle.
        let mut corner: Vec<Point2> =
            (0..=6).map(|i| Point2::new(2.0 + 0.05 * i as f64, 0.3 - 0.05 * i as f64)).collect();
        corner.extend((1..=5).map(|i| Point2::new(2.3 - 0.05 * i as f64, -0.05 * i as f64 * 0.8)));
        let c = Cluster { first_beam: 0, points: corner };
        assert!(c.is_corner(0.02));
        let arc: Vec<Point2> = (0..=10)
            .map(|i| {
                let a = std::f64::consts::PI * (0.5 + i as f64 / 10.0);
                Point2::new(2.25 + 0.25 * a.cos(), 0.25 * a.sin())
            })
            .collect();
        assert!(!Cluster { first_beam: 0, points: arc }.is_corner(0.02));
    }
}
