//! Progress checks: move_base's oscillation timer (distance or a net turn resets it) and the
//! patience with people in the way (waiting is progress).

use super::{Executive, Trigger};
use crate::geometry::{normalize_angle, Pose2};

impl Executive {
    /// The tracked people (in the costmaps' frame) as of `stamp`; they replace the previous list.
    /// While one of them blocks the way the executive waits instead of recovering (bounded by
    /// `people_patience`).
    pub fn set_people(&mut self, people: &[crate::geometry::PersonEstimate], stamp: f64) {
        self.wait.set_people(people, stamp);
        self.controller.set_people(people);
    }

    /// Whether the executive is waiting for a person this cycle.
    pub fn waiting_for_people(&self) -> bool {
        self.waiting_now
    }

    pub(super) fn update_waiting(&mut self, pose: Pose2, now: f64) {
        let dt = self.last_tick.map_or(0.0, |t| (now - t).clamp(0.0, 1.0));
        self.last_tick = Some(now);
        let blocked =
            self.cfg.people_patience > 0.0 && self.wait.blocked(pose, &self.plan, now, self.cfg.people_block_distance);
        self.waiting_now = self.wait.waiting(blocked, now, self.cfg.people_patience);
        if self.waiting_now {
            // Waiting is progress: no oscillation, no recovery.
            self.last_oscillation_reset = now;
            self.oscillation_pose = pose;
            if !self.moving {
                self.people_wait_s += dt;
            }
        }
    }

    /// The oscillation check of a controlling cycle at pose `p`: progress (distance, or a net turn:
    /// in-place rotation is progress, not oscillation) resets the timer; `true`, with the reason
    /// as the last error, once there was none for `oscillation_timeout`.
    pub(super) fn no_progress(&mut self, p: Pose2, now: f64) -> bool {
        let moved =
            (p.x - self.oscillation_pose.x).hypot(p.y - self.oscillation_pose.y) >= self.cfg.oscillation_distance;
        let turned = normalize_angle(p.yaw - self.oscillation_pose.yaw).abs() >= self.cfg.oscillation_angle;
        if moved || turned {
            self.last_oscillation_reset = now;
            self.oscillation_pose = p;
            if self.trigger == Trigger::Oscillation {
                self.recovery_index = 0;
            }
        }
        if self.cfg.oscillation_timeout > 0.0 && now > self.last_oscillation_reset + self.cfg.oscillation_timeout {
            self.last_error = format!("no progress for {:.1} s", now - self.last_oscillation_reset);
            return true;
        }
        false
    }
}
