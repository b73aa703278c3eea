//! `ferrobase move_base`: the move_base node on the ROS 1 bridge — the same action, topics,
//! services and parameters as move_base, driving ferrobase's executive, costmaps, planners and
//! controllers.

use super::action::{ActionEvent, GoalId, SimpleActionServerCore};
use super::cmd_vel::CmdVel;
use super::freshness::Freshness;
use super::msgs::Time;
use super::msgs::{actionlib_msgs as am, geometry_msgs as gm, map_msgs, move_base_msgs as mbm, nav_msgs as nm};
use super::msgs::{sensor_msgs as sm, std_msgs, std_srvs};
use super::nav_reconfigure::{apply, NavReconfigure, Running};
use super::node::{install_signal_handlers, listen_tf, parse_ros_args, Node, NodeError};
use super::static_maps::StaticMaps;
use super::tcpros::Publisher;
use super::tf::TfBuffer;
use super::time::{RosClock, Wait};
use crate::costmap::config::{CostmapConfig, DataType, PluginConfig};
use crate::costmap::observation::{LaserScan as CmScan, Observation, SensorPose};
use crate::costmap::LayeredCostmap;
use crate::geometry::{Footprint, Point2, Pose2, Twist2};
use crate::kinematics::{DiffDrive, Kinematics, Omni, WheelLimits};
use crate::navigation::{Inputs, Outcome, Stack, StackConfig, StackDefaults};
use crate::planning::{CancelToken, GlobalPlanner, PlannerKind, PotentialPlanner};
use serde_yaml::Value;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The longest a `~make_plan` call may plan (it then answers an empty plan, as a failed plan).
pub const MAKE_PLAN_TIMEOUT: Duration = Duration::from_secs(5);

/// Length and end points of a plan: a changed signature means a new plan to publish.
type PlanSignature = (usize, Option<(f64, f64)>, Option<(f64, f64)>);

/// Why the node stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MoveBaseError {
    /// The node could not start or talk to the master.
    #[error(transparent)]
    Node(#[from] NodeError),
    /// A parameter is wrong (the message names it).
    #[error("parameter: {0}")]
    Param(String),
    /// The parameters do not describe a stack (unknown plugin names, wrong values).
    #[error(transparent)]
    Stack(#[from] crate::navigation::StackError),
    /// A costmap failed.
    #[error("costmap: {0}")]
    Costmap(String),
    /// The control loop panicked (the robot was sent zero velocity as the loop unwound).
    #[error("the control loop panicked: {0}")]
    Panic(String),
}

/// The topic the global plan goes to for rviz configs of that planner.
fn plan_topic(kind: PlannerKind) -> &'static str {
    match kind {
        PlannerKind::Navfn => "~NavfnROS/plan",
        _ => "~GlobalPlanner/plan",
    }
}

/// The base a `~kinematics` parameter describes (ferrobase's own; absent: a holonomic base whose
/// wheel limits are loose, so the controller's velocity limits are what bind).
fn kinematics(params: &Value) -> Result<(Arc<dyn Kinematics>, WheelLimits, bool), MoveBaseError> {
    let Some(k) = params.get("kinematics") else {
        let omni = Omni::three_wheel(std::f64::consts::FRAC_PI_6, 0.2, 0.05)
            .map_err(|e| MoveBaseError::Param(e.to_string()))?;
        return Ok((Arc::new(omni), WheelLimits { max_speed: 100.0, max_accel: 1000.0 }, false));
    };
    let f = |key: &str, d: f64| -> Result<f64, MoveBaseError> {
        match k.get(key) {
            None => Ok(d),
            Some(v) => v.as_f64().ok_or_else(|| MoveBaseError::Param(format!("~kinematics/{key} must be a number"))),
        }
    };
    let base = k.get("base").and_then(Value::as_str).unwrap_or("omni3");
    let kin: Arc<dyn Kinematics> = match base {
        "omni3" => Arc::new(
            Omni::three_wheel(f("alpha_deg", 30.0)?.to_radians(), f("wheel_distance", 0.2)?, f("wheel_radius", 0.05)?)
                .map_err(|e| MoveBaseError::Param(format!("~kinematics: {e}")))?,
        ),
        "diff" => Arc::new(
            DiffDrive::new(f("track", 0.3)?, f("wheel_radius", 0.05)?)
                .map_err(|e| MoveBaseError::Param(format!("~kinematics: {e}")))?,
        ),
        other => return Err(MoveBaseError::Param(format!("~kinematics/base '{other}' is not omni3 or diff"))),
    };
    let limits = WheelLimits { max_speed: f("max_wheel_speed", 1.0)?, max_accel: f("max_wheel_accel", 3.0)? };
    Ok((kin, limits, true))
}

/// costmap_2d's publisher translation: 0 → 0, 253 (inscribed) → 99, 254 (lethal) → 100,
/// 255 (unknown) → −1, 1…252 → 1 + 97·(c − 1)/251 (1…98).
pub fn cost_translation(c: u8) -> i8 {
    match c {
        0 => 0,
        253 => 99,
        254 => 100,
        255 => -1,
        c => (1 + (97 * (c as i32 - 1)) / 251) as i8,
    }
}

fn header(frame: &str, stamp: Time) -> std_msgs::Header {
    std_msgs::Header { seq: 0, stamp, frame_id: frame.into() }
}

fn pose_stamped(p: Pose2, frame: &str, stamp: Time) -> gm::PoseStamped {
    gm::PoseStamped {
        header: header(frame, stamp),
        pose: gm::Pose { position: gm::Point { x: p.x, y: p.y, z: 0.0 }, orientation: gm::Quaternion::from_yaw(p.yaw) },
    }
}

fn path_msg(poses: &[Pose2], frame: &str, stamp: Time) -> nm::Path {
    nm::Path { header: header(frame, stamp), poses: poses.iter().map(|p| pose_stamped(*p, frame, stamp)).collect() }
}

