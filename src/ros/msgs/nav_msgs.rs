//! `nav_msgs`: maps, odometry, paths and the `GetPlan`, `GetMap`, `SetMap`, `LoadMap` services.

use super::geometry_msgs::{Pose, PoseStamped, PoseWithCovariance, PoseWithCovarianceStamped, TwistWithCovariance};
use super::std_msgs::Header;
use super::Time;

message! {
    /// `nav_msgs/MapMetaData`: size, resolution and origin of an occupancy grid.
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub struct MapMetaData = "nav_msgs/MapMetaData" {
        /// When the map was loaded.
        pub map_load_time: Time,
        /// Metres per cell.
        pub resolution: f32,
        /// Cells along x.
        pub width: u32,
        /// Cells along y.
        pub height: u32,
        /// Pose of cell (0, 0)'s corner in the map frame.
        pub origin: Pose,
    }
}

message! {
    /// `nav_msgs/OccupancyGrid`: row-major cells from (0, 0), 0 free … 100 occupied, −1 unknown.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct OccupancyGrid = "nav_msgs/OccupancyGrid" {
        /// Frame and time.
        pub header: Header,
        /// Size, resolution, origin.
        pub info: MapMetaData,
        /// `width × height` cells, row-major.
        pub data: Vec<i8>,
    }
}

message! {
    /// `nav_msgs/Odometry`: pose in `header.frame_id`, twist in `child_frame_id`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct Odometry = "nav_msgs/Odometry" {
        /// Frame of the pose and time.
        pub header: Header,
        /// Frame of the twist.
        pub child_frame_id: String,
        /// Pose estimate.
        pub pose: PoseWithCovariance,
        /// Velocity estimate.
        pub twist: TwistWithCovariance,
    }
}

message! {
    /// `nav_msgs/Path`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct Path = "nav_msgs/Path" {
        /// Frame and time.
        pub header: Header,
        /// The poses, start first.
        pub poses: Vec<PoseStamped>,
    }
}

message! {
    /// Request of `nav_msgs/GetPlan` (`move_base/make_plan`).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct GetPlanRequest = "nav_msgs/GetPlanRequest" {
        /// Start pose.
        pub start: PoseStamped,
        /// Goal pose.
        pub goal: PoseStamped,
        /// How far (m, in x and y) the goal may move if it is obstructed.
        pub tolerance: f32,
    }
}

message! {
    /// Response of `nav_msgs/GetPlan`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct GetPlanResponse = "nav_msgs/GetPlanResponse" {
        /// The plan (empty if none was found).
        pub plan: Path,
    }
}

service! {
    /// `nav_msgs/GetPlan`: a plan from a start to a goal pose.
    pub struct GetPlan = "nav_msgs/GetPlan" (GetPlanRequest, GetPlanResponse);
}

message! {
    /// Request of `nav_msgs/GetMap` (`static_map`): no fields.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub struct GetMapRequest = "nav_msgs/GetMapRequest" {}
}

message! {
    /// Response of `nav_msgs/GetMap`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct GetMapResponse = "nav_msgs/GetMapResponse" {
        /// The map.
        pub map: OccupancyGrid,
    }
}

service! {
    /// `nav_msgs/GetMap`: the map.
    pub struct GetMap = "nav_msgs/GetMap" (GetMapRequest, GetMapResponse);
}

message! {
    /// Request of `nav_msgs/SetMap` (amcl's `set_map`).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct SetMapRequest = "nav_msgs/SetMapRequest" {
        /// The new map.
        pub map: OccupancyGrid,
        /// Where the robot is on it.
        pub initial_pose: PoseWithCovarianceStamped,
    }
}

message! {
    /// Response of `nav_msgs/SetMap`.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub struct SetMapResponse = "nav_msgs/SetMapResponse" {
        /// Whether the map was taken.
        pub success: bool,
    }
}

service! {
    /// `nav_msgs/SetMap`: a new map with an initial pose.
    pub struct SetMap = "nav_msgs/SetMap" (SetMapRequest, SetMapResponse);
}

message! {
    /// Request of `nav_msgs/LoadMap` (map_server's `change_map`).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct LoadMapRequest = "nav_msgs/LoadMapRequest" {
        /// `file:///path/map.yaml`, a plain path, or `package://pkg/path`.
        pub map_url: String,
    }
}

message! {
    /// Response of `nav_msgs/LoadMap`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct LoadMapResponse = "nav_msgs/LoadMapResponse" {
        /// The map (valid when `result` is `RESULT_SUCCESS`).
        pub map: OccupancyGrid,
        /// One of the `RESULT_*` codes.
        pub result: u8,
    }
}

impl LoadMapResponse {
    /// Loaded.
    pub const RESULT_SUCCESS: u8 = 0;
    /// No such file.
    pub const RESULT_MAP_DOES_NOT_EXIST: u8 = 1;
    /// The image could not be read.
    pub const RESULT_INVALID_MAP_DATA: u8 = 2;
    /// The YAML is wrong.
    pub const RESULT_INVALID_MAP_METADATA: u8 = 3;
    /// Anything else.
    pub const RESULT_UNDEFINED_FAILURE: u8 = 255;
}

service! {
    /// `nav_msgs/LoadMap`: load another map.
    pub struct LoadMap = "nav_msgs/LoadMap" (LoadMapRequest, LoadMapResponse);
}
