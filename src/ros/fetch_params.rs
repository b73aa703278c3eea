//! The `~fetch/*` parameters of the move_base node: mission settings (onto [`FetchConfig`]),
//! camera topics, the knowledge file and the named rooms. Parsed once; a bad value is an error
//! naming the key (the node then runs move_base and refuses fetch goals with that reason).

use crate::fetch::{default_room_synonyms, FetchConfig, RoomSpec, VisitOrder};
use serde_yaml::Value;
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
}

fn num(v: &Value, key: &str) -> Result<f64, String> {
    v.as_f64().ok_or_else(|| format!("~fetch/{key} must be a number, not {v:?}"))
}

/// `"3.5-4.5"`, `[3.5, 4.5]` or one number (m/point).
fn density(v: &Value) -> Result<(f64, f64), String> {
    let bad = || format!("~fetch/density must be \"min-max\" in m/point (e.g. \"3.5-4.5\"), not {v:?}");
    let (a, b) = match v {
        Value::String(s) => {
            let (a, b) = s.split_once('-').ok_or_else(bad)?;
            (a.trim().parse::<f64>().map_err(|_| bad())?, b.trim().parse::<f64>().map_err(|_| bad())?)
        }
        Value::Sequence(s) if s.len() == 2 => (s[0].as_f64().ok_or_else(bad)?, s[1].as_f64().ok_or_else(bad)?),
        Value::Number(_) => {
            let x = v.as_f64().ok_or_else(bad)?;
            (x, x)
        }
        _ => return Err(bad()),
    };
    if !(a.is_finite() && b.is_finite() && a > 0.0 && a <= b) {
        return Err(bad());
    }
    Ok((a, b))
}

fn rooms(v: &Value) -> Result<Vec<RoomSpec>, String> {
    let list = v.as_sequence().ok_or("~fetch/rooms must be a list of {name, polygon}")?;
    let mut out = Vec::new();
    for (i, r) in list.iter().enumerate() {
        let name =
            r.get("name").and_then(Value::as_str).ok_or_else(|| format!("~fetch/rooms[{i}] has no name"))?.to_string();
        let pts = r
            .get("polygon")
            .and_then(Value::as_sequence)
            .ok_or_else(|| format!("~fetch/rooms[{i}] ({name}) has no polygon"))?;
        let mut polygon = Vec::new();
        for p in pts {
            let xy = p.as_sequence().filter(|s| s.len() == 2).and_then(|s| Some((s[0].as_f64()?, s[1].as_f64()?)));
            match xy {
                Some((x, y)) if x.is_finite() && y.is_finite() => polygon.push((x, y)),
                _ => return Err(format!("~fetch/rooms[{i}] ({name}): polygon points must be [x, y], not {p:?}")),
            }
        }
        if polygon.len() < 3 {
            return Err(format!("~fetch/rooms[{i}] ({name}): a polygon needs at least 3 points"));
        }
        let mut synonyms = default_room_synonyms(&name);
        if let Some(s) = r.get("synonyms").and_then(Value::as_sequence) {
            synonyms.extend(s.iter().filter_map(Value::as_str).map(str::to_string));
        }
        out.push(RoomSpec { name, synonyms, polygon });
    }
    Ok(out)
}

impl FetchParams {
    /// Reads the `fetch` subtree of the node's private parameters (`None`: all defaults).
    pub fn from_params(tree: Option<&Value>) -> Result<Self, String> {
        let empty = Value::Mapping(Default::default());
        let t = tree.unwrap_or(&empty);
        let get = |k: &str| t.get(k);
        let s = |k: &str, d: &str| -> Result<String, String> {
            match get(k) {
                None => Ok(d.to_string()),
                Some(v) => v.as_str().map(str::to_string).ok_or_else(|| format!("~fetch/{k} must be a string")),
            }
        };
        let f = |k: &str, d: f64| -> Result<f64, String> { get(k).map_or(Ok(d), |v| num(v, k)) };
        let mut m = FetchConfig::default();
        if let Some(v) = get("density") {
            (m.keypoints.density_min, m.keypoints.density_max) = density(v)?;
        }
        if let Some(v) = get("optimize") {
            m.keypoints.optimize = v.as_bool().ok_or("~fetch/optimize must be true or false")?;
        }
        if let Some(v) = get("seed") {
            m.keypoints.seed = v.as_u64().ok_or("~fetch/seed must be a non-negative integer")?;
        }
        if let Some(v) = get("order") {
            m.order = v.as_str().ok_or("~fetch/order must be a string")?.parse::<VisitOrder>()?;
        }
        if let Some(v) = get("look_headings_deg") {
            let s = v.as_sequence().ok_or("~fetch/look_headings_deg must be a list of degrees")?;
            m.look_headings = s
                .iter()
                .map(|d| d.as_f64().map(f64::to_radians).ok_or("~fetch/look_headings_deg must be numbers".to_string()))
                .collect::<Result<_, _>>()?;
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
        if let Some(v) = get("reject_lookalikes") {
            m.reject_lookalikes = v.as_bool().ok_or("~fetch/reject_lookalikes must be true or false")?;
        }
        m.lookalike_ratio = f("lookalike_ratio", m.lookalike_ratio as f64)? as f32;
        if !(0.0..=1.0).contains(&m.lookalike_ratio) {
            return Err(format!("~fetch/lookalike_ratio {} must lie in [0, 1]", m.lookalike_ratio));
        }
        if let Some(v) = get("segment_objects") {
            if !v.as_bool().ok_or("~fetch/segment_objects must be true or false")? {
                m.segment = None;
            }
        }
        let a = m.approach;
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !(positive(a.radius) && positive(a.chassis_radius) && positive(a.step_deg) && a.max_radius >= a.radius) {
            return Err(format!(
                "~fetch approach ring: approach_radius {}, chassis_radius {}, approach_step_deg {} must be > 0 and \
                 approach_max_radius {} ≥ approach_radius",
                a.radius, a.chassis_radius, a.step_deg, a.max_radius
            ));
        }
        let p = |k: &str| -> Result<Option<PathBuf>, String> {
            match get(k) {
                None => Ok(None),
                Some(v) => {
                    v.as_str().map(|s| Some(PathBuf::from(s))).ok_or_else(|| format!("~fetch/{k} must be a path"))
                }
            }
        };
        let out = Self {
            mission: m,
            color_topic: s("color_topic", "camera/color/image_raw")?,
            color_info_topic: s("color_info_topic", "camera/color/camera_info")?,
            depth_topic: s("depth_topic", "camera/depth/image_raw")?,
            depth_info_topic: s("depth_info_topic", "camera/depth/camera_info")?,
            max_image_age: f("max_image_age", 1.0)?,
            capture_timeout: f("capture_timeout", 2.0)?,
            knowledge: p("knowledge")?,
            weights: p("weights")?,
            rooms: get("rooms").map_or(Ok(Vec::new()), rooms)?,
        };
        if !(positive(out.max_image_age) && out.capture_timeout.is_finite() && out.capture_timeout >= 0.0) {
            return Err("~fetch/max_image_age must be > 0 and ~fetch/capture_timeout ≥ 0".into());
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
        let t: Value = serde_yaml::from_str(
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
            let t: Value = serde_yaml::from_str(yaml).unwrap();
            let e = FetchParams::from_params(Some(&t)).unwrap_err();
            assert!(e.contains(key), "{yaml}: {e}");
        }
    }
}
