//! The move_base node's state and one control cycle, stage by stage: the timeline, reconfigured
//! parameters, the inbox into the costmaps, goals and cancels (`goals`), the executive's tick on
//! fresh data or a hold, and the outputs.

use super::super::action::{ActionError, SimpleActionServerCore, StatusEntry};
use super::super::fetch_server::{self, FetchSetup, NavLink};
use super::super::freshness::Freshness;
use super::super::msgs::move_base_msgs as mbm;
use super::super::nav_reconfigure::{apply, NavReconfigure, Running};
use super::super::node::{listen_tf, Node};
use super::super::static_maps::StaticMaps;
use super::super::tf::{planar, TfBuffer};
use super::super::time::Wait;
use super::inbox::{self, Inbox, SharedInbox};
use super::observe::{self, Sink};
use super::outputs::Outputs;
use super::people::{People, Targets};
use super::services::{self, Shared};
use super::setup::{self, Base};
use super::MoveBaseError;
use crate::costmap::LayeredCostmap;
use crate::geometry::{Pose2, Twist2};
use crate::navigation::{Executive, Inputs, Outcome, Output, Stack, StackConfig, StackDefaults};
use crate::params::Value;
use crate::planning::PotentialPlanner;
use crate::sync::LockExt;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Whether the cycle found simulated time restarted (jumped back).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Timeline {
    Continued,
    Restarted,
}

/// The running node: its stack, inputs, outputs and the action server.
pub(super) struct MoveBase {
    pub(super) node: Arc<Node>,
    /// The settings in force (dynamic_reconfigure compares new ones against them).
    pub(super) current: StackConfig,
    base: Base,
    pub(super) global: LayeredCostmap,
    pub(super) local: LayeredCostmap,
    pub(super) exec: Executive,
    pub(super) global_frame: String,
    base_frame: String,
    inbox: SharedInbox,
    pub(super) tf: Arc<Mutex<TfBuffer>>,
    static_maps: StaticMaps,
    shared: Shared,
    pub(super) fetch: Arc<NavLink>,
    reconf: NavReconfigure,
    pub(super) out: Outputs,
    pub(super) action: SimpleActionServerCore<mbm::MoveBaseGoal>,
    /// (source, expected_update_rate) of each observation source, for [`Freshness`].
    freshness_sources: Vec<(String, f64)>,
    pub(super) fresh: Freshness,
    /// Why the robot is held, while it is.
    held: Option<String>,
    /// When the global costmap was last updated (steady seconds; negative: never).
    pub(super) last_global: f64,
    /// costmap_2d starts a costmap once each of its static layers has its first map.
    map_received: bool,
    /// The clock's jump count at the last cycle.
    jumps: u64,
    waiting_for_clock: bool,
    /// The people tracker, when a costmap has a people layer.
    people: Option<People>,
}

