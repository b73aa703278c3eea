//! A ROS 1 node: command-line ROS arguments, name resolution and remapping, registration with
//! the master (and again after a master restart), topics, services, parameters, shutdown.

use super::master::{advertise_host_from_env, master_uri_from_env, resolve_name, to_yaml, MasterClient};
use super::message::{RosMessage, RosService};
use super::slave::{SlaveHandler, SlaveServer};
use super::tcpros::{advertise_service, subscribe_to, Dispatch, Listener, Publisher, SubStats, TcprosError};
use super::time::RosClock;
use super::xmlrpc::{self, Value};
use crate::sync::LockExt;
use std::collections::{BTreeMap, BTreeSet};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, Weak};
use std::time::{Duration, Instant};

/// The most publishers of one topic a node connects to (a `publisherUpdate` naming more is cut
/// to the first this many, in order).
pub const MAX_PUBLISHERS_PER_TOPIC: usize = 256;
/// The largest `requestTopic` answer read (a real one is ~200 bytes).
pub const MAX_REQUEST_TOPIC_RESPONSE: usize = 64 << 10;
/// A lost subscription connection is tried again after this long, doubled after each failure
/// up to [`RECONNECT_MAX`] (roscpp's `TransportPublisherLink` back-off).
pub const RECONNECT_FIRST: Duration = Duration::from_millis(100);
/// The longest wait between reconnection attempts.
pub const RECONNECT_MAX: Duration = Duration::from_secs(20);
/// With simulated time, a node says so (every few seconds) while `/clock` has not moved for this
/// long.
pub const CLOCK_WARNING: Duration = Duration::from_secs(5);

/// Why the node could not do something.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NodeError {
    /// No master URI (ROS_MASTER_URI unset and no `__master:=`).
    #[error("ROS_MASTER_URI is not set (and no __master:= argument)")]
    NoMaster,
    /// The master refused or failed a call.
    #[error("master: {0}")]
    Master(String),
    /// A socket or TCPROS failure.
    #[error(transparent)]
    Tcpros(#[from] TcprosError),
    /// Shut down while waiting.
    #[error("shut down")]
    Shutdown,
    /// A parameter of the wrong type.
    #[error("parameter {0}")]
    Param(String),
}

/// ROS command-line arguments (`name:=value` forms), split from the others.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// `__name:=`.
    pub name: Option<String>,
    /// `__ns:=` (or ROS_NAMESPACE).
    pub namespace: Option<String>,
    /// `__master:=`.
    pub master: Option<String>,
    /// `__ip:=` / `__hostname:=`.
    pub host: Option<String>,
    /// `from:=to` remappings, unresolved.
    pub remaps: Vec<(String, String)>,
    /// `_param:=value` private parameters (values parsed as YAML, as rosparam does).
    pub params: Vec<(String, crate::params::Value)>,
    /// Everything else.
    pub rest: Vec<String>,
}

/// Splits ROS arguments from the rest, as roscpp's `ros::init` does.
pub fn parse_ros_args(args: &[String]) -> RosArgs {
    let mut r = RosArgs::default();
    for a in args {
        let Some((k, v)) = a.split_once(":=") else {
            r.rest.push(a.clone());
            continue;
        };
        match k {
            "__name" => r.name = Some(v.into()),
            "__ns" => r.namespace = Some(v.into()),
            "__master" => r.master = Some(v.into()),
            "__ip" | "__hostname" => r.host = Some(v.into()),
            "__log" => {}
            k if k.starts_with("__") => {}
            k if k.starts_with('_') => {
                let val = crate::params::from_str(v).unwrap_or_else(|_| crate::params::Value::String(v.into()));
                r.params.push((k[1..].to_string(), val));
            }
            _ => r.remaps.push((k.into(), v.into())),
        }
    }
    r
}

struct SubEntry {
    ty: &'static str,
    connected: BTreeMap<String, Arc<AtomicBool>>,
    connect: Arc<dyn Fn(String, Arc<AtomicBool>) + Send + Sync>,
    stats: Arc<SubStats>,
}

