//! Synthetic scans for the unit tests: a 6 × 4 m room with a pillar, seen by a 270° laser.

use crate::geometry::{LaserScan, Point2, Pose2};

const WALLS: [((f64, f64), (f64, f64)); 8] = [
    ((-3.0, -2.0), (3.0, -2.0)),
    ((3.0, -2.0), (3.0, 2.0)),
    ((3.0, 2.0), (-3.0, 2.0)),
    ((-3.0, 2.0), (-3.0, -2.0)),
    ((1.0, 0.5), (1.4, 0.5)),
    ((1.4, 0.5), (1.4, 0.9)),
    ((1.4, 0.9), (1.0, 0.9)),
    ((1.0, 0.9), (1.0, 0.5)),
];

/// Ranges of 181 beams over ±2.356 rad from `pose` (infinite where nothing is within 8 m).
pub(crate) fn room_laser(pose: Pose2) -> LaserScan {
    let ranges = (0..181)
        .map(|i| {
            let a = pose.yaw - 2.356 + 4.712 * i as f64 / 180.0;
            let (dx, dy) = (a.cos(), a.sin());
            let mut best = f64::INFINITY;
            for ((px, py), (qx, qy)) in WALLS {
                let (ex, ey) = (qx - px, qy - py);
                let den = dx * ey - dy * ex;
                if den.abs() < 1e-12 {
                    continue;
                }
                let (wx, wy) = (px - pose.x, py - pose.y);
                let t = (wx * ey - wy * ex) / den;
                let u = (wx * dy - wy * dx) / den;
                if t > 0.0 && (0.0..=1.0).contains(&u) {
                    best = best.min(t);
                }
            }
            if best < 8.0 {
                best as f32
            } else {
                f32::INFINITY
            }
        })
        .collect();
    LaserScan { angle_min: -2.356, angle_increment: (4.712 / 180.0) as f32, range_min: 0.05, range_max: 8.0, ranges }
}

/// The hits of [`room_laser`] in the robot frame.
pub(crate) fn room_scan(pose: Pose2) -> Vec<Point2> {
    let s = room_laser(pose);
    s.ranges
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_finite())
        .map(|(i, &r)| {
            let a = f64::from(s.angle_min + s.angle_increment * i as f32);
            Point2::new(f64::from(r) * a.cos(), f64::from(r) * a.sin())
        })
        .collect()
}
