//! The two-pass layer interface of costmap_2d (Lu et al., "Layered Costmaps", IROS 2014): every
//! layer first grows the update bounds, then writes its costs into the master grid inside the
//! window those bounds cover.

use super::config::{ObservationSourceConfig, PluginConfig, StaticLayerConfig};
use super::observation::Observation;
use super::static_layer::{MapReception, MapUpdate};
use super::{Bounds, Costmap, CostmapError, GridGeometry, Window};
use crate::geometry::{Footprint, PersonEstimate, Point2, Pose2, TraversabilityObservation};
use crate::map::OccupancyGrid;

/// What a layer may read during an update cycle.
#[derive(Debug, Clone, Copy)]
pub struct UpdateContext<'a> {
    /// Robot pose in the costmap's global frame.
    pub robot: Pose2,
    /// The padded footprint placed at `robot`.
    pub footprint: &'a [Point2],
    /// Whether the master grid follows the robot.
    pub rolling_window: bool,
    /// The master grid's geometry for this cycle (after any rolling move).
    pub master: GridGeometry,
    /// Time of this update, seconds on the injected clock.
    pub now: f64,
}

/// A costmap layer. Only the two passes (and `name`, `as_any_mut`) are required; the lifecycle
/// hooks and the inputs a layer may take (a map, observations, clearing) have defaults, so
/// [`super::LayeredCostmap`] hands each input to the layers that take it without naming their types.
pub trait Layer: Send {
    /// The layer's name from the `plugins` list (its parameter namespace).
    fn name(&self) -> &str;

    /// First pass: grow `bounds` by the area this layer changed since the last cycle.
    fn update_bounds(&mut self, ctx: &UpdateContext<'_>, bounds: &mut Bounds);

    /// Second pass: write this layer's costs into `master` within `window`.
    fn update_costs(&mut self, ctx: &UpdateContext<'_>, master: &mut Costmap, window: Window);

    /// The master grid changed size, resolution or origin.
    fn match_size(&mut self, _master: &GridGeometry) {}

    /// The footprint changed.
    fn on_footprint_changed(&mut self, _footprint: &Footprint) {}

    /// Forget everything sensed (the `clear_costmaps` service).
    fn reset(&mut self) {}

    /// Whether the layer's inputs are current (sensors within their expected update rate).
    fn is_current(&self, _now: f64) -> bool {
        true
    }

    /// Whether `update_costs` will write every cell of the window regardless of what is there (a
    /// static layer overwriting the master); when the first layer does, the master's reset of the
    /// window is skipped as redundant.
    fn overwrites_window(&self, _ctx: &UpdateContext<'_>, _master: &GridGeometry) -> bool {
        false
    }

    /// Whether the layer takes part in updates (`enabled`, default true).
    fn enabled(&self) -> bool {
        true
    }

    /// A layer that takes a map (costmap_2d's `StaticLayer`): its settings (`map_topic`, …).
    fn map_input(&self) -> Option<&StaticLayerConfig> {
        None
    }

    /// The map the layer took, once it has one.
    fn map_grid(&self) -> Option<&Costmap> {
        None
    }

    /// Hands the layer a map (`StaticLayer::incomingMap`); refused by a layer that takes none.
    fn set_map(&mut self, _map: &OccupancyGrid) -> Result<MapReception, CostmapError> {
        Err(CostmapError::BadMap(format!("layer {:?} takes no map", self.name())))
    }

    /// A partial map update (`StaticLayer::incomingUpdate`); refused by a layer that takes none.
    fn apply_map_update(&mut self, _update: &MapUpdate) -> Result<(), CostmapError> {
        Err(CostmapError::BadMap(format!("layer {:?} takes no map", self.name())))
    }

    /// The observation sources the layer takes (`ObstacleLayer`'s `observation_sources`).
    fn observation_sources(&self) -> &[ObservationSourceConfig] {
        &[]
    }

    /// Adds an observation from one of [`Layer::observation_sources`], stamped `stamp` seconds.
    fn add_observation(&mut self, source: &str, _stamp: f64, _obs: Observation) -> Result<(), CostmapError> {
        Err(CostmapError::UnknownSource { name: source.into(), known: Vec::new() })
    }

    /// Whether [`Layer::clear_area`] clears this layer (Nav2's `isClearable`: what sensors put
    /// there, not the map).
    fn is_clearable(&self) -> bool {
        false
    }

    /// ClearCostmapRecovery's `clearArea`: forget what lies outside (with `invert`, inside) the
    /// square of side `size` metres centred at (`x`, `y`).
    fn clear_area(&mut self, _x: f64, _y: f64, _size: f64, _invert: bool) {}

    /// For a layer that inflates, while enabled: the cost it gives a cell `d` cells from a lethal one.
    fn inflation_cost_at(&self, _d_cells: f64) -> Option<u8> {
        None
    }

    /// Whether the layer takes tracked people ([`Layer::set_people`]).
    fn takes_people(&self) -> bool {
        false
    }

    /// The people tracked as of `stamp` seconds (they replace the previous list: a person left out
    /// is gone); ignored by a layer that takes none.
    fn set_people(&mut self, _people: &[PersonEstimate], _stamp: f64) {}

    /// Whether the layer takes learned traversability ([`Layer::add_traversability`]).
    fn takes_traversability(&self) -> bool {
        false
    }

    /// One camera frame's bird's-eye traversability; ignored by a layer that takes none.
    fn add_traversability(&mut self, _obs: &TraversabilityObservation) {}

    /// New settings at run time (dynamic_reconfigure), applied as costmap_2d's layer callbacks
    /// apply their `.cfg`'s parameters; `false` when `cfg` is not for this kind of layer.
    fn reconfigure(&mut self, _cfg: &PluginConfig) -> bool {
        false
    }

    /// Downcasting, for callers that need one concrete layer (benchmarks, tests).
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any;
}