fn costmap_msg(c: &LayeredCostmap, frame: &str, stamp: Time) -> nm::OccupancyGrid {
    let m = c.master();
    let (ox, oy) = m.origin();
    nm::OccupancyGrid {
        header: header(frame, stamp),
        info: nm::MapMetaData {
            map_load_time: stamp,
            resolution: m.resolution() as f32,
            width: m.size_x(),
            height: m.size_y(),
            origin: gm::Pose {
                position: gm::Point { x: ox, y: oy, z: 0.0 },
                orientation: gm::Quaternion::from_yaw(0.0),
            },
        },
        data: m.data().iter().map(|&v| cost_translation(v)).collect(),
    }
}

fn footprint_msg(c: &LayeredCostmap, pose: Pose2, frame: &str, stamp: Time) -> gm::PolygonStamped {
    let (s, co) = pose.yaw.sin_cos();
    gm::PolygonStamped {
        header: header(frame, stamp),
        polygon: gm::Polygon {
            points: c
                .footprint()
                .points()
                .iter()
                .map(|p| gm::Point32 {
                    x: (pose.x + co * p.x - s * p.y) as f32,
                    y: (pose.y + s * p.x + co * p.y) as f32,
                    z: 0.0,
                })
                .collect(),
        },
    }
}

/// What the subscriptions hand to the control loop.
#[derive(Default)]
struct Inbox {
    scans: Vec<(String, sm::LaserScan, f64)>,
    clouds: Vec<(String, sm::PointCloud2, f64)>,
    twist: Twist2,
    odom_stamp: f64,
    odom_arrival: Option<f64>,
    clear: bool,
    /// The latest unpadded footprint received on each costmap's footprint topic (global, local).
    footprints: [Option<gm::Polygon>; 2],
    goals: Vec<mbm::MoveBaseActionGoal>,
    cancels: Vec<am::GoalID>,
}

/// Goals and cancels an inbox holds between two control cycles, at most (a flood while a cycle
/// overruns cannot grow it without bound).
const MAX_INBOX_ACTIONS: usize = 256;
/// Scans an inbox holds between two control cycles, at most, and their bytes of ranges and
/// intensities: beyond either the oldest goes, as a full ROS queue drops it (a flood of 8 MiB
/// scans while a cycle overruns would otherwise queue 512 MiB, and ~6× that as observations).
const MAX_INBOX_SCANS: (usize, usize) = (64, 32 << 20);
/// Point clouds likewise, and their bytes of point data.
const MAX_INBOX_CLOUDS: (usize, usize) = (16, 64 << 20);

fn scan_bytes(m: &sm::LaserScan) -> usize {
    4 * (m.ranges.len() + m.intensities.len())
}

impl Inbox {
    /// Queues a scan; the oldest go while the queue is over [`MAX_INBOX_SCANS`] (the newest
    /// always stays).
    fn push_scan(&mut self, source: String, m: sm::LaserScan, at: f64) {
        self.scans.push((source, m, at));
        let (n, bytes) = MAX_INBOX_SCANS;
        while self.scans.len() > 1
            && (self.scans.len() > n || self.scans.iter().map(|s| scan_bytes(&s.1)).sum::<usize>() > bytes)
        {
            self.scans.remove(0);
        }
    }

    /// Queues a point cloud; the oldest go while the queue is over [`MAX_INBOX_CLOUDS`].
    fn push_cloud(&mut self, source: String, m: sm::PointCloud2, at: f64) {
        self.clouds.push((source, m, at));
        let (n, bytes) = MAX_INBOX_CLOUDS;
        while self.clouds.len() > 1
            && (self.clouds.len() > n || self.clouds.iter().map(|c| c.1.data.len()).sum::<usize>() > bytes)
        {
            self.clouds.remove(0);
        }
    }

    /// Queues a goal; when full, the oldest goes (a newer goal would preempt it anyway).
    fn push_goal(&mut self, g: mbm::MoveBaseActionGoal) {
        if self.goals.len() >= MAX_INBOX_ACTIONS {
            self.goals.remove(0);
        }
        self.goals.push(g);
    }

