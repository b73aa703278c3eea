//! TCPROS: connection headers, and the topic and service connections over them (the subscriber
//! end of a topic is [`super::subscriber`]).
//!
//! One listener per node serves both topics and services (the header says which). Every
//! accepted connection does its handshake in its own thread, and the whole header must arrive
//! within [`HANDSHAKE_TIMEOUT`] (a peer trickling a byte at a time is cut off too), so an idle
//! connection never blocks the next subscriber; at most [`MAX_PENDING_HANDSHAKES`] handshakes and
//! [`MAX_CONNECTIONS`] connections run at once, and fewer from one address (more are closed at
//! once, a handshake over its cap before any thread is started for it), and a failing `accept`
//! (out of file descriptors) backs off instead of spinning; frames are allocated as their bytes
//! arrive, never from the length a peer claims; every subscriber of a topic has its own bounded
//! queue and writer thread, so one stalled subscriber drops its own messages and never stalls the
//! topic (a full queue drops its oldest message, as roscpp does, so the newest command is the
//! one delivered); service connections serve calls until the client closes them (persistent or not);
//! frame and header lengths are bounded; malformed messages are counted and reported, not
//! dropped silently.

use super::gate::{Gate, Pass};
use super::message::{RosMessage, RosService};
pub use super::subscriber::{subscribe_to, SubStats, MAX_INBOUND_BYTES};
use super::wire::WireError;
use crate::sync::LockExt;
use std::collections::{BTreeMap, VecDeque};
use std::io::{Read, Write};
use std::net::{IpAddr, Shutdown, TcpListener, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Largest connection header accepted.
pub const MAX_HEADER: usize = 1 << 20;
/// Largest message accepted (a 2000×2000 OccupancyGrid is 4 MB; point clouds can be larger).
pub const MAX_FRAME: usize = 256 << 20;
/// The whole connection header must arrive within this long.
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(5);
/// A service request, once its first byte has come, must be complete within this long.
pub const REQUEST_TIMEOUT: Duration = Duration::from_secs(10);
/// Connections still in their handshake, at most (more are closed at once).
pub const MAX_PENDING_HANDSHAKES: usize = 128;
/// Connections from one address still in their handshake, at most.
pub const MAX_PENDING_HANDSHAKES_PER_HOST: usize = 32;
/// Connections served at once (subscribers and service clients), at most.
pub const MAX_CONNECTIONS: usize = 1024;
/// Connections from one address served at once, at most.
pub const MAX_CONNECTIONS_PER_HOST: usize = 256;
/// How long the accept loop waits after `accept` fails (e.g. out of file descriptors).
pub const ACCEPT_BACKOFF: Duration = Duration::from_millis(100);
/// Bytes read per step when a frame arrives, at most (its buffer grows with what came).
pub(super) const READ_CHUNK: usize = 1 << 20;
/// The first step of a frame's buffer; each later step is at most what has arrived, so a peer
/// claiming a large frame and sending little makes the reader hold about twice what it sent.
pub(super) const FIRST_READ: usize = 64 << 10;

/// How far to grow a frame's buffer that holds `have` of its bytes with `left` still to come.
pub(super) fn read_step(have: usize, left: usize) -> usize {
    left.min(have.max(FIRST_READ)).min(READ_CHUNK)
}

/// A subscriber that cannot take a message within this long is dropped.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(5);

/// Why a TCPROS exchange failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TcprosError {
    /// Socket error.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A malformed connection header.
    #[error("bad connection header: {0}")]
    Header(String),
    /// The peer refused the connection (its header has `error=`).
    #[error("{peer} refused: {error}")]
    Refused {
        /// Who.
        peer: String,
        /// Their error text.
        error: String,
    },
    /// A message that does not decode.
    #[error("malformed {ty} message: {source}")]
    Decode {
        /// Message type.
        ty: &'static str,
        /// The cause.
        source: WireError,
    },
    /// A frame longer than allowed.
    #[error("frame of {0} bytes exceeds the limit")]
    TooLarge(usize),
    /// Taking a frame would put more than [`MAX_INBOUND_BYTES`] in flight in the process.
    #[error("a frame of {bytes} bytes would exceed the {MAX_INBOUND_BYTES}-byte budget of incoming frames ({in_flight} in flight)")]
    OverBudget {
        /// The frame's length.
        bytes: usize,
        /// Bytes of other frames being read or handled now.
        in_flight: usize,
    },
    /// The service handler failed (its text goes back to the caller).
    #[error("service call failed: {0}")]
    Service(String),
    /// Name resolution or master lookups.
    #[error("{0}")]
    Lookup(String),
}

