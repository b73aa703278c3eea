//! dynamic_reconfigure servers, as the C++ `dynamic_reconfigure::Server` runs them: a node's
//! namespace gets `set_parameters` (`dynamic_reconfigure/Reconfigure`), a latched
//! `parameter_descriptions` (`ConfigDescription`) and a latched `parameter_updates` (`Config`), so
//! `rqt_reconfigure`, `dynparam` and `dynamic_reconfigure.client` work with ferrobase's nodes.
//!
//! The descriptions are the navigation stack's own `.cfg` files, as their generator produces them
//! (names, types, levels, descriptions, defaults, bounds, enums), shipped in `cfg/` as
//! [`ConfigSpec`] YAML. The server follows the C++ one:
//! - at start, every parameter is read from the parameter server (a missing one, or one of the
//!   wrong type, keeps the default; an int is taken for a double), clamped to its bounds, and all
//!   are written back;
//! - a `set_parameters` request changes the parameters it names (in the list of their type; others
//!   keep their values), clamps ints and doubles to their bounds, applies `restore_defaults` (the
//!   navigation nodes that have it go back to the values they started with), writes every value back to the
//!   parameter server, publishes `parameter_updates` and answers the whole configuration;
//! - unlike the C++ server, a non-finite double is refused (the service fails with the reason) and
//!   the node may refuse a change that does not make a valid configuration (its `validate`), so a
//!   bad value never reaches the running node.
//!
//! The node applies accepted changes at its next cycle ([`ReconfigureServer::take_change`]).

use super::master::from_yaml;
use super::msgs::dynamic_reconfigure as dr;
use super::node::{Node, NodeError};
use super::tcpros::Publisher;
use crate::sync::LockExt;
use serde::Deserialize;
use std::sync::{Arc, Mutex, MutexGuard};

/// A parameter's type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ParamType {
    /// `bool_t`.
    Bool,
    /// `int_t` (int32).
    Int,
    /// `double_t`.
    Double,
    /// `str_t`.
    Str,
}

impl ParamType {
    fn name(self) -> &'static str {
        match self {
            ParamType::Bool => "bool",
            ParamType::Int => "int",
            ParamType::Double => "double",
            ParamType::Str => "str",
        }
    }
}

/// A parameter value.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// A bool.
    Bool(bool),
    /// An int32.
    Int(i32),
    /// A double.
    Double(f64),
    /// A string.
    Str(String),
}

impl ParamValue {
    /// The value as YAML (for the node's parameter tree).
    pub fn to_yaml(&self) -> crate::params::Value {
        match self {
            ParamValue::Bool(b) => crate::params::Value::Bool(*b),
            ParamValue::Int(i) => crate::params::Value::Number((*i).into()),
            ParamValue::Double(d) => crate::params::Value::Number((*d).into()),
            ParamValue::Str(s) => crate::params::Value::String(s.clone()),
        }
    }

