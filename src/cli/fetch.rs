//! `ferrobase fetch` and `ferrobase bench fetch`: the object-fetch mission on the embedded simulator.

use anyhow::{bail, Context, Result};
use clap::Args;
use ferrobase::fetch::keypoints::KeypointConfig;
use ferrobase::fetch::{Feedback, FetchConfig, ObjectMatcher, VisitOrder};
use ferrobase::mack::Knowledge;
use ferrobase::mack::{CnnEncoder, MatchConfig, Matcher, RgbdMatcher};
use ferrobase::perception::ProposalConfig;
use ferrobase::sim::fetch::{render_episode, run_episode, Episode};
use ferrobase::sim::World;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `ferrobase fetch`.
#[derive(Args, Debug, Clone)]
pub struct FetchArgs {
    /// The command, English or Chinese ("find a cup in the kitchen", "去会议室找杯子").
    pub command: String,
    /// World file.
    #[arg(long, default_value = "maps/office.world.yaml")]
    pub world: PathBuf,
    /// Key-point density range, metres per point ("3.5-4.5").
    #[arg(long, default_value = "3.5-4.5")]
    pub density: String,
    /// Skip key-point optimisation (random navigable waypoints only).
    #[arg(long)]
    pub no_optimize: bool,
    /// Seed (key-points and simulator noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Visit order: euclidean (the paper) or path.
    #[arg(long, default_value = "euclidean")]
    pub order: String,
    /// Headings looked at per key-point (evenly spaced from the key-point's heading).
    #[arg(long, default_value_t = 6)]
    pub looks: usize,
    /// Knowledge file (default: the fetch knowledge in the vision cache, built when absent).
    #[arg(long)]
    pub knowledge: Option<PathBuf>,
    /// Region proposals: `rgbd` (objects standing on supports in the depth image plus coarse
    /// windows, each box embedded at the network's input size) or `windows` (sliding windows
    /// RoI-pooled from one backbone pass per view).
    #[arg(long, value_enum, default_value_t = Proposer::Rgbd)]
    pub proposer: Proposer,
    /// Mission time limit, simulated seconds.
    #[arg(long, default_value_t = 900.0)]
    pub time_limit: f64,
    /// Start pose x,y,yaw (metres, radians) instead of the world's; `bench fetch` prints each
    /// episode's, so an episode can be re-run alone.
    #[arg(long)]
    pub start: Option<String>,
    /// Picture of the map, key-points, path, target and approach ring.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Parses "a-b" (metres per point).
pub fn parse_density(s: &str) -> Result<(f64, f64)> {
    let (a, b) = s.split_once('-').with_context(|| format!("density '{s}': expected MIN-MAX, e.g. 3.5-4.5"))?;
    let (a, b): (f64, f64) = (
        a.trim().parse().with_context(|| format!("density '{s}': '{a}' is not a number"))?,
        b.trim().parse().with_context(|| format!("density '{s}': '{b}' is not a number"))?,
    );
    if !(a.is_finite() && b.is_finite() && a > 0.0 && b >= a) {
        bail!("density '{s}': need 0 < MIN <= MAX");
    }
    Ok((a, b))
}

/// Evenly spaced look headings relative to the key-point's heading, alternating left/right.
pub fn look_headings(n: usize) -> Vec<f64> {
    let n = n.max(1);
    let step = std::f64::consts::TAU / n as f64;
    let mut out = vec![0.0];
    let mut k = 1;
    while out.len() < n {
        out.push(step * k as f64);
        if out.len() < n {
            out.push(-step * k as f64);
        }
        k += 1;
    }
    out.into_iter().map(ferrobase::geometry::normalize_angle).collect()
}

/// The mission settings of the command line.
pub fn fetch_config(
    density: (f64, f64),
    optimize: bool,
    seed: u64,
    order: VisitOrder,
    looks: usize,
    time_limit: f64,
) -> FetchConfig {
    FetchConfig {
        keypoints: KeypointConfig {
            density_min: density.0,
            density_max: density.1,
            optimize,
            seed,
            ..Default::default()
        },
        order,
        look_headings: look_headings(looks),
        time_limit_s: time_limit,
        ..Default::default()
    }
}

/// The CNN encoder from the vision cache.
pub fn encoder() -> Result<CnnEncoder> {
    CnnEncoder::load(&ferrobase::vision::default_weights(), CnnEncoder::DEFAULT_LONG_SIDE)
        .context("loading the EfficientNet-Lite0 weights (run scripts/setup.sh)")
}

/// The knowledge at `path`, or the default fetch knowledge (built when absent or stale).
pub fn knowledge<E: ferrobase::mack::RegionEncoder>(enc: &E, path: &Option<PathBuf>) -> Result<Knowledge> {
    match path {
        Some(p) => Ok(Knowledge::load(p)?),
        None => super::mack::fetch_knowledge(enc),
    }
}

/// The region pipeline a fetch matches with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Proposer {
    /// RGB-D object proposals and coarse windows, each box embedded at the network's input size.
    Rgbd,
    /// Sliding windows RoI-pooled from one backbone pass per view (crop-then-match for small words).
    Windows,
}

