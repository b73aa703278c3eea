//! `ferrobase bench plan`: each planner against a plain binary-heap Dijkstra (8-connected, the
//! same cell costs) on generated maps with start and goal in opposite corners.

use super::{median_ms, median_wall_mean_cpu_ms, random_rectangles_map};
use crate::costmap::config::{CostmapConfig, FootprintSpec};
use crate::costmap::{Costmap, CostmapError, LayeredCostmap};
use crate::geometry::Pose2;
use crate::planning::{
    baseline_dijkstra, path_cost, CancelToken, CostModel, GlobalPlanner, PlanError, PlannerConfig, PotentialPlanner,
};

/// One measurement.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PlanBenchRow {
    /// Map side, cells.
    pub size: u32,
    /// navfn, global_planner or astar (bidirectional, the defaults), or the same with
    /// `_unidirectional` (from the start alone, one thread).
    pub planner: String,
    /// Median planning time, ms.
    pub millis: f64,
    /// Mean process CPU time of a plan (both threads of a bidirectional search, with the second
    /// thread's spin after its jobs), ms.
    pub cpu_ms: f64,
    /// `cpu_ms` per expanded cell, ns.
    pub cpu_ns_per_expanded: f64,
    /// Median time of the binary-heap Dijkstra on the same cost model, ms.
    pub baseline_ms: f64,
    /// baseline_ms / millis.
    pub ratio: f64,
    /// The plan's cost (planner units, `path_cost`).
    pub cost: f64,
    /// The baseline path's cost by the same measure.
    pub baseline_cost: f64,
    /// Cells the planner expanded.
    pub expanded: usize,
    /// The fewest expansions a front-to-end search guided by this row's heuristic must make on
    /// the map ([`expansion_bound`]): one-sided, or bidirectional for the bidirectional rows.
    pub must_expand: usize,
    /// The same for the busier side of two running at once: below it no bidirectional search on
    /// two threads can go (the one-sided rows: `must_expand`).
    pub must_expand_per_side: usize,
}

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanBenchError {
    /// Building the costmap failed.
    #[error(transparent)]
    Costmap(#[from] CostmapError),
    /// A planner failed where a path exists.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The baseline found no path.
    #[error("the baseline found no path on the {0}x{0} map")]
    NoBaselinePath(u32),
    /// `--planner` named no planner of the benchmark.
    #[error("no planner {0:?} in the benchmark (planners: {1})")]
    UnknownPlanner(String, String),
}

/// The fewest cells a front-to-end search must expand to prove a path optimal ([`expansion_bound`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct ExpansionBound {
    /// Expansions in all.
    pub total: usize,
    /// Expansions of the busier side when the two sides run at once (a bidirectional search on
    /// two threads cannot take less time than this many expansions); `total` for a one-sided
    /// search.
    pub per_side: usize,
}

