//! The server state machine against actionlib's behaviour, through its public calls.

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
    assert_eq!(s.on_goal(gid("zero", 0.0), "Z", 12.0).last(), Some(&ActionEvent::NewGoal { id: gid("zero", 12.0) }));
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
