//! Local control: follow the global plan on the local costmap with commands the base can execute.
//! A holonomic DWA (`dwa.rs`, dwa_local_planner's parameters) and a constrained MPC (`mpc.rs`, a
//! QP on clarabel) share the goal checker (`goal.rs`), the velocity smoother (`smoother.rs`) and
//! the plan handling (`plan.rs`). Commands never exceed the wheel limits of the base's kinematics.

mod config;
mod dwa;
mod escape;
mod goal;
mod mpc;
mod people;
mod plan;
mod smoother;

pub use config::{ControllerConfig, DwaConfig, MpcConfig};
pub use dwa::Dwa;
pub use escape::{
    best_escape, blocked_under, blocking_cells, describe_cells, escape_command, escape_cost, escape_radius,
    escape_twists, plan_ahead, step_allowed, trapped, turn_allowed, BlockingCell, EscapeStep, ESCAPE_SPEED, MIN_GAIN_M,
};
pub use goal::{GoalChecker, GoalStatus};
pub use mpc::Mpc;
pub use plan::LocalPlan;
pub use smoother::VelocitySmoother;

use crate::costmap::Costmap;
use crate::geometry::{Footprint, Pose2, Twist2};

/// The robot as the controller sees it: pose in the costmap frame and current body twist.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState {
    /// Pose in the local costmap's frame.
    pub pose: Pose2,
    /// Current body twist (odometry).
    pub twist: Twist2,
}

/// Why no command was produced. The caller stops the robot (zero velocity) on any of them.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// No plan has been set.
    #[error("no plan to follow")]
    NoPlan,
    /// Every sampled or optimised command would collide or leave the known map.
    #[error("no valid trajectory among {candidates} candidates: {reason}")]
    NoValidTrajectory {
        /// How many commands were tried.
        candidates: usize,
        /// Why they were rejected, most common first.
        reason: String,
    },
    /// The plan ahead runs through an obstacle in the local costmap.
    #[error("the plan is blocked at ({x:.2}, {y:.2}) (cell ({cell_x}, {cell_y}), cost {cost})")]
    PlanBlocked {
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
        /// Cell column.
        cell_x: u32,
        /// Cell row.
        cell_y: u32,
        /// The cell's cost.
        cost: u8,
    },
    /// The robot is too far from the plan to follow it.
    #[error("the robot is {distance:.2} m from the plan (limit {limit:.2} m)")]
    OffPlan {
        /// Distance to the nearest plan pose, metres.
        distance: f64,
        /// The limit, metres.
        limit: f64,
    },
    /// The robot is outside the local costmap.
    #[error("the robot ({x:.2}, {y:.2}) is outside the local costmap")]
    OffCostmap {
        /// x.
        x: f64,
        /// y.
        y: f64,
    },
    /// The footprint at the believed pose is in collision or in the inscribed zone, and no slow
    /// motion that the escape rule admits gets it out.
    #[error(
        "the footprint at ({x:.2}, {y:.2}) is in collision or in the inscribed zone and {why}; blocking cells: {}",
        describe_cells(.cells)
    )]
    Trapped {
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
        /// Why it stays trapped.
        why: String,
        /// The cells that trap it.
        cells: Vec<BlockingCell>,
    },
    /// The state or the plan has NaN or infinite values.
    #[error("{0} is not finite")]
    NotFinite(&'static str),
}

/// A local controller: given the plan, one command per control cycle.
pub trait Controller {
    /// Replaces the plan (poses in the local costmap's frame).
    fn set_plan(&mut self, plan: &[Pose2]) -> Result<(), ControlError>;
    /// The command for this cycle; `Ok(Twist2::ZERO)` once the goal is reached.
    fn compute(&mut self, state: &RobotState, costmap: &Costmap) -> Result<Twist2, ControlError>;
    /// Whether the last `compute` found the goal reached (position and heading).
    fn goal_reached(&self) -> bool;
    /// Overrides the goal tolerances for the current goal (`None` keeps the configured one).
    fn set_tolerance(&mut self, xy: Option<f64>, yaw: Option<f64>);
    /// What the last `compute` did to escape, if the robot was trapped there (`escape.rs`); `None`
    /// when it followed the plan as usual.
    fn escape(&self) -> Option<&EscapeStep>;
    /// Replaces the (padded) footprint the trajectories are checked with, from the next cycle
    /// (costmap_2d's `~footprint` topic: a robot that picked up a cart).
    fn set_footprint(&mut self, footprint: Footprint);
    /// The tracked people (the local costmap's frame, current now), whose predicted positions the
    /// candidate trajectories are checked against; ignored by a controller that does not (MPC).
    fn set_people(&mut self, _people: &[crate::geometry::PersonEstimate]) {}
}
