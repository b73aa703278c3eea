//! `ferrobase sim` and `ferrobase demo`: the navigation stack on the embedded simulator.

use super::{emit, parse_pose};
use anyhow::{bail, Context, Result};
use clap::Args;
use ferrobase::geometry::Pose2;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args)]
pub(crate) struct SimArgs {
    /// The world file.
    #[arg(long)]
    pub(crate) world: PathBuf,
    /// This many random reachable goals.
    #[arg(long)]
    pub(crate) goals: Option<usize>,
    /// A goal x,y,yaw (repeatable).
    #[arg(long = "goal", allow_hyphen_values = true)]
    pub(crate) goal: Vec<String>,
    /// Random seed (noise, people, goals).
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// move_base parameter files (move_base keys, global_costmap, local_costmap, planner and controller namespaces).
    #[arg(long)]
    pub(crate) params: Vec<PathBuf>,
    /// Give up on a goal after this many simulated seconds.
    #[arg(long, default_value_t = 180.0)]
    pub(crate) timeout: f64,
    /// Write a picture of the run.
    #[arg(long)]
    pub(crate) png: Option<PathBuf>,
    /// Write every tick as JSON lines.
    #[arg(long)]
    pub(crate) record: Option<PathBuf>,
    /// Localise with AMCL instead of the simulator's noisy true pose (parameters from an `amcl:`
    /// namespace in --params; unless given there: omni-corrected for omni bases, alphas 0.05,
    /// 2000 particles, started at the known start pose).
    #[arg(long)]
    pub(crate) amcl: bool,
    /// Add the learned traversability layer (`ferrobase::LearnedLayer`, before inflation) to both
    /// costmaps, fed by the camera through this model (default: the shipped one). A costmap that
    /// lists the layer in --params runs it without this flag.
    #[arg(long, num_args = 0..=1, default_missing_value = super::learn::DEFAULT_MODEL)]
    pub(crate) learned: Option<PathBuf>,
    /// Navigate on this map (map_server YAML, e.g. one `ferrobase slam` made) instead of the
    /// world's: the costmaps' static layers and AMCL get it, the world stays the truth; random
    /// goals are still checked reachable, and SPL measured, on the world's map.
    #[arg(long)]
    pub(crate) nav_map: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub(crate) json: bool,
}

