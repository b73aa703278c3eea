//! The server's state ([`SimpleActionServerCore`]: its trackers, the current and the next goal,
//! the preempt flags), what its calls report ([`ActionEvent`], [`Accepted`], [`ActionError`]),
//! the executor's `set_*` transitions, the status list and the read-only accessors. Goal and
//! cancel messages are taken in by `intake.rs`.

use super::status::{GoalId, GoalState, StatusEntry};

/// What a call asks of the executor and the bridge.
#[derive(Debug, Clone, PartialEq)]
pub enum ActionEvent {
    /// A goal is waiting: [`accept_new_goal`](SimpleActionServerCore::accept_new_goal) will hand
    /// it out (SimpleActionServer's goal callback).
    NewGoal {
        /// The waiting goal (with its generated id, if it came without one).
        id: GoalId,
    },
    /// The current goal should stop: canceled, or a new goal is waiting (the preempt callback).
    /// `move_base` then accepts the new goal if there is one, else calls `set_preempted`.
    PreemptRequested {
        /// The current goal.
        id: GoalId,
    },
    /// A goal ended without the executor (Recalled, or Preempted by an accepted goal): publish it
    /// on the result topic (with an empty result).
    Result(StatusEntry),
}

/// A goal handed to the executor by [`accept_new_goal`](SimpleActionServerCore::accept_new_goal).
#[derive(Debug, Clone, PartialEq)]
pub struct Accepted<G> {
    /// The goal's id, now the current goal.
    pub id: GoalId,
    /// The goal.
    pub goal: G,
    /// `Result` of the previous current goal, Preempted by this one; `PreemptRequested` for this
    /// goal when it was canceled while waiting (it is Preempting: `move_base` preempts it at once).
    pub events: Vec<ActionEvent>,
}

/// Why a `set_*` call was refused. Messages follow actionlib's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ActionError {
    /// No goal has been accepted yet.
    #[error("{action}: there is no current goal (none has been accepted)")]
    NoCurrentGoal {
        /// The refused call.
        action: &'static str,
    },
    /// The current goal is not in a state the transition starts from (e.g. already terminal).
    #[error("To transition to {to}, the goal must be in {from}, it is currently in state: {status} (goal \"{id}\")")]
    InvalidTransition {
        /// The target state, in actionlib's words ("a succeeded state").
        to: &'static str,
        /// The states it may start from ("a preempting or active state").
        from: &'static str,
        /// The goal's current [`GoalState`] value.
        status: u8,
        /// The goal's id.
        id: String,
    },
}

/// actionlib's default `~status_list_timeout`, seconds.
pub const DEFAULT_STATUS_LIST_TIMEOUT: f64 = 5.0;

/// Text of a goal canceled by a newer goal (actionlib's).
pub const TEXT_CANCELED_BY_NEW_GOAL: &str =
    "This goal was canceled because another goal was received by the simple action server";
/// Text of a goal canceled because it is stamped before the last cancel (actionlib's).
pub const TEXT_CANCELED_BY_STAMP: &str = "This goal handle was canceled by the action server because its timestamp is \
                                          before the timestamp of the last cancel request";
/// Text of an accepted goal (actionlib's).
pub const TEXT_ACCEPTED: &str = "This goal has been accepted by the simple action server";

/// actionlib's `StatusTracker`: one goal's status, its payload until accepted, and when the server
/// let go of it (`handle_destruction_time_`; `None` while it is the current or next goal).
#[derive(Debug, Clone)]
pub(super) struct Tracker<G> {
    pub(super) key: u64,
    pub(super) goal_id: GoalId,
    pub(super) state: GoalState,
    pub(super) text: String,
    pub(super) goal: Option<G>,
    pub(super) released_at: Option<f64>,
}

impl<G> Tracker<G> {
    pub(super) fn entry(&self) -> StatusEntry {
        StatusEntry { goal_id: self.goal_id.clone(), status: self.state.as_u8(), text: self.text.clone() }
    }
}

/// actionlib's `ActionServer` + `SimpleActionServer`, without transport (see the module docs).
/// `G` is the goal payload (for `move_base`, the target pose).
#[derive(Debug, Clone)]
pub struct SimpleActionServerCore<G> {
    pub(super) node_name: String,
    pub(super) goal_count: u64,
    pub(super) status_list_timeout: f64,
    pub(super) trackers: Vec<Tracker<G>>,
    pub(super) next_key: u64,
    pub(super) last_cancel: f64,
    pub(super) current: Option<u64>,
    pub(super) next: Option<u64>,
    pub(super) new_goal: bool,
    pub(super) preempt_request: bool,
    pub(super) new_goal_preempt_request: bool,
}

