//! The fetch server of the move_base node: the `~fetch` action (`ferrobase_msgs/Fetch`) and the
//! `~command` topic (`std_msgs/String`, recognised speech; a new command preempts a running
//! mission), running [`run_fetch`] in-process against the node's own global costmap, planner,
//! localisation and executive.
//!
//! Threads: the control loop keeps its rate and only exchanges goals with the mission through a
//! [`NavLink`]; a server thread runs the actionlib state machine ([`SimpleActionServerCore`]) and
//! publishes status, feedback and results; a mission thread loads the MACK knowledge and CNN once
//! and runs one mission at a time, with the pipeline the knowledge was built for (RGB-D proposals
//! and the crop encoder, or sliding windows and RoI pooling). If the knowledge or the weights cannot be loaded, move_base
//! still runs and every fetch goal is aborted with the reason.

use super::action::{ActionEvent, GoalId, SimpleActionServerCore, StatusEntry};
use super::camera::{color_image, depth_image, intrinsics, mount_from_tf, CameraError};
use super::fetch_params::FetchParams;
use super::msgs::Time;
use super::msgs::{actionlib_msgs as am, ferrobase_msgs as fm, geometry_msgs as gm, sensor_msgs as sm, std_msgs};
use super::node::{Node, NodeError};
use super::tcpros::Publisher;
use super::tf::TfBuffer;
use super::time::RosClock;
use crate::costmap::Costmap;
use crate::fetch::{run_fetch, Arrival, Feedback, FetchEnv, FetchReport};
use crate::geometry::Pose2;
use crate::mack::default_knowledge_path;
use crate::mack::Knowledge;
use crate::mack::{CnnEncoder, CropEncoder, MatchConfig, Matcher, RegionEncoder, RgbdMatcher, SlidingWindows};
use crate::navigation::{Executive, Outcome, Output};
use crate::perception::ProposalConfig;
use crate::perception::RgbdCapture;
use crate::planning::{CancelToken, PlannerConfig, PotentialPlanner};
use crate::sync::LockExt;
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.locked()
}

#[derive(Default)]
struct LinkState {
    pose: Option<Pose2>,
    next_seq: u64,
    request: Option<(u64, Pose2, Option<f64>)>,
    stop: bool,
    active: Option<u64>,
    last_pose: Option<Pose2>,
    driven: f64,
    done: Option<(u64, Arrival)>,
}

/// The mission's line to the control loop: goals for the node's executive, their outcomes, the
/// robot's pose.
#[derive(Default)]
pub struct NavLink {
    state: Mutex<LinkState>,
    cv: Condvar,
}

/// What [`NavLink::before_tick`] did.
#[derive(Debug, Default)]
pub struct LinkTick {
    /// A mission goal was handed to the executive (a running move_base goal must be preempted).
    pub started: bool,
    /// Command this now (zero velocity on a stop).
    pub cmd: Option<crate::geometry::Twist2>,
}

impl NavLink {
    fn finish(s: &mut LinkState, seq: u64, reached: bool, reason: String) {
        s.done = Some((seq, Arrival { reached, reason, driven_m: s.driven }));
        if s.active == Some(seq) {
            s.active = None;
        }
    }

    /// The control loop's pose, every cycle.
    pub fn set_pose(&self, pose: Pose2) {
        lock(&self.state).pose = Some(pose);
    }

    /// Before the control cycle: a stop cancels the mission's goal (zero velocity), a new request
    /// becomes the executive's goal.
    pub fn before_tick(&self, exec: &mut Executive, now: f64) -> LinkTick {
        let mut s = lock(&self.state);
        let mut out = LinkTick::default();
        if std::mem::take(&mut s.stop) {
            // Zero velocity, unless the executive is driving someone else's (a move_base) goal.
            if let Some(seq) = s.active {
                exec.cancel();
                Self::finish(&mut s, seq, false, "stopped by the fetch mission".into());
                out.cmd = Some(crate::geometry::Twist2::ZERO);
            } else if exec.goal().is_none() {
                out.cmd = Some(crate::geometry::Twist2::ZERO);
            }
        }
        if let Some((seq, goal, tol)) = s.request.take() {
            if let Some(prev) = s.active {
                Self::finish(&mut s, prev, false, "replaced by the next mission goal".into());
            }
            // The zero of a goal this one replaces (or of this one, refused), unless the cycle
            // commands the new goal.
            if let Some(prev) = exec.set_goal(goal, tol, now) {
                out.cmd = out.cmd.or(prev.cmd);
            }
            s.driven = 0.0;
            s.last_pose = s.pose;
            if exec.goal().is_none() {
                Self::finish(&mut s, seq, false, format!("goal ({:.2}, {:.2}) refused", goal.x, goal.y));
            } else {
                s.active = Some(seq);
                out.started = true;
            }
        }
        drop(s);
        self.cv.notify_all();
        out
    }