/// Runs goals (given, or `n` random ones) on a world, on the true pose or on AMCL; returns the
/// summary, the per-goal rows and the simulation as it ended.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_goals(
    world: &Path,
    n: usize,
    given: &[Pose2],
    seed: u64,
    params: &[PathBuf],
    timeout: f64,
    progress: bool,
    record: bool,
    amcl: bool,
    learned: Option<&Path>,
    nav_map: Option<&Path>,
) -> Result<(serde_json::Value, Vec<ferrobase::sim::GoalReport>, ferrobase::sim::NavSim)> {
    use ferrobase::sim::{goal_rng, NavSim, World};
    let w = World::load(world)?;
    let mut tree = ferrobase::params::Value::Mapping(Default::default());
    for f in params {
        let text = std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
        let doc = ferrobase::params::parse_ros_yaml(&text).map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?;
        ferrobase::params::merge(&mut tree, doc.value);
    }
    let mut cfg = ferrobase::sim::stack_config(&w, &tree)?;
    if let Some(model) = learned {
        let layer =
            ferrobase::costmap::config::LearnedLayerConfig { model: model.display().to_string(), ..Default::default() };
        ferrobase::sim::add_learned_layers(&mut cfg, &layer);
    }
    let nav = match nav_map {
        Some(p) => Some(ferrobase::map::load_map(p).with_context(|| format!("loading {}", p.display()))?.grid),
        None => None,
    };
    let mut ns = NavSim::from_config_with_map(w, seed, &cfg, nav)?;
    let learned_stats = match ferrobase::sim::learned_layer_config(&cfg) {
        Some(layer) => {
            let (model, net) = super::learn::load_model(Path::new(&layer.model))?;
            let stats = std::sync::Arc::new(std::sync::Mutex::new(ferrobase::sim::LearnedStats::default()));
            let hook =
                ferrobase::sim::learned_hook(std::sync::Arc::new(model), net.map(std::sync::Arc::new), stats.clone());
            ns.set_camera(layer.camera_rate, Some(hook))?;
            Some(stats)
        }
        None => None,
    };
    if amcl {
        let given = tree.get("amcl").cloned().unwrap_or(ferrobase::params::Value::Null);
        let (mut cfg, warnings) = ferrobase::localization::AmclConfig::from_params(&given)?;
        for w in warnings {
            eprintln!("warning: amcl/{w}");
        }
        let has = |k: &str| given.get(k).is_some();
        if !has("odom_model_type") && ns.sim.kinematics.holonomic() {
            cfg.odom_model = ferrobase::localization::MotionModel::OmniCorrected;
        }
        if !["odom_alpha1", "odom_alpha2", "odom_alpha3", "odom_alpha4", "odom_alpha5"].iter().any(|k| has(k)) {
            // the motion-model noise matched to the world's odometry noise
            cfg.odom_alpha = ferrobase::bench::odom_alphas(&ns.sim.world.noise, cfg.update_min_d);
        }
        if !has("max_particles") {
            cfg.max_particles = 2000;
        }
        if !has("initial_cov_xx") {
            cfg.initial_cov = [0.01, 0.01, 0.005];
        }
        ns.enable_amcl(cfg, seed);
    }
    if record {
        ns.record = Some(Vec::new());
    }
    let mut rng = goal_rng(seed);
    let total = if given.is_empty() { n } else { given.len() };
    let wall = Instant::now();
    let t0 = ns.sim.time();
    let static_before = 0usize;
    let mut reports = Vec::new();
    for k in 0..total {
        let goal = if given.is_empty() {
            match ns.random_goal(&mut rng) {
                Some(g) => g,
                None => bail!("no reachable goal found on {}", world.display()),
            }
        } else {
            given[k]
        };
        let r = ns.run_goal(goal, None, timeout);
        if progress {
            let bar = if total > 1 {
                let done = (k + 1) * 20 / total;
                format!("[{}{}] ", "#".repeat(done), ".".repeat(20 - done))
            } else {
                String::new()
            };
            let room =
                ns.sim.world.room_at(ferrobase::geometry::Point2::new(goal.x, goal.y)).unwrap_or("-").to_string();
            eprintln!(
                "{bar}goal {}/{total} ({:.2}, {:.2}) in {room}: {} in {:.1} s, {:.1} m (optimal {:.1}, SPL {:.2}), {} collisions, {} recoveries, {} escapes",
                k + 1,
                goal.x,
                goal.y,
                if r.success { "reached".to_string() } else { format!("failed: {}", r.reason) },
                r.time_s,
                r.path_length_m,
                r.optimal_length_m,
                r.spl,
                r.collisions,
                r.recoveries,
                r.escapes
            );
        }
        let fell = r.reason == ferrobase::sim::FELL;
        reports.push(r);
        if fell {
            // The episode is over: the remaining goals are not run.
            break;
        }
    }
    let _ = static_before;
    let sim_s = ns.sim.time() - t0;
    let n = reports.len().max(1) as f64;
    let summary = json!({
        "goals": reports.len(),
        "success_rate": reports.iter().filter(|r| r.success).count() as f64 / n,
        "collisions": reports.iter().map(|r| r.collisions).sum::<usize>(),
        "static_collisions": ns.sim.static_collisions(),
        "robot_into_people_collisions": ns.sim.moving_people_collisions(),
        "spl": reports.iter().map(|r| r.spl).sum::<f64>() / n,
        "recoveries_per_goal": reports.iter().map(|r| r.recoveries).sum::<usize>() as f64 / n,
        "escapes": reports.iter().map(|r| r.escapes).sum::<usize>(),
        "stuck_episodes": reports.iter().map(|r| r.stuck_episodes).sum::<usize>(),
        "failed_after_0_m": reports.iter().filter(|r| !r.success && r.path_length_m < 0.05).count(),
        "sim_speedup": sim_s / wall.elapsed().as_secs_f64().max(1e-9),
        "mean_cycle_ms": reports.iter().map(|r| r.mean_cycle_ms).sum::<f64>() / n,
    });
    let mut summary = summary;
    if !ns.sim.world.hazards.is_empty() {
        summary["hazards"] = hazard_summary(&reports);
    }
    if let Some(stats) = learned_stats {
        let s = stats.lock().map_err(|_| anyhow::anyhow!("learned perception statistics poisoned"))?.clone();
        summary["learned"] = json!({
            "frames": s.frames,
            "errors": s.errors,
            "last_error": s.last_error,
            "ms_per_frame": s.seconds * 1e3 / s.frames.max(1) as f64,
            "cells_per_frame": s.cells as f64 / s.frames.max(1) as f64,
        });
    }
    Ok((summary, reports, ns))
}

