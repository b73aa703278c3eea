//! The people tracker's settings (read from parameters named as the fields), validated once,
//! and its errors.

use crate::params::{Namespace, ParamError};

/// Why the tracker refused a setting or an input.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum PeopleError {
    /// A setting is out of range.
    #[error("people tracker: {key} = {value} is invalid: {reason}")]
    BadConfig {
        /// The parameter's name.
        key: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// The sensor pose is NaN or infinite.
    #[error("people tracker: the sensor pose is not finite")]
    BadPose,
    /// An update older than the last one.
    #[error("people tracker: stamp {stamp} is older than the last update {last}")]
    OutOfOrder {
        /// The stamp given.
        stamp: f64,
        /// The last stamp used.
        last: f64,
    },
}

/// Settings of segmentation, classification and tracking (names follow leg_detector and
/// spencer's tracker where they mean the same).
#[derive(Debug, Clone, PartialEq)]
pub struct PeopleTrackerConfig {
    /// Two consecutive returns further apart than this start a new cluster, metres (default: 0.13);
    /// the threshold grows to 2.5 beam spacings at long range.
    pub cluster_jump_m: f64,
    /// Fewest returns in a cluster (default: 2).
    pub min_points: usize,
    /// Returns beyond this range are ignored, metres (default: 8.0).
    pub max_range_m: f64,
    /// Widest cluster taken for one leg, metres (default: 0.25).
    pub leg_max_width_m: f64,
    /// Narrowest cluster taken for one leg, metres (default: 0.03).
    pub leg_min_width_m: f64,
    /// Two legs whose centres are closer than this are one person, metres (default: 0.6).
    pub leg_pair_distance_m: f64,
    /// Whether a leg without a pair makes a detection (its pair hidden behind it) (default: false:
    /// three flat returns of a box seen through a gap look like one leg).
    pub single_legs: bool,
    /// Widest cluster taken for a torso (one arc around a person), metres (default: 0.8).
    pub torso_max_width_m: f64,
    /// A cluster counts as an arc when its middle bulges toward the sensor by at least this share
    /// of its width, less 1 cm for range noise (default: 0.15): walls and the sides of boxes are flat.
    pub min_bulge: f64,
    /// A torso-sized cluster made of two runs each this straight (metres from its chord) is a box's
    /// corner, not a person (default: 0.02).
    pub corner_tolerance_m: f64,
    /// Body radius assumed for a person, metres (default: 0.25).
    pub person_radius_m: f64,
    /// Standard deviation of a laser detection's position, metres (default: 0.05).
    pub detection_sigma_m: f64,
    /// Standard deviation of the people's acceleration (the filter's process noise), m/s²
    /// (default: 1.5).
    pub accel_sigma: f64,
    /// Association gate on the squared Mahalanobis distance (default: 9.21, χ² 99 % for 2 dof).
    pub gate: f64,
    /// Hits before a track is reported (default: 3).
    pub min_hits: u32,
    /// A visible track unseen this long dies, seconds (default: 0.8).
    pub keep_time_s: f64,
    /// A hidden (occluded or out of view) track unseen this long dies, seconds (default: 2.5).
    pub occluded_keep_time_s: f64,
    /// Most tracks kept; births beyond it are refused (default: 64).
    pub max_tracks: usize,
    /// Speeds above this are clamped, m/s (default: 2.5).
    pub max_speed: f64,
}

impl Default for PeopleTrackerConfig {
    fn default() -> Self {
        Self {
            cluster_jump_m: 0.13,
            min_points: 2,
            max_range_m: 8.0,
            leg_max_width_m: 0.25,
            leg_min_width_m: 0.03,
            leg_pair_distance_m: 0.6,
            single_legs: false,
            torso_max_width_m: 0.8,
            min_bulge: 0.15,
            corner_tolerance_m: 0.02,
            person_radius_m: 0.25,
            detection_sigma_m: 0.05,
            accel_sigma: 1.5,
            gate: 9.21,
            min_hits: 3,
            keep_time_s: 0.8,
            occluded_keep_time_s: 2.5,
            max_tracks: 64,
            max_speed: 2.5,
        }
    }
}

