//! The ROS master and parameter-server API (a client of rosmaster), ROS 1 name resolution, and the
//! environment variables that locate the master and name this host.
//!
//! Every master call returns `[code, statusMessage, value]`: code `1` is success, `0` a failure
//! and `-1` an error (ROS's terms); both non-success codes become a [`MasterError`] naming the
//! method and carrying the master's status message. Transport problems (no master, timeout, bad
//! HTTP) are [`MasterError::Transport`], so a caller can tell "the master is gone" (re-register
//! after [`MasterClient::wait_for_master`]) from "the master said no".

use std::time::{Duration, Instant};

use super::xmlrpc::{self, Value, XmlRpcError};

/// The per-call timeout of [`MasterClient::new`].
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(10);
/// How often [`MasterClient::wait_for_master`] retries.
pub const WAIT_RETRY_INTERVAL: Duration = Duration::from_millis(250);
/// How often [`MasterClient::wait_for_master`] logs while it waits.
pub const WAIT_LOG_INTERVAL: Duration = Duration::from_secs(3);
/// The largest answer taken from the master: 16 MiB. The largest a master sends is a
/// `getParam` of a namespace holding a robot description (a URDF is a few hundred kB to a few
/// MB); a larger answer is refused as [`XmlRpcError::TooLarge`] rather than buffered.
pub const MAX_MASTER_RESPONSE_BYTES: usize = 16 << 20;

/// Why a master call failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MasterError {
    /// The call did not get an answer (no master, timeout, bad HTTP, XML-RPC fault…).
    #[error("{method} at the ROS master {uri}: {source}")]
    Transport {
        /// The master method.
        method: String,
        /// The master URI.
        uri: String,
        /// The XML-RPC error.
        source: XmlRpcError,
    },
    /// The master answered code `0` (ROS "failure").
    #[error("the ROS master refused {method}: {message}")]
    Failure {
        /// The master method.
        method: String,
        /// The master's status message.
        message: String,
    },
    /// The master answered code `-1` (ROS "error": bad arguments, unknown node, unset parameter…).
    #[error("the ROS master reported an error for {method}: {message}")]
    Error {
        /// The master method.
        method: String,
        /// The master's status message.
        message: String,
    },
    /// The answer is not `[code, message, value]` of the expected types.
    #[error("unexpected answer to {method} from the ROS master: {what}")]
    Malformed {
        /// The master method.
        method: String,
        /// What is wrong.
        what: String,
    },
    /// [`MasterClient::wait_for_master`] gave up.
    #[error("no ROS master answered at {uri} within {waited:?} (last error: {last})")]
    Unreachable {
        /// The master URI.
        uri: String,
        /// How long it waited.
        waited: Duration,
        /// The last call's error.
        last: String,
    },
    /// A name or key the master would refuse, caught before calling it.
    #[error("invalid argument to {method}: {what}")]
    InvalidArgument {
        /// The master method.
        method: String,
        /// What is wrong.
        what: String,
    },
}

impl MasterError {
    /// Whether the master could not be reached (as opposed to answering with an error).
    pub fn is_transport(&self) -> bool {
        matches!(self, MasterError::Transport { .. } | MasterError::Unreachable { .. })
    }

    /// The master's status message, for `Failure` and `Error`.
    pub fn status_message(&self) -> Option<&str> {
        match self {
            MasterError::Failure { message, .. } | MasterError::Error { message, .. } => Some(message),
            _ => None,
        }
    }
}

/// The master's view of the graph (`getSystemState`): for each topic or service, the nodes.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SystemState {
    /// `(topic, publisher node names)`.
    pub publishers: Vec<(String, Vec<String>)>,
    /// `(topic, subscriber node names)`.
    pub subscribers: Vec<(String, Vec<String>)>,
    /// `(service, provider node names)`.
    pub services: Vec<(String, Vec<String>)>,
}

