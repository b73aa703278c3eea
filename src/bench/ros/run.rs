//! One run of the benchmark: the master, the nodes and children, each phase.

use super::*;
use crate::sync::LockExt;

// ---------------------------------------------------------------------------------------------
// The run

/// Runs the benchmark; `log` gets progress lines (which master, each phase).
pub fn bench_ros(cfg: &RosBenchConfig, log: &mut dyn FnMut(&str)) -> Result<RosBenchReport, RosBenchError> {
    // The master: ROS_MASTER_URI if it answers, else one of our own.
    let env_uri = master_uri_from_env();
    let reachable = env_uri.as_ref().is_some_and(|u| {
        MasterClient::new(u, "/ferrobase_bench").with_timeout(Duration::from_secs(1)).get_uri().is_ok()
    });
    let (own_master, master_uri) = match (&env_uri, reachable) {
        (Some(u), true) => (None, u.clone()),
        _ => {
            let reason = match &env_uri {
                Some(u) => format!("no master answers at ROS_MASTER_URI={u}"),
                None => "ROS_MASTER_URI is not set".to_string(),
            };
            let m = RosMaster::start().map_err(|e| match e {
                RosBenchError::NoRosmaster { .. } => RosBenchError::NoRosmaster { reason: reason.clone() },
                other => other,
            })?;
            let uri = m.uri().to_string();
            log(&format!(
                "{reason}: started {ROSMASTER} --core -p {} (ROS_HOME {}); it is stopped at the end",
                uri.trim_start_matches("http://127.0.0.1:").trim_end_matches('/'),
                m.home().display()
            ));
            (Some(m), uri)
        }
    };
    if own_master.is_none() {
        log(&format!("using the master at {master_uri}"));
    }
    if !Path::new(PYTHON).exists() {
        return Err(RosBenchError::NoPython);
    }
    let work =
        tempfile::Builder::new().prefix("ferrobase-bench-ros").tempdir().map_err(io_err("creating a temp dir"))?;
    let (sub_py, pub_py) = (work.path().join("bench_sub.py"), work.path().join("bench_pub.py"));
    std::fs::write(&sub_py, SUB_PY).map_err(io_err(format!("writing {}", sub_py.display())))?;
    std::fs::write(&pub_py, PUB_PY).map_err(io_err(format!("writing {}", pub_py.display())))?;
    let env =
        ChildEnv { master_uri: master_uri.clone(), home: work.path().to_path_buf(), loopback: own_master.is_some() };

    let started_master = own_master.is_some();
    let load_start = load_average();
    let rows = run(cfg, log, &master_uri, started_master, &env, &sub_py, &pub_py);
    if started_master {
        log("stopping the rosmaster the bench started");
    }
    drop(own_master);
    let load_average = [load_start, load_average()];
    Ok(RosBenchReport { master_uri, started_master, quick: cfg.quick, load_average, rows: rows? })
}

