//! amcl's `initialpose` checks: the global frame, and finite values (a NaN would spread over every
//! particle).

use super::super::msgs::geometry_msgs as gm;
use crate::geometry::Pose2;

/// Why an `initialpose` message was ignored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InitialPoseError {
    /// Not in the global frame (amcl's check; an empty frame id is taken as the global frame,
    /// with amcl's warning).
    #[error("ignoring initial pose in frame \"{frame}\"; initial poses must be in the global frame, \"{global}\"")]
    Frame {
        /// The message's frame.
        frame: String,
        /// amcl's `global_frame_id`.
        global: String,
    },
    /// A position, orientation or covariance that is not finite (or an orientation of zero length).
    #[error("ignoring initial pose: {0} is not finite")]
    NotFinite(&'static str),
}

/// The pose and the (xx, yy, aa) variances an `initialpose` message sets, checked as amcl does
/// (the frame) and for finiteness (a NaN would spread over every particle).
pub fn initial_pose_of(
    m: &gm::PoseWithCovarianceStamped,
    global_frame: &str,
) -> Result<(Pose2, [f64; 3]), InitialPoseError> {
    let frame = m.header.frame_id.strip_prefix('/').unwrap_or(&m.header.frame_id);
    if frame.is_empty() {
        eprintln!("ferrobase amcl: received an initial pose with an empty frame_id; you should always supply one");
    } else if frame != global_frame.strip_prefix('/').unwrap_or(global_frame) {
        return Err(InitialPoseError::Frame { frame: m.header.frame_id.clone(), global: global_frame.into() });
    }
    let q = &m.pose.pose;
    if !(q.position.x.is_finite() && q.position.y.is_finite()) {
        return Err(InitialPoseError::NotFinite("the position"));
    }
    let yaw = q.orientation.yaw();
    if !yaw.is_finite() {
        return Err(InitialPoseError::NotFinite("the orientation"));
    }
    let cv = &m.pose.covariance;
    let cov = [cv[0], cv[7], cv[35]];
    if cov.iter().any(|c| !c.is_finite()) {
        return Err(InitialPoseError::NotFinite("the covariance"));
    }
    Ok((Pose2::new(q.position.x, q.position.y, yaw), cov))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn initial(frame: &str, x: f64, cov_xx: f64) -> gm::PoseWithCovarianceStamped {
        let mut m = gm::PoseWithCovarianceStamped::default();
        m.header.frame_id = frame.into();
        m.pose.pose.position.x = x;
        m.pose.pose.orientation = gm::Quaternion::from_yaw(0.5);
        m.pose.covariance[0] = cov_xx;
        m
    }

    #[test]
    fn an_initial_pose_is_checked_for_its_frame_and_finite_values() {
        let (p, cov) = initial_pose_of(&initial("/map", 1.5, 0.25), "map").unwrap();
        assert!((p.x - 1.5).abs() < 1e-12 && (p.yaw - 0.5).abs() < 1e-9 && cov[0] == 0.25);
        assert!(initial_pose_of(&initial("", 1.0, 0.1), "map").is_ok(), "an empty frame is the global frame");
        let e = initial_pose_of(&initial("odom", 1.0, 0.1), "map").unwrap_err();
        assert!(matches!(&e, InitialPoseError::Frame { frame, .. } if frame == "odom"), "{e}");
        assert_eq!(
            initial_pose_of(&initial("map", f64::NAN, 0.1), "map"),
            Err(InitialPoseError::NotFinite("the position"))
        );
        assert_eq!(
            initial_pose_of(&initial("map", 0.0, f64::INFINITY), "map"),
            Err(InitialPoseError::NotFinite("the covariance"))
        );
    }
}
