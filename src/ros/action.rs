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
//! non-finite stamp is taken as 0; a stamp more than [`MAX_FUTURE_STAMP`] ahead of `now` is taken
//! as `now` (a goal or cancel stamped in 2100 would otherwise recall every later goal and keep
//! its tracker for ever); where actionlib would keep a tracker forever (a cancel naming an
//! unknown id with stamp 0, a duplicate goal with stamp 0 for a finished goal) its timeout runs from
//! `now`; a next goal that ended before being accepted (a duplicate goal message completing its
//! cancel) is not handed out by `accept_new_goal` (actionlib would make a Recalled goal current).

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
struct Tracker<G> {
    key: u64,
    goal_id: GoalId,
    state: GoalState,
    text: String,
    goal: Option<G>,
    released_at: Option<f64>,
}

impl<G> Tracker<G> {
    fn entry(&self) -> StatusEntry {
        StatusEntry { goal_id: self.goal_id.clone(), status: self.state.as_u8(), text: self.text.clone() }
    }
}

/// actionlib's `ActionServer` + `SimpleActionServer`, without transport (see the module docs).
/// `G` is the goal payload (for `move_base`, the target pose).
#[derive(Debug, Clone)]
pub struct SimpleActionServerCore<G> {
    node_name: String,
    goal_count: u64,
    status_list_timeout: f64,
    trackers: Vec<Tracker<G>>,
    next_key: u64,
    last_cancel: f64,
    current: Option<u64>,
    next: Option<u64>,
    new_goal: bool,
    preempt_request: bool,
    new_goal_preempt_request: bool,
}

/// Goals a server tracks at once, at most (actionlib keeps every one for the status list's
/// timeout); at the cap, the one released longest ago is forgotten first.
pub const MAX_TRACKERS: usize = 1024;

/// How far ahead of the server's clock a goal or cancel stamp may be (peers' clocks differ a
/// little); a later stamp is taken as the server's `now`.
pub const MAX_FUTURE_STAMP: f64 = 5.0;

