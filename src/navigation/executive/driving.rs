//! Planning and following the plan: a plan made and handed to the controller, failures of either
//! counted against move_base's patience (people in the way reset it), the periodic replan and the
//! controller's own escape from a believed collision.

use super::super::escape::{self, Episode};
use super::{text, AbortReason, Executive, Inputs, NavState, Outcome, Output, Trigger};
use crate::control::{ControlError, EscapeStep, RobotState};
use crate::geometry::{Pose2, Twist2};
use crate::planning::PlanError;

impl Executive {
    pub(super) fn make_plan(&mut self, inp: &Inputs<'_>, goal: Pose2, tol: Option<f64>) -> Result<(), PlanError> {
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

    pub(super) fn plan_failed(&mut self, e: PlanError, now: f64, blocked_by_map: bool) -> Output {
        self.last_error = text::plan_error(&e);
        // Recoveries cannot move a goal out of a wall of the map or onto the map: abort at once,
        // robot still. (A goal blocked only by what the sensors see — a person standing there —
        // gets the usual patience.)
        if blocked_by_map || matches!(e, PlanError::GoalOffMap { .. } | PlanError::NotFinite { .. }) {
            return self.finish(Outcome::Aborted(AbortReason::GoalRejected(e)));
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

    pub(super) fn control(&mut self, inp: &mut Inputs<'_>, goal: Pose2, tol: Option<f64>) -> Output {
        let now = inp.now;
        if let Some(out) = self.replan(inp, goal, tol) {
            return out;
        }
        let p = inp.pose;
        if self.no_progress(p, now) {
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

    /// move_base's periodic replan (`planner_frequency`) while controlling: a failure is patience
    /// used up (`Some`: the cycle goes to clearing) or kept as the last error.
    fn replan(&mut self, inp: &Inputs<'_>, goal: Pose2, tol: Option<f64>) -> Option<Output> {
        let now = inp.now;
        if self.cfg.planner_frequency > 0.0 && now - self.last_plan_time >= 1.0 / self.cfg.planner_frequency {
            self.last_plan_time = now;
            if let Err(e) = self.make_plan(inp, goal, tol) {
                self.last_error = text::plan_error(&e);
                if self.waiting_now {
                    self.last_valid_plan = now;
                } else if now > self.last_valid_plan + self.cfg.planner_patience {
                    let cmd = self.enter_clearing(Trigger::Planning);
                    return Some(self.out(cmd, None, self.last_error.clone()));
                }
            }
        }
        None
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
}
