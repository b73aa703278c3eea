//! N-wheel omnidirectional bases: wheel i drives along `φ_i` at distance `r` from the centre, so its
//! rim speed is `cos φ_i · vx + sin φ_i · vy + r · ω`. The paper's 3-wheel base (eq. 17) has
//! φ = (−(90° + α), 0°, 90° + α) with α = 30°: rows (−½, −√3/2, r), (1, 0, r), (−½, √3/2, r).

use super::{Kinematics, KinematicsError};
use crate::geometry::Twist2;
use nalgebra::{Matrix3, MatrixXx3};

/// An omnidirectional base.
#[derive(Debug, Clone, PartialEq)]
pub struct Omni {
    angles: Vec<f64>,
    wheel_distance: f64,
    wheel_radius: f64,
    /// Left pseudo-inverse of the inverse-kinematics matrix (the exact inverse for three wheels).
    forward: Vec<[f64; 3]>,
    /// Rows (cos φ, sin φ, r) of the inverse-kinematics matrix.
    rows: Vec<[f64; 3]>,
}

impl Omni {
    /// A base with wheel drive directions `angles` (radians, robot frame), wheels `wheel_distance`
    /// metres from the centre, of `wheel_radius` metres (for rad/s conversions).
    pub fn new(angles: Vec<f64>, wheel_distance: f64, wheel_radius: f64) -> Result<Self, KinematicsError> {
        for (what, v) in [("wheel_distance", wheel_distance), ("wheel_radius", wheel_radius)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(KinematicsError::BadDimension { what, value: v });
            }
        }
        let singular = || KinematicsError::Singular { angles_deg: angles.iter().map(|a| a.to_degrees()).collect() };
        if angles.len() < 3 || angles.iter().any(|a| !a.is_finite()) {
            return Err(singular());
        }
        let m = MatrixXx3::from_fn(angles.len(), |i, j| match j {
            0 => angles[i].cos(),
            1 => angles[i].sin(),
            _ => wheel_distance,
        });
        let mtm: Matrix3<f64> = m.transpose() * &m;
        let inv = mtm.try_inverse().filter(|_| mtm.determinant().abs() > 1e-9).ok_or_else(singular)?;
        let pinv = inv * m.transpose(); // 3 × n
        let forward = (0..angles.len()).map(|i| [pinv[(0, i)], pinv[(1, i)], pinv[(2, i)]]).collect();
        let rows = angles.iter().map(|a| [a.cos(), a.sin(), wheel_distance]).collect();
        Ok(Self { angles, wheel_distance, wheel_radius, forward, rows })
    }

    /// The paper's three-wheel base: α (radians, 30° there) and wheel distance r.
    pub fn three_wheel(alpha: f64, wheel_distance: f64, wheel_radius: f64) -> Result<Self, KinematicsError> {
        let a = std::f64::consts::FRAC_PI_2 + alpha;
        Self::new(vec![-a, 0.0, a], wheel_distance, wheel_radius)
    }

    /// Drive directions, radians.
    pub fn angles(&self) -> &[f64] {
        &self.angles
    }

    /// Wheel distance from the centre, metres.
    pub fn wheel_distance(&self) -> f64 {
        self.wheel_distance
    }

    /// Rim speed (m/s) to wheel angular speed (rad/s).
    pub fn to_rad_per_s(&self, rim: f64) -> f64 {
        rim / self.wheel_radius
    }
}

impl Kinematics for Omni {
    fn matrix(&self) -> &[[f64; 3]] {
        &self.rows
    }

    /// With the left pseudo-inverse computed once (the trait's least squares, without a
    /// decomposition per call).
    fn forward(&self, wheels: &[f64]) -> Result<Twist2, KinematicsError> {
        if wheels.len() != self.angles.len() {
            return Err(KinematicsError::WheelCount { expected: self.angles.len(), got: wheels.len() });
        }
        if let Some(&v) = wheels.iter().find(|v| !v.is_finite()) {
            return Err(KinematicsError::NotFinite(v));
        }
        let mut t = [0.0; 3];
        for (row, &w) in self.forward.iter().zip(wheels) {
            for k in 0..3 {
                t[k] += row[k] * w;
            }
        }
        Ok(Twist2::new(t[0], t[1], t[2]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_matrices_alpha_30() {
        let r = 0.2;
        let k = Omni::three_wheel(30f64.to_radians(), r, 0.05).unwrap();
        let s3 = 3f64.sqrt();
        let ik = [[-0.5, -s3 / 2.0, r], [1.0, 0.0, r], [-0.5, s3 / 2.0, r]];
        for (row, want) in k.matrix().iter().zip(&ik) {
            for c in 0..3 {
                assert!((row[c] - want[c]).abs() < 1e-12, "{row:?} vs {want:?}");
            }
        }
        // eq. 18: columns of the forward matrix, wheel by wheel
        let fk = [
            [-1.0 / 3.0, -s3 / 3.0, 1.0 / (3.0 * r)],
            [2.0 / 3.0, 0.0, 1.0 / (3.0 * r)],
            [-1.0 / 3.0, s3 / 3.0, 1.0 / (3.0 * r)],
        ];
        for (col, want) in k.forward.iter().zip(&fk) {
            for c in 0..3 {
                assert!((col[c] - want[c]).abs() < 1e-12, "{col:?} vs {want:?}");
            }
        }
        // eq. 14-16 directly
        let (vx, vy, w) = (0.3, -0.2, 0.5);
        let a = 30f64.to_radians();
        let v = k.inverse(Twist2::new(vx, vy, w));
        assert!((v[0] - (-vx * a.sin() - vy * a.cos() + w * r)).abs() < 1e-12);
        assert!((v[1] - (vx + w * r)).abs() < 1e-12);
        assert!((v[2] - (-vx * a.sin() + vy * a.cos() + w * r)).abs() < 1e-12);
    }

    #[test]
    fn bad_layouts_are_refused() {
        assert!(matches!(Omni::new(vec![0.0, 0.0, 0.0], 0.2, 0.05), Err(KinematicsError::Singular { .. })));
        assert!(matches!(Omni::new(vec![0.0, 1.0], 0.2, 0.05), Err(KinematicsError::Singular { .. })));
        assert!(matches!(Omni::three_wheel(0.5, -1.0, 0.05), Err(KinematicsError::BadDimension { .. })));
        let k = Omni::three_wheel(0.5, 0.2, 0.05).unwrap();
        assert!(matches!(k.forward(&[1.0, 2.0]), Err(KinematicsError::WheelCount { .. })));
        assert!(matches!(k.forward(&[1.0, f64::NAN, 0.0]), Err(KinematicsError::NotFinite(_))));
    }
}
