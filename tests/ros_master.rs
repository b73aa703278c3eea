//! ferrobase's master client and slave API against Debian's real ROS 1 master and tools:
//! registration seen by `rostopic` / `rosnode` (`info` uses getBusInfo, `ping` getPid), a
//! `publisherUpdate` from the master, Python's `xmlrpc.client` (keep-alive, multicall) on the slave
//! API, parameters both ways with `rosparam`, `paramUpdate`, `rosnode kill`, waiting for a master
//! that is not there, and re-registration after a master restart on the same port.

mod ros_common;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ferrobase::ros::xmlrpc::Value;
use ferrobase::ros::{from_yaml, to_yaml, MasterClient, MasterError};
use ferrobase::ros::{SlaveHandler, SlaveServer};
use ros_common::{free_port, wait_until, Roscore};

/// A node that publishes `/chatter` and subscribes to `/cmd`, and records what the slave API hands it.
#[derive(Default)]
struct TestNode {
    publisher_updates: Mutex<Vec<(String, Vec<String>)>>,
    param_updates: Mutex<Vec<(String, Value)>>,
    shutdowns: Mutex<Vec<String>>,
    /// `(caller_id, topic)` of every requestTopic.
    topic_requests: Mutex<Vec<(String, String)>>,
    /// The TCPROS port requestTopic answers for `/rosout`.
    rosout_port: Mutex<u16>,
}

impl SlaveHandler for TestNode {
    fn request_topic(&self, caller_id: &str, topic: &str) -> Result<(String, u16), String> {
        self.topic_requests.lock().unwrap().push((caller_id.into(), topic.into()));
        match topic {
            "/chatter" => Ok(("127.0.0.1".into(), 45678)),
            "/rosout" => Ok(("127.0.0.1".into(), *self.rosout_port.lock().unwrap())),
            _ => Err(format!("not a publisher of [{topic}]")),
        }
    }
    fn publisher_update(&self, topic: &str, publishers: Vec<String>) {
        self.publisher_updates.lock().unwrap().push((topic.into(), publishers));
    }
    fn bus_info(&self) -> Vec<(i32, String, String, String, String, bool)> {
        vec![
            (1, "/listener".into(), "o".into(), "TCPROS".into(), "/chatter".into(), true),
            (2, "/talker".into(), "i".into(), "TCPROS".into(), "/cmd".into(), true),
        ]
    }
    fn subscriptions(&self) -> Vec<(String, String)> {
        vec![("/cmd".into(), "std_msgs/String".into())]
    }
    fn publications(&self) -> Vec<(String, String)> {
        vec![("/chatter".into(), "std_msgs/String".into())]
    }
    fn shutdown(&self, reason: &str) {
        self.shutdowns.lock().unwrap().push(reason.into());
    }
    fn param_update(&self, key: &str, value: Value) {
        self.param_updates.lock().unwrap().push((key.into(), value));
    }
}

fn start_node(core: &Roscore) -> (Arc<TestNode>, SlaveServer) {
    let node = Arc::new(TestNode::default());
    let slave =
        SlaveServer::start("127.0.0.1:0", "127.0.0.1", &core.uri, node.clone()).expect("starting the slave API");
    (node, slave)
}

