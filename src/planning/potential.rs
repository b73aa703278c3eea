//! The potential-field planner: a wavefront from the start over the planner costs, each cell's
//! potential interpolated from its two lowest neighbours (navfn's quadratic rule) or taken from
//! the lowest one, ordered by a bucket queue; with a heuristic it is A*. The path is then read
//! off the potential from the goal down to the start (gradient descent, or the grid).
//! Buffers are kept between calls and only grow.

use super::cost::CostModel;
use super::extract::{gradient_path, grid_path};
use super::orientation::apply_orientation;
use super::smoothing::smooth_path;
use super::{CancelToken, GlobalPlanner, Plan, PlanError, PlannerConfig, PlannerKind};
use crate::costmap::cost::LETHAL_OBSTACLE;
use crate::costmap::Costmap;
use crate::geometry::Pose2;

const CLOSED: u8 = 1;
const ESCAPE: u8 = 2;

/// The reusable search state over a padded window of the costmap: `(x, y)` of the window is
/// index `(y + 1) · pw + x + 1`; the one-cell border is closed with infinite potential.
#[derive(Default)]
pub(crate) struct Workspace {
    pub(crate) pw: usize,
    pub(crate) ph: usize,
    /// Window origin in costmap cells.
    pub(crate) wx0: u32,
    pub(crate) wy0: u32,
    pub(crate) pot: Vec<f32>,
    state: Vec<u8>,
    /// The window's costmap costs, padded with lethal cells (outlined if asked).
    terrain: Vec<u8>,
    buckets: Vec<Vec<u32>>,
}

impl Workspace {
    /// Copies the window of the costmap into the padded terrain buffer.
    fn load_terrain(&mut self, c: &Costmap, outline: bool) {
        let (pw, ph) = (self.pw, self.ph);
        let sx = c.size_x() as usize;
        self.terrain.clear();
        self.terrain.resize(pw * ph, LETHAL_OBSTACLE);
        let data = c.data();
        for y in 1..ph - 1 {
            let src = (y - 1 + self.wy0 as usize) * sx + self.wx0 as usize;
            self.terrain[y * pw + 1..y * pw + pw - 1].copy_from_slice(&data[src..src + pw - 2]);
        }
        if outline {
            // GlobalPlanner's outline_map: the costmap's own border is lethal.
            let (sy, last_x, last_y) = (c.size_y() as usize, sx - 1, c.size_y() as usize - 1);
            for y in 1..ph - 1 {
                for x in [1, pw - 2] {
                    let (cx, cy) = (x - 1 + self.wx0 as usize, y - 1 + self.wy0 as usize);
                    if cx == 0 || cx == last_x || cy == 0 || cy == last_y {
                        self.terrain[y * pw + x] = LETHAL_OBSTACLE;
                    }
                }
            }
            for x in 1..pw - 1 {
                for y in [1, ph - 2] {
                    let (cx, cy) = (x - 1 + self.wx0 as usize, y - 1 + self.wy0 as usize);
                    if cx == 0 || cx == last_x || cy == 0 || cy == last_y || sy == 1 {
                        self.terrain[y * pw + x] = LETHAL_OBSTACLE;
                    }
                }
            }
        }
    }

    fn reset(&mut self, w: usize, h: usize, wx0: u32, wy0: u32) {
        self.pw = w + 2;
        self.ph = h + 2;
        self.wx0 = wx0;
        self.wy0 = wy0;
        let n = self.pw * self.ph;
        self.pot.clear();
        self.pot.resize(n, f32::INFINITY);
        self.state.clear();
        self.state.resize(n, 0);
        let (pw, ph) = (self.pw, self.ph);
        self.state[..pw].fill(CLOSED);
        self.state[(ph - 1) * pw..].fill(CLOSED);
        for y in 1..ph - 1 {
            self.state[y * pw] = CLOSED;
            self.state[y * pw + pw - 1] = CLOSED;
        }
    }

    #[inline]
    pub(crate) fn index(&self, x: u32, y: u32) -> usize {
        (y - self.wy0 + 1) as usize * self.pw + (x - self.wx0 + 1) as usize
    }

    /// Costmap cell of a workspace index.
    #[inline]
    pub(crate) fn cell(&self, i: usize) -> (u32, u32) {
        ((i % self.pw) as u32 - 1 + self.wx0, (i / self.pw) as u32 - 1 + self.wy0)
    }
}

/// navfn's potential update for cell `n` of cost `h` (and `1 / h`) from its four neighbours:
/// from the lower of (left/right) and (up/down), `lo + h` when they differ by `h` or more, else
/// `lo + h · (−0.2301 d² + 0.5307 d + 0.7040)` with `d` their difference over `h`.
#[inline]
fn update(pot: &[f32], n: usize, pw: usize, h: f32, inv_h: f32, quadratic: bool) -> f32 {
    let tc = pot[n - 1].min(pot[n + 1]);
    let ta = pot[n - pw].min(pot[n + pw]);
    let lo = ta.min(tc);
    if !quadratic {
        return lo + h;
    }
    let d = (ta.max(tc) - lo) * inv_h;
    // d is infinite or NaN when a pair is unreached; the comparison then picks lo + h.
    if d < 1.0 {
        lo + h * (-0.2301 * d * d + 0.5307 * d + 0.7040)
    } else {
        lo + h
    }
}

