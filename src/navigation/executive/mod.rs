//! The state machine. Commands: `Some(twist)` is to be sent; `None` sends nothing (no zero
//! floods); a zero is sent once when the robot must stop (a goal ends, fails, is cancelled or
//! replaced; control fails), and every cycle while a goal is held by stale or missing data (as
//! move_base does while its sensor data is out of date), so one lost message cannot leave the
//! base driving.
//!
//! Files: `cycle.rs`, the state machine (goals starting and ending, the tick, holding on stale
//! data); `driving.rs`, planning and following the plan with move_base's patience; `progress.rs`,
//! oscillation and people-waiting checks; `recovery.rs`, the recovery behaviours.

mod abort;
mod cycle;
mod driving;
mod progress;
mod recovery;

pub use self::abort::AbortReason;
use self::recovery::{Rotation, SlowZone};
use super::config::{MoveBaseConfig, Recovery};
use super::escape::{DrivenPath, Episode};
use crate::control::Controller;
use crate::costmap::LayeredCostmap;
use crate::geometry::{Footprint, Pose2, Twist2};
use crate::planning::{CancelToken, GlobalPlanner};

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
    /// Given up, and why (its `Display` is move_base's status text).
    Aborted(AbortReason),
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
/// Text for errors, in one place (the abort texts are [`AbortReason`]'s `Display`).
mod text {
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
}