    /// After the control cycle: the distance driven, and the end of the mission's goal.
    pub fn after_tick(&self, out: &Output, pose: Pose2) {
        let mut s = lock(&self.state);
        let Some(seq) = s.active else { return };
        if let Some(last) = s.last_pose {
            s.driven += (pose.x - last.x).hypot(pose.y - last.y);
        }
        s.last_pose = Some(pose);
        if let Some(o) = &out.outcome {
            let (reached, reason) = match o {
                Outcome::Succeeded => (true, "Goal reached.".to_string()),
                Outcome::Aborted(t) => (false, t.to_string()),
                Outcome::Preempted => (false, "preempted".to_string()),
            };
            Self::finish(&mut s, seq, reached, reason);
            drop(s);
            self.cv.notify_all();
        }
    }

    /// A move_base goal replaced the mission's goal in the executive.
    pub fn external_goal(&self) {
        let mut s = lock(&self.state);
        if let Some(seq) = s.active {
            Self::finish(&mut s, seq, false, "replaced by a move_base goal".into());
            drop(s);
            self.cv.notify_all();
        }
    }

    fn pose(&self) -> Option<Pose2> {
        lock(&self.state).pose
    }

    fn stop(&self) {
        let mut s = lock(&self.state);
        s.request = None;
        s.stop = true;
    }

    /// Sends a goal and waits for its end, the timeout or the cancel.
    fn drive(&self, goal: Pose2, tol: Option<f64>, timeout_s: f64, cancel: &CancelToken, node: &Node) -> Arrival {
        let t0 = Instant::now();
        let mut s = lock(&self.state);
        s.next_seq += 1;
        let seq = s.next_seq;
        s.request = Some((seq, goal, tol));
        loop {
            if let Some((d, a)) = &s.done {
                if *d == seq {
                    return a.clone();
                }
            }
            let why = if cancel.is_cancelled() {
                Some("cancelled".to_string())
            } else if t0.elapsed().as_secs_f64() > timeout_s {
                Some(format!("no arrival within {timeout_s:.0} s"))
            } else if node.is_shutdown() {
                Some("the node is shutting down".to_string())
            } else {
                None
            };
            if let Some(reason) = why {
                let driven_m = s.driven;
                s.request = None;
                s.stop = true;
                return Arrival { reached: false, reason, driven_m };
            }
            s = self.cv.wait_timeout(s, Duration::from_millis(50)).unwrap_or_else(|e| e.into_inner()).0;
        }
    }
}

/// The latest camera messages.
#[derive(Default)]
struct CameraInbox {
    color: Option<(sm::Image, Instant)>,
    depth: Option<(sm::Image, Instant)>,
    color_info: Option<sm::CameraInfo>,
    depth_info: Option<sm::CameraInfo>,
}

/// What the mission's [`FetchEnv`] is built from.
#[derive(Clone)]
struct EnvParts {
    node: Arc<Node>,
    link: Arc<NavLink>,
    camera: Arc<Mutex<CameraInbox>>,
    costmap: Arc<Mutex<Option<Costmap>>>,
    tf: Arc<Mutex<TfBuffer>>,
    gframe: String,
    base_frame: String,
    tf_tolerance: f64,
    params: FetchParams,
}

/// [`FetchEnv`] on the node: the executive through the [`NavLink`], the camera topics, tf.
struct RosFetchEnv {
    p: EnvParts,
    costmap: Costmap,
    t0: Instant,
}

impl RosFetchEnv {
    fn refresh(&mut self) {
        if let Some(c) = lock(&self.p.costmap).clone() {
            self.costmap = c;
        }
    }