impl MoveBase {
    /// Reads the parameters, builds the stack, subscribes, advertises and serves.
    pub fn start(node: &Arc<Node>) -> Result<Self, MoveBaseError> {
        let params = node.param("~").unwrap_or(Value::Mapping(Default::default()));
        let stack = StackConfig::from_params(&params, &StackDefaults::move_base())?;
        for w in &stack.warnings {
            eprintln!("ferrobase move_base: {w}");
        }
        let base = setup::base(&params)?;
        let Stack { mut global, mut local, executive } =
            stack.build(base.kinematics.clone(), base.limits).map_err(MoveBaseError::Stack)?;
        let tf = Arc::new(Mutex::new(TfBuffer::new(10.0)));
        listen_tf(node, &tf)?;
        let static_maps = StaticMaps::subscribe(node, &mut global, &mut local)?;
        eprintln!("ferrobase move_base: static layers read {}", static_maps.describe());
        let sources = observe::sources(&stack.global_costmap, &stack.local_costmap);
        let inbox = inbox::subscribe(node, &params, &sources)?;
        let people = People::start(node, &params, &stack, &sources)?;
        let mb = &stack.move_base;
        let period = Duration::from_secs_f64(1.0 / mb.controller_frequency.max(0.1));
        let out = Outputs::advertise(node, &params, stack.planner_kind, &base, period, mb.watchdog_periods)?;
        let (global_frame, base_frame) =
            (stack.global_costmap.global_frame.clone(), stack.global_costmap.robot_base_frame.clone());
        let shared = Shared {
            costmap: Arc::new(Mutex::new(None)),
            planner: Arc::new(Mutex::new(PotentialPlanner::new(stack.planner.clone()))),
        };
        services::advertise(node, &shared, &inbox, &tf, &global_frame, &base_frame)?;
        // The fetch mission (~fetch action, ~command topic) drives through this executive.
        let fetch = fetch_server::start(FetchSetup {
            node: node.clone(),
            params: params.clone(),
            costmap: shared.costmap.clone(),
            tf: tf.clone(),
            global_frame: global_frame.clone(),
            base_frame: base_frame.clone(),
            tf_tolerance: stack.global_costmap.transform_tolerance,
            planner: stack.planner.clone(),
        })?;
        // dynamic_reconfigure: the servers of move_base, its planners, costmaps and layers.
        let reconf = NavReconfigure::start(node, &params, &stack)?;
        eprintln!("ferrobase move_base: dynamic_reconfigure at {}", reconf.namespaces().join(", "));
        let freshness_sources: Vec<(String, f64)> =
            sources.iter().map(|s| (s.name.clone(), s.expected_update_rate)).collect();
        let fresh = Freshness::new(mb.sensor_timeout, &freshness_sources);
        eprintln!(
            "ferrobase move_base: {} up ({}, {}), waiting for the map and tf",
            node.name, stack.global_planner, stack.local_planner
        );
        Ok(MoveBase {
            node: node.clone(),
            base,
            map_received: global.has_all_maps(),
            global,
            local,
            exec: executive,
            global_frame,
            base_frame,
            inbox,
            tf,
            static_maps,
            shared,
            fetch,
            reconf,
            out,
            action: SimpleActionServerCore::new(&node.name),
            freshness_sources,
            fresh,
            held: None,
            last_global: -1.0,
            jumps: node.clock().jumps(),
            waiting_for_clock: false,
            people,
            current: stack,
        })
    }

    /// The cycle period (1 / `controller_frequency`, seconds).
    pub fn period(&self) -> f64 {
        1.0 / self.current.move_base.controller_frequency.max(0.1)
    }

    /// One control cycle.
    pub fn cycle(&mut self) -> Timeline {
        let timeline = self.check_timeline();
        self.reconfigure();
        self.out.cmd.begin_cycle(self.exec.goal().is_some());
        let clock = self.node.clock().clone();
        let (now, elapsed) = (clock.now_secs(), clock.steady());
        let mut ib = Inbox::take(&self.inbox);
        if let Some(t) = ib.odom_arrival {
            self.fresh.odom_arrived(t);
        }
        if self.static_maps.apply(&mut self.global, &mut self.local) {
            self.map_received = self.global.has_all_maps();
        }
        let pose = self.robot_pose(now);
        self.observe(&mut ib);
        if let Ok((pose, _)) = pose {
            self.update_costmaps(pose, now, elapsed);
        }
        // A command owed to the base this cycle (the zero of a goal that ended outside `tick`),
        // sent unless the cycle commands something newer.
        let owed = self.goals_and_cancels(&mut ib, now);
        match pose {
            Ok((pose, stamp)) => self.control(pose, stamp, ib.twist, owed, now, elapsed),
            // Without the robot's pose no cycle can run: hold (zero every cycle while a goal is on).
            Err(why) => {
                let out = self.exec.hold(now, &why);
                self.report_hold(&out);
                self.end_goal(&out.outcome);
                if let Some(c) = out.cmd.or(owed) {
                    self.out.cmd.send(c);
                }
                self.out.status(&self.action, now, elapsed);
            }
        }
        timeline
    }

    /// Parameters changed through dynamic_reconfigure since the last cycle, applied in place.
    fn reconfigure(&mut self) {
        let Some(next) = self.reconf.poll() else { return };
        let new = match next {
            Ok(new) => new,
            Err(e) => return eprintln!("ferrobase {}: reconfiguration not applied: {e}", self.node.name),
        };
        let mut run = Running {
            exec: &mut self.exec,
            global: &mut self.global,
            local: &mut self.local,
            kin: self.base.kinematics.clone(),
            limits: self.base.limits,
        };
        let done = apply(&self.current, &new, &mut run);
        let mb = &new.move_base;
        self.out.cmd.set_period(Duration::from_secs_f64(1.0 / mb.controller_frequency.max(0.1)), mb.watchdog_periods);
        *self.shared.planner.locked() = PotentialPlanner::new(new.planner.clone());
        if !done.is_empty() {
            eprintln!("ferrobase {}: reconfigured: {}", self.node.name, done.join("; "));
        }
        self.current = new;
    }

