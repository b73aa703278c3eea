//! The `~fetch/*` parameters of the move_base node: mission settings (onto [`FetchConfig`]),
//! camera topics, the knowledge file and the named rooms. Parsed once; a bad value is an error
//! naming the key (the node then runs move_base and refuses fetch goals with that reason).

use crate::fetch::{default_room_synonyms, FetchConfig, RoomSpec, VisitOrder};
use crate::params::{describe, Namespace, Param, ParamError, Value};
use std::path::PathBuf;

/// Everything the fetch server reads from `~fetch`.
#[derive(Debug, Clone)]
pub struct FetchParams {
    /// The mission's settings.
    pub mission: FetchConfig,
    /// `~fetch/color_topic` (default: `camera/color/image_raw`).
    pub color_topic: String,
    /// `~fetch/color_info_topic` (default: `camera/color/camera_info`).
    pub color_info_topic: String,
    /// `~fetch/depth_topic` (default: `camera/depth/image_raw`).
    pub depth_topic: String,
    /// `~fetch/depth_info_topic` (default: `camera/depth/camera_info`).
    pub depth_info_topic: String,
    /// `~fetch/max_image_age`: older images are stale, seconds (default: 1.0).
    pub max_image_age: f64,
    /// `~fetch/capture_timeout`: how long a capture waits for frames newer than the request,
    /// seconds (default: 2.0).
    pub capture_timeout: f64,
    /// `~fetch/knowledge`: the MACK knowledge file (default: the vision cache's default knowledge).
    pub knowledge: Option<PathBuf>,
    /// `~fetch/weights`: the CNN weights (default: the vision cache's EfficientNet-Lite0).
    pub weights: Option<PathBuf>,
    /// `~fetch/rooms`: `[{name, polygon: [[x, y], …], synonyms: […]}]` in the global frame
    /// (default: none).
    pub rooms: Vec<RoomSpec>,
    /// A warning for each key under `~fetch` that is not one of these.
    pub warnings: Vec<String>,
}

/// `"3.5-4.5"`, `[3.5, 4.5]` or one number (m/point).
fn density(p: &Param<'_>) -> Result<(f64, f64), ParamError> {
    let bad = || p.expected("\"min-max\" in m/point (e.g. \"3.5-4.5\") with 0 < min ≤ max");
    let (a, b) = match p.value {
        Value::String(s) => {
            let (a, b) = s.split_once('-').ok_or_else(bad)?;
            (a.trim().parse::<f64>().map_err(|_| bad())?, b.trim().parse::<f64>().map_err(|_| bad())?)
        }
        Value::Sequence(s) if s.len() == 2 => (s[0].as_f64().ok_or_else(bad)?, s[1].as_f64().ok_or_else(bad)?),
        Value::Number(_) => {
            let x = p.f64()?;
            (x, x)
        }
        _ => return Err(bad()),
    };
    if !(a.is_finite() && b.is_finite() && a > 0.0 && a <= b) {
        return Err(bad());
    }
    Ok((a, b))
}

fn rooms(p: &Param<'_>) -> Result<Vec<RoomSpec>, ParamError> {
    let list = p.value.as_sequence().ok_or_else(|| p.expected("a list of {name, polygon}"))?;
    let mut out = Vec::new();
    for (i, r) in list.iter().enumerate() {
        let at = |what: String| ParamError::new(format!("{}[{i}]", p.name), what);
        let name = r.get("name").and_then(Value::as_str).ok_or_else(|| at("has no name".into()))?.to_string();
        let pts =
            r.get("polygon").and_then(Value::as_sequence).ok_or_else(|| at(format!("({name}) has no polygon")))?;
        let mut polygon = Vec::new();
        for v in pts {
            let xy = v.as_sequence().filter(|s| s.len() == 2).and_then(|s| Some((s[0].as_f64()?, s[1].as_f64()?)));
            match xy {
                Some((x, y)) if x.is_finite() && y.is_finite() => polygon.push((x, y)),
                _ => return Err(at(format!("({name}): polygon points must be [x, y], not {}", describe(v)))),
            }
        }
        if polygon.len() < 3 {
            return Err(at(format!("({name}): a polygon needs at least 3 points")));
        }
        let mut synonyms = default_room_synonyms(&name);
        if let Some(s) = r.get("synonyms").and_then(Value::as_sequence) {
            synonyms.extend(s.iter().filter_map(Value::as_str).map(str::to_string));
        }
        out.push(RoomSpec { name, synonyms, polygon });
    }
    Ok(out)
}

/// The keys `~fetch` holds (any other one is a warning).
const KEYS: &[&str] = &[
    "density",
    "optimize",
    "seed",
    "order",
    "look_headings_deg",
    "approach_radius",
    "chassis_radius",
    "approach_step_deg",
    "approach_widen_step",
    "approach_max_radius",
    "min_depth",
    "max_depth",
    "time_limit",
    "leg_timeout",
    "keypoint_tolerance",
    "approach_tolerance",
    "reject_lookalikes",
    "lookalike_ratio",
    "segment_objects",
    "color_topic",
    "color_info_topic",
    "depth_topic",
    "depth_info_topic",
    "max_image_age",
    "capture_timeout",
    "knowledge",
    "weights",
    "rooms",
];

