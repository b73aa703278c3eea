//! Every vendored message and service definition hashes to the md5sum ROS 1 computes for it
//! (genmsg's `compute_md5_text`): comments dropped, constants first, nested types replaced by
//! their md5; a service hashes its request's md5 text followed by its response's. This is a second,
//! independent implementation reading `msg/` from disk (no ROS install needed); the library's
//! (`ferrobase::ros::msgs::genmsg`, over the embedded copies) must agree with it.

use md5::{Digest, Md5};
use std::collections::BTreeMap;
use std::path::Path;

const BUILTINS: &[&str] = &[
    "bool", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "float32", "float64", "string",
    "time", "duration", "byte", "char",
];

fn hex_md5(text: &str) -> String {
    Md5::digest(text.as_bytes()).iter().map(|b| format!("{b:02x}")).collect()
}

/// `compute_md5_text` of one message text of package `pkg`.
fn md5_text(pkg: &str, text: &str, cache: &mut BTreeMap<String, String>) -> String {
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
    constants.into_iter().chain(fields).collect::<Vec<_>>().join("\n")
}

/// `msg/<pkg>/<Type>.msg` for vendored ROS packages, `msg/<pkg>/msg/<Type>.msg` for ferrobase's
/// own (laid out as ROS packages).
fn msg_path(pkg: &str, name: &str) -> std::path::PathBuf {
    let dir = Path::new("msg").join(pkg);
    if dir.join("package.xml").is_file() {
        dir.join("msg").join(format!("{name}.msg"))
    } else {
        dir.join(format!("{name}.msg"))
    }
}

fn md5_of(pkg: &str, name: &str, cache: &mut BTreeMap<String, String>) -> String {
    let full = format!("{pkg}/{name}");
    if let Some(m) = cache.get(&full) {
        return m.clone();
    }
    let text = std::fs::read_to_string(msg_path(pkg, name)).unwrap_or_else(|e| panic!("msg/{full}.msg: {e}"));
    let hex = hex_md5(&md5_text(pkg, &text, cache));
    cache.insert(full, hex.clone());
    hex
}

/// A service's md5: the request's md5 text directly followed by the response's.
fn srv_md5_of(pkg: &str, name: &str, cache: &mut BTreeMap<String, String>) -> String {
    let text = std::fs::read_to_string(Path::new("msg").join(pkg).join(format!("{name}.srv")))
        .unwrap_or_else(|e| panic!("msg/{pkg}/{name}.srv: {e}"));
    let (mut req, mut resp, mut in_resp) = (String::new(), String::new(), false);
    for line in text.split('\n') {
        if line.starts_with("---") {
            in_resp = true;
        } else {
            let out = if in_resp { &mut resp } else { &mut req };
            out.push_str(line);
            out.push('\n');
        }
    }
    let req = md5_text(pkg, &req, cache);
    let resp = md5_text(pkg, &resp, cache);
    hex_md5(&format!("{req}{resp}"))
}

