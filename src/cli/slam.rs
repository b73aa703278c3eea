//! `ferrobase slam`: map a simulated world with drifting odometry — to given goals or by frontier
//! exploration — and write the map (YAML + PGM), a picture of it over the true walls and a log.

use super::emit;
use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use ferrobase::geometry::Pose2;
use ferrobase::mapping::{LogOddsModel, Mode, SlamConfig};
use ferrobase::sim::{goal_rng, SlamSim, World};
use serde_json::json;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum ModeArg {
    /// The SLAM: local-map matching, pose graph, loop closure.
    Graph,
    /// Baseline: each keyframe matched to the previous one, no graph.
    ScanToScan,
    /// Baseline: keyframes at the odometry's poses.
    Odometry,
}

impl From<ModeArg> for Mode {
    fn from(m: ModeArg) -> Self {
        match m {
            ModeArg::Graph => Mode::Graph,
            ModeArg::ScanToScan => Mode::ScanToScan,
            ModeArg::Odometry => Mode::Odometry,
        }
    }
}

#[derive(Args)]
pub(crate) struct SlamArgs {
    /// The world file.
    #[arg(long)]
    world: PathBuf,
    /// Drive to this many random reachable goals.
    #[arg(long, conflicts_with = "explore")]
    goals: Option<usize>,
    /// Explore: drive to the nearest frontier of the map being made until none is left.
    #[arg(long)]
    explore: bool,
    /// At most this many frontier goals when exploring.
    #[arg(long, default_value_t = 40)]
    max_goals: usize,
    /// Random seed (noise, people, goals).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Odometry noise as a multiple of the world's.
    #[arg(long, default_value_t = 1.0)]
    noise_scale: f64,
    /// Which mapper.
    #[arg(long, value_enum, default_value = "graph")]
    mode: ModeArg,
    /// Where to write the map: <out>.yaml and <out>.pgm.
    #[arg(long, default_value = "slam-map")]
    out: PathBuf,
    /// Write a picture of the map over the true walls.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Write every keyframe as JSON lines.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Give up on a goal after this many simulated seconds.
    #[arg(long, default_value_t = 120.0)]
    timeout: f64,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

pub(crate) fn run(a: &SlamArgs) -> Result<()> {
    if a.goals.is_none() && !a.explore {
        bail!("give --goals N or --explore");
    }
    let world = World::load(&a.world)?;
    let mut s = SlamSim::new(world, a.seed, a.noise_scale, None, &[a.mode.into()], &SlamConfig::default())?;
    if a.record.is_some() {
        s.record = Some(Vec::new());
    }
    let mut rng = goal_rng(a.seed);
    let mut tried: Vec<Pose2> = Vec::new();
    let total = if a.explore { a.max_goals } else { a.goals.unwrap_or(0) };
    for k in 0..total {
        let goal = if a.explore {
            match s.frontier_goal(0, &tried) {
                Some(g) => g,
                None => {
                    eprintln!("no frontier left after {k} goals");
                    break;
                }
            }
        } else {
            match s.ns.random_goal(&mut rng) {
                Some(g) => g,
                None => bail!("no reachable goal found on {}", a.world.display()),
            }
        };
        tried.push(goal);
        let r = s.run_goal(goal, a.timeout);
        let slam = &s.listeners[0].slam;
        eprintln!(
            "goal {}/{total} ({:.2}, {:.2}): {} after {:.1} s; {} keyframes, {} loops closed",
            k + 1,
            goal.x,
            goal.y,
            if r.success { "reached".to_string() } else { format!("failed: {}", r.reason) },
            r.time_s,
            slam.keyframes().len(),
            slam.loop_closures().len()
        );
    }
    let m = s.metrics(0, 0.0);
    let slam = &s.listeners[0].slam;
    let map = slam.map(LogOddsModel::default());
    let (pgm, yaml) = ferrobase::map::save_map(&map, &a.out, Default::default())?;
    if let Some(p) = &a.png {
        write_picture(&s, p)?;
    }
    if let (Some(path), Some(rec)) = (&a.record, &s.record) {
        super::write_json_lines(path, rec)?;
    }
    let human = format!(
        "{} keyframes, {} loops closed ({} false, {} refused); ATE RMSE {:.3} m; known cells agree {:.1} %, walls within a cell of the truth {:.1} %; {:.0}x real time; map {} and {}",
        m.keyframes,
        m.loops,
        m.false_loops,
        m.loops_rejected,
        m.ate_rmse_m,
        m.known_agreement * 100.0,
        m.walls_near_truth * 100.0,
        m.real_time_factor,
        yaml.display(),
        pgm.display()
    );
    emit(a.json, json!({"metrics": m, "map": yaml, "image": pgm}), human);
    Ok(())
}

fn write_picture(s: &SlamSim, path: &Path) -> Result<()> {
    let slam = &s.listeners[0].slam;
    let map = slam.map(LogOddsModel::default());
    let (est, tru): (Vec<Pose2>, Vec<Pose2>) = slam
        .keyframes()
        .iter()
        .zip(slam.poses())
        .filter_map(|(k, p)| {
            let i = s.truth_poses.partition_point(|(t, _)| *t < k.stamp);
            s.truth_poses.get(i).map(|(_, t)| (*p, *t))
        })
        .unzip();
    let align = ferrobase::sim::align(&est, &tru);
    let img = ferrobase::sim::render_slam(&map, &s.ns.sim.truth, align, &s.driven, slam.poses());
    image::RgbImage::from_raw(map.info.width, map.info.height, img)
        .context("image size")?
        .save_with_format(path, image::ImageFormat::Png)
        .with_context(|| format!("writing {}", path.display()))
}

/// `bench slam`'s end-to-end part: on each world, `goals` seeded goals with AMCL on the world's
/// map, then the same goals with AMCL on each row's SLAM map (saved to `dir` as map_saver writes
/// it and loaded as map_server reads it), the world the truth in both. One JSON row and one table
/// line per run.
pub(crate) fn navigate_slam_maps(
    rows: &[ferrobase::bench::SlamBenchRow],
    goals: usize,
    seed: u64,
    dir: &Path,
) -> Result<(serde_json::Value, String)> {
    let mut worlds: Vec<&Path> = Vec::new();
    for r in rows {
        if !worlds.contains(&r.world_path.as_path()) {
            worlds.push(&r.world_path);
        }
    }
    let mut out = Vec::new();
    let mut table = String::from("world   map (AMCL on it)  goals  success %    SPL  collisions  recoveries/goal");
    let mut line = |world: &str, map: String, s: &serde_json::Value, out: &mut Vec<serde_json::Value>| {
        table.push_str(&format!(
            "\n{:<7} {:<17} {:>5} {:>10.0} {:>6.3} {:>11} {:>16.2}",
            world,
            map,
            s["goals"].as_u64().unwrap_or(0),
            s["success_rate"].as_f64().unwrap_or(0.0) * 100.0,
            s["spl"].as_f64().unwrap_or(0.0),
            s["collisions"].as_u64().unwrap_or(0),
            s["recoveries_per_goal"].as_f64().unwrap_or(0.0)
        ));
        out.push(json!({"world": world, "map": map, "summary": s}));
    };
    for world in worlds {
        let name = rows.iter().find(|r| r.world_path == world).map(|r| r.world.clone()).unwrap_or_default();
        let (truth, reports, _) =
            super::sim::run_goals(world, goals, &[], seed, &[], 180.0, false, false, true, None, None)?;
        let given: Vec<Pose2> = reports.iter().map(|r| Pose2::new(r.goal[0], r.goal[1], r.goal[2])).collect();
        line(&name, "true map".into(), &truth, &mut out);
        for row in rows.iter().filter(|r| r.world_path == world) {
            let base = dir.join(format!("{}-slam-{}x", row.world, row.noise_scale));
            let (_, yaml) = ferrobase::map::save_map(&row.slam_map, &base, Default::default())?;
            let (s, _, _) =
                super::sim::run_goals(world, 0, &given, seed, &[], 180.0, false, false, true, None, Some(&yaml))?;
            line(&name, format!("SLAM {}x noise", row.noise_scale), &s, &mut out);
        }
    }
    Ok((serde_json::Value::Array(out), table))
}