#[derive(Clone)]
enum Registration {
    Publisher(String, &'static str),
    Subscriber(String, &'static str),
    Service(String),
}

/// A running node.
pub struct Node {
    /// Fully resolved node name, e.g. `/move_base`.
    pub name: String,
    /// Namespace, e.g. `/`.
    pub namespace: String,
    remaps: BTreeMap<String, String>,
    master: MasterClient,
    master_uri: String,
    host: String,
    dispatch: Arc<Dispatch>,
    listener: Listener,
    slave: Mutex<Option<SlaveServer>>,
    subs: Mutex<BTreeMap<String, SubEntry>>,
    registrations: Mutex<Vec<Registration>>,
    shutdown: Arc<AtomicBool>,
    clock: Arc<RosClock>,
}

struct Handler(Weak<Node>);

impl SlaveHandler for Handler {
    fn request_topic(&self, _caller_id: &str, topic: &str) -> Result<(String, u16), String> {
        let n = self.0.upgrade().ok_or("node is shutting down")?;
        if n.dispatch.publishes(topic) {
            Ok((n.host.clone(), n.listener.port))
        } else {
            Err(format!("{} does not publish {topic}", n.name))
        }
    }

    fn publisher_update(&self, topic: &str, publishers: Vec<String>) {
        if let Some(n) = self.0.upgrade() {
            n.update_publishers(topic, publishers, true);
        }
    }

    fn bus_info(&self) -> Vec<(i32, String, String, String, String, bool)> {
        let Some(n) = self.0.upgrade() else { return Vec::new() };
        let mut out: Vec<_> = n
            .dispatch
            .connections()
            .into_iter()
            .map(|c| (c.id, c.peer, c.direction, "TCPROS".to_string(), c.topic, c.connected))
            .collect();
        let subs = n.subs.locked();
        let mut id = 100_000;
        for (topic, s) in subs.iter() {
            for (uri, stop) in &s.connected {
                id += 1;
                out.push((id, uri.clone(), "i".into(), "TCPROS".into(), topic.clone(), !stop.load(Ordering::Relaxed)));
            }
        }
        out
    }

    fn subscriptions(&self) -> Vec<(String, String)> {
        let Some(n) = self.0.upgrade() else { return Vec::new() };
        let subs = n.subs.locked();
        subs.iter().map(|(t, s)| (t.clone(), s.ty.to_string())).collect()
    }

    fn publications(&self) -> Vec<(String, String)> {
        let Some(n) = self.0.upgrade() else { return Vec::new() };
        let regs = n.registrations.locked();
        regs.iter()
            .filter_map(|r| match r {
                Registration::Publisher(t, ty) => Some((t.clone(), ty.to_string())),
                _ => None,
            })
            .collect()
    }

    fn shutdown(&self, reason: &str) {
        if let Some(n) = self.0.upgrade() {
            eprintln!("ferrobase: {} asked to shut down: {reason}", n.name);
            n.shutdown.store(true, Ordering::Relaxed);
        }
    }

    fn param_update(&self, _key: &str, _value: Value) {}
}

/// Set by SIGINT or SIGTERM once [`install_signal_handlers`] ran.
static SIGNALLED: std::sync::LazyLock<Arc<AtomicBool>> = std::sync::LazyLock::new(Arc::default);

/// Installs SIGINT and SIGTERM handlers that only set a flag ([`signalled`]); a failure to
/// install one is reported and leaves that signal's default action (the process ends).
pub fn install_signal_handlers() {
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        if let Err(e) = signal_hook::flag::register(sig, SIGNALLED.clone()) {
            eprintln!("ferrobase: cannot handle signal {sig}: {e}");
        }
    }
}

/// Whether SIGINT or SIGTERM arrived.
pub fn signalled() -> bool {
    SIGNALLED.load(Ordering::Relaxed)
}

impl Node {
    /// Starts a node named `default_name` (unless `__name:=` says otherwise): waits for the master
    /// (a message every few seconds) and sets the `_param:=` parameters.
    pub fn init(default_name: &str, args: &RosArgs) -> Result<Arc<Self>, NodeError> {
        let master_uri = args.master.clone().or_else(master_uri_from_env).ok_or(NodeError::NoMaster)?;
        let ns = args.namespace.clone().or_else(|| std::env::var("ROS_NAMESPACE").ok()).unwrap_or_else(|| "/".into());
        let ns = if ns.starts_with('/') { ns } else { format!("/{ns}") };
        let base = args.name.clone().unwrap_or_else(|| default_name.into());
        let name = resolve_name(&base, &ns, "");
        let host = args.host.clone().unwrap_or_else(advertise_host_from_env);
        let master = MasterClient::new(&master_uri, &name);
        let shutdown = Arc::new(AtomicBool::new(false));
        // Waits (a message every few seconds) rather than failing when no master is up.
        master.wait_for_master(None, |m| eprintln!("ferrobase: {m}")).map_err(|e| NodeError::Master(e.to_string()))?;
        let dispatch = Dispatch::new(&name);
        let listener = Listener::start("0.0.0.0", dispatch.clone())?;
        let mut remaps = BTreeMap::new();
        for (from, to) in &args.remaps {
            remaps.insert(resolve_name(from, &ns, &name), resolve_name(to, &ns, &name));
        }
        // roscpp reads /use_sim_time once, at start.
        let sim = matches!(master.get_param("/use_sim_time"), Ok(Value::Bool(true)));
        let clock = Arc::new(if sim { RosClock::simulated() } else { RosClock::wall() });
        let node = Arc::new(Self {
            name,
            namespace: ns,
            remaps,
            master,
            master_uri: master_uri.clone(),
            host: host.clone(),
            dispatch,
            listener,
            slave: Mutex::new(None),
            subs: Mutex::new(BTreeMap::new()),
            registrations: Mutex::new(Vec::new()),
            shutdown,
            clock,
        });
        let handler: Arc<dyn SlaveHandler> = Arc::new(Handler(Arc::downgrade(&node)));
        let slave = SlaveServer::start("0.0.0.0:0", &host, &master_uri, handler)
            .map_err(|source| TcprosError::Io { context: "starting the slave API".into(), source })?;
        *node.slave.locked() = Some(slave);
        for (k, v) in &args.params {
            let key = format!("{}/{k}", node.name);
            node.master.set_param(&key, &super::master::from_yaml(v)).map_err(|e| NodeError::Master(e.to_string()))?;
        }
        if sim {
            let c = node.clock.clone();
            node.subscribe::<super::msgs::rosgraph_msgs::Clock>("/clock", move |m| c.set(m.clock))?;
            eprintln!("ferrobase: {}: /use_sim_time is true: time follows /clock", node.name);
        }
        Self::start_watchdog(&node);
        Ok(node)
    }

