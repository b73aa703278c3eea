//! Stops that must reach the wheels, against real Debian ROS 1 peers: a rosmaster, rospy
//! subscribers of `cmd_vel`, a raw TCPROS subscriber (Python sockets) that stalls, a real
//! `actionlib.SimpleActionClient` and the rospy robot of `tests/ros/fake_robot.py`.
//!
//! - a full publisher queue drops its oldest message, so the newest command is delivered;
//! - `CmdVel`'s watchdog stops a control loop that overran, and a panic in the loop still sends
//!   zero;
//! - `ferrobase move_base` stops for a stale scan, stale odometry and a stale transform (by
//!   arrival time, re-sending zero every cycle until the data is back), for a goal in a frame tf
//!   does not know and for a NaN goal replacing a running one, and on SIGINT, SIGTERM and
//!   `rosnode kill` (ten runs, the last with the master gone; the last command
//!   the subscriber gets is zero).

mod ros_common;

use std::process::Command;
use std::sync::mpsc::channel;
use std::time::{Duration, Instant};

use ferrobase::geometry::Twist2;
use ferrobase::ros::msgs::geometry_msgs::Twist;
use ferrobase::ros::msgs::std_msgs::String as RosString;
use ferrobase::ros::CmdVel;
use ros_common::{json, spawn_with_stderr, start_node, wait_until, Peer, Roscore, PYTHON};

/// How long a peer gets to come up or answer (Python start-up on a loaded machine included).
const PEER_TIMEOUT: Duration = Duration::from_secs(30);

/// A raw TCPROS subscriber: handshakes (via the publisher's slave API), reads nothing until a
/// line on stdin, then prints the first 8 characters of every std_msgs/String it reads.
const RAW_SLOW_SUBSCRIBER: &str = r#"
import socket, struct, sys, xmlrpc.client
uri, topic = sys.argv[1], sys.argv[2]
code, _, proto = xmlrpc.client.ServerProxy(uri).requestTopic('/slow_reader', topic, [['TCPROS']])
assert code == 1, proto
s = socket.create_connection((proto[1], proto[2]))
s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 65536)
fields = [b'callerid=/slow_reader', b'topic=' + topic.encode(), b'md5sum=*', b'type=std_msgs/String']
h = b''.join(struct.pack('<I', len(f)) + f for f in fields)
s.sendall(struct.pack('<I', len(h)) + h)
def recv_exact(n):
    b = b''
    while len(b) < n:
        c = s.recv(min(n - len(b), 1 << 20))
        if not c:
            return None
        b += c
    return b
reply = recv_exact(struct.unpack('<I', recv_exact(4))[0])
assert b'error=' not in reply, reply
print('connected', flush=True)
sys.stdin.readline()
while True:
    n = recv_exact(4)
    if n is None:
        break
    body = recv_exact(struct.unpack('<I', n)[0])
    print('got', body[4:12].decode(), flush=True)
"#;

#[test]
fn a_full_queue_drops_its_oldest_message_so_the_newest_is_delivered() {
    const SENT: usize = 40;
    let core = Roscore::start();
    let node = start_node(&core, "/stops_queue");
    let topic = "/stops/queue";
    let publisher = node.advertise::<RosString>(topic, 1, false).expect("advertising");
    let mut reader = Peer::python(&core, RAW_SLOW_SUBSCRIBER, &[&node.uri(), topic], "the raw subscriber");
    reader.line("connected", PEER_TIMEOUT);
    wait_until(PEER_TIMEOUT, || "the raw subscriber's connection".into(), || publisher.num_subscribers() == 1);
    // 1 MB messages the reader does not read: the kernel buffers take a few, the writer thread
    // blocks on the next, and the queue of 1 keeps replacing what it holds.
    let body = "x".repeat(1 << 20);
    for i in 0..SENT {
        publisher.publish(&RosString { data: format!("{i:08}{body}") });
    }
    assert!(publisher.dropped() > 0, "nothing was dropped: the test did not fill the queue");
    reader.tell("read");
    // The newest message is delivered (with the newest dropped instead, the queue would hold one
    // of the first few and the last line would never come).
    reader.line(&format!("got {:08}", SENT - 1), PEER_TIMEOUT);
}

/// A rospy subscriber of `cmd_vel` printing every command's x velocity.
const ROSPY_CMD_LISTENER: &str = r#"
import rospy, sys
from geometry_msgs.msg import Twist
rospy.init_node('cmd_listener', disable_signals=True)
rospy.Subscriber(sys.argv[1], Twist, lambda m: print('cmd', m.linear.x, flush=True), queue_size=100)
print('subscribed', flush=True)
rospy.spin()
"#;

/// Reads `cmd <vx>` lines until one satisfies `want` (within [`PEER_TIMEOUT`] in all); returns
/// the values read.
fn cmds_until(listener: &mut Peer, want: impl Fn(f64) -> bool) -> Vec<f64> {
    let mut got = Vec::new();
    let deadline = Instant::now() + PEER_TIMEOUT;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        assert!(!left.is_zero(), "no wanted command within {PEER_TIMEOUT:?}; got {got:?}");
        let l = listener.line("cmd ", left);
        let v: f64 = l[4..].trim().parse().unwrap_or_else(|e| panic!("{l}: {e}"));
        got.push(v);
        if want(v) {
            return got;
        }
    }
}