/// navfn / GlobalPlanner (Dijkstra) and A*, from one configuration.
pub struct PotentialPlanner {
    cfg: PlannerConfig,
    model: CostModel,
    ws: Workspace,
}

impl PotentialPlanner {
    /// A planner with these settings.
    pub fn new(cfg: PlannerConfig) -> Self {
        let model = CostModel::new(&cfg);
        Self { cfg, model, ws: Workspace::default() }
    }

    /// The settings.
    pub fn config(&self) -> &PlannerConfig {
        &self.cfg
    }

    /// Potential of a costmap cell after the last plan (infinite where not reached).
    pub fn potential(&self, x: u32, y: u32) -> f32 {
        let ws = &self.ws;
        if ws.pw == 0
            || x < ws.wx0
            || y < ws.wy0
            || (x - ws.wx0 + 2) as usize >= ws.pw
            || (y - ws.wy0 + 2) as usize >= ws.ph
        {
            return f32::INFINITY;
        }
        ws.pot[ws.index(x, y)]
    }

    /// Runs the wavefront from `seed` until `target` is closed or nothing is left; returns the
    /// number of expanded cells and whether the target was reached.
    fn propagate(
        &mut self,
        escape_cost: f32,
        seed: usize,
        target: usize,
        cancel: &CancelToken,
    ) -> Result<(usize, bool), PlanError> {
        let ws = &mut self.ws;
        let pw = ws.pw;
        let quadratic = self.cfg.use_quadratic;
        let lut: [f32; 256] = std::array::from_fn(|c| self.model.cost(c as u8));
        let inv_lut: [f32; 256] = std::array::from_fn(|c| 1.0 / lut[c]);
        // Buckets a tenth of the cheapest cell wide: cells are closed in order to within that.
        let width = (self.model.min_cost() * 0.1).max(1e-3);
        let inv_width = 1.0 / width;
        let inv_pw = 1.0 / pw as f64;
        let row_of = |i: usize| -> usize {
            let y = (i as f64 * inv_pw) as usize;
            if (y + 1) * pw <= i {
                y + 1
            } else if y * pw > i {
                y - 1
            } else {
                y
            }
        };
        let (tx, ty) = ((target - row_of(target) * pw) as f32, row_of(target) as f32);
        // A*: Euclidean distance at 98 % of the cheapest cell (the quadratic rule's diagonal
        // step is 0.4 % below the exact one), so the heuristic stays admissible.
        let hscale = if self.cfg.kind == PlannerKind::AStar { 0.995 * self.model.min_cost() } else { 0.0 };
        let max_step = lut.iter().copied().filter(|c| c.is_finite()).fold(escape_cost, f32::max);
        let ring = (((max_step + hscale) * inv_width).ceil() as usize + 4).next_power_of_two();
        let mask = ring - 1;
        if ws.buckets.len() < ring {
            ws.buckets.resize_with(ring, Vec::new);
        }
        for b in &mut ws.buckets {
            b.clear();
        }
        let heur = |i: usize| -> f32 {
            let y = row_of(i);
            let x = i - y * pw;
            let (dx, dy) = (x as f32 - tx, y as f32 - ty);
            hscale * (dx * dx + dy * dy).sqrt()
        };

        let (pot, state, terrain, buckets) = (&mut ws.pot, &mut ws.state, &ws.terrain, &mut ws.buckets);
        pot[seed] = 0.0;
        let mut cur = if hscale > 0.0 { (heur(seed) * inv_width) as usize } else { 0 };
        buckets[cur & mask].push(seed as u32);
        let mut queued = 1usize;
        let mut expanded = 0usize;
        let mut head = 0usize;
        while queued > 0 {
            let bucket = &mut buckets[cur & mask];
            let Some(&n) = bucket.get(head) else {
                bucket.clear();
                head = 0;
                cur += 1;
                continue;
            };
            head += 1;
            queued -= 1;
            let n = n as usize;
            if state[n] & CLOSED != 0 {
                continue;
            }
            state[n] |= CLOSED;
            expanded += 1;
            if expanded % 8192 == 0 {
                cancel.check()?;
            }
            if n == target {
                return Ok((expanded, true));
            }
            for m in [n - 1, n + 1, n - pw, n + pw] {
                let s = state[m];
                if s & CLOSED != 0 {
                    continue;
                }
                let (h, inv_h) = if s & ESCAPE != 0 {
                    (escape_cost, 1.0 / escape_cost)
                } else {
                    let t = terrain[m] as usize;
                    (lut[t], inv_lut[t])
                };
                if !h.is_finite() {
                    // blocked, or the padding
                    continue;
                }
                let p = update(pot, m, pw, h, inv_h, quadratic);
                if p < pot[m] {
                    pot[m] = p;
                    let f = if hscale > 0.0 { p + heur(m) } else { p };
                    let b = ((f * inv_width) as usize).max(cur);
                    buckets[b & mask].push(m as u32);
                    queued += 1;
                }
            }
        }
        Ok((expanded, false))
    }

