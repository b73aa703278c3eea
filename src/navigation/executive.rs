//! The state machine. Commands: `Some(twist)` is to be sent; `None` sends nothing (no zero
//! floods); a zero is sent once when the robot must stop (a goal ends, fails, is cancelled or
//! replaced; control fails), and every cycle while a goal is held by stale or missing data (as
//! move_base does while its sensor data is out of date), so one lost message cannot leave the
//! base driving.

use super::config::{AffectedMaps, MoveBaseConfig, Recovery};
use super::escape::{self, DrivenPath, Episode};
use crate::control::{
    blocking_cells, escape_cost, trapped, turn_allowed, ControlError, Controller, EscapeStep, RobotState,
};
use crate::costmap::LayeredCostmap;
use crate::geometry::{normalize_angle, Footprint, Pose2, Twist2};
use crate::planning::{CancelToken, GlobalPlanner, PlanError};

/// Where the executive is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum NavState {
    /// No goal.
    Idle,
    /// Making a global plan.
    Planning,
    /// Following the plan.
    Controlling,
    /// Running a recovery behaviour.
    Clearing,
}

/// What started the current recovery sequence (move_base's `recovery_trigger_`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Trigger {
    /// The planner kept failing.
    Planning,
    /// The controller kept failing.
    Controlling,
    /// The robot did not make progress.
    Oscillation,
}

/// How a goal ended.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Outcome {
    /// Reached within tolerance.
    Succeeded,
    /// Given up; the reason in words.
    Aborted(String),
    /// Cancelled or replaced by a new goal.
    Preempted,
}

/// What the executive needs each cycle.
pub struct Inputs<'a> {
    /// Time, seconds.
    pub now: f64,
    /// Robot pose in the costmaps' frame.
    pub pose: Pose2,
    /// When that pose was measured.
    pub pose_stamp: f64,
    /// Current body twist.
    pub twist: Twist2,
    /// The global costmap (updated by the caller).
    pub global: &'a mut LayeredCostmap,
    /// The local costmap (updated by the caller).
    pub local: &'a mut LayeredCostmap,
}

/// What the executive decided this cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// A command to send, if any.
    pub cmd: Option<Twist2>,
    /// The state after this cycle.
    pub state: NavState,
    /// Set on the cycle a goal ends.
    pub outcome: Option<Outcome>,
    /// What is happening, in words (feedback / status text).
    pub status: String,
}

/// One cycle of `ferrobase/EscapeRecovery`.
enum EscapeTick {
    /// The robot was not trapped when it began: nothing to do.
    Skipped,
    /// Still backing out.
    Moving(Twist2),
    /// Free, or given up (the reason is in the last error).
    Done,
}

struct Rotation {
    last_yaw: f64,
    turned: f64,
    speed: f64,
}

struct SlowZone {
    from: Pose2,
    distance: f64,
    trans: f64,
    rot: f64,
}

/// Text for errors and aborts, in one place (move_base's abort texts, with the typed reason).
mod text {
    use super::Trigger;
    pub fn abort(trigger: Trigger, last: &str) -> String {
        let base = match trigger {
            Trigger::Planning => "Failed to find a valid plan. Even after executing recovery behaviors.",
            Trigger::Controlling => "Failed to find a valid control. Even after executing recovery behaviors.",
            Trigger::Oscillation => "Robot is oscillating. Even after executing recovery behaviors.",
        };
        if last.is_empty() {
            base.to_string()
        } else {
            format!("{base} Last error: {last}")
        }
    }
    pub fn plan_error(e: &crate::planning::PlanError) -> String {
        format!("global planner: {e}")
    }
    pub fn control_error(e: &crate::control::ControlError) -> String {
        format!("local controller: {e}")
    }
}