#[test]
fn registration_is_visible_to_rostopic_and_rosnode() {
    let core = Roscore::start();
    let (node, slave) = start_node(&core);
    let uri = slave.uri();
    let master = MasterClient::new(&core.uri, "/test_node");
    assert_eq!(master.register_publisher("/chatter", "std_msgs/String", &uri).unwrap(), Vec::<String>::new());
    assert_eq!(master.register_subscriber("/cmd", "std_msgs/String", &uri).unwrap(), Vec::<String>::new());

    // A second node publishing /cmd: the master tells /test_node through publisherUpdate, and the
    // second node's subscription to /chatter gets /test_node's URI back.
    let other_node = Arc::new(TestNode::default());
    let other = SlaveServer::start("127.0.0.1:0", "127.0.0.1", &core.uri, other_node).unwrap();
    let other_master = MasterClient::new(&core.uri, "/other_node");
    other_master.register_publisher("/cmd", "std_msgs/String", &other.uri()).unwrap();
    wait_until(
        Duration::from_secs(10),
        || "publisherUpdate from the master".into(),
        || node.publisher_updates.lock().unwrap().iter().any(|(t, p)| t == "/cmd" && p == &vec![other.uri()]),
    );
    assert_eq!(
        other_master.register_subscriber("/chatter", "std_msgs/String", &other.uri()).unwrap(),
        vec![uri.clone()]
    );

    assert_eq!(master.lookup_node("/test_node").unwrap(), uri);
    assert!(matches!(master.lookup_node("/nobody"), Err(MasterError::Error { .. })));
    assert_eq!(master.get_uri().unwrap(), master.get_uri().unwrap());
    let state = master.get_system_state().unwrap();
    assert!(state.publishers.contains(&("/chatter".into(), vec!["/test_node".into()])), "{state:?}");
    assert!(state.subscribers.iter().any(|(t, n)| t == "/cmd" && n.contains(&"/test_node".to_string())), "{state:?}");
    let topics = master.get_published_topics("").unwrap();
    assert!(topics.contains(&("/chatter".into(), "std_msgs/String".into())), "{topics:?}");
    assert!(master.get_topic_types().unwrap().contains(&("/cmd".into(), "std_msgs/String".into())));

    let list = core.run_ok("/usr/bin/rostopic", &["list"]);
    assert!(list.lines().any(|l| l == "/chatter") && list.lines().any(|l| l == "/cmd"), "{list}");
    let info = core.run_ok("/usr/bin/rostopic", &["info", "/chatter"]);
    assert!(info.contains("Type: std_msgs/String"), "{info}");
    assert!(info.contains(&format!("/test_node ({uri})")), "{info}");
    assert!(info.contains(&format!("/other_node ({})", other.uri())), "{info}");

    let nodes = core.run_ok("/usr/bin/rosnode", &["list"]);
    assert!(nodes.lines().any(|l| l == "/test_node"), "{nodes}");
    let info = core.run_ok("/usr/bin/rosnode", &["info", "/test_node"]);
    for want in [
        format!("Pid: {}", std::process::id()),
        " * /chatter [std_msgs/String]".into(),
        " * /cmd [std_msgs/String]".into(),
        " * topic: /chatter".into(),
        "    * direction: outbound".into(),
        " * topic: /cmd".into(),
        "    * direction: inbound".into(),
        "    * transport: TCPROS".into(),
    ] {
        assert!(info.contains(&want), "rosnode info lacks {want:?}:\n{info}");
    }
    let ping = core.run_ok("/usr/bin/rosnode", &["ping", "-c", "1", "/test_node"]);
    assert!(ping.contains(&format!("xmlrpc reply from {uri}")), "{ping}");

    // Python's xmlrpc.client (HTTP/1.1, one kept-alive connection for every call).
    let script = format!(
        r#"
import json, xmlrpc.client as x
p = x.ServerProxy("{uri}")
out = {{}}
out["pid"] = p.getPid("/py")
conn = p._ServerProxy__transport._connection[1]
out["bus"] = p.getBusInfo("/py")
out["tcp"] = p.requestTopic("/py", "/chatter", [["TCPROS"]])
out["udp"] = p.requestTopic("/py", "/chatter", [["UDPROS", "x", 1]])
out["unknown"] = p.requestTopic("/py", "/nope", [["TCPROS"]])
out["master"] = p.getMasterUri("/py")
out["pubs"] = p.getPublications("/py")
out["subs"] = p.getSubscriptions("/py")
out["stats"] = p.getBusStats("/py")
out["kept_alive"] = p._ServerProxy__transport._connection[1] is conn and conn.sock is not None
m = x.MultiCall(p)
m.getPid("/py")
m.getMasterUri("/py")
out["multi"] = list(m())
try:
    p.noSuchMethod("/py")
    out["fault"] = None
except x.Fault as f:
    out["fault"] = [f.faultCode, f.faultString]
print(json.dumps(out))
"#
    );
    let out = core.python(&script);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap_or_else(|e| panic!("{e}: {stdout}"));
    let pid = std::process::id();
    assert_eq!(v["pid"], serde_json::json!([1, "", pid]));
    assert_eq!(v["bus"][2][0][2], "o");
    assert_eq!(v["tcp"], serde_json::json!([1, "ready on 127.0.0.1:45678", ["TCPROS", "127.0.0.1", 45678]]));
    assert_eq!(v["udp"][0], 0);
    assert_eq!(v["unknown"][0], -1);
    assert_eq!(v["master"][2], core.uri.as_str());
    assert_eq!(v["pubs"][2], serde_json::json!([["/chatter", "std_msgs/String"]]));
    assert_eq!(v["subs"][2], serde_json::json!([["/cmd", "std_msgs/String"]]));
    assert_eq!(v["stats"][2], serde_json::json!([[], [], []]));
    assert_eq!(v["kept_alive"], true, "{stdout}");
    assert_eq!(v["multi"], serde_json::json!([[1, "", pid], [1, "", core.uri]]));
    assert_eq!(v["fault"][0], -32601);

    assert_eq!(master.unregister_publisher("/chatter", &uri).unwrap(), 1);
    assert_eq!(master.unregister_publisher("/chatter", &uri).unwrap(), 0);
    assert_eq!(master.unregister_subscriber("/cmd", &uri).unwrap(), 1);
    master.register_service("/test_node/srv", "rosrpc://127.0.0.1:45679", &uri).unwrap();
    assert_eq!(master.lookup_service("/test_node/srv").unwrap(), "rosrpc://127.0.0.1:45679");
    assert_eq!(master.unregister_service("/test_node/srv", "rosrpc://127.0.0.1:45679").unwrap(), 1);
    assert!(matches!(master.lookup_service("/test_node/srv"), Err(MasterError::Error { .. })));
}

