//! The move_base node's dynamic_reconfigure servers, where the C++ nodes serve them, and how an
//! accepted change reaches the running stack.
//!
//! Servers: `~` (`MoveBase`), `~DWAPlannerROS` (`DWAPlanner`) or `~TrajectoryPlannerROS`
//! (`BaseLocalPlanner`) for the local planner in use, `~GlobalPlanner` (`GlobalPlanner`) when
//! `global_planner/GlobalPlanner` plans (navfn has none), `~global_costmap` and `~local_costmap`
//! (`Costmap2D`) and each of their layers, `~<costmap>/<layer>` (`ObstaclePlugin`,
//! `VoxelPlugin`, `InflationPlugin`, `GenericPlugin` for a static layer).
//!
//! A request to move_base, a planner or a costmap is checked before it is accepted: its values
//! are written into a copy of the node's parameter tree, which must still read as a stack
//! ([`StackConfig::from_params`]); otherwise the service fails with the reason. Accepted values
//! go into the tree. A layer's values are applied to that layer's settings directly, as the C++
//! layer callbacks copy them into the layer (costmap_2d copied the costmap-level keys into each
//! layer's namespace once, at start, so reading the tree again would not see them). At its next
//! cycle the control loop takes the new settings ([`NavReconfigure::poll`]) and [`apply`] hands
//! what changed to the executive and the costmaps, the way the C++ callbacks do (new planner or
//! controller settings, resize unless a static map locks the size, a new footprint, layer
//! settings with re-inflation).

use super::node::{Node, NodeError};
use super::reconfigure::{ConfigSpec, ParamValue, ReconfigureServer};
use crate::costmap::config::{CombinationMethod, CostmapConfig, FootprintSpec, PluginConfig};
use crate::costmap::{GridGeometry, LayeredCostmap};
use crate::kinematics::{Kinematics, WheelLimits};
use crate::navigation::{Executive, LocalPlanner, StackConfig, StackDefaults};
use crate::params::{Mapping, Value};
use crate::planning::PlannerKind;
use crate::sync::LockExt;
use std::sync::{Arc, Mutex};

/// Where a server's values go.
#[derive(Debug, Clone, PartialEq)]
enum Target {
    /// Into the parameter tree at this path (move_base, a planner, a costmap).
    Tree(Vec<String>),
    /// Onto the settings of layer `name` of costmap `costmap` (0 global, 1 local).
    Layer(usize, String),
}

/// The servers of one move_base node, over its parameter tree.
pub struct NavReconfigure {
    tree: Arc<Mutex<Value>>,
    servers: Vec<(Target, ReconfigureServer)>,
    /// Every layer value set so far, by (costmap, layer).
    layer_values: Mutex<Vec<LayerValues>>,
}

/// The values set on one layer: (costmap, layer name, values).
type LayerValues = (usize, String, Vec<(String, ParamValue)>);

/// `cfg` with a layer server's `values` (its `.cfg`'s names) applied.
fn layer_with(cfg: &PluginConfig, values: &[(String, ParamValue)]) -> PluginConfig {
    let mut cfg = cfg.clone();
    for (k, v) in values {
        match (&mut cfg, k.as_str(), v) {
            (PluginConfig::Static(_, c), "enabled", ParamValue::Bool(b)) => c.enabled = *b,
            (PluginConfig::Obstacle(_, c), "enabled", ParamValue::Bool(b)) => c.enabled = *b,
            (PluginConfig::Obstacle(_, c), "footprint_clearing_enabled", ParamValue::Bool(b)) => {
                c.footprint_clearing_enabled = *b
            }
            (PluginConfig::Obstacle(_, c), "max_obstacle_height", ParamValue::Double(h)) => c.max_obstacle_height = *h,
            (PluginConfig::Obstacle(_, c), "combination_method", ParamValue::Int(m)) => {
                c.combination_method = match m {
                    0 => CombinationMethod::Overwrite,
                    1 => CombinationMethod::Maximum,
                    _ => CombinationMethod::Nothing,
                }
            }
            (PluginConfig::Inflation(_, c), "enabled", ParamValue::Bool(b)) => c.enabled = *b,
            (PluginConfig::Inflation(_, c), "inflation_radius", ParamValue::Double(r)) => c.inflation_radius = *r,
            (PluginConfig::Inflation(_, c), "cost_scaling_factor", ParamValue::Double(f)) => c.cost_scaling_factor = *f,
            (PluginConfig::Inflation(_, c), "inflate_unknown", ParamValue::Bool(b)) => c.inflate_unknown = *b,
            (PluginConfig::People(_, c), "enabled", ParamValue::Bool(b)) => c.enabled = *b,
            (PluginConfig::Learned(_, c), "enabled", ParamValue::Bool(b)) => c.enabled = *b,
            _ => {} // the voxel column keys: the voxel layer runs as a 2D obstacle layer
        }
    }
    cfg
}

