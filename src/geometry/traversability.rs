//! What a learned traversability model says about the floor around the robot, in the map frame:
//! the data a camera model hands to the costmap's learned layer.

use super::Point2;

/// One bird's-eye cell of an observation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraversabilityCell {
    /// Map-frame position of the cell's centre, metres.
    pub x: f64,
    /// Map-frame position of the cell's centre, metres.
    pub y: f64,
    /// Probability that the point is a hazard (solid, glass, drop), in [0, 1].
    pub hazard: f32,
    /// Probability that it is a slow zone (rug, cable, wet floor), in [0, 1].
    pub slow: f32,
}

/// What one camera frame's model output says about the floor around the robot.
#[derive(Debug, Clone, Default)]
pub struct TraversabilityObservation {
    /// Time of the frame, seconds on the costmap's clock.
    pub stamp: f64,
    /// The camera's map-frame position (cells beyond the layer's `max_range` of it are dropped).
    pub origin: Point2,
    /// The cells seen. Non-finite positions or probabilities are skipped.
    pub cells: Vec<TraversabilityCell>,
}
