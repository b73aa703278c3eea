//! md5sums and full definitions of the vendored `msg/` texts, computed the way genmsg does.
//!
//! The `.msg` / `.srv` files under `msg/<pkg>/` are embedded with `include_str!` and processed once,
//! on first use, into a registry cached in a [`OnceLock`]:
//!
//! - md5 text (genmsg's `compute_md5_text`): comments dropped, constants first as
//!   `type NAME=value` in declaration order, then the fields as `type name`, a nested message type
//!   replaced by its own md5 (its array suffix dropped), lines joined by `\n`, trimmed;
//! - md5 of a message: md5 of its md5 text; of a service: md5 of the request's md5 text followed
//!   directly (no separator) by the response's;
//! - full text (genmsg's `compute_full_text`, rospy's `_full_text`, the connection header's
//!   `message_definition`): the type's own text, then for each dependency, depth first in field
//!   order, first occurrence only, a line of 80 `=`, `MSG: pkg/Type` and the dependency's text;
//!   the last newline removed.
//!
//! A service `pkg/Srv` is split at its `---` line into the messages `pkg/SrvRequest` and
//! `pkg/SrvResponse` (genmsg's `load_srv_from_string`), which are registered like any message.

use md5::{Digest, Md5};
use std::collections::HashMap;
use std::sync::OnceLock;

macro_rules! vendored {
    ($ext:literal: $($pkg:ident / $name:ident),* $(,)?) => {
        &[$((
            concat!(stringify!($pkg), "/", stringify!($name)),
            include_str!(concat!(
                env!("CARGO_MANIFEST_DIR"), "/msg/", stringify!($pkg), "/", stringify!($name), ".", $ext
            )),
        )),*]
    };
}

/// ferrobase's own message packages, laid out as ROS packages: `msg/<pkg>/msg/<Type>.msg`
/// (generated from `msg/<pkg>/action/*.action` by actionlib's `genaction.py`).
macro_rules! own {
    ($($pkg:ident / $name:ident),* $(,)?) => {
        &[$((
            concat!(stringify!($pkg), "/", stringify!($name)),
            include_str!(concat!(
                env!("CARGO_MANIFEST_DIR"), "/msg/", stringify!($pkg), "/msg/", stringify!($name), ".msg"
            )),
        )),*]
    };
}

/// Every vendored `.msg`: (`pkg/Type`, verbatim text).
const MESSAGES: &[(&str, &str)] = vendored!("msg":
    std_msgs/Header, std_msgs/String, std_msgs/Empty, std_msgs/Float64,
    std_msgs/Float32MultiArray, std_msgs/MultiArrayLayout, std_msgs/MultiArrayDimension, std_msgs/ColorRGBA,
    geometry_msgs/Point, geometry_msgs/Point32, geometry_msgs/Vector3, geometry_msgs/Quaternion,
    geometry_msgs/Pose, geometry_msgs/PoseStamped, geometry_msgs/PoseArray,
    geometry_msgs/PoseWithCovariance, geometry_msgs/PoseWithCovarianceStamped,
    geometry_msgs/Twist, geometry_msgs/TwistStamped, geometry_msgs/TwistWithCovariance,
    geometry_msgs/Transform, geometry_msgs/TransformStamped,
    geometry_msgs/Polygon, geometry_msgs/PolygonStamped,
    nav_msgs/MapMetaData, nav_msgs/OccupancyGrid, nav_msgs/Odometry, nav_msgs/Path,
    map_msgs/OccupancyGridUpdate,
    sensor_msgs/LaserScan, sensor_msgs/PointField, sensor_msgs/PointCloud2, sensor_msgs/Image,
    sensor_msgs/CameraInfo, sensor_msgs/RegionOfInterest,
    tf2_msgs/TFMessage,
    actionlib_msgs/GoalID, actionlib_msgs/GoalStatus, actionlib_msgs/GoalStatusArray,
    move_base_msgs/MoveBaseGoal, move_base_msgs/MoveBaseActionGoal,
    move_base_msgs/MoveBaseFeedback, move_base_msgs/MoveBaseActionFeedback,
    move_base_msgs/MoveBaseResult, move_base_msgs/MoveBaseActionResult,
    move_base_msgs/RecoveryStatus,
    rosgraph_msgs/Clock,
    visualization_msgs/Marker, visualization_msgs/MarkerArray,
    dynamic_reconfigure/BoolParameter, dynamic_reconfigure/IntParameter, dynamic_reconfigure/StrParameter,
    dynamic_reconfigure/DoubleParameter, dynamic_reconfigure/GroupState, dynamic_reconfigure/Config,
    dynamic_reconfigure/ParamDescription, dynamic_reconfigure/Group, dynamic_reconfigure/ConfigDescription,
);

