//! The node's slave API: the XML-RPC server the master and other nodes call (`requestTopic`,
//! `publisherUpdate`, `paramUpdate`, `shutdown`, `getBusInfo`, `getPid`, …), answering from a
//! [`SlaveHandler`] that the node layer implements.
//!
//! Every method of the ROS 1 slave API is served (<http://wiki.ros.org/ROS/Slave_API>). Answers
//! are ROS's `[code, statusMessage, value]`; a call with the wrong number or types of arguments is
//! answered `[-1, "…", 0]` (as rospy's validators do) and an unknown method is an XML-RPC fault.

use std::io;
use std::sync::Arc;

use super::master::canonicalize_name;
use super::xmlrpc::{Handler, Server, Value, FAULT_METHOD_NOT_FOUND};

/// What the slave API asks of the node.
///
/// Methods are called from the server's connection threads, possibly concurrently, and the answer
/// waits for them: they must return promptly (hand long work to another thread).
pub trait SlaveHandler: Send + Sync + 'static {
    /// TCPROS endpoint for a topic this node publishes; Err(message) if not published.
    fn request_topic(&self, caller_id: &str, topic: &str) -> Result<(String, u16), String>;
    /// The master's current publisher list for a topic this node subscribes to.
    fn publisher_update(&self, topic: &str, publishers: Vec<String>);
    /// One entry per connection: (connection id, destination/caller id, direction "i"/"o",
    /// transport "TCPROS", topic, connected).
    fn bus_info(&self) -> Vec<(i32, String, String, String, String, bool)>;
    /// `(topic, type)` of every subscription.
    fn subscriptions(&self) -> Vec<(String, String)>;
    /// `(topic, type)` of every publication.
    fn publications(&self) -> Vec<(String, String)>;
    /// The master or a tool asked this node to shut down.
    fn shutdown(&self, reason: &str);
    /// A subscribed parameter changed (`key` canonical, without the trailing `/` rosmaster sends).
    fn param_update(&self, key: &str, value: Value);
}

/// The node's slave API server.
#[derive(Debug)]
pub struct SlaveServer {
    server: Server,
    uri: String,
}

impl SlaveServer {
    /// Binds `bind_addr` (e.g. `0.0.0.0:0`) and serves the slave API; the node's URI advertises
    /// `advertise_host` and the bound port. `master_uri` is what `getMasterUri` answers.
    pub fn start(
        bind_addr: &str,
        advertise_host: &str,
        master_uri: &str,
        handler: Arc<dyn SlaveHandler>,
    ) -> io::Result<SlaveServer> {
        let master_uri = master_uri.to_string();
        let h: Handler =
            Arc::new(move |method: &str, params: Vec<Value>| dispatch(&*handler, &master_uri, method, params));
        let server = Server::bind(bind_addr, h)?;
        let host = if advertise_host.contains(':') && !advertise_host.starts_with('[') {
            format!("[{advertise_host}]")
        } else {
            advertise_host.to_string()
        };
        let uri = format!("http://{host}:{}/", server.port());
        Ok(SlaveServer { server, uri })
    }

    /// `http://host:port/`, the node's `caller_api`.
    pub fn uri(&self) -> String {
        self.uri.clone()
    }

    /// The bound port.
    pub fn port(&self) -> u16 {
        self.server.port()
    }

    /// Stops the server (also on drop); safe to call from a handler method.
    pub fn shutdown(&self) {
        self.server.shutdown();
    }
}

fn ok(message: &str, value: Value) -> Value {
    Value::Array(vec![Value::Int(1), Value::Str(message.to_string()), value])
}

fn answer(code: i32, message: String, value: Value) -> Value {
    Value::Array(vec![Value::Int(code), Value::Str(message), value])
}

fn pairs(list: Vec<(String, String)>) -> Value {
    Value::Array(list.into_iter().map(|(a, b)| Value::Array(vec![Value::Str(a), Value::Str(b)])).collect())
}

/// The argument list of `method` if it matches `shape` (`'s'` string, `'a'` array, `'*'` any),
/// with at most `optional` trailing arguments missing; else the ROS-style error answer.
fn check_args(method: &str, params: &[Value], shape: &str, optional: usize) -> Result<(), Value> {
    let n = shape.len();
    if params.len() > n || params.len() + optional < n {
        return Err(answer(
            -1,
            format!("Error: bad call arity: {method} takes {} arguments, got {}", n - optional, params.len()),
            Value::Int(0),
        ));
    }
    for (i, (p, want)) in params.iter().zip(shape.chars()).enumerate() {
        let fits = match want {
            's' => matches!(p, Value::Str(_)),
            'a' => matches!(p, Value::Array(_)),
            _ => true,
        };
        if !fits {
            let kind = if want == 's' { "a string" } else { "an array" };
            return Err(answer(
                -1,
                format!("Error: argument {} of {method} must be {kind}, not a {}", i + 1, p.kind()),
                Value::Int(0),
            ));
        }
    }
    Ok(())
}

fn str_arg(params: &[Value], i: usize) -> &str {
    params.get(i).and_then(Value::as_str).unwrap_or("")
}

