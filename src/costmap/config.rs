//! Validated costmap configuration, one struct per layer, with costmap_2d's names and defaults.
//! `params.rs` fills these from YAML written for costmap_2d.

use crate::geometry::{Footprint, Point2};

/// How the robot's outline was given.
#[derive(Debug, Clone, PartialEq)]
pub enum FootprintSpec {
    /// `footprint`: a polygon, robot frame, metres (unpadded).
    Polygon(Vec<Point2>),
    /// `robot_radius` (default: 0.46), metres.
    Radius(f64),
}

/// A costmap (`global_costmap` / `local_costmap` namespace).
#[derive(Debug, Clone, PartialEq)]
pub struct CostmapConfig {
    /// `global_frame` (default: "map").
    pub global_frame: String,
    /// `robot_base_frame` (default: "base_link").
    pub robot_base_frame: String,
    /// `update_frequency`, Hz (default: 5.0).
    pub update_frequency: f64,
    /// `publish_frequency`, Hz (default: 0.0).
    pub publish_frequency: f64,
    /// `transform_tolerance`, s (default: 0.3).
    pub transform_tolerance: f64,
    /// `rolling_window` (default: false).
    pub rolling_window: bool,
    /// `track_unknown_space` of the master grid (default: false).
    pub track_unknown_space: bool,
    /// `always_send_full_costmap` (default: false).
    pub always_send_full_costmap: bool,
    /// `width`, metres (default: 10).
    pub width: f64,
    /// `height`, metres (default: 10).
    pub height: f64,
    /// `resolution`, metres per cell (default: 0.05).
    pub resolution: f64,
    /// `origin_x`, metres (default: 0).
    pub origin_x: f64,
    /// `origin_y`, metres (default: 0).
    pub origin_y: f64,
    /// `footprint` or `robot_radius`.
    pub footprint: FootprintSpec,
    /// `footprint_padding`, metres (default: 0.01).
    pub footprint_padding: f64,
    /// `plugins`, in order; the pre-Hydro style becomes static (if `static_map`), obstacle, inflation.
    pub plugins: Vec<PluginConfig>,
    /// Keys that were not understood, or are deprecated; each names its full key.
    pub warnings: Vec<String>,
}

impl Default for CostmapConfig {
    fn default() -> Self {
        Self {
            global_frame: "map".into(),
            robot_base_frame: "base_link".into(),
            update_frequency: 5.0,
            publish_frequency: 0.0,
            transform_tolerance: 0.3,
            rolling_window: false,
            track_unknown_space: false,
            always_send_full_costmap: false,
            width: 10.0,
            height: 10.0,
            resolution: 0.05,
            origin_x: 0.0,
            origin_y: 0.0,
            footprint: FootprintSpec::Radius(0.46),
            footprint_padding: 0.01,
            plugins: vec![
                PluginConfig::Static("static_layer".into(), StaticLayerConfig::default()),
                PluginConfig::Inflation("inflation_layer".into(), InflationLayerConfig::default()),
            ],
            warnings: Vec::new(),
        }
    }
}

impl CostmapConfig {
    /// The padded footprint this configuration describes.
    pub fn make_footprint(&self) -> Result<Footprint, crate::geometry::FootprintError> {
        match &self.footprint {
            FootprintSpec::Polygon(p) => Footprint::from_polygon(p, self.footprint_padding),
            FootprintSpec::Radius(r) => Footprint::from_radius(*r, self.footprint_padding),
        }
    }
}

/// One entry of `plugins`: the layer's name (its namespace) and its settings.
#[derive(Debug, Clone, PartialEq)]
pub enum PluginConfig {
    /// `costmap_2d::StaticLayer`.
    Static(String, StaticLayerConfig),
    /// `costmap_2d::ObstacleLayer` (and `costmap_2d::VoxelLayer`, projected to 2D).
    Obstacle(String, ObstacleLayerConfig),
    /// `costmap_2d::InflationLayer`.
    Inflation(String, InflationLayerConfig),
    /// `ferrobase::PeopleLayer` (social_navigation_layers' `ProxemicLayer` parameters).
    People(String, PeopleLayerConfig),
    /// `ferrobase::LearnedLayer` (hazards a learned traversability model sees).
    Learned(String, LearnedLayerConfig),
}

impl PluginConfig {
    /// The layer's name.
    pub fn name(&self) -> &str {
        match self {
            PluginConfig::Static(n, _)
            | PluginConfig::Obstacle(n, _)
            | PluginConfig::Inflation(n, _)
            | PluginConfig::People(n, _)
            | PluginConfig::Learned(n, _) => n,
        }
    }
}