/// Sets `name: value` in the mapping at `path` of `tree` (made where missing).
fn set_at(tree: &mut Value, path: &[String], name: &str, value: Value) {
    let mut t = tree;
    for p in path {
        if !t.is_mapping() {
            *t = Value::Mapping(Mapping::new());
        }
        let Value::Mapping(m) = t else { return };
        t = m.entry(Value::String(p.clone())).or_insert_with(|| Value::Mapping(Mapping::new()));
    }
    if !t.is_mapping() {
        *t = Value::Mapping(Mapping::new());
    }
    if let Value::Mapping(m) = t {
        m.insert(Value::String(name.into()), value);
    }
}

fn subtree<'a>(tree: &'a Value, path: &[String]) -> Option<&'a Value> {
    path.iter().try_fold(tree, |t, p| t.get(p.as_str()))
}

/// The string form of a footprint (`[[x, y], ...]`), as costmap_2d writes it back to the
/// parameter server for dynamic_reconfigure.
fn footprint_string(spec: &FootprintSpec) -> String {
    match spec {
        FootprintSpec::Polygon(pts) => {
            let p: Vec<String> = pts.iter().map(|p| format!("[{}, {}]", p.x, p.y)).collect();
            format!("[{}]", p.join(", "))
        }
        FootprintSpec::Radius(_) => "[]".into(),
    }
}

/// `tree` (a mapping, or empty) with `values` set over it.
fn over(tree: Option<&Value>, values: Vec<(&str, Value)>) -> Value {
    let mut m = match tree {
        Some(Value::Mapping(m)) => m.clone(),
        _ => Mapping::new(),
    };
    for (k, v) in values {
        m.insert(Value::String(k.into()), v);
    }
    Value::Mapping(m)
}

/// What the `MoveBase` server starts from: the node's namespace with the settings in force (the
/// node's defaults where the parameters say nothing, so what is served and written back is what
/// runs).
fn move_base_initial(params: &Value, stack: &StackConfig) -> Value {
    let m = &stack.move_base;
    over(
        Some(params),
        vec![
            ("base_global_planner", stack.global_planner.clone().into()),
            ("base_local_planner", stack.local_planner.clone().into()),
            ("controller_frequency", m.controller_frequency.into()),
            ("planner_frequency", m.planner_frequency.into()),
            ("planner_patience", m.planner_patience.into()),
            ("controller_patience", m.controller_patience.into()),
            ("max_planning_retries", m.max_planning_retries.into()),
            ("conservative_reset_dist", m.conservative_reset_dist.into()),
            ("recovery_behavior_enabled", m.recovery_behavior_enabled.into()),
            ("clearing_rotation_allowed", m.clearing_rotation_allowed.into()),
            ("shutdown_costmaps", m.shutdown_costmaps.into()),
            ("oscillation_timeout", m.oscillation_timeout.into()),
            ("oscillation_distance", m.oscillation_distance.into()),
        ],
    )
}

