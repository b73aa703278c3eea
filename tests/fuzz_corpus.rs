//! The fuzz targets (fuzz/src/targets.rs) run over the committed corpus (fuzz/corpus/<target>/):
//! what the fuzzer once found stays fixed in every `cargo test`, without cargo-fuzz. Each input
//! must not panic and must keep its allocations within the target's bound. `scripts/fuzz.sh`
//! runs the fuzzer itself.

#[path = "../fuzz/src/alloc.rs"]
mod alloc;
#[path = "../fuzz/src/targets.rs"]
#[allow(dead_code)]
mod targets;

use std::path::{Path, PathBuf};

#[global_allocator]
static ALLOC: alloc::Counting = alloc::Counting;

type Target = fn(&[u8]);

const TARGETS: &[(&str, Target)] = &[
    ("xmlrpc", targets::xmlrpc),
    ("http_head", targets::http_head),
    ("tcpros", targets::tcpros),
    ("ros_msgs", targets::ros_msgs),
    ("pth", targets::pth),
    ("rosyaml", targets::rosyaml),
    ("map_image", targets::map_image),
    ("action_ops", targets::action_ops),
];

fn corpus(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

#[test]
fn every_fuzz_target_takes_its_corpus_without_a_panic_within_its_allocation_bound() {
    for (name, target) in TARGETS {
        let files = corpus(name);
        assert!(!files.is_empty(), "{name}: the corpus is empty");
        for f in files {
            let data = std::fs::read(&f).unwrap();
            if std::panic::catch_unwind(|| target(&data)).is_err() {
                panic!("{name}: {} failed (the message is above)", f.display());
            }
        }
    }
}

/// The seeds are well-formed inputs: each must get past the parser, so the fuzzer starts from
/// inputs that reach the code behind it.
#[test]
fn the_seeds_are_accepted_by_the_readers_they_are_for() {
    use ferrobase::ros::xmlrpc;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus");
    let read = |t: &str, f: &str| std::fs::read(dir.join(t).join(f)).unwrap();
    assert!(xmlrpc::parse_method_call(&read("xmlrpc", "register_publisher")).is_ok());
    assert!(xmlrpc::parse_method_call(&read("xmlrpc", "values")).is_ok());
    assert!(xmlrpc::check_request_head(&read("http_head", "post"), 1 << 20).is_ok());
    assert!(ferrobase::ros::Header::decode(&read("tcpros", "subscriber_header")).is_ok());
    let t = ferrobase::vision::pth::parse_legacy_pth(&read("pth", "one_tensor")).unwrap();
    assert_eq!(t["w"].f32s().unwrap(), &[1.0, 2.0, 3.0, 4.0]);
    for f in ["p5", "p2", "png_gray", "png_gray_alpha", "png_rgb"] {
        ferrobase::map::decode_image_bytes(Path::new(f), &read("map_image", f)).unwrap();
    }
    use ferrobase::ros::msgs::sensor_msgs::{LaserScan, PointCloud2};
    use ferrobase::ros::RosMessage;
    assert_eq!(LaserScan::from_bytes(&read("ros_msgs", "00_LaserScan")[1..]).unwrap().ranges.len(), 7);
    let cloud = PointCloud2::from_bytes(&read("ros_msgs", "01_PointCloud2")[1..]).unwrap();
    assert_eq!(ferrobase::ros::move_base::cloud_points(&cloud).unwrap().len(), 2);
}

/// Regression (issue 27): a cloud of no columns and 2³² − 1 rows made `cloud_points` loop over
/// every row (seconds of the control loop for one message); its size arithmetic is now checked
/// too (on 64 bits the old sum could not overflow, as `row_step ≥ width · point_step` bounds it).
#[test]
fn an_empty_cloud_of_billions_of_rows_is_not_walked_and_absurd_sizes_are_refused() {
    use ferrobase::ros::msgs::sensor_msgs::{PointCloud2, PointField};
    let field = |name: &str, offset| PointField { name: name.into(), offset, datatype: PointField::FLOAT32, count: 1 };
    let cloud = |height, width, row_step| PointCloud2 {
        height,
        width,
        row_step,
        point_step: 12,
        fields: vec![field("x", 0), field("y", 4), field("z", 8)],
        data: vec![0; 36],
        ..Default::default()
    };
    let points = ferrobase::ros::move_base::cloud_points;
    assert!(points(&cloud(u32::MAX, u32::MAX / 12, u32::MAX)).is_err());
    assert!(points(&cloud(2, u32::MAX, 0)).is_err());
    assert_eq!(points(&cloud(u32::MAX, 0, 0)).unwrap().len(), 0);
    assert_eq!(points(&cloud(1, 3, 36)).unwrap().len(), 3);
}
