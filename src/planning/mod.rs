//! Global planners on a [`Costmap`]: a potential-field planner with navfn / GlobalPlanner
//! semantics (Dijkstra wavefront with quadratic interpolation, gradient-descent or grid path), A*
//! on the same cost model, goal tolerance, orientation modes, and a plain binary-heap Dijkstra kept
//! as the benchmark baseline. Planners never modify the costmap they are given.

mod baseline;
mod config;
mod cost;
mod extract;
mod helper;
mod orientation;
mod potential;
mod relax;
mod request;
mod smoothing;
mod wavefront;

pub use baseline::{baseline_dijkstra, BaselinePath};
pub use config::{OrientationMode, PlannerConfig, PlannerKind};
pub use cost::CostModel;
pub use orientation::apply_orientation;
pub use potential::PotentialPlanner;
pub use request::path_cost;
pub use smoothing::{smooth_path, SmoothingConfig};

use crate::costmap::Costmap;
use crate::geometry::Pose2;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Lets another thread stop a search, and bounds it in time.
#[derive(Clone, Default)]
pub struct CancelToken {
    flag: Arc<AtomicBool>,
    deadline: Option<(Arc<dyn crate::clock::Clock>, f64)>,
}

impl std::fmt::Debug for CancelToken {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CancelToken").field("cancelled", &self.is_cancelled()).finish()
    }
}

impl CancelToken {
    /// A token that never fires until [`CancelToken::cancel`] is called.
    pub fn new() -> Self {
        Self::default()
    }

    /// A token that also fires when `clock` passes `deadline` (seconds).
    pub fn with_deadline(clock: Arc<dyn crate::clock::Clock>, deadline: f64) -> Self {
        Self { flag: Arc::default(), deadline: Some((clock, deadline)) }
    }

    /// Asks the search to stop.
    pub fn cancel(&self) {
        self.flag.store(true, Ordering::SeqCst);
    }

    /// Whether `cancel` was called.
    pub fn is_cancelled(&self) -> bool {
        self.flag.load(Ordering::SeqCst)
    }

    /// The error to stop with, if any.
    pub(crate) fn check(&self) -> Result<(), PlanError> {
        if self.is_cancelled() {
            return Err(PlanError::Cancelled);
        }
        if let Some((clock, deadline)) = &self.deadline {
            if clock.now() > *deadline {
                return Err(PlanError::Timeout { deadline: *deadline });
            }
        }
        Ok(())
    }
}

/// Why no plan was made. Each names the pose (metres) and the cell.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The start is not on the costmap.
    #[error("start ({x:.3}, {y:.3}) is off the costmap")]
    StartOffMap {
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
    },
    /// The start cell holds an obstacle.
    #[error("start ({x:.3}, {y:.3}) is in lethal space (cell ({cell_x}, {cell_y}), cost {cost})")]
    StartInLethal {
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
        /// Cell column.
        cell_x: u32,
        /// Cell row.
        cell_y: u32,
        /// The cell's cost.
        cost: u8,
    },
    /// The goal is not on the costmap (or outside the planner window).
    #[error("goal ({x:.3}, {y:.3}) is off the costmap{detail}")]
    GoalOffMap {
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
        /// Extra context (e.g. the planner window).
        detail: String,
    },
    /// The goal is blocked and no reachable free cell lies within the tolerance.
    #[error("goal ({x:.3}, {y:.3}) is in lethal space (cell ({cell_x}, {cell_y}), cost {cost}) and no reachable free cell is within {tolerance:.3} m")]
    GoalInLethal {
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
        /// Cell column.
        cell_x: u32,
        /// Cell row.
        cell_y: u32,
        /// The cell's cost.
        cost: u8,
        /// The tolerance searched, metres.
        tolerance: f64,
    },
    /// Start and goal are not connected through passable cells.
    #[error("no path from ({sx:.3}, {sy:.3}) (cell ({scx}, {scy})) to ({gx:.3}, {gy:.3}) (cell ({gcx}, {gcy}))")]
    NoPath {
        /// Start x, metres.
        sx: f64,
        /// Start y, metres.
        sy: f64,
        /// Start cell column.
        scx: u32,
        /// Start cell row.
        scy: u32,
        /// Goal x, metres.
        gx: f64,
        /// Goal y, metres.
        gy: f64,
        /// Goal cell column.
        gcx: u32,
        /// Goal cell row.
        gcy: u32,
    },
    /// The search was cancelled.
    #[error("planning was cancelled")]
    Cancelled,
    /// The search ran past its deadline.
    #[error("planning timed out (deadline {deadline:.3} s)")]
    Timeout {
        /// The deadline, seconds on the planner's clock.
        deadline: f64,
    },
    /// A pose is NaN or infinite.
    #[error("{what} pose ({x}, {y}, {yaw}) is not finite")]
    NotFinite {
        /// "start" or "goal".
        what: &'static str,
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// yaw.
        yaw: f64,
    },
}

/// A planned path in the costmap's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Poses from start to goal (metres, radians); the last is the goal as reached.
    pub poses: Vec<Pose2>,
    /// The goal actually planned to (differs from the request when tolerance moved it).
    pub goal: Pose2,
    /// The start cell was inside the inscribed (or other non-lethal blocked) zone; the plan leaves it.
    pub start_in_inscribed: bool,
    /// Cells the search expanded.
    pub expanded: usize,
}

/// A global planner: `plan` on a costmap from start to goal.
pub trait GlobalPlanner {
    /// Plans from `start` to `goal` (costmap frame). `tolerance` (metres) lets the goal move to the
    /// nearest reachable cell; `None` uses the configured `default_tolerance`.
    fn plan(
        &mut self,
        costmap: &Costmap,
        start: Pose2,
        goal: Pose2,
        tolerance: Option<f64>,
        cancel: &CancelToken,
    ) -> Result<Plan, PlanError>;
}