    /// Queues a cancel; when full, the oldest cancel naming one goal goes, never a cancel of every
    /// goal (an empty id: a stop).
    fn push_cancel(&mut self, c: am::GoalID) {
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

/// The observation sources of a costmap config: (source name, topic, type, expected_update_rate).
fn sources(cfg: &CostmapConfig) -> Vec<(String, String, DataType, f64)> {
    let mut out = Vec::new();
    for p in &cfg.plugins {
        if let PluginConfig::Obstacle(_, o) = p {
            for s in &o.sources {
                let topic = if s.topic.is_empty() { s.name.clone() } else { s.topic.clone() };
                out.push((s.name.clone(), topic, s.data_type, s.expected_update_rate));
            }
        }
    }
    out
}

/// Runs the node until shutdown. `args` are the command-line arguments after `move_base`.
pub fn run(args: &[String]) -> Result<(), MoveBaseError> {
    let ros = parse_ros_args(args);
    let node = Node::init("move_base", &ros)?;
    // After init: until then the default handlers end the process (nothing is registered yet).
    install_signal_handlers();
    // A panic in the loop unwinds through its `CmdVel`, which sends zero velocity and flushes it;
    // the node then unregisters and the error says what happened.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_node(&node)))
        .unwrap_or_else(|p| Err(MoveBaseError::Panic(panic_text(&*p))));
    node.shutdown();
    result
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| p.downcast_ref::<String>().cloned()).unwrap_or_default()
}

fn run_node(node: &Arc<Node>) -> Result<(), MoveBaseError> {
    let params = node.param("~").unwrap_or(Value::Mapping(Default::default()));
    let stack = StackConfig::from_params(&params, &StackDefaults::move_base())?;
    for w in &stack.warnings {
        eprintln!("ferrobase move_base: {w}");
    }
    let (gname, lname, kind) = (stack.global_planner.clone(), stack.local_planner.clone(), stack.planner_kind);
    let (mut mb, pcfg) = (stack.move_base.clone(), stack.planner.clone());
    let (mut gcfg, mut lcfg) = (stack.global_costmap.clone(), stack.local_costmap.clone());
    let (kin, limits, has_kinematics) = kinematics(&params)?;
    let Stack { mut global, mut local, executive: mut exec } = stack.build(kin.clone(), limits)?;
    let planner_for_service = Arc::new(Mutex::new(PotentialPlanner::new(pcfg.clone())));
    let gframe = gcfg.global_frame.clone();
    let base_frame = gcfg.robot_base_frame.clone();
    let mut tol = gcfg.transform_tolerance;

    // Inputs.
    let inbox = Arc::new(Mutex::new(Inbox::default()));
    let tf = Arc::new(Mutex::new(TfBuffer::new(10.0)));
    listen_tf(node, &tf)?;
    // Arrival times, stamps and timers on the node's clock (simulated with /use_sim_time).
    let clock = node.clock().clone();
    let static_maps = StaticMaps::subscribe(node, &mut global, &mut local)?;
    eprintln!("ferrobase move_base: static layers read {}", static_maps.describe());
    {
        let (ib, clock) = (inbox.clone(), clock.clone());
        node.subscribe::<nm::Odometry>("odom", move |m| {
            let mut i = ib.lock().unwrap_or_else(|e| e.into_inner());
            let t = &m.twist.twist;
            i.twist = Twist2 { vx: t.linear.x, vy: t.linear.y, wz: t.angular.z };
            i.odom_stamp = m.header.stamp.to_secs_f64();
            i.odom_arrival = Some(clock.steady());
        })?;
    }
    let mut all_sources = sources(&gcfg);
    for s in sources(&lcfg) {
        if !all_sources.iter().any(|a| a.1 == s.1) {
            all_sources.push(s);
        }
    }
    for (name, topic, ty, _) in &all_sources {
        let (ib, name, clock) = (inbox.clone(), name.clone(), clock.clone());
        match ty {
            DataType::LaserScan => {
                node.subscribe::<sm::LaserScan>(topic, move |m| {
                    ib.lock().unwrap_or_else(|e| e.into_inner()).push_scan(name.clone(), m, clock.steady());
                })?;
            }
            DataType::PointCloud2 | DataType::PointCloud => {
                node.subscribe::<sm::PointCloud2>(topic, move |m| {
                    ib.lock().unwrap_or_else(|e| e.into_inner()).push_cloud(name.clone(), m, clock.steady());
                })?;
            }
        }
    }

    // Outputs. `cmd` stops the robot when a cycle overruns and when this function ends (returns,
    // fails or unwinds).
    let mut dt = 1.0 / mb.controller_frequency.max(0.1);
    let cmd_pub: Publisher<gm::Twist> = node.advertise("cmd_vel", 1, false)?;
    let wheel_pub = if has_kinematics { Some((node.advertise("wheel_speeds", 1, false)?, kin.clone())) } else { None };
    let cmd = CmdVel::new(cmd_pub, wheel_pub, Duration::from_secs_f64(dt), mb.watchdog_periods);
    let goal_pub: Publisher<gm::PoseStamped> = node.advertise("~current_goal", 1, false)?;
    let gcost_pub: Publisher<nm::OccupancyGrid> = node.advertise("~global_costmap/costmap", 1, true)?;
    let lcost_pub: Publisher<nm::OccupancyGrid> = node.advertise("~local_costmap/costmap", 1, true)?;
    let gupd_pub: Publisher<map_msgs::OccupancyGridUpdate> =
        node.advertise("~global_costmap/costmap_updates", 1, false)?;
    let lupd_pub: Publisher<map_msgs::OccupancyGridUpdate> =
        node.advertise("~local_costmap/costmap_updates", 1, false)?;
    // Costmap2DROS's footprint topics: the padded footprint out on `published_footprint_topic`, a
    // new unpadded one in on `footprint_topic` (both "footprint" by default, searched upwards from
    // the costmap's namespace).
    let topic_of = |costmap: &str, key: &str| {
        let v = params.get(costmap).and_then(|c| c.get(key)).or_else(|| params.get(key));
        let t = v.and_then(Value::as_str).unwrap_or("footprint");
        if t.starts_with('/') || t.starts_with('~') {
            t.to_string()
        } else {
            format!("~{costmap}/{t}")
        }
    };
    let gfp_pub: Publisher<gm::PolygonStamped> =
        node.advertise(&topic_of("global_costmap", "published_footprint_topic"), 1, false)?;
    let lfp_pub: Publisher<gm::PolygonStamped> =
        node.advertise(&topic_of("local_costmap", "published_footprint_topic"), 1, false)?;
    for (k, costmap) in ["global_costmap", "local_costmap"].into_iter().enumerate() {
        let ib = inbox.clone();
        node.subscribe::<gm::Polygon>(&topic_of(costmap, "footprint_topic"), move |m| {
            ib.lock().unwrap_or_else(|e| e.into_inner()).footprints[k] = Some(m);
        })?;
    }
    let plan_pub: Publisher<nm::Path> = node.advertise(plan_topic(kind), 1, true)?;
    let dwa_global_pub: Publisher<nm::Path> = node.advertise("~DWAPlannerROS/global_plan", 1, false)?;
    let dwa_local_pub: Publisher<nm::Path> = node.advertise("~DWAPlannerROS/local_plan", 1, false)?;
    let status_pub: Publisher<am::GoalStatusArray> = node.advertise("~status", 5, false)?;
    let feedback_pub: Publisher<mbm::MoveBaseActionFeedback> = node.advertise("~feedback", 5, false)?;
    let result_pub: Publisher<mbm::MoveBaseActionResult> = node.advertise("~result", 5, false)?;

    // Action and goal inputs.
    {
        let ib = inbox.clone();
        node.subscribe::<mbm::MoveBaseActionGoal>("~goal", move |m| {
            ib.lock().unwrap_or_else(|e| e.into_inner()).push_goal(m)
        })?;
        let ib = inbox.clone();
        node.subscribe::<am::GoalID>("~cancel", move |m| ib.lock().unwrap_or_else(|e| e.into_inner()).push_cancel(m))?;
        let (ib, c) = (inbox.clone(), clock.clone());
        node.subscribe::<gm::PoseStamped>("~move_base_simple/goal", move |m| {
            // move_base_simple/goal: a goal with an empty id, stamped now (move_base wraps it the same way).
            let g = mbm::MoveBaseActionGoal {
                header: header("", c.now()),
                goal_id: am::GoalID { stamp: c.now(), id: String::new() },
                goal: mbm::MoveBaseGoal { target_pose: m },
            };
            ib.lock().unwrap_or_else(|e| e.into_inner()).push_goal(g)
        })?;
        // move_base's own name for it is `move_base_simple/goal` in the node's namespace.
        let (ib, c) = (inbox.clone(), clock.clone());
        node.subscribe::<gm::PoseStamped>("move_base_simple/goal", move |m| {
            let g = mbm::MoveBaseActionGoal {
                header: header("", c.now()),
                goal_id: am::GoalID { stamp: c.now(), id: String::new() },
                goal: mbm::MoveBaseGoal { target_pose: m },
            };
            ib.lock().unwrap_or_else(|e| e.into_inner()).push_goal(g)
        })?;
    }

    // Services.
    let shared_costmap: Arc<Mutex<Option<crate::costmap::Costmap>>> = Arc::new(Mutex::new(None));
    {
        let (sc, pl, tf2, gf, bf, clk) = (
            shared_costmap.clone(),
            planner_for_service.clone(),
            tf.clone(),
            gframe.clone(),
            base_frame.clone(),
            clock.clone(),
        );
        let default_tol = mb.clone();
        let _ = default_tol;
        node.advertise_service::<nm::GetPlan>("~make_plan", move |req| {
            let c =
                sc.lock().unwrap_or_else(|e| e.into_inner()).clone().ok_or("no costmap yet (waiting for the map)")?;
            let start = if req.start.header.frame_id.is_empty() {
                let b = tf2.lock().unwrap_or_else(|e| e.into_inner());
                let (x, y, yaw) = b.lookup_2d(&gf, &bf, None).map_err(|e| e.to_string())?;
                Pose2::new(x, y, yaw)
            } else {
                let p = &req.start.pose;
                Pose2::new(p.position.x, p.position.y, p.orientation.yaw())
            };
            let g = &req.goal.pose;
            let goal = Pose2::new(g.position.x, g.position.y, g.orientation.yaw());
            let tol = if req.tolerance.is_finite() && req.tolerance > 0.0 { Some(req.tolerance as f64) } else { None };
            let mut p = pl.lock().unwrap_or_else(|e| e.into_inner());
            let stamp = clk.now();
            // A caller cannot hold the planner (and the service thread) for longer than this
            // (wall time: a service call must answer even while simulated time stands still).
            let clock = Arc::new(crate::clock::SystemClock::default());
            let deadline = CancelToken::with_deadline(clock, MAKE_PLAN_TIMEOUT.as_secs_f64());
            match p.plan(&c, start, goal, tol, &deadline) {
                Ok(plan) => Ok(nm::GetPlanResponse { plan: path_msg(&plan.poses, &gf, stamp) }),
                // move_base answers an empty plan when planning fails
                Err(e) => {
                    eprintln!("ferrobase move_base: make_plan: {e}");
                    Ok(nm::GetPlanResponse { plan: path_msg(&[], &gf, stamp) })
                }
            }
        })?;
        let ib = inbox.clone();
        node.advertise_service::<std_srvs::Empty>("~clear_costmaps", move |_req| {
            ib.lock().unwrap_or_else(|e| e.into_inner()).clear = true;
            Ok(std_srvs::EmptyResponse {})
        })?;
    }

    // The fetch mission (~fetch action, ~command topic) drives through this executive.
    let fetch = super::fetch_server::start(super::fetch_server::FetchSetup {
        node: node.clone(),
        params: params.clone(),
        costmap: shared_costmap.clone(),
        tf: tf.clone(),
        global_frame: gframe.clone(),
        base_frame: base_frame.clone(),
        tf_tolerance: tol,
        planner: pcfg,
    })?;

    // dynamic_reconfigure: the servers of move_base, its planners, costmaps and layers.
    let reconf = NavReconfigure::start(node, &params, &stack)?;
    eprintln!("ferrobase move_base: dynamic_reconfigure at {}", reconf.namespaces().join(", "));
    let mut current = stack.clone();

    let mut action: SimpleActionServerCore<mbm::MoveBaseGoal> = SimpleActionServerCore::new(&node.name);
    let freshness_sources: Vec<(String, f64)> = all_sources.iter().map(|s| (s.0.clone(), s.3)).collect();
    let mut fresh = Freshness::new(mb.sensor_timeout, &freshness_sources);
    let mut held: Option<String> = None;
    let mut last_status = 0.0f64;
    let mut last_global = -1.0f64;
    let (mut last_gpub, mut last_lpub) = (-1.0f64, -1.0f64);
    let mut last_plan_sig: PlanSignature = (0, None, None);
    // costmap_2d starts a costmap once each of its static layers has its first map.
    let mut map_received = global.has_all_maps();
    eprintln!("ferrobase move_base: {} up ({gname}, {lname}), waiting for the map and tf", node.name);
    // Cycles on the node's clock, as ros::Rate: with simulated time the loop waits for /clock.
    let mut next_tick = clock.steady();
    let mut jumps = clock.jumps();
    let mut waiting_for_clock = false;
    while !node.is_shutdown() {
        // Absolute deadlines, as ros::Rate: a late wake-up is made up, the rate does not drift.
        next_tick += dt;
        let now_s = clock.steady();
        if next_tick + dt < now_s {
            next_tick = now_s; // more than a cycle behind: start over rather than burst
        }
        if !clock.has_time() {
            // Simulated time before the first /clock: no cycle can run.
            wait_for_clock(&clock, node, &cmd, &mut waiting_for_clock, next_tick, dt);
            continue;
        }
        if clock.jumps() != jumps {
            // Time went backwards (a bag played again, a simulator reset): what is stamped on the
            // old timeline goes (tf2 clears its buffer the same way), and the goal with it.
            jumps = clock.jumps();
            tf.lock().unwrap_or_else(|e| e.into_inner()).clear();
            fresh = Freshness::new(mb.sensor_timeout, &freshness_sources);
            (last_status, last_global, last_gpub, last_lpub) = (f64::NEG_INFINITY, -1.0, -1.0, -1.0);
            next_tick = clock.steady();
            let text = "time jumped back (simulated time restarted): goal aborted";
            eprintln!("ferrobase {}: {text}; tf buffer cleared", node.name);
            if let Some(out) = exec.cancel() {
                cmd.send(out.cmd.unwrap_or(Twist2::ZERO));
            }
            if action.is_active() {
                if let Ok(s) = action.set_aborted(text) {
                    result_pub.publish(&result_msg(&s, clock.now()));
                }
            }
            action.forget_timeline();
        }
        // Parameters changed through dynamic_reconfigure since the last cycle.
        if let Some(next) = reconf.poll() {
            match next {
                Ok(new) => {
                    let mut run =
                        Running { exec: &mut exec, global: &mut global, local: &mut local, kin: kin.clone(), limits };
                    let done = apply(&current, &new, &mut run);
                    (mb, gcfg, lcfg) = (new.move_base.clone(), new.global_costmap.clone(), new.local_costmap.clone());
                    tol = gcfg.transform_tolerance;
                    dt = 1.0 / mb.controller_frequency.max(0.1);
                    cmd.set_period(Duration::from_secs_f64(dt), mb.watchdog_periods);
                    *planner_for_service.lock().unwrap_or_else(|e| e.into_inner()) =
                        PotentialPlanner::new(new.planner.clone());
                    if !done.is_empty() {
                        eprintln!("ferrobase {}: reconfigured: {}", node.name, done.join("; "));
                    }
                    current = new;
                }
                Err(e) => eprintln!("ferrobase {}: reconfiguration not applied: {e}", node.name),
            }
        }
        cmd.begin_cycle(exec.goal().is_some());
        let now_wall = clock.now_secs();
        let elapsed = clock.steady();
        let mut ib = std::mem::take(&mut *inbox.lock().unwrap_or_else(|e| e.into_inner()));
        {
            let mut i = inbox.lock().unwrap_or_else(|e| e.into_inner());
            i.twist = ib.twist;
            i.odom_stamp = ib.odom_stamp;
            i.odom_arrival = ib.odom_arrival;
        }
        if let Some(t) = ib.odom_arrival {
            fresh.odom_arrived(t);
        }
        // A command owed to the base this cycle (the zero of a goal that ended outside `tick`),
        // sent unless the cycle commands something newer.
        let mut owed: Option<Twist2> = None;
        if static_maps.apply(&mut global, &mut local) {
            map_received = global.has_all_maps();
        }
        // Robot pose from tf (and when its transform last changed, for staleness).
        let pose = {
            let b = tf.lock().unwrap_or_else(|e| e.into_inner());
            b.lookup_with_tolerance(&gframe, &base_frame, None, tol).map(|iso| {
                let t = iso.translation.vector;
                let (_, _, yaw) = iso.rotation.euler_angles();
                let latest = b.latest_common_time(&gframe, &base_frame).ok().flatten();
                fresh.pose_seen(latest, clock.steady());
                (Pose2::new(t.x, t.y, yaw), latest.unwrap_or(now_wall))
            })
        };
        // Observations into the costmaps.
        for (source, scan, arrival) in ib.scans.drain(..) {
            let frame = sensor_frame(&mut global, &mut local, &source, &scan.header.frame_id);
            let b = tf.lock().unwrap_or_else(|e| e.into_inner());
            let stamp = scan.header.stamp.to_secs_f64();
            let Ok(iso) = b.lookup_with_tolerance(&gframe, &frame, Some(stamp), tol) else { continue };
            let t = iso.translation.vector;
            let (_, _, yaw) = iso.rotation.euler_angles();
            let cs = CmScan {
                angle_min: scan.angle_min,
                angle_increment: scan.angle_increment,
                range_min: scan.range_min,
                range_max: scan.range_max,
                ranges: scan.ranges,
            };
            let sp = SensorPose { x: t.x, y: t.y, z: t.z, yaw };
            for cm in [&mut global, &mut local] {
                if let Some(cfg) = cm.source_config(&source) {
                    let obs = Observation::from_scan(&cs, sp, &cfg);
                    if cm.add_observation(&source, stamp, obs).is_ok() {
                        fresh.source_used(&source, arrival);
                    }
                }
            }
        }
        for (source, cloud, arrival) in ib.clouds.drain(..) {
            let frame = sensor_frame(&mut global, &mut local, &source, &cloud.header.frame_id);
            let b = tf.lock().unwrap_or_else(|e| e.into_inner());
            let stamp = cloud.header.stamp.to_secs_f64();
            let Ok(iso) = b.lookup_with_tolerance(&gframe, &frame, Some(stamp), tol) else { continue };
            drop(b);
            let pts = match cloud_points(&cloud) {
                Ok(p) => p,
                Err(e) => {
                    eprintln!("ferrobase move_base: ignoring a PointCloud2 on {source}: {e}");
                    continue;
                }
            };
            let o = iso.translation.vector;
            for cm in [&mut global, &mut local] {
                if let Some(cfg) = cm.source_config(&source) {
                    let points = pts
                        .iter()
                        .map(|p| iso * nalgebra::Point3::new(p[0] as f64, p[1] as f64, p[2] as f64))
                        .filter(|p| p.z >= cfg.min_obstacle_height && p.z <= cfg.max_obstacle_height)
                        .map(|p| [p.x, p.y, p.z])
                        .collect();
                    let obs = Observation {
                        origin: [o.x, o.y, o.z],
                        points,
                        obstacle_range: cfg.obstacle_range,
                        raytrace_range: cfg.raytrace_range,
                    };
                    if cm.add_observation(&source, stamp, obs).is_ok() {
                        fresh.source_used(&source, arrival);
                    }
                }
            }
        }
        if ib.clear {
            global.reset_layers();
            local.reset_layers();
        }
        // A new footprint: padded, into the costmap's layers (inflation recomputes its radii) and,
        // for the local costmap, the controller's collision checks, from this cycle on.
        for (k, polygon) in ib.footprints.iter_mut().enumerate() {
            let Some(polygon) = polygon.take() else { continue };
            let (name, cm, padding) = if k == 0 {
                ("global", &mut global, gcfg.footprint_padding)
            } else {
                ("local", &mut local, lcfg.footprint_padding)
            };
            let points: Vec<Point2> = polygon.points.iter().map(|p| Point2::new(p.x as f64, p.y as f64)).collect();
            match Footprint::from_polygon(&points, padding) {
                Ok(fp) => {
                    eprintln!(
                        "ferrobase {}: {name}_costmap footprint of {} points (inscribed radius {:.3} m)",
                        node.name,
                        points.len(),
                        fp.inscribed_radius()
                    );
                    if k == 1 {
                        exec.set_footprint(fp.clone());
                    }
                    cm.set_footprint(fp);
                }
                Err(e) => eprintln!("ferrobase {}: ignoring a {name}_costmap footprint: {e}", node.name),
            }
        }
        if let Ok((pose, _)) = pose {
            let _ = local.update_map(pose, now_wall);
            if map_received && (elapsed - last_global >= 1.0 / gcfg.update_frequency.max(0.1) || last_global < 0.0) {
                let _ = global.update_map(pose, now_wall);
                last_global = elapsed;
                *shared_costmap.lock().unwrap_or_else(|e| e.into_inner()) = Some(global.master().clone());
            }
        }

        // Goals and cancels.
        let publish_results = |events: Vec<ActionEvent>| {
            for e in events {
                if let ActionEvent::Result(s) = e {
                    result_pub.publish(&result_msg(&s, clock.now()));
                }
            }
        };
        for g in ib.goals.drain(..) {
            let id = GoalId { id: g.goal_id.id.clone(), stamp: g.goal_id.stamp.to_secs_f64() };
            publish_results(action.on_goal(id, g.goal, now_wall));
        }
        for c in ib.cancels.drain(..) {
            publish_results(action.on_cancel(GoalId { id: c.id, stamp: c.stamp.to_secs_f64() }, now_wall));
        }
        if action.is_preempt_requested() && !action.is_new_goal_available() {
            if let Some(out) = exec.cancel() {
                owed = out.cmd.or(Some(Twist2::ZERO));
            }
            if let Ok(s) = action.set_preempted("preempted") {
                result_pub.publish(&result_msg(&s, clock.now()));
            }
        }
        if action.is_new_goal_available() {
            if let Some(acc) = action.accept_new_goal(now_wall) {
                publish_results(acc.events);
                let goal = acc.goal;
                let tp = &goal.target_pose;
                let g = Pose2::new(tp.pose.position.x, tp.pose.position.y, tp.pose.orientation.yaw());
                let frame = if tp.header.frame_id.is_empty() {
                    gframe.clone()
                } else {
                    tp.header.frame_id.trim_start_matches('/').to_string()
                };
                let g = if frame != gframe {
                    let b = tf.lock().unwrap_or_else(|e| e.into_inner());
                    match b.lookup_with_tolerance(&gframe, &frame, None, tol) {
                        Ok(iso) => {
                            let p = iso * nalgebra::Point3::new(g.x, g.y, 0.0);
                            let (_, _, yaw) = iso.rotation.euler_angles();
                            Some(Pose2::new(p.x, p.y, g.yaw + yaw))
                        }
                        Err(e) => {
                            drop(b);
                            // The previous goal was preempted by this one (actionlib says so):
                            // stop driving to it. (move_base would drive to the untransformed
                            // pose, taken as if it were in its global frame.)
                            fetch.external_goal();
                            if let Some(prev) = exec.cancel() {
                                owed = prev.cmd.or(Some(Twist2::ZERO));
                            }
                            let text =
                                format!("Failed to transform the goal pose from {frame} into the {gframe} frame: {e}");
                            eprintln!("ferrobase move_base: {text}");
                            if let Ok(s) = action.set_aborted(&text) {
                                result_pub.publish(&result_msg(&s, clock.now()));
                            }
                            None
                        }
                    }
                } else {
                    Some(g)
                };
                if let Some(g) = g {
                    goal_pub.publish(&pose_stamped(g, &gframe, clock.now()));
                    fetch.external_goal();
                    if let Some(prev) = exec.set_goal(g, None, now_wall) {
                        // The replaced goal's zero, unless this cycle commands the new goal.
                        owed = prev.cmd.or(owed);
                        if let Some(Outcome::Aborted(t)) = prev.outcome {
                            if let Ok(s) = action.set_aborted(&t) {
                                result_pub.publish(&result_msg(&s, clock.now()));
                            }
                        }
                    }
                }
            }
        }

        // Without the robot's pose no cycle can run: hold (zero every cycle while a goal is on).
        let (pose, pose_stamp) = match pose {
            Ok(p) => p,
            Err(e) => {
                let out = exec.hold(now_wall, &format!("no transform {gframe} → {base_frame}: {e}"));
                report_hold(&node.name, &mut held, &out);
                if let Some(Outcome::Aborted(text)) = &out.outcome {
                    if let Ok(s) = action.set_aborted(text) {
                        result_pub.publish(&result_msg(&s, clock.now()));
                    }
                }
                if let Some(c) = out.cmd.or(owed) {
                    cmd.send(c);
                }
                if elapsed - last_status >= 0.2 {
                    publish_status(&status_pub, &action, now_wall);
                    last_status = elapsed;
                }
                wait_for_clock(&clock, node, &cmd, &mut waiting_for_clock, next_tick, dt);
                continue;
            }
        };

        // A fetch mission's goal or stop (a mission goal preempts a move_base goal).
        fetch.set_pose(pose);
        let link = fetch.before_tick(&mut exec, now_wall);
        if link.started && action.is_active() {
            if let Ok(s) = action.set_preempted("preempted by a fetch mission") {
                result_pub.publish(&result_msg(&s, clock.now()));
            }
        }
        owed = link.cmd.or(owed);

        // One control cycle on fresh data; on stale data (by arrival time) a hold: zero every
        // cycle while a goal is on, and the reason as status.
        let out = match fresh.stale(clock.steady()) {
            None => {
                let mut inputs =
                    Inputs { now: now_wall, pose, pose_stamp, twist: ib.twist, global: &mut global, local: &mut local };
                exec.tick(&mut inputs)
            }
            Some(why) => exec.hold(now_wall, &why),
        };
        report_hold(&node.name, &mut held, &out);
        fetch.after_tick(&out, pose);
        if let Some(c) = out.cmd.or(owed) {
            cmd.send(c);
        }
        let stamp = clock.now();
        if action.is_active() {
            let fb = mbm::MoveBaseActionFeedback {
                header: header("", stamp),
                status: status_of(&action, now_wall),
                feedback: mbm::MoveBaseFeedback { base_position: pose_stamped(pose, &gframe, stamp) },
            };
            feedback_pub.publish(&fb);
        }
        match &out.outcome {
            Some(Outcome::Succeeded) => {
                if let Ok(s) = action.set_succeeded("Goal reached.") {
                    result_pub.publish(&result_msg(&s, clock.now()));
                }
            }
            Some(Outcome::Aborted(text)) => {
                if let Ok(s) = action.set_aborted(text) {
                    result_pub.publish(&result_msg(&s, clock.now()));
                }
            }
            Some(Outcome::Preempted) | None => {}
        }
        if elapsed - last_status >= 0.2 {
            publish_status(&status_pub, &action, now_wall);
            last_status = elapsed;
        }
        // Costmaps as costmap_2d publishes them: every 1/publish_frequency (latched, so a new
        // subscriber gets the last one), and once as soon as there is one even when
        // publish_frequency is 0 (costmap_2d sends the full map to each new subscriber).
        if map_received {
            for (pub_, upd_pub, cm, cfg, last, fp_pub) in [
                (&gcost_pub, &gupd_pub, &global, &gcfg, &mut last_gpub, &gfp_pub),
                (&lcost_pub, &lupd_pub, &local, &lcfg, &mut last_lpub, &lfp_pub),
            ] {
                let pf = cfg.publish_frequency;
                if *last < 0.0 || (pf > 0.0 && elapsed - *last >= 1.0 / pf) {
                    let full = costmap_msg(cm, &cfg.global_frame, stamp);
                    // A rolling window moves its origin: only a full costmap says where it is now.
                    if *last < 0.0 || cfg.always_send_full_costmap || cm.is_rolling() {
                        pub_.publish(&full);
                    } else {
                        upd_pub.publish(&map_msgs::OccupancyGridUpdate {
                            header: full.header.clone(),
                            x: 0,
                            y: 0,
                            width: full.info.width,
                            height: full.info.height,
                            data: full.data,
                        });
                    }
                    fp_pub.publish(&footprint_msg(cm, pose, &cfg.global_frame, stamp));
                    *last = elapsed;
                }
            }
        }
        // The local plan: the commanded twist rolled out over 1.5 s, as the controller scored it.
        if let Some(c) = out.cmd.filter(|_| exec.goal().is_some()) {
            let mut p = pose;
            let mut traj = vec![p];
            for _ in 0..15 {
                let (sn, cs) = p.yaw.sin_cos();
                p = Pose2::new(
                    p.x + (cs * c.vx - sn * c.vy) * 0.1,
                    p.y + (sn * c.vx + cs * c.vy) * 0.1,
                    p.yaw + c.wz * 0.1,
                );
                traj.push(p);
            }
            dwa_local_pub.publish(&path_msg(&traj, &gframe, stamp));
        }
        // The global plan whenever it changes.
        let plan = exec.plan();
        let sig = (plan.len(), plan.first().map(|p| (p.x, p.y)), plan.last().map(|p| (p.x, p.y)));
        if exec.goal().is_some() && sig != last_plan_sig {
            let p = path_msg(plan, &gframe, stamp);
            plan_pub.publish(&p);
            dwa_global_pub.publish(&p);
            last_plan_sig = sig;
        }
        wait_for_clock(&clock, node, &cmd, &mut waiting_for_clock, next_tick, dt);
    }
    // Dropping `cmd` sends the last zero and waits for it to be written.
    drop(cmd);
    Ok(())
}

/// Says when the robot is stopped for stale or missing data, and when it is released.
fn report_hold(node: &str, held: &mut Option<String>, out: &crate::navigation::Output) {
    let now_held = out.status.strip_prefix("stopped: ").map(str::to_string);
    match (held.is_some(), &now_held) {
        (false, Some(why)) => eprintln!("ferrobase {node}: stopping the robot: {why}"),
        (true, None) => eprintln!("ferrobase {node}: inputs are fresh again"),
        _ => {}
    }
    *held = now_held;
}

fn publish_status(p: &Publisher<am::GoalStatusArray>, action: &SimpleActionServerCore<mbm::MoveBaseGoal>, now: f64) {
    p.publish(&am::GoalStatusArray {
        header: header("", Time::from_secs_f64(now)),
        status_list: action
            .status_list(now)
            .into_iter()
            .map(|e| am::GoalStatus {
                goal_id: am::GoalID { stamp: Time::from_secs_f64(e.goal_id.stamp), id: e.goal_id.id },
                status: e.status,
                text: e.text,
            })
            .collect(),
    });
}

/// The frame an observation source's readings are in: its `sensor_frame` if set (costmap_2d's
/// override), else the message's own frame.
fn sensor_frame(global: &mut LayeredCostmap, local: &mut LayeredCostmap, source: &str, header_frame: &str) -> String {
    let configured = global.source_config(source).or_else(|| local.source_config(source)).map(|c| c.sensor_frame);
    match configured {
        Some(f) if !f.trim().is_empty() => f.trim_start_matches('/').to_string(),
        _ => header_frame.to_string(),
    }
}

/// The finite (x, y, z) points of a little-endian PointCloud2 with float32 x, y, z fields.
pub fn cloud_points(c: &sm::PointCloud2) -> Result<Vec<[f32; 3]>, String> {
    if c.is_bigendian {
        return Err("big-endian clouds are not supported".into());
    }
    let off = |name: &str| -> Result<usize, String> {
        let f = c.fields.iter().find(|f| f.name == name).ok_or_else(|| format!("no {name} field"))?;
        if f.datatype != sm::PointField::FLOAT32 {
            return Err(format!("field {name} is not float32"));
        }
        Ok(f.offset as usize)
    };
    let (ox, oy, oz) = (off("x")?, off("y")?, off("z")?);
    let (step, row) = (c.point_step as usize, c.row_step as usize);
    if step < 12 || ox.max(oy).max(oz) + 4 > step {
        return Err(format!("point_step {step} too small for its fields"));
    }
    let rows = c.height as usize;
    let cols = c.width as usize;
    if rows == 0 || cols == 0 {
        return Ok(Vec::new());
    }
    // Checked, so that no header makes the need wrap (an empty cloud is not walked row by row).
    let need = cols
        .checked_mul(step)
        .filter(|&row_bytes| row >= row_bytes)
        .and_then(|row_bytes| (rows - 1).checked_mul(row)?.checked_add(row_bytes));
    if !matches!(need, Some(n) if c.data.len() >= n) {
        return Err(format!("{} data bytes for {rows}x{cols} points of {step} bytes (row_step {row})", c.data.len()));
    }
    let f = |b: &[u8], o: usize| f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]);
    let mut out = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for k in 0..cols {
            let p = &c.data[r * row + k * step..][..step];
            let v = [f(p, ox), f(p, oy), f(p, oz)];
            if v.iter().all(|x| x.is_finite()) {
                out.push(v);
            }
        }
    }
    Ok(out)
}

