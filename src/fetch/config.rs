//! The settings of a fetch ([`FetchConfig`], checked by [`FetchConfig::validate`] into an error
//! naming the field) and the named rooms commands and key-points refer to.

use super::approach::ApproachConfig;
use super::keypoints::KeypointConfig;
use crate::perception::projection::ProjectionConfig;
use crate::perception::segment::SegmentConfig;

/// In which order key-points are visited.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum VisitOrder {
    /// The nearest unvisited key-point in straight-line distance (the paper).
    Euclidean,
    /// The unvisited key-point with the shortest planned path.
    PathLength,
}

impl std::str::FromStr for VisitOrder {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "euclidean" => Ok(Self::Euclidean),
            "path" | "path_length" => Ok(Self::PathLength),
            _ => Err(format!("unknown visit order '{s}' (euclidean, path)")),
        }
    }
}

/// Settings of a fetch.
#[derive(Debug, Clone)]
pub struct FetchConfig {
    /// Key-point screening (density range, optimisation, seed).
    pub keypoints: KeypointConfig,
    /// Visit order.
    pub order: VisitOrder,
    /// Headings looked at on each key-point, radians relative to the key-point's heading
    /// (`[0.0]`: look once; more turns in place before each look).
    pub look_headings: Vec<f64>,
    /// Approach ring (R, r, step, widening).
    pub approach: ApproachConfig,
    /// Depth statistics and range.
    pub projection: ProjectionConfig,
    /// The whole mission's time bound, seconds.
    pub time_limit_s: f64,
    /// One drive's time bound, seconds.
    pub leg_timeout_s: f64,
    /// Goal tolerance used when travelling to key-points, metres (they are only places to look from).
    pub keypoint_tolerance: f64,
    /// Goal tolerance of the drive to the approach pose, metres: with the ring radius it bounds how
    /// far from the object the robot ends.
    pub approach_tolerance: f64,
    /// A look whose S_max falls short of δ by at most this much is a near miss: the robot takes
    /// one closer look per key-point, from `closer_look_distance` of where the box lies (0: never).
    /// Not in the paper: small objects seen from a key-point several metres away score lower.
    pub closer_look_margin: f32,
    /// Distance of the closer look from the near miss, metres.
    pub closer_look_distance: f64,
    /// At the approach pose the robot looks again; if that estimate of the target is farther than
    /// this from the first (metres), it approaches the new one (once).
    pub relocate_threshold: f64,
    /// ... but only an estimate within this distance of the first (metres): a farther one is
    /// another object.
    pub relocate_gate: f64,
    /// Cutting the object out of the depth image around a match (tabletop segmentation): its
    /// centroid is the target, and a region where nothing stands on a surface is not the target.
    /// `None`: the paper's median depth of the box. Not in the paper.
    pub segment: Option<SegmentConfig>,
    /// Matched regions tried per look, best first (each is segmented and checked).
    pub regions_per_look: usize,
    /// A closer look at each matched region against the whole vocabulary: a region another word
    /// fits better is not the target ([`super::ObjectMatcher::zoom`]). Not in the paper: MACK's S_max
    /// alone confuses look-alikes (an apple and an orange on one table).
    pub reject_lookalikes: bool,
    /// ... when another word fits the region more than `1/lookalike_ratio` times better (the
    /// classifier's distributions of a small object seen on a table are broad: an orange may fit
    /// 'ball' better than 'orange', but 'apple' far worse).
    pub lookalike_ratio: f32,
}

/// A [`FetchConfig`] field that cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field} = {value}: {why}")]
pub struct FetchConfigError {
    /// The field's name.
    pub field: &'static str,
    /// Its value, as written.
    pub value: String,
    /// What it must be.
    pub why: &'static str,
}

impl FetchConfig {
    /// Checks the fields the mission itself uses (the stages check their own sub-configs):
    /// times, tolerances, the gate and the closer-look distance finite and > 0 (a tolerance of 0 is
    /// a goal never reached), `lookalike_ratio` in [0, 1], `closer_look_margin` finite and ≥ 0, at
    /// least one finite look heading.
    pub fn validate(&self) -> Result<(), FetchConfigError> {
        let bad = |field, value: String, why| Err(FetchConfigError { field, value, why });
        let positive: [(&'static str, f64); 6] = [
            ("time_limit_s", self.time_limit_s),
            ("leg_timeout_s", self.leg_timeout_s),
            ("keypoint_tolerance", self.keypoint_tolerance),
            ("approach_tolerance", self.approach_tolerance),
            ("relocate_gate", self.relocate_gate),
            ("closer_look_distance", self.closer_look_distance),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, v.to_string(), "must be finite and > 0");
            }
        }
        if !(0.0..=1.0).contains(&self.lookalike_ratio) {
            return bad("lookalike_ratio", self.lookalike_ratio.to_string(), "must be in [0, 1]");
        }
        if !(self.closer_look_margin.is_finite() && self.closer_look_margin >= 0.0) {
            return bad("closer_look_margin", self.closer_look_margin.to_string(), "must be finite and >= 0");
        }
        if self.look_headings.is_empty() || !self.look_headings.iter().all(|h| h.is_finite()) {
            return bad("look_headings", format!("{:?}", self.look_headings), "must be one or more finite angles");
        }
        Ok(())
    }
}

