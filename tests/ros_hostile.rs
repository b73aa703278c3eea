//! Hostile peers against a ferrobase node (issue 27), with a real rosmaster: floods of TCPROS
//! connections, of XML-RPC connections and of `publisherUpdate` URIs. Each has its expected
//! outcome (what is over a cap is closed at once; a peer on another address is still served:
//! a TCPROS subscriber and the slave API's `getPid`) and the process's threads, file descriptors
//! and RSS are sampled from `/proc` and bounded by the caps. One test in this binary, so that
//! nothing else runs in the process while it samples.

mod ros_common;

use std::net::TcpStream;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use ferrobase::ros::msgs::sensor_msgs::LaserScan;
use ferrobase::ros::msgs::std_msgs::String as RosString;
use ferrobase::ros::xmlrpc::{self, Value, MAX_CONNECTIONS_PER_HOST, SERVER_IO_TIMEOUT};
use ferrobase::ros::{request_topic, Node, RosArgs, MAX_PUBLISHERS_PER_TOPIC};
use ferrobase::ros::{HANDSHAKE_TIMEOUT, MAX_PENDING_HANDSHAKES_PER_HOST};
use ros_common::{wait_until, Roscore, PYTHON};

/// Threads the test itself and the node's fixed threads may add beside what a flood is allowed.
const SLACK_THREADS: usize = 16;
/// File descriptors likewise.
const SLACK_FDS: usize = 32;

/// What `/proc` says about this process.
#[derive(Debug, Clone, Copy)]
struct Sample {
    threads: usize,
    fds: usize,
    rss_kib: u64,
}

fn sample() -> Sample {
    let count = |dir: &str| std::fs::read_dir(dir).unwrap_or_else(|e| panic!("reading {dir}: {e}")).count();
    let status = std::fs::read_to_string("/proc/self/status").expect("reading /proc/self/status");
    let rss_kib = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmRSS in /proc/self/status");
    Sample { threads: count("/proc/self/task"), fds: count("/proc/self/fd"), rss_kib }
}