#[test]
fn parameters_with_rosparam() {
    let core = Roscore::start();
    let (node, slave) = start_node(&core);
    let master = MasterClient::new(&core.uri, "/test_node");

    core.run_ok("/usr/bin/rosparam", &["set", "/cli/answer", "42"]);
    core.run_ok("/usr/bin/rosparam", &["set", "/cli/list", "[1, 2.5, x, true]"]);
    assert_eq!(master.get_param("/cli/answer").unwrap(), Value::Int(42));
    assert_eq!(
        master.get_param("/cli/list").unwrap(),
        Value::Array(vec![Value::Int(1), Value::Double(2.5), Value::from("x"), Value::Bool(true)])
    );

    let nested = Value::Struct(vec![
        ("a".into(), Value::Int(1)),
        (
            "b".into(),
            Value::Struct(vec![
                ("c".into(), Value::from("x & <y>")),
                ("d".into(), Value::Array(vec![Value::Double(1.5), Value::Bool(false)])),
            ]),
        ),
        ("e".into(), Value::Double(-0.25)),
    ]);
    master.set_param("/ferro/nested", &nested).unwrap();
    let shown: ferrobase::params::Value =
        ferrobase::params::from_str(&core.run_ok("/usr/bin/rosparam", &["get", "/ferro/nested"])).unwrap();
    assert_eq!(shown, to_yaml(&nested));
    // A whole namespace comes back as a struct.
    let ns = master.get_param("/ferro").unwrap();
    assert_eq!(to_yaml(&ns)["nested"]["b"]["c"], ferrobase::params::Value::from("x & <y>"));
    // From YAML text (as ferrobase's parameter files are read) to the master and back.
    let yaml: ferrobase::params::Value =
        ferrobase::params::from_str("plugins: [{name: static, type: 'costmap_2d::StaticLayer'}]\nresolution: 0.05\n")
            .unwrap();
    master.set_param("/ferro/costmap", &from_yaml(&yaml)).unwrap();
    assert_eq!(to_yaml(&master.get_param("/ferro/costmap").unwrap()), yaml);

    assert!(master.has_param("/ferro/nested/b/c").unwrap());
    assert!(!master.has_param("/ferro/nope").unwrap());
    let names = master.get_param_names().unwrap();
    for want in ["/cli/answer", "/ferro/nested/a", "/ferro/nested/b/c", "/ferro/costmap/resolution"] {
        assert!(names.iter().any(|n| n == want), "{want} not in {names:?}");
    }
    let deep = MasterClient::new(&core.uri, "/ferro/sub/node");
    assert_eq!(deep.search_param("nested").unwrap(), Some("/ferro/nested".into()));
    assert_eq!(deep.search_param("absent").unwrap(), None);
    assert!(matches!(deep.search_param("~priv"), Err(MasterError::InvalidArgument { .. })));
    match master.get_param("/ferro/nope") {
        Err(e @ MasterError::Error { .. }) => assert!(e.to_string().contains("is not set"), "{e}"),
        other => panic!("{other:?}"),
    }
    master.delete_param("/cli/answer").unwrap();
    assert!(!master.has_param("/cli/answer").unwrap());
    assert!(matches!(master.delete_param("/cli/answer"), Err(MasterError::Error { .. })));

    // paramUpdate: subscribe, change it from the command line, the handler hears of it.
    assert_eq!(master.subscribe_param(&slave.uri(), "/watched").unwrap(), Value::Struct(vec![]));
    core.run_ok("/usr/bin/rosparam", &["set", "/watched", "5"]);
    wait_until(
        Duration::from_secs(10),
        || "paramUpdate".into(),
        || node.param_updates.lock().unwrap().iter().any(|(k, v)| k == "/watched" && *v == Value::Int(5)),
    );
    assert_eq!(master.unsubscribe_param(&slave.uri(), "/watched").unwrap(), 1);
}

