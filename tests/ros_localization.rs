//! `ferrobase map_server` and `ferrobase amcl` against real ROS 1 peers: the rospy robot drives
//! (odometry, tf odom → base_link, laser) without publishing a map or map → odom; ferrobase's
//! map_server serves the room, ferrobase's amcl localises, and a rospy tf2 listener looks up
//! map → base_link through amcl's transform while the robot moves. Also `static_map`,
//! `map_metadata`, `change_map`, `global_localization`, `initialpose`, dynamic_reconfigure and
//! `ferrobase map save`; and a session recorded with `rosbag record`, replayed with
//! `rosbag play --clock` into amcl and move_base on simulated time.

mod ros_common;

use ros_common::{run_tool_merged, spawn_silent, true_pose, wait_for_topic, Proc, Roscore};
use std::process::Command;
use std::time::{Duration, Instant};

/// Starts the rospy robot without map or map → odom; returns it, its pose file and the map
/// YAML it wrote (waited for).
fn start_robot(core: &Roscore, dir: &std::path::Path) -> (Proc, std::path::PathBuf, std::path::PathBuf) {
    start_robot_with(core, dir, &[])
}

/// [`start_robot`] with more arguments for the robot (e.g. `--clock-rate 3`).
fn start_robot_with(
    core: &Roscore,
    dir: &std::path::Path,
    extra: &[&str],
) -> (Proc, std::path::PathBuf, std::path::PathBuf) {
    let (pose_file, map_base) = (dir.join("pose"), dir.join("room"));
    let mut robot = Command::new("/usr/bin/python3");
    robot
        .args(["tests/ros/fake_robot.py", "--no-map", "--write-map"])
        .arg(&map_base)
        .arg("--pose-file")
        .arg(&pose_file)
        .args(extra);
    let proc = spawn_silent(core, robot);
    let yaml = map_base.with_extension("yaml");
    let t = Instant::now();
    while !yaml.is_file() && t.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(100));
    }
    (proc, pose_file, yaml)
}

/// map → base_link through tf2 (rospy), as any ROS node would see it.
const LOOKUP: &str = r#"
import rospy, tf2_ros, math, sys
rospy.init_node("tf_probe")
b = tf2_ros.Buffer(); l = tf2_ros.TransformListener(b)
t = b.lookup_transform("map", "base_link", rospy.Time(0), rospy.Duration(10.0))
q = t.transform.rotation
print("%f %f %f" % (t.transform.translation.x, t.transform.translation.y, math.atan2(2*(q.w*q.z), 1-2*q.z*q.z)))
"#;

const DR_AMCL: &str = r#"
import json, rospy
import dynamic_reconfigure.client as drc
rospy.init_node("amcl_reconfigure")
c = drc.Client("/amcl", timeout=30)
out = {"described": len(c.get_parameter_descriptions())}
out["beams"] = c.update_configuration({"laser_max_beams": 1000})["laser_max_beams"]
try:
    c.update_configuration({"min_particles": 900, "max_particles": 500})
    out["particles"] = "accepted"
except Exception as e:
    out["particles"] = str(e.__context__ or e)
out["update_min_d"] = c.update_configuration({"update_min_d": 0.1})["update_min_d"]
print(json.dumps(out))
"#;

fn lookup(core: &Roscore) -> (f64, f64, f64) {
    let out = core.python(LOOKUP);
    let s = String::from_utf8_lossy(&out.stdout);
    let v: Vec<f64> = s.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    assert_eq!(v.len(), 3, "tf lookup failed: {s}{}", String::from_utf8_lossy(&out.stderr));
    (v[0], v[1], v[2])
}

