//! The people tracker's and layer's time per scan against a brute-force baseline on the same
//! recorded scans: the baseline clusters by comparing every pair of returns (single linkage) and
//! evaluates every person's cost at every cell of the 6 × 6 m local window (the same costs as the
//! layer's bounded update, tested in `costmap::people`), with the same tracker in between.

use super::median_ms;
use crate::costmap::config::PeopleLayerConfig;
use crate::costmap::{person_cost, write_people, Costmap, GridGeometry};
use crate::geometry::{LaserScan, PersonEstimate, Point2, Pose2};
use crate::map::OccupancyGrid;
use crate::perception::people::{Detection, DetectionKind, PeopleTracker, PeopleTrackerConfig};
use crate::sim::{near_occupied, PeopleTracking};

/// Time per scan of the tracker + layer and of the baseline, on the same scans.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct PeopleTimingRow {
    /// The world's name.
    pub world: String,
    /// Scans timed.
    pub scans: usize,
    /// Mean tracked people per scan.
    pub mean_people: f64,
    /// ferrobase: detection + tracking + people layer, ms per scan (median of the repetitions).
    pub ms_per_scan: f64,
    /// The brute-force baseline, ms per scan.
    pub baseline_ms_per_scan: f64,
    /// baseline / ferrobase.
    pub speedup: f64,
}

fn local_window(pose: Pose2) -> Costmap {
    let geo =
        GridGeometry { size_x: 120, size_y: 120, resolution: 0.05, origin_x: pose.x - 3.0, origin_y: pose.y - 3.0 };
    Costmap::new(geo, 0).expect("a fixed, valid geometry")
}

/// Every pair of returns compared: clusters are the connected components of "closer than the jump".
fn brute_detections(scan: &LaserScan, sensor: Pose2, cfg: &PeopleTrackerConfig, map: &OccupancyGrid) -> Vec<Detection> {
    let inc = f64::from(scan.angle_increment);
    let pts: Vec<(Point2, f64)> = scan
        .ranges
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_finite() && **r >= scan.range_min && f64::from(**r) < cfg.max_range_m)
        .map(|(i, &r)| {
            let (r, a) = (f64::from(r), f64::from(scan.angle_min) + inc * i as f64);
            (sensor.transform_point(Point2::new(r * a.cos(), r * a.sin())), r)
        })
        .collect();
    let mut label: Vec<usize> = (0..pts.len()).collect();
    fn root(l: &mut [usize], mut i: usize) -> usize {
        while l[i] != i {
            l[i] = l[l[i]];
            i = l[i];
        }
        i
    }
    for i in 0..pts.len() {
        for j in i + 1..pts.len() {
            let jump = cfg.cluster_jump_m.max(2.5 * pts[i].1.min(pts[j].1) * inc.abs());
            if (pts[i].0.x - pts[j].0.x).hypot(pts[i].0.y - pts[j].0.y) <= jump {
                let (a, b) = (root(&mut label, i), root(&mut label, j));
                label[a] = b;
            }
        }
    }
    let mut groups: std::collections::BTreeMap<usize, Vec<Point2>> = Default::default();
    for (i, (p, _)) in pts.iter().enumerate() {
        let r = root(&mut label, i);
        groups.entry(r).or_default().push(*p);
    }
    groups
        .values()
        .filter(|g| {
            g.len() >= cfg.min_points && g.iter().filter(|p| near_occupied(map, **p, 0.1)).count() * 2 <= g.len()
        })
        .filter_map(|g| {
            let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
            for p in g {
                (x0, y0, x1, y1) = (x0.min(p.x), y0.min(p.y), x1.max(p.x), y1.max(p.y));
            }
            let w = (x1 - x0).hypot(y1 - y0);
            let c = Point2::new((x0 + x1) / 2.0, (y0 + y1) / 2.0);
            (w <= cfg.torso_max_width_m).then_some(Detection {
                position: c,
                sigma_m: cfg.detection_sigma_m,
                kind: DetectionKind::Torso,
            })
        })
        .collect()
}

/// Every person at every cell of the window.
fn brute_layer(cfg: &PeopleLayerConfig, people: &[PersonEstimate], grid: &mut Costmap) {
    for my in 0..grid.size_y() {
        for mx in 0..grid.size_x() {
            let (wx, wy) = grid.map_to_world(mx, my);
            let q = Point2::new(wx, wy);
            let mut best = grid.data()[grid.index(mx, my)];
            for p in people {
                let c = if (wx - p.position.x).hypot(wy - p.position.y) <= p.radius {
                    254
                } else {
                    let v = person_cost(cfg, p, q);
                    if v < cfg.cutoff {
                        continue;
                    }
                    v as u8
                };
                best = best.max(c);
            }
            let i = grid.index(mx, my);
            grid.data_mut()[i] = best;
        }
    }
}

/// Times both over `scans` (scan, sensor pose, stamp), `reps` times each; medians of the totals.
pub fn time_people(scans: &[(LaserScan, Pose2, f64)], map: &OccupancyGrid, reps: usize) -> PeopleTimingRow {
    let layer = PeopleLayerConfig::default();
    let tcfg = PeopleTrackerConfig::default();
    let mut people_seen = 0usize;
    let ours = median_ms(reps, || {
        let mut t = PeopleTracking::new(tcfg.clone(), map.clone()).expect("default settings are valid");
        people_seen = 0;
        for (scan, pose, stamp) in scans {
            let people = t.observe(scan, *pose, *stamp);
            people_seen += people.len();
            let mut grid = local_window(*pose);
            let w = grid.full_window();
            write_people(&layer, people, &mut grid, w, Point2::new(pose.x, pose.y), 0.25);
            std::hint::black_box(&grid);
        }
    });
    let brute = median_ms(reps, || {
        let mut t = PeopleTracker::new(tcfg.clone()).expect("default settings are valid");
        for (scan, pose, stamp) in scans {
            let dets = brute_detections(scan, *pose, &tcfg, map);
            let _ = t.update(*stamp, &dets, None);
            let mut grid = local_window(*pose);
            brute_layer(&layer, &t.people(), &mut grid);
            std::hint::black_box(&grid);
        }
    });
    let n = scans.len().max(1) as f64;
    PeopleTimingRow {
        world: String::new(),
        scans: scans.len(),
        mean_people: people_seen as f64 / n,
        ms_per_scan: ours / n,
        baseline_ms_per_scan: brute / n,
        speedup: if ours > 0.0 { brute / ours } else { 0.0 },
    }
}
