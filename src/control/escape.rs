//! Getting out of a believed collision. A robot whose footprint, at the pose it believes, touches
//! a lethal or unknown cell or whose centre lies in the inscribed zone is *trapped*: every ordinary
//! trajectory starts in collision, so DWA and MPC would reject them all. The escape rule accepts a
//! slow constant-twist motion instead when, at every step of it,
//!
//! - the footprint covers no lethal or unknown cell that it did not already cover where the
//!   motion began (it never enters an obstacle, and so never a lethal cell of the static map), and
//! - the *escape cost* does not rise, and it ends strictly lower.
//!
//! The escape cost is the footprint's penetration: `R − d`, where `d` is the distance from the
//! robot's centre to the nearest lethal or unknown cell (to the cell's square, not its centre) and
//! `R` is the larger of the circumscribed radius and the inscribed radius plus half a cell diagonal
//! (beyond `R` the outline cannot touch that cell and the centre cell cannot be inscribed), or 0
//! when `d ≥ R`. It falls to 0 only once the robot is out; it never depends on the heading, so
//! turning in place neither helps nor hurts. Bounds on distance and time are the caller's (the
//! executive's): a rule applied cycle by cycle cannot see how long it has been running.

use super::dwa::footprint_cost;
use super::ControlError;
use crate::costmap::cost::{LETHAL_OBSTACLE, NO_INFORMATION};
use crate::costmap::{convex_polygon_cells, Costmap};
use crate::geometry::{integrate_twist, Footprint, Pose2, Twist2};
use crate::kinematics::{Kinematics, WheelLimits};

/// Escape commands are at most this fast, m/s.
pub const ESCAPE_SPEED: f64 = 0.1;
/// Each escape motion is simulated this long, s.
pub const ESCAPE_HORIZON_S: f64 = 1.0;
/// ... in steps of at most this much travel, m.
pub const ESCAPE_STEP_M: f64 = 0.01;
/// An escape motion must lower the escape cost by at least this, m.
pub const MIN_GAIN_M: f64 = 1e-4;
/// Metres of escape cost worth one metre closer to the target (the plan ahead).
const TARGET_WEIGHT: f64 = 0.05;

/// A lethal or unknown cell that keeps the robot trapped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockingCell {
    /// Cell column.
    pub cell_x: u32,
    /// Cell row.
    pub cell_y: u32,
    /// The cell centre's x, metres.
    pub x: f64,
    /// The cell centre's y, metres.
    pub y: f64,
    /// The cell's cost.
    pub cost: u8,
}

impl std::fmt::Display for BlockingCell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "({}, {}) at ({:.2}, {:.2}) cost {}", self.cell_x, self.cell_y, self.x, self.y, self.cost)
    }
}

/// The cells in words, at most four.
pub fn describe_cells(cells: &[BlockingCell]) -> String {
    let mut s: Vec<String> = cells.iter().take(4).map(|c| c.to_string()).collect();
    if cells.len() > 4 {
        s.push(format!("and {} more", cells.len() - 4));
    }
    s.join(", ")
}

/// What one escape decision found.
#[derive(Debug, Clone, PartialEq)]
pub struct EscapeStep {
    /// The escape cost where the robot is, metres.
    pub cost_before: f64,
    /// The escape cost at the end of the chosen motion, metres.
    pub cost_after: f64,
    /// The cells that trap the robot.
    pub cells: Vec<BlockingCell>,
}

fn blocked(v: u8) -> bool {
    v == LETHAL_OBSTACLE || v == NO_INFORMATION
}

/// The escape cost's reach `R`, metres (see the module docs).
pub fn escape_radius(fp: &Footprint, resolution: f64) -> f64 {
    fp.circumscribed_radius().max(fp.inscribed_radius() + resolution * std::f64::consts::FRAC_1_SQRT_2) + 1e-3
}

/// Whether the footprint at `pose` is in collision or its centre in the inscribed zone (or the
/// pose is off the costmap): the state in which every ordinary trajectory is rejected.
pub fn trapped(c: &Costmap, fp: &Footprint, pose: Pose2, scratch: &mut Vec<(u32, u32)>) -> bool {
    footprint_cost(c, fp, pose, scratch, 1).is_none()
}