    /// The node's clock: simulated time from `/clock` when `/use_sim_time` was true at start,
    /// else wall time.
    pub fn clock(&self) -> &Arc<RosClock> {
        &self.clock
    }

    /// ROS time now (`ros::Time::now()`): zero with simulated time until `/clock` first arrives.
    pub fn now(&self) -> super::msgs::Time {
        self.clock.now()
    }

    /// The slave API URI.
    pub fn uri(&self) -> String {
        self.slave.locked().as_ref().map(|s| s.uri()).unwrap_or_default()
    }

    /// The master client.
    pub fn master(&self) -> &MasterClient {
        &self.master
    }

    /// Resolves a name (relative to the namespace, `~` to the node) and applies the remappings.
    pub fn resolve(&self, name: &str) -> String {
        let r = resolve_name(name, &self.namespace, &self.name);
        self.remaps.get(&r).cloned().unwrap_or(r)
    }

    /// Whether shutdown was requested (by the master, `rosnode kill`, a signal or [`Node::shutdown`]).
    pub fn is_shutdown(&self) -> bool {
        self.shutdown.load(Ordering::Relaxed) || signalled()
    }

    /// Advertises a topic.
    pub fn advertise<M: RosMessage>(&self, topic: &str, queue: usize, latch: bool) -> Result<Publisher<M>, NodeError> {
        let t = self.resolve(topic);
        let p = Publisher::<M>::new(&self.dispatch, &t, queue, latch);
        self.master.register_publisher(&t, M::TYPE, &self.uri()).map_err(|e| NodeError::Master(e.to_string()))?;
        self.registrations.locked().push(Registration::Publisher(t, M::TYPE));
        Ok(p)
    }