/// `costmap_2d::StaticLayer` parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticLayerConfig {
    /// `enabled` (default: true).
    pub enabled: bool,
    /// `map_topic` (default: "map").
    pub map_topic: String,
    /// `first_map_only` (default: false).
    pub first_map_only: bool,
    /// `subscribe_to_updates` (default: false).
    pub subscribe_to_updates: bool,
    /// `track_unknown_space` (default: true).
    pub track_unknown_space: bool,
    /// `use_maximum` (default: false).
    pub use_maximum: bool,
    /// `lethal_cost_threshold`, 0..=100 (default: 100).
    pub lethal_cost_threshold: i64,
    /// `unknown_cost_value` (default: −1).
    pub unknown_cost_value: i64,
    /// `trinary_costmap` (default: true).
    pub trinary_costmap: bool,
}

impl Default for StaticLayerConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            map_topic: "map".into(),
            first_map_only: false,
            subscribe_to_updates: false,
            track_unknown_space: true,
            use_maximum: false,
            lethal_cost_threshold: 100,
            unknown_cost_value: -1,
            trinary_costmap: true,
        }
    }
}

/// `costmap_2d::InflationLayer` parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct InflationLayerConfig {
    /// `enabled` (default: true).
    pub enabled: bool,
    /// `inflation_radius`, metres (default: 0.55).
    pub inflation_radius: f64,
    /// `cost_scaling_factor` (default: 10.0).
    pub cost_scaling_factor: f64,
    /// `inflate_unknown` (default: false).
    pub inflate_unknown: bool,
}

impl Default for InflationLayerConfig {
    fn default() -> Self {
        Self { enabled: true, inflation_radius: 0.55, cost_scaling_factor: 10.0, inflate_unknown: false }
    }
}

/// `ferrobase::PeopleLayer` parameters: the names and meanings of social_navigation_layers'
/// `ProxemicLayer` where they exist, plus the prediction horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct PeopleLayerConfig {
    /// `enabled` (default: true).
    pub enabled: bool,
    /// `amplitude`: cost at a person's centre (default: 77.0); capped at 252, so the layer is never
    /// lethal or inscribed outside a person's own footprint.
    pub amplitude: f64,
    /// `covariance`: variance of the Gaussian around a person, m² (default: 0.25); the track's own
    /// position variance is added.
    pub covariance: f64,
    /// `cutoff`: costs below this are not written (default: 10.0).
    pub cutoff: f64,
    /// `factor`: the variance ahead of a walking person is `covariance · (1 + speed · factor)`
    /// (default: 5.0).
    pub factor: f64,
    /// `keep_time`: people not refreshed for this long are dropped, seconds (default: 0.75).
    pub keep_time: f64,
    /// `prediction_time`: the cost follows a walking person's predicted path this far ahead,
    /// fading to three quarters of the amplitude at its end, seconds (default: 1.5; 0 gives the
    /// proxemic shape alone).
    pub prediction_time: f64,
    /// `mark_footprint`: a person's own disc is lethal, except while it touches the robot (a
    /// person walking into the robot must not make it believe itself in collision) (default: true).
    pub mark_footprint: bool,
}

impl Default for PeopleLayerConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            amplitude: 77.0,
            covariance: 0.25,
            cutoff: 10.0,
            factor: 5.0,
            keep_time: 0.75,
            prediction_time: 1.5,
            mark_footprint: true,
        }
    }
}

