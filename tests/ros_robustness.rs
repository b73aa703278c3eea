//! The ROS 1 transport against the failures ARCHITECTURE.md ("ROS 1 bridge") lists for rosrust
//! 0.9.12, one test per row of that table, each against real Debian ROS 1 peers: a rosmaster,
//! rospy, `rostopic`, `rosnode`, and raw TCP peers (Python sockets) that register with the real
//! master and misbehave on the wire. The ferrobase nodes run in this process, built with the
//! library (`ferrobase::ros::Node`).

mod ros_common;

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::Command;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use ferrobase::ros::msgs::sensor_msgs::LaserScan;
use ferrobase::ros::msgs::std_msgs::String as RosString;
use ferrobase::ros::msgs::std_srvs::{Empty, EmptyResponse};
use ferrobase::ros::MasterClient;
use ferrobase::ros::{request_topic, Node};
use ferrobase::ros::{
    Publisher, HANDSHAKE_TIMEOUT, MAX_PENDING_HANDSHAKES, MAX_PENDING_HANDSHAKES_PER_HOST, WRITE_TIMEOUT,
};
use ros_common::{run_with_timeout, start_node, wait_until, Peer, Roscore, PYTHON};

/// How long a peer gets to come up (Python start-up on a loaded machine included).
const PEER_TIMEOUT: Duration = Duration::from_secs(30);

/// Publishes `std_msgs/String` "0", "1", … every `period` on its own thread until dropped.
struct Ticker {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
}

impl Ticker {
    fn start(p: Publisher<RosString>, period: Duration) -> Ticker {
        let stop = Arc::new(AtomicBool::new(false));
        let stop2 = stop.clone();
        let handle = std::thread::spawn(move || {
            let mut i = 0u64;
            while !stop2.load(Ordering::Relaxed) {
                p.publish(&RosString { data: i.to_string() });
                i += 1;
                std::thread::sleep(period);
            }
        });
        Ticker { stop, handle: Some(handle) }
    }
}

impl Drop for Ticker {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// Runs a ROS tool to completion (at most `timeout`), returning (success, stdout + stderr).
fn tool(core: &Roscore, program: &str, args: &[&str], timeout: Duration) -> (bool, String) {
    let mut cmd = Command::new(program);
    cmd.args(args);
    core.ros_env(&mut cmd);
    let out = run_with_timeout(cmd, timeout);
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.success(), text)
}

// ---------------------------------------------------------------------------------------------
// Row 1: a second call on a persistent service connection fails (rosrust#84).

/// Three calls through one persistent rospy ServiceProxy; prints the proxy's local TCP port after
/// each call (the same port three times means one connection).
const PERSISTENT_CLIENT: &str = r#"
import json, rospy
from std_srvs.srv import Empty
rospy.wait_for_service('/robust/empty', timeout=20)
proxy = rospy.ServiceProxy('/robust/empty', Empty, persistent=True)
ports = []
for _ in range(3):
    proxy()
    ports.append(proxy.transport.socket.getsockname()[1])
proxy.close()
print(json.dumps(ports))
"#;

#[test]
fn persistent_service_connection_answers_every_call() {
    let core = Roscore::start();
    let node = start_node(&core, "/robust_service");
    let calls = Arc::new(AtomicUsize::new(0));
    let c = calls.clone();
    node.advertise_service::<Empty>("/robust/empty", move |_| {
        c.fetch_add(1, Ordering::SeqCst);
        Ok(EmptyResponse {})
    })
    .expect("advertising /robust/empty");

    let out = core.run_ok(PYTHON, &["-c", PERSISTENT_CLIENT]);
    let ports: Vec<u16> = serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("{e}: {out}"));
    assert_eq!(ports.len(), 3, "{out}");
    assert!(ports.iter().all(|&p| p == ports[0] && p != 0), "the calls did not share one connection: {ports:?}");
    assert_eq!(calls.load(Ordering::SeqCst), 3, "the handler did not see three calls");
}

// ---------------------------------------------------------------------------------------------
// Rows 2 and 7: unchecked wire array lengths; malformed messages dropped silently.