    /// The robot's pose from tf and its stamp (noting when its transform last changed, for
    /// staleness), or why there is none.
    fn robot_pose(&mut self, now: f64) -> Result<(Pose2, f64), String> {
        let (g, b) = (&self.global_frame, &self.base_frame);
        let tf = self.tf.locked();
        let tol = self.current.global_costmap.transform_tolerance;
        let iso = tf.lookup_with_tolerance(g, b, None, tol).map_err(|e| format!("no transform {g} → {b}: {e}"))?;
        let latest = tf.latest_common_time(g, b).ok().flatten();
        self.fresh.pose_seen(latest, self.node.clock().steady());
        Ok((planar(&iso), latest.unwrap_or(now)))
    }

    /// The inbox's readings, clear request and footprints into the costmaps.
    fn observe(&mut self, ib: &mut Inbox) {
        let mut sink = Sink {
            costmaps: [&mut self.global, &mut self.local],
            tf: &self.tf,
            frame: &self.global_frame,
            tolerance: self.current.global_costmap.transform_tolerance,
            fresh: &mut self.fresh,
        };
        let tracked = self.people.as_ref().map(|p| p.source.clone());
        let mut for_people = Vec::new();
        for (source, scan, arrival) in ib.scans.drain(..) {
            if tracked.as_ref() == Some(&source) {
                for_people.push(scan.clone());
            }
            sink.scan(&source, scan, arrival);
        }
        for (source, cloud, arrival) in ib.clouds.drain(..) {
            sink.cloud(&source, cloud, arrival);
        }
        if let Some(people) = &mut self.people {
            let mut to = Targets {
                global: &mut self.global,
                local: &mut self.local,
                exec: &mut self.exec,
                tf: &self.tf,
                frame: &self.global_frame,
                tolerance: self.current.global_costmap.transform_tolerance,
            };
            for scan in for_people {
                if let Err(e) = people.on_scan(scan, &mut to) {
                    people.report(&self.node.name, &e);
                }
            }
        }
        if ib.clear {
            self.global.reset_layers();
            self.local.reset_layers();
        }
        for (k, polygon) in ib.footprints.iter_mut().enumerate() {
            let Some(polygon) = polygon.take() else { continue };
            let (cm, padding) = if k == 0 {
                (&mut self.global, self.current.global_costmap.footprint_padding)
            } else {
                (&mut self.local, self.current.local_costmap.footprint_padding)
            };
            observe::set_footprint(&self.node.name, k, &polygon, cm, padding, &mut self.exec);
        }
    }

    /// The local costmap every cycle, the global one at its `update_frequency` once it has its
    /// maps (and then the copy the services plan on).
    fn update_costmaps(&mut self, pose: Pose2, now: f64, elapsed: f64) {
        let _ = self.local.update_map(pose, now);
        let period = 1.0 / self.current.global_costmap.update_frequency.max(0.1);
        if self.map_received && (elapsed - self.last_global >= period || self.last_global < 0.0) {
            let _ = self.global.update_map(pose, now);
            self.last_global = elapsed;
            *self.shared.costmap.locked() = Some(self.global.master().clone());
        }
    }

    /// The fetch mission's link, then the executive's tick on fresh data or, on stale data (by
    /// arrival time), a hold: zero every cycle while a goal is on, and the reason as status. Then
    /// the outputs.
    fn control(&mut self, pose: Pose2, pose_stamp: f64, twist: Twist2, owed: Option<Twist2>, now: f64, elapsed: f64) {
        // A fetch mission's goal or stop (a mission goal preempts a move_base goal).
        self.fetch.set_pose(pose);
        let link = self.fetch.before_tick(&mut self.exec, now);
        if link.started && self.action.is_active() {
            let r = self.action.set_preempted("preempted by a fetch mission");
            self.publish_result(r);
        }
        let owed = link.cmd.or(owed);
        let out = match self.fresh.stale(self.node.clock().steady()) {
            None => self.exec.tick(&mut Inputs {
                now,
                pose,
                pose_stamp,
                twist,
                global: &mut self.global,
                local: &mut self.local,
            }),
            Some(why) => self.exec.hold(now, &why),
        };
        self.report_hold(&out);
        self.fetch.after_tick(&out, pose);
        if let Some(c) = out.cmd.or(owed) {
            self.out.cmd.send(c);
        }
        let stamp = self.node.clock().now();
        self.out.feedback(&self.action, pose, &self.global_frame, stamp);
        self.end_goal(&out.outcome);
        self.out.status(&self.action, now, elapsed);
        if self.map_received {
            let maps = [(&self.global, &self.current.global_costmap), (&self.local, &self.current.local_costmap)];
            self.out.costmaps(maps, pose, stamp, elapsed);
        }
        if self.exec.goal().is_some() {
            if let Some(c) = out.cmd {
                self.out.local_plan(c, pose, &self.global_frame, stamp);
            }
            self.out.global_plan(self.exec.plan(), &self.global_frame, stamp);
        }
    }

