//! Obstacle marking and clearing from synthetic scans and clouds: NaN, infinite, max-range and
//! short beams, ranges, heights, footprint clearing, persistence, staleness and rolling windows.

use ferrobase::costmap::config::*;
use ferrobase::costmap::cost::*;
use ferrobase::costmap::observation::{LaserScan, Observation, SensorPose};
use ferrobase::costmap::{CostmapError, LayeredCostmap};
use ferrobase::geometry::Pose2;
use ferrobase::map::{MapInfo, OccupancyGrid};

fn source(inf_is_valid: bool) -> ObservationSourceConfig {
    ObservationSourceConfig {
        data_type: DataType::LaserScan,
        marking: true,
        clearing: true,
        inf_is_valid,
        min_obstacle_height: 0.0,
        max_obstacle_height: 2.0,
        expected_update_rate: 0.5,
        ..ObservationSourceConfig::new("scan")
    }
}

/// A 10 m x 5 m free map with static + obstacle layers (no inflation, to read raw marks).
fn costmap(src: ObservationSourceConfig) -> LayeredCostmap {
    let cfg = CostmapConfig {
        footprint: FootprintSpec::Radius(0.2),
        plugins: vec![
            PluginConfig::Static("static_layer".into(), StaticLayerConfig::default()),
            PluginConfig::Obstacle(
                "obstacle_layer".into(),
                ObstacleLayerConfig { sources: vec![src], track_unknown_space: true, ..Default::default() },
            ),
        ],
        ..Default::default()
    };
    let mut lc = LayeredCostmap::from_config(&cfg).unwrap();
    let map = OccupancyGrid {
        info: MapInfo { width: 200, height: 100, resolution: 0.05, origin: Pose2::default() },
        data: vec![0; 200 * 100],
    };
    lc.set_map(&map).unwrap();
    lc
}

fn scan(ranges: Vec<f32>) -> LaserScan {
    // beams at -0.3, -0.2, ... radians
    LaserScan { angle_min: -0.3, angle_increment: 0.1, range_min: 0.1, range_max: 4.0, ranges }
}

fn cost_at(lc: &LayeredCostmap, x: f64, y: f64) -> u8 {
    let (mx, my) = lc.master().world_to_map(x, y).unwrap();
    lc.master().cost(mx, my).unwrap()
}

const SENSOR: SensorPose = SensorPose { x: 1.0, y: 2.5, z: 0.3, yaw: 0.0 };
const ROBOT: Pose2 = Pose2::new(1.0, 2.5, 0.0);

/// A one-beam scan straight ahead (rays along a grid row, so Bresenham visits exactly the cells
/// the beam crosses).
fn ahead(r: f32) -> LaserScan {
    LaserScan { angle_min: 0.0, angle_increment: 0.1, range_min: 0.1, range_max: 4.0, ranges: vec![r] }
}

fn beam_end(angle: f64, r: f64) -> (f64, f64) {
    (SENSOR.x + r * angle.cos(), SENSOR.y + r * angle.sin())
}

#[test]
fn marks_valid_returns_only() {
    let mut lc = costmap(source(false));
    // -0.3: 1.5 m hit; -0.2: NaN; -0.1: +inf; 0.0: max range; 0.1: below range_min; 0.2: 2.0 m hit;
    // 0.3: negative; 0.4: 3.0 m (beyond obstacle_range 2.5, not marked)
    let s = scan(vec![1.5, f32::NAN, f32::INFINITY, 4.0, 0.05, 2.0, -1.0, 3.0]);
    let obs = Observation::from_scan(&s, SENSOR, &source(false));
    assert_eq!(obs.points.len(), 3, "only the finite in-range beams become points");
    lc.add_observation("scan", 0.0, obs).unwrap();
    lc.update_map(ROBOT, 0.0).unwrap();
    let lethal: usize = lc.master().data().iter().filter(|&&c| c == LETHAL_OBSTACLE).count();
    assert_eq!(lethal, 2);
    let (x, y) = beam_end(-0.3, 1.5);
    assert_eq!(cost_at(&lc, x, y), LETHAL_OBSTACLE);
    let (x, y) = beam_end(0.2, 2.0);
    assert_eq!(cost_at(&lc, x, y), LETHAL_OBSTACLE);
    let (x, y) = beam_end(0.4, 3.0);
    assert_eq!(cost_at(&lc, x, y), FREE_SPACE);
}