/// A raw publisher of `sensor_msgs/LaserScan`: its own XML-RPC slave (only requestTopic) and TCP
/// socket, registered with the real master (`registerPublisher`). It accepts one subscriber, does
/// the TCPROS handshake by hand, then sends the frames of each stage (argv after the topic; the
/// first at once, each later one after a line on stdin), printing `sent <stage>` after each.
/// Frame kinds: `valid:TAG` (genpy-serialised, `frame_id` TAG, ranges [1, 2, 3]), `bad_len` (60
/// bytes whose `ranges` claims 0xFFFFFFFF floats), `trailing:TAG` (valid plus 3 bytes); `reset`
/// resets the connection (RST) and waits for the subscriber to connect again; `huge` sends the
/// length prefix of a 100 MiB scan and waits likewise.
const RAW_PUBLISHER: &str = r#"
import io, os, socket, struct, sys, threading, xmlrpc.client
from xmlrpc.server import SimpleXMLRPCServer
from sensor_msgs.msg import LaserScan

master, name, topic = sys.argv[1:4]
stages = sys.argv[4:]
tcp = socket.socket()
tcp.bind(('127.0.0.1', 0))
tcp.listen(4)
tcp_port = tcp.getsockname()[1]

rpc = SimpleXMLRPCServer(('127.0.0.1', 0), logRequests=False)
rpc.register_function(lambda caller, t, protocols: [1, 'ready', ['TCPROS', '127.0.0.1', tcp_port]], 'requestTopic')
rpc.register_function(lambda caller: [1, '', os.getpid()], 'getPid')
threading.Thread(target=rpc.serve_forever, daemon=True).start()
uri = 'http://127.0.0.1:%d/' % rpc.server_address[1]
code, msg, _ = xmlrpc.client.ServerProxy(master).registerPublisher(name, topic, LaserScan._type, uri)
assert code == 1, msg
print('registered', uri, flush=True)

conn = None
def recv_exact(n):
    b = b''
    while len(b) < n:
        c = conn.recv(n - len(b))
        if not c:
            raise SystemExit('the subscriber closed the connection')
        b += c
    return b
def field(k, v):
    b = ('%s=%s' % (k, v)).encode()
    return struct.pack('<I', len(b)) + b
def accept_subscriber():
    global conn
    conn, _ = tcp.accept()
    body = recv_exact(struct.unpack('<I', recv_exact(4))[0])
    fields, i = {}, 0
    while i < len(body):
        n = struct.unpack_from('<I', body, i)[0]
        k, v = body[i + 4:i + 4 + n].decode().split('=', 1)
        fields[k], i = v, i + 4 + n
    assert fields['md5sum'] == LaserScan._md5sum, fields
    reply = (field('callerid', name) + field('md5sum', LaserScan._md5sum) + field('type', LaserScan._type)
             + field('message_definition', LaserScan._full_text) + field('latching', '0'))
    conn.sendall(struct.pack('<I', len(reply)) + reply)
    print('connected', fields['callerid'], flush=True)
def huge():
    # The length prefix of a 100 MiB LaserScan and a few bytes of it; then the next connection.
    conn.sendall(struct.pack('<I', 100 << 20) + b'\0' * 16)
    accept_subscriber()
    return None
def reset():
    # An RST, as a crashed link or a cut cable gives, then the next subscriber connection.
    conn.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack('ii', 1, 0))
    conn.close()
    accept_subscriber()
    return None
accept_subscriber()

def valid(tag):
    m = LaserScan(angle_min=-1.0, angle_max=1.0, angle_increment=1.0, range_max=10.0, ranges=[1.0, 2.0, 3.0])
    m.header.frame_id = tag
    b = io.BytesIO()
    m.serialize(b)
    return b.getvalue()
def bad_len():
    b = struct.pack('<3I', 7, 0, 0) + struct.pack('<I', 5) + b'laser' + struct.pack('<7f', -1, 1, 1, 0, 0, 0, 10)
    b += struct.pack('<I', 0xFFFFFFFF)
    b += b'\0' * (60 - len(b))
    assert len(b) == 60
    return b