impl Proposer {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Proposer::Rgbd => "rgbd",
            Proposer::Windows => "windows",
        }
    }
}

/// Runs `f` with the knowledge and the matcher of a pipeline (the knowledge at `path`, or the
/// pipeline's default fetch knowledge).
pub fn with_matcher<R>(
    proposer: Proposer,
    path: &Option<PathBuf>,
    f: impl FnOnce(&Knowledge, &dyn ObjectMatcher) -> Result<R>,
) -> Result<R> {
    match proposer {
        Proposer::Windows => {
            let enc = encoder()?;
            let k = knowledge(&enc, path)?;
            let windows = super::mack::image_proposer(&enc);
            let m = Matcher::new(&enc, &windows, &k, MatchConfig::default())?;
            f(&k, &m)
        }
        Proposer::Rgbd => {
            let enc = super::mack::crop_encoder()?;
            let k = knowledge(&enc, path)?;
            let windows = super::mack::image_proposer(&enc);
            let m = RgbdMatcher {
                matcher: Matcher::new(&enc, &windows, &k, MatchConfig::default())?,
                proposals: ProposalConfig::default(),
            };
            f(&k, &m)
        }
    }
}

fn print_feedback(quiet: bool) -> impl FnMut(&Feedback) {
    move |f: &Feedback| {
        if !quiet {
            eprintln!("[{}] {}", f.stage.name(), f.text);
        }
    }
}

