//! Returns of moving things, found against the local map before a keyframe is matched or mapped:
//! a return whose cell the recent keyframes have seen through again and again, with nothing
//! occupied near it, is something that was not there before — a person walking, a door swinging —
//! and is neither matched nor written into the map (its beam still clears up to it). New ground
//! (cells never seen) and anything the local map already holds keep their returns. This is the
//! consistency test Cartographer's and slam_toolbox's users expect from a mapper among people; it
//! uses nothing but the scans.

use super::beams::{Beam, ScanBeams, MIN_RETURNS};
use super::occupancy::{LogOddsGrid, LogOddsModel};
use crate::geometry::{Point2, Pose2};

/// When a return counts as a moving thing's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicFilter {
    /// The return's cell must have log-odds at or below this in the local map: seen through,
    /// net of hits, this many times the miss increment (default: −1.2, three net passes).
    pub free_logodds: f32,
    /// …and no cell within this many metres may have positive log-odds (default: 0.15, the
    /// prediction's error and a wall's cell together).
    pub clearance_m: f64,
}

impl Default for DynamicFilter {
    fn default() -> Self {
        Self { free_logodds: -1.2, clearance_m: 0.15 }
    }
}

/// The local map of `scans` (laser pose in the map frame, beams) over `reach` metres around `centre`.
pub fn local_map<'a>(
    scans: impl IntoIterator<Item = (Pose2, &'a [Beam])>,
    centre: Point2,
    reach: f64,
    resolution: f64,
) -> LogOddsGrid {
    let cells = (2.0 * reach / resolution).ceil() as u32 + 1;
    let origin = (centre.x - reach, centre.y - reach);
    let mut g = LogOddsGrid::new(cells, cells, resolution as f32, origin, LogOddsModel::default());
    for (pose, beams) in scans {
        g.integrate(pose, beams);
    }
    g
}

impl DynamicFilter {
    /// Which of `beams` (taken from the laser at `laser` in the map frame) are returns of moving
    /// things against `local`.
    pub fn moving(&self, local: &LogOddsGrid, laser: Pose2, beams: &[Beam]) -> Vec<bool> {
        let info = local.info();
        let res = f64::from(info.resolution);
        let reach = (self.clearance_m / res).round() as i64;
        let value = |x: i64, y: i64| -> Option<f32> {
            if x < 0 || y < 0 {
                return None;
            }
            local.logodds(u32::try_from(x).ok()?, u32::try_from(y).ok()?)
        };
        beams
            .iter()
            .map(|b| {
                if !b.hit {
                    return false;
                }
                let a = laser.yaw + f64::from(b.angle_rad);
                let r = f64::from(b.range_m);
                let (x, y) = (laser.x + r * a.cos(), laser.y + r * a.sin());
                let cx = ((x - info.origin.x) / res).floor() as i64;
                let cy = ((y - info.origin.y) / res).floor() as i64;
                if !value(cx, cy).is_some_and(|l| l <= self.free_logodds) {
                    return false;
                }
                !(-reach..=reach).any(|dy| (-reach..=reach).any(|dx| value(cx + dx, cy + dy).is_some_and(|l| l > 0.0)))
            })
            .collect()
    }
}

/// Turns the `moving` returns of `scan` into beams that only clear, and drops their points; does
/// nothing (returns 0) when fewer than [`MIN_RETURNS`] returns would be left. Returns how many
/// were dropped.
pub fn drop_moving(scan: &mut ScanBeams, moving: &[bool]) -> usize {
    let n = moving.iter().filter(|&&m| m).count();
    if n == 0 || scan.points.len() < n + MIN_RETURNS {
        return 0;
    }
    let mut hit = 0;
    let mut keep = Vec::with_capacity(scan.points.len() - n);
    for (b, &m) in scan.beams.iter_mut().zip(moving) {
        if !b.hit {
            continue;
        }
        if m {
            b.hit = false;
        } else {
            keep.push(scan.points[hit]);
        }
        hit += 1;
    }
    scan.points = keep;
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wall 3 m ahead seen ten times; then someone steps in at 1.5 m: that return is moving, the
    /// wall's are not, nor is a return on ground never seen.
    #[test]
    fn a_return_in_seen_free_space_is_moving_a_wall_or_new_ground_is_not() {
        let fan: Vec<Beam> = (-10..=10).map(|i| Beam { angle_rad: i as f32 * 0.02, range_m: 3.0, hit: true }).collect();
        let at = Pose2::default();
        let local = local_map((0..10).map(|_| (at, fan.as_slice())), Point2::new(0.0, 0.0), 5.0, 0.05);
        let mut now = fan.clone();
        now[10].range_m = 1.5; // a person straight ahead
        now.push(Beam { angle_rad: 1.5, range_m: 2.0, hit: true }); // to the left, never seen
        let moving = DynamicFilter::default().moving(&local, at, &now);
        assert!(moving[10]);
        assert_eq!(moving.iter().filter(|&&m| m).count(), 1, "{moving:?}");
        // the same person next to the wall is kept (it could be the wall)
        now[10].range_m = 2.9;
        assert!(!DynamicFilter::default().moving(&local, at, &now)[10]);
    }

    #[test]
    fn dropped_returns_clear_only_and_leave_the_matching_points() {
        let beams: Vec<Beam> =
            (0..11).map(|i| Beam { angle_rad: i as f32 * 0.1, range_m: 1.0 + i as f32, hit: i != 3 }).collect();
        let points = beams.iter().filter(|b| b.hit).map(|b| Point2::new(f64::from(b.range_m), 0.0)).collect();
        let mut scan = ScanBeams { beams, points, nan: 0 };
        let mut moving = vec![false; 11];
        moving[5] = true;
        assert_eq!(drop_moving(&mut scan.clone(), &moving), 0, "9 returns would be left: too few to drop");
        scan.beams.push(Beam { angle_rad: 1.1, range_m: 20.0, hit: true });
        scan.points.push(Point2::new(20.0, 0.0));
        moving.push(false);
        assert_eq!(drop_moving(&mut scan, &moving), 1);
        assert!(!scan.beams[5].hit && scan.beams[5].range_m == 6.0);
        assert_eq!(scan.points.len(), 10);
        assert!(scan.points.iter().all(|p| p.x != 6.0));
    }
}
