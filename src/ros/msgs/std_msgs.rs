//! `std_msgs`: Header, String, Empty, Float64, ColorRGBA and the `float32` multi-array.

use super::Time;

message! {
    /// `std_msgs/Header`: sequence number, stamp and coordinate frame of stamped data.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct Header = "std_msgs/Header" {
        /// Sequence number (roscpp and rospy publishers fill it in).
        pub seq: u32,
        /// Time of the data.
        pub stamp: Time,
        /// Frame the data is in.
        pub frame_id: std::string::String,
    }
}

impl Header {
    /// A header in `frame_id` at `stamp`, sequence number 0.
    pub fn new(frame_id: impl Into<std::string::String>, stamp: Time) -> Self {
        Self { seq: 0, stamp, frame_id: frame_id.into() }
    }
}

message! {
    /// `std_msgs/String`.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct String = "std_msgs/String" {
        /// The text.
        pub data: std::string::String,
    }
}

message! {
    /// `std_msgs/Float64`.
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub struct Float64 = "std_msgs/Float64" {
        /// The value.
        pub data: f64,
    }
}

message! {
    /// `std_msgs/Empty`: no fields.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
    pub struct Empty = "std_msgs/Empty" {}
}

message! {
    /// `std_msgs/MultiArrayDimension`: one dimension of a multi-array layout.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct MultiArrayDimension = "std_msgs/MultiArrayDimension" {
        /// Name of the dimension.
        pub label: std::string::String,
        /// Size of the dimension (in elements).
        pub size: u32,
        /// Stride of the dimension (in elements).
        pub stride: u32,
    }
}

message! {
    /// `std_msgs/MultiArrayLayout`: how a multi-array's flat data is laid out.
    #[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
    pub struct MultiArrayLayout = "std_msgs/MultiArrayLayout" {
        /// The dimensions, outermost first.
        pub dim: Vec<MultiArrayDimension>,
        /// Padding elements at the front of the data.
        pub data_offset: u32,
    }
}

message! {
    /// `std_msgs/Float32MultiArray` (e.g. per-wheel speeds).
    #[derive(Debug, Clone, PartialEq, Default)]
    pub struct Float32MultiArray = "std_msgs/Float32MultiArray" {
        /// Layout of `data`.
        pub layout: MultiArrayLayout,
        /// The elements.
        pub data: Vec<f32>,
    }
}

impl Float32MultiArray {
    /// A one-dimensional array labelled `label`.
    pub fn vector(label: impl Into<std::string::String>, data: Vec<f32>) -> Self {
        let n = data.len() as u32;
        let dim = vec![MultiArrayDimension { label: label.into(), size: n, stride: n }];
        Self { layout: MultiArrayLayout { dim, data_offset: 0 }, data }
    }
}

message! {
    /// `std_msgs/ColorRGBA`: a colour, each channel in [0, 1] (rviz markers).
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub struct ColorRGBA = "std_msgs/ColorRGBA" {
        /// Red.
        pub r: f32,
        /// Green.
        pub g: f32,
        /// Blue.
        pub b: f32,
        /// Opacity.
        pub a: f32,
    }
}