pub(super) fn io_err(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> TcprosError {
    let context = context.into();
    move |source| TcprosError::Io { context, source }
}

/// A connection header: `key=value` fields.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Header(pub BTreeMap<String, String>);

impl Header {
    /// A header from pairs.
    pub fn from_pairs(pairs: &[(&str, &str)]) -> Self {
        Self(pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect())
    }

    /// A field.
    pub fn get(&self, k: &str) -> Option<&str> {
        self.0.get(k).map(|s| s.as_str())
    }

    /// The wire form, with its 4-byte length prefix.
    pub fn encode(&self) -> Vec<u8> {
        let mut body = Vec::new();
        for (k, v) in &self.0 {
            let f = format!("{k}={v}");
            body.extend_from_slice(&(f.len() as u32).to_le_bytes());
            body.extend_from_slice(f.as_bytes());
        }
        let mut out = (body.len() as u32).to_le_bytes().to_vec();
        out.extend(body);
        out
    }

    /// Parses a header body (without its outer length).
    pub fn decode(body: &[u8]) -> Result<Self, TcprosError> {
        let mut m = BTreeMap::new();
        let mut i = 0;
        while i < body.len() {
            if body.len() - i < 4 {
                return Err(TcprosError::Header("truncated field length".into()));
            }
            let n = u32::from_le_bytes([body[i], body[i + 1], body[i + 2], body[i + 3]]) as usize;
            i += 4;
            if n > body.len() - i {
                return Err(TcprosError::Header(format!("field of {n} bytes, {} left", body.len() - i)));
            }
            let f =
                std::str::from_utf8(&body[i..i + n]).map_err(|_| TcprosError::Header("field is not UTF-8".into()))?;
            i += n;
            let Some((k, v)) = f.split_once('=') else {
                return Err(TcprosError::Header(format!("field '{f}' has no '='")));
            };
            m.insert(k.to_string(), v.to_string());
        }
        Ok(Self(m))
    }

    /// Reads a header from a stream.
    pub fn read(s: &mut impl Read) -> Result<Self, TcprosError> {
        let body = read_frame(s, MAX_HEADER, "reading a connection header")?;
        Self::decode(&body)
    }

    /// Reads a header that must be complete by `deadline`.
    pub fn read_by(s: &mut TcpStream, deadline: Instant) -> Result<Self, TcprosError> {
        let body = read_frame_by(s, MAX_HEADER, Some(deadline), "reading a connection header")?;
        Self::decode(&body)
    }
}

/// Appends exactly `n` bytes from `s` to `buf`, growing it as they arrive (a peer claiming a
/// large frame and sending little costs little).
fn read_growing(s: &mut impl Read, buf: &mut Vec<u8>, n: usize) -> std::io::Result<()> {
    let (start, end) = (buf.len(), buf.len() + n);
    while buf.len() < end {
        let step = read_step(buf.len() - start, end - buf.len());
        let at = buf.len();
        buf.resize(at + step, 0);
        let got = loop {
            match s.read(&mut buf[at..]) {
                Ok(0) => {
                    buf.truncate(at);
                    return Err(std::io::ErrorKind::UnexpectedEof.into());
                }
                Ok(k) => break k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => {
                    buf.truncate(at);
                    return Err(e);
                }
            }
        };
        buf.truncate(at + got);
    }
    Ok(())
}

/// Reads one length-prefixed frame of at most `max` bytes.
pub fn read_frame(s: &mut impl Read, max: usize, what: &str) -> Result<Vec<u8>, TcprosError> {
    let mut len = [0u8; 4];
    s.read_exact(&mut len).map_err(io_err(what))?;
    let n = u32::from_le_bytes(len) as usize;
    if n > max {
        return Err(TcprosError::TooLarge(n));
    }
    let mut buf = Vec::new();
    read_growing(s, &mut buf, n).map_err(io_err(what))?;
    Ok(buf)
}

/// A [`Read`] over a socket whose reads all end by `deadline` (each read's timeout is what is
/// left), so a peer cannot stretch a frame by trickling bytes.
struct ByDeadline<'a> {
    s: &'a mut TcpStream,
    deadline: Instant,
}