#[test]
fn clearing_removes_old_obstacles_along_rays() {
    let mut lc = costmap(source(false));
    lc.add_observation("scan", 0.0, Observation::from_scan(&ahead(1.0), SENSOR, &source(false))).unwrap();
    lc.update_map(ROBOT, 0.0).unwrap();
    let (x, y) = beam_end(0.0, 1.0);
    assert_eq!(cost_at(&lc, x, y), LETHAL_OBSTACLE);
    // The obstacle moved away: the same beam now returns 2.0 m and clears the old cell.
    lc.add_observation("scan", 0.1, Observation::from_scan(&ahead(2.0), SENSOR, &source(false))).unwrap();
    lc.update_map(ROBOT, 0.1).unwrap();
    assert_eq!(cost_at(&lc, x, y), FREE_SPACE);
    let (x2, y2) = beam_end(0.0, 2.0);
    assert_eq!(cost_at(&lc, x2, y2), LETHAL_OBSTACLE);
}

#[test]
fn infinite_readings_clear_only_with_inf_is_valid() {
    for inf_is_valid in [false, true] {
        let mut lc = costmap(source(inf_is_valid));
        lc.add_observation("scan", 0.0, Observation::from_scan(&ahead(1.0), SENSOR, &source(inf_is_valid))).unwrap();
        lc.update_map(ROBOT, 0.0).unwrap();
        lc.add_observation("scan", 0.1, Observation::from_scan(&ahead(f32::INFINITY), SENSOR, &source(inf_is_valid)))
            .unwrap();
        lc.update_map(ROBOT, 0.1).unwrap();
        let (x, y) = beam_end(0.0, 1.0);
        let expect = if inf_is_valid { FREE_SPACE } else { LETHAL_OBSTACLE };
        // Without inf_is_valid the infinite beam says nothing: the old mark is neither cleared nor
        // re-marked, but costmap_2d keeps the layer's cell (persistence is in the layer grid).
        assert_eq!(cost_at(&lc, x, y), expect, "inf_is_valid {inf_is_valid}");
        // never marked at the end of the infinite beam
        let (ex, ey) = beam_end(0.0, 3.9);
        assert_ne!(cost_at(&lc, ex, ey), LETHAL_OBSTACLE);
    }
}

#[test]
fn height_limits_filter_points() {
    let low = ObservationSourceConfig { min_obstacle_height: 0.5, ..source(false) };
    let mut lc = costmap(low.clone());
    // the scan plane is at z = 0.3, below min_obstacle_height 0.5
    lc.add_observation("scan", 0.0, Observation::from_scan(&scan(vec![1.0]), SENSOR, &low)).unwrap();
    lc.update_map(ROBOT, 0.0).unwrap();
    assert!(lc.master().data().iter().all(|&c| c != LETHAL_OBSTACLE));
    // clouds: NaN points and points outside the limits are dropped
    let src = source(false);
    let cloud = [[2.0, 2.0, 0.5], [2.0, 3.0, 2.5], [f64::NAN, 1.0, 0.5], [3.0, 3.0, -0.1]];
    let obs = Observation::from_cloud([1.0, 2.5, 0.3], &cloud, &src);
    assert_eq!(obs.points, vec![[2.0, 2.0, 0.5]]);
}

#[test]
fn footprint_clears_obstacles_under_the_robot_and_off_map_points_are_ignored() {
    let mut lc = costmap(source(false));
    let src = source(false);
    let cloud = [[1.05, 2.5, 0.5], [2.0, 2.5, 0.5], [50.0, 50.0, 0.5], [-3.0, 1.0, 0.5]];
    lc.add_observation("scan", 0.0, Observation::from_cloud([1.0, 2.5, 0.3], &cloud, &src)).unwrap();
    lc.update_map(ROBOT, 0.0).unwrap();
    assert_eq!(cost_at(&lc, 1.05, 2.5), FREE_SPACE, "inside the footprint");
    assert_eq!(cost_at(&lc, 2.0, 2.5), LETHAL_OBSTACLE);
    assert_eq!(lc.master().data().iter().filter(|&&c| c == LETHAL_OBSTACLE).count(), 1);
}

