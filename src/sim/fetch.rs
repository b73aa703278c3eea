//! The fetch mission on the embedded simulator: [`SimFetchEnv`] drives [`NavSim`] and takes
//! frames from its RGB-D camera; [`run_episode`] runs one command and scores it as Yuan et al. do
//! (success: the robot ends within 1 m of the target with no collision; SPL after Anderson et
//! al., with the shortest path from the start to the nearest free pose within 1 m of the target).

use super::{NavSim, RunError, World};
use crate::costmap::config::{CostmapConfig, FootprintSpec};
use crate::costmap::{Costmap, LayeredCostmap};
use crate::fetch::approach::{approach_poses, ApproachConfig};
use crate::fetch::{
    default_room_synonyms, run_fetch, Arrival, Feedback, FetchConfig, FetchEnv, FetchError, FetchReport, ObjectMatcher,
    RoomSpec,
};
use crate::geometry::Pose2;
use crate::mack::{normalise_word, Knowledge};
use crate::perception::RgbdCapture;
use crate::planning::{CancelToken, PlannerConfig, PotentialPlanner};

/// The simulator as a fetch robot.
pub struct SimFetchEnv {
    /// The simulator with the navigation stack.
    pub nav: NavSim,
    /// Every true pose driven, for pictures.
    pub driven: Vec<Pose2>,
    /// Frames captured.
    pub captures: usize,
}

impl SimFetchEnv {
    /// Wraps a navigation simulator.
    pub fn new(nav: NavSim) -> Self {
        let start = nav.sim.true_pose();
        Self { nav, driven: vec![start], captures: 0 }
    }
}

impl FetchEnv for SimFetchEnv {
    fn costmap(&self) -> &Costmap {
        self.nav.global.master()
    }

    fn pose(&self) -> Pose2 {
        self.nav.last_frame().pose
    }

    fn time(&self) -> f64 {
        self.nav.sim.time()
    }

    fn navigate(
        &mut self,
        goal: Pose2,
        tolerance: Option<f64>,
        timeout_s: f64,
        _cancel: &CancelToken,
    ) -> Result<Arrival, String> {
        let r = self.nav.run_goal(goal, tolerance, timeout_s);
        self.driven.extend(self.nav.driven.iter().skip(1).copied());
        Ok(Arrival { reached: r.success, reason: r.reason, driven_m: r.path_length_m })
    }

    fn capture(&mut self) -> Result<RgbdCapture, String> {
        let f = self.nav.sim.capture_rgbd().map_err(|e| e.to_string())?;
        self.captures += 1;
        // What the robot believes, not the truth.
        Ok(RgbdCapture { robot_pose: self.nav.last_frame().pose, ..f })
    }

    fn stop(&mut self) {
        self.nav.stop();
    }
}

/// The rooms of a world, with the usual Chinese names as synonyms.
pub fn world_rooms(world: &World) -> Vec<RoomSpec> {
    world
        .rooms
        .iter()
        .map(|r| RoomSpec {
            name: r.name.clone(),
            synonyms: default_room_synonyms(&r.name),
            polygon: r.polygon.iter().map(|p| (p[0], p[1])).collect(),
        })
        .collect()
}

/// One scored fetch on the simulator.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Episode {
    /// The mission's report.
    pub report: FetchReport,
    /// Success as the paper defines it: the mission ended at the object, the robot's true pose is
    /// within `success_radius` of a true instance of the object (in the named room, if any), and
    /// nothing was hit on the way.
    pub success: bool,
    /// Why not, when not.
    pub failure: Option<String>,
    /// The true position of the instance the robot ended nearest to.
    pub true_target_xy: Option<[f64; 2]>,
    /// The robot's true final pose.
    pub final_pose: [f64; 3],
    /// Distance from the final true position to that instance, metres.
    pub final_distance_m: Option<f64>,
    /// Collisions during the mission (any contact, people included: the paper's "no collision").
    pub collisions: usize,
    /// Of those, with walls, furniture and obstacles.
    pub static_collisions: usize,
    /// Shortest path on the static map from the start into the success disc of a true instance
    /// (to the nearest free pose on its edge), metres (0 when none is reachable).
    pub optimal_length_m: f64,
    /// Success weighted by path length.
    pub spl: f64,
    /// Frames captured.
    pub captures: usize,
    /// Wall-clock seconds the episode took to compute.
    pub wall_s: f64,
    /// The true poses driven [[x, y], ...] (subsampled to ~every 5 cm).
    #[serde(skip)]
    pub driven: Vec<Pose2>,
}

