//! `geometry_msgs`: points, poses, twists, transforms and polygons.

use super::std_msgs::Header;

message! {
    /// `geometry_msgs/Point`.
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub struct Point = "geometry_msgs/Point" {
        /// x.
        pub x: f64,
        /// y.
        pub y: f64,
        /// z.
        pub z: f64,
    }
}

message! {
    /// `geometry_msgs/Point32` (`float32` coordinates, as footprints and polygons carry them).
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub struct Point32 = "geometry_msgs/Point32" {
        /// x.
        pub x: f32,
        /// y.
        pub y: f32,
        /// z.
        pub z: f32,
    }
}

message! {
    /// `geometry_msgs/Vector3`.
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub struct Vector3 = "geometry_msgs/Vector3" {
        /// x.
        pub x: f64,
        /// y.
        pub y: f64,
        /// z.
        pub z: f64,
    }
}

message! {
    /// `geometry_msgs/Quaternion`. The default is all zeros, as in ROS; see
    /// [`Quaternion::IDENTITY`].
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub struct Quaternion = "geometry_msgs/Quaternion" {
        /// x.
        pub x: f64,
        /// y.
        pub y: f64,
        /// z.
        pub z: f64,
        /// w.
        pub w: f64,
    }
}

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Self = Self { x: 0.0, y: 0.0, z: 0.0, w: 1.0 };

    /// A rotation of `yaw` radians about z.
    pub fn from_yaw(yaw: f64) -> Self {
        let (s, c) = (yaw / 2.0).sin_cos();
        Self { x: 0.0, y: 0.0, z: s, w: c }
    }

    /// The rotation about z (tf2's `getYaw`), for any unit quaternion.
    pub fn yaw(&self) -> f64 {
        (2.0 * (self.w * self.z + self.x * self.y)).atan2(1.0 - 2.0 * (self.y * self.y + self.z * self.z))
    }
}

message! {
    /// `geometry_msgs/Pose`.
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub struct Pose = "geometry_msgs/Pose" {
        /// Position.
        pub position: Point,
        /// Orientation.
        pub orientation: Quaternion,
    }
}

message! {
    /// `geometry_msgs/PoseStamped`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct PoseStamped = "geometry_msgs/PoseStamped" {
        /// Frame and time.
        pub header: Header,
        /// The pose.
        pub pose: Pose,
    }
}

message! {
    /// `geometry_msgs/PoseArray` (amcl's particle cloud).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct PoseArray = "geometry_msgs/PoseArray" {
        /// Frame and time.
        pub header: Header,
        /// The poses.
        pub poses: Vec<Pose>,
    }
}

message! {
    /// `geometry_msgs/PoseWithCovariance`: a pose and its 6×6 row-major covariance
    /// (x, y, z, rotation about x, y, z).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct PoseWithCovariance = "geometry_msgs/PoseWithCovariance" {
        /// The pose.
        pub pose: Pose,
        /// Row-major 6×6 covariance.
        pub covariance: [f64; 36],
    }
}

impl Default for PoseWithCovariance {
    fn default() -> Self {
        Self { pose: Pose::default(), covariance: [0.0; 36] }
    }
}

message! {
    /// `geometry_msgs/PoseWithCovarianceStamped` (amcl's pose, `initialpose`).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct PoseWithCovarianceStamped = "geometry_msgs/PoseWithCovarianceStamped" {
        /// Frame and time.
        pub header: Header,
        /// The pose and covariance.
        pub pose: PoseWithCovariance,
    }
}

message! {
    /// `geometry_msgs/Twist`: linear and angular velocity.
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub struct Twist = "geometry_msgs/Twist" {
        /// Linear velocity.
        pub linear: Vector3,
        /// Angular velocity.
        pub angular: Vector3,
    }
}

message! {
    /// `geometry_msgs/TwistStamped`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct TwistStamped = "geometry_msgs/TwistStamped" {
        /// Frame and time.
        pub header: Header,
        /// The twist.
        pub twist: Twist,
    }
}

message! {
    /// `geometry_msgs/TwistWithCovariance`: a twist and its 6×6 row-major covariance.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct TwistWithCovariance = "geometry_msgs/TwistWithCovariance" {
        /// The twist.
        pub twist: Twist,
        /// Row-major 6×6 covariance.
        pub covariance: [f64; 36],
    }
}

impl Default for TwistWithCovariance {
    fn default() -> Self {
        Self { twist: Twist::default(), covariance: [0.0; 36] }
    }
}

message! {
    /// `geometry_msgs/Transform`.
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub struct Transform = "geometry_msgs/Transform" {
        /// Translation.
        pub translation: Vector3,
        /// Rotation.
        pub rotation: Quaternion,
    }
}

message! {
    /// `geometry_msgs/TransformStamped`: the transform from `header.frame_id` to
    /// `child_frame_id`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct TransformStamped = "geometry_msgs/TransformStamped" {
        /// Parent frame and time.
        pub header: Header,
        /// Child frame.
        pub child_frame_id: String,
        /// The transform.
        pub transform: Transform,
    }
}

impl TransformStamped {
    /// A planar transform `parent` → `child` at `stamp`: translation (`x`, `y`, 0), rotation
    /// `yaw` about z (what amcl and slam_gmapping publish as map → odom).
    pub fn planar(parent: &str, child: &str, stamp: super::Time, x: f64, y: f64, yaw: f64) -> Self {
        Self {
            header: Header { seq: 0, stamp, frame_id: parent.into() },
            child_frame_id: child.into(),
            transform: Transform { translation: Vector3 { x, y, z: 0.0 }, rotation: Quaternion::from_yaw(yaw) },
        }
    }
}

message! {
    /// `geometry_msgs/Polygon`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct Polygon = "geometry_msgs/Polygon" {
        /// Vertices, in order.
        pub points: Vec<Point32>,
    }
}

message! {
    /// `geometry_msgs/PolygonStamped` (a costmap footprint).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct PolygonStamped = "geometry_msgs/PolygonStamped" {
        /// Frame and time.
        pub header: Header,
        /// The polygon.
        pub polygon: Polygon,
    }
}