#[test]
fn the_watchdog_stops_an_overrunning_loop_and_a_panic_still_sends_zero() {
    let core = Roscore::start();
    let node = start_node(&core, "/stops_guard");
    let topic = "/stops/cmd_vel";
    let publisher = node.advertise::<Twist>(topic, 1, false).expect("advertising");
    let mut listener = Peer::python(&core, ROSPY_CMD_LISTENER, &[topic], "the rospy cmd_vel listener");
    listener.line("subscribed", PEER_TIMEOUT);
    wait_until(PEER_TIMEOUT, || "the rospy listener's connection".into(), || publisher.num_subscribers() == 1);
    let period = Duration::from_millis(50);
    let drive = Twist2::new(0.5, 0.0, 0.0);

    // A loop that drives, then stalls inside a cycle until the listener has seen the zero.
    let cmd = CmdVel::new(publisher.clone(), None, period, 3.0);
    cmd.begin_cycle(true);
    cmd.send(drive);
    assert_eq!(cmds_until(&mut listener, |v| v == 0.5).last(), Some(&0.5));
    // The cycle overruns (no begin_cycle): the watchdog's zero arrives while it is still running.
    let got = cmds_until(&mut listener, |v| v == 0.0);
    assert_eq!(got.last(), Some(&0.0), "{got:?}");
    assert_eq!(cmd.watchdog_trips(), 1);
    // The overrunning cycle's own command, computed on old data, goes out as zero too.
    cmd.send(drive);
    assert_eq!(cmd.last(), Twist2::ZERO);
    // The next cycle on time commands again.
    cmd.begin_cycle(true);
    cmd.send(drive);
    let got = cmds_until(&mut listener, |v| v == 0.5);
    assert!(got.iter().all(|&v| v == 0.0 || v == 0.5), "{got:?}");
    drop(cmd);
    assert_eq!(cmds_until(&mut listener, |v| v == 0.0).last(), Some(&0.0), "dropping it sends zero");

    // A control loop that panics while driving (its watchdog far off): unwinding drops its
    // CmdVel, which sends zero and flushes it before the thread is gone.
    let (p, (go_tx, go_rx)) = (publisher.clone(), channel::<()>());
    let h = std::thread::spawn(move || {
        let cmd = CmdVel::new(p, None, Duration::from_secs(10), 3.0);
        cmd.begin_cycle(true);
        cmd.send(drive);
        let _ = go_rx.recv();
        panic!("a bug in the control loop");
    });
    assert_eq!(cmds_until(&mut listener, |v| v == 0.5).last(), Some(&0.5));
    go_tx.send(()).unwrap();
    assert!(h.join().is_err(), "the loop thread did not panic");
    assert_eq!(cmds_until(&mut listener, |v| v == 0.0), vec![0.0], "the zero after the panic");
    assert!(publisher.flush(Duration::from_secs(1)), "everything was written");
}

