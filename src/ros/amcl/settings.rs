//! What amcl's node reads from its parameters besides the filter's settings (frames, outputs,
//! timing), and its dynamic_reconfigure (AMCL.cfg at `~`): a change is checked as an amcl
//! configuration before it is accepted, and applied over the parameter tree.

use super::super::reconfigure::{Change, ParamValue, Validate};
use crate::localization::AmclConfig;
use crate::params::ParamError;
use crate::params::Value;

/// The node's settings; read again after a dynamic_reconfigure change.
pub(super) struct NodeSettings {
    pub global_frame: String,
    pub odom_frame: String,
    pub base_frame: String,
    pub tf_broadcast: bool,
    pub tolerance: f64,
    /// amcl writes its estimate back as `~initial_pose_*` / `~initial_cov_*` every
    /// `save_pose_rate` s, so a restarted node starts where the robot is.
    pub save_pose_rate: f64,
}

impl NodeSettings {
    /// Reads them with amcl's defaults (frames without a leading slash).
    pub fn from_params(params: &Value) -> Self {
        let s =
            |k: &str, d: &str| params.get(k).and_then(Value::as_str).unwrap_or(d).trim_start_matches('/').to_string();
        Self {
            global_frame: s("global_frame_id", "map"),
            odom_frame: s("odom_frame_id", "odom"),
            base_frame: s("base_frame_id", "base_link"),
            tf_broadcast: params.get("tf_broadcast").and_then(Value::as_bool).unwrap_or(true),
            tolerance: params.get("transform_tolerance").and_then(Value::as_f64).unwrap_or(0.1),
            save_pose_rate: params.get("save_pose_rate").and_then(Value::as_f64).unwrap_or(0.5),
        }
    }
}

fn with_values<'a>(tree: &Value, values: impl Iterator<Item = &'a (String, ParamValue)>) -> Value {
    let mut t = tree.clone();
    if let Value::Mapping(m) = &mut t {
        for (k, v) in values {
            m.insert(Value::String(k.clone()), v.to_yaml());
        }
    }
    t
}

/// The check a reconfigure request passes: it must still read as an amcl configuration, with
/// `min_particles` ≤ `max_particles`.
pub(super) fn validator(tree: Value) -> Box<Validate> {
    Box::new(move |values: &[(String, ParamValue)]| {
        let get = |name: &str| values.iter().find(|(k, _)| k == name).map(|(_, v)| v.clone());
        if let (Some(ParamValue::Int(lo)), Some(ParamValue::Int(hi))) = (get("min_particles"), get("max_particles")) {
            if lo > hi {
                return Err(format!("min_particles {lo} > max_particles {hi}"));
            }
        }
        AmclConfig::from_params(&with_values(&tree, values.iter())).map(|_| ()).map_err(|e| e.to_string())
    })
}

/// The parameter tree, filter configuration and node settings after `change`.
pub(super) fn apply_change(tree: &Value, change: &Change) -> Result<(Value, AmclConfig, NodeSettings), ParamError> {
    let t = with_values(tree, change.values.iter().filter(|(k, _)| change.changed.contains(k)));
    let (cfg, _) = AmclConfig::from_params(&t)?;
    let ns = NodeSettings::from_params(&t);
    Ok((t, cfg, ns))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_change_is_applied_over_the_tree_and_checked() {
        let tree: Value = crate::params::from_str("{odom_frame_id: /odom_a, min_particles: 100}").unwrap();
        let change = Change {
            values: vec![
                ("odom_frame_id".into(), ParamValue::Str("odom_b".into())),
                ("min_particles".into(), ParamValue::Int(300)),
            ],
            changed: vec!["odom_frame_id".into()],
        };
        let (t, _, ns) = apply_change(&tree, &change).unwrap();
        assert_eq!(ns.odom_frame, "odom_b");
        assert_eq!(t.get("min_particles").and_then(Value::as_i64), Some(100), "an unchanged value stays");
        let v = validator(tree);
        let many = [("min_particles".into(), ParamValue::Int(500)), ("max_particles".into(), ParamValue::Int(200))];
        assert!(v(&many).unwrap_err().contains("min_particles 500 > max_particles 200"));
        assert!(v(&[("max_particles".into(), ParamValue::Int(2000))]).is_ok());
    }
}