/// What the local planner's server starts from: its namespace with the DWA settings in force.
fn dwa_initial(ns: Option<&Value>, c: &crate::control::DwaConfig) -> Value {
    let b = &c.base;
    over(
        ns,
        vec![
            ("max_vel_trans", b.max_vel_trans.into()),
            ("min_vel_trans", b.min_vel_trans.into()),
            ("max_vel_x", b.max_vel_x.into()),
            ("min_vel_x", b.min_vel_x.into()),
            ("max_vel_y", b.max_vel_y.into()),
            ("min_vel_y", b.min_vel_y.into()),
            ("max_vel_theta", b.max_vel_theta.into()),
            ("min_vel_theta", b.min_vel_theta.into()),
            ("acc_lim_x", b.acc_lim_x.into()),
            ("acc_lim_y", b.acc_lim_y.into()),
            ("acc_lim_theta", b.acc_lim_theta.into()),
            ("xy_goal_tolerance", b.xy_goal_tolerance.into()),
            ("yaw_goal_tolerance", b.yaw_goal_tolerance.into()),
            ("latch_xy_goal_tolerance", b.latch_xy_goal_tolerance.into()),
            ("prune_plan", b.prune_plan.into()),
            ("sim_time", c.sim_time.into()),
            ("sim_granularity", c.sim_granularity.into()),
            ("angular_sim_granularity", c.angular_sim_granularity.into()),
            ("path_distance_bias", c.path_distance_bias.into()),
            ("goal_distance_bias", c.goal_distance_bias.into()),
            ("occdist_scale", c.occdist_scale.into()),
            ("stop_time_buffer", c.stop_time_buffer.into()),
            ("oscillation_reset_dist", c.oscillation_reset_dist.into()),
            ("oscillation_reset_angle", c.oscillation_reset_angle.into()),
            ("forward_point_distance", c.forward_point_distance.into()),
            ("vx_samples", (c.vx_samples as i64).into()),
            ("vy_samples", (c.vy_samples as i64).into()),
            ("vth_samples", (c.vth_samples as i64).into()),
            ("vtheta_samples", (c.vth_samples as i64).into()),
        ],
    )
}

/// What a layer's server starts from: its settings in force.
fn layer_initial(p: &PluginConfig) -> Value {
    let mut m = Mapping::new();
    let mut put = |k: &str, v: Value| {
        m.insert(Value::String(k.into()), v);
    };
    match p {
        PluginConfig::Static(_, c) => put("enabled", c.enabled.into()),
        PluginConfig::People(_, c) => put("enabled", c.enabled.into()),
        PluginConfig::Learned(_, c) => put("enabled", c.enabled.into()),
        PluginConfig::Obstacle(_, c) => {
            put("enabled", c.enabled.into());
            put("footprint_clearing_enabled", c.footprint_clearing_enabled.into());
            put("max_obstacle_height", c.max_obstacle_height.into());
            let m = match c.combination_method {
                CombinationMethod::Overwrite => 0,
                CombinationMethod::Maximum => 1,
                CombinationMethod::Nothing => 99,
            };
            put("combination_method", m.into());
        }
        PluginConfig::Inflation(_, c) => {
            put("enabled", c.enabled.into());
            put("inflation_radius", c.inflation_radius.into());
            put("cost_scaling_factor", c.cost_scaling_factor.into());
            put("inflate_unknown", c.inflate_unknown.into());
        }
    }
    Value::Mapping(m)
}

/// What a costmap's `Costmap2D` server starts from: the settings in force (searched values
/// included), as costmap_2d's own reads left them.
fn costmap_initial(c: &CostmapConfig) -> Value {
    let mut m = Mapping::new();
    let mut put = |k: &str, v: Value| {
        m.insert(Value::String(k.into()), v);
    };
    put("transform_tolerance", c.transform_tolerance.into());
    put("update_frequency", c.update_frequency.into());
    put("publish_frequency", c.publish_frequency.into());
    put("width", (c.width as i64).into());
    put("height", (c.height as i64).into());
    put("resolution", c.resolution.into());
    put("origin_x", c.origin_x.into());
    put("origin_y", c.origin_y.into());
    put("footprint", footprint_string(&c.footprint).into());
    if let FootprintSpec::Radius(r) = c.footprint {
        put("robot_radius", r.into());
    }
    put("footprint_padding", c.footprint_padding.into());
    Value::Mapping(m)
}