    /// A YAML value as a parameter of type `ty`, as roscpp's `getParam` converts: an int is taken
    /// for a double, nothing else changes type.
    pub fn from_yaml(ty: ParamType, v: &crate::params::Value) -> Option<Self> {
        match ty {
            ParamType::Bool => v.as_bool().map(ParamValue::Bool),
            ParamType::Int => v.as_i64().and_then(|i| i32::try_from(i).ok()).map(ParamValue::Int),
            ParamType::Double => v.as_f64().map(ParamValue::Double),
            ParamType::Str => v.as_str().map(|s| ParamValue::Str(s.to_string())),
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
struct RawValue(crate::params::Value);

/// One parameter of a `.cfg`.
#[derive(Debug, Clone)]
pub struct ParamSpec {
    /// Name.
    pub name: String,
    /// Type.
    pub ty: ParamType,
    /// Level bits.
    pub level: u32,
    /// Description.
    pub description: String,
    /// Enum description (Python repr), or empty.
    pub edit_method: String,
    /// Default.
    pub default: ParamValue,
    /// Minimum.
    pub min: ParamValue,
    /// Maximum.
    pub max: ParamValue,
    /// The id of its group.
    pub group: i32,
}

/// A group of a `.cfg` (the top one is `Default`, id 0).
#[derive(Debug, Clone, Deserialize)]
pub struct GroupSpec {
    /// Name.
    pub name: String,
    /// Type (`""`, `collapse`, `tab`…).
    #[serde(rename = "type", default)]
    pub ty: String,
    /// Parent id.
    pub parent: i32,
    /// Id.
    pub id: i32,
    /// Initial state.
    #[serde(default = "yes")]
    pub state: bool,
}

fn yes() -> bool {
    true
}

#[derive(Debug, Deserialize)]
struct RawParam {
    name: String,
    #[serde(rename = "type")]
    ty: ParamType,
    level: u32,
    description: String,
    #[serde(default)]
    edit_method: String,
    default: RawValue,
    min: RawValue,
    max: RawValue,
    #[serde(default)]
    group: i32,
}

#[derive(Debug, Deserialize)]
struct RawSpec {
    name: String,
    groups: Vec<GroupSpec>,
    parameters: Vec<RawParam>,
}

/// Why a shipped description could not be read (a bug in `cfg/`, found by the tests).
#[derive(Debug, thiserror::Error)]
#[error("dynamic_reconfigure description {name}: {why}")]
pub struct SpecError {
    name: String,
    why: String,
}

/// A `.cfg` file's description: groups and parameters in declaration order.
#[derive(Debug, Clone)]
pub struct ConfigSpec {
    /// The config's name (`MoveBase`, `DWAPlanner`…).
    pub name: String,
    /// Groups, `Default` first.
    pub groups: Vec<GroupSpec>,
    /// Parameters.
    pub params: Vec<ParamSpec>,
}

/// The descriptions ferrobase serves, from `cfg/` (name, YAML).
const SHIPPED: &[(&str, &str)] = &[
    ("MoveBase", include_str!("../../cfg/MoveBase.yaml")),
    ("DWAPlanner", include_str!("../../cfg/DWAPlanner.yaml")),
    ("BaseLocalPlanner", include_str!("../../cfg/BaseLocalPlanner.yaml")),
    ("GlobalPlanner", include_str!("../../cfg/GlobalPlanner.yaml")),
    ("Costmap2D", include_str!("../../cfg/Costmap2D.yaml")),
    ("ObstaclePlugin", include_str!("../../cfg/ObstaclePlugin.yaml")),
    ("VoxelPlugin", include_str!("../../cfg/VoxelPlugin.yaml")),
    ("InflationPlugin", include_str!("../../cfg/InflationPlugin.yaml")),
    ("GenericPlugin", include_str!("../../cfg/GenericPlugin.yaml")),
    ("AMCL", include_str!("../../cfg/AMCL.yaml")),
];

impl ConfigSpec {
    /// Parses a description (the `cfg/*.yaml` format).
    pub fn from_yaml(text: &str) -> Result<Self, SpecError> {
        let raw: RawSpec =
            crate::params::from_str(text).map_err(|e| SpecError { name: "?".into(), why: e.to_string() })?;
        let err = |why: String| SpecError { name: raw.name.clone(), why };
        if raw.groups.first().map(|g| g.id) != Some(0) {
            return Err(err("the first group must be Default (id 0)".into()));
        }
        let mut params = Vec::with_capacity(raw.parameters.len());
        for p in &raw.parameters {
            let val = |v: &RawValue, what: &str| {
                ParamValue::from_yaml(p.ty, &v.0)
                    .ok_or_else(|| err(format!("{}: {what} {:?} is not a {}", p.name, v.0, p.ty.name())))
            };
            if !raw.groups.iter().any(|g| g.id == p.group) {
                return Err(err(format!("{}: no group {}", p.name, p.group)));
            }
            params.push(ParamSpec {
                name: p.name.clone(),
                ty: p.ty,
                level: p.level,
                description: p.description.clone(),
                edit_method: p.edit_method.clone(),
                default: val(&p.default, "default")?,
                min: val(&p.min, "min")?,
                max: val(&p.max, "max")?,
                group: p.group,
            });
        }
        Ok(Self { name: raw.name, groups: raw.groups, params })
    }

    /// A shipped description by its name (`MoveBase`, `DWAPlanner`, `BaseLocalPlanner`,
    /// `GlobalPlanner`, `Costmap2D`, `ObstaclePlugin`, `VoxelPlugin`, `InflationPlugin`,
    /// `GenericPlugin`, `AMCL`).
    pub fn shipped(name: &str) -> Result<Self, SpecError> {
        let (_, text) = SHIPPED
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| SpecError { name: name.into(), why: "not shipped".into() })?;
        Self::from_yaml(text)
    }

    /// The names of the shipped descriptions.
    pub fn shipped_names() -> impl Iterator<Item = &'static str> {
        SHIPPED.iter().map(|(n, _)| *n)
    }

    /// The parameter called `name`.
    pub fn param(&self, name: &str) -> Option<&ParamSpec> {
        self.params.iter().find(|p| p.name == name)
    }

    /// The defaults, in declaration order.
    pub fn defaults(&self) -> Vec<ParamValue> {
        self.params.iter().map(|p| p.default.clone()).collect()
    }

    fn group_states(&self) -> Vec<dr::GroupState> {
        self.groups
            .iter()
            .map(|g| dr::GroupState { name: g.name.clone(), state: g.state, id: g.id, parent: g.parent })
            .collect()
    }

    /// A `Config` of `values` (one per parameter, in order), with the group states.
    pub fn config(&self, values: &[ParamValue]) -> dr::Config {
        let mut c = dr::Config { groups: self.group_states(), ..Default::default() };
        for (p, v) in self.params.iter().zip(values) {
            let name = p.name.clone();
            match v {
                ParamValue::Bool(value) => c.bools.push(dr::BoolParameter { name, value: *value }),
                ParamValue::Int(value) => c.ints.push(dr::IntParameter { name, value: *value }),
                ParamValue::Double(value) => c.doubles.push(dr::DoubleParameter { name, value: *value }),
                ParamValue::Str(value) => c.strs.push(dr::StrParameter { name, value: value.clone() }),
            }
        }
        c
    }

    /// The `ConfigDescription` a C++ node publishes for this `.cfg`.
    pub fn description(&self) -> dr::ConfigDescription {
        let groups = self
            .groups
            .iter()
            .map(|g| dr::Group {
                name: g.name.clone(),
                r#type: g.ty.clone(),
                parameters: self
                    .params
                    .iter()
                    .filter(|p| p.group == g.id)
                    .map(|p| dr::ParamDescription {
                        name: p.name.clone(),
                        r#type: p.ty.name().into(),
                        level: p.level,
                        description: p.description.clone(),
                        edit_method: p.edit_method.clone(),
                    })
                    .collect(),
                parent: g.parent,
                id: g.id,
            })
            .collect();
        let pick = |f: fn(&ParamSpec) -> &ParamValue| self.params.iter().map(f).cloned().collect::<Vec<_>>();
        dr::ConfigDescription {
            groups,
            max: self.config(&pick(|p| &p.max)),
            min: self.config(&pick(|p| &p.min)),
            dflt: self.config(&pick(|p| &p.default)),
        }
    }

    /// `value` clamped to `p`'s bounds (ints and doubles; NaN passes, as in dynamic_reconfigure).
    fn clamp(p: &ParamSpec, value: ParamValue) -> ParamValue {
        match (value, &p.min, &p.max) {
            (ParamValue::Int(v), ParamValue::Int(lo), ParamValue::Int(hi)) => ParamValue::Int(v.min(*hi).max(*lo)),
            (ParamValue::Double(v), ParamValue::Double(lo), ParamValue::Double(hi)) => ParamValue::Double(if v > *hi {
                *hi
            } else if v < *lo {
                *lo
            } else {
                v
            }),
            (v, _, _) => v,
        }
    }

    /// The values `request` sets on top of `current`, clamped, with `restore_defaults` applied
    /// (back to `initial`, the values the server started with, as move_base, the planners and
    /// costmap_2d do); and which parameters changed. A non-finite double is refused.
    pub fn apply_request(
        &self,
        current: &[ParamValue],
        initial: &[ParamValue],
        request: &dr::Config,
    ) -> Result<(Vec<ParamValue>, Vec<String>), String> {
        let mut next = current.to_vec();
        for (i, p) in self.params.iter().enumerate() {
            let given = match p.ty {
                ParamType::Bool => {
                    request.bools.iter().rev().find(|x| x.name == p.name).map(|x| ParamValue::Bool(x.value))
                }
                ParamType::Int => {
                    request.ints.iter().rev().find(|x| x.name == p.name).map(|x| ParamValue::Int(x.value))
                }
                ParamType::Double => {
                    request.doubles.iter().rev().find(|x| x.name == p.name).map(|x| ParamValue::Double(x.value))
                }
                ParamType::Str => {
                    request.strs.iter().rev().find(|x| x.name == p.name).map(|x| ParamValue::Str(x.value.clone()))
                }
            };
            let Some(v) = given else { continue };
            if let ParamValue::Double(d) = v {
                if !d.is_finite() {
                    return Err(format!("{}: {d} is not a finite number", p.name));
                }
            }
            next[i] = Self::clamp(p, v);
        }
        if let Some(i) = self.params.iter().position(|p| p.name == "restore_defaults") {
            if next[i] == ParamValue::Bool(true) {
                next = initial.to_vec();
                next[i] = ParamValue::Bool(false);
            }
        }
        let changed =
            self.params.iter().zip(current.iter().zip(&next)).filter(|(_, (a, b))| a != b).map(|(p, _)| p.name.clone());
        Ok((next.clone(), changed.collect()))
    }

    /// Initial values from a parameter tree (the server's namespace as YAML): each parameter of
    /// the right type, else its default; clamped.
    pub fn initial(&self, tree: Option<&crate::params::Value>) -> Vec<ParamValue> {
        self.params
            .iter()
            .map(|p| {
                let v = tree.and_then(|t| t.get(&p.name)).and_then(|v| ParamValue::from_yaml(p.ty, v));
                Self::clamp(p, v.unwrap_or_else(|| p.default.clone()))
            })
            .collect()
    }
}

/// A change accepted by a server, for the node to apply at its next cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// Every parameter's value now, by name, in declaration order.
    pub values: Vec<(String, ParamValue)>,
    /// The names of those that changed (since the last change was taken).
    pub changed: Vec<String>,
}

