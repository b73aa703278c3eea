//! Every message type a node decodes from the network, fed random bytes: no panic, and what a
//! decode allocates is bounded by the bytes it was given (a length field cannot make the decoder
//! allocate what the frame does not hold). A counting allocator measures the peak; nothing else
//! runs in this binary while it does (one test).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use ferrobase::ros::msgs::actionlib_msgs::{GoalID, GoalStatusArray};
use ferrobase::ros::msgs::geometry_msgs::{PoseStamped, PoseWithCovarianceStamped};
use ferrobase::ros::msgs::map_msgs::OccupancyGridUpdate;
use ferrobase::ros::msgs::move_base_msgs::MoveBaseActionGoal;
use ferrobase::ros::msgs::nav_msgs::{OccupancyGrid, Odometry, Path};
use ferrobase::ros::msgs::sensor_msgs::{CameraInfo, Image, LaserScan, PointCloud2};
use ferrobase::ros::msgs::std_msgs::Float32MultiArray;
use ferrobase::ros::msgs::tf2_msgs::TFMessage;
use ferrobase::ros::RosMessage;

struct Counting;

static NOW: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded to `System` with the same layout and pointer; the counters
// are only statistics.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let n = NOW.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
        PEAK.fetch_max(n, Ordering::Relaxed);
        // SAFETY: forwarded as received.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        NOW.fetch_sub(layout.size(), Ordering::Relaxed);
        // SAFETY: forwarded as received; `ptr` came from `alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// In-memory bytes a decoded message may take per wire byte (an empty string is 4 wire bytes
/// and a 24-byte `String`), plus a constant.
const PER_BYTE: usize = 16;
const BASE: usize = 4096;

/// The peak of what decoding `b` as `M` allocated beyond what was live before.
fn peak_of<M: RosMessage>(b: &[u8]) -> usize {
    let before = NOW.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let r = M::from_bytes(b);
    let peak = PEAK.load(Ordering::Relaxed) - before;
    drop(r);
    peak
}

#[test]
fn random_bytes_decode_within_an_allocation_bound() {
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    type Decode = (&'static str, fn(&[u8]) -> usize);
    let decoders: [Decode; 15] = [
        ("OccupancyGrid", peak_of::<OccupancyGrid>),
        ("OccupancyGridUpdate", peak_of::<OccupancyGridUpdate>),
        ("LaserScan", peak_of::<LaserScan>),
        ("PointCloud2", peak_of::<PointCloud2>),
        ("Image", peak_of::<Image>),
        ("CameraInfo", peak_of::<CameraInfo>),
        ("TFMessage", peak_of::<TFMessage>),
        ("Odometry", peak_of::<Odometry>),
        ("PoseStamped", peak_of::<PoseStamped>),
        ("PoseWithCovarianceStamped", peak_of::<PoseWithCovarianceStamped>),
        ("MoveBaseActionGoal", peak_of::<MoveBaseActionGoal>),
        ("GoalID", peak_of::<GoalID>),
        ("GoalStatusArray", peak_of::<GoalStatusArray>),
        ("Path", peak_of::<Path>),
        ("Float32MultiArray", peak_of::<Float32MultiArray>),
    ];
    let mut worst = (0.0f64, "", 0usize);
    for len in (0..2000).step_by(7) {
        for _ in 0..10 {
            // Small values are likelier to be accepted as lengths, which reaches deeper paths;
            // 0xFF runs make lengths that claim far more than the frame holds.
            let b: Vec<u8> = (0..len)
                .map(|_| match next() % 4 {
                    0 => (next() % 4) as u8,
                    1 => 0xFF,
                    _ => next() as u8,
                })
                .collect();
            for (name, decode) in &decoders {
                let peak = decode(&b);
                assert!(peak <= BASE + PER_BYTE * len, "{name} of {len} bytes allocated {peak} bytes");
                let ratio = peak as f64 / (len.max(1)) as f64;
                if ratio > worst.0 && len > 100 {
                    worst = (ratio, name, len);
                }
            }
        }
    }
    println!(
        "worst allocation per input byte (inputs over 100 bytes): {:.2} ({} of {} bytes)",
        worst.0, worst.1, worst.2
    );
}