    /// Subscribes to a topic; `cb` runs on the connection's thread for every message.
    pub fn subscribe<M: RosMessage>(
        self: &Arc<Self>,
        topic: &str,
        cb: impl Fn(M) + Send + Sync + 'static,
    ) -> Result<Arc<SubStats>, NodeError> {
        let t = self.resolve(topic);
        let stats = Arc::new(SubStats::default());
        let cb: Arc<dyn Fn(M) + Send + Sync> = Arc::new(cb);
        let (caller, topic2, st, weak) = (self.name.clone(), t.clone(), stats.clone(), Arc::downgrade(self));
        let connect = Arc::new(move |uri: String, stop: Arc<AtomicBool>| {
            let (caller, topic, st, cb, weak) = (caller.clone(), topic2.clone(), st.clone(), cb.clone(), weak.clone());
            let spawned = std::thread::Builder::new().name("ros-sub".into()).spawn(move || {
                // Until the publisher leaves the master's list (`stop`) or the node goes: a reset
                // connection or a write-timeout cut-off is tried again, with back-off.
                let mut wait = RECONNECT_FIRST;
                while !stop.load(Ordering::Relaxed) && weak.strong_count() > 0 {
                    let received = st.received.load(Ordering::Relaxed);
                    let r = request_topic(&uri, &caller, &topic)
                        .and_then(|(host, port)| subscribe_to::<M>((&host, port), &caller, &topic, &st, &stop, &*cb));
                    if let Err(e) = r {
                        *st.last_error.locked() = Some(e.to_string());
                    }
                    if st.received.load(Ordering::Relaxed) != received {
                        wait = RECONNECT_FIRST; // the link worked: start the back-off again
                    }
                    sleep_unless(&stop, wait);
                    wait = (wait * 2).min(RECONNECT_MAX);
                }
                // Forget the connection (if it is still this one) so a later publisherUpdate connects.
                if let Some(n) = weak.upgrade() {
                    if let Some(s) = n.subs.locked().get_mut(&topic) {
                        if s.connected.get(&uri).is_some_and(|f| Arc::ptr_eq(f, &stop)) {
                            s.connected.remove(&uri);
                        }
                    }
                }
            });
            if let Err(e) = spawned {
                eprintln!("ferrobase: cannot start a subscription thread: {e}");
            }
        });
        self.subs
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(t.clone(), SubEntry { ty: M::TYPE, connected: BTreeMap::new(), connect, stats: stats.clone() });
        let pubs =
            self.master.register_subscriber(&t, M::TYPE, &self.uri()).map_err(|e| NodeError::Master(e.to_string()))?;
        self.registrations.locked().push(Registration::Subscriber(t.clone(), M::TYPE));
        self.update_publishers(&t, pubs, true);
        Ok(stats)
    }

    /// Connects to the publishers of `topic` not connected yet; with `drop_missing`, also closes
    /// the links to publishers not in the list (a `publisherUpdate` is the whole list).
    fn update_publishers(&self, topic: &str, publishers: Vec<String>, drop_missing: bool) {
        let mut subs = self.subs.locked();
        let Some(s) = subs.get_mut(topic) else { return };
        let me = self.uri();
        let mut want = BTreeSet::new();
        for u in publishers.into_iter().filter(|u| *u != me) {
            if want.len() == MAX_PUBLISHERS_PER_TOPIC {
                eprintln!(
                    "ferrobase: {topic}: more than {MAX_PUBLISHERS_PER_TOPIC} publishers; the others are ignored"
                );
                break;
            }
            want.insert(u);
        }
        s.connected.retain(|uri, stop| {
            let keep = !drop_missing || want.contains(uri);
            if !keep {
                stop.store(true, Ordering::Relaxed);
            }
            keep
        });
        for uri in want {
            if !s.connected.contains_key(&uri) {
                let stop = Arc::new(AtomicBool::new(false));
                s.connected.insert(uri.clone(), stop.clone());
                (s.connect)(uri, stop);
            }
        }
    }

    /// TCPROS connections open now: (in their handshake, served).
    pub fn open_connections(&self) -> (usize, usize) {
        self.dispatch.open_connections()
    }

    /// Statistics of a subscription.
    pub fn sub_stats(&self, topic: &str) -> Option<Arc<SubStats>> {
        self.subs.locked().get(&self.resolve(topic)).map(|s| s.stats.clone())
    }

