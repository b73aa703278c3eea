//! `sensor_msgs`: laser scans, point clouds, images and camera calibration.

use super::std_msgs::Header;

message! {
    /// `sensor_msgs/LaserScan`: a planar scan, counter-clockwise from `angle_min`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct LaserScan = "sensor_msgs/LaserScan" {
        /// Frame of the scanner and acquisition time of the first ray.
        pub header: Header,
        /// Angle of the first ray (rad).
        pub angle_min: f32,
        /// Angle of the last ray (rad).
        pub angle_max: f32,
        /// Angle between rays (rad).
        pub angle_increment: f32,
        /// Time between rays (s).
        pub time_increment: f32,
        /// Time between scans (s).
        pub scan_time: f32,
        /// Shortest valid range (m).
        pub range_min: f32,
        /// Longest valid range (m).
        pub range_max: f32,
        /// Ranges (m); outside [`range_min`, `range_max`] means no return.
        pub ranges: Vec<f32>,
        /// Intensities (device units), empty or one per range.
        pub intensities: Vec<f32>,
    }
}

message! {
    /// `sensor_msgs/PointField`: one field of a [`PointCloud2`] point; `datatype` is one of the
    /// associated constants.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct PointField = "sensor_msgs/PointField" {
        /// Field name (`x`, `y`, `z`, `intensity`, `rgb`…).
        pub name: String,
        /// Byte offset in the point.
        pub offset: u32,
        /// Element type ([`PointField::INT8`] … [`PointField::FLOAT64`]).
        pub datatype: u8,
        /// Number of elements.
        pub count: u32,
    }
}

impl PointField {
    /// `int8`.
    pub const INT8: u8 = 1;
    /// `uint8`.
    pub const UINT8: u8 = 2;
    /// `int16`.
    pub const INT16: u8 = 3;
    /// `uint16`.
    pub const UINT16: u8 = 4;
    /// `int32`.
    pub const INT32: u8 = 5;
    /// `uint32`.
    pub const UINT32: u8 = 6;
    /// `float32`.
    pub const FLOAT32: u8 = 7;
    /// `float64`.
    pub const FLOAT64: u8 = 8;
}

message! {
    /// `sensor_msgs/PointCloud2`: `height × width` points of `point_step` bytes each.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct PointCloud2 = "sensor_msgs/PointCloud2" {
        /// Frame and acquisition time.
        pub header: Header,
        /// Rows (1 for an unordered cloud).
        pub height: u32,
        /// Points per row.
        pub width: u32,
        /// Layout of a point.
        pub fields: Vec<PointField>,
        /// Whether `data` is big-endian.
        pub is_bigendian: bool,
        /// Bytes per point.
        pub point_step: u32,
        /// Bytes per row.
        pub row_step: u32,
        /// `row_step × height` bytes.
        pub data: Vec<u8>,
        /// No invalid points.
        pub is_dense: bool,
    }
}

message! {
    /// `sensor_msgs/Image`: uncompressed, `height` rows of `step` bytes.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct Image = "sensor_msgs/Image" {
        /// Optical frame and acquisition time.
        pub header: Header,
        /// Rows.
        pub height: u32,
        /// Columns.
        pub width: u32,
        /// Pixel encoding (`rgb8`, `bgr8`, `mono8`, `16UC1`…).
        pub encoding: String,
        /// Whether multi-byte pixels are big-endian (0 or 1).
        pub is_bigendian: u8,
        /// Bytes per row.
        pub step: u32,
        /// `step × height` bytes.
        pub data: Vec<u8>,
    }
}

message! {
    /// `sensor_msgs/RegionOfInterest`: a window of an image.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
    pub struct RegionOfInterest = "sensor_msgs/RegionOfInterest" {
        /// Leftmost pixel.
        pub x_offset: u32,
        /// Topmost pixel.
        pub y_offset: u32,
        /// Height.
        pub height: u32,
        /// Width.
        pub width: u32,
        /// Whether a rectified image should be computed for the window.
        pub do_rectify: bool,
    }
}

message! {
    /// `sensor_msgs/CameraInfo`: calibration of a camera. The matrices are row-major; ROS names
    /// them `D`, `K`, `R`, `P`.
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct CameraInfo = "sensor_msgs/CameraInfo" {
        /// Optical frame and time.
        pub header: Header,
        /// Calibrated image rows.
        pub height: u32,
        /// Calibrated image columns.
        pub width: u32,
        /// Distortion model (`plumb_bob`, `rational_polynomial`, `equidistant`).
        pub distortion_model: String,
        /// `D`: distortion parameters.
        pub d: Vec<f64>,
        /// `K`: 3×3 intrinsic matrix.
        pub k: [f64; 9],
        /// `R`: 3×3 rectification rotation.
        pub r: [f64; 9],
        /// `P`: 3×4 projection matrix.
        pub p: [f64; 12],
        /// Horizontal binning.
        pub binning_x: u32,
        /// Vertical binning.
        pub binning_y: u32,
        /// Region of interest.
        pub roi: RegionOfInterest,
    }
}

impl From<LaserScan> for crate::geometry::LaserScan {
    /// The planar scan the costmaps, amcl and the mapper take (the header and intensities stay
    /// with the message).
    fn from(m: LaserScan) -> Self {
        crate::geometry::LaserScan {
            angle_min: m.angle_min,
            angle_increment: m.angle_increment,
            range_min: m.range_min,
            range_max: m.range_max,
            ranges: m.ranges,
        }
    }
}