/// The fewest cells a search from `start` to `goal` must expand to prove its path optimal, when
/// it knows of the map beyond the cells it expanded only the heuristic of `cfg`'s planner (the
/// Euclidean distance to the end it searches toward at [`PotentialPlanner::heuristic_scale`];
/// none for the Dijkstra kinds). From the exact potentials `g_s` from the start and `g_t` from
/// the goal (two exhaustive Dijkstra searches) and the optimum `C* = g_s(goal)`:
/// - one-sided: every cell with `g_s(u) + h_t(u) < C*` (a cheaper path through it cannot be
///   ruled out before it is expanded);
/// - bidirectional, where a cell counts on the side that expands it: for every pair of cells
///   `u`, `v` with `g_s(u) + h_t(u) < C*`, `g_t(v) + h_s(v) < C*` and `g_s(u) + ε + g_t(v) < C*`,
///   the start side must expand `u` or the goal side `v`, else a link from `u` to `v` would be a
///   cheaper path that went unseen (Eckerle et al., "Sufficient conditions for node expansion in
///   bidirectional heuristic search", ICAPS 2017; `ε` is the least potential step between two
///   cells, 0.704 of the cheapest cell with `use_quadratic`, a whole cell without). A minimum
///   vertex cover of these pairs is the fewest expansions. The pairs' neighbourhoods nest by
///   potential, so some minimum cover takes the `k` start-side cells of lowest `g_s` and the
///   goal-side cells with `g_t < C* − ε − g_s` of the `k + 1`-th: the bound is the least total
///   over `k`, and [`ExpansionBound::per_side`] the least larger side over `k`.
///
/// Cells in the same bucket as the optimum let a real search differ from it by a few cells.
pub fn expansion_bound(
    c: &Costmap,
    cfg: &PlannerConfig,
    start: Pose2,
    goal: Pose2,
    bidirectional: bool,
) -> Result<ExpansionBound, PlanError> {
    let cancel = CancelToken::new();
    let mut planner = PotentialPlanner::new(cfg.clone());
    let h = planner.heuristic_scale() as f64;
    let eps = CostModel::new(cfg).min_cost() as f64 * if cfg.use_quadratic { 0.704 } else { 1.0 };
    let gs = planner.dijkstra_field(c, start, goal, &cancel)?;
    let gt = planner.dijkstra_field(c, goal, start, &cancel)?;
    let none = ExpansionBound { total: 0, per_side: 0 };
    let cell = |p: Pose2| c.world_to_map(p.x, p.y).map(|(x, y)| (y * c.size_x() + x) as usize);
    let (Some(si), Some(gi)) = (cell(start), cell(goal)) else {
        return Ok(none);
    };
    let c_star = gs[gi] as f64;
    if !c_star.is_finite() {
        return Ok(none);
    }
    let w = c.size_x() as usize;
    let dist = |i: usize, j: usize| {
        let (dx, dy) = ((i % w) as f64 - (j % w) as f64, (i / w) as f64 - (j / w) as f64);
        (dx * dx + dy * dy).sqrt()
    };
    // The cells each side may have to expand, by potential from its own end, ascending.
    let side = |g: &[f32], to: usize| -> Vec<f64> {
        let mut v: Vec<f64> =
            (0..g.len()).filter(|&i| (g[i] as f64) + h * dist(i, to) < c_star).map(|i| g[i] as f64).collect();
        v.sort_by(f64::total_cmp);
        v
    };
    let u = side(&gs, gi);
    if !bidirectional {
        return Ok(ExpansionBound { total: u.len(), per_side: u.len() });
    }
    let v = side(&gt, si);
    // Cover the k lowest start-side cells; the (k + 1)-th, uncovered, needs every goal-side cell
    // with g_t < C* − ε − g_s of it covered. As k grows that threshold falls: one pass.
    let mut bound = ExpansionBound { total: usize::MAX, per_side: usize::MAX };
    let mut j = v.len();
    for k in 0..=u.len() {
        let need = match u.get(k) {
            Some(&gu) => {
                while j > 0 && v[j - 1] >= c_star - eps - gu {
                    j -= 1;
                }
                j
            }
            None => 0,
        };
        bound.total = bound.total.min(k + need);
        bound.per_side = bound.per_side.min(k.max(need));
    }
    Ok(bound)
}

/// The free cell nearest to `(x, y)`.
fn free_near(c: &Costmap, model: &CostModel, x: u32, y: u32) -> Option<(u32, u32)> {
    for r in 0..c.size_x().max(c.size_y()) as i64 {
        for dy in -r..=r {
            for dx in -r..=r {
                let (cx, cy) = (x as i64 + dx, y as i64 + dy);
                if cx < 0 || cy < 0 || cx >= c.size_x() as i64 || cy >= c.size_y() as i64 {
                    continue;
                }
                if c.cost(cx as u32, cy as u32).is_some_and(|v| v == 0 && model.passable(v)) {
                    return Some((cx as u32, cy as u32));
                }
            }
        }
    }
    None
}

/// The costmap the benchmark plans on: `n × n`, 0.05 m, ~10 % rectangles, inflation 0.55 m.
pub fn bench_costmap_for_planning(n: u32, seed: u64) -> Result<LayeredCostmap, CostmapError> {
    let map = random_rectangles_map(n, 0.05, 0.10, seed);
    let cfg = CostmapConfig { footprint: FootprintSpec::Radius(0.2), ..Default::default() };
    let mut lc = LayeredCostmap::from_config(&cfg)?;
    lc.set_map(&map)?;
    lc.update_map(Pose2::default(), 0.0)?;
    Ok(lc)
}

