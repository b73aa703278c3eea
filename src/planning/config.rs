//! Planner settings under the parameter names navfn (`NavfnROS/…`) and global_planner
//! (`GlobalPlanner/…`) users already have, with each planner's defaults.

use super::smoothing::SmoothingConfig;
use crate::params::{Namespace, ParamError, Value};

/// Which search runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlannerKind {
    /// navfn/NavfnROS: Dijkstra potential, navfn's cost scale (0.8), no orientations.
    Navfn,
    /// global_planner/GlobalPlanner with `use_dijkstra: true` (its defaults).
    GlobalPlanner,
    /// A* on the same cost model (global_planner with `use_dijkstra: false`).
    AStar,
}

/// How intermediate poses get their heading (GlobalPlanner's `orientation_mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum OrientationMode {
    /// 0: identity except the goal.
    None,
    /// 1: along the path.
    Forward,
    /// 2: interpolated from the start heading to the goal heading.
    Interpolate,
    /// 3: forward, then interpolated over the final straight stretch.
    ForwardThenInterpolate,
    /// 4: backwards along the path.
    Backward,
    /// 5: the path runs along the robot's left.
    Leftward,
    /// 6: the path runs along the robot's right.
    Rightward,
}

impl OrientationMode {
    /// From GlobalPlanner's integer code.
    pub fn from_code(c: i64) -> Option<Self> {
        Some(match c {
            0 => Self::None,
            1 => Self::Forward,
            2 => Self::Interpolate,
            3 => Self::ForwardThenInterpolate,
            4 => Self::Backward,
            5 => Self::Leftward,
            6 => Self::Rightward,
            _ => return None,
        })
    }
}

/// Planner settings. Costs are in costmap units (0..=255) for `lethal_cost` and in planner units
/// (`neutral_cost + cost_factor · costmap_cost` per cell) elsewhere.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerConfig {
    /// Which search.
    pub kind: PlannerKind,
    /// `allow_unknown`: plan through unknown cells (default: true).
    pub allow_unknown: bool,
    /// `default_tolerance`, metres (default: 0.0).
    pub default_tolerance: f64,
    /// `planner_window_x`, metres; 0 = whole costmap (default: 0.0).
    pub planner_window_x: f64,
    /// `planner_window_y`, metres (default: 0.0).
    pub planner_window_y: f64,
    /// `use_quadratic`: interpolate the potential from two neighbours (default: true).
    pub use_quadratic: bool,
    /// `use_grid_path`: follow the grid instead of the gradient (default: false).
    pub use_grid_path: bool,
    /// `lethal_cost`: cells whose costmap cost is at least this are never entered (default: 253).
    pub lethal_cost: u8,
    /// `neutral_cost`: the cost of a free cell (default: 50).
    pub neutral_cost: f32,
    /// `cost_factor`: planner cost per unit of costmap cost (default: 3.0; navfn 0.8).
    pub cost_factor: f32,
    /// `orientation_mode` (default: 1, forward; navfn: none).
    pub orientation_mode: OrientationMode,
    /// `orientation_window_size` (default: 1).
    pub orientation_window_size: usize,
    /// `outline_map`: treat the costmap border as lethal (default: true; navfn: false).
    pub outline_map: bool,
    /// `smooth_path` and its settings (a ferrobase extension; off by default).
    pub smoothing: SmoothingConfig,
    /// `bidirectional` (a ferrobase extension): grow fields from the start and the goal at once on
    /// two threads and join them where they meet; false searches from the start alone, as navfn
    /// and GlobalPlanner do. Only with `use_quadratic` and without `use_grid_path` (default: true).
    pub bidirectional: bool,
}

impl PlannerConfig {
    /// global_planner's defaults.
    pub fn global_planner() -> Self {
        Self {
            kind: PlannerKind::GlobalPlanner,
            allow_unknown: true,
            default_tolerance: 0.0,
            planner_window_x: 0.0,
            planner_window_y: 0.0,
            use_quadratic: true,
            use_grid_path: false,
            lethal_cost: 253,
            neutral_cost: 50.0,
            cost_factor: 3.0,
            orientation_mode: OrientationMode::Forward,
            orientation_window_size: 1,
            outline_map: true,
            smoothing: SmoothingConfig::default(),
            bidirectional: true,
        }
    }

    /// navfn's behaviour: the same wavefront, its 0.8 cost scale, no orientations, no outline.
    pub fn navfn() -> Self {
        Self {
            kind: PlannerKind::Navfn,
            cost_factor: 0.8,
            orientation_mode: OrientationMode::None,
            outline_map: false,
            ..Self::global_planner()
        }
    }

