//! The planar laser scan every consumer reads (the obstacle layer, amcl, the simulator's laser).

/// A planar laser scan (`sensor_msgs/LaserScan` fields).
#[derive(Debug, Clone, PartialEq)]
pub struct LaserScan {
    /// Angle of the first beam, radians.
    pub angle_min: f32,
    /// Angle between beams, radians.
    pub angle_increment: f32,
    /// Shortest valid range, metres.
    pub range_min: f32,
    /// Longest valid range, metres; readings at or beyond it are not returns.
    pub range_max: f32,
    /// One range per beam, metres (NaN and ±inf allowed).
    pub ranges: Vec<f32>,
}