/// The benchmark's planners, by row name: the defaults (bidirectional), then the same searches
/// from the start alone on one thread, as navfn / GlobalPlanner do.
pub fn plan_bench_planners() -> Vec<(&'static str, PlannerConfig)> {
    let one_thread = |cfg: PlannerConfig| PlannerConfig { bidirectional: false, ..cfg };
    vec![
        ("navfn", PlannerConfig::navfn()),
        ("global_planner", PlannerConfig::global_planner()),
        ("astar", PlannerConfig::astar()),
        ("navfn_unidirectional", one_thread(PlannerConfig::navfn())),
        ("global_planner_unidirectional", one_thread(PlannerConfig::global_planner())),
        ("astar_unidirectional", one_thread(PlannerConfig::astar())),
    ]
}

/// Runs the planners named in `only` (all of them when it is empty; see [`plan_bench_planners`])
/// on each size.
pub fn bench_plan(sizes: &[u32], reps: usize, only: &[String]) -> Result<Vec<PlanBenchRow>, PlanBenchError> {
    let planners = plan_bench_planners();
    if let Some(bad) = only.iter().find(|o| !planners.iter().any(|(name, _)| name == o)) {
        return Err(PlanBenchError::UnknownPlanner(
            bad.clone(),
            planners.iter().map(|(name, _)| *name).collect::<Vec<_>>().join(", "),
        ));
    }
    let mut rows = Vec::new();
    for &n in sizes {
        let lc = bench_costmap_for_planning(n, 11)?;
        let c = lc.master();
        for (name, cfg) in planners.iter().filter(|(name, _)| only.is_empty() || only.iter().any(|o| o == name)) {
            let model = CostModel::new(cfg);
            let (Some(s), Some(g)) = (free_near(c, &model, 2, 2), free_near(c, &model, n - 3, n - 3)) else {
                return Err(PlanBenchError::NoBaselinePath(n));
            };
            let (sx, sy) = c.map_to_world(s.0, s.1);
            let (gx, gy) = c.map_to_world(g.0, g.1);
            let (start, goal) = (Pose2::new(sx, sy, 0.0), Pose2::new(gx, gy, 0.0));
            let mut planner = PotentialPlanner::new(cfg.clone());
            let cancel = CancelToken::new();
            let mut result = Err(PlanError::Cancelled);
            // One untimed plan first: buffers are allocated by the first call and reused after
            // (the steady state of replanning).
            planner.plan(c, start, goal, None, &cancel)?;
            let (millis, cpu_ms) =
                median_wall_mean_cpu_ms(reps, || result = planner.plan(c, start, goal, None, &cancel));
            let plan = result?;
            let mut base = None;
            let baseline_ms = median_ms(reps, || base = baseline_dijkstra(c, &model, s, g));
            let base = base.ok_or(PlanBenchError::NoBaselinePath(n))?;
            let base_poses = base.poses(c);
            let two_sided = cfg.bidirectional && cfg.use_quadratic && !cfg.use_grid_path;
            let must_expand = expansion_bound(c, cfg, start, goal, two_sided)?;
            rows.push(PlanBenchRow {
                size: n,
                planner: name.to_string(),
                millis,
                cpu_ms,
                cpu_ns_per_expanded: cpu_ms * 1e6 / plan.expanded as f64,
                baseline_ms,
                ratio: baseline_ms / millis,
                cost: path_cost(c, &model, &plan.poses),
                baseline_cost: path_cost(c, &model, &base_poses),
                expanded: plan.expanded,
                must_expand: must_expand.total,
                must_expand_per_side: must_expand.per_side,
            });
        }
    }
    Ok(rows)
}

/// The human-readable table of `bench plan`'s rows.
pub fn plan_table(rows: &[PlanBenchRow]) -> String {
    let mut human = String::from(
        "size  planner                        ferrobase_ms  baseline_ms  ratio   cost/baseline_cost  expanded  must_expand  per_side  cpu_ns/cell",
    );
    for r in rows {
        human.push_str(&format!(
            "\n{:>5} {:<30} {:>12.2} {:>12.2} {:>6.1}x  {:<18.4} {:>9} {:>12} {:>9} {:>12.1}",
            r.size,
            r.planner,
            r.millis,
            r.baseline_ms,
            r.ratio,
            r.cost / r.baseline_cost,
            r.expanded,
            r.must_expand,
            r.must_expand_per_side,
            r.cpu_ns_per_expanded
        ));
    }
    human
}
