//! Faults while `ferrobase move_base` drives the rospy robot (tests/ros/fake_robot.py) through a
//! real `actionlib.SimpleActionClient` (tests/ros/fault_client.py, which also watches `cmd_vel`
//! as the base's driver does), against Debian's rosmaster:
//! - the TCP connections from move_base to the robot's sensors (scan, odometry, tf) are reset:
//!   the subscriptions connect again, and the robot drives on past every staleness limit;
//! - the odometry publisher (the robot process) is killed and restarted: zero within the stated
//!   bound (`sensor_timeout`, counted in control cycles), re-sent every cycle while it is gone,
//!   and driving again after it is back;
//! - roscore is killed and restarted again and again: move_base registers again each time, its
//!   links survive (the robot keeps driving), and its threads and file descriptors stay flat.

mod ros_common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ferrobase::ros::xmlrpc::{self, Value};
use ferrobase::ros::MasterClient;
use ros_common::{json, Peer, Proc, Roscore, PYTHON};

/// Master restarts in one run (each costs a rosmaster start-up, about a second).
const MASTER_RESTARTS: usize = 8;
/// move_base's `sensor_timeout` (its default; launch/params sets none) and
/// `controller_frequency` (launch/params/move_base_params.yaml).
const SENSOR_TIMEOUT_S: f64 = 1.0;
const CONTROLLER_HZ: f64 = 10.0;

fn spawn_robot(core: &Roscore) -> Proc {
    let mut cmd = Command::new(PYTHON);
    cmd.arg("tests/ros/fake_robot.py");
    core.ros_env(&mut cmd);
    cmd.stdout(Stdio::null()).stderr(Stdio::null());
    Proc(cmd.spawn().expect("starting fake_robot.py"))
}

fn count(dir: String) -> usize {
    std::fs::read_dir(&dir).map(|d| d.count()).unwrap_or_else(|e| panic!("{dir}: {e}"))
}

/// Threads and open file descriptors of process `pid`, from /proc.
fn threads_and_fds(pid: u32) -> (usize, usize) {
    (count(format!("/proc/{pid}/task")), count(format!("/proc/{pid}/fd")))
}

/// The TCPROS port the robot serves `topic` on (its slave API's `requestTopic`).
fn robot_tcpros_port(core: &Roscore, topic: &str) -> u16 {
    let master = MasterClient::new(&core.uri, "/faults_probe");
    let uri = master.lookup_node("/fake_robot").expect("looking up /fake_robot");
    let proto = [Value::Array(vec![Value::from("TCPROS")])];
    let v = xmlrpc::call(
        &uri,
        "requestTopic",
        &[Value::from("/faults_probe"), Value::from(topic), Value::Array(proto.to_vec())],
        Duration::from_secs(5),
    )
    .expect("requestTopic");
    let port = v.as_array().and_then(|a| a.get(2)).and_then(|p| p.as_array()).and_then(|p| p.get(2)?.as_i32());
    u16::try_from(port.unwrap_or_else(|| panic!("requestTopic answered {v:?}"))).expect("a port")
}

fn registered(core: &Roscore) -> bool {
    let Ok(st) = MasterClient::new(&core.uri, "/faults_probe").get_system_state() else { return false };
    st.publishers.iter().any(|(t, n)| t == "/cmd_vel" && n.iter().any(|n| n == "/move_base"))
        && st.subscribers.iter().any(|(t, n)| t == "/odom" && n.iter().any(|n| n == "/move_base"))
}

