//! The recovery behaviours (move_base's `clear_costmap_recovery`, `rotate_recovery`,
//! `move_slow_and_clear` and `ferrobase/EscapeRecovery`), run one cycle at a time while clearing;
//! when the sequence is exhausted the goal is aborted.

use super::super::config::{AffectedMaps, Recovery};
use super::super::escape::{self, Episode};
use super::{AbortReason, Executive, Inputs, NavState, Outcome, Output};
use crate::control::{blocking_cells, escape_cost, trapped, turn_allowed};
use crate::geometry::{normalize_angle, Pose2, Twist2};

/// One cycle of `ferrobase/EscapeRecovery`.
enum EscapeTick {
    /// The robot was not trapped when it began: nothing to do.
    Skipped,
    /// Still backing out.
    Moving(Twist2),
    /// Free, or given up (the reason is in the last error).
    Done,
}
/// What one cycle of a recovery did.
enum Step {
    /// Still running (or the next recovery ran at once): this is the cycle's output.
    Running(Output),
    /// Finished; the command of its last cycle (`None`: a zero once, if the robot was moving).
    Done(Option<Twist2>),
}

/// `rotate_recovery`'s turn so far.
pub(super) struct Rotation {
    last_yaw: f64,
    turned: f64,
    speed: f64,
}

/// `move_slow_and_clear`'s speed limit: from where, how far, how fast.
pub(super) struct SlowZone {
    from: Pose2,
    distance: f64,
    trans: f64,
    rot: f64,
}

impl Executive {
    /// move_slow_and_clear's speed limit while it lasts.
    pub(super) fn limit_speed(&mut self, p: Pose2, cmd: Twist2) -> Twist2 {
        let Some(z) = &self.slow else { return cmd };
        if (p.x - z.from.x).hypot(p.y - z.from.y) >= z.distance {
            self.slow = None;
            return cmd;
        }
        let s = cmd.speed();
        let f = if s > z.trans { z.trans / s } else { 1.0 };
        Twist2::new(cmd.vx * f, cmd.vy * f, cmd.wz.clamp(-z.rot, z.rot))
    }

    /// `ferrobase/EscapeRecovery`: while the footprint at the believed pose is trapped, back out
    /// along the path driven while free, slowly, each step checked by the escape rule on both
    /// costmaps; bounded by `limits` (distance m, time s; speed m/s).
    fn escape_recovery(&mut self, inp: &Inputs<'_>, limits: (f64, f64, f64)) -> EscapeTick {
        let (p, now, local) = (inp.pose, inp.now, inp.local.master());
        let (max_m, max_s, speed) = limits;
        if !trapped(local, &self.footprint, p, &mut self.cells) {
            return if self.recovery_escape.take().is_some() { EscapeTick::Done } else { EscapeTick::Skipped };
        }
        let cost = escape_cost(local, &self.footprint, p).unwrap_or(0.0);
        if self.recovery_escape.is_none() {
            self.escapes_run += 1;
        }
        let episode = self.recovery_escape.get_or_insert_with(|| Episode::new(p, now, cost));
        let bounded = episode.track(p, now, cost, max_m, max_s).err();
        let horizon = 2.0 / self.cfg.controller_frequency;
        let cmd = match bounded {
            Some(_) => None,
            None => self.driven.target(p, 0.03).and_then(|t| {
                escape::back_out_command(&[local, inp.global.master()], &self.footprint, p, t, speed, horizon)
            }),
        };
        if let Some(c) = cmd {
            return EscapeTick::Moving(c);
        }
        let why = bounded.unwrap_or_else(|| "backing out along the driven path is blocked or there is none".into());
        let e = escape::trapped_error(p, why, blocking_cells(local, &self.footprint, p));
        self.last_error = format!("escape recovery: {e}");
        self.recovery_escape = None;
        EscapeTick::Done
    }

