//! `ferrobase bench soak`: many goals through `ferrobase move_base`'s real actionlib interface, and
//! what the node's resources do meanwhile. On this machine, with Debian's rosmaster (started on a
//! free port), the rospy robot of `tests/ros/fake_robot.py` and the rospy client of
//! `tests/ros/soak_client.py` (both embedded in the binary), and the shipped move_base parameters
//! (`launch/params/`).
//!
//! The client sends goals of seven kinds in a seeded order — reachable (0.5–1.5 m away),
//! unreachable (inside an obstacle), off the map, NaN, in an unknown frame, cancelled while
//! driving, preempted by the next goal — each with its own goal id, waits for each goal's result,
//! and watches `cmd_vel`. Reported:
//! - goals sent, goals without a result and goals with more than one (both must be 0);
//! - goals that ended while the robot moved, and how many times the last command half a second
//!   after a goal ended was not zero (must be 0);
//! - move_base's resident memory (VmRSS) as a least-squares slope over the run after its first
//!   fifth (the warm-up), its threads and file descriptors (min and max), sampled from `/proc`
//!   every half second;
//! - the `cmd_vel` inter-arrival period while goals run, p50 and p99, against the nominal period
//!   of `controller_frequency` (10 Hz).

use super::ros::{io_err, ChildEnv, PyChild, RosBenchError, RosMaster, PYTHON};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const ROBOT_PY: &str = include_str!("../../tests/ros/fake_robot.py");
const CLIENT_PY: &str = include_str!("../../tests/ros/soak_client.py");
/// The shipped move_base parameters and where move_base.launch loads them.
const PARAMS: [(&str, &str, &str); 6] = [
    ("costmap_common", include_str!("../../launch/params/costmap_common_params.yaml"), "/move_base/global_costmap"),
    ("costmap_common", include_str!("../../launch/params/costmap_common_params.yaml"), "/move_base/local_costmap"),
    ("global_costmap", include_str!("../../launch/params/global_costmap_params.yaml"), "/move_base"),
    ("local_costmap", include_str!("../../launch/params/local_costmap_params.yaml"), "/move_base"),
    ("move_base", include_str!("../../launch/params/move_base_params.yaml"), "/move_base"),
    ("dwa", include_str!("../../launch/params/dwa_local_planner_params.yaml"), "/move_base"),
];
/// The control loop's nominal period (`controller_frequency` 10 Hz in launch/params).
pub const NOMINAL_CMD_PERIOD_S: f64 = 0.1;

/// What to run.
#[derive(Debug, Clone)]
pub struct SoakConfig {
    /// The `ferrobase` binary to start as `ferrobase move_base`.
    pub ferrobase: PathBuf,
    /// Goals to send.
    pub goals: usize,
    /// Seeds the order of goal kinds and the reachable goals.
    pub seed: u64,
}

/// The figures of one soak run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SoakReport {
    /// Goals sent (a preempted goal and the goal preempting it count as two).
    pub goals: u64,
    /// Goals that got no result.
    pub without_result: u64,
    /// Goals that got more than one result.
    pub with_several_results: u64,
    /// Goals that ended while the robot moved.
    pub ended_while_moving: u64,
    /// Times the last command, half a second after a goal ended, was not zero.
    pub not_stopped_after_end: u64,
    /// Goals sent of each kind.
    pub kinds: std::collections::BTreeMap<String, u64>,
    /// Resident memory at the end of the warm-up and at the end, KiB.
    pub rss_kib: (u64, u64),
    /// Resident memory slope after the warm-up, KiB per minute.
    pub rss_slope_kib_per_min: f64,
    /// Threads, min and max over the run.
    pub threads: (u64, u64),
    /// Open file descriptors, min and max over the run.
    pub fds: (u64, u64),
    /// `cmd_vel` inter-arrival period while goals ran, p50 and p99, seconds.
    pub cmd_period_s: (f64, f64),
    /// The nominal period.
    pub nominal_period_s: f64,
    /// `/proc` samples taken.
    pub samples: usize,
    /// Wall time of the goals, seconds.
    pub seconds: f64,
}