/// Hazard events of a run: counts, and per 100 m driven.
pub(crate) fn hazard_summary(reports: &[ferrobase::sim::GoalReport]) -> serde_json::Value {
    let events: Vec<_> = reports.iter().flat_map(|r| r.events.iter().copied()).collect();
    let c = ferrobase::sim::HazardCounts::of(&events);
    let metres: f64 = reports.iter().map(|r| r.path_length_m).sum();
    let per_100m = |n: usize| if metres > 0.0 { n as f64 * 100.0 / metres } else { 0.0 };
    json!({
        "metres": metres,
        "counts": c,
        "contacts_per_100m": per_100m(c.contacts),
        "hazard_contacts_per_100m": per_100m(c.hazard_contacts),
        "cliffs_per_100m": per_100m(c.cliffs),
        "falls_per_100m": per_100m(c.falls),
        "slow_incidents_per_100m": per_100m(c.slow_incidents),
    })
}

pub(crate) fn sim(a: &SimArgs) -> Result<()> {
    let given: Vec<Pose2> = a.goal.iter().map(|g| parse_pose(g)).collect::<Result<_>>()?;
    if given.is_empty() && a.goals.is_none() {
        bail!("give --goals N or at least one --goal x,y,yaw");
    }
    let (summary, reports, ns) = run_goals(
        &a.world,
        a.goals.unwrap_or(0),
        &given,
        a.seed,
        &a.params,
        a.timeout,
        true,
        a.record.is_some(),
        a.amcl,
        a.learned.as_deref(),
        a.nav_map.as_deref(),
    )?;
    if let Some(p) = &a.png {
        let c = ns.global.master();
        let people = ns.sim.truth.people_at(ns.sim.time());
        let img = ferrobase::sim::render_run(
            c,
            ns.exec.plan(),
            &ns.driven,
            &people,
            ns.sim.true_pose(),
            ns.sim.footprint.circumscribed_radius(),
        );
        image::RgbImage::from_raw(c.size_x(), c.size_y(), img)
            .context("image size")?
            .save_with_format(p, image::ImageFormat::Png)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if let (Some(path), Some(rec)) = (&a.record, &ns.record) {
        super::write_json_lines(path, rec)?;
    }
    let human = format!(
        "{} goals: success {:.0} %, {} collisions, SPL {:.3}, {:.2} recoveries per goal, {:.0}x real time, controller cycle {:.2} ms",
        reports.len(),
        summary["success_rate"].as_f64().unwrap_or(0.0) * 100.0,
        summary["collisions"],
        summary["spl"].as_f64().unwrap_or(0.0),
        summary["recoveries_per_goal"].as_f64().unwrap_or(0.0),
        summary["sim_speedup"].as_f64().unwrap_or(0.0),
        summary["mean_cycle_ms"].as_f64().unwrap_or(0.0)
    );
    emit(a.json, json!({"goals": reports, "summary": summary}), human);
    Ok(())
}

/// `ferrobase demo`: the main job — three goals on the shipped office world, then a fetch.
pub(crate) fn demo(seed: u64, png: PathBuf, json: bool) -> Result<()> {
    let a = SimArgs {
        world: PathBuf::from("maps/office.world.yaml"),
        goals: None,
        goal: vec!["24,15.5,0".into(), "33,16,1.57".into(), "20,5,-1.57".into()],
        seed,
        params: Vec::new(),
        timeout: 180.0,
        png: Some(png),
        record: None,
        amcl: false,
        learned: None,
        nav_map: None,
        json,
    };
    sim(&a)?;
    // Then a fetch in the same world (its own simulator run).
    let f = super::fetch::FetchArgs {
        command: "find an apple in the kitchen".into(),
        world: PathBuf::from("maps/office.world.yaml"),
        density: "3.5-4.5".into(),
        no_optimize: false,
        seed,
        order: "euclidean".into(),
        looks: 6,
        knowledge: None,
        proposer: super::fetch::Proposer::Rgbd,
        time_limit: 900.0,
        start: None,
        png: Some(PathBuf::from("demo-fetch.png")),
        json,
    };
    super::fetch::fetch(&f)?;
    // Then what the laser cannot see: the same goal past a box below the laser plane, laser-only
    // and with the learned layer.
    demo_learned(seed, Path::new("demo-learned.png"), json)
}

/// The learned-layer part of the demo: one goal on the office with hazards whose straight way
/// passes a low box, driven by the laser-only stack and by the stack with the learned layer;
/// `png` shows the true hazards and both global costmaps side by side.
pub(crate) fn demo_learned(seed: u64, png: &Path, json: bool) -> Result<()> {
    use ferrobase::sim::{add_learned_layers, learned_hook, stack_config, HazardCounts, LearnedStats, NavSim, World};
    let world_path = Path::new("maps/office_hazards.world.yaml");
    let goal = Pose2::new(9.0, 10.5, 0.0);
    let (model, net) = super::learn::load_model(Path::new(super::learn::DEFAULT_MODEL))?;
    let (model, net) = (std::sync::Arc::new(model), net.map(std::sync::Arc::new));
    let mut rows = Vec::new();
    let mut costmaps = Vec::new();
    let mut truth = None;
    for learned in [false, true] {
        let mut w = World::load(world_path)?;
        w.start = [3.0, 10.5, 0.0];
        let mut cfg = stack_config(&w, &ferrobase::params::Value::Null)?;
        let layer = ferrobase::costmap::config::LearnedLayerConfig::default();
        if learned {
            add_learned_layers(&mut cfg, &layer);
        }
        let mut ns = NavSim::from_config(w, seed, &cfg)?;
        let stats = std::sync::Arc::new(std::sync::Mutex::new(LearnedStats::default()));
        if learned {
            ns.set_camera(layer.camera_rate, Some(learned_hook(model.clone(), net.clone(), stats.clone())))?;
        }
        let r = ns.run_goal(goal, None, 90.0);
        let c = HazardCounts::of(&r.events);
        let stack = if learned { "learned layer" } else { "laser only" };
        eprintln!(
            "hazards, {stack}: {} in {:.1} s, {:.1} m, {} contacts with what the laser cannot see",
            if r.success { "reached".to_string() } else { format!("failed: {}", r.reason) },
            r.time_s,
            r.path_length_m,
            c.hazard_contacts
        );
        rows.push(json!({"stack": stack, "success": r.success, "reason": r.reason, "time_s": r.time_s,
            "path_length_m": r.path_length_m, "hazard_contacts": c.hazard_contacts}));
        costmaps.push(ns.global.master().clone());
        truth = Some(ns.sim.truth.clone());
    }
    if let Some(t) = truth {
        let img = ferrobase::sim::render_hazard_panels(&t, &costmaps[0], &costmaps[1], [1.0, 8.0, 11.0, 14.0]);
        let img =
            image::imageops::resize(&img, img.width() * 2, img.height() * 2, image::imageops::FilterType::Nearest);
        img.save(png).with_context(|| format!("writing {}", png.display()))?;
    }
    let human = format!("wrote {} (true hazards | laser-only costmap | learned costmap)", png.display());
    emit(json, json!({"learned_demo": rows}), human);
    Ok(())
}
