//! [`RgbdCapture`]: one RGB-D frame with everything needed to read it — colour and depth images,
//! both intrinsics and mounts, the depth → colour extrinsic, the robot's pose and the stamp. The
//! simulator renders one, the ROS camera input assembles one from `sensor_msgs/Image` +
//! `CameraInfo` + tf, and the fetch mission and the object proposals read it.

use super::projection::{
    project_target, CameraIntrinsics, CameraMount, DepthImage, ProjectionConfig, ProjectionError, TargetEstimate,
};
use super::segment::{segment_object, ObjectSegment, SegmentConfig, SegmentError};
use crate::geometry::Pose2;
use image::RgbImage;
use nalgebra::Isometry3;

/// One RGB-D capture.
#[derive(Debug, Clone)]
pub struct RgbdCapture {
    /// The colour image.
    pub color: RgbImage,
    /// Its intrinsics.
    pub color_intrinsics: CameraIntrinsics,
    /// Depth in metres (optical `z`), NaN = no reading.
    pub depth: DepthImage,
    /// Its intrinsics.
    pub depth_intrinsics: CameraIntrinsics,
    /// Depth optical frame → colour optical frame.
    pub depth_to_color: Isometry3<f64>,
    /// The depth camera on the base.
    pub depth_mount: CameraMount,
    /// The colour camera on the base.
    pub color_mount: CameraMount,
    /// The robot's pose in the map when the images were taken (the simulator renders at the true
    /// pose; what a mission reads is the robot's own estimate).
    pub robot_pose: Pose2,
    /// Time of the capture, s (simulated, or the colour image's header stamp).
    pub stamp: f64,
}

impl RgbdCapture {
    /// Projects a colour-image box of this capture to the map (§3.4, [`project_target`]).
    pub fn locate(&self, bbox: [f32; 4], cfg: &ProjectionConfig) -> Result<TargetEstimate, ProjectionError> {
        let p = self.robot_pose;
        project_target(
            bbox.map(f64::from),
            &self.depth,
            &self.depth_intrinsics,
            &self.color_intrinsics,
            &self.depth_to_color,
            &self.depth_mount,
            (p.x, p.y, p.yaw),
            cfg,
        )
    }

    /// Cuts out the object a colour-image box points at ([`segment_object`]).
    pub fn segment(
        &self,
        bbox: [f32; 4],
        proj: &ProjectionConfig,
        cfg: &SegmentConfig,
    ) -> Result<ObjectSegment, SegmentError> {
        let p = self.robot_pose;
        segment_object(
            bbox.map(f64::from),
            &self.depth,
            &self.depth_intrinsics,
            &self.color_intrinsics,
            &self.depth_to_color,
            &self.depth_mount,
            (p.x, p.y, p.yaw),
            proj,
            cfg,
        )
    }
}