/// `ferrobase fetch`.
pub fn fetch(a: &FetchArgs) -> Result<()> {
    let density = parse_density(&a.density)?;
    let order: VisitOrder = a.order.parse().map_err(anyhow::Error::msg)?;
    let cfg = fetch_config(density, !a.no_optimize, a.seed, order, a.looks, a.time_limit);
    let mut world = World::load(&a.world)?;
    if let Some(s) = &a.start {
        let v: Vec<f64> = s
            .split(',')
            .map(|t| t.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| anyhow::anyhow!("--start {s}: {e} (expected x,y,yaw)"))?;
        match v[..] {
            [x, y, yaw] if v.iter().all(|t| t.is_finite()) => world.start = [x, y, yaw],
            _ => bail!("--start {s}: expected three finite numbers x,y,yaw"),
        }
    }
    let mut fb = print_feedback(false);
    let ep = with_matcher(a.proposer, &a.knowledge, |k, matcher| {
        Ok(run_episode(world, a.seed, &a.command, k, matcher, &cfg, 1.0, &mut fb)?)
    })?;
    if let Some(png) = &a.png {
        write_png(&a.world, a.seed, &ep, png)?;
    }
    let r = &ep.report;
    let human = format!(
        "{}: {}{}\nkey-points {} (before optimisation {}), visited {}, looks {}\ntarget {} (true {}), approach pose {}\npath {:.2} m (shortest {:.2} m, SPL {:.3}), {:.1} s simulated, {} collisions, {:.1} s wall",
        if ep.success { "success" } else { "failure" },
        r.reason,
        ep.failure.as_ref().filter(|_| r.success).map(|f| format!(" — but {f}")).unwrap_or_default(),
        r.keypoints.len(),
        r.keypoints_before.len(),
        r.visited.len(),
        r.matches.len(),
        xy(r.target_map_xy),
        xy(ep.true_target_xy),
        r.approach_pose.map(|p| format!("({:.2}, {:.2}, {:.0}°)", p[0], p[1], p[2].to_degrees())).unwrap_or_else(|| "none".into()),
        r.path_length_m,
        ep.optimal_length_m,
        ep.spl,
        r.time_s,
        ep.collisions,
        ep.wall_s,
    );
    let matches: Vec<_> = r
        .matches
        .iter()
        .map(|m| json!({"keypoint": m.keypoint, "pose": m.pose, "s_max": m.s_max, "delta": m.delta, "matched": m.matched, "box": m.bbox}))
        .collect();
    let v = json!({
        "success": ep.success,
        "reason": ep.failure.clone().unwrap_or_else(|| r.reason.clone()),
        "mission_reason": r.reason,
        "object": r.object,
        "room": r.room,
        "keypoints": r.keypoints,
        "keypoints_before": r.keypoints_before,
        "visited": r.visited,
        "matches": matches,
        "target_map_xy": r.target_map_xy,
        "true_target_xy": ep.true_target_xy,
        "approach_pose": r.approach_pose,
        "path_length_m": r.path_length_m,
        "optimal_length_m": ep.optimal_length_m,
        "spl": ep.spl,
        "final_pose": ep.final_pose,
        "final_distance_m": ep.final_distance_m,
        "collisions": ep.collisions,
        "time_s": r.time_s,
        "wall_s": ep.wall_s,
        "log": r.log,
    });
    if a.json {
        println!("{v}");
    } else {
        println!("{human}");
    }
    Ok(())
}

fn xy(p: Option<[f64; 2]>) -> String {
    p.map(|p| format!("({:.2}, {:.2})", p[0], p[1])).unwrap_or_else(|| "none".into())
}

/// Writes the episode's picture on the world's static costmap.
pub fn write_png(world_path: &Path, seed: u64, ep: &Episode, png: &Path) -> Result<()> {
    let world = World::load(world_path)?;
    let nav = ferrobase::sim::NavSim::new(world, seed, &ferrobase::params::Value::Null)?;
    let c = nav.global.master();
    let rgb = render_episode(c, ep);
    image::save_buffer(png, &rgb, c.size_x(), c.size_y(), image::ColorType::Rgb8)
        .with_context(|| format!("writing {}", png.display()))?;
    Ok(())
}

/// Arguments of `ferrobase bench fetch`.
#[derive(Args, Debug, Clone)]
pub struct BenchFetchArgs {
    /// Episodes per setting (the paper: 30).
    #[arg(long, default_value_t = 30)]
    pub episodes: usize,
    /// Density ranges, metres per point, comma separated.
    #[arg(long, default_value = "8-10,6-8,4.5-6,3.5-4.5,2.5-3.5")]
    pub densities: String,
    /// World files, comma separated.
    #[arg(long, default_value = "maps/office.world.yaml")]
    pub worlds: String,
    /// Only with optimisation (skip the unoptimised rows).
    #[arg(long)]
    pub optimized_only: bool,
    /// Headings looked at per key-point.
    #[arg(long, default_value_t = 6)]
    pub looks: usize,
    /// First seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Knowledge file (default: the fetch knowledge of the pipeline).
    #[arg(long)]
    pub knowledge: Option<PathBuf>,
    /// Also this many commands without a room ("find a cup") per setting with optimisation.
    #[arg(long, default_value_t = 6)]
    pub no_room: usize,
    /// Also this many absent-object episodes per setting with optimisation (an object asked for
    /// in a room that has none; right when the mission ends "not found").
    #[arg(long, default_value_t = 6)]
    pub absent: usize,
    /// Region pipelines, comma separated (`rgbd`, `windows`): each runs the same episodes.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "rgbd")]
    pub proposer: Vec<Proposer>,
    /// JSON rows on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Aggregates of a set of episodes (the paper's definitions: APL over successful episodes only).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Score {
    /// Episodes.
    pub n: usize,
    /// Success rate.
    pub sr: f64,
    /// Mean path length of successful episodes, metres.
    pub apl: f64,
    /// Mean SPL.
    pub spl: f64,
    /// Mean simulated mission time, seconds.
    pub time_s: f64,
}