/// Waits for the next cycle at `t` on the node's clock. With simulated time that does not get
/// there within two cycles of wall time (at least 0.1 s) (`/clock` stopped, or not published yet), the robot is stopped
/// and stays stopped, and the node says why once; the wait goes on until the clock moves, the
/// clock jumps back or the node shuts down.
fn wait_for_clock(clock: &RosClock, node: &Node, cmd: &CmdVel, waiting: &mut bool, t: f64, dt: f64) {
    let stall = Duration::from_secs_f64((2.0 * dt).clamp(0.1, 1.0));
    loop {
        match clock.wait_until(t, stall, &|| node.is_shutdown()) {
            Wait::Stalled => {
                if cmd.last() != Twist2::ZERO {
                    cmd.send(Twist2::ZERO);
                }
                // The robot is held at zero: no cycle is overrunning.
                cmd.begin_cycle(false);
                if !*waiting {
                    *waiting = true;
                    let what = if clock.has_time() { "stands still" } else { "has not started (no /clock yet)" };
                    eprintln!("ferrobase {}: simulated time {what}: holding the robot at zero velocity", node.name);
                }
            }
            Wait::Reached | Wait::JumpedBack | Wait::Stopped => {
                if std::mem::take(waiting) {
                    eprintln!("ferrobase {}: simulated time runs again", node.name);
                }
                return;
            }
        }
    }
}