#[test]
fn unknown_source_and_staleness() {
    let mut lc = costmap(source(false));
    let obs = Observation::from_scan(&scan(vec![1.0]), SENSOR, &source(false));
    match lc.add_observation("lidar", 0.0, obs.clone()) {
        Err(CostmapError::UnknownSource { name, known }) => {
            assert_eq!(name, "lidar");
            assert_eq!(known, vec!["scan".to_string()]);
        }
        other => panic!("{other:?}"),
    }
    assert!(!lc.is_current(0.0), "no scan yet and expected_update_rate 0.5");
    lc.add_observation("scan", 1.0, obs).unwrap();
    assert!(lc.is_current(1.4));
    assert!(!lc.is_current(1.6));
    assert!(lc.update_map(Pose2::new(f64::NAN, 0.0, 0.0), 0.0).is_err());
}

#[test]
fn rolling_window_keeps_marks_in_world_coordinates() {
    // Observations expire after 0.05 s, so after the move only the layer's grid holds the mark.
    let src = ObservationSourceConfig { observation_persistence: 0.05, ..source(false) };
    let cfg = CostmapConfig {
        rolling_window: true,
        width: 3.0,
        height: 3.0,
        resolution: 0.05,
        footprint: FootprintSpec::Radius(0.2),
        plugins: vec![PluginConfig::Obstacle(
            "obstacle_layer".into(),
            ObstacleLayerConfig { sources: vec![src.clone()], ..Default::default() },
        )],
        ..Default::default()
    };
    let mut lc = LayeredCostmap::from_config(&cfg).unwrap();
    let cloud = [[1.0, 0.5, 0.5]];
    lc.add_observation("scan", 0.0, Observation::from_cloud([0.0, 0.0, 0.3], &cloud, &src)).unwrap();
    lc.update_map(Pose2::new(0.0, 0.0, 0.0), 0.0).unwrap();
    let (ox, oy) = lc.master().origin();
    assert!((ox + 1.5).abs() < 0.051 && (oy + 1.5).abs() < 0.051, "origin ({ox}, {oy})");
    assert_eq!(cost_at(&lc, 1.0, 0.5), LETHAL_OBSTACLE);
    // move 0.5 m: the window follows, the mark stays where it is in the world
    lc.update_map(Pose2::new(0.5, 0.0, 0.0), 0.1).unwrap();
    let (ox2, _) = lc.master().origin();
    assert!((ox2 - ox - 0.5).abs() < 0.051);
    assert_eq!(cost_at(&lc, 1.0, 0.5), LETHAL_OBSTACLE);
}

#[test]
fn combination_method_overwrite_clears_static_obstacles_maximum_keeps_them() {
    for (method, expect) in [(CombinationMethod::Overwrite, FREE_SPACE), (CombinationMethod::Maximum, LETHAL_OBSTACLE)]
    {
        let src = source(false);
        let cfg = CostmapConfig {
            footprint: FootprintSpec::Radius(0.2),
            plugins: vec![
                PluginConfig::Static("static_layer".into(), StaticLayerConfig::default()),
                PluginConfig::Obstacle(
                    "obstacle_layer".into(),
                    ObstacleLayerConfig {
                        sources: vec![src.clone()],
                        track_unknown_space: true,
                        combination_method: method,
                        ..Default::default()
                    },
                ),
            ],
            ..Default::default()
        };
        let mut lc = LayeredCostmap::from_config(&cfg).unwrap();
        let mut data = vec![0i8; 200 * 100];
        // a static obstacle 1 m ahead of the sensor, on the beam's row
        let res = 0.05f32 as f64; // the map's resolution as the grid holds it
        let (mx, my) = ((SENSOR.x + 1.01) / res, SENSOR.y / res);
        data[my as usize * 200 + mx as usize] = 100;
        let map = OccupancyGrid {
            info: MapInfo { width: 200, height: 100, resolution: 0.05, origin: Pose2::default() },
            data,
        };
        lc.set_map(&map).unwrap();
        lc.add_observation("scan", 0.0, Observation::from_scan(&ahead(2.0), SENSOR, &src)).unwrap();
        lc.update_map(ROBOT, 0.0).unwrap();
        assert_eq!(cost_at(&lc, SENSOR.x + 1.01, SENSOR.y), expect, "{method:?}");
    }
}

