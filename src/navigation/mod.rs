//! The move_base executive: an explicit state machine (planning → controlling → clearing, ending
//! in succeeded, aborted or preempted) driving a global planner and a local controller over two
//! layered costmaps, with move_base's patience timers, oscillation detection and recovery
//! behaviours, and patience with people in the way (`waiting`). Time comes from the caller (`now` in every call), so a simulated run is
//! deterministic. `stack` reads what a move_base parameter tree means (planners, controller,
//! costmaps) for every caller.

mod config;
mod escape;
mod executive;
mod stack;
mod waiting;

pub use config::{AffectedMaps, MoveBaseConfig, Recovery};
pub use escape::ESCAPE_STALL_S;
pub use executive::{AbortReason, Executive, Inputs, NavState, Outcome, Output, Trigger};
pub use stack::{
    global_planner_kind, LocalPlanner, Stack, StackConfig, StackDefaults, StackError, GLOBAL_PLANNERS, LOCAL_PLANNERS,
};
