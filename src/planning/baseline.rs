//! The benchmark baseline: a plain binary-heap Dijkstra on the 8-connected grid over the same
//! planner costs (entering a cell costs its cost, times √2 diagonally), written for comparison.

use super::cost::CostModel;
use crate::costmap::Costmap;
use crate::geometry::Pose2;
use crate::total_order::TotalF64 as Key;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The baseline's path: cells from start to goal and its cost in planner units.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselinePath {
    /// Cells, start first.
    pub cells: Vec<(u32, u32)>,
    /// Sum of edge costs.
    pub cost: f64,
}

impl BaselinePath {
    /// The path as poses at the cells' centres (yaw 0), for [`super::path_cost`].
    pub fn poses(&self, c: &Costmap) -> Vec<Pose2> {
        self.cells
            .iter()
            .map(|&(x, y)| {
                let (wx, wy) = c.map_to_world(x, y);
                Pose2::new(wx, wy, 0.0)
            })
            .collect()
    }
}

/// Dijkstra from `start` to `goal` (cells); `None` if unreachable or either end is blocked.
pub fn baseline_dijkstra(c: &Costmap, model: &CostModel, start: (u32, u32), goal: (u32, u32)) -> Option<BaselinePath> {
    let (w, h) = (c.size_x() as usize, c.size_y() as usize);
    let idx = |x: usize, y: usize| y * w + x;
    let data = c.data();
    let mut dist = vec![f64::INFINITY; w * h];
    let mut prev = vec![u32::MAX; w * h];
    let s = idx(start.0 as usize, start.1 as usize);
    let g = idx(goal.0 as usize, goal.1 as usize);
    if !model.passable(data[g]) {
        return None;
    }
    dist[s] = 0.0;
    let mut heap = BinaryHeap::new();
    heap.push((Reverse(Key(0.0)), s as u32));
    while let Some((Reverse(Key(d)), n)) = heap.pop() {
        let n = n as usize;
        if d > dist[n] {
            continue;
        }
        if n == g {
            break;
        }
        let (x, y) = ((n % w) as i64, (n / w) as i64);
        for (dx, dy) in [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1)] {
            let (nx, ny) = (x + dx, y + dy);
            if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                continue;
            }
            let m = idx(nx as usize, ny as usize);
            let step = model.cost(data[m]) as f64 * if dx != 0 && dy != 0 { std::f64::consts::SQRT_2 } else { 1.0 };
            if !step.is_finite() {
                continue;
            }
            let nd = d + step;
            if nd < dist[m] {
                dist[m] = nd;
                prev[m] = n as u32;
                heap.push((Reverse(Key(nd)), m as u32));
            }
        }
    }
    if !dist[g].is_finite() {
        return None;
    }
    let mut cells = vec![goal];
    let mut n = g;
    while n != s {
        n = prev[n] as usize;
        cells.push(((n % w) as u32, (n / w) as u32));
    }
    cells.reverse();
    Some(BaselinePath { cells, cost: dist[g] })
}
