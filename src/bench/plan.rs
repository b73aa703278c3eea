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
            });
        }
    }
    Ok(rows)
}