/// Regression: a rolling window's obstacle layer followed its master by truncating a float shift,
/// landed a cell short, and then contributed nothing at all.
#[test]
fn regression_rolling_obstacle_layer_stays_aligned_with_its_master() {
    let src = source(false);
    let cfg = CostmapConfig {
        rolling_window: true,
        width: 3.0,
        height: 3.0,
        footprint: FootprintSpec::Radius(0.2),
        plugins: vec![PluginConfig::Obstacle(
            "obstacle_layer".into(),
            ObstacleLayerConfig { sources: vec![src.clone()], ..Default::default() },
        )],
        ..Default::default()
    };
    let mut lc = LayeredCostmap::from_config(&cfg).unwrap();
    for k in 0..200 {
        let x = 0.0137 * k as f64;
        let y = 0.0071 * k as f64;
        let obstacle = [x + 1.0, y + 0.3, 0.5];
        lc.add_observation("scan", k as f64 * 0.1, Observation::from_cloud([x, y, 0.3], &[obstacle], &src)).unwrap();
        lc.update_map(Pose2::new(x, y, 0.0), k as f64 * 0.1).unwrap();
        assert_eq!(cost_at(&lc, obstacle[0], obstacle[1]), LETHAL_OBSTACLE, "step {k}: the obstacle is missing");
    }
}

/// A layer the layered costmap has never heard of takes observations and clearing through the
/// `Layer` hooks alone (no downcast to a concrete type anywhere on the way).
#[test]
fn a_new_layer_takes_observations_and_clearing_through_the_layer_hooks() {
    use ferrobase::costmap::config::ObservationSourceConfig;
    use ferrobase::costmap::{Bounds, Costmap, GridGeometry, Layer, UpdateContext, Window};
    use ferrobase::geometry::Footprint;

    struct Counting {
        sources: Vec<ObservationSourceConfig>,
        points: usize,
        cleared: usize,
    }
    impl Layer for Counting {
        fn name(&self) -> &str {
            "counting"
        }
        fn update_bounds(&mut self, _: &UpdateContext<'_>, _: &mut Bounds) {}
        fn update_costs(&mut self, _: &UpdateContext<'_>, _: &mut Costmap, _: Window) {}
        fn observation_sources(&self) -> &[ObservationSourceConfig] {
            &self.sources
        }
        fn add_observation(&mut self, _: &str, _: f64, obs: Observation) -> Result<(), CostmapError> {
            self.points += obs.points.len();
            Ok(())
        }
        fn is_clearable(&self) -> bool {
            true
        }
        fn clear_area(&mut self, _: f64, _: f64, _: f64, _: bool) {
            self.cleared += 1;
        }
        fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
            self
        }
    }

    let geo = GridGeometry { size_x: 20, size_y: 20, resolution: 0.1, origin_x: 0.0, origin_y: 0.0 };
    let mut lc = LayeredCostmap::new(geo, false, false, Footprint::from_radius(0.2, 0.0).unwrap()).unwrap();
    lc.add_layer(Box::new(Counting { sources: vec![ObservationSourceConfig::new("bumper")], points: 0, cleared: 0 }));
    assert_eq!(lc.source_config("bumper").map(|s| s.name), Some("bumper".to_string()));
    let obs =
        Observation { origin: [0.0; 3], points: vec![[1.0, 1.0, 0.0]; 3], obstacle_range: 2.5, raytrace_range: 3.0 };
    lc.add_observation("bumper", 0.0, obs.clone()).unwrap();
    match lc.add_observation("laser", 0.0, obs) {
        Err(CostmapError::UnknownSource { name, known }) => {
            assert_eq!((name.as_str(), known), ("laser", vec!["bumper".to_string()]))
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(lc.clear_area(&["counting".into()], 1.0, 1.0, 0.5, false), 1);
    assert_eq!(lc.clear_area(&["other".into()], 1.0, 1.0, 0.5, false), 0);
    // It takes no map, so the costmap does not wait for one.
    assert!(lc.static_layers().is_empty() && lc.has_all_maps());
    let l = lc.layer_mut::<Counting>("counting").unwrap();
    assert_eq!((l.points, l.cleared), (3, 1));
}
