//! Transforms reduced to the plane (what the nodes drive and localise on).

use nalgebra::{Isometry3, UnitQuaternion};

/// A looked-up transform reduced to the plane: its x, y and the yaw of its rotation's Euler
/// angles (what the nodes drive and localise on).
pub fn planar(iso: &Isometry3<f64>) -> crate::geometry::Pose2 {
    let t = iso.translation.vector;
    crate::geometry::Pose2::new(t.x, t.y, iso.rotation.euler_angles().2)
}

/// tf2's `getYaw`: the yaw of a quaternion, with its handling of the pitch = ±90° singularity.
pub(super) fn yaw_of(q: &UnitQuaternion<f64>) -> f64 {
    let (x, y, z, w) = (q.i, q.j, q.k, q.w);
    let (sqx, sqy, sqz, sqw) = (x * x, y * y, z * z, w * w);
    let sarg = -2.0 * (x * z - w * y) / (sqx + sqy + sqz + sqw);
    if sarg <= -0.99999 {
        -2.0 * y.atan2(x)
    } else if sarg >= 0.99999 {
        2.0 * y.atan2(x)
    } else {
        (2.0 * (x * y + w * z)).atan2(sqw + sqx - sqy - sqz)
    }
}
