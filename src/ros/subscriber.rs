//! The subscriber end of a TCPROS topic: connecting to one publisher, reading its frames (each
//! within its type's limit, [`max_frame_for`], and all of the process's within
//! [`MAX_INBOUND_BYTES`]), decoding them, and counting what did not decode.

use super::message::RosMessage;
use super::tcpros::{io_err, keepalive, read_step, Header, TcprosError, HANDSHAKE_TIMEOUT, MAX_FRAME};
use crate::sync::LockExt;
use std::io::{Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Bytes of incoming topic frames the whole process reads and handles at once, at most (with
/// [`max_frame_for`], what publishers can make the node hold).
pub const MAX_INBOUND_BYTES: usize = 512 << 20;

static INBOUND: AtomicUsize = AtomicUsize::new(0);

/// The largest frame a subscription of type `ty` takes: a generous bound on what real robots
/// send (a LaserScan of a million ranges with intensities is 8 MB), so that one publisher cannot
/// make a node decode, and its costmaps expand, hundreds of MiB; [`MAX_FRAME`] for maps, clouds
/// and images.
pub fn max_frame_for(ty: &str) -> usize {
    match ty {
        "nav_msgs/Odometry"
        | "geometry_msgs/PoseStamped"
        | "geometry_msgs/PoseWithCovarianceStamped"
        | "actionlib_msgs/GoalID"
        | "move_base_msgs/MoveBaseActionGoal" => 64 << 10,
        "sensor_msgs/CameraInfo" => 1 << 20,
        "sensor_msgs/LaserScan" => 8 << 20,
        "tf2_msgs/TFMessage" => 16 << 20,
        _ => MAX_FRAME,
    }
}

/// Bytes of one incoming frame counted against a budget (the process's: [`INBOUND`] and
/// [`MAX_INBOUND_BYTES`]) until dropped.
struct Inbound<'a> {
    count: &'a AtomicUsize,
    bytes: usize,
}

impl<'a> Inbound<'a> {
    fn reserve(count: &'a AtomicUsize, budget: usize, bytes: usize) -> Result<Self, TcprosError> {
        count
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, |n| n.checked_add(bytes).filter(|&t| t <= budget))
            .map(|_| Self { count, bytes })
            .map_err(|in_flight| TcprosError::OverBudget { bytes, in_flight })
    }
}

impl Drop for Inbound<'_> {
    fn drop(&mut self) {
        self.count.fetch_sub(self.bytes, Ordering::AcqRel);
    }
}

/// Counters of one subscription.
#[derive(Debug, Default)]
pub struct SubStats {
    /// Messages delivered.
    pub received: AtomicU64,
    /// Messages that did not decode (each also logged).
    pub malformed: AtomicU64,
    /// The last decode or connection error.
    pub last_error: Mutex<Option<String>>,
}