    pub(super) fn clear(&mut self, inp: &mut Inputs<'_>) -> Output {
        let now = inp.now;
        if !self.cfg.recovery_behavior_enabled || self.recovery_index >= self.recoveries.len() {
            let reason = AbortReason::recoveries_exhausted(self.trigger, &self.last_error);
            return self.finish(Outcome::Aborted(reason));
        }
        let p = inp.pose;
        let recovery = self.recoveries[self.recovery_index].clone();
        let status = format!("recovery {} ({})", self.recovery_index + 1, recovery.name());
        let done_cmd = match self.recovery_step(inp, &recovery, &status) {
            Step::Running(out) => return out,
            Step::Done(cmd) => cmd,
        };
        self.recovery_index += 1;
        self.recoveries_run += 1;
        self.last_oscillation_reset = now;
        self.oscillation_pose = p;
        self.state = NavState::Planning;
        let cmd = match done_cmd {
            Some(c) => Some(c),
            None => self.zero_once(),
        };
        self.out(cmd, None, status)
    }

    /// One cycle of `recovery` at the robot's pose; `status` names it.
    fn recovery_step(&mut self, inp: &mut Inputs<'_>, recovery: &Recovery, status: &str) -> Step {
        let p = inp.pose;
        match recovery {
            Recovery::ClearCostmap { reset_distance, layer_names, affected, invert, .. } => {
                if matches!(affected, AffectedMaps::Global | AffectedMaps::Both) {
                    inp.global.clear_area(layer_names, p.x, p.y, *reset_distance, *invert);
                }
                if matches!(affected, AffectedMaps::Local | AffectedMaps::Both) {
                    inp.local.clear_area(layer_names, p.x, p.y, *reset_distance, *invert);
                }
                Step::Done(None)
            }
            Recovery::MoveSlowAndClear {
                clearing_distance,
                limited_distance,
                limited_trans_speed,
                limited_rot_speed,
                ..
            } => {
                let layers = vec!["obstacle_layer".to_string()];
                inp.global.clear_area(&layers, p.x, p.y, 2.0 * clearing_distance, true);
                inp.local.clear_area(&layers, p.x, p.y, 2.0 * clearing_distance, true);
                self.slow = Some(SlowZone {
                    from: p,
                    distance: *limited_distance,
                    trans: *limited_trans_speed,
                    rot: *limited_rot_speed,
                });
                Step::Done(None)
            }
            Recovery::Escape { max_distance, max_time, speed, .. } => {
                match self.escape_recovery(inp, (*max_distance, *max_time, *speed)) {
                    EscapeTick::Moving(cmd) => {
                        self.moving = true;
                        Step::Running(self.out(Some(cmd), None, format!("{status}: backing out along the driven path")))
                    }
                    EscapeTick::Skipped => {
                        // Not trapped: nothing to escape from; on to the next recovery at once.
                        self.recovery_index += 1;
                        Step::Running(self.clear(inp))
                    }
                    EscapeTick::Done => Step::Done(None),
                }
            }
            Recovery::Rotate { .. } => self.rotate_step(inp, status),
        }
    }

    /// One cycle of `rotate_recovery`: a full turn in place, ramped, ended early by a potential
    /// collision.
    fn rotate_step(&mut self, inp: &Inputs<'_>, status: &str) -> Step {
        let p = inp.pose;
        let dt = 1.0 / self.cfg.controller_frequency;
        let r = self.rotation.get_or_insert(Rotation { last_yaw: p.yaw, turned: 0.0, speed: 0.0 });
        r.turned += normalize_angle(p.yaw - r.last_yaw).abs();
        r.last_yaw = p.yaw;
        if r.turned < std::f64::consts::TAU - 0.05 {
            // Ramp to 1 rad/s at 2 rad/s², slowing for the last part of the turn.
            let left = std::f64::consts::TAU - r.turned;
            r.speed = (r.speed + 2.0 * dt).min(1.0).min((2.0 * 2.0 * left).sqrt()).max(0.2);
            let w = r.speed;
            let next = crate::geometry::integrate_twist(p, Twist2::new(0.0, 0.0, w), dt * 2.0);
            if turn_allowed(inp.local.master(), &self.footprint, p, next, &mut self.cells) {
                self.moving = true;
                return Step::Running(self.out(Some(Twist2::new(0.0, 0.0, w)), None, status));
            }
            // A potential collision ends the rotation early.
        }
        self.rotation = None;
        Step::Done(self.zero_once())
    }
}
