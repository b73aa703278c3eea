//! Every vendored message definition hashes to the md5sum ROS 1 computes for it (genmsg's
//! `compute_md5_text`): comments dropped, constants first, nested types replaced by their md5.

use md5::{Digest, Md5};
use std::collections::BTreeMap;
use std::path::Path;

const BUILTINS: &[&str] = &[
    "bool", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "float32", "float64", "string",
    "time", "duration", "byte", "char",
];

fn md5_of(pkg: &str, name: &str, cache: &mut BTreeMap<String, String>) -> String {
    let full = format!("{pkg}/{name}");
    if let Some(m) = cache.get(&full) {
        return m.clone();
    }
    let text = std::fs::read_to_string(Path::new("msg").join(pkg).join(format!("{name}.msg")))
        .unwrap_or_else(|e| panic!("msg/{full}.msg: {e}"));
    let (mut constants, mut fields) = (Vec::new(), Vec::new());
    for line in text.lines() {
        let line = line.split('#').next().unwrap().trim();
        if line.is_empty() {
            continue;
        }
        let (ty, rest) = line.split_once(char::is_whitespace).unwrap();
        let rest = rest.trim();
        if let Some((cname, val)) = rest.split_once('=') {
            constants.push(format!("{ty} {}={}", cname.trim(), val.trim()));
            continue;
        }
        let bare = ty.split('[').next().unwrap();
        if BUILTINS.contains(&bare) {
            fields.push(format!("{ty} {rest}"));
        } else {
            let (sub_pkg, sub) = match bare {
                "Header" => ("std_msgs", "Header"),
                b => match b.split_once('/') {
                    Some((p, n)) => (p, n),
                    None => (pkg, b),
                },
            };
            let sub_md5 = md5_of(sub_pkg, sub, cache);
            fields.push(format!("{sub_md5} {rest}"));
        }
    }
    let md5text = constants.into_iter().chain(fields).collect::<Vec<_>>().join("\n");
    let digest = Md5::digest(md5text.as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    cache.insert(full, hex.clone());
    hex
}

#[test]
fn vendored_messages_have_the_ros_md5sums() {
    let expected = [
        ("std_msgs", "Header", "2176decaecbce78abc3b96ef049fabed"),
        ("geometry_msgs", "Point", "4a842b65f413084dc2b10fb484ea7f17"),
        ("geometry_msgs", "Vector3", "4a842b65f413084dc2b10fb484ea7f17"),
        ("geometry_msgs", "Quaternion", "a779879fadf0160734f906b8c19c7004"),
        ("geometry_msgs", "Pose", "e45d45a5a1ce597b249e23fb30fc871f"),
        ("geometry_msgs", "PoseStamped", "d3812c3cbc69362b77dc0b19b345f8f5"),
        ("geometry_msgs", "Twist", "9f195f881246fdfa2798d1d3eebca84a"),
        ("nav_msgs", "MapMetaData", "10cfc8a2818024d3248802c00c95f11b"),
        ("nav_msgs", "OccupancyGrid", "3381f2d731d4076ec5c71b0759edbe4e"),
        ("map_msgs", "OccupancyGridUpdate", "b295be292b335c34718bd939deebe1c9"),
        ("sensor_msgs", "LaserScan", "90c7ef2dc6895d81024acba2ac42f369"),
    ];
    let mut cache = BTreeMap::new();
    for (pkg, name, md5) in expected {
        assert_eq!(md5_of(pkg, name, &mut cache), md5, "{pkg}/{name}");
    }
    // every vendored file is covered
    let mut count = 0;
    for pkg in std::fs::read_dir("msg").unwrap() {
        let pkg = pkg.unwrap().path();
        if pkg.is_dir() {
            count += std::fs::read_dir(&pkg)
                .unwrap()
                .filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "msg"))
                .count();
        }
    }
    assert_eq!(count, expected.len());
}
