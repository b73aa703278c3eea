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
//! The rospy side is `tests/ros/bench_sub.py` and `tests/ros/bench_pub.py`, embedded in the binary.

use super::median_ms;
use crate::ros::master::{master_uri_from_env, MasterClient};
use crate::ros::message::RosMessage;
use crate::ros::msgs::{geometry_msgs as gm, nav_msgs as nm, sensor_msgs as sm, Time};
use crate::ros::node::{Node, NodeError, RosArgs};
use crate::ros::tcpros::Publisher;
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

const SUB_PY: &str = include_str!("../../tests/ros/bench_sub.py");
const PUB_PY: &str = include_str!("../../tests/ros/bench_pub.py");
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

/// Latency of one publisher → subscriber path.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LatencyStats {
    /// `ferrobase` or `rospy`.
    pub publisher: String,
    /// `ferrobase` or `rospy`.
    pub subscriber: String,
    /// Messages published.
    pub sent: usize,
    /// Messages received.
    pub received: usize,
    /// received / sent, in [0, 1].
    pub delivered: f64,
    /// Median latency, ms.
    pub p50_ms: f64,
    /// 90th percentile latency, ms.
    pub p90_ms: f64,
    /// Largest latency, ms.
    pub max_ms: f64,
}

/// A latency row: a ferrobase path and the rospy → rospy baseline for the same message.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LatencyRow {
    /// Row name, e.g. `grid_latency_ferrobase_sub`.
    pub name: String,
    /// The message, e.g. `nav_msgs/OccupancyGrid 2000x2000`.
    pub message: String,
    /// Serialised size, bytes.
    pub bytes: usize,
    /// Publishing rate, Hz.
    pub hz: f64,
    /// The ferrobase publisher to the row's subscriber.
    pub ferrobase: LatencyStats,
    /// rospy → rospy.
    pub baseline: LatencyStats,
    /// ferrobase p50 / baseline p50 (below 1: ferrobase is faster).
    pub p50_ratio: f64,
    /// ferrobase p90 / baseline p90.
    pub p90_ratio: f64,
}

/// Throughput of a burst on one path.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ThroughputStats {
    /// `ferrobase` or `rospy`.
    pub publisher: String,
    /// `ferrobase` or `rospy`.
    pub subscriber: String,
    /// Messages published back to back.
    pub sent: usize,
    /// Messages received.
    pub received: usize,
    /// received / sent, in [0, 1].
    pub delivered: f64,
    /// From the first message's stamp to the last message's receipt, ms.
    pub elapsed_ms: f64,
    /// Received bytes / elapsed time, MB/s (10⁶ bytes per second).
    pub mb_per_s: f64,
}

/// A throughput row: a ferrobase path and the rospy → rospy baseline.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ThroughputRow {
    /// Row name, e.g. `grid_throughput_rospy_sub`.
    pub name: String,
    /// The message.
    pub message: String,
    /// Serialised size, bytes.
    pub bytes: usize,
    /// The ferrobase publisher to the row's subscriber.
    pub ferrobase: ThroughputStats,
    /// rospy → rospy.
    pub baseline: ThroughputStats,
    /// ferrobase MB/s / baseline MB/s (above 1: ferrobase moves more).
    pub ratio: f64,
}

/// Inter-arrival periods of a rate loop at a subscriber.
#[derive(Debug, Clone, serde::Serialize)]
pub struct JitterStats {
    /// The publishing loop, e.g. `ferrobase (move_base loop)`.
    pub publisher: String,
    /// `ferrobase`.
    pub subscriber: String,
    /// Messages published.
    pub sent: usize,
    /// Messages received.
    pub received: usize,
    /// received / sent, in [0, 1].
    pub delivered: f64,
    /// Mean period, ms.
    pub mean_ms: f64,
    /// Standard deviation of the period, ms.
    pub std_ms: f64,
    /// 99th percentile of |period − nominal|, ms.
    pub p99_abs_dev_ms: f64,
    /// Largest |period − nominal|, ms.
    pub max_abs_dev_ms: f64,
}

/// The cmd_vel row.
#[derive(Debug, Clone, serde::Serialize)]
pub struct JitterRow {
    /// `cmd_vel_jitter`.
    pub name: String,
    /// `geometry_msgs/Twist`.
    pub message: String,
    /// Nominal rate, Hz.
    pub hz: f64,
    /// ferrobase's control-loop publisher.
    pub ferrobase: JitterStats,
    /// A `rospy.Rate` publisher, at the same time, into the same subscriber node.
    pub baseline: JitterStats,
    /// The machine's floor, at the same time: a bare sleep loop in the bench process (no ROS, no
    /// socket), its periods taken between its own wake-ups.
    pub sleep_only: JitterStats,
    /// ferrobase p99 |period − nominal| / baseline's.
    pub p99_ratio: f64,
}

/// Serialisation (or deserialisation) time of the grid, Rust against genpy.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SerializeRow {
    /// `grid_serialize` or `grid_deserialize`.
    pub name: String,
    /// The message.
    pub message: String,
    /// Serialised size, bytes.
    pub bytes: usize,
    /// Median, ferrobase (`to_bytes` / `from_bytes`), ms.
    pub ferrobase_ms: f64,
    /// Median, genpy (`msg.serialize` / `msg.deserialize`), ms.
    pub baseline_ms: f64,
    /// ferrobase / genpy (below 1: ferrobase is faster).
    pub ratio: f64,
}

/// One row of the report, tagged by `kind` in JSON.
#[derive(Debug, Clone, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RosBenchRow {
    /// Latency percentiles.
    Latency(LatencyRow),
    /// Burst throughput.
    Throughput(ThroughputRow),
    /// Period jitter.
    Jitter(JitterRow),
    /// Serialisation time.
    Serialize(SerializeRow),
}

impl RosBenchRow {
    /// The row's name.
    pub fn name(&self) -> &str {
        match self {
            Self::Latency(r) => &r.name,
            Self::Throughput(r) => &r.name,
            Self::Jitter(r) => &r.name,
            Self::Serialize(r) => &r.name,
        }
    }
}

