//! The goal's identity and status as `actionlib_msgs` carries them: [`GoalId`], [`GoalState`]
//! (with `GoalStatus`'s values) and [`StatusEntry`].

/// A goal id (`actionlib_msgs/GoalID`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GoalId {
    /// The id; empty asks the server to make one up.
    pub id: String,
    /// Seconds; 0 means "not set".
    pub stamp: f64,
}

impl GoalId {
    /// A goal id.
    pub fn new(id: impl Into<String>, stamp: f64) -> Self {
        Self { id: id.into(), stamp }
    }
}

/// A goal's state, with `actionlib_msgs/GoalStatus`'s values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum GoalState {
    /// Received, not yet accepted.
    Pending = 0,
    /// Being executed.
    Active = 1,
    /// Canceled after execution started, and the executor stopped (terminal).
    Preempted = 2,
    /// Completed (terminal).
    Succeeded = 3,
    /// Failed during execution (terminal).
    Aborted = 4,
    /// Refused without being executed (terminal).
    Rejected = 5,
    /// Canceled after execution started; the executor has not stopped yet.
    Preempting = 6,
    /// Canceled before being accepted; not confirmed yet.
    Recalling = 7,
    /// Canceled before being accepted (terminal).
    Recalled = 8,
    /// Client-side only: the server no longer lists the goal (terminal).
    Lost = 9,
}

impl GoalState {
    /// The `actionlib_msgs/GoalStatus` value.
    pub const fn as_u8(self) -> u8 {
        self as u8
    }

    /// The state with `GoalStatus` value `v`.
    pub const fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => Self::Pending,
            1 => Self::Active,
            2 => Self::Preempted,
            3 => Self::Succeeded,
            4 => Self::Aborted,
            5 => Self::Rejected,
            6 => Self::Preempting,
            7 => Self::Recalling,
            8 => Self::Recalled,
            9 => Self::Lost,
            _ => return None,
        })
    }

    /// Whether the goal is over (a result has been or will be sent).
    pub const fn is_terminal(self) -> bool {
        matches!(self, Self::Preempted | Self::Succeeded | Self::Aborted | Self::Rejected | Self::Recalled | Self::Lost)
    }
}

/// One goal's status (`actionlib_msgs/GoalStatus`): an entry of the status list, and the status of
/// a result or feedback message.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusEntry {
    /// The goal.
    pub goal_id: GoalId,
    /// A [`GoalState`] value.
    pub status: u8,
    /// The text of the last transition that set one.
    pub text: String,
}

impl StatusEntry {
    /// The status as a [`GoalState`].
    pub fn state(&self) -> Option<GoalState> {
        GoalState::from_u8(self.status)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goal_state_values() {
        for v in 0..=9u8 {
            assert_eq!(GoalState::from_u8(v).map(GoalState::as_u8), Some(v));
        }
        assert_eq!(GoalState::from_u8(10), None);
        assert_eq!(GoalState::Recalled as u8, 8);
        let terminal: Vec<u8> =
            (0..=9).filter(|&v| GoalState::from_u8(v).is_some_and(GoalState::is_terminal)).collect();
        assert_eq!(terminal, vec![2, 3, 4, 5, 8, 9]);
    }
}
