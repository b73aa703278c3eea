//! move_base's own parameters and its recovery behaviours, with move_base's names and defaults.

use crate::params::{Namespace, Param, ParamError, Value};

/// One entry of `recovery_behaviors`.
#[derive(Debug, Clone, PartialEq)]
pub enum Recovery {
    /// `clear_costmap_recovery/ClearCostmapRecovery`.
    ClearCostmap {
        /// The entry's name.
        name: String,
        /// `reset_distance`: the square around the robot that is kept (side, metres).
        reset_distance: f64,
        /// `layer_names` (default: ["obstacle_layer"]).
        layer_names: Vec<String>,
        /// `affected_maps`: "global", "local" or "both" (default: both).
        affected: AffectedMaps,
        /// `invert_area_to_clear`: clear inside the square instead (default: false).
        invert: bool,
    },
    /// `rotate_recovery/RotateRecovery`: one turn in place.
    Rotate {
        /// The entry's name.
        name: String,
    },
    /// `ferrobase/EscapeRecovery`: when the footprint at the believed pose is in collision or in
    /// the inscribed zone, back out slowly along the path driven while free, every step checked
    /// by the escape rule on both costmaps (`control::escape`); skipped when the robot is free.
    Escape {
        /// The entry's name.
        name: String,
        /// `max_distance`: how far it may move, m (default: 0.5).
        max_distance: f64,
        /// `max_time`: how long it may run, s (default: 10).
        max_time: f64,
        /// `speed`, m/s (default: 0.05).
        speed: f64,
    },
    /// `move_slow_and_clear/MoveSlowAndClear`.
    MoveSlowAndClear {
        /// The entry's name.
        name: String,
        /// `clearing_distance` (default: 0.5).
        clearing_distance: f64,
        /// `limited_distance` (default: 0.3).
        limited_distance: f64,
        /// `limited_trans_speed` (default: 0.25).
        limited_trans_speed: f64,
        /// `limited_rot_speed` (default: 0.45).
        limited_rot_speed: f64,
    },
}

impl Recovery {
    /// The entry's name.
    pub fn name(&self) -> &str {
        match self {
            Recovery::ClearCostmap { name, .. }
            | Recovery::Rotate { name }
            | Recovery::Escape { name, .. }
            | Recovery::MoveSlowAndClear { name, .. } => name,
        }
    }
}

/// Which costmaps a clearing recovery touches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AffectedMaps {
    /// The global costmap.
    Global,
    /// The local costmap.
    Local,
    /// Both.
    Both,
}

/// move_base's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveBaseConfig {
    /// `controller_frequency`, Hz (default: 20).
    pub controller_frequency: f64,
    /// `planner_frequency`, Hz; 0 plans once and on failure (default: 0).
    pub planner_frequency: f64,
    /// `planner_patience`, s (default: 5).
    pub planner_patience: f64,
    /// `controller_patience`, s (default: 15).
    pub controller_patience: f64,
    /// `max_planning_retries`; −1 for unlimited (default: −1).
    pub max_planning_retries: i64,
    /// `oscillation_timeout`, s; 0 disables (default: 0).
    pub oscillation_timeout: f64,
    /// `oscillation_distance`, m (default: 0.5).
    pub oscillation_distance: f64,
    /// Net heading change that also counts as progress, rad (ferrobase; default: π/2).
    pub oscillation_angle: f64,
    /// `conservative_reset_dist`, m (default: 3).
    pub conservative_reset_dist: f64,
    /// `clearing_rotation_allowed` (default: true).
    pub clearing_rotation_allowed: bool,
    /// `recovery_behavior_enabled` (default: true).
    pub recovery_behavior_enabled: bool,
    /// `shutdown_costmaps` (default: false; accepted, costmaps are the caller's).
    pub shutdown_costmaps: bool,
    /// `recovery_behaviors`; empty means move_base's default sequence.
    pub recovery_behaviors: Vec<Recovery>,
    /// No usable message from an observation source (one without its own
    /// `expected_update_rate`), no odometry or no new robot transform for this long, by arrival
    /// time, stops the robot until fresh data comes, s; 0 turns these checks off (ferrobase;
    /// default: 1.0).
    pub sensor_timeout: f64,
    /// A pose older than this stops the robot, s (ferrobase; default: 0.5).
    pub pose_timeout: f64,
    /// `escape_max_distance`: how far the controller's escape from a believed collision may move
    /// the robot before the executive stops accepting it, m (ferrobase; default: 0.5).
    pub escape_max_distance: f64,
    /// `escape_max_time`: how long that escape may run, s (ferrobase; default: 10).
    pub escape_max_time: f64,
    /// A control cycle still running this many controller periods after it began is stopped by
    /// a separate thread (zero velocity, every period until a cycle begins again); at least 1
    /// (ferrobase; default: 3).
    pub watchdog_periods: f64,
    /// `people_patience`: while a tracked person blocks the way, no progress, a failed plan or a
    /// failed control cycle is waiting, not failure (no recovery, no abort) for up to this long
    /// per blocking episode, s; 0 turns it off (ferrobase; default: 30).
    pub people_patience: f64,
    /// `people_block_distance`: a person blocks when this close to the robot or to the next 2 m
    /// of the plan (beyond their radius), m (ferrobase; default: 0.6).
    pub people_block_distance: f64,
}