fn dispatch(h: &dyn SlaveHandler, master_uri: &str, method: &str, params: Vec<Value>) -> Result<Value, (i32, String)> {
    let shape = match method {
        "getBusStats" | "getBusInfo" | "getMasterUri" | "getPid" | "getSubscriptions" | "getPublications" => ("s", 0),
        "shutdown" => ("ss", 1),
        "paramUpdate" => ("ss*", 0),
        "publisherUpdate" => ("ssa", 0),
        "requestTopic" => ("ssa", 0),
        _ => return Err((FAULT_METHOD_NOT_FOUND, format!("method \"{method}\" is not supported by this node"))),
    };
    if let Err(a) = check_args(method, &params, shape.0, shape.1) {
        return Ok(a);
    }
    let caller_id = str_arg(&params, 0);
    Ok(match method {
        // Statistics are not collected: the three lists (publish, subscribe, service) are empty.
        "getBusStats" => ok(
            "bus statistics are not collected",
            Value::Array(vec![Value::Array(vec![]), Value::Array(vec![]), Value::Array(vec![])]),
        ),
        "getBusInfo" => {
            let info = h
                .bus_info()
                .into_iter()
                .map(|(id, dest, dir, transport, topic, connected)| {
                    Value::Array(vec![
                        Value::Int(id),
                        Value::Str(dest),
                        Value::Str(dir),
                        Value::Str(transport),
                        Value::Str(topic),
                        Value::Bool(connected),
                    ])
                })
                .collect();
            ok("bus info", Value::Array(info))
        }
        "getMasterUri" => ok("", Value::Str(master_uri.to_string())),
        "shutdown" => {
            let msg = str_arg(&params, 1);
            h.shutdown(&format!("external shutdown request from [{caller_id}]: {msg}"));
            ok("shutdown", Value::Int(0))
        }
        "getPid" => ok("", Value::Int(i32::try_from(std::process::id()).unwrap_or(i32::MAX))),
        "getSubscriptions" => ok("subscriptions", pairs(h.subscriptions())),
        "getPublications" => ok("publications", pairs(h.publications())),
        "paramUpdate" => {
            let key = canonicalize_name(str_arg(&params, 1));
            let value = params.into_iter().nth(2).unwrap_or(Value::Nil);
            h.param_update(&key, value);
            ok("", Value::Int(0))
        }
        "publisherUpdate" => {
            let topic = str_arg(&params, 1).to_string();
            let list = params.get(2).and_then(Value::as_array).unwrap_or(&[]);
            let mut uris = Vec::with_capacity(list.len());
            for u in list {
                match u.as_str() {
                    Some(s) => uris.push(s.to_string()),
                    None => {
                        return Ok(answer(
                            -1,
                            format!("Error: publisherUpdate: a publisher URI is a {}, not a string", u.kind()),
                            Value::Int(0),
                        ))
                    }
                }
            }
            h.publisher_update(&topic, uris);
            ok("", Value::Int(0))
        }
        "requestTopic" => {
            let topic = str_arg(&params, 1);
            let protocols = params.get(2).and_then(Value::as_array).unwrap_or(&[]);
            let offered = protocols
                .iter()
                .any(|p| p.as_array().and_then(|a| a.first()).and_then(Value::as_str) == Some("TCPROS"));
            if !offered {
                let asked: Vec<String> = protocols
                    .iter()
                    .map(|p| match p.as_array().and_then(|a| a.first()).and_then(Value::as_str) {
                        Some(s) => s.to_string(),
                        None => format!("<{}>", p.kind()),
                    })
                    .collect();
                return Ok(answer(
                    0,
                    format!(
                        "no supported protocol implementations: this node offers TCPROS only, asked for [{}]",
                        asked.join(", ")
                    ),
                    Value::Array(vec![]),
                ));
            }
            match h.request_topic(caller_id, topic) {
                Ok((host, port)) => ok(
                    &format!("ready on {host}:{port}"),
                    Value::Array(vec![Value::Str("TCPROS".into()), Value::Str(host), Value::Int(i32::from(port))]),
                ),
                Err(msg) => answer(-1, msg, Value::Array(vec![])),
            }
        }
        _ => return Err((FAULT_METHOD_NOT_FOUND, format!("method \"{method}\" is not supported by this node"))),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::master::ros_result;
    use crate::ros::xmlrpc::{call, XmlRpcError};
    use std::sync::Mutex;
    use std::time::Duration;

    #[derive(Default)]
    struct Node {
        log: Mutex<Vec<String>>,
    }

    impl SlaveHandler for Node {
        fn request_topic(&self, _caller_id: &str, topic: &str) -> Result<(String, u16), String> {
            if topic == "/out" {
                Ok(("127.0.0.1".into(), 4242))
            } else {
                Err(format!("not a publisher of [{topic}]"))
            }
        }
        fn publisher_update(&self, topic: &str, publishers: Vec<String>) {
            self.log.lock().unwrap().push(format!("pu {topic} {}", publishers.join(",")));
        }
        fn bus_info(&self) -> Vec<(i32, String, String, String, String, bool)> {
            vec![(3, "/peer".into(), "o".into(), "TCPROS".into(), "/out".into(), true)]
        }
        fn subscriptions(&self) -> Vec<(String, String)> {
            vec![("/in".into(), "std_msgs/String".into())]
        }
        fn publications(&self) -> Vec<(String, String)> {
            vec![("/out".into(), "std_msgs/String".into())]
        }
        fn shutdown(&self, reason: &str) {
            self.log.lock().unwrap().push(format!("shutdown {reason}"));
        }
        fn param_update(&self, key: &str, value: Value) {
            self.log.lock().unwrap().push(format!("param {key} {value:?}"));
        }
    }

    #[test]
    fn every_slave_method() {
        let node = Arc::new(Node::default());
        let srv = SlaveServer::start("127.0.0.1:0", "127.0.0.1", "http://m:1/", node.clone()).unwrap();
        assert_eq!(srv.uri(), format!("http://127.0.0.1:{}/", srv.port()));
        let uri = srv.uri();
        let t = Duration::from_secs(5);
        let c = |m: &str, p: &[Value]| call(&uri, m, p, t).unwrap();
        let me = Value::from("/tester");
        let v = ros_result("getPid", c("getPid", std::slice::from_ref(&me))).unwrap();
        assert_eq!(v, Value::Int(std::process::id() as i32));
        assert_eq!(ros_result("m", c("getMasterUri", std::slice::from_ref(&me))).unwrap(), Value::from("http://m:1/"));
        let bi = ros_result("m", c("getBusInfo", std::slice::from_ref(&me))).unwrap();
        assert_eq!(bi.as_array().unwrap()[0].as_array().unwrap()[5], Value::Bool(true));
        let pubs = ros_result("m", c("getPublications", std::slice::from_ref(&me))).unwrap();
        assert_eq!(pubs, Value::Array(vec![Value::Array(vec!["/out".into(), "std_msgs/String".into()])]));
        let subs = ros_result("m", c("getSubscriptions", std::slice::from_ref(&me))).unwrap();
        assert_eq!(subs.as_array().unwrap().len(), 1);
        let stats = ros_result("m", c("getBusStats", std::slice::from_ref(&me))).unwrap();
        assert_eq!(stats.as_array().unwrap().len(), 3);
        let tcp = Value::Array(vec![Value::Array(vec!["TCPROS".into()])]);
        let rt = c("requestTopic", &[me.clone(), "/out".into(), tcp.clone()]);
        assert_eq!(
            rt,
            Value::Array(vec![
                Value::Int(1),
                "ready on 127.0.0.1:4242".into(),
                Value::Array(vec!["TCPROS".into(), "127.0.0.1".into(), Value::Int(4242)])
            ])
        );
        let rt = c("requestTopic", &[me.clone(), "/nope".into(), tcp]);
        assert_eq!(rt.as_array().unwrap()[0], Value::Int(-1));
        let udp = Value::Array(vec![Value::Array(vec!["UDPROS".into(), Value::Int(1)]), Value::Int(3)]);
        let rt = c("requestTopic", &[me.clone(), "/out".into(), udp]);
        assert_eq!(rt.as_array().unwrap()[0], Value::Int(0));
        assert!(rt.as_array().unwrap()[1].as_str().unwrap().contains("TCPROS only, asked for [UDPROS, <int>]"));
        c("publisherUpdate", &[me.clone(), "/in".into(), Value::Array(vec!["http://a:1/".into()])]);
        c("paramUpdate", &[me.clone(), "/p/q/".into(), Value::Int(3)]);
        c("shutdown", &[me.clone(), "bye".into()]);
        c("shutdown", std::slice::from_ref(&me));
        assert_eq!(
            *node.log.lock().unwrap(),
            vec![
                "pu /in http://a:1/".to_string(),
                "param /p/q Int(3)".to_string(),
                "shutdown external shutdown request from [/tester]: bye".to_string(),
                "shutdown external shutdown request from [/tester]: ".to_string(),
            ]
        );
        // Bad arguments: ROS-style errors; unknown methods: faults.
        for (m, p) in [
            ("getPid", vec![]),
            ("getPid", vec![Value::Int(1)]),
            ("requestTopic", vec![me.clone(), "/out".into()]),
            ("requestTopic", vec![me.clone(), "/out".into(), Value::from("TCPROS")]),
            ("publisherUpdate", vec![me.clone(), "/in".into(), Value::Array(vec![Value::Int(1)])]),
            ("shutdown", vec![me.clone(), "a".into(), "b".into()]),
        ] {
            let r = c(m, &p);
            assert_eq!(r.as_array().unwrap()[0], Value::Int(-1), "{m} {p:?} → {r:?}");
        }
        assert!(matches!(call(&uri, "noSuch", &[me], t), Err(XmlRpcError::Fault { code: FAULT_METHOD_NOT_FOUND, .. })));
        srv.shutdown();
        assert!(call(&uri, "getPid", &["/x".into()], Duration::from_millis(500)).is_err());
    }
}