    /// Advertises a service.
    pub fn advertise_service<S: RosService>(
        &self,
        name: &str,
        handler: impl Fn(S::Request) -> Result<S::Response, String> + Send + Sync + 'static,
    ) -> Result<(), NodeError> {
        let n = self.resolve(name);
        advertise_service::<S>(&self.dispatch, &n, handler);
        let api = format!("rosrpc://{}:{}", self.host, self.listener.port);
        self.master.register_service(&n, &api, &self.uri()).map_err(|e| NodeError::Master(e.to_string()))?;
        self.registrations.locked().push(Registration::Service(n));
        Ok(())
    }

    /// A parameter (or a whole namespace as a tree), resolved like a topic name.
    pub fn param(&self, name: &str) -> Option<crate::params::Value> {
        let key = resolve_name(name, &self.namespace, &self.name);
        match self.master.has_param(&key) {
            Ok(true) => self.master.get_param(&key).ok().map(|v| to_yaml(&v)),
            _ => None,
        }
    }

    /// Unregisters everything from the master.
    pub fn shutdown(&self) {
        self.shutdown.store(true, Ordering::Relaxed);
        let uri = self.uri();
        let regs = self.registrations.locked().clone();
        for r in regs {
            let _ = match r {
                Registration::Publisher(t, _) => self.master.unregister_publisher(&t, &uri).map(|_| ()),
                Registration::Subscriber(t, _) => self.master.unregister_subscriber(&t, &uri).map(|_| ()),
                Registration::Service(s) => {
                    let api = format!("rosrpc://{}:{}", self.host, self.listener.port);
                    self.master.unregister_service(&s, &api).map(|_| ())
                }
            };
        }
        for s in self.subs.locked().values() {
            for stop in s.connected.values() {
                stop.store(true, Ordering::Relaxed);
            }
        }
    }

    /// Every 2 s: if the master no longer knows this node (it restarted), register everything
    /// again; stops at shutdown.
    fn start_watchdog(node: &Arc<Self>) {
        let weak = Arc::downgrade(node);
        let _ = std::thread::Builder::new().name("ros-watchdog".into()).spawn(move || {
            let mut rounds = 0u64;
            loop {
                std::thread::sleep(Duration::from_secs(2));
                rounds += 1;
                let Some(n) = weak.upgrade() else { return };
                if n.is_shutdown() {
                    return;
                }
                if let Some(d) = n.clock.stalled_for().filter(|d| *d >= CLOCK_WARNING && rounds % 5 == 1) {
                    let what = if n.clock.has_time() { "has not moved" } else { "has not been published" };
                    eprintln!(
                        "ferrobase: {}: /use_sim_time is true and /clock {what} for {:.0} s: time stands at {:.3}",
                        n.name,
                        d.as_secs_f64(),
                        n.clock.now_secs()
                    );
                }
                let known = n.master.lookup_node(&n.name).map(|u| u == n.uri()).unwrap_or(false);
                if !known && n.master.get_uri().is_ok() {
                    eprintln!("ferrobase: the master at {} does not know {}; registering again", n.master_uri, n.name);
                    n.reregister();
                }
            }
        });
    }

