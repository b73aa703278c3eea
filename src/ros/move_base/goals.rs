//! Goals and cancels through the action server into the executive, as move_base's
//! SimpleActionServer does: a new goal preempts the current one, a goal in another frame is
//! transformed into the global frame, one that cannot be is aborted, and a replaced or cancelled
//! goal's zero velocity is owed to the base.

use super::super::action::{ActionEvent, GoalId};
use super::cycle::MoveBase;
use super::inbox::Inbox;
use crate::geometry::{Pose2, Twist2};
use crate::navigation::Outcome;
use crate::sync::LockExt;
use nalgebra::Point3;

impl MoveBase {
    /// Hands the inbox's goals and cancels to the action server, then acts on what it decided;
    /// returns the command owed to the base (the zero of a goal that ended here).
    pub(super) fn goals_and_cancels(&mut self, ib: &mut Inbox, now: f64) -> Option<Twist2> {
        let mut owed = None;
        for g in ib.goals.drain(..) {
            let id = GoalId { id: g.goal_id.id.clone(), stamp: g.goal_id.stamp.to_secs_f64() };
            let events = self.action.on_goal(id, g.goal, now);
            self.publish_events(events);
        }
        for c in ib.cancels.drain(..) {
            let events = self.action.on_cancel(GoalId { id: c.id, stamp: c.stamp.to_secs_f64() }, now);
            self.publish_events(events);
        }
        if self.action.is_preempt_requested() && !self.action.is_new_goal_available() {
            if let Some(out) = self.exec.cancel() {
                owed = out.cmd.or(Some(Twist2::ZERO));
            }
            let r = self.action.set_preempted("preempted");
            self.publish_result(r);
        }
        if self.action.is_new_goal_available() {
            if let Some(owed_now) = self.accept_goal(now) {
                owed = owed_now.or(owed);
            }
        }
        owed
    }

    fn publish_events(&self, events: Vec<ActionEvent>) {
        for e in events {
            if let ActionEvent::Result(s) = e {
                self.publish_result(Ok(s));
            }
        }
    }

    /// Accepts the new goal and hands it to the executive. `Some(owed)` when a goal was taken
    /// (`owed`: the zero of the goal it replaced, if any, unless this cycle commands the new one).
    fn accept_goal(&mut self, now: f64) -> Option<Option<Twist2>> {
        let acc = self.action.accept_new_goal(now)?;
        self.publish_events(acc.events);
        let tp = &acc.goal.target_pose;
        let g = Pose2::new(tp.pose.position.x, tp.pose.position.y, tp.pose.orientation.yaw());
        let frame = tp.header.frame_id.trim_start_matches('/');
        // The previous goal was preempted by this one (actionlib says so) whatever comes next.
        self.fetch.external_goal();
        let goal = match self.in_global_frame(g, frame) {
            Ok(g) => g,
            Err(text) => {
                // Stop driving to the previous goal. (move_base would drive to the untransformed
                // pose, taken as if it were in its global frame.)
                let owed = self.exec.cancel().map(|prev| prev.cmd.unwrap_or(Twist2::ZERO));
                eprintln!("ferrobase move_base: {text}");
                let r = self.action.set_aborted(&text);
                self.publish_result(r);
                return Some(owed);
            }
        };
        self.out.current_goal(goal, &self.global_frame, self.node.clock().now());
        let Some(prev) = self.exec.set_goal(goal, None, now) else { return Some(None) };
        if let Some(Outcome::Aborted(t)) = &prev.outcome {
            let r = self.action.set_aborted(&t.to_string());
            self.publish_result(r);
        }
        Some(prev.cmd)
    }

    /// A goal pose in `frame` (empty: the global frame) in the global frame, or the reason tf
    /// cannot transform it.
    fn in_global_frame(&self, g: Pose2, frame: &str) -> Result<Pose2, String> {
        let gframe = &self.global_frame;
        if frame.is_empty() || frame == gframe {
            return Ok(g);
        }
        let tf = self.tf.locked();
        let tol = self.current.global_costmap.transform_tolerance;
        match tf.lookup_with_tolerance(gframe, frame, None, tol) {
            Ok(iso) => {
                let p = iso * Point3::new(g.x, g.y, 0.0);
                let (_, _, yaw) = iso.rotation.euler_angles();
                Ok(Pose2::new(p.x, p.y, g.yaw + yaw))
            }
            Err(e) => Err(format!("Failed to transform the goal pose from {frame} into the {gframe} frame: {e}")),
        }
    }
}
