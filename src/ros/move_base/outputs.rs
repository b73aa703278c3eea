//! Everything move_base publishes, and when: `cmd_vel` (through [`CmdVel`], which stops the robot
//! when a cycle overruns and when it is dropped), the action's status, feedback and results, the
//! costmaps as costmap_2d publishes them, the footprints, and the global and local plans.

use super::super::action::{SimpleActionServerCore, StatusEntry};
use super::super::cmd_vel::CmdVel;
use super::super::msgs::std_msgs;
use super::super::msgs::Time;
use super::super::msgs::{actionlib_msgs as am, geometry_msgs as gm, map_msgs, move_base_msgs as mbm, nav_msgs as nm};
use super::super::node::{Node, NodeError};
use super::super::tcpros::Publisher;
use super::setup::{footprint_topic, plan_topic, Base};
use crate::costmap::config::CostmapConfig;
use crate::costmap::cost::to_occupancy;
use crate::costmap::LayeredCostmap;
use crate::geometry::{Pose2, Twist2};
use crate::params::Value;
use crate::planning::PlannerKind;
use std::time::Duration;

/// Length and end points of a plan: a changed signature means a new plan to publish.
type PlanSignature = (usize, Option<(f64, f64)>, Option<(f64, f64)>);

/// A costmap's publishers and when it was last published (negative: not yet).
struct CostmapOut {
    full: Publisher<nm::OccupancyGrid>,
    update: Publisher<map_msgs::OccupancyGridUpdate>,
    footprint: Publisher<gm::PolygonStamped>,
    last: f64,
}

/// move_base's publishers.
pub(super) struct Outputs {
    /// `cmd_vel` (and `wheel_speeds` when the base's kinematics are configured).
    pub cmd: CmdVel,
    current_goal: Publisher<gm::PoseStamped>,
    costmaps: [CostmapOut; 2],
    plan: Publisher<nm::Path>,
    dwa_global: Publisher<nm::Path>,
    dwa_local: Publisher<nm::Path>,
    status: Publisher<am::GoalStatusArray>,
    feedback: Publisher<mbm::MoveBaseActionFeedback>,
    result: Publisher<mbm::MoveBaseActionResult>,
    last_status: f64,
    last_plan: PlanSignature,
}

impl Outputs {
    /// Advertises every topic; `cmd_vel`'s watchdog stops the robot after `watchdog_periods`
    /// cycles of `period` without a new command.
    pub fn advertise(
        node: &Node,
        params: &Value,
        planner: PlannerKind,
        base: &Base,
        period: Duration,
        watchdog_periods: f64,
    ) -> Result<Self, NodeError> {
        let cmd_pub: Publisher<gm::Twist> = node.advertise("cmd_vel", 1, false)?;
        let wheels = if base.configured {
            Some((node.advertise("wheel_speeds", 1, false)?, base.kinematics.clone()))
        } else {
            None
        };
        let costmap = |name: &str| -> Result<CostmapOut, NodeError> {
            Ok(CostmapOut {
                full: node.advertise(&format!("~{name}/costmap"), 1, true)?,
                update: node.advertise(&format!("~{name}/costmap_updates"), 1, false)?,
                footprint: node.advertise(&footprint_topic(params, name, "published_footprint_topic"), 1, false)?,
                last: -1.0,
            })
        };
        Ok(Outputs {
            cmd: CmdVel::new(cmd_pub, wheels, period, watchdog_periods),
            current_goal: node.advertise("~current_goal", 1, false)?,
            costmaps: [costmap("global_costmap")?, costmap("local_costmap")?],
            plan: node.advertise(plan_topic(planner), 1, true)?,
            dwa_global: node.advertise("~DWAPlannerROS/global_plan", 1, false)?,
            dwa_local: node.advertise("~DWAPlannerROS/local_plan", 1, false)?,
            status: node.advertise("~status", 5, false)?,
            feedback: node.advertise("~feedback", 5, false)?,
            result: node.advertise("~result", 5, false)?,
            last_status: 0.0,
            last_plan: (0, None, None),
        })
    }

    /// Publishes everything again from the next cycle on (time jumped back).
    pub fn restart_timers(&mut self) {
        self.last_status = f64::NEG_INFINITY;
        for c in &mut self.costmaps {
            c.last = -1.0;
        }
    }

    /// The result of a goal that ended.
    pub fn result(&self, s: &StatusEntry, stamp: Time) {
        self.result.publish(&mbm::MoveBaseActionResult {
            header: header("", stamp),
            status: goal_status(s),
            result: mbm::MoveBaseResult {},
        });
    }

    /// The goal being driven to, in the global frame.
    pub fn current_goal(&self, goal: Pose2, frame: &str, stamp: Time) {
        self.current_goal.publish(&pose_stamped(goal, frame, stamp));
    }