    fn capture_frames(&self) -> Result<RgbdCapture, CameraError> {
        let p = &self.p.params;
        let asked = Instant::now();
        // Frames taken after the request: the robot has stopped, no motion blur, no old pose.
        while asked.elapsed().as_secs_f64() < p.capture_timeout {
            let c = lock(&self.p.camera);
            let fresh = |f: &Option<(sm::Image, Instant)>| f.as_ref().is_some_and(|(_, t)| *t > asked);
            if fresh(&c.color) && fresh(&c.depth) {
                break;
            }
            drop(c);
            std::thread::sleep(Duration::from_millis(20));
        }
        let c = lock(&self.p.camera);
        let missing = |what, topic: &str| CameraError::Missing { what, topic: topic.into() };
        let (color, _) = c.color.clone().ok_or_else(|| missing("colour image", &p.color_topic))?;
        let (depth, _) = c.depth.clone().ok_or_else(|| missing("depth image", &p.depth_topic))?;
        let ci = c.color_info.clone().ok_or_else(|| missing("colour camera info", &p.color_info_topic))?;
        let di = c.depth_info.clone().ok_or_else(|| missing("depth camera info", &p.depth_info_topic))?;
        drop(c);
        let now = self.p.node.now().to_secs_f64();
        for (img, topic) in [(&color, &p.color_topic), (&depth, &p.depth_topic)] {
            let age = now - img.header.stamp.to_secs_f64();
            if age > p.max_image_age {
                return Err(CameraError::Stale { topic: topic.clone(), age_s: age, max_s: p.max_image_age });
            }
        }
        let rgb = color_image(&color, &p.color_topic)?;
        let d = depth_image(&depth, &p.depth_topic)?;
        let color_intrinsics = intrinsics(&ci, &p.color_info_topic, color.width, color.height)?;
        let depth_intrinsics = intrinsics(&di, &p.depth_info_topic, depth.width, depth.height)?;
        let tf = lock(&self.p.tf);
        let base = &self.p.base_frame;
        let mount = |frame: &str| {
            let frame = frame.trim_start_matches('/');
            tf.lookup(base, frame, None).map_err(|e| CameraError::Tf {
                base: base.clone(),
                frame: frame.into(),
                reason: e.to_string(),
            })
        };
        let base_from_color = mount(&color.header.frame_id)?;
        let base_from_depth = mount(&depth.header.frame_id)?;
        // The pose when the colour image was taken, else the latest.
        let stamp = color.header.stamp.to_secs_f64();
        let at_stamp = tf.lookup_with_tolerance(&self.p.gframe, base, Some(stamp), self.p.tf_tolerance).ok();
        drop(tf);
        let robot_pose = match at_stamp {
            Some(iso) => super::tf::planar(&iso),
            None => self.pose(),
        };
        Ok(RgbdCapture {
            color: rgb,
            color_intrinsics,
            depth: d,
            depth_intrinsics,
            depth_to_color: base_from_color.inverse() * base_from_depth,
            depth_mount: mount_from_tf(&base_from_depth),
            color_mount: mount_from_tf(&base_from_color),
            robot_pose,
            stamp,
        })
    }
}

impl FetchEnv for RosFetchEnv {
    fn costmap(&self) -> &Costmap {
        &self.costmap
    }

    fn pose(&self) -> Pose2 {
        self.p.link.pose().unwrap_or_default()
    }

    fn time(&self) -> f64 {
        self.t0.elapsed().as_secs_f64()
    }

    fn navigate(
        &mut self,
        goal: Pose2,
        tolerance: Option<f64>,
        timeout_s: f64,
        cancel: &CancelToken,
    ) -> Result<Arrival, String> {
        if self.p.link.pose().is_none() {
            return Err("no robot pose (no transform to the base frame yet)".into());
        }
        // The mission's tolerance is the planner's (0: plan to the pose itself); the executive
        // takes its tolerance as the goal checker's, so 0 means move_base's configured one.
        let tolerance = tolerance.filter(|t| *t > 0.0);
        let a = self.p.link.drive(goal, tolerance, timeout_s, cancel, &self.p.node);
        self.refresh();
        Ok(a)
    }

