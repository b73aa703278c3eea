//! The potential-field planner: a wavefront over the planner costs, each cell's potential
//! interpolated from its two lowest neighbours (navfn's quadratic rule) or taken from the lowest
//! one, ordered by a bucket queue; with a heuristic it is A*. By default two wavefronts grow at
//! once on two threads, from the start and from the goal, and the path runs down each from the
//! best meeting cell (gradient descent); otherwise one grows from the start and the path is read
//! off from the goal down (gradient descent, or the grid). Buffers are kept between calls and
//! only grow.

use super::cost::CostModel;
use super::extract::{gradient_path, grid_path, kernel_index, FieldView};
use super::helper::Helper;
use super::orientation::apply_orientation;
use super::smoothing::smooth_path;
use super::wavefront::{run, split, End, Field, Heuristic, Layout, Meeting, Other, Terrain};
use super::{CancelToken, GlobalPlanner, Plan, PlanError, PlannerConfig, PlannerKind};
use crate::costmap::cost::LETHAL_OBSTACLE;
use crate::costmap::{Costmap, Window};
use crate::geometry::Pose2;
use std::sync::atomic::AtomicU32;

/// The reusable search state over a padded window of the costmap: `(x, y)` of the window is
/// padded cell `(x + 1, y + 1)`; the one-cell border is lethal terrain and never reached. The
/// buffers hold cells in [`Layout`] order ("kernel indices"); path extraction speaks of
/// row-major indices `y · pw + x` of padded cells, which [`FieldView`] translates.
/// `fields[0]` grows from the start, `fields[1]` (bidirectional) from the goal.
#[derive(Default)]
pub(crate) struct Workspace {
    pw: usize,
    ph: usize,
    layout: Layout,
    /// ⌈2⁶⁴ / pw⌉: the row of a row-major index by one multiplication.
    row_magic: u64,
    /// Window origin in costmap cells.
    wx0: u32,
    wy0: u32,
    /// The window's costmap costs in layout order, padded with lethal cells (outlined if asked);
    /// an escaped inscribed region is rewritten to `lethal_cost − 1`.
    terrain: Vec<u8>,
    fields: [Field; 2],
    /// The second thread of the two-thread steps.
    helper: Helper,
}

/// Windows of at least this many padded cells are prepared on two threads; for a bidirectional
/// search, windows of any size are: the preparation's job also wakes the kept thread (and its
/// core) that the search's second side then runs on (a side started on a core that had gone
/// idle since the last plan is much slower; docs/decisions/0001-planner-kernel-measurements.md).
const PARALLEL_PREPARE: usize = 1 << 18;

/// Writes strips `first..` of the padded terrain (`out` holds whole strips, [`Layout`] order):
/// the window's costmap costs, lethal on the padding. Every byte is written, so a reused buffer
/// needs no clearing. Eight costmap rows at a time: each interior strip then receives one whole
/// 64-byte line (eight 8-byte rows) from a block of rows that stays in L1 (a strip or a row at a
/// time is slower; docs/decisions/0001-planner-kernel-measurements.md).
fn load_strips(out: &mut [u8], first: usize, lay: &Layout, c: &Costmap, wx0: usize, wy0: usize) {
    let (pw, ph, stride) = (lay.pw, lay.ph, lay.stride);
    let sx = c.size_x() as usize;
    let data = c.data();
    let strips = out.len() / stride;
    // Padded columns lo .. hi of strip k lie in the window (padded 1 ..= pw − 2).
    let span = |k: usize| {
        let x0 = 8 * (first + k);
        (1usize.saturating_sub(x0).min(8), (pw - 1).saturating_sub(x0).min(8))
    };
    // The strips wholly inside the window, k_lo .. k_hi.
    let k_lo = (0..strips).find(|&k| span(k) == (0, 8)).unwrap_or(strips);
    let k_hi = (k_lo..strips).find(|&k| span(k) != (0, 8)).unwrap_or(strips);
    for k in 0..strips {
        let strip = &mut out[k * stride..(k + 1) * stride];
        strip[..8].fill(LETHAL_OBSTACLE);
        strip[8 * (ph - 1)..].fill(LETHAL_OBSTACLE);
        if !(k_lo..k_hi).contains(&k) {
            // An edge strip: lethal where off the window, then its part of each row.
            strip[8..8 * (ph - 1)].fill(LETHAL_OBSTACLE);
            let (lo, hi) = span(k);
            if lo < hi {
                let cx = wx0 + 8 * (first + k) + lo - 1;
                for y in 1..ph - 1 {
                    let src = (y - 1 + wy0) * sx + cx;
                    strip[8 * y + lo..8 * y + hi].copy_from_slice(&data[src..src + hi - lo]);
                }
            }
        }
    }
    if k_lo >= k_hi {
        return;
    }
    // Costmap column of lane 0 of strip k_lo.
    let cx0 = wx0 + 8 * (first + k_lo) - 1;
    let mut y = 1;
    while y < ph - 1 {
        let rows = (ph - 1 - y).min(8);
        for k in k_lo..k_hi {
            let at = k * stride + 8 * y;
            let dst = &mut out[at..at + 8 * rows];
            let col = cx0 + 8 * (k - k_lo);
            for (r, d) in dst.chunks_exact_mut(8).enumerate() {
                let src = (y - 1 + r + wy0) * sx + col;
                d.copy_from_slice(&data[src..src + 8]);
            }
        }
        y += rows;
    }
}