impl Read for ByDeadline<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let left = self.deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(std::io::Error::new(std::io::ErrorKind::TimedOut, "deadline passed"));
        }
        self.s.set_read_timeout(Some(left))?;
        self.s.read(buf)
    }
}

/// [`read_frame`] on a socket, the whole frame by `deadline` (`None`: waits for the first byte
/// as long as it takes, then the rest within [`REQUEST_TIMEOUT`]).
fn read_frame_by(s: &mut TcpStream, max: usize, deadline: Option<Instant>, what: &str) -> Result<Vec<u8>, TcprosError> {
    let mut first = [0u8; 1];
    match deadline {
        Some(d) => ByDeadline { s, deadline: d }.read_exact(&mut first),
        None => {
            let _ = s.set_read_timeout(None);
            s.read_exact(&mut first)
        }
    }
    .map_err(io_err(what))?;
    let deadline = deadline.unwrap_or_else(|| Instant::now() + REQUEST_TIMEOUT);
    let mut r = ByDeadline { s, deadline };
    let mut rest = [0u8; 3];
    r.read_exact(&mut rest).map_err(io_err(what))?;
    let n = u32::from_le_bytes([first[0], rest[0], rest[1], rest[2]]) as usize;
    if n > max {
        return Err(TcprosError::TooLarge(n));
    }
    let mut buf = Vec::new();
    read_growing(&mut r, &mut buf, n).map_err(io_err(what))?;
    Ok(buf)
}

fn write_frame(s: &mut impl Write, body: &[u8], what: &str) -> Result<(), TcprosError> {
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&(body.len() as u32).to_le_bytes());
    out.extend_from_slice(body);
    s.write_all(&out).map_err(io_err(what))
}

/// TCP keep-alive as roscpp sets it on topic connections: probes after [`KEEPALIVE_IDLE_S`] s
/// of silence, every [`KEEPALIVE_INTERVAL_S`] s, [`KEEPALIVE_PROBES`] of them; a peer that
/// vanished (power lost, cable cut) then ends the connection, and the subscription is tried
/// again, instead of a read waiting on a dead socket for ever.
pub const KEEPALIVE_IDLE_S: i32 = 60;
/// See [`KEEPALIVE_IDLE_S`].
pub const KEEPALIVE_INTERVAL_S: i32 = 10;
/// See [`KEEPALIVE_IDLE_S`].
pub const KEEPALIVE_PROBES: i32 = 9;

pub(super) mod keepalive {
    use socket2::{SockRef, TcpKeepalive};
    use std::net::TcpStream;
    use std::time::Duration;

    /// Sets the options; a failure leaves the socket as it was (keep-alive is a help, not a need).
    pub(in crate::ros) fn set(s: &TcpStream) {
        let secs = |n: i32| Duration::from_secs(n.unsigned_abs().into());
        let ka = TcpKeepalive::new()
            .with_time(secs(super::KEEPALIVE_IDLE_S))
            .with_interval(secs(super::KEEPALIVE_INTERVAL_S))
            .with_retries(super::KEEPALIVE_PROBES.unsigned_abs());
        let _ = SockRef::from(s).set_tcp_keepalive(&ka);
    }
}

/// What the node's listener dispatches incoming connections to.
pub struct Dispatch {
    topics: Mutex<BTreeMap<String, Arc<PublisherShared>>>,
    services: Mutex<BTreeMap<String, Arc<ServiceShared>>>,
    /// The node's name (`callerid` of its headers).
    pub caller_id: String,
    next_id: AtomicU64,
    /// Connections in their handshake, and served.
    handshakes: Arc<Gate>,
    serving: Arc<Gate>,
    /// Connections closed at once for a cap, in all.
    refused: AtomicU64,
}

/// Bus statistics of one connection (for getBusInfo).
#[derive(Debug, Clone)]
pub struct ConnectionInfo {
    /// Connection id.
    pub id: i32,
    /// The peer's caller id (or URI).
    pub peer: String,
    /// "o" for outbound (we publish), "i" for inbound.
    pub direction: String,
    /// The topic.
    pub topic: String,
    /// Still connected.
    pub connected: bool,
}

