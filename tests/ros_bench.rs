//! `ferrobase bench ros --quick --json` against Debian's rosmaster (through ROS_MASTER_URI): the
//! report has every row, every number in it is finite and positive, and every delivered fraction
//! is in [0, 1]. No timing thresholds: the figures depend on the machine.

mod ros_common;

use ros_common::{run_with_timeout, Roscore};
use serde_json::Value;
use std::process::Command;
use std::sync::Mutex;
use std::time::Duration;

/// One bench at a time: each runs rospy children and timing loops.
static SERIAL: Mutex<()> = Mutex::new(());

/// Every number under `v` (at `path`) is finite and positive; `delivered` fractions are in [0, 1].
fn check_numbers(v: &Value, path: &str, bad: &mut Vec<String>) {
    match v {
        Value::Number(n) => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            let ok = if path.ends_with(".delivered") { (0.0..=1.0).contains(&x) } else { x.is_finite() && x > 0.0 };
            if !ok {
                bad.push(format!("{path} = {x}"));
            }
        }
        Value::Null => bad.push(format!("{path} is null (NaN or missing)")),
        Value::Array(a) => a.iter().enumerate().for_each(|(i, x)| check_numbers(x, &format!("{path}[{i}]"), bad)),
        Value::Object(o) => o.iter().for_each(|(k, x)| check_numbers(x, &format!("{path}.{k}"), bad)),
        Value::Bool(_) | Value::String(_) => {}
    }
}

#[test]
fn bench_ros_quick_reports_every_row() {
    let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let core = Roscore::start();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
    cmd.args(["bench", "ros", "--quick", "--json"]);
    core.ros_env(&mut cmd);
    let out = run_with_timeout(cmd, Duration::from_secs(300));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "bench ros failed ({}):\nstdout:\n{stdout}\nstderr:\n{stderr}", out.status);
    let line = stdout.lines().last().unwrap_or_else(|| panic!("no JSON on stdout; stderr:\n{stderr}"));
    let v: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"));

    assert_eq!(v["master_uri"], Value::from(core.uri.clone()), "it must use ROS_MASTER_URI: {stderr}");
    assert_eq!(v["started_master"], Value::Bool(false));
    assert_eq!(v["quick"], Value::Bool(true));
    assert!(stderr.contains("using the master at"), "{stderr}");

    let rows = v["rows"].as_array().unwrap_or_else(|| panic!("no rows: {line}"));
    let names: Vec<&str> = rows.iter().filter_map(|r| r["name"].as_str()).collect();
    assert_eq!(names, ferrobase::bench::ROS_BENCH_ROWS.to_vec(), "{line}");
    for r in rows {
        let kind = r["kind"].as_str().unwrap_or("");
        let want: &[&str] = match kind {
            "latency" => &["p50_ratio", "p90_ratio", "ferrobase", "baseline"],
            "throughput" => &["ratio", "ferrobase", "baseline"],
            "jitter" => &["p99_ratio", "ferrobase", "baseline", "sleep_only"],
            "serialize" => &["ferrobase_ms", "baseline_ms", "ratio"],
            k => panic!("row {} has kind {k:?}", r["name"]),
        };
        for f in want {
            assert!(!r[f].is_null(), "row {} has no {f}: {r}", r["name"]);
        }
        for side in ["ferrobase", "baseline"] {
            if kind != "serialize" {
                assert!(r[side]["delivered"].is_number(), "row {} {side} has no delivered fraction: {r}", r["name"]);
                assert!(r[side]["received"].as_u64().unwrap_or(0) >= 1, "row {} {side}: {r}", r["name"]);
            }
        }
    }
    let mut bad = Vec::new();
    check_numbers(&v["rows"], "rows", &mut bad);
    assert!(bad.is_empty(), "bad values: {bad:?}\n{line}");
    // The human table went to stderr.
    assert!(stderr.contains("burst throughput"), "{stderr}");
}

#[test]
fn bench_ros_starts_its_own_master_when_none_answers() {
    let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    // A port nothing listens on: the bench must start (and stop) a rosmaster itself.
    let port = ros_common::free_port();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_ferrobase"));
    cmd.args(["bench", "ros", "--quick", "--json"])
        .env("ROS_MASTER_URI", format!("http://127.0.0.1:{port}/"))
        .env_remove("ROS_HOSTNAME");
    if !std::path::Path::new(ros_common::ROSMASTER).exists() {
        let out = run_with_timeout(cmd, Duration::from_secs(60));
        assert!(!out.status.success());
        assert!(String::from_utf8_lossy(&out.stderr).contains("run scripts/setup.sh"));
        return;
    }
    let out = run_with_timeout(cmd, Duration::from_secs(300));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "bench ros failed ({}):\nstdout:\n{stdout}\nstderr:\n{stderr}", out.status);
    let v: Value = serde_json::from_str(stdout.lines().last().unwrap_or("")).expect("one JSON object on stdout");
    assert_eq!(v["started_master"], Value::Bool(true), "{stderr}");
    assert!(stderr.contains("started /usr/bin/rosmaster --core -p"), "{stderr}");
    assert!(stderr.contains("stopping the rosmaster"), "{stderr}");
    let uri = v["master_uri"].as_str().unwrap_or("").to_string();
    assert!(!ros_common::master_answers(&uri), "the master the bench started at {uri} is still up");
}