/// Why an episode could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EpisodeError {
    /// The simulator or the stack could not be built.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The mission's settings.
    #[error(transparent)]
    Fetch(#[from] FetchError),
}

/// Whether a world object's label names the vocabulary entry `object`.
fn names(knowledge: &Knowledge, object: &str, label: &str) -> bool {
    let l = normalise_word(label);
    if l == normalise_word(object) {
        return true;
    }
    knowledge
        .entries
        .iter()
        .find(|e| e.name == object)
        .is_some_and(|e| e.synonyms.iter().any(|s| normalise_word(s) == l))
}

/// Shortest static-map path from the robot to any free pose on a ring of `radius` around `target`.
fn optimal_to(nav: &NavSim, target: (f64, f64), radius: f64) -> Option<f64> {
    let mut statics = LayeredCostmap::from_config(&CostmapConfig {
        footprint: FootprintSpec::Radius(nav.global.footprint().inscribed_radius()),
        footprint_padding: 0.0,
        ..Default::default()
    })
    .ok()?;
    statics.set_map(&nav.stack_map).ok()?;
    statics.update_map(nav.sim.true_pose(), 0.0).ok()?;
    let mut planner = PotentialPlanner::new(PlannerConfig::global_planner());
    let cfg = ApproachConfig { radius, widen_step: 0.0, max_radius: radius, ..Default::default() };
    approach_poses(statics.master(), &mut planner, nav.sim.true_pose(), target, &cfg).ok().map(|a| a.path_length)
}

