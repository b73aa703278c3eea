//! `ferrobase bench …`: each benchmark against its in-repo baseline, measured in the same run.

use super::emit;
use super::sim::run_goals;
use anyhow::{bail, Context, Result};
use clap::Subcommand;
use serde_json::json;
use std::path::{Path, PathBuf};

#[derive(Subcommand)]
pub(crate) enum BenchCommand {
    /// Object fetch: SR, APL, SPL per key-point density, with and without optimisation (Table 5),
    /// and per object (Table 7).
    Fetch(super::fetch::BenchFetchArgs),
    /// MACK: backbone per image, pooling + matching of 100 regions × 100 words, crop-then-match;
    /// then proposals per frame, recall of the true box and time per frame of each proposer on
    /// rendered RGB-D frames of `--world`.
    Mack {
        /// The photo (default: the shipped coffee.png).
        #[arg(long)]
        image: Option<PathBuf>,
        /// Repetitions (the median is reported).
        #[arg(long, default_value_t = 5)]
        reps: usize,
        /// World whose objects are viewed for the RGB-D part.
        #[arg(long, default_value = "maps/office.world.yaml")]
        world: PathBuf,
        /// Skip the RGB-D part.
        #[arg(long)]
        no_rgbd: bool,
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
    /// SLAM on each shipped world, shipped and twice the odometry noise, against odometry-only and
    /// scan-to-scan baselines listening to the same scans: ATE, map agreement, walls, loops, speed.
    Slam {
        /// Goals per world.
        #[arg(long, default_value_t = 8)]
        goals: usize,
        /// Random seed.
        #[arg(long, default_value_t = 7)]
        seed: u64,
        /// World files (default: the office and the lab).
        #[arg(long)]
        world: Vec<PathBuf>,
        /// Odometry noise scales (default: 1 and 2).
        #[arg(long, value_delimiter = ',')]
        noise: Vec<f64>,
        /// Keep every return (no moving-object filter): the mapper as before it.
        #[arg(long)]
        no_dynamic_filter: bool,
        /// Then this many seeded goals per world with AMCL on the true map and on each SLAM map
        /// (0: skip).
        #[arg(long, default_value_t = 8)]
        nav_goals: usize,
        /// Where the SLAM maps are written (default: a temporary directory).
        #[arg(long)]
        map_dir: Option<PathBuf>,
        /// Then the SLAM alone on the first world for this many simulated seconds: memory (RSS and the
        /// mapper's) per simulated hour, keyframe and optimisation time by graph size (0: skip).
        #[arg(long, default_value_t = 3600.0)]
        long_s: f64,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Navigation among people: today's stack and the stack with the people tracker and layer,
    /// side by side on the same seeded goals (contacts per 100 m, success, SPL, gaps to people,
    /// waiting); the tracker's MOTA / RMSE against the simulator's people and its time per scan
    /// against a brute-force baseline on the same scans.
    People {
        /// Goals per world.
        #[arg(long, default_value_t = 200)]
        goals: usize,
        /// Worlds (repeatable; default the office and the busy office).
        #[arg(long)]
        world: Vec<PathBuf>,
        /// Random seed.
        #[arg(long, default_value_t = 7)]
        seed: u64,
        /// Repetitions of the timing (the median is reported).
        #[arg(long, default_value_t = 5)]
        reps: usize,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Learned traversability: the laser-only stack and the stack with the learned layer on the
    /// same seeded episodes — hazard episodes (the laser-only plan passes a hazard) and random
    /// goals on the held-out hazard world, random goals on today's worlds (no regression) — and
    /// the layer's cost per costmap cycle against the costmap without it.
    Learned {
        /// The held-out hazard world.
        #[arg(long, default_value = "maps/heldout_office_hazards.world.yaml")]
        world: PathBuf,
        /// Random goals on the held-out world.
        #[arg(long, default_value_t = 200)]
        goals: usize,
        /// Hazard episodes on the held-out world.
        #[arg(long, default_value_t = 50)]
        hazard_goals: usize,
        /// Random goals on each of the office and lab worlds.
        #[arg(long, default_value_t = 50)]
        regression_goals: usize,
        /// The model.
        #[arg(long, default_value = super::learn::DEFAULT_MODEL)]
        model: PathBuf,
        /// Seed.
        #[arg(long, default_value_t = 11)]
        seed: u64,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// The simulated RGB-D camera's render time (colour + depth) on a hazard world at the world's
    /// camera spec and at 320×240 colour / 160×120 depth, each against the same world with its
    /// hazards and floors removed (the baseline), in the same run: medians and ratios.
    Camera {
        /// The world (default: the office with hazards).
        #[arg(long, default_value = "maps/office_hazards.world.yaml")]
        world: PathBuf,
        /// Repetitions per pose (the median over poses and repetitions is reported).
        #[arg(long, default_value_t = 3)]
        reps: usize,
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
    /// Goals of seven kinds through `ferrobase move_base`'s action interface against the rospy
    /// robot: one result per goal, zero after each, RSS slope, threads, fds, cmd_vel period.
    /// Starts its own /usr/bin/rosmaster on a free port.
    #[cfg(feature = "ros1")]
    Soak {
        /// Goals to send.
        #[arg(long, default_value_t = 1000)]
        goals: usize,
        /// Seeds the order of goal kinds and the reachable goals.
        #[arg(long, default_value_t = 27)]
        seed: u64,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
}

/// Runs one benchmark.
pub(crate) fn run(command: BenchCommand) -> Result<()> {
    match command {
        BenchCommand::Fetch(a) => super::fetch::bench_fetch(&a),
        BenchCommand::Mack { image, reps, world, no_rgbd, json } => {
            let enc = ferrobase::mack::CnnEncoder::load(
                &ferrobase::vision::default_weights(),
                ferrobase::mack::CnnEncoder::DEFAULT_LONG_SIDE,
            )
            .context("loading the EfficientNet-Lite0 weights (run scripts/setup.sh)")?;
            let path = image.unwrap_or_else(|| ferrobase::vision::photos_dir().join("coffee.png"));
            let img = ferrobase::mack::open_rgb(&path)?;
            let r = ferrobase::bench::bench_mack(&enc, &img, reps.max(1))?;
            if no_rgbd {
                emit(json, serde_json::to_value(&r)?, r.table());
                return Ok(());
            }
            let crop = super::mack::crop_encoder()?;
            let w = ferrobase::sim::World::load(&world)?;
            let p = ferrobase::bench::bench_rgbd_proposals(w, &enc, &crop, &Default::default())?;
            let v = json!({"photo": r, "rgbd": p});
            emit(json, v, format!("{}\n{}", r.table(), p.table()));
            Ok(())
        }
        BenchCommand::Amcl { goals, trials, reps, json } => {
            let r = ferrobase::bench::bench_amcl(goals, trials, reps)?;
            let human = r.table();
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
        BenchCommand::Sim { goals, quick, seed, json } => bench_sim(if quick { 10 } else { goals }, seed, json),
        BenchCommand::Slam { goals, seed, world, noise, no_dynamic_filter, nav_goals, map_dir, long_s, json } => {
            let world = if world.is_empty() {
                vec![PathBuf::from("maps/office.world.yaml"), PathBuf::from("maps/lab.world.yaml")]
            } else {
                world
            };
            let worlds: Vec<&Path> = world.iter().map(PathBuf::as_path).collect();
            let noise = if noise.is_empty() { vec![1.0, 2.0] } else { noise };
            let mut cfg = ferrobase::mapping::SlamConfig::default();
            if no_dynamic_filter {
                cfg.dynamic_filter = None;
            }
            let rows = ferrobase::bench::bench_slam(&worlds, &noise, goals, seed, &cfg, !json)?;
            let mut human = ferrobase::bench::slam_table(&rows);
            let mut v = serde_json::json!({ "rows": rows });
            if nav_goals > 0 {
                let tmp = tempfile::tempdir()?;
                let dir = map_dir.as_deref().unwrap_or(tmp.path());
                std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
                let (nav, table) = super::slam::navigate_slam_maps(&rows, nav_goals, seed, dir)?;
                human.push_str("\n\n");
                human.push_str(&table);
                v["navigation"] = nav;
            }
            if let (true, Some(first)) = (long_s > 0.0, worlds.first()) {
                let r = ferrobase::bench::bench_slam_long(first, seed, long_s, &cfg, 500)?;
                human.push_str("\n\n");
                human.push_str(&r.table());
                v["long_run"] = serde_json::to_value(&r)?;
            }
            emit(json, v, human);
            Ok(())
        }
        BenchCommand::People { goals, world, seed, reps, json } => {
            let worlds = if world.is_empty() {
                vec![PathBuf::from("maps/office.world.yaml"), PathBuf::from("maps/office_busy.world.yaml")]
            } else {
                world
            };
            let paths: Vec<&Path> = worlds.iter().map(PathBuf::as_path).collect();
            let r = ferrobase::bench::bench_people(&paths, goals, seed, reps, !json)?;
            emit(json, serde_json::to_value(&r)?, ferrobase::bench::people_table(&r));
            Ok(())
        }
        BenchCommand::Learned { world, goals, hazard_goals, regression_goals, model, seed, json } => {
            let (m, net) = super::learn::load_model(&model)?;
            let perception = ferrobase::bench::LearnedPerception {
                model: std::sync::Arc::new(m),
                net: net.map(std::sync::Arc::new),
                layer: ferrobase::costmap::config::LearnedLayerConfig {
                    model: model.display().to_string(),
                    ..Default::default()
                },
            };
            let cfg = ferrobase::bench::LearnedBenchConfig {
                heldout: world,
                regression: vec![PathBuf::from("maps/office.world.yaml"), PathBuf::from("maps/lab.world.yaml")],
                goals,
                hazard_goals,
                regression_goals,
                seed,
                timeout: 120.0,
            };
            let r = ferrobase::bench::bench_learned(&cfg, &perception, !json)?;
            emit(json, serde_json::to_value(&r)?, ferrobase::bench::learned_table(&r));
            Ok(())
        }
        BenchCommand::Camera { world, reps, json } => super::camera::bench_camera(&world, reps, json),
        BenchCommand::Control { reps, json } => {
            let rows = ferrobase::bench::bench_control(reps)?;
            let human = ferrobase::bench::control_table(&rows);
            emit(json, serde_json::json!({ "rows": rows }), human);
            Ok(())
        }
        BenchCommand::Plan { size, reps, planner, json } => {
            let sizes = if size.is_empty() { vec![400, 1000, 2000] } else { size };
            if sizes.iter().any(|&n| n < 20) {
                bail!("--size must be at least 20");
            }
            let rows = ferrobase::bench::bench_plan(&sizes, reps, &planner)?;
            let human = ferrobase::bench::plan_table(&rows);
            emit(json, serde_json::json!({ "rows": rows }), human);
            Ok(())
        }
        BenchCommand::Costmap { size, reps, json } => {
            if size < 50 {
                bail!("--size must be at least 50");
            }
            let r = ferrobase::bench::bench_costmap(size, reps)?;
            emit(json, serde_json::to_value(&r)?, r.table());
            Ok(())
        }
        #[cfg(feature = "ros1")]
        BenchCommand::Ros { quick, json } => {
            let cfg = if quick {
                ferrobase::bench::RosBenchConfig::quick()
            } else {
                ferrobase::bench::RosBenchConfig::full()
            };
            let r = ferrobase::bench::bench_ros(&cfg, &mut |m| eprintln!("bench ros: {m}"))?;
            emit(json, serde_json::to_value(&r)?, r.table());
            Ok(())
        }
        #[cfg(feature = "ros1")]
        BenchCommand::Soak { goals, seed, json } => {
            let cfg = ferrobase::bench::SoakConfig { ferrobase: std::env::current_exe()?, goals, seed };
            let r = ferrobase::bench::bench_soak(&cfg, &mut |m| eprintln!("bench soak: {m}"))?;
            emit(json, serde_json::to_value(&r)?, r.table());
            Ok(())
        }
    }
}

/// `bench sim`: each world's goals on the simulator's pose, then the same goals with AMCL.
fn bench_sim(goals: usize, seed: u64, json: bool) -> Result<()> {
    let mut rows = Vec::new();
    let mut human = String::new();
    for w in ["maps/office.world.yaml", "maps/lab.world.yaml"] {
        for amcl in [false, true] {
            let (summary, _, _) =
                run_goals(Path::new(w), goals, &[], seed, &[], 180.0, false, false, amcl, None, None)?;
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