impl Workspace {
    /// Sets the window and readies the buffers for a search over it: the terrain loaded (and
    /// outlined if asked), field 0 cleared, and field 1 too for a bidirectional search. A large
    /// window, or any for a bidirectional search, is done on two threads (half the terrain and
    /// one field each; see [`PARALLEL_PREPARE`]).
    fn prepare(&mut self, c: &Costmap, w: Window, outline: bool, both: bool) {
        self.pw = (w.xn - w.x0) as usize + 2;
        self.ph = (w.yn - w.y0) as usize + 2;
        self.layout = Layout::new(self.pw, self.ph);
        self.row_magic = (u64::MAX / self.pw as u64).wrapping_add(1);
        self.wx0 = w.x0;
        self.wy0 = w.y0;
        let lay = self.layout;
        let (wx0, wy0) = (w.x0 as usize, w.y0 as usize);
        // Every byte is written below: only a change of size needs the buffer redone.
        if self.terrain.len() != lay.len {
            self.terrain.clear();
            self.terrain.resize(lay.len, LETHAL_OBSTACLE);
        }
        let [f0, f1] = &mut self.fields;
        if lay.len >= PARALLEL_PREPARE || both {
            let half = lay.len / lay.stride / 2;
            let (a, b) = self.terrain.split_at_mut(half * lay.stride);
            self.helper.join(
                || {
                    load_strips(a, 0, &lay, c, wx0, wy0);
                    f0.reset(lay.len);
                },
                || {
                    load_strips(b, half, &lay, c, wx0, wy0);
                    if both {
                        f1.reset(lay.len);
                    }
                },
            );
        } else {
            load_strips(&mut self.terrain, 0, &lay, c, wx0, wy0);
            f0.reset(lay.len);
        }
        if outline {
            self.outline(c);
        }
    }

    /// GlobalPlanner's outline_map: the costmap's own border is lethal.
    fn outline(&mut self, c: &Costmap) {
        let (pw, ph, lay) = (self.pw, self.ph, self.layout);
        let (sx, sy) = (c.size_x() as usize, c.size_y() as usize);
        let (last_x, last_y) = (sx - 1, sy - 1);
        for y in 1..ph - 1 {
            for x in [1, pw - 2] {
                let (cx, cy) = (x - 1 + self.wx0 as usize, y - 1 + self.wy0 as usize);
                if cx == 0 || cx == last_x || cy == 0 || cy == last_y {
                    self.terrain[lay.index(x, y)] = LETHAL_OBSTACLE;
                }
            }
        }
        for x in 1..pw - 1 {
            for y in [1, ph - 2] {
                let (cx, cy) = (x - 1 + self.wx0 as usize, y - 1 + self.wy0 as usize);
                if cx == 0 || cx == last_x || cy == 0 || cy == last_y || sy == 1 {
                    self.terrain[lay.index(x, y)] = LETHAL_OBSTACLE;
                }
            }
        }
    }

