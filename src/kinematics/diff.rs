//! Differential drive: left and right wheel rim speeds `v ∓ ω · track/2`; no sideways motion.

use super::{Kinematics, KinematicsError};
use crate::geometry::Twist2;

/// A two-wheel differential base.
#[derive(Debug, Clone, PartialEq)]
pub struct DiffDrive {
    track: f64,
    wheel_radius: f64,
    /// Rows (1, 0, ∓track/2) of the inverse-kinematics matrix.
    rows: [[f64; 3]; 2],
}

impl DiffDrive {
    /// A base with the wheels `track` metres apart, of `wheel_radius` metres.
    pub fn new(track: f64, wheel_radius: f64) -> Result<Self, KinematicsError> {
        for (what, v) in [("track", track), ("wheel_radius", wheel_radius)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(KinematicsError::BadDimension { what, value: v });
            }
        }
        let h = track / 2.0;
        Ok(Self { track, wheel_radius, rows: [[1.0, 0.0, -h], [1.0, 0.0, h]] })
    }

    /// Rim speed (m/s) to wheel angular speed (rad/s).
    pub fn to_rad_per_s(&self, rim: f64) -> f64 {
        rim / self.wheel_radius
    }
}

impl Kinematics for DiffDrive {
    fn matrix(&self) -> &[[f64; 3]] {
        &self.rows
    }

    /// In closed form: the mean of the rim speeds, and their difference over the track.
    fn forward(&self, wheels: &[f64]) -> Result<Twist2, KinematicsError> {
        let [l, r] = wheels else { return Err(KinematicsError::WheelCount { expected: 2, got: wheels.len() }) };
        if let Some(&v) = wheels.iter().find(|v| !v.is_finite()) {
            return Err(KinematicsError::NotFinite(v));
        }
        Ok(Twist2::new((l + r) / 2.0, 0.0, (r - l) / self.track))
    }
}