/// The move_base executive.
pub struct Executive {
    cfg: MoveBaseConfig,
    planner: Box<dyn GlobalPlanner + Send>,
    controller: Box<dyn Controller + Send>,
    footprint: Footprint,
    recoveries: Vec<Recovery>,
    state: NavState,
    goal: Option<(Pose2, Option<f64>)>,
    recovery_index: usize,
    trigger: Trigger,
    last_valid_plan: f64,
    last_valid_control: f64,
    last_oscillation_reset: f64,
    oscillation_pose: Pose2,
    planning_retries: i64,
    last_plan_time: f64,
    plan: Vec<Pose2>,
    rotation: Option<Rotation>,
    slow: Option<SlowZone>,
    moving: bool,
    stale_since: Option<f64>,
    last_error: String,
    cells: Vec<(u32, u32)>,
    /// The controller's escape, while it lasts.
    escape: Option<Episode>,
    /// `ferrobase/EscapeRecovery`'s escape, while it runs.
    recovery_escape: Option<Episode>,
    driven: DrivenPath,
    /// Recoveries run for the current goal.
    pub recoveries_run: usize,
    /// Escape episodes (the controller's and `ferrobase/EscapeRecovery`'s) begun for the current goal.
    pub escapes_run: usize,
    cancel: CancelToken,
    wait: super::waiting::PersonWait,
    waiting_now: bool,
    /// Simulated or wall seconds spent waiting for people in the current goal.
    pub people_wait_s: f64,
    last_tick: Option<f64>,
}

impl Executive {
    /// An executive over this planner and controller; `footprint` is the robot's (padded) one.
    pub fn new(
        cfg: MoveBaseConfig,
        planner: Box<dyn GlobalPlanner + Send>,
        controller: Box<dyn Controller + Send>,
        footprint: Footprint,
    ) -> Self {
        let recoveries = cfg.recoveries(footprint.circumscribed_radius());
        Self {
            cfg,
            planner,
            controller,
            footprint,
            recoveries,
            state: NavState::Idle,
            goal: None,
            recovery_index: 0,
            trigger: Trigger::Planning,
            last_valid_plan: 0.0,
            last_valid_control: 0.0,
            last_oscillation_reset: 0.0,
            oscillation_pose: Pose2::default(),
            planning_retries: 0,
            last_plan_time: 0.0,
            plan: Vec::new(),
            rotation: None,
            slow: None,
            moving: false,
            stale_since: None,
            last_error: String::new(),
            cells: Vec::new(),
            escape: None,
            recovery_escape: None,
            driven: DrivenPath::default(),
            recoveries_run: 0,
            escapes_run: 0,
            cancel: CancelToken::new(),
            wait: Default::default(),
            waiting_now: false,
            people_wait_s: 0.0,
            last_tick: None,
        }
    }

    /// The state.
    pub fn state(&self) -> NavState {
        self.state
    }

    /// The current global plan.
    pub fn plan(&self) -> &[Pose2] {
        &self.plan
    }

    /// The (padded) footprint of the collision checks.
    pub fn footprint(&self) -> &Footprint {
        &self.footprint
    }

    /// Replaces the (padded) footprint of the collision checks (the controller's and the
    /// executive's own) from the next cycle. The recoveries keep the distances computed at start,
    /// as move_base's do.
    pub fn set_footprint(&mut self, footprint: Footprint) {
        self.controller.set_footprint(footprint.clone());
        self.footprint = footprint;
    }

    /// The move_base settings in use.
    pub fn config(&self) -> &MoveBaseConfig {
        &self.cfg
    }

    /// New move_base settings from the next cycle (dynamic_reconfigure: patience, frequencies,
    /// oscillation limits…). The recovery sequence stays as it was built, as in move_base.
    pub fn set_config(&mut self, cfg: MoveBaseConfig) {
        self.cfg = cfg;
    }

    /// A new global planner (move_base's `base_global_planner` changed at run time): a goal in
    /// progress is planned again with it at the next cycle.
    pub fn replace_planner(&mut self, planner: Box<dyn GlobalPlanner + Send>) {
        self.planner = planner;
        if self.goal.is_some() && matches!(self.state, NavState::Controlling) {
            self.state = NavState::Planning;
        }
    }