/// ferrobase's own `.msg` files (not part of any ROS distribution): (`pkg/Type`, text).
const OWN_MESSAGES: &[(&str, &str)] = own!(
    ferrobase_msgs / FetchAction,
    ferrobase_msgs / FetchActionGoal,
    ferrobase_msgs / FetchActionResult,
    ferrobase_msgs / FetchActionFeedback,
    ferrobase_msgs / FetchGoal,
    ferrobase_msgs / FetchResult,
    ferrobase_msgs / FetchFeedback,
);

/// The ROS packages of `OWN_MESSAGES`.
pub const OWN_PACKAGES: &[&str] = &["ferrobase_msgs"];

/// Every vendored `.srv`: (`pkg/Type`, verbatim text).
const SERVICES: &[(&str, &str)] = vendored!("srv": nav_msgs/GetPlan, nav_msgs/GetMap, nav_msgs/SetMap, nav_msgs/LoadMap, std_srvs/Empty,
        dynamic_reconfigure/Reconfigure);

/// The types genmsg treats as builtin (`BUILTIN_TYPES`).
const BUILTINS: &[&str] = &[
    "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "float32", "float64", "string", "bool",
    "char", "byte", "time", "duration",
];

/// One parsed message (genmsg's `MsgSpec`, what the md5 and full text need).
struct Spec {
    /// The text the spec was loaded from (verbatim for a `.msg`; one half of a `.srv`).
    text: String,
    /// `type NAME=value` lines.
    constants: Vec<String>,
    /// (resolved type, with any array suffix; name).
    fields: Vec<(String, String)>,
}

/// What is computed for each type.
struct Entry {
    md5: String,
    md5_text: String,
    definition: Option<String>,
}

struct Registry {
    entries: HashMap<String, Entry>,
    messages: Vec<&'static str>,
    services: Vec<&'static str>,
}

fn bare(ty: &str) -> &str {
    ty.split('[').next().unwrap_or(ty)
}

fn is_builtin(ty: &str) -> bool {
    BUILTINS.contains(&ty)
}

fn strip_comment(line: &str) -> &str {
    line.split('#').next().unwrap_or("").trim()
}

/// genmsg's `load_msg_from_string` (what of it the md5 and full text depend on).
fn parse(full_name: &str, text: &str) -> Result<Spec, String> {
    let package = full_name.split('/').next().unwrap_or("");
    let (mut constants, mut fields) = (Vec::new(), Vec::new());
    for orig in text.split('\n') {
        let clean = strip_comment(orig);
        if clean.is_empty() {
            continue;
        }
        let words: Vec<&str> = clean.split(' ').map(str::trim).filter(|s| !s.is_empty()).collect();
        if clean.contains('=') {
            // _load_constant_line
            let ty = words[0];
            let (name, val) = if ty == "string" {
                // everything right of '=' is the value, comments included; the name is not stripped
                let idx = orig.find('=').ok_or_else(|| format!("{full_name}: bad constant {orig:?}"))?;
                let start = orig.find(' ').map_or(0, |i| i + 1).min(idx);
                (orig[start..idx].to_string(), orig[idx + 1..].trim().to_string())
            } else {
                let rest = words[1..].join(" ");
                let parts: Vec<&str> = rest.split('=').map(str::trim).collect();
                if parts.len() != 2 {
                    return Err(format!("{full_name}: bad constant {orig:?}"));
                }
                (parts[0].to_string(), parts[1].to_string())
            };
            constants.push(format!("{ty} {name}={val}"));
        } else {
            // _load_field_line
            let [ty, name] = words[..] else {
                return Err(format!("{full_name}: bad field {orig:?}"));
            };
            let ty = if ty.contains('/') {
                ty.to_string()
            } else if ty == "Header" {
                "std_msgs/Header".to_string()
            } else if is_builtin(bare(ty)) {
                ty.to_string()
            } else {
                format!("{package}/{ty}")
            };
            fields.push((ty, name.to_string()));
        }
    }
    Ok(Spec { text: text.to_string(), constants, fields })
}