/// Interprets a ROS API answer `[code, statusMessage, value]` (used for master and slave APIs).
pub fn ros_result(method: &str, answer: Value) -> Result<Value, MasterError> {
    let malformed = |what: String| MasterError::Malformed { method: method.to_string(), what };
    let Value::Array(items) = answer else {
        return Err(malformed(format!("expected [code, statusMessage, value], got a {}", answer.kind())));
    };
    let mut items = items.into_iter();
    let (Some(code), Some(msg), Some(value), None) = (items.next(), items.next(), items.next(), items.next()) else {
        return Err(malformed("expected three elements [code, statusMessage, value]".into()));
    };
    let Value::Int(code) = code else {
        return Err(malformed(format!("the code is a {}, not an int", code.kind())));
    };
    let message = match msg {
        Value::Str(s) => s,
        other => return Err(malformed(format!("the status message is a {}, not a string", other.kind()))),
    };
    match code {
        1 => Ok(value),
        0 => Err(MasterError::Failure { method: method.to_string(), message }),
        -1 => Err(MasterError::Error { method: method.to_string(), message }),
        c => Err(malformed(format!("unknown code {c} ({message})"))),
    }
}

fn strings(method: &str, v: &Value, what: &str) -> Result<Vec<String>, MasterError> {
    let malformed =
        || MasterError::Malformed { method: method.to_string(), what: format!("{what} is not a list of strings") };
    v.as_array().ok_or_else(malformed)?.iter().map(|s| s.as_str().map(str::to_string).ok_or_else(malformed)).collect()
}

fn string(method: &str, v: Value) -> Result<String, MasterError> {
    match v {
        Value::Str(s) => Ok(s),
        other => Err(MasterError::Malformed {
            method: method.to_string(),
            what: format!("expected a string, got a {}", other.kind()),
        }),
    }
}

fn int(method: &str, v: Value) -> Result<i32, MasterError> {
    match v {
        Value::Int(i) => Ok(i),
        other => Err(MasterError::Malformed {
            method: method.to_string(),
            what: format!("expected an int, got a {}", other.kind()),
        }),
    }
}

fn pairs(method: &str, v: &Value) -> Result<Vec<(String, String)>, MasterError> {
    let malformed =
        || MasterError::Malformed { method: method.to_string(), what: "expected [[name, type], …]".into() };
    v.as_array()
        .ok_or_else(malformed)?
        .iter()
        .map(|p| match p.as_array() {
            Some([Value::Str(a), Value::Str(b)]) => Ok((a.clone(), b.clone())),
            _ => Err(malformed()),
        })
        .collect()
}

/// A client of the ROS master as one node (`caller_id`).
#[derive(Debug, Clone)]
pub struct MasterClient {
    /// `http://host:port/` of the master.
    pub master_uri: String,
    /// The calling node's global name, e.g. `/move_base`.
    pub caller_id: String,
    /// The timeout of each call.
    pub timeout: Duration,
}

impl MasterClient {
    /// A client for `caller_id` at `master_uri`, with [`DEFAULT_TIMEOUT`].
    pub fn new(master_uri: impl Into<String>, caller_id: impl Into<String>) -> Self {
        MasterClient { master_uri: master_uri.into(), caller_id: caller_id.into(), timeout: DEFAULT_TIMEOUT }
    }

    /// The same client with another per-call timeout.
    pub fn with_timeout(mut self, timeout: Duration) -> Self {
        self.timeout = timeout;
        self
    }

    /// Calls `method(caller_id, args…)` and returns the value of a code-1 answer.
    pub fn call(&self, method: &str, args: &[Value]) -> Result<Value, MasterError> {
        self.call_with_timeout(method, args, self.timeout)
    }

    fn call_with_timeout(&self, method: &str, args: &[Value], timeout: Duration) -> Result<Value, MasterError> {
        let mut params = Vec::with_capacity(args.len() + 1);
        params.push(Value::Str(self.caller_id.clone()));
        params.extend_from_slice(args);
        let answer =
            xmlrpc::call_limited(&self.master_uri, method, &params, timeout, MAX_MASTER_RESPONSE_BYTES).map_err(
                |source| MasterError::Transport { method: method.to_string(), uri: self.master_uri.clone(), source },
            )?;
        ros_result(method, answer)
    }

