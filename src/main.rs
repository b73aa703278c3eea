//! The `ferrobase` command line.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use ferrobase::costmap::config::CostmapConfig;
use ferrobase::costmap::params::{costmap_config_from_yaml, load_param_files};
use ferrobase::costmap::{render_png, LayeredCostmap};
use ferrobase::geometry::Pose2;
use ferrobase::map::load_map;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

mod cli_camera;
mod cli_fetch;
mod cli_mack;

#[derive(Parser)]
#[command(name = "ferrobase", version, about = "A Rust drop-in for the ROS 1 navigation stack")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect maps in the map_server format.
    Map {
        #[command(subcommand)]
        command: MapCommand,
    },
    /// Build a costmap from a map and costmap_2d parameters.
    Costmap(CostmapArgs),
    /// Plan a path on a map's costmap with navfn, global_planner or A* semantics.
    Plan(PlanArgs),
    /// Navigate the embedded simulator: goals on a world, with metrics, a picture and a log.
    Sim(SimArgs),
    /// The main job: a short run on the shipped office world.
    Demo {
        /// Random seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Where to write the picture.
        #[arg(long, default_value = "demo.png")]
        png: PathBuf,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Fetch an object on the embedded simulator from a spoken or typed command (Yuan et al.).
    Fetch(cli_fetch::FetchArgs),
    /// Body twist <-> wheel speeds of a base, with saturation against wheel limits.
    Kinematics(KinematicsArgs),
    /// MACK cross-modal retrieval: build knowledge, query a photo, evaluate.
    Mack {
        #[command(subcommand)]
        command: cli_mack::MackCommand,
    },
    /// The simulator's RGB-D camera: capture frames of a world.
    Camera {
        #[command(subcommand)]
        command: cli_camera::CameraCommand,
    },
    /// Benchmarks against in-repo baselines, measured in the same run.
    Bench {
        #[command(subcommand)]
        command: BenchCommand,
    },
}

#[derive(Subcommand)]
enum MapCommand {
    /// Print a map's metadata and cell counts; optionally dump its OccupancyGrid data or a PNG.
    Show {
        /// The map YAML.
        #[arg(long)]
        map: PathBuf,
        /// Write the OccupancyGrid data as map_server publishes it (int8, row-major from (0,0)).
        #[arg(long)]
        dump_occupancy: Option<PathBuf>,
        /// Write a PNG of the map (as map_saver would draw it).
        #[arg(long)]
        png: Option<PathBuf>,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Args)]
