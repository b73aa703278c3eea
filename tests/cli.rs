//! The `ferrobase` command line: `--json` keys, dumps equal to the library's results, errors.

use std::process::Command;

fn ferrobase(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ferrobase")).args(args).env("RUST_BACKTRACE", "0").output().unwrap()
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)))
}

#[test]
fn map_show_reports_metadata_and_dumps_occupancy() {
    let d = tempfile::tempdir().unwrap();
    let dump = d.path().join("office.i8");
    let png = d.path().join("office.png");
    let v = json(&ferrobase(&[
        "map",
        "show",
        "--map",
        "maps/office.yaml",
        "--dump-occupancy",
        dump.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
        "--json",
    ]));
    let loaded = ferrobase::map::load_map(std::path::Path::new("maps/office.yaml")).unwrap();
    let c = loaded.grid.counts();
    assert_eq!(v["width"], 800);
    assert_eq!(v["height"], 500);
    assert_eq!(v["resolution"].as_f64().unwrap(), 0.05f32 as f64);
    assert_eq!(v["origin"], serde_json::json!([-1.0, -1.0, 0.0]));
    assert_eq!(
        (v["free"].as_u64(), v["occupied"].as_u64(), v["unknown"].as_u64()),
        (Some(c.free as u64), Some(c.occupied as u64), Some(c.unknown as u64))
    );
    let bytes = std::fs::read(dump).unwrap();
    let expected: Vec<u8> = loaded.grid.data.iter().map(|&x| x as u8).collect();
    assert_eq!(bytes, expected);
    let img = image::open(png).unwrap();
    assert_eq!((img.width(), img.height()), (800, 500));
}

#[test]
fn costmap_matches_the_library_and_writes_outputs() {
    let d = tempfile::tempdir().unwrap();
    let dump = d.path().join("cost.u8");
    let png = d.path().join("cost.png");
    let common = "launch/params/costmap_common_params.yaml";
    let global = "launch/params/global_costmap_params.yaml";
    let v = json(&ferrobase(&[
        "costmap",
        "--map",
        "maps/lab.yaml",
        "--params",
        common,
        "--params",
        global,
        "--dump",
        dump.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
        "--json",
    ]));
    for key in ["size_x", "size_y", "resolution", "origin", "inscribed_radius", "circumscribed_radius", "millis"] {
        assert!(!v[key].is_null(), "missing {key}: {v}");
    }
    assert_eq!((v["size_x"].as_u64(), v["size_y"].as_u64()), (Some(240), Some(200)));
    assert!((v["inscribed_radius"].as_f64().unwrap() - 0.205879).abs() < 1e-6);
    assert!((v["circumscribed_radius"].as_f64().unwrap() - 0.214142).abs() < 1e-6);

    // The same costmap built through the library.
    use ferrobase::costmap::params::*;
    let paths = [std::path::Path::new(common), std::path::Path::new(global)];
    let (tree, _) = ferrobase::params::load_files(&paths, "global_costmap").unwrap();
    let cfg = costmap_config_from_yaml(&tree, "global_costmap").unwrap();
    let mut lc = ferrobase::costmap::LayeredCostmap::from_config(&cfg).unwrap();
    lc.set_map(&ferrobase::map::load_map(std::path::Path::new("maps/lab.yaml")).unwrap().grid).unwrap();
    lc.update_map(ferrobase::geometry::Pose2::new(5.5, 4.5, 0.0), 0.0).unwrap();
    assert_eq!(std::fs::read(dump).unwrap(), lc.master().data());
    let img = image::open(png).unwrap().to_rgb8();
    assert_eq!((img.width(), img.height()), (240, 200));
    // rviz colours: lethal purple and inscribed cyan are both present
    assert!(img.pixels().any(|p| p.0 == [255, 0, 255]));
    assert!(img.pixels().any(|p| p.0 == [0, 255, 255]));
}