for k, stage in enumerate(stages):
    if k > 0:
        sys.stdin.readline()
    for item in stage.split(','):
        kind, _, tag = item.partition(':')
        kinds = {'valid': lambda: valid(tag), 'bad_len': bad_len, 'trailing': lambda: valid(tag) + b'\x01\x02\x03',
                 'reset': reset, 'huge': huge}
        frame = kinds[kind]()
        if frame is not None:
            conn.sendall(struct.pack('<I', len(frame)) + frame)
    print('sent', stage, flush=True)
sys.stdin.readline()
"#;

/// `(frame_id, ranges)` of every scan delivered, in order.
type Scans = Arc<Mutex<Vec<(String, Vec<f32>)>>>;

/// A node subscribed to a raw publisher's LaserScan topic: the publisher, the node and the
/// `(frame_id, ranges)` of every scan delivered.
struct ScanSetup {
    publisher: Peer,
    node: Arc<Node>,
    scans: Scans,
}

fn raw_publisher_and_subscriber(core: &Roscore, node_name: &str, topic: &str, stages: &[&str]) -> ScanSetup {
    let mut args = vec![core.uri.as_str(), "/raw_scan_publisher", topic];
    args.extend_from_slice(stages);
    let mut publisher = Peer::python(core, RAW_PUBLISHER, &args, "the raw LaserScan publisher");
    publisher.line("registered", PEER_TIMEOUT);
    let node = start_node(core, node_name);
    let scans: Scans = Arc::default();
    let s = scans.clone();
    node.subscribe::<LaserScan>(topic, move |m| s.lock().unwrap().push((m.header.frame_id, m.ranges)))
        .unwrap_or_else(|e| panic!("subscribing to {topic}: {e}"));
    let connected = publisher.line("connected", PEER_TIMEOUT);
    assert_eq!(connected, format!("connected {node_name}"), "the raw publisher saw another subscriber");
    ScanSetup { publisher, node, scans }
}

#[test]
fn array_length_beyond_the_frame_is_an_error_not_an_allocation() {
    let core = Roscore::start();
    let topic = "/robust/scan_bad_length";
    let mut s = raw_publisher_and_subscriber(&core, "/robust_scan_sub", topic, &["bad_len,valid:after_bad_length"]);
    s.publisher.line("sent", PEER_TIMEOUT);
    let stats = s.node.sub_stats(topic).expect("the node has stats for its subscription");
    // The valid scan comes after the bad one on the same connection: once it is delivered, the bad
    // one has been read (and the connection, and this process, survived it).
    wait_until(
        PEER_TIMEOUT,
        || format!("the valid scan after the bad one; stats {stats:?}"),
        || stats.received.load(Ordering::SeqCst) == 1,
    );
    assert_eq!(stats.malformed.load(Ordering::SeqCst), 1, "{stats:?}");
    let err = stats.last_error.lock().unwrap().clone().expect("the malformed scan left an error text");
    assert!(err.contains("sensor_msgs/LaserScan") && err.contains("ranges"), "{err}");
    assert!(err.contains(topic), "{err}");
    assert_eq!(*s.scans.lock().unwrap(), vec![("after_bad_length".to_string(), vec![1.0, 2.0, 3.0])]);
    assert!(!s.node.is_shutdown());
}