    fn capture(&mut self) -> Result<RgbdCapture, String> {
        self.capture_frames().map_err(|e| e.to_string())
    }

    fn stop(&mut self) {
        self.p.link.stop();
    }
}

/// How long a mission waits for the first global costmap.
const COSTMAP_WAIT: Duration = Duration::from_secs(30);

struct Job {
    command: String,
    cancel: CancelToken,
}

enum MissionEvent {
    Feedback(Feedback),
    Done(Box<Result<FetchReport, String>>),
}

/// The encoder a knowledge file was built with: RoI pooling of one pass per image (with sliding
/// windows), or one crop per box (with RGB-D proposals from the camera's depth), as `ferrobase
/// fetch --proposer windows|rgbd`.
enum Encoder {
    Roi(CnnEncoder),
    Crop(CropEncoder),
}

/// Loads the knowledge and the CNN (once), then runs the jobs one after the other.
fn mission_thread(parts: EnvParts, pcfg: PlannerConfig, jobs: Receiver<Job>, events: Sender<MissionEvent>) {
    let p = parts.params.clone();
    let loaded = (|| -> Result<(Knowledge, Encoder), String> {
        let kpath = p.knowledge.clone().unwrap_or_else(default_knowledge_path);
        let k = Knowledge::load(&kpath).map_err(|e| {
            format!(
                "fetch is unavailable: knowledge {}: {e} (set ~fetch/knowledge or run `ferrobase mack build`)",
                kpath.display()
            )
        })?;
        let wpath = p.weights.clone().unwrap_or_else(crate::vision::default_weights);
        let unavailable = |e: crate::mack::MackError| {
            format!("fetch is unavailable: CNN weights {}: {e} (run scripts/setup.sh)", wpath.display())
        };
        let crop =
            CropEncoder::load(&wpath, CropEncoder::DEFAULT_INPUT, CropEncoder::DEFAULT_CONTEXT).map_err(unavailable)?;
        let enc = if k.encoder == crop.info() {
            Encoder::Crop(crop)
        } else {
            Encoder::Roi(CnnEncoder::load(&wpath, CnnEncoder::DEFAULT_LONG_SIDE).map_err(unavailable)?)
        };
        Ok((k, enc))
    })();
    match &loaded {
        Ok((k, _)) => eprintln!("ferrobase move_base: fetch ready ({} words)", k.entries.len()),
        Err(e) => eprintln!("ferrobase move_base: {e}"),
    }
    for job in jobs {
        let result = match &loaded {
            Err(e) => Err(e.clone()),
            Ok((k, enc)) => (|| {
                let windows;
                let roi_matcher;
                let rgbd_matcher;
                let matcher: &dyn crate::fetch::ObjectMatcher = match enc {
                    Encoder::Roi(e) => {
                        windows = SlidingWindows::default();
                        roi_matcher =
                            Matcher::new(e, &windows, k, MatchConfig::default()).map_err(|e| e.to_string())?;
                        &roi_matcher
                    }
                    Encoder::Crop(e) => {
                        windows = SlidingWindows::coarse();
                        rgbd_matcher = RgbdMatcher {
                            matcher: Matcher::new(e, &windows, k, MatchConfig::default()).map_err(|e| e.to_string())?,
                            proposals: ProposalConfig::default(),
                        };
                        &rgbd_matcher
                    }
                };
                // A goal sent as the node comes up waits for the first global costmap.
                let t = Instant::now();
                let costmap = loop {
                    if let Some(c) = lock(&parts.costmap).clone() {
                        break c;
                    }
                    if job.cancel.is_cancelled() || t.elapsed() > COSTMAP_WAIT || parts.node.is_shutdown() {
                        return Err(format!(
                            "no global costmap after {:.0} s (is the map published?)",
                            t.elapsed().as_secs_f64()
                        ));
                    }
                    std::thread::sleep(Duration::from_millis(100));
                };
                let mut env = RosFetchEnv { p: parts.clone(), costmap, t0: Instant::now() };
                let mut planner = PotentialPlanner::new(pcfg.clone());
                let ev = events.clone();
                let mut fb = move |f: &Feedback| {
                    let _ = ev.send(MissionEvent::Feedback(f.clone()));
                };
                run_fetch(&job.command, &mut env, k, matcher, &mut planner, &p.rooms, &p.mission, &job.cancel, &mut fb)
                    .map_err(|e| e.to_string())
            })(),
        };
        if events.send(MissionEvent::Done(Box::new(result))).is_err() {
            return;
        }
    }
}

