//! `move_base_msgs`: the `move_base` action's goal, feedback and result, and `RecoveryStatus`.

use super::actionlib_msgs::{GoalID, GoalStatus};
use super::geometry_msgs::PoseStamped;
use super::std_msgs::Header;

message! {
    /// `move_base_msgs/MoveBaseGoal`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct MoveBaseGoal = "move_base_msgs/MoveBaseGoal" {
        /// Where to go.
        pub target_pose: PoseStamped,
    }
}

message! {
    /// `move_base_msgs/MoveBaseActionGoal` (`move_base/goal`).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct MoveBaseActionGoal = "move_base_msgs/MoveBaseActionGoal" {
        /// Time the client sent it.
        pub header: Header,
        /// Goal id.
        pub goal_id: GoalID,
        /// The goal.
        pub goal: MoveBaseGoal,
    }
}

message! {
    /// `move_base_msgs/MoveBaseFeedback`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct MoveBaseFeedback = "move_base_msgs/MoveBaseFeedback" {
        /// The robot's current pose.
        pub base_position: PoseStamped,
    }
}

message! {
    /// `move_base_msgs/MoveBaseActionFeedback` (`move_base/feedback`).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct MoveBaseActionFeedback = "move_base_msgs/MoveBaseActionFeedback" {
        /// Time of the feedback.
        pub header: Header,
        /// The goal's status.
        pub status: GoalStatus,
        /// The feedback.
        pub feedback: MoveBaseFeedback,
    }
}

message! {
    /// `move_base_msgs/MoveBaseResult`: no fields.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
    pub struct MoveBaseResult = "move_base_msgs/MoveBaseResult" {}
}

message! {
    /// `move_base_msgs/MoveBaseActionResult` (`move_base/result`).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct MoveBaseActionResult = "move_base_msgs/MoveBaseActionResult" {
        /// Time of the result.
        pub header: Header,
        /// The goal's terminal status.
        pub status: GoalStatus,
        /// The result.
        pub result: MoveBaseResult,
    }
}

message! {
    /// `move_base_msgs/RecoveryStatus` (`move_base/recovery_status`).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct RecoveryStatus = "move_base_msgs/RecoveryStatus" {
        /// The robot's pose when the recovery was triggered.
        pub pose_stamped: PoseStamped,
        /// 0-based index of the recovery being run.
        pub current_recovery_number: u16,
        /// Number of recoveries configured.
        pub total_number_of_recoveries: u16,
        /// Namespace of the recovery being run.
        pub recovery_behavior_name: String,
    }
}
