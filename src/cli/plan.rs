//! `ferrobase plan`: a path on a map's costmap with navfn, global_planner or A* semantics.

use super::costmap::build_costmap;
use super::{emit, parse_pose};
use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub(crate) struct PlanArgs {
    /// The map YAML.
    #[arg(long)]
    pub(crate) map: PathBuf,
    /// Parameter files (costmap_2d and planner namespaces), loaded in order (repeatable).
    #[arg(long)]
    pub(crate) params: Vec<PathBuf>,
    /// Start x,y[,yaw] (metres, radians, map frame).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) start: String,
    /// Goal x,y[,yaw].
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) goal: String,
    /// navfn, global_planner or astar (default: the planner the parameter files name in
    /// `base_global_planner`, as move_base reads it; global_planner when they name none).
    #[arg(long)]
    pub(crate) planner: Option<String>,
    /// Goal tolerance in metres (default: the planner's default_tolerance).
    #[arg(long)]
    pub(crate) tolerance: Option<f64>,
    /// Write the costmap with the path drawn on it.
    #[arg(long)]
    pub(crate) png: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn run(a: &PlanArgs) -> Result<()> {
    use ferrobase::planning::{
        path_cost, CancelToken, CostModel, GlobalPlanner, PlannerConfig, PlannerKind, PotentialPlanner,
    };
    let start = parse_pose(&a.start)?;
    let goal = parse_pose(&a.goal)?;
    let (lc, _, _) = build_costmap(&a.map, &a.params, "global_costmap", Some(&a.start))?;
    let mut tree = ferrobase::params::Value::Mapping(Default::default());
    for f in &a.params {
        let text = std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
        let doc = ferrobase::params::parse_ros_yaml(&text).map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?;
        ferrobase::params::merge(&mut tree, doc.value);
    }
    let kind = match a.planner.as_deref() {
        Some("navfn") => PlannerKind::Navfn,
        Some("global_planner") => PlannerKind::GlobalPlanner,
        Some("astar") => PlannerKind::AStar,
        Some(other) => bail!("--planner {other:?}: expected navfn, global_planner or astar"),
        None => match tree.get("base_global_planner") {
            Some(v) => {
                let name = v.as_str().with_context(|| "base_global_planner: expected a plugin name")?;
                ferrobase::navigation::global_planner_kind(name)?
            }
            None => PlannerKind::GlobalPlanner,
        },
    };
    let planner_name = match kind {
        PlannerKind::Navfn => "navfn",
        PlannerKind::GlobalPlanner => "global_planner",
        PlannerKind::AStar => "astar",
    };
    // Only the planner's own namespace: the costmap files' keys are not the planner's.
    let ns = if kind == PlannerKind::Navfn { "NavfnROS" } else { "GlobalPlanner" };
    let planner_tree = tree.get(ns).cloned().unwrap_or(ferrobase::params::Value::Mapping(Default::default()));
    let (cfg, warnings) = PlannerConfig::from_params(
        &ferrobase::params::Value::Mapping([(ns.into(), planner_tree)].into_iter().collect()),
        kind,
    )?;
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    let model = CostModel::new(&cfg);
    let mut planner = PotentialPlanner::new(cfg);
    let costmap = lc.master();
    let t = Instant::now();
    let result = planner.plan(costmap, start, goal, a.tolerance, &CancelToken::new());
    let millis = t.elapsed().as_secs_f64() * 1e3;
    let (value, human) = match &result {
        Ok(p) => {
            let length: f64 = p.poses.windows(2).map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y)).sum();
            let cost_sum: u64 = p
                .poses
                .iter()
                .filter_map(|q| costmap.world_to_map(q.x, q.y))
                .map(|(x, y)| costmap.cost(x, y).unwrap_or(0) as u64)
                .sum();
            let poses: Vec<[f64; 3]> = p.poses.iter().map(|q| [q.x, q.y, q.yaw]).collect();
            (
                json!({"success": true, "poses": poses, "length_m": length, "cost_sum": cost_sum,
                       "cost": path_cost(costmap, &model, &p.poses), "millis": millis, "expanded": p.expanded,
                       "goal": [p.goal.x, p.goal.y, p.goal.yaw], "start_in_inscribed": p.start_in_inscribed}),
                format!("{planner_name}: {} poses, {length:.2} m, cost sum {cost_sum}, {millis:.2} ms", poses.len()),
            )
        }
        Err(e) => (
            json!({"success": false, "error": e.to_string(), "millis": millis}),
            format!("{planner_name}: no plan: {e}"),
        ),
    };
    if let Some(png) = &a.png {
        let mut rgb = ferrobase::costmap::render_rgb(costmap);
        if let Ok(p) = &result {
            let (w, h) = (costmap.size_x() as usize, costmap.size_y() as usize);
            for q in &p.poses {
                if let Some((x, y)) = costmap.world_to_map(q.x, q.y) {
                    let i = ((h - 1 - y as usize) * w + x as usize) * 3;
                    rgb[i..i + 3].copy_from_slice(&[0, 255, 0]);
                }
            }
        }
        image::RgbImage::from_raw(costmap.size_x(), costmap.size_y(), rgb)
            .context("image size")?
            .save_with_format(png, image::ImageFormat::Png)
            .with_context(|| format!("writing {}", png.display()))?;
    }
    emit(a.json, value, human);
    if let Err(e) = result {
        if !a.json {
            bail!("{e}");
        }
    }
    Ok(())
}
