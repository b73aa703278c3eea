//! Wheel speed and acceleration limits: a twist that would make any wheel exceed them is scaled
//! down as a whole, so the direction of motion (and the ratio of turning to driving) is kept.

use super::Kinematics;
use crate::geometry::Twist2;

/// Per-wheel limits (rim speeds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelLimits {
    /// Largest |rim speed|, m/s.
    pub max_speed: f64,
    /// Largest |rim acceleration|, m/s² (infinite: none).
    pub max_accel: f64,
}

/// What a limited command is, and whether limiting changed it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saturation {
    /// The command to send.
    pub twist: Twist2,
    /// The factor the request was scaled by (1 when within limits).
    pub scale: f64,
    /// Whether a limit was hit.
    pub saturated: bool,
}

impl WheelLimits {
    /// Scales `t` so no wheel exceeds `max_speed`, and the change from `previous` (over `dt`
    /// seconds) so no wheel exceeds `max_accel`. Non-finite requests become zero.
    pub fn apply(&self, k: &dyn Kinematics, t: Twist2, previous: Twist2, dt: f64) -> Saturation {
        if !t.is_finite() {
            return Saturation { twist: Twist2::ZERO, scale: 0.0, saturated: true };
        }
        let peak = |tw: Twist2| k.peak_speed(tw);
        let mut s = 1.0;
        let p = peak(t);
        if p > self.max_speed {
            s = self.max_speed / p;
        }
        let mut out = Twist2::new(t.vx * s, t.vy * s, t.wz * s);
        let mut saturated = s < 1.0;
        if self.max_accel.is_finite() && dt > 0.0 && previous.is_finite() {
            let d = Twist2::new(out.vx - previous.vx, out.vy - previous.vy, out.wz - previous.wz);
            let dp = peak(d);
            let allowed = self.max_accel * dt;
            if dp > allowed {
                let f = allowed / dp;
                out = Twist2::new(previous.vx + d.vx * f, previous.vy + d.vy * f, previous.wz + d.wz * f);
                saturated = true;
                // The step toward the request may itself need a speed check (previous was within).
                let p2 = peak(out);
                if p2 > self.max_speed {
                    let g = self.max_speed / p2;
                    out = Twist2::new(out.vx * g, out.vy * g, out.wz * g);
                }
            }
        }
        let scale =
            if t.speed() + t.wz.abs() > 0.0 { (out.speed() + out.wz.abs()) / (t.speed() + t.wz.abs()) } else { 1.0 };
        Saturation { twist: out, scale, saturated }
    }

    /// Whether `t` is within the speed limit on every wheel (with a small tolerance).
    pub fn admits(&self, k: &dyn Kinematics, t: Twist2) -> bool {
        k.peak_speed(t) <= self.max_speed * (1.0 + 1e-9)
    }
}
