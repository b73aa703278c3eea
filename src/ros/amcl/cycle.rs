//! The amcl node's state and one step: the timeline, the map, dynamic_reconfigure, the requests
//! (initial pose, global localization, no-motion update), then the filter on the latest scan and
//! the outputs.

use super::super::map_server::grid_of;
use super::super::msgs::sensor_msgs as sm;
use super::super::node::{listen_tf, Node};
use super::super::reconfigure::{ConfigSpec, ReconfigureServer};
use super::super::tf::{planar, TfBuffer};
use super::initial_pose::initial_pose_of;
use super::inputs::{self, Inbox, SharedInbox};
use super::outputs::{self, Outputs};
use super::settings::{self, NodeSettings};
use super::AmclNodeError;
use crate::costmap::observation::LaserScan;
use crate::geometry::Pose2;
use crate::localization::{Amcl, AmclConfig};
use crate::map::OccupancyGrid;
use crate::params::Value;
use crate::sync::LockExt;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The running node.
pub(super) struct AmclNode {
    node: Arc<Node>,
    /// The parameter tree in force (dynamic_reconfigure changes apply over it).
    params: Value,
    cfg: AmclConfig,
    ns: NodeSettings,
    use_map_topic: bool,
    inbox: SharedInbox,
    tf: Arc<Mutex<TfBuffer>>,
    reconf: ReconfigureServer,
    out: Outputs,
    /// The filter, once there is a map.
    amcl: Option<Amcl>,
    /// The map the filter runs on.
    grid: Option<OccupancyGrid>,
    map_to_odom: Option<Pose2>,
    /// Steady seconds of the last saved pose and the last `static_map` call.
    last_save: f64,
    last_service_try: f64,
    jumps: u64,
}

impl AmclNode {
    /// Reads the parameters, subscribes, advertises and serves.
    pub fn start(node: &Arc<Node>) -> Result<Self, AmclNodeError> {
        let params = node.param("~").unwrap_or(Value::Mapping(Default::default()));
        let (cfg, warnings) = AmclConfig::from_params(&params)?;
        for w in warnings {
            eprintln!("ferrobase amcl: {w}");
        }
        let spec = ConfigSpec::shipped("AMCL")?;
        let reconf = ReconfigureServer::start(node, "~", spec, Some(&params), settings::validator(params.clone()))?;
        let use_map_topic = params.get("use_map_topic").and_then(Value::as_bool).unwrap_or(false);
        let inbox = inputs::subscribe(node, use_map_topic)?;
        let tf = Arc::new(Mutex::new(TfBuffer::new(10.0)));
        listen_tf(node, &tf)?;
        let out = Outputs::advertise(node)?;
        eprintln!("ferrobase amcl: {} up, waiting for the map", node.name);
        Ok(AmclNode {
            node: node.clone(),
            ns: NodeSettings::from_params(&params),
            params,
            cfg,
            use_map_topic,
            inbox,
            tf,
            reconf,
            out,
            amcl: None,
            grid: None,
            map_to_odom: None,
            last_save: 0.0,
            last_service_try: f64::NEG_INFINITY,
            jumps: node.clock().jumps(),
        })
    }

    /// One step: what arrived since the last one, then the filter on the latest scan (waiting
    /// briefly when there is no map or no scan yet).
    pub fn step(&mut self) {
        let mut ib = Inbox::take(&self.inbox);
        let elapsed = self.node.clock().steady();
        self.check_timeline();
        if ib.map.is_none() && self.amcl.is_none() && !self.use_map_topic && elapsed - self.last_service_try > 1.0 {
            self.last_service_try = elapsed;
            ib.map = inputs::static_map(&self.node);
        }
        if let Some(m) = ib.map.take() {
            self.new_map(grid_of(&m));
        }
        self.reconfigure();
        let Some(a) = self.amcl.as_mut() else {
            return std::thread::sleep(Duration::from_millis(50));
        };
        if let Some(p) = ib.initial.take() {
            match initial_pose_of(&p, &self.ns.global_frame) {
                Ok((pose, cov)) => {
                    a.set_pose(pose, cov);
                    eprintln!("ferrobase amcl: initial pose ({:.2}, {:.2}, {:.2})", pose.x, pose.y, pose.yaw);
                }
                Err(e) => eprintln!("ferrobase amcl: {e}"),
            }
        }
        if ib.global {
            a.global_localization();
        }
        if ib.nomotion {
            a.request_nomotion_update();
        }
        match ib.scan.take() {
            Some(scan) => self.on_scan(scan, elapsed),
            None => std::thread::sleep(Duration::from_millis(10)),
        }
    }

