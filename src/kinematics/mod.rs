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

/// A base that maps body twists to wheel rim speeds (m/s) and back. Only the inverse-kinematics
/// matrix is required; everything else follows from it (an implementation may override a method
/// with an exact or faster form of the same map).
pub trait Kinematics: Send + Sync {
    /// Rim speed per unit of each twist component: wheel i's speed is `row_i · (vx, vy, ω)`.
    fn matrix(&self) -> &[[f64; 3]];

    /// Number of driven wheels.
    fn wheel_count(&self) -> usize {
        self.matrix().len()
    }

    /// Rim speeds (m/s) for a body twist (a component the base cannot produce is ignored).
    fn inverse(&self, t: Twist2) -> Vec<f64> {
        self.matrix().iter().map(|r| r[0] * t.vx + r[1] * t.vy + r[2] * t.wz).collect()
    }

    /// The largest |rim speed| a twist needs (no allocation; used in sampling loops).
    fn peak_speed(&self, t: Twist2) -> f64 {
        self.matrix().iter().fold(0.0f64, |m, r| m.max((r[0] * t.vx + r[1] * t.vy + r[2] * t.wz).abs()))
    }

    /// Whether the base can move sideways: the matrix has full rank 3 (a sideways twist is then
    /// produced without rotating or driving forward).
    fn holonomic(&self) -> bool {
        let m = self.matrix();
        let a = nalgebra::MatrixXx3::from_fn(m.len(), |i, j| m[i][j]);
        a.rank(1e-9) == 3
    }

    /// The body twist wheel rim speeds produce: the least-squares solution of `matrix · t =
    /// wheels` (exact when the wheels agree with some twist; with fewer degrees of freedom than
    /// three, the one of smallest norm).
    fn forward(&self, wheels: &[f64]) -> Result<Twist2, KinematicsError> {
        let m = self.matrix();
        if wheels.len() != m.len() {
            return Err(KinematicsError::WheelCount { expected: m.len(), got: wheels.len() });
        }
        if let Some(&v) = wheels.iter().find(|v| !v.is_finite()) {
            return Err(KinematicsError::NotFinite(v));
        }
        let a = nalgebra::MatrixXx3::from_fn(m.len(), |i, j| m[i][j]);
        let pinv = a.pseudo_inverse(1e-12).map_err(|_| KinematicsError::Singular { angles_deg: Vec::new() })?;
        let t = pinv * nalgebra::DVector::from_column_slice(wheels);
        Ok(Twist2::new(t[0], t[1], t[2]))
    }
}

/// Integrates odometry: the pose after `dt` seconds at the twist the wheel speeds produce.
pub fn integrate_wheels(k: &dyn Kinematics, pose: Pose2, wheels: &[f64], dt: f64) -> Result<Pose2, KinematicsError> {
    Ok(integrate_twist(pose, k.forward(wheels)?, dt))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A base given by its matrix alone: every other method is the trait's.
    struct Rows(Vec<[f64; 3]>);

    impl Kinematics for Rows {
        fn matrix(&self) -> &[[f64; 3]] {
            &self.0
        }
    }

    #[test]
    fn the_provided_methods_agree_with_the_bases_own_forms() {
        let omni = Omni::three_wheel(30f64.to_radians(), 0.2, 0.05).unwrap();
        let diff = DiffDrive::new(0.3, 0.05).unwrap();
        for base in [&omni as &dyn Kinematics, &diff] {
            let generic = Rows(base.matrix().to_vec());
            assert_eq!(generic.wheel_count(), base.wheel_count());
            assert_eq!(generic.holonomic(), base.holonomic());
            for t in [Twist2::new(0.3, -0.2, 0.5), Twist2::new(-0.1, 0.0, -1.0)] {
                // A twist the base can produce comes back from its own wheel speeds.
                let t = if base.holonomic() { t } else { Twist2::new(t.vx, 0.0, t.wz) };
                let w = base.inverse(t);
                assert_eq!(generic.inverse(t), w);
                assert!((generic.peak_speed(t) - base.peak_speed(t)).abs() < 1e-12);
                let (a, b) = (generic.forward(&w).unwrap(), base.forward(&w).unwrap());
                for (x, y) in [(a.vx, b.vx), (a.vy, b.vy), (a.wz, b.wz)] {
                    assert!((x - y).abs() < 1e-9, "{a:?} vs {b:?}");
                }
                assert!((a.vx - t.vx).abs() < 1e-9 && (a.wz - t.wz).abs() < 1e-9);
            }
        }
        assert!(omni.holonomic() && !diff.holonomic());
        let g = Rows(diff.matrix().to_vec());
        assert!(matches!(g.forward(&[1.0]), Err(KinematicsError::WheelCount { expected: 2, got: 1 })));
        assert!(matches!(g.forward(&[1.0, f64::NAN]), Err(KinematicsError::NotFinite(_))));
    }
}