/// roscpp's XML-RPC client (xmlrpcpp, in Debian's C++ `rosout` node) on the slave API: rosout
/// subscribes to `/rosout`, the master hands it this node's URI, rosout calls requestTopic and then
/// opens a TCPROS connection to the endpoint it read from the answer.
#[test]
fn roscpp_rosout_reads_request_topic() {
    const ROSOUT: &str = "/usr/lib/rosout/rosout";
    if !std::path::Path::new(ROSOUT).exists() {
        panic!("{ROSOUT} is missing: run scripts/setup.sh (it installs Debian's ROS 1 packages)");
    }
    let core = Roscore::start();
    let (node, slave) = start_node(&core);
    let tcpros = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    *node.rosout_port.lock().unwrap() = tcpros.local_addr().unwrap().port();
    let master = MasterClient::new(&core.uri, "/test_node");
    master.register_publisher("/rosout", "rosgraph_msgs/Log", &slave.uri()).unwrap();

    let mut cmd = std::process::Command::new(ROSOUT);
    core.ros_env(&mut cmd);
    cmd.stdin(std::process::Stdio::null()).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null());
    struct Kill(std::process::Child);
    impl Drop for Kill {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
    let _rosout = Kill(cmd.spawn().expect("starting rosout"));

    // The TCPROS connection rosout opens carries its connection header (callerid, topic, …).
    tcpros.set_nonblocking(true).unwrap();
    let t0 = Instant::now();
    let mut conn = loop {
        match tcpros.accept() {
            Ok((c, _)) => break c,
            Err(_) if t0.elapsed() < Duration::from_secs(15) => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => panic!(
                "rosout never connected to the endpoint of requestTopic ({e}); requests: {:?}",
                node.topic_requests.lock().unwrap()
            ),
        }
    };
    conn.set_nonblocking(false).unwrap();
    conn.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let mut header = Vec::new();
    let mut buf = [0u8; 4096];
    while !String::from_utf8_lossy(&header).contains("topic=/rosout") {
        match std::io::Read::read(&mut conn, &mut buf) {
            Ok(0) | Err(_) => panic!("no TCPROS header from rosout: {:?}", String::from_utf8_lossy(&header)),
            Ok(n) => header.extend_from_slice(&buf[..n]),
        }
    }
    assert!(String::from_utf8_lossy(&header).contains("callerid=/rosout"));
    assert!(node.topic_requests.lock().unwrap().contains(&("/rosout".into(), "/rosout".into())));
}

