//! What move_base's parameters say beyond the stack itself: the base's kinematics (ferrobase's
//! own `~kinematics`), and the names of the plan and footprint topics.

use super::MoveBaseError;
use crate::kinematics::{DiffDrive, Kinematics, Omni, WheelLimits};
use crate::params::{Namespace, ParamError, Value};
use crate::planning::PlannerKind;
use std::sync::Arc;

/// The base a `~kinematics` parameter describes, its wheel limits, and whether it was given
/// (absent: a holonomic base whose wheel limits are loose, so the controller's velocity limits are
/// what bind, and no `wheel_speeds` topic).
pub(super) struct Base {
    pub kinematics: Arc<dyn Kinematics>,
    pub limits: WheelLimits,
    pub configured: bool,
}

/// Reads `~kinematics` (`base`: `omni3` (default) or `diff`, and their dimensions).
pub(super) fn base(params: &Value) -> Result<Base, MoveBaseError> {
    let Some(k) = params.get("kinematics") else {
        let omni = Omni::three_wheel(std::f64::consts::FRAC_PI_6, 0.2, 0.05)?;
        let limits = WheelLimits { max_speed: 100.0, max_accel: 1000.0 };
        return Ok(Base { kinematics: Arc::new(omni), limits, configured: false });
    };
    let k = Namespace::new("~kinematics", k)?;
    let kinematics: Arc<dyn Kinematics> = match k.str_or("base", "omni3")? {
        "omni3" => Arc::new(Omni::three_wheel(
            k.f64_or("alpha_deg", 30.0)?.to_radians(),
            k.f64_or("wheel_distance", 0.2)?,
            k.f64_or("wheel_radius", 0.05)?,
        )?),
        "diff" => Arc::new(DiffDrive::new(k.f64_or("track", 0.3)?, k.f64_or("wheel_radius", 0.05)?)?),
        other => return Err(ParamError::new(k.full("base"), format!("'{other}' is not omni3 or diff")).into()),
    };
    let limits =
        WheelLimits { max_speed: k.f64_or("max_wheel_speed", 1.0)?, max_accel: k.f64_or("max_wheel_accel", 3.0)? };
    Ok(Base { kinematics, limits, configured: true })
}

/// The topic the global plan goes to for rviz configs of that planner.
pub(super) fn plan_topic(kind: PlannerKind) -> &'static str {
    match kind {
        PlannerKind::Navfn => "~NavfnROS/plan",
        _ => "~GlobalPlanner/plan",
    }
}

/// Costmap2DROS's footprint topics: `key` is `published_footprint_topic` (the padded footprint
/// out) or `footprint_topic` (a new unpadded one in), both "footprint" by default and searched
/// upwards from the costmap's namespace.
pub(super) fn footprint_topic(params: &Value, costmap: &str, key: &str) -> String {
    let v = params.get(costmap).and_then(|c| c.get(key)).or_else(|| params.get(key));
    let t = v.and_then(Value::as_str).unwrap_or("footprint");
    if t.starts_with('/') || t.starts_with('~') {
        t.to_string()
    } else {
        format!("~{costmap}/{t}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn yaml(s: &str) -> Value {
        crate::params::from_str(s).unwrap()
    }

    #[test]
    fn kinematics_parameters_name_the_wrong_key() {
        assert!(!base(&yaml("{}")).unwrap().configured);
        assert!(base(&yaml("kinematics: {base: diff, track: 0.4}")).unwrap().configured);
        let e = base(&yaml("kinematics: {base: diff, track: wide}")).err().unwrap().to_string();
        assert!(e.contains("~kinematics/track") && e.contains("finite number"), "{e}");
        let e = base(&yaml("kinematics: {base: tracked}")).err().unwrap().to_string();
        assert!(e.contains("~kinematics/base") && e.contains("tracked"), "{e}");
        assert!(matches!(base(&yaml("kinematics: {track: -1, base: diff}")), Err(MoveBaseError::Kinematics(_))));
    }

    #[test]
    fn footprint_topics_are_searched_upwards_from_the_costmap() {
        let p = yaml("{local_costmap: {footprint_topic: fp}, published_footprint_topic: /out}");
        assert_eq!(footprint_topic(&p, "local_costmap", "footprint_topic"), "~local_costmap/fp");
        assert_eq!(footprint_topic(&p, "global_costmap", "footprint_topic"), "~global_costmap/footprint");
        assert_eq!(footprint_topic(&p, "global_costmap", "published_footprint_topic"), "/out");
    }
}
