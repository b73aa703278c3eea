//! The planner's cost of entering a cell: `neutral_cost + cost_factor · c` for a costmap cost `c`
//! below `lethal_cost`, unknown cells at `lethal_cost − 1` when allowed, blocked otherwise. Unlike
//! navfn and GlobalPlanner nothing is clamped below the lethal cost, so cells near walls stay
//! distinguishable (no plateau that makes paths hug walls, navigation#26/#901), and the configured
//! lethal cost is the exact threshold (GlobalPlanner's Dijkstra already blocks `lethal_cost − 1`).

use super::PlannerConfig;
use crate::costmap::cost::NO_INFORMATION;

/// Per-costmap-value planner costs; `f32::INFINITY` is blocked.
#[derive(Debug, Clone, PartialEq)]
pub struct CostModel {
    lut: [f32; 256],
    min_cost: f32,
}

impl CostModel {
    /// The model a configuration describes.
    pub fn new(cfg: &PlannerConfig) -> Self {
        let mut lut = [f32::INFINITY; 256];
        for (v, c) in lut.iter_mut().enumerate() {
            let v8 = v as u8;
            *c = if v8 == NO_INFORMATION {
                if cfg.allow_unknown {
                    (cfg.lethal_cost as f32 - 1.0).max(cfg.neutral_cost)
                } else {
                    f32::INFINITY
                }
            } else if v8 >= cfg.lethal_cost {
                f32::INFINITY
            } else {
                cfg.neutral_cost + cfg.cost_factor * v as f32
            };
        }
        let min_cost = lut.iter().copied().fold(f32::INFINITY, f32::min);
        Self { lut, min_cost }
    }

    /// Planner cost of a cell with costmap cost `c` (infinite when blocked).
    #[inline]
    pub fn cost(&self, c: u8) -> f32 {
        self.lut[c as usize]
    }

    /// Whether a cell with costmap cost `c` may be entered.
    #[inline]
    pub fn passable(&self, c: u8) -> bool {
        self.lut[c as usize].is_finite()
    }

    /// The cheapest passable cell's cost (for admissible heuristics).
    pub fn min_cost(&self) -> f32 {
        self.min_cost
    }
}
