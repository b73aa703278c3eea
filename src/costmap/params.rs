//! Reading costmap_2d YAML as users write it: the plugin style (`plugins: [{name, type}]` with a
//! namespace per layer) and the pre-Hydro style (`static_map`, `map_type`, layer keys at the top,
//! moved into layer namespaces as costmap_2d's `loadOldParameters` does). In both styles the keys
//! costmap_2d copies from the costmap namespace into each layer's (`copyParentParameters`) are
//! taken from the costmap level when set there; observation ranges are looked up the way
//! rosparam's `searchParam` finds them (source → layer → costmap); unknown keys become warnings
//! and wrong types errors naming the full key.

use super::config::*;
use super::MAX_COSTMAP_CELLS;
use crate::geometry::Footprint;
use crate::params::{Param, Tree, Value, PARENT};

pub use crate::params::ParamError;

/// Builds a costmap configuration from its parameter namespace (`ns` names it in messages).
pub fn costmap_config_from_yaml(tree: &Value, ns: &str) -> Result<CostmapConfig, ParamError> {
    costmap_config_in(tree, ns, None)
}

/// [`costmap_config_from_yaml`] for a costmap whose namespace sits inside `parent` (move_base's
/// namespace): the keys costmap_2d finds with `searchParam` (`footprint`, `robot_radius`, each
/// source's `obstacle_range` / `raytrace_range`) are also found there when the costmap's own
/// namespace lacks them.
pub fn costmap_config_in(tree: &Value, ns: &str, parent: Option<&Value>) -> Result<CostmapConfig, ParamError> {
    if !(tree.is_mapping() || tree.is_null()) {
        return Err(ParamError { key: ns.into(), reason: "the costmap namespace must be a mapping".into() });
    }
    let empty = Value::Mapping(Default::default());
    let root = if tree.is_null() { &empty } else { tree };
    let p = Tree::new(root, parent, ns);
    let d = CostmapConfig::default();
    let mut warnings = Vec::new();

    let mut cfg = CostmapConfig {
        global_frame: p.string(&[vec!["global_frame"]], &d.global_frame)?.trim_start_matches('/').to_string(),
        robot_base_frame: p
            .string(&[vec!["robot_base_frame"]], &d.robot_base_frame)?
            .trim_start_matches('/')
            .to_string(),
        update_frequency: p.f64(&[vec!["update_frequency"]], d.update_frequency)?,
        publish_frequency: p.f64(&[vec!["publish_frequency"]], d.publish_frequency)?,
        transform_tolerance: p.f64(&[vec!["transform_tolerance"]], d.transform_tolerance)?,
        rolling_window: p.bool(&[vec!["rolling_window"]], d.rolling_window)?,
        track_unknown_space: p.bool(&[vec!["track_unknown_space"]], d.track_unknown_space)?,
        always_send_full_costmap: p.bool(&[vec!["always_send_full_costmap"]], d.always_send_full_costmap)?,
        width: p.f64(&[vec!["width"]], d.width)?,
        height: p.f64(&[vec!["height"]], d.height)?,
        resolution: p.f64(&[vec!["resolution"]], d.resolution)?,
        origin_x: p.f64(&[vec!["origin_x"]], d.origin_x)?,
        origin_y: p.f64(&[vec!["origin_y"]], d.origin_y)?,
        footprint_padding: p.f64(&[vec!["footprint_padding"]], d.footprint_padding)?,
        footprint: d.footprint.clone(),
        plugins: Vec::new(),
        warnings: Vec::new(),
    };
    for (key, v) in [("width", cfg.width), ("height", cfg.height), ("resolution", cfg.resolution)] {
        if v <= 0.0 {
            return Err(ParamError { key: p.full(&[key]), reason: format!("must be > 0, got {v}") });
        }
    }

    // Footprint: a polygon (string or list) wins over robot_radius, as in makeFootprintFromParams
    // (both found by searchParam; an empty footprint leaves the costmap's own robot_radius).
    let fp_err = |k: String, e: crate::geometry::FootprintError| ParamError { key: k, reason: e.to_string() };
    match p.find(&[vec!["footprint"], vec![PARENT, "footprint"]]) {
        Some(Param { name: k, value: Value::String(s) }) if !s.trim().is_empty() && s.trim() != "[]" => {
            let pts = Footprint::parse_points(s).map_err(|e| fp_err(k.clone(), e))?;
            cfg.footprint = FootprintSpec::Polygon(pts);
        }
        Some(Param { name: k, value: v @ Value::Sequence(seq) }) if !seq.is_empty() => {
            let text = crate::params::to_string(v).unwrap_or_default();
            let pts = Footprint::parse_points(&text).map_err(|e| fp_err(k.clone(), e))?;
            cfg.footprint = FootprintSpec::Polygon(pts);
        }
        Some(Param { value: Value::String(_) | Value::Sequence(_), .. }) => {
            cfg.footprint = FootprintSpec::Radius(p.f64(&[vec!["robot_radius"]], 0.46)?);
        }
        Some(p) => return Err(p.expected("a list of [x, y] points or its string form")),
        None => {
            let radius = p.f64(&[vec!["robot_radius"], vec![PARENT, "robot_radius"]], 0.46)?;
            cfg.footprint = FootprintSpec::Radius(radius);
        }
    }
    if let FootprintSpec::Polygon(_) = cfg.footprint {
        if p.lookup(&["robot_radius"]).is_some() {
            p.mark_used(p.full(&["robot_radius"]));
            warnings.push(format!("{}: ignored because `footprint` is set", p.full(&["robot_radius"])));
        }
    }
    cfg.make_footprint().map_err(|e| ParamError { key: p.full(&["footprint"]), reason: e.to_string() })?;

    match p.find(&[vec!["plugins"]]) {
        Some(Param { name: k, value: Value::Sequence(list) }) => {
            for old in ["static_map", "map_type"] {
                if p.find(&[vec![old]]).is_some() {
                    warnings.push(format!("{}: pre-Hydro parameter ignored because `plugins` is set", p.full(&[old])));
                }
            }
            for (i, entry) in list.iter().enumerate() {
                let field = |f: &str| -> Result<String, ParamError> {
                    entry.get(f).and_then(Value::as_str).map(str::to_string).ok_or_else(|| ParamError {
                        key: format!("{k}[{i}].{f}"),
                        reason: "each plugin needs a string `name` and `type`".into(),
                    })
                };
                let (name, ty) = (field("name")?, field("type")?);
                let plugin = match ty.as_str() {
                    "costmap_2d::StaticLayer" => PluginConfig::Static(name.clone(), static_layer(&p, &name, false)?),
                    "costmap_2d::ObstacleLayer" => {
                        PluginConfig::Obstacle(name.clone(), obstacle_layer(&p, &name, false, false, &cfg)?)
                    }
                    "costmap_2d::VoxelLayer" => {
                        warnings.push(format!(
                            "{k}[{i}]: costmap_2d::VoxelLayer runs as the 2D obstacle layer (marks points between the height limits; no voxel columns)"
                        ));
                        PluginConfig::Obstacle(name.clone(), obstacle_layer(&p, &name, false, true, &cfg)?)
                    }
                    "costmap_2d::InflationLayer" => PluginConfig::Inflation(name.clone(), inflation_layer(&p, &name, false)?),
                    "ferrobase::PeopleLayer" | "social_navigation_layers::ProxemicLayer" => {
                        PluginConfig::People(name.clone(), people_layer(&p, &name)?)
                    }
                    "ferrobase::LearnedLayer" => PluginConfig::Learned(name.clone(), learned_layer(&p, &name)?),
                    other => {
                        return Err(ParamError {
                            key: format!("{k}[{i}].type"),
                            reason: format!(
                                "layer type {other:?} is not available (costmap_2d::StaticLayer, ObstacleLayer, VoxelLayer, InflationLayer, ferrobase::PeopleLayer, ferrobase::LearnedLayer are)"
                            ),
                        })
                    }
                };
                cfg.plugins.push(plugin);
            }
        }
        Some(p) => return Err(p.expected("a list of {name, type}")),
        None => {
            // Pre-Hydro: the layers loadOldParameters creates.
            if p.bool(&[vec!["static_map"]], false)? {
                cfg.plugins.push(PluginConfig::Static("static_layer".into(), static_layer(&p, "static_layer", true)?));
            }
            let voxel = p.string(&[vec!["map_type"]], "costmap")? == "voxel";
            cfg.plugins.push(PluginConfig::Obstacle(
                "obstacle_layer".into(),
                obstacle_layer(&p, "obstacle_layer", true, voxel, &cfg)?,
            ));
            cfg.plugins
                .push(PluginConfig::Inflation("inflation_layer".into(), inflation_layer(&p, "inflation_layer", true)?));
        }
    }

    warnings.extend(p.take_warnings());
    for u in p.unused() {
        warnings.push(format!("{u}: not read by the costmap or any of its layers, ignored"));
    }
    cfg.warnings = warnings;
    Ok(cfg)
}