/// Names of the rows a report has, in order.
pub const ROS_BENCH_ROWS: [&str; 9] = [
    "grid_latency_ferrobase_sub",
    "grid_latency_rospy_sub",
    "grid_throughput_ferrobase_sub",
    "grid_throughput_rospy_sub",
    "scan_latency_ferrobase_sub",
    "scan_latency_rospy_sub",
    "cmd_vel_jitter",
    "grid_serialize",
    "grid_deserialize",
];

/// What `ferrobase bench ros` measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RosBenchReport {
    /// The master used.
    pub master_uri: String,
    /// Whether the bench started (and stopped) that master itself.
    pub started_master: bool,
    /// Whether this was the `--quick` configuration.
    pub quick: bool,
    /// The 1-minute load average (`/proc/loadavg`) when the bench started and when it ended: the
    /// figures of a loaded machine are noisier (the ratios less so, each pair is measured close in
    /// time).
    pub load_average: [Option<f64>; 2],
    /// The rows, named as in [`ROS_BENCH_ROWS`].
    pub rows: Vec<RosBenchRow>,
}

impl RosBenchReport {
    /// The human-readable table.
    pub fn table(&self) -> String {
        let mut s = format!(
            "ferrobase bench ros: master {}{}{}\n\
             every ratio is ferrobase / the rospy baseline measured in this run: below 1, ferrobase takes less \
             time (throughput: above 1, ferrobase moves more)\n",
            self.master_uri,
            if self.started_master { " (started by the bench, stopped at the end)" } else { "" },
            if self.quick { ", --quick" } else { "" }
        );
        let load = |l: Option<f64>| l.map_or("?".to_string(), |l| format!("{l:.2}"));
        s.push_str(&format!(
            "load average (1 min) {} at the start, {} at the end, on {} CPUs\n",
            load(self.load_average[0]),
            load(self.load_average[1]),
            std::thread::available_parallelism().map_or(0, |n| n.get())
        ));
        let path = |p: &str, q: &str| format!("{p} -> {q}");
        s.push_str(&format!(
            "\n{:<26} {:<24} {:>7} {:>8} {:>8} {:>8} | {:<16} {:>7} {:>8} {:>8} {:>8} | {:>6} {:>6}",
            "latency, ms",
            "path",
            "recv",
            "p50",
            "p90",
            "max",
            "baseline",
            "recv",
            "p50",
            "p90",
            "max",
            "p50 ×",
            "p90 ×"
        ));
        let lat = |st: &LatencyStats| {
            format!(
                "{:>7} {:>8.2} {:>8.2} {:>8.2}",
                format!("{}/{}", st.received, st.sent),
                st.p50_ms,
                st.p90_ms,
                st.max_ms
            )
        };
        for r in &self.rows {
            if let RosBenchRow::Latency(r) = r {
                let what = if r.name.starts_with("grid") { "grid" } else { "scan" };
                s.push_str(&format!(
                    "\n{:<26} {:<24} {} | {:<16} {} | {:>6.3} {:>6.3}",
                    format!("{what} {} B @ {} Hz", r.bytes, r.hz),
                    path(&r.ferrobase.publisher, &r.ferrobase.subscriber),
                    lat(&r.ferrobase),
                    path(&r.baseline.publisher, &r.baseline.subscriber),
                    lat(&r.baseline),
                    r.p50_ratio,
                    r.p90_ratio
                ));
            }
        }
        s.push_str(&format!(
            "\n\n{:<26} {:<24} {:>7} {:>8} {:>8} | {:<16} {:>7} {:>8} {:>8} | {:>6}",
            "burst throughput", "path", "recv", "ms", "MB/s", "baseline", "recv", "ms", "MB/s", "MB/s ×"
        ));
        let thr = |st: &ThroughputStats| {
            format!("{:>7} {:>8.1} {:>8.1}", format!("{}/{}", st.received, st.sent), st.elapsed_ms, st.mb_per_s)
        };
        for r in &self.rows {
            if let RosBenchRow::Throughput(r) = r {
                s.push_str(&format!(
                    "\n{:<26} {:<24} {} | {:<16} {} | {:>6.2}",
                    format!("grid {} B", r.bytes),
                    path(&r.ferrobase.publisher, &r.ferrobase.subscriber),
                    thr(&r.ferrobase),
                    path(&r.baseline.publisher, &r.baseline.subscriber),
                    thr(&r.baseline),
                    r.ratio
                ));
            }
        }
        for r in &self.rows {
            if let RosBenchRow::Jitter(r) = r {
                s.push_str(&format!(
                    "\n\n{:<51} {:>9} {:>8} {:>7} {:>9} {:>9}",
                    format!("cmd_vel {} @ {} Hz, periods at ferrobase, ms", r.message, r.hz),
                    "recv",
                    "mean",
                    "std",
                    "p99|dev|",
                    "max|dev|"
                ));
                for (st, tag) in [(&r.ferrobase, ""), (&r.baseline, ", baseline"), (&r.sleep_only, " (floor)")] {
                    s.push_str(&format!(
                        "\n  {:<49} {:>9} {:>8.3} {:>7.3} {:>9.3} {:>9.3}",
                        format!("{}{tag}", st.publisher),
                        format!("{}/{}", st.received, st.sent),
                        st.mean_ms,
                        st.std_ms,
                        st.p99_abs_dev_ms,
                        st.max_abs_dev_ms
                    ));
                }
                s.push_str(&format!("\n  p99 |period - {:.0} ms| ratio {:.3}", 1e3 / r.hz, r.p99_ratio));
            }
        }
        s.push_str("\n\nfor information, the grid in Rust and genpy, median ms:");
        for r in &self.rows {
            if let RosBenchRow::Serialize(r) = r {
                s.push_str(&format!(
                    "\n  {:<12} ferrobase {:>7.2}   genpy {:>7.2}   ratio {:.4}",
                    r.name.trim_start_matches("grid_"),
                    r.ferrobase_ms,
                    r.baseline_ms,
                    r.ratio
                ));
            }
        }
        s
    }
}

// ---------------------------------------------------------------------------------------------
// The messages