    /// Kernel index of costmap cell `(x, y)` (inside the window).
    #[inline]
    fn index(&self, x: u32, y: u32) -> usize {
        self.layout.index((x - self.wx0 + 1) as usize, (y - self.wy0 + 1) as usize)
    }

    /// Cost of a row-major padded index.
    #[inline]
    fn terrain_at(&self, i: usize) -> u8 {
        self.terrain[kernel_index(&self.layout, self.row_magic, i)]
    }

    fn view(&self, k: usize) -> FieldView<'_> {
        self.view_of(&self.fields[k].pot)
    }

    /// A view of potentials `pot` laid out as this workspace's fields are.
    fn view_of<'a>(&self, pot: &'a [AtomicU32]) -> FieldView<'a> {
        FieldView {
            pw: self.pw,
            ph: self.ph,
            wx0: self.wx0,
            wy0: self.wy0,
            layout: self.layout,
            row_magic: self.row_magic,
            pot,
        }
    }

    /// Padded coordinates of a kernel index (for heuristics).
    fn xy(&self, i: usize) -> (f32, f32) {
        let (x, y) = self.layout.xy(i);
        (x as f32, y as f32)
    }
}

/// A path in padded cell coordinates, as the descents give it.
type Points = Vec<(f64, f64)>;

/// How the search found its path.
enum Found {
    /// One field from the start reached this goal (kernel index).
    Single(usize),
    /// Two fields met (`goal`: a kernel index); the path runs down each from the best meeting
    /// cell to its seed (`down`: the descents to the start and to the goal, done already; `None`
    /// where one failed).
    Met { goal: usize, down: [Option<Points>; 2] },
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

