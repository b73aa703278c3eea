//! `ferrobase_msgs`: ferrobase's own interfaces — the `Fetch` action (`msg/ferrobase_msgs/`), as
//! actionlib's `genaction.py` splits it into messages.

use super::actionlib_msgs::{GoalID, GoalStatus};
use super::geometry_msgs::PoseStamped;
use super::std_msgs::Header;

message! {
    /// `ferrobase_msgs/FetchGoal`: what to fetch.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct FetchGoal = "ferrobase_msgs/FetchGoal" {
        /// Free text naming a known object and optionally a room ("find an orange").
        pub command: String,
    }
}

message! {
    /// `ferrobase_msgs/FetchResult`: how the mission ended.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct FetchResult = "ferrobase_msgs/FetchResult" {
        /// The robot ended at the approach pose facing the object.
        pub success: bool,
        /// The located object (map frame); empty `frame_id` when not located.
        pub object_pose: PoseStamped,
        /// The approach pose (map frame); empty `frame_id` when none was chosen.
        pub approach_pose: PoseStamped,
        /// Why it ended.
        pub reason: String,
    }
}

message! {
    /// `ferrobase_msgs/FetchFeedback`: one step of the mission.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct FetchFeedback = "ferrobase_msgs/FetchFeedback" {
        /// `parse`, `keypoints`, `travel`, `match`, `locate`, `approach`, `done` or `failed`.
        pub stage: String,
        /// The key-point being visited, −1 when none.
        pub keypoint: i32,
        /// The last S_max, NaN before the first match.
        pub s_max: f32,
        /// A line for the log.
        pub text: String,
    }
}

message! {
    /// `ferrobase_msgs/FetchActionGoal` (`~fetch/goal`).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct FetchActionGoal = "ferrobase_msgs/FetchActionGoal" {
        /// Time the client sent it.
        pub header: Header,
        /// Goal id.
        pub goal_id: GoalID,
        /// The goal.
        pub goal: FetchGoal,
    }
}

message! {
    /// `ferrobase_msgs/FetchActionResult` (`~fetch/result`).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct FetchActionResult = "ferrobase_msgs/FetchActionResult" {
        /// Time of the result.
        pub header: Header,
        /// The goal's terminal status.
        pub status: GoalStatus,
        /// The result.
        pub result: FetchResult,
    }
}

message! {
    /// `ferrobase_msgs/FetchActionFeedback` (`~fetch/feedback`).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct FetchActionFeedback = "ferrobase_msgs/FetchActionFeedback" {
        /// Time of the feedback.
        pub header: Header,
        /// The goal's status.
        pub status: GoalStatus,
        /// The feedback.
        pub feedback: FetchFeedback,
    }
}

message! {
    /// `ferrobase_msgs/FetchAction`: the three action messages in one (genaction's umbrella type;
    /// never sent on a topic, here for completeness and its md5).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct FetchAction = "ferrobase_msgs/FetchAction" {
        /// The goal message.
        pub action_goal: FetchActionGoal,
        /// The result message.
        pub action_result: FetchActionResult,
        /// The feedback message.
        pub action_feedback: FetchActionFeedback,
    }
}