#[derive(Default)]
struct ServerInbox {
    goals: Vec<fm::FetchActionGoal>,
    cancels: Vec<am::GoalID>,
}

fn header(stamp: Time) -> std_msgs::Header {
    std_msgs::Header { seq: 0, stamp, frame_id: String::new() }
}

fn status_msg(e: &StatusEntry) -> am::GoalStatus {
    am::GoalStatus {
        goal_id: am::GoalID { stamp: Time::from_secs_f64(e.goal_id.stamp), id: e.goal_id.id.clone() },
        status: e.status,
        text: e.text.clone(),
    }
}

fn pose_msg(xy_yaw: Option<[f64; 3]>, frame: &str, stamp: Time) -> gm::PoseStamped {
    let Some([x, y, yaw]) = xy_yaw else { return gm::PoseStamped::default() };
    gm::PoseStamped {
        header: std_msgs::Header { seq: 0, stamp, frame_id: frame.into() },
        pose: gm::Pose { position: gm::Point { x, y, z: 0.0 }, orientation: gm::Quaternion::from_yaw(yaw) },
    }
}

/// The result message of a report (object pose: the projected target, facing along the approach).
fn fetch_result(report: Option<&FetchReport>, reason: &str, frame: &str, stamp: Time) -> fm::FetchResult {
    let Some(r) = report else {
        return fm::FetchResult { reason: reason.into(), ..Default::default() };
    };
    let yaw = r.approach_pose.map_or(0.0, |a| a[2]);
    fm::FetchResult {
        success: r.success,
        object_pose: pose_msg(r.target_map_xy.map(|[x, y]| [x, y, yaw]), frame, stamp),
        approach_pose: pose_msg(r.approach_pose, frame, stamp),
        reason: reason.into(),
    }
}

struct Server {
    action: SimpleActionServerCore<fm::FetchGoal>,
    status_pub: Publisher<am::GoalStatusArray>,
    feedback_pub: Publisher<fm::FetchActionFeedback>,
    result_pub: Publisher<fm::FetchActionResult>,
    frame: String,
    clock: Arc<RosClock>,
}

impl Server {
    fn publish_result(&self, s: &StatusEntry, result: fm::FetchResult) {
        let header = header(self.clock.now());
        self.result_pub.publish(&fm::FetchActionResult { header, status: status_msg(s), result });
    }

    fn publish_events(&self, events: Vec<ActionEvent>) {
        for e in events {
            if let ActionEvent::Result(s) = e {
                let reason = s.text.clone();
                self.publish_result(&s, fetch_result(None, &reason, &self.frame, self.clock.now()));
            }
        }
    }

    fn publish_status(&self, now: f64) {
        self.status_pub.publish(&am::GoalStatusArray {
            header: header(self.clock.now()),
            status_list: self.action.status_list(now).iter().map(status_msg).collect(),
        });
    }

    fn current_status(&self) -> am::GoalStatus {
        self.action.current_status().as_ref().map(status_msg).unwrap_or_default()
    }
}