#[test]
fn bench_costmap_reports_both_measurements() {
    let v = json(&ferrobase(&["bench", "costmap", "--size", "300", "--reps", "1", "--json"]));
    for key in ["ferrobase_ms", "baseline_ms", "ratio", "differing_cells", "load_ms", "load_baseline_ms", "load_ratio"]
    {
        assert!(v[key].as_f64().is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["ferrobase_lower_cells"], 0, "the exact transform is never below costmap_2d's wavefront");
    assert!(v["differing_cells"].as_u64().unwrap() < 300 * 300 / 1000);
}

#[test]
fn bad_input_fails_with_a_message_naming_it() {
    let out = ferrobase(&["map", "show", "--map", "maps/does_not_exist.yaml"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("does_not_exist.yaml"));

    let d = tempfile::tempdir().unwrap();
    let bad = d.path().join("bad.yaml");
    std::fs::write(&bad, "plugins:\n  - {name: inflation_layer, type: 'costmap_2d::InflationLayer'}\ninflation_layer: {inflation_radius: wide}\n").unwrap();
    let out = ferrobase(&["costmap", "--map", "maps/lab.yaml", "--params", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("global_costmap/inflation_layer/inflation_radius"));

    let out = ferrobase(&["costmap", "--map", "maps/lab.yaml", "--robot", "1,x"]);
    assert!(!out.status.success());
}

#[test]
fn plan_reports_the_path_and_failures() {
    let common = "launch/params/costmap_common_params.yaml";
    let global = "launch/params/global_costmap_params.yaml";
    let d = tempfile::tempdir().unwrap();
    let png = d.path().join("plan.png");
    for planner in ["navfn", "global_planner", "astar"] {
        let v = json(&ferrobase(&[
            "plan",
            "--map",
            "maps/office.yaml",
            "--params",
            common,
            "--params",
            global,
            "--start",
            "3,5",
            "--goal",
            "35,20,1.57",
            "--planner",
            planner,
            "--png",
            png.to_str().unwrap(),
            "--json",
        ]));
        assert_eq!(v["success"], true, "{v}");
        let poses = v["poses"].as_array().unwrap();
        assert!(poses.len() > 100);
        assert_eq!(poses[0], serde_json::json!([3.0, 5.0, poses[0][2].as_f64().unwrap()]));
        let last = poses.last().unwrap();
        assert_eq!((last[0].as_f64(), last[1].as_f64(), last[2].as_f64()), (Some(35.0), Some(20.0), Some(1.57)));
        let length = v["length_m"].as_f64().unwrap();
        assert!(length > 32.0 * 1.2 && length < 60.0, "{planner}: {length}");
        for key in ["cost_sum", "millis"] {
            assert!(v[key].as_f64().is_some(), "{key}");
        }
    }
    assert!(image::open(&png).is_ok());
    // a goal inside a wall: success false and the reason
    let v = json(&ferrobase(&[
        "plan",
        "--map",
        "maps/office.yaml",
        "--params",
        common,
        "--params",
        global,
        "--start",
        "3,5",
        "--goal",
        "0.05,5",
        "--json",
    ]));
    assert_eq!(v["success"], false);
    assert!(v["error"].as_str().unwrap().contains("lethal"), "{v}");
    let out =
        ferrobase(&["plan", "--map", "maps/office.yaml", "--start", "3,5", "--goal", "35,20", "--planner", "dstar"]);
    assert!(!out.status.success());
}

#[test]
fn bench_plan_reports_rows_for_every_planner() {
    let v = json(&ferrobase(&["bench", "plan", "--size", "120", "--reps", "1", "--json"]));
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    for r in rows {
        for key in ["size", "millis", "baseline_ms", "ratio", "cost", "baseline_cost"] {
            assert!(r[key].as_f64().is_some(), "{key}: {r}");
        }
        let (cost, base) = (r["cost"].as_f64().unwrap(), r["baseline_cost"].as_f64().unwrap());
        assert!(cost <= 1.01 * base, "{r}");
        let (bound, per_side) = (r["must_expand"].as_u64().unwrap(), r["must_expand_per_side"].as_u64().unwrap());
        assert!(bound > 0 && per_side <= bound, "{r}");
    }
}

#[test]
fn bench_plan_runs_only_the_planners_asked_for_and_names_an_unknown_one() {
    let v = json(&ferrobase(&[
        "bench",
        "plan",
        "--size",
        "120",
        "--reps",
        "1",
        "--planner",
        "astar",
        "--planner",
        "navfn_unidirectional",
        "--json",
    ]));
    let names: Vec<&str> = v["rows"].as_array().unwrap().iter().map(|r| r["planner"].as_str().unwrap()).collect();
    assert_eq!(names, ["astar", "navfn_unidirectional"], "rows in the benchmark's order, not the asking order");
    let out = ferrobase(&["bench", "plan", "--size", "60", "--reps", "1", "--planner", "dstar"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("\"dstar\"") && err.contains("global_planner_unidirectional"), "{err}");
}

#[test]
fn kinematics_both_ways_with_saturation() {
    let v = json(&ferrobase(&[
        "kinematics",
        "--base",
        "omni3",
        "--wheel-distance",
        "0.2",
        "--ik",
        "0.3,0.1,0.5",
        "--json",
    ]));
    let w: Vec<f64> = v["wheels"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let s3 = 3f64.sqrt();
    let expect = [-0.5 * 0.3 - s3 / 2.0 * 0.1 + 0.2 * 0.5, 0.3 + 0.2 * 0.5, -0.5 * 0.3 + s3 / 2.0 * 0.1 + 0.2 * 0.5];
    for (a, b) in w.iter().zip(&expect) {
        assert!((a - b).abs() < 1e-12, "{w:?}");
    }
    assert_eq!(v["saturated"], false);
    let fk = format!("{},{},{}", w[0], w[1], w[2]);
    let t = json(&ferrobase(&["kinematics", "--fk", &fk, "--json"]));
    let tw: Vec<f64> = t["twist"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!((tw[0] - 0.3).abs() < 1e-12 && (tw[1] - 0.1).abs() < 1e-12 && (tw[2] - 0.5).abs() < 1e-12);
    let sat = json(&ferrobase(&["kinematics", "--ik", "2,0,0", "--max-wheel-speed", "0.5", "--json"]));
    assert_eq!(sat["saturated"], true);
    assert!(sat["wheels"].as_array().unwrap().iter().all(|x| x.as_f64().unwrap().abs() <= 0.5 + 1e-12));
    assert!(!ferrobase(&["kinematics", "--ik", "1,2"]).status.success());
}

#[test]
fn bench_control_reports_both_controllers() {
    let v = json(&ferrobase(&["bench", "control", "--reps", "3", "--json"]));
    let rows = v["rows"].as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["controller"].as_str().unwrap()).collect();
    assert_eq!(names, ["dwa", "mpc"]);
    for r in rows {
        for key in ["median_ms", "baseline_ms", "ratio"] {
            assert!(r[key].as_f64().unwrap() > 0.0, "{key}: {r}");
        }
    }
    assert!(rows[0]["samples"].as_u64().unwrap() >= 8000);
    assert_eq!(rows[1]["horizon"], 20);
}

#[test]
fn bench_sim_puts_amcl_rows_beside_the_truth_rows() {
    let v = json(&ferrobase(&["bench", "sim", "--goals", "1", "--json"]));
    let rows = v["worlds"].as_array().unwrap();
    let keys: Vec<(&str, &str)> =
        rows.iter().map(|r| (r["world"].as_str().unwrap(), r["localization"].as_str().unwrap())).collect();
    assert_eq!(
        keys,
        [
            ("maps/office.world.yaml", "truth"),
            ("maps/office.world.yaml", "amcl"),
            ("maps/lab.world.yaml", "truth"),
            ("maps/lab.world.yaml", "amcl")
        ]
    );
    for r in rows {
        let s = &r["summary"];
        assert_eq!(s["goals"], 1, "{r}");
        for key in ["success_rate", "spl", "recoveries_per_goal", "stuck_episodes", "failed_after_0_m"] {
            assert!(s[key].is_number(), "{key}: {r}");
        }
    }
}

#[test]
fn sim_reports_goals_summary_picture_and_log() {
    let d = tempfile::tempdir().unwrap();
    let (png, log) = (d.path().join("run.png"), d.path().join("run.jsonl"));
    let v = json(&ferrobase(&[
        "sim",
        "--world",
        "maps/lab.world.yaml",
        "--goal",
        "5,7,1",
        "--goal",
        "9,2,0",
        "--seed",
        "2",
        "--png",
        png.to_str().unwrap(),
        "--record",
        log.to_str().unwrap(),
        "--json",
    ]));
    let goals = v["goals"].as_array().unwrap();
    assert_eq!(goals.len(), 2);
    for g in goals {
        for key in [
            "goal",
            "success",
            "reason",
            "time_s",
            "path_length_m",
            "optimal_length_m",
            "spl",
            "collisions",
            "recoveries",
        ] {
            assert!(!g[key].is_null(), "{key}: {g}");
        }
        assert_eq!(g["success"], true, "{g}");
    }
    for key in ["success_rate", "collisions", "spl", "recoveries_per_goal", "sim_speedup"] {
        assert!(v["summary"][key].as_f64().is_some(), "{key}");
    }
    assert!(image::open(&png).is_ok());
    let lines = std::fs::read_to_string(&log).unwrap();
    let first: serde_json::Value = serde_json::from_str(lines.lines().next().unwrap()).unwrap();
    for key in ["t", "pose", "estimate", "odom", "cmd", "state", "status"] {
        assert!(!first[key].is_null(), "{key}");
    }
    assert!(lines.lines().count() > 100);
    let out = ferrobase(&["sim", "--world", "maps/nothere.world.yaml", "--goals", "1"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("nothere"));
}

/// A Gmapping-style map: unknown everywhere but two explored rooms and the corridor joining them
/// along the bottom; the space between the rooms was never seen.
fn explored_rooms_map() -> ferrobase::map::OccupancyGrid {
    let (w, h) = (240u32, 160u32);
    let mut data = vec![-1i8; (w * h) as usize];
    let mut fill = |x0: u32, y0: u32, x1: u32, y1: u32, v: i8| {
        for y in y0..y1 {
            for x in x0..x1 {
                data[(y * w + x) as usize] = v;
            }
        }
    };
    fill(8, 3, 232, 152, 100); // the walls the robot saw
    fill(10, 5, 230, 15, 0); // the corridor
    fill(10, 20, 80, 150, 0); // the left room, open towards the unexplored middle
    fill(160, 20, 230, 150, 0); // the right room
    fill(10, 15, 20, 20, 0); // doors from the corridor into the rooms
    fill(220, 15, 230, 20, 0);
    fill(80, 20, 160, 150, -1); // never seen
    fill(40, 60, 44, 64, 100); // furniture
    fill(190, 100, 196, 104, 100);
    ferrobase::map::OccupancyGrid {
        info: ferrobase::map::MapInfo {
            width: w,
            height: h,
            resolution: 0.05,
            origin: ferrobase::geometry::Pose2::new(0.0, 0.0, 0.0),
        },
        data,
    }
}

#[test]
fn regression_costmap_level_track_unknown_space_reaches_the_static_layer() {
    // The plugin-style global costmap of a new user's robot: `track_unknown_space: false` at the
    // costmap level is copied into the static layer (whose own default is true), so unknown cells
    // are free space, as in costmap_2d's master costmap.
    use ferrobase::costmap::cost::{FREE_SPACE, LETHAL_OBSTACLE};
    use ferrobase::costmap::{Costmap, GridGeometry, WavefrontInflation};
    let d = tempfile::tempdir().unwrap();
    let grid = explored_rooms_map();
    let (_, yaml) =
        ferrobase::map::save_map(&grid, &d.path().join("rooms"), ferrobase::map::SaveThresholds::default()).unwrap();
    let params = d.path().join("global_costmap.yaml");
    std::fs::write(
        &params,
        "global_frame: map\nrobot_base_frame: base_link\ntrack_unknown_space: false\nrobot_radius: 0.2\nplugins:\n  - {name: static_layer, type: \"costmap_2d::StaticLayer\"}\n  - {name: inflation_layer, type: \"costmap_2d::InflationLayer\"}\nstatic_layer: {trinary_costmap: true}\ninflation_layer: {inflation_radius: 0.55, cost_scaling_factor: 10.0}\n",
    )
    .unwrap();
    let dump = d.path().join("cost.u8");
    let (map_arg, params_arg) = (yaml.to_str().unwrap(), params.to_str().unwrap());
    let v = json(&ferrobase(&[
        "costmap",
        "--map",
        map_arg,
        "--params",
        params_arg,
        "--dump",
        dump.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(v["unknown"], 0, "{v}");
    let ours = std::fs::read(&dump).unwrap();

    // costmap_2d's master: StaticLayer::interpretValue with track_unknown_space false (unknown →
    // free, 100 → lethal), then its wavefront inflation.
    let loaded = ferrobase::map::load_map(&yaml).unwrap().grid;
    assert!(loaded.data.iter().filter(|&&c| c == -1).count() > 10_000, "the map has unknown areas");
    let geo = GridGeometry { size_x: 240, size_y: 160, resolution: 0.05f32 as f64, origin_x: 0.0, origin_y: 0.0 };
    let mut reference = Costmap::new(geo, FREE_SPACE).unwrap();
    for (c, &o) in reference.data_mut().iter_mut().zip(&loaded.data) {
        *c = if o >= 100 { LETHAL_OBSTACLE } else { FREE_SPACE };
    }
    let inscribed = v["inscribed_radius"].as_f64().unwrap();
    let window = reference.full_window();
    WavefrontInflation::new(geo.resolution, 0.55, inscribed, 10.0, false).inflate(&mut reference, window);
    assert_eq!(ours.len(), reference.data().len());
    let mut differing = 0;
    for (i, (&a, &b)) in ours.iter().zip(reference.data()).enumerate() {
        assert!(a >= b, "cell {i}: ferrobase {a} is below costmap_2d's {b}");
        if a - b > 1 {
            // where the wavefront hands a cell the farther source (see ARCHITECTURE.md)
            assert!(a - b <= 12, "cell {i}: ferrobase {a}, costmap_2d {b}");
            differing += 1;
        }
    }
    assert!(differing <= 10, "{differing} cells differ by more than 1");

    // The plan crosses the unexplored middle as navfn does on costmap_2d's costmap.
    use ferrobase::planning::{CancelToken, GlobalPlanner, PlannerConfig, PotentialPlanner};
    let (start, goal) =
        (ferrobase::geometry::Pose2::new(2.0, 4.0, 0.0), ferrobase::geometry::Pose2::new(10.0, 4.0, 0.0));
    let navfn =
        PotentialPlanner::new(PlannerConfig::navfn()).plan(&reference, start, goal, None, &CancelToken::new()).unwrap();
    let length = |p: &[[f64; 2]]| p.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum::<f64>();
    let navfn_xy: Vec<[f64; 2]> = navfn.poses.iter().map(|p| [p.x, p.y]).collect();
    let v = json(&ferrobase(&[
        "plan",
        "--map",
        map_arg,
        "--params",
        params_arg,
        "--start",
        "2,4",
        "--goal",
        "10,4",
        "--planner",
        "navfn",
        "--json",
    ]));
    assert_eq!(v["success"], true, "{v}");
    let ours_xy: Vec<[f64; 2]> =
        v["poses"].as_array().unwrap().iter().map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()]).collect();
    let (a, b) = (length(&ours_xy), length(&navfn_xy));
    assert!(b < 8.6, "navfn crosses the unexplored middle: {b} m");
    assert!((a - b).abs() < 0.02 * b, "ferrobase {a} m, navfn on costmap_2d's costmap {b} m");
    let farthest = ours_xy
        .iter()
        .map(|p| navfn_xy.iter().map(|q| (p[0] - q[0]).hypot(p[1] - q[1])).fold(f64::MAX, f64::min))
        .fold(0.0, f64::max);
    assert!(farthest < 0.25, "the paths part by {farthest} m");
}

#[test]
fn the_help_lists_every_subcommand_including_the_ros_nodes() {
    let out = ferrobase(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let listed: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    let mut want = vec!["map", "costmap", "plan", "sim", "demo", "fetch", "kinematics", "mack", "camera", "bench"];
    if cfg!(feature = "ros1") {
        want.extend(["move_base", "amcl", "map_server", "slam_gmapping", "people_tracker"]);
    }
    for w in want {
        assert!(listed.contains(&w), "{w} missing from --help: {listed:?}");
    }
    // A node's ROS arguments pass clap untouched, flags included: the node itself reports what is
    // missing (here the master), not clap.
    if cfg!(feature = "ros1") {
        let out = Command::new(env!("CARGO_BIN_EXE_ferrobase"))
            .args(["map", "save", "-f", "/nonexistent/m", "--occ", "65", "__name:=saver"])
            .env_remove("ROS_MASTER_URI")
            .env("RUST_BACKTRACE", "0")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains("ROS_MASTER_URI"), "{err}");
    }
}