#[test]
fn rosnode_kill_reaches_the_handler() {
    let core = Roscore::start();
    let (node, slave) = start_node(&core);
    let master = MasterClient::new(&core.uri, "/kill_me");
    master.register_publisher("/chatter", "std_msgs/String", &slave.uri()).unwrap();
    let out = core.run_ok("/usr/bin/rosnode", &["kill", "/kill_me"]);
    assert!(out.contains("killed"), "{out}");
    let reasons = node.shutdowns.lock().unwrap().clone();
    assert_eq!(reasons.len(), 1, "{reasons:?}");
    assert!(reasons[0].contains("user request"), "{reasons:?}");
}

#[test]
fn wait_for_master_logs_and_times_out() {
    let port = free_port();
    let master = MasterClient::new(format!("http://127.0.0.1:{port}/"), "/lonely");
    let mut logs = Vec::new();
    let t0 = Instant::now();
    let err = master.wait_for_master(Some(Duration::from_millis(4000)), |m| logs.push(m.to_string())).unwrap_err();
    let waited = t0.elapsed();
    assert!(matches!(err, MasterError::Unreachable { .. }), "{err}");
    assert!(err.to_string().contains(&format!("http://127.0.0.1:{port}/")), "{err}");
    assert!(waited >= Duration::from_millis(4000) && waited < Duration::from_millis(6500), "{waited:?}");
    assert_eq!(logs.len(), 2, "one message at once, one after 3 s: {logs:?}");
    for l in &logs {
        assert!(l.starts_with(&format!("waiting for the ROS master at http://127.0.0.1:{port}/")), "{l}");
    }
    // Other calls fail with a transport error naming the method.
    let e = master.get_param("/x").unwrap_err();
    assert!(e.is_transport() && e.to_string().contains("getParam"), "{e}");
}

#[test]
fn re_registration_after_a_master_restart() {
    let core = Roscore::start();
    let port = core.port;
    let (_node, slave) = start_node(&core);
    let uri = slave.uri();
    let master = MasterClient::new(&core.uri, "/restart_node").with_timeout(Duration::from_secs(2));
    master.register_publisher("/chatter", "std_msgs/String", &uri).unwrap();
    master.set_param("/restart_node/p", &Value::Int(1)).unwrap();
    drop(core);

    assert!(master.register_publisher("/chatter", "std_msgs/String", &uri).unwrap_err().is_transport());
    // A new master comes up on the same port a second later; wait_for_master bridges the gap.
    let restarted = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_secs(1));
        Roscore::start_on(port)
    });
    let mut logs = Vec::new();
    let got = master.wait_for_master(Some(Duration::from_secs(25)), |m| logs.push(m.to_string())).unwrap();
    let core = restarted.join().expect("restarting the master");
    assert!(got.contains(&port.to_string()), "{got}");
    assert!(logs.first().is_some_and(|l| l.starts_with("waiting for the ROS master at")), "{logs:?}");
    assert!(logs.last().is_some_and(|l| l.contains("is up")), "{logs:?}");

    // The new master knows nothing of the node (nor its parameters) until it re-registers.
    assert!(matches!(master.lookup_node("/restart_node"), Err(MasterError::Error { .. })));
    assert!(!master.has_param("/restart_node/p").unwrap());
    assert_eq!(master.register_publisher("/chatter", "std_msgs/String", &uri).unwrap(), Vec::<String>::new());
    assert_eq!(master.lookup_node("/restart_node").unwrap(), uri);
    let info = core.run_ok("/usr/bin/rostopic", &["info", "/chatter"]);
    assert!(info.contains(&format!("/restart_node ({uri})")), "{info}");
}