    /// The status list, every 0.2 s of `elapsed` (steady seconds).
    pub fn status(&mut self, action: &SimpleActionServerCore<mbm::MoveBaseGoal>, now: f64, elapsed: f64) {
        if elapsed - self.last_status < 0.2 {
            return;
        }
        self.last_status = elapsed;
        self.status.publish(&am::GoalStatusArray {
            header: header("", Time::from_secs_f64(now)),
            status_list: action.status_list(now).iter().map(goal_status).collect(),
        });
    }

    /// Feedback (the robot's pose) while a goal is active.
    pub fn feedback(&self, action: &SimpleActionServerCore<mbm::MoveBaseGoal>, pose: Pose2, frame: &str, stamp: Time) {
        let Some(status) = action.current_status().filter(|_| action.is_active()) else { return };
        self.feedback.publish(&mbm::MoveBaseActionFeedback {
            header: header("", stamp),
            status: goal_status(&status),
            feedback: mbm::MoveBaseFeedback { base_position: pose_stamped(pose, frame, stamp) },
        });
    }

    /// The costmaps (global, local) as costmap_2d publishes them: every 1/publish_frequency
    /// (latched, so a new subscriber gets the last one), and once as soon as there is one even
    /// when publish_frequency is 0 (costmap_2d sends the full map to each new subscriber); with
    /// each, the padded footprint at `pose`.
    pub fn costmaps(&mut self, maps: [(&LayeredCostmap, &CostmapConfig); 2], pose: Pose2, stamp: Time, elapsed: f64) {
        for (out, (cm, cfg)) in self.costmaps.iter_mut().zip(maps) {
            let pf = cfg.publish_frequency;
            if !(out.last < 0.0 || (pf > 0.0 && elapsed - out.last >= 1.0 / pf)) {
                continue;
            }
            let full = costmap_msg(cm, &cfg.global_frame, stamp);
            // A rolling window moves its origin: only a full costmap says where it is now.
            if out.last < 0.0 || cfg.always_send_full_costmap || cm.is_rolling() {
                out.full.publish(&full);
            } else {
                out.update.publish(&map_msgs::OccupancyGridUpdate {
                    header: full.header.clone(),
                    x: 0,
                    y: 0,
                    width: full.info.width,
                    height: full.info.height,
                    data: full.data,
                });
            }
            out.footprint.publish(&footprint_msg(cm, pose, &cfg.global_frame, stamp));
            out.last = elapsed;
        }
    }

    /// The local plan: the commanded twist rolled out over 1.5 s, as the controller scored it.
    pub fn local_plan(&self, c: Twist2, pose: Pose2, frame: &str, stamp: Time) {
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
        self.dwa_local.publish(&path_msg(&traj, frame, stamp));
    }

    /// The global plan, whenever it changes.
    pub fn global_plan(&mut self, plan: &[Pose2], frame: &str, stamp: Time) {
        let sig = (plan.len(), plan.first().map(|p| (p.x, p.y)), plan.last().map(|p| (p.x, p.y)));
        if sig != self.last_plan {
            let p = path_msg(plan, frame, stamp);
            self.plan.publish(&p);
            self.dwa_global.publish(&p);
            self.last_plan = sig;
        }
    }
}

fn goal_status(s: &StatusEntry) -> am::GoalStatus {
    am::GoalStatus {
        goal_id: am::GoalID { stamp: Time::from_secs_f64(s.goal_id.stamp), id: s.goal_id.id.clone() },
        status: s.status,
        text: s.text.clone(),
    }
}

pub(super) fn header(frame: &str, stamp: Time) -> std_msgs::Header {
    std_msgs::Header { seq: 0, stamp, frame_id: frame.into() }
}

fn pose_stamped(p: Pose2, frame: &str, stamp: Time) -> gm::PoseStamped {
    gm::PoseStamped {
        header: header(frame, stamp),
        pose: gm::Pose { position: gm::Point { x: p.x, y: p.y, z: 0.0 }, orientation: gm::Quaternion::from_yaw(p.yaw) },
    }
}

/// A `nav_msgs/Path` of `poses`, each stamped like the path.
pub(super) fn path_msg(poses: &[Pose2], frame: &str, stamp: Time) -> nm::Path {
    nm::Path { header: header(frame, stamp), poses: poses.iter().map(|p| pose_stamped(*p, frame, stamp)).collect() }
}

/// The master grid as costmap_2d's publisher sends it (costs scaled to occupancy values).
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
        data: m.data().iter().map(|&v| to_occupancy(v)).collect(),
    }
}

/// The costmap's (padded) footprint placed at `pose`.
fn footprint_msg(c: &LayeredCostmap, pose: Pose2, frame: &str, stamp: Time) -> gm::PolygonStamped {
    let (s, co) = pose.yaw.sin_cos();
    let point = |p: &crate::geometry::Point2| gm::Point32 {
        x: (pose.x + co * p.x - s * p.y) as f32,
        y: (pose.y + s * p.x + co * p.y) as f32,
        z: 0.0,
    };
    gm::PolygonStamped {
        header: header(frame, stamp),
        polygon: gm::Polygon { points: c.footprint().points().iter().map(point).collect() },
    }
}
