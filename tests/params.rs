//! costmap_2d YAML as users write it: the ROS wiki tutorial (pre-Hydro), the TurtleBot layout
//! (plugins), every parameter file shipped under launch/, and errors/warnings naming the key.

use ferrobase::costmap::config::*;
use ferrobase::costmap::params::costmap_config_from_yaml;
use ferrobase::costmap::LayeredCostmap;
use ferrobase::params::{load_files as load_param_files, ParamError};
use std::path::Path;

fn load(files: &[&str], ns: &str) -> (CostmapConfig, Vec<String>) {
    let paths: Vec<&Path> = files.iter().map(Path::new).collect();
    let (tree, dups) = load_param_files(&paths, ns).unwrap();
    (costmap_config_from_yaml(&tree, ns).unwrap(), dups)
}

fn from_text(text: &str) -> Result<CostmapConfig, ParamError> {
    let tree = ferrobase::params::parse_ros_yaml(text).unwrap().value;
    costmap_config_from_yaml(&tree, "global_costmap")
}

#[test]
fn wiki_tutorial_pre_hydro_loads_unchanged() {
    let (cfg, _) = load(
        &["launch/params/costmap_common_params.yaml", "launch/params/global_costmap_params.yaml"],
        "global_costmap",
    );
    assert_eq!(cfg.global_frame, "map");
    assert_eq!(cfg.robot_base_frame, "base_link");
    assert_eq!(cfg.footprint, FootprintSpec::Radius(0.2));
    let names: Vec<&str> = cfg.plugins.iter().map(|p| p.name()).collect();
    assert_eq!(names, ["static_layer", "obstacle_layer", "inflation_layer"]);
    match &cfg.plugins[1] {
        PluginConfig::Obstacle(_, o) => {
            assert_eq!(o.sources.len(), 1);
            let s = &o.sources[0];
            assert_eq!(
                (s.name.as_str(), s.topic.as_str(), s.sensor_frame.as_str()),
                ("laser_scan_sensor", "scan", "base_laser")
            );
            assert_eq!(s.data_type, DataType::LaserScan);
            assert!(s.marking && s.clearing);
            assert_eq!((s.obstacle_range, s.raytrace_range), (2.5, 3.0));
        }
        other => panic!("{other:?}"),
    }
    match &cfg.plugins[2] {
        PluginConfig::Inflation(_, i) => {
            assert_eq!((i.inflation_radius, i.cost_scaling_factor), (0.55, 10.0))
        }
        other => panic!("{other:?}"),
    }
    assert!(cfg.warnings.is_empty(), "{:?}", cfg.warnings);

    let (local, _) =
        load(&["launch/params/costmap_common_params.yaml", "launch/params/local_costmap_params.yaml"], "local_costmap");
    assert!(local.rolling_window);
    assert_eq!((local.width, local.height, local.resolution), (6.0, 6.0, 0.05));
    assert_eq!(local.plugins.iter().map(|p| p.name()).collect::<Vec<_>>(), ["obstacle_layer", "inflation_layer"]);
    let lc = LayeredCostmap::from_config(&local).unwrap();
    assert_eq!((lc.master().size_x(), lc.master().size_y()), (120, 120));
}

#[test]
fn turtlebot_plugin_layout_loads_unchanged() {
    let (cfg, dups) = load(
        &["launch/params/turtlebot/costmap_common_params.yaml", "launch/params/turtlebot/global_costmap_params.yaml"],
        "global_costmap",
    );
    assert_eq!(dups.len(), 3, "the file repeats origin_z, z_resolution and z_voxels: {dups:?}");
    assert_eq!(cfg.global_frame, "map", "a leading slash is dropped as tf2 does");
    assert_eq!(cfg.robot_base_frame, "base_footprint");
    assert_eq!((cfg.update_frequency, cfg.publish_frequency, cfg.transform_tolerance), (1.0, 0.5, 0.5));
    match &cfg.plugins[1] {
        PluginConfig::Obstacle(name, o) => {
            assert_eq!(name, "obstacle_layer");
            assert!(o.track_unknown_space);
            assert_eq!(o.combination_method, CombinationMethod::Maximum);
            // VoxelLayer: the column ends at origin_z + z_resolution * z_voxels = 0.4 m
            assert!((o.max_obstacle_height - 0.4).abs() < 1e-12);
            let names: Vec<&str> = o.sources.iter().map(|s| s.name.as_str()).collect();
            assert_eq!(names, ["scan", "bump"]);
            assert_eq!((o.sources[0].min_obstacle_height, o.sources[0].max_obstacle_height), (0.25, 0.35));
            assert_eq!(o.sources[1].data_type, DataType::PointCloud2);
            assert_eq!(o.sources[1].topic, "mobile_base/sensors/bumper_pointcloud");
            assert!(!o.sources[1].clearing);
        }
        other => panic!("{other:?}"),
    }
    match &cfg.plugins[2] {
        PluginConfig::Inflation(_, i) => {
            assert_eq!((i.inflation_radius, i.cost_scaling_factor), (0.5, 5.0))
        }
        other => panic!("{other:?}"),
    }
    for expected in
        ["global_costmap/static_map", "global_costmap/map_type", "VoxelLayer", "global_costmap/max_obstacle_height"]
    {
        assert!(cfg.warnings.iter().any(|w| w.contains(expected)), "no warning about {expected}: {:?}", cfg.warnings);
    }
    let lc = LayeredCostmap::from_config(&cfg).unwrap();
    assert!((lc.footprint().inscribed_radius() - 0.205879).abs() < 1e-6);
}

