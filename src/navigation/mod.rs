//! The move_base executive: an explicit state machine (planning → controlling → clearing, ending
//! in succeeded, aborted or preempted) driving a global planner and a local controller over two
//! layered costmaps, with move_base's patience timers, oscillation detection and recovery
//! behaviours. Time comes from the caller (`now` in every call), so a simulated run is
//! deterministic.

mod config;
mod executive;

pub use config::{AffectedMaps, MoveBaseConfig, Recovery};
pub use executive::{Executive, Inputs, NavState, Outcome, Output, Trigger};
