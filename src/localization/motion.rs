//! amcl's odometry motion models, sampled per particle: `diff` and `omni` as amcl's code computes
//! them (they pass variances where standard deviations belong), `diff-corrected` and
//! `omni-corrected` with standard deviations. For the omni models navigation#542 applies: amcl's
//! code uses alpha1 for translation noise from rotation and alpha4 for rotation noise from
//! rotation, the reverse of its documentation. `omni-corrected` here follows the documentation:
//! alpha1 rotation from rotation, alpha2 rotation from translation, alpha3 translation from
//! translation, alpha4 translation from rotation, alpha5 strafe from translation.

use crate::geometry::{normalize_angle, Pose2};
use crate::sampling::gaussian;
use rand_chacha::ChaCha8Rng;

/// `odom_model_type`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionModel {
    /// `diff`.
    Diff,
    /// `diff-corrected`.
    DiffCorrected,
    /// `omni`.
    Omni,
    /// `omni-corrected` (the documented alpha meanings; navigation#542).
    OmniCorrected,
}

impl MotionModel {
    /// From amcl's parameter value.
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "diff" => Self::Diff,
            "diff-corrected" => Self::DiffCorrected,
            "omni" => Self::Omni,
            "omni-corrected" => Self::OmniCorrected,
            _ => return None,
        })
    }
}

/// Moves `p` by the odometry change from `old` to `new` with noise (`a` = odom_alpha1..5).
pub fn sample(model: MotionModel, a: [f64; 5], p: Pose2, old: Pose2, new: Pose2, rng: &mut ChaCha8Rng) -> Pose2 {
    let (dx, dy) = (new.x - old.x, new.y - old.y);
    let dyaw = normalize_angle(new.yaw - old.yaw);
    let trans = dx.hypot(dy);
    let g = |rng: &mut ChaCha8Rng, sd: f64| if sd > 0.0 { sd * gaussian(rng) } else { 0.0 };
    match model {
        MotionModel::Diff | MotionModel::DiffCorrected => {
            let rot1 = if trans < 0.01 { 0.0 } else { normalize_angle(dy.atan2(dx) - old.yaw) };
            let rot2 = normalize_angle(dyaw - rot1);
            // backward and forward motion are treated alike for the noise
            let n1 = normalize_angle(rot1).abs().min(normalize_angle(rot1 - std::f64::consts::PI).abs());
            let n2 = normalize_angle(rot2).abs().min(normalize_angle(rot2 - std::f64::consts::PI).abs());
            let v_rot1 = a[0] * n1 * n1 + a[1] * trans * trans;
            let v_trans = a[2] * trans * trans + a[3] * (n1 * n1 + n2 * n2);
            let v_rot2 = a[0] * n2 * n2 + a[1] * trans * trans;
            let sd = |v: f64| if model == MotionModel::Diff { v } else { v.sqrt() };
            let r1 = normalize_angle(rot1 - g(rng, sd(v_rot1)));
            let t = trans - g(rng, sd(v_trans));
            let r2 = normalize_angle(rot2 - g(rng, sd(v_rot2)));
            Pose2::new(p.x + t * (p.yaw + r1).cos(), p.y + t * (p.yaw + r1).sin(), normalize_angle(p.yaw + r1 + r2))
        }
        MotionModel::Omni | MotionModel::OmniCorrected => {
            let (sd_trans, sd_rot, sd_strafe) = if model == MotionModel::Omni {
                // amcl's code (alpha1/alpha4 roles swapped relative to the docs, variances as sd)
                (
                    a[2] * trans * trans + a[0] * dyaw * dyaw,
                    a[3] * dyaw * dyaw + a[1] * trans * trans,
                    a[0] * dyaw * dyaw + a[4] * trans * trans,
                )
            } else {
                (
                    (a[2] * trans * trans + a[3] * dyaw * dyaw).sqrt(),
                    (a[0] * dyaw * dyaw + a[1] * trans * trans).sqrt(),
                    (a[3] * dyaw * dyaw + a[4] * trans * trans).sqrt(),
                )
            };
            let bearing = normalize_angle(dy.atan2(dx) - old.yaw) + p.yaw;
            let (s, c) = bearing.sin_cos();
            let t = trans + g(rng, sd_trans);
            let r = dyaw + g(rng, sd_rot);
            let st = g(rng, sd_strafe);
            Pose2::new(p.x + t * c - st * s, p.y + t * s + st * c, normalize_angle(p.yaw + r))
        }
    }
}
