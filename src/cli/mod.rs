//! The `ferrobase` command line: one file per subcommand. The ROS 1 nodes (`move_base`, `amcl`, `people_tracker`,
//! `map_server`, `map save`) take ROS's own arguments (`__name:=`, `_param:=`, remappings) after
//! their name, untouched by clap.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use ferrobase::geometry::Pose2;
use std::path::PathBuf;

mod bench;
mod camera;
mod costmap;
mod fetch;
mod kinematics;
mod learn;
mod mack;
mod map;
mod plan;
#[cfg(feature = "ros1")]
mod ros;
mod sim;
mod slam;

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
        command: map::MapCommand,
    },
    /// Build a costmap from a map and costmap_2d parameters.
    Costmap(costmap::CostmapArgs),
    /// Plan a path on a map's costmap with navfn, global_planner or A* semantics.
    Plan(plan::PlanArgs),
    /// Navigate the embedded simulator: goals on a world, with metrics, a picture and a log.
    Sim(sim::SimArgs),
    /// Map a simulated world with drifting odometry (goals or frontier exploration): map YAML + PGM,
    /// a picture over the true walls, a log.
    Slam(slam::SlamArgs),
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
    Fetch(fetch::FetchArgs),
    /// Body twist <-> wheel speeds of a base, with saturation against wheel limits.
    Kinematics(kinematics::KinematicsArgs),
    /// MACK cross-modal retrieval: build knowledge, query a photo, evaluate.
    Mack {
        #[command(subcommand)]
        command: mack::MackCommand,
    },
    /// Learned traversability: collect self-supervised samples in the simulator, train, evaluate.
    Learn {
        #[command(subcommand)]
        command: learn::LearnCommand,
    },
    /// The simulator's RGB-D camera: capture frames of a world.
    Camera {
        #[command(subcommand)]
        command: camera::CameraCommand,
    },
    /// Benchmarks against in-repo baselines, measured in the same run.
    Bench {
        #[command(subcommand)]
        command: bench::BenchCommand,
    },
    /// The move_base node (ROS 1), as `rosrun move_base move_base` would start it.
    #[cfg(feature = "ros1")]
    #[command(name = "move_base")]
    MoveBase(ros::NodeArgs),
    /// The amcl node (ROS 1).
    #[cfg(feature = "ros1")]
    Amcl(ros::NodeArgs),
    /// The slam_gmapping node (ROS 1): laser SLAM publishing `map` and map → odom.
    #[cfg(feature = "ros1")]
    #[command(name = "slam_gmapping")]
    SlamGmapping(ros::NodeArgs),
    /// The map_server node (ROS 1): `ferrobase map_server map.yaml [ROS arguments]`.
    #[cfg(feature = "ros1")]
    #[command(name = "map_server")]
    MapServer(ros::NodeArgs),
    /// The people tracker node (ROS 1): people from `scan`, published on `people` (PoseArray) and
    /// `people_markers` (MarkerArray).
    #[cfg(feature = "ros1")]
    #[command(name = "people_tracker")]
    PeopleTracker(ros::NodeArgs),
}

/// Parses the command line and runs the subcommand.
pub fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Map { command } => map::run(command),
        Command::Costmap(a) => costmap::run(&a),
        Command::Plan(a) => plan::run(&a),
        Command::Sim(a) => sim::sim(&a),
        Command::Slam(a) => slam::run(&a),
        Command::Demo { seed, png, json } => sim::demo(seed, png, json),
        Command::Fetch(a) => fetch::fetch(&a),
        Command::Kinematics(a) => kinematics::run(&a),
        Command::Mack { command } => mack::run(command),
        Command::Learn { command } => learn::run(command),
        Command::Camera { command } => camera::run(command),
        Command::Bench { command } => bench::run(command),
        #[cfg(feature = "ros1")]
        Command::MoveBase(a) => Ok(ferrobase::ros::move_base::run(&a.args)?),
        #[cfg(feature = "ros1")]
        Command::Amcl(a) => Ok(ferrobase::ros::amcl::run(&a.args)?),
        #[cfg(feature = "ros1")]
        Command::SlamGmapping(a) => Ok(ferrobase::ros::slam_node::run(&a.args)?),
        #[cfg(feature = "ros1")]
        Command::MapServer(a) => Ok(ferrobase::ros::map_server::run(&a.args)?),
        #[cfg(feature = "ros1")]
        Command::PeopleTracker(a) => Ok(ferrobase::ros::people_tracker::run(&a.args)?),
    }
}

pub(crate) fn parse_pose(s: &str) -> Result<Pose2> {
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

pub(crate) fn emit(json: bool, value: serde_json::Value, human: String) {
    if json {
        eprintln!("{human}");
        println!("{value}");
    } else {
        println!("{human}");
    }
}

/// Writes `records` to `path` as JSON lines (one object per line), the `--record` format.
pub(crate) fn write_json_lines<T: serde::Serialize>(path: &std::path::Path, records: &[T]) -> Result<()> {
    let mut out = String::new();
    for r in records {
        out.push_str(&serde_json::to_string(r)?);
        out.push('\n');
    }
    std::fs::write(path, out).with_context(|| format!("writing {}", path.display()))
}