/// Polls amcl's `map → base_link` against the true pose until they agree within `tol` m (and
/// `tol_yaw` rad) or 15 s have passed; returns the last estimate and the truth it was compared
/// with (the caller asserts on them).
fn settled(core: &Roscore, pose_file: &std::path::Path, tol: f64, tol_yaw: f64) -> ((f64, f64, f64), (f64, f64, f64)) {
    let deadline = Instant::now() + Duration::from_secs(15);
    loop {
        let est = lookup(core);
        let truth = true_pose(pose_file).expect("robot pose");
        let dyaw = ((est.2 - truth.2 + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI)
            .abs();
        if ((est.0 - truth.0).hypot(est.1 - truth.1) < tol && dyaw < tol_yaw) || Instant::now() > deadline {
            return (est, truth);
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

#[test]
fn amcl_localises_the_rospy_robot_on_ferrobase_map_server() {
    let core = Roscore::start();
    let dir = tempfile::tempdir().unwrap();
    let (_robot, pose_file, yaml) = start_robot(&core, dir.path());
    let mut ms = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
    ms.arg("map_server").arg(&yaml);
    let _map_server = spawn_silent(&core, ms);
    // amcl's parameters, loaded the usual way; the initial guess is 0.25 m and 0.1 rad off.
    let (ok, out) = run_tool_merged(&core, "rosparam", &["set", "/amcl", "{odom_model_type: omni-corrected, initial_pose_x: 2.2, initial_pose_y: 3.85, initial_pose_a: 0.1, update_min_d: 0.05, update_min_a: 0.05, min_particles: 300, max_particles: 2000}"]);
    assert!(ok, "{out}");
    let _amcl = spawn_silent(&core, {
        let mut c = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
        c.arg("amcl");
        c
    });

    // map_server's interfaces.
    let (ok, out) = run_tool_merged(&core, "rostopic", &["echo", "-n1", "/map_metadata"]);
    assert!(ok && out.contains("width: 200") && out.contains("height: 160"), "{out}");
    let (ok, out) = run_tool_merged(&core, "rosservice", &["call", "/static_map"]);
    assert!(ok && out.contains("resolution: 0.05"), "static_map: {}", &out[..out.len().min(400)]);

    // Drive: forward, sideways, turning; amcl's map → odom makes map → base_link follow the truth.
    let mut drive = Command::new("rostopic");
    drive.args([
        "pub",
        "-r",
        "10",
        "/cmd_vel",
        "geometry_msgs/Twist",
        "{linear: {x: 0.25, y: 0.1}, angular: {z: 0.2}}",
    ]);
    let driver = spawn_silent(&core, drive);
    std::thread::sleep(Duration::from_secs(8));
    drop(driver);
    let ((x, y, yaw), (tx, ty, tyaw)) = settled(&core, &pose_file, 0.15, 0.15);
    let err = (x - tx).hypot(y - ty);
    let dyaw =
        ((yaw - tyaw + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI).abs();
    assert!(err < 0.15 && dyaw < 0.15, "amcl says ({x:.3}, {y:.3}, {yaw:.3}), truth ({tx:.3}, {ty:.3}, {tyaw:.3})");
    let (ok, out) = run_tool_merged(&core, "rostopic", &["echo", "-n1", "/amcl_pose"]);
    assert!(ok && out.contains("frame_id: \"map\"") && out.contains("covariance"), "{out}");
    // save_pose_rate: the estimate is written back as the node's initial pose parameters.
    let (ok, out) = run_tool_merged(&core, "rosparam", &["get", "/amcl/initial_pose_x"]);
    let saved: f64 = out.trim().parse().unwrap_or(f64::NAN);
    assert!(ok && (saved - tx).abs() < 0.3, "saved initial_pose_x {out} vs truth {tx}");

    // Services.
    let (ok, out) = run_tool_merged(&core, "rosservice", &["call", "/global_localization"]);
    assert!(ok, "global_localization: {out}");
    let (ok, out) = run_tool_merged(&core, "rosservice", &["call", "/request_nomotion_update"]);
    assert!(ok, "request_nomotion_update: {out}");
    // initialpose puts the filter back on the robot.
    let (tx, ty, tyaw) = true_pose(&pose_file).unwrap();
    let ip = format!(
        "{{header: {{frame_id: map}}, pose: {{pose: {{position: {{x: {tx}, y: {ty}}}, orientation: {{z: {}, w: {}}}}}, covariance: [0.01,0,0,0,0,0, 0,0.01,0,0,0,0, 0,0,0,0,0,0, 0,0,0,0,0,0, 0,0,0,0,0,0, 0,0,0,0,0,0.01]}}}}",
        (tyaw / 2.0).sin(),
        (tyaw / 2.0).cos()
    );
    let (ok, out) = run_tool_merged(
        &core,
        "rostopic",
        &["pub", "-1", "/initialpose", "geometry_msgs/PoseWithCovarianceStamped", &ip],
    );
    assert!(ok, "{out}");
    let (ok, out) = run_tool_merged(&core, "rosservice", &["call", "/request_nomotion_update"]);
    assert!(ok, "{out}");
    let ((x, y, _), _) = settled(&core, &pose_file, 0.15, std::f64::consts::PI);
    assert!((x - tx).hypot(y - ty) < 0.15, "after initialpose: ({x:.3}, {y:.3}) vs ({tx:.3}, {ty:.3})");

    // dynamic_reconfigure (AMCL.cfg) with Debian's client: every parameter described, a value
    // clamped to the .cfg's maximum, min_particles > max_particles refused with the reason; the
    // filter made again around its estimate keeps tracking the robot.
    let out = core.python(DR_AMCL);
    let line = String::from_utf8_lossy(&out.stdout).lines().last().unwrap_or_default().to_string();
    let r: serde_json::Value =
        serde_json::from_str(&line).unwrap_or_else(|e| panic!("{e}: {line}\n{}", String::from_utf8_lossy(&out.stderr)));
    assert_eq!(r["described"], 41, "{r}");
    assert_eq!(r["beams"], 250, "{r}");
    assert!(r["particles"].as_str().unwrap_or("").contains("min_particles 900 > max_particles 500"), "{r}");
    assert_eq!(r["update_min_d"], 0.1, "{r}");
    let driver = spawn_silent(&core, {
        let mut d = Command::new("rostopic");
        d.args(["pub", "-r", "10", "/cmd_vel", "geometry_msgs/Twist", "{linear: {x: -0.2}, angular: {z: -0.2}}"]);
        d
    });
    std::thread::sleep(Duration::from_secs(4));
    drop(driver);
    let ((x, y, _), (tx, ty, _)) = settled(&core, &pose_file, 0.2, std::f64::consts::PI);
    assert!((x - tx).hypot(y - ty) < 0.2, "after reconfiguring: ({x:.3}, {y:.3}) vs ({tx:.3}, {ty:.3})");

    // change_map: a missing file is refused with map_server's code; the same map loads.
    let (ok, out) = run_tool_merged(&core, "rosservice", &["call", "/change_map", "/no/such/map.yaml"]);
    assert!(ok && out.contains("result: 1"), "{out}");
    let (ok, out) = run_tool_merged(&core, "rosservice", &["call", "/change_map", yaml.to_str().unwrap()]);
    assert!(ok && out.contains("result: 0"), "{}", &out[out.len().saturating_sub(300)..]);

    // map save: map_saver's files from the live topic.
    let saved = dir.path().join("saved");
    let (ok, out) =
        run_tool_merged(&core, env!("CARGO_BIN_EXE_ferrobase"), &["map", "save", "-f", saved.to_str().unwrap()]);
    assert!(ok, "map save: {out}");
    let y = std::fs::read_to_string(saved.with_extension("yaml")).unwrap();
    assert!(y.contains("resolution: 0.05"), "{y}");
    let pgm = std::fs::read(saved.with_extension("pgm")).unwrap();
    assert!(pgm.starts_with(b"P5") && pgm.len() > 200 * 160, "pgm of {} bytes", pgm.len());
}

#[test]
fn roslaunch_brings_up_the_whole_stack_from_ferrobase() {
    let core = Roscore::start();
    let dir = tempfile::tempdir().unwrap();
    let (_robot, _pose_file, yaml) = start_robot(&core, dir.path());
    let mut launch = Command::new("roslaunch");
    launch
        .args(["ferrobase", "ferrobase_navigation.launch", "initial_pose_x:=2.0", "initial_pose_y:=4.0"])
        .arg(format!("map:={}", yaml.display()))
        .env("ROS_PACKAGE_PATH", env!("CARGO_MANIFEST_DIR"));
    let _launch = spawn_silent(&core, launch);
    let t = Instant::now();
    let mut nodes = String::new();
    while t.elapsed() < Duration::from_secs(40) {
        nodes = run_tool_merged(&core, "rosnode", &["list"]).1;
        if ["/map_server", "/amcl", "/move_base"].iter().all(|n| nodes.contains(n)) {
            break;
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    assert!(["/map_server", "/amcl", "/move_base"].iter().all(|n| nodes.contains(n)), "{nodes}");
    // amcl's map → odom closes the tree: map → base_link resolves at the robot.
    let (x, y, _) = lookup(&core);
    assert!((x - 2.0).hypot(y - 4.0) < 0.2, "map → base_link at ({x}, {y})");
    let (ok, out) = run_tool_merged(&core, "rostopic", &["echo", "-n1", "/move_base/status"]);
    assert!(ok && out.contains("status_list"), "{out}");
}

/// launch/gazebo_navigation.launch: the stack on simulated time, with a robot publishing /clock
/// at 3× real time as a simulator does; a real actionlib client's goal is reached.
#[test]
fn roslaunch_brings_up_the_stack_on_simulated_time() {
    let core = Roscore::start();
    core.run_ok("rosparam", &["set", "/use_sim_time", "true"]);
    let dir = tempfile::tempdir().unwrap();
    let (_robot, pose_file, yaml) = start_robot_with(&core, dir.path(), &["--clock-rate", "3", "--beams", "91"]);
    let mut launch = Command::new("roslaunch");
    launch
        .args(["ferrobase", "gazebo_navigation.launch", "initial_pose_x:=2.0", "initial_pose_y:=4.0"])
        .arg(format!("map:={}", yaml.display()))
        .env("ROS_PACKAGE_PATH", env!("CARGO_MANIFEST_DIR"));
    let _launch = spawn_silent(&core, launch);
    let (ok, out) =
        run_tool_merged(&core, "/usr/bin/python3", &["tests/ros/nav_client.py", "reach", "8.0", "4.0", "240"]);
    let line = out.lines().rev().find(|l| l.starts_with('{')).unwrap_or_default().to_string();
    let r: serde_json::Value = serde_json::from_str(&line).unwrap_or_else(|e| panic!("{e}: {out}"));
    assert!(ok && r["state"] == 3, "{r}");
    let (x, y, _) = true_pose(&pose_file).unwrap();
    assert!((x - 8.0).hypot(y - 4.0) < 0.4, "robot at ({x}, {y}), goal (8, 4)");
    let (ok, out) = run_tool_merged(&core, "rosparam", &["get", "/use_sim_time"]);
    assert!(ok && out.trim() == "true", "{out}");
}

/// Listens during a bag replay; on "report" prints {amcl: [[stamp, x, y]…], costmaps: [stamp…]}.
const REPLAY_LISTENER: &str = r#"
import json, sys, threading, rospy
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid
rospy.init_node("replay_listener")
lock = threading.Lock()
got = {"amcl": [], "costmaps": []}
def on_pose(m):
    with lock:
        got["amcl"].append([m.header.stamp.to_sec(), m.pose.pose.position.x, m.pose.pose.position.y])
def on_costmap(m):
    with lock:
        got["costmaps"].append(m.header.stamp.to_sec())
rospy.Subscriber("/amcl_pose", PoseWithCovarianceStamped, on_pose)
rospy.Subscriber("/move_base/local_costmap/costmap", OccupancyGrid, on_costmap)
print("ready", flush=True)
for line in sys.stdin:
    if line.strip() == "report":
        with lock:
            print(json.dumps(got), flush=True)
            got = {"amcl": [], "costmaps": []}
"#;

/// rosbag: a run of the rospy robot with ferrobase's map_server and amcl recorded by real
/// `rosbag record` (scan, odometry, tf, and amcl's pose), then replayed with `rosbag play --clock`
/// into a fresh ferrobase amcl and move_base on simulated time: amcl localises from the bag alone
/// (its poses stamped on the bag's clock, ending where the robot was), move_base keeps its local
/// costmap on that clock; played again (time jumps back), neither node is wedged.
#[test]
fn a_recorded_robot_session_replays_into_amcl_and_move_base_on_simulated_time() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("robot.bag");
    let (truth, yaml) = {
        let core = Roscore::start();
        let (_robot, pose_file, yaml) = start_robot(&core, dir.path());
        let _ms = spawn_silent(&core, {
            let mut c = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
            c.arg("map_server").arg(&yaml);
            c
        });
        let (ok, out) = run_tool_merged(&core, "rosparam", &["set", "/amcl", "{odom_model_type: omni-corrected, initial_pose_x: 2.0, initial_pose_y: 4.0, initial_pose_a: 0.0, tf_broadcast: false}"]);
        assert!(ok, "{out}");
        let _amcl = spawn_silent(&core, {
            let mut c = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
            c.arg("amcl");
            c
        });
        let mut rec = Command::new("rosbag");
        rec.args(["record", "-O"]).arg(&bag).args(["/scan", "/odom", "/tf", "/tf_static", "/amcl_pose"]);
        let recorder = spawn_silent(&core, rec);
        wait_for_topic(&core, "/amcl_pose", &["/amcl", "/record_"], Duration::from_secs(20));
        wait_for_topic(&core, "/scan", &["/amcl", "/record_"], Duration::from_secs(20));
        let driver = spawn_silent(&core, {
            let mut d = Command::new("rostopic");
            d.args([
                "pub",
                "-r",
                "10",
                "/cmd_vel",
                "geometry_msgs/Twist",
                "{linear: {x: 0.3, y: 0.05}, angular: {z: 0.15}}",
            ]);
            d
        });
        std::thread::sleep(Duration::from_secs(6));
        drop(driver);
        std::thread::sleep(Duration::from_secs(2));
        // rosbag record closes the bag on SIGINT.
        let _ = Command::new("kill").args(["-INT", &recorder.0.id().to_string()]).status();
        let t = Instant::now();
        while bag.with_extension("bag.active").exists() || !bag.exists() {
            assert!(t.elapsed() < Duration::from_secs(20), "rosbag record did not close {}", bag.display());
            std::thread::sleep(Duration::from_millis(100));
        }
        drop(recorder);
        let (ok, info) = run_tool_merged(&core, "rosbag", &["info", bag.to_str().unwrap()]);
        assert!(ok && info.contains("/scan") && info.contains("/amcl_pose"), "rosbag info: {info}");
        (true_pose(&pose_file).expect("robot pose"), yaml)
    };

    let core = Roscore::start();
    core.run_ok("rosparam", &["set", "/use_sim_time", "true"]);
    core.load_move_base_params();
    let (ok, out) = run_tool_merged(&core, "rosparam", &["set", "/amcl", "{odom_model_type: omni-corrected, initial_pose_x: 2.0, initial_pose_y: 4.0, initial_pose_a: 0.0, update_min_d: 0.05, update_min_a: 0.05}"]);
    assert!(ok, "{out}");
    let _ms = spawn_silent(&core, {
        let mut c = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
        c.arg("map_server").arg(&yaml);
        c
    });
    let amcl = ros_common::Peer::spawn(&core, env!("CARGO_BIN_EXE_ferrobase"), &["amcl"], "ferrobase amcl");
    let mb = ros_common::Peer::spawn(&core, env!("CARGO_BIN_EXE_ferrobase"), &["move_base"], "ferrobase move_base");
    let mut listener = ros_common::Peer::python(&core, REPLAY_LISTENER, &[], "replay listener");
    listener.line("ready", Duration::from_secs(30));
    // Both nodes listen before the bag plays (amcl takes odometry from tf).
    for (topic, nodes) in [
        ("/clock", &["/amcl", "/move_base"][..]),
        ("/scan", &["/amcl", "/move_base"]),
        ("/tf", &["/amcl", "/move_base"]),
        ("/odom", &["/move_base"]),
    ] {
        wait_for_topic(&core, topic, nodes, Duration::from_secs(20));
    }
    let play = |core: &Roscore| {
        let (ok, out) = run_tool_merged(
            core,
            "rosbag",
            &["play", "--clock", "-q", bag.to_str().unwrap(), "--topics", "/scan", "/odom", "/tf", "/tf_static"],
        );
        assert!(ok, "rosbag play: {out}");
    };
    let replay_start = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_secs_f64();
    let check = |listener: &mut ros_common::Peer, what: &str| {
        std::thread::sleep(Duration::from_secs(2));
        listener.tell("report");
        let r: serde_json::Value = serde_json::from_str(&listener.line("{", Duration::from_secs(30))).unwrap();
        let ctx = || format!("{what}: {r}\namcl stderr:\n{}\nmove_base stderr:\n{}", amcl.stderr(), mb.stderr());
        let poses = r["amcl"].as_array().unwrap_or_else(|| panic!("{}", ctx()));
        assert!(poses.len() > 5, "amcl published {} poses: {}", poses.len(), ctx());
        let last = poses.last().unwrap();
        let (stamp, x, y) = (last[0].as_f64().unwrap(), last[1].as_f64().unwrap(), last[2].as_f64().unwrap());
        // Stamped on the bag's clock (a recording made moments ago, not this replay's wall time).
        assert!(poses.iter().all(|p| p[0].as_f64().unwrap() <= stamp + 1e-6), "{}", ctx());
        assert!(
            stamp < replay_start,
            "amcl's pose is stamped {stamp}, after the replay began ({replay_start}): {}",
            ctx()
        );
        assert!((x - truth.0).hypot(y - truth.1) < 0.25, "amcl ended at ({x:.3}, {y:.3}), truth {truth:?}: {}", ctx());
        let costmaps = r["costmaps"].as_array().unwrap();
        assert!(!costmaps.is_empty(), "move_base published no local costmap: {}", ctx());
        stamp
    };
    play(&core);
    let first = check(&mut listener, "first replay");
    // Played again: time jumps back to the bag's start; both nodes follow it.
    play(&core);
    let second = check(&mut listener, "second replay");
    assert!((second - first).abs() < 2.0, "the second replay ended at {second}, the first at {first}");
    assert!(amcl.stderr().contains("time jumped back"), "amcl:\n{}", amcl.stderr());
}