impl Dispatch {
    /// An empty dispatcher for a node.
    pub fn new(caller_id: &str) -> Arc<Self> {
        Arc::new(Self {
            topics: Mutex::default(),
            services: Mutex::default(),
            caller_id: caller_id.into(),
            next_id: AtomicU64::new(0),
            handshakes: Gate::new(MAX_PENDING_HANDSHAKES, MAX_PENDING_HANDSHAKES_PER_HOST),
            serving: Gate::new(MAX_CONNECTIONS, MAX_CONNECTIONS_PER_HOST),
            refused: AtomicU64::new(0),
        })
    }

    fn next_id(&self) -> u64 {
        self.next_id.fetch_add(1, Ordering::Relaxed) + 1
    }

    /// Outbound connections of every topic.
    pub fn connections(&self) -> Vec<ConnectionInfo> {
        let topics = self.topics.locked();
        let mut out = Vec::new();
        for p in topics.values() {
            for s in p.subs.locked().iter() {
                out.push(ConnectionInfo {
                    id: s.id as i32,
                    peer: s.caller_id.clone(),
                    direction: "o".into(),
                    topic: p.topic.clone(),
                    connected: s.alive.load(Ordering::Relaxed),
                });
            }
        }
        out
    }

    /// Connections closed at once because a cap was reached, in all.
    pub fn refused(&self) -> u64 {
        self.refused.load(Ordering::Relaxed)
    }

    fn refuse_over_cap(&self, what: &str) {
        let k = self.refused.fetch_add(1, Ordering::Relaxed) + 1;
        if k.is_power_of_two() {
            eprintln!("ferrobase: {}: closed a TCPROS connection: {what} ({k} so far)", self.caller_id);
        }
    }

    /// Whether this node publishes `topic`.
    pub fn publishes(&self, topic: &str) -> bool {
        self.topics.locked().contains_key(topic)
    }

    /// Connections open now: in their handshake, and served.
    pub fn open_connections(&self) -> (usize, usize) {
        (self.handshakes.open(), self.serving.open())
    }

    /// Serves one accepted connection: the handshake (by a deadline), then the topic or service.
    fn serve(self: &Arc<Self>, mut s: TcpStream, ip: IpAddr, handshake: Pass) {
        let _ = s.set_nodelay(true);
        let h = match Header::read_by(&mut s, Instant::now() + HANDSHAKE_TIMEOUT) {
            Ok(h) => h,
            Err(_) => return,
        };
        drop(handshake);
        let _serving = match self.serving.enter(ip) {
            Ok(p) => p,
            Err(full) => {
                self.refuse_over_cap(&full.to_string());
                refuse(&mut s, &format!("too many connections: {full}"));
                return;
            }
        };
        if let Some(topic) = h.get("topic") {
            let p = self.topics.locked().get(topic).cloned();
            match p {
                Some(p) => p.add_subscriber(self, s, &h),
                None => refuse(&mut s, &format!("{} does not publish {topic}", self.caller_id)),
            }
        } else if let Some(service) = h.get("service") {
            let sv = self.services.locked().get(service).cloned();
            match sv {
                Some(sv) => sv.serve(self, s, &h),
                None => refuse(&mut s, &format!("{} does not provide {service}", self.caller_id)),
            }
        } else {
            refuse(&mut s, "header has neither topic nor service");
        }
    }
}

fn refuse(s: &mut TcpStream, error: &str) {
    let _ = s.write_all(&Header::from_pairs(&[("error", error)]).encode());
    let _ = s.shutdown(Shutdown::Both);
}

/// The node's TCPROS listener.
pub struct Listener {
    /// Port.
    pub port: u16,
    stop: Arc<AtomicBool>,
}

impl Listener {
    /// Binds `host:0` and serves connections for `dispatch` until dropped.
    pub fn start(bind_host: &str, dispatch: Arc<Dispatch>) -> Result<Self, TcprosError> {
        let l = TcpListener::bind((bind_host, 0)).map_err(io_err("binding the TCPROS port"))?;
        let port = l.local_addr().map_err(io_err("TCPROS port"))?.port();
        let stop = Arc::new(AtomicBool::new(false));
        let stop2 = stop.clone();
        std::thread::Builder::new()
            .name("tcpros-accept".into())
            .spawn(move || {
                for s in l.incoming() {
                    if stop2.load(Ordering::Relaxed) {
                        break;
                    }
                    let s = match s {
                        Ok(s) => s,
                        Err(e) => {
                            // EMFILE and the like: retrying at once would spin.
                            dispatch.refuse_over_cap(&format!("accept failed: {e}"));
                            std::thread::sleep(ACCEPT_BACKOFF);
                            continue;
                        }
                    };
                    let Ok(peer) = s.peer_addr() else { continue };
                    // Taken here, before a thread is started, so a flood costs no thread each.
                    let pass = match dispatch.handshakes.enter(peer.ip()) {
                        Ok(p) => p,
                        Err(full) => {
                            dispatch.refuse_over_cap(&format!("handshakes: {full}"));
                            continue; // dropping `s` closes it
                        }
                    };
                    let d = dispatch.clone();
                    let _ = std::thread::Builder::new()
                        .name("tcpros-conn".into())
                        .spawn(move || d.serve(s, peer.ip(), pass));
                }
            })
            .map_err(io_err("starting the TCPROS thread"))?;
        Ok(Self { port, stop })
    }
}

