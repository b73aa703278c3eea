//! What `ferrobase bench ros` reports: each row ferrobase beside the rospy baseline, and the table.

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