impl SoakReport {
    /// The figures as text.
    pub fn table(&self) -> String {
        format!(
            "goals {} ({}), without a result {}, with several results {}\n\
             ended while moving {}, last command not zero after the end {}\n\
             move_base RSS {} → {} KiB, slope {:.1} KiB/min after warm-up; threads {}–{}; fds {}–{} ({} samples)\n\
             cmd_vel period p50 {:.1} ms, p99 {:.1} ms (nominal {:.0} ms, p99/nominal {:.2}); {:.0} s",
            self.goals,
            self.kinds.iter().map(|(k, n)| format!("{k} {n}")).collect::<Vec<_>>().join(", "),
            self.without_result,
            self.with_several_results,
            self.ended_while_moving,
            self.not_stopped_after_end,
            self.rss_kib.0,
            self.rss_kib.1,
            self.rss_slope_kib_per_min,
            self.threads.0,
            self.threads.1,
            self.fds.0,
            self.fds.1,
            self.samples,
            self.cmd_period_s.0 * 1e3,
            self.cmd_period_s.1 * 1e3,
            self.nominal_period_s * 1e3,
            self.cmd_period_s.1 / self.nominal_period_s,
            self.seconds
        )
    }
}

/// A child process killed on drop (SIGINT first, so a ROS node unregisters).
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = Command::new("kill").args(["-INT", &self.0.id().to_string()]).status();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(3) {
            if let Ok(Some(_)) = self.0.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `(rss KiB, threads, fds)` of `pid` from /proc, or `None` once it is gone.
fn sample(pid: u32) -> Option<(u64, u64, u64)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let rss = status.lines().find_map(|l| l.strip_prefix("VmRSS:"))?.split_whitespace().next()?.parse().ok()?;
    let count = |d: String| std::fs::read_dir(d).ok().map(|d| d.count() as u64);
    Some((rss, count(format!("/proc/{pid}/task"))?, count(format!("/proc/{pid}/fd"))?))
}

/// Least-squares slope of `ys` over `xs`.
fn slope(xs: &[f64], ys: &[f64]) -> f64 {
    let n = xs.len() as f64;
    if xs.len() < 2 {
        return 0.0;
    }
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    if sxx > 0.0 {
        sxy / sxx
    } else {
        0.0
    }
}

fn child_err(what: &str) -> impl Fn(String) -> RosBenchError + '_ {
    move |e| RosBenchError::Child(format!("{what}: {e}"))
}