/// Scores episodes.
pub fn score(eps: &[&Episode]) -> Score {
    let n = eps.len();
    if n == 0 {
        return Score::default();
    }
    let ok: Vec<_> = eps.iter().filter(|e| e.success).collect();
    Score {
        n,
        sr: ok.len() as f64 / n as f64,
        apl: if ok.is_empty() { 0.0 } else { ok.iter().map(|e| e.report.path_length_m).sum::<f64>() / ok.len() as f64 },
        spl: eps.iter().map(|e| e.spl).sum::<f64>() / n as f64,
        time_s: eps.iter().map(|e| e.report.time_s).sum::<f64>() / n as f64,
    }
}

/// A random free start pose for episode `i` (deterministic), away from every object.
fn start_pose(world: &World, seed: u64) -> Result<[f64; 3]> {
    use rand::{Rng, SeedableRng};
    let nav = ferrobase::sim::NavSim::new(world.clone(), seed, &ferrobase::params::Value::Null)?;
    let c = nav.global.master();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_f37c);
    for _ in 0..10_000 {
        let (mx, my) = (rng.gen_range(0..c.size_x()), rng.gen_range(0..c.size_y()));
        if c.cost(mx, my) != Some(0) {
            continue;
        }
        let (x, y) = c.map_to_world(mx, my);
        let in_room = world.rooms.is_empty()
            || world.rooms.iter().any(|r| {
                let poly: Vec<(f64, f64)> = r.polygon.iter().map(|p| (p[0], p[1])).collect();
                ferrobase::geometry::point_in_polygon(&poly, x, y)
            });
        if in_room && world.objects.iter().all(|o| (o.position[0] - x).hypot(o.position[1] - y) > 2.0) {
            let start = [x, y, rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI)];
            // Free in the costmap is not always free in the world (furniture the map lacks).
            let mut w = world.clone();
            w.start = start;
            if ferrobase::sim::Simulator::new(w, seed).is_ok() {
                return Ok(start);
            }
        }
    }
    bail!("no free start pose found in {}", world.path.display())
}

/// An absent-object episode ended right: the mission said the object is not there.
fn absent_right(ep: &Episode) -> bool {
    !ep.report.success && ep.report.reason.contains("not found")
}

/// The cause of a failed episode, in a few words (`None`: success).
pub fn failure_cause(ep: &Episode) -> Option<&'static str> {
    let f = ep.failure.as_deref()?;
    Some(if f.contains("collisions") {
        "collision"
    } else if f.starts_with("ended ") {
        "wrong object or place"
    } else if f.starts_with("time limit") {
        "time limit"
    } else if f.contains("not found") {
        "not found"
    } else if f.starts_with("no '") {
        "not in the world"
    } else {
        "other"
    })
}

