//! Waiting for people: while a tracked person stands or walks in the robot's way (within
//! `people_block_distance` of the robot or of the next metres of the plan), a stopped robot, a
//! failed plan or a failed control cycle is waiting, not failure — the oscillation timer is reset
//! and no recovery starts — for at most `people_patience` seconds of one blocking episode.

use crate::geometry::{PersonEstimate, Pose2};

/// How far along the plan a person counts as in the way, metres.
const PLAN_LOOKAHEAD_M: f64 = 2.0;
/// People not refreshed for this long are forgotten, seconds.
const PEOPLE_MAX_AGE_S: f64 = 1.0;

/// The people the executive knows of and the blocking episode in progress.
#[derive(Debug, Clone, Default)]
pub struct PersonWait {
    people: Vec<PersonEstimate>,
    stamp: f64,
    since: Option<f64>,
}

impl PersonWait {
    /// The tracked people as of `stamp` (they replace the previous list).
    pub fn set_people(&mut self, people: &[PersonEstimate], stamp: f64) {
        self.people = people.iter().filter(|p| p.is_finite()).take(256).copied().collect();
        self.stamp = stamp;
    }

    /// Whether someone, extrapolated to `now`, is within `distance` of the robot at `pose` or of
    /// the first [`PLAN_LOOKAHEAD_M`] of `plan`.
    pub fn blocked(&self, pose: Pose2, plan: &[Pose2], now: f64, distance: f64) -> bool {
        let age = now - self.stamp;
        if !(0.0..=PEOPLE_MAX_AGE_S).contains(&age) {
            return false;
        }
        let mut ahead = vec![pose];
        let mut run = 0.0;
        let start = plan
            .iter()
            .enumerate()
            .min_by(|a, b| {
                let da = (a.1.x - pose.x).hypot(a.1.y - pose.y);
                let db = (b.1.x - pose.x).hypot(b.1.y - pose.y);
                da.total_cmp(&db)
            })
            .map_or(0, |(i, _)| i);
        for w in plan[start.min(plan.len())..].windows(2) {
            run += (w[1].x - w[0].x).hypot(w[1].y - w[0].y);
            ahead.push(w[1]);
            if run > PLAN_LOOKAHEAD_M {
                break;
            }
        }
        self.people.iter().any(|p| {
            let c = p.predict(age);
            ahead.iter().any(|q| (q.x - c.x).hypot(q.y - c.y) <= distance + p.radius)
        })
    }

    /// Whether a lack of progress now is waiting for a person: someone blocks and this episode of
    /// blocking has lasted at most `patience` seconds.
    pub fn waiting(&mut self, blocked: bool, now: f64, patience: f64) -> bool {
        if !blocked {
            self.since = None;
            return false;
        }
        let since = *self.since.get_or_insert(now);
        now - since <= patience
    }

    /// Forgets the episode (a new goal).
    pub fn reset_episode(&mut self) {
        self.since = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Point2;

    fn standing(x: f64, y: f64) -> PersonEstimate {
        PersonEstimate { position: Point2::new(x, y), radius: 0.25, ..Default::default() }
    }

    #[test]
    fn a_person_on_the_plan_blocks_for_at_most_the_patience() {
        let mut w = PersonWait::default();
        let plan: Vec<Pose2> = (0..40).map(|i| Pose2::new(0.1 * i as f64, 0.0, 0.0)).collect();
        w.set_people(&[standing(1.5, 0.2)], 0.0);
        assert!(w.blocked(plan[0], &plan, 0.0, 0.5));
        assert!(!w.blocked(plan[0], &plan, 0.0, 0.5) || w.waiting(true, 0.0, 10.0));
        assert!(w.waiting(true, 9.0, 10.0));
        assert!(!w.waiting(true, 10.5, 10.0), "patience is bounded");
        // Someone off the path, or known only from long ago, does not block.
        w.set_people(&[standing(1.5, 2.0)], 11.0);
        assert!(!w.blocked(plan[0], &plan, 11.0, 0.5));
        w.set_people(&[standing(1.5, 0.2)], 11.0);
        assert!(!w.blocked(plan[0], &plan, 13.0, 0.5));
        // A new episode starts the patience again.
        assert!(!w.waiting(false, 14.0, 10.0));
        assert!(w.waiting(true, 15.0, 10.0));
    }
}