#[test]
fn vendored_messages_have_the_ros_md5sums() {
    // (package, file, the md5sum ROS publishes for it: rosmsg md5 / rossrv md5)
    let expected = [
        ("rosgraph_msgs", "Clock.msg", "a9c97c1d230cfc112e270351a944ee47"),
        ("dynamic_reconfigure", "BoolParameter.msg", "23f05028c1a699fb83e22401228c3a9e"),
        ("dynamic_reconfigure", "Config.msg", "958f16a05573709014982821e6822580"),
        ("dynamic_reconfigure", "ConfigDescription.msg", "757ce9d44ba8ddd801bb30bc456f946f"),
        ("dynamic_reconfigure", "DoubleParameter.msg", "d8512f27253c0f65f928a67c329cd658"),
        ("dynamic_reconfigure", "Group.msg", "9e8cd9e9423c94823db3614dd8b1cf7a"),
        ("dynamic_reconfigure", "GroupState.msg", "a2d87f51dc22930325041a2f8b1571f8"),
        ("dynamic_reconfigure", "IntParameter.msg", "65fedc7a0cbfb8db035e46194a350bf1"),
        ("dynamic_reconfigure", "ParamDescription.msg", "7434fcb9348c13054e0c3b267c8cb34d"),
        ("dynamic_reconfigure", "StrParameter.msg", "bc6ccc4a57f61779c8eaae61e9f422e0"),
        ("dynamic_reconfigure", "Reconfigure.srv", "bb125d226a21982a4a98760418dc2672"),
        ("actionlib_msgs", "GoalID.msg", "302881f31927c1df708a2dbab0e80ee8"),
        ("actionlib_msgs", "GoalStatus.msg", "d388f9b87b3c471f784434d671988d4a"),
        ("actionlib_msgs", "GoalStatusArray.msg", "8b2b82f13216d0a8ea88bd3af735e619"),
        // ferrobase's own, the values genaction.py + genmsg give (tests/ros_msgs.rs runs them)
        ("ferrobase_msgs", "FetchAction.msg", "96674eade09f0f49caf6681b159791f4"),
        ("ferrobase_msgs", "FetchActionFeedback.msg", "975a5f41f639208fafe793a38504b104"),
        ("ferrobase_msgs", "FetchActionGoal.msg", "6ec1d63958f9b7973a45648b6d3c587b"),
        ("ferrobase_msgs", "FetchActionResult.msg", "9b0d2885945878dc0caec277517e1c1a"),
        ("ferrobase_msgs", "FetchFeedback.msg", "2ee8440460cf8b67353a2bc98e5f378f"),
        ("ferrobase_msgs", "FetchGoal.msg", "cba5e21e920a3a2b7b375cb65b64cdea"),
        ("ferrobase_msgs", "FetchResult.msg", "1e1c0526acb00cd3e1405ebc63b9c6d1"),
        ("geometry_msgs", "Point.msg", "4a842b65f413084dc2b10fb484ea7f17"),
        ("geometry_msgs", "Point32.msg", "cc153912f1453b708d221682bc23d9ac"),
        ("geometry_msgs", "Polygon.msg", "cd60a26494a087f577976f0329fa120e"),
        ("geometry_msgs", "PolygonStamped.msg", "c6be8f7dc3bee7fe9e8d296070f53340"),
        ("geometry_msgs", "Pose.msg", "e45d45a5a1ce597b249e23fb30fc871f"),
        ("geometry_msgs", "PoseArray.msg", "916c28c5764443f268b296bb671b9d97"),
        ("geometry_msgs", "PoseStamped.msg", "d3812c3cbc69362b77dc0b19b345f8f5"),
        ("geometry_msgs", "PoseWithCovariance.msg", "c23e848cf1b7533a8d7c259073a97e6f"),
        ("geometry_msgs", "PoseWithCovarianceStamped.msg", "953b798c0f514ff060a53a3498ce6246"),
        ("geometry_msgs", "Quaternion.msg", "a779879fadf0160734f906b8c19c7004"),
        ("geometry_msgs", "Transform.msg", "ac9eff44abf714214112b05d54a3cf9b"),
        ("geometry_msgs", "TransformStamped.msg", "b5764a33bfeb3588febc2682852579b0"),
        ("geometry_msgs", "Twist.msg", "9f195f881246fdfa2798d1d3eebca84a"),
        ("geometry_msgs", "TwistStamped.msg", "98d34b0043a2093cf9d9345ab6eef12e"),
        ("geometry_msgs", "TwistWithCovariance.msg", "1fe8a28e6890a4cc3ae4c3ca5c7d82e6"),
        ("geometry_msgs", "Vector3.msg", "4a842b65f413084dc2b10fb484ea7f17"),
        ("map_msgs", "OccupancyGridUpdate.msg", "b295be292b335c34718bd939deebe1c9"),
        ("move_base_msgs", "MoveBaseActionFeedback.msg", "7d1870ff6e0decea702b943b5af0b42e"),
        ("move_base_msgs", "MoveBaseActionGoal.msg", "660d6895a1b9a16dce51fbdd9a64a56b"),
        ("move_base_msgs", "MoveBaseActionResult.msg", "1eb06eeff08fa7ea874431638cb52332"),
        ("move_base_msgs", "MoveBaseFeedback.msg", "3fb824c456a757373a226f6d08071bf0"),
        ("move_base_msgs", "MoveBaseGoal.msg", "257d089627d7eb7136c24d3593d05a16"),
        ("move_base_msgs", "MoveBaseResult.msg", "d41d8cd98f00b204e9800998ecf8427e"),
        ("move_base_msgs", "RecoveryStatus.msg", "a2488e0805e1529a31044786ee1a2623"),
        ("nav_msgs", "GetMap.srv", "6cdd0a18e0aff5b0a3ca2326a89b54ff"),
        ("nav_msgs", "GetPlan.srv", "421c8ea4d21c6c9db7054b4bbdf1e024"),
        ("nav_msgs", "LoadMap.srv", "22e647fdfbe3b23c8c9f419908afaebd"),
        ("nav_msgs", "SetMap.srv", "c36922319011e63ed7784112ad4fdd32"),
        ("nav_msgs", "MapMetaData.msg", "10cfc8a2818024d3248802c00c95f11b"),
        ("nav_msgs", "OccupancyGrid.msg", "3381f2d731d4076ec5c71b0759edbe4e"),
        ("nav_msgs", "Odometry.msg", "cd5e73d190d741a2f92e81eda573aca7"),
        ("nav_msgs", "Path.msg", "6227e2b7e9cce15051f669a5e197bbf7"),
        ("sensor_msgs", "CameraInfo.msg", "c9a58c1b0b154e0e6da7578cb991d214"),
        ("sensor_msgs", "Image.msg", "060021388200f6f0f447d0fcd9c64743"),
        ("sensor_msgs", "LaserScan.msg", "90c7ef2dc6895d81024acba2ac42f369"),
        ("sensor_msgs", "PointCloud2.msg", "1158d486dd51d683ce2f1be655c3c181"),
        ("sensor_msgs", "PointField.msg", "268eacb2962780ceac86cbd17e328150"),
        ("sensor_msgs", "RegionOfInterest.msg", "bdb633039d588fcccb441a4d43ccfe09"),
        ("std_msgs", "ColorRGBA.msg", "a29a96539573343b1310c73607334b00"),
        ("visualization_msgs", "Marker.msg", "4048c9de2a16f4ae8e0538085ebf1b97"),
        ("visualization_msgs", "MarkerArray.msg", "d155b9ce5188fbaf89745847fd5882d7"),
        ("std_msgs", "Empty.msg", "d41d8cd98f00b204e9800998ecf8427e"),
        ("std_msgs", "Float32MultiArray.msg", "6a40e0ffa6a17a503ac3f8616991b1f6"),
        ("std_msgs", "Float64.msg", "fdb28210bfa9d7c91146260178d9a584"),
        ("std_msgs", "Header.msg", "2176decaecbce78abc3b96ef049fabed"),
        ("std_msgs", "MultiArrayDimension.msg", "4cd0c83a8683deae40ecdac60e53bfa8"),
        ("std_msgs", "MultiArrayLayout.msg", "0fed2a11c13e11c5571b4e2a995a91a3"),
        ("std_msgs", "String.msg", "992ce8a1687cec8c8bd883ec73ca41d1"),
        ("std_srvs", "Empty.srv", "d41d8cd98f00b204e9800998ecf8427e"),
        ("tf2_msgs", "TFMessage.msg", "94810edda583a504dfda3829e70d7eec"),
    ];
    let mut cache = BTreeMap::new();
    for (pkg, file, md5) in expected {
        let (name, ext) = file.split_once('.').unwrap();
        let ours = if ext == "srv" { srv_md5_of(pkg, name, &mut cache) } else { md5_of(pkg, name, &mut cache) };
        assert_eq!(ours, md5, "{pkg}/{file}");
        // the library computes the same from the embedded copies
        #[cfg(feature = "ros1")]
        assert_eq!(ferrobase::ros::msgs::md5sum(&format!("{pkg}/{name}")), Some(md5), "{pkg}/{file} (library)");
    }
    // every vendored file is covered
    let mut files = Vec::new();
    for pkg in std::fs::read_dir("msg").unwrap() {
        let pkg = pkg.unwrap().path();
        if pkg.is_dir() {
            let dir = if pkg.join("package.xml").is_file() { pkg.join("msg") } else { pkg.clone() };
            for f in std::fs::read_dir(&dir).unwrap() {
                let f = f.unwrap().path();
                if f.extension().is_some_and(|x| x == "msg" || x == "srv") {
                    let p = pkg.file_name().unwrap().to_str().unwrap().to_string();
                    files.push((p, f.file_name().unwrap().to_str().unwrap().to_string()));
                }
            }
        }
    }
    files.sort();
    let mut listed: Vec<(String, String)> = expected.iter().map(|(p, f, _)| (p.to_string(), f.to_string())).collect();
    listed.sort();
    assert_eq!(files, listed);
    #[cfg(feature = "ros1")]
    {
        use ferrobase::ros::msgs::genmsg;
        assert_eq!(genmsg::message_types().len() + genmsg::service_types().len(), files.len());
    }
}
