//! Exact SE(2) motion: where a constant body twist takes a pose in a given time.

use super::{normalize_angle, Pose2, Twist2};

/// The pose reached from `p` after moving with the constant body twist `t` for `dt` seconds
/// (exact: an arc for ω ≠ 0, a line otherwise).
pub fn integrate_twist(p: Pose2, t: Twist2, dt: f64) -> Pose2 {
    let dth = t.wz * dt;
    // Displacement in the starting body frame.
    let (dx, dy) = if dth.abs() < 1e-9 {
        (t.vx * dt - 0.5 * t.vy * dt * dth, t.vy * dt + 0.5 * t.vx * dt * dth)
    } else {
        let (s, c) = dth.sin_cos();
        let (a, b) = (s / t.wz, (1.0 - c) / t.wz);
        (t.vx * a - t.vy * b, t.vx * b + t.vy * a)
    };
    let (s0, c0) = p.yaw.sin_cos();
    Pose2::new(p.x + c0 * dx - s0 * dy, p.y + s0 * dx + c0 * dy, normalize_angle(p.yaw + dth))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_twist_matches_the_closed_form_and_composes() {
        // A full circle of radius 1 at 1 m/s returns to the start.
        let t = Twist2::new(1.0, 0.0, 1.0);
        let p = integrate_twist(Pose2::new(0.0, 0.0, 0.0), t, std::f64::consts::TAU);
        assert!(p.x.abs() < 1e-9 && p.y.abs() < 1e-9 && p.yaw.abs() < 1e-9);
        // A quarter circle: (1, 1), heading π/2.
        let q = integrate_twist(Pose2::new(0.0, 0.0, 0.0), t, std::f64::consts::FRAC_PI_2);
        assert!((q.x - 1.0).abs() < 1e-9 && (q.y - 1.0).abs() < 1e-9);
        // Many small steps equal one big one.
        let t = Twist2::new(0.3, -0.2, 0.7);
        let mut a = Pose2::new(1.0, 2.0, 0.3);
        for _ in 0..100 {
            a = integrate_twist(a, t, 0.01);
        }
        let b = integrate_twist(Pose2::new(1.0, 2.0, 0.3), t, 1.0);
        assert!((a.x - b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9 && (a.yaw - b.yaw).abs() < 1e-9);
        // Straight strafing
        let c = integrate_twist(Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2), Twist2::new(0.0, 1.0, 0.0), 2.0);
        assert!((c.x + 2.0).abs() < 1e-12 && c.y.abs() < 1e-12);
    }
}
