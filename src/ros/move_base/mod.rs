//! `ferrobase move_base`: the move_base node on the ROS 1 bridge — the same action, topics,
//! services and parameters as move_base, driving ferrobase's executive, costmaps, planners and
//! controllers.
//!
//! The node's rooms:
//! - `setup` — what the parameters say beyond the stack (the base's kinematics, topic names);
//! - `inbox` — what the subscriptions hand to the control loop, bounded between two cycles;
//! - `observe` — scans and point clouds into the costmaps, new footprints;
//! - `services` — `~make_plan` and `~clear_costmaps`;
//! - `outputs` — every publisher, and the messages the node builds;
//! - `people` — the people tracker on one laser source, when a costmap has a people layer;
//! - `cycle` — the node's state and one control cycle, stage by stage.
//! - `goals` — goals and cancels through the action server into the executive;
//!
//! [`run`] is a short loop around one cycle: wait for the next tick on the node's clock (real
//! or simulated), run one cycle.

mod cycle;
mod goals;
mod inbox;
mod observe;
mod outputs;
mod people;
mod services;
mod setup;

pub use observe::{cloud_points, CloudError};
pub use services::MAKE_PLAN_TIMEOUT;

use super::node::{install_signal_handlers, parse_ros_args, Node, NodeError};
use crate::kinematics::KinematicsError;
use std::sync::Arc;

/// Why the node stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MoveBaseError {
    /// The node could not start or talk to the master.
    #[error(transparent)]
    Node(#[from] NodeError),
    /// A `~kinematics` parameter is wrong.
    #[error(transparent)]
    Param(#[from] crate::params::ParamError),
    /// The `~kinematics` parameters do not describe a base.
    #[error("~kinematics: {0}")]
    Kinematics(#[from] KinematicsError),
    /// The parameters do not describe a stack (unknown plugin names, wrong values).
    #[error(transparent)]
    Stack(#[from] crate::navigation::StackError),
    /// A `~people_tracker` setting is out of range.
    #[error(transparent)]
    People(#[from] crate::perception::people::PeopleError),
    /// The control loop panicked (the robot was sent zero velocity as the loop unwound).
    #[error("the control loop panicked: {0}")]
    Panic(String),
}

/// Runs the node until shutdown. `args` are the command-line arguments after `move_base`.
pub fn run(args: &[String]) -> Result<(), MoveBaseError> {
    let ros = parse_ros_args(args);
    let node = Node::init("move_base", &ros)?;
    // After init: until then the default handlers end the process (nothing is registered yet).
    install_signal_handlers();
    // A panic in the loop unwinds through its `CmdVel`, which sends zero velocity and flushes it;
    // the node then unregisters and the error says what happened.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_node(&node)))
        .unwrap_or_else(|p| Err(MoveBaseError::Panic(panic_text(&*p))));
    node.shutdown();
    result
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| p.downcast_ref::<String>().cloned()).unwrap_or_default()
}

/// Cycles on the node's clock, as ros::Rate does, until shutdown: with simulated time the loop
/// waits for `/clock`. Returning (or unwinding) drops the node's `CmdVel`, which sends the last zero
/// and waits for it to be written.
fn run_node(node: &Arc<Node>) -> Result<(), MoveBaseError> {
    let mut mb = cycle::MoveBase::start(node)?;
    let clock = node.clock().clone();
    let mut next_tick = clock.steady();
    while !node.is_shutdown() {
        // Absolute deadlines, as ros::Rate: a late wake-up is made up, the rate does not drift.
        let dt = mb.period();
        next_tick += dt;
        let now = clock.steady();
        if next_tick + dt < now {
            next_tick = now; // more than a cycle behind: start over rather than burst
        }
        // Simulated time before the first /clock: no cycle can run.
        if clock.has_time() && mb.cycle() == cycle::Timeline::Restarted {
            next_tick = clock.steady();
        }
        mb.wait_for(next_tick);
    }
    Ok(())
}
