//! What move_base's subscriptions hand to the control loop: odometry, sensor readings, new
//! footprints, goals and cancels, each bounded between two cycles (a flood while a cycle overruns
//! cannot grow it without bound).

use super::super::msgs::Time;
use super::super::msgs::{actionlib_msgs as am, geometry_msgs as gm, move_base_msgs as mbm, nav_msgs as nm};
use super::super::msgs::{sensor_msgs as sm, std_msgs};
use super::super::node::{Node, NodeError};
use super::observe::Source;
use super::setup::footprint_topic;
use crate::costmap::config::DataType;
use crate::geometry::Twist2;
use crate::params::Value;
use crate::sync::LockExt;
use std::sync::{Arc, Mutex};

/// Goals and cancels an inbox holds between two control cycles, at most.
pub(super) const MAX_INBOX_ACTIONS: usize = 256;
/// Scans an inbox holds between two control cycles, at most, and their bytes of ranges and
/// intensities: beyond either the oldest goes, as a full ROS queue drops it (a flood of 8 MiB
/// scans while a cycle overruns would otherwise queue 512 MiB, and ~6× that as observations).
pub(super) const MAX_INBOX_SCANS: (usize, usize) = (64, 32 << 20);
/// Point clouds likewise, and their bytes of point data.
pub(super) const MAX_INBOX_CLOUDS: (usize, usize) = (16, 64 << 20);

/// What the subscriptions hand to the control loop.
#[derive(Default)]
pub(super) struct Inbox {
    /// (observation source, scan, arrival on the node's steady clock).
    pub scans: Vec<(String, sm::LaserScan, f64)>,
    /// (observation source, cloud, arrival).
    pub clouds: Vec<(String, sm::PointCloud2, f64)>,
    /// The latest odometry twist, its stamp and its arrival (kept across cycles).
    pub twist: Twist2,
    pub odom_stamp: f64,
    pub odom_arrival: Option<f64>,
    /// `~clear_costmaps` was called.
    pub clear: bool,
    /// The latest unpadded footprint received on each costmap's footprint topic (global, local).
    pub footprints: [Option<gm::Polygon>; 2],
    pub goals: Vec<mbm::MoveBaseActionGoal>,
    pub cancels: Vec<am::GoalID>,
}

/// The inbox the subscriptions fill and the control loop empties.
pub(super) type SharedInbox = Arc<Mutex<Inbox>>;

fn scan_bytes(m: &sm::LaserScan) -> usize {
    4 * (m.ranges.len() + m.intensities.len())
}

impl Inbox {
    /// Empties the shared inbox for one cycle; the odometry stays (it is the latest state, not
    /// a queue).
    pub fn take(shared: &SharedInbox) -> Inbox {
        let mut i = shared.locked();
        let ib = std::mem::take(&mut *i);
        (i.twist, i.odom_stamp, i.odom_arrival) = (ib.twist, ib.odom_stamp, ib.odom_arrival);
        ib
    }

    /// Queues a scan; the oldest go while the queue is over [`MAX_INBOX_SCANS`] (the newest
    /// always stays).
    pub fn push_scan(&mut self, source: String, m: sm::LaserScan, at: f64) {
        self.scans.push((source, m, at));
        let (n, bytes) = MAX_INBOX_SCANS;
        while self.scans.len() > 1
            && (self.scans.len() > n || self.scans.iter().map(|s| scan_bytes(&s.1)).sum::<usize>() > bytes)
        {
            self.scans.remove(0);
        }
    }

    /// Queues a point cloud; the oldest go while the queue is over [`MAX_INBOX_CLOUDS`].
    pub fn push_cloud(&mut self, source: String, m: sm::PointCloud2, at: f64) {
        self.clouds.push((source, m, at));
        let (n, bytes) = MAX_INBOX_CLOUDS;
        while self.clouds.len() > 1
            && (self.clouds.len() > n || self.clouds.iter().map(|c| c.1.data.len()).sum::<usize>() > bytes)
        {
            self.clouds.remove(0);
        }
    }

    /// Queues a goal; when full, the oldest goes (a newer goal would preempt it anyway).
    pub fn push_goal(&mut self, g: mbm::MoveBaseActionGoal) {
        if self.goals.len() >= MAX_INBOX_ACTIONS {
            self.goals.remove(0);
        }
        self.goals.push(g);
    }