    /// The action's result for a goal the executive ended.
    pub(super) fn end_goal(&mut self, outcome: &Option<Outcome>) {
        let r = match outcome {
            Some(Outcome::Succeeded) => self.action.set_succeeded("Goal reached."),
            Some(Outcome::Aborted(why)) => self.action.set_aborted(&why.to_string()),
            Some(Outcome::Preempted) | None => return,
        };
        self.publish_result(r);
    }

    /// Publishes the result of a transition that took place.
    pub(super) fn publish_result(&self, r: Result<StatusEntry, ActionError>) {
        if let Ok(s) = r {
            self.out.result(&s, self.node.clock().now());
        }
    }

    /// Says when the robot is stopped for stale or missing data, and when it is released.
    fn report_hold(&mut self, out: &Output) {
        let node = &self.node.name;
        let now_held = out.status.strip_prefix("stopped: ").map(str::to_string);
        match (self.held.is_some(), &now_held) {
            (false, Some(why)) => eprintln!("ferrobase {node}: stopping the robot: {why}"),
            (true, None) => eprintln!("ferrobase {node}: inputs are fresh again"),
            _ => {}
        }
        self.held = now_held;
    }

    /// Time went backwards (a bag played again, a simulator reset): what is stamped on the old
    /// timeline goes (tf2 clears its buffer the same way), and the goal with it.
    fn check_timeline(&mut self) -> Timeline {
        let jumps = self.node.clock().jumps();
        if jumps == self.jumps {
            return Timeline::Continued;
        }
        self.jumps = jumps;
        self.tf.locked().clear();
        if let Some(p) = &mut self.people {
            p.reset();
        }
        self.fresh = Freshness::new(self.current.move_base.sensor_timeout, &self.freshness_sources);
        self.last_global = -1.0;
        self.out.restart_timers();
        let text = "time jumped back (simulated time restarted): goal aborted";
        eprintln!("ferrobase {}: {text}; tf buffer cleared", self.node.name);
        if let Some(out) = self.exec.cancel() {
            self.out.cmd.send(out.cmd.unwrap_or(Twist2::ZERO));
        }
        if self.action.is_active() {
            let r = self.action.set_aborted(text);
            self.publish_result(r);
        }
        self.action.forget_timeline();
        Timeline::Restarted
    }

    /// Waits for the next cycle at `t` on the node's clock. With simulated time that does not get
    /// there within two cycles of wall time (at least 0.1 s) (`/clock` stopped, or not published
    /// yet), the robot is stopped and stays stopped, and the node says why once; the wait goes on
    /// until the clock moves, the clock jumps back or the node shuts down.
    pub fn wait_for(&mut self, t: f64) {
        let (node, clock) = (&self.node, self.node.clock());
        let stall = Duration::from_secs_f64((2.0 * self.period()).clamp(0.1, 1.0));
        loop {
            match clock.wait_until(t, stall, &|| node.is_shutdown()) {
                Wait::Stalled => {
                    let cmd = &self.out.cmd;
                    if cmd.last() != Twist2::ZERO {
                        cmd.send(Twist2::ZERO);
                    }
                    // The robot is held at zero: no cycle is overrunning.
                    cmd.begin_cycle(false);
                    if !self.waiting_for_clock {
                        self.waiting_for_clock = true;
                        let what = if clock.has_time() { "stands still" } else { "has not started (no /clock yet)" };
                        eprintln!("ferrobase {}: simulated time {what}: holding the robot at zero velocity", node.name);
                    }
                }
                Wait::Reached | Wait::JumpedBack | Wait::Stopped => {
                    if std::mem::take(&mut self.waiting_for_clock) {
                        eprintln!("ferrobase {}: simulated time runs again", node.name);
                    }
                    return;
                }
            }
        }
    }
}
