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
use crate::costmap::Costmap;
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

/// The blocked cells under the footprint at `pose`, sorted: those whose square overlaps the
/// footprint polygon (exactly, by separating axes; costmap_2d's convex fill can miss a cell that a
/// polygon edge clips at a corner); `None` if the footprint leaves the costmap. `scratch` holds the
/// placed polygon.
pub fn blocked_under(
    c: &Costmap,
    fp: &Footprint,
    pose: Pose2,
    scratch: &mut Vec<(u32, u32)>,
) -> Option<Vec<(u32, u32)>> {
    let poly = fp.transformed(&pose);
    if poly.iter().any(|q| c.world_to_map(q.x, q.y).is_none()) {
        return None;
    }
    let res = c.resolution();
    let (ox, oy) = c.origin();
    scratch.clear();
    let near = blocked_near(c, pose, fp.circumscribed_radius() + res)?;
    let mut out: Vec<(u32, u32)> = near
        .into_iter()
        .filter(|&(_, x, y)| {
            let (x0, y0) = (ox + x as f64 * res, oy + y as f64 * res);
            overlaps_square(&poly, x0, y0, x0 + res, y0 + res)
        })
        .map(|(_, x, y)| (x, y))
        .collect();
    out.sort_unstable();
    Some(out)
}