    /// A new local controller (new settings or a new `base_local_planner`): it takes the current
    /// plan, the goal's tolerance and the footprint, and drives from the next cycle.
    pub fn replace_controller(&mut self, mut controller: Box<dyn Controller + Send>) {
        controller.set_footprint(self.footprint.clone());
        if let Some((_, tol)) = self.goal {
            controller.set_tolerance(tol, None);
        }
        if !self.plan.is_empty() && controller.set_plan(&self.plan).is_err() {
            self.state = NavState::Planning;
        }
        self.controller = controller;
    }

    /// The recovery sequence in use.
    pub fn recoveries(&self) -> &[Recovery] {
        &self.recoveries
    }

    /// The current goal.
    pub fn goal(&self) -> Option<Pose2> {
        self.goal.map(|g| g.0)
    }

    fn zero_once(&mut self) -> Option<Twist2> {
        if self.moving {
            self.moving = false;
            Some(Twist2::ZERO)
        } else {
            None
        }
    }

    fn out(&self, cmd: Option<Twist2>, outcome: Option<Outcome>, status: impl Into<String>) -> Output {
        Output { cmd, state: self.state, outcome, status: status.into() }
    }

    fn finish(&mut self, outcome: Outcome) -> Output {
        self.state = NavState::Idle;
        self.goal = None;
        self.rotation = None;
        self.slow = None;
        self.moving = false;
        let status = match &outcome {
            Outcome::Succeeded => "Goal reached.".to_string(),
            Outcome::Aborted(r) => r.clone(),
            Outcome::Preempted => "Goal preempted.".to_string(),
        };
        // Zero on every end of a goal, moving or not (navigation#750).
        self.out(Some(Twist2::ZERO), Some(outcome), status)
    }

    /// Starts a new goal at time `now` (with an optional xy tolerance); a goal already running is
    /// preempted at once — even during a recovery — and the returned output says so.
    pub fn set_goal(&mut self, goal: Pose2, tolerance: Option<f64>, now: f64) -> Option<Output> {
        let previous = if self.goal.is_some() { Some(self.finish(Outcome::Preempted)) } else { None };
        if !(goal.x.is_finite() && goal.y.is_finite() && goal.yaw.is_finite())
            || tolerance.is_some_and(|t| t.is_nan() || t < 0.0)
        {
            self.goal = Some((goal, tolerance));
            return Some(self.finish(Outcome::Aborted(format!(
                "Aborting on goal because it was sent with an invalid pose ({}, {}, {}) or tolerance",
                goal.x, goal.y, goal.yaw
            ))));
        }
        self.goal = Some((goal, tolerance));
        self.controller.set_tolerance(tolerance, None);
        self.state = NavState::Planning;
        self.recovery_index = 0;
        self.recoveries_run = 0;
        self.escapes_run = 0;
        self.trigger = Trigger::Planning;
        self.last_valid_plan = now;
        self.last_valid_control = now;
        self.last_oscillation_reset = now;
        self.planning_retries = 0;
        self.rotation = None;
        self.slow = None;
        self.stale_since = None;
        self.escape = None;
        self.recovery_escape = None;
        self.last_error.clear();
        self.plan.clear();
        self.wait.reset_episode();
        self.people_wait_s = 0.0;
        previous
    }

    /// The tracked people (in the costmaps' frame) as of `stamp`; they replace the previous list.
    /// While one of them blocks the way the executive waits instead of recovering (bounded by
    /// `people_patience`).
    pub fn set_people(&mut self, people: &[crate::geometry::PersonEstimate], stamp: f64) {
        self.wait.set_people(people, stamp);
        self.controller.set_people(people);
    }

    /// Whether the executive is waiting for a person this cycle.
    pub fn waiting_for_people(&self) -> bool {
        self.waiting_now
    }