/// Checks a proposed configuration (name, value) before it is accepted; the error is the
/// service's answer.
pub type Validate = dyn Fn(&[(String, ParamValue)]) -> Result<(), String> + Send + Sync;

struct State {
    initial: Vec<ParamValue>,
    values: Vec<ParamValue>,
    pending: Vec<String>,
}

struct Shared {
    spec: ConfigSpec,
    ns: String,
    state: Mutex<State>,
    updates: Publisher<dr::Config>,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.locked()
    }

    fn named(&self, values: &[ParamValue]) -> Vec<(String, ParamValue)> {
        self.spec.params.iter().map(|p| p.name.clone()).zip(values.iter().cloned()).collect()
    }
}

/// One dynamic_reconfigure server (a namespace of a node).
#[derive(Clone)]
pub struct ReconfigureServer {
    shared: Arc<Shared>,
}

impl ReconfigureServer {
    /// Serves `spec` at `ns` (`~`, `~DWAPlannerROS`, `~global_costmap/inflation_layer`…): takes
    /// the initial values from `initial` (the namespace's parameters as the node read them; the
    /// parameter server's when `None`), writes them back, publishes the description and the
    /// values, and answers `set_parameters` (each accepted request passes `validate`).
    pub fn start(
        node: &Arc<Node>,
        ns: &str,
        spec: ConfigSpec,
        initial: Option<&crate::params::Value>,
        validate: Box<Validate>,
    ) -> Result<Self, NodeError> {
        let ns = ns.trim_end_matches('/').to_string();
        let key = |name: &str| if ns.is_empty() || ns == "~" { format!("~{name}") } else { format!("{ns}/{name}") };
        let from_server = if initial.is_none() { node.param(ns.as_str()) } else { None };
        let values = spec.initial(initial.or(from_server.as_ref()));
        let descriptions: Publisher<dr::ConfigDescription> = node.advertise(&key("parameter_descriptions"), 1, true)?;
        descriptions.publish(&spec.description());
        let updates: Publisher<dr::Config> = node.advertise(&key("parameter_updates"), 1, true)?;
        let shared = Arc::new(Shared {
            spec,
            ns: node.resolve(&key("")).trim_end_matches('/').to_string(),
            state: Mutex::new(State { initial: values.clone(), values, pending: Vec::new() }),
            updates,
        });
        let server = Self { shared: shared.clone() };
        server.publish_and_store(node, &shared.lock().values.clone());
        let (sh, weak) = (shared.clone(), Arc::downgrade(node));
        node.advertise_service::<dr::Reconfigure>(&key("set_parameters"), move |req| {
            let mut st = sh.lock();
            let (next, changed) = sh.spec.apply_request(&st.values, &st.initial, &req.config)?;
            validate(&sh.named(&next)).map_err(|e| format!("{}: refused: {e}", sh.ns))?;
            st.values = next.clone();
            for c in changed {
                if !st.pending.contains(&c) {
                    st.pending.push(c);
                }
            }
            drop(st);
            if let Some(node) = weak.upgrade() {
                Self { shared: sh.clone() }.publish_and_store(&node, &next);
            }
            Ok(dr::ReconfigureResponse { config: sh.spec.config(&next) })
        })?;
        Ok(server)
    }