/// The benchmark's grid: 2000 × 2000 at 0.05 m, per row 1900 free, 50 occupied, 50 unknown cells
/// (the same cells as `bench_pub.py`).
pub fn bench_grid() -> nm::OccupancyGrid {
    let side = GRID_SIDE as usize;
    let mut row = vec![0i8; side - 100];
    row.extend(std::iter::repeat(100i8).take(50));
    row.extend(std::iter::repeat(-1i8).take(50));
    let mut g = nm::OccupancyGrid::default();
    g.header.frame_id = "map".into();
    g.info.resolution = 0.05;
    g.info.width = GRID_SIDE;
    g.info.height = GRID_SIDE;
    g.info.origin.orientation.w = 1.0;
    g.data = row.repeat(side);
    g
}

/// The benchmark's scan: 720 beams over a full turn at 40 Hz (as `bench_pub.py`).
pub fn bench_scan() -> sm::LaserScan {
    let pi = std::f32::consts::PI;
    sm::LaserScan {
        angle_min: -pi,
        angle_max: pi,
        angle_increment: 2.0 * pi / SCAN_BEAMS as f32,
        time_increment: 1.0 / 40.0 / SCAN_BEAMS as f32,
        scan_time: 1.0 / 40.0,
        range_min: 0.05,
        range_max: 30.0,
        ranges: (0..SCAN_BEAMS).map(|i| 1.0 + (i % 100) as f32 * 0.01).collect(),
        intensities: (0..SCAN_BEAMS).map(|i| (i % 7) as f32).collect(),
        ..Default::default()
    }
}

fn twist() -> gm::Twist {
    gm::Twist { linear: gm::Vector3 { x: 0.3, y: 0.0, z: 0.0 }, angular: gm::Vector3 { x: 0.0, y: 0.0, z: 0.1 } }
}

/// Messages whose header the bench stamps.
trait Stamped {
    fn set_stamp(&mut self, stamp: Time, frame: &str);
}

impl Stamped for nm::OccupancyGrid {
    fn set_stamp(&mut self, stamp: Time, frame: &str) {
        self.header.stamp = stamp;
        frame.clone_into(&mut self.header.frame_id);
    }
}

impl Stamped for sm::LaserScan {
    fn set_stamp(&mut self, stamp: Time, frame: &str) {
        self.header.stamp = stamp;
        frame.clone_into(&mut self.header.frame_id);
    }
}

fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg").ok()?.split_whitespace().next()?.parse().ok()
}

fn wall_now() -> std::time::Duration {
    SystemTime::now().duration_since(UNIX_EPOCH).unwrap_or_default()
}

fn now_time() -> Time {
    let d = wall_now();
    Time { sec: d.as_secs() as u32, nsec: d.subsec_nanos() }
}

// ---------------------------------------------------------------------------------------------
// Receipts

/// One received message: its topic, frame, header stamp and receive wall time (s).
#[derive(Debug, Clone, serde::Deserialize)]
struct Receipt {
    topic: String,
    frame: String,
    stamp: f64,
    recv: f64,
}

/// Receipts of every subscriber (ferrobase callbacks and the rospy child), by topic.
#[derive(Default)]
pub(super) struct Inbox(Mutex<BTreeMap<String, Vec<Receipt>>>);

impl Inbox {
    fn push(&self, r: Receipt) {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).entry(r.topic.clone()).or_default().push(r);
    }

    fn take(&self, topic: &str, frame: &str) -> Vec<Receipt> {
        let mut m = self.0.lock().unwrap_or_else(|e| e.into_inner());
        let v = m.entry(topic.to_string()).or_default();
        let (mine, rest): (Vec<_>, Vec<_>) = std::mem::take(v).into_iter().partition(|r| r.frame == frame);
        *v = rest;
        mine
    }

    fn count(&self, topic: &str, frame: &str) -> usize {
        let m = self.0.lock().unwrap_or_else(|e| e.into_inner());
        m.get(topic).map_or(0, |v| v.iter().filter(|r| r.frame == frame).count())
    }

    /// Waits until `n` messages of `frame` arrived on `topic` or `timeout` passed; the receipts.
    fn wait_take(&self, topic: &str, frame: &str, n: usize, timeout: Duration) -> Vec<Receipt> {
        let t0 = Instant::now();
        while self.count(topic, frame) < n && t0.elapsed() < timeout {
            std::thread::sleep(Duration::from_millis(5));
        }
        self.take(topic, frame)
    }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[k]
}

fn latency_stats(publisher: &str, subscriber: &str, sent: usize, r: &[Receipt]) -> Result<LatencyStats, RosBenchError> {
    if r.is_empty() {
        return Err(RosBenchError::Delivery(format!(
            "the {subscriber} subscriber received none of the {sent} messages the {publisher} publisher sent"
        )));
    }
    let mut l: Vec<f64> = r.iter().map(|x| (x.recv - x.stamp) * 1e3).collect();
    l.sort_by(f64::total_cmp);
    Ok(LatencyStats {
        publisher: publisher.into(),
        subscriber: subscriber.into(),
        sent,
        received: r.len(),
        delivered: (r.len() as f64 / sent.max(1) as f64).min(1.0),
        p50_ms: percentile(&l, 0.5),
        p90_ms: percentile(&l, 0.9),
        max_ms: l[l.len() - 1],
    })
}

fn throughput_stats(
    publisher: &str,
    subscriber: &str,
    sent: usize,
    bytes: usize,
    r: &[Receipt],
) -> Result<ThroughputStats, RosBenchError> {
    if r.is_empty() {
        return Err(RosBenchError::Delivery(format!(
            "the {subscriber} subscriber received none of the {sent} burst messages the {publisher} publisher sent"
        )));
    }
    let first = r.iter().map(|x| x.stamp).fold(f64::INFINITY, f64::min);
    let last = r.iter().map(|x| x.recv).fold(f64::NEG_INFINITY, f64::max);
    let elapsed = (last - first).max(1e-9);
    Ok(ThroughputStats {
        publisher: publisher.into(),
        subscriber: subscriber.into(),
        sent,
        received: r.len(),
        delivered: (r.len() as f64 / sent.max(1) as f64).min(1.0),
        elapsed_ms: elapsed * 1e3,
        mb_per_s: (r.len() * bytes) as f64 / 1e6 / elapsed,
    })
}

