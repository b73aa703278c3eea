//! `visualization_msgs`: rviz markers (the people tracker's tracks as discs and velocity arrows).

use super::geometry_msgs::{Point, Pose, Vector3};
use super::std_msgs::{ColorRGBA, Header};
use super::Duration;

message! {
    /// `visualization_msgs/Marker`: one rviz shape; `type` and `action` take the constants below.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct Marker = "visualization_msgs/Marker" {
        /// Frame and time.
        pub header: Header,
        /// Namespace; with `id` names the marker.
        pub ns: String,
        /// Id within the namespace.
        pub id: i32,
        /// The shape ([`Marker::ARROW`], [`Marker::CYLINDER`], ...).
        pub r#type: i32,
        /// [`Marker::ADD`], [`Marker::DELETE`] or [`Marker::DELETEALL`].
        pub action: i32,
        /// Where the shape is.
        pub pose: Pose,
        /// Its size, metres.
        pub scale: Vector3,
        /// Its colour.
        pub color: ColorRGBA,
        /// How long rviz keeps it (zero: until replaced).
        pub lifetime: Duration,
        /// Whether rviz transforms it again every frame.
        pub frame_locked: bool,
        /// Points of list shapes.
        pub points: Vec<Point>,
        /// Per-point colours of list shapes.
        pub colors: Vec<ColorRGBA>,
        /// Text of a text marker.
        pub text: String,
        /// Mesh of a mesh marker.
        pub mesh_resource: String,
        /// Whether the mesh's own materials are used.
        pub mesh_use_embedded_materials: bool,
    }
}

impl Marker {
    /// An arrow along the pose's x axis (`scale`: length, shaft and head diameters).
    pub const ARROW: i32 = 0;
    /// A sphere.
    pub const SPHERE: i32 = 2;
    /// A cylinder (`scale`: x and y diameters, z height).
    pub const CYLINDER: i32 = 3;
    /// A text facing the camera.
    pub const TEXT_VIEW_FACING: i32 = 9;
    /// Add or replace.
    pub const ADD: i32 = 0;
    /// Delete one marker.
    pub const DELETE: i32 = 2;
    /// Delete every marker of the display.
    pub const DELETEALL: i32 = 3;
}

message! {
    /// `visualization_msgs/MarkerArray`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct MarkerArray = "visualization_msgs/MarkerArray" {
        /// The markers.
        pub markers: Vec<Marker>,
    }
}