/// `ferrobase bench fetch`: SR, APL, SPL and time per region pipeline, density, optimisation
/// setting and kind of command (the paper's Table 5 layout; commands with a room, without, and
/// for an object the room does not have, whose "SR" is the share that ended "not found"), per
/// object (Table 7 layout) and per failure cause.
pub fn bench_fetch(a: &BenchFetchArgs) -> Result<()> {
    let densities: Vec<(String, (f64, f64))> =
        a.densities.split(',').map(|d| parse_density(d).map(|r| (d.trim().to_string(), r))).collect::<Result<_>>()?;
    let mut rows = Vec::new();
    let mut objects = Vec::new();
    let mut causes = Vec::new();
    let mut human = String::from(
        "proposer world            density   opt   command  n    SR      APL (m)  SPL     time (s)  wall/ep (s)\n",
    );
    let mut per_object: std::collections::BTreeMap<(Proposer, String), Vec<Episode>> = Default::default();
    for &proposer in &a.proposer {
        with_matcher(proposer, &a.knowledge, |k, matcher| {
            bench_pipeline(a, proposer, &densities, k, matcher, &mut human, &mut rows, &mut per_object)
        })?;
    }
    human.push_str("\nproposer object           n    SR      SPL\n");
    for ((p, o), eps) in &per_object {
        let s = score(&eps.iter().collect::<Vec<_>>());
        human.push_str(&format!("{:<8} {o:<16} {:<4} {:>5.1}%  {:>6.3}\n", p.name(), s.n, s.sr * 100.0, s.spl));
        objects.push(json!({"proposer": p, "object": o, "episodes": s.n, "sr": s.sr, "spl": s.spl}));
    }
    human.push_str("\nproposer failure cause            episodes\n");
    for &p in &a.proposer {
        let mut by: std::collections::BTreeMap<&str, usize> = Default::default();
        for ((q, _), eps) in &per_object {
            if *q == p {
                for c in eps.iter().filter_map(failure_cause) {
                    *by.entry(c).or_default() += 1;
                }
            }
        }
        for (c, n) in by {
            human.push_str(&format!("{:<8} {c:<24} {n}\n", p.name()));
            causes.push(json!({"proposer": p, "cause": c, "episodes": n}));
        }
    }
    if a.json {
        eprintln!("{human}");
        println!("{}", json!({"settings": rows, "objects": objects, "failures": causes}));
    } else {
        println!("{human}");
    }
    Ok(())
}

