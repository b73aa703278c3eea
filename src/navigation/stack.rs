//! What a move_base parameter tree means, decided in one place: which global planner
//! (`base_global_planner`), which local planner (`base_local_planner`), both costmaps
//! (`global_costmap`, `local_costmap`) and the executive's own settings. `ferrobase sim` and
//! `ferrobase move_base` both build their stack here, so one YAML means the same thing in each.
//!
//! Where the tree is silent the caller's [`StackDefaults`] apply: move_base's own
//! ([`StackDefaults::move_base`]) in the ROS node, the simulated robot's in the simulator.

use super::{Executive, MoveBaseConfig};
use crate::control::{Controller, Dwa, DwaConfig, Mpc, MpcConfig};
use crate::costmap::config::CostmapConfig;
use crate::costmap::params::costmap_config_in;
use crate::costmap::{CostmapError, LayeredCostmap};
use crate::geometry::Footprint;
use crate::kinematics::{Kinematics, WheelLimits};
use crate::params::ParamError;
use crate::params::Value;
use crate::planning::{GlobalPlanner, PlannerConfig, PlannerKind, PotentialPlanner};
use std::sync::Arc;

/// The global planners by move_base plugin name.
pub const GLOBAL_PLANNERS: &str = "navfn/NavfnROS, global_planner/GlobalPlanner, ferrobase/AStar";
/// The local planners by move_base plugin name.
pub const LOCAL_PLANNERS: &str =
    "dwa_local_planner/DWAPlannerROS, base_local_planner/TrajectoryPlannerROS, ferrobase/MpcController";

/// Why a parameter tree does not describe a stack.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StackError {
    /// A parameter is wrong (the error names it).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A plugin name ferrobase does not implement.
    #[error("unknown {kind} '{name}'; ferrobase provides {known}")]
    UnknownPlugin {
        /// `base_global_planner` or `base_local_planner`.
        kind: &'static str,
        /// The configured name.
        name: String,
        /// What is available.
        known: &'static str,
    },
    /// A costmap could not be built from its settings.
    #[error(transparent)]
    Costmap(#[from] CostmapError),
}

/// The planner kind a `base_global_planner` names.
pub fn global_planner_kind(name: &str) -> Result<PlannerKind, StackError> {
    match name {
        "navfn/NavfnROS" => Ok(PlannerKind::Navfn),
        "global_planner/GlobalPlanner" => Ok(PlannerKind::GlobalPlanner),
        "ferrobase/AStar" => Ok(PlannerKind::AStar),
        _ => Err(StackError::UnknownPlugin { kind: "base_global_planner", name: name.into(), known: GLOBAL_PLANNERS }),
    }
}

/// The local planner a `base_local_planner` names, with its settings.
#[derive(Debug, Clone, PartialEq)]
pub enum LocalPlanner {
    /// `dwa_local_planner/DWAPlannerROS` or `base_local_planner/TrajectoryPlannerROS`.
    Dwa(DwaConfig),
    /// `ferrobase/MpcController`.
    Mpc(MpcConfig),
}

/// What the caller's robot uses where the parameter tree says nothing.
#[derive(Clone)]
pub struct StackDefaults {
    /// `base_global_planner` when absent.
    pub global_planner: &'static str,
    /// `base_local_planner` when absent.
    pub local_planner: &'static str,
    /// The global costmap when the tree has no `global_costmap` namespace (`None`: costmap_2d's
    /// defaults for an empty namespace).
    pub global_costmap: Option<CostmapConfig>,
    /// The same for `local_costmap`.
    pub local_costmap: Option<CostmapConfig>,
    /// Applied to the DWA settings when the tree has neither a `DWAPlannerROS` nor a
    /// `TrajectoryPlannerROS` namespace.
    pub dwa: Option<fn(&mut DwaConfig)>,
}

impl StackDefaults {
    /// move_base's: navfn, base_local_planner's TrajectoryPlannerROS, costmap_2d's defaults.
    pub fn move_base() -> Self {
        Self {
            global_planner: "navfn/NavfnROS",
            local_planner: "base_local_planner/TrajectoryPlannerROS",
            global_costmap: None,
            local_costmap: None,
            dwa: None,
        }
    }
}