    fn update_waiting(&mut self, pose: Pose2, now: f64) {
        let dt = self.last_tick.map_or(0.0, |t| (now - t).clamp(0.0, 1.0));
        self.last_tick = Some(now);
        let blocked =
            self.cfg.people_patience > 0.0 && self.wait.blocked(pose, &self.plan, now, self.cfg.people_block_distance);
        self.waiting_now = self.wait.waiting(blocked, now, self.cfg.people_patience);
        if self.waiting_now {
            // Waiting is progress: no oscillation, no recovery.
            self.last_oscillation_reset = now;
            self.oscillation_pose = pose;
            if !self.moving {
                self.people_wait_s += dt;
            }
        }
    }

    /// Cancels the goal at once (zero velocity commanded); `None` if there was none.
    pub fn cancel(&mut self) -> Option<Output> {
        self.cancel.cancel();
        self.cancel = CancelToken::new();
        if self.goal.is_some() {
            Some(self.finish(Outcome::Preempted))
        } else {
            None
        }
    }

    fn enter_clearing(&mut self, trigger: Trigger) -> Option<Twist2> {
        self.state = NavState::Clearing;
        self.trigger = trigger;
        self.zero_once()
    }

    fn make_plan(&mut self, inp: &Inputs<'_>, goal: Pose2, tol: Option<f64>) -> Result<(), PlanError> {
        let p = self.planner.plan(inp.global.master(), inp.pose, goal, tol, &self.cancel)?;
        self.plan = p.poses;
        self.controller.set_plan(&self.plan).map_err(|_| PlanError::NotFinite {
            what: "goal",
            x: goal.x,
            y: goal.y,
            yaw: goal.yaw,
        })?;
        self.last_valid_plan = inp.now;
        self.last_plan_time = inp.now;
        self.planning_retries = 0;
        if self.trigger == Trigger::Planning {
            self.recovery_index = 0;
        }
        Ok(())
    }

    /// A cycle that cannot run because the caller's data is stale or missing (`why` says which:
    /// a sensor, odometry, the robot's transform): with a goal, zero velocity every cycle and the
    /// reason as status; aborts once it has lasted longer than `controller_patience`. Without a
    /// goal, a zero only if the robot was still being driven.
    pub fn hold(&mut self, now: f64, why: &str) -> Output {
        if self.goal.is_none() {
            let cmd = self.zero_once();
            return self.out(cmd, None, format!("idle: {why}"));
        }
        let since = *self.stale_since.get_or_insert(now);
        if now - since > self.cfg.controller_patience {
            return self.finish(Outcome::Aborted(format!("Aborting: {why} for {:.1} s", now - since)));
        }
        self.moving = false;
        self.out(Some(Twist2::ZERO), None, format!("stopped: {why}"))
    }

    /// One control cycle.
    pub fn tick(&mut self, inp: &mut Inputs<'_>) -> Output {
        let Some((goal, tol)) = self.goal else {
            return self.out(None, None, "idle");
        };
        let now = inp.now;
        // Stale data stops the robot and says why; long enough, it aborts.
        let pose_age = now - inp.pose_stamp;
        let stale = if pose_age > self.cfg.pose_timeout {
            Some(format!("robot pose is {pose_age:.2} s old (limit {:.2} s)", self.cfg.pose_timeout))
        } else if !inp.local.is_current(now) || !inp.global.is_current(now) {
            Some(format!("sensor data is older than expected (sensor_timeout {:.2} s)", self.cfg.sensor_timeout))
        } else {
            None
        };
        if let Some(why) = stale {
            return self.hold(now, &why);
        }
        self.stale_since = None;

        if matches!(self.state, NavState::Planning | NavState::Controlling) {
            self.update_waiting(inp.pose, now);
        } else {
            self.waiting_now = false;
        }
        match self.state {
            NavState::Idle => self.out(None, None, "idle"),
            NavState::Planning => match self.make_plan(inp, goal, tol) {
                Ok(()) => {
                    self.state = NavState::Controlling;
                    self.control(inp, goal, tol)
                }
                Err(e) => {
                    let blocked_by_map = matches!(e, PlanError::GoalInLethal { .. })
                        && inp.global.static_blocked(goal.x, goal.y, self.footprint.inscribed_radius());
                    self.plan_failed(e, now, blocked_by_map)
                }
            },
            NavState::Controlling => self.control(inp, goal, tol),
            NavState::Clearing => self.clear(inp),
        }
    }