/// The kinds of layer `copyParentParameters` tells apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LayerKind {
    Static,
    Obstacle,
    Voxel,
    Inflation,
}

const STATIC_COPIED: &[&str] = &["map_topic", "unknown_cost_value", "lethal_cost_threshold", "track_unknown_space"];
const OBSTACLE_COPIED: &[&str] = &["max_obstacle_height", "raytrace_range", "obstacle_range", "track_unknown_space"];
const VOXEL_COPIED: &[&str] =
    &["origin_z", "z_resolution", "z_voxels", "mark_threshold", "unknown_threshold", "publish_voxel_map"];
const INFLATION_COPIED: &[&str] = &["cost_scaling_factor", "inflation_radius"];

/// Whether Costmap2DROS puts the costmap-level `key` into a layer's namespace before the layer
/// reads it, overwriting the layer's own value. In the plugin style that is
/// `copyParentParameters` (a fixed list per layer type; a VoxelLayer gets only the voxel keys);
/// in the pre-Hydro style `loadOldParameters` also moves the obstacle keys into a voxel layer.
fn copied_from_costmap(kind: LayerKind, pre_hydro: bool, key: &str) -> bool {
    let lists: &[&[&str]] = match (kind, pre_hydro) {
        (LayerKind::Static, _) => &[STATIC_COPIED],
        (LayerKind::Obstacle, _) => &[OBSTACLE_COPIED],
        (LayerKind::Voxel, false) => &[VOXEL_COPIED],
        (LayerKind::Voxel, true) => &[VOXEL_COPIED, OBSTACLE_COPIED],
        (LayerKind::Inflation, _) => &[INFLATION_COPIED],
    };
    lists.iter().any(|l| l.contains(&key))
}

