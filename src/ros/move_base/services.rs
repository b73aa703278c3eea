//! move_base's services: `~make_plan` (a plan on the latest global costmap, without driving) and
//! `~clear_costmaps` (the layers reset at the next cycle).

use super::super::msgs::{nav_msgs as nm, std_srvs};
use super::super::node::{Node, NodeError};
use super::super::tf::TfBuffer;
use super::inbox::SharedInbox;
use super::outputs::path_msg;
use crate::costmap::Costmap;
use crate::geometry::Pose2;
use crate::planning::{CancelToken, GlobalPlanner, PotentialPlanner};
use crate::sync::LockExt;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The longest a `~make_plan` call may plan (it then answers an empty plan, as a failed plan).
pub const MAKE_PLAN_TIMEOUT: Duration = Duration::from_secs(5);

/// What the services share with the control loop.
#[derive(Clone)]
pub(super) struct Shared {
    /// The global costmap's master grid after its latest update (`None` before the map).
    pub costmap: Arc<Mutex<Option<Costmap>>>,
    /// The planner `~make_plan` uses (replaced when the planner is reconfigured).
    pub planner: Arc<Mutex<PotentialPlanner>>,
}

/// Serves `~make_plan` and `~clear_costmaps`. A `make_plan` request without a start frame starts
/// at the robot (tf `global_frame` → `base_frame`).
pub(super) fn advertise(
    node: &Node,
    shared: &Shared,
    inbox: &SharedInbox,
    tf: &Arc<Mutex<TfBuffer>>,
    global_frame: &str,
    base_frame: &str,
) -> Result<(), NodeError> {
    let (costmap, planner, tf) = (shared.costmap.clone(), shared.planner.clone(), tf.clone());
    let (gf, bf, clock) = (global_frame.to_string(), base_frame.to_string(), node.clock().clone());
    node.advertise_service::<nm::GetPlan>("~make_plan", move |req| {
        let c = costmap.locked().clone().ok_or("no costmap yet (waiting for the map)")?;
        let start = if req.start.header.frame_id.is_empty() {
            let b = tf.locked();
            let (x, y, yaw) = b.lookup_2d(&gf, &bf, None).map_err(|e| e.to_string())?;
            Pose2::new(x, y, yaw)
        } else {
            let p = &req.start.pose;
            Pose2::new(p.position.x, p.position.y, p.orientation.yaw())
        };
        let g = &req.goal.pose;
        let goal = Pose2::new(g.position.x, g.position.y, g.orientation.yaw());
        let tol = if req.tolerance.is_finite() && req.tolerance > 0.0 { Some(req.tolerance as f64) } else { None };
        let mut p = planner.locked();
        let stamp = clock.now();
        // A caller cannot hold the planner (and the service thread) for longer than this (wall
        // time: a service call must answer even while simulated time stands still).
        let wall = Arc::new(crate::clock::SystemClock::default());
        let deadline = CancelToken::with_deadline(wall, MAKE_PLAN_TIMEOUT.as_secs_f64());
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
        ib.locked().clear = true;
        Ok(std_srvs::EmptyResponse {})
    })?;
    Ok(())
}
