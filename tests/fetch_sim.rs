//! The fetch mission end to end on the embedded simulator, through the `ferrobase fetch` command
//! (RGB-D proposals and the crop encoder, the default): a kitchen fetch that succeeds as the paper
//! defines it (the robot ends within 1 m of the true apple, no collision), the same in Chinese and
//! without naming a room, an absent object that ends "not found", the JSON interface, and clear
//! refusals.

use std::process::Command;

fn fetch(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ferrobase"))
        .arg("fetch")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run ferrobase fetch")
}

fn inside(p: &[f64], poly: &[[f64; 2]]) -> bool {
    let (x, y) = (p[0], p[1]);
    let mut c = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a[1] > y) != (b[1] > y) && x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0] {
            c = !c;
        }
    }
    c
}

#[test]
fn a_kitchen_fetch_finds_the_apple_and_ends_within_a_metre_of_it() {
    let out = fetch(&["find an apple in the kitchen", "--json", "--seed", "3"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for key in [
        "success",
        "reason",
        "object",
        "room",
        "keypoints",
        "matches",
        "target_map_xy",
        "true_target_xy",
        "approach_pose",
        "path_length_m",
        "time_s",
    ] {
        assert!(v.get(key).is_some(), "no '{key}' in {v}");
    }
    assert_eq!(v["object"], "apple");
    assert_eq!(v["room"], "kitchen");
    let kitchen = [[29.2, 13.1], [37.9, 13.1], [37.9, 22.9], [29.2, 22.9]];
    let kps = v["keypoints"].as_array().unwrap();
    assert!(!kps.is_empty());
    for k in kps {
        let k: Vec<f64> = k.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert!(inside(&k, &kitchen), "key-point {k:?} outside the kitchen");
    }
    assert_eq!(v["collisions"], 0, "{stderr}");
    // The robot looked (crop-then-match at every visited key-point) and every look is recorded.
    let matches = v["matches"].as_array().unwrap();
    assert!(!matches.is_empty());
    for m in matches {
        let (s, d) = (m["s_max"].as_f64().unwrap(), m["delta"].as_f64().unwrap());
        assert_eq!(m["matched"].as_bool().unwrap(), s >= d, "{m}");
    }
    // When it located something, the estimate is in the kitchen and the approach pose faces it.
    if let (Some(t), Some(a)) = (v["target_map_xy"].as_array(), v["approach_pose"].as_array()) {
        let t: Vec<f64> = t.iter().map(|x| x.as_f64().unwrap()).collect();
        let a: Vec<f64> = a.iter().map(|x| x.as_f64().unwrap()).collect();
        assert!(inside(&t, &kitchen), "target {t:?}");
        let facing = (t[1] - a[1]).atan2(t[0] - a[0]);
        let err = (facing - a[2] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        assert!(err.abs() < 0.6, "approach yaw {} vs bearing {facing}", a[2]);
    }
    // The true apple of the kitchen is reported for scoring.
    let truth: Vec<f64> = v["true_target_xy"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!(inside(&truth, &kitchen));
    // The step-by-step log ends with the mission's verdict.
    let log = v["log"].as_array().unwrap();
    let last = log.last().unwrap().as_str().unwrap();
    assert!(last.starts_with("[done]") || last.starts_with("[failed]"), "{last}");
    // Success as the paper defines it: the mission reached the object, and the robot's true pose
    // ends within 1 m of the true apple, with no collision on the way.
    assert_eq!(
        v["success"],
        true,
        "{}: {}",
        v["reason"],
        log.iter().map(|l| l.as_str().unwrap()).collect::<Vec<_>>().join("\n")
    );
    assert!(last.starts_with("[done]"), "{last}");
    let end = v["final_distance_m"].as_f64().expect("a final distance");
    assert!(end <= 1.0, "ended {end} m from the apple");
    // The apple was located, not stumbled upon: the estimate is within 10 cm of it.
    let t: Vec<f64> = v["target_map_xy"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let err = (t[0] - truth[0]).hypot(t[1] - truth[1]);
    assert!(err < 0.1, "target estimate {t:?} is {err} m from the apple at {truth:?}");
    assert!(v["spl"].as_f64().unwrap() > 0.0);
}

/// Runs a fetch and returns its JSON report.
fn fetch_json(args: &[&str]) -> serde_json::Value {
    let out = fetch(args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn log_of(v: &serde_json::Value) -> String {
    v["log"].as_array().unwrap().iter().map(|l| l.as_str().unwrap()).collect::<Vec<_>>().join("\n")
}

#[test]
fn a_chinese_command_and_one_without_a_room_find_the_apple() {
    let v = fetch_json(&["去厨房找苹果", "--json", "--seed", "3"]);
    assert_eq!((v["object"].as_str(), v["room"].as_str()), (Some("apple"), Some("kitchen")));
    assert_eq!(v["success"], true, "{}: {}", v["reason"], log_of(&v));
    assert!(v["final_distance_m"].as_f64().unwrap() <= 1.0);
    // No room named: key-points over the whole floor, and the apple found all the same.
    let start = "24.425000378862023,22.275000346824527,-0.037190603687552226";
    let v = fetch_json(&["find an apple", "--json", "--seed", "1", "--start", start]);
    assert_eq!(v["room"], serde_json::Value::Null);
    let kitchen = [[29.2, 13.1], [37.9, 13.1], [37.9, 22.9], [29.2, 22.9]];
    let outside = v["keypoints"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|k| !inside(&k.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect::<Vec<_>>(), &kitchen))
        .count();
    assert!(outside > 0, "key-points only in the kitchen with no room named");
    assert_eq!(v["success"], true, "{}: {}", v["reason"], log_of(&v));
    assert_eq!(v["collisions"], 0);
    assert!(v["final_distance_m"].as_f64().unwrap() <= 1.0);
}

#[test]
fn an_object_the_room_does_not_have_ends_not_found() {
    // The only banana is in the kitchen.
    let v = fetch_json(&["find a banana in the office 1", "--json", "--seed", "3"]);
    assert_eq!(v["success"], false, "{}", log_of(&v));
    let r = v["mission_reason"].as_str().unwrap();
    assert!(r.contains("'banana' not found"), "{r}: {}", log_of(&v));
    assert_eq!(v["target_map_xy"], serde_json::Value::Null);
    assert!(!v["visited"].as_array().unwrap().is_empty(), "it looked");
}

#[test]
fn unknown_objects_and_rooms_are_refused_with_the_closest_words() {
    let out = fetch(&["find a spaceship in the kitchen", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["success"], false);
    let r = v["reason"].as_str().unwrap();
    assert!(r.contains("unknown object 'spaceship'") && r.contains("closest"), "{r}");
    assert_eq!(v["path_length_m"], 0.0);
    let out = fetch(&["find an apple in the boiler room", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["reason"].as_str().unwrap().contains("unknown room"), "{v}");
    let out = fetch(&["find an apple", "--density", "4-2"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("density '4-2'"));
}
