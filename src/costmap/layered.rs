//! `LayeredCostmap`: the master grid, the ordered layers, the footprint, and the update cycle
//! (rolling move → every layer's bounds → reset the window → every layer's costs).

use super::config::{CostmapConfig, PluginConfig, StaticLayerConfig};
use super::cost::{FREE_SPACE, NO_INFORMATION};
use super::observation::Observation;
use super::static_layer::{MapReception, MapUpdate};
use super::{
    Bounds, Costmap, CostmapError, GridGeometry, InflationLayer, Layer, LearnedLayer, ObstacleLayer, PeopleLayer,
    StaticLayer, UpdateContext, Window,
};
use crate::geometry::{Footprint, Pose2};
use crate::map::OccupancyGrid;

/// The master grid and its layers.
pub struct LayeredCostmap {
    master: Costmap,
    layers: Vec<Box<dyn Layer>>,
    rolling_window: bool,
    footprint: Footprint,
    last_window: Option<Window>,
}

impl LayeredCostmap {
    /// An empty layered costmap of the given geometry (no layers yet).
    pub fn new(
        geo: GridGeometry,
        rolling_window: bool,
        track_unknown_space: bool,
        footprint: Footprint,
    ) -> Result<Self, CostmapError> {
        let default = if track_unknown_space { NO_INFORMATION } else { FREE_SPACE };
        Ok(Self {
            master: Costmap::new(geo, default)?,
            layers: Vec::new(),
            rolling_window,
            footprint,
            last_window: None,
        })
    }

    /// Builds the master and the layers a configuration names, in order.
    pub fn from_config(cfg: &CostmapConfig) -> Result<Self, CostmapError> {
        let footprint = cfg.make_footprint()?;
        // costmap_2d truncates: (unsigned int)(width / resolution).
        let size_x = ((cfg.width / cfg.resolution) as u32).max(1);
        let size_y = ((cfg.height / cfg.resolution) as u32).max(1);
        let geo =
            GridGeometry { size_x, size_y, resolution: cfg.resolution, origin_x: cfg.origin_x, origin_y: cfg.origin_y };
        let mut lc = Self::new(geo, cfg.rolling_window, cfg.track_unknown_space, footprint)?;
        for p in &cfg.plugins {
            let layer: Box<dyn Layer> = match p {
                PluginConfig::Static(n, c) => Box::new(StaticLayer::new(n, c.clone())),
                PluginConfig::Obstacle(n, c) => Box::new(ObstacleLayer::new(n, c.clone())),
                PluginConfig::Inflation(n, c) => Box::new(InflationLayer::new(n, c.clone())),
                PluginConfig::People(n, c) => Box::new(PeopleLayer::new(n, c.clone())),
                PluginConfig::Learned(n, c) => Box::new(LearnedLayer::new(n, c.clone())),
            };
            lc.add_layer(layer);
        }
        Ok(lc)
    }

    /// Appends a layer (it is told the current size and footprint).
    pub fn add_layer(&mut self, mut layer: Box<dyn Layer>) {
        layer.match_size(&self.master.geometry());
        layer.on_footprint_changed(&self.footprint);
        self.layers.push(layer);
    }

    /// The master grid.
    pub fn master(&self) -> &Costmap {
        &self.master
    }

    /// The footprint in use.
    pub fn footprint(&self) -> &Footprint {
        &self.footprint
    }

    /// Replaces the footprint (layers recompute their caches).
    pub fn set_footprint(&mut self, footprint: Footprint) {
        self.footprint = footprint;
        for l in &mut self.layers {
            l.on_footprint_changed(&self.footprint);
        }
    }

    /// Whether the master follows the robot.
    pub fn is_rolling(&self) -> bool {
        self.rolling_window
    }

    /// The window the last update rewrote.
    pub fn last_window(&self) -> Option<Window> {
        self.last_window
    }

    /// Hands the tracked people (as of `stamp` seconds) to every layer that takes them; `false`
    /// when none does.
    pub fn set_people(&mut self, people: &[crate::geometry::PersonEstimate], stamp: f64) -> bool {
        let mut any = false;
        for l in self.layers.iter_mut().filter(|l| l.takes_people()) {
            l.set_people(people, stamp);
            any = true;
        }
        any
    }

    /// Hands one camera frame's traversability to every layer that takes it; `false` when none does.
    pub fn add_traversability(&mut self, obs: &super::TraversabilityObservation) -> bool {
        let mut any = false;
        for l in self.layers.iter_mut().filter(|l| l.takes_traversability()) {
            l.add_traversability(obs);
            any = true;
        }
        any
    }

    /// Whether a layer takes learned traversability.
    pub fn takes_traversability(&self) -> bool {
        self.layers.iter().any(|l| l.takes_traversability())
    }