/// A whole stack's settings, read from a move_base parameter tree.
#[derive(Debug, Clone, PartialEq)]
pub struct StackConfig {
    /// `base_global_planner` as given (or defaulted).
    pub global_planner: String,
    /// The planner it names.
    pub planner_kind: PlannerKind,
    /// Its settings (`NavfnROS` / `GlobalPlanner` namespace).
    pub planner: PlannerConfig,
    /// `base_local_planner` as given (or defaulted).
    pub local_planner: String,
    /// The controller it names, with its settings.
    pub controller: LocalPlanner,
    /// move_base's own settings.
    pub move_base: MoveBaseConfig,
    /// `global_costmap`.
    pub global_costmap: CostmapConfig,
    /// `local_costmap`.
    pub local_costmap: CostmapConfig,
    /// What was ignored or overridden, one line each.
    pub warnings: Vec<String>,
}

/// The parts built from a [`StackConfig`].
pub struct Stack {
    /// The global costmap (no map yet).
    pub global: LayeredCostmap,
    /// The local costmap (no map yet).
    pub local: LayeredCostmap,
    /// The executive with its planner and controller.
    pub executive: Executive,
}

/// The parameter namespace a planner kind reads.
fn planner_namespace(kind: PlannerKind) -> &'static str {
    match kind {
        PlannerKind::Navfn => "NavfnROS",
        PlannerKind::GlobalPlanner | PlannerKind::AStar => "GlobalPlanner",
    }
}

/// A tree holding only `params`' namespace `ns` (empty when it has none), for the readers that
/// take a tree without their namespace as the namespace itself.
fn only(params: &Value, ns: &str) -> Value {
    let own = params.get(ns).cloned().unwrap_or(Value::Mapping(Default::default()));
    Value::Mapping([(ns.into(), own)].into_iter().collect())
}

fn name_of(params: &Value, key: &str, default: &'static str, kind: &'static str) -> Result<String, StackError> {
    match params.get(key) {
        None => Ok(default.to_string()),
        Some(Value::String(s)) => Ok(s.clone()),
        Some(v) => Err(ParamError {
            key: key.into(),
            reason: format!("the {kind} plugin name must be a string, found {}", crate::params::describe(v)),
        }
        .into()),
    }
}

impl StackConfig {
    /// Reads a move_base parameter tree (`~` of the node: move_base keys, `global_costmap`,
    /// `local_costmap`, the planners' namespaces).
    pub fn from_params(params: &Value, defaults: &StackDefaults) -> Result<Self, StackError> {
        let mut warnings = Vec::new();
        let global_planner = name_of(params, "base_global_planner", defaults.global_planner, "global planner")?;
        let planner_kind = global_planner_kind(&global_planner)?;
        let local_planner = name_of(params, "base_local_planner", defaults.local_planner, "local planner")?;
        let (move_base, w) = MoveBaseConfig::from_params(params)?;
        warnings.extend(w);
        // The planner reads its own namespace only (`~NavfnROS`; `~GlobalPlanner` for
        // global_planner and for ferrobase's A*, which takes GlobalPlanner's parameters).
        let (planner, w) = PlannerConfig::from_params(&only(params, planner_namespace(planner_kind)), planner_kind)?;
        warnings.extend(w);
        let controller = match local_planner.as_str() {
            "dwa_local_planner/DWAPlannerROS" | "base_local_planner/TrajectoryPlannerROS" => {
                // Each planner reads its own namespace (`~DWAPlannerROS` or `~TrajectoryPlannerROS`).
                let ns = local_planner.rsplit('/').next().unwrap_or_default();
                let own = params.get(ns);
                let (mut d, w) = DwaConfig::from_params(&only(params, ns))?;
                warnings.extend(w);
                if let Some(f) = defaults.dwa {
                    if params.get("DWAPlannerROS").is_none() && params.get("TrajectoryPlannerROS").is_none() {
                        f(&mut d);
                    }
                }
                // Its simulation period is 1 / controller_frequency, found by searchParam from
                // its namespace up: its own value, else move_base's.
                if own.and_then(|n| n.get("controller_frequency")).is_none() {
                    d.base.controller_frequency = move_base.controller_frequency;
                }
                LocalPlanner::Dwa(d)
            }
            "ferrobase/MpcController" => {
                let (m, w) = MpcConfig::from_params(params)?;
                warnings.extend(w);
                LocalPlanner::Mpc(m)
            }
            _ => {
                return Err(StackError::UnknownPlugin {
                    kind: "base_local_planner",
                    name: local_planner,
                    known: LOCAL_PLANNERS,
                })
            }
        };
        let costmap = |ns: &str, default: &Option<CostmapConfig>| -> Result<CostmapConfig, StackError> {
            match (params.get(ns), default) {
                (None, Some(d)) => Ok(d.clone()),
                (tree, _) => {
                    let empty = Value::Mapping(Default::default());
                    Ok(costmap_config_in(tree.unwrap_or(&empty), ns, Some(params))?)
                }
            }
        };
        let global_costmap = costmap("global_costmap", &defaults.global_costmap)?;
        let local_costmap = costmap("local_costmap", &defaults.local_costmap)?;
        warnings.extend(global_costmap.warnings.iter().cloned());
        warnings.extend(local_costmap.warnings.iter().cloned());
        Ok(Self {
            global_planner,
            planner_kind,
            planner,
            local_planner,
            controller,
            move_base,
            global_costmap,
            local_costmap,
            warnings,
        })
    }