/// Connects to one publisher's TCPROS endpoint and delivers decoded messages to `cb` until the
/// connection ends or `stop` is set. Malformed messages are counted, logged and skipped.
pub fn subscribe_to<M: RosMessage>(
    addr: (&str, u16),
    caller_id: &str,
    topic: &str,
    stats: &SubStats,
    stop: &AtomicBool,
    cb: &(dyn Fn(M) + Send + Sync),
) -> Result<(), TcprosError> {
    let sa = (addr.0, addr.1)
        .to_socket_addrs()
        .map_err(io_err(format!("resolving {}:{}", addr.0, addr.1)))?
        .next()
        .ok_or_else(|| TcprosError::Lookup(format!("{}:{} does not resolve", addr.0, addr.1)))?;
    let mut s = TcpStream::connect_timeout(&sa, HANDSHAKE_TIMEOUT)
        .map_err(io_err(format!("connecting to {sa} for {topic}")))?;
    let _ = s.set_nodelay(true);
    keepalive::set(&s);
    let _ = s.set_read_timeout(Some(HANDSHAKE_TIMEOUT));
    let h = Header::from_pairs(&[
        ("callerid", caller_id),
        ("topic", topic),
        ("md5sum", M::md5()),
        ("type", M::TYPE),
        ("message_definition", M::definition()),
        ("tcp_nodelay", "1"),
    ]);
    s.write_all(&h.encode()).map_err(io_err(format!("handshake with {sa}")))?;
    let reply = Header::read_by(&mut s, Instant::now() + HANDSHAKE_TIMEOUT)?;
    if let Some(e) = reply.get("error") {
        return Err(TcprosError::Refused { peer: sa.to_string(), error: e.into() });
    }
    // Poll so `stop` is honoured on quiet topics.
    let _ = s.set_read_timeout(Some(Duration::from_millis(500)));
    loop {
        if stop.load(Ordering::Relaxed) {
            return Ok(());
        }
        let mut len = [0u8; 4];
        match read_exact_polling(&mut s, &mut len, stop) {
            Ok(true) => {}
            Ok(false) => return Ok(()),
            Err(e) => return Err(TcprosError::Io { context: format!("reading {topic} from {sa}"), source: e }),
        }
        let n = u32::from_le_bytes(len) as usize;
        if n > max_frame_for(M::TYPE) {
            return Err(TcprosError::TooLarge(n));
        }
        // Counted until handled; grown as the bytes arrive (a length prefix alone allocates nothing).
        let _inbound = Inbound::reserve(&INBOUND, MAX_INBOUND_BYTES, n)?;
        let mut buf = Vec::new();
        while buf.len() < n {
            let at = buf.len();
            buf.resize(at + read_step(at, n - at), 0);
            match read_exact_polling(&mut s, &mut buf[at..], stop) {
                Ok(true) => {}
                Ok(false) => return Ok(()),
                Err(e) => return Err(TcprosError::Io { context: format!("reading {topic} from {sa}"), source: e }),
            }
        }
        match M::from_bytes(&buf) {
            Ok(m) => {
                stats.received.fetch_add(1, Ordering::Relaxed);
                cb(m)
            }
            Err(e) => {
                let k = stats.malformed.fetch_add(1, Ordering::Relaxed) + 1;
                let text = format!("dropped malformed {} on {topic} from {sa} ({k} so far): {e}", M::TYPE);
                if k.is_power_of_two() {
                    eprintln!("ferrobase: {text}");
                }
                *stats.last_error.locked() = Some(text);
            }
        }
    }
}

/// `read_exact` that keeps waiting through read timeouts while `stop` is unset; false on EOF/stop.
fn read_exact_polling(s: &mut TcpStream, buf: &mut [u8], stop: &AtomicBool) -> std::io::Result<bool> {
    let mut got = 0;
    while got < buf.len() {
        if stop.load(Ordering::Relaxed) {
            return Ok(false);
        }
        match s.read(&mut buf[got..]) {
            Ok(0) => return Ok(false),
            Ok(n) => got += n,
            Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => continue,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        }
    }
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn incoming_frames_have_a_budget_and_per_type_limits() {
        assert!(max_frame_for("sensor_msgs/LaserScan") < MAX_FRAME);
        assert_eq!(max_frame_for("nav_msgs/OccupancyGrid"), MAX_FRAME);
        let count = AtomicUsize::new(0);
        let a = Inbound::reserve(&count, 100, 60).unwrap();
        assert!(matches!(Inbound::reserve(&count, 100, 41), Err(TcprosError::OverBudget { bytes: 41, in_flight: 60 })));
        let b = Inbound::reserve(&count, 100, 40).unwrap();
        drop((a, b));
        assert_eq!(count.load(Ordering::SeqCst), 0);
        drop(Inbound::reserve(&count, 100, 100).unwrap());
        let _c = Inbound::reserve(&count, 100, 1).unwrap();
        assert!(Inbound::reserve(&count, usize::MAX, usize::MAX).is_err(), "no overflow");
    }
}
