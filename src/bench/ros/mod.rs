//! `ferrobase bench ros`: ferrobase's own ROS 1 transport against rospy, on this machine, through
//! a real master (the one at `ROS_MASTER_URI`, or a `/usr/bin/rosmaster --core` the bench starts
//! on a free port and stops at the end).
//!
//! Measured, each ferrobase path side by side with the rospy → rospy baseline of the same run:
//! - a 2000 × 2000 `nav_msgs/OccupancyGrid` (4 MB) published by a ferrobase node to a ferrobase
//!   subscriber node in the same process (its own [`Node`], real TCP after the master handshake)
//!   and to a rospy subscriber (a `/usr/bin/python3` child): latency (receive wall time at the
//!   subscriber's callback − `header.stamp` set just before publishing, so serialisation, the
//!   socket and deserialisation are all in it) p50 / p90 / max over messages at 2 Hz, and the
//!   throughput of a back-to-back burst;
//! - a 720-beam `sensor_msgs/LaserScan` at 40 Hz: delivered fraction, latency p50 / p90;
//! - `geometry_msgs/Twist` on a cmd_vel topic at 20 Hz from a loop like ferrobase's `move_base`
//!   control loop (publish, then sleep the rest of the period), inter-arrival periods at a
//!   ferrobase subscriber: mean, std, p99 |period − 50 ms|; the baseline is a `rospy.Rate` loop
//!   running at the same time into the same subscriber node (so both see the same load), and a
//!   bare sleep loop, also at the same time, shows the machine's own floor;
//! - for information, the serialisation and deserialisation time of the grid in Rust and genpy.
//!
//! Every ratio is ferrobase / rospy baseline: below 1 means ferrobase takes less time (latency,
//! jitter, serialisation); for throughput, above 1 means ferrobase moves more bytes per second.
//! The rospy side is `tests/ros/bench_sub.py` and `tests/ros/bench_pub.py`, embedded in the binary.//!
//! Rooms: `report` (the rows and the table), `stats` (messages, receipts, statistics, paced
//! loops), `peers` (the master and the rospy children), `run` (the phases).

mod peers;
mod report;
mod run;
mod stats;

pub use peers::RosMaster;
pub use report::*;
pub use run::bench_ros;
pub use stats::{bench_grid, bench_scan};

use super::median_ms;
use crate::ros::msgs::{geometry_msgs as gm, nav_msgs as nm, sensor_msgs as sm, Time};
use crate::ros::Publisher;
use crate::ros::RosMessage;
use crate::ros::{master_uri_from_env, MasterClient};
use crate::ros::{Node, NodeError, RosArgs};
use peers::*;
pub(super) use peers::{ChildEnv, PyChild};
use stats::*;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Debian's ROS 1 master, started when `ROS_MASTER_URI` names no reachable master.
pub const ROSMASTER: &str = "/usr/bin/rosmaster";
/// The Python that has rospy (not whichever `python3` is first on PATH).
pub const PYTHON: &str = "/usr/bin/python3";
/// Side of the benchmark's occupancy grid, cells.
pub const GRID_SIDE: u32 = 2000;
/// Beams of the benchmark's laser scan.
pub const SCAN_BEAMS: usize = 720;

const SUB_PY: &str = include_str!("../../../tests/ros/bench_sub.py");
const PUB_PY: &str = include_str!("../../../tests/ros/bench_pub.py");
/// How long a started master, a child's `ready` or a connection may take.
const START_TIMEOUT: Duration = Duration::from_secs(20);

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct RosBenchConfig {
    /// Grids published at [`RosBenchConfig::grid_hz`] for the latency rows, per path.
    pub grid_messages: usize,
    /// Rate of the grid latency messages, Hz.
    pub grid_hz: f64,
    /// Grids published back to back for the throughput rows, per path.
    pub grid_burst: usize,
    /// Laser scan rate, Hz.
    pub scan_hz: f64,
    /// How long the scans run per path, s.
    pub scan_secs: f64,
    /// cmd_vel rate, Hz.
    pub cmd_hz: f64,
    /// How long the cmd_vel loop runs per publisher, s.
    pub cmd_secs: f64,
    /// Repetitions of the serialisation timings (the median is reported).
    pub serialize_reps: usize,
    /// Whether this is the `--quick` configuration (reported).
    pub quick: bool,
}

impl RosBenchConfig {
    /// The full run: 30 grids at 2 Hz and bursts of 10, scans at 40 Hz for 10 s, cmd_vel at 20 Hz
    /// for 10 s (about two minutes).
    pub fn full() -> Self {
        Self {
            grid_messages: 30,
            grid_hz: 2.0,
            grid_burst: 10,
            scan_hz: 40.0,
            scan_secs: 10.0,
            cmd_hz: 20.0,
            cmd_secs: 10.0,
            serialize_reps: 9,
            quick: false,
        }
    }

    /// A smoke run for CI: 5 grids, bursts of 3, 2 s of scans and of cmd_vel.
    pub fn quick() -> Self {
        Self {
            grid_messages: 5,
            grid_burst: 3,
            scan_secs: 2.0,
            cmd_secs: 2.0,
            serialize_reps: 3,
            quick: true,
            ..Self::full()
        }
    }
}

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RosBenchError {
    /// No reachable master and no rosmaster to start.
    #[error("{reason}, and {ROSMASTER} is not installed: run scripts/setup.sh (it installs Debian's ROS 1)")]
    NoRosmaster {
        /// Why a master had to be started.
        reason: String,
    },
    /// No Python with rospy.
    #[error("{PYTHON} is missing: run scripts/setup.sh (it installs Debian's ROS 1 and rospy)")]
    NoPython,
    /// The master the bench started did not come up.
    #[error("{0}")]
    MasterStart(String),
    /// A ferrobase node failed.
    #[error(transparent)]
    Node(#[from] NodeError),
    /// A rospy child failed or did not answer.
    #[error("{0}")]
    Child(String),
    /// A subscriber got nothing, or a connection never came up.
    #[error("{0}")]
    Delivery(String),
    /// A local file or process error.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The cause.
        source: std::io::Error,
    },
}

pub(super) fn io_err(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> RosBenchError {
    let context = context.into();
    move |source| RosBenchError::Io { context, source }
}