impl Default for MoveBaseConfig {
    fn default() -> Self {
        Self {
            controller_frequency: 20.0,
            planner_frequency: 0.0,
            planner_patience: 5.0,
            controller_patience: 15.0,
            max_planning_retries: -1,
            oscillation_timeout: 0.0,
            oscillation_distance: 0.5,
            oscillation_angle: std::f64::consts::FRAC_PI_2,
            conservative_reset_dist: 3.0,
            clearing_rotation_allowed: true,
            recovery_behavior_enabled: true,
            shutdown_costmaps: false,
            recovery_behaviors: Vec::new(),
            sensor_timeout: 1.0,
            pose_timeout: 0.5,
            escape_max_distance: 0.5,
            escape_max_time: 10.0,
            watchdog_periods: 3.0,
            people_patience: 30.0,
            people_block_distance: 0.6,
        }
    }
}

impl MoveBaseConfig {
    /// The recovery sequence: the configured one, or move_base's default (conservative reset,
    /// rotate, aggressive reset at 4 × the circumscribed radius, rotate; rotations only if allowed).
    pub fn recoveries(&self, circumscribed_radius: f64) -> Vec<Recovery> {
        if !self.recovery_behaviors.is_empty() {
            return self.recovery_behaviors.clone();
        }
        let clear = |name: &str, d: f64| Recovery::ClearCostmap {
            name: name.into(),
            reset_distance: d,
            layer_names: vec!["obstacle_layer".into()],
            affected: AffectedMaps::Both,
            invert: false,
        };
        let mut v = vec![clear("conservative_reset", self.conservative_reset_dist)];
        if self.clearing_rotation_allowed {
            v.push(Recovery::Rotate { name: "rotate_recovery".into() });
        }
        v.push(clear("aggressive_reset", circumscribed_radius * 4.0));
        if self.clearing_rotation_allowed {
            v.push(Recovery::Rotate { name: "rotate_recovery".into() });
        }
        v
    }

