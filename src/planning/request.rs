//! Checking a planning request against the costmap: start and goal on the map, the start's cell,
//! the planner window, and the goal candidates the tolerance allows (nearest first).

use super::cost::CostModel;
use super::{PlanError, PlannerConfig};
use crate::costmap::cost::LETHAL_OBSTACLE;
use crate::costmap::{Costmap, Window};
use crate::geometry::Pose2;

pub(crate) struct Request {
    pub start: Pose2,
    pub goal: Pose2,
    pub start_cell: (u32, u32),
    pub goal_cell: (u32, u32),
    pub start_in_inscribed: bool,
    /// Passable cells the plan may end in, nearest to the goal first (the goal's own cell first
    /// when it is passable).
    pub goal_cells: Vec<(u32, u32)>,
    pub window: Window,
    /// Start position inside its cell, cells, relative to the centre.
    pub start_offset: (f64, f64),
    goal_offset: (f64, f64),
}

fn offset(c: &Costmap, p: Pose2, cell: (u32, u32)) -> (f64, f64) {
    let (ox, oy) = c.origin();
    let r = c.resolution();
    ((p.x - ox) / r - cell.0 as f64 - 0.5, (p.y - oy) / r - cell.1 as f64 - 0.5)
}

impl Request {
    pub fn new(
        cfg: &PlannerConfig,
        model: &CostModel,
        c: &Costmap,
        start: Pose2,
        goal: Pose2,
        tolerance: f64,
    ) -> Result<Self, PlanError> {
        for (what, p) in [("start", start), ("goal", goal)] {
            if !(p.x.is_finite() && p.y.is_finite() && p.yaw.is_finite()) {
                return Err(PlanError::NotFinite { what, x: p.x, y: p.y, yaw: p.yaw });
            }
        }
        let start_cell = c.world_to_map(start.x, start.y).ok_or(PlanError::StartOffMap { x: start.x, y: start.y })?;
        let goal_cell = c.world_to_map(goal.x, goal.y).ok_or(PlanError::GoalOffMap {
            x: goal.x,
            y: goal.y,
            detail: String::new(),
        })?;
        let start_cost = c.cost(start_cell.0, start_cell.1).unwrap_or(LETHAL_OBSTACLE);
        if start_cost == LETHAL_OBSTACLE {
            return Err(PlanError::StartInLethal {
                x: start.x,
                y: start.y,
                cell_x: start_cell.0,
                cell_y: start_cell.1,
                cost: start_cost,
            });
        }
        let start_in_inscribed = !model.passable(start_cost);

        let mut window = c.full_window();
        if cfg.planner_window_x > 0.0 || cfg.planner_window_y > 0.0 {
            let half = |m: f64, n: u32| {
                if m > 0.0 {
                    ((m / c.resolution() / 2.0).ceil() as u32).max(1)
                } else {
                    n
                }
            };
            let (hx, hy) = (half(cfg.planner_window_x, c.size_x()), half(cfg.planner_window_y, c.size_y()));
            window = c.clip(Window {
                x0: start_cell.0.saturating_sub(hx),
                y0: start_cell.1.saturating_sub(hy),
                xn: start_cell.0.saturating_add(hx + 1),
                yn: start_cell.1.saturating_add(hy + 1),
            });
            let inside = goal_cell.0 >= window.x0
                && goal_cell.0 < window.xn
                && goal_cell.1 >= window.y0
                && goal_cell.1 < window.yn;
            if !inside {
                return Err(PlanError::GoalOffMap {
                    x: goal.x,
                    y: goal.y,
                    detail: format!(
                        " window of {:.2} x {:.2} m around the start (planner_window_x/y)",
                        cfg.planner_window_x, cfg.planner_window_y
                    ),
                });
            }
        }

        let goal_cost = c.cost(goal_cell.0, goal_cell.1).unwrap_or(LETHAL_OBSTACLE);
        let passable = |x: u32, y: u32| c.cost(x, y).is_some_and(|v| model.passable(v));
        let mut goal_cells = Vec::new();
        if passable(goal_cell.0, goal_cell.1) {
            goal_cells.push(goal_cell);
        }
        if tolerance > 0.0 {
            // The square of the tolerance, clipped to the window first: a huge tolerance (a
            // `make_plan` caller's 1e30) scans the window once instead of 10^60 cells.
            let r = (tolerance / c.resolution()).ceil().min(f64::from(u32::MAX)) as i64;
            let (gx, gy) = (i64::from(goal_cell.0), i64::from(goal_cell.1));
            let xs = (gx - r).max(i64::from(window.x0))..(gx + r + 1).min(i64::from(window.xn));
            let ys = (gy - r).max(i64::from(window.y0))..(gy + r + 1).min(i64::from(window.yn));
            let mut ring: Vec<(f64, (u32, u32))> = Vec::new();
            for y in ys {
                for x in xs.clone() {
                    if x == gx && y == gy {
                        continue;
                    }
                    // Inside the window, so within u32.
                    let (x, y) = (x as u32, y as u32);
                    let (wx, wy) = c.map_to_world(x, y);
                    let d = (wx - goal.x).hypot(wy - goal.y);
                    if d <= tolerance && passable(x, y) {
                        ring.push((d, (x, y)));
                    }
                }
            }
            ring.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            goal_cells.extend(ring.into_iter().map(|(_, cell)| cell));
        }
        if goal_cells.is_empty() {
            return Err(PlanError::GoalInLethal {
                x: goal.x,
                y: goal.y,
                cell_x: goal_cell.0,
                cell_y: goal_cell.1,
                cost: goal_cost,
                tolerance,
            });
        }
        Ok(Self {
            start,
            goal,
            start_cell,
            goal_cell,
            start_in_inscribed,
            goal_cells,
            window,
            start_offset: offset(c, start, start_cell),
            goal_offset: offset(c, goal, goal_cell),
        })
    }

    /// Where gradient descent begins inside the chosen goal cell.
    pub fn goal_offset_for(&self, cell: (u32, u32)) -> (f64, f64) {
        if cell == self.goal_cell {
            self.goal_offset
        } else {
            (0.0, 0.0)
        }
    }

    /// The goal as planned: the requested pose, or the chosen cell's centre with the goal heading.
    pub fn planned_goal(&self, cell: (u32, u32), c: &Costmap) -> Pose2 {
        if cell == self.goal_cell {
            self.goal
        } else {
            let (x, y) = c.map_to_world(cell.0, cell.1);
            Pose2::new(x, y, self.goal.yaw)
        }
    }

    pub fn no_path_error(&self) -> PlanError {
        PlanError::NoPath {
            sx: self.start.x,
            sy: self.start.y,
            scx: self.start_cell.0,
            scy: self.start_cell.1,
            gx: self.goal.x,
            gy: self.goal.y,
            gcx: self.goal_cell.0,
            gcy: self.goal_cell.1,
        }
    }
}

/// Cost of a path in planner units: each segment's length in cells times the mean planner cost
/// of the cells at its two ends (infinite if a pose is off the map or blocked).
pub fn path_cost(c: &Costmap, model: &CostModel, poses: &[Pose2]) -> f64 {
    let cell_cost = |p: &Pose2| -> f64 {
        match c.world_to_map(p.x, p.y) {
            Some((x, y)) => model.cost(c.cost(x, y).unwrap_or(LETHAL_OBSTACLE)) as f64,
            None => f64::INFINITY,
        }
    };
    let r = c.resolution();
    poses
        .windows(2)
        .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y) / r * 0.5 * (cell_cost(&w[0]) + cell_cost(&w[1])))
        .sum()
}