    /// Writes every value to the parameter server (as `__toServer__`) and publishes them.
    fn publish_and_store(&self, node: &Node, values: &[ParamValue]) {
        let s = &self.shared;
        for (p, v) in s.spec.params.iter().zip(values) {
            let key = format!("{}/{}", s.ns, p.name);
            if let Err(e) = node.master().set_param(&key, &from_yaml(&v.to_yaml())) {
                eprintln!("ferrobase: dynamic_reconfigure {}: setting {key}: {e}", s.ns);
            }
        }
        s.updates.publish(&s.spec.config(values));
    }

    /// The resolved namespace served.
    pub fn namespace(&self) -> &str {
        &self.shared.ns
    }

    /// Every parameter's current value.
    pub fn values(&self) -> Vec<(String, ParamValue)> {
        let st = self.shared.lock();
        self.shared.named(&st.values)
    }

    /// The change accepted since the last call, if any.
    pub fn take_change(&self) -> Option<Change> {
        let mut st = self.shared.lock();
        if st.pending.is_empty() {
            return None;
        }
        let changed = std::mem::take(&mut st.pending);
        Some(Change { values: self.shared.named(&st.values), changed })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_description_parses_with_the_generators_bounds() {
        for name in ConfigSpec::shipped_names() {
            let s = ConfigSpec::shipped(name).unwrap();
            assert_eq!(s.name, name);
            assert!(!s.params.is_empty(), "{name}");
            for p in &s.params {
                match (&p.min, &p.max) {
                    (ParamValue::Bool(lo), ParamValue::Bool(hi)) => assert!(!lo && *hi, "{name}/{}", p.name),
                    (ParamValue::Str(lo), ParamValue::Str(hi)) => assert!(lo.is_empty() && hi.is_empty()),
                    (lo, hi) => {
                        assert!(
                            ConfigSpec::clamp(p, p.default.clone()) == p.default,
                            "{name}/{}: {lo:?}..{hi:?}",
                            p.name
                        )
                    }
                }
            }
            let d = s.description();
            assert_eq!(d.groups[0].name, "Default");
            assert_eq!(d.groups.iter().map(|g| g.parameters.len()).sum::<usize>(), s.params.len());
            let n = |c: &dr::Config| c.bools.len() + c.ints.len() + c.doubles.len() + c.strs.len();
            assert_eq!((n(&d.max), n(&d.min), n(&d.dflt)), (s.params.len(), s.params.len(), s.params.len()));
        }
    }

    #[test]
    fn a_request_changes_what_it_names_clamped_and_restore_defaults_restores() {
        let s = ConfigSpec::shipped("DWAPlanner").unwrap();
        let cur = s.initial(None);
        let req = dr::Config {
            doubles: vec![
                dr::DoubleParameter { name: "max_vel_x".into(), value: 0.3 },
                dr::DoubleParameter { name: "sim_time".into(), value: -5.0 },
            ],
            // an int in the list of another type is not the parameter
            ints: vec![dr::IntParameter { name: "max_vel_x".into(), value: 9 }],
            ..Default::default()
        };
        let (next, changed) = s.apply_request(&cur, &cur, &req).unwrap();
        let get = |v: &[ParamValue], n: &str| v[s.params.iter().position(|p| p.name == n).unwrap()].clone();
        assert_eq!(get(&next, "max_vel_x"), ParamValue::Double(0.3));
        let sim_min = s.param("sim_time").unwrap().min.clone();
        assert_eq!(get(&next, "sim_time"), sim_min);
        assert!(changed.contains(&"max_vel_x".to_string()));
        let nan = dr::Config {
            doubles: vec![dr::DoubleParameter { name: "max_vel_x".into(), value: f64::NAN }],
            ..Default::default()
        };
        assert!(s.apply_request(&next, &cur, &nan).unwrap_err().contains("max_vel_x"));
        let restore = dr::Config {
            bools: vec![dr::BoolParameter { name: "restore_defaults".into(), value: true }],
            ..Default::default()
        };
        let (back, _) = s.apply_request(&next, &cur, &restore).unwrap();
        assert_eq!(back, cur);
    }

    #[test]
    fn initial_values_come_from_the_tree_with_roscpp_conversions_and_clamping() {
        let s = ConfigSpec::shipped("InflationPlugin").unwrap();
        let tree: crate::params::Value =
            crate::params::from_str("{inflation_radius: 1, cost_scaling_factor: -3.0, enabled: 'yes'}").unwrap();
        let v = s.initial(Some(&tree));
        let get = |n: &str| v[s.params.iter().position(|p| p.name == n).unwrap()].clone();
        assert_eq!(get("inflation_radius"), ParamValue::Double(1.0), "an int is taken for a double");
        assert_eq!(get("cost_scaling_factor"), s.param("cost_scaling_factor").unwrap().min, "clamped");
        assert_eq!(get("enabled"), s.param("enabled").unwrap().default, "a string is no bool");
    }
}
