//! The two-pass layer interface of costmap_2d (Lu et al., "Layered Costmaps", IROS 2014): every
//! layer first grows the update bounds, then writes its costs into the master grid inside the
//! window those bounds cover.

use super::{Bounds, Costmap, GridGeometry, Window};
use crate::geometry::{Footprint, Point2, Pose2};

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

/// A costmap layer. Only the two passes are required; lifecycle hooks have defaults.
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

    /// Downcasting, so callers can feed a layer its inputs (maps, observations).
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any;
}