struct CostmapArgs {
    /// The map YAML.
    #[arg(long)]
    map: PathBuf,
    /// costmap_2d parameter files, loaded in order (repeatable).
    #[arg(long)]
    params: Vec<PathBuf>,
    /// The costmap namespace to read from the parameter files.
    #[arg(long, default_value = "global_costmap")]
    ns: String,
    /// Robot pose x,y[,yaw] (centre of a rolling window; footprint clearing).
    #[arg(long, allow_hyphen_values = true)]
    robot: Option<String>,
    /// Write a PNG in rviz's costmap colours.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Write the master grid (u8, row-major from (0,0), no header).
    #[arg(long)]
    dump: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct PlanArgs {
    /// The map YAML.
    #[arg(long)]
    map: PathBuf,
    /// Parameter files (costmap_2d and planner namespaces), loaded in order (repeatable).
    #[arg(long)]
    params: Vec<PathBuf>,
    /// Start x,y[,yaw] (metres, radians, map frame).
    #[arg(long, allow_hyphen_values = true)]
    start: String,
    /// Goal x,y[,yaw].
    #[arg(long, allow_hyphen_values = true)]
    goal: String,
    /// navfn, global_planner or astar (default: the planner the parameter files name in
    /// `base_global_planner`, as move_base reads it; global_planner when they name none).
    #[arg(long)]
    planner: Option<String>,
    /// Goal tolerance in metres (default: the planner's default_tolerance).
    #[arg(long)]
    tolerance: Option<f64>,
    /// Write the costmap with the path drawn on it.
    #[arg(long)]
    png: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct SimArgs {
    /// The world file.
    #[arg(long)]
    world: PathBuf,
    /// This many random reachable goals.
    #[arg(long)]
    goals: Option<usize>,
    /// A goal x,y,yaw (repeatable).
    #[arg(long = "goal", allow_hyphen_values = true)]
    goal: Vec<String>,
    /// Random seed (noise, people, goals).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// move_base parameter files (move_base keys, global_costmap, local_costmap, planner and controller namespaces).
    #[arg(long)]
    params: Vec<PathBuf>,
    /// Give up on a goal after this many simulated seconds.
    #[arg(long, default_value_t = 180.0)]
    timeout: f64,
    /// Write a picture of the run.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Write every tick as JSON lines.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Localise with AMCL instead of the simulator's noisy true pose (parameters from an `amcl:`
    /// namespace in --params; unless given there: omni-corrected for omni bases, alphas 0.05,
    /// 2000 particles, started at the known start pose).
    #[arg(long)]
    amcl: bool,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct KinematicsArgs {
    /// omni3 (the 3-wheel omni base, 120 deg apart) or diff.
    #[arg(long, default_value = "omni3")]
    base: String,
    /// Wheel distance from the centre r (omni3), metres.
    #[arg(long, default_value_t = 0.2)]
    wheel_distance: f64,
    /// The paper's angle alpha (omni3), degrees.
    #[arg(long, default_value_t = 30.0)]
    alpha: f64,
    /// Wheel separation (diff), metres.
    #[arg(long, default_value_t = 0.4)]
    track: f64,
    /// Wheel radius, metres (for rad/s).
    #[arg(long, default_value_t = 0.05)]
    wheel_radius: f64,
    /// Largest rim speed, m/s (saturation is reported against it).
    #[arg(long, default_value_t = 1.0)]
    max_wheel_speed: f64,
    /// Inverse kinematics of vx,vy,w.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "fk")]
    ik: Option<String>,
    /// Forward kinematics of wheel rim speeds v1,v2[,v3].
    #[arg(long, allow_hyphen_values = true)]
    fk: Option<String>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Object fetch: SR, APL, SPL per key-point density, with and without optimisation (Table 5),
    /// and per object (Table 7).
    Fetch(cli_fetch::BenchFetchArgs),
    /// MACK: backbone per image, pooling + matching of 100 regions × 100 words, crop-then-match.
    Mack {
        /// The photo (default: the shipped coffee.png).
        #[arg(long)]
        image: Option<PathBuf>,
        /// Repetitions (the median is reported).
        #[arg(long, default_value_t = 5)]
        reps: usize,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Full static + inflation update against costmap_2d's wavefront; map loading against map_server's loop.
    Costmap {
        /// Map side in cells.
        #[arg(long, default_value_t = 2000)]
        size: u32,
        /// Repetitions (the median is reported).
        #[arg(long, default_value_t = 15)]
        reps: usize,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// AMCL: tracking error, global localisation, update time against a per-beam baseline, field builds.
    Amcl {
        /// Tracking goals per world.
        #[arg(long, default_value_t = 10)]
        goals: usize,
        /// Global-localisation trials.
        #[arg(long, default_value_t = 10)]
        trials: usize,
        /// Repetitions of each timing (the median is reported).
        #[arg(long, default_value_t = 11)]
        reps: usize,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Random reachable goals on each shipped world, on the simulator's pose and with AMCL in the
    /// loop (the same goals, side by side): success, collisions, SPL, recoveries, escapes, stuck
    /// episodes.
    Sim {
        /// Goals per world.
        #[arg(long, default_value_t = 200)]
        goals: usize,
        /// A short run: 10 goals per world (overrides --goals).
        #[arg(long)]
        quick: bool,
        /// Random seed.
        #[arg(long, default_value_t = 7)]
        seed: u64,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// One control cycle of DWA (20x20x20) and MPC (20 steps) against a no-reuse DWA baseline.
    Control {
        /// Repetitions (the median is reported).
        #[arg(long, default_value_t = 21)]
        reps: usize,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Each planner against a plain binary-heap Dijkstra on generated maps.
    Plan {
        /// Map sides in cells (repeatable; default 400, 1000 and 2000).
        #[arg(long)]
        size: Vec<u32>,
        /// Repetitions (the median is reported).
        #[arg(long, default_value_t = 5)]
        reps: usize,
        /// Only these rows (repeatable): navfn, global_planner, astar, or one of them with
        /// `_unidirectional`; default all six.
        #[arg(long)]
        planner: Vec<String>,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// ROS 1 transport against rospy: 4 MB grid latency and throughput, 40 Hz scans, cmd_vel jitter.
    /// Uses ROS_MASTER_URI, or starts /usr/bin/rosmaster on a free port (and stops it) if none answers.
    #[cfg(feature = "ros1")]
    Ros {
        /// Fewer messages (a CI smoke run of about half a minute).
        #[arg(long)]
        quick: bool,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
}

fn parse_pose(s: &str) -> Result<Pose2> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>().with_context(|| format!("{t:?} in pose {s:?} is not a number")))
        .collect::<Result<_>>()?;
    match v.as_slice() {
        [x, y] => Ok(Pose2::new(*x, *y, 0.0)),
        [x, y, yaw] => Ok(Pose2::new(*x, *y, *yaw)),
        _ => bail!("pose {s:?} must be x,y or x,y,yaw"),
    }
}

fn emit(json: bool, value: serde_json::Value, human: String) {
    if json {
        eprintln!("{human}");
        println!("{value}");
    } else {
        println!("{human}");
    }
}

fn map_show(map: &Path, dump: Option<&Path>, png: Option<&Path>, json: bool) -> Result<()> {
    let loaded = load_map(map)?;
    let g = &loaded.grid;
    let c = g.counts();
    if let Some(p) = dump {
        let bytes: Vec<u8> = g.data.iter().map(|&v| v as u8).collect();
        std::fs::write(p, bytes).with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = png {
        let (w, h) = (g.info.width as usize, g.info.height as usize);
        let mut px = Vec::with_capacity(w * h);
        for y in (0..h).rev() {
            px.extend(g.data[y * w..(y + 1) * w].iter().map(|&v| match v {
                0 => 254u8,
                100 => 0,
                -1 => 205,
                v => 255u8.saturating_sub((v.clamp(0, 100) as u32 * 255 / 100) as u8),
            }));
        }
        image::GrayImage::from_raw(w as u32, h as u32, px)
            .context("image size")?
            .save_with_format(p, image::ImageFormat::Png)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    let o = g.info.origin;
    let value = json!({
        "width": g.info.width, "height": g.info.height, "resolution": g.info.resolution as f64,
        "origin": [o.x, o.y, o.yaw], "free": c.free, "occupied": c.occupied, "unknown": c.unknown, "other": c.other,
        "mode": loaded.metadata.mode, "image": loaded.metadata.image,
    });
    let human = format!(
        "{}: {}x{} cells at {} m/cell, origin ({}, {}, {}); {} free, {} occupied, {} unknown, {} other",
        map.display(),
        g.info.width,
        g.info.height,
        g.info.resolution,
        o.x,
        o.y,
        o.yaw,
        c.free,
        c.occupied,
        c.unknown,
        c.other
    );
    emit(json, value, human);
    Ok(())
}

/// Builds the costmap the way `ferrobase costmap` does; returns it with the time it took (ms).
fn build_costmap(
    map: &Path,
    params: &[PathBuf],
    ns: &str,
    robot: Option<&str>,
) -> Result<(LayeredCostmap, Vec<String>, f64)> {
    let loaded = load_map(map)?;
    let cfg = if params.is_empty() {
        // No parameters: a static layer and costmap_2d's default inflation.
        CostmapConfig::default()
    } else {
        let files: Vec<&Path> = params.iter().map(|p| p.as_path()).collect();
        let (tree, duplicates) = load_param_files(&files, ns)?;
        let mut cfg = costmap_config_from_yaml(&tree, ns)?;
        cfg.warnings.splice(0..0, duplicates);
        cfg
    };
    for w in &cfg.warnings {
        eprintln!("warning: {w}");
    }
    let start = Instant::now();
    let mut lc = LayeredCostmap::from_config(&cfg)?;
    lc.set_map(&loaded.grid)?;
    let robot = match robot {
        Some(s) => parse_pose(s)?,
        None => {
            let i = loaded.grid.info;
            let r = i.resolution as f64;
            Pose2::new(i.origin.x + i.width as f64 * r / 2.0, i.origin.y + i.height as f64 * r / 2.0, 0.0)
        }
    };
    lc.update_map(robot, 0.0)?;
    Ok((lc, cfg.warnings, start.elapsed().as_secs_f64() * 1e3))
}

fn costmap(a: &CostmapArgs) -> Result<()> {
    let (lc, warnings, millis) = build_costmap(&a.map, &a.params, &a.ns, a.robot.as_deref())?;
    let m = lc.master();
    if let Some(p) = &a.png {
        render_png(m, p).with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &a.dump {
        std::fs::write(p, m.data()).with_context(|| format!("writing {}", p.display()))?;
    }
    let (ox, oy) = m.origin();
    let fp = lc.footprint();
    let mut hist = [0usize; 4];
    for &v in m.data() {
        match v {
            0 => hist[0] += 1,
            253 => hist[1] += 1,
            254 => hist[2] += 1,
            255 => hist[3] += 1,
            _ => {}
        }
    }
    let value = json!({
        "size_x": m.size_x(), "size_y": m.size_y(), "resolution": m.resolution(), "origin": [ox, oy],
        "inscribed_radius": fp.inscribed_radius(), "circumscribed_radius": fp.circumscribed_radius(),
        "millis": millis, "layers": lc.layer_names(), "warnings": warnings,
        "free": hist[0], "inscribed": hist[1], "lethal": hist[2], "unknown": hist[3],
    });
    let human = format!(
        "costmap {}x{} at {} m/cell, origin ({ox}, {oy}); layers {:?}; inscribed {:.6} m, circumscribed {:.6} m; built in {millis:.1} ms",
        m.size_x(),
        m.size_y(),
        m.resolution(),
        lc.layer_names(),
        fp.inscribed_radius(),
        fp.circumscribed_radius()
    );
    emit(a.json, value, human);
    Ok(())
}

fn plan(a: &PlanArgs) -> Result<()> {
    use ferrobase::planning::{
        path_cost, CancelToken, CostModel, GlobalPlanner, PlannerConfig, PlannerKind, PotentialPlanner,
    };
    let start = parse_pose(&a.start)?;
    let goal = parse_pose(&a.goal)?;
    let (lc, _, _) = build_costmap(&a.map, &a.params, "global_costmap", Some(&a.start))?;
    let mut tree = serde_yaml::Value::Mapping(Default::default());
    for f in &a.params {
        let text = std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
        let doc =
            ferrobase::costmap::rosyaml::parse_ros_yaml(&text).map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?;
        ferrobase::costmap::params::merge_yaml(&mut tree, doc.value);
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
    let planner_tree = tree.get(ns).cloned().unwrap_or(serde_yaml::Value::Mapping(Default::default()));
    let (cfg, warnings) = PlannerConfig::from_params(
        &serde_yaml::Value::Mapping([(ns.into(), planner_tree)].into_iter().collect()),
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

/// Runs goals (given, or `n` random ones) on a world, on the true pose or on AMCL; returns the
/// summary, the per-goal rows and the simulation as it ended.
#[allow(clippy::too_many_arguments)]
fn run_goals(
    world: &Path,
    n: usize,
    given: &[Pose2],
    seed: u64,
    params: &[PathBuf],
    timeout: f64,
    progress: bool,
    record: bool,
    amcl: bool,
) -> Result<(serde_json::Value, Vec<ferrobase::sim::GoalReport>, ferrobase::sim::NavSim)> {
    use ferrobase::sim::{goal_rng, NavSim, World};
    let w = World::load(world)?;
    let mut tree = serde_yaml::Value::Mapping(Default::default());
    for f in params {
        let text = std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
        let doc =
            ferrobase::costmap::rosyaml::parse_ros_yaml(&text).map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?;
        ferrobase::costmap::params::merge_yaml(&mut tree, doc.value);
    }
    let mut ns = NavSim::new(w, seed, &tree)?;
    if amcl {
        let given = tree.get("amcl").cloned().unwrap_or(serde_yaml::Value::Null);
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
        reports.push(r);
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
    Ok((summary, reports, ns))
}

fn sim(a: &SimArgs) -> Result<()> {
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
        let mut out = String::new();
        for r in rec {
            out.push_str(&serde_json::to_string(r)?);
            out.push('\n');
        }
        std::fs::write(path, out).with_context(|| format!("writing {}", path.display()))?;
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

/// `bench sim`: each world's goals on the simulator's pose, then the same goals with AMCL.
fn bench_sim(goals: usize, seed: u64, json: bool) -> Result<()> {
    let mut rows = Vec::new();
    let mut human = String::new();
    for w in ["maps/office.world.yaml", "maps/lab.world.yaml"] {
        for amcl in [false, true] {
            let (summary, _, _) = run_goals(Path::new(w), goals, &[], seed, &[], 180.0, false, false, amcl)?;
            let f = |k: &str| summary[k].as_f64().unwrap_or(0.0);
            human.push_str(&format!(
                "{w} ({}): success {:.1} %, collisions {} (static {}, robot driving into a person {}), SPL {:.3}, \
                 recoveries/goal {:.2}, escapes {}, stuck episodes {}, failed after 0 m {}, {:.0}x real time\n",
                if amcl { "amcl" } else { "truth" },
                f("success_rate") * 100.0,
                summary["collisions"],
                summary["static_collisions"],
                summary["robot_into_people_collisions"],
                f("spl"),
                f("recoveries_per_goal"),
                summary["escapes"],
                summary["stuck_episodes"],
                summary["failed_after_0_m"],
                f("sim_speedup")
            ));
            eprint!("{}", human.lines().last().map(|l| format!("{l}\n")).unwrap_or_default());
            rows.push(json!({"world": w, "localization": if amcl { "amcl" } else { "truth" }, "summary": summary}));
        }
    }
    emit(json, json!({ "worlds": rows }), human.trim_end().to_string());
    Ok(())
}

fn parse_list(s: &str) -> Result<Vec<f64>> {
    s.split(',').map(|t| t.trim().parse::<f64>().with_context(|| format!("{t:?} in {s:?} is not a number"))).collect()
}

fn kinematics(a: &KinematicsArgs) -> Result<()> {
    use ferrobase::geometry::Twist2;
    use ferrobase::kinematics::{DiffDrive, Kinematics, Omni, WheelLimits};
    let k: Box<dyn Kinematics> = match a.base.as_str() {
        "omni3" => Box::new(Omni::three_wheel(a.alpha.to_radians(), a.wheel_distance, a.wheel_radius)?),
        "diff" => Box::new(DiffDrive::new(a.track, a.wheel_radius)?),
        other => bail!("--base {other:?}: expected omni3 or diff"),
    };
    if !(a.max_wheel_speed.is_finite() && a.max_wheel_speed > 0.0) {
        bail!("--max-wheel-speed must be > 0");
    }
    let limits = WheelLimits { max_speed: a.max_wheel_speed, max_accel: f64::INFINITY };
    match (&a.ik, &a.fk) {
        (Some(ik), None) => {
            let v = parse_list(ik)?;
            let [vx, vy, w] = v[..] else { bail!("--ik wants vx,vy,w") };
            let requested = Twist2::new(vx, vy, w);
            let s = limits.apply(&*k, requested, Twist2::ZERO, 0.0);
            let wheels = k.inverse(s.twist);
            let rad: Vec<f64> = wheels.iter().map(|r| r / a.wheel_radius).collect();
            let human = format!(
                "wheels {wheels:.4?} m/s ({rad:.3?} rad/s){}",
                if s.saturated {
                    format!(
                        "; saturated: twist scaled by {:.4} to ({:.4}, {:.4}, {:.4})",
                        s.scale, s.twist.vx, s.twist.vy, s.twist.wz
                    )
                } else {
                    String::new()
                }
            );
            emit(
                a.json,
                json!({"wheels": wheels, "wheels_rad_s": rad, "saturated": s.saturated, "twist": [s.twist.vx, s.twist.vy, s.twist.wz], "scale": s.scale}),
                human,
            );
        }
        (None, Some(fk)) => {
            let wheels = parse_list(fk)?;
            let t = k.forward(&wheels)?;
            let saturated = wheels.iter().any(|v| v.abs() > a.max_wheel_speed);
            emit(
                a.json,
                json!({"twist": [t.vx, t.vy, t.wz], "saturated": saturated}),
                format!(
                    "twist vx {:.4} m/s, vy {:.4} m/s, w {:.4} rad/s{}",
                    t.vx,
                    t.vy,
                    t.wz,
                    if saturated { " (a wheel is beyond --max-wheel-speed)" } else { "" }
                ),
            );
        }
        _ => bail!("give exactly one of --ik vx,vy,w or --fk v1,v2,v3"),
    }
    Ok(())
}

fn main() -> Result<()> {
    // The ROS nodes (`ferrobase move_base|amcl|map_server [ROS args]`, `ferrobase map save`): ROS
    // arguments (`__name:=`, `_param:=`, remaps) are not clap options, so they take the raw arguments.
    #[cfg(feature = "ros1")]
    {
        let args: Vec<String> = std::env::args().collect();
        match (args.get(1).map(String::as_str), args.get(2).map(String::as_str)) {
            (Some("move_base"), _) => return Ok(ferrobase::ros::move_base::run(&args[2..])?),
            (Some("amcl"), _) => return Ok(ferrobase::ros::amcl_node::run(&args[2..])?),
            (Some("map_server"), _) => return Ok(ferrobase::ros::map_server::run(&args[2..])?),
            (Some("map"), Some("save")) => return Ok(ferrobase::ros::map_server::save(&args[3..])?),
            _ => {}
        }
    }
    let cli = Cli::parse();
    match cli.command {
        Command::Map { command: MapCommand::Show { map, dump_occupancy, png, json } } => {
            map_show(&map, dump_occupancy.as_deref(), png.as_deref(), json)
        }
        Command::Costmap(a) => costmap(&a),
        Command::Mack { command } => cli_mack::run(command),
        Command::Camera { command } => cli_camera::run(command),
        Command::Fetch(a) => cli_fetch::fetch(&a),
        Command::Bench { command: BenchCommand::Fetch(a) } => cli_fetch::bench_fetch(&a),
        Command::Plan(a) => plan(&a),
        Command::Kinematics(a) => kinematics(&a),
        Command::Sim(a) => sim(&a),
        Command::Demo { seed, png, json } => {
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
                json,
            };
            sim(&a)?;
            // Then a fetch in the same world (its own simulator run).
            let f = cli_fetch::FetchArgs {
                command: "find an apple in the kitchen".into(),
                world: PathBuf::from("maps/office.world.yaml"),
                density: "3.5-4.5".into(),
                no_optimize: false,
                seed,
                order: "euclidean".into(),
                looks: 6,
                knowledge: None,
                time_limit: 900.0,
                start: None,
                png: Some(PathBuf::from("demo-fetch.png")),
                json,
            };
            cli_fetch::fetch(&f)
        }
        Command::Bench { command: BenchCommand::Mack { image, reps, json } } => {
            let enc = ferrobase::fetch::mack::CnnEncoder::load(
                &ferrobase::vision::default_weights(),
                ferrobase::fetch::mack::CnnEncoder::DEFAULT_LONG_SIDE,
            )
            .context("loading the EfficientNet-Lite0 weights (run scripts/setup.sh)")?;
            let path = image.unwrap_or_else(|| ferrobase::vision::photos_dir().join("coffee.png"));
            let img = ferrobase::fetch::knowledge::open_rgb(&path)?;
            let r = ferrobase::bench::bench_mack(&enc, &img, reps.max(1))?;
            if json {
                println!("{}", serde_json::to_string(&r)?);
            } else {
                println!(
                    "backbone (EfficientNet-Lite0, {}x{} input): {:.1} ms/image; at 224x224: {:.1} ms",
                    r.input.0, r.input.1, r.backbone_ms, r.backbone_224_ms
                );
                println!(
                    "pooling + matching, 100 regions x 100 words x 1280: {:.3} ms vs direct baseline {:.3} ms ({:.1}x; max |diff| {:.1e})",
                    r.matching_ms, r.matching_baseline_ms, r.matching_ratio, r.matching_max_diff
                );
                println!(
                    "crop-then-match (6 views, {} proposals each, NMS): {:.0} ms = {:.2}x one full-image match",
                    r.proposals_per_view, r.crop_then_match_ms, r.crop_then_match_vs_single
                );
            }
            Ok(())
        }
        Command::Bench { command: BenchCommand::Amcl { goals, trials, reps, json } } => {
            let r = ferrobase::bench::bench_amcl(goals, trials, reps)?;
            let mut human = format!(
                "tracking: mean {:.3} m, max {:.3} m, mean yaw {:.4} rad; global localisation {:.0} % in {:.1} s mean",
                r.mean_xy_error_m,
                r.max_xy_error_m,
                r.mean_yaw_error_rad,
                r.global_success_rate * 100.0,
                r.global_time_s
            );
            for (n, ms, base) in &r.update_ms {
                human.push_str(&format!(
                    "\nupdate {n} particles: {ms:.2} ms (per-beam baseline {base:.2} ms, {:.1}x)",
                    base / ms
                ));
            }
            for (size, ms, base) in &r.field_build_ms {
                human.push_str(&format!(
                    "\nlikelihood field {size}: {ms:.0} ms (previous build {base:.0} ms, {:.1}x)",
                    base / ms
                ));
            }
            let update: Vec<_> = r
                .update_ms
                .iter()
                .map(|(n, ms, b)| json!({"particles": n, "update_ms": ms, "baseline_ms": b}))
                .collect();
            let fields: Vec<_> = r
                .field_build_ms
                .iter()
                .map(|(s, ms, b)| json!({"size": s, "field_build_ms": ms, "baseline_ms": b}))
                .collect();
            let v = json!({
                "mean_xy_error_m": r.mean_xy_error_m, "max_xy_error_m": r.max_xy_error_m, "mean_yaw_error_rad": r.mean_yaw_error_rad,
                "global_success_rate": r.global_success_rate, "global_time_s": r.global_time_s,
                "update_ms": update, "field_build_ms": fields,
            });
            emit(json, v, human);
            Ok(())
        }
        Command::Bench { command: BenchCommand::Sim { goals, quick, seed, json } } => {
            bench_sim(if quick { 10 } else { goals }, seed, json)
        }
        Command::Bench { command: BenchCommand::Control { reps, json } } => {
            let rows = ferrobase::bench::bench_control(reps)?;
            let mut human = String::from("controller  samples/horizon  median_ms  baseline_ms  ratio");
            for r in &rows {
                human.push_str(&format!(
                    "\n{:<10} {:>16} {:>10.3} {:>12.3} {:>6.1}x",
                    r.controller,
                    r.samples.or(r.horizon).unwrap_or(0),
                    r.median_ms,
                    r.baseline_ms,
                    r.ratio
                ));
            }
            emit(json, serde_json::json!({ "rows": rows }), human);
            Ok(())
        }
        Command::Bench { command: BenchCommand::Plan { size, reps, planner, json } } => {
            let sizes = if size.is_empty() { vec![400, 1000, 2000] } else { size };
            if sizes.iter().any(|&n| n < 20) {
                bail!("--size must be at least 20");
            }
            let rows = ferrobase::bench::bench_plan(&sizes, reps, &planner)?;
            let mut human = String::from(
                "size  planner                        ferrobase_ms  baseline_ms  ratio   cost/baseline_cost  expanded  must_expand  per_side  cpu_ns/cell",
            );
            for r in &rows {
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
            emit(json, serde_json::json!({ "rows": rows }), human);
            Ok(())
        }
        Command::Bench { command: BenchCommand::Costmap { size, reps, json } } => {
            if size < 50 {
                bail!("--size must be at least 50");
            }
            let r = ferrobase::bench::bench_costmap(size, reps)?;
            let human = format!(
                "costmap {n}x{n}: full update ferrobase {:.2} ms, costmap_2d wavefront baseline {:.2} ms, ratio {:.1}x \
                 (one thread: {:.2} ms, {:.1}x); \
                 {} differing cells ({} lower in ferrobase, max difference {}); map load {:.2} ms vs map_server-style {:.2} ms, ratio {:.1}x",
                r.ferrobase_ms,
                r.baseline_ms,
                r.ratio,
                r.ferrobase_single_thread_ms,
                r.single_thread_ratio,
                r.differing_cells,
                r.ferrobase_lower_cells,
                r.max_cost_difference,
                r.load_ms,
                r.load_baseline_ms,
                r.load_ratio,
                n = r.size
            );
            emit(json, serde_json::to_value(&r)?, human);
            Ok(())
        }
        #[cfg(feature = "ros1")]
        Command::Bench { command: BenchCommand::Ros { quick, json } } => {
            let cfg = if quick {
                ferrobase::bench::RosBenchConfig::quick()
            } else {
                ferrobase::bench::RosBenchConfig::full()
            };
            let r = ferrobase::bench::bench_ros(&cfg, &mut |m| eprintln!("bench ros: {m}"))?;
            emit(json, serde_json::to_value(&r)?, r.table());
            Ok(())
        }
    }
}