#[test]
fn move_base_rides_out_sensor_resets_a_restarted_odometry_publisher_and_master_restarts() {
    let mut core = Roscore::start();
    let port = core.port;
    core.load_move_base_params();
    let mut robot = spawn_robot(&core);
    let mut mb = Peer::spawn(&core, env!("CARGO_BIN_EXE_ferrobase"), &["move_base"], "ferrobase move_base");
    let pid = mb.child.id();
    let mut client = Peer::spawn(&core, PYTHON, &["tests/ros/fault_client.py"], "fault_client.py");
    let ask = |client: &mut Peer, mb: &Peer, what: &str| -> serde_json::Value {
        client.tell(what);
        let v = json(&client.line("{", Duration::from_secs(90)));
        println!("{what}: {v}");
        assert_eq!(v["event"], what.split(' ').next().unwrap(), "{v}\nmove_base:\n{}", mb.stderr());
        v
    };
    let v = ask(&mut client, &mb, "drive");
    assert!(v["server"] == true && v["moving"] == true, "{v}\nmove_base:\n{}", mb.stderr());
    // At most this many moving commands after a fault before the zero: the inputs' age limit in
    // control cycles, plus the cycle that notices and the one in flight.
    let bound = (SENSOR_TIMEOUT_S * CONTROLLER_HZ).ceil() as u64 + 3;

    // 1. The sensors' TCP connections reset (both ends get a RST). The subscriptions connect
    // again: 2 s later, past every staleness limit (the transform's 0.5 s, sensor_timeout 1 s),
    // the robot still drives, which it would not with a dead scan, odometry or tf subscription.
    let sensors = robot_tcpros_port(&core, "/scan");
    assert_eq!(ask(&mut client, &mb, "moving")["moving"], true, "not driving before the reset");
    let out = Command::new("ss")
        .args(["-K", "dst", "127.0.0.1", "dport", "=", &sensors.to_string()])
        .output()
        .expect("running ss -K");
    let killed = String::from_utf8_lossy(&out.stdout).matches("ESTAB").count();
    assert!(
        out.status.success() && killed >= 3,
        "ss -K closed {killed} connections:\n{}",
        String::from_utf8_lossy(&out.stdout)
    );
    std::thread::sleep(Duration::from_secs(2));
    let v = ask(&mut client, &mb, "moving");
    assert_eq!(v["moving"], true, "the robot did not drive on after the reset\n{}", mb.stderr());

    // 2. The odometry publisher killed, then started again after 2 s.
    assert_eq!(ask(&mut client, &mb, "moving")["moving"], true, "not driving before the kill");
    ask(&mut client, &mb, "mark");
    let _ = robot.0.kill();
    let _ = robot.0.wait();
    let v = ask(&mut client, &mb, "stopped");
    assert_eq!(v["stopped"], true, "no zero after the odometry publisher died\n{}", mb.stderr());
    std::thread::sleep(Duration::from_secs(2));
    let v = ask(&mut client, &mb, "report");
    let before = v["moving_before_zero"].as_u64().unwrap();
    assert!(before <= bound, "{before} moving commands after the odometry died (bound {bound}): {v}");
    // The zero goes out every cycle while the robot is gone: 2 s at 10 Hz is 20 (5 leaves room
    // for a loaded machine running fewer cycles; a zero sent once would give 1).
    assert!(v["zeros_in_a_row"].as_u64().unwrap() >= 5, "the zero was not repeated: {v}");
    assert_eq!(v["moved_after"], false, "the robot moved with no odometry: {v}");
    robot = spawn_robot(&core);
    let v = ask(&mut client, &mb, "moving");
    assert_eq!(v["moving"], true, "no driving after the odometry publisher came back\n{}", mb.stderr());

    // 3. roscore killed and restarted, again and again, while driving.
    let mut samples = Vec::new();
    for k in 0..MASTER_RESTARTS {
        drop(core);
        std::thread::sleep(Duration::from_millis(300));
        core = Roscore::start_on(port);
        let t0 = Instant::now();
        while !registered(&core) {
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "restart {k}: move_base did not register again\n{}",
                mb.stderr()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        let v = ask(&mut client, &mb, "moving");
        assert_eq!(v["moving"], true, "restart {k}: the robot stopped driving\n{}", mb.stderr());
        samples.push(threads_and_fds(pid));
    }
    println!("threads and fds after each master restart: {samples:?}");
    let (first, last) = (samples[1], samples[MASTER_RESTARTS - 1]);
    assert!(last.0 <= first.0 + 2, "threads grew over master restarts: {samples:?}");
    assert!(last.1 <= first.1 + 2, "file descriptors grew over master restarts: {samples:?}");
    assert!(mb.child.try_wait().unwrap().is_none(), "move_base exited\n{}", mb.stderr());
    drop(robot);
}
