//! Goal intake: goal and cancel messages (`ActionServer::goalCallback` / `cancelCallback`) and
//! [`accept_new_goal`](SimpleActionServerCore::accept_new_goal) handing the waiting goal out.

use super::server::{
    Accepted, ActionEvent, SimpleActionServerCore, Tracker, MAX_FUTURE_STAMP, TEXT_ACCEPTED, TEXT_CANCELED_BY_NEW_GOAL,
    TEXT_CANCELED_BY_STAMP,
};
use super::status::{GoalId, GoalState};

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
    /// actionlib's `GoalIDGenerator::generateID`: `"{node}-{count}-{sec}.{nsec}"` (nanoseconds not
    /// zero-padded, as actionlib prints them), stamped `now`.
    pub(super) fn generate_id(&mut self, now: f64) -> GoalId {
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
            return self.on_tracked_goal(i, stamp, now);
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

    /// A goal message for tracker `i`, already tracked: a cancel that came first completes
    /// (Recalled); otherwise nothing happens. A released tracker's timeout restarts.
    fn on_tracked_goal(&mut self, i: usize, stamp: f64, now: f64) -> Vec<ActionEvent> {
        let mut events = Vec::new();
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
}