#[test]
fn move_base_stops_for_stale_data_bad_goals_and_shutdown() {
    let core = Roscore::start();
    core.load_move_base_params();
    let dir = tempfile::tempdir().unwrap();
    let stall = dir.path().join("stall");
    let stall_arg = stall.to_str().unwrap();
    let mut robot_cmd = Command::new(PYTHON);
    robot_cmd.args(["tests/ros/fake_robot.py", "--stall-file", stall_arg]);
    let _robot = spawn_with_stderr(&core, robot_cmd, "fake_robot.py");
    let mut mb_cmd = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
    mb_cmd.arg("move_base");
    let mut mb = Peer::spawn_command(&core, mb_cmd, "ferrobase move_base");
    let mut client_cmd = Command::new(PYTHON);
    client_cmd.args(["tests/ros/stop_client.py", stall_arg]);
    let mut client = Peer::spawn_command(&core, client_cmd, "stop_client.py");
    let phase = |client: &mut Peer, mb: &Peer, name: &str| -> serde_json::Value {
        let l = client.line("{", Duration::from_secs(90));
        let v = json(&l);
        assert_eq!(v["phase"], name, "{v}\nmove_base stderr:\n{}", mb.stderr());
        println!("{v}");
        v
    };

    // Each input going stale stops the robot by arrival time and keeps it stopped (zero every
    // cycle) until the data is back; then it drives on. (controller_frequency 10 Hz: over the
    // 2 s stall window, the zero is re-sent about ten times.)
    for what in ["scan", "odom", "tf"] {
        let v = phase(&mut client, &mb, &format!("stall_{what}"));
        assert_eq!(v["moving_before"], true, "{v}");
        assert_eq!(v["zero_seen"], true, "no zero while the {what} was stale: {v}\n{}", mb.stderr());
        assert!(v["zeros_to_release"].as_u64().unwrap() >= 3, "the zero was not repeated until release: {v}");
        assert_eq!(
            v["goal_results"],
            serde_json::json!([]),
            "the goal ended while the {what} stalled: {v}\n{}",
            mb.stderr()
        );
        assert_eq!(v["resumed"], true, "the robot did not drive on with fresh {what}: {v}\n{}", mb.stderr());
    }
    assert!(mb.stderr().contains("stopping the robot: no odometry"), "{}", mb.stderr());

    // A goal in a frame tf does not know replaces a running goal: the running goal is PREEMPTED
    // (and no longer driven), the new one ABORTED naming the frame, and the robot stops.
    let v = phase(&mut client, &mb, "unknown_frame");
    assert_eq!(v["moving_before"], true, "{v}");
    assert_eq!(v["state"], 4, "{v}");
    assert!(v["text"].as_str().unwrap().contains("ghost_frame"), "{v}");
    assert_eq!(v["results"], serde_json::json!([2, 4]), "{v}");
    assert_eq!(v["last_cmd"], 0.0, "{v}");
    assert!(v["zeros_at_end"].as_u64().unwrap() >= 1, "{v}");

    // A NaN goal replacing a running goal: ABORTED, and the robot stops.
    let v = phase(&mut client, &mb, "nan_goal");
    assert_eq!(v["moving_before"], true, "{v}");
    assert_eq!(v["state"], 4, "{v}");
    assert_eq!(v["results"], serde_json::json!([2, 4]), "{v}");
    assert_eq!(v["last_cmd"], 0.0, "{v}");

    // SIGINT while driving: the last command that reaches the subscriber is zero.
    let v = phase(&mut client, &mb, "moving");
    assert_eq!(v["moving_before"], true, "{v}");
    let _ = Command::new("kill").args(["-INT", &mb.child.id().to_string()]).status();
    let t0 = Instant::now();
    while mb.child.try_wait().unwrap().is_none() {
        assert!(t0.elapsed() < PEER_TIMEOUT, "move_base did not exit on SIGINT");
        std::thread::sleep(Duration::from_millis(20));
    }
    client.tell("exited");
    let v = phase(&mut client, &mb, "shutdown");
    assert_eq!(v["last_cmd"], 0.0, "{v}\nmove_base stderr:\n{}", mb.stderr());
}

/// However the node is ended while it drives — SIGINT, SIGTERM, `rosnode kill`, each three times,
/// then SIGINT with the master gone — the last command the base's subscriber receives is zero,
/// and no moving command follows it.
#[test]
fn every_way_of_ending_the_node_while_it_drives_leaves_the_robot_stopped() {
    let core = Roscore::start();
    core.load_move_base_params();
    let _robot = spawn_with_stderr(
        &core,
        {
            let mut c = Command::new(PYTHON);
            c.arg("tests/ros/fake_robot.py");
            c
        },
        "fake_robot.py",
    );
    let mut client = Peer::spawn(&core, PYTHON, &["tests/ros/kill_client.py"], "kill_client.py");
    let endings = ["INT", "TERM", "rosnode", "INT", "TERM", "rosnode", "INT", "TERM", "rosnode", "INT without master"];
    let mut core = Some(core);
    for (k, how) in endings.iter().enumerate() {
        let c = core.as_ref().unwrap();
        let mut mb = Peer::spawn(c, env!("CARGO_BIN_EXE_ferrobase"), &["move_base"], "ferrobase move_base");
        // Each run is ended soon after the robot starts moving, so the far side of the room stays
        // far: every run starts by driving.
        client.tell("go 8.0 4.0");
        let v = json(&client.line("{", Duration::from_secs(120)));
        assert!(v["server"] == true && v["moving"] == true, "run {k} ({how}): {v}\n{}", mb.stderr());
        match *how {
            "rosnode" => {
                let out = c.run("rosnode", &["kill", "/move_base"]);
                assert!(out.status.success(), "rosnode kill: {}", String::from_utf8_lossy(&out.stderr));
            }
            "INT without master" => {
                drop(core.take()); // the master goes; the node and its connections stay
                std::thread::sleep(Duration::from_millis(500));
                let _ = Command::new("kill").args(["-INT", &mb.child.id().to_string()]).status();
            }
            sig => {
                let _ = Command::new("kill").args([&format!("-{sig}"), &mb.child.id().to_string()]).status();
            }
        }
        let t0 = Instant::now();
        while mb.child.try_wait().unwrap().is_none() {
            assert!(t0.elapsed() < PEER_TIMEOUT, "run {k}: move_base did not exit on {how}\n{}", mb.stderr());
            std::thread::sleep(Duration::from_millis(20));
        }
        client.tell("ended");
        let v = json(&client.line("{", Duration::from_secs(30)));
        assert_eq!(v["last"], 0.0, "run {k} ({how}): the last command is not zero: {v}\n{}", mb.stderr());
        assert_eq!(v["moving_after_zero"], false, "run {k} ({how}): {v}");
        if core.is_none() {
            break;
        }
        // The next run's goal must not find the robot still moving from this one.
        std::thread::sleep(Duration::from_millis(300));
        drop(mb.child.wait());
    }
}