impl Default for FetchConfig {
    fn default() -> Self {
        let d = 60f64.to_radians();
        Self {
            keypoints: KeypointConfig::default(),
            order: VisitOrder::Euclidean,
            look_headings: vec![0.0, d, -d, 2.0 * d, -2.0 * d, 3.0 * d],
            approach: ApproachConfig::default(),
            projection: ProjectionConfig::default(),
            time_limit_s: 900.0,
            leg_timeout_s: 180.0,
            keypoint_tolerance: 0.3,
            approach_tolerance: 0.1,
            closer_look_margin: 0.1,
            closer_look_distance: 1.2,
            relocate_threshold: 0.15,
            relocate_gate: 0.6,
            segment: Some(SegmentConfig::default()),
            regions_per_look: 3,
            reject_lookalikes: true,
            lookalike_ratio: 0.5,
        }
    }
}

/// A named room for command parsing and key-point restriction.
#[derive(Debug, Clone, PartialEq)]
pub struct RoomSpec {
    /// Its name.
    pub name: String,
    /// Other names (any language).
    pub synonyms: Vec<String>,
    /// Outline, map frame, metres.
    pub polygon: Vec<(f64, f64)>,
}

/// Chinese names of the usual room words, so "去厨房拿杯子" finds the kitchen.
pub fn default_room_synonyms(name: &str) -> Vec<String> {
    let n = name.to_lowercase();
    let mut out = Vec::new();
    let table: &[(&str, &[&str])] = &[
        ("kitchen", &["厨房"]),
        ("conference room", &["会议室", "meeting room"]),
        ("corridor", &["走廊", "hallway", "hall"]),
        ("reception", &["前台", "接待处", "lobby"]),
        ("open office", &["开放办公区"]),
        ("office", &["办公室"]),
        ("lab", &["实验室", "laboratory"]),
    ];
    for (word, syns) in table {
        if n == *word {
            out.extend(syns.iter().map(|s| s.to_string()));
        } else if let Some(rest) = n.strip_prefix(word) {
            // "office 2" → "办公室2", "2号办公室".
            let num = rest.trim();
            if !num.is_empty() && num.chars().all(|c| c.is_ascii_digit()) {
                for s in syns.iter().filter(|s| !s.is_ascii()) {
                    out.push(format!("{s}{num}"));
                    out.push(format!("{num}号{s}"));
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_unusable_field_is_named() {
        assert_eq!(FetchConfig::default().validate(), Ok(()));
        let named = |edit: fn(&mut FetchConfig)| {
            let mut c = FetchConfig::default();
            edit(&mut c);
            c.validate().map_err(|e| e.field)
        };
        assert_eq!(named(|c| c.time_limit_s = f64::NAN), Err("time_limit_s"));
        assert_eq!(named(|c| c.leg_timeout_s = 0.0), Err("leg_timeout_s"));
        assert_eq!(named(|c| c.keypoint_tolerance = -0.1), Err("keypoint_tolerance"));
        assert_eq!(named(|c| c.approach_tolerance = f64::INFINITY), Err("approach_tolerance"));
        assert_eq!(named(|c| c.relocate_gate = 0.0), Err("relocate_gate"));
        assert_eq!(named(|c| c.closer_look_distance = -1.0), Err("closer_look_distance"));
        assert_eq!(named(|c| c.lookalike_ratio = 1.5), Err("lookalike_ratio"));
        assert_eq!(named(|c| c.closer_look_margin = f32::NAN), Err("closer_look_margin"));
        assert_eq!(named(|c| c.look_headings.clear()), Err("look_headings"));
        assert_eq!(named(|c| c.look_headings.push(f64::NAN)), Err("look_headings"));
        let c = FetchConfig { leg_timeout_s: -3.0, ..Default::default() };
        assert_eq!(c.validate().unwrap_err().to_string(), "leg_timeout_s = -3: must be finite and > 0");
    }
}
