//! `ferrobase people_tracker`: the people tracker as its own ROS 1 node, for a robot that keeps
//! another move_base — subscribes `scan` (`sensor_msgs/LaserScan`) and, with `~use_map`, the
//! latched `map`; places each scan with tf in `~fixed_frame`; publishes the tracks on `people`
//! (`geometry_msgs/PoseArray`: positions, heading of the velocity) and `people_markers`
//! (`visualization_msgs/MarkerArray` for rviz).
//!
//! The node's rooms:
//! - `settings` — the private parameters (the tracker's, named as its fields, and the node's);
//! - `cycle` — the inbox the subscriptions fill (bounded), and one step: the map, the scans in
//!   order, the outputs.

mod cycle;
mod settings;

use super::node::{install_signal_handlers, parse_ros_args, Node, NodeError};
use crate::params::ParamError;
use crate::perception::people::PeopleError;

/// Why the node stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PeopleTrackerNodeError {
    /// The node.
    #[error(transparent)]
    Node(#[from] NodeError),
    /// A parameter has the wrong type.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A tracker setting is out of range.
    #[error(transparent)]
    Tracker(#[from] PeopleError),
}

/// Runs the node until shutdown. `args` are the command-line arguments after `people_tracker`.
pub fn run(args: &[String]) -> Result<(), PeopleTrackerNodeError> {
    let ros = parse_ros_args(args);
    let node = Node::init("people_tracker", &ros)?;
    install_signal_handlers();
    let r = cycle::PeopleTrackerNode::start(&node).map(|mut t| {
        while !node.is_shutdown() {
            t.step();
        }
    });
    node.shutdown();
    r
}
