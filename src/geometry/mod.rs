//! Plane geometry shared by every module: poses, points, yaw/quaternion conversion, robot
//! footprints, polygons, the planar laser scan, a tracked person and the 1-D distance transform (REP 103 conventions: x forward, y left, yaw counter-clockwise, SI units).

mod footprint;

pub use footprint::{Footprint, FootprintError};

mod se2;
pub use se2::integrate_twist;

mod edt;
pub use edt::edt_1d;

mod polygon;
pub use polygon::point_in_polygon;

mod scan;
pub use scan::LaserScan;

mod person;
pub use person::PersonEstimate;

mod traversability;
pub use traversability::{TraversabilityCell, TraversabilityObservation};

/// A point in the plane, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Point2 {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
}

impl Point2 {
    /// A point from its coordinates.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }
}

/// A planar pose: position in metres and heading in radians.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Pose2 {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians, counter-clockwise from +x.
    pub yaw: f64,
}

impl Pose2 {
    /// A pose from its coordinates.
    pub const fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self { x, y, yaw }
    }

    /// `self ∘ other`: `other`, given in this pose's frame, expressed in the parent frame.
    pub fn compose(&self, other: &Pose2) -> Pose2 {
        let p = self.transform_point(Point2::new(other.x, other.y));
        Pose2::new(p.x, p.y, normalize_angle(self.yaw + other.yaw))
    }

    /// The inverse transform: the parent frame's pose seen from this pose.
    pub fn inverse(&self) -> Pose2 {
        let (s, c) = self.yaw.sin_cos();
        Pose2::new(-c * self.x - s * self.y, s * self.x - c * self.y, normalize_angle(-self.yaw))
    }

    /// `self⁻¹ ∘ other`: `other` seen from this pose.
    pub fn between(&self, other: &Pose2) -> Pose2 {
        self.inverse().compose(other)
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.yaw.is_finite()
    }

    /// Maps a point given in this pose's frame into the parent frame.
    pub fn transform_point(&self, p: Point2) -> Point2 {
        let (s, c) = self.yaw.sin_cos();
        Point2::new(self.x + c * p.x - s * p.y, self.y + s * p.x + c * p.y)
    }
}

/// A planar body twist: velocities in the robot frame (REP 103: x forward, y left).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Twist2 {
    /// Forward velocity, m/s.
    pub vx: f64,
    /// Leftward velocity, m/s.
    pub vy: f64,
    /// Yaw rate, rad/s (counter-clockwise).
    pub wz: f64,
}

impl Twist2 {
    /// A twist from its components.
    pub const fn new(vx: f64, vy: f64, wz: f64) -> Self {
        Self { vx, vy, wz }
    }

    /// Zero velocity.
    pub const ZERO: Twist2 = Twist2::new(0.0, 0.0, 0.0);

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.vx.is_finite() && self.vy.is_finite() && self.wz.is_finite()
    }

    /// Translational speed, m/s.
    pub fn speed(&self) -> f64 {
        (self.vx * self.vx + self.vy * self.vy).sqrt()
    }
}

/// The quaternion (x, y, z, w) of a rotation by `yaw` about z, as tf's `setRPY(0, 0, yaw)` gives it.
pub fn yaw_to_quaternion(yaw: f64) -> [f64; 4] {
    let (s, c) = (yaw * 0.5).sin_cos();
    [0.0, 0.0, s, c]
}

/// The yaw of a quaternion (x, y, z, w), as tf's `getRPY` returns it.
pub fn quaternion_to_yaw(q: [f64; 4]) -> f64 {
    let [x, y, z, w] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// Wraps an angle into (-π, π].
pub fn normalize_angle(a: f64) -> f64 {
    let mut r = a.rem_euclid(std::f64::consts::TAU);
    if r > std::f64::consts::PI {
        r -= std::f64::consts::TAU;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_round_trip() {
        for yaw in [-3.0, -1.0, 0.0, 0.5, 1.5, 3.1] {
            let q = yaw_to_quaternion(yaw);
            assert!((quaternion_to_yaw(q) - yaw).abs() < 1e-12);
        }
    }

    #[test]
    fn transform_rotates_then_translates() {
        let p = Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2).transform_point(Point2::new(1.0, 0.0));
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 3.0).abs() < 1e-12);
    }

    #[test]
    fn compose_and_between_are_inverse() {
        let a = Pose2::new(1.0, -2.0, 0.7);
        let b = Pose2::new(0.3, 0.4, -2.9);
        let c = a.between(&a.compose(&b));
        assert!((c.x - b.x).abs() < 1e-12 && (c.y - b.y).abs() < 1e-12 && (c.yaw - b.yaw).abs() < 1e-12);
        let i = a.compose(&a.inverse());
        assert!(i.x.abs() < 1e-12 && i.y.abs() < 1e-12 && i.yaw.abs() < 1e-12);
    }

    #[test]
    fn angles_wrap() {
        assert!((normalize_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((normalize_angle(-0.5) + 0.5).abs() < 1e-12);
    }
}