    fn plan_failed(&mut self, e: PlanError, now: f64, blocked_by_map: bool) -> Output {
        self.last_error = text::plan_error(&e);
        // Recoveries cannot move a goal out of a wall of the map or onto the map: abort at once,
        // robot still. (A goal blocked only by what the sensors see — a person standing there —
        // gets the usual patience.)
        if blocked_by_map || matches!(e, PlanError::GoalOffMap { .. } | PlanError::NotFinite { .. }) {
            return self.finish(Outcome::Aborted(format!("Aborting on goal: {}", self.last_error)));
        }
        if self.waiting_now {
            // A person in the way: the planner's patience starts again once they are gone.
            self.last_valid_plan = now;
            self.planning_retries = 0;
            let cmd = self.zero_once();
            return self.out(cmd, None, format!("waiting for a person to pass ({})", self.last_error));
        }
        self.planning_retries += 1;
        let out_of_patience = now > self.last_valid_plan + self.cfg.planner_patience
            || (self.cfg.max_planning_retries >= 0 && self.planning_retries > self.cfg.max_planning_retries);
        if out_of_patience {
            let cmd = self.enter_clearing(Trigger::Planning);
            return self.out(cmd, None, self.last_error.clone());
        }
        let cmd = self.zero_once();
        self.out(cmd, None, self.last_error.clone())
    }

    fn control(&mut self, inp: &mut Inputs<'_>, goal: Pose2, tol: Option<f64>) -> Output {
        let now = inp.now;
        if self.cfg.planner_frequency > 0.0 && now - self.last_plan_time >= 1.0 / self.cfg.planner_frequency {
            self.last_plan_time = now;
            if let Err(e) = self.make_plan(inp, goal, tol) {
                self.last_error = text::plan_error(&e);
                if self.waiting_now {
                    self.last_valid_plan = now;
                } else if now > self.last_valid_plan + self.cfg.planner_patience {
                    let cmd = self.enter_clearing(Trigger::Planning);
                    return self.out(cmd, None, self.last_error.clone());
                }
            }
        }
        // Progress resets the oscillation timer: distance, or a net turn (in-place rotation is
        // progress, not oscillation).
        let p = inp.pose;
        let moved =
            (p.x - self.oscillation_pose.x).hypot(p.y - self.oscillation_pose.y) >= self.cfg.oscillation_distance;
        let turned = normalize_angle(p.yaw - self.oscillation_pose.yaw).abs() >= self.cfg.oscillation_angle;
        if moved || turned {
            self.last_oscillation_reset = now;
            self.oscillation_pose = p;
            if self.trigger == Trigger::Oscillation {
                self.recovery_index = 0;
            }
        }
        if self.cfg.oscillation_timeout > 0.0 && now > self.last_oscillation_reset + self.cfg.oscillation_timeout {
            self.last_error = format!("no progress for {:.1} s", now - self.last_oscillation_reset);
            let cmd = self.enter_clearing(Trigger::Oscillation);
            return self.out(cmd, None, self.last_error.clone());
        }
        let state = RobotState { pose: p, twist: inp.twist };
        match self.controller.compute(&state, inp.local.master()) {
            Ok(_) if self.controller.goal_reached() => self.finish(Outcome::Succeeded),
            Ok(cmd) => {
                let status = match self.controller.escape().cloned() {
                    Some(step) => match self.track_escape(p, now, &step) {
                        Ok(s) => s,
                        Err(e) => return self.control_failed(e, now),
                    },
                    None => {
                        self.escape = None;
                        self.driven.push(p);
                        "following the plan".to_string()
                    }
                };
                self.last_valid_control = now;
                if self.trigger == Trigger::Controlling {
                    self.recovery_index = 0;
                }
                let cmd = self.limit_speed(p, cmd);
                self.moving = cmd != Twist2::ZERO;
                self.out(Some(cmd), None, status)
            }
            Err(e) => self.control_failed(e, now),
        }
    }