/// Goals a server tracks at once, at most (actionlib keeps every one for the status list's
/// timeout); at the cap, the one released longest ago is forgotten first.
pub const MAX_TRACKERS: usize = 1024;

/// How far ahead of the server's clock a goal or cancel stamp may be (peers' clocks differ a
/// little); a later stamp is taken as the server's `now`.
pub const MAX_FUTURE_STAMP: f64 = 5.0;

impl<G> SimpleActionServerCore<G> {
    /// A server for node `node_name` (e.g. `/move_base`, used in generated goal ids), with the
    /// default status list timeout.
    pub fn new(node_name: impl Into<String>) -> Self {
        Self {
            node_name: node_name.into(),
            goal_count: 0,
            status_list_timeout: DEFAULT_STATUS_LIST_TIMEOUT,
            trackers: Vec::new(),
            next_key: 0,
            last_cancel: 0.0,
            current: None,
            next: None,
            new_goal: false,
            preempt_request: false,
            new_goal_preempt_request: false,
        }
    }

    /// Sets `~status_list_timeout` (seconds, ≥ 0; anything else keeps the current value).
    pub fn with_status_list_timeout(mut self, seconds: f64) -> Self {
        self.set_status_list_timeout(seconds);
        self
    }

    /// Sets `~status_list_timeout` (seconds, ≥ 0; anything else keeps the current value).
    pub fn set_status_list_timeout(&mut self, seconds: f64) {
        if seconds >= 0.0 {
            self.status_list_timeout = seconds;
        }
    }

    /// How long a goal stays listed after the server lets go of it, seconds.
    pub fn status_list_timeout(&self) -> f64 {
        self.status_list_timeout
    }

    pub(super) fn idx(&self, key: u64) -> Option<usize> {
        self.trackers.iter().position(|t| t.key == key)
    }

    pub(super) fn held(&self, key: u64) -> bool {
        self.current == Some(key) || self.next == Some(key)
    }

    /// Below [`MAX_TRACKERS`] again by forgetting released trackers, the one released longest ago
    /// first (only the current and the next goal are held, so one can always go).
    pub(super) fn make_room(&mut self) {
        while self.trackers.len() >= MAX_TRACKERS {
            let oldest = (0..self.trackers.len()).filter(|&i| !self.held(self.trackers[i].key)).min_by(|&a, &b| {
                let at = |i: usize| self.trackers[i].released_at.unwrap_or(f64::NEG_INFINITY);
                at(a).total_cmp(&at(b))
            });
            match oldest {
                Some(i) => {
                    self.trackers.remove(i);
                }
                None => return,
            }
        }
    }

    /// The goal-handle destructor: a tracker neither current nor next starts its timeout now.
    pub(super) fn release(&mut self, key: Option<u64>, now: f64) {
        let Some(key) = key else { return };
        if self.held(key) {
            return;
        }
        if let Some(i) = self.idx(key) {
            self.trackers[i].released_at = Some(now);
        }
    }

    /// A terminal transition of tracker `i`; its payload is dropped.
    pub(super) fn finish(&mut self, i: usize, state: GoalState, text: &str) -> StatusEntry {
        let t = &mut self.trackers[i];
        t.state = state;
        text.clone_into(&mut t.text);
        t.goal = None;
        t.entry()
    }

    /// The current goal's tracker index, for a `set_*` call.
    fn current_index(&self, action: &'static str) -> Result<usize, ActionError> {
        self.current.and_then(|c| self.idx(c)).ok_or(ActionError::NoCurrentGoal { action })
    }

    /// A terminal transition of the current goal from Active or Preempting.
    fn end_current(
        &mut self,
        action: &'static str,
        state: GoalState,
        to: &'static str,
        text: &str,
    ) -> Result<StatusEntry, ActionError> {
        let i = self.current_index(action)?;
        let t = &self.trackers[i];
        match t.state {
            GoalState::Active | GoalState::Preempting => Ok(self.finish(i, state, text)),
            s => Err(ActionError::InvalidTransition {
                to,
                from: "a preempting or active state",
                status: s.as_u8(),
                id: t.goal_id.id.clone(),
            }),
        }
    }

    /// The current goal Succeeded with `text`; returns its status for the result message. Refused
    /// unless the current goal is Active or Preempting.
    pub fn set_succeeded(&mut self, text: &str) -> Result<StatusEntry, ActionError> {
        self.end_current("set_succeeded", GoalState::Succeeded, "a succeeded state", text)
    }