/// genmsg's `load_srv_from_string`: (request text, response text).
fn split_service(text: &str) -> (String, String) {
    let (mut req, mut resp) = (String::new(), String::new());
    let mut into_response = false;
    for line in text.split('\n') {
        if line.starts_with("---") {
            into_response = true;
        } else {
            let out = if into_response { &mut resp } else { &mut req };
            out.push_str(line);
            out.push('\n');
        }
    }
    (req, resp)
}

fn hex_md5(text: &str) -> String {
    Md5::digest(text.as_bytes()).iter().map(|b| format!("{b:02x}")).collect()
}

/// The direct dependencies of a spec, in field order, repeats included (genmsg's `get_depends`).
fn depends(spec: &Spec) -> impl Iterator<Item = &str> {
    spec.fields.iter().map(|(ty, _)| bare(ty)).filter(|t| !is_builtin(t))
}

/// (md5 text, md5) of `name`, memoised in `done`.
fn md5_of(
    name: &str,
    specs: &HashMap<String, Spec>,
    done: &mut HashMap<String, (String, String)>,
    stack: &mut Vec<String>,
) -> Result<(String, String), String> {
    if let Some(d) = done.get(name) {
        return Ok(d.clone());
    }
    if stack.iter().any(|s| s == name) {
        return Err(format!("{name}: recursive definition"));
    }
    let spec = specs.get(name).ok_or_else(|| format!("{name}: not vendored (msg/{name}.msg missing)"))?;
    stack.push(name.to_string());
    let mut lines = spec.constants.clone();
    for (ty, field) in &spec.fields {
        if is_builtin(bare(ty)) {
            lines.push(format!("{ty} {field}"));
        } else {
            let (_, sub) = md5_of(bare(ty), specs, done, stack)?;
            lines.push(format!("{sub} {field}"));
        }
    }
    stack.pop();
    let text = lines.join("\n").trim().to_string();
    let out = (text.clone(), hex_md5(&text));
    done.insert(name.to_string(), out.clone());
    Ok(out)
}

/// genmsg's `get_all_depends`: depth first, in field order, repeats included.
fn all_depends<'a>(name: &'a str, specs: &'a HashMap<String, Spec>, out: &mut Vec<&'a str>, depth: usize) {
    let Some(spec) = specs.get(name) else { return };
    if depth > 64 {
        return; // recursion is reported by md5_of
    }
    for d in depends(spec) {
        out.push(d);
        all_depends(d, specs, out, depth + 1);
    }
}

/// genmsg's `compute_full_text`.
fn full_text(name: &str, specs: &HashMap<String, Spec>) -> String {
    let mut deps = Vec::new();
    all_depends(name, specs, &mut deps, 0);
    let mut unique: Vec<&str> = Vec::new();
    for d in deps {
        if !unique.contains(&d) {
            unique.push(d);
        }
    }
    let mut out = String::new();
    out.push_str(&specs[name].text);
    out.push('\n');
    for d in unique {
        out.push_str(&"=".repeat(80));
        out.push('\n');
        out.push_str("MSG: ");
        out.push_str(d);
        out.push('\n');
        out.push_str(&specs[d].text);
        out.push('\n');
    }
    out.pop();
    out
}

