//! Goal checking as base_local_planner does it: within `xy_goal_tolerance`, then within
//! `yaw_goal_tolerance`; with `latch_xy_goal_tolerance` the position, once reached, stays reached
//! while the robot turns.

use crate::geometry::{normalize_angle, Pose2};

/// Where the robot stands relative to the goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalStatus {
    /// Farther than the xy tolerance.
    Approaching,
    /// Within the xy tolerance, not yet the yaw tolerance: rotate in place.
    Rotating,
    /// Within both.
    Reached,
}

/// The goal checker.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalChecker {
    /// xy tolerance, metres.
    pub xy_tolerance: f64,
    /// yaw tolerance, radians.
    pub yaw_tolerance: f64,
    /// Keep the position reached once it was.
    pub latch_xy: bool,
    latched: bool,
}

impl GoalChecker {
    /// A checker with these tolerances.
    pub fn new(xy_tolerance: f64, yaw_tolerance: f64, latch_xy: bool) -> Self {
        Self { xy_tolerance, yaw_tolerance, latch_xy, latched: false }
    }

    /// Per-goal tolerances, or the configured ones where `None`.
    pub fn set_tolerances(&mut self, xy: Option<f64>, yaw: Option<f64>, cfg: &super::ControllerConfig) {
        self.xy_tolerance = xy.unwrap_or(cfg.xy_goal_tolerance);
        self.yaw_tolerance = yaw.unwrap_or(cfg.yaw_goal_tolerance);
    }

    /// Forgets the latch (a new goal).
    pub fn reset(&mut self) {
        self.latched = false;
    }

    /// The status of `pose` with respect to `goal`.
    pub fn check(&mut self, pose: Pose2, goal: Pose2) -> GoalStatus {
        let near = (pose.x - goal.x).hypot(pose.y - goal.y) <= self.xy_tolerance;
        if near && self.latch_xy {
            self.latched = true;
        }
        if !(near || self.latched) {
            return GoalStatus::Approaching;
        }
        if normalize_angle(goal.yaw - pose.yaw).abs() <= self.yaw_tolerance {
            GoalStatus::Reached
        } else {
            GoalStatus::Rotating
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerances_and_latching() {
        let goal = Pose2::new(1.0, 1.0, 0.0);
        let mut g = GoalChecker::new(0.1, 0.05, false);
        assert_eq!(g.check(Pose2::new(0.0, 0.0, 0.0), goal), GoalStatus::Approaching);
        assert_eq!(g.check(Pose2::new(1.05, 1.0, 1.0), goal), GoalStatus::Rotating);
        assert_eq!(g.check(Pose2::new(1.05, 1.0, 0.04), goal), GoalStatus::Reached);
        assert_eq!(g.check(Pose2::new(1.15, 1.0, 0.5), goal), GoalStatus::Approaching);
        let mut l = GoalChecker::new(0.1, 0.05, true);
        assert_eq!(l.check(Pose2::new(1.05, 1.0, 1.0), goal), GoalStatus::Rotating);
        assert_eq!(l.check(Pose2::new(1.15, 1.0, 0.5), goal), GoalStatus::Rotating, "latched");
        l.reset();
        assert_eq!(l.check(Pose2::new(1.15, 1.0, 0.5), goal), GoalStatus::Approaching);
    }
}