/// Runs `text` on a fresh simulator of `world` (seeded) and scores it.
#[allow(clippy::too_many_arguments)] // the episode's inputs, one each
pub fn run_episode(
    world: World,
    seed: u64,
    text: &str,
    knowledge: &Knowledge,
    matcher: &dyn ObjectMatcher,
    cfg: &FetchConfig,
    success_radius: f64,
    feedback: &mut dyn FnMut(&Feedback),
) -> Result<Episode, EpisodeError> {
    let wall = std::time::Instant::now();
    let rooms = world_rooms(&world);
    let nav = NavSim::new(world, seed, &crate::params::Value::Null)?;
    let mut env = SimFetchEnv::new(nav);
    let (c0, s0) = (env.nav.sim.collisions(), env.nav.sim.static_collisions());
    let mut planner = PotentialPlanner::new(PlannerConfig::global_planner());
    let cancel = CancelToken::new();

    // The shortest path to the success region, from the start (needs the object, so parse first
    // with the same vocabulary the mission uses; an unparsable command has no optimum).
    let vocab = crate::fetch::command::vocabulary_of(knowledge);
    let room_words: Vec<(String, Vec<String>)> = rooms.iter().map(|r| (r.name.clone(), r.synonyms.clone())).collect();
    let instances: Vec<[f64; 2]> = match crate::fetch::command::parse_command(text, &vocab, &room_words) {
        Ok(cmd) => {
            let region = cmd.room.as_ref().and_then(|r| rooms.iter().find(|s| &s.name == r));
            env.nav
                .sim
                .world
                .objects
                .iter()
                .filter(|o| names(knowledge, &cmd.object, &o.label))
                .filter(|o| {
                    region.map_or(true, |r| crate::geometry::point_in_polygon(&r.polygon, o.position[0], o.position[1]))
                })
                .map(|o| o.position)
                .collect()
        }
        Err(_) => Vec::new(),
    };
    let optimal = instances
        .iter()
        // The shortest path into the success disc: to its edge (12 poses on it), or where the
        // edge is all blocked, to the mission's own approach ring.
        .filter_map(|p| {
            optimal_to(&env.nav, (p[0], p[1]), success_radius)
                .or_else(|| optimal_to(&env.nav, (p[0], p[1]), cfg.approach.radius.min(success_radius)))
        })
        .fold(f64::INFINITY, f64::min);
    let optimal = if optimal.is_finite() { optimal } else { 0.0 };

    let report = run_fetch(text, &mut env, knowledge, matcher, &mut planner, &rooms, cfg, &cancel, feedback)?;
    let fin = env.nav.sim.true_pose();
    let collisions = env.nav.sim.collisions() - c0;
    let static_collisions = env.nav.sim.static_collisions() - s0;
    let nearest = instances.iter().map(|p| (*p, (p[0] - fin.x).hypot(p[1] - fin.y))).min_by(|a, b| a.1.total_cmp(&b.1));
    let failure = if !report.success {
        Some(report.reason.clone())
    } else if collisions > 0 {
        Some(format!(
            "{collisions} collisions ({static_collisions} with walls or furniture, {} with people)",
            collisions - static_collisions
        ))
    } else {
        match nearest {
            None => Some(format!(
                "no '{}' in the world{}",
                report.object,
                report.room.as_ref().map(|r| format!(" in the {r}")).unwrap_or_default()
            )),
            Some((_, d)) if d > success_radius => {
                Some(format!("ended {d:.2} m from the nearest true '{}' (> {success_radius} m)", report.object))
            }
            Some(_) => None,
        }
    };
    let success = failure.is_none();
    let driven = report.path_length_m;
    let spl = if success && optimal > 0.0 { optimal / driven.max(optimal) } else { 0.0 };
    let mut path = Vec::new();
    for p in &env.driven {
        if path.last().map_or(true, |q: &Pose2| (q.x - p.x).hypot(q.y - p.y) >= 0.05) {
            path.push(*p);
        }
    }
    Ok(Episode {
        report,
        success,
        failure,
        true_target_xy: nearest.map(|(p, _)| p),
        final_pose: [fin.x, fin.y, fin.yaw],
        final_distance_m: nearest.map(|(_, d)| d),
        collisions,
        static_collisions,
        optimal_length_m: optimal,
        spl,
        captures: env.captures,
        wall_s: wall.elapsed().as_secs_f64(),
        driven: path,
    })
}

fn put(img: &mut [u8], c: &Costmap, x: f64, y: f64, rgb: [u8; 3]) {
    if let Some((mx, my)) = c.world_to_map(x, y) {
        let (w, h) = (c.size_x() as usize, c.size_y() as usize);
        let i = ((h - 1 - my as usize) * w + mx as usize) * 3;
        img[i..i + 3].copy_from_slice(&rgb);
    }
}

fn dot(img: &mut [u8], c: &Costmap, x: f64, y: f64, r: f64, rgb: [u8; 3]) {
    let res = c.resolution();
    let n = (r / res).ceil() as i64;
    for dy in -n..=n {
        for dx in -n..=n {
            let (px, py) = (x + dx as f64 * res, y + dy as f64 * res);
            if (px - x).hypot(py - y) <= r {
                put(img, c, px, py, rgb);
            }
        }
    }
}

fn cross(img: &mut [u8], c: &Costmap, x: f64, y: f64, r: f64, rgb: [u8; 3]) {
    let res = c.resolution();
    let n = (r / res).ceil() as i64;
    for d in -n..=n {
        let t = d as f64 * res;
        put(img, c, x + t, y + t, rgb);
        put(img, c, x + t, y - t, rgb);
    }
}

