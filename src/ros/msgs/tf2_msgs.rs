//! `tf2_msgs`: the `/tf` and `/tf_static` message.

use super::geometry_msgs::TransformStamped;

message! {
    /// `tf2_msgs/TFMessage`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct TFMessage = "tf2_msgs/TFMessage" {
        /// The transforms.
        pub transforms: Vec<TransformStamped>,
    }
}
