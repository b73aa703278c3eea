//! What `ferrobase people_tracker` reads from its private parameters: the tracker's settings
//! (named as [`PeopleTrackerConfig`]'s fields) and the node's own.

use crate::params::{Namespace, ParamError, Value};
use crate::perception::people::PeopleTrackerConfig;

/// The node's settings.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Settings {
    /// The frame people are tracked and published in, `~fixed_frame` (default: odom): it must not
    /// move with the robot (leg_detector's `fixed_frame`).
    pub fixed_frame: String,
    /// How far tf may extrapolate to place a scan, seconds, `~transform_tolerance` (default: 0.1).
    pub transform_tolerance: f64,
    /// Whether to subscribe `map` (latched `nav_msgs/OccupancyGrid`) and drop returns on its
    /// occupied cells, so walls and doorframes are not people, `~use_map` (default: true; without
    /// a map every cluster is looked at).
    pub use_map: bool,
    /// A return within this distance of an occupied map cell is the map's, metres,
    /// `~static_margin_m` (default: 0.1).
    pub static_margin_m: f64,
    /// Whether to publish `people_markers` for rviz, `~publish_markers` (default: true).
    pub publish_markers: bool,
    /// The tracker.
    pub tracker: PeopleTrackerConfig,
}

const NODE_KEYS: &[&str] = &["fixed_frame", "transform_tolerance", "use_map", "static_margin_m", "publish_markers"];

impl Settings {
    /// Reads the settings from the node's private parameters (`name`: its full name, for
    /// errors); keys nothing reads come back as warnings.
    pub fn from_params(name: &str, params: &Value) -> Result<(Self, Vec<String>), ParamError> {
        let ns = Namespace::new(name, params)?;
        let s = Settings {
            fixed_frame: ns.str_or("fixed_frame", "odom")?.trim_start_matches('/').to_string(),
            transform_tolerance: ns.f64_or("transform_tolerance", 0.1)?,
            use_map: ns.bool_or("use_map", true)?,
            static_margin_m: ns.f64_or("static_margin_m", 0.1)?,
            publish_markers: ns.bool_or("publish_markers", true)?,
            tracker: PeopleTrackerConfig::from_params(&ns)?,
        };
        if s.fixed_frame.is_empty() {
            return Err(ParamError::new(ns.full("fixed_frame"), "must name a frame"));
        }
        for (key, v) in [("transform_tolerance", s.transform_tolerance), ("static_margin_m", s.static_margin_m)] {
            if v < 0.0 {
                return Err(ParamError::new(ns.full(key), format!("{v} must be >= 0")));
            }
        }
        let warnings = ns
            .params()
            .filter(|p| {
                let k = ns.key_of(p);
                !NODE_KEYS.contains(&k) && !PeopleTrackerConfig::KEYS.contains(&k)
            })
            .map(|p| Namespace::unknown(&p, "a people_tracker"))
            .collect();
        Ok((s, warnings))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_and_tracker_settings_are_read_and_unknown_keys_warned() {
        let v: Value =
            crate::params::from_str("{fixed_frame: /map, max_range_m: 5, use_map: false, colour: red}").unwrap();
        let (s, w) = Settings::from_params("/people_tracker", &v).unwrap();
        assert_eq!((s.fixed_frame.as_str(), s.use_map, s.tracker.max_range_m), ("map", false, 5.0));
        assert_eq!(w, ["/people_tracker/colour: not a people_tracker parameter, ignored"]);
        let v: Value = crate::params::from_str("{transform_tolerance: -1}").unwrap();
        assert_eq!(Settings::from_params("/p", &v).unwrap_err().key, "/p/transform_tolerance");
        let (d, _) = Settings::from_params("/p", &Value::Null).unwrap();
        assert_eq!((d.fixed_frame.as_str(), d.tracker), ("odom", PeopleTrackerConfig::default()));
    }
}