#[test]
fn every_parameter_file_under_launch_loads() {
    fn walk(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().and_then(|x| x.to_str()) == Some("yaml") {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(Path::new("launch"), &mut files);
    assert!(files.len() >= 5);
    for f in &files {
        for ns in ["global_costmap", "local_costmap"] {
            let (tree, _) = load_param_files(&[f.as_path()], ns).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            let cfg = costmap_config_from_yaml(&tree, ns).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            LayeredCostmap::from_config(&cfg).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        }
    }
}

#[test]
fn wrong_types_name_the_key() {
    let e = from_text("inflation_radius: abc\n").unwrap_err();
    assert_eq!(e.key, "global_costmap/inflation_radius");
    let e = from_text("plugins:\n  - {name: inflation_layer, type: 'costmap_2d::InflationLayer'}\ninflation_layer: {inflation_radius: [1]}\n")
        .unwrap_err();
    assert_eq!(e.key, "global_costmap/inflation_layer/inflation_radius");
    let e = from_text("rolling_window: 3\n").unwrap_err();
    assert_eq!(e.key, "global_costmap/rolling_window");
    let e = from_text("resolution: -0.05\n").unwrap_err();
    assert_eq!(e.key, "global_costmap/resolution");
    let e = from_text("footprint: [[0.1, 0.1], [0.2]]\n").unwrap_err();
    assert_eq!(e.key, "global_costmap/footprint");
    let e = from_text("footprint: '[[0.1, 0.1], [0.2, 0.1]]'\n").unwrap_err();
    assert_eq!(e.key, "global_costmap/footprint");
    let e = from_text("plugins:\n  - {name: x, type: 'range_sensor_layer::RangeSensorLayer'}\n").unwrap_err();
    assert_eq!(e.key, "global_costmap/plugins[0].type");
    let e = from_text("plugins:\n  - {name: x}\n").unwrap_err();
    assert_eq!(e.key, "global_costmap/plugins[0].type");
    let e = from_text("observation_sources: s\ns: {data_type: Sonar}\n").unwrap_err();
    assert_eq!(e.key, "global_costmap/s/data_type");
}

#[test]
fn footprint_forms_and_unknown_keys() {
    let a =
        from_text("footprint: [[0.3, 0.2], [0.3, -0.2], [-0.3, -0.2], [-0.3, 0.2]]\nfootprint_padding: 0.0\n").unwrap();
    let b = from_text("footprint: '[[0.3, 0.2], [0.3, -0.2], [-0.3, -0.2], [-0.3, 0.2]]'\nfootprint_padding: 0.0\n")
        .unwrap();
    assert_eq!(a.footprint, b.footprint);
    let fp = a.make_footprint().unwrap();
    assert!((fp.inscribed_radius() - 0.2).abs() < 1e-6);
    let c = from_text("footprint: []\nrobot_radius: 0.3\n").unwrap();
    assert_eq!(c.footprint, FootprintSpec::Radius(0.3));
    let d = from_text("{}").unwrap();
    assert_eq!(d.footprint, FootprintSpec::Radius(0.46));

    let w = from_text("inflaton_radius: 0.3\nobstacle_layer: {foo: 1}\n").unwrap();
    assert!(w.warnings.iter().any(|m| m.contains("global_costmap/inflaton_radius")), "{:?}", w.warnings);
    assert!(w.warnings.iter().any(|m| m.contains("global_costmap/obstacle_layer/foo")), "{:?}", w.warnings);
}

#[test]
fn search_param_finds_ranges_at_every_level() {
    let text = "plugins:\n  - {name: obs, type: 'costmap_2d::ObstacleLayer'}\nobstacle_range: 4.0\nobs:\n  raytrace_range: 5.0\n  observation_sources: a b\n  a: {data_type: LaserScan, obstacle_range: 1.0}\n  b: {data_type: PointCloud}\n";
    let cfg = from_text(text).unwrap();
    match &cfg.plugins[0] {
        PluginConfig::Obstacle(_, o) => {
            assert_eq!((o.sources[0].obstacle_range, o.sources[0].raytrace_range), (1.0, 5.0));
            assert_eq!((o.sources[1].obstacle_range, o.sources[1].raytrace_range), (4.0, 5.0));
        }
        other => panic!("{other:?}"),
    }
}

/// The value one key takes in the layer `layer`.
fn layer_value(cfg: &CostmapConfig, layer: &str, key: &str) -> String {
    let mut out = Vec::new();
    for p in cfg.plugins.iter().filter(|p| p.name() == layer) {
        match p {
            PluginConfig::Static(_, s) => match key {
                "map_topic" => out.push(s.map_topic.clone()),
                "unknown_cost_value" => out.push(s.unknown_cost_value.to_string()),
                "lethal_cost_threshold" => out.push(s.lethal_cost_threshold.to_string()),
                "track_unknown_space" => out.push(s.track_unknown_space.to_string()),
                _ => {}
            },
            PluginConfig::Obstacle(_, o) => match key {
                "max_obstacle_height" | "origin_z" => out.push(o.max_obstacle_height.to_string()),
                "obstacle_range" => out.push(o.sources[0].obstacle_range.to_string()),
                "raytrace_range" => out.push(o.sources[0].raytrace_range.to_string()),
                "track_unknown_space" => out.push(o.track_unknown_space.to_string()),
                _ => {}
            },
            PluginConfig::Inflation(_, i) => match key {
                "inflation_radius" => out.push(i.inflation_radius.to_string()),
                "cost_scaling_factor" => out.push(i.cost_scaling_factor.to_string()),
                _ => {}
            },
            PluginConfig::People(..) | PluginConfig::Learned(..) => {}
        }
    }
    assert_eq!(out.len(), 1, "{key}: {out:?}");
    out.remove(0)
}

#[test]
fn costmap_level_keys_reach_the_layers_and_win_in_both_styles() {
    // (layer type, key, costmap-level value, layer value, default as read back, value as read back
    // for each of: the costmap level, the layer) — copyParentParameters' lists.
    let cases: &[(&str, &str, &str, &str, &str, &str, &str)] = &[
        ("costmap_2d::StaticLayer", "map_topic", "map_a", "map_b", "map", "map_a", "map_b"),
        ("costmap_2d::StaticLayer", "unknown_cost_value", "255", "0", "-1", "255", "0"),
        ("costmap_2d::StaticLayer", "lethal_cost_threshold", "60", "90", "100", "60", "90"),
        ("costmap_2d::StaticLayer", "track_unknown_space", "false", "true", "true", "false", "true"),
        ("costmap_2d::ObstacleLayer", "max_obstacle_height", "0.6", "1.2", "2", "0.6", "1.2"),
        ("costmap_2d::ObstacleLayer", "obstacle_range", "4.5", "1.5", "2.5", "4.5", "1.5"),
        ("costmap_2d::ObstacleLayer", "raytrace_range", "5.5", "2.5", "3", "5.5", "2.5"),
        ("costmap_2d::ObstacleLayer", "track_unknown_space", "true", "false", "false", "true", "false"),
        // VoxelLayer: the column top origin_z + 0.2 · 10 caps max_obstacle_height (2.0)
        ("costmap_2d::VoxelLayer", "origin_z", "-1.5", "-1.0", "2", "0.5", "1"),
        ("costmap_2d::InflationLayer", "inflation_radius", "0.3", "0.9", "0.55", "0.3", "0.9"),
        ("costmap_2d::InflationLayer", "cost_scaling_factor", "3.0", "7.0", "10", "3", "7"),
    ];
    for &(ty, key, top, own, default, top_read, own_read) in cases {
        for pre_hydro in [false, true] {
            let sensing = ty.contains("Obstacle") || ty.contains("Voxel");
            let (layer, head, source) = if pre_hydro {
                // loadOldParameters' layers, named as it names them; sources at the top level
                let layer = match ty {
                    "costmap_2d::StaticLayer" => "static_layer",
                    "costmap_2d::InflationLayer" => "inflation_layer",
                    _ => "obstacle_layer",
                };
                let head = match ty {
                    "costmap_2d::StaticLayer" => "static_map: true\n",
                    "costmap_2d::VoxelLayer" => "map_type: voxel\n",
                    _ => "",
                };
                (
                    layer,
                    head.to_string(),
                    if sensing { "observation_sources: s\ns: {data_type: LaserScan}\n" } else { "" },
                )
            } else {
                let head = format!("plugins:\n  - {{name: layer, type: '{ty}'}}\n");
                ("layer", head, if sensing { "  observation_sources: s\n  s: {data_type: LaserScan}\n" } else { "" })
            };
            let (top_src, own_src) = if pre_hydro { (source, "") } else { ("", source) };
            let neither = format!("{head}{top_src}{layer}:\n  enabled: true\n{own_src}");
            let only_top = format!("{head}{top_src}{key}: {top}\n{layer}:\n  enabled: true\n{own_src}");
            let only_own = format!("{head}{top_src}{layer}:\n  {key}: {own}\n{own_src}");
            let both = format!("{head}{top_src}{key}: {top}\n{layer}:\n  {key}: {own}\n{own_src}");
            let style = if pre_hydro { "pre-Hydro" } else { "plugins" };
            let read = |text: &str| layer_value(&from_text(text).unwrap(), layer, key);
            assert_eq!(read(&neither), default, "{style} {ty} {key}: neither level");
            assert_eq!(read(&only_top), top_read, "{style} {ty} {key}: costmap level only");
            assert_eq!(read(&only_own), own_read, "{style} {ty} {key}: layer only");
            assert_eq!(read(&both), top_read, "{style} {ty} {key}: both levels, the costmap level wins");
            let cfg = from_text(&both).unwrap();
            let overridden = format!("global_costmap/{layer}/{key}: overridden");
            assert!(cfg.warnings.iter().any(|w| w.contains(&overridden)), "{style} {ty} {key}: {:?}", cfg.warnings);
            assert!(!cfg.warnings.iter().any(|w| w.contains("not read")), "{style} {ty} {key}: {:?}", cfg.warnings);
        }
    }
}

#[test]
fn a_voxel_layer_is_handed_only_the_voxel_keys_in_the_plugin_style() {
    // copyParentParameters gives a VoxelLayer origin_z … publish_voxel_map, not the obstacle keys;
    // the ranges still reach it through searchParam from the source upward.
    let text = "plugins:\n  - {name: vox, type: 'costmap_2d::VoxelLayer'}\nmax_obstacle_height: 0.3\ntrack_unknown_space: true\nobstacle_range: 4.0\nvox:\n  obstacle_range: 1.0\n  observation_sources: s\n  s: {data_type: LaserScan}\n";
    let cfg = from_text(text).unwrap();
    match &cfg.plugins[0] {
        PluginConfig::Obstacle(_, o) => {
            assert_eq!(o.max_obstacle_height, 2.0, "the layer's own default, capped by the voxel column (2.0)");
            assert!(o.track_unknown_space, "the costmap's track_unknown_space is the layer's default");
            assert_eq!(o.sources[0].obstacle_range, 1.0, "the layer's own value comes before the costmap's");
        }
        other => panic!("{other:?}"),
    }
    assert!(
        cfg.warnings.iter().any(|w| w.contains("global_costmap/max_obstacle_height: not read")),
        "{:?}",
        cfg.warnings
    );
    // The same keys in the pre-Hydro style are moved into the voxel layer.
    let old = "map_type: voxel\nmax_obstacle_height: 0.3\nobstacle_range: 4.0\nobstacle_layer:\n  obstacle_range: 1.0\nobservation_sources: s\ns: {data_type: LaserScan}\n";
    let cfg = from_text(old).unwrap();
    match &cfg.plugins[0] {
        PluginConfig::Obstacle(_, o) => {
            assert_eq!(o.max_obstacle_height, 0.3);
            assert_eq!(o.sources[0].obstacle_range, 4.0, "moved over the layer's own value");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn pre_hydro_and_plugin_styles_read_the_same_costmap_level_keys_alike() {
    let common = "track_unknown_space: false\nunknown_cost_value: -1\nlethal_cost_threshold: 70\ninflation_radius: 0.4\ncost_scaling_factor: 4.0\nobstacle_range: 3.5\nraytrace_range: 4.5\nmax_obstacle_height: 0.8\nobservation_sources: s\ns: {data_type: LaserScan}\n";
    let old = from_text(&format!("static_map: true\n{common}")).unwrap();
    let plugins = from_text(&format!(
        "plugins:\n  - {{name: static_layer, type: 'costmap_2d::StaticLayer'}}\n  - {{name: obstacle_layer, type: 'costmap_2d::ObstacleLayer'}}\n  - {{name: inflation_layer, type: 'costmap_2d::InflationLayer'}}\nobstacle_layer:\n  observation_sources: s\n  s: {{data_type: LaserScan}}\n{}",
        common.replace("observation_sources: s\ns: {data_type: LaserScan}\n", "")
    ))
    .unwrap();
    assert_eq!(old.plugins, plugins.plugins);
    match &plugins.plugins[0] {
        PluginConfig::Static(_, s) => assert!(!s.track_unknown_space && s.lethal_cost_threshold == 70),
        other => panic!("{other:?}"),
    }
}
