//! ferrobase: a Rust drop-in for the ROS 1 navigation stack (`map_server`, `costmap_2d`,
//! `move_base`, `amcl`), wire-compatible with ROS 1, plus object fetch from a spoken or typed
//! command.
//!
//! Modules, from the bottom up (dependencies point one way, downward; ARCHITECTURE.md has the map):
//! - [`params`]: rosparam-tolerant YAML, the one parameter reader and [`params::ParamError`];
//!   [`geometry`]: poses, points, footprints, polygons, the laser scan, the 1-D distance transform;
//!   [`clock`]: injected time; [`total_order`]: ordered floats for queues; [`sampling`]: seeded
//!   normal samples; [`files`]: whole-file reads with a size limit and [`sync`]: mutexes that survive
//!   a panicking holder (both below everything).
//! - [`map`]: occupancy grids and the map_server YAML + PGM/PNG format; [`kinematics`]: omni and
//!   differential bases, wheel limits; [`vision`]: the CNN backbone.
//! - [`perception`]: the RGB-D capture, depth-to-map projection, segmentation and RGB-D object
//!   proposals; [`costmap`]: the layered costmap (static, obstacle, voxel, inflation layers), costmap_2d-compatible;
//!   [`planning`]: global planners (navfn / GlobalPlanner potential field, A*); [`control`]: DWA and
//!   MPC local controllers; [`localization`]: amcl; [`mapping`]: 2D laser SLAM; [`mack`]: MACK
//!   cross-modal retrieval.
//! - [`navigation`]: the move_base executive and the stack built from its parameters; [`fetch`]:
//!   the object-fetch mission; [`sim`]: the embedded simulator.
//! - [`ros`]: the ROS 1 bridge and its nodes (feature `ros1`); [`mod@bench`]: the `ferrobase bench`
//!   measurements with their in-repo baselines.
#![warn(missing_docs)]

pub mod bench;
pub mod clock;
pub mod control;
pub mod costmap;
pub mod fetch;
pub mod files;
pub mod geometry;
pub mod kinematics;
pub mod learn;
pub mod localization;
pub mod mack;
pub mod map;
pub mod mapping;
pub mod navigation;
pub mod params;
pub mod perception;
pub mod planning;
#[cfg(feature = "ros1")]
pub mod ros;
pub mod sampling;
pub mod sim;
pub mod sync;
pub mod total_order;
pub mod vision;