    /// Builds both costmaps (without a map) and the executive for a base with these kinematics.
    pub fn build(&self, kin: Arc<dyn Kinematics>, limits: WheelLimits) -> Result<Stack, StackError> {
        let global = LayeredCostmap::from_config(&self.global_costmap)?;
        let mut local = LayeredCostmap::from_config(&self.local_costmap)?;
        let footprint = global.footprint().clone();
        let controller = self.build_controller(kin, limits, footprint.clone(), local.footprint_check_threshold());
        let executive = Executive::new(self.move_base.clone(), self.build_planner(), controller, footprint);
        Ok(Stack { global, local, executive })
    }

    /// The local controller of these settings, checking trajectories with `footprint` and (DWA)
    /// skipping cells below `check_threshold` (the local costmap's
    /// [`LayeredCostmap::footprint_check_threshold`]).
    pub fn build_controller(
        &self,
        kin: Arc<dyn Kinematics>,
        limits: WheelLimits,
        footprint: Footprint,
        check_threshold: u8,
    ) -> Box<dyn Controller + Send> {
        match &self.controller {
            LocalPlanner::Dwa(d) => {
                let mut dwa = Dwa::new(d.clone(), kin, limits, footprint);
                dwa.set_footprint_check_threshold(check_threshold);
                Box::new(dwa)
            }
            LocalPlanner::Mpc(m) => Box::new(Mpc::new(m.clone(), kin, limits, footprint)),
        }
    }

