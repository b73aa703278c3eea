//! `ferrobase slam_gmapping` against real ROS 1 peers: the rospy robot drives its room (odometry,
//! tf odom → base_link, base_link → base_laser, laser) with no map and no map → odom; ferrobase's
//! mapper publishes `map`, `map_metadata`, `~entropy` and map → odom, serves `dynamic_map`, keeps
//! mapping through scans it refuses, and `ferrobase map save` writes a map that loads; on simulated
//! time, a clock that jumps back starts a new map.

mod ros_common;

use ros_common::{run_tool_merged, spawn_silent, true_pose, wait_until, Proc, Roscore};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// map → base_link through tf2 (rospy), and the stamp of a map → odom transform on /tf against
/// the listener's clock when it arrived.
const PROBE: &str = r#"
import rospy, tf2_ros, math
from tf2_msgs.msg import TFMessage
rospy.init_node("tf_probe")
ahead = []
def on_tf(m):
    for t in m.transforms:
        if t.header.frame_id == "map" and t.child_frame_id == "odom":
            ahead.append((t.header.stamp - rospy.Time.now()).to_sec())
rospy.Subscriber("/tf", TFMessage, on_tf)
b = tf2_ros.Buffer(); l = tf2_ros.TransformListener(b)
t = b.lookup_transform("map", "base_link", rospy.Time(0), rospy.Duration(10.0))
end = rospy.Time.now() + rospy.Duration(5.0)
while not ahead and rospy.Time.now() < end:
    rospy.sleep(0.05)
q = t.transform.rotation
print("%f %f %f %f" % (t.transform.translation.x, t.transform.translation.y, math.atan2(2*(q.w*q.z), 1-2*q.z*q.z), max(ahead) if ahead else -99))
"#;