    /// The controller is escaping a believed collision: fine while the episode gains and stays in
    /// bounds (progress resets the oscillation timer), a control failure naming the cells once not.
    fn track_escape(&mut self, p: Pose2, now: f64, step: &EscapeStep) -> Result<String, ControlError> {
        let (max_m, max_s) = (self.cfg.escape_max_distance, self.cfg.escape_max_time);
        if self.escape.is_none() {
            self.escapes_run += 1;
        }
        let episode = self.escape.get_or_insert_with(|| Episode::new(p, now, step.cost_before));
        match episode.track(p, now, step.cost_before, max_m, max_s) {
            Ok(gained) => {
                if gained {
                    self.last_oscillation_reset = now;
                    self.oscillation_pose = p;
                }
                Ok(escape::status(step))
            }
            Err(why) => Err(escape::trapped_error(p, why, step.cells.clone())),
        }
    }

    fn control_failed(&mut self, e: ControlError, now: f64) -> Output {
        self.last_error = text::control_error(&e);
        if self.waiting_now {
            // Blocked by a person: the controller's patience starts again once they are gone.
            self.last_valid_control = now;
        }
        if now > self.last_valid_control + self.cfg.controller_patience {
            let cmd = self.enter_clearing(Trigger::Controlling);
            return self.out(cmd, None, self.last_error.clone());
        }
        // Within patience move_base replans.
        self.state = NavState::Planning;
        self.last_valid_plan = now;
        self.planning_retries = 0;
        let cmd = self.zero_once();
        self.out(cmd, None, self.last_error.clone())
    }

    /// move_slow_and_clear's speed limit while it lasts.
    fn limit_speed(&mut self, p: Pose2, cmd: Twist2) -> Twist2 {
        let Some(z) = &self.slow else { return cmd };
        if (p.x - z.from.x).hypot(p.y - z.from.y) >= z.distance {
            self.slow = None;
            return cmd;
        }
        let s = cmd.speed();
        let f = if s > z.trans { z.trans / s } else { 1.0 };
        Twist2::new(cmd.vx * f, cmd.vy * f, cmd.wz.clamp(-z.rot, z.rot))
    }

    /// `ferrobase/EscapeRecovery`: while the footprint at the believed pose is trapped, back out
    /// along the path driven while free, slowly, each step checked by the escape rule on both
    /// costmaps; bounded by `limits` (distance m, time s; speed m/s).
    fn escape_recovery(&mut self, inp: &Inputs<'_>, limits: (f64, f64, f64)) -> EscapeTick {
        let (p, now, local) = (inp.pose, inp.now, inp.local.master());
        let (max_m, max_s, speed) = limits;
        if !trapped(local, &self.footprint, p, &mut self.cells) {
            return if self.recovery_escape.take().is_some() { EscapeTick::Done } else { EscapeTick::Skipped };
        }
        let cost = escape_cost(local, &self.footprint, p).unwrap_or(0.0);
        if self.recovery_escape.is_none() {
            self.escapes_run += 1;
        }
        let episode = self.recovery_escape.get_or_insert_with(|| Episode::new(p, now, cost));
        let bounded = episode.track(p, now, cost, max_m, max_s).err();
        let horizon = 2.0 / self.cfg.controller_frequency;
        let cmd = match bounded {
            Some(_) => None,
            None => self.driven.target(p, 0.03).and_then(|t| {
                escape::back_out_command(&[local, inp.global.master()], &self.footprint, p, t, speed, horizon)
            }),
        };
        if let Some(c) = cmd {
            return EscapeTick::Moving(c);
        }
        let why = bounded.unwrap_or_else(|| "backing out along the driven path is blocked or there is none".into());
        let e = escape::trapped_error(p, why, blocking_cells(local, &self.footprint, p));
        self.last_error = format!("escape recovery: {e}");
        self.recovery_escape = None;
        EscapeTick::Done
    }

