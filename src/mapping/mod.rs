//! 2D laser SLAM: a correlative scan matcher (branch and bound over a multi-resolution likelihood
//! grid, then Gauss–Newton refinement), a keyframe pose graph with verified loop closures against
//! older submaps, a sparse Levenberg–Marquardt back end, and the occupancy grid rebuilt from the
//! optimised poses with log-odds and Bresenham free space. Nothing here knows ROS or the simulator:
//! [`Slam::add_scan`] takes a scan and the odometry pose at its stamp.

mod beams;
mod config;
mod dynamic;
mod error;
mod graph;
mod grid;
mod matcher;
mod occupancy;
mod slam;

pub use beams::{scan_beams, Beam, ScanBeams, MIN_RETURNS};
pub use config::{Mode, SlamConfig};
pub use dynamic::DynamicFilter;
pub use error::MappingError;
pub use graph::{Edge, EdgeKind, OptimizeReport, PoseGraph};
pub use grid::LikelihoodGrid;
pub use matcher::{match_scan, Match, Penalty, SearchWindow};
pub use occupancy::{bresenham, LogOddsGrid, LogOddsModel};
pub use slam::{Keyframe, LoopClosure, Slam, SlamStats, Update};

#[cfg(test)]
pub(crate) mod testing;
