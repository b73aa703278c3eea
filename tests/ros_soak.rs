//! `ferrobase bench soak`, short: 14 goals (each of the seven kinds once, then seven drawn by the
//! seed) through move_base's actionlib interface against Debian's rosmaster and the rospy robot.
//! Every goal gets exactly one result, the robot is stopped after every goal that ended while it
//! moved, and move_base's threads and file descriptors do not grow.

use std::process::Command;

#[test]
fn a_short_soak_gives_one_result_per_goal_and_a_stopped_robot_after_each() {
    let out = Command::new(env!("CARGO_BIN_EXE_ferrobase"))
        .args(["bench", "soak", "--goals", "14", "--seed", "27", "--json"])
        .output()
        .expect("running ferrobase bench soak");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "bench soak failed:\n{stderr}");
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    println!("{r}");
    let n = |k: &str| r[k].as_u64().unwrap_or_else(|| panic!("{k} missing: {r}"));
    // 14 goals, and one more for each preempted goal (the goal that preempts it).
    assert!(n("goals") >= 14, "{r}");
    assert_eq!(n("without_result"), 0, "goals without a result: {r}");
    assert_eq!(n("with_several_results"), 0, "goals with several results: {r}");
    assert_eq!(n("not_stopped_after_end"), 0, "the robot was not stopped after a goal ended: {r}");
    assert!(n("ended_while_moving") >= 3, "too few goals ended while moving to test the stop: {r}");
    for kind in ["reachable", "unreachable", "off_map", "nan", "unknown_frame", "cancelled", "preempted"] {
        assert!(r["kinds"][kind].as_u64().unwrap_or(0) >= 1, "no {kind} goal: {r}");
    }
    // Connections come and go while goals run (XML-RPC calls, actionlib and tf links), so the
    // counts move by a few; a leak of one thread or descriptor per goal would move them by at
    // least the 14 goals.
    let (t, f) = (&r["threads"], &r["fds"]);
    let spread = |v: &serde_json::Value| v[1].as_u64().unwrap() - v[0].as_u64().unwrap();
    assert!(spread(t) < 8, "threads grew over the run: {r}");
    assert!(spread(f) < 8, "file descriptors grew over the run: {r}");
}