/// Whether a convex polygon and the square [x0, x1] × [y0, y1] overlap by more than a touch.
fn overlaps_square(poly: &[crate::geometry::Point2], x0: f64, y0: f64, x1: f64, y1: f64) -> bool {
    const EPS: f64 = 1e-9;
    let (mut px0, mut px1, mut py0, mut py1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for q in poly {
        (px0, px1, py0, py1) = (px0.min(q.x), px1.max(q.x), py0.min(q.y), py1.max(q.y));
    }
    if px1 <= x0 + EPS || px0 >= x1 - EPS || py1 <= y0 + EPS || py0 >= y1 - EPS {
        return false;
    }
    let corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
    for (i, a) in poly.iter().enumerate() {
        let b = poly[(i + 1) % poly.len()];
        let (nx, ny) = (b.y - a.y, a.x - b.x);
        let proj = |x: f64, y: f64| nx * x + ny * y;
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for q in poly {
            let v = proj(q.x, q.y);
            (lo, hi) = (lo.min(v), hi.max(v));
        }
        let (mut slo, mut shi) = (f64::MAX, f64::MIN);
        for &(x, y) in &corners {
            let v = proj(x, y);
            (slo, shi) = (slo.min(v), shi.max(v));
        }
        let scale = nx.hypot(ny).max(1e-12) * EPS;
        if shi <= lo + scale || slo >= hi - scale {
            return false;
        }
    }
    true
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costmap::config::{CostmapConfig, FootprintSpec};
    use crate::costmap::LayeredCostmap;
    use crate::map::{MapInfo, OccupancyGrid};

    /// A `w × h`-cell map at 0.05 m, walls where `wall(x, y)`, inflated for a radius-0.2 robot.
    fn costmap(w: u32, h: u32, wall: impl Fn(u32, u32) -> bool) -> LayeredCostmap {
        let data = (0..w * h).map(|i| if wall(i % w, i / w) { 100 } else { 0 }).collect();
        let info = MapInfo { width: w, height: h, resolution: 0.05, origin: Pose2::default() };
        let cfg = CostmapConfig { footprint: FootprintSpec::Radius(0.2), ..Default::default() };
        let mut lc = LayeredCostmap::from_config(&cfg).unwrap();
        lc.set_map(&OccupancyGrid { info, data }).unwrap();
        lc.update_map(Pose2::default(), 0.0).unwrap();
        lc
    }

    /// A 3 × 3 m room inside 0.5 m walls, with a 0.3 m pillar in the middle.
    fn room() -> LayeredCostmap {
        let wall = |v: u32| !(10..70).contains(&v);
        costmap(80, 80, move |x, y| wall(x) || wall(y) || ((37..43).contains(&x) && (37..43).contains(&y)))
    }

    /// The blocked cells whose square comes within `r` of the pose's centre.
    fn within(c: &Costmap, p: Pose2, r: f64) -> Vec<(u32, u32)> {
        blocked_near(c, p, r).unwrap().into_iter().map(|(_, x, y)| (x, y)).collect()
    }

    /// Every trapped pose on a grid of positions (0.1 m apart) and two headings whose centre is not
    /// in a wall (there the cost cannot fall before the centre is out).
    fn trapped_poses(c: &Costmap, fp: &Footprint) -> Vec<Pose2> {
        let mut scratch = Vec::new();
        let mut out = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                for yaw in [1.0, -2.0] {
                    let p = Pose2::new(0.013 + i as f64 * 0.1, 0.021 + j as f64 * 0.1, yaw);
                    let centre = c.world_to_map(p.x, p.y).and_then(|(x, y)| c.cost(x, y));
                    if trapped(c, fp, p, &mut scratch) && centre.is_some_and(|v| v < LETHAL_OBSTACLE) {
                        out.push(p);
                    }
                }
            }
        }
        out
    }

    #[test]
    fn an_escape_never_raises_the_cost_never_covers_a_new_lethal_cell_and_ends_lower() {
        let lc = room();
        let (c, fp) = (lc.master(), lc.footprint().clone());
        let poses = trapped_poses(c, &fp);
        assert!(poses.len() > 100, "{} trapped poses", poses.len());
        let mut escaped = [0, 0];
        let mut scratch = Vec::new();
        for (b, holonomic) in [true, false].into_iter().enumerate() {
            let candidates = escape_twists(holonomic);
            for &p in &poses {
                let Ok((t, step)) = best_escape(c, &fp, p, None, &candidates) else { continue };
                escaped[b] += 1;
                assert!(t.speed() <= ESCAPE_SPEED + 1e-12, "{t:?} is slow");
                let under0 = blocked_under(c, &fp, p, &mut scratch).unwrap();
                let mut last = escape_cost(c, &fp, p).unwrap();
                assert!((last - step.cost_before).abs() < 1e-12);
                // The rule's own steps: no blocked cell under the footprint that was not there,
                // and the cost never rises.
                let n =
                    ((t.speed() + t.wz.abs() * fp.circumscribed_radius()) * ESCAPE_HORIZON_S / ESCAPE_STEP_M).ceil();
                let n = n.max(1.0) as usize;
                let mut cost = last;
                for k in 1..=n {
                    let q = integrate_twist(p, t, ESCAPE_HORIZON_S * k as f64 / n as f64);
                    let under = blocked_under(c, &fp, q, &mut scratch).unwrap();
                    assert!(under.iter().all(|x| under0.contains(x)), "{p:?} {t:?}: a new lethal cell at step {k}");
                    let e = escape_cost(c, &fp, q).unwrap();
                    assert!(e <= cost + 1e-9, "{p:?} {t:?}: cost {cost} → {e} at step {k}");
                    cost = e;
                }
                // Ten times finer: the cost rises by no more than a millimetre between those
                // steps, and no blocked cell that the footprint did not cover at the start comes
                // within the inscribed radius of the centre (where the footprint surely covers
                // it): it never drives into a lethal cell.
                for k in 1..=10 * n {
                    let q = integrate_twist(p, t, ESCAPE_HORIZON_S * k as f64 / (10 * n) as f64);
                    let inside = within(c, q, fp.inscribed_radius() - 1e-4);
                    assert!(inside.iter().all(|x| under0.contains(x)), "{p:?} {t:?}: into a lethal cell at {q:?}");
                    let e = escape_cost(c, &fp, q).unwrap();
                    assert!(e <= last + 1e-3, "{p:?} {t:?}: cost {last} → {e} at {q:?}");
                    last = last.min(e);
                }
                assert!(step.cost_after < step.cost_before - MIN_GAIN_M, "{step:?}");
                assert!(!step.cells.is_empty(), "names what traps it");
            }
        }
        assert!(escaped[0] * 100 >= poses.len() * 95, "holonomic: {escaped:?} of {}", poses.len());
        assert!(escaped[1] * 100 >= poses.len() * 75, "differential: {escaped:?} of {}", poses.len());
    }

    #[test]
    fn the_cost_is_zero_exactly_where_the_robot_is_free_of_every_blocked_cell() {
        let lc = room();
        let (c, fp) = (lc.master(), lc.footprint().clone());
        let mut scratch = Vec::new();
        // the middle of the free space between the wall and the pillar
        let free = Pose2::new(1.2, 1.2, 0.0);
        assert!(!trapped(c, &fp, free, &mut scratch));
        assert_eq!(escape_cost(c, &fp, free), Some(0.0));
        for p in trapped_poses(c, &fp) {
            assert!(escape_cost(c, &fp, p).unwrap() > 0.0, "{p:?}");
        }
    }

    #[test]
    fn a_robot_with_no_way_that_lowers_the_cost_gets_the_cells_that_trap_it() {
        // a corridor 0.35 m wide along x: anywhere in it both walls are inside the inscribed zone;
        // along it the cost stays, across it it rises
        let lc = costmap(80, 30, |_, y| !(10..=16).contains(&y));
        let (c, fp) = (lc.master(), lc.footprint().clone());
        let p = Pose2::new(2.0, 0.675, 0.3);
        assert!(trapped(c, &fp, p, &mut Vec::new()));
        let cells = best_escape(c, &fp, p, None, &escape_twists(true)).unwrap_err();
        assert!(!cells.is_empty());
        assert!(cells.iter().all(|b| b.cost == LETHAL_OBSTACLE && (b.y < 0.5 || b.y > 0.85)), "{cells:?}");
        let err = ControlError::Trapped { x: p.x, y: p.y, why: "no slow motion lowers its cost".into(), cells };
        assert!(err.to_string().contains("blocking cells: ("), "{err}");
    }

    #[test]
    fn a_trapped_robot_may_turn_in_place_only_without_adding_a_blocked_cell() {
        let lc = room();
        let (c, fp) = (lc.master(), lc.footprint().clone());
        let mut scratch = Vec::new();
        let p = Pose2::new(0.68, 2.0, 0.0);
        assert!(trapped(c, &fp, p, &mut scratch));
        // a 16-gon turned by a sixteenth of a turn covers the same cells and keeps its cost
        let turn = std::f64::consts::TAU / 16.0;
        assert!(turn_allowed(c, &fp, p, Pose2 { yaw: turn, ..p }, &mut scratch));
        // a step towards the wall is not a turn it may make
        assert!(!turn_allowed(c, &fp, p, Pose2 { x: 0.66, ..p }, &mut scratch));
    }
}