impl Drop for Listener {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        // wake the accept loop
        let _ = TcpStream::connect_timeout(
            &std::net::SocketAddr::from(([127, 0, 0, 1], self.port)),
            Duration::from_millis(200),
        );
    }
}

struct SubConn {
    id: u64,
    caller_id: String,
    queue: Arc<SubQueue>,
    alive: Arc<AtomicBool>,
}

/// One subscriber's outgoing messages: at most `cap`, the oldest dropped when full (roscpp's
/// `Publication` queue), and whether the writer is in the middle of a write (for [`Publisher::flush`]).
struct SubQueue {
    state: Mutex<QueueState>,
    cv: Condvar,
    cap: usize,
}

#[derive(Default)]
struct QueueState {
    msgs: VecDeque<Arc<Vec<u8>>>,
    writing: bool,
    closed: bool,
}

impl SubQueue {
    fn new(cap: usize) -> Self {
        Self { state: Mutex::new(QueueState::default()), cv: Condvar::new(), cap: cap.max(1) }
    }

    fn lock(&self) -> MutexGuard<'_, QueueState> {
        self.state.locked()
    }

    /// Queues `m`; returns how many older messages were dropped to make room (0 or 1), or
    /// `None` if the writer has gone.
    fn push(&self, m: Arc<Vec<u8>>) -> Option<usize> {
        let mut s = self.lock();
        if s.closed {
            return None;
        }
        let mut dropped = 0;
        while s.msgs.len() >= self.cap {
            s.msgs.pop_front();
            dropped += 1;
        }
        s.msgs.push_back(m);
        drop(s);
        self.cv.notify_all();
        Some(dropped)
    }

    /// The next message for the writer (marking a write in progress); `None` once closed.
    fn pop(&self) -> Option<Arc<Vec<u8>>> {
        let mut s = self.lock();
        s.writing = false;
        self.cv.notify_all();
        loop {
            if s.closed {
                return None;
            }
            if let Some(m) = s.msgs.pop_front() {
                s.writing = true;
                return Some(m);
            }
            s = self.cv.wait(s).unwrap_or_else(|e| e.into_inner());
        }
    }

    fn close(&self) {
        let mut s = self.lock();
        s.closed = true;
        s.msgs.clear();
        s.writing = false;
        drop(s);
        self.cv.notify_all();
    }

    /// Waits until everything queued has been written (or the writer gave up), at most until
    /// `deadline`; true if drained.
    fn drain(&self, deadline: Instant) -> bool {
        let mut s = self.lock();
        while !s.closed && (s.writing || !s.msgs.is_empty()) {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            s = self.cv.wait_timeout(s, left).unwrap_or_else(|e| e.into_inner()).0;
        }
        true
    }
}

/// Shared state of one advertised topic.
pub struct PublisherShared {
    /// Resolved topic name.
    pub topic: String,
    ty: &'static str,
    md5: &'static str,
    definition: &'static str,
    latch: bool,
    queue: usize,
    last: Mutex<Option<Arc<Vec<u8>>>>,
    subs: Mutex<Vec<SubConn>>,
    /// Messages dropped for full subscriber queues, over the topic's life (subscribers cut off
    /// for stalling are forgotten; their drops are not).
    dropped: AtomicU64,
}

impl Drop for PublisherShared {
    fn drop(&mut self) {
        for s in self.subs.get_mut().unwrap_or_else(|e| e.into_inner()).iter() {
            s.queue.close();
        }
    }
}

