//! `ferrobase kinematics`: body twist ↔ wheel speeds, saturated against wheel limits.

use super::emit;
use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::json;

#[derive(Args)]
pub(crate) struct KinematicsArgs {
    /// omni3 (the 3-wheel omni base, 120 deg apart) or diff.
    #[arg(long, default_value = "omni3")]
    pub(crate) base: String,
    /// Wheel distance from the centre r (omni3), metres.
    #[arg(long, default_value_t = 0.2)]
    pub(crate) wheel_distance: f64,
    /// The paper's angle alpha (omni3), degrees.
    #[arg(long, default_value_t = 30.0)]
    pub(crate) alpha: f64,
    /// Wheel separation (diff), metres.
    #[arg(long, default_value_t = 0.4)]
    pub(crate) track: f64,
    /// Wheel radius, metres (for rad/s).
    #[arg(long, default_value_t = 0.05)]
    pub(crate) wheel_radius: f64,
    /// Largest rim speed, m/s (saturation is reported against it).
    #[arg(long, default_value_t = 1.0)]
    pub(crate) max_wheel_speed: f64,
    /// Inverse kinematics of vx,vy,w.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "fk")]
    pub(crate) ik: Option<String>,
    /// Forward kinematics of wheel rim speeds v1,v2[,v3].
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) fk: Option<String>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn parse_list(s: &str) -> Result<Vec<f64>> {
    s.split(',').map(|t| t.trim().parse::<f64>().with_context(|| format!("{t:?} in {s:?} is not a number"))).collect()
}

pub(crate) fn run(a: &KinematicsArgs) -> Result<()> {
    use ferrobase::geometry::Twist2;
    use ferrobase::kinematics::{DiffDrive, Kinematics, Omni, WheelLimits};
    let k: Box<dyn Kinematics> = match a.base.as_str() {
        "omni3" => Box::new(Omni::three_wheel(a.alpha.to_radians(), a.wheel_distance, a.wheel_radius)?),
        "diff" => Box::new(DiffDrive::new(a.track, a.wheel_radius)?),
        other => bail!("--base {other:?}: expected omni3 or diff"),
    };
    if !(a.max_wheel_speed.is_finite() && a.max_wheel_speed > 0.0) {
        bail!("--max-wheel-speed must be > 0");
    }
    let limits = WheelLimits { max_speed: a.max_wheel_speed, max_accel: f64::INFINITY };
    match (&a.ik, &a.fk) {
        (Some(ik), None) => {
            let v = parse_list(ik)?;
            let [vx, vy, w] = v[..] else { bail!("--ik wants vx,vy,w") };
            let requested = Twist2::new(vx, vy, w);
            let s = limits.apply(&*k, requested, Twist2::ZERO, 0.0);
            let wheels = k.inverse(s.twist);
            let rad: Vec<f64> = wheels.iter().map(|r| r / a.wheel_radius).collect();
            let human = format!(
                "wheels {wheels:.4?} m/s ({rad:.3?} rad/s){}",
                if s.saturated {
                    format!(
                        "; saturated: twist scaled by {:.4} to ({:.4}, {:.4}, {:.4})",
                        s.scale, s.twist.vx, s.twist.vy, s.twist.wz
                    )
                } else {
                    String::new()
                }
            );
            emit(
                a.json,
                json!({"wheels": wheels, "wheels_rad_s": rad, "saturated": s.saturated, "twist": [s.twist.vx, s.twist.vy, s.twist.wz], "scale": s.scale}),
                human,
            );
        }
        (None, Some(fk)) => {
            let wheels = parse_list(fk)?;
            let t = k.forward(&wheels)?;
            let saturated = wheels.iter().any(|v| v.abs() > a.max_wheel_speed);
            emit(
                a.json,
                json!({"twist": [t.vx, t.vy, t.wz], "saturated": saturated}),
                format!(
                    "twist vx {:.4} m/s, vy {:.4} m/s, w {:.4} rad/s{}",
                    t.vx,
                    t.vy,
                    t.wz,
                    if saturated { " (a wheel is beyond --max-wheel-speed)" } else { "" }
                ),
            );
        }
        _ => bail!("give exactly one of --ik vx,vy,w or --fk v1,v2,v3"),
    }
    Ok(())
}