/// Blocked cells within `r` metres (to the cell's square) of `pose`, with their distances.
fn blocked_near(c: &Costmap, pose: Pose2, r: f64) -> Option<Vec<(f64, u32, u32)>> {
    let (cx, cy) = c.world_to_map(pose.x, pose.y)?;
    let res = c.resolution();
    let k = (r / res).ceil() as i64 + 1;
    let (ox, oy) = c.origin();
    let mut out = Vec::new();
    for y in (cy as i64 - k).max(0)..=(cy as i64 + k).min(c.size_y() as i64 - 1) {
        for x in (cx as i64 - k).max(0)..=(cx as i64 + k).min(c.size_x() as i64 - 1) {
            let v = c.cost(x as u32, y as u32)?;
            if !blocked(v) {
                continue;
            }
            let (x0, y0) = (ox + x as f64 * res, oy + y as f64 * res);
            let dx = (x0 - pose.x).max(pose.x - (x0 + res)).max(0.0);
            let dy = (y0 - pose.y).max(pose.y - (y0 + res)).max(0.0);
            let d = dx.hypot(dy);
            if d < r {
                out.push((d, x as u32, y as u32));
            }
        }
    }
    Some(out)
}

/// The escape cost at `pose`, metres; `None` off the costmap.
pub fn escape_cost(c: &Costmap, fp: &Footprint, pose: Pose2) -> Option<f64> {
    let r = escape_radius(fp, c.resolution());
    let near = blocked_near(c, pose, r)?;
    Some(near.iter().map(|&(d, _, _)| r - d).fold(0.0, f64::max))
}

/// The blocked cells under the footprint at `pose` (costmap_2d's convex fill), sorted; `None` if
/// the footprint leaves the costmap.
pub fn blocked_under(
    c: &Costmap,
    fp: &Footprint,
    pose: Pose2,
    scratch: &mut Vec<(u32, u32)>,
) -> Option<Vec<(u32, u32)>> {
    if !convex_polygon_cells(c, &fp.transformed(&pose), scratch) {
        return None;
    }
    let mut out: Vec<(u32, u32)> =
        scratch.iter().copied().filter(|&(x, y)| c.cost(x, y).is_some_and(blocked)).collect();
    out.sort_unstable();
    out.dedup();
    Some(out)
}

/// The cells that trap the robot at `pose`: the blocked cells under its footprint, or, when there
/// are none, the nearest blocked cells within the escape radius (nearest first).
pub fn blocking_cells(c: &Costmap, fp: &Footprint, pose: Pose2) -> Vec<BlockingCell> {
    let cell = |(x, y): (u32, u32)| {
        let (wx, wy) = c.map_to_world(x, y);
        BlockingCell { cell_x: x, cell_y: y, x: wx, y: wy, cost: c.cost(x, y).unwrap_or(NO_INFORMATION) }
    };
    let mut scratch = Vec::new();
    if let Some(under) = blocked_under(c, fp, pose, &mut scratch).filter(|u| !u.is_empty()) {
        return under.into_iter().map(cell).collect();
    }
    let mut near = blocked_near(c, pose, escape_radius(fp, c.resolution())).unwrap_or_default();
    near.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.2, a.1).cmp(&(b.2, b.1))));
    near.into_iter().map(|(_, x, y)| cell((x, y))).collect()
}

/// The motion from `from` is allowed to reach `to`: no blocked cell under the footprint at `to`
/// that `under_from` (the blocked cells under it at `from`, sorted) lacks, and an escape cost no
/// higher than `cost_from`. Returns the escape cost at `to`.
pub fn step_allowed(
    c: &Costmap,
    fp: &Footprint,
    under_from: &[(u32, u32)],
    cost_from: f64,
    to: Pose2,
    scratch: &mut Vec<(u32, u32)>,
) -> Option<f64> {
    let under = blocked_under(c, fp, to, scratch)?;
    if under.iter().any(|x| under_from.binary_search(x).is_err()) {
        return None;
    }
    escape_cost(c, fp, to).filter(|&e| e <= cost_from + 1e-9)
}

/// The slow motions an escape considers: for a holonomic base 16 directions at the escape speed
/// and half of it, for others forward and backward at both speeds, straight or turning.
pub fn escape_twists(holonomic: bool) -> Vec<Twist2> {
    let mut v = Vec::new();
    for speed in [ESCAPE_SPEED, ESCAPE_SPEED / 2.0] {
        if holonomic {
            v.extend((0..16).map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 16.0;
                Twist2::new(speed * a.cos(), speed * a.sin(), 0.0)
            }));
        } else {
            for vx in [speed, -speed] {
                v.extend([0.0, 0.4, -0.4].map(|w| Twist2::new(vx, 0.0, w)));
            }
        }
    }
    v
}

