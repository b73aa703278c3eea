//! `ferrobase move_base` against real ROS 1 peers from Debian: a rosmaster, `rosparam load` of the
//! stock parameter files, a rospy robot (map, tf, odometry, laser; it drives on /cmd_vel), a real
//! `actionlib.SimpleActionClient` (goal with feedback, preemption, cancel; on simulated time), `rosservice call` of
//! `~make_plan` and `~clear_costmaps`, `rostopic echo` of the costmap and plan, `rosnode info`.

mod ros_common;

use ros_common::{json, robot_pose, run_tool, spawn_with_stderr, stderr_of, Peer, Roscore};
use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn client(core: &Roscore, args: &[&str]) -> serde_json::Value {
    let mut a = vec!["tests/ros/nav_client.py"];
    a.extend_from_slice(args);
    let (ok, out, err) = run_tool(core, "/usr/bin/python3", &a);
    assert!(ok, "nav_client {args:?} failed: {err}");
    let line = out.lines().last().unwrap_or_else(|| panic!("nav_client {args:?} printed nothing: {err}"));
    serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"))
}

#[test]
fn move_base_drives_the_rospy_robot_through_the_action_interface() {
    let core = Roscore::start();
    core.load_move_base_params();
    let dir = tempfile::tempdir().unwrap();
    let pose_file = dir.path().join("pose");
    let mut robot_cmd = Command::new("/usr/bin/python3");
    robot_cmd.args(["tests/ros/fake_robot.py", "--pose-file"]).arg(&pose_file);
    let _robot = spawn_with_stderr(&core, robot_cmd, "fake_robot.py");
    let mut mb_cmd = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
    mb_cmd.arg("move_base");
    let mut mb = spawn_with_stderr(&core, mb_cmd, "ferrobase move_base");

    // Reach a goal on the far side of the box: feedback arrives, the result is SUCCEEDED (3).
    let r = client(&core, &["reach", "8.0", "4.0", "90"]);
    if r["state"] != 3 {
        panic!("reach: {r}\nmove_base stderr:\n{}", stderr_of(&mut mb));
    }
    assert!(r["feedback"].as_u64().unwrap() > 5, "{r}");
    let (x, y) = robot_pose(&pose_file);
    assert!((x - 8.0).hypot(y - 4.0) < 0.4, "robot at ({x}, {y}), goal (8, 4)");

    // The node is a full ROS citizen.
    let (ok, out, err) = run_tool(&core, "rosnode", &["info", "/move_base"]);
    assert!(ok && out.contains("/cmd_vel") && out.contains("/scan"), "rosnode info: {out}{err}");
    let (ok, out, _) = run_tool(&core, "rostopic", &["echo", "-n1", "--noarr", "/move_base/global_costmap/costmap"]);
    assert!(ok && out.contains("frame_id: \"map\"") && out.contains("resolution"), "costmap echo: {out}");
    let (ok, out, err) = run_tool(
        &core,
        "rosservice",
        &["call", "/move_base/make_plan", "{start: {header: {frame_id: map}, pose: {position: {x: 8.0, y: 4.0}, orientation: {w: 1.0}}}, goal: {header: {frame_id: map}, pose: {position: {x: 2.0, y: 6.5}, orientation: {w: 1.0}}}, tolerance: 0.0}"],
    );
    assert!(ok && out.matches("position").count() > 10, "make_plan: {out}{err}");
    let (ok, _, err) = run_tool(&core, "rosservice", &["call", "/move_base/clear_costmaps"]);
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
    let mut launch = spawn_with_stderr(&core, cmd, "roslaunch");
    let t = Instant::now();
    let mut nodes = String::new();
    while t.elapsed() < Duration::from_secs(40) {
        let (_, out, _) = run_tool(&core, "rosnode", &["list"]);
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
    let (ok, out, _) = run_tool(&core, "rosparam", &["get", "/move_base/base_global_planner"]);
    assert!(ok && out.contains("navfn/NavfnROS"), "{out}");
    let (ok, out, _) = run_tool(&core, "rosparam", &["get", "/move_base/global_costmap/robot_radius"]);
    assert!(ok && out.trim() == "0.2", "{out}");
    // The action server is up: its status topic is published.
    let (ok, out, err) = run_tool(&core, "rostopic", &["echo", "-n1", "/move_base/status"]);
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
    let _mb = spawn_with_stderr(&core, cmd, "ferrobase move_base");
    let t = Instant::now();
    let mut info = String::new();
    while t.elapsed() < Duration::from_secs(20) {
        info = run_tool(&core, "rostopic", &["info", "/base/cmd_vel"]).1;
        if info.contains("/navigator") {
            break;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    assert!(info.contains("/navigator"), "remapped cmd_vel: {info}");
    let (ok, out, _) = run_tool(&core, "rosparam", &["get", "/navigator/controller_frequency"]);
    assert!(ok && out.trim() == "5.0", "{out}");
    // The private names follow the node name.
    let (_, out, _) = run_tool(&core, "rostopic", &["list"]);
    assert!(out.contains("/navigator/global_costmap/costmap") && !out.contains("/move_base/"), "{out}");
    // With ~kinematics the omni base's per-wheel speeds are published too.
    let (_, info, _) = run_tool(&core, "rostopic", &["info", "/wheel_speeds"]);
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

const TWO_MAPS_PARAMS: &str = "global_costmap:
  global_frame: map
  robot_base_frame: base_link
  update_frequency: 5.0
  publish_frequency: 5.0
  always_send_full_costmap: true
  robot_radius: 0.2
  plugins:
    - {name: static_layer, type: 'costmap_2d::StaticLayer'}
    - {name: keepout_layer, type: 'costmap_2d::StaticLayer'}
    - {name: inflation_layer, type: 'costmap_2d::InflationLayer'}
  keepout_layer: {map_topic: keepout, subscribe_to_updates: true, use_maximum: true, trinary_costmap: false}
  inflation_layer: {inflation_radius: 0.3, cost_scaling_factor: 10.0}
local_costmap:
  global_frame: map
  robot_base_frame: base_link
  rolling_window: true
  width: 2.0
  height: 2.0
  robot_radius: 0.2
  plugins:
    - {name: inflation_layer, type: 'costmap_2d::InflationLayer'}
";

#[test]
fn each_static_layer_reads_its_own_map_topic_and_updates() {
    let core = Roscore::start();
    let dir = tempfile::tempdir().unwrap();
    let params = dir.path().join("two_maps.yaml");
    std::fs::write(&params, TWO_MAPS_PARAMS).unwrap();
    let (ok, _, err) = run_tool(&core, "rosparam", &["load", params.to_str().unwrap(), "/move_base"]);
    assert!(ok, "rosparam load: {err}");
    let mut mb_cmd = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
    mb_cmd.arg("move_base");
    let mut mb = spawn_with_stderr(&core, mb_cmd, "ferrobase move_base");
    let (ok, out, err) = run_tool(&core, "/usr/bin/python3", &["tests/ros/two_maps.py"]);
    let line = out.lines().last().unwrap_or_default().to_string();
    let log = stderr_of(&mut mb);
    assert!(ok, "two_maps.py failed: {err}\nmove_base stderr:\n{log}");
    let v: serde_json::Value = serde_json::from_str(&line).unwrap_or_else(|e| panic!("{e}: {line}\n{log}"));
    assert_eq!(v["both_maps"], true, "the costmap never showed both maps: {}\n{log}", &line[..line.len().min(300)]);
    assert_eq!(v["wall"], 100, "the building map's wall is lethal");
    // trinary_costmap false: 50 → ⌊254 · 50/100⌋ = 127 → published as 1 + 97·126/251 = 49
    assert_eq!(v["soft"], 49, "the mask's scaled cost, taken with use_maximum");
    assert_eq!(v["before_update"], 0);
    assert_eq!(v["update_shown"], true, "the mask's OccupancyGridUpdate never showed\n{log}");
    assert_eq!(v["late_update_shown"], true, "after a refused update the node stopped applying updates\n{log}");
    assert_eq!(v["edge_after_refused"], 0, "a refused update changed the grid");
    assert!(
        log.contains("keepout_layer: refusing a map update on /keepout_updates") && log.contains("does not fit"),
        "no error logged for the update outside the grid:\n{log}"
    );
    assert!(log.contains("/keepout → global_costmap/keepout_layer"), "{log}");

    // The library, built from the same parameters through the same stack builder, gives the same costmap.
    use ferrobase::costmap::MapUpdate;
    use ferrobase::navigation::{StackConfig, StackDefaults};
    let tree = ferrobase::params::parse_ros_yaml(TWO_MAPS_PARAMS).unwrap().value;
    let cfg = StackConfig::from_params(&tree, &StackDefaults::move_base()).unwrap();
    let kin = std::sync::Arc::new(ferrobase::kinematics::DiffDrive::new(0.3, 0.05).unwrap());
    let mut stack = cfg.build(kin, ferrobase::kinematics::WheelLimits { max_speed: 1.0, max_accel: 1.0 }).unwrap();
    let grid = |f: &dyn Fn(u32, u32) -> i8| ferrobase::map::OccupancyGrid {
        info: ferrobase::map::MapInfo {
            width: 100,
            height: 80,
            resolution: 0.05,
            origin: ferrobase::geometry::Pose2::new(0.0, 0.0, 0.0),
        },
        data: (0..80).flat_map(|y| (0..100).map(move |x| (x, y))).map(|(x, y)| f(x, y)).collect(),
    };
    let building = grid(&|x, y| if x == 60 && (10..70).contains(&y) { 100 } else { 0 });
    let mask = grid(&|x, y| if (20..25).contains(&x) && (50..55).contains(&y) { 50 } else { 0 });
    stack.global.set_layer_map("static_layer", &building).unwrap();
    stack.global.set_layer_map("keepout_layer", &mask).unwrap();
    for (x, y, w) in [(10, 10, 5), (30, 30, 2)] {
        let u = MapUpdate { x, y, width: w, height: w, data: vec![100; (w * w) as usize] };
        stack.global.apply_layer_map_update("keepout_layer", &u).unwrap();
    }
    let outside = MapUpdate { x: 98, y: 0, width: 5, height: 1, data: vec![100; 5] };
    assert!(stack.global.apply_layer_map_update("keepout_layer", &outside).is_err());
    stack.global.update_map(ferrobase::geometry::Pose2::new(1.0, 1.0, 0.0), 0.0).unwrap();
    let expected: Vec<i64> =
        stack.global.master().data().iter().map(|&c| ferrobase::costmap::cost::to_occupancy(c) as i64).collect();
    let published: Vec<i64> = v["data"].as_array().unwrap().iter().map(|c| c.as_i64().unwrap()).collect();
    assert_eq!(published.len(), expected.len());
    let differing = published.iter().zip(&expected).filter(|(a, b)| a != b).count();
    assert_eq!(differing, 0, "the node's costmap differs from the library's in {differing} cells");
}

/// Simulated time: with `/use_sim_time` true, a rospy robot publishing `/clock` at 5× real time
/// (as Gazebo does) and a real actionlib client. The goal completes on simulated time; while
/// `/clock` stands still so does move_base (no patience or oscillation timer runs out, the robot is
/// held at zero); a clock that jumps back (a bag played again) ends the goal with the reason and
/// does not wedge the node.
#[test]
fn move_base_runs_on_simulated_time_stands_still_with_it_and_survives_a_restart() {
    let core = Roscore::start();
    core.load_move_base_params();
    core.run_ok("rosparam", &["set", "/use_sim_time", "true"]);
    let dir = tempfile::tempdir().unwrap();
    let (pose_file, clock_file) = (dir.path().join("pose"), dir.path().join("clock"));
    let (pose_arg, clock_arg) = (pose_file.to_str().unwrap(), clock_file.to_str().unwrap());
    let _robot = Peer::spawn(
        &core,
        "/usr/bin/python3",
        &[
            "tests/ros/fake_robot.py",
            "--pose-file",
            pose_arg,
            "--clock-rate",
            "5",
            "--clock-file",
            clock_arg,
            "--beams",
            "91",
        ],
        "fake_robot.py",
    );
    let mb = Peer::spawn(&core, env!("CARGO_BIN_EXE_ferrobase"), &["move_base"], "ferrobase move_base");
    let mut client =
        Peer::spawn(&core, "/usr/bin/python3", &["tests/ros/sim_time_client.py", clock_arg, "8"], "sim_time_client.py");
    let fail = |what: &str, v: &serde_json::Value, client: &Peer| -> ! {
        panic!("{what}: {v}\nmove_base stderr:\n{}\nclient stderr:\n{}", mb.stderr(), client.stderr())
    };

    // Reached on simulated time: the result is stamped on the robot's clock (which started at
    // 1000 s), not on the wall clock.
    let r = json(&client.line("{\"phase\": \"reach\"", Duration::from_secs(200)));
    if r["state"] != 3 {
        fail("reach", &r, &client);
    }
    let stamp = r["result_stamp"].as_f64().unwrap_or(f64::NAN);
    let (s0, s1) = (r["sim_start"].as_f64().unwrap(), r["sim_end"].as_f64().unwrap());
    assert!(stamp >= s0 && stamp <= s1 + 1.0 && stamp < 1e6, "result stamp {stamp} is not simulated time: {r}");

    // Time stands still: the clock paused for 8 s of wall time (40 s of simulated time at 5×, past
    // planner_patience 5 s, controller_patience 15 s and oscillation_timeout 10 s); the goal is
    // still active during the pause and succeeds after it, move_base's status stamps did not move
    // and every command it sent while time stood still was zero.
    let r = json(&client.line("{\"phase\": \"pause\"", Duration::from_secs(200)));
    if r["state"] != 3 || r["state_in_pause"] != 1 {
        fail("pause", &r, &client);
    }
    let paused = r["sim_paused"].as_f64().unwrap();
    assert!((r["sim_after_pause"].as_f64().unwrap() - paused).abs() < 0.5, "the clock did not stand still: {r}");
    if let Some(m) = r["max_status_stamp_in_pause"].as_f64() {
        assert!(m <= paused + 0.5, "move_base's status stamps moved while /clock stood still: {r}");
    }
    assert_eq!(r["moving_cmds_in_pause"], 0, "move_base drove while time stood still: {r}");

    // A jump back: the goal in progress ends (aborted, with the reason), a new goal succeeds.
    let r = json(&client.line("{\"phase\": \"restart\"", Duration::from_secs(200)));
    if r["first_state"] != 4 || !r["first_text"].as_str().unwrap_or("").contains("time jumped back") {
        fail("restart: the goal in progress did not end with the reason", &r, &client);
    }
    if r["state"] != 3 {
        fail("restart: the next goal did not succeed", &r, &client);
    }
    assert!(r["sim_now"].as_f64().unwrap() < paused, "the clock did not go back: {r}");
    let err = mb.stderr();
    assert!(err.contains("/use_sim_time is true"), "move_base did not say it follows /clock:\n{err}");
    assert!(err.contains("simulated time stands still"), "move_base did not say time stood still:\n{err}");
}

/// costmap_2d's footprint topic: a `geometry_msgs/Polygon` published on
/// `/move_base/global_costmap/footprint` (the robot picked up a cart) changes the costmap's
/// inflation: more cells are inscribed (cost 253, 99 in the message) in the next costmap.
#[test]
fn a_footprint_on_the_costmap_topic_changes_the_inflation() {
    let core = Roscore::start();
    core.load_move_base_params();
    core.run_ok("rosparam", &["set", "/move_base/global_costmap/publish_frequency", "2.0"]);
    core.run_ok("rosparam", &["set", "/move_base/global_costmap/always_send_full_costmap", "true"]);
    let _robot = Peer::spawn(&core, "/usr/bin/python3", &["tests/ros/fake_robot.py"], "fake_robot.py");
    let mb = Peer::spawn(&core, env!("CARGO_BIN_EXE_ferrobase"), &["move_base"], "ferrobase move_base");
    let script = r#"
import json, time, rospy
from geometry_msgs.msg import Polygon, Point32
from nav_msgs.msg import OccupancyGrid
rospy.init_node("footprint_client")
got = []
rospy.Subscriber("/move_base/global_costmap/costmap", OccupancyGrid, lambda m: got.append(sum(1 for v in m.data if v == 99)))
t0 = time.time()
while not got and time.time() - t0 < 60:
    time.sleep(0.1)
before = got[-1] if got else None
pub = rospy.Publisher("/move_base/global_costmap/footprint", Polygon, queue_size=1, latch=True)
pub.publish(Polygon(points=[Point32(x=x, y=y) for (x, y) in [(0.5, 0.4), (0.5, -0.4), (-0.5, -0.4), (-0.5, 0.4)]]))
n, t0 = len(got), time.time()
while time.time() - t0 < 30 and (len(got) <= n + 1 or got[-1] == before):
    time.sleep(0.1)
print(json.dumps({"before": before, "after": got[-1] if got else None, "messages": len(got)}), flush=True)
"#;
    let mut client = Peer::python(&core, script, &[], "footprint client");
    let r = json(&client.line("{", Duration::from_secs(120)));
    let (before, after) = (r["before"].as_u64(), r["after"].as_u64());
    assert!(before.is_some() && after > before, "{r}\nmove_base stderr:\n{}", mb.stderr());
    let err = mb.stderr();
    assert!(err.contains("global_costmap footprint of 4 points"), "move_base did not take the footprint:\n{err}");
}

/// dynamic_reconfigure with Debian's client: the descriptions are the `.cfg`'s (every
/// DWAPlannerROS parameter with its type, default and bounds); a change is applied, answered,
/// stored on the parameter server and echoed on `parameter_updates`; an out-of-range value is
/// clamped; a NaN, a value the planner cannot run with and an unknown planner are refused with
/// the reason; `restore_defaults` goes
/// back to the starting values; a new `inflation_radius` re-inflates the global costmap.
#[test]
fn dynamic_reconfigure_describes_applies_clamps_and_refuses() {
    use ferrobase::ros::{ConfigSpec, ParamValue};
    let core = Roscore::start();
    core.load_move_base_params();
    core.run_ok("rosparam", &["set", "/move_base/global_costmap/always_send_full_costmap", "true"]);
    let _robot = Peer::spawn(&core, "/usr/bin/python3", &["tests/ros/fake_robot.py"], "fake_robot.py");
    let mb = Peer::spawn(&core, env!("CARGO_BIN_EXE_ferrobase"), &["move_base"], "ferrobase move_base");
    let mut client =
        Peer::spawn(&core, "/usr/bin/python3", &["tests/ros/reconfigure_client.py"], "reconfigure_client.py");
    let r = json(&client.line("{", Duration::from_secs(180)));
    let ctx = || format!("{r}\nmove_base stderr:\n{}", mb.stderr());

    // The descriptions: every parameter of DWAPlanner.cfg, with its type, default and bounds.
    let spec = ConfigSpec::shipped("DWAPlanner").unwrap();
    let got = r["descriptions"].as_array().unwrap_or_else(|| panic!("{}", ctx()));
    assert_eq!(got.len(), spec.params.len(), "{}", ctx());
    let as_json = |v: &ParamValue| match v {
        ParamValue::Bool(b) => serde_json::json!(b),
        ParamValue::Int(i) => serde_json::json!(i),
        ParamValue::Double(d) if d.is_infinite() => serde_json::json!(if *d > 0.0 { "inf" } else { "-inf" }),
        ParamValue::Double(d) => serde_json::json!(d),
        ParamValue::Str(s) => serde_json::json!(s),
    };
    for (p, g) in spec.params.iter().zip(got) {
        assert_eq!(g["name"], p.name.as_str());
        for (what, v) in [("default", &p.default), ("min", &p.min), ("max", &p.max)] {
            assert_eq!(g[what], as_json(v), "{} {what}", p.name);
        }
    }
    let start = r["start_max_vel_x"].as_f64().unwrap();
    // A change: in the reply, on the parameter server, on parameter_updates.
    assert_eq!(r["reply_max_vel_x"], 0.3, "{}", ctx());
    assert_eq!(r["server_max_vel_x"], 0.3, "{}", ctx());
    assert!(r["updates_max_vel_x"].as_array().unwrap().iter().any(|v| v == 0.3), "{}", ctx());
    // Clamped to the .cfg's minimum; refused with the reason.
    assert_eq!(r["clamped_vx_samples"], 1, "{}", ctx());
    assert!(r["sim_time"].as_str().unwrap().contains("sim_time"), "{}", ctx());
    assert!(r["nan"].as_str().unwrap().contains("max_vel_x"), "{}", ctx());
    assert_eq!(r["after_nan_max_vel_x"], 0.3, "a refused value changed the configuration: {}", ctx());
    assert!(r["bad_planner"].as_str().unwrap().contains("nope/NoSuchPlanner"), "{}", ctx());
    assert_eq!(r["planner_after"], "dwa_local_planner/DWAPlannerROS", "{}", ctx());
    assert_eq!(r["patience"], 7.5, "{}", ctx());
    // restore_defaults: the values the node started with.
    assert_eq!(r["restored_max_vel_x"].as_f64(), Some(start), "{}", ctx());
    assert_eq!(r["restored_flag"], false, "{}", ctx());
    // A wider inflation radius: more inflated cells in the global costmap.
    assert_eq!(r["inflation_radius"], 1.0, "{}", ctx());
    let (before, after) = (r["inflated_before"].as_u64(), r["inflated_after"].as_u64());
    assert!(before.is_some() && after > before, "{}", ctx());
}

/// The shipped descriptions are what Debian's dynamic_reconfigure generator makes of the `.cfg`
/// files in cfg/source/.
#[test]
fn shipped_reconfigure_descriptions_are_the_generators_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new("/usr/bin/python3")
        .args(["scripts/gen_reconfigure_specs.py", dir.path().to_str().unwrap()])
        .output()
        .expect("running scripts/gen_reconfigure_specs.py");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut n = 0;
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_str().unwrap().to_string();
        let shipped = std::fs::read_to_string(format!("cfg/{name}")).unwrap_or_default();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), shipped, "cfg/{name} differs from the generator's output");
        n += 1;
    }
    assert_eq!(n, ferrobase::ros::ConfigSpec::shipped_names().count());
}