#[test]
fn malformed_messages_are_counted_and_reported() {
    let core = Roscore::start();
    let topic = "/robust/scan_trailing";
    let stages = ["valid:first", "trailing:garbage,valid:second", "bad_len,trailing:garbage,valid:third"];
    let mut s = raw_publisher_and_subscriber(&core, "/robust_report_sub", topic, &stages);
    let stats = s.node.sub_stats(topic).expect("the node has stats for its subscription");
    let delivered = |n: u64| {
        wait_until(
            PEER_TIMEOUT,
            || format!("{n} delivered scans; stats {stats:?}"),
            || stats.received.load(Ordering::SeqCst) == n,
        )
    };

    // A clean message: nothing counted, no error.
    s.publisher.line("sent valid:first", PEER_TIMEOUT);
    delivered(1);
    assert_eq!(stats.malformed.load(Ordering::SeqCst), 0);
    assert_eq!(*stats.last_error.lock().unwrap(), None);

    // A valid scan followed by 3 stray bytes in the same frame is malformed, not delivered.
    s.publisher.tell("next");
    s.publisher.line("sent trailing", PEER_TIMEOUT);
    delivered(2);
    assert_eq!(stats.malformed.load(Ordering::SeqCst), 1, "{stats:?}");
    let err = stats.last_error.lock().unwrap().clone().expect("an error text");
    assert!(err.contains("malformed sensor_msgs/LaserScan") && err.contains(topic), "{err}");
    assert!(err.contains("3 bytes left over"), "{err}");
    assert!(err.contains("(1 so far)"), "{err}");

    // Every one counts; the last error is kept.
    s.publisher.tell("next");
    s.publisher.line("sent bad_len", PEER_TIMEOUT);
    delivered(3);
    assert_eq!(stats.malformed.load(Ordering::SeqCst), 3, "{stats:?}");
    let err = stats.last_error.lock().unwrap().clone().expect("an error text");
    assert!(err.contains("3 bytes left over") && err.contains("(3 so far)"), "{err}");
    let tags: Vec<String> = s.scans.lock().unwrap().iter().map(|(t, _)| t.clone()).collect();
    assert_eq!(tags, ["first", "second", "third"]);
}

/// Regression (issue 27): a subscription whose connection was reset stayed down until the next
/// `publisherUpdate`; it is now connected again with roscpp's back-off, and delivery resumes.
#[test]
fn a_reset_subscription_connects_again() {
    let core = Roscore::start();
    let topic = "/robust/scan_reset";
    let stages = ["valid:before", "reset", "valid:after"];
    let mut s = raw_publisher_and_subscriber(&core, "/robust_reset_sub", topic, &stages);
    s.publisher.line("sent valid:before", PEER_TIMEOUT);
    let tags = |s: &ScanSetup| s.scans.lock().unwrap().iter().map(|(t, _)| t.clone()).collect::<Vec<_>>();
    wait_until(PEER_TIMEOUT, || format!("the first scan; got {:?}", tags(&s)), || tags(&s).len() == 1);
    s.publisher.tell("next");
    // The publisher sees the same subscriber connect again, with no publisherUpdate in between.
    assert_eq!(s.publisher.line("connected", PEER_TIMEOUT), "connected /robust_reset_sub");
    s.publisher.line("sent reset", PEER_TIMEOUT);
    s.publisher.tell("next");
    s.publisher.line("sent valid:after", PEER_TIMEOUT);
    wait_until(PEER_TIMEOUT, || format!("the scan after the reset; got {:?}", tags(&s)), || tags(&s).len() == 2);
    assert_eq!(tags(&s), ["before", "after"]);
}

/// A LaserScan claiming 100 MiB (within the 256 MiB frame limit, beyond the scan's) ends the
/// connection at its length prefix, naming the size; the subscription connects again and takes
/// the next scan.
#[test]
fn an_oversized_scan_is_refused_at_its_length() {
    let core = Roscore::start();
    let topic = "/robust/scan_huge";
    let stages = ["valid:before", "huge", "valid:after"];
    let mut s = raw_publisher_and_subscriber(&core, "/robust_huge_sub", topic, &stages);
    let stats = s.node.sub_stats(topic).expect("the node has stats for its subscription");
    s.publisher.line("sent valid:before", PEER_TIMEOUT);
    s.publisher.tell("next");
    assert_eq!(s.publisher.line("connected", PEER_TIMEOUT), "connected /robust_huge_sub");
    let err = stats.last_error.lock().unwrap().clone().expect("the refusal left an error text");
    assert!(err.contains(&format!("frame of {} bytes exceeds the limit", 100 << 20)), "{err}");
    s.publisher.line("sent huge", PEER_TIMEOUT);
    s.publisher.tell("next");
    s.publisher.line("sent valid:after", PEER_TIMEOUT);
    let tags = |s: &ScanSetup| s.scans.lock().unwrap().iter().map(|(t, _)| t.clone()).collect::<Vec<_>>();
    wait_until(PEER_TIMEOUT, || format!("the scan after the refusal; got {:?}", tags(&s)), || tags(&s).len() == 2);
    assert_eq!(tags(&s), ["before", "after"]);
}