impl PublisherShared {
    fn add_subscriber(&self, d: &Dispatch, mut s: TcpStream, h: &Header) {
        let their = h.get("md5sum").unwrap_or("");
        if their != "*" && their != self.md5 {
            refuse(
                &mut s,
                &format!(
                    "md5sum mismatch on {}: {} publishes {} ({}), subscriber expects {their}",
                    self.topic, d.caller_id, self.ty, self.md5
                ),
            );
            return;
        }
        let reply = Header::from_pairs(&[
            ("callerid", &d.caller_id),
            ("md5sum", self.md5),
            ("type", self.ty),
            ("message_definition", self.definition),
            ("latching", if self.latch { "1" } else { "0" }),
            ("topic", &self.topic),
        ]);
        let _ = s.set_write_timeout(Some(WRITE_TIMEOUT));
        if s.write_all(&reply.encode()).is_err() {
            return;
        }
        keepalive::set(&s);
        let queue = Arc::new(SubQueue::new(self.queue));
        let alive = Arc::new(AtomicBool::new(true));
        if self.latch {
            if let Some(m) = self.last.locked().clone() {
                let _ = queue.push(m);
            }
        }
        let caller = h.get("callerid").unwrap_or("unknown").to_string();
        self.subs.locked().push(SubConn {
            id: d.next_id(),
            caller_id: caller,
            queue: queue.clone(),
            alive: alive.clone(),
        });
        writer_loop(s, &queue, alive);
    }
}

/// Writes queued messages to one subscriber until it fails or the publisher goes away.
fn writer_loop(mut s: TcpStream, queue: &SubQueue, alive: Arc<AtomicBool>) {
    while let Some(m) = queue.pop() {
        if write_frame(&mut s, &m, "writing to a subscriber").is_err() {
            break;
        }
    }
    queue.close();
    alive.store(false, Ordering::Relaxed);
    let _ = s.shutdown(Shutdown::Both);
}

/// A typed publisher. Publishing never blocks: each subscriber has its own queue.
pub struct Publisher<M: RosMessage> {
    shared: Arc<PublisherShared>,
    _m: std::marker::PhantomData<fn(M)>,
}

impl<M: RosMessage> Clone for Publisher<M> {
    fn clone(&self) -> Self {
        Self { shared: self.shared.clone(), _m: std::marker::PhantomData }
    }
}

impl<M: RosMessage> Publisher<M> {
    /// Registers a topic with the dispatcher (the node registers it with the master).
    pub fn new(d: &Dispatch, topic: &str, queue: usize, latch: bool) -> Self {
        let shared = Arc::new(PublisherShared {
            topic: topic.into(),
            ty: M::TYPE,
            md5: M::md5(),
            definition: M::definition(),
            latch,
            queue,
            last: Mutex::new(None),
            subs: Mutex::new(Vec::new()),
            dropped: AtomicU64::new(0),
        });
        d.topics.locked().insert(topic.into(), shared.clone());
        Self { shared, _m: std::marker::PhantomData }
    }

    /// The topic.
    pub fn topic(&self) -> &str {
        &self.shared.topic
    }

    /// Sends a message to every connected subscriber (and keeps it for late ones when latched).
    /// Returns how many subscribers took it.
    pub fn publish(&self, m: &M) -> usize {
        self.publish_bytes(Arc::new(m.to_bytes()))
    }

    /// Sends pre-serialised bytes.
    pub fn publish_bytes(&self, bytes: Arc<Vec<u8>>) -> usize {
        if self.shared.latch {
            *self.shared.last.locked() = Some(bytes.clone());
        }
        let mut subs = self.shared.subs.locked();
        subs.retain(|s| s.alive.load(Ordering::Relaxed));
        let mut n = 0;
        for s in subs.iter() {
            match s.queue.push(bytes.clone()) {
                Some(dropped) => {
                    n += 1;
                    self.shared.dropped.fetch_add(dropped as u64, Ordering::Relaxed);
                }
                None => s.alive.store(false, Ordering::Relaxed),
            }
        }
        n
    }

    /// Waits until every connected subscriber has been written everything published so far (or
    /// was cut off), at most `timeout`; true if all were drained. What a node calls before it
    /// exits, so its last message (a zero velocity) leaves the process.
    pub fn flush(&self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        let queues: Vec<Arc<SubQueue>> = self.shared.subs.locked().iter().map(|s| s.queue.clone()).collect();
        queues.iter().all(|q| q.drain(deadline))
    }

