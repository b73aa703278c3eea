//! The executive's side of escaping a believed collision (the rule itself is `control::escape`):
//! an escape *episode* lasts while the controller reports escape steps, and is bounded in distance,
//! time and stalls; the path driven while free is kept so that `ferrobase/EscapeRecovery` can back
//! out along it.

use crate::control::{describe_cells, escape_cost, step_allowed, BlockingCell, ControlError, EscapeStep, MIN_GAIN_M};
use crate::costmap::Costmap;
use crate::geometry::{integrate_twist, normalize_angle, Footprint, Pose2, Twist2};

/// An escape that lowers its cost by less than `MIN_GAIN_M` for this long has stalled, s.
pub const ESCAPE_STALL_S: f64 = 3.0;
/// Poses of the driven path are kept this far apart, m.
const PATH_SPACING_M: f64 = 0.02;
/// ... and this many of them (the last few metres).
const PATH_KEEP: usize = 150;

/// One escape: where and when it began, the lowest cost reached and when.
#[derive(Debug, Clone)]
pub(crate) struct Episode {
    start: Pose2,
    since: f64,
    best: f64,
    last_gain: f64,
}

impl Episode {
    pub(crate) fn new(start: Pose2, now: f64, cost: f64) -> Self {
        Self { start, since: now, best: cost, last_gain: now }
    }

    /// Takes this cycle's cost; `Err` with the reason once the escape is out of bounds (`max_m`
    /// from its start, `max_s` long, or stalled for `ESCAPE_STALL_S`). `Ok(true)` when it gained.
    pub(crate) fn track(&mut self, p: Pose2, now: f64, cost: f64, max_m: f64, max_s: f64) -> Result<bool, String> {
        let gained = cost < self.best - MIN_GAIN_M;
        if gained {
            (self.best, self.last_gain) = (cost, now);
        }
        let moved = (p.x - self.start.x).hypot(p.y - self.start.y);
        if moved > max_m {
            return Err(format!("the escape moved {moved:.2} m (limit {max_m:.2} m) and the robot is still trapped"));
        }
        if now - self.since > max_s {
            return Err(format!("the escape ran {:.1} s (limit {max_s:.1} s)", now - self.since));
        }
        if now - self.last_gain > ESCAPE_STALL_S {
            return Err(format!("the escape made no progress for {:.1} s", now - self.last_gain));
        }
        Ok(gained)
    }
}

/// The status text of an escape step.
pub(crate) fn status(step: &EscapeStep) -> String {
    format!(
        "escaping: the footprint is in collision or in the inscribed zone (blocking cells: {}); escape cost {:.3} m → {:.3} m",
        describe_cells(&step.cells),
        step.cost_before,
        step.cost_after
    )
}

/// The error that ends an escape: the reason and the cells.
pub(crate) fn trapped_error(p: Pose2, why: String, cells: Vec<BlockingCell>) -> ControlError {
    ControlError::Trapped { x: p.x, y: p.y, why, cells }
}

/// The path driven while the robot was free (believed poses, newest last).
#[derive(Debug, Clone, Default)]
pub(crate) struct DrivenPath {
    poses: Vec<Pose2>,
}

impl DrivenPath {
    /// Adds a pose where the robot was free.
    pub(crate) fn push(&mut self, p: Pose2) {
        if self.poses.last().is_some_and(|q| (q.x - p.x).hypot(q.y - p.y) < PATH_SPACING_M) {
            return;
        }
        if self.poses.len() >= PATH_KEEP {
            self.poses.remove(0);
        }
        self.poses.push(p);
    }

    /// The newest kept pose at least `min_m` from `p`, dropping the nearer ones (they are behind
    /// the robot now).
    pub(crate) fn target(&mut self, p: Pose2, min_m: f64) -> Option<Pose2> {
        while let Some(q) = self.poses.last().copied() {
            if (q.x - p.x).hypot(q.y - p.y) >= min_m {
                return Some(q);
            }
            self.poses.pop();
        }
        None
    }
}

/// A slow command from `p` toward `target` (body frame, at most `speed`), and whether the escape
/// rule admits its next `horizon` seconds on every costmap given.
pub(crate) fn back_out_command(
    maps: &[&Costmap],
    fp: &Footprint,
    p: Pose2,
    target: Pose2,
    speed: f64,
    horizon: f64,
) -> Option<Twist2> {
    let (dx, dy) = (target.x - p.x, target.y - p.y);
    let d = dx.hypot(dy).max(1e-9);
    let (s, c) = p.yaw.sin_cos();
    let (bx, by) = ((c * dx + s * dy) / d * speed, (-s * dx + c * dy) / d * speed);
    let wz = (normalize_angle(target.yaw - p.yaw) * speed / d).clamp(-0.5, 0.5);
    let t = Twist2::new(bx, by, wz);
    let next = integrate_twist(p, t, horizon);
    let mut scratch = Vec::new();
    for c in maps {
        let under = crate::control::blocked_under(c, fp, p, &mut scratch)?;
        let cost = escape_cost(c, fp, p)?;
        step_allowed(c, fp, &under, cost, next, &mut scratch)?;
    }
    Some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_episode_ends_at_its_distance_time_and_stall_bounds() {
        let start = Pose2::new(1.0, 1.0, 0.0);
        let at = |x: f64| Pose2::new(1.0 + x, 1.0, 0.0);
        // gaining 1 cm per second: fine until it has gone 0.055 m
        let mut e = Episode::new(start, 0.0, 0.2);
        for k in 1..=5 {
            assert_eq!(e.track(at(0.01 * k as f64), k as f64, 0.2 - 0.01 * k as f64, 0.055, 100.0), Ok(true));
        }
        let err = e.track(at(0.06), 6.0, 0.14, 0.055, 100.0).unwrap_err();
        assert!(err.contains("moved 0.06 m (limit 0.06 m)"), "{err}");
        // ... until 4 s have passed
        let mut e = Episode::new(start, 0.0, 0.2);
        for k in 1..=4 {
            assert!(e.track(at(0.001 * k as f64), k as f64, 0.2 - 0.01 * k as f64, 1.0, 4.0).is_ok());
        }
        let err = e.track(at(0.005), 4.5, 0.14, 1.0, 4.0).unwrap_err();
        assert!(err.contains("ran 4.5 s (limit 4.0 s)"), "{err}");
        // ... while it gains: no gain for ESCAPE_STALL_S ends it however slow the clock
        let mut e = Episode::new(start, 0.0, 0.2);
        assert_eq!(e.track(at(0.0), ESCAPE_STALL_S, 0.2, 1.0, 100.0), Ok(false));
        let err = e.track(at(0.0), ESCAPE_STALL_S + 0.1, 0.2 - MIN_GAIN_M / 2.0, 1.0, 100.0).unwrap_err();
        assert!(err.contains("no progress"), "{err}");
    }

    #[test]
    fn backing_out_follows_the_driven_path_newest_first() {
        let mut d = DrivenPath::default();
        for k in 0..9 {
            d.push(Pose2::new(0.0125 * k as f64, 0.0, 0.0));
        }
        // poses at least 2 cm apart are kept: 0, 0.025, 0.05, 0.075, 0.1
        assert_eq!(d.target(Pose2::new(0.11, 0.0, 0.0), 0.03).map(|p| p.x), Some(0.0125 * 6.0));
        assert_eq!(d.target(Pose2::new(0.06, 0.0, 0.0), 0.03).map(|p| p.x), Some(0.0125 * 2.0));
        assert_eq!(d.target(Pose2::new(0.0, 0.0, 0.0), 0.03), None);
    }
}