// ---------------------------------------------------------------------------------------------
// Row 3: one idle TCP connection blocks every new subscriber.

#[test]
fn idle_connections_do_not_block_new_subscribers() {
    let core = Roscore::start();
    let node = start_node(&core, "/robust_idle");
    let topic = "/robust/idle_chatter";
    let publisher = node.advertise::<RosString>(topic, 4, false).expect("advertising");
    let _ticker = Ticker::start(publisher, Duration::from_millis(100));
    let (host, port) = request_topic(&node.uri(), "/robust_idler", topic).expect("requestTopic");

    // Four connections that never finish their header: two send nothing, two trickle a byte
    // every 300 ms (a timeout per read would never fire on those). Handshakes done one after
    // another with a 5 s timeout would keep the next subscriber waiting 20 s; without a
    // timeout, forever.
    let opened = Instant::now();
    let idle: Vec<TcpStream> =
        (0..4).map(|_| TcpStream::connect((host.as_str(), port)).expect("connecting to the TCPROS port")).collect();
    for s in &idle[2..] {
        let mut w = s.try_clone().expect("cloning a socket");
        std::thread::spawn(move || {
            let _ = w.write_all(&1000u32.to_le_bytes());
            let t0 = Instant::now();
            while t0.elapsed() < Duration::from_secs(30) && w.write_all(b"a").is_ok() {
                std::thread::sleep(Duration::from_millis(300));
            }
        });
    }
    let t0 = Instant::now();
    let (ok, out) = tool(&core, "rostopic", &["echo", "-n1", topic], Duration::from_secs(40));
    let took = t0.elapsed();
    assert!(ok && out.contains("data: \""), "rostopic echo failed:\n{out}");
    assert!(took < 2 * HANDSHAKE_TIMEOUT, "rostopic echo took {took:?} with idle connections open");

    // The idle and trickling connections are closed by the handshake deadline, not kept forever.
    for mut s in idle {
        let left = (HANDSHAKE_TIMEOUT + Duration::from_secs(5)).saturating_sub(opened.elapsed());
        s.set_read_timeout(Some(left.max(Duration::from_millis(1)))).unwrap();
        let mut b = [0u8; 1];
        match s.read(&mut b) {
            Ok(0) => {}
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => {}
            other => panic!("an idle connection is still open {:?} after it was opened: {other:?}", opened.elapsed()),
        }
    }
}

/// Whether the server has closed `s` (EOF or reset), waiting at most `wait`.
fn closed_by_peer(s: &mut TcpStream, wait: Duration) -> bool {
    s.set_read_timeout(Some(wait.max(Duration::from_millis(1)))).expect("setting a read timeout");
    let mut b = [0u8; 1];
    match s.read(&mut b) {
        Ok(0) => true,
        Err(e) => e.kind() == std::io::ErrorKind::ConnectionReset,
        Ok(_) => false,
    }
}