    /// `registerPublisher`: announces that `caller_api` publishes `topic`; returns the URIs of the
    /// topic's current subscribers.
    pub fn register_publisher(
        &self,
        topic: &str,
        msg_type: &str,
        caller_api: &str,
    ) -> Result<Vec<String>, MasterError> {
        let m = "registerPublisher";
        let v = self.call(m, &[topic.into(), msg_type.into(), caller_api.into()])?;
        strings(m, &v, "the subscriber list")
    }

    /// `unregisterPublisher`: returns how many registrations were removed (0 if there was none).
    pub fn unregister_publisher(&self, topic: &str, caller_api: &str) -> Result<i32, MasterError> {
        let m = "unregisterPublisher";
        int(m, self.call(m, &[topic.into(), caller_api.into()])?)
    }

    /// `registerSubscriber`: announces that `caller_api` subscribes to `topic`; returns the URIs of
    /// the topic's current publishers (later changes arrive as `publisherUpdate` on the slave API).
    pub fn register_subscriber(
        &self,
        topic: &str,
        msg_type: &str,
        caller_api: &str,
    ) -> Result<Vec<String>, MasterError> {
        let m = "registerSubscriber";
        let v = self.call(m, &[topic.into(), msg_type.into(), caller_api.into()])?;
        strings(m, &v, "the publisher list")
    }

    /// `unregisterSubscriber`: returns how many registrations were removed.
    pub fn unregister_subscriber(&self, topic: &str, caller_api: &str) -> Result<i32, MasterError> {
        let m = "unregisterSubscriber";
        int(m, self.call(m, &[topic.into(), caller_api.into()])?)
    }

    /// `registerService`: `service_api` is the TCPROS endpoint (`rosrpc://host:port`), `caller_api`
    /// the node's slave URI.
    pub fn register_service(&self, service: &str, service_api: &str, caller_api: &str) -> Result<(), MasterError> {
        self.call("registerService", &[service.into(), service_api.into(), caller_api.into()]).map(|_| ())
    }

    /// `unregisterService`: returns how many registrations were removed.
    pub fn unregister_service(&self, service: &str, service_api: &str) -> Result<i32, MasterError> {
        let m = "unregisterService";
        int(m, self.call(m, &[service.into(), service_api.into()])?)
    }

    /// `lookupService`: the provider's `rosrpc://host:port` ([`MasterError::Error`] if none).
    pub fn lookup_service(&self, service: &str) -> Result<String, MasterError> {
        let m = "lookupService";
        string(m, self.call(m, &[service.into()])?)
    }

    /// `lookupNode`: the node's slave API URI ([`MasterError::Error`] for an unknown node).
    pub fn lookup_node(&self, name: &str) -> Result<String, MasterError> {
        let m = "lookupNode";
        string(m, self.call(m, &[name.into()])?)
    }

    /// `getPublishedTopics`: `(topic, type)` of the topics with publishers, under `subgraph`
    /// (`""` for all).
    pub fn get_published_topics(&self, subgraph: &str) -> Result<Vec<(String, String)>, MasterError> {
        let m = "getPublishedTopics";
        pairs(m, &self.call(m, &[subgraph.into()])?)
    }

    /// `getTopicTypes`: `(topic, type)` of every known topic.
    pub fn get_topic_types(&self) -> Result<Vec<(String, String)>, MasterError> {
        let m = "getTopicTypes";
        pairs(m, &self.call(m, &[])?)
    }