    /// The layers' names, in order.
    pub fn layer_names(&self) -> Vec<&str> {
        self.layers.iter().map(|l| l.name()).collect()
    }

    /// A layer by name and type.
    pub fn layer_mut<T: 'static>(&mut self, name: &str) -> Option<&mut T> {
        self.layers.iter_mut().find(|l| l.name() == name).and_then(|l| l.as_any_mut().downcast_mut::<T>())
    }

    /// New settings for the layer `cfg` names (dynamic_reconfigure); `false` if no layer of that
    /// name and kind exists.
    pub fn reconfigure_layer(&mut self, cfg: &PluginConfig) -> bool {
        self.layers.iter_mut().filter(|l| l.name() == cfg.name()).any(|l| l.reconfigure(cfg))
    }

    /// Whether a static layer sized the master (costmap_2d's `isSizeLocked`): then its size does
    /// not follow `width`/`height`/`resolution`/`origin`.
    pub fn is_size_locked(&self) -> bool {
        !self.rolling_window && self.layers.iter().any(|l| l.map_input().is_some() && l.map_grid().is_some())
    }

    /// Changes the master's geometry; every layer follows.
    pub fn resize(&mut self, geo: GridGeometry) -> Result<(), CostmapError> {
        self.master.resize(geo)?;
        for l in &mut self.layers {
            l.match_size(&geo);
        }
        Ok(())
    }

    /// Hands a map to every static layer; a non-rolling master takes the map's geometry, as
    /// costmap_2d's static layer resizes the layered costmap.
    pub fn set_map(&mut self, map: &OccupancyGrid) -> Result<MapReception, CostmapError> {
        let names: Vec<String> = self.static_layers().into_iter().map(|(n, _)| n).collect();
        if names.is_empty() {
            return Err(CostmapError::BadMap("the costmap has no static layer to take a map".into()));
        }
        let mut reception = MapReception::IgnoredFirstMapOnly;
        for n in names {
            reception = self.set_layer_map(&n, map)?;
        }
        Ok(reception)
    }

    /// The static layers' names and settings, in `plugins` order (each takes the map of its own
    /// `map_topic`).
    pub fn static_layers(&mut self) -> Vec<(String, StaticLayerConfig)> {
        self.layers
            .iter_mut()
            .filter_map(|l| {
                let name = l.name().to_string();
                l.map_input().map(|c| (name, c.clone()))
            })
            .collect()
    }

    /// Whether every static layer has received a map (costmap_2d's static layers wait for theirs
    /// before the costmap starts); true without static layers.
    pub fn has_all_maps(&mut self) -> bool {
        self.layers.iter_mut().all(|l| l.map_input().is_none() || l.map_grid().is_some())
    }

    fn static_layer_mut(&mut self, name: &str) -> Result<&mut Box<dyn Layer>, CostmapError> {
        self.layers
            .iter_mut()
            .find(|l| l.name() == name && l.map_input().is_some())
            .ok_or_else(|| CostmapError::BadMap(format!("the costmap has no static layer named {name:?}")))
    }

    /// Hands a map to the static layer `name` (costmap_2d's `StaticLayer::incomingMap`): when the
    /// layer takes it, a non-rolling master takes the map's geometry.
    pub fn set_layer_map(&mut self, name: &str, map: &OccupancyGrid) -> Result<MapReception, CostmapError> {
        let reception = self.static_layer_mut(name)?.set_map(map)?;
        let geo = GridGeometry {
            size_x: map.info.width,
            size_y: map.info.height,
            resolution: map.info.resolution as f64,
            origin_x: map.info.origin.x,
            origin_y: map.info.origin.y,
        };
        if reception == MapReception::Applied && !self.rolling_window && self.master.geometry() != geo {
            self.resize(geo)?;
        }
        Ok(reception)
    }

    /// Applies a partial map update to every static layer.
    pub fn apply_map_update(&mut self, update: &MapUpdate) -> Result<(), CostmapError> {
        for (n, _) in self.static_layers() {
            self.apply_layer_map_update(&n, update)?;
        }
        Ok(())
    }

    /// Applies a partial map update to the static layer `name` (`StaticLayer::incomingUpdate`);
    /// an update that does not fit its map is refused and changes nothing.
    pub fn apply_layer_map_update(&mut self, name: &str, update: &MapUpdate) -> Result<(), CostmapError> {
        self.static_layer_mut(name)?.apply_map_update(update)
    }

    /// The configuration of the observation source `source`, if an obstacle layer has it.
    pub fn source_config(&mut self, source: &str) -> Option<crate::costmap::config::ObservationSourceConfig> {
        self.layers.iter().find_map(|l| l.observation_sources().iter().find(|s| s.name == source).cloned())
    }

    /// Adds an observation to the obstacle layer that has `source`.
    pub fn add_observation(&mut self, source: &str, stamp: f64, obs: Observation) -> Result<(), CostmapError> {
        let mut known = Vec::new();
        for l in &mut self.layers {
            if l.observation_sources().iter().any(|s| s.name == source) {
                return l.add_observation(source, stamp, obs);
            }
            known.extend(l.observation_sources().iter().map(|s| s.name.clone()));
        }
        Err(CostmapError::UnknownSource { name: source.into(), known })
    }

    /// Clears an area of the named obstacle layers (ClearCostmapRecovery); returns how many layers
    /// were cleared.
    pub fn clear_area(&mut self, layer_names: &[String], x: f64, y: f64, size: f64, invert: bool) -> usize {
        let mut n = 0;
        for l in &mut self.layers {
            let name = l.name().to_string();
            if !layer_names.contains(&name) {
                continue;
            }
            if l.is_clearable() {
                l.clear_area(x, y, size, invert);
                n += 1;
            }
        }
        n
    }

    /// The centre-cell cost below which the footprint cannot touch a lethal cell: the inflation
    /// cost at the circumscribed radius plus a cell diagonal (so the footprint's outline need not
    /// be checked). 1 (only free centres) without an inflation layer covering that distance... 0.
    pub fn footprint_check_threshold(&mut self) -> u8 {
        let res = self.master.resolution();
        let d = self.footprint.circumscribed_radius() / res + std::f64::consts::SQRT_2;
        let mut best = 0u8;
        for l in &self.layers {
            if let Some(c) = l.inflation_cost_at(d) {
                best = best.max(c);
            }
        }
        best
    }

    /// Whether a static layer has a lethal cell within `radius` metres of (`x`, `y`): the map
    /// itself blocks that spot, whatever the sensors see.
    pub fn static_blocked(&self, x: f64, y: f64, radius: f64) -> bool {
        for l in &self.layers {
            let Some(grid) = l.map_grid() else { continue };
            let res = grid.resolution();
            let k = (radius / res).ceil() as i64;
            for dy in -k..=k {
                for dx in -k..=k {
                    let (px, py) = (x + dx as f64 * res, y + dy as f64 * res);
                    if (px - x).hypot(py - y) > radius + 1e-9 {
                        continue;
                    }
                    if let Some((mx, my)) = grid.world_to_map(px, py) {
                        if grid.cost(mx, my) == Some(crate::costmap::cost::LETHAL_OBSTACLE) {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }

    /// Whether every layer's inputs are current at `now`.
    pub fn is_current(&self, now: f64) -> bool {
        self.layers.iter().filter(|l| l.enabled()).all(|l| l.is_current(now))
    }

    /// Resets every layer and the master (the `clear_costmaps` service).
    pub fn reset_layers(&mut self) {
        self.master.reset();
        for l in &mut self.layers {
            l.reset();
        }
    }

    /// One update cycle at the robot's pose and time `now` (seconds); returns the rewritten window.
    pub fn update_map(&mut self, robot: Pose2, now: f64) -> Result<Option<Window>, CostmapError> {
        if !(robot.x.is_finite() && robot.y.is_finite() && robot.yaw.is_finite()) {
            return Err(CostmapError::BadPose { x: robot.x, y: robot.y, yaw: robot.yaw });
        }
        if self.rolling_window {
            let (w, h) = self.master.size_in_meters();
            self.master.update_origin(robot.x - w / 2.0, robot.y - h / 2.0);
        }
        let footprint = self.footprint.transformed(&robot);
        let ctx = UpdateContext {
            robot,
            footprint: &footprint,
            rolling_window: self.rolling_window,
            master: self.master.geometry(),
            now,
        };
        let mut bounds = Bounds::empty();
        for l in self.layers.iter_mut().filter(|l| l.enabled()) {
            l.update_bounds(&ctx, &mut bounds);
        }
        if bounds.is_empty() {
            self.last_window = None;
            return Ok(None);
        }
        let (min_x, min_y, max_x, max_y) = bounds.extent();
        let (x0, y0) = self.master.world_to_map_clamped(min_x, min_y);
        let (xn, yn) = self.master.world_to_map_clamped(max_x, max_y);
        let window = Window { x0, y0, xn: (xn + 1).min(self.master.size_x()), yn: (yn + 1).min(self.master.size_y()) };
        if window.is_empty() {
            self.last_window = None;
            return Ok(None);
        }
        let first_overwrites = self
            .layers
            .iter()
            .find(|l| l.enabled())
            .is_some_and(|l| l.overwrites_window(&ctx, &self.master.geometry()));
        if !first_overwrites {
            self.master.reset_window(window);
        }
        for l in self.layers.iter_mut().filter(|l| l.enabled()) {
            l.update_costs(&ctx, &mut self.master, window);
        }
        self.last_window = Some(window);
        Ok(Some(window))
    }
}