/// A flood of connections from one address that never send their header: those beyond
/// [`MAX_PENDING_HANDSHAKES_PER_HOST`] are closed at once (before any thread is started for
/// them); while the rest are held, a subscriber from another address completes its handshake
/// (with only the total cap, the flood of more than [`MAX_PENDING_HANDSHAKES`] would hold every
/// slot); the rest are closed at the handshake deadline, and the flooding address is served again.
#[test]
fn a_connection_flood_from_one_host_is_capped_and_others_are_served() {
    const EXTRA: usize = 32;
    let core = Roscore::start();
    let node = start_node(&core, "/robust_flood");
    let topic = "/robust/flood_chatter";
    let publisher = node.advertise::<RosString>(topic, 4, false).expect("advertising");
    let _ticker = Ticker::start(publisher, Duration::from_millis(100));
    let (host, port) = request_topic(&node.uri(), "/robust_flooder", topic).expect("requestTopic");
    let opened = Instant::now();
    let mut flood: Vec<Option<TcpStream>> = (0..MAX_PENDING_HANDSHAKES + EXTRA)
        .map(|_| Some(TcpStream::connect((host.as_str(), port)).expect("connecting to the TCPROS port")))
        .collect();
    let over = flood.len() - MAX_PENDING_HANDSHAKES_PER_HOST;
    // Closed before the handshake deadline could have closed any: the ones over the cap.
    let mut closed_early = 0;
    while opened.elapsed() < HANDSHAKE_TIMEOUT / 2 && closed_early < over {
        for slot in flood.iter_mut() {
            if slot.as_mut().is_some_and(|s| closed_by_peer(s, Duration::from_millis(1))) {
                *slot = None;
                closed_early += 1;
            }
        }
    }
    assert!(closed_early >= over, "{closed_early} of the {over} connections over the cap were closed at once");
    let (dispatch_pending, _) = node.open_connections();
    assert!(dispatch_pending <= MAX_PENDING_HANDSHAKES_PER_HOST, "{dispatch_pending} handshakes pending");

    // Another host is served while the flood holds its share.
    let out = core.run(PYTHON, &["tests/ros/other_host.py", "subscribe", &host, &port.to_string(), topic]);
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success() && text.starts_with("message "), "the subscriber from 127.0.0.2 failed:\n{text}");

    // The rest are closed by the handshake deadline, and the slots are free again.
    for s in flood.iter_mut().flatten() {
        let left = (HANDSHAKE_TIMEOUT + Duration::from_secs(10)).saturating_sub(opened.elapsed());
        assert!(closed_by_peer(s, left), "a connection without a header outlived the handshake deadline");
    }
    let (ok, out) = tool(&core, "rostopic", &["echo", "-n1", topic], Duration::from_secs(40));
    assert!(ok && out.contains("data: \""), "rostopic echo after the flood failed:\n{out}");
}

// ---------------------------------------------------------------------------------------------
// Row 4: one stalled subscriber stalls the topic for all (rosrust#211).

/// A subscriber that completes the TCPROS handshake (receive buffer 4 KB) and then never reads.
const STALLED_SUBSCRIBER: &str = r#"
import socket, struct, sys, xmlrpc.client
from std_msgs.msg import String
node_uri, topic = sys.argv[1:3]
code, msg, proto = xmlrpc.client.ServerProxy(node_uri).requestTopic('/stalled', topic, [['TCPROS']])
assert code == 1, msg
s = socket.socket()
s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
s.connect((proto[1], proto[2]))
def field(k, v):
    b = ('%s=%s' % (k, v)).encode()
    return struct.pack('<I', len(b)) + b
h = field('callerid', '/stalled') + field('topic', topic) + field('md5sum', String._md5sum) + field('type', String._type)
s.sendall(struct.pack('<I', len(h)) + h)
def recv_exact(n):
    b = b''
    while len(b) < n:
        c = s.recv(n - len(b))
        assert c, 'the publisher closed the connection'
        b += c
    return b
reply = recv_exact(struct.unpack('<I', recv_exact(4))[0])
assert b'error=' not in reply, reply
print('stalled', flush=True)
sys.stdin.readline()
"#;

/// A rospy subscriber printing the first 8 characters of every message and when it arrived.
const ROSPY_LISTENER: &str = r#"
import rospy, sys, time
from std_msgs.msg import String
rospy.init_node('big_listener', disable_signals=True)
cb = lambda m: print('got', m.data[:8], time.monotonic(), flush=True)
rospy.Subscriber(sys.argv[1], String, cb, buff_size=1 << 24)
print('subscribed', flush=True)
rospy.spin()
"#;