fn status_of(a: &SimpleActionServerCore<mbm::MoveBaseGoal>, now: f64) -> am::GoalStatus {
    let list = a.status_list(now);
    let cur = a.current().cloned();
    let e = list.into_iter().find(|e| Some(&e.goal_id) == cur.as_ref());
    match e {
        Some(e) => am::GoalStatus {
            goal_id: am::GoalID { stamp: Time::from_secs_f64(e.goal_id.stamp), id: e.goal_id.id },
            status: e.status,
            text: e.text,
        },
        None => am::GoalStatus::default(),
    }
}

fn result_msg(s: &super::action::StatusEntry, stamp: Time) -> mbm::MoveBaseActionResult {
    mbm::MoveBaseActionResult {
        header: header("", stamp),
        status: am::GoalStatus {
            goal_id: am::GoalID { stamp: Time::from_secs_f64(s.goal_id.stamp), id: s.goal_id.id.clone() },
            status: s.status,
            text: s.text.clone(),
        },
        result: mbm::MoveBaseResult {},
    }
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
    fn costmap_values_are_translated_as_costmap_2d_publishes_them() {
        assert_eq!(cost_translation(0), 0);
        assert_eq!(cost_translation(1), 1);
        assert_eq!(cost_translation(252), 98);
        assert_eq!(cost_translation(253), 99);
        assert_eq!(cost_translation(254), 100);
        assert_eq!(cost_translation(255), -1);
        assert_eq!(cost_translation(128), (1 + 97 * 127 / 251) as i8);
    }

    #[test]
    fn point_clouds_are_read_and_bad_ones_refused() {
        let field = |name: &str, offset| sm::PointField {
            name: name.into(),
            offset,
            datatype: sm::PointField::FLOAT32,
            count: 1,
        };
        let mut data = Vec::new();
        for p in [[1.0f32, 2.0, 0.5, 9.0], [f32::NAN, 0.0, 0.0, 0.0], [3.0, -1.0, 0.1, 0.0]] {
            for v in p {
                data.extend_from_slice(&v.to_le_bytes());
            }
        }
        let mut c = sm::PointCloud2 {
            height: 1,
            width: 3,
            fields: vec![field("x", 0), field("y", 4), field("z", 8)],
            point_step: 16,
            row_step: 48,
            data,
            ..Default::default()
        };
        assert_eq!(cloud_points(&c).unwrap(), vec![[1.0, 2.0, 0.5], [3.0, -1.0, 0.1]]);
        c.width = 4;
        assert!(cloud_points(&c).unwrap_err().contains("data bytes"));
        c.width = 3;
        c.fields.pop();
        assert!(cloud_points(&c).unwrap_err().contains("no z"));
    }
}