    /// Reads move_base's namespace: top-level keys, and each recovery's parameters from the
    /// namespace named after it. Returns the settings and warnings for keys not understood.
    pub fn from_params(tree: &Value) -> Result<(Self, Vec<String>), ParamError> {
        let mut c = Self::default();
        let mut warnings = Vec::new();
        if !tree.is_mapping() {
            return Ok((c, warnings));
        }
        let n = Namespace::new("", tree)?;
        let mut recovery_list: Option<Param<'_>> = None;
        for p in n.params() {
            let key = n.key_of(&p);
            let (num, boolean) = (|| p.f64(), || p.bool());
            match key {
                "controller_frequency" => c.controller_frequency = num()?,
                "planner_frequency" => c.planner_frequency = num()?,
                "planner_patience" => c.planner_patience = num()?,
                "controller_patience" => c.controller_patience = num()?,
                "max_planning_retries" => c.max_planning_retries = p.i64()?,
                "oscillation_timeout" => c.oscillation_timeout = num()?,
                "oscillation_distance" => c.oscillation_distance = num()?,
                "conservative_reset_dist" => c.conservative_reset_dist = num()?,
                "clearing_rotation_allowed" => c.clearing_rotation_allowed = boolean()?,
                "recovery_behavior_enabled" => c.recovery_behavior_enabled = boolean()?,
                "shutdown_costmaps" => c.shutdown_costmaps = boolean()?,
                "sensor_timeout" => c.sensor_timeout = num()?,
                "pose_timeout" => c.pose_timeout = num()?,
                "escape_max_distance" => c.escape_max_distance = num()?,
                "escape_max_time" => c.escape_max_time = num()?,
                "watchdog_periods" => c.watchdog_periods = num()?,
                "people_patience" => c.people_patience = num()?,
                "people_block_distance" => c.people_block_distance = num()?,
                "recovery_behaviors" => recovery_list = Some(p.clone()),
                // namespaces and the plugin choices belong to the other components
                "base_global_planner"
                | "base_local_planner"
                | "global_costmap"
                | "local_costmap"
                | "NavfnROS"
                | "GlobalPlanner"
                | "DWAPlannerROS"
                | "TrajectoryPlannerROS"
                | "MpcController"
                | "make_plan_clear_costmap"
                | "make_plan_add_unreachable_goal"
                | "restore_defaults" => {}
                // read by the costmaps, which find them with searchParam from their own namespace up
                "footprint" | "robot_radius" | "obstacle_range" | "raytrace_range" => {}
                _ if p.value.is_mapping() => {} // a recovery's own namespace, read below
                _ => warnings.push(Namespace::unknown(&p, "a move_base")),
            }
        }
        if c.controller_frequency <= 0.0 {
            return Err(ParamError { key: "controller_frequency".into(), reason: "must be > 0".into() });
        }
        if c.sensor_timeout < 0.0 {
            return Err(ParamError { key: "sensor_timeout".into(), reason: "must be ≥ 0 (0 turns it off)".into() });
        }
        for (key, v) in [("people_patience", c.people_patience), ("people_block_distance", c.people_block_distance)] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(ParamError { key: key.into(), reason: "must be finite and ≥ 0".into() });
            }
        }
        if c.watchdog_periods < 1.0 {
            return Err(ParamError { key: "watchdog_periods".into(), reason: "must be ≥ 1".into() });
        }
        if let Some(list) = recovery_list {
            let seq = list.value.as_sequence().ok_or_else(|| list.expected("a list of {name, type}"))?;
            for (i, e) in seq.iter().enumerate() {
                let field = |f: &str| {
                    e.get(f).and_then(Value::as_str).map(str::to_string).ok_or_else(|| ParamError {
                        key: format!("recovery_behaviors[{i}].{f}"),
                        reason: "each recovery needs a string `name` and `type`".into(),
                    })
                };
                let (name, ty) = (field("name")?, field("type")?);
                let ns = n.child(&name)?;
                let get = |k: &str| ns.get(k);
                let f = |k: &str, d: f64| ns.f64_or(k, d);
                let r = match ty.as_str() {
                    "clear_costmap_recovery/ClearCostmapRecovery" => Recovery::ClearCostmap {
                        reset_distance: f("reset_distance", 3.0)?,
                        layer_names: match get("layer_names") {
                            None => vec!["obstacle_layer".into()],
                            Some(p) => p
                                .value
                                .as_sequence()
                                .map(|s| s.iter().filter_map(|x| x.as_str().map(str::to_string)).collect())
                                .ok_or_else(|| p.expected("a list of layer names"))?,
                        },
                        affected: match get("affected_maps").and_then(|p| p.value.as_str()).unwrap_or("both") {
                            "global" => AffectedMaps::Global,
                            "local" => AffectedMaps::Local,
                            "both" => AffectedMaps::Both,
                            other => {
                                return Err(ParamError {
                                    key: format!("{name}/affected_maps"),
                                    reason: format!("{other:?} is not global, local or both"),
                                })
                            }
                        },
                        invert: ns.bool_or("invert_area_to_clear", false)?,
                        name,
                    },
                    "rotate_recovery/RotateRecovery" => Recovery::Rotate { name },
                    "ferrobase/EscapeRecovery" => Recovery::Escape {
                        max_distance: f("max_distance", 0.5)?,
                        max_time: f("max_time", 10.0)?,
                        speed: f("speed", 0.05)?,
                        name,
                    },
                    "move_slow_and_clear/MoveSlowAndClear" => Recovery::MoveSlowAndClear {
                        clearing_distance: f("clearing_distance", 0.5)?,
                        limited_distance: f("limited_distance", 0.3)?,
                        limited_trans_speed: f("limited_trans_speed", 0.25)?,
                        limited_rot_speed: f("limited_rot_speed", 0.45)?,
                        name,
                    },
                    other => {
                        return Err(ParamError {
                            key: format!("recovery_behaviors[{i}].type"),
                            reason: format!("recovery type {other:?} is not available"),
                        })
                    }
                };
                c.recovery_behaviors.push(r);
            }
        }
        Ok((c, warnings))
    }
}