    /// Marks the blocked-but-not-lethal region around a start that lies in it (the inscribed
    /// zone, typically) as passable at the highest passable cost, so the plan can leave it.
    fn mark_escape(&mut self, start: usize) {
        let mut stack = vec![start];
        let mut seen = 0;
        while let Some(i) = stack.pop() {
            if self.ws.state[i] & (CLOSED | ESCAPE) != 0 || seen > 100_000 {
                continue;
            }
            let c = self.ws.terrain[i];
            if self.model.passable(c) || c == LETHAL_OBSTACLE {
                continue;
            }
            self.ws.state[i] |= ESCAPE;
            seen += 1;
            let pw = self.ws.pw;
            stack.extend([i - 1, i + 1, i - pw, i + pw]);
        }
    }
}

impl GlobalPlanner for PotentialPlanner {
    fn plan(
        &mut self,
        costmap: &Costmap,
        start: Pose2,
        goal: Pose2,
        tolerance: Option<f64>,
        cancel: &CancelToken,
    ) -> Result<Plan, PlanError> {
        let req = super::request::Request::new(
            &self.cfg,
            &self.model,
            costmap,
            start,
            goal,
            tolerance.unwrap_or(self.cfg.default_tolerance),
        )?;
        let w = req.window;
        self.ws.reset((w.xn - w.x0) as usize, (w.yn - w.y0) as usize, w.x0, w.y0);
        self.ws.load_terrain(costmap, self.cfg.outline_map);
        let escape_cost = self.model.cost(self.cfg.lethal_cost.saturating_sub(1)).max(self.model.min_cost());
        let seed = self.ws.index(req.start_cell.0, req.start_cell.1);
        if req.start_in_inscribed {
            self.mark_escape(seed);
        }
        // Goal candidates nearest first; plan to the first one reached.
        let mut expanded_total = 0;
        let mut chosen = None;
        for (k, &(gx, gy)) in req.goal_cells.iter().enumerate() {
            let target = self.ws.index(gx, gy);
            if k > 0 {
                // The wavefront already ran to exhaustion for the first candidate: later ones are
                // reachable only if their potential is finite.
                if self.ws.pot[target].is_finite() {
                    chosen = Some((gx, gy));
                    break;
                }
                continue;
            }
            let (expanded, reached) = self.propagate(escape_cost, seed, target, cancel)?;
            expanded_total += expanded;
            if reached {
                chosen = Some((gx, gy));
                break;
            }
        }
        let Some(goal_cell) = chosen else {
            return Err(req.no_path_error());
        };
        let target = self.ws.index(goal_cell.0, goal_cell.1);
        let lut: [f32; 256] = std::array::from_fn(|c| self.model.cost(c as u8));
        let ws = &self.ws;
        let cost = |i: usize| {
            if ws.state[i] & ESCAPE != 0 {
                escape_cost
            } else {
                lut[ws.terrain[i] as usize]
            }
        };
        let cells_path = if self.cfg.use_grid_path {
            grid_path(ws, &cost, target, seed)
        } else {
            gradient_path(ws, &cost, target, seed, req.start_offset, req.goal_offset_for(goal_cell))
        };
        let Some(mut pts) = cells_path else {
            return Err(req.no_path_error());
        };
        pts.reverse();
        let res = costmap.resolution();
        let (ox, oy) = costmap.origin();
        let planned_goal = req.planned_goal(goal_cell, costmap);
        let mut poses: Vec<Pose2> =
            pts.iter().map(|&(x, y)| Pose2::new(ox + (x + 0.5) * res, oy + (y + 0.5) * res, 0.0)).collect();
        // Exact start and goal positions at the ends.
        if let Some(first) = poses.first_mut() {
            *first = Pose2::new(start.x, start.y, start.yaw);
        }
        let n = poses.len();
        if n > 1 {
            poses[n - 1] = planned_goal;
        } else {
            poses.push(planned_goal);
        }
        if self.cfg.smoothing.enabled {
            poses = smooth_path(costmap, &poses, &self.cfg.smoothing);
        }
        apply_orientation(&mut poses, start, self.cfg.orientation_mode, self.cfg.orientation_window_size);
        Ok(Plan { poses, goal: planned_goal, start_in_inscribed: req.start_in_inscribed, expanded: expanded_total })
    }
}