#[test]
fn a_stalled_subscriber_does_not_stall_the_others() {
    const SENT: usize = 80; // 4 s at 20 Hz
    const PERIOD: Duration = Duration::from_millis(50);
    let core = Roscore::start();
    let node = start_node(&core, "/robust_big");
    let topic = "/robust/big";
    let publisher = node.advertise::<RosString>(topic, 4, false).expect("advertising");

    let mut stalled = Peer::python(&core, STALLED_SUBSCRIBER, &[&node.uri(), topic], "the stalled subscriber");
    stalled.line("stalled", PEER_TIMEOUT);
    wait_until(PEER_TIMEOUT, || "the stalled subscriber's connection".into(), || publisher.num_subscribers() == 1);
    let mut listener = Peer::python(&core, ROSPY_LISTENER, &[topic], "the rospy listener");
    listener.line("subscribed", PEER_TIMEOUT);
    wait_until(PEER_TIMEOUT, || "the rospy listener's connection".into(), || publisher.num_subscribers() == 2);

    // 1 MB messages at 20 Hz. If publish blocked on the stalled subscriber (its kernel buffers
    // take a few messages, then its writes block), the loop would not finish.
    let body = "x".repeat(1 << 20);
    let t0 = Instant::now();
    for i in 0..SENT {
        let next = t0 + PERIOD * i as u32;
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        publisher.publish(&RosString { data: format!("{i:08}{body}") });
    }
    let took = t0.elapsed();
    let nominal = PERIOD * SENT as u32;
    assert!(took < 5 * nominal, "{SENT} publish calls took {took:?} (nominal {nominal:?})");
    assert!(publisher.dropped() > 0, "nothing was dropped for the stalled subscriber");

    // The rospy listener got most messages, from all through the run (not only before the
    // stalled subscriber's buffers filled), with no pause near the write timeout (which is what
    // waiting on the stalled subscriber would cost).
    let mut got = BTreeMap::new();
    let t1 = Instant::now();
    while got.len() < SENT * 9 / 10 && t1.elapsed() < Duration::from_secs(5) {
        for l in listener.drain() {
            let mut w = l.split(' ').skip(1);
            if let (Some(Ok(seq)), Some(Ok(t))) = (w.next().map(str::parse::<usize>), w.next().map(str::parse::<f64>)) {
                got.insert(seq, t);
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let second_half = got.keys().filter(|&&s| s >= SENT / 2).count();
    assert!(got.len() >= SENT / 2, "the rospy listener got {} of {SENT} messages: {got:?}", got.len());
    assert!(second_half >= SENT / 4, "the rospy listener got {second_half} of the last {} messages", SENT / 2);
    let pause = got.values().zip(got.values().skip(1)).map(|(a, b)| b - a).fold(0.0, f64::max);
    assert!(pause < WRITE_TIMEOUT.as_secs_f64() / 2.0, "the rospy listener waited {pause:.2} s between messages");

    // The stalled subscriber is cut off after the write timeout; the listener stays; the count of
    // dropped messages survives the subscriber.
    let dropped = publisher.dropped();
    wait_until(
        WRITE_TIMEOUT + Duration::from_secs(10),
        || "the stalled subscriber to be dropped".into(),
        || publisher.num_subscribers() == 1,
    );
    let late = publisher.publish(&RosString { data: format!("{SENT:08}") });
    assert_eq!(late, 1, "the rospy listener is no longer connected");
    listener.line(&format!("got {SENT:08}"), PEER_TIMEOUT);
    assert!(publisher.dropped() >= dropped, "dropped() went from {dropped} to {}", publisher.dropped());
    drop(stalled);
}

// ---------------------------------------------------------------------------------------------
// Row 5: no re-registration after a roscore restart.

#[test]
fn the_node_registers_again_after_a_master_restart() {
    let core = Roscore::start();
    let port = core.port;
    let name = "/robust_restart";
    let node = start_node(&core, name);
    let (out_topic, in_topic, service) = ("/robust/restart_out", "/robust/restart_in", "/robust/restart_srv");
    let publisher = node.advertise::<RosString>(out_topic, 4, false).expect("advertising");
    let _ticker = Ticker::start(publisher, Duration::from_millis(100));
    let received = Arc::new(Mutex::new(Vec::new()));
    let r = received.clone();
    node.subscribe::<RosString>(in_topic, move |m| r.lock().unwrap().push(m.data)).expect("subscribing");
    let calls = Arc::new(AtomicUsize::new(0));
    let c = calls.clone();
    node.advertise_service::<Empty>(service, move |_| {
        c.fetch_add(1, Ordering::SeqCst);
        Ok(EmptyResponse {})
    })
    .expect("advertising the service");

    drop(core);
    let core = Roscore::start_on(port);
    let master = MasterClient::new(&core.uri, "/robust_restart_check");
    assert!(master.lookup_node(name).is_err(), "the new master knows the node before it registered again");
    let registered = || {
        let Ok(st) = master.get_system_state() else { return false };
        let has =
            |list: &[(String, Vec<String>)], t: &str| list.iter().any(|(k, v)| k == t && v.iter().any(|n| n == name));
        has(&st.publishers, out_topic) && has(&st.subscribers, in_topic) && has(&st.services, service)
    };
    wait_until(Duration::from_secs(10), || format!("{name} to register with the new master"), registered);

    let info = core.run_ok("rostopic", &["info", out_topic]);
    assert!(info.contains(&format!(" * {name} ({})", node.uri())), "rostopic info {out_topic}:\n{info}");
    let (ok, echo) = tool(&core, "rostopic", &["echo", "-n1", out_topic], Duration::from_secs(30));
    assert!(ok && echo.contains("data: \""), "rostopic echo after the restart:\n{echo}");
    let _talker = Peer::spawn(
        &core,
        "rostopic",
        &["pub", "-r", "10", in_topic, "std_msgs/String", "data: after"],
        "rostopic pub",
    );
    wait_until(
        PEER_TIMEOUT,
        || format!("a message on {in_topic} after the restart"),
        || received.lock().unwrap().iter().any(|d| d == "after"),
    );
    core.run_ok("rosservice", &["call", service]);
    assert_eq!(calls.load(Ordering::SeqCst), 1, "rosservice call did not reach the handler");
}

// ---------------------------------------------------------------------------------------------
// Row 6: `rosnode info` fails (getBusInfo unimplemented).

#[test]
fn rosnode_info_ping_and_kill() {
    let core = Roscore::start();
    let name = "/robust_rosnode";
    let node = start_node(&core, name);
    let (out_topic, in_topic, service) = ("/robust/rn_out", "/robust/rn_in", "/robust/rn_srv");
    let publisher = node.advertise::<RosString>(out_topic, 4, false).expect("advertising");
    let p = publisher.clone();
    let _ticker = Ticker::start(publisher, Duration::from_millis(100));
    let stats = node.subscribe::<RosString>(in_topic, |_| {}).expect("subscribing");
    node.advertise_service::<Empty>(service, |_| Ok(EmptyResponse {})).expect("advertising the service");

    // One connection each way, with rospy peers.
    let _echo = Peer::spawn(&core, "rostopic", &["echo", out_topic], "rostopic echo");
    let _talker =
        Peer::spawn(&core, "rostopic", &["pub", "-r", "10", in_topic, "std_msgs/String", "data: hi"], "rostopic pub");
    wait_until(
        PEER_TIMEOUT,
        || "a rospy subscriber and a rospy publisher".into(),
        || p.num_subscribers() == 1 && stats.received.load(Ordering::SeqCst) > 0,
    );

    let info = core.run_ok("rosnode", &["info", name]);
    for want in [
        format!("Node [{name}]"),
        format!(" * {out_topic} [std_msgs/String]"),
        format!(" * {in_topic} [std_msgs/String]"),
        format!(" * {service}"),
        format!("contacting node {}", node.uri()),
        format!("Pid: {}", std::process::id()),
        format!(" * topic: {out_topic}\n    * to: /rostopic_"),
        format!(" * topic: {in_topic}\n    * to: /rostopic_"),
    ] {
        assert!(info.contains(&want), "rosnode info lacks {want:?}:\n{info}");
    }
    assert!(info.contains("* direction: outbound") && info.contains("* direction: inbound"), "{info}");
    assert_eq!(info.matches("* transport: TCPROS").count(), 2, "{info}");

    let ping = core.run_ok("rosnode", &["ping", "-c", "1", name]);
    assert!(ping.contains(&format!("xmlrpc reply from {}", node.uri())), "rosnode ping:\n{ping}");

    assert!(!node.is_shutdown());
    let kill = core.run_ok("rosnode", &["kill", name]);
    assert!(kill.contains(&format!("killing {name}")), "rosnode kill:\n{kill}");
    wait_until(Duration::from_secs(5), || "rosnode kill to shut the node down".into(), || node.is_shutdown());
}