    /// Connected subscribers.
    pub fn num_subscribers(&self) -> usize {
        self.shared
            .subs
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .iter()
            .filter(|s| s.alive.load(Ordering::Relaxed))
            .count()
    }

    /// Messages dropped for slow subscribers (the oldest of a full queue), in total (including
    /// subscribers since cut off).
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }
}

type ServiceFn = dyn Fn(&[u8]) -> Result<Vec<u8>, String> + Send + Sync;

/// One advertised service.
pub struct ServiceShared {
    name: String,
    ty: &'static str,
    md5: &'static str,
    req_type: &'static str,
    resp_type: &'static str,
    handler: Box<ServiceFn>,
}

impl ServiceShared {
    fn serve(&self, d: &Dispatch, mut s: TcpStream, h: &Header) {
        let their = h.get("md5sum").unwrap_or("*");
        if their != "*" && their != self.md5 {
            refuse(&mut s, &format!("md5sum mismatch on service {}: {} vs {their}", self.name, self.md5));
            return;
        }
        let reply = Header::from_pairs(&[
            ("callerid", &d.caller_id),
            ("md5sum", self.md5),
            ("type", self.ty),
            ("request_type", self.req_type),
            ("response_type", self.resp_type),
        ]);
        let _ = s.set_write_timeout(Some(WRITE_TIMEOUT));
        if s.write_all(&reply.encode()).is_err() || h.get("probe") == Some("1") {
            return;
        }
        // Calls until the client closes: persistent connections get every call answered; each
        // request, once begun, must be complete within REQUEST_TIMEOUT.
        while let Ok(req) = read_frame_by(&mut s, MAX_FRAME, None, "reading a service request") {
            let (ok, body) = match (self.handler)(&req) {
                Ok(b) => (1u8, b),
                // a failed call answers ok = 0 and the error text as the frame
                Err(e) => (0u8, e.into_bytes()),
            };
            if s.write_all(&[ok]).is_err() || write_frame(&mut s, &body, "writing a service response").is_err() {
                break;
            }
        }
    }
}

/// Registers a service handler with the dispatcher (the node registers it with the master).
pub fn advertise_service<S: RosService>(
    d: &Dispatch,
    name: &str,
    handler: impl Fn(S::Request) -> Result<S::Response, String> + Send + Sync + 'static,
) {
    let f = move |bytes: &[u8]| -> Result<Vec<u8>, String> {
        let req = S::Request::from_bytes(bytes).map_err(|e| format!("malformed {} request: {e}", S::TYPE))?;
        handler(req).map(|r| r.to_bytes())
    };
    let shared = Arc::new(ServiceShared {
        name: name.into(),
        ty: S::TYPE,
        md5: S::md5(),
        req_type: S::Request::TYPE,
        resp_type: S::Response::TYPE,
        handler: Box::new(f),
    });
    d.services.locked().insert(name.into(), shared);
}