    /// `getSystemState`: publishers, subscribers and services with their nodes.
    pub fn get_system_state(&self) -> Result<SystemState, MasterError> {
        let m = "getSystemState";
        let v = self.call(m, &[])?;
        let malformed = |what: &str| MasterError::Malformed { method: m.to_string(), what: what.to_string() };
        let lists = v
            .as_array()
            .filter(|a| a.len() == 3)
            .ok_or_else(|| malformed("expected [publishers, subscribers, services]"))?;
        let mut out = [Vec::new(), Vec::new(), Vec::new()];
        for (i, list) in lists.iter().enumerate() {
            for entry in list.as_array().ok_or_else(|| malformed("a list is not an array"))? {
                match entry.as_array() {
                    Some([Value::Str(name), nodes]) => out[i].push((name.clone(), strings(m, nodes, "a node list")?)),
                    _ => return Err(malformed("expected [name, [node, …]] entries")),
                }
            }
        }
        let [publishers, subscribers, services] = out;
        Ok(SystemState { publishers, subscribers, services })
    }

    /// `getUri`: the master's own URI.
    pub fn get_uri(&self) -> Result<String, MasterError> {
        let m = "getUri";
        string(m, self.call(m, &[])?)
    }

    /// `getParam`: the value (a whole namespace comes back as a `Struct`); an unset key is
    /// [`MasterError::Error`] ("Parameter [...] is not set").
    pub fn get_param(&self, key: &str) -> Result<Value, MasterError> {
        self.call("getParam", &[key.into()])
    }

    /// `setParam` (a `Struct` sets a whole namespace).
    pub fn set_param(&self, key: &str, value: &Value) -> Result<(), MasterError> {
        self.call("setParam", &[key.into(), value.clone()]).map(|_| ())
    }

    /// `hasParam`.
    pub fn has_param(&self, key: &str) -> Result<bool, MasterError> {
        let m = "hasParam";
        match self.call(m, &[key.into()])? {
            Value::Bool(b) => Ok(b),
            other => Err(MasterError::Malformed {
                method: m.into(),
                what: format!("expected a boolean, got a {}", other.kind()),
            }),
        }
    }

    /// `deleteParam`; deleting an unset key is [`MasterError::Error`].
    pub fn delete_param(&self, key: &str) -> Result<(), MasterError> {
        self.call("deleteParam", &[key.into()]).map(|_| ())
    }