/// Runs the soak; `log` gets progress lines.
pub fn bench_soak(cfg: &SoakConfig, log: &mut dyn FnMut(&str)) -> Result<SoakReport, RosBenchError> {
    if !Path::new(PYTHON).exists() {
        return Err(RosBenchError::NoPython);
    }
    let master = RosMaster::start()?;
    let master_uri = master.uri().to_string();
    let home =
        tempfile::Builder::new().prefix("ferrobase-bench-soak").tempdir().map_err(io_err("a temporary folder"))?;
    let env = ChildEnv { master_uri: master_uri.clone(), home: home.path().to_path_buf(), loopback: true };
    for (name, text, ns) in PARAMS {
        let f = home.path().join(format!("{name}.yaml"));
        std::fs::write(&f, text).map_err(io_err(format!("writing {}", f.display())))?;
        let mut cmd = Command::new("rosparam");
        cmd.args(["load", &f.display().to_string(), ns]).stdout(Stdio::null()).stderr(Stdio::piped());
        env.apply(&mut cmd);
        let out = cmd.output().map_err(io_err("running rosparam load"))?;
        if !out.status.success() {
            return Err(RosBenchError::Child(format!("rosparam load: {}", String::from_utf8_lossy(&out.stderr))));
        }
    }
    let robot_py = home.path().join("fake_robot.py");
    let client_py = home.path().join("soak_client.py");
    std::fs::write(&robot_py, ROBOT_PY).map_err(io_err("writing fake_robot.py"))?;
    std::fs::write(&client_py, CLIENT_PY).map_err(io_err("writing soak_client.py"))?;
    let mut robot_cmd = Command::new(PYTHON);
    robot_cmd.arg(&robot_py).stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::null());
    env.apply(&mut robot_cmd);
    let _robot = Proc(robot_cmd.spawn().map_err(io_err("starting fake_robot.py"))?);
    let mut mb_cmd = Command::new(&cfg.ferrobase);
    mb_cmd.arg("move_base").stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::null());
    env.apply(&mut mb_cmd);
    let mb = Proc(mb_cmd.spawn().map_err(io_err(format!("starting {} move_base", cfg.ferrobase.display())))?);
    let pid = mb.0.id();
    log(&format!("master {master_uri}, move_base pid {pid}, {} goals", cfg.goals));
    let args = [cfg.goals.to_string(), cfg.seed.to_string()];
    let mut client = PyChild::spawn("soak client", &client_py, &args, &env, None)?;
    loop {
        let l = client.line(Duration::from_secs(150), "waiting for the action server")?;
        if l.trim() == "ready" {
            break;
        }
        if l.trim() == "no action server" {
            return Err(RosBenchError::Delivery("move_base's action server did not come up".into()));
        }
    }
    let t0 = Instant::now();
    let mut samples: Vec<(f64, u64, u64, u64)> = Vec::new();
    let mut last_sample = Instant::now() - Duration::from_secs(1);
    let mut kinds = std::collections::BTreeMap::new();
    let mut ended_while_moving = 0;
    let summary = loop {
        if last_sample.elapsed() >= Duration::from_millis(500) {
            last_sample = Instant::now();
            let (rss, th, fd) = sample(pid).ok_or_else(|| RosBenchError::Child("move_base exited".into()))?;
            samples.push((t0.elapsed().as_secs_f64(), rss, th, fd));
        }
        let Some(l) = client.poll_line(Duration::from_millis(500), "running the goals")? else { continue };
        let v: serde_json::Value =
            serde_json::from_str(&l).map_err(|e| child_err("a client line")(format!("{l}: {e}")))?;
        if v.get("summary").is_some() {
            break v;
        }
        if let Some(kind) = v["kind"].as_str() {
            *kinds.entry(kind.to_string()).or_insert(0u64) += 1;
            ended_while_moving += u64::from(v["ended_while_moving"] == true);
            let done = v["goal"].as_u64().unwrap_or(0) + 1;
            if done % 50 == 0 {
                log(&format!("{done} goals"));
            }
        }
    };
    let after = &samples[samples.len() / 5..];
    let xs: Vec<f64> = after.iter().map(|s| s.0 / 60.0).collect();
    let ys: Vec<f64> = after.iter().map(|s| s.1 as f64).collect();
    let min_max = |f: fn(&(f64, u64, u64, u64)) -> u64| {
        (samples.iter().map(f).min().unwrap_or(0), samples.iter().map(f).max().unwrap_or(0))
    };
    let u = |k: &str| summary[k].as_u64().unwrap_or(u64::MAX);
    Ok(SoakReport {
        goals: u("goals"),
        without_result: u("without_result"),
        with_several_results: u("with_several_results"),
        ended_while_moving,
        not_stopped_after_end: u("not_stopped_after_end"),
        kinds,
        rss_kib: (after.first().map_or(0, |s| s.1), samples.last().map_or(0, |s| s.1)),
        rss_slope_kib_per_min: slope(&xs, &ys),
        threads: min_max(|s| s.2),
        fds: min_max(|s| s.3),
        cmd_period_s: (
            summary["cmd_period_p50_s"].as_f64().unwrap_or(f64::NAN),
            summary["cmd_period_p99_s"].as_f64().unwrap_or(f64::NAN),
        ),
        nominal_period_s: NOMINAL_CMD_PERIOD_S,
        samples: samples.len(),
        seconds: summary["seconds"].as_f64().unwrap_or(0.0),
    })
}
