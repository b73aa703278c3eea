//! Why a goal was given up ([`AbortReason`]): typed for callers that act on the reason, its
//! `Display` the exact text move_base (status text of the action result), the simulator's
//! reports and the tests have always used; serialised as that text, so JSON reports keep their
//! shape.

use super::Trigger;
use crate::geometry::Pose2;
use crate::planning::PlanError;

/// Why the executive (or the simulator around it) gave up a goal.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum AbortReason {
    /// The planner kept failing and the recoveries did not help (or are disabled); the last
    /// error in words (empty when there was none).
    PlanFailed {
        /// The planner's (or an escape's) last error.
        last_error: String,
    },
    /// The controller kept failing, recoveries as above.
    ControlFailed {
        /// The controller's (or an escape's) last error.
        last_error: String,
    },
    /// The robot made no progress for `oscillation_timeout` (it oscillated or was stuck),
    /// recoveries as above.
    Oscillating {
        /// The last error, if any.
        last_error: String,
    },
    /// The goal was sent with a pose that is not finite or a tolerance that is NaN or negative.
    InvalidGoal {
        /// The pose sent.
        goal: Pose2,
    },
    /// The goal lies in a wall of the static map, off the map, or is not finite to the planner:
    /// no recovery can help, so the executive gives up at once.
    GoalRejected(PlanError),
    /// The inputs (a sensor, odometry, the robot's transform) were stale or missing longer than
    /// `controller_patience`.
    StaleInputs {
        /// What was stale, in words.
        why: String,
        /// For how long, seconds.
        for_s: f64,
    },
    /// The simulator's time limit for the goal passed.
    TimedOut {
        /// The limit, seconds.
        after_s: f64,
    },
    /// The simulated robot fell down a drop.
    Fell,
}

impl AbortReason {
    /// The reason after the recoveries run for `trigger` did not help.
    pub fn recoveries_exhausted(trigger: Trigger, last_error: &str) -> Self {
        let last_error = last_error.to_string();
        match trigger {
            Trigger::Planning => Self::PlanFailed { last_error },
            Trigger::Controlling => Self::ControlFailed { last_error },
            Trigger::Oscillation => Self::Oscillating { last_error },
        }
    }
}

impl std::fmt::Display for AbortReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let exhausted = |f: &mut std::fmt::Formatter<'_>, base: &str, last: &str| {
            if last.is_empty() {
                f.write_str(base)
            } else {
                write!(f, "{base} Last error: {last}")
            }
        };
        match self {
            Self::PlanFailed { last_error } => {
                exhausted(f, "Failed to find a valid plan. Even after executing recovery behaviors.", last_error)
            }
            Self::ControlFailed { last_error } => {
                exhausted(f, "Failed to find a valid control. Even after executing recovery behaviors.", last_error)
            }
            Self::Oscillating { last_error } => {
                exhausted(f, "Robot is oscillating. Even after executing recovery behaviors.", last_error)
            }
            Self::InvalidGoal { goal } => write!(
                f,
                "Aborting on goal because it was sent with an invalid pose ({}, {}, {}) or tolerance",
                goal.x, goal.y, goal.yaw
            ),
            Self::GoalRejected(e) => write!(f, "Aborting on goal: {}", super::text::plan_error(e)),
            Self::StaleInputs { why, for_s } => write!(f, "Aborting: {why} for {for_s:.1} s"),
            Self::TimedOut { after_s } => write!(f, "timed out after {after_s:.0} s"),
            Self::Fell => f.write_str("fell"),
        }
    }
}

impl serde::Serialize for AbortReason {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_texts_are_move_base_s_and_the_json_is_the_text() {
        let r = AbortReason::recoveries_exhausted(Trigger::Planning, "");
        assert_eq!(r.to_string(), "Failed to find a valid plan. Even after executing recovery behaviors.");
        let r = AbortReason::recoveries_exhausted(Trigger::Oscillation, "local controller: no valid trajectory");
        assert_eq!(
            r.to_string(),
            "Robot is oscillating. Even after executing recovery behaviors. Last error: local controller: no valid trajectory"
        );
        let r = AbortReason::StaleInputs { why: "odometry is stale".into(), for_s: 2.26 };
        assert_eq!(r.to_string(), "Aborting: odometry is stale for 2.3 s");
        assert_eq!(AbortReason::TimedOut { after_s: 120.0 }.to_string(), "timed out after 120 s");
        assert_eq!(AbortReason::Fell.to_string(), "fell");
        let g = AbortReason::InvalidGoal { goal: Pose2::new(f64::NAN, 1.0, 0.0) };
        assert_eq!(g.to_string(), "Aborting on goal because it was sent with an invalid pose (NaN, 1, 0) or tolerance");
        let o = super::super::Outcome::Aborted(AbortReason::Fell);
        assert_eq!(serde_json::to_string(&o).unwrap(), r#"{"Aborted":"fell"}"#);
    }
}
