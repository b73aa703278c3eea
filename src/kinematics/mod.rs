//! Wheeled-base kinematics: body twist ↔ wheel rim speeds for N-wheel omnidirectional bases (the
//! reference 3-wheel base of Yuan et al. §4.1, eq. 14–18) and differential drives; wheel speed and
//! acceleration limits applied by scaling (direction kept); odometry from wheel speeds.

mod diff;
mod limits;
mod omni;

pub use diff::DiffDrive;
pub use limits::{Saturation, WheelLimits};
pub use omni::Omni;

use crate::geometry::{integrate_twist, Pose2, Twist2};

/// Why a kinematic model was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// A dimension is not positive and finite.
    #[error("{what} must be > 0 and finite, got {value}")]
    BadDimension {
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The wheel layout cannot produce every body twist.
    #[error("wheel layout is singular (wheel angles {angles_deg:?} degrees)")]
    Singular {
        /// The drive directions given.
        angles_deg: Vec<f64>,
    },
    /// Wrong number of wheel speeds.
    #[error("expected {expected} wheel speeds, got {got}")]
    WheelCount {
        /// Wheels of the model.
        expected: usize,
        /// Speeds given.
        got: usize,
    },
    /// A speed is NaN or infinite.
    #[error("speed {0} is not finite")]
    NotFinite(f64),
}

/// A base that maps body twists to wheel rim speeds (m/s) and back.
pub trait Kinematics: Send + Sync {
    /// Number of driven wheels.
    fn wheel_count(&self) -> usize;
    /// Rim speeds (m/s) for a body twist.
    fn inverse(&self, t: Twist2) -> Vec<f64>;
    /// The body twist wheel rim speeds produce (least squares if over-determined).
    fn forward(&self, wheels: &[f64]) -> Result<Twist2, KinematicsError>;
    /// Whether the base can move sideways.
    fn holonomic(&self) -> bool;
    /// Rim speed per unit of each twist component: wheel i's speed is `row_i · (vx, vy, ω)`.
    fn matrix(&self) -> Vec<[f64; 3]>;
    /// The largest |rim speed| a twist needs (no allocation; used in sampling loops).
    fn peak_speed(&self, t: Twist2) -> f64;
}

/// Integrates odometry: the pose after `dt` seconds at the twist the wheel speeds produce.
pub fn integrate_wheels(k: &dyn Kinematics, pose: Pose2, wheels: &[f64], dt: f64) -> Result<Pose2, KinematicsError> {
    Ok(integrate_twist(pose, k.forward(wheels)?, dt))
}