impl PeopleTrackerConfig {
    /// The parameter names [`PeopleTrackerConfig::from_params`] reads: the fields' names.
    pub const KEYS: &'static [&'static str] = &[
        "cluster_jump_m",
        "min_points",
        "max_range_m",
        "leg_max_width_m",
        "leg_min_width_m",
        "leg_pair_distance_m",
        "single_legs",
        "torso_max_width_m",
        "min_bulge",
        "corner_tolerance_m",
        "person_radius_m",
        "detection_sigma_m",
        "accel_sigma",
        "gate",
        "min_hits",
        "keep_time_s",
        "occluded_keep_time_s",
        "max_tracks",
        "max_speed",
    ];

    /// Reads the settings from parameters named as the fields (a ROS node's `~` or move_base's
    /// `~people_tracker`), each absent one at its default; wrong types are named by their full
    /// key. Ranges are checked by [`PeopleTrackerConfig::validate`].
    pub fn from_params(ns: &Namespace<'_>) -> Result<Self, ParamError> {
        let d = Self::default();
        let count = |key: &str, default: usize| ns.count_or(key, default);
        let min_hits = count("min_hits", d.min_hits as usize)?;
        Ok(Self {
            cluster_jump_m: ns.f64_or("cluster_jump_m", d.cluster_jump_m)?,
            min_points: count("min_points", d.min_points)?,
            max_range_m: ns.f64_or("max_range_m", d.max_range_m)?,
            leg_max_width_m: ns.f64_or("leg_max_width_m", d.leg_max_width_m)?,
            leg_min_width_m: ns.f64_or("leg_min_width_m", d.leg_min_width_m)?,
            leg_pair_distance_m: ns.f64_or("leg_pair_distance_m", d.leg_pair_distance_m)?,
            single_legs: ns.bool_or("single_legs", d.single_legs)?,
            torso_max_width_m: ns.f64_or("torso_max_width_m", d.torso_max_width_m)?,
            min_bulge: ns.f64_or("min_bulge", d.min_bulge)?,
            corner_tolerance_m: ns.f64_or("corner_tolerance_m", d.corner_tolerance_m)?,
            person_radius_m: ns.f64_or("person_radius_m", d.person_radius_m)?,
            detection_sigma_m: ns.f64_or("detection_sigma_m", d.detection_sigma_m)?,
            accel_sigma: ns.f64_or("accel_sigma", d.accel_sigma)?,
            gate: ns.f64_or("gate", d.gate)?,
            min_hits: u32::try_from(min_hits)
                .map_err(|_| ParamError::new(ns.full("min_hits"), format!("{min_hits} is too large")))?,
            keep_time_s: ns.f64_or("keep_time_s", d.keep_time_s)?,
            occluded_keep_time_s: ns.f64_or("occluded_keep_time_s", d.occluded_keep_time_s)?,
            max_tracks: count("max_tracks", d.max_tracks)?,
            max_speed: ns.f64_or("max_speed", d.max_speed)?,
        })
    }

    /// Checks every setting once; the first bad one is named.
    pub fn validate(&self) -> Result<(), PeopleError> {
        let positive: [(&'static str, f64); 11] = [
            ("cluster_jump_m", self.cluster_jump_m),
            ("max_range_m", self.max_range_m),
            ("leg_max_width_m", self.leg_max_width_m),
            ("leg_pair_distance_m", self.leg_pair_distance_m),
            ("torso_max_width_m", self.torso_max_width_m),
            ("person_radius_m", self.person_radius_m),
            ("detection_sigma_m", self.detection_sigma_m),
            ("accel_sigma", self.accel_sigma),
            ("gate", self.gate),
            ("keep_time_s", self.keep_time_s),
            ("max_speed", self.max_speed),
        ];
        for (key, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(PeopleError::BadConfig { key, value, reason: "must be finite and > 0" });
            }
        }
        let check = |key, value: f64, ok: bool, reason| {
            if ok {
                Ok(())
            } else {
                Err(PeopleError::BadConfig { key, value, reason })
            }
        };
        check(
            "leg_min_width_m",
            self.leg_min_width_m,
            self.leg_min_width_m >= 0.0 && self.leg_min_width_m < self.leg_max_width_m,
            "must be in [0, leg_max_width_m)",
        )?;
        check(
            "torso_max_width_m",
            self.torso_max_width_m,
            self.torso_max_width_m >= self.leg_max_width_m,
            "must be >= leg_max_width_m",
        )?;
        check(
            "min_bulge",
            self.min_bulge,
            self.min_bulge.is_finite() && self.min_bulge >= 0.0,
            "must be finite and >= 0",
        )?;
        check(
            "occluded_keep_time_s",
            self.occluded_keep_time_s,
            self.occluded_keep_time_s >= self.keep_time_s,
            "must be >= keep_time_s",
        )?;
        check("min_points", self.min_points as f64, self.min_points >= 2, "must be >= 2")?;
        check("min_hits", f64::from(self.min_hits), self.min_hits >= 1, "must be >= 1")?;
        check("max_tracks", self.max_tracks as f64, (1..=4096).contains(&self.max_tracks), "must be in [1, 4096]")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        assert_eq!(PeopleTrackerConfig::default().validate(), Ok(()));
        let bad = PeopleTrackerConfig { gate: f64::NAN, ..Default::default() };
        assert!(matches!(bad.validate(), Err(PeopleError::BadConfig { key: "gate", .. })));
        let bad = PeopleTrackerConfig { occluded_keep_time_s: 0.1, ..Default::default() };
        assert!(matches!(bad.validate(), Err(PeopleError::BadConfig { key: "occluded_keep_time_s", .. })));
    }

    #[test]
    fn parameters_named_as_the_fields_are_read_and_wrong_types_named() {
        let v: crate::params::Value =
            crate::params::from_str("{max_range_m: 6, min_hits: 2, single_legs: true, fixed_frame: odom}").unwrap();
        let c = PeopleTrackerConfig::from_params(&Namespace::new("tracker", &v).unwrap()).unwrap();
        assert_eq!((c.max_range_m, c.min_hits, c.single_legs), (6.0, 2, true));
        assert_eq!(c.gate, PeopleTrackerConfig::default().gate);
        assert_eq!(PeopleTrackerConfig::KEYS.len(), 19);
        let v: crate::params::Value = crate::params::from_str("{gate: fast}").unwrap();
        let e = PeopleTrackerConfig::from_params(&Namespace::new("tracker", &v).unwrap()).unwrap_err();
        assert_eq!(e.key, "tracker/gate");
    }
}