    /// `searchParam`: the closest key named `key` found searching upwards from the caller's
    /// namespace, or `None`. `key` must be non-empty and not private (`~x`; resolve it first) and
    /// the caller id global, as rosmaster requires; rosmaster then answers `-1` only when nothing
    /// was found.
    pub fn search_param(&self, key: &str) -> Result<Option<String>, MasterError> {
        let m = "searchParam";
        if key.is_empty() || key.starts_with('~') {
            return Err(MasterError::InvalidArgument {
                method: m.into(),
                what: format!("key {key:?} (empty or private)"),
            });
        }
        if !self.caller_id.starts_with('/') {
            return Err(MasterError::InvalidArgument {
                method: m.into(),
                what: format!("caller id {:?} is not a global name", self.caller_id),
            });
        }
        match self.call(m, &[key.into()]) {
            Ok(v) => string(m, v).map(Some),
            Err(MasterError::Error { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// `getParamNames`: every parameter key.
    pub fn get_param_names(&self) -> Result<Vec<String>, MasterError> {
        let m = "getParamNames";
        strings(m, &self.call(m, &[])?, "the name list")
    }

    /// `subscribeParam`: changes to `key` arrive as `paramUpdate` at `caller_api`; returns the
    /// current value (an empty `Struct` when unset).
    pub fn subscribe_param(&self, caller_api: &str, key: &str) -> Result<Value, MasterError> {
        self.call("subscribeParam", &[caller_api.into(), key.into()])
    }

    /// `unsubscribeParam`: returns how many subscriptions were removed.
    pub fn unsubscribe_param(&self, caller_api: &str, key: &str) -> Result<i32, MasterError> {
        let m = "unsubscribeParam";
        int(m, self.call(m, &[caller_api.into(), key.into()])?)
    }

    /// Waits until the master answers `getUri` (returning its URI), retrying every
    /// [`WAIT_RETRY_INTERVAL`] and calling `log` with "waiting for the ROS master at …" at the first
    /// failure and then every [`WAIT_LOG_INTERVAL`]. `timeout: None` waits forever; otherwise the
    /// wait ends with [`MasterError::Unreachable`].
    pub fn wait_for_master(&self, timeout: Option<Duration>, mut log: impl FnMut(&str)) -> Result<String, MasterError> {
        let start = Instant::now();
        let mut last_log: Option<Instant> = None;
        loop {
            let remaining = timeout.map(|t| t.saturating_sub(start.elapsed()));
            let per_try = remaining.map_or(self.timeout, |r| r.min(self.timeout)).min(Duration::from_secs(2));
            let err = match self.call_with_timeout("getUri", &[], per_try.max(Duration::from_millis(50))) {
                Ok(v) => {
                    let uri = string("getUri", v)?;
                    if last_log.is_some() {
                        log(&format!(
                            "the ROS master at {} is up after {:.1} s",
                            self.master_uri,
                            start.elapsed().as_secs_f64()
                        ));
                    }
                    return Ok(uri);
                }
                Err(e) => e,
            };
            let waited = start.elapsed();
            if timeout.is_some_and(|t| waited >= t) {
                return Err(MasterError::Unreachable { uri: self.master_uri.clone(), waited, last: err.to_string() });
            }
            if last_log.map_or(true, |t| t.elapsed() >= WAIT_LOG_INTERVAL) {
                let cause = match &err {
                    MasterError::Transport { source, .. } => source.to_string(),
                    other => other.to_string(),
                };
                log(&format!(
                    "waiting for the ROS master at {} ({:.0} s so far): {cause}",
                    self.master_uri,
                    waited.as_secs_f64()
                ));
                last_log = Some(Instant::now());
            }
            let pause = match timeout {
                Some(t) => WAIT_RETRY_INTERVAL.min(t.saturating_sub(start.elapsed())),
                None => WAIT_RETRY_INTERVAL,
            };
            std::thread::sleep(pause);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Parameters as YAML

/// An XML-RPC value as a YAML tree (what the rest of ferrobase reads parameters as): `Struct` →
/// mapping (string keys; a repeated name keeps the last), `Array` → sequence, `Int`/`Double`/
/// `Bool`/`Str` → scalars, `Base64` → a `!binary`-tagged base64 string, `DateTime` → its text,
/// `Nil` → null.
pub fn to_yaml(v: &Value) -> crate::params::Value {
    use crate::params::Value as Y;
    match v {
        Value::Int(i) => Y::Number(i64::from(*i).into()),
        Value::Double(d) => Y::Number((*d).into()),
        Value::Bool(b) => Y::Bool(*b),
        Value::Str(s) | Value::DateTime(s) => Y::String(s.clone()),
        Value::Array(a) => Y::Sequence(a.iter().map(to_yaml).collect()),
        Value::Struct(m) => {
            let mut map = crate::params::Mapping::new();
            for (k, v) in m {
                map.insert(Y::String(k.clone()), to_yaml(v));
            }
            Y::Mapping(map)
        }
        Value::Base64(b) => Y::Tagged(Box::new(crate::params::TaggedValue {
            tag: crate::params::Tag::new("binary"),
            value: Y::String(xmlrpc::base64_encode(b)),
        })),
        Value::Nil => Y::Null,
    }
}

/// A YAML tree as an XML-RPC value: integers that fit `i32` → `Int`, other numbers → `Double`,
/// mappings → `Struct` (non-string keys written as YAML text, e.g. `1`, `true`), sequences →
/// `Array`, null → `Nil` (which rosmaster cannot store: setting it is refused), a `!binary`
/// base64 string → `Base64`, other tags → their value.
pub fn from_yaml(v: &crate::params::Value) -> Value {
    use crate::params::Value as Y;
    match v {
        Y::Null => Value::Nil,
        Y::Bool(b) => Value::Bool(*b),
        Y::Number(n) => match n.as_i64().and_then(|i| i32::try_from(i).ok()) {
            Some(i) => Value::Int(i),
            None => Value::Double(n.as_f64().unwrap_or(f64::NAN)),
        },
        Y::String(s) => Value::Str(s.clone()),
        Y::Sequence(s) => Value::Array(s.iter().map(from_yaml).collect()),
        Y::Mapping(m) => Value::Struct(m.iter().map(|(k, v)| (yaml_key(k), from_yaml(v))).collect()),
        Y::Tagged(t) => {
            if t.tag == "binary" {
                if let Y::String(s) = &t.value {
                    if let Ok(b) = xmlrpc::base64_decode(s) {
                        return Value::Base64(b);
                    }
                }
            }
            from_yaml(&t.value)
        }
    }
}

fn yaml_key(k: &crate::params::Value) -> String {
    match k {
        crate::params::Value::String(s) => s.clone(),
        crate::params::Value::Bool(b) => b.to_string(),
        crate::params::Value::Number(n) => n.to_string(),
        crate::params::Value::Null => "null".to_string(),
        other => crate::params::to_string(other).map(|s| s.trim().to_string()).unwrap_or_default(),
    }
}

// ---------------------------------------------------------------------------------------------
// Names and environment

/// `name` in canonical global form: a leading `/`, no empty segments (`//` collapsed), no trailing
/// `/`; `""` and `/` give `/`.
pub fn canonicalize_name(name: &str) -> String {
    let mut out = String::with_capacity(name.len() + 1);
    for part in name.split('/').filter(|p| !p.is_empty()) {
        out.push('/');
        out.push_str(part);
    }
    if out.is_empty() {
        out.push('/');
    }
    out
}

/// Resolves a ROS 1 name to its global form, as `rosgraph.names.resolve_name` does:
/// - global `/x` stays `/x`;
/// - relative `x` becomes `namespace/x`;
/// - private `~x` becomes `node/x`, where `node` is the node's full name (`node_name` if global,
///   else `namespace/node_name`);
/// - `""` is the namespace itself.
///
/// `namespace` may be given with or without a leading or trailing `/`; double slashes collapse and
/// the result never ends in `/` (except the root `/`). Remappings are not applied.
pub fn resolve_name(name: &str, namespace: &str, node_name: &str) -> String {
    let ns = canonicalize_name(namespace);
    if name.is_empty() {
        return ns;
    }
    if name.starts_with('/') {
        return canonicalize_name(name);
    }
    if let Some(private) = name.strip_prefix('~') {
        let node = if node_name.starts_with('/') { canonicalize_name(node_name) } else { format!("{ns}/{node_name}") };
        return canonicalize_name(&format!("{node}/{private}"));
    }
    canonicalize_name(&format!("{ns}/{name}"))
}

/// `ROS_MASTER_URI`, if set and not empty.
pub fn master_uri_from_env() -> Option<String> {
    std::env::var("ROS_MASTER_URI").ok().map(|s| s.trim().to_string()).filter(|s| !s.is_empty())
}

/// The host name or address this node advertises in its URIs, with ROS 1's precedence
/// (`rosgraph.network.get_host_name`, roscpp's `network::init`):
/// 1. `ROS_HOSTNAME`, if set and not empty — it **takes precedence over `ROS_IP`** when both are
///    set (the ROS wiki: "ROS_IP and ROS_HOSTNAME are mutually exclusive … ROS_HOSTNAME will take
///    precedence");
/// 2. else `ROS_IP`, if set and not empty;
/// 3. else the machine's host name, unless it is empty, `localhost` or `127.*`;
/// 4. else `127.0.0.1` (rospy would pick the first non-loopback interface address; `std` cannot
///    list interfaces).
///
/// The `__hostname:=` / `__ip:=` command-line remappings, which come first in ROS, are the node
/// layer's to pass to [`choose_advertise_host`]. rospy rejects empty values with a warning;
/// here they are skipped.
pub fn advertise_host_from_env() -> String {
    let hostname = std::env::var("ROS_HOSTNAME").ok();
    let ip = std::env::var("ROS_IP").ok();
    choose_advertise_host(hostname.as_deref(), ip.as_deref(), system_hostname().as_deref())
}

/// The precedence of [`advertise_host_from_env`] on given values: `ros_hostname`, else `ros_ip`,
/// else `system_hostname` (unless empty, `localhost` or `127.*`), else `127.0.0.1`.
pub fn choose_advertise_host(
    ros_hostname: Option<&str>,
    ros_ip: Option<&str>,
    system_hostname: Option<&str>,
) -> String {
    let usable = |s: Option<&str>| s.map(str::trim).filter(|s| !s.is_empty()).map(str::to_string);
    if let Some(h) = usable(ros_hostname) {
        return h;
    }
    if let Some(ip) = usable(ros_ip) {
        return ip;
    }
    match usable(system_hostname) {
        Some(h) if h != "localhost" && !h.starts_with("127.") => h,
        _ => "127.0.0.1".to_string(),
    }
}

/// The kernel's host name (Linux `/proc/sys/kernel/hostname`, else `/etc/hostname`, else
/// `$HOSTNAME`).
fn system_hostname() -> Option<String> {
    ["/proc/sys/kernel/hostname", "/etc/hostname"]
        .iter()
        .filter_map(|p| std::fs::read_to_string(p).ok())
        .chain(std::env::var("HOSTNAME").ok())
        .map(|s| s.trim().to_string())
        .find(|s| !s.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (issue 27): master answers were read up to the XML-RPC client's 256 MiB cap.
    #[test]
    fn a_master_answer_over_the_cap_is_refused_as_too_large() {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let uri = format!("http://127.0.0.1:{}/", listener.local_addr().unwrap().port());
        let server = std::thread::spawn(move || {
            use std::io::{Read, Write};
            let (mut s, _) = listener.accept().unwrap();
            let mut req = [0u8; 4096];
            let _ = s.read(&mut req);
            let head = format!("HTTP/1.1 200 OK\r\nContent-Length: {}\r\n\r\n", MAX_MASTER_RESPONSE_BYTES + 1);
            let _ = s.write_all(head.as_bytes());
        });
        let m = MasterClient::new(uri, "/t").with_timeout(Duration::from_secs(5));
        match m.call("getParam", &["/".into()]) {
            Err(MasterError::Transport { source: XmlRpcError::TooLarge { limit, .. }, .. }) => {
                assert_eq!(limit, MAX_MASTER_RESPONSE_BYTES)
            }
            other => panic!("expected TooLarge, got {other:?}"),
        }
        server.join().unwrap();
    }

    #[test]
    fn names_resolve_like_rosgraph() {
        let cases = [
            ("/global", "/ns", "node", "/global"),
            ("//a//b/", "/ns", "node", "/a/b"),
            ("rel", "/ns", "node", "/ns/rel"),
            ("rel/sub", "ns/", "node", "/ns/rel/sub"),
            ("rel", "", "node", "/rel"),
            ("rel", "/", "node", "/rel"),
            ("~priv", "/ns", "node", "/ns/node/priv"),
            ("~priv", "/ns", "/other/node", "/other/node/priv"),
            ("~/priv", "/ns", "/move_base", "/move_base/priv"),
            ("~", "/ns", "/move_base", "/move_base"),
            ("~a//b", "/", "move_base", "/move_base/a/b"),
            ("", "/ns/", "node", "/ns"),
            ("", "", "node", "/"),
            ("/", "/ns", "node", "/"),
        ];
        for (name, ns, node, want) in cases {
            assert_eq!(resolve_name(name, ns, node), want, "resolve_name({name:?}, {ns:?}, {node:?})");
        }
    }

    #[test]
    fn advertise_host_precedence() {
        assert_eq!(choose_advertise_host(Some("robot.local"), Some("10.0.0.2"), Some("vm")), "robot.local");
        assert_eq!(choose_advertise_host(Some(""), Some("10.0.0.2"), Some("vm")), "10.0.0.2");
        assert_eq!(choose_advertise_host(None, Some(" 10.0.0.2 "), Some("vm")), "10.0.0.2");
        assert_eq!(choose_advertise_host(None, None, Some("vm")), "vm");
        assert_eq!(choose_advertise_host(None, None, Some("localhost")), "127.0.0.1");
        assert_eq!(choose_advertise_host(None, None, Some("127.0.1.1")), "127.0.0.1");
        assert_eq!(choose_advertise_host(None, Some(""), None), "127.0.0.1");
        assert!(!advertise_host_from_env().is_empty());
    }

    #[test]
    fn ros_results() {
        let ok = Value::Array(vec![Value::Int(1), "fine".into(), Value::Int(5)]);
        assert_eq!(ros_result("m", ok).unwrap(), Value::Int(5));
        let fail = Value::Array(vec![Value::Int(0), "no".into(), Value::Int(0)]);
        assert!(matches!(ros_result("m", fail), Err(MasterError::Failure { message, .. }) if message == "no"));
        let err = Value::Array(vec![Value::Int(-1), "bad".into(), Value::Int(0)]);
        let e = ros_result("getParam", err).unwrap_err();
        assert_eq!(e.status_message(), Some("bad"));
        assert!(e.to_string().contains("getParam"), "{e}");
        for bad in [
            Value::Int(1),
            Value::Array(vec![]),
            Value::Array(vec![Value::Int(1), "x".into()]),
            Value::Array(vec!["1".into(), "x".into(), Value::Nil]),
            Value::Array(vec![Value::Int(1), Value::Int(2), Value::Nil]),
            Value::Array(vec![Value::Int(7), "x".into(), Value::Nil]),
            Value::Array(vec![Value::Int(1), "x".into(), Value::Nil, Value::Nil]),
        ] {
            assert!(matches!(ros_result("m", bad), Err(MasterError::Malformed { .. })));
        }
    }

    #[test]
    fn yaml_round_trip() {
        let text = "a: 1\nb: 2.5\nc: [true, x, -3]\nd:\n  e: {f: g}\n  big: 10000000000\n1: one\n";
        let y: crate::params::Value = crate::params::from_str(text).unwrap();
        let v = from_yaml(&y);
        assert_eq!(v.get("a"), Some(&Value::Int(1)));
        assert_eq!(v.get("b"), Some(&Value::Double(2.5)));
        assert_eq!(v.get("c"), Some(&Value::Array(vec![Value::Bool(true), "x".into(), Value::Int(-3)])));
        assert_eq!(v.get("d").and_then(|d| d.get("e")).and_then(|e| e.get("f")), Some(&Value::Str("g".into())));
        assert_eq!(v.get("d").and_then(|d| d.get("big")), Some(&Value::Double(1e10)));
        assert_eq!(v.get("1"), Some(&Value::Str("one".into())));
        let back = to_yaml(&v);
        assert_eq!(back["a"], crate::params::Value::from(1));
        assert_eq!(back["d"]["e"]["f"], crate::params::Value::from("g"));
        let b = Value::Base64(vec![1, 2, 3]);
        assert_eq!(from_yaml(&to_yaml(&b)), b);
        assert_eq!(from_yaml(&to_yaml(&Value::Nil)), Value::Nil);
    }

    #[test]
    fn wait_for_master_gives_up() {
        let port = {
            let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
            l.local_addr().unwrap().port()
        };
        let c = MasterClient::new(format!("http://127.0.0.1:{port}/"), "/t");
        let mut logs = Vec::new();
        let t0 = Instant::now();
        let e = c.wait_for_master(Some(Duration::from_millis(600)), |m| logs.push(m.to_string())).unwrap_err();
        assert!(matches!(e, MasterError::Unreachable { .. }), "{e}");
        assert!(t0.elapsed() >= Duration::from_millis(600) && t0.elapsed() < Duration::from_secs(3));
        assert_eq!(logs.len(), 1, "{logs:?}");
        assert!(logs[0].starts_with(&format!("waiting for the ROS master at http://127.0.0.1:{port}/")), "{logs:?}");
    }
}