fn jitter_stats(
    publisher: &str,
    subscriber: &str,
    sent: usize,
    hz: f64,
    arrivals: &[Instant],
) -> Result<JitterStats, RosBenchError> {
    if arrivals.len() < 3 {
        return Err(RosBenchError::Delivery(format!(
            "the {subscriber} cmd_vel subscriber received {} of the {sent} messages of the {publisher} publisher",
            arrivals.len()
        )));
    }
    let nominal = 1e3 / hz;
    let p: Vec<f64> = arrivals.windows(2).map(|w| (w[1] - w[0]).as_secs_f64() * 1e3).collect();
    let mean = p.iter().sum::<f64>() / p.len() as f64;
    let std = (p.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / p.len() as f64).sqrt();
    let mut dev: Vec<f64> = p.iter().map(|x| (x - nominal).abs()).collect();
    dev.sort_by(f64::total_cmp);
    Ok(JitterStats {
        publisher: publisher.into(),
        subscriber: subscriber.into(),
        sent,
        received: arrivals.len(),
        delivered: (arrivals.len() as f64 / sent.max(1) as f64).min(1.0),
        mean_ms: mean,
        std_ms: std,
        p99_abs_dev_ms: percentile(&dev, 0.99),
        max_abs_dev_ms: dev[dev.len() - 1],
    })
}

// ---------------------------------------------------------------------------------------------
// Rate loops

/// `ros::Rate` / `rospy.Rate`: sleeps to absolute deadlines, starting over when more than a
/// period behind.
struct Rate {
    period: Duration,
    start: Instant,
}

impl Rate {
    fn new(hz: f64) -> Self {
        Self { period: Duration::from_secs_f64(1.0 / hz), start: Instant::now() }
    }

    fn sleep(&mut self) {
        let expected_end = self.start + self.period;
        let now = Instant::now();
        if now < expected_end {
            std::thread::sleep(expected_end - now);
            self.start = expected_end;
        } else {
            self.start = if now > expected_end + self.period { now } else { expected_end };
        }
    }
}

/// Publishes `n` stamped messages under a [`Rate`] of `hz` (`hz` = ∞: back to back).
fn publish_paced<M: RosMessage + Stamped>(p: &Publisher<M>, msg: &mut M, n: usize, hz: f64, frame: &str) -> usize {
    let mut rate = hz.is_finite().then(|| Rate::new(hz));
    for _ in 0..n {
        msg.set_stamp(now_time(), frame);
        p.publish(msg);
        if let Some(r) = rate.as_mut() {
            r.sleep();
        }
    }
    n
}

/// ferrobase `move_base`'s control loop: absolute deadlines one period apart (as `ros::Rate`;
/// restarted when more than a period behind), publishing once per tick (`src/ros/move_base.rs`).
fn publish_control_loop(p: &Publisher<gm::Twist>, n: usize, hz: f64) -> usize {
    let dt = Duration::from_secs_f64(1.0 / hz);
    let msg = twist();
    let mut next = Instant::now();
    for _ in 0..n {
        next += dt;
        let now = Instant::now();
        if next + dt < now {
            next = now;
        }
        p.publish(&msg);
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        }
    }
    n
}

/// The loop of [`publish_control_loop`] without the publishing: its wake-up times.
fn sleep_loop(n: usize, hz: f64) -> Vec<Instant> {
    let dt = 1.0 / hz;
    let mut wakeups = Vec::with_capacity(n);
    for _ in 0..n {
        let tick_start = Instant::now();
        wakeups.push(tick_start);
        let spent = tick_start.elapsed().as_secs_f64();
        if spent < dt {
            std::thread::sleep(Duration::from_secs_f64(dt - spent));
        }
    }
    wakeups
}