/// RGB bytes (the costmap's size, top row = its last row) of an episode: the costmap in rviz's
/// colours, key-points before optimisation (grey) and after (blue), the driven path (red), the
/// approach ring's candidates (green valid, orange not), the chosen approach pose (yellow), the
/// projected target (magenta cross) and the true instance (cyan).
pub fn render_episode(c: &Costmap, ep: &Episode) -> Vec<u8> {
    let mut img = crate::costmap::render_rgb(c);
    for k in &ep.report.keypoints_before {
        dot(&mut img, c, k[0], k[1], 0.12, [150, 150, 150]);
    }
    for k in &ep.report.keypoints {
        dot(&mut img, c, k[0], k[1], 0.2, [40, 90, 255]);
    }
    for p in &ep.driven {
        put(&mut img, c, p.x, p.y, [230, 40, 40]);
    }
    for a in &ep.report.approach_candidates {
        let rgb = if a[3] > 0.5 { [0, 200, 0] } else { [255, 140, 0] };
        dot(&mut img, c, a[0], a[1], 0.06, rgb);
    }
    if let Some(a) = ep.report.approach_pose {
        dot(&mut img, c, a[0], a[1], 0.15, [255, 220, 0]);
    }
    if let Some(t) = ep.true_target_xy {
        dot(&mut img, c, t[0], t[1], 0.1, [0, 220, 220]);
    }
    if let Some(t) = ep.report.target_map_xy {
        cross(&mut img, c, t[0], t[1], 0.25, [230, 0, 230]);
    }
    img
}

/// One word's in-simulation calibration.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SimCalibration {
    /// The word.
    pub word: String,
    /// Frames that show an instance of it.
    pub frames: usize,
    /// Mean S_max over those frames (the new A@S_max).
    pub a_s_max: f32,
    /// The new δ = A@S_max − margin.
    pub delta: f32,
    /// The largest S_max of the word over the frames that do not show it (for the report).
    pub max_absent: f32,
}

