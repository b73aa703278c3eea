//! `ferrobase move_base` against real ROS 1 peers from Debian: a rosmaster, `rosparam load` of the
//! stock parameter files, a rospy robot (map, tf, odometry, laser; it drives on /cmd_vel), a real
//! `actionlib.SimpleActionClient` (goal with feedback, preemption, cancel), `rosservice call` of
//! `~make_plan` and `~clear_costmaps`, `rostopic echo` of the costmap and plan, `rosnode info`.

mod ros_common;

use ros_common::{Proc, Roscore};
use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn spawn(core: &Roscore, mut cmd: Command, what: &'static str) -> Proc {
    core.ros_env(&mut cmd);
    cmd.stdout(Stdio::null()).stderr(Stdio::piped());
    Proc(cmd.spawn().unwrap_or_else(|e| panic!("starting {what}: {e}")))
}

fn run(core: &Roscore, program: &str, args: &[&str]) -> (bool, String, String) {
    let mut cmd = Command::new(program);
    cmd.args(args);
    core.ros_env(&mut cmd);
    let out = cmd.output().unwrap_or_else(|e| panic!("{program}: {e}"));
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn client(core: &Roscore, args: &[&str]) -> serde_json::Value {
    let mut a = vec!["tests/ros/nav_client.py"];
    a.extend_from_slice(args);
    let (ok, out, err) = run(core, "/usr/bin/python3", &a);
    assert!(ok, "nav_client {args:?} failed: {err}");
    let line = out.lines().last().unwrap_or_else(|| panic!("nav_client {args:?} printed nothing: {err}"));
    serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"))
}

fn robot_pose(path: &std::path::Path) -> (f64, f64) {
    let s = std::fs::read_to_string(path).unwrap_or_default();
    let v: Vec<f64> = s.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    (v.first().copied().unwrap_or(f64::NAN), v.get(1).copied().unwrap_or(f64::NAN))
}

fn stderr_of(p: &mut Proc) -> String {
    let _ = Command::new("kill").args(["-INT", &p.0.id().to_string()]).status();
    std::thread::sleep(Duration::from_millis(500));
    let mut s = String::new();
    if let Some(e) = p.0.stderr.as_mut() {
        let _ = e.read_to_string(&mut s);
    }
    s
}

#[test]
fn move_base_drives_the_rospy_robot_through_the_action_interface() {
    let core = Roscore::start();
    for (file, ns) in [
        ("launch/params/costmap_common_params.yaml", "/move_base/global_costmap"),
        ("launch/params/costmap_common_params.yaml", "/move_base/local_costmap"),
        ("launch/params/global_costmap_params.yaml", "/move_base"),
        ("launch/params/local_costmap_params.yaml", "/move_base"),
        ("launch/params/move_base_params.yaml", "/move_base"),
        ("launch/params/dwa_local_planner_params.yaml", "/move_base"),
    ] {
        let (ok, _, err) = run(&core, "rosparam", &["load", file, ns]);
        assert!(ok, "rosparam load {file}: {err}");
    }
    let dir = tempfile::tempdir().unwrap();
    let pose_file = dir.path().join("pose");
    let mut robot_cmd = Command::new("/usr/bin/python3");
    robot_cmd.args(["tests/ros/fake_robot.py", "--pose-file"]).arg(&pose_file);
    let _robot = spawn(&core, robot_cmd, "fake_robot.py");
    let mut mb_cmd = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
    mb_cmd.arg("move_base");
    let mut mb = spawn(&core, mb_cmd, "ferrobase move_base");

    // Reach a goal on the far side of the box: feedback arrives, the result is SUCCEEDED (3).
    let r = client(&core, &["reach", "8.0", "4.0", "90"]);
    if r["state"] != 3 {
        panic!("reach: {r}\nmove_base stderr:\n{}", stderr_of(&mut mb));
    }
    assert!(r["feedback"].as_u64().unwrap() > 5, "{r}");
    let (x, y) = robot_pose(&pose_file);
    assert!((x - 8.0).hypot(y - 4.0) < 0.4, "robot at ({x}, {y}), goal (8, 4)");

    // The node is a full ROS citizen.
    let (ok, out, err) = run(&core, "rosnode", &["info", "/move_base"]);
    assert!(ok && out.contains("/cmd_vel") && out.contains("/scan"), "rosnode info: {out}{err}");
    let (ok, out, _) = run(&core, "rostopic", &["echo", "-n1", "--noarr", "/move_base/global_costmap/costmap"]);
    assert!(ok && out.contains("frame_id: \"map\"") && out.contains("resolution"), "costmap echo: {out}");
    let (ok, out, err) = run(
        &core,
        "rosservice",
        &["call", "/move_base/make_plan", "{start: {header: {frame_id: map}, pose: {position: {x: 8.0, y: 4.0}, orientation: {w: 1.0}}}, goal: {header: {frame_id: map}, pose: {position: {x: 2.0, y: 6.5}, orientation: {w: 1.0}}}, tolerance: 0.0}"],
    );
    assert!(ok && out.matches("position").count() > 10, "make_plan: {out}{err}");
    let (ok, _, err) = run(&core, "rosservice", &["call", "/move_base/clear_costmaps"]);
    assert!(ok, "clear_costmaps: {err}");

    // A second goal preempts the first (PREEMPTED 2), then succeeds.
    let r = client(&core, &["preempt", "90"]);
    assert_eq!(r["state"], 3, "preempt: {r}");
    assert!(r["results"].as_array().unwrap().iter().any(|s| s == 2), "first goal not preempted: {r}");

    // Cancel stops the robot: PREEMPTED, and it stays put.
    let r = client(&core, &["cancel"]);
    assert_eq!(r["state"], 2, "cancel: {r}");
    assert!(r["max_cmd_before"].as_f64().unwrap() > 0.05, "the robot was not moving before the cancel: {r}");
    assert_eq!(r["last_cmd"].as_f64(), Some(0.0), "the last command after cancel is not zero: {r}");
    let before = robot_pose(&pose_file);
    std::thread::sleep(Duration::from_secs(2));
    let after = robot_pose(&pose_file);
    assert!(
        (before.0 - after.0).hypot(before.1 - after.1) < 0.05,
        "robot kept moving after cancel: {before:?} → {after:?}"
    );
}

#[test]
fn roslaunch_starts_the_shipped_launch_files() {
    let core = Roscore::start();
    let mut cmd = Command::new("roslaunch");
    cmd.args(["ferrobase", "fake_robot_demo.launch"]).env("ROS_PACKAGE_PATH", env!("CARGO_MANIFEST_DIR"));
    // roslaunch finds `type="ferrobase"` under the package directory: the binary this test run built.
    assert!(std::path::Path::new(env!("CARGO_BIN_EXE_ferrobase")).starts_with(env!("CARGO_MANIFEST_DIR")));
    let mut launch = spawn(&core, cmd, "roslaunch");
    let t = Instant::now();
    let mut nodes = String::new();
    while t.elapsed() < Duration::from_secs(40) {
        let (_, out, _) = run(&core, "rosnode", &["list"]);
        nodes = out;
        if nodes.contains("/move_base") && nodes.contains("/fake_robot") {
            break;
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    if !(nodes.contains("/move_base") && nodes.contains("/fake_robot")) {
        panic!("nodes: {nodes}\nroslaunch stderr:\n{}", stderr_of(&mut launch));
    }
    // The launch file's rosparam loads reached the node's namespace.
    let (ok, out, _) = run(&core, "rosparam", &["get", "/move_base/base_global_planner"]);
    assert!(ok && out.contains("navfn/NavfnROS"), "{out}");
    let (ok, out, _) = run(&core, "rosparam", &["get", "/move_base/global_costmap/robot_radius"]);
    assert!(ok && out.trim() == "0.2", "{out}");
    // The action server is up: its status topic is published.
    let (ok, out, err) = run(&core, "rostopic", &["echo", "-n1", "/move_base/status"]);
    assert!(ok && out.contains("status_list"), "{out}{err}");
}

#[test]
fn ros_arguments_name_remap_and_set_parameters() {
    let core = Roscore::start();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
    cmd.args([
        "move_base",
        "__name:=navigator",
        "cmd_vel:=/base/cmd_vel",
        "_controller_frequency:=5.0",
        "_kinematics:={base: omni3, wheel_distance: 0.2, wheel_radius: 0.05}",
    ]);
    let _mb = spawn(&core, cmd, "ferrobase move_base");
    let t = Instant::now();
    let mut info = String::new();
    while t.elapsed() < Duration::from_secs(20) {
        info = run(&core, "rostopic", &["info", "/base/cmd_vel"]).1;
        if info.contains("/navigator") {
            break;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    assert!(info.contains("/navigator"), "remapped cmd_vel: {info}");
    let (ok, out, _) = run(&core, "rosparam", &["get", "/navigator/controller_frequency"]);
    assert!(ok && out.trim() == "5.0", "{out}");
    // The private names follow the node name.
    let (_, out, _) = run(&core, "rostopic", &["list"]);
    assert!(out.contains("/navigator/global_costmap/costmap") && !out.contains("/move_base/"), "{out}");
    // With ~kinematics the omni base's per-wheel speeds are published too.
    let (_, info, _) = run(&core, "rostopic", &["info", "/wheel_speeds"]);
    assert!(info.contains("std_msgs/Float32MultiArray") && info.contains("/navigator"), "{info}");
}

#[test]
fn without_a_master_the_node_waits_and_says_so() {
    let port = ros_common::free_port();
    let mut child = Command::new(env!("CARGO_BIN_EXE_ferrobase"))
        .arg("move_base")
        .env("ROS_MASTER_URI", format!("http://127.0.0.1:{port}"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(4));
    assert!(child.try_wait().unwrap().is_none(), "the node exited instead of waiting for the master");
    // SIGINT while waiting ends the process (nothing is registered yet).
    let _ = Command::new("kill").args(["-INT", &child.id().to_string()]).status();
    let t = Instant::now();
    let mut exited = false;
    while t.elapsed() < Duration::from_secs(5) {
        if child.try_wait().unwrap().is_some() {
            exited = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    if !exited {
        let _ = child.kill();
    }
    let mut err = String::new();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(exited, "SIGINT did not end the waiting node");
    assert!(err.contains("waiting for the ROS master"), "{err}");
}
