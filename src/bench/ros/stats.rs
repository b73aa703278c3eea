//! The benchmark's messages, the receipts subscribers hand back, their statistics, and the
//! paced publishing loops.

use super::*;
use crate::sync::LockExt;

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

pub(super) fn twist() -> gm::Twist {
    gm::Twist { linear: gm::Vector3 { x: 0.3, y: 0.0, z: 0.0 }, angular: gm::Vector3 { x: 0.0, y: 0.0, z: 0.1 } }
}

/// Messages whose header the bench stamps.
pub(super) trait Stamped {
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

pub(super) fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg").ok()?.split_whitespace().next()?.parse().ok()
}

pub(super) fn wall_now() -> std::time::Duration {
    SystemTime::now().duration_since(UNIX_EPOCH).unwrap_or_default()
}

pub(super) fn now_time() -> Time {
    let d = wall_now();
    Time { sec: d.as_secs() as u32, nsec: d.subsec_nanos() }
}

// ---------------------------------------------------------------------------------------------
// Receipts

/// One received message: its topic, frame, header stamp and receive wall time (s).
#[derive(Debug, Clone, serde::Deserialize)]
pub(in crate::bench) struct Receipt {
    pub(super) topic: String,
    pub(super) frame: String,
    pub(super) stamp: f64,
    pub(super) recv: f64,
}

/// Receipts of every subscriber (ferrobase callbacks and the rospy child), by topic.
#[derive(Default)]
pub(in crate::bench) struct Inbox(Mutex<BTreeMap<String, Vec<Receipt>>>);

impl Inbox {
    pub(super) fn push(&self, r: Receipt) {
        self.0.locked().entry(r.topic.clone()).or_default().push(r);
    }

    pub(super) fn take(&self, topic: &str, frame: &str) -> Vec<Receipt> {
        let mut m = self.0.locked();
        let v = m.entry(topic.to_string()).or_default();
        let (mine, rest): (Vec<_>, Vec<_>) = std::mem::take(v).into_iter().partition(|r| r.frame == frame);
        *v = rest;
        mine
    }

    pub(super) fn count(&self, topic: &str, frame: &str) -> usize {
        let m = self.0.locked();
        m.get(topic).map_or(0, |v| v.iter().filter(|r| r.frame == frame).count())
    }

    /// Waits until `n` messages of `frame` arrived on `topic` or `timeout` passed; the receipts.
    pub(super) fn wait_take(&self, topic: &str, frame: &str, n: usize, timeout: Duration) -> Vec<Receipt> {
        let t0 = Instant::now();
        while self.count(topic, frame) < n && t0.elapsed() < timeout {
            std::thread::sleep(Duration::from_millis(5));
        }
        self.take(topic, frame)
    }
}

pub(super) fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[k]
}

pub(super) fn latency_stats(
    publisher: &str,
    subscriber: &str,
    sent: usize,
    r: &[Receipt],
) -> Result<LatencyStats, RosBenchError> {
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

pub(super) fn throughput_stats(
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

pub(super) fn jitter_stats(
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
pub(super) struct Rate {
    period: Duration,
    start: Instant,
}

impl Rate {
    pub(super) fn new(hz: f64) -> Self {
        Self { period: Duration::from_secs_f64(1.0 / hz), start: Instant::now() }
    }

    pub(super) fn sleep(&mut self) {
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
pub(super) fn publish_paced<M: RosMessage + Stamped>(
    p: &Publisher<M>,
    msg: &mut M,
    n: usize,
    hz: f64,
    frame: &str,
) -> usize {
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
/// restarted when more than a period behind), publishing once per tick (`src/ros/move_base/`).
pub(super) fn publish_control_loop(p: &Publisher<gm::Twist>, n: usize, hz: f64) -> usize {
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
pub(super) fn sleep_loop(n: usize, hz: f64) -> Vec<Instant> {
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

pub(super) fn wait_subscribed<M: RosMessage>(p: &Publisher<M>, who: &str) -> Result<(), RosBenchError> {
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