/// The escape cost after following `t` from `pose` for the escape horizon, if the escape rule
/// admits the motion (every step allowed, and strictly lower at the end).
fn simulate(c: &Costmap, fp: &Footprint, pose: Pose2, t: Twist2, start: (f64, &[(u32, u32)])) -> Option<(f64, Pose2)> {
    let (cost0, under0) = start;
    let travel = t.speed() * ESCAPE_HORIZON_S + t.wz.abs() * fp.circumscribed_radius() * ESCAPE_HORIZON_S;
    let steps = (travel / ESCAPE_STEP_M).ceil().max(1.0) as usize;
    let (mut cost, mut end, mut scratch) = (cost0, pose, Vec::new());
    for k in 1..=steps {
        end = integrate_twist(pose, t, ESCAPE_HORIZON_S * k as f64 / steps as f64);
        cost = step_allowed(c, fp, under0, cost, end, &mut scratch)?;
    }
    (cost < cost0 - MIN_GAIN_M).then_some((cost, end))
}

/// The best admissible escape among `candidates` from `pose`: the lowest escape cost at the end,
/// then the nearest to `target`. `Err` with the blocking cells when none is admissible.
pub fn best_escape(
    c: &Costmap,
    fp: &Footprint,
    pose: Pose2,
    target: Option<Pose2>,
    candidates: &[Twist2],
) -> Result<(Twist2, EscapeStep), Vec<BlockingCell>> {
    let cells = blocking_cells(c, fp, pose);
    let mut scratch = Vec::new();
    let (Some(cost0), Some(under0)) = (escape_cost(c, fp, pose), blocked_under(c, fp, pose, &mut scratch)) else {
        return Err(cells);
    };
    let mut best: Option<(f64, Twist2, f64)> = None;
    for &t in candidates {
        let Some((cost, end)) = simulate(c, fp, pose, t, (cost0, &under0)) else { continue };
        let to_target = target.map_or(0.0, |g| (end.x - g.x).hypot(end.y - g.y));
        let score = cost + TARGET_WEIGHT * to_target;
        if best.map_or(true, |(s, _, _)| score < s) {
            best = Some((score, t, cost));
        }
    }
    match best {
        Some((_, t, cost_after)) => Ok((t, EscapeStep { cost_before: cost0, cost_after, cells })),
        None => Err(cells),
    }
}

/// A turn in place (or any short move) from `from` to `to` is safe: the footprint at `to` is
/// collision-free as usual, or the robot is trapped and the escape rule allows the step (turning
/// a trapped robot lets its sensors see the cells that trap it).
pub fn turn_allowed(c: &Costmap, fp: &Footprint, from: Pose2, to: Pose2, scratch: &mut Vec<(u32, u32)>) -> bool {
    if footprint_cost(c, fp, to, scratch, 1).is_some() {
        return true;
    }
    let (Some(under), Some(cost)) = (blocked_under(c, fp, from, scratch), escape_cost(c, fp, from)) else {
        return false;
    };
    step_allowed(c, fp, &under, cost, to, scratch).is_some()
}

/// A controller's escape decision from `pose`: the best admissible slow motion among those the
/// base's kinematics and wheel limits allow, aiming along `plan` (the poses ahead of the robot).
pub fn escape_command(
    c: &Costmap,
    fp: &Footprint,
    pose: Pose2,
    kin: &dyn Kinematics,
    limits: &WheelLimits,
    plan: &[Pose2],
) -> Result<(Twist2, EscapeStep), ControlError> {
    let candidates: Vec<Twist2> =
        escape_twists(kin.holonomic()).into_iter().filter(|t| limits.admits(kin, *t)).collect();
    best_escape(c, fp, pose, plan_ahead(plan, pose, 0.5), &candidates).map_err(|cells| ControlError::Trapped {
        x: pose.x,
        y: pose.y,
        why: "no slow motion lowers its cost".into(),
        cells,
    })
}

/// The plan pose about `distance` metres along the plan from the pose nearest `robot`.
pub fn plan_ahead(plan: &[Pose2], robot: Pose2, distance: f64) -> Option<Pose2> {
    let d = |p: &Pose2| (p.x - robot.x).hypot(p.y - robot.y);
    let start = plan.iter().enumerate().min_by(|a, b| d(a.1).total_cmp(&d(b.1)))?.0;
    let mut along = 0.0;
    for w in plan[start..].windows(2) {
        along += (w[1].x - w[0].x).hypot(w[1].y - w[0].y);
        if along >= distance {
            return Some(w[1]);
        }
    }
    plan.last().copied()
}
