//! The layered costmap, costmap_2d-compatible: a master `u8` grid (0 free, 253 inscribed,
//! 254 lethal, 255 unknown) rebuilt each cycle by an ordered list of layers — static, obstacle,
//! inflation, people, learned — through the two-pass bounds/costs protocol, with a rolling-window mode for local
//! maps and parameters read from costmap_2d YAML.

mod bounds;
pub mod config;
pub mod cost;
mod grid;
mod inflation;
mod layer;
mod layered;
mod learned;
pub mod observation;
mod obstacle;
pub mod params;
mod people;
mod render;
mod static_layer;
mod wavefront;

pub use crate::geometry::{TraversabilityCell, TraversabilityObservation};
pub use bounds::{Bounds, Window};
pub use grid::{Costmap, GridGeometry, MAX_COSTMAP_CELLS};
pub use inflation::{compute_cost, InflationLayer, WINDOW_PASS_MAX_CELLS};
pub use layer::{Layer, UpdateContext};
pub use layered::LayeredCostmap;
pub use learned::LearnedLayer;
pub use obstacle::{fill_convex_polygon, line_cells, raytrace_line, ObstacleLayer};
pub use people::{person_cost, write_people, PeopleLayer, MAX_LAYER_PEOPLE};
pub use render::{cost_rgb, render_png, render_rgb};
pub use static_layer::{MapReception, MapUpdate, StaticLayer};
pub use wavefront::WavefrontInflation;

/// Why a costmap operation was refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CostmapError {
    /// Size, resolution or origin unusable.
    #[error("bad costmap geometry: {0}")]
    BadGeometry(String),
    /// A map or map update that cannot be applied.
    #[error("bad map: {0}")]
    BadMap(String),
    /// The footprint parameters are unusable.
    #[error("bad footprint: {0}")]
    Footprint(#[from] crate::geometry::FootprintError),
    /// A parameter is unusable.
    #[error(transparent)]
    Param(#[from] params::ParamError),
    /// An observation named a source the obstacle layers do not have.
    #[error("no observation source named {name:?} (configured: {known:?})")]
    UnknownSource {
        /// The name given.
        name: String,
        /// The configured names.
        known: Vec<String>,
    },
    /// The robot pose is NaN or infinite.
    #[error("robot pose ({x}, {y}, {yaw}) is not finite")]
    BadPose {
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// yaw.
        yaw: f64,
    },
}