/// Runs `tests/ros/other_host.py` (a peer bound to 127.0.0.2); its stdout, or a panic with why.
fn other_host(core: &Roscore, args: &[&str]) -> String {
    let mut a = vec!["tests/ros/other_host.py"];
    a.extend_from_slice(args);
    let out = core.run(PYTHON, &a);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "other_host.py {args:?} failed:\n{stdout}{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

/// `getPid` from another address answers this process's pid; returns the seconds it took.
fn get_pid_from_another_host(core: &Roscore, node: &Node) -> f64 {
    let out = other_host(core, &["getpid", &node.uri()]);
    let mut w = out.split_whitespace();
    assert_eq!(w.next(), Some("pid"), "{out}");
    assert_eq!(w.next().and_then(|p| p.parse::<u32>().ok()), Some(std::process::id()), "{out}");
    w.next().and_then(|s| s.parse().ok()).unwrap_or_else(|| panic!("no time in {out:?}"))
}

fn connect_many(host: &str, port: u16, n: usize) -> Vec<TcpStream> {
    (0..n)
        .map(|_| TcpStream::connect((host, port)).unwrap_or_else(|e| panic!("connecting to {host}:{port}: {e}")))
        .collect()
}

#[test]
fn hostile_peers_neither_exhaust_nor_wedge_a_node() {
    let core = Roscore::start();
    let args = RosArgs {
        master: Some(core.uri.clone()),
        host: Some("127.0.0.1".into()),
        name: Some("/hostile".into()),
        ..Default::default()
    };
    let node = Node::init("/hostile", &args).unwrap_or_else(|e| panic!("starting the node: {e}"));
    let topic = "/hostile/chatter";
    let publisher = node.advertise::<RosString>(topic, 4, false).expect("advertising");
    let stop = Arc::new(AtomicBool::new(false));
    let ticker = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                publisher.publish(&RosString { data: "tick".into() });
                std::thread::sleep(Duration::from_millis(50));
            }
        })
    };
    let scan_topic = "/hostile/scan";
    node.subscribe::<LaserScan>(scan_topic, |_| {}).expect("subscribing");
    let (host, port) = request_topic(&node.uri(), "/hostile_probe", topic).expect("requestTopic");
    let base = sample();
    println!("baseline: {base:?}");

    // 1. TCPROS: connections that never send their header. Those over the per-host share are
    //    closed before a thread is started for them; the rest at the handshake deadline.
    const TCPROS_FLOOD: usize = 1000;
    let flood = connect_many(&host, port, TCPROS_FLOOD);
    let subscribed = other_host(&core, &["subscribe", &host, &port.to_string(), topic]);
    assert!(subscribed.starts_with("message "), "{subscribed}");
    let took = get_pid_from_another_host(&core, &node);
    let during = sample();
    println!("TCPROS flood of {TCPROS_FLOOD}: {during:?}, getPid from another host in {took:.4} s");
    assert!(
        during.threads <= base.threads + MAX_PENDING_HANDSHAKES_PER_HOST + SLACK_THREADS,
        "{} threads during the flood, {} before",
        during.threads,
        base.threads
    );
    // The flood's own client sockets are in this process too.
    let node_fds = during.fds.saturating_sub(base.fds + TCPROS_FLOOD);
    assert!(node_fds <= MAX_PENDING_HANDSHAKES_PER_HOST + SLACK_FDS, "{node_fds} more descriptors in the node");
    let (pending, _) = node.open_connections();
    assert!(pending <= MAX_PENDING_HANDSHAKES_PER_HOST, "{pending} handshakes pending");
    drop(flood);
    wait_until(
        HANDSHAKE_TIMEOUT * 3,
        || format!("the flood's handshakes to end: {:?}, {:?}", node.open_connections(), sample()),
        || node.open_connections().0 == 0 && sample().threads <= base.threads + SLACK_THREADS,
    );

    // 2. XML-RPC: idle connections to the slave API. Those over the per-host share are answered
    //    503 at once; another address is still served.
    const XMLRPC_FLOOD: usize = 400;
    let slave = xmlrpc::HttpUri::parse(&node.uri()).expect("the slave URI");
    let flood = connect_many(&slave.host, slave.port, XMLRPC_FLOOD);
    let took = get_pid_from_another_host(&core, &node);
    let during = sample();
    println!("XML-RPC flood of {XMLRPC_FLOOD}: {during:?}, getPid from another host in {took:.4} s");
    assert!(
        during.threads <= base.threads + MAX_CONNECTIONS_PER_HOST + SLACK_THREADS,
        "{} threads during the flood, {} before",
        during.threads,
        base.threads
    );
    // Each served connection holds two: its socket and the clone kept to wake it at shutdown.
    let node_fds = during.fds.saturating_sub(base.fds + XMLRPC_FLOOD);
    assert!(node_fds <= 2 * MAX_CONNECTIONS_PER_HOST + SLACK_FDS, "{node_fds} more descriptors in the node");
    drop(flood);
    wait_until(
        SERVER_IO_TIMEOUT * 3,
        || format!("the idle XML-RPC connections to close: {:?}", sample()),
        || sample().threads <= base.threads + SLACK_THREADS,
    );

    // 3. publisherUpdate naming thousands of publishers (none reachable): at most
    //    MAX_PUBLISHERS_PER_TOPIC are tried, each on one thread with back-off.
    const URIS: usize = 5000;
    let uris: Vec<Value> = (0..URIS).map(|i| Value::Str(format!("http://127.0.0.1:1/{i}"))).collect();
    let update = |uris: Vec<Value>| {
        let params = [Value::from("/master"), Value::from(scan_topic), Value::Array(uris)];
        let r =
            xmlrpc::call(&node.uri(), "publisherUpdate", &params, Duration::from_secs(10)).expect("publisherUpdate");
        assert_eq!(r.as_array().and_then(|a| a.first()).and_then(Value::as_i32), Some(1), "{r:?}");
    };
    update(uris);
    let took = get_pid_from_another_host(&core, &node);
    let during = sample();
    println!("publisherUpdate of {URIS} URIs: {during:?}, getPid from another host in {took:.4} s");
    assert!(
        during.threads <= base.threads + MAX_PUBLISHERS_PER_TOPIC + SLACK_THREADS,
        "{} threads after the update, {} before",
        during.threads,
        base.threads
    );
    update(Vec::new());
    wait_until(
        Duration::from_secs(30),
        || format!("the subscription threads to stop: {:?}", sample()),
        || sample().threads <= base.threads + SLACK_THREADS,
    );

    let end = sample();
    println!("end: {end:?} (RSS {:+} KiB)", end.rss_kib as i64 - base.rss_kib as i64);
    assert!(end.rss_kib <= base.rss_kib + (64 << 10), "RSS grew from {} to {} KiB", base.rss_kib, end.rss_kib);
    stop.store(true, Ordering::Relaxed);
    let _ = ticker.join();
}