    /// Time went backwards (a bag played again): the filter starts over from the initial pose, as
    /// a freshly started amcl would; tf's buffer clears itself.
    fn check_timeline(&mut self) {
        let jumps = self.node.clock().jumps();
        if jumps == self.jumps {
            return;
        }
        self.jumps = jumps;
        (self.last_save, self.last_service_try) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        self.map_to_odom = None;
        if let Some(grid) = &self.grid {
            self.amcl = Some(Amcl::new(self.cfg.clone(), grid, 1));
            eprintln!("ferrobase amcl: time jumped back: the filter starts again from the initial pose");
        }
    }

    /// A new map: the filter is made again on it, around the last estimate if there was one.
    fn new_map(&mut self, grid: OccupancyGrid) {
        let mut c = self.cfg.clone();
        if let Some(e) = self.amcl.as_ref().and_then(Amcl::last_estimate) {
            c.initial_pose = e.pose;
        }
        eprintln!("ferrobase amcl: map {}x{} at {} m", grid.info.width, grid.info.height, grid.info.resolution);
        self.amcl = Some(Amcl::new(c, &grid, 1));
        self.grid = Some(grid);
    }

    /// A dynamic_reconfigure change: as amcl, the filter is made again with the new settings
    /// around the last estimate (whatever changed), and the frames are read again.
    fn reconfigure(&mut self) {
        let Some(change) = self.reconf.take_change() else { return };
        match settings::apply_change(&self.params, &change) {
            Ok((params, cfg, ns)) => {
                (self.params, self.cfg, self.ns) = (params, cfg, ns);
                if let (Some(a), Some(grid)) = (self.amcl.as_ref(), &self.grid) {
                    let mut c = self.cfg.clone();
                    if let Some(e) = a.last_estimate() {
                        (c.initial_pose, c.initial_cov) = (e.pose, e.cov);
                    }
                    self.amcl = Some(Amcl::new(c, grid, 1));
                }
                let changed = change.changed.join(", ");
                eprintln!("ferrobase amcl: reconfigured ({changed}); the filter starts again from the estimate");
            }
            Err(e) => eprintln!("ferrobase amcl: reconfiguration not applied: {e}"),
        }
    }

    /// The filter on a scan, with odometry and the laser's mount from tf at the scan's stamp
    /// (a scan tf cannot place is skipped); then the outputs.
    fn on_scan(&mut self, scan: sm::LaserScan, elapsed: f64) {
        let Some(a) = self.amcl.as_mut() else { return };
        let ns = &self.ns;
        let stamp = scan.header.stamp.to_secs_f64();
        let (odom, laser) = {
            let b = self.tf.locked();
            let odom = b.lookup_with_tolerance(&ns.odom_frame, &ns.base_frame, Some(stamp), ns.tolerance);
            let laser = b.lookup_with_tolerance(&ns.base_frame, &scan.header.frame_id, Some(stamp), ns.tolerance);
            (odom, laser)
        };
        let (Ok(odom), Ok(laser)) = (odom, laser) else { return };
        let (odom, laser) = (planar(&odom), planar(&laser));
        let scan_stamp = scan.header.stamp;
        let ls = LaserScan::from(scan);
        let updated = a.on_scan(&ls, laser, odom);
        if let Some(e) = a.pose(odom) {
            self.map_to_odom = Some(e.pose.compose(&odom.inverse()));
            if ns.save_pose_rate > 0.0 && elapsed - self.last_save >= 1.0 / ns.save_pose_rate {
                self.last_save = elapsed;
                outputs::save_pose(&self.node, &e);
            }
            if updated {
                self.out.estimate(&e, a.particles(), ns, scan_stamp, self.node.clock().now());
            }
        }
        if let (true, Some(t)) = (ns.tf_broadcast, self.map_to_odom) {
            self.out.map_to_odom(t, ns, stamp);
        }
    }
}