/// Reads one layer's keys as costmap_2d resolves them: a key the costmap level hands down
/// ([`copied_from_costmap`]) is taken from there when set (the layer's own value is then
/// overwritten, and a differing one is reported), otherwise from the layer's namespace.
struct LayerKeys<'p, 'a> {
    p: &'p Tree<'a>,
    name: &'p str,
    kind: LayerKind,
    pre_hydro: bool,
}

impl<'p, 'a> LayerKeys<'p, 'a> {
    fn new(p: &'p Tree<'a>, name: &'p str, kind: LayerKind, pre_hydro: bool) -> Self {
        Self { p, name, kind, pre_hydro }
    }

    /// Candidate paths for `key`, the one that wins first.
    fn paths(&self, key: &'p str) -> Vec<Vec<&'p str>> {
        if copied_from_costmap(self.kind, self.pre_hydro, key) {
            if let (Some(top), Some(own)) = (self.p.lookup(&[key]), self.p.lookup(&[self.name, key])) {
                let own_name = self.p.full(&[self.name, key]);
                if self.p.mark_used(own_name.clone()) && top != own {
                    self.p.warn(format!(
                        "{own_name}: overridden by {} (costmap_2d copies the costmap-level value into each layer)",
                        self.p.full(&[key])
                    ));
                }
            }
            vec![vec![key], vec![self.name, key]]
        } else {
            vec![vec![self.name, key]]
        }
    }
}

fn static_layer(p: &Tree<'_>, name: &str, pre_hydro: bool) -> Result<StaticLayerConfig, ParamError> {
    let d = StaticLayerConfig::default();
    let keys = LayerKeys::new(p, name, LayerKind::Static, pre_hydro);
    let k = |key| keys.paths(key);
    let cfg = StaticLayerConfig {
        enabled: p.bool(&k("enabled"), d.enabled)?,
        map_topic: p.string(&k("map_topic"), &d.map_topic)?,
        first_map_only: p.bool(&k("first_map_only"), d.first_map_only)?,
        subscribe_to_updates: p.bool(&k("subscribe_to_updates"), d.subscribe_to_updates)?,
        track_unknown_space: p.bool(&k("track_unknown_space"), d.track_unknown_space)?,
        use_maximum: p.bool(&k("use_maximum"), d.use_maximum)?,
        lethal_cost_threshold: p.i64(&k("lethal_cost_threshold"), d.lethal_cost_threshold)?.clamp(0, 100),
        unknown_cost_value: p.i64(&k("unknown_cost_value"), d.unknown_cost_value)?,
        trinary_costmap: p.bool(&k("trinary_costmap"), d.trinary_costmap)?,
    };
    Ok(cfg)
}

fn inflation_layer(p: &Tree<'_>, name: &str, pre_hydro: bool) -> Result<InflationLayerConfig, ParamError> {
    let d = InflationLayerConfig::default();
    let keys = LayerKeys::new(p, name, LayerKind::Inflation, pre_hydro);
    let k = |key| keys.paths(key);
    let cfg = InflationLayerConfig {
        enabled: p.bool(&k("enabled"), d.enabled)?,
        inflation_radius: p.f64(&k("inflation_radius"), d.inflation_radius)?,
        cost_scaling_factor: p.f64(&k("cost_scaling_factor"), d.cost_scaling_factor)?,
        inflate_unknown: p.bool(&k("inflate_unknown"), d.inflate_unknown)?,
    };
    if cfg.inflation_radius < 0.0 {
        return Err(ParamError { key: p.full(&[name, "inflation_radius"]), reason: "must be >= 0".into() });
    }
    if cfg.cost_scaling_factor < 0.0 {
        return Err(ParamError { key: p.full(&[name, "cost_scaling_factor"]), reason: "must be >= 0".into() });
    }
    Ok(cfg)
}

fn people_layer(p: &Tree<'_>, name: &str) -> Result<PeopleLayerConfig, ParamError> {
    let d = PeopleLayerConfig::default();
    let k = |key| vec![vec![name, key]];
    let cfg = PeopleLayerConfig {
        enabled: p.bool(&k("enabled"), d.enabled)?,
        amplitude: p.f64(&k("amplitude"), d.amplitude)?,
        covariance: p.f64(&k("covariance"), d.covariance)?,
        cutoff: p.f64(&k("cutoff"), d.cutoff)?,
        factor: p.f64(&k("factor"), d.factor)?,
        keep_time: p.f64(&k("keep_time"), d.keep_time)?,
        prediction_time: p.f64(&k("prediction_time"), d.prediction_time)?,
        mark_footprint: p.bool(&k("mark_footprint"), d.mark_footprint)?,
    };
    let checks = [
        ("amplitude", cfg.amplitude > 0.0, "must be > 0"),
        ("covariance", cfg.covariance > 0.0, "must be > 0"),
        ("cutoff", cfg.cutoff >= 0.0, "must be >= 0"),
        ("factor", cfg.factor >= 0.0, "must be >= 0"),
        ("keep_time", cfg.keep_time >= 0.0, "must be >= 0"),
        ("prediction_time", (0.0..=10.0).contains(&cfg.prediction_time), "must be in [0, 10]"),
    ];
    for (key, ok, reason) in checks {
        if !ok {
            return Err(ParamError { key: p.full(&[name, key]), reason: reason.into() });
        }
    }
    Ok(cfg)
}

fn learned_layer(p: &Tree<'_>, name: &str) -> Result<LearnedLayerConfig, ParamError> {
    let d = LearnedLayerConfig::default();
    let k = |key| vec![vec![name, key]];
    let cost = |key, default: u8| -> Result<u8, ParamError> {
        let v = p.i64(&k(key), i64::from(default))?;
        u8::try_from(v)
            .ok()
            .filter(|c| *c <= 252)
            .ok_or_else(|| ParamError { key: p.full(&[name, key]), reason: format!("{v} is not a cost in 0..=252") })
    };
    let cfg = LearnedLayerConfig {
        enabled: p.bool(&k("enabled"), d.enabled)?,
        model: p.string(&k("model"), &d.model)?,
        lethal_probability: p.f64(&k("lethal_probability"), d.lethal_probability)?,
        cost_probability: p.f64(&k("cost_probability"), d.cost_probability)?,
        max_cost: cost("max_cost", d.max_cost)?,
        slow_probability: p.f64(&k("slow_probability"), d.slow_probability)?,
        slow_cost: cost("slow_cost", d.slow_cost)?,
        observation_weight: p.f64(&k("observation_weight"), d.observation_weight)?,
        max_range: p.f64(&k("max_range"), d.max_range)?,
        forget_time: p.f64(&k("forget_time"), d.forget_time)?,
        max_cells: {
            let v = p.i64(&k("max_cells"), d.max_cells as i64)?;
            usize::try_from(v).ok().filter(|&n| n >= 1 && n as u64 <= MAX_COSTMAP_CELLS).ok_or_else(|| ParamError {
                key: p.full(&[name, "max_cells"]),
                reason: format!("{v} is not in 1..={MAX_COSTMAP_CELLS}"),
            })?
        },
        camera_rate: p.f64(&k("camera_rate"), d.camera_rate)?,
    };
    let checks = [
        ("lethal_probability", cfg.lethal_probability > 0.0 && cfg.lethal_probability <= 1.0, "must be in (0, 1]"),
        (
            "cost_probability",
            cfg.cost_probability >= 0.0 && cfg.cost_probability <= cfg.lethal_probability,
            "must be in [0, lethal_probability]",
        ),
        ("max_cost", cfg.max_cost >= 1, "must be >= 1"),
        ("slow_probability", cfg.slow_probability > 0.0 && cfg.slow_probability <= 1.0, "must be in (0, 1]"),
        ("observation_weight", cfg.observation_weight > 0.0 && cfg.observation_weight <= 1.0, "must be in (0, 1]"),
        ("max_range", cfg.max_range > 0.0 && cfg.max_range <= 20.0, "must be in (0, 20]"),
        ("forget_time", cfg.forget_time >= 0.0 && cfg.forget_time.is_finite(), "must be >= 0"),
        ("camera_rate", cfg.camera_rate > 0.0 && cfg.camera_rate <= 60.0, "must be in (0, 60]"),
    ];
    for (key, ok, reason) in checks {
        if !ok {
            return Err(ParamError { key: p.full(&[name, key]), reason: reason.into() });
        }
    }
    Ok(cfg)
}

fn obstacle_layer(
    p: &Tree<'_>,
    name: &str,
    pre_hydro: bool,
    voxel: bool,
    cm: &CostmapConfig,
) -> Result<ObstacleLayerConfig, ParamError> {
    let d = ObstacleLayerConfig::default();
    let kind = if voxel { LayerKind::Voxel } else { LayerKind::Obstacle };
    let keys = LayerKeys::new(p, name, kind, pre_hydro);
    let k = |key| keys.paths(key);
    // The pre-Hydro style moves the source list and each source's namespace under the layer.
    let moved = |key: &'static str| if pre_hydro { vec![vec![key], vec![name, key]] } else { vec![vec![name, key]] };
    let mut max_h = p.f64(&k("max_obstacle_height"), d.max_obstacle_height)?;
    if voxel {
        // The voxel grid's column ends at origin_z + z_resolution * z_voxels.
        let origin_z = p.f64(&k("origin_z"), 0.0)?;
        let z_res = p.f64(&k("z_resolution"), 0.2)?;
        let z_voxels = p.i64(&k("z_voxels"), 10)?;
        for key in ["mark_threshold", "unknown_threshold"] {
            p.i64(&k(key), 0)?;
        }
        p.bool(&k("publish_voxel_map"), false)?;
        max_h = max_h.min(origin_z + z_res * z_voxels as f64);
    }
    let method = match p.i64(&k("combination_method"), 1)? {
        0 => CombinationMethod::Overwrite,
        1 => CombinationMethod::Maximum,
        _ => CombinationMethod::Nothing,
    };
    let list = p.string(&moved("observation_sources"), "")?;
    let mut sources = Vec::new();
    for src in list.split_whitespace() {
        let base: Vec<&str> = if pre_hydro && p.lookup(&[src]).is_some() { vec![src] } else { vec![name, src] };
        sources.push(observation_source(p, &keys, src, &base)?);
    }
    // Keys at the costmap level that searchParam may reach even when no source uses them.
    for key in ["obstacle_range", "raytrace_range"] {
        if p.lookup(&[key]).is_some() {
            p.mark_used(p.full(&[key]));
        }
    }
    Ok(ObstacleLayerConfig {
        enabled: p.bool(&k("enabled"), d.enabled)?,
        max_obstacle_height: max_h,
        track_unknown_space: p.bool(&k("track_unknown_space"), cm.track_unknown_space)?,
        footprint_clearing_enabled: p.bool(&k("footprint_clearing_enabled"), true)?,
        combination_method: method,
        sources,
    })
}

/// One observation source of an obstacle layer; `base` is the source's namespace.
fn observation_source<'p>(
    p: &'p Tree<'_>,
    layer: &LayerKeys<'p, '_>,
    src: &'p str,
    base: &[&'p str],
) -> Result<ObservationSourceConfig, ParamError> {
    let at = |key: &'static str| -> Vec<Vec<&'p str>> {
        let mut v = base.to_vec();
        v.push(key);
        vec![v]
    };
    if let Some(v) = p.lookup(base) {
        if !v.is_mapping() {
            return Err(Param { name: p.full(base), value: v }.expected("a mapping of source parameters"));
        }
    }
    let dsrc = ObservationSourceConfig::new(src);
    let data_type_key = p.full(&[base, &["data_type"]].concat());
    let data_type = match p.string(&at("data_type"), "PointCloud")?.as_str() {
        "LaserScan" => DataType::LaserScan,
        "PointCloud" => DataType::PointCloud,
        "PointCloud2" => DataType::PointCloud2,
        other => {
            return Err(ParamError {
                key: data_type_key,
                reason: format!("{other:?} is not LaserScan, PointCloud or PointCloud2"),
            })
        }
    };
    // obstacle_range / raytrace_range: searchParam from the source's namespace upward — the
    // source, the layer (holding the costmap-level value where it was copied there), the costmap.
    let search = |key: &'static str| -> Vec<Vec<&'p str>> {
        let mut v = at(key);
        v.extend(layer.paths(key));
        v.push(vec![key]);
        v.push(vec![PARENT, key]);
        v
    };
    Ok(ObservationSourceConfig {
        name: src.to_string(),
        topic: p.string(&at("topic"), &dsrc.topic)?,
        sensor_frame: p.string(&at("sensor_frame"), "")?.trim_start_matches('/').to_string(),
        observation_persistence: p.f64(&at("observation_persistence"), 0.0)?,
        expected_update_rate: p.f64(&at("expected_update_rate"), 0.0)?,
        data_type,
        min_obstacle_height: p.f64(&at("min_obstacle_height"), dsrc.min_obstacle_height)?,
        max_obstacle_height: p.f64(&at("max_obstacle_height"), dsrc.max_obstacle_height)?,
        inf_is_valid: p.bool(&at("inf_is_valid"), false)?,
        clearing: p.bool(&at("clearing"), false)?,
        marking: p.bool(&at("marking"), true)?,
        obstacle_range: p.f64(&search("obstacle_range"), 2.5)?,
        raytrace_range: p.f64(&search("raytrace_range"), 3.0)?,
    })
}