impl FetchParams {
    /// Reads the `fetch` subtree of the node's private parameters (`None`: all defaults); an
    /// error names the key.
    pub fn from_params(tree: Option<&Value>) -> Result<Self, ParamError> {
        let empty = Value::Null;
        let n = Namespace::new("~fetch", tree.unwrap_or(&empty))?;
        let f = |k: &str, d: f64| n.f64_or(k, d);
        let s = |k: &str, d: &'static str| n.str_or(k, d).map(str::to_string);
        let mut m = FetchConfig::default();
        if let Some(p) = n.get("density") {
            (m.keypoints.density_min, m.keypoints.density_max) = density(&p)?;
        }
        m.keypoints.optimize = n.bool_or("optimize", m.keypoints.optimize)?;
        if let Some(p) = n.get("seed") {
            m.keypoints.seed = p.value.as_u64().ok_or_else(|| p.expected("a non-negative integer"))?;
        }
        if let Some(p) = n.get("order") {
            m.order = p.str()?.parse::<VisitOrder>().map_err(|e| p.error(e))?;
        }
        if let Some(p) = n.get("look_headings_deg") {
            m.look_headings = p.f64_list()?.into_iter().map(f64::to_radians).collect();
        }
        m.approach.radius = f("approach_radius", m.approach.radius)?;
        m.approach.chassis_radius = f("chassis_radius", m.approach.chassis_radius)?;
        m.approach.step_deg = f("approach_step_deg", m.approach.step_deg)?;
        m.approach.widen_step = f("approach_widen_step", m.approach.widen_step)?;
        m.approach.max_radius = f("approach_max_radius", m.approach.max_radius)?;
        m.projection.min_depth = f("min_depth", m.projection.min_depth)?;
        m.projection.max_depth = f("max_depth", m.projection.max_depth)?;
        m.time_limit_s = f("time_limit", m.time_limit_s)?;
        m.leg_timeout_s = f("leg_timeout", m.leg_timeout_s)?;
        m.keypoint_tolerance = f("keypoint_tolerance", m.keypoint_tolerance)?;
        m.approach_tolerance = f("approach_tolerance", m.approach_tolerance)?;
        m.reject_lookalikes = n.bool_or("reject_lookalikes", m.reject_lookalikes)?;
        m.lookalike_ratio = f("lookalike_ratio", m.lookalike_ratio as f64)? as f32;
        if !(0.0..=1.0).contains(&m.lookalike_ratio) {
            return Err(ParamError::new(
                n.full("lookalike_ratio"),
                format!("{} must lie in [0, 1]", m.lookalike_ratio),
            ));
        }
        if !n.bool_or("segment_objects", true)? {
            m.segment = None;
        }
        let a = m.approach;
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !(positive(a.radius) && positive(a.chassis_radius) && positive(a.step_deg) && a.max_radius >= a.radius) {
            return Err(ParamError::new(
                n.full("approach_radius"),
                format!(
                    "the approach ring: approach_radius {}, chassis_radius {}, approach_step_deg {} must be > 0 and \
                     approach_max_radius {} ≥ approach_radius",
                    a.radius, a.chassis_radius, a.step_deg, a.max_radius
                ),
            ));
        }
        let path = |k: &str| n.get(k).map(|p| p.str().map(PathBuf::from)).transpose();
        let out = Self {
            mission: m,
            color_topic: s("color_topic", "camera/color/image_raw")?,
            color_info_topic: s("color_info_topic", "camera/color/camera_info")?,
            depth_topic: s("depth_topic", "camera/depth/image_raw")?,
            depth_info_topic: s("depth_info_topic", "camera/depth/camera_info")?,
            max_image_age: f("max_image_age", 1.0)?,
            capture_timeout: f("capture_timeout", 2.0)?,
            knowledge: path("knowledge")?,
            weights: path("weights")?,
            rooms: n.get("rooms").map_or(Ok(Vec::new()), |p| rooms(&p))?,
            warnings: n
                .params()
                .filter(|p| !KEYS.contains(&n.key_of(p)))
                .map(|p| Namespace::unknown(&p, "a fetch"))
                .collect(),
        };
        if !positive(out.max_image_age) {
            return Err(ParamError::new(n.full("max_image_age"), "must be > 0"));
        }
        if out.capture_timeout < 0.0 {
            return Err(ParamError::new(n.full("capture_timeout"), "must be ≥ 0"));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_overrides() {
        let d = FetchParams::from_params(None).unwrap();
        assert_eq!(d.color_topic, "camera/color/image_raw");
        assert_eq!((d.mission.keypoints.density_min, d.mission.keypoints.density_max), (3.5, 4.5));
        let t: Value = crate::params::from_str(
            "{density: '2.5-3.5', optimize: false, seed: 7, approach_radius: 0.8, approach_max_radius: 1.5,
              rooms: [{name: kitchen, polygon: [[0, 0], [4, 0], [4, 3]]}], depth_topic: /kinect/depth}",
        )
        .unwrap();
        let p = FetchParams::from_params(Some(&t)).unwrap();
        assert_eq!((p.mission.keypoints.density_min, p.mission.keypoints.density_max), (2.5, 3.5));
        assert!(!p.mission.keypoints.optimize);
        assert_eq!(p.mission.keypoints.seed, 7);
        assert_eq!(p.mission.approach.radius, 0.8);
        assert_eq!(p.depth_topic, "/kinect/depth");
        assert_eq!(p.rooms[0].name, "kitchen");
        assert!(p.rooms[0].synonyms.contains(&"厨房".to_string()));
    }

    #[test]
    fn bad_values_name_their_key() {
        for (yaml, key) in [
            ("{density: 'dense'}", "~fetch/density"),
            ("{density: '4.5-3.5'}", "~fetch/density"),
            ("{optimize: 3}", "~fetch/optimize"),
            ("{rooms: [{name: a, polygon: [[0, 0]]}]}", "~fetch/rooms[0]"),
            ("{approach_radius: -1}", "approach_radius"),
            ("{color_topic: 5}", "~fetch/color_topic"),
        ] {
            let t: Value = crate::params::from_str(yaml).unwrap();
            let e = FetchParams::from_params(Some(&t)).unwrap_err().to_string();
            assert!(e.contains(key), "{yaml}: {e}");
        }
    }
}