/// The episodes of one pipeline: every world, density and optimisation setting.
#[allow(clippy::too_many_arguments)] // the bench's accumulators, one each
fn bench_pipeline(
    a: &BenchFetchArgs,
    proposer: Proposer,
    densities: &[(String, (f64, f64))],
    k: &Knowledge,
    matcher: &dyn ObjectMatcher,
    human: &mut String,
    rows: &mut Vec<serde_json::Value>,
    per_object: &mut std::collections::BTreeMap<(Proposer, String), Vec<Episode>>,
) -> Result<()> {
    for wpath in a.worlds.split(',').map(|s| PathBuf::from(s.trim())) {
        let world = World::load(&wpath)?;
        // Every object of the knowledge's vocabulary, with the room it is in: an episode asks for
        // one of them in its room ("find a cup in the kitchen"), as the paper's commands do.
        let mut targets: Vec<(String, String)> = world
            .objects
            .iter()
            .filter(|o| k.lookup(&o.label).is_ok())
            .filter_map(|o| {
                let room = world.rooms.iter().find(|r| {
                    let poly: Vec<(f64, f64)> = r.polygon.iter().map(|p| (p[0], p[1])).collect();
                    ferrobase::geometry::point_in_polygon(&poly, o.position[0], o.position[1])
                })?;
                Some((o.label.clone(), room.name.clone()))
            })
            .collect();
        targets.sort();
        targets.dedup();
        if targets.is_empty() {
            bail!("{}: no object of the knowledge's vocabulary in a room of the world", wpath.display());
        }
        // Absent-object commands: a word of the world asked for in a room without it.
        let mut absent: Vec<(String, String)> = Vec::new();
        for (label, _) in &targets {
            for r in &world.rooms {
                let poly: Vec<(f64, f64)> = r.polygon.iter().map(|p| (p[0], p[1])).collect();
                let there = world.objects.iter().any(|o| {
                    k.lookup(&o.label).ok().map(|e| &e.name) == k.lookup(label).ok().map(|e| &e.name)
                        && ferrobase::geometry::point_in_polygon(&poly, o.position[0], o.position[1])
                });
                if !there && !absent.iter().any(|a| a.0 == *label && a.1 == r.name) {
                    absent.push((label.clone(), r.name.clone()));
                }
            }
        }
        for (dname, d) in densities {
            for optimize in [true, false] {
                if !optimize && a.optimized_only {
                    continue;
                }
                for kind in ["room", "no-room", "absent"] {
                    let n = match kind {
                        "room" => a.episodes,
                        _ if !optimize => 0,
                        "no-room" => a.no_room,
                        _ => a.absent,
                    };
                    if n == 0 || (kind == "absent" && absent.is_empty()) {
                        continue;
                    }
                    let mut eps = Vec::new();
                    for i in 0..n {
                        let seed = a.seed + i as u64;
                        let (label, room) =
                            if kind == "absent" { &absent[i % absent.len()] } else { &targets[i % targets.len()] };
                        let mut w = world.clone();
                        w.start = start_pose(&world, seed)?;
                        let cfg = fetch_config(*d, optimize, seed, VisitOrder::Euclidean, a.looks, 900.0);
                        let article = if label.starts_with(['a', 'e', 'i', 'o', 'u']) { "an" } else { "a" };
                        let text = if kind == "no-room" {
                            format!("find {article} {label}")
                        } else {
                            format!("find {article} {label} in the {room}")
                        };
                        let mut quiet = print_feedback(true);
                        let start = w.start;
                        let ep = run_episode(w, seed, &text, k, matcher, &cfg, 1.0, &mut quiet)?;
                        let verdict = if kind == "absent" {
                            if absent_right(&ep) {
                                "not found (right)".to_string()
                            } else {
                                format!("wrong: {}", ep.report.reason)
                            }
                        } else if ep.success {
                            "success".to_string()
                        } else {
                            ep.failure.clone().unwrap_or_else(|| "failure".into())
                        };
                        eprintln!(
                            "{} {} {dname} opt={optimize} #{i} '{text}' --seed {seed} --start {},{},{}: {verdict} ({:.1} m, SPL {:.2}, {:.0} s sim, {:.0} s wall)",
                            proposer.name(),
                            wpath.display(),
                            start[0],
                            start[1],
                            start[2],
                            ep.report.path_length_m,
                            ep.spl,
                            ep.report.time_s,
                            ep.wall_s
                        );
                        eps.push(ep);
                    }
                    let mut s = score(&eps.iter().collect::<Vec<_>>());
                    if kind == "absent" {
                        s.sr = eps.iter().filter(|e| absent_right(e)).count() as f64 / eps.len() as f64;
                    }
                    let wall = eps.iter().map(|e| e.wall_s).sum::<f64>() / eps.len().max(1) as f64;
                    human.push_str(&format!(
                        "{:<8} {:<16} {:<9} {:<5} {:<8} {:<4} {:>5.1}%  {:>7.2}  {:>6.3}  {:>7.1}  {:>9.1}\n",
                        proposer.name(),
                        wpath.file_name().and_then(|f| f.to_str()).unwrap_or("?"),
                        dname,
                        if optimize { "yes" } else { "no" },
                        kind,
                        s.n,
                        s.sr * 100.0,
                        s.apl,
                        s.spl,
                        s.time_s,
                        wall
                    ));
                    rows.push(json!({"proposer": proposer, "world": wpath, "density": dname, "optimized": optimize, "command": kind, "episodes": s.n, "sr": s.sr, "apl_m": s.apl, "spl": s.spl, "time_s": s.time_s, "wall_s_per_episode": wall}));
                    if kind != "absent" {
                        for ep in eps {
                            per_object.entry((proposer, ep.report.object.clone())).or_default().push(ep);
                        }
                    }
                }
            }
        }
    }
    Ok(())
}