    fn reregister(&self) {
        let uri = self.uri();
        let regs = self.registrations.locked().clone();
        for r in regs {
            match r {
                Registration::Publisher(t, ty) => {
                    let _ = self.master.register_publisher(&t, ty, &uri);
                }
                Registration::Subscriber(t, ty) => {
                    // A restarted master knows only the publishers that registered with it since;
                    // rospy and roscpp nodes never register again, so their live links stay.
                    if let Ok(p) = self.master.register_subscriber(&t, ty, &uri) {
                        self.update_publishers(&t, p, false);
                    }
                }
                Registration::Service(s) => {
                    let api = format!("rosrpc://{}:{}", self.host, self.listener.port);
                    let _ = self.master.register_service(&s, &api, &uri);
                }
            }
        }
    }
}

/// Asks a publisher's slave API for its TCPROS endpoint.
pub fn request_topic(publisher_uri: &str, caller_id: &str, topic: &str) -> Result<(String, u16), TcprosError> {
    let protocols = Value::Array(vec![Value::Array(vec![Value::Str("TCPROS".into())])]);
    let v = xmlrpc::call_limited(
        publisher_uri,
        "requestTopic",
        &[Value::Str(caller_id.into()), Value::Str(topic.into()), protocols],
        Duration::from_secs(5),
        MAX_REQUEST_TOPIC_RESPONSE,
    )
    .map_err(|e| TcprosError::Lookup(format!("requestTopic {topic} at {publisher_uri}: {e}")))?;
    let bad = || TcprosError::Lookup(format!("requestTopic {topic} at {publisher_uri}: unexpected reply"));
    let a = v.as_array().ok_or_else(bad)?;
    if a.first().and_then(Value::as_i32) != Some(1) {
        let msg = a.get(1).and_then(Value::as_str).unwrap_or("refused");
        return Err(TcprosError::Lookup(format!("requestTopic {topic} at {publisher_uri}: {msg}")));
    }
    let p = a.get(2).and_then(Value::as_array).ok_or_else(bad)?;
    let host = p.get(1).and_then(Value::as_str).ok_or_else(bad)?.to_string();
    let port = p.get(2).and_then(Value::as_i32).ok_or_else(bad)?;
    let port = u16::try_from(port).map_err(|_| {
        TcprosError::Lookup(format!("requestTopic {topic} at {publisher_uri}: port {port} is out of range"))
    })?;
    Ok((host, port))
}

/// Sleeps `d`, or less if `stop` is set meanwhile.
fn sleep_unless(stop: &AtomicBool, d: Duration) {
    let end = Instant::now() + d;
    while !stop.load(Ordering::Relaxed) {
        let left = end.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return;
        }
        std::thread::sleep(left.min(Duration::from_millis(50)));
    }
}

/// Subscribes `/tf` and `/tf_static` into a tf buffer (frames normalised, bad transforms logged
/// and skipped), as a tf2_ros::TransformListener does.
pub fn listen_tf(node: &Arc<Node>, tf: &Arc<Mutex<super::tf::TfBuffer>>) -> Result<(), NodeError> {
    for (topic, is_static) in [("/tf", false), ("/tf_static", true)] {
        let tf = tf.clone();
        let ignored = AtomicU64::new(0);
        let clock = node.clock().clone();
        node.subscribe::<super::msgs::tf2_msgs::TFMessage>(topic, move |m| {
            // The receiver's ROS time: with simulated time, a jump back clears the buffer.
            let now = clock.has_time().then(|| clock.now_secs());
            let mut b = tf.locked();
            for t in m.transforms {
                let tr = &t.transform;
                let st = super::tf::StampedTransform {
                    parent: t.header.frame_id.clone(),
                    child: t.child_frame_id.clone(),
                    stamp: t.header.stamp.to_secs_f64(),
                    translation: [tr.translation.x, tr.translation.y, tr.translation.z],
                    rotation: [tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w],
                };
                // Before the first /clock there is no time to judge stamps against.
                let r = match now {
                    Some(now) => b.insert_received(st, is_static, now),
                    None => b.insert(st, is_static),
                };
                if let Err(e) = r {
                    // Logged at the 1st, 2nd, 4th, 8th… (a flood of bad transforms is no log flood).
                    let k = ignored.fetch_add(1, Ordering::Relaxed) + 1;
                    if k.is_power_of_two() {
                        eprintln!("ferrobase: {topic}: {e} ({k} ignored so far)");
                    }
                }
            }
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ros_args_are_split_like_roscpp() {
        let a: Vec<String> = [
            "move_base",
            "__name:=mb",
            "__ns:=robot1",
            "_controller_frequency:=10.0",
            "cmd_vel:=/base/cmd",
            "--flag",
            "_name:=hello",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let r = parse_ros_args(&a);
        assert_eq!(r.name.as_deref(), Some("mb"));
        assert_eq!(r.namespace.as_deref(), Some("robot1"));
        assert_eq!(r.remaps, vec![("cmd_vel".to_string(), "/base/cmd".to_string())]);
        assert_eq!(r.params[0].0, "controller_frequency");
        assert_eq!(r.params[0].1.as_f64(), Some(10.0));
        assert_eq!(r.params[1].1.as_str(), Some("hello"));
        assert_eq!(r.rest, vec!["move_base".to_string(), "--flag".to_string()]);
    }
}
