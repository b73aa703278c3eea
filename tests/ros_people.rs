//! People tracking on the ROS 1 bridge against real rospy peers (`tests/ros/walker.py`: a
//! standing robot's tf and laser, a person's two legs walking past): `ferrobase people_tracker`
//! publishes a track near the true position heading the way the person walks, goes on after
//! scans of NaN ranges, a NaN angle step and an unknown frame, and with the map drops two posts that
//! are on it (without it they are a person); move_base with a people layer in its
//! local costmap publishes cost around the person, whether its laser sees them or another source
//! gives them as a PoseArray.
#![cfg(feature = "ros1")]

mod ros_common;

use ros_common::{json, run_tool, spawn_with_stderr, stderr_of, Roscore};
use std::process::Command;

fn walker(core: &Roscore, mode: &str) -> serde_json::Value {
    let (ok, out, err) = run_tool(core, "/usr/bin/python3", &["tests/ros/walker.py", mode]);
    assert!(ok, "walker.py {mode} failed: {err}");
    json(out.lines().last().unwrap_or_else(|| panic!("walker.py {mode} printed nothing: {err}")))
}

/// The people_tracker node against `walker.py tracker` with two leg-sized posts standing in view;
/// `map`: the node uses the map (which has the posts) and the walker publishes it.
fn tracker_with_walker(map: bool) -> (serde_json::Value, String) {
    let core = Roscore::start();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
    cmd.args(["people_tracker", if map { "_use_map:=true" } else { "_use_map:=false" }, "_max_range_m:=6.0"]);
    let mut node = spawn_with_stderr(&core, cmd, "ferrobase people_tracker");
    let args: &[&str] = if map { &["tracker", "--posts", "--map"] } else { &["tracker", "--posts"] };
    let mut a = vec!["tests/ros/walker.py"];
    a.extend_from_slice(args);
    let (ok, out, err) = run_tool(&core, "/usr/bin/python3", &a);
    assert!(ok, "walker.py {args:?} failed: {err}");
    let r = json(out.lines().last().unwrap_or_else(|| panic!("walker.py {args:?} printed nothing: {err}")));
    let alive = node.0.try_wait().unwrap().is_none();
    let log = stderr_of(&mut node);
    eprintln!("walker: {r}");
    assert!(alive, "the node exited:\n{log}");
    let status = node.0.try_wait().unwrap();
    assert!(status.is_some_and(|s| s.success()), "SIGINT: {status:?}\n{log}");
    let best = &r["best"];
    assert!(best.is_object(), "no track while the person walked: {r}\n{log}");
    assert_eq!(best["frame"], "odom", "{r}");
    let (err, yaw) = (best["error"].as_f64().unwrap(), best["yaw"].as_f64().unwrap());
    assert!(err < 0.05, "the best track was {err:.3} m from the person: {r}\n{log}");
    let median = r["median_error"].as_f64().unwrap();
    assert!(median < 0.15, "the track was {median:.3} m from the person (median): {r}\n{log}");
    assert!(r["tracked"].as_u64().unwrap() >= 30, "a track in too few of the 50 scans: {r}\n{log}");
    assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 0.5, "heading {yaw:.2} rad, the person walks along +y: {r}");
    // The bad scans were reported and skipped, and the node tracks on after them.
    assert!(log.contains("scan skipped"), "{log}");
    assert!(log.contains("angle_increment") || log.contains("nowhere"), "{log}");
    assert!(r["after_bad"].as_u64().unwrap() >= 10, "too few PoseArrays after the bad scans: {r}\n{log}");
    assert!(r["tracks_after_bad"].as_u64().unwrap() >= 5, "the person was not tracked again: {r}\n{log}");
    (r, log)
}

#[test]
fn the_people_tracker_node_follows_a_walking_person_and_survives_bad_scans() {
    let (r, log) = tracker_with_walker(false);
    // Without the map the posts are a person too (the control for the test below).
    assert!(r["near_posts"].as_u64().unwrap() > 10, "the posts were not taken for a person: {r}\n{log}");
}

#[test]
fn with_the_map_the_people_tracker_node_drops_returns_on_it() {
    let (r, log) = tracker_with_walker(true);
    assert!(log.contains("map 200x200 in map"), "{log}");
    assert_eq!(r["near_posts"], 0, "the posts on the map were taken for a person: {r}\n{log}");
}

const PEOPLE_PARAMS: &str = "global_costmap:
  global_frame: odom
  robot_base_frame: base_link
  rolling_window: true
  width: 6.0
  height: 6.0
  robot_radius: 0.2
  plugins:
    - {name: obstacle_layer, type: 'costmap_2d::ObstacleLayer'}
  obstacle_layer:
    observation_sources: laser
    laser: {data_type: LaserScan, topic: scan, marking: true, clearing: true}
local_costmap:
  global_frame: odom
  robot_base_frame: base_link
  rolling_window: true
  width: 6.0
  height: 6.0
  update_frequency: 10.0
  publish_frequency: 5.0
  always_send_full_costmap: true
  robot_radius: 0.2
  plugins:
    - {name: obstacle_layer, type: 'costmap_2d::ObstacleLayer'}
    - {name: people_layer, type: 'social_navigation_layers::ProxemicLayer'}
  obstacle_layer:
    observation_sources: laser
    laser: {data_type: LaserScan, topic: scan, marking: true, clearing: true}
";

/// move_base with [`PEOPLE_PARAMS`] plus `extra` (its `people_tracker` settings) against `walker.py mode`: the walker's
/// report and move_base's stderr.
fn move_base_with_walker(mode: &str, extra: &str) -> (serde_json::Value, String) {
    let core = Roscore::start();
    let dir = tempfile::tempdir().unwrap();
    let params = dir.path().join("people.yaml");
    std::fs::write(&params, format!("{PEOPLE_PARAMS}{extra}")).unwrap();
    let (ok, _, err) = run_tool(&core, "rosparam", &["load", params.to_str().unwrap(), "/move_base"]);
    assert!(ok, "rosparam load: {err}");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
    cmd.arg("move_base");
    let mut mb = spawn_with_stderr(&core, cmd, "ferrobase move_base");
    let r = walker(&core, mode);
    let log = stderr_of(&mut mb);
    eprintln!("walker {mode}: {r}");
    assert_eq!(r["costmap"], true, "no local costmap: {r}\n{log}");
    assert!(log.contains("tracking people on the laser scans"), "{log}");
    // No inflation layer: only the people layer puts cost 0.35–0.7 m from the person's centre
    // (the legs are within 0.3 m), and nothing far from the person.
    let share = r["ring_share"].as_f64().unwrap();
    assert!(share > 0.5, "{:.0} % of the cells around the person have a cost: {r}\n{log}", 100.0 * share);
    assert_eq!(r["far_max"], 0, "cost far from the person: {r}");
    (r, log)
}

#[test]
fn move_base_tracks_people_into_its_people_layer() {
    move_base_with_walker("costmap", "people_tracker: {max_range_m: 6.0}\n");
}

/// A person the laser does not see, given by another source as a PoseArray, is tracked the same
/// way.
#[test]
fn move_base_fuses_people_from_an_external_topic() {
    let (_, log) =
        move_base_with_walker("external", "people_tracker: {max_range_m: 6.0, external_topic: /people_external}\n");
    assert!(log.contains("people from /people_external fused"), "{log}");
}