/// The actionlib side: goals, cancels and commands in; missions out; status, feedback, results.
fn server_thread(
    node: Arc<Node>,
    inbox: Arc<Mutex<ServerInbox>>,
    mut srv: Server,
    jobs: Sender<Job>,
    events: Receiver<MissionEvent>,
) {
    let mut running: Option<CancelToken> = None;
    let mut last_status = Instant::now() - Duration::from_secs(1);
    // Time going backwards (simulated time restarted) ends a running mission; the action server
    // then forgets the old timeline's stamps (see `forget_timeline`).
    let mut jumps = node.clock().jumps();
    let mut forget_when_done = false;
    while !node.is_shutdown() {
        let now = node.now().to_secs_f64();
        if node.clock().jumps() != jumps {
            jumps = node.clock().jumps();
            match &running {
                Some(cancel) => {
                    eprintln!("ferrobase move_base: time jumped back: stopping the fetch mission");
                    cancel.cancel();
                    forget_when_done = true;
                }
                None => srv.action.forget_timeline(),
            }
        }
        let ib = std::mem::take(&mut *lock(&inbox));
        let mut changed = !ib.goals.is_empty() || !ib.cancels.is_empty();
        for g in ib.goals {
            let id = GoalId { id: g.goal_id.id, stamp: g.goal_id.stamp.to_secs_f64() };
            let ev = srv.action.on_goal(id, g.goal, now);
            srv.publish_events(ev);
        }
        for c in ib.cancels {
            let ev = srv.action.on_cancel(GoalId { id: c.id, stamp: c.stamp.to_secs_f64() }, now);
            srv.publish_events(ev);
        }
        if srv.action.is_preempt_requested() {
            match &running {
                Some(cancel) => cancel.cancel(), // the mission stops the robot and reports
                None if srv.action.is_active() && !srv.action.is_new_goal_available() => {
                    if let Ok(s) = srv.action.set_preempted("preempted") {
                        srv.publish_result(&s, fetch_result(None, "preempted", &srv.frame, node.now()));
                    }
                    changed = true;
                }
                None => {}
            }
        }
        for ev in events.try_iter() {
            match ev {
                MissionEvent::Feedback(f) => {
                    if srv.action.is_active() {
                        let feedback = fm::FetchFeedback {
                            stage: f.stage.name().into(),
                            keypoint: f.keypoint.map_or(-1, |k| k as i32),
                            s_max: f.s_max.unwrap_or(f32::NAN),
                            text: f.text,
                        };
                        srv.feedback_pub.publish(&fm::FetchActionFeedback {
                            header: header(node.now()),
                            status: srv.current_status(),
                            feedback,
                        });
                    }
                }
                MissionEvent::Done(r) => {
                    running = None;
                    changed = true;
                    let (report, reason) = match &*r {
                        Ok(rep) => (Some(rep), rep.reason.clone()),
                        Err(e) => (None, e.clone()),
                    };
                    let result = fetch_result(report, &reason, &srv.frame, node.now());
                    let end = if srv.action.is_preempt_requested() {
                        srv.action.set_preempted(&reason)
                    } else if report.is_some_and(|r| r.success) {
                        srv.action.set_succeeded(&reason)
                    } else {
                        srv.action.set_aborted(&reason)
                    };
                    if let Ok(s) = end {
                        srv.publish_result(&s, result);
                    }
                    if std::mem::take(&mut forget_when_done) {
                        srv.action.forget_timeline();
                    }
                }
            }
        }
        if running.is_none() && srv.action.is_new_goal_available() {
            if let Some(acc) = srv.action.accept_new_goal(now) {
                srv.publish_events(acc.events);
                changed = true;
                let cancel = CancelToken::new();
                eprintln!("ferrobase move_base: fetch '{}'", acc.goal.command);
                if jobs.send(Job { command: acc.goal.command, cancel: cancel.clone() }).is_ok() {
                    running = Some(cancel);
                } else if let Ok(s) = srv.action.set_aborted("the fetch mission thread has stopped") {
                    srv.publish_result(
                        &s,
                        fetch_result(None, "the fetch mission thread has stopped", &srv.frame, node.now()),
                    );
                }
            }
        }
        if changed || last_status.elapsed() >= Duration::from_millis(200) {
            srv.publish_status(now);
            last_status = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    if let Some(c) = running {
        c.cancel();
    }
}

/// Everything [`start`] needs from the move_base node.
pub struct FetchSetup {
    /// The node.
    pub node: Arc<Node>,
    /// Its private parameters (`~`).
    pub params: crate::params::Value,
    /// The global costmap, as the control loop last updated it.
    pub costmap: Arc<Mutex<Option<Costmap>>>,
    /// The tf buffer.
    pub tf: Arc<Mutex<TfBuffer>>,
    /// The global frame.
    pub global_frame: String,
    /// The robot base frame.
    pub base_frame: String,
    /// `transform_tolerance`, seconds.
    pub tf_tolerance: f64,
    /// The global planner's settings (approach reachability, path-length visit order).
    pub planner: PlannerConfig,
}

/// Starts the fetch server: subscriptions, publishers and its two threads. Bad `~fetch`
/// parameters do not stop the node: every fetch goal is then aborted with the reason.
pub fn start(setup: FetchSetup) -> Result<Arc<NavLink>, NodeError> {
    let node = setup.node.clone();
    let link = Arc::new(NavLink::default());
    let (params, param_error) = match FetchParams::from_params(setup.params.get("fetch")) {
        Ok(p) => {
            for w in &p.warnings {
                eprintln!("ferrobase move_base: {w}");
            }
            (p, None)
        }
        Err(e) => {
            eprintln!("ferrobase move_base: fetch is unavailable: {e}");
            let defaults = FetchParams::from_params(None).map_err(|e| NodeError::Param(e.to_string()))?;
            (defaults, Some(format!("fetch is unavailable: {e}")))
        }
    };
    let camera = Arc::new(Mutex::new(CameraInbox::default()));
    {
        let c = camera.clone();
        node.subscribe::<sm::Image>(&params.color_topic, move |m| lock(&c).color = Some((m, Instant::now())))?;
        let c = camera.clone();
        node.subscribe::<sm::Image>(&params.depth_topic, move |m| lock(&c).depth = Some((m, Instant::now())))?;
        let c = camera.clone();
        node.subscribe::<sm::CameraInfo>(&params.color_info_topic, move |m| lock(&c).color_info = Some(m))?;
        let c = camera.clone();
        node.subscribe::<sm::CameraInfo>(&params.depth_info_topic, move |m| lock(&c).depth_info = Some(m))?;
    }
    let inbox = Arc::new(Mutex::new(ServerInbox::default()));
    {
        let ib = inbox.clone();
        node.subscribe::<fm::FetchActionGoal>("~fetch/goal", move |m| lock(&ib).goals.push(m))?;
        let ib = inbox.clone();
        node.subscribe::<am::GoalID>("~fetch/cancel", move |m| lock(&ib).cancels.push(m))?;
        let (ib, clock) = (inbox.clone(), node.clock().clone());
        // Recognised speech: a goal with an empty id, stamped now (as move_base_simple/goal).
        node.subscribe::<std_msgs::String>("~command", move |m| {
            lock(&ib).goals.push(fm::FetchActionGoal {
                header: header(clock.now()),
                goal_id: am::GoalID { stamp: clock.now(), id: String::new() },
                goal: fm::FetchGoal { command: m.data },
            })
        })?;
    }
    let srv = Server {
        action: SimpleActionServerCore::new(&node.name),
        status_pub: node.advertise("~fetch/status", 5, false)?,
        feedback_pub: node.advertise("~fetch/feedback", 50, false)?,
        result_pub: node.advertise("~fetch/result", 5, false)?,
        frame: setup.global_frame.clone(),
        clock: node.clock().clone(),
    };
    let parts = EnvParts {
        node: node.clone(),
        link: link.clone(),
        camera,
        costmap: setup.costmap,
        tf: setup.tf,
        gframe: setup.global_frame,
        base_frame: setup.base_frame,
        tf_tolerance: setup.tf_tolerance,
        params,
    };
    let (job_tx, job_rx) = channel::<Job>();
    let (ev_tx, ev_rx) = channel::<MissionEvent>();
    let pcfg = setup.planner;
    let spawn_err = |e: std::io::Error| NodeError::Param(format!("starting the fetch threads: {e}"));
    match param_error {
        None => {
            std::thread::Builder::new()
                .name("fetch-mission".into())
                .spawn(move || mission_thread(parts, pcfg, job_rx, ev_tx))
                .map_err(spawn_err)?;
        }
        Some(reason) => {
            std::thread::Builder::new()
                .name("fetch-mission".into())
                .spawn(move || {
                    for _ in job_rx {
                        if ev_tx.send(MissionEvent::Done(Box::new(Err(reason.clone())))).is_err() {
                            return;
                        }
                    }
                })
                .map_err(spawn_err)?;
        }
    }
    std::thread::Builder::new()
        .name("fetch-server".into())
        .spawn(move || server_thread(node, inbox, srv, job_tx, ev_rx))
        .map_err(spawn_err)?;
    Ok(link)
}
