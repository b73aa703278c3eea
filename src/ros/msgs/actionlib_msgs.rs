//! `actionlib_msgs`: goal ids and statuses.

use super::std_msgs::Header;
use super::Time;

message! {
    /// `actionlib_msgs/GoalID`; on the `cancel` topic an empty id with stamp 0 cancels all goals.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct GoalID = "actionlib_msgs/GoalID" {
        /// When the goal was sent (cancel: goals stamped at or before this).
        pub stamp: Time,
        /// Unique id of the goal.
        pub id: String,
    }
}

message! {
    /// `actionlib_msgs/GoalStatus`; `status` is one of the associated constants.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct GoalStatus = "actionlib_msgs/GoalStatus" {
        /// The goal.
        pub goal_id: GoalID,
        /// Its state ([`GoalStatus::PENDING`] … [`GoalStatus::LOST`]).
        pub status: u8,
        /// Why (free text).
        pub text: String,
    }
}

impl GoalStatus {
    /// Not processed by the action server yet.
    pub const PENDING: u8 = 0;
    /// Being processed.
    pub const ACTIVE: u8 = 1;
    /// Cancelled after it started executing, and finished (terminal).
    pub const PREEMPTED: u8 = 2;
    /// Achieved (terminal).
    pub const SUCCEEDED: u8 = 3;
    /// Aborted by the server during execution (terminal).
    pub const ABORTED: u8 = 4;
    /// Rejected without being processed (terminal).
    pub const REJECTED: u8 = 5;
    /// Cancel requested after it started executing, not finished yet.
    pub const PREEMPTING: u8 = 6;
    /// Cancel requested before it started executing, not confirmed yet.
    pub const RECALLING: u8 = 7;
    /// Cancelled before it started executing (terminal).
    pub const RECALLED: u8 = 8;
    /// The client lost track of it (never sent by a server).
    pub const LOST: u8 = 9;
}

message! {
    /// `actionlib_msgs/GoalStatusArray` (an action server's `status` topic).
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct GoalStatusArray = "actionlib_msgs/GoalStatusArray" {
        /// Time of the status.
        pub header: Header,
        /// Every goal the server tracks.
        pub status_list: Vec<GoalStatus>,
    }
}