#[test]
fn slam_gmapping_maps_the_rospy_robots_room() {
    let core = Roscore::start();
    let dir = tempfile::tempdir().unwrap();
    let pose_file = dir.path().join("pose");
    let mut robot = Command::new("/usr/bin/python3");
    robot.args(["tests/ros/fake_robot.py", "--no-map", "--pose-file"]).arg(&pose_file);
    let _robot = spawn_silent(&core, robot);
    // gmapping's parameters, one of the particle filter's among them.
    let (ok, out) = run_tool_merged(
        &core,
        "rosparam",
        &["set", "/slam_gmapping", "{linearUpdate: 0.1, angularUpdate: 0.1, map_update_interval: 1.0, particles: 30, transform_publish_period: 0.5}"],
    );
    assert!(ok, "{out}");
    let log = dir.path().join("slam.log");
    let mut slam = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
    slam.arg("slam_gmapping");
    core.ros_env(&mut slam);
    slam.stdout(Stdio::null()).stderr(std::fs::File::create(&log).unwrap());
    let _slam = Proc(slam.spawn().expect("spawn"));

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
    std::thread::sleep(Duration::from_secs(4));

    // Bad input while driving: a scan of NaNs, a scan of 90 beams, a scan in a frame tf does not know.
    for (frame, n, value) in [("base_laser", 181, "nan"), ("base_laser", 90, "2.0"), ("nowhere", 181, "2.0")] {
        let ranges = vec![value; n].join(", ");
        let msg = format!(
            "{{header: {{stamp: now, frame_id: {frame}}}, angle_min: -2.356, angle_max: 2.356, angle_increment: 0.02618, range_min: 0.05, range_max: 6.0, ranges: [{ranges}]}}"
        );
        let (ok, out) = run_tool_merged(&core, "rostopic", &["pub", "-1", "/scan", "sensor_msgs/LaserScan", &msg]);
        assert!(ok, "{out}");
    }
    std::thread::sleep(Duration::from_secs(4));
    drop(driver);
    std::thread::sleep(Duration::from_secs(2));

    // The map, latched, and its metadata.
    let (ok, out) = run_tool_merged(&core, "rostopic", &["echo", "-n1", "/map_metadata"]);
    assert!(ok && out.contains("resolution: 0.05"), "{out}");
    let (ok, out) = run_tool_merged(&core, "rosservice", &["call", "/dynamic_map"]);
    assert!(
        ok && out.contains("frame_id: \"map\"") && out.contains("resolution: 0.05"),
        "{}",
        &out[..out.len().min(400)]
    );
    let (ok, out) = run_tool_merged(&core, "rostopic", &["echo", "-n1", "/slam_gmapping/entropy"]);
    assert!(ok && out.contains("data:"), "{out}");

    // map → odom closes the tree at the robot, and it is future-dated.
    let (tx, ty, tyaw) = true_pose(&pose_file).expect("robot pose");
    let o = core.python(PROBE);
    let s = String::from_utf8_lossy(&o.stdout);
    let v: Vec<f64> = s.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    assert_eq!(v.len(), 4, "probe failed: {s}{}", String::from_utf8_lossy(&o.stderr));
    let (x, y, yaw, ahead) = (v[0], v[1], v[2], v[3]);
    // the map frame is the odometry's at the first scan, and this robot's odometry is its true pose
    assert!((x - tx).hypot(y - ty) < 0.1, "map → base_link ({x:.3}, {y:.3}) vs truth ({tx:.3}, {ty:.3})");
    let dyaw =
        ((yaw - tyaw + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI).abs();
    assert!(dyaw < 0.1, "yaw {yaw:.3} vs {tyaw:.3}");
    assert!(ahead > 0.0, "map → odom stamped {ahead:.3} s from its arrival: not future-dated");

    // The refused scans and the unused parameter were reported; the node is still up and mapping.
    let reported = |t: &str| {
        t.contains("particles (gmapping's particle filter; not used") && (t.contains("refused") || t.contains("no tf"))
    };
    let read_log = || std::fs::read_to_string(&log).unwrap_or_default();
    wait_until(
        Duration::from_secs(20),
        || format!("the reports in the log:\n{}", read_log()),
        || reported(&read_log()),
    );
    let (ok, out) = run_tool_merged(&core, "rosnode", &["list"]);
    assert!(ok && out.contains("/slam_gmapping"), "{out}");

    // map save: map_saver's files, loadable by map_server's loader.
    let saved = dir.path().join("saved");
    let t = Instant::now();
    let (ok, out) =
        run_tool_merged(&core, env!("CARGO_BIN_EXE_ferrobase"), &["map", "save", "-f", saved.to_str().unwrap()]);
    assert!(ok, "map save after {:?}: {out}", t.elapsed());
    let map = ferrobase::map::load_map(&saved.with_extension("yaml")).expect("the saved map loads");
    let c = map.grid.counts();
    assert!(c.free > 2000 && c.occupied > 200, "{c:?}");
}

/// launch/slam_gmapping.launch (a robot's gmapping.launch with pkg/type/args changed) maps the
/// rospy robot's room: a latched map with walls in it, and map → odom.
#[test]
fn the_gmapping_style_launch_file_maps_the_room() {
    let core = Roscore::start();
    let mut robot = Command::new("/usr/bin/python3");
    robot.args(["tests/ros/fake_robot.py", "--no-map"]);
    let _robot = spawn_silent(&core, robot);
    let mut launch = Command::new("roslaunch");
    launch.args(["ferrobase", "slam_gmapping.launch"]).env("ROS_PACKAGE_PATH", env!("CARGO_MANIFEST_DIR"));
    let _launch = spawn_silent(&core, launch);
    let drive = {
        let mut d = Command::new("rostopic");
        d.args(["pub", "-r", "10", "/cmd_vel", "geometry_msgs/Twist", "{linear: {x: 0.2}, angular: {z: 0.3}}"]);
        spawn_silent(&core, d)
    };
    std::thread::sleep(Duration::from_secs(6));
    drop(drive);
    let script = r#"
import rospy
from nav_msgs.msg import OccupancyGrid
rospy.init_node("map_probe")
m = rospy.wait_for_message("/map", OccupancyGrid, timeout=30)
print(m.info.width, m.info.height, sum(1 for v in m.data if v == 100), sum(1 for v in m.data if v == 0))
"#;
    let out = core.python(script);
    let s = String::from_utf8_lossy(&out.stdout);
    let v: Vec<u64> = s.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    assert_eq!(v.len(), 4, "no map: {s}{}", String::from_utf8_lossy(&out.stderr));
    // xmin..xmax, ymin..ymax = ±10 m at delta 0.05: 20 m on a side; walls and free space seen.
    for n in [v[0], v[1]] {
        assert!((n as f64 * 0.05 - 20.0).abs() <= 0.1, "map of {} x {} cells", v[0], v[1]);
    }
    assert!(v[2] > 100 && v[3] > 1000, "occupied {} / free {} cells", v[2], v[3]);
    let (ok, out) = run_tool_merged(&core, "rosnode", &["list"]);
    assert!(ok && out.contains("/slam_gmapping"), "{out}");
}

/// On simulated time, the robot's /clock set back (as a bag played again): the node says so,
/// starts a new map and maps on from the restart (the map, `dynamic_map` again).
#[test]
fn a_clock_jumping_back_starts_a_new_map() {
    let core = Roscore::start();
    core.run_ok("rosparam", &["set", "/use_sim_time", "true"]);
    let dir = tempfile::tempdir().unwrap();
    let clock_file = dir.path().join("clock");
    let mut robot = Command::new("/usr/bin/python3");
    robot.args(["tests/ros/fake_robot.py", "--no-map", "--clock-rate", "1", "--clock-file"]).arg(&clock_file);
    let _robot = spawn_silent(&core, robot);
    core.run_ok(
        "rosparam",
        &["set", "/slam_gmapping", "{linearUpdate: 0.1, angularUpdate: 0.1, map_update_interval: 1.0}"],
    );
    let slam =
        ros_common::Peer::spawn(&core, env!("CARGO_BIN_EXE_ferrobase"), &["slam_gmapping"], "ferrobase slam_gmapping");
    let drive = |core: &Roscore| {
        let mut d = Command::new("rostopic");
        d.args(["pub", "-r", "10", "/cmd_vel", "geometry_msgs/Twist", "{linear: {x: 0.2}, angular: {z: 0.3}}"]);
        spawn_silent(core, d)
    };
    let driver = drive(&core);
    std::thread::sleep(Duration::from_secs(5));
    let (ok, out) = run_tool_merged(&core, "rosservice", &["call", "/dynamic_map"]);
    assert!(
        ok && out.contains("resolution: 0.05"),
        "no map before the jump: {}\n{}",
        &out[..out.len().min(300)],
        slam.stderr()
    );
    std::fs::write(&clock_file, "restart 1").unwrap();
    drop(driver);
    let _driver = drive(&core);
    let t = Instant::now();
    while !slam.stderr().contains("time jumped back: the map starts over") {
        assert!(t.elapsed() < Duration::from_secs(20), "no restart reported:\n{}", slam.stderr());
        std::thread::sleep(Duration::from_millis(200));
    }
    // A new map from the scans after the restart.
    std::thread::sleep(Duration::from_secs(4));
    let (ok, out) = run_tool_merged(&core, "rosservice", &["call", "/dynamic_map"]);
    assert!(
        ok && out.contains("resolution: 0.05"),
        "no map after the jump: {}\n{}",
        &out[..out.len().min(300)],
        slam.stderr()
    );
    let (ok, out) = run_tool_merged(&core, "rosnode", &["list"]);
    assert!(ok && out.contains("/slam_gmapping"), "{out}");
}
