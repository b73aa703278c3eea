//! Navigation among people on the simulator: contacts told apart, the tracker on simulated scans,
//! and the executive waiting for a person in a doorway instead of recovering.

use ferrobase::costmap::config::PeopleLayerConfig;
use ferrobase::geometry::{Pose2, Twist2};
use ferrobase::sim::*;
use std::path::{Path, PathBuf};

/// The office world with `people` (YAML list items) instead of its own, next to a copy of the map.
fn office_with(dir: &Path, people: &str) -> World {
    for f in ["office.yaml", "office.pgm"] {
        std::fs::copy(Path::new("maps").join(f), dir.join(f)).unwrap();
    }
    let text = std::fs::read_to_string("maps/office.world.yaml").unwrap();
    let (a, b) = (text.find("people:\n").unwrap(), text.find("# Furniture:").unwrap());
    let edited = format!("{}people:\n{people}\n{}", &text[..a], &text[b..]);
    let p: PathBuf = dir.join("office.world.yaml");
    std::fs::write(&p, edited).unwrap();
    World::load(&p).unwrap()
}

fn people_stack(world: World, seed: u64, people: bool) -> NavSim {
    let mut cfg = stack_config(&world, &ferrobase::params::Value::Null).unwrap();
    if people {
        add_people_layers(&mut cfg, &PeopleLayerConfig::default());
    }
    NavSim::from_config(world, seed, &cfg).unwrap()
}

#[test]
fn a_blind_walker_into_a_stopped_robot_is_the_persons_contact_and_driving_into_one_is_the_robots() {
    let dir = tempfile::tempdir().unwrap();
    // Walks east along the corridor centre line through where the robot stands.
    let w = office_with(dir.path(), "  - {path: [[4.0, 11.5], [9.0, 11.5]], speed: 0.5, radius: 0.25}");
    let mut s = Simulator::new(w.clone(), 1).unwrap();
    s.teleport(Pose2::new(6.0, 11.5, 0.0));
    for _ in 0..200 {
        s.step(Twist2::ZERO, 0.05);
    }
    assert!(s.collisions() >= 1, "the walker reached the robot");
    assert_eq!(s.static_collisions(), 0);
    assert_eq!(s.moving_people_collisions(), 0, "a stopped robot did not cause it");
    // A person standing still (speed 0) and the robot driving into them.
    let w = office_with(dir.path(), "  - {path: [[6.0, 11.5], [7.0, 11.5]], speed: 0.0, radius: 0.25}");
    let mut s = Simulator::new(w, 1).unwrap();
    s.teleport(Pose2::new(4.5, 11.5, 0.0));
    for _ in 0..100 {
        s.step(Twist2::new(0.3, 0.0, 0.0), 0.05);
    }
    assert_eq!((s.collisions(), s.moving_people_collisions()), (1, 1));
}

#[test]
fn the_tracker_follows_the_corridor_walkers_on_simulated_scans() {
    let w = World::load(Path::new("maps/office.world.yaml")).unwrap();
    let mut ns = people_stack(w, 3, true);
    ns.sim.teleport(Pose2::new(8.0, 11.5, 0.0));
    let mut mota = ferrobase::perception::people::MotaAccumulator::default();
    for _ in 0..600 {
        ns.tick();
        if ns.last_frame().scan.is_some() {
            let l = ns.sim.world.laser.clone();
            let truth =
                visible_people(&ns.sim.truth, &ns.sim.people(), ns.sim.true_pose(), l.angle_min, l.angle_max, 6.0);
            let p = ns.last_frame().pose;
            let tracks: Vec<_> = ns
                .people
                .as_ref()
                .unwrap()
                .people()
                .iter()
                .filter(|t| (t.position.x - p.x).hypot(t.position.y - p.y) <= 6.0)
                .copied()
                .collect();
            mota.frame(&truth, &tracks, 0.5);
        }
    }
    assert!(mota.truth > 50, "people were in view: {}", mota.truth);
    assert!(mota.mota() > 0.8, "MOTA {} ({mota:?})", mota.mota());
    assert!(mota.rmse() < 0.1, "RMSE {}", mota.rmse());
}

/// Someone who walks into office 2's doorway (4 s) and stands there for 25 s.
const DOORWAY: &str = "  - {path: [[14.0, 10.6], [12.0, 10.0]], speed: 0.5, radius: 0.25, wait_s: 25.0}";

#[test]
fn the_executive_waits_for_a_person_in_a_doorway_instead_of_recovering() {
    let dir = tempfile::tempdir().unwrap();
    let goal = Pose2::new(12.0, 7.0, -1.57);
    let mut ns = people_stack(office_with(dir.path(), DOORWAY), 5, true);
    ns.sim.teleport(Pose2::new(10.0, 11.5, 0.0));
    let r = ns.run_goal(goal, None, 90.0);
    assert!(r.success, "{r:?}");
    assert_eq!(r.recoveries, 0, "{r:?}");
    assert!(ns.exec.people_wait_s > 5.0, "waited {} s", ns.exec.people_wait_s);
    // Today's stack, same world and seed: the blocked doorway sends it into recoveries.
    let mut today = people_stack(office_with(dir.path(), DOORWAY), 5, false);
    today.sim.teleport(Pose2::new(10.0, 11.5, 0.0));
    let r = today.run_goal(goal, None, 90.0);
    assert!(r.recoveries > 0 || !r.success, "{r:?}");
}

#[test]
fn a_walker_head_on_down_the_corridor_is_passed_without_contact() {
    // The walker keeps to the line the robot starts on; the robot must step aside. (It passes
    // 4-19 cm from them over these seeds, today's stack 3-4 cm: the controllers do not yet look
    // ahead in time.)
    let dir = tempfile::tempdir().unwrap();
    let walker = "  - {path: [[27.5, 11.0], [20.0, 11.0]], speed: 0.5, radius: 0.25}";
    for seed in 1..4 {
        let mut ns = people_stack(office_with(dir.path(), walker), seed, true);
        ns.sim.teleport(Pose2::new(20.5, 11.0, 0.0));
        let r = ns.run_goal(Pose2::new(27.0, 11.0, 0.0), None, 60.0);
        assert!(r.success && r.collisions == 0, "seed {seed}: {r:?}");
    }
}
