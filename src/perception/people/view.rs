//! What the laser could see at one scan: whether a point lay in its field of view, in range and
//! in front of the first return on its beam. The tracker keeps hidden people longer than visible
//! ones it has lost.

use crate::geometry::{normalize_angle, LaserScan, Point2, Pose2};

/// Whether a point could have been seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Visibility {
    /// In view and nothing in front of it.
    Visible,
    /// A return closer than the point on its beam hides it.
    Occluded,
    /// Outside the scan's angles or range.
    OutOfView,
}

/// A scan and the sensor pose it was taken from (map frame).
#[derive(Debug, Clone, Copy)]
pub struct ScanView<'a> {
    /// The scan.
    pub scan: &'a LaserScan,
    /// The sensor's pose in the tracking frame.
    pub sensor: Pose2,
    /// Longest range looked at, metres.
    pub max_range_m: f64,
}

impl ScanView<'_> {
    /// Whether a disc of `radius` centred at `p` was visible in the scan.
    pub fn visibility(&self, p: Point2, radius: f64) -> Visibility {
        let (dx, dy) = (p.x - self.sensor.x, p.y - self.sensor.y);
        let d = dx.hypot(dy);
        let inc = f64::from(self.scan.angle_increment);
        let n = self.scan.ranges.len();
        if !d.is_finite() || d > self.max_range_m.min(f64::from(self.scan.range_max)) || n == 0 || inc.abs() < 1e-9 {
            return Visibility::OutOfView;
        }
        let a = normalize_angle(dy.atan2(dx) - self.sensor.yaw) - f64::from(self.scan.angle_min);
        let i = (a / inc).round();
        if !(0.0..n as f64).contains(&i) {
            return Visibility::OutOfView;
        }
        let i = i as usize;
        // The nearest return on the beam and its two neighbours.
        let lo = i.saturating_sub(1);
        let hi = (i + 1).min(n - 1);
        let nearest = self.scan.ranges[lo..=hi]
            .iter()
            .filter(|r| r.is_finite() && **r >= self.scan.range_min)
            .fold(f64::INFINITY, |m, &r| m.min(f64::from(r)));
        if nearest < d - radius - 0.15 {
            Visibility::Occluded
        } else {
            Visibility::Visible
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(ranges: Vec<f32>) -> LaserScan {
        let n = ranges.len();
        LaserScan { angle_min: -1.0, angle_increment: 2.0 / (n - 1) as f32, range_min: 0.05, range_max: 8.0, ranges }
    }

    #[test]
    fn tells_visible_occluded_and_out_of_view() {
        let mut r = vec![f32::INFINITY; 21];
        r[10] = 1.0; // straight ahead, 1 m
        let s = scan(r);
        let v = ScanView { scan: &s, sensor: Pose2::default(), max_range_m: 8.0 };
        assert_eq!(v.visibility(Point2::new(3.0, 0.0), 0.25), Visibility::Occluded);
        assert_eq!(v.visibility(Point2::new(1.2, 0.0), 0.25), Visibility::Visible);
        assert_eq!(v.visibility(Point2::new(2.0, 1.0), 0.25), Visibility::Visible);
        assert_eq!(v.visibility(Point2::new(-3.0, 0.0), 0.25), Visibility::OutOfView);
        assert_eq!(v.visibility(Point2::new(9.0, 0.0), 0.25), Visibility::OutOfView);
        assert_eq!(v.visibility(Point2::new(f64::NAN, 0.0), 0.25), Visibility::OutOfView);
    }
}
