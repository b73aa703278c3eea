//! `ferrobase amcl`: amcl's node on ferrobase's particle filter — subscribes `scan`,
//! `initialpose` and `map` (or calls `static_map` when `use_map_topic` is false), publishes
//! `amcl_pose`, `particlecloud` and the `map → odom` transform, and serves
//! `global_localization`, `request_nomotion_update` and `set_map`.
//!
//! The node's rooms:
//! - `settings` — what the node reads besides the filter's settings, and dynamic_reconfigure;
//! - `inputs` — the subscriptions and services, into one inbox; `static_map` calls;
//! - `initial_pose` — amcl's checks of an `initialpose` message;
//! - `outputs` — the estimate, the particle cloud, `map → odom`, the saved pose;
//! - `cycle` — the node's state and one step, stage by stage.

mod cycle;
mod initial_pose;
mod inputs;
mod outputs;
mod settings;

pub use initial_pose::{initial_pose_of, InitialPoseError};

use super::node::{install_signal_handlers, parse_ros_args, Node, NodeError};
use super::reconfigure::SpecError;
use crate::params::ParamError;

/// Why the node stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AmclNodeError {
    /// The node.
    #[error(transparent)]
    Node(#[from] NodeError),
    /// A parameter.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The shipped dynamic_reconfigure description (AMCL.cfg) could not be read.
    #[error(transparent)]
    Spec(#[from] SpecError),
}

/// Runs the node until shutdown.
pub fn run(args: &[String]) -> Result<(), AmclNodeError> {
    let ros = parse_ros_args(args);
    let node = Node::init("amcl", &ros)?;
    install_signal_handlers();
    let r = cycle::AmclNode::start(&node).map(|mut amcl| {
        while !node.is_shutdown() {
            amcl.step();
        }
    });
    node.shutdown();
    r
}
