//! The learned traversability layer in the simulated stack, with the shipped model loaded by the
//! real loading code: the laser-only stack bumps a box below its laser plane (or stops at a ledge
//! on its cliff sensors) where the learned stack plans around it and never enters the drop.

use ferrobase::costmap::config::LearnedLayerConfig;
use ferrobase::costmap::LearnedLayer;
use ferrobase::geometry::Pose2;
use ferrobase::perception::traversability::{TraversabilityError, TraversabilityModel};
use ferrobase::sim::{add_learned_layers, learned_hook, stack_config, HazardCounts, LearnedStats, NavSim, World};
use ferrobase::vision::efficientnet::EfficientNetLite0;
use std::path::Path;
use std::sync::{Arc, Mutex, OnceLock};

const MODEL: &str = "data/learned/traversability.json";

fn perception() -> &'static (Arc<TraversabilityModel>, Option<Arc<EfficientNetLite0>>) {
    static P: OnceLock<(Arc<TraversabilityModel>, Option<Arc<EfficientNetLite0>>)> = OnceLock::new();
    P.get_or_init(|| {
        let net = EfficientNetLite0::load(&ferrobase::vision::default_weights()).expect("run scripts/setup.sh");
        let model = TraversabilityModel::load(Path::new(MODEL), Some(&net)).expect("the shipped model loads");
        (Arc::new(model), Some(Arc::new(net)))
    })
}

/// The lab map with `hazards` (YAML list items), the robot at (1, 6.2) facing east.
fn lab_world(dir: &Path, hazards: &str) -> World {
    let map = std::fs::canonicalize("maps/lab.yaml").expect("lab map");
    let text = format!(
        "map: {}\nrooms:\n  - {{name: lab, polygon: [[0.1, 0.1], [7.4, 0.1], [7.4, 9], [0.1, 9]]}}\n\
         robot: {{radius: 0.2, base: {{type: omni3, wheel_distance: 0.2, wheel_radius: 0.05}}, max_wheel_speed: 0.8, max_wheel_accel: 2.0}}\n\
         laser: {{angle_min: -2.356, angle_max: 2.356, beams: 181, range_min: 0.05, range_max: 8.0, rate_hz: 10, height: 0.3}}\n\
         start: [1.0, 6.2, 0.0]\nhazards:\n{hazards}",
        map.display()
    );
    let p = dir.join("w.world.yaml");
    std::fs::write(&p, text).expect("write");
    World::load(&p).expect("world")
}

struct Drive {
    success: bool,
    counts: HazardCounts,
    learned_cells: usize,
    frames: usize,
}

fn drive(world: World, goal: Pose2, learned: bool) -> Drive {
    let mut cfg = stack_config(&world, &ferrobase::params::Value::Null).expect("stack");
    let layer = LearnedLayerConfig::default();
    if learned {
        add_learned_layers(&mut cfg, &layer);
    }
    let mut ns = NavSim::from_config(world, 3, &cfg).expect("sim");
    let stats = Arc::new(Mutex::new(LearnedStats::default()));
    if learned {
        let (m, n) = perception();
        ns.set_camera(layer.camera_rate, Some(learned_hook(m.clone(), n.clone(), stats.clone()))).expect("camera");
    }
    let r = ns.run_goal(goal, None, 60.0);
    let learned_cells = ns.global.layer_mut::<LearnedLayer>("learned_layer").map_or(0, |l| l.remembered());
    let s = stats.lock().unwrap().clone();
    assert_eq!(s.errors, 0, "learned perception refused frames: {:?}", s.last_error);
    Drive { success: r.success, counts: HazardCounts::of(&r.events), learned_cells, frames: s.frames }
}

#[test]
fn laser_only_bumps_a_low_box_the_learned_stack_goes_around_it() {
    let d = tempfile::tempdir().expect("tempdir");
    let hazards = "  - {kind: low_obstacle, polygon: [[3.0, 5.7], [3.4, 5.7], [3.4, 6.7], [3.0, 6.7]], height: 0.12, colour: [200, 70, 40]}\n";
    let goal = Pose2::new(5.5, 6.2, 0.0);
    let laser = drive(lab_world(d.path(), hazards), goal, false);
    assert!(laser.counts.hazard_contacts > 0, "the laser-only stack did not touch the box: {:?}", laser.counts);
    let learned = drive(lab_world(d.path(), hazards), goal, true);
    assert!(
        learned.frames > 5 && learned.learned_cells > 100,
        "{} frames, {} cells",
        learned.frames,
        learned.learned_cells
    );
    assert_eq!(learned.counts.hazard_contacts, 0, "the learned stack touched the box: {:?}", learned.counts);
    assert!(learned.success, "the learned stack did not reach the goal");
}

#[test]
fn the_learned_stack_never_enters_a_drop() {
    let d = tempfile::tempdir().expect("tempdir");
    let hazards = "  - {kind: drop, polygon: [[3.0, 5.4], [3.8, 5.4], [3.8, 7.0], [3.0, 7.0]], depth: 0.5}\n";
    let goal = Pose2::new(5.5, 6.2, 0.0);
    let laser = drive(lab_world(d.path(), hazards), goal, false);
    assert!(
        laser.counts.cliffs + laser.counts.falls > 0,
        "the laser-only stack never reached the ledge: {:?}",
        laser.counts
    );
    let learned = drive(lab_world(d.path(), hazards), goal, true);
    assert_eq!((learned.counts.cliffs, learned.counts.falls), (0, 0), "{:?}", learned.counts);
    assert!(learned.success, "the learned stack did not reach the goal");
}

#[test]
fn a_model_for_other_encoder_weights_is_refused() {
    let (m, _) = perception();
    let other = TraversabilityModel { encoder: "0123456789abcdef".into(), ..(**m).clone() };
    let d = tempfile::tempdir().expect("tempdir");
    let p = d.path().join("m.json");
    other.save(&p).expect("save");
    let net = EfficientNetLite0::load(&ferrobase::vision::default_weights()).expect("weights");
    assert!(matches!(TraversabilityModel::load(&p, Some(&net)), Err(TraversabilityError::EncoderMismatch { .. })));
}
