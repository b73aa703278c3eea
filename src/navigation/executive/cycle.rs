//! The state machine: a goal starts (preempting the previous one) and ends, each tick is
//! dispatched on the state, and stale data holds the robot still.

use super::{AbortReason, Executive, Inputs, NavState, Outcome, Output, Trigger};
use crate::geometry::{Pose2, Twist2};
use crate::planning::{CancelToken, PlanError};

impl Executive {
    pub(super) fn zero_once(&mut self) -> Option<Twist2> {
        if self.moving {
            self.moving = false;
            Some(Twist2::ZERO)
        } else {
            None
        }
    }

    pub(super) fn out(&self, cmd: Option<Twist2>, outcome: Option<Outcome>, status: impl Into<String>) -> Output {
        Output { cmd, state: self.state, outcome, status: status.into() }
    }

    pub(super) fn finish(&mut self, outcome: Outcome) -> Output {
        self.state = NavState::Idle;
        self.goal = None;
        self.rotation = None;
        self.slow = None;
        self.moving = false;
        let status = match &outcome {
            Outcome::Succeeded => "Goal reached.".to_string(),
            Outcome::Aborted(r) => r.to_string(),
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
            return Some(self.finish(Outcome::Aborted(AbortReason::InvalidGoal { goal })));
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

    pub(super) fn enter_clearing(&mut self, trigger: Trigger) -> Option<Twist2> {
        self.state = NavState::Clearing;
        self.trigger = trigger;
        self.zero_once()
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
            let reason = AbortReason::StaleInputs { why: why.to_string(), for_s: now - since };
            return self.finish(Outcome::Aborted(reason));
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
}
