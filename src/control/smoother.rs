//! The velocity smoother: each cycle the command moves from the last one by at most the
//! acceleration limits times the cycle time, on every axis.

use crate::geometry::Twist2;

/// Acceleration-limited commands at a fixed rate.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocitySmoother {
    /// Limits (m/s², m/s², rad/s²).
    pub acc: Twist2,
    /// Cycle time, s.
    pub dt: f64,
    last: Twist2,
}

impl VelocitySmoother {
    /// A smoother starting at rest.
    pub fn new(acc: Twist2, dt: f64) -> Self {
        Self { acc, dt, last: Twist2::ZERO }
    }

    /// Sets what the robot is doing now (e.g. from odometry).
    pub fn set_current(&mut self, t: Twist2) {
        if t.is_finite() {
            self.last = t;
        }
    }

    /// The command to send for the request `t`; a non-finite request decelerates toward zero.
    pub fn smooth(&mut self, t: Twist2) -> Twist2 {
        let target = if t.is_finite() { t } else { Twist2::ZERO };
        let step = |from: f64, to: f64, a: f64| from + (to - from).clamp(-a * self.dt, a * self.dt);
        self.last = Twist2::new(
            step(self.last.vx, target.vx, self.acc.vx),
            step(self.last.vy, target.vy, self.acc.vy),
            step(self.last.wz, target.wz, self.acc.wz),
        );
        self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_within_limits() {
        let mut s = VelocitySmoother::new(Twist2::new(1.0, 1.0, 2.0), 0.1);
        let a = s.smooth(Twist2::new(0.5, -0.5, 1.0));
        assert_eq!((a.vx, a.vy, a.wz), (0.1, -0.1, 0.2));
        for _ in 0..10 {
            s.smooth(Twist2::new(0.5, -0.5, 1.0));
        }
        assert!((s.smooth(Twist2::new(0.5, -0.5, 1.0)).vx - 0.5).abs() < 1e-12);
        let b = s.smooth(Twist2::new(f64::NAN, 0.0, 0.0));
        assert!((b.vx - 0.4).abs() < 1e-12, "NaN decelerates");
    }
}
