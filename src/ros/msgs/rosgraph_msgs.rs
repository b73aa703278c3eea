//! `rosgraph_msgs`: `Clock`, the simulated time on `/clock`.

use super::Time;

message! {
    /// `rosgraph_msgs/Clock`: the current simulated time (published on `/clock` by a simulator or
    /// `rosbag play --clock`).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
    pub struct Clock = "rosgraph_msgs/Clock" {
        /// The time now.
        pub clock: Time,
    }
}