/// `ferrobase::LearnedLayer` parameters. The layer only raises costs: a cell whose fused hazard
/// probability reaches `lethal_probability` is lethal, one between `cost_probability` and that is
/// costed linearly up to `max_cost`; a likely slow zone (rug, cable, wet floor) costs `slow_cost`.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnedLayerConfig {
    /// `enabled` (default: true).
    pub enabled: bool,
    /// `model`: the traversability model file, relative to the working directory (default:
    /// "data/learned/traversability.json", the model shipped with ferrobase).
    pub model: String,
    /// `lethal_probability`: fused hazard probability at which a cell is lethal (default: 0.75).
    pub lethal_probability: f64,
    /// `cost_probability`: hazard probability below which a cell gets no cost (default: 0.35).
    pub cost_probability: f64,
    /// `max_cost`: the cost just below `lethal_probability`, 1..=252 (default: 200).
    pub max_cost: u8,
    /// `slow_probability`: slow-zone probability at which `slow_cost` applies (default: 0.5).
    pub slow_probability: f64,
    /// `slow_cost`: the cost of a likely slow zone, 0..=252 (default: 60; 0 = none).
    pub slow_cost: u8,
    /// `observation_weight`: how much one frame moves a cell's belief, in (0, 1] of its log-odds
    /// (default: 0.6; frames of one scene are not independent).
    pub observation_weight: f64,
    /// `max_range`: cells farther than this from the camera are not taken, metres (default: 4.0).
    pub max_range: f64,
    /// `forget_time`: a cell not seen for this long is forgotten, seconds (default: 0 = kept, up
    /// to `max_cells`).
    pub forget_time: f64,
    /// `max_cells`: the most cells the layer remembers; the longest unseen go first (default: 400000).
    pub max_cells: usize,
    /// `camera_rate`: frames per second the model is run on (default: 2.0).
    pub camera_rate: f64,
}

impl Default for LearnedLayerConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            model: "data/learned/traversability.json".into(),
            lethal_probability: 0.75,
            cost_probability: 0.35,
            max_cost: 200,
            slow_probability: 0.5,
            slow_cost: 60,
            observation_weight: 0.6,
            max_range: 4.0,
            forget_time: 0.0,
            max_cells: 400_000,
            camera_rate: 2.0,
        }
    }
}

/// How the obstacle layer's own grid is merged into the master.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CombinationMethod {
    /// 0: known cells overwrite the master.
    Overwrite,
    /// 1: the larger cost wins (default).
    Maximum,
    /// Anything else: the layer does not write.
    Nothing,
}

/// What a sensor publishes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataType {
    /// sensor_msgs/LaserScan.
    LaserScan,
    /// sensor_msgs/PointCloud.
    PointCloud,
    /// sensor_msgs/PointCloud2.
    PointCloud2,
}

/// One entry of `observation_sources`.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationSourceConfig {
    /// The source's name (its namespace).
    pub name: String,
    /// `topic` (default: the source's name).
    pub topic: String,
    /// `sensor_frame` (default: "", the message's frame).
    pub sensor_frame: String,
    /// `observation_persistence`, s (default: 0: only the latest observation).
    pub observation_persistence: f64,
    /// `expected_update_rate`, s between messages (default: 0: never stale).
    pub expected_update_rate: f64,
    /// `data_type` (default: PointCloud).
    pub data_type: DataType,
    /// `min_obstacle_height`, metres (default: 0.0).
    pub min_obstacle_height: f64,
    /// `max_obstacle_height`, metres (default: 2.0).
    pub max_obstacle_height: f64,
    /// `inf_is_valid`: infinite ranges clear up to `range_max` (default: false).
    pub inf_is_valid: bool,
    /// `clearing` (default: false).
    pub clearing: bool,
    /// `marking` (default: true).
    pub marking: bool,
    /// `obstacle_range`, searched upward from the source (default: 2.5).
    pub obstacle_range: f64,
    /// `raytrace_range`, searched upward from the source (default: 3.0).
    pub raytrace_range: f64,
}

impl ObservationSourceConfig {
    /// A source with costmap_2d's defaults.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            topic: name.into(),
            sensor_frame: String::new(),
            observation_persistence: 0.0,
            expected_update_rate: 0.0,
            data_type: DataType::PointCloud,
            min_obstacle_height: 0.0,
            max_obstacle_height: 2.0,
            inf_is_valid: false,
            clearing: false,
            marking: true,
            obstacle_range: 2.5,
            raytrace_range: 3.0,
        }
    }
}

/// `costmap_2d::ObstacleLayer` parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleLayerConfig {
    /// `enabled` (default: true).
    pub enabled: bool,
    /// `max_obstacle_height`, metres (default: 2.0).
    pub max_obstacle_height: f64,
    /// `track_unknown_space` (default: the master's).
    pub track_unknown_space: bool,
    /// `footprint_clearing_enabled` (default: true).
    pub footprint_clearing_enabled: bool,
    /// `combination_method` (default: 1, maximum).
    pub combination_method: CombinationMethod,
    /// `observation_sources`, in order.
    pub sources: Vec<ObservationSourceConfig>,
}

impl Default for ObstacleLayerConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            max_obstacle_height: 2.0,
            track_unknown_space: false,
            footprint_clearing_enabled: true,
            combination_method: CombinationMethod::Maximum,
            sources: Vec::new(),
        }
    }
}
