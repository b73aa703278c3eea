//! The actionlib server core of `move_base`'s `SimpleActionServer`, transport-free: the bridge
//! feeds it the `goal` and `cancel` topics (converted to [`GoalId`] + payload), publishes what it
//! returns on `result` and `status`, and the executive drives the current goal through it.
//!
//! It is actionlib's `ActionServer` (`action_server_imp.h`: `goalCallback`, `cancelCallback`,
//! `publishStatus`), its goal handles (`server_goal_handle_imp.h`: the status transitions) and
//! `SimpleActionServer` (`simple_action_server_imp.h`: one current and one next goal,
//! `acceptNewGoal`, the preempt flags) as one state machine:
//!
//! - a goal whose id is already tracked is ignored (a goal a cancel was waiting for is Recalled);
//!   an empty id gets a generated one (`"{node}-{count}-{sec}.{nsec}"`, stamped now); stamp 0
//!   becomes now;
//! - a goal stamped (non-zero and) at or before the latest cancel stamp is Recalled at once;
//! - a goal older than the current or the next goal is Recalled; otherwise it becomes the next
//!   goal, a previous next goal that was never accepted is Recalled, and an active current goal
//!   gets a preempt request;
//! - [`accept_new_goal`](SimpleActionServerCore::accept_new_goal) makes the next goal current
//!   (Pending → Active, or Recalling → Preempting with a preempt request when it was canceled
//!   while waiting) and Preempts the previous current goal if it was still active;
//! - a cancel applies to every goal matching actionlib's rule; a Pending goal becomes Recalling,
//!   an Active one Preempting (a preempt request when it is the current goal); a cancel naming an
//!   id not seen yet is remembered (as a Recalling entry) for the goal when it comes;
//! - the status list holds every tracked goal; a goal leaves it `status_list_timeout` seconds after
//!   the server lets go of it: at once for goals that never became current, when the next goal is
//!   accepted for a current goal. The last goal's final status therefore stays on the status
//!   topic, as with `move_base`.
//!
//! Every status change is one actionlib would publish at once: the bridge should publish
//! [`status_list`](SimpleActionServerCore::status_list) after every call that returns events or
//! changes a state, as well as at its steady rate, and publish every [`ActionEvent::Result`] (and
//! the entries `set_*` return) on the `result` topic.
//!
//! Deliberate differences: the goal-id counter is per server (actionlib's is per process); a
//! non-finite stamp is taken as 0; a stamp more than [`MAX_FUTURE_STAMP`](server::MAX_FUTURE_STAMP) ahead of `now` is taken
//! as `now` (a goal or cancel stamped in 2100 would otherwise recall every later goal and keep
//! its tracker for ever); where actionlib would keep a tracker forever (a cancel naming an
//! unknown id with stamp 0, a duplicate goal with stamp 0 for a finished goal) its timeout runs from
//! `now`; a next goal that ended before being accepted (a duplicate goal message completing its
//! cancel) is not handed out by `accept_new_goal` (actionlib would make a Recalled goal current).
//!
//! Files: `status.rs`, the goal id, state and status entry as `actionlib_msgs` carries them;
//! `server.rs`, the server's state and what it reports: [`SimpleActionServerCore`], its
//! [`ActionEvent`]s, the `set_*` transitions and the status list; `intake.rs`, goal and cancel
//! messages and handing the next goal out.

mod intake;
mod server;
mod status;

pub use self::server::{
    Accepted, ActionError, ActionEvent, SimpleActionServerCore, DEFAULT_STATUS_LIST_TIMEOUT, MAX_TRACKERS,
    TEXT_ACCEPTED, TEXT_CANCELED_BY_NEW_GOAL, TEXT_CANCELED_BY_STAMP,
};
pub use self::status::{GoalId, GoalState, StatusEntry};

#[cfg(test)]
mod tests;