    /// Queues a cancel; when full, the oldest cancel naming one goal goes, never a cancel of every
    /// goal (an empty id: a stop).
    pub fn push_cancel(&mut self, c: am::GoalID) {
        if self.cancels.len() >= MAX_INBOX_ACTIONS {
            match self.cancels.iter().position(|c| !c.id.is_empty()) {
                Some(i) => {
                    self.cancels.remove(i);
                }
                // Every queued one cancels every goal stamped up to its stamp (0: every goal).
                None => {
                    let zero = Time::default();
                    self.cancels.retain(|old| !(c.stamp == zero || (old.stamp != zero && old.stamp <= c.stamp)));
                    if self.cancels.len() >= MAX_INBOX_ACTIONS {
                        return; // each one left covers the new one
                    }
                }
            }
        }
        self.cancels.push(c);
    }
}

fn lock(ib: &SharedInbox) -> std::sync::MutexGuard<'_, Inbox> {
    ib.locked()
}

/// Subscribes everything move_base reads into one inbox: `odom`, each observation source, each
/// costmap's footprint topic, `~goal`, `~cancel` and `move_base_simple/goal` (both in the node's
/// namespace and privately, as move_base's users find it). Arrival times are on the node's clock.
pub(super) fn subscribe(node: &Arc<Node>, params: &Value, sources: &[Source]) -> Result<SharedInbox, NodeError> {
    let inbox: SharedInbox = Arc::default();
    let clock = node.clock().clone();
    {
        let (ib, clock) = (inbox.clone(), clock.clone());
        node.subscribe::<nm::Odometry>("odom", move |m| {
            let mut i = lock(&ib);
            let t = &m.twist.twist;
            i.twist = Twist2 { vx: t.linear.x, vy: t.linear.y, wz: t.angular.z };
            i.odom_stamp = m.header.stamp.to_secs_f64();
            i.odom_arrival = Some(clock.steady());
        })?;
    }
    for s in sources {
        let (ib, name, clock) = (inbox.clone(), s.name.clone(), clock.clone());
        match s.data_type {
            DataType::LaserScan => {
                node.subscribe::<sm::LaserScan>(&s.topic, move |m| {
                    lock(&ib).push_scan(name.clone(), m, clock.steady())
                })?;
            }
            DataType::PointCloud2 | DataType::PointCloud => {
                node.subscribe::<sm::PointCloud2>(&s.topic, move |m| {
                    lock(&ib).push_cloud(name.clone(), m, clock.steady())
                })?;
            }
        }
    }
    for (k, costmap) in ["global_costmap", "local_costmap"].into_iter().enumerate() {
        let ib = inbox.clone();
        node.subscribe::<gm::Polygon>(&footprint_topic(params, costmap, "footprint_topic"), move |m| {
            lock(&ib).footprints[k] = Some(m);
        })?;
    }
    let ib = inbox.clone();
    node.subscribe::<mbm::MoveBaseActionGoal>("~goal", move |m| lock(&ib).push_goal(m))?;
    let ib = inbox.clone();
    node.subscribe::<am::GoalID>("~cancel", move |m| lock(&ib).push_cancel(m))?;
    for topic in ["~move_base_simple/goal", "move_base_simple/goal"] {
        let (ib, c) = (inbox.clone(), clock.clone());
        node.subscribe::<gm::PoseStamped>(topic, move |m| {
            // A goal with an empty id, stamped now (move_base wraps it the same way).
            let g = mbm::MoveBaseActionGoal {
                header: std_msgs::Header { seq: 0, stamp: c.now(), frame_id: String::new() },
                goal_id: am::GoalID { stamp: c.now(), id: String::new() },
                goal: mbm::MoveBaseGoal { target_pose: m },
            };
            lock(&ib).push_goal(g)
        })?;
    }
    Ok(inbox)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cancel(id: &str, sec: u32) -> am::GoalID {
        am::GoalID { stamp: Time::new(sec, 0), id: id.into() }
    }

    #[test]
    fn sensor_queues_are_bounded_in_count_and_bytes_keeping_the_newest() {
        let mut ib = Inbox::default();
        let scan = |n: usize, tag: f32| sm::LaserScan { ranges: vec![tag; n], ..Default::default() };
        for k in 0..100 {
            ib.push_scan("laser".into(), scan(10, k as f32), k as f64);
        }
        assert_eq!(ib.scans.len(), MAX_INBOX_SCANS.0);
        assert_eq!(ib.scans.last().unwrap().1.ranges[0], 99.0, "the newest stays");
        // Large scans: the byte budget, not the count, decides; one larger than it still stays.
        let big = MAX_INBOX_SCANS.1 / 4 / 3; // a third of the budget each
        for k in 0..5 {
            ib.push_scan("laser".into(), scan(big, 1000.0 + k as f32), 0.0);
        }
        let bytes: usize = ib.scans.iter().map(|s| scan_bytes(&s.1)).sum();
        assert!(bytes <= MAX_INBOX_SCANS.1 && ib.scans.len() == 3, "{} scans, {bytes} bytes", ib.scans.len());
        assert_eq!(ib.scans.last().unwrap().1.ranges[0], 1004.0);
        ib.push_scan("laser".into(), scan(MAX_INBOX_SCANS.1 / 2, 7.0), 0.0);
        assert_eq!(ib.scans.len(), 1);
        let cloud = |n: usize| sm::PointCloud2 { data: vec![0; n], ..Default::default() };
        for _ in 0..3 {
            ib.push_cloud("cam".into(), cloud(MAX_INBOX_CLOUDS.1 / 2), 0.0);
        }
        assert_eq!(ib.clouds.len(), 2);
    }

    #[test]
    fn a_cancel_flood_never_drops_a_cancel_of_every_goal() {
        let mut ib = Inbox::default();
        ib.push_cancel(cancel("", 0));
        for k in 0..2 * MAX_INBOX_ACTIONS {
            ib.push_cancel(cancel(&format!("g{k}"), 5));
        }
        assert_eq!(ib.cancels.len(), MAX_INBOX_ACTIONS);
        assert!(ib.cancels.iter().any(|c| c.id.is_empty()), "the stop was dropped");
        assert_eq!(ib.cancels.last().map(|c| c.id.as_str()), Some(&*format!("g{}", 2 * MAX_INBOX_ACTIONS - 1)));
        // Only cancels of every goal: the queue keeps what covers the rest.
        let mut ib = Inbox::default();
        for k in 0..2 * MAX_INBOX_ACTIONS as u32 {
            ib.push_cancel(cancel("", 10 + k % 7));
        }
        assert!(ib.cancels.len() <= MAX_INBOX_ACTIONS);
        let newest = ib.cancels.iter().map(|c| c.stamp).max().expect("cancels kept");
        assert_eq!(newest, Time::new(16, 0), "the cancel covering the most goals is kept");
        ib.push_cancel(cancel("", 0));
        assert!(ib.cancels.iter().any(|c| c.stamp == Time::default()));
    }

    #[test]
    fn a_goal_flood_keeps_the_newest_goals() {
        let mut ib = Inbox::default();
        for k in 0..2 * MAX_INBOX_ACTIONS {
            let mut g = mbm::MoveBaseActionGoal::default();
            g.goal_id.id = format!("g{k}");
            ib.push_goal(g);
        }
        assert_eq!(ib.goals.len(), MAX_INBOX_ACTIONS);
        assert_eq!(ib.goals.last().map(|g| g.goal_id.id.as_str()), Some(&*format!("g{}", 2 * MAX_INBOX_ACTIONS - 1)));
    }

    #[test]
    fn taking_the_inbox_empties_the_queues_and_keeps_the_odometry() {
        let shared: SharedInbox = Arc::default();
        {
            let mut i = shared.lock().unwrap();
            i.twist = Twist2 { vx: 0.3, vy: 0.0, wz: 0.1 };
            i.odom_arrival = Some(4.0);
            i.push_goal(mbm::MoveBaseActionGoal::default());
            i.clear = true;
        }
        let ib = Inbox::take(&shared);
        assert_eq!((ib.goals.len(), ib.clear), (1, true));
        let left = shared.lock().unwrap();
        assert!(left.goals.is_empty() && !left.clear);
        assert_eq!((left.twist.vx, left.odom_arrival), (0.3, Some(4.0)));
    }
}
