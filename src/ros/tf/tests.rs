//! The buffer against tf2's behaviour, through its public calls.

use super::*;
use nalgebra::{Isometry3, UnitQuaternion};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

const EPS: f64 = 1e-9;

fn yaw_q(yaw: f64) -> [f64; 4] {
    [0.0, 0.0, (yaw / 2.0).sin(), (yaw / 2.0).cos()]
}

fn tf(parent: &str, child: &str, stamp: f64, xyz: [f64; 3], yaw: f64) -> StampedTransform {
    StampedTransform { parent: parent.into(), child: child.into(), stamp, translation: xyz, rotation: yaw_q(yaw) }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

fn assert_pose(t: &Isometry3<f64>, xyz: [f64; 3], yaw: f64) {
    let v = t.translation.vector;
    assert!(
        close(v.x, xyz[0]) && close(v.y, xyz[1]) && close(v.z, xyz[2]),
        "translation {:?} != {:?}",
        v.as_slice(),
        xyz
    );
    let want = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
    assert!(t.rotation.angle_to(&want) < 1e-9, "rotation {:?} != yaw {}", t.rotation.euler_angles(), yaw);
}

/// map→odom (dynamic, 1 Hz), odom→base_link (dynamic, 10 Hz), base_link→laser (static).
fn robot() -> TfBuffer {
    let mut b = TfBuffer::new(10.0);
    b.insert(tf("map", "odom", 10.0, [1.0, 0.0, 0.0], 0.0), false).unwrap();
    b.insert(tf("map", "odom", 11.0, [2.0, 0.0, 0.0], 0.0), false).unwrap();
    for i in 0..=15 {
        let t = 10.0 + 0.1 * i as f64;
        b.insert(tf("odom", "base_link", t, [0.0, t - 10.0, 0.0], 0.0), false).unwrap();
    }
    b.insert(tf("base_link", "laser", 0.0, [0.2, 0.0, 0.3], PI), true).unwrap();
    b
}

#[test]
fn chain_with_static_and_dynamic_links() {
    let b = robot();
    let t = b.lookup("map", "laser", Some(10.5)).unwrap();
    // map→odom at 10.5: x = 1.5; odom→base at 10.5: y = 0.5; laser 0.2 ahead, 0.3 up, turned π.
    assert_pose(&t, [1.7, 0.5, 0.3], PI);
    // A point 1 m in front of the laser is 1 m behind the base.
    let p = t * nalgebra::Point3::new(1.0, 0.0, 0.0);
    assert!(close(p.x, 0.7) && close(p.y, 0.5) && close(p.z, 0.3));
    assert_eq!(b.frames(), vec!["base_link", "laser", "map", "odom"]);
    assert_eq!(b.parent("laser"), Some("base_link"));
    assert_eq!(b.parent("map"), None);
}

#[test]
fn interpolates_translation_and_rotation_midway() {
    let mut b = TfBuffer::default();
    b.insert(tf("odom", "base_link", 1.0, [0.0, 0.0, 0.0], 0.0), false).unwrap();
    b.insert(tf("odom", "base_link", 3.0, [2.0, 4.0, -2.0], FRAC_PI_2), false).unwrap();
    assert_pose(&b.lookup("odom", "base_link", Some(2.0)).unwrap(), [1.0, 2.0, -1.0], FRAC_PI_4);
    assert_pose(&b.lookup("odom", "base_link", Some(1.5)).unwrap(), [0.5, 1.0, -0.5], FRAC_PI_4 / 2.0);
    // Exactly on the samples.
    assert_pose(&b.lookup("odom", "base_link", Some(1.0)).unwrap(), [0.0; 3], 0.0);
    assert_pose(&b.lookup("odom", "base_link", Some(3.0)).unwrap(), [2.0, 4.0, -2.0], FRAC_PI_2);
}

#[test]
fn slerp_takes_the_short_way_and_has_no_singularity() {
    let mut b = TfBuffer::default();
    // 170° and −170° (stored with opposite quaternion signs): the short way passes through 180°.
    b.insert(tf("a", "b", 0.0, [0.0; 3], 170f64.to_radians()), false).unwrap();
    let mut far = tf("a", "b", 1.0, [0.0; 3], -170f64.to_radians());
    far.rotation = far.rotation.map(|c| -c);
    b.insert(far, false).unwrap();
    assert_pose(&b.lookup("a", "b", Some(0.5)).unwrap(), [0.0; 3], PI);
    // Exactly 180° apart: well defined, no panic.
    let mut c = TfBuffer::default();
    c.insert(tf("a", "b", 0.0, [0.0; 3], 0.0), false).unwrap();
    c.insert(tf("a", "b", 1.0, [0.0; 3], PI), false).unwrap();
    let t = c.lookup("a", "b", Some(0.5)).unwrap();
    assert!((t.rotation.angle() - FRAC_PI_2).abs() < 1e-9);
}

#[test]
fn latest_lookup_uses_latest_common_time() {
    let b = robot();
    // map→odom ends at 11.0, odom→base_link at 11.5: the latest common time is 11.0.
    assert_eq!(b.latest_common_time("map", "laser").unwrap(), Some(11.0));
    assert_eq!(b.latest_common_time("odom", "laser").unwrap(), Some(11.5));
    assert_eq!(b.latest_common_time("base_link", "laser").unwrap(), None);
    assert_eq!(b.latest_common_time("laser", "laser").unwrap(), None);
    let (t, stamp) = b.lookup_stamped("map", "base_link", None).unwrap();
    assert_eq!(stamp, Some(11.0));
    assert_pose(&t, [2.0, 1.0, 0.0], 0.0);
    // Time 0 is ros::Time(0): latest.
    assert_eq!(b.lookup("map", "base_link", Some(0.0)).unwrap(), t);
    let (_, stamp) = b.lookup_stamped("odom", "base_link", None).unwrap();
    assert_eq!(stamp, Some(11.5));
    let (_, stamp) = b.lookup_stamped("map", "base_link", Some(10.25)).unwrap();
    assert_eq!(stamp, Some(10.25));
}

#[test]
fn extrapolation_errors_name_times_and_frames() {
    let b = robot();
    let future = b.lookup("map", "laser", Some(12.0)).unwrap_err();
    assert_eq!(
        future,
        TfError::Extrapolation {
            direction: ExtrapolationDirection::Future,
            requested: 12.0,
            available: 11.5,
            target_frame: "map".into(),
            source_frame: "laser".into(),
        },
        "the first failing link walking up from the source (odom→base_link) is reported"
    );
    assert_eq!(
        future.to_string(),
        "Lookup would require extrapolation into the future. Requested time 12.000000000 but the latest data is at \
         time 11.500000000, when looking up transform from frame [laser] to frame [map]"
    );
    let Err(TfError::Extrapolation { direction, available, .. }) = b.lookup("map", "laser", Some(11.2)) else {
        panic!("expected an extrapolation error");
    };
    assert_eq!((direction, available), (ExtrapolationDirection::Future, 11.0));
    let past = b.lookup("laser", "map", Some(9.5)).unwrap_err();
    assert_eq!(
        past.to_string(),
        "Lookup would require extrapolation into the past. Requested time 9.500000000 but the earliest data is at \
         time 10.000000000, when looking up transform from frame [map] to frame [laser]"
    );
    assert!(!b.can_transform("map", "laser", Some(9.5)));
    assert!(b.can_transform("map", "laser", Some(10.0)));
}

#[test]
fn single_sample_link_only_at_its_time() {
    let mut b = TfBuffer::default();
    b.insert(tf("map", "odom", 5.0, [1.0, 0.0, 0.0], 0.0), false).unwrap();
    assert!(b.can_transform("map", "odom", Some(5.0)));
    assert!(b.can_transform("map", "odom", None));
    assert!(matches!(
        b.lookup("map", "odom", Some(5.5)),
        Err(TfError::Extrapolation { direction: ExtrapolationDirection::Future, available, .. }) if available == 5.0
    ));
    assert!(matches!(
        b.lookup("map", "odom", Some(4.5)),
        Err(TfError::Extrapolation { direction: ExtrapolationDirection::Past, available, .. }) if available == 5.0
    ));
}

#[test]
fn tolerance_accepts_slightly_newer_times_only() {
    let b = robot();
    // Latest common map→base_link data is at 11.0.
    let latest = b.lookup("map", "base_link", None).unwrap();
    assert_eq!(b.lookup_with_tolerance("map", "base_link", Some(11.2), 0.3).unwrap(), latest);
    assert_eq!(b.lookup_with_tolerance("map", "base_link", Some(11.25), 0.25).unwrap(), latest);
    assert!(b.lookup_with_tolerance("map", "base_link", Some(11.25), 0.2).is_err());
    let err = b.lookup_with_tolerance("map", "base_link", Some(11.4), 0.3).unwrap_err();
    assert!(matches!(
        err,
        TfError::Extrapolation { direction: ExtrapolationDirection::Future, requested, available, .. }
            if requested == 11.4 && available == 11.0
    ));
    assert!(err.to_string().contains("from frame [base_link] to frame [map]"));
    // Times inside the data are interpolated as usual; older than the data still fails.
    assert_eq!(
        b.lookup_with_tolerance("map", "base_link", Some(10.5), 0.3).unwrap(),
        b.lookup("map", "base_link", Some(10.5)).unwrap()
    );
    assert!(matches!(
        b.lookup_with_tolerance("map", "base_link", Some(9.9), 0.3),
        Err(TfError::Extrapolation { direction: ExtrapolationDirection::Past, .. })
    ));
    // Static-only chains are valid at every time.
    assert!(b.lookup_with_tolerance("base_link", "laser", Some(1e6), 0.0).is_ok());
    assert!(matches!(b.lookup_with_tolerance("map", "base_link", Some(11.0), -1.0), Err(TfError::Invalid(_))));
    assert!(matches!(b.lookup_with_tolerance("map", "base_link", Some(11.0), f64::NAN), Err(TfError::Invalid(_))));
    assert_eq!(b.lookup_with_tolerance("map", "base_link", None, 0.0).unwrap(), latest);
}

#[test]
fn loops_and_self_transforms_refused() {
    let mut b = robot();
    let err = b.insert(tf("laser", "map", 11.0, [0.0; 3], 0.0), false).unwrap_err();
    assert!(matches!(&err, TfError::Invalid(m) if m.starts_with("TF_LOOP")), "{err}");
    let err = b.insert(tf("base_link", "odom", 11.0, [0.0; 3], 0.0), true).unwrap_err();
    assert!(matches!(&err, TfError::Invalid(m) if m.starts_with("TF_LOOP")), "{err}");
    let err = b.insert(tf("/odom", "odom", 11.0, [0.0; 3], 0.0), false).unwrap_err();
    assert!(matches!(&err, TfError::Invalid(m) if m.starts_with("TF_SELF_TRANSFORM")), "{err}");
    // Nothing changed.
    assert_eq!(b.parent("map"), None);
    assert_eq!(b.parent("odom"), Some("map"));
    assert!(b.can_transform("map", "laser", None));
}

#[test]
fn invalid_values_refused() {
    let mut b = TfBuffer::default();
    let ok = tf("a", "b", 1.0, [0.0; 3], 0.0);
    for bad in [
        StampedTransform { translation: [f64::NAN, 0.0, 0.0], ..ok.clone() },
        StampedTransform { translation: [0.0, f64::INFINITY, 0.0], ..ok.clone() },
        StampedTransform { rotation: [0.0, 0.0, f64::NAN, 1.0], ..ok.clone() },
        StampedTransform { rotation: [0.0; 4], ..ok.clone() },
        StampedTransform { rotation: [1e-300, 0.0, 0.0, 0.0], ..ok.clone() },
        StampedTransform { rotation: [1e200, 1e200, 0.0, 0.0], ..ok.clone() },
        StampedTransform { stamp: f64::NAN, ..ok.clone() },
        StampedTransform { stamp: -1.0, ..ok.clone() },
        StampedTransform { parent: "".into(), ..ok.clone() },
        StampedTransform { parent: "/".into(), ..ok.clone() },
        StampedTransform { child: "".into(), ..ok.clone() },
    ] {
        assert!(matches!(b.insert(bad.clone(), false), Err(TfError::Invalid(_))), "{bad:?}");
    }
    assert!(b.frames().is_empty());
    // A non-unit quaternion is normalised.
    b.insert(StampedTransform { rotation: [0.0, 0.0, 2.0, 2.0], ..ok }, false).unwrap();
    assert_pose(&b.lookup("a", "b", None).unwrap(), [0.0; 3], FRAC_PI_2);
    // Bad look-up arguments.
    assert!(matches!(b.lookup("a", "b", Some(f64::NAN)), Err(TfError::Invalid(_))));
    assert!(matches!(b.lookup("", "b", None), Err(TfError::Invalid(_))));
    assert_eq!(b.lookup("a", "c", None), Err(TfError::UnknownFrame("c".into())));
    assert_eq!(b.lookup("c", "c", None), Err(TfError::UnknownFrame("c".into())));
    assert_eq!(TfError::UnknownFrame("c".into()).to_string(), "\"c\" passed to lookupTransform does not exist");
}

#[test]
fn leading_slash_stripped() {
    let mut b = TfBuffer::default();
    b.insert(tf("/map", "/odom", 1.0, [1.0, 2.0, 0.0], 0.0), false).unwrap();
    b.insert(tf("odom", "/base_link", 1.0, [1.0, 0.0, 0.0], 0.0), false).unwrap();
    assert_eq!(b.frames(), vec!["base_link", "map", "odom"]);
    let a = b.lookup("map", "base_link", None).unwrap();
    assert_eq!(b.lookup("/map", "/base_link", None).unwrap(), a);
    assert_pose(&a, [2.0, 2.0, 0.0], 0.0);
    // The same link whichever spelling is used.
    b.insert(tf("map", "odom", 2.0, [3.0, 2.0, 0.0], 0.0), false).unwrap();
    assert_eq!(b.latest_common_time("/map", "odom").unwrap(), Some(2.0));
}

#[test]
fn old_samples_pruned_beyond_cache_time() {
    let mut b = TfBuffer::new(10.0);
    for i in 0..=20 {
        b.insert(tf("odom", "base_link", i as f64, [i as f64, 0.0, 0.0], 0.0), false).unwrap();
    }
    // Newest 20: 10..=20 kept.
    assert!(b.can_transform("odom", "base_link", Some(10.0)));
    assert!(matches!(
        b.lookup("odom", "base_link", Some(9.5)),
        Err(TfError::Extrapolation { direction: ExtrapolationDirection::Past, available, .. }) if available == 10.0
    ));
    // Data older than the cache is refused, within it is inserted in order.
    let err = b.insert(tf("odom", "base_link", 9.0, [0.0; 3], 0.0), false).unwrap_err();
    assert!(matches!(&err, TfError::Invalid(m) if m.starts_with("TF_OLD_DATA")), "{err}");
    b.insert(tf("odom", "base_link", 10.5, [100.0, 0.0, 0.0], 0.0), false).unwrap();
    assert_pose(&b.lookup("odom", "base_link", Some(10.5)).unwrap(), [100.0, 0.0, 0.0], 0.0);
    // A jump forward prunes everything more than 10 s old.
    b.insert(tf("odom", "base_link", 100.0, [0.0; 3], 0.0), false).unwrap();
    assert!(!b.can_transform("odom", "base_link", Some(20.0)));
    assert!(b.can_transform("odom", "base_link", Some(100.0)));
}

#[test]
fn out_of_order_inserts_and_repeated_stamps() {
    let mut b = TfBuffer::default();
    b.insert(tf("odom", "base_link", 3.0, [3.0, 0.0, 0.0], 0.0), false).unwrap();
    b.insert(tf("odom", "base_link", 1.0, [1.0, 0.0, 0.0], 0.0), false).unwrap();
    b.insert(tf("odom", "base_link", 2.0, [20.0, 0.0, 0.0], 0.0), false).unwrap();
    assert_pose(&b.lookup("odom", "base_link", Some(1.5)).unwrap(), [10.5, 0.0, 0.0], 0.0);
    assert_pose(&b.lookup("odom", "base_link", Some(2.5)).unwrap(), [11.5, 0.0, 0.0], 0.0);
    // Same stamp again: the newer message wins.
    b.insert(tf("odom", "base_link", 2.0, [2.0, 0.0, 0.0], 0.0), false).unwrap();
    assert_pose(&b.lookup("odom", "base_link", Some(1.5)).unwrap(), [1.5, 0.0, 0.0], 0.0);
    assert_eq!(b.latest_common_time("odom", "base_link").unwrap(), Some(3.0));
}

#[test]
fn not_connected_frames() {
    let mut b = robot();
    b.insert(tf("world", "other_robot", 10.0, [0.0; 3], 0.0), false).unwrap();
    let err = b.lookup("map", "other_robot", None).unwrap_err();
    assert_eq!(err, TfError::NotConnected { target_frame: "map".into(), source_frame: "other_robot".into() });
    assert!(err.to_string().contains("'map' and 'other_robot' because they are not part of the same tree"));
    assert!(!b.can_transform("laser", "world", None));
    assert!(matches!(b.latest_common_time("laser", "world"), Err(TfError::NotConnected { .. })));
}

#[test]
fn inverse_and_sibling_lookups() {
    let mut b = robot();
    b.insert(tf("base_link", "camera", 0.0, [0.0, 0.1, 0.5], FRAC_PI_2), true).unwrap();
    let down = b.lookup("map", "laser", Some(10.3)).unwrap();
    let up = b.lookup("laser", "map", Some(10.3)).unwrap();
    let id = down * up;
    assert!(id.translation.vector.norm() < EPS && id.rotation.angle() < EPS);
    // Source above target: odom in base_link's frame at 10.3 (base at y = 0.3 in odom).
    assert_pose(&b.lookup("base_link", "odom", Some(10.3)).unwrap(), [0.0, -0.3, 0.0], 0.0);
    // Siblings meet at base_link, not the root: laser ← camera.
    let t = b.lookup("laser", "camera", None).unwrap();
    // Camera origin (0, 0.1, 0.5) in base → in laser (turned π at (0.2, 0, 0.3)): (0.2, -0.1, 0.2).
    assert_pose(&t, [0.2, -0.1, 0.2], FRAC_PI_2 - PI);
    assert_eq!(b.lookup_stamped("laser", "camera", None).unwrap().1, None);
    assert_pose(&b.lookup("map", "map", Some(1e9)).unwrap(), [0.0; 3], 0.0);
}

#[test]
fn static_links_valid_at_all_times() {
    let mut b = TfBuffer::default();
    b.insert(tf("base_link", "laser", 5.0, [0.2, 0.0, 0.0], 0.0), true).unwrap();
    for t in [None, Some(1.0), Some(5.0), Some(1e9)] {
        assert_pose(&b.lookup("base_link", "laser", t).unwrap(), [0.2, 0.0, 0.0], 0.0);
    }
    // Any later transform for a static child replaces it, whatever its stamp or topic.
    b.insert(tf("base_link", "laser", 1.0, [0.3, 0.0, 0.0], 0.0), false).unwrap();
    assert_pose(&b.lookup("base_link", "laser", Some(100.0)).unwrap(), [0.3, 0.0, 0.0], 0.0);
    // clear() keeps static links, drops dynamic ones.
    b.insert(tf("odom", "base_link", 1.0, [0.0; 3], 0.0), false).unwrap();
    b.clear();
    assert!(b.can_transform("base_link", "laser", None));
    assert!(matches!(b.lookup("odom", "laser", None), Err(TfError::NotConnected { .. })));
    assert_eq!(b.frames(), vec!["base_link", "laser", "odom"]);
}

#[test]
fn reparented_child_keeps_newest_parent() {
    let mut b = TfBuffer::default();
    b.insert(tf("odom", "base_link", 1.0, [1.0, 0.0, 0.0], 0.0), false).unwrap();
    b.insert(tf("odom", "base_link", 2.0, [2.0, 0.0, 0.0], 0.0), false).unwrap();
    b.insert(tf("map", "base_link", 3.0, [5.0, 0.0, 0.0], 0.0), false).unwrap();
    assert_eq!(b.parent("base_link"), Some("map"));
    assert_pose(&b.lookup("map", "base_link", None).unwrap(), [5.0, 0.0, 0.0], 0.0);
    assert!(matches!(b.lookup("odom", "base_link", None), Err(TfError::NotConnected { .. })));
    // An older transform naming the previous parent is refused.
    let err = b.insert(tf("odom", "base_link", 2.5, [0.0; 3], 0.0), false).unwrap_err();
    assert!(matches!(&err, TfError::Invalid(m) if m.starts_with("TF_REPARENT_OLD_DATA")), "{err}");
    assert_eq!(b.parent("base_link"), Some("map"));
    // A static child can be moved too, but not into a loop.
    b.insert(tf("base_link", "laser", 0.0, [0.0; 3], 0.0), true).unwrap();
    b.insert(tf("odom", "laser", 0.0, [0.0; 3], 0.0), true).unwrap();
    assert_eq!(b.parent("laser"), Some("odom"));
    assert!(b.insert(tf("laser", "odom", 0.0, [0.0; 3], 0.0), true).is_err());
}

/// Regression (issue 27): an odometry transform stamped in 2100 made every later real one
/// "old data", and the pose froze.
#[test]
fn future_stamps_are_refused_and_a_clock_jump_back_clears() {
    let mut b = TfBuffer::default();
    b.insert_received(tf("odom", "base_link", 100.0, [1.0, 0.0, 0.0], 0.0), false, 100.0).unwrap();
    let y2100 = 4.1e9;
    assert!(b.insert_received(tf("odom", "base_link", y2100, [9.0, 0.0, 0.0], 0.0), false, 100.5).is_err());
    b.insert_received(tf("odom", "base_link", 101.0, [2.0, 0.0, 0.0], 0.0), false, 101.0).unwrap();
    assert_pose(&b.lookup("odom", "base_link", None).unwrap(), [2.0, 0.0, 0.0], 0.0);
    // A little ahead (clocks of two machines) is kept; static transforms have no time.
    b.insert_received(tf("odom", "base_link", 105.0, [3.0, 0.0, 0.0], 0.0), false, 101.0).unwrap();
    b.insert_received(tf("base_link", "laser", y2100, [0.1, 0.0, 0.0], 0.0), true, 101.0).unwrap();
    // The clock jumps back: the dynamic data goes, so the older stamps are taken again.
    b.insert_received(tf("odom", "base_link", 50.0, [4.0, 0.0, 0.0], 0.0), false, 50.0).unwrap();
    assert_pose(&b.lookup("odom", "laser", None).unwrap(), [4.1, 0.0, 0.0], 0.0);
}

#[test]
fn depth_frames_and_samples_are_bounded() {
    let mut b = TfBuffer::new(1e9);
    // A chain of MAX_GRAPH_DEPTH links; one more below its end is refused.
    for i in 0..MAX_GRAPH_DEPTH {
        b.insert(tf(&format!("f{i}"), &format!("f{}", i + 1), 0.0, [0.0; 3], 0.0), true).unwrap();
    }
    let deep = b.insert(tf(&format!("f{MAX_GRAPH_DEPTH}"), "deeper", 0.0, [0.0; 3], 0.0), true);
    assert!(matches!(&deep, Err(TfError::Invalid(m)) if m.contains("links from its root")), "{deep:?}");
    // New frame ids stop at MAX_FRAMES; known ones still update.
    let mut i = 0;
    while b.frames().len() < MAX_FRAMES {
        b.insert(tf("map", &format!("g{i}"), 0.0, [0.0; 3], 0.0), true).unwrap();
        i += 1;
    }
    assert!(b.insert(tf("map", "one_too_many", 0.0, [0.0; 3], 0.0), true).is_err());
    b.insert(tf("map", "g0", 1.0, [1.0, 0.0, 0.0], 0.0), true).unwrap();
    // A link keeps at most MAX_SAMPLES_PER_LINK samples, the newest.
    let mut b = TfBuffer::new(1e9);
    for k in 0..MAX_SAMPLES_PER_LINK + 10 {
        b.insert(tf("odom", "base_link", k as f64, [k as f64, 0.0, 0.0], 0.0), false).unwrap();
    }
    assert!(b.lookup("odom", "base_link", Some(5.0)).is_err(), "the oldest samples were dropped");
    let last = (MAX_SAMPLES_PER_LINK + 9) as f64;
    assert_pose(&b.lookup("odom", "base_link", Some(last)).unwrap(), [last, 0.0, 0.0], 0.0);
}

#[test]
fn lookup_2d_of_a_yawed_robot() {
    let mut b = TfBuffer::default();
    let yaw = 30f64.to_radians();
    b.insert(tf("map", "odom", 1.0, [0.0; 3], 0.0), false).unwrap();
    b.insert(tf("odom", "base_link", 1.0, [1.0, 2.0, 0.0], yaw), false).unwrap();
    b.insert(tf("base_link", "laser", 0.0, [0.2, 0.0, 0.1], 0.0), true).unwrap();
    let (x, y, th) = b.lookup_2d("map", "laser", None).unwrap();
    assert!(close(x, 1.0 + 0.2 * yaw.cos()) && close(y, 2.0 + 0.2 * yaw.sin()) && close(th, yaw));
    // The inverse: map's origin in the robot's frame.
    let (x, y, th) = b.lookup_2d("base_link", "map", Some(1.0)).unwrap();
    let (c, s) = (yaw.cos(), yaw.sin());
    assert!(close(x, -(c * 1.0 + s * 2.0)) && close(y, s * 1.0 - c * 2.0) && close(th, -yaw));
    // Yaw near ±π stays in (−π, π].
    b.insert(tf("odom", "base_link", 2.0, [0.0; 3], PI - 1e-3), false).unwrap();
    let (_, _, th) = b.lookup_2d("odom", "base_link", None).unwrap();
    assert!(close(th, PI - 1e-3));
}