fn build() -> Result<Registry, String> {
    let mut specs = HashMap::new();
    let mut messages = Vec::new();
    for &(name, text) in MESSAGES.iter().chain(OWN_MESSAGES) {
        specs.insert(name.to_string(), parse(name, text)?);
        messages.push(name);
    }
    let mut services = Vec::new();
    for &(name, text) in SERVICES {
        let (req, resp) = split_service(text);
        specs.insert(format!("{name}Request"), parse(&format!("{name}Request"), &req)?);
        specs.insert(format!("{name}Response"), parse(&format!("{name}Response"), &resp)?);
        services.push(name);
    }
    let mut done = HashMap::new();
    let mut entries = HashMap::new();
    for name in specs.keys() {
        let (md5_text, md5) = md5_of(name, &specs, &mut done, &mut Vec::new())?;
        entries.insert(name.clone(), Entry { md5, md5_text, definition: Some(full_text(name, &specs)) });
    }
    for &name in &services {
        let req = &entries[&format!("{name}Request")];
        let resp = &entries[&format!("{name}Response")];
        let md5_text = format!("{}{}", req.md5_text, resp.md5_text);
        entries.insert(name.to_string(), Entry { md5: hex_md5(&md5_text), md5_text, definition: None });
    }
    Ok(Registry { entries, messages, services })
}

fn registry() -> &'static Registry {
    static REGISTRY: OnceLock<Registry> = OnceLock::new();
    // The vendored texts are fixed at build time and checked by the tests: failing here is a bug.
    REGISTRY.get_or_init(|| build().unwrap_or_else(|e| panic!("vendored ROS definitions: {e}")))
}

/// The md5sum of a vendored message (`pkg/Type`, including `pkg/SrvRequest` / `pkg/SrvResponse`)
/// or service (`pkg/Srv`), as ROS computes it; `None` for a type not vendored under `msg/`.
pub fn md5sum(type_name: &str) -> Option<&'static str> {
    registry().entries.get(type_name).map(|e| e.md5.as_str())
}

/// The text the md5sum is the md5 of (genmsg's `compute_md5_text`; for a service, the request's
/// and the response's concatenated), for diagnosing a mismatch.
pub fn md5_text(type_name: &str) -> Option<&'static str> {
    registry().entries.get(type_name).map(|e| e.md5_text.as_str())
}

/// The full definition of a vendored message (rospy's `_full_text`, the `message_definition` of
/// a connection header); `None` for a service itself or a type not vendored.
pub fn definition(type_name: &str) -> Option<&'static str> {
    registry().entries.get(type_name).and_then(|e| e.definition.as_deref())
}

/// The verbatim text of a vendored `.msg` or `.srv` (`pkg/Type`).
pub fn source(type_name: &str) -> Option<&'static str> {
    MESSAGES.iter().chain(OWN_MESSAGES).chain(SERVICES).find(|(n, _)| *n == type_name).map(|(_, t)| *t)
}

/// Every vendored message type (`pkg/Type`, `.msg` files only), in a fixed order.
pub fn message_types() -> &'static [&'static str] {
    &registry().messages
}

/// Every vendored service type (`pkg/Srv`), in a fixed order.
pub fn service_types() -> &'static [&'static str] {
    &registry().services
}

/// [`md5sum`] of a type the crate implements (its definition is vendored by construction).
pub(crate) fn expect_md5(type_name: &'static str) -> &'static str {
    md5sum(type_name).unwrap_or_else(|| panic!("{type_name} is not vendored under msg/"))
}

/// [`definition`] of a message type the crate implements.
pub(crate) fn expect_definition(type_name: &'static str) -> &'static str {
    definition(type_name).unwrap_or_else(|| panic!("{type_name} is not vendored under msg/"))
}