impl NavReconfigure {
    /// Starts every server the stack `stack` (read from `params`, the node's `~` tree) has.
    pub fn start(node: &Arc<Node>, params: &Value, stack: &StackConfig) -> Result<Self, NodeError> {
        let tree = Arc::new(Mutex::new(params.clone()));
        let mut servers = Vec::new();
        let mut add = |path: Vec<String>, cfg: &str, initial: Value, layer: Option<(usize, &PluginConfig)>| {
            let spec = ConfigSpec::shipped(cfg).map_err(|e| NodeError::Param(e.to_string()))?;
            let ns = format!("~{}", path.join("/"));
            let (t2, p2, l2) = (tree.clone(), path.clone(), layer.map(|(_, p)| p.clone()));
            let validate = Box::new(move |values: &[(String, ParamValue)]| {
                if let Some(PluginConfig::Inflation(_, c)) = l2.as_ref().map(|l| layer_with(l, values)) {
                    if c.inflation_radius < 0.0 || c.cost_scaling_factor < 0.0 {
                        return Err("inflation_radius and cost_scaling_factor must be >= 0".to_string());
                    }
                }
                if l2.is_some() {
                    return Ok(());
                }
                let mut t = t2.locked().clone();
                for (k, v) in values {
                    set_at(&mut t, &p2, k, v.to_yaml());
                }
                StackConfig::from_params(&t, &StackDefaults::move_base()).map(|_| ()).map_err(|e| e.to_string())
            });
            let server = ReconfigureServer::start(node, &ns, spec, Some(&initial), validate)?;
            let target = match layer {
                Some((k, p)) => Target::Layer(k, p.name().to_string()),
                None => Target::Tree(path),
            };
            servers.push((target, server));
            Ok::<(), NodeError>(())
        };
        add(Vec::new(), "MoveBase", move_base_initial(params, stack), None)?;
        let own = |name: &str| subtree(params, &[name.to_string()]).cloned().unwrap_or(Value::Null);
        let local = |name: &str| match &stack.controller {
            LocalPlanner::Dwa(c) => dwa_initial(params.get(name), c),
            LocalPlanner::Mpc(_) => own(name),
        };
        match stack.local_planner.as_str() {
            "dwa_local_planner/DWAPlannerROS" => {
                add(vec!["DWAPlannerROS".into()], "DWAPlanner", local("DWAPlannerROS"), None)?
            }
            "base_local_planner/TrajectoryPlannerROS" => {
                add(vec!["TrajectoryPlannerROS".into()], "BaseLocalPlanner", local("TrajectoryPlannerROS"), None)?
            }
            _ => {}
        }
        if stack.planner_kind == PlannerKind::GlobalPlanner {
            add(vec!["GlobalPlanner".into()], "GlobalPlanner", own("GlobalPlanner"), None)?;
        }
        for (k, name, c) in [(0, "global_costmap", &stack.global_costmap), (1, "local_costmap", &stack.local_costmap)] {
            add(vec![name.into()], "Costmap2D", costmap_initial(c), None)?;
            let types: Vec<(String, String)> = params
                .get(name)
                .and_then(|c| c.get("plugins"))
                .and_then(Value::as_sequence)
                .map(|s| {
                    s.iter()
                        .filter_map(|e| {
                            Some((e.get("name")?.as_str()?.to_string(), e.get("type")?.as_str()?.to_string()))
                        })
                        .collect()
                })
                .unwrap_or_default();
            for p in &c.plugins {
                let voxel = types.iter().any(|(n, t)| n == p.name() && t.contains("VoxelLayer"));
                let cfg = match p {
                    PluginConfig::Static(..) | PluginConfig::People(..) | PluginConfig::Learned(..) => "GenericPlugin",
                    PluginConfig::Obstacle(..) if voxel => "VoxelPlugin",
                    PluginConfig::Obstacle(..) => "ObstaclePlugin",
                    PluginConfig::Inflation(..) => "InflationPlugin",
                };
                let path = vec![name.to_string(), p.name().to_string()];
                add(path, cfg, layer_initial(p), Some((k, p)))?;
            }
        }
        Ok(Self { tree, servers, layer_values: Mutex::new(Vec::new()) })
    }