fn wait_subscribed<M: RosMessage>(p: &Publisher<M>, who: &str) -> Result<(), RosBenchError> {
    let t0 = Instant::now();
    while p.num_subscribers() < 1 {
        if t0.elapsed() > START_TIMEOUT {
            return Err(RosBenchError::Delivery(format!(
                "no {who} subscriber connected to {} within {START_TIMEOUT:?}",
                p.topic()
            )));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// The master and the rospy children

/// A `rosmaster --core` the bench started; killed on drop.
pub(super) struct OwnMaster {
    child: Child,
    home: tempfile::TempDir,
}

impl OwnMaster {
    pub(super) fn start(reason: String) -> Result<(Self, String), RosBenchError> {
        if !Path::new(ROSMASTER).exists() {
            return Err(RosBenchError::NoRosmaster { reason });
        }
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .map_err(io_err("finding a free port"))?
            .port();
        let home = tempfile::Builder::new()
            .prefix("ferrobase-bench-ros-master")
            .tempdir()
            .map_err(io_err("creating a temporary ROS_HOME"))?;
        let uri = format!("http://127.0.0.1:{port}/");
        let log =
            std::fs::File::create(home.path().join("rosmaster.out")).map_err(io_err("creating the master log"))?;
        let log2 = log.try_clone().map_err(io_err("creating the master log"))?;
        let child = Command::new(ROSMASTER)
            .args(["--core", "-p", &port.to_string()])
            .env("ROS_HOME", home.path())
            .env("ROS_LOG_DIR", home.path().join("log"))
            .env("ROS_MASTER_URI", &uri)
            .env("ROS_IP", "127.0.0.1")
            .env_remove("ROS_HOSTNAME")
            .stdin(Stdio::null())
            .stdout(log)
            .stderr(log2)
            .spawn()
            .map_err(io_err(format!("starting {ROSMASTER}")))?;
        let mut m = OwnMaster { child, home };
        let client = MasterClient::new(&uri, "/ferrobase_bench").with_timeout(Duration::from_millis(500));
        let t0 = Instant::now();
        loop {
            if client.get_uri().is_ok() {
                return Ok((m, uri));
            }
            let tail = || std::fs::read_to_string(m.home.path().join("rosmaster.out")).unwrap_or_default();
            if let Ok(Some(status)) = m.child.try_wait() {
                return Err(RosBenchError::MasterStart(format!(
                    "{ROSMASTER} on port {port} exited ({status}) before answering:\n{}",
                    tail()
                )));
            }
            if t0.elapsed() > START_TIMEOUT {
                return Err(RosBenchError::MasterStart(format!(
                    "{ROSMASTER} on port {port} did not answer within {START_TIMEOUT:?}:\n{}",
                    tail()
                )));
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for OwnMaster {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// How the rospy children reach the master.
pub(super) struct ChildEnv {
    pub(super) master_uri: String,
    pub(super) home: PathBuf,
    pub(super) loopback: bool,
}

impl ChildEnv {
    pub(super) fn apply(&self, cmd: &mut Command) {
        cmd.env("ROS_MASTER_URI", &self.master_uri)
            .env("ROS_HOME", &self.home)
            .env("ROS_LOG_DIR", self.home.join("log"))
            .env("PYTHONUNBUFFERED", "1");
        if self.loopback {
            cmd.env("ROS_IP", "127.0.0.1").env_remove("ROS_HOSTNAME");
        }
    }
}

/// A `/usr/bin/python3` child speaking lines on stdin/stdout; JSON receipt lines go to an
/// [`Inbox`], other lines to [`PyChild::line`]. Closing stdin ends it (killed after 3 s).
pub(super) struct PyChild {
    what: String,
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<String>,
    stderr: Arc<Mutex<String>>,
}

impl PyChild {
    pub(super) fn spawn(
        what: &str,
        script: &Path,
        args: &[String],
        env: &ChildEnv,
        inbox: Option<Arc<Inbox>>,
    ) -> Result<Self, RosBenchError> {
        let mut cmd = Command::new(PYTHON);
        cmd.arg(script).args(args).stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped());
        env.apply(&mut cmd);
        let mut child = cmd.spawn().map_err(io_err(format!("starting {PYTHON} {}", script.display())))?;
        let stdin = child.stdin.take();
        let (tx, lines) = channel();
        if let Some(out) = child.stdout.take() {
            std::thread::spawn(move || {
                for line in BufReader::new(out).lines() {
                    let Ok(line) = line else { break };
                    if let (Some(inbox), true) = (&inbox, line.starts_with("{\"topic\"")) {
                        if let Ok(r) = serde_json::from_str::<Receipt>(&line) {
                            inbox.push(r);
                            continue;
                        }
                    }
                    if tx.send(line).is_err() {
                        break;
                    }
                }
            });
        }
        let stderr = Arc::new(Mutex::new(String::new()));
        if let Some(mut err) = child.stderr.take() {
            let buf = stderr.clone();
            std::thread::spawn(move || {
                let mut chunk = [0u8; 4096];
                while let Ok(n) = err.read(&mut chunk) {
                    if n == 0 {
                        break;
                    }
                    let mut b = buf.lock().unwrap_or_else(|e| e.into_inner());
                    b.push_str(&String::from_utf8_lossy(&chunk[..n]));
                    if b.len() > 16_000 {
                        let cut = b.len() - 8_000;
                        let cut = (cut..b.len()).find(|&i| b.is_char_boundary(i)).unwrap_or(b.len());
                        b.drain(..cut);
                    }
                }
            });
        }
        Ok(Self { what: what.into(), child, stdin, lines, stderr })
    }

    pub(super) fn failure(&mut self, doing: &str) -> RosBenchError {
        std::thread::sleep(Duration::from_millis(200));
        let status = match self.child.try_wait() {
            Ok(Some(s)) => format!("exited ({s})"),
            _ => "still running".into(),
        };
        let err = self.stderr.lock().unwrap_or_else(|e| e.into_inner()).clone();
        let hint = if err.contains("ModuleNotFoundError") || err.contains("ImportError") {
            "\n(rospy or a message package is missing: run scripts/setup.sh)"
        } else {
            ""
        };
        RosBenchError::Child(format!("the {} {status} while {doing}; its stderr:\n{err}{hint}", self.what))
    }

    /// The next stdout line that is not a receipt.
    pub(super) fn line(&mut self, timeout: Duration, doing: &str) -> Result<String, RosBenchError> {
        match self.lines.recv_timeout(timeout) {
            Ok(l) => Ok(l),
            Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => Err(self.failure(doing)),
        }
    }

    /// The next stdout line that is not a receipt, `None` if none came within `timeout`; an
    /// error once the child has closed its stdout.
    pub(super) fn poll_line(&mut self, timeout: Duration, doing: &str) -> Result<Option<String>, RosBenchError> {
        match self.lines.recv_timeout(timeout) {
            Ok(l) => Ok(Some(l)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => Err(self.failure(doing)),
        }
    }

    fn expect_ready(&mut self) -> Result<(), RosBenchError> {
        loop {
            if self.line(START_TIMEOUT, "starting")?.trim() == "ready" {
                return Ok(());
            }
        }
    }

    /// Sends a command line and returns its one-line JSON answer.
    fn command(&mut self, cmd: &str, timeout: Duration) -> Result<serde_json::Value, RosBenchError> {
        let sent = self.stdin.as_mut().map(|s| writeln!(s, "{cmd}").and_then(|_| s.flush()));
        if !matches!(sent, Some(Ok(()))) {
            return Err(self.failure(&format!("taking the command '{cmd}'")));
        }
        let line = self.line(timeout, &format!("running '{cmd}'"))?;
        serde_json::from_str(&line)
            .map_err(|e| RosBenchError::Child(format!("the {} answered '{cmd}' with '{line}': {e}", self.what)))
    }
}

impl Drop for PyChild {
    fn drop(&mut self) {
        self.stdin.take();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(3) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Unregisters a ferrobase node on drop.
struct NodeGuard(Arc<Node>);

impl Drop for NodeGuard {
    fn drop(&mut self) {
        self.0.shutdown();
    }
}

fn sent_of(v: &serde_json::Value, what: &str) -> Result<usize, RosBenchError> {
    v.get("sent")
        .and_then(serde_json::Value::as_u64)
        .map(|n| n as usize)
        .ok_or_else(|| RosBenchError::Child(format!("the rospy publisher answered {what} with {v}")))
}

fn ratio(a: f64, b: f64) -> f64 {
    a / b
}

// ---------------------------------------------------------------------------------------------
// The run

/// Runs the benchmark; `log` gets progress lines (which master, each phase).
pub fn bench_ros(cfg: &RosBenchConfig, log: &mut dyn FnMut(&str)) -> Result<RosBenchReport, RosBenchError> {
    // The master: ROS_MASTER_URI if it answers, else one of our own.
    let env_uri = master_uri_from_env();
    let reachable = env_uri.as_ref().is_some_and(|u| {
        MasterClient::new(u, "/ferrobase_bench").with_timeout(Duration::from_secs(1)).get_uri().is_ok()
    });
    let (own_master, master_uri) = match (&env_uri, reachable) {
        (Some(u), true) => (None, u.clone()),
        _ => {
            let reason = match &env_uri {
                Some(u) => format!("no master answers at ROS_MASTER_URI={u}"),
                None => "ROS_MASTER_URI is not set".to_string(),
            };
            let (m, uri) = OwnMaster::start(reason.clone())?;
            log(&format!(
                "{reason}: started {ROSMASTER} --core -p {} (ROS_HOME {}); it is stopped at the end",
                uri.trim_start_matches("http://127.0.0.1:").trim_end_matches('/'),
                m.home.path().display()
            ));
            (Some(m), uri)
        }
    };
    if own_master.is_none() {
        log(&format!("using the master at {master_uri}"));
    }
    if !Path::new(PYTHON).exists() {
        return Err(RosBenchError::NoPython);
    }
    let work =
        tempfile::Builder::new().prefix("ferrobase-bench-ros").tempdir().map_err(io_err("creating a temp dir"))?;
    let (sub_py, pub_py) = (work.path().join("bench_sub.py"), work.path().join("bench_pub.py"));
    std::fs::write(&sub_py, SUB_PY).map_err(io_err(format!("writing {}", sub_py.display())))?;
    std::fs::write(&pub_py, PUB_PY).map_err(io_err(format!("writing {}", pub_py.display())))?;
    let env =
        ChildEnv { master_uri: master_uri.clone(), home: work.path().to_path_buf(), loopback: own_master.is_some() };

    let started_master = own_master.is_some();
    let load_start = load_average();
    let rows = run(cfg, log, &master_uri, started_master, &env, &sub_py, &pub_py);
    if started_master {
        log("stopping the rosmaster the bench started");
    }
    drop(own_master);
    let load_average = [load_start, load_average()];
    Ok(RosBenchReport { master_uri, started_master, quick: cfg.quick, load_average, rows: rows? })
}

#[allow(clippy::too_many_arguments)]
fn run(
    cfg: &RosBenchConfig,
    log: &mut dyn FnMut(&str),
    master_uri: &str,
    loopback: bool,
    env: &ChildEnv,
    sub_py: &Path,
    pub_py: &Path,
) -> Result<Vec<RosBenchRow>, RosBenchError> {
    let grid_name = format!("nav_msgs/OccupancyGrid {GRID_SIDE}x{GRID_SIDE}");
    let scan_name = format!("sensor_msgs/LaserScan {SCAN_BEAMS} beams");
    let mut grid = bench_grid();
    let mut scan = bench_scan();
    let grid_bytes = grid.to_bytes().len();
    let scan_bytes = scan.to_bytes().len();

    // Serialisation, first, while nothing else runs.
    log("timing grid serialisation (Rust, genpy)");
    let reps = cfg.serialize_reps.max(1);
    let mut out = Vec::new();
    let rust_ser = median_ms(reps, || out = std::hint::black_box(&grid).to_bytes());
    let mut decoded = Ok(nm::OccupancyGrid::default());
    let rust_de = median_ms(reps, || decoded = nm::OccupancyGrid::from_bytes(std::hint::black_box(&out)));
    if decoded.map_or(true, |g| g.data.len() != grid.data.len()) {
        return Err(RosBenchError::Delivery("the grid does not decode back".into()));
    }
    drop(out);
    let mut ser_child =
        PyChild::spawn("genpy timing child", pub_py, &["serialize".into(), reps.to_string()], env, None)?;
    let line = ser_child.line(Duration::from_secs(120), "timing genpy")?;
    drop(ser_child);
    let v: serde_json::Value = serde_json::from_str(&line)
        .map_err(|e| RosBenchError::Child(format!("the genpy timing child printed '{line}': {e}")))?;
    let py_ser = v.get("serialize_ms").and_then(serde_json::Value::as_f64).unwrap_or(f64::NAN);
    let py_de = v.get("deserialize_ms").and_then(serde_json::Value::as_f64).unwrap_or(f64::NAN);
    if v.get("bytes").and_then(serde_json::Value::as_u64) != Some(grid_bytes as u64) {
        log(&format!("note: genpy's grid is {} bytes, ferrobase's {grid_bytes}", v["bytes"]));
    }

    // Nodes, topics, children.
    let pid = std::process::id();
    let base = format!("/ferrobase_bench_{pid}");
    let t = |s: &str| format!("{base}/{s}");
    let (grid_ff, grid_fp, grid_pp) = (t("grid_ferrobase"), t("grid_to_rospy"), t("grid_rospy"));
    let (scan_ff, scan_fp, scan_pp) = (t("scan_ferrobase"), t("scan_to_rospy"), t("scan_rospy"));
    let (cmd_f, cmd_p) = (t("cmd_vel_ferrobase"), t("cmd_vel_rospy"));
    let queue = cfg.grid_burst + 2;
    let args = RosArgs {
        master: Some(master_uri.to_string()),
        host: loopback.then(|| "127.0.0.1".to_string()),
        ..Default::default()
    };
    let pub_node = NodeGuard(Node::init(&format!("ferrobase_bench_pub_{pid}"), &args)?);
    let sub_node = NodeGuard(Node::init(&format!("ferrobase_bench_sub_{pid}"), &args)?);
    let p_grid_ff: Publisher<nm::OccupancyGrid> = pub_node.0.advertise(&grid_ff, queue, false)?;
    let p_grid_fp: Publisher<nm::OccupancyGrid> = pub_node.0.advertise(&grid_fp, queue, false)?;
    let p_scan_ff: Publisher<sm::LaserScan> = pub_node.0.advertise(&scan_ff, 10, false)?;
    let p_scan_fp: Publisher<sm::LaserScan> = pub_node.0.advertise(&scan_fp, 10, false)?;
    let p_cmd: Publisher<gm::Twist> = pub_node.0.advertise(&cmd_f, 1, false)?;

    let inbox = Arc::new(Inbox::default());
    let record = |topic: &str| {
        let (inbox, topic) = (inbox.clone(), topic.to_string());
        move |stamp: Time, frame: &str| {
            let recv = wall_now().as_secs_f64();
            inbox.push(Receipt { topic: topic.clone(), frame: frame.to_string(), stamp: stamp.to_secs_f64(), recv });
        }
    };
    let rec = record(&grid_ff);
    sub_node.0.subscribe(&grid_ff, move |m: nm::OccupancyGrid| rec(m.header.stamp, &m.header.frame_id))?;
    let rec = record(&scan_ff);
    sub_node.0.subscribe(&scan_ff, move |m: sm::LaserScan| rec(m.header.stamp, &m.header.frame_id))?;
    let arrivals: BTreeMap<String, Arc<Mutex<Vec<Instant>>>> =
        [&cmd_f, &cmd_p].iter().map(|t| (t.to_string(), Arc::default())).collect();
    for (topic, a) in &arrivals {
        let a = a.clone();
        sub_node
            .0
            .subscribe(topic, move |_: gm::Twist| a.lock().unwrap_or_else(|e| e.into_inner()).push(Instant::now()))?;
    }

    log("starting the rospy subscriber and publisher");
    let sub_args =
        [format!("{grid_fp}:grid"), format!("{grid_pp}:grid"), format!("{scan_fp}:scan"), format!("{scan_pp}:scan")];
    let mut py_sub = PyChild::spawn("rospy subscriber", sub_py, &sub_args, env, Some(inbox.clone()))?;
    py_sub.expect_ready()?;
    let pub_args =
        [format!("grid={grid_pp}:grid:{queue}"), format!("scan={scan_pp}:scan:10"), format!("cmd={cmd_p}:twist:1")];
    let mut py_pub = PyChild::spawn("rospy publisher", pub_py, &pub_args, env, None)?;
    py_pub.expect_ready()?;

    for (p, who) in [(&p_grid_ff, "ferrobase"), (&p_grid_fp, "rospy")] {
        wait_subscribed(p, who)?;
    }
    for (p, who) in [(&p_scan_ff, "ferrobase"), (&p_scan_fp, "rospy")] {
        wait_subscribed(p, who)?;
    }
    wait_subscribed(&p_cmd, "ferrobase")?;
    for name in ["grid", "scan", "cmd"] {
        let v = py_pub.command(&format!("wait {name} {}", START_TIMEOUT.as_secs()), START_TIMEOUT * 2)?;
        if v.get("connections").and_then(serde_json::Value::as_u64).unwrap_or(0) < 1 {
            return Err(RosBenchError::Delivery(format!("no subscriber connected to the rospy {name} publisher")));
        }
    }
    let settle = || std::thread::sleep(Duration::from_millis(300));
    settle();

    // 1. The grid: latency at grid_hz, then a burst, on each path.
    let n = cfg.grid_messages.max(1);
    let k = cfg.grid_burst.max(1);
    let grid_wait = Duration::from_secs_f64(10.0 + 2.0 * k as f64);
    let mut grid_paths = Vec::new();
    for (p, topic, sub) in [(&p_grid_ff, &grid_ff, "ferrobase"), (&p_grid_fp, &grid_fp, "rospy")] {
        log(&format!("grid: {n} at {} Hz then a burst of {k}, ferrobase -> {sub}", cfg.grid_hz));
        let sent = publish_paced(p, &mut grid, n, cfg.grid_hz, "paced");
        let lat = latency_stats("ferrobase", sub, sent, &inbox.wait_take(topic, "paced", sent, grid_wait))?;
        settle();
        let sent = publish_paced(p, &mut grid, k, f64::INFINITY, "burst");
        let thr =
            throughput_stats("ferrobase", sub, sent, grid_bytes, &inbox.wait_take(topic, "burst", sent, grid_wait))?;
        settle();
        grid_paths.push((lat, thr));
    }
    log(&format!("grid: {n} at {} Hz then a burst of {k}, rospy -> rospy (baseline)", cfg.grid_hz));
    let timeout = Duration::from_secs_f64(n as f64 / cfg.grid_hz + 60.0);
    let sent = sent_of(&py_pub.command(&format!("paced grid {n} {} paced", cfg.grid_hz), timeout)?, "paced grid")?;
    let base_lat = latency_stats("rospy", "rospy", sent, &inbox.wait_take(&grid_pp, "paced", sent, grid_wait))?;
    settle();
    let sent = sent_of(&py_pub.command(&format!("burst grid {k} burst"), timeout)?, "burst grid")?;
    let base_thr =
        throughput_stats("rospy", "rospy", sent, grid_bytes, &inbox.wait_take(&grid_pp, "burst", sent, grid_wait))?;
    settle();

    // 2. The scan.
    let ns = ((cfg.scan_hz * cfg.scan_secs).round() as usize).max(2);
    let scan_wait = Duration::from_secs(3);
    let mut scan_paths = Vec::new();
    for (p, topic, sub) in [(&p_scan_ff, &scan_ff, "ferrobase"), (&p_scan_fp, &scan_fp, "rospy")] {
        log(&format!("scan: {ns} at {} Hz, ferrobase -> {sub}", cfg.scan_hz));
        let sent = publish_paced(p, &mut scan, ns, cfg.scan_hz, "scan");
        scan_paths.push(latency_stats("ferrobase", sub, sent, &inbox.wait_take(topic, "scan", sent, scan_wait))?);
        settle();
    }
    log(&format!("scan: {ns} at {} Hz, rospy -> rospy (baseline)", cfg.scan_hz));
    let timeout = Duration::from_secs_f64(cfg.scan_secs + 60.0);
    let sent = sent_of(&py_pub.command(&format!("paced scan {ns} {} scan", cfg.scan_hz), timeout)?, "paced scan")?;
    let scan_base = latency_stats("rospy", "rospy", sent, &inbox.wait_take(&scan_pp, "scan", sent, scan_wait))?;
    settle();

    // 3. cmd_vel: both loops at once, into the same subscriber node, so they see the same load.
    let nc = ((cfg.cmd_hz * cfg.cmd_secs).round() as usize).max(3);
    log(&format!("cmd_vel: {nc} at {} Hz from ferrobase's move_base loop and from rospy.Rate, together", cfg.cmd_hz));
    let timeout = Duration::from_secs_f64(cfg.cmd_secs + 60.0);
    let (sent_f, wakeups, answer) = std::thread::scope(|scope| {
        let h = scope.spawn(|| publish_control_loop(&p_cmd, nc, cfg.cmd_hz));
        let floor = scope.spawn(|| sleep_loop(nc, cfg.cmd_hz));
        let answer = py_pub.command(&format!("paced cmd {nc} {} x", cfg.cmd_hz), timeout);
        (h.join().unwrap_or(0), floor.join().unwrap_or_default(), answer)
    });
    let sent_p = sent_of(&answer?, "paced cmd")?;
    std::thread::sleep(Duration::from_millis(500));
    let take = |t: &str| std::mem::take(&mut *arrivals[t].lock().unwrap_or_else(|e| e.into_inner()));
    let jf = jitter_stats("ferrobase (move_base loop)", "ferrobase", sent_f, cfg.cmd_hz, &take(&cmd_f))?;
    let jp = jitter_stats("rospy (rospy.Rate)", "ferrobase", sent_p, cfg.cmd_hz, &take(&cmd_p))?;
    let js = jitter_stats("bare sleep loop, no ROS", "none", nc, cfg.cmd_hz, &wakeups)?;

    drop(py_pub);
    drop(py_sub);
    drop(sub_node);
    drop(pub_node);

    let mut rows = Vec::new();
    let mut grid_thr = Vec::new();
    for (lat, thr) in grid_paths {
        let sub = lat.subscriber.clone();
        rows.push(RosBenchRow::Latency(LatencyRow {
            name: format!("grid_latency_{sub}_sub"),
            message: grid_name.clone(),
            bytes: grid_bytes,
            hz: cfg.grid_hz,
            p50_ratio: ratio(lat.p50_ms, base_lat.p50_ms),
            p90_ratio: ratio(lat.p90_ms, base_lat.p90_ms),
            ferrobase: lat,
            baseline: base_lat.clone(),
        }));
        grid_thr.push(RosBenchRow::Throughput(ThroughputRow {
            name: format!("grid_throughput_{sub}_sub"),
            message: grid_name.clone(),
            bytes: grid_bytes,
            ratio: ratio(thr.mb_per_s, base_thr.mb_per_s),
            ferrobase: thr,
            baseline: base_thr.clone(),
        }));
    }
    rows.extend(grid_thr);
    for lat in scan_paths {
        rows.push(RosBenchRow::Latency(LatencyRow {
            name: format!("scan_latency_{}_sub", lat.subscriber),
            message: scan_name.clone(),
            bytes: scan_bytes,
            hz: cfg.scan_hz,
            p50_ratio: ratio(lat.p50_ms, scan_base.p50_ms),
            p90_ratio: ratio(lat.p90_ms, scan_base.p90_ms),
            ferrobase: lat,
            baseline: scan_base.clone(),
        }));
    }
    rows.push(RosBenchRow::Jitter(JitterRow {
        name: "cmd_vel_jitter".into(),
        message: gm::Twist::TYPE.into(),
        hz: cfg.cmd_hz,
        p99_ratio: ratio(jf.p99_abs_dev_ms, jp.p99_abs_dev_ms),
        ferrobase: jf,
        baseline: jp,
        sleep_only: js,
    }));
    for (name, f, p) in [("grid_serialize", rust_ser, py_ser), ("grid_deserialize", rust_de, py_de)] {
        rows.push(RosBenchRow::Serialize(SerializeRow {
            name: name.into(),
            message: grid_name.clone(),
            bytes: grid_bytes,
            ferrobase_ms: f,
            baseline_ms: p,
            ratio: ratio(f, p),
        }));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), 5.0);
        assert_eq!(percentile(&v, 0.9), 9.0);
        assert_eq!(percentile(&v, 0.99), 10.0);
        assert_eq!(percentile(&[3.0], 0.5), 3.0);
        assert!(percentile(&[], 0.5).is_nan());
    }

    #[test]
    fn the_messages_have_the_advertised_sizes() {
        let g = bench_grid();
        assert_eq!(g.data.len(), (GRID_SIDE * GRID_SIDE) as usize);
        assert!(g.to_bytes().len() > 4_000_000);
        assert_eq!(bench_scan().ranges.len(), SCAN_BEAMS);
        let r = nm::OccupancyGrid::from_bytes(&g.to_bytes()).unwrap();
        assert_eq!(r.data[1950], -1);
        assert_eq!(r.data[1900], 100);
    }

    #[test]
    fn receipts_are_taken_by_frame() {
        let inbox = Inbox::default();
        for (f, s) in [("a", 1.0), ("b", 2.0), ("a", 3.0)] {
            inbox.push(Receipt { topic: "/t".into(), frame: f.into(), stamp: s, recv: s + 0.5 });
        }
        let a = inbox.wait_take("/t", "a", 2, Duration::from_millis(1));
        assert_eq!(a.len(), 2);
        assert_eq!(inbox.count("/t", "b"), 1);
        let st = latency_stats("ferrobase", "ferrobase", 4, &a).unwrap();
        assert_eq!(st.delivered, 0.5);
        assert!((st.p50_ms - 500.0).abs() < 1e-6);
        let th = throughput_stats("ferrobase", "rospy", 2, 1_000_000, &a).unwrap();
        assert!((th.mb_per_s - 2.0 / 2.5).abs() < 1e-9);
    }
}