    /// The current goal Aborted with `text`; returns its status for the result message. Refused
    /// unless the current goal is Active or Preempting.
    pub fn set_aborted(&mut self, text: &str) -> Result<StatusEntry, ActionError> {
        self.end_current("set_aborted", GoalState::Aborted, "an aborted state", text)
    }

    /// The current goal was stopped on request (`setPreempted`, i.e. the handle's `setCanceled`):
    /// Preempted from Active or Preempting (Recalled from Pending or Recalling); returns its status
    /// for the result message. Refused when the goal is already terminal.
    pub fn set_preempted(&mut self, text: &str) -> Result<StatusEntry, ActionError> {
        let i = self.current_index("set_preempted")?;
        let t = &self.trackers[i];
        match t.state {
            GoalState::Active | GoalState::Preempting => Ok(self.finish(i, GoalState::Preempted, text)),
            GoalState::Pending | GoalState::Recalling => Ok(self.finish(i, GoalState::Recalled, text)),
            s => Err(ActionError::InvalidTransition {
                to: "a cancelled state",
                from: "a pending, recalling, active, or preempting state",
                status: s.as_u8(),
                id: t.goal_id.id.clone(),
            }),
        }
    }

    /// The status list for the status topic (`ActionServer::publishStatus`): every tracked goal in
    /// arrival order, except those the server let go of more than `status_list_timeout` before
    /// `now`.
    pub fn status_list(&self, now: f64) -> Vec<StatusEntry> {
        self.trackers.iter().filter(|t| !self.expired(t, now)).map(Tracker::entry).collect()
    }

    fn expired(&self, t: &Tracker<G>, now: f64) -> bool {
        t.released_at.is_some_and(|r| r + self.status_list_timeout < now)
    }

    /// Forgets the goals [`status_list`](Self::status_list) no longer shows (done by every call
    /// that adds goals, so the list stays bounded).
    pub(super) fn prune(&mut self, now: f64) {
        let timeout = self.status_list_timeout;
        self.trackers.retain(|t| !t.released_at.is_some_and(|r| r + timeout < now));
    }

    /// The current goal (the last one accepted, whatever its state now), as SimpleActionServer's
    /// `current_goal_`.
    pub fn current(&self) -> Option<&GoalId> {
        let i = self.idx(self.current?)?;
        Some(&self.trackers[i].goal_id)
    }

    /// The current goal's status (for a feedback message's `status` field).
    pub fn current_status(&self) -> Option<StatusEntry> {
        let i = self.idx(self.current?)?;
        Some(self.trackers[i].entry())
    }

    /// The goal feedback is for: the current goal while it is active.
    pub fn feedback_id(&self) -> Option<&GoalId> {
        if self.is_active() {
            self.current()
        } else {
            None
        }
    }

    /// Whether the current goal is Active or Preempting (`SimpleActionServer::isActive`).
    pub fn is_active(&self) -> bool {
        self.current
            .and_then(|c| self.idx(c))
            .is_some_and(|i| matches!(self.trackers[i].state, GoalState::Active | GoalState::Preempting))
    }

    /// Whether the current goal was asked to stop (canceled, or a new goal is waiting); stays set
    /// until the next goal is accepted, as in SimpleActionServer.
    pub fn is_preempt_requested(&self) -> bool {
        self.preempt_request
    }

    /// Whether a goal is waiting for [`accept_new_goal`](Self::accept_new_goal).
    pub fn is_new_goal_available(&self) -> bool {
        self.new_goal
    }

    /// The latest cancel stamp seen (goals stamped at or before it are Recalled on arrival).
    pub fn last_cancel_stamp(&self) -> f64 {
        self.last_cancel
    }

    /// Time went backwards (simulated time restarted, a bag played again). Stamps from the old
    /// timeline would make every new goal look older than the last one (actionlib would recall
    /// each, wedging the server until time caught up) and keep released goals listed for hours:
    /// the latest cancel stamp and every released goal are forgotten, and the goals still held
    /// (current, waiting) count as stamped at 0. End the current goal first.
    pub fn forget_timeline(&mut self) {
        self.last_cancel = 0.0;
        let (current, next) = (self.current, self.next);
        self.trackers.retain(|t| Some(t.key) == current || Some(t.key) == next);
        for t in &mut self.trackers {
            t.goal_id.stamp = 0.0;
        }
    }
}
