//! ferrobase: a Rust drop-in for the ROS 1 navigation stack (`map_server`, `costmap_2d`,
//! `move_base`, `amcl`), wire-compatible with ROS 1, plus object fetch and learned costmap layers.
//!
//! Modules, from the bottom up (dependencies point one way, downward):
//! - [`geometry`]: poses, points, footprints.
//! - [`map`]: occupancy grids and the map_server YAML + PGM/PNG format.
//! - [`costmap`]: the layered costmap (static, obstacle, inflation layers), costmap_2d-compatible.
//! - [`planning`]: global planners (navfn / GlobalPlanner potential field, A*) on a costmap.
//! - [`clock`]: injected time; [`total_order`]: ordered floats for queues.
//! - [`bench`]: the benchmarks the `ferrobase bench` subcommands run, with their in-repo baselines.
#![warn(missing_docs)]

pub mod bench;
pub mod clock;
pub mod control;
pub mod costmap;
pub mod fetch;
pub mod geometry;
pub mod kinematics;
pub mod localization;
pub mod mack;
pub mod map;
pub mod navigation;
pub mod planning;
#[cfg(feature = "ros1")]
pub mod ros;
pub mod sim;
pub mod total_order;
pub mod vision;