    fn clear(&mut self, inp: &mut Inputs<'_>) -> Output {
        let now = inp.now;
        if !self.cfg.recovery_behavior_enabled || self.recovery_index >= self.recoveries.len() {
            let reason = text::abort(self.trigger, &self.last_error);
            return self.finish(Outcome::Aborted(reason));
        }
        let p = inp.pose;
        let dt = 1.0 / self.cfg.controller_frequency;
        let recovery = self.recoveries[self.recovery_index].clone();
        let status = format!("recovery {} ({})", self.recovery_index + 1, recovery.name());
        let done_cmd: Option<Twist2> = match &recovery {
            Recovery::ClearCostmap { reset_distance, layer_names, affected, invert, .. } => {
                if matches!(affected, AffectedMaps::Global | AffectedMaps::Both) {
                    inp.global.clear_area(layer_names, p.x, p.y, *reset_distance, *invert);
                }
                if matches!(affected, AffectedMaps::Local | AffectedMaps::Both) {
                    inp.local.clear_area(layer_names, p.x, p.y, *reset_distance, *invert);
                }
                None
            }
            Recovery::MoveSlowAndClear {
                clearing_distance,
                limited_distance,
                limited_trans_speed,
                limited_rot_speed,
                ..
            } => {
                let layers = vec!["obstacle_layer".to_string()];
                inp.global.clear_area(&layers, p.x, p.y, 2.0 * clearing_distance, true);
                inp.local.clear_area(&layers, p.x, p.y, 2.0 * clearing_distance, true);
                self.slow = Some(SlowZone {
                    from: p,
                    distance: *limited_distance,
                    trans: *limited_trans_speed,
                    rot: *limited_rot_speed,
                });
                None
            }
            Recovery::Escape { max_distance, max_time, speed, .. } => {
                match self.escape_recovery(inp, (*max_distance, *max_time, *speed)) {
                    EscapeTick::Moving(cmd) => {
                        self.moving = true;
                        return self.out(Some(cmd), None, format!("{status}: backing out along the driven path"));
                    }
                    EscapeTick::Skipped => {
                        // Not trapped: nothing to escape from; on to the next recovery at once.
                        self.recovery_index += 1;
                        return self.clear(inp);
                    }
                    EscapeTick::Done => None,
                }
            }
            Recovery::Rotate { .. } => {
                let r = self.rotation.get_or_insert(Rotation { last_yaw: p.yaw, turned: 0.0, speed: 0.0 });
                r.turned += normalize_angle(p.yaw - r.last_yaw).abs();
                r.last_yaw = p.yaw;
                if r.turned < std::f64::consts::TAU - 0.05 {
                    // Ramp to 1 rad/s at 2 rad/s², slowing for the last part of the turn.
                    let left = std::f64::consts::TAU - r.turned;
                    r.speed = (r.speed + 2.0 * dt).min(1.0).min((2.0 * 2.0 * left).sqrt()).max(0.2);
                    let w = r.speed;
                    let next = crate::geometry::integrate_twist(p, Twist2::new(0.0, 0.0, w), dt * 2.0);
                    if turn_allowed(inp.local.master(), &self.footprint, p, next, &mut self.cells) {
                        self.moving = true;
                        return self.out(Some(Twist2::new(0.0, 0.0, w)), None, status);
                    }
                    // A potential collision ends the rotation early.
                }
                self.rotation = None;
                self.zero_once()
            }
        };
        self.recovery_index += 1;
        self.recoveries_run += 1;
        self.last_oscillation_reset = now;
        self.oscillation_pose = p;
        self.state = NavState::Planning;
        let cmd = match done_cmd {
            Some(c) => Some(c),
            None => self.zero_once(),
        };
        self.out(cmd, None, status)
    }
}