    /// The namespaces served, resolved.
    pub fn namespaces(&self) -> Vec<String> {
        self.servers.iter().map(|(_, s)| s.namespace().to_string()).collect()
    }

    /// The stack's settings with every change accepted so far, when one came since the last
    /// call (an error if the tree no longer reads as a stack, which validation prevents).
    pub fn poll(&self) -> Option<Result<StackConfig, String>> {
        let mut t = self.tree.locked();
        let mut lv = self.layer_values.locked();
        let mut any = false;
        for (target, s) in &self.servers {
            let Some(c) = s.take_change() else { continue };
            any = true;
            let changed: Vec<(String, ParamValue)> =
                c.values.into_iter().filter(|(k, _)| c.changed.contains(k)).collect();
            match target {
                Target::Tree(path) => {
                    for (k, v) in &changed {
                        set_at(&mut t, path, k, v.to_yaml());
                    }
                }
                Target::Layer(cm, name) => match lv.iter_mut().find(|(c2, n, _)| c2 == cm && n == name) {
                    Some((_, _, vals)) => {
                        vals.retain(|(k, _)| !changed.iter().any(|(k2, _)| k2 == k));
                        vals.extend(changed);
                    }
                    None => lv.push((*cm, name.clone(), changed)),
                },
            }
        }
        if !any {
            return None;
        }
        Some(StackConfig::from_params(&t, &StackDefaults::move_base()).map_err(|e| e.to_string()).map(|mut s| {
            for (cm, name, vals) in lv.iter() {
                let plugins = if *cm == 0 { &mut s.global_costmap.plugins } else { &mut s.local_costmap.plugins };
                for p in plugins.iter_mut().filter(|p| p.name() == name) {
                    *p = layer_with(p, vals);
                }
            }
            s
        }))
    }
}

/// What the loop runs that a reconfiguration may replace.
pub struct Running<'a> {
    /// The executive.
    pub exec: &'a mut Executive,
    /// The global costmap.
    pub global: &'a mut LayeredCostmap,
    /// The local costmap.
    pub local: &'a mut LayeredCostmap,
    /// The base.
    pub kin: Arc<dyn Kinematics>,
    /// Its wheel limits.
    pub limits: WheelLimits,
}

fn geometry(c: &CostmapConfig) -> GridGeometry {
    GridGeometry {
        size_x: ((c.width / c.resolution) as u32).max(1),
        size_y: ((c.height / c.resolution) as u32).max(1),
        resolution: c.resolution,
        origin_x: c.origin_x,
        origin_y: c.origin_y,
    }
}