#[allow(clippy::too_many_arguments)]
pub(super) fn run(
    cfg: &RosBenchConfig,
    log: &mut dyn FnMut(&str),
    master_uri: &str,
    loopback: bool,
    env: &ChildEnv,
    sub_py: &Path,
    pub_py: &Path,
) -> Result<Vec<RosBenchRow>, RosBenchError> {
    let grid_name = format!("nav_msgs/OccupancyGrid {GRID_SIDE}x{GRID_SIDE}");
    let scan_name = format!("sensor_msgs/LaserScan {SCAN_BEAMS} beams");
    let mut grid = bench_grid();
    let mut scan = bench_scan();
    let grid_bytes = grid.to_bytes().len();
    let scan_bytes = scan.to_bytes().len();

    // Serialisation, first, while nothing else runs.
    log("timing grid serialisation (Rust, genpy)");
    let reps = cfg.serialize_reps.max(1);
    let mut out = Vec::new();
    let rust_ser = median_ms(reps, || out = std::hint::black_box(&grid).to_bytes());
    let mut decoded = Ok(nm::OccupancyGrid::default());
    let rust_de = median_ms(reps, || decoded = nm::OccupancyGrid::from_bytes(std::hint::black_box(&out)));
    if decoded.map_or(true, |g| g.data.len() != grid.data.len()) {
        return Err(RosBenchError::Delivery("the grid does not decode back".into()));
    }
    drop(out);
    let mut ser_child =
        PyChild::spawn("genpy timing child", pub_py, &["serialize".into(), reps.to_string()], env, None)?;
    let line = ser_child.line(Duration::from_secs(120), "timing genpy")?;
    drop(ser_child);
    let v: serde_json::Value = serde_json::from_str(&line)
        .map_err(|e| RosBenchError::Child(format!("the genpy timing child printed '{line}': {e}")))?;
    let py_ser = v.get("serialize_ms").and_then(serde_json::Value::as_f64).unwrap_or(f64::NAN);
    let py_de = v.get("deserialize_ms").and_then(serde_json::Value::as_f64).unwrap_or(f64::NAN);
    if v.get("bytes").and_then(serde_json::Value::as_u64) != Some(grid_bytes as u64) {
        log(&format!("note: genpy's grid is {} bytes, ferrobase's {grid_bytes}", v["bytes"]));
    }

    // Nodes, topics, children.
    let pid = std::process::id();
    let base = format!("/ferrobase_bench_{pid}");
    let t = |s: &str| format!("{base}/{s}");
    let (grid_ff, grid_fp, grid_pp) = (t("grid_ferrobase"), t("grid_to_rospy"), t("grid_rospy"));
    let (scan_ff, scan_fp, scan_pp) = (t("scan_ferrobase"), t("scan_to_rospy"), t("scan_rospy"));
    let (cmd_f, cmd_p) = (t("cmd_vel_ferrobase"), t("cmd_vel_rospy"));
    let queue = cfg.grid_burst + 2;
    let args = RosArgs {
        master: Some(master_uri.to_string()),
        host: loopback.then(|| "127.0.0.1".to_string()),
        ..Default::default()
    };
    let pub_node = NodeGuard(Node::init(&format!("ferrobase_bench_pub_{pid}"), &args)?);
    let sub_node = NodeGuard(Node::init(&format!("ferrobase_bench_sub_{pid}"), &args)?);
    let p_grid_ff: Publisher<nm::OccupancyGrid> = pub_node.0.advertise(&grid_ff, queue, false)?;
    let p_grid_fp: Publisher<nm::OccupancyGrid> = pub_node.0.advertise(&grid_fp, queue, false)?;
    let p_scan_ff: Publisher<sm::LaserScan> = pub_node.0.advertise(&scan_ff, 10, false)?;
    let p_scan_fp: Publisher<sm::LaserScan> = pub_node.0.advertise(&scan_fp, 10, false)?;
    let p_cmd: Publisher<gm::Twist> = pub_node.0.advertise(&cmd_f, 1, false)?;

    let inbox = Arc::new(Inbox::default());
    let record = |topic: &str| {
        let (inbox, topic) = (inbox.clone(), topic.to_string());
        move |stamp: Time, frame: &str| {
            let recv = wall_now().as_secs_f64();
            inbox.push(Receipt { topic: topic.clone(), frame: frame.to_string(), stamp: stamp.to_secs_f64(), recv });
        }
    };
    let rec = record(&grid_ff);
    sub_node.0.subscribe(&grid_ff, move |m: nm::OccupancyGrid| rec(m.header.stamp, &m.header.frame_id))?;
    let rec = record(&scan_ff);
    sub_node.0.subscribe(&scan_ff, move |m: sm::LaserScan| rec(m.header.stamp, &m.header.frame_id))?;
    let arrivals: BTreeMap<String, Arc<Mutex<Vec<Instant>>>> =
        [&cmd_f, &cmd_p].iter().map(|t| (t.to_string(), Arc::default())).collect();
    for (topic, a) in &arrivals {
        let a = a.clone();
        sub_node.0.subscribe(topic, move |_: gm::Twist| a.locked().push(Instant::now()))?;
    }

    log("starting the rospy subscriber and publisher");
    let sub_args =
        [format!("{grid_fp}:grid"), format!("{grid_pp}:grid"), format!("{scan_fp}:scan"), format!("{scan_pp}:scan")];
    let mut py_sub = PyChild::spawn("rospy subscriber", sub_py, &sub_args, env, Some(inbox.clone()))?;
    py_sub.expect_ready()?;
    let pub_args =
        [format!("grid={grid_pp}:grid:{queue}"), format!("scan={scan_pp}:scan:10"), format!("cmd={cmd_p}:twist:1")];
    let mut py_pub = PyChild::spawn("rospy publisher", pub_py, &pub_args, env, None)?;
    py_pub.expect_ready()?;

    for (p, who) in [(&p_grid_ff, "ferrobase"), (&p_grid_fp, "rospy")] {
        wait_subscribed(p, who)?;
    }
    for (p, who) in [(&p_scan_ff, "ferrobase"), (&p_scan_fp, "rospy")] {
        wait_subscribed(p, who)?;
    }
    wait_subscribed(&p_cmd, "ferrobase")?;
    for name in ["grid", "scan", "cmd"] {
        let v = py_pub.command(&format!("wait {name} {}", START_TIMEOUT.as_secs()), START_TIMEOUT * 2)?;
        if v.get("connections").and_then(serde_json::Value::as_u64).unwrap_or(0) < 1 {
            return Err(RosBenchError::Delivery(format!("no subscriber connected to the rospy {name} publisher")));
        }
    }
    let settle = || std::thread::sleep(Duration::from_millis(300));
    settle();

    // 1. The grid: latency at grid_hz, then a burst, on each path.
    let n = cfg.grid_messages.max(1);
    let k = cfg.grid_burst.max(1);
    let grid_wait = Duration::from_secs_f64(10.0 + 2.0 * k as f64);
    let mut grid_paths = Vec::new();
    for (p, topic, sub) in [(&p_grid_ff, &grid_ff, "ferrobase"), (&p_grid_fp, &grid_fp, "rospy")] {
        log(&format!("grid: {n} at {} Hz then a burst of {k}, ferrobase -> {sub}", cfg.grid_hz));
        let sent = publish_paced(p, &mut grid, n, cfg.grid_hz, "paced");
        let lat = latency_stats("ferrobase", sub, sent, &inbox.wait_take(topic, "paced", sent, grid_wait))?;
        settle();
        let sent = publish_paced(p, &mut grid, k, f64::INFINITY, "burst");
        let thr =
            throughput_stats("ferrobase", sub, sent, grid_bytes, &inbox.wait_take(topic, "burst", sent, grid_wait))?;
        settle();
        grid_paths.push((lat, thr));
    }
    log(&format!("grid: {n} at {} Hz then a burst of {k}, rospy -> rospy (baseline)", cfg.grid_hz));
    let timeout = Duration::from_secs_f64(n as f64 / cfg.grid_hz + 60.0);
    let sent = sent_of(&py_pub.command(&format!("paced grid {n} {} paced", cfg.grid_hz), timeout)?, "paced grid")?;
    let base_lat = latency_stats("rospy", "rospy", sent, &inbox.wait_take(&grid_pp, "paced", sent, grid_wait))?;
    settle();
    let sent = sent_of(&py_pub.command(&format!("burst grid {k} burst"), timeout)?, "burst grid")?;
    let base_thr =
        throughput_stats("rospy", "rospy", sent, grid_bytes, &inbox.wait_take(&grid_pp, "burst", sent, grid_wait))?;
    settle();

    // 2. The scan.
    let ns = ((cfg.scan_hz * cfg.scan_secs).round() as usize).max(2);
    let scan_wait = Duration::from_secs(3);
    let mut scan_paths = Vec::new();
    for (p, topic, sub) in [(&p_scan_ff, &scan_ff, "ferrobase"), (&p_scan_fp, &scan_fp, "rospy")] {
        log(&format!("scan: {ns} at {} Hz, ferrobase -> {sub}", cfg.scan_hz));
        let sent = publish_paced(p, &mut scan, ns, cfg.scan_hz, "scan");
        scan_paths.push(latency_stats("ferrobase", sub, sent, &inbox.wait_take(topic, "scan", sent, scan_wait))?);
        settle();
    }
    log(&format!("scan: {ns} at {} Hz, rospy -> rospy (baseline)", cfg.scan_hz));
    let timeout = Duration::from_secs_f64(cfg.scan_secs + 60.0);
    let sent = sent_of(&py_pub.command(&format!("paced scan {ns} {} scan", cfg.scan_hz), timeout)?, "paced scan")?;
    let scan_base = latency_stats("rospy", "rospy", sent, &inbox.wait_take(&scan_pp, "scan", sent, scan_wait))?;
    settle();

    // 3. cmd_vel: both loops at once, into the same subscriber node, so they see the same load.
    let nc = ((cfg.cmd_hz * cfg.cmd_secs).round() as usize).max(3);
    log(&format!("cmd_vel: {nc} at {} Hz from ferrobase's move_base loop and from rospy.Rate, together", cfg.cmd_hz));
    let timeout = Duration::from_secs_f64(cfg.cmd_secs + 60.0);
    let (sent_f, wakeups, answer) = std::thread::scope(|scope| {
        let h = scope.spawn(|| publish_control_loop(&p_cmd, nc, cfg.cmd_hz));
        let floor = scope.spawn(|| sleep_loop(nc, cfg.cmd_hz));
        let answer = py_pub.command(&format!("paced cmd {nc} {} x", cfg.cmd_hz), timeout);
        (h.join().unwrap_or(0), floor.join().unwrap_or_default(), answer)
    });
    let sent_p = sent_of(&answer?, "paced cmd")?;
    std::thread::sleep(Duration::from_millis(500));
    let take = |t: &str| std::mem::take(&mut *arrivals[t].locked());
    let jf = jitter_stats("ferrobase (move_base loop)", "ferrobase", sent_f, cfg.cmd_hz, &take(&cmd_f))?;
    let jp = jitter_stats("rospy (rospy.Rate)", "ferrobase", sent_p, cfg.cmd_hz, &take(&cmd_p))?;
    let js = jitter_stats("bare sleep loop, no ROS", "none", nc, cfg.cmd_hz, &wakeups)?;

    drop(py_pub);
    drop(py_sub);
    drop(sub_node);
    drop(pub_node);

    let mut rows = Vec::new();
    let mut grid_thr = Vec::new();
    for (lat, thr) in grid_paths {
        let sub = lat.subscriber.clone();
        rows.push(RosBenchRow::Latency(LatencyRow {
            name: format!("grid_latency_{sub}_sub"),
            message: grid_name.clone(),
            bytes: grid_bytes,
            hz: cfg.grid_hz,
            p50_ratio: ratio(lat.p50_ms, base_lat.p50_ms),
            p90_ratio: ratio(lat.p90_ms, base_lat.p90_ms),
            ferrobase: lat,
            baseline: base_lat.clone(),
        }));
        grid_thr.push(RosBenchRow::Throughput(ThroughputRow {
            name: format!("grid_throughput_{sub}_sub"),
            message: grid_name.clone(),
            bytes: grid_bytes,
            ratio: ratio(thr.mb_per_s, base_thr.mb_per_s),
            ferrobase: thr,
            baseline: base_thr.clone(),
        }));
    }
    rows.extend(grid_thr);
    for lat in scan_paths {
        rows.push(RosBenchRow::Latency(LatencyRow {
            name: format!("scan_latency_{}_sub", lat.subscriber),
            message: scan_name.clone(),
            bytes: scan_bytes,
            hz: cfg.scan_hz,
            p50_ratio: ratio(lat.p50_ms, scan_base.p50_ms),
            p90_ratio: ratio(lat.p90_ms, scan_base.p90_ms),
            ferrobase: lat,
            baseline: scan_base.clone(),
        }));
    }
    rows.push(RosBenchRow::Jitter(JitterRow {
        name: "cmd_vel_jitter".into(),
        message: gm::Twist::TYPE.into(),
        hz: cfg.cmd_hz,
        p99_ratio: ratio(jf.p99_abs_dev_ms, jp.p99_abs_dev_ms),
        ferrobase: jf,
        baseline: jp,
        sleep_only: js,
    }));
    for (name, f, p) in [("grid_serialize", rust_ser, py_ser), ("grid_deserialize", rust_de, py_de)] {
        rows.push(RosBenchRow::Serialize(SerializeRow {
            name: name.into(),
            message: grid_name.clone(),
            bytes: grid_bytes,
            ferrobase_ms: f,
            baseline_ms: p,
            ratio: ratio(f, p),
        }));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), 5.0);
        assert_eq!(percentile(&v, 0.9), 9.0);
        assert_eq!(percentile(&v, 0.99), 10.0);
        assert_eq!(percentile(&[3.0], 0.5), 3.0);
        assert!(percentile(&[], 0.5).is_nan());
    }

    #[test]
    fn the_messages_have_the_advertised_sizes() {
        let g = bench_grid();
        assert_eq!(g.data.len(), (GRID_SIDE * GRID_SIDE) as usize);
        assert!(g.to_bytes().len() > 4_000_000);
        assert_eq!(bench_scan().ranges.len(), SCAN_BEAMS);
        let r = nm::OccupancyGrid::from_bytes(&g.to_bytes()).unwrap();
        assert_eq!(r.data[1950], -1);
        assert_eq!(r.data[1900], 100);
    }

    #[test]
    fn receipts_are_taken_by_frame() {
        let inbox = Inbox::default();
        for (f, s) in [("a", 1.0), ("b", 2.0), ("a", 3.0)] {
            inbox.push(Receipt { topic: "/t".into(), frame: f.into(), stamp: s, recv: s + 0.5 });
        }
        let a = inbox.wait_take("/t", "a", 2, Duration::from_millis(1));
        assert_eq!(a.len(), 2);
        assert_eq!(inbox.count("/t", "b"), 1);
        let st = latency_stats("ferrobase", "ferrobase", 4, &a).unwrap();
        assert_eq!(st.delivered, 0.5);
        assert!((st.p50_ms - 500.0).abs() < 1e-6);
        let th = throughput_stats("ferrobase", "rospy", 2, 1_000_000, &a).unwrap();
        assert!((th.mb_per_s - 2.0 / 2.5).abs() < 1e-9);
    }
}