/// Calls a service at a `rosrpc://host:port` URI.
pub fn call_service<S: RosService>(
    uri: &str,
    caller_id: &str,
    name: &str,
    req: &S::Request,
) -> Result<S::Response, TcprosError> {
    let hp = uri.trim_start_matches("rosrpc://").trim_end_matches('/');
    let sa = hp
        .to_socket_addrs()
        .map_err(io_err(format!("resolving {hp}")))?
        .next()
        .ok_or_else(|| TcprosError::Lookup(format!("{hp} does not resolve")))?;
    let mut s = TcpStream::connect_timeout(&sa, HANDSHAKE_TIMEOUT).map_err(io_err(format!("connecting to {sa}")))?;
    let _ = s.set_read_timeout(Some(Duration::from_secs(30)));
    let h =
        Header::from_pairs(&[("callerid", caller_id), ("service", name), ("md5sum", S::md5()), ("persistent", "0")]);
    s.write_all(&h.encode()).map_err(io_err("service handshake"))?;
    let reply = Header::read_by(&mut s, Instant::now() + HANDSHAKE_TIMEOUT)?;
    if let Some(e) = reply.get("error") {
        return Err(TcprosError::Refused { peer: sa.to_string(), error: e.into() });
    }
    write_frame(&mut s, &req.to_bytes(), "sending a service request")?;
    // The whole response within 30 s of the request, however the server trickles it.
    let mut r = ByDeadline { s: &mut s, deadline: Instant::now() + Duration::from_secs(30) };
    let mut ok = [0u8; 1];
    r.read_exact(&mut ok).map_err(io_err("reading a service response"))?;
    let body = read_frame(&mut r, MAX_FRAME, "reading a service response")?;
    if ok[0] != 1 {
        return Err(TcprosError::Service(String::from_utf8_lossy(&body).into_owned()));
    }
    S::Response::from_bytes(&body).map_err(|source| TcprosError::Decode { ty: S::Response::TYPE, source })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (issue 27, found by the `tcpros` fuzz target): a 35-byte header claiming a
    /// longer frame made the reader allocate 2 MiB (a whole read chunk, then another), so 128
    /// trickling handshakes held 256 MiB.
    #[test]
    fn a_frame_claiming_more_than_it_sends_allocates_with_what_arrived() {
        let mut input = (MAX_HEADER as u32).to_le_bytes().to_vec();
        input.extend_from_slice(&[b'x'; 31]);
        let mut buf = Vec::new();
        let mut r = std::io::Cursor::new(&input[4..]);
        assert!(read_growing(&mut r, &mut buf, MAX_HEADER).is_err(), "the frame is truncated");
        assert_eq!(buf.len(), 31);
        assert!(buf.capacity() <= 2 * FIRST_READ, "{} bytes held for 31 received", buf.capacity());
        assert!(matches!(read_frame(&mut std::io::Cursor::new(&input), MAX_HEADER, "t"), Err(TcprosError::Io { .. })));
        // A frame that does arrive is read whole, through several steps.
        let body: Vec<u8> = (0..3 * READ_CHUNK + 5).map(|i| i as u8).collect();
        let mut framed = (body.len() as u32).to_le_bytes().to_vec();
        framed.extend_from_slice(&body);
        assert_eq!(read_frame(&mut std::io::Cursor::new(&framed), MAX_FRAME, "t").unwrap(), body);
    }

    #[test]
    fn header_round_trip_and_malformed_headers() {
        let h = Header::from_pairs(&[("callerid", "/move_base"), ("topic", "/cmd_vel"), ("md5sum", "abc=d")]);
        let enc = h.encode();
        let body = &enc[4..];
        assert_eq!(Header::decode(body).unwrap(), h);
        assert_eq!(Header::decode(body).unwrap().get("md5sum"), Some("abc=d"));
        assert!(Header::decode(&[10, 0, 0, 0, b'a']).is_err());
        assert!(Header::decode(&[3, 0, 0, 0, b'a', b'b', b'c']).is_err());
        assert!(Header::decode(&[1, 0]).is_err());
        let huge = (u32::MAX).to_le_bytes();
        assert!(matches!(read_frame(&mut &huge[..], MAX_HEADER, "t"), Err(TcprosError::TooLarge(_))));
    }

    #[test]
    fn topic_sockets_get_roscpps_keepalive() {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        let s = TcpStream::connect(l.local_addr().unwrap()).unwrap();
        keepalive::set(&s);
        let r = socket2::SockRef::from(&s);
        let secs = |d: std::time::Duration| d.as_secs() as i32;
        assert!(r.keepalive().unwrap());
        assert_eq!(secs(r.keepalive_time().unwrap()), KEEPALIVE_IDLE_S);
        assert_eq!(secs(r.keepalive_interval().unwrap()), KEEPALIVE_INTERVAL_S);
        assert_eq!(r.keepalive_retries().unwrap() as i32, KEEPALIVE_PROBES);
    }

    #[test]
    fn a_full_subscriber_queue_drops_its_oldest_message() {
        let q = SubQueue::new(2);
        let m = |b: u8| Arc::new(vec![b]);
        assert_eq!(q.push(m(1)), Some(0));
        assert_eq!(q.push(m(2)), Some(0));
        assert_eq!(q.push(m(3)), Some(1), "the queue was full");
        assert_eq!(q.pop().as_deref(), Some(&vec![2]));
        assert_eq!(q.pop().as_deref(), Some(&vec![3]), "the newest message is the one kept");
        // A write in progress is not drained until the writer comes back for the next message.
        assert!(!q.drain(Instant::now() + Duration::from_millis(10)));
        q.close();
        assert!(q.drain(Instant::now()));
        assert_eq!(q.push(m(4)), None, "a closed queue refuses messages");
        assert_eq!(q.pop(), None);
    }
}