/// Hands what differs between `old` and `new` to the running stack, as the C++ callbacks do;
/// returns one line per thing done.
pub fn apply(old: &StackConfig, new: &StackConfig, run: &mut Running<'_>) -> Vec<String> {
    let mut done = Vec::new();
    if new.move_base != old.move_base {
        run.exec.set_config(new.move_base.clone());
        done.push("move_base settings".to_string());
    }
    if new.planner != old.planner || new.planner_kind != old.planner_kind {
        run.exec.replace_planner(new.build_planner());
        done.push(format!("global planner {}", new.global_planner));
    }
    for (name, o, n, cm) in [
        ("global_costmap", &old.global_costmap, &new.global_costmap, &mut *run.global),
        ("local_costmap", &old.local_costmap, &new.local_costmap, &mut *run.local),
    ] {
        if (n.width, n.height, n.resolution, n.origin_x, n.origin_y)
            != (o.width, o.height, o.resolution, o.origin_x, o.origin_y)
        {
            if cm.is_size_locked() {
                done.push(format!(
                    "{name}: size follows the static map (width, height, resolution, origin not applied)"
                ));
            } else {
                match cm.resize(geometry(n)) {
                    Ok(()) => {
                        done.push(format!("{name}: resized to {} x {} m at {} m", n.width, n.height, n.resolution))
                    }
                    Err(e) => done.push(format!("{name}: resize refused: {e}")),
                }
            }
        }
        if (&n.footprint, n.footprint_padding) != (&o.footprint, o.footprint_padding) {
            match n.make_footprint() {
                Ok(fp) => {
                    if name == "local_costmap" {
                        run.exec.set_footprint(fp.clone());
                    }
                    cm.set_footprint(fp);
                    done.push(format!("{name}: footprint"));
                }
                Err(e) => done.push(format!("{name}: footprint refused: {e}")),
            }
        }
        for p in &n.plugins {
            if !o.plugins.contains(p) && cm.reconfigure_layer(p) {
                done.push(format!("{name}/{}", p.name()));
            }
        }
    }
    if new.controller != old.controller {
        let threshold = run.local.footprint_check_threshold();
        let fp = run.exec.footprint().clone();
        run.exec.replace_controller(new.build_controller(run.kin.clone(), run.limits, fp, threshold));
        done.push(format!("local planner {}", new.local_planner));
    }
    done
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_go_into_the_tree_at_their_namespace() {
        let mut t: Value = crate::params::from_str("{local_costmap: {width: 3}, x: 1}").unwrap();
        set_at(&mut t, &["local_costmap".into(), "inflation_layer".into()], "inflation_radius", 0.3.into());
        set_at(&mut t, &[], "controller_frequency", 5.0.into());
        assert_eq!(t["local_costmap"]["inflation_layer"]["inflation_radius"].as_f64(), Some(0.3));
        assert_eq!(t["local_costmap"]["width"].as_i64(), Some(3));
        assert_eq!(t["controller_frequency"].as_f64(), Some(5.0));
    }

    #[test]
    fn apply_resizes_a_rolling_costmap_and_reconfigures_a_layer_in_place() {
        let tree: Value = crate::params::from_str(
            "{local_costmap: {rolling_window: true, width: 3.0, height: 3.0, resolution: 0.05, robot_radius: 0.2}, \
              global_costmap: {robot_radius: 0.2}}",
        )
        .unwrap();
        let old = StackConfig::from_params(&tree, &StackDefaults::move_base()).unwrap();
        let kin: Arc<dyn Kinematics> = Arc::new(crate::kinematics::Omni::three_wheel(0.5, 0.2, 0.05).unwrap());
        let limits = WheelLimits { max_speed: 1.0, max_accel: f64::INFINITY };
        let crate::navigation::Stack { mut global, mut local, executive: mut exec } =
            old.build(kin.clone(), limits).unwrap();
        assert_eq!(local.master().geometry().size_x, 60);
        let mut t2 = tree.clone();
        set_at(&mut t2, &["local_costmap".into()], "width", 5.into());
        let mut new = StackConfig::from_params(&t2, &StackDefaults::move_base()).unwrap();
        // a layer's values as the layer server would hand them
        let name = new
            .local_costmap
            .plugins
            .iter()
            .find(|p| matches!(p, PluginConfig::Inflation(..)))
            .unwrap()
            .name()
            .to_string();
        for p in new.local_costmap.plugins.iter_mut().filter(|p| p.name() == name) {
            *p = layer_with(p, &[("inflation_radius".into(), ParamValue::Double(1.2))]);
        }
        let mut run = Running { exec: &mut exec, global: &mut global, local: &mut local, kin, limits };
        let done = apply(&old, &new, &mut run);
        assert_eq!(local.master().geometry().size_x, 100, "{done:?}");
        assert_eq!(local.master().geometry().size_y, 60);
        assert!(done.iter().any(|d| d == &format!("local_costmap/{name}")), "{done:?}");
        // nothing else changed, so nothing else was done
        assert_eq!(done.len(), 2, "{done:?}");
    }

    #[test]
    fn a_polygon_footprint_is_served_in_its_string_form() {
        let s = footprint_string(&FootprintSpec::Polygon(vec![
            crate::geometry::Point2::new(0.2, 0.1),
            crate::geometry::Point2::new(-0.2, 0.1),
            crate::geometry::Point2::new(0.0, -0.3),
        ]));
        assert_eq!(s, "[[0.2, 0.1], [-0.2, 0.1], [0, -0.3]]");
        let pts = crate::geometry::Footprint::parse_points(&s).unwrap();
        assert_eq!(pts.len(), 3);
        assert_eq!(footprint_string(&FootprintSpec::Radius(0.3)), "[]");
    }
}