    /// A* with global_planner's cost model.
    pub fn astar() -> Self {
        Self { kind: PlannerKind::AStar, ..Self::global_planner() }
    }

    /// Reads the planner's namespace (`NavfnROS` for navfn, `GlobalPlanner` otherwise) from a
    /// parameter tree; a tree without that namespace is taken as the namespace itself. Returns the
    /// settings and warnings for keys that were not understood.
    pub fn from_params(tree: &Value, kind: PlannerKind) -> Result<(Self, Vec<String>), ParamError> {
        let ns = if kind == PlannerKind::Navfn { "NavfnROS" } else { "GlobalPlanner" };
        let mut cfg = match kind {
            PlannerKind::Navfn => Self::navfn(),
            PlannerKind::GlobalPlanner => Self::global_planner(),
            PlannerKind::AStar => Self::astar(),
        };
        let empty = Value::Mapping(Default::default());
        let node = match tree.get(ns) {
            Some(v) => v,
            None if tree.is_mapping() => tree,
            None => &empty,
        };
        let n = Namespace::new(ns, node)?;
        let mut warnings = Vec::new();
        for p in n.params() {
            let key = n.key_of(&p);
            let full = p.name.clone();
            let num = || p.f64();
            let boolean = || p.bool();
            let int = || p.i64();
            match key {
                "allow_unknown" => cfg.allow_unknown = boolean()?,
                "default_tolerance" => cfg.default_tolerance = num()?.max(0.0),
                "planner_window_x" => cfg.planner_window_x = num()?.max(0.0),
                "planner_window_y" => cfg.planner_window_y = num()?.max(0.0),
                "use_quadratic" => cfg.use_quadratic = boolean()?,
                "use_grid_path" => cfg.use_grid_path = boolean()?,
                "use_dijkstra" if kind != PlannerKind::Navfn => {
                    cfg.kind = if boolean()? { PlannerKind::GlobalPlanner } else { PlannerKind::AStar }
                }
                "lethal_cost" => {
                    let c = int()?;
                    if !(1..=255).contains(&c) {
                        return Err(ParamError { key: full, reason: format!("must be within 1..=255, got {c}") });
                    }
                    cfg.lethal_cost = c as u8;
                }
                "neutral_cost" => {
                    let c = num()?;
                    if c <= 0.0 {
                        return Err(ParamError { key: full, reason: format!("must be > 0, got {c}") });
                    }
                    cfg.neutral_cost = c as f32;
                }
                "cost_factor" => {
                    let c = num()?;
                    if c < 0.0 {
                        return Err(ParamError { key: full, reason: format!("must be >= 0, got {c}") });
                    }
                    cfg.cost_factor = c as f32;
                }
                "orientation_mode" => {
                    let c = p.value.as_i64().ok_or_else(|| p.expected("an integer 0..=6"))?;
                    cfg.orientation_mode = OrientationMode::from_code(c)
                        .ok_or_else(|| ParamError { key: full.clone(), reason: format!("must be 0..=6, got {c}") })?;
                }
                "orientation_window_size" => {
                    let c = int()?;
                    cfg.orientation_window_size = c.max(1) as usize;
                }
                "outline_map" => cfg.outline_map = boolean()?,
                "bidirectional" => cfg.bidirectional = boolean()?,
                "smooth_path" => cfg.smoothing.enabled = boolean()?,
                "smooth_cost_bound" => {
                    let c = int()?;
                    if !(1..=255).contains(&c) {
                        return Err(ParamError { key: full, reason: format!("must be within 1..=255, got {c}") });
                    }
                    cfg.smoothing.cost_bound = c as u8;
                }
                "smooth_corridor" => cfg.smoothing.corridor = num()?.max(0.0),
                "smooth_weight_smoothness" => cfg.smoothing.w_smooth = num()?.max(0.0),
                "smooth_weight_length" => cfg.smoothing.w_length = num()?.max(0.0),
                "smooth_weight_data" => cfg.smoothing.w_data = num()?.max(1e-9),
                "visualize_potential" | "publish_potential" | "publish_scale" | "planner_costmap_publish_frequency" => {
                    boolean().or_else(|_| num().map(|_| true))?;
                }
                "old_navfn_behavior" => {
                    if boolean()? {
                        warnings.push(format!("{full}: not supported; poses are at cell centres"));
                    }
                }
                _ => warnings.push(Namespace::unknown(&p, "a planner")),
            }
        }
        Ok((cfg, warnings))
    }
}