    /// Potential from the start of a costmap cell after the last plan (infinite where not
    /// reached; a bidirectional search grows this field only about half way).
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
        ws.fields[0].get(ws.index(x, y))
    }

    fn terrain<'a>(cfg: &PlannerConfig, model: &CostModel, cells: &'a [u8], layout: Layout) -> Terrain<'a> {
        let lut: [f32; 256] = std::array::from_fn(|c| model.cost(c as u8));
        let inv_lut: [f32; 256] = std::array::from_fn(|c| 1.0 / lut[c]);
        // Buckets a tenth of the cheapest cell wide: cells are expanded in order to within that.
        let width = model.min_cost() * 0.1;
        let width = if width.is_finite() { width.max(1e-3) } else { 1.0 };
        let max_step = lut.iter().copied().filter(|c| c.is_finite()).fold(0.0, f32::max);
        Terrain { cells, layout, lut, inv_lut, quadratic: cfg.use_quadratic, width, max_step }
    }

    /// The A* heuristic scale: the Euclidean distance in cells at 99.5 % of the cheapest cell
    /// (navfn's quadratic rule under-estimates the exact diagonal step by at most 0.44 %), so the
    /// heuristic stays admissible; 0 for the Dijkstra potential. The A* key of a cell is its
    /// potential plus this scale times its distance to the goal in cells.
    pub fn heuristic_scale(&self) -> f32 {
        self.hscale()
    }

    /// The exact potential from `from` (Dijkstra order, this planner's cost model and window for
    /// a plan from `from` to `to`) of every costmap cell, row-major, infinite where the search
    /// does not reach: the whole component is expanded. For measurements (`bench plan`'s
    /// expansion bounds); a plan needs only a part of it.
    pub fn dijkstra_field(
        &mut self,
        costmap: &Costmap,
        from: Pose2,
        to: Pose2,
        cancel: &CancelToken,
    ) -> Result<Vec<f32>, PlanError> {
        let req = super::request::Request::new(&self.cfg, &self.model, costmap, from, to, 0.0)?;
        self.ws.prepare(costmap, req.window, self.cfg.outline_map, false);
        let seed = self.ws.index(req.start_cell.0, req.start_cell.1);
        if req.start_in_inscribed {
            self.mark_escape(seed);
        }
        // Without a target the search has no heuristic.
        self.single(seed, usize::MAX, cancel)?;
        let (sx, sy) = (costmap.size_x(), costmap.size_y());
        Ok((0..sy).flat_map(|y| (0..sx).map(move |x| (x, y))).map(|(x, y)| self.potential(x, y)).collect())
    }

    fn hscale(&self) -> f32 {
        if self.cfg.kind == PlannerKind::AStar {
            0.995 * self.model.min_cost()
        } else {
            0.0
        }
    }

    /// Single-sided search from `seed` to `target` (`usize::MAX`: exhaust the component).
    fn single(&mut self, seed: usize, target: usize, cancel: &CancelToken) -> Result<(End, usize), PlanError> {
        let hscale = self.hscale();
        let heur = if hscale > 0.0 && target != usize::MAX {
            Heuristic::Toward { to: self.ws.xy(target), scale: hscale }
        } else {
            Heuristic::None
        };
        let n = self.ws.layout.len;
        self.ws.fields[0].reset(n);
        let terrain = Self::terrain(&self.cfg, &self.model, &self.ws.terrain, self.ws.layout);
        let (pot, touched, queue) = split(&mut self.ws.fields[0]);
        run(&terrain, pot, touched, queue, seed, target, heur, None, cancel)
    }

    /// Two fields grown at once, from `seed` on this thread and from `goal` on another; returns
    /// the best meeting (if any) with the gradient descents from it down to the start and the
    /// goal (ending `start_off` / `goal_off` off their cells; each side descends its own field on
    /// its own thread as soon as the search ends), and the expansions of both.
    fn both(
        &mut self,
        seed: usize,
        goal: usize,
        start_off: (f64, f64),
        goal_off: (f64, f64),
        cancel: &CancelToken,
    ) -> Result<(Option<Found>, usize), PlanError> {
        let hscale = self.hscale();
        let (s_xy, g_xy) = (self.ws.xy(seed), self.ws.xy(goal));
        let (hs, hg) = if hscale > 0.0 {
            (
                Heuristic::Balanced { to: g_xy, from: s_xy, scale: hscale },
                Heuristic::Balanced { to: s_xy, from: g_xy, scale: hscale },
            )
        } else {
            (Heuristic::None, Heuristic::None)
        };
        // Both fields were cleared by `prepare` (called with `both`), on two threads.
        let ws = &mut self.ws;
        let terrain = Self::terrain(&self.cfg, &self.model, &ws.terrain, ws.layout);
        let lut = terrain.lut;
        let (layout, row_magic) = (ws.layout, ws.row_magic);
        let meeting = Meeting::new();
        // The sides' views (the geometry here, the field each side's) and costs for their
        // descents (the terrain is shared, read only).
        let geometry = ws.view_of(&[]);
        let cells = &ws.terrain;
        let cost = |i: usize| lut[cells[kernel_index(&layout, row_magic, i)] as usize];
        let [f0, f1] = &mut ws.fields;
        let (p0, t0, q0) = split(f0);
        let (p1, t1, q1) = split(f1);
        let from_goal = Other { me: 0, pot: p1, touched: t1, seed: goal, meeting: &meeting };
        let from_start = Other { me: 1, pot: p0, touched: t0, seed, meeting: &meeting };
        let (seed_rm, goal_rm) = (layout.row_major(seed), layout.row_major(goal));
        // Each side descends its own field from the meeting as soon as the search ends: both
        // sides stopped on the same decision, so the best meeting is final (or the search failed,
        // and the descents are not used).
        let descend = |r: &Result<(End, usize), PlanError>, pot, to, to_off| {
            let (sum, at) = meeting.get();
            (r.is_ok() && sum.is_finite())
                .then(|| gradient_path(&FieldView { pot, ..geometry }, &cost, at, to, to_off, (0.0, 0.0)))
        };
        let ((r0, down0), (r1, down1)) = ws.helper.join(
            || {
                let r = run(&terrain, p0, t0, q0, seed, usize::MAX, hs, Some(&from_goal), cancel);
                let down = descend(&r, p0, seed_rm, start_off);
                (r, down)
            },
            || {
                let r = run(&terrain, p1, t1, q1, goal, usize::MAX, hg, Some(&from_start), cancel);
                let down = descend(&r, p1, goal_rm, goal_off);
                (r, down)
            },
        );
        let expanded = r0?.1 + r1?.1;
        let (sum, _) = meeting.get();
        Ok((sum.is_finite().then(|| Found::Met { goal, down: [down0.flatten(), down1.flatten()] }), expanded))
    }

    /// Rewrites the blocked-but-not-lethal region around a start that lies in it (the inscribed
    /// zone, typically) to the highest passable cost, so the plan can leave it.
    fn mark_escape(&mut self, start: usize) {
        let escape = self.cfg.lethal_cost.saturating_sub(1);
        if !self.model.passable(escape) {
            return;
        }
        let lay = self.ws.layout;
        let mut stack = vec![lay.xy(start)];
        let mut seen = 0;
        while let Some((x, y)) = stack.pop() {
            let i = lay.index(x, y);
            let c = self.ws.terrain[i];
            if seen > 100_000 || self.model.passable(c) || c == LETHAL_OBSTACLE {
                continue;
            }
            self.ws.terrain[i] = escape;
            seen += 1;
            // Not lethal, so not on the (lethal) border: the neighbours are in the window.
            stack.extend([(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)]);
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
        // Only the interpolated field has a meeting line that a descent crosses cleanly: without
        // use_quadratic the potential is a 4-connected distance (a whole rectangle of cells ties
        // for the best meeting), and a grid path is costlier than the sum there; both search
        // from the start alone.
        let bidirectional = self.cfg.bidirectional && self.cfg.use_quadratic && !self.cfg.use_grid_path;
        self.ws.prepare(costmap, req.window, self.cfg.outline_map, bidirectional);
        let seed = self.ws.index(req.start_cell.0, req.start_cell.1);
        if req.start_in_inscribed {
            self.mark_escape(seed);
        }
        // Goal candidates nearest first; plan to the first one reached.
        let first = self.ws.index(req.goal_cells[0].0, req.goal_cells[0].1);
        let mut expanded = 0;
        let mut found = None;
        if bidirectional {
            let first_cell = self.ws.view(0).cell(self.ws.layout.row_major(first));
            let (met, e) = self.both(seed, first, req.start_offset, req.goal_offset_for(first_cell), cancel)?;
            expanded += e;
            found = met;
        }
        if found.is_none() && (!bidirectional || req.goal_cells.len() > 1) {
            let target = if bidirectional { usize::MAX } else { first };
            let (end, e) = self.single(seed, target, cancel)?;
            expanded += e;
            // Exhausted without reaching the first candidate: later ones are reachable only if
            // their potential is finite.
            found = match end {
                End::Reached => Some(Found::Single(first)),
                _ => req
                    .goal_cells
                    .iter()
                    .map(|&(x, y)| self.ws.index(x, y))
                    .find(|&i| self.ws.fields[0].get(i).is_finite())
                    .map(Found::Single),
            };
        }
        let Some(found) = found else {
            return Err(req.no_path_error());
        };
        let goal_index = match &found {
            Found::Single(g) | Found::Met { goal: g, .. } => *g,
        };
        let goal_cell = self.ws.view(0).cell(self.ws.layout.row_major(goal_index));
        let goal_off = req.goal_offset_for(goal_cell);
        let lut: [f32; 256] = std::array::from_fn(|c| self.model.cost(c as u8));
        let ws = &self.ws;
        let cost = |i: usize| lut[ws.terrain_at(i) as usize];
        let rm = |i: usize| ws.layout.row_major(i);
        let descend = |k: usize, from: usize, to: usize, to_off: (f64, f64), off: (f64, f64)| {
            if self.cfg.use_grid_path {
                grid_path(&ws.view(k), &cost, from, to)
            } else {
                gradient_path(&ws.view(k), &cost, from, to, to_off, off)
            }
        };
        let cells_path = match found {
            Found::Single(g) => descend(0, rm(g), rm(seed), req.start_offset, goal_off).map(|mut p| {
                p.reverse();
                p
            }),
            Found::Met { down: [down_start, down_goal], .. } => down_start.zip(down_goal).map(|(mut a, b)| {
                a.reverse();
                a.extend(b.into_iter().skip(1));
                a
            }),
        };
        let Some(pts) = cells_path else {
            return Err(req.no_path_error());
        };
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
        Ok(Plan { poses, goal: planned_goal, start_in_inscribed: req.start_in_inscribed, expanded })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costmap::GridGeometry;

    /// The terrain in layout order holds the window's costs at padded `(x + 1, y + 1)` and
    /// lethal everywhere else, for windows below and above the two-thread size, at offsets that
    /// cut strips on both sides, and when a buffer of the same size is reused for another window.
    #[test]
    fn terrain_holds_the_window_and_a_lethal_border() {
        for (sx, sy, w) in [
            (37, 23, Window { x0: 3, y0: 2, xn: 30, yn: 21 }),
            (37, 23, Window { x0: 0, y0: 0, xn: 37, yn: 23 }),
            (37, 23, Window { x0: 5, y0: 1, xn: 32, yn: 20 }),
            (700, 650, Window { x0: 9, y0: 4, xn: 690, yn: 641 }),
            (700, 650, Window { x0: 1, y0: 0, xn: 700, yn: 650 }),
        ] {
            let geo = GridGeometry { size_x: sx, size_y: sy, resolution: 0.05, origin_x: 0.0, origin_y: 0.0 };
            let mut c = Costmap::new(geo, 0).unwrap();
            for y in 0..sy {
                for x in 0..sx {
                    c.set_cost(x, y, ((x * 7 + y * 13) % 251) as u8);
                }
            }
            let mut ws = Workspace::default();
            // A previous window of a different size and content, then this one.
            ws.prepare(&c, Window { x0: 0, y0: 0, xn: sx / 2, yn: sy }, false, true);
            ws.prepare(&c, w, false, true);
            let lay = ws.layout;
            assert_eq!(ws.terrain.len(), lay.len);
            for i in 0..lay.len {
                let (x, y) = lay.xy(i);
                let inside = x >= 1 && y >= 1 && x + 1 < lay.pw && y + 1 < lay.ph;
                let want =
                    if inside { c.cost(w.x0 + x as u32 - 1, w.y0 + y as u32 - 1).unwrap() } else { LETHAL_OBSTACLE };
                assert_eq!(ws.terrain[i], want, "padded cell ({x}, {y}) of window {w:?}");
            }
        }
    }

    #[test]
    fn buffers_are_allocated_once_and_reused() {
        let lc = crate::bench::bench_costmap_for_planning(200, 3).unwrap();
        let c = lc.master();
        let (s, g) = (Pose2::new(0.6, 0.6, 0.0), Pose2::new(9.2, 9.2, 0.0));
        for cfg in [
            PlannerConfig::navfn(),
            PlannerConfig::astar(),
            PlannerConfig { bidirectional: false, ..PlannerConfig::navfn() },
        ] {
            let mut p = PotentialPlanner::new(cfg);
            let first = p.plan(c, s, g, None, &CancelToken::new()).unwrap();
            let ptrs = |p: &PotentialPlanner| {
                (
                    p.ws.terrain.as_ptr(),
                    p.ws.fields[0].pot.as_ptr(),
                    p.ws.fields[1].pot.as_ptr(),
                    p.ws.fields[0].pot.capacity(),
                )
            };
            let before = ptrs(&p);
            for _ in 0..3 {
                assert_eq!(p.plan(c, s, g, None, &CancelToken::new()).unwrap(), first);
                assert_eq!(ptrs(&p), before, "a full-grid buffer was reallocated");
            }
        }
    }
}