/// Why a calibration could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrationError {
    /// The simulator.
    #[error(transparent)]
    Sim(#[from] super::SimError),
    /// Matching.
    #[error(transparent)]
    Mack(#[from] crate::mack::MackError),
    /// No object of the world is a word of the knowledge.
    #[error("{0}: no object of the calibration world is in the knowledge's vocabulary")]
    NoWords(String),
}

/// Viewing poses of an object standing at `p`: distances 1.0, 1.5 and 2.0 m, from straight in
/// front (`side`) and ±30° off, the object centred or 12° left or right of the centre.
fn viewing_poses(p: [f64; 2], side: f64) -> Vec<Pose2> {
    let mut out = Vec::new();
    for (i, d) in [1.0, 1.5, 2.0].into_iter().enumerate() {
        for (j, off) in [-30f64, 0.0, 30.0].into_iter().enumerate() {
            let a = side + off.to_radians();
            let (x, y) = (p[0] + d * a.cos(), p[1] + d * a.sin());
            let facing = (p[1] - y).atan2(p[0] - x);
            let turn = [-12f64, 0.0, 12.0][(i + j) % 3];
            out.push(Pose2::new(x, y, crate::geometry::normalize_angle(facing + turn.to_radians())));
        }
    }
    out
}

/// Sets A@S_max and δ of every word that has an instance in `world` from frames of the simulated
/// RGB-D camera (the paper's rule, δ = A@S_max − `margin`, on images as the robot sees them).
/// Objects are viewed from the side facing the nearest free space (`-y` for the shipped scene),
/// at 1.0–2.0 m; poses whose robot disc is not free are skipped. Words without an instance keep
/// their values. `matcher` must be built on `k` (the prototypes are read, not changed).
pub fn calibrate_in_sim(
    world: World,
    k: &mut Knowledge,
    matcher: &dyn ObjectMatcher,
    margin: f32,
) -> Result<Vec<SimCalibration>, CalibrationError> {
    calibrate_in_sim_with(world, k, margin, &mut |f, words, _| {
        let names: Vec<&str> = words.iter().map(String::as_str).collect();
        Ok(matcher.match_words_capture(&names, f)?.into_iter().map(|m| m.s_max).collect())
    })
}

/// What [`calibrate_in_sim_with`] asks of a matcher: each word's S_max on a frame, given the
/// photos of the word's instances the frame shows (a scorer may leave them out of the word's
/// prototype, so the thresholds hold for instances the knowledge never saw).
pub type CalibrationScorer<'a> =
    dyn FnMut(&RgbdCapture, &[String], &[Vec<String>]) -> Result<Vec<f32>, crate::mack::MackError> + 'a;

/// [`calibrate_in_sim`] with the S_max of each frame from `scorer`.
pub fn calibrate_in_sim_with(
    world: World,
    k: &mut Knowledge,
    margin: f32,
    scorer: &mut CalibrationScorer<'_>,
) -> Result<Vec<SimCalibration>, CalibrationError> {
    let path = world.path.display().to_string();
    let mut sim = super::Simulator::new(world, 1)?;
    let stack = super::run::furnished_map(&sim.map.grid, &sim.world);
    let free = |x: f64, y: f64| {
        let info = &stack.info;
        let res = f64::from(info.resolution);
        let r = 0.25;
        let n = (r / res).ceil() as i64;
        (-n..=n).all(|dy| {
            (-n..=n).all(|dx| {
                let (px, py) = (x + dx as f64 * res, y + dy as f64 * res);
                let (mx, my) = (((px - info.origin.x) / res).floor(), ((py - info.origin.y) / res).floor());
                mx >= 0.0
                    && my >= 0.0
                    && (mx as u32) < info.width
                    && (my as u32) < info.height
                    && stack.data[my as usize * info.width as usize + mx as usize] == 0
            })
        })
    };
    let objects: Vec<_> = sim.world.objects.clone();
    let words: Vec<String> = {
        let mut w: Vec<String> =
            objects.iter().filter_map(|o| k.lookup(&o.label).ok().map(|e| e.name.clone())).collect();
        w.sort();
        w.dedup();
        w
    };
    if words.is_empty() {
        return Err(CalibrationError::NoWords(path));
    }
    let mut present: std::collections::BTreeMap<String, Vec<f32>> = Default::default();
    let mut absent: std::collections::BTreeMap<String, f32> = Default::default();
    for o in &objects {
        for pose in viewing_poses(o.position, -std::f64::consts::FRAC_PI_2) {
            if !free(pose.x, pose.y) {
                continue;
            }
            sim.teleport(pose);
            let f = sim.capture_rgbd()?;
            // Which words this frame shows: every object inside the colour camera's field of view
            // (and within 2.5 m), not only the one aimed at.
            let shown: Vec<(String, String)> = objects
                .iter()
                .filter(|q| {
                    let (dx, dy) = (q.position[0] - pose.x, q.position[1] - pose.y);
                    let b = crate::geometry::normalize_angle(dy.atan2(dx) - pose.yaw);
                    b.abs() < 0.5 * sim.world.camera.hfov_deg.to_radians() - 0.05 && dx.hypot(dy) <= 2.5
                })
                .filter_map(|q| k.lookup(&q.label).ok().map(|e| (e.name.clone(), q.photo.clone())))
                .collect();
            let photos: Vec<Vec<String>> = words
                .iter()
                .map(|w| shown.iter().filter(|(sw, _)| sw == w).map(|(_, p)| p.clone()).collect())
                .collect();
            for ((w, s_max), ph) in words.iter().zip(scorer(&f, &words, &photos)?).zip(&photos) {
                if !ph.is_empty() {
                    present.entry(w.clone()).or_default().push(s_max);
                } else {
                    let a = absent.entry(w.clone()).or_insert(0.0);
                    *a = a.max(s_max);
                }
            }
        }
    }
    let mut out = Vec::new();
    for w in words {
        let Some(s) = present.get(&w).filter(|s| !s.is_empty()) else { continue };
        let a = s.iter().sum::<f32>() / s.len() as f32;
        if let Some(e) = k.entries.iter_mut().find(|e| e.name == w) {
            e.a_s_max = a;
            e.delta = a - margin;
            e.calibration_images = s.len();
        }
        out.push(SimCalibration {
            word: w.clone(),
            frames: s.len(),
            a_s_max: a,
            delta: a - margin,
            max_absent: absent.get(&w).copied().unwrap_or(0.0),
        });
    }
    Ok(out)
}
