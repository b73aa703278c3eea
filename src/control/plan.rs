//! The plan as the local controllers use it: pruned behind the robot, its goal, and the two
//! distance maps dwa_local_planner scores with (cells from the plan, cells from the local goal)
//! over the local costmap; a plan running through an obstacle ahead is reported.

use super::ControlError;
use crate::costmap::cost::{INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION};
use crate::costmap::Costmap;
use crate::geometry::Pose2;
use std::collections::VecDeque;

/// Unreachable in a distance map.
pub const UNREACHABLE: f32 = f32::INFINITY;

/// The plan and its distance maps.
#[derive(Debug, Clone, Default)]
pub struct LocalPlan {
    poses: Vec<Pose2>,
    /// Cells (4-connected steps) from the nearest plan cell; `UNREACHABLE` where blocked.
    pub path_dist: Vec<f32>,
    /// Cells from the local goal.
    pub goal_dist: Vec<f32>,
    /// The last plan pose inside the costmap.
    pub local_goal: Pose2,
    size: (u32, u32),
    queue: VecDeque<u32>,
}

fn blocked(c: u8) -> bool {
    c == LETHAL_OBSTACLE || c == INSCRIBED_INFLATED_OBSTACLE || c == NO_INFORMATION
}

impl LocalPlan {
    /// Replaces the plan.
    pub fn set(&mut self, poses: &[Pose2]) -> Result<(), ControlError> {
        if poses.iter().any(|p| !(p.x.is_finite() && p.y.is_finite() && p.yaw.is_finite())) {
            return Err(ControlError::NotFinite("the plan"));
        }
        self.poses = poses.to_vec();
        Ok(())
    }

    /// The remaining poses.
    pub fn poses(&self) -> &[Pose2] {
        &self.poses
    }

    /// Checks a control cycle's inputs (finite state, a plan, the robot on the costmap) and
    /// returns the final goal.
    pub fn check_inputs(&self, state: &super::RobotState, costmap: &Costmap) -> Result<Pose2, ControlError> {
        let p = state.pose;
        if !(p.x.is_finite() && p.y.is_finite() && p.yaw.is_finite() && state.twist.is_finite()) {
            return Err(ControlError::NotFinite("the robot state"));
        }
        let goal = self.goal().ok_or(ControlError::NoPlan)?;
        if costmap.world_to_map(p.x, p.y).is_none() {
            return Err(ControlError::OffCostmap { x: p.x, y: p.y });
        }
        Ok(goal)
    }

    /// The final goal.
    pub fn goal(&self) -> Option<Pose2> {
        self.poses.last().copied()
    }

    /// Drops the poses before the one nearest the robot (`prune`), and fails when the robot is
    /// farther than `limit` from every pose.
    pub fn prune(&mut self, robot: Pose2, prune: bool, limit: f64) -> Result<(), ControlError> {
        if self.poses.is_empty() {
            return Err(ControlError::NoPlan);
        }
        let (k, d) = self
            .poses
            .iter()
            .enumerate()
            .map(|(i, p)| (i, (p.x - robot.x).hypot(p.y - robot.y)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        if d > limit {
            return Err(ControlError::OffPlan { distance: d, limit });
        }
        if prune && k > 0 {
            self.poses.drain(..k);
        }
        Ok(())
    }

    /// Recomputes the distance maps on `c`; fails if the plan between the robot and the local goal
    /// crosses a lethal, inscribed or unknown cell.
    pub fn update_maps(&mut self, c: &Costmap, robot: Pose2) -> Result<(), ControlError> {
        let (w, h) = (c.size_x(), c.size_y());
        let n = (w * h) as usize;
        self.size = (w, h);
        let data = c.data();
        let mut plan_cells = Vec::new();
        let robot_cell = c.world_to_map(robot.x, robot.y);
        for p in &self.poses {
            let Some((x, y)) = c.world_to_map(p.x, p.y) else { break };
            let i = (y * w + x) as usize;
            let near_robot = robot_cell.is_some_and(|(rx, ry)| rx.abs_diff(x) <= 2 && ry.abs_diff(y) <= 2);
            if blocked(data[i]) && !near_robot {
                return Err(ControlError::PlanBlocked { x: p.x, y: p.y, cell_x: x, cell_y: y, cost: data[i] });
            }
            plan_cells.push(i as u32);
            self.local_goal = *p;
        }
        if plan_cells.is_empty() {
            // The plan starts outside the costmap: aim at its first pose.
            self.local_goal = self.poses[0];
        }
        self.path_dist.clear();
        self.path_dist.resize(n, UNREACHABLE);
        self.goal_dist.clear();
        self.goal_dist.resize(n, UNREACHABLE);
        let seeds_goal: Vec<u32> = plan_cells.last().copied().into_iter().collect();
        Self::bfs(data, w, h, &plan_cells, &mut self.path_dist, &mut self.queue);
        Self::bfs(data, w, h, &seeds_goal, &mut self.goal_dist, &mut self.queue);
        Ok(())
    }

    /// Unit-step 4-connected breadth-first distances from `seeds` around blocked cells. The queue
    /// holds cell coordinates, so no division per cell.
    fn bfs(data: &[u8], w: u32, h: u32, seeds: &[u32], dist: &mut [f32], q: &mut VecDeque<u32>) {
        q.clear();
        for &s in seeds {
            if dist[s as usize] != 0.0 {
                dist[s as usize] = 0.0;
                q.push_back(((s / w) << 16) | (s % w));
            }
        }
        let wu = w as usize;
        while let Some(packed) = q.pop_front() {
            let (x, y) = (packed & 0xffff, packed >> 16);
            let i = y as usize * wu + x as usize;
            let d = dist[i] + 1.0;
            let mut visit = |j: usize, jx: u32, jy: u32| {
                if dist[j] > d && !blocked(data[j]) {
                    dist[j] = d;
                    q.push_back((jy << 16) | jx);
                }
            };
            if x > 0 {
                visit(i - 1, x - 1, y);
            }
            if x + 1 < w {
                visit(i + 1, x + 1, y);
            }
            if y > 0 {
                visit(i - wu, x, y - 1);
            }
            if y + 1 < h {
                visit(i + wu, x, y + 1);
            }
        }
    }

    /// A map's value at a world point (`UNREACHABLE` off the grid).
    pub fn at(map: &[f32], c: &Costmap, x: f64, y: f64) -> f32 {
        match c.world_to_map(x, y) {
            Some((mx, my)) => map.get((my * c.size_x() + mx) as usize).copied().unwrap_or(UNREACHABLE),
            None => UNREACHABLE,
        }
    }
}