/// A stamp from the network: non-finite is 0 ("not set"), beyond [`MAX_FUTURE_STAMP`] ahead of
/// `now` is `now`.
fn sanitise(stamp: f64, now: f64) -> f64 {
    if !stamp.is_finite() {
        0.0
    } else if now.is_finite() && stamp > now + MAX_FUTURE_STAMP {
        now
    } else {
        stamp
    }
}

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

    fn idx(&self, key: u64) -> Option<usize> {
        self.trackers.iter().position(|t| t.key == key)
    }

    fn held(&self, key: u64) -> bool {
        self.current == Some(key) || self.next == Some(key)
    }

    /// Below [`MAX_TRACKERS`] again by forgetting released trackers, the one released longest ago
    /// first (only the current and the next goal are held, so one can always go).
    fn make_room(&mut self) {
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
    fn release(&mut self, key: Option<u64>, now: f64) {
        let Some(key) = key else { return };
        if self.held(key) {
            return;
        }
        if let Some(i) = self.idx(key) {
            self.trackers[i].released_at = Some(now);
        }
    }

    /// A terminal transition of tracker `i`; its payload is dropped.
    fn finish(&mut self, i: usize, state: GoalState, text: &str) -> StatusEntry {
        let t = &mut self.trackers[i];
        t.state = state;
        text.clone_into(&mut t.text);
        t.goal = None;
        t.entry()
    }

    /// actionlib's `GoalIDGenerator::generateID`: `"{node}-{count}-{sec}.{nsec}"` (nanoseconds not
    /// zero-padded, as actionlib prints them), stamped `now`.
    fn generate_id(&mut self, now: f64) -> GoalId {
        self.goal_count = self.goal_count.wrapping_add(1);
        let (sec, nsec) = if now.is_finite() && now >= 0.0 {
            let sec = now.floor();
            let nsec = ((now - sec) * 1e9).round() as u64;
            if nsec >= 1_000_000_000 {
                ((sec as u64).saturating_add(1), nsec - 1_000_000_000)
            } else {
                (sec as u64, nsec)
            }
        } else {
            (0, 0)
        };
        GoalId { id: format!("{}-{}-{}.{}", self.node_name, self.goal_count, sec, nsec), stamp: now }
    }

    /// A goal message arrived (`ActionServer::goalCallback`, then `SimpleActionServer::goalCallback`).
    pub fn on_goal(&mut self, id: GoalId, goal: G, now: f64) -> Vec<ActionEvent> {
        self.prune(now);
        let mut events = Vec::new();
        let stamp = sanitise(id.stamp, now);

        if let Some(i) = self.trackers.iter().position(|t| t.goal_id.id == id.id) {
            // Already tracked: a cancel that came first completes; otherwise nothing happens.
            if self.trackers[i].state == GoalState::Recalling {
                let t = &mut self.trackers[i];
                t.state = GoalState::Recalled;
                t.goal = None;
                events.push(ActionEvent::Result(t.entry()));
                let key = t.key;
                if self.next == Some(key) && self.current != Some(key) {
                    // It was the waiting goal: nothing is waiting any more.
                    self.next = self.current;
                    self.new_goal = false;
                    self.new_goal_preempt_request = false;
                }
            }
            if !self.held(self.trackers[i].key) {
                self.trackers[i].released_at = Some(if stamp != 0.0 { stamp } else { now });
            }
            return events;
        }

        self.make_room();
        let goal_id = if id.id.is_empty() {
            self.generate_id(now)
        } else {
            GoalId { id: id.id, stamp: if stamp != 0.0 { stamp } else { now } }
        };
        let key = self.next_key;
        self.next_key += 1;
        self.trackers.push(Tracker {
            key,
            goal_id: goal_id.clone(),
            state: GoalState::Pending,
            text: String::new(),
            goal: Some(goal),
            released_at: None,
        });
        let i = self.trackers.len() - 1;

        if stamp != 0.0 && stamp <= self.last_cancel {
            events.push(ActionEvent::Result(self.finish(i, GoalState::Recalled, TEXT_CANCELED_BY_STAMP)));
            self.trackers[i].released_at = Some(now);
            return events;
        }

        let not_older_than = |k: Option<u64>| {
            k.and_then(|k| self.idx(k)).map_or(true, |j| goal_id.stamp >= self.trackers[j].goal_id.stamp)
        };
        if !(not_older_than(self.current) && not_older_than(self.next)) {
            events.push(ActionEvent::Result(self.finish(i, GoalState::Recalled, TEXT_CANCELED_BY_NEW_GOAL)));
            self.trackers[i].released_at = Some(now);
            return events;
        }

        // The waiting goal, never accepted, is bumped.
        if let Some(n) = self.next.filter(|&n| Some(n) != self.current) {
            if let Some(j) = self.idx(n) {
                if matches!(self.trackers[j].state, GoalState::Pending | GoalState::Recalling) {
                    events.push(ActionEvent::Result(self.finish(j, GoalState::Recalled, TEXT_CANCELED_BY_NEW_GOAL)));
                }
            }
        }
        let old_next = self.next.replace(key);
        self.release(old_next, now);
        self.new_goal = true;
        self.new_goal_preempt_request = false;
        if self.is_active() {
            self.preempt_request = true;
            if let Some(id) = self.current().cloned() {
                events.push(ActionEvent::PreemptRequested { id });
            }
        }
        events.push(ActionEvent::NewGoal { id: goal_id });
        events
    }

    /// A cancel message arrived (`ActionServer::cancelCallback`, then
    /// `SimpleActionServer::preemptCallback` for each goal it moved). Applies to every goal when
    /// id is empty and stamp 0; to goals stamped at or before `stamp` when stamp > 0; and to the
    /// goal with that id when one is given. A Pending goal becomes Recalling (the next goal: it
    /// will be handed out Preempting), an Active one Preempting (the current goal: a
    /// `PreemptRequested` event). An id not seen yet is remembered for when its goal arrives, and
    /// goals arriving later stamped at or before the latest cancel stamp are Recalled.
    pub fn on_cancel(&mut self, id: GoalId, now: f64) -> Vec<ActionEvent> {
        self.prune(now);
        let mut events = Vec::new();
        let stamp = sanitise(id.stamp, now);
        let cancel_all = id.id.is_empty() && stamp == 0.0;
        let mut found = false;
        for i in 0..self.trackers.len() {
            let t = &self.trackers[i];
            let id_match = t.goal_id.id == id.id;
            if !(cancel_all || id_match || (stamp != 0.0 && t.goal_id.stamp <= stamp)) {
                continue;
            }
            found |= id_match;
            let key = t.key;
            if !self.held(key) {
                self.trackers[i].released_at = Some(now);
            }
            let t = &mut self.trackers[i];
            match t.state {
                GoalState::Pending => t.state = GoalState::Recalling,
                GoalState::Active => t.state = GoalState::Preempting,
                _ => continue,
            }
            let goal_id = t.goal_id.clone();
            if self.current == Some(key) {
                self.preempt_request = true;
                events.push(ActionEvent::PreemptRequested { id: goal_id });
            } else if self.next == Some(key) {
                self.new_goal_preempt_request = true;
            }
        }
        if !id.id.is_empty() && !found {
            self.make_room();
            let key = self.next_key;
            self.next_key += 1;
            self.trackers.push(Tracker {
                key,
                goal_id: GoalId { id: id.id, stamp },
                state: GoalState::Recalling,
                text: String::new(),
                goal: None,
                released_at: Some(if stamp != 0.0 { stamp } else { now }),
            });
        }
        if stamp > self.last_cancel {
            self.last_cancel = stamp;
        }
        events
    }

    /// Makes the waiting goal current (`SimpleActionServer::acceptNewGoal`): `None` when no new
    /// goal is waiting. The previous current goal, if still active, is Preempted (its `Result` is
    /// in the events); the new goal becomes Active, or Preempting with a preempt request when it
    /// was canceled while waiting.
    pub fn accept_new_goal(&mut self, now: f64) -> Option<Accepted<G>> {
        if !self.new_goal {
            return None;
        }
        let n = self.next?;
        let Some(ni) = self.idx(n) else {
            self.new_goal = false;
            return None;
        };
        if !matches!(self.trackers[ni].state, GoalState::Pending | GoalState::Recalling)
            || self.trackers[ni].goal.is_none()
        {
            // It ended while waiting: nothing to execute.
            self.new_goal = false;
            self.new_goal_preempt_request = false;
            self.next = self.current;
            self.release(Some(n), now);
            return None;
        }
        let mut events = Vec::new();
        if self.is_active() && self.current != Some(n) {
            if let Some(ci) = self.current.and_then(|c| self.idx(c)) {
                events.push(ActionEvent::Result(self.finish(ci, GoalState::Preempted, TEXT_CANCELED_BY_NEW_GOAL)));
            }
        }
        let old = self.current.replace(n);
        self.new_goal = false;
        self.preempt_request = self.new_goal_preempt_request;
        self.new_goal_preempt_request = false;
        self.release(old, now);

        let t = &mut self.trackers[ni];
        t.state = if t.state == GoalState::Recalling { GoalState::Preempting } else { GoalState::Active };
        TEXT_ACCEPTED.clone_into(&mut t.text);
        let goal = t.goal.take()?;
        let id = t.goal_id.clone();
        if self.preempt_request {
            events.push(ActionEvent::PreemptRequested { id: id.clone() });
        }
        Some(Accepted { id, goal, events })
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
    fn prune(&mut self, now: f64) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn after_time_jumps_back_a_goal_stamped_on_the_new_timeline_is_accepted() {
        let mut a: SimpleActionServerCore<u32> = SimpleActionServerCore::new("/mb");
        a.on_goal(GoalId::new("late", 1000.0), 1, 1000.0);
        assert!(a.accept_new_goal(1000.0).is_some());
        a.set_aborted("time jumped back").unwrap();
        a.on_cancel(GoalId::new("", 1000.5), 1000.5);
        // Without forgetting, a goal stamped 2 s (new timeline) is older than the last goal and
        // the last cancel: recalled.
        let mut b = a.clone();
        let ev = b.on_goal(GoalId::new("new", 2.0), 2, 2.0);
        assert!(ev.iter().any(|e| matches!(e, ActionEvent::Result(s) if s.status == GoalState::Recalled as u8)));
        a.forget_timeline();
        let ev = a.on_goal(GoalId::new("new", 2.0), 2, 2.0);
        assert!(ev.iter().any(|e| matches!(e, ActionEvent::NewGoal { .. })), "{ev:?}");
        assert_eq!(a.accept_new_goal(2.0).map(|g| g.goal), Some(2));
        assert!(a.is_active());
        // No stamp of the old timeline is left to compare new goals against.
        assert!(a.status_list(2.0).iter().all(|e| e.goal_id.stamp <= 2.0), "{:?}", a.status_list(2.0));
    }

    type Server = SimpleActionServerCore<&'static str>;

    fn gid(id: &str, stamp: f64) -> GoalId {
        GoalId::new(id, stamp)
    }

    fn state_of(s: &Server, id: &str, now: f64) -> Option<GoalState> {
        s.status_list(now).into_iter().find(|e| e.goal_id.id == id).and_then(|e| e.state())
    }

    fn result(state: GoalState, id: GoalId, text: &str) -> ActionEvent {
        ActionEvent::Result(StatusEntry { goal_id: id, status: state.as_u8(), text: text.into() })
    }

    /// A server with goal "a" accepted and Active.
    fn running() -> Server {
        let mut s = Server::new("/move_base");
        assert_eq!(s.on_goal(gid("a", 1.0), "A", 1.0), vec![ActionEvent::NewGoal { id: gid("a", 1.0) }]);
        let acc = s.accept_new_goal(1.1).unwrap();
        assert_eq!((acc.id, acc.goal, acc.events), (gid("a", 1.0), "A", vec![]));
        s
    }

    #[test]
    fn accept_and_succeed_with_text() {
        let mut s = Server::new("/move_base");
        assert!(!s.is_active() && s.current().is_none() && s.accept_new_goal(0.0).is_none());
        s.on_goal(gid("a", 1.0), "A", 1.0);
        assert!(s.is_new_goal_available() && !s.is_active());
        assert_eq!(state_of(&s, "a", 1.0), Some(GoalState::Pending));
        s.accept_new_goal(1.1).unwrap();
        assert!(s.is_active() && !s.is_new_goal_available() && !s.is_preempt_requested());
        assert_eq!(s.current_status().unwrap().text, TEXT_ACCEPTED);
        assert_eq!(state_of(&s, "a", 1.1), Some(GoalState::Active));
        let r = s.set_succeeded("Goal reached.").unwrap();
        assert_eq!(r, StatusEntry { goal_id: gid("a", 1.0), status: 3, text: "Goal reached.".into() });
        assert!(!s.is_active());
        assert_eq!(s.current(), Some(&gid("a", 1.0)));
        assert_eq!(s.status_list(2.0), vec![r]);
        assert!(s.accept_new_goal(2.0).is_none(), "a goal is accepted once");
    }

    #[test]
    fn abort_with_text() {
        let mut s = running();
        let r = s.set_aborted("Failed to find a valid plan. Even after executing recovery behaviors.").unwrap();
        assert_eq!(r.state(), Some(GoalState::Aborted));
        assert_eq!(r.text, "Failed to find a valid plan. Even after executing recovery behaviors.");
        assert_eq!(s.status_list(3.0)[0], r);
    }

    #[test]
    fn preemption_by_a_new_goal() {
        let mut s = running();
        let ev = s.on_goal(gid("b", 2.0), "B", 2.0);
        assert_eq!(
            ev,
            vec![ActionEvent::PreemptRequested { id: gid("a", 1.0) }, ActionEvent::NewGoal { id: gid("b", 2.0) }]
        );
        assert!(s.is_preempt_requested() && s.is_new_goal_available() && s.is_active());
        // The old goal is still Active until the executor accepts the new one.
        assert_eq!(state_of(&s, "a", 2.0), Some(GoalState::Active));
        let acc = s.accept_new_goal(2.1).unwrap();
        assert_eq!((acc.id.clone(), acc.goal), (gid("b", 2.0), "B"));
        assert_eq!(acc.events, vec![result(GoalState::Preempted, gid("a", 1.0), TEXT_CANCELED_BY_NEW_GOAL)]);
        assert!(s.is_active() && !s.is_preempt_requested());
        assert_eq!(s.current(), Some(&gid("b", 2.0)));
        assert_eq!(state_of(&s, "a", 2.1), Some(GoalState::Preempted));
        assert_eq!(state_of(&s, "b", 2.1), Some(GoalState::Active));
        // The old goal's tracker was let go at the accept: listed until 2.1 + 5 s.
        assert!(state_of(&s, "a", 7.0).is_some());
        assert!(state_of(&s, "a", 7.2).is_none());
        assert!(state_of(&s, "b", 100.0).is_some());
    }

    #[test]
    fn waiting_goal_replaced_before_acceptance_is_recalled() {
        let mut s = running();
        s.on_goal(gid("b", 2.0), "B", 2.0);
        let ev = s.on_goal(gid("c", 3.0), "C", 3.0);
        assert_eq!(
            ev,
            vec![
                result(GoalState::Recalled, gid("b", 2.0), TEXT_CANCELED_BY_NEW_GOAL),
                ActionEvent::PreemptRequested { id: gid("a", 1.0) },
                ActionEvent::NewGoal { id: gid("c", 3.0) },
            ]
        );
        let acc = s.accept_new_goal(3.1).unwrap();
        assert_eq!(acc.goal, "C");
        assert_eq!(state_of(&s, "b", 3.1), Some(GoalState::Recalled));
        assert_eq!(state_of(&s, "a", 3.1), Some(GoalState::Preempted));
    }

    #[test]
    fn goal_older_than_the_current_one_is_recalled() {
        let mut s = running();
        let ev = s.on_goal(gid("old", 0.5), "OLD", 2.0);
        assert_eq!(ev, vec![result(GoalState::Recalled, gid("old", 0.5), TEXT_CANCELED_BY_NEW_GOAL)]);
        assert!(!s.is_new_goal_available() && !s.is_preempt_requested());
        // Same stamp is not older.
        assert_eq!(s.on_goal(gid("same", 1.0), "S", 2.0).last(), Some(&ActionEvent::NewGoal { id: gid("same", 1.0) }));
        // Older than the waiting goal.
        s.on_goal(gid("newer", 5.0), "N", 2.0);
        assert!(matches!(&s.on_goal(gid("mid", 3.0), "M", 2.0)[..], [ActionEvent::Result(e)] if e.status == 8));
    }

    #[test]
    fn cancel_active_goal_by_id() {
        let mut s = running();
        assert_eq!(s.on_cancel(gid("a", 0.0), 2.0), vec![ActionEvent::PreemptRequested { id: gid("a", 1.0) }]);
        assert!(s.is_preempt_requested() && s.is_active() && !s.is_new_goal_available());
        assert_eq!(state_of(&s, "a", 2.0), Some(GoalState::Preempting));
        // A second cancel changes nothing.
        assert_eq!(s.on_cancel(gid("a", 0.0), 2.1), vec![]);
        let r = s.set_preempted("").unwrap();
        assert_eq!(r.state(), Some(GoalState::Preempted));
        assert!(!s.is_active());
        // The executor could also finish the goal instead: Preempting → Succeeded is allowed.
        let mut t = running();
        t.on_cancel(gid("a", 0.0), 2.0);
        assert_eq!(t.set_succeeded("done anyway").unwrap().state(), Some(GoalState::Succeeded));
        // A cancel for another id leaves the goal alone.
        let mut u = running();
        assert_eq!(u.on_cancel(gid("zzz", 0.0), 2.0), vec![]);
        assert_eq!(state_of(&u, "a", 2.0), Some(GoalState::Active));
    }

    #[test]
    fn cancel_of_the_waiting_goal() {
        let mut s = running();
        s.on_goal(gid("b", 2.0), "B", 2.0);
        // No callback for the waiting goal: it is Recalling until the executor takes it.
        assert_eq!(s.on_cancel(gid("b", 0.0), 2.5), vec![]);
        assert_eq!(state_of(&s, "b", 2.5), Some(GoalState::Recalling));
        assert_eq!(state_of(&s, "a", 2.5), Some(GoalState::Active));
        let acc = s.accept_new_goal(2.6).unwrap();
        assert_eq!(
            acc.events,
            vec![
                result(GoalState::Preempted, gid("a", 1.0), TEXT_CANCELED_BY_NEW_GOAL),
                ActionEvent::PreemptRequested { id: gid("b", 2.0) },
            ]
        );
        assert!(s.is_preempt_requested() && s.is_active());
        assert_eq!(state_of(&s, "b", 2.6), Some(GoalState::Preempting));
        assert_eq!(s.set_preempted("").unwrap().state(), Some(GoalState::Preempted));
        // Canceled while waiting and then bumped by another goal: Recalled.
        let mut t = running();
        t.on_goal(gid("b", 2.0), "B", 2.0);
        t.on_cancel(gid("b", 0.0), 2.5);
        let ev = t.on_goal(gid("c", 3.0), "C", 3.0);
        assert_eq!(ev[0], result(GoalState::Recalled, gid("b", 2.0), TEXT_CANCELED_BY_NEW_GOAL));
        let acc = t.accept_new_goal(3.1).unwrap();
        assert_eq!(acc.goal, "C");
        assert!(!t.is_preempt_requested(), "the cancel of b does not carry over to c");
    }

    #[test]
    fn cancel_all() {
        let mut s = running();
        s.on_goal(gid("b", 2.0), "B", 2.0);
        let ev = s.on_cancel(GoalId::default(), 3.0);
        assert_eq!(ev, vec![ActionEvent::PreemptRequested { id: gid("a", 1.0) }]);
        assert_eq!(state_of(&s, "a", 3.0), Some(GoalState::Preempting));
        assert_eq!(state_of(&s, "b", 3.0), Some(GoalState::Recalling));
        // Stamp 0 does not move the cancel stamp: later goals stamped after 0 go through.
        assert_eq!(s.last_cancel_stamp(), 0.0);
        assert!(matches!(s.on_goal(gid("c", 0.5), "C", 3.0).last(), Some(ActionEvent::Result(_))));
        assert!(matches!(s.on_goal(gid("d", 4.0), "D", 4.0).last(), Some(ActionEvent::NewGoal { .. })));
    }

    #[test]
    fn cancel_by_stamp_only_older_goals() {
        let mut s = running(); // a @ 1.0, Active
        s.on_goal(gid("b", 3.0), "B", 3.0); // waiting
        let ev = s.on_cancel(gid("", 2.0), 3.5);
        assert_eq!(ev, vec![ActionEvent::PreemptRequested { id: gid("a", 1.0) }]);
        assert_eq!(state_of(&s, "a", 3.5), Some(GoalState::Preempting));
        assert_eq!(state_of(&s, "b", 3.5), Some(GoalState::Pending));
        assert_eq!(s.last_cancel_stamp(), 2.0);
        // At exactly the stamp counts as before it.
        let mut t = running();
        t.on_cancel(gid("", 1.0), 2.0);
        assert_eq!(state_of(&t, "a", 2.0), Some(GoalState::Preempting));
        // An id with a stamp: that goal and every goal stamped at or before the stamp.
        let mut u = running();
        u.on_goal(gid("b", 3.0), "B", 3.0);
        u.on_cancel(gid("b", 1.5), 4.0);
        assert_eq!(state_of(&u, "a", 4.0), Some(GoalState::Preempting));
        assert_eq!(state_of(&u, "b", 4.0), Some(GoalState::Recalling));
    }

    #[test]
    fn goal_stamped_before_the_last_cancel_is_recalled_on_arrival() {
        let mut s = running();
        s.on_cancel(gid("", 10.0), 10.0);
        s.set_preempted("").unwrap();
        let ev = s.on_goal(gid("late", 9.0), "L", 11.0);
        assert_eq!(ev, vec![result(GoalState::Recalled, gid("late", 9.0), TEXT_CANCELED_BY_STAMP)]);
        assert!(!s.is_new_goal_available());
        let ev = s.on_goal(gid("at", 10.0), "T", 11.0);
        assert!(matches!(&ev[..], [ActionEvent::Result(e)] if e.text == TEXT_CANCELED_BY_STAMP));
        // Newer, or unstamped (stamp 0 → now), goals go through.
        assert_eq!(s.on_goal(gid("new", 10.5), "N", 11.0), vec![ActionEvent::NewGoal { id: gid("new", 10.5) }]);
        assert_eq!(
            s.on_goal(gid("zero", 0.0), "Z", 12.0).last(),
            Some(&ActionEvent::NewGoal { id: gid("zero", 12.0) })
        );
        // The recalled ones were never held: gone 5 s after arrival.
        assert!(state_of(&s, "late", 16.0).is_some());
        assert!(state_of(&s, "late", 16.1).is_none());
    }

    #[test]
    fn cancel_before_its_goal_arrives() {
        let mut s = Server::new("/move_base");
        assert_eq!(s.on_cancel(gid("early", 5.0), 5.0), vec![]);
        assert_eq!(state_of(&s, "early", 5.0), Some(GoalState::Recalling));
        // Stamped 4 (before the cancel's 5): it would be recalled by stamp too, but the id matches first.
        let ev = s.on_goal(gid("early", 4.0), "E", 5.5);
        assert_eq!(ev, vec![result(GoalState::Recalled, gid("early", 5.0), "")]);
        assert!(!s.is_new_goal_available() && s.accept_new_goal(6.0).is_none());
        // Its timeout runs from the goal's stamp.
        assert!(state_of(&s, "early", 9.0).is_some());
        assert!(state_of(&s, "early", 9.1).is_none());
    }

    #[test]
    fn duplicate_goal_ids_ignored() {
        let mut s = running();
        assert_eq!(s.on_goal(gid("a", 5.0), "A2", 5.0), vec![]);
        assert!(!s.is_preempt_requested() && !s.is_new_goal_available());
        s.set_succeeded("").unwrap();
        assert_eq!(s.on_goal(gid("a", 6.0), "A3", 6.0), vec![]);
        assert_eq!(state_of(&s, "a", 6.0), Some(GoalState::Succeeded));
        assert_eq!(s.status_list(6.0).len(), 1);
        // A waiting goal sent again stays the one waiting.
        s.on_goal(gid("b", 7.0), "B", 7.0);
        assert_eq!(s.on_goal(gid("b", 7.0), "B2", 7.5), vec![]);
        assert_eq!(s.accept_new_goal(8.0).unwrap().goal, "B");
    }

    #[test]
    fn waiting_goal_canceled_then_sent_again_is_recalled() {
        let mut s = running();
        s.on_goal(gid("b", 2.0), "B", 2.0);
        s.on_cancel(gid("b", 0.0), 2.5);
        let ev = s.on_goal(gid("b", 2.0), "B", 2.6);
        assert_eq!(ev, vec![result(GoalState::Recalled, gid("b", 2.0), "")]);
        assert!(!s.is_new_goal_available() && s.accept_new_goal(2.7).is_none());
        assert_eq!(s.current(), Some(&gid("a", 1.0)));
        assert!(s.is_active());
        // b was let go with the duplicate's stamp; a newer goal is still taken.
        assert!(state_of(&s, "b", 7.1).is_none());
        assert!(matches!(s.on_goal(gid("c", 3.0), "C", 3.0).last(), Some(ActionEvent::NewGoal { .. })));
        assert_eq!(s.accept_new_goal(3.1).unwrap().goal, "C");
    }

    #[test]
    fn empty_id_is_generated() {
        let mut s = Server::new("/move_base");
        let ev = s.on_goal(gid("", 3.0), "X", 12.5);
        assert_eq!(ev, vec![ActionEvent::NewGoal { id: gid("/move_base-1-12.500000000", 12.5) }]);
        let ev = s.on_goal(gid("", 0.0), "Y", 13.000005);
        assert_eq!(ev.last(), Some(&ActionEvent::NewGoal { id: gid("/move_base-2-13.5000", 13.000005) }));
        let acc = s.accept_new_goal(14.0).unwrap();
        assert_eq!((acc.id.id.as_str(), acc.goal), ("/move_base-2-13.5000", "Y"));
        // Rounding to a whole second carries.
        assert_eq!(s.generate_id(1.9999999999).id, "/move_base-3-2.0");
        assert_eq!(s.generate_id(f64::NAN).id, "/move_base-4-0.0");
    }

    #[test]
    fn status_list_timeout_expiry() {
        let mut s = Server::new("/move_base").with_status_list_timeout(2.0);
        assert_eq!(s.status_list_timeout(), 2.0);
        s.on_goal(gid("a", 1.0), "A", 1.0);
        s.accept_new_goal(1.0).unwrap();
        s.set_succeeded("").unwrap();
        // The last current goal stays listed however long ago it ended.
        assert_eq!(s.status_list(1000.0).len(), 1);
        s.on_goal(gid("b", 1000.0), "B", 1000.0);
        s.accept_new_goal(1000.0).unwrap();
        // a let go at 1000: listed while 1000 + 2 >= now.
        assert_eq!(s.status_list(1002.0).len(), 2);
        let l = s.status_list(1002.5);
        assert_eq!(l.len(), 1);
        assert_eq!(l[0].goal_id.id, "b");
        // A cancel on a let-go goal renews its timeout (actionlib makes a new handle for it).
        let mut t = Server::new("n");
        t.on_goal(gid("x", 1.0), "X", 1.0);
        t.on_goal(gid("y", 2.0), "Y", 2.0); // x recalled, let go at 2
        t.on_cancel(gid("x", 0.0), 6.0);
        assert!(state_of(&t, "x", 10.9).is_some());
        assert!(state_of(&t, "x", 11.1).is_none());
        // Invalid timeouts are ignored.
        t.set_status_list_timeout(f64::NAN);
        t.set_status_list_timeout(-1.0);
        assert_eq!(t.status_list_timeout(), DEFAULT_STATUS_LIST_TIMEOUT);
    }

    #[test]
    fn no_double_terminal_transitions() {
        let mut s = running();
        s.set_succeeded("ok").unwrap();
        for r in [s.set_succeeded("again"), s.set_aborted("late"), s.set_preempted("late")] {
            assert!(matches!(r, Err(ActionError::InvalidTransition { status: 3, .. })), "{r:?}");
        }
        assert_eq!(
            s.set_aborted("x").unwrap_err().to_string(),
            "To transition to an aborted state, the goal must be in a preempting or active state, it is currently in \
             state: 3 (goal \"a\")"
        );
        assert_eq!(s.current_status().unwrap().text, "ok");
        // A preempted goal is not preempted again when the next goal is accepted.
        let mut t = running();
        t.on_goal(gid("b", 2.0), "B", 2.0);
        t.set_preempted("stopped").unwrap();
        let acc = t.accept_new_goal(2.1).unwrap();
        assert_eq!(acc.events, vec![]);
        assert_eq!(state_of(&t, "a", 2.1), Some(GoalState::Preempted));
        assert_eq!(t.status_list(2.1).into_iter().find(|e| e.goal_id.id == "a").unwrap().text, "stopped");
        // Cancels and duplicates do not touch terminal goals.
        assert_eq!(t.on_cancel(gid("a", 0.0), 2.2), vec![]);
        assert_eq!(state_of(&t, "a", 2.2), Some(GoalState::Preempted));
    }

    #[test]
    fn no_current_goal_errors() {
        let mut s = Server::new("/move_base");
        assert_eq!(s.set_succeeded(""), Err(ActionError::NoCurrentGoal { action: "set_succeeded" }));
        assert_eq!(s.set_aborted(""), Err(ActionError::NoCurrentGoal { action: "set_aborted" }));
        assert_eq!(s.set_preempted(""), Err(ActionError::NoCurrentGoal { action: "set_preempted" }));
        s.on_goal(gid("a", 1.0), "A", 1.0);
        assert!(s.set_succeeded("").is_err(), "a waiting goal is not current");
        assert!(s.current_status().is_none() && s.feedback_id().is_none());
    }

    #[test]
    fn feedback_only_while_active() {
        let mut s = running();
        assert_eq!(s.feedback_id(), Some(&gid("a", 1.0)));
        s.on_cancel(GoalId::default(), 2.0);
        assert_eq!(s.feedback_id(), Some(&gid("a", 1.0)), "Preempting is still active");
        assert_eq!(s.current_status().unwrap().state(), Some(GoalState::Preempting));
        s.set_preempted("").unwrap();
        assert_eq!(s.feedback_id(), None);
        assert_eq!(s.current(), Some(&gid("a", 1.0)));
    }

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

    /// Regression (issue 27): a cancel stamped in 2100 recalled every later goal.
    #[test]
    fn stamps_far_in_the_future_are_taken_as_now() {
        let mut s = Server::new("n");
        let y2100 = 4.1e9;
        s.on_cancel(gid("", y2100), 10.0);
        assert_eq!(s.last_cancel_stamp(), 10.0);
        assert!(matches!(s.on_goal(gid("a", 11.0), "A", 11.0).last(), Some(ActionEvent::NewGoal { .. })));
        s.accept_new_goal(11.0).unwrap();
        // A goal stamped in 2100 does not outrank every later goal either.
        s.on_goal(gid("b", y2100), "B", 12.0);
        assert!(matches!(s.on_goal(gid("c", 13.0), "C", 13.0).last(), Some(ActionEvent::NewGoal { .. })));
        // A little ahead (clock skew between machines) is kept.
        s.on_cancel(gid("", 16.0), 13.0);
        assert_eq!(s.last_cancel_stamp(), 16.0);
    }

    /// A flood of goals and of cancels naming unknown ids keeps at most MAX_TRACKERS trackers,
    /// and the current goal stays tracked.
    #[test]
    fn trackers_are_bounded_under_a_flood() {
        let mut s = Server::new("n");
        s.on_goal(gid("current", 1.0), "C", 1.0);
        s.accept_new_goal(1.0).unwrap();
        for k in 0..3 * MAX_TRACKERS {
            let t = 2.0 + k as f64 * 1e-4;
            s.on_goal(gid(&format!("g{k}"), t), "G", t);
            s.on_cancel(gid(&format!("unknown{k}"), 0.0), t);
        }
        let list = s.status_list(3.0);
        assert!(list.len() <= MAX_TRACKERS, "{} trackers", list.len());
        assert!(list.iter().any(|e| e.goal_id.id == "current"));
    }

    #[test]
    fn non_finite_stamps_are_unset() {
        let mut s = Server::new("n");
        assert_eq!(s.on_goal(gid("a", f64::NAN), "A", 3.0), vec![ActionEvent::NewGoal { id: gid("a", 3.0) }]);
        s.accept_new_goal(3.0).unwrap();
        // A NaN cancel stamp is a cancel-by-id only, and does not poison the cancel stamp.
        s.on_cancel(gid("zz", f64::INFINITY), 3.0);
        assert_eq!(s.last_cancel_stamp(), 0.0);
        assert!(s.is_active() && !s.is_preempt_requested());
        assert!(matches!(s.on_goal(gid("b", 4.0), "B", 4.0).last(), Some(ActionEvent::NewGoal { .. })));
    }
}