    /// The global planner of these settings.
    pub fn build_planner(&self) -> Box<dyn GlobalPlanner + Send> {
        Box::new(PotentialPlanner::new(self.planner.clone()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costmap::config::PluginConfig;

    fn tree(text: &str) -> Value {
        crate::params::parse_ros_yaml(text).unwrap().value
    }

    #[test]
    fn plugin_names_select_implementations_and_unknown_ones_are_errors() {
        let d = StackDefaults::move_base();
        let s = StackConfig::from_params(&tree("{}"), &d).unwrap();
        assert_eq!((s.planner_kind, s.local_planner.as_str()), (PlannerKind::Navfn, d.local_planner));
        let s = StackConfig::from_params(
            &tree("base_global_planner: ferrobase/AStar\nbase_local_planner: ferrobase/MpcController\n"),
            &d,
        )
        .unwrap();
        assert_eq!(s.planner_kind, PlannerKind::AStar);
        assert!(matches!(s.controller, LocalPlanner::Mpc(_)));
        let e = StackConfig::from_params(&tree("base_global_planner: carrot_planner/CarrotPlanner\n"), &d)
            .unwrap_err()
            .to_string();
        assert!(e.contains("carrot_planner/CarrotPlanner") && e.contains("navfn/NavfnROS"), "{e}");
        let e = StackConfig::from_params(&tree("base_local_planner: teb_local_planner/TebLocalPlannerROS\n"), &d)
            .unwrap_err()
            .to_string();
        assert!(e.contains("TebLocalPlannerROS") && e.contains("ferrobase/MpcController"), "{e}");
        let e = StackConfig::from_params(&tree("base_global_planner: 3\n"), &d).unwrap_err().to_string();
        assert!(e.contains("base_global_planner"), "{e}");
    }

    #[test]
    fn the_callers_defaults_apply_only_where_the_tree_is_silent() {
        fn strafe(d: &mut DwaConfig) {
            d.base.max_vel_y = 0.3;
        }
        let own = CostmapConfig { width: 7.0, ..Default::default() };
        let d = StackDefaults {
            global_planner: "global_planner/GlobalPlanner",
            local_planner: "dwa_local_planner/DWAPlannerROS",
            global_costmap: Some(own.clone()),
            local_costmap: Some(own.clone()),
            dwa: Some(strafe),
        };
        let s = StackConfig::from_params(&tree("{}"), &d).unwrap();
        assert_eq!(s.planner_kind, PlannerKind::GlobalPlanner);
        assert_eq!(s.global_costmap, own);
        match &s.controller {
            LocalPlanner::Dwa(c) => assert_eq!(c.base.max_vel_y, 0.3),
            other => panic!("{other:?}"),
        }
        let s = StackConfig::from_params(
            &tree("global_costmap: {plugins: [{name: s, type: 'costmap_2d::StaticLayer'}]}\nDWAPlannerROS: {max_vel_x: 0.4}\n"),
            &d,
        )
        .unwrap();
        assert!(matches!(&s.global_costmap.plugins[..], [PluginConfig::Static(..)]));
        assert_eq!(s.local_costmap, own);
        match &s.controller {
            LocalPlanner::Dwa(c) => {
                assert_eq!((c.base.max_vel_y, c.base.max_vel_x), (DwaConfig::default().base.max_vel_y, 0.4))
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn keys_found_by_search_param_reach_the_costmaps_from_move_base_level() {
        let d = StackDefaults::move_base();
        let t = tree(
            "robot_radius: 0.31\nobstacle_range: 4.0\nglobal_costmap:\n  raytrace_range: 5.0\n  plugins: [{name: obs, type: 'costmap_2d::ObstacleLayer'}]\n  obs: {observation_sources: s, s: {data_type: LaserScan}}\nlocal_costmap:\n  footprint: [[0.2, 0.2], [0.2, -0.2], [-0.2, -0.2], [-0.2, 0.2]]\n",
        );
        let s = StackConfig::from_params(&t, &d).unwrap();
        assert_eq!(s.global_costmap.footprint, crate::costmap::config::FootprintSpec::Radius(0.31));
        assert!(matches!(s.local_costmap.footprint, crate::costmap::config::FootprintSpec::Polygon(_)));
        match &s.global_costmap.plugins[0] {
            PluginConfig::Obstacle(_, o) => {
                assert_eq!((o.sources[0].obstacle_range, o.sources[0].raytrace_range), (4.0, 5.0))
            }
            other => panic!("{other:?}"),
        }
        assert!(
            !s.warnings.iter().any(|w| w.contains("robot_radius") || w.contains("obstacle_range")),
            "{:?}",
            s.warnings
        );
    }

    #[test]
    fn each_local_planner_reads_its_own_namespace_and_controller_frequency_by_search() {
        let d = StackDefaults::move_base();
        let both = "controller_frequency: 5.0\nDWAPlannerROS: {max_vel_x: 0.4}\nTrajectoryPlannerROS: {max_vel_x: 0.7, controller_frequency: 8.0}\n";
        let read = |local: &str| {
            let s = StackConfig::from_params(&tree(&format!("base_local_planner: {local}\n{both}")), &d).unwrap();
            match s.controller {
                LocalPlanner::Dwa(c) => (c.base.max_vel_x, c.base.controller_frequency),
                other => panic!("{other:?}"),
            }
        };
        assert_eq!(read("dwa_local_planner/DWAPlannerROS"), (0.4, 5.0));
        assert_eq!(read("base_local_planner/TrajectoryPlannerROS"), (0.7, 8.0));
    }
}
