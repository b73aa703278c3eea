//! What amcl publishes: `amcl_pose` and `particlecloud` after each filter update, `map → odom` on
//! `/tf` after each scan (future-dated by `transform_tolerance`, as amcl does), and the estimate
//! saved as `~initial_pose_*` / `~initial_cov_*` parameters.

use super::super::msgs::{geometry_msgs as gm, std_msgs, tf2_msgs, Time};
use super::super::node::{Node, NodeError};
use super::super::tcpros::Publisher;
use super::super::xmlrpc;
use super::settings::NodeSettings;
use crate::geometry::Pose2;
use crate::localization::PoseEstimate;

/// amcl's publishers.
pub(super) struct Outputs {
    pose: Publisher<gm::PoseWithCovarianceStamped>,
    cloud: Publisher<gm::PoseArray>,
    tf: Publisher<tf2_msgs::TFMessage>,
}

fn pose_msg(p: Pose2) -> gm::Pose {
    gm::Pose { position: gm::Point { x: p.x, y: p.y, z: 0.0 }, orientation: gm::Quaternion::from_yaw(p.yaw) }
}

fn header(frame: &str, stamp: Time) -> std_msgs::Header {
    std_msgs::Header { seq: 0, stamp, frame_id: frame.into() }
}

impl Outputs {
    /// Advertises `amcl_pose` and `particlecloud` (latched) and `/tf`.
    pub fn advertise(node: &Node) -> Result<Self, NodeError> {
        Ok(Outputs {
            pose: node.advertise("amcl_pose", 2, true)?,
            cloud: node.advertise("particlecloud", 2, true)?,
            tf: node.advertise("/tf", 100, false)?,
        })
    }

    /// The estimate, stamped with its scan, and the particles.
    pub fn estimate(&self, e: &PoseEstimate, particles: &[(Pose2, f64)], ns: &NodeSettings, scan: Time, now: Time) {
        let mut cov = [0.0; 36];
        (cov[0], cov[7], cov[35]) = (e.cov[0], e.cov[1], e.cov[2]);
        self.pose.publish(&gm::PoseWithCovarianceStamped {
            header: header(&ns.global_frame, scan),
            pose: gm::PoseWithCovariance { pose: pose_msg(e.pose), covariance: cov },
        });
        self.cloud.publish(&gm::PoseArray {
            header: header(&ns.global_frame, now),
            poses: particles.iter().map(|(p, _)| pose_msg(*p)).collect(),
        });
    }

    /// `map → odom` for a scan stamped `stamp`, future-dated by the transform tolerance.
    pub fn map_to_odom(&self, t: Pose2, ns: &NodeSettings, stamp: f64) {
        let stamp = Time::from_secs_f64(stamp + ns.tolerance);
        let tr = gm::TransformStamped::planar(&ns.global_frame, &ns.odom_frame, stamp, t.x, t.y, t.yaw);
        self.tf.publish(&tf2_msgs::TFMessage { transforms: vec![tr] });
    }
}

/// Saves the estimate as the node's `initial_pose_*` / `initial_cov_*` parameters.
pub(super) fn save_pose(node: &Node, e: &PoseEstimate) {
    let m = node.master();
    for (k, v) in [
        ("initial_pose_x", e.pose.x),
        ("initial_pose_y", e.pose.y),
        ("initial_pose_a", e.pose.yaw),
        ("initial_cov_xx", e.cov[0]),
        ("initial_cov_yy", e.cov[1]),
        ("initial_cov_aa", e.cov[2]),
    ] {
        let _ = m.set_param(&format!("{}/{k}", node.name), &xmlrpc::Value::Double(v));
    }
}
