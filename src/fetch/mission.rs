//! The fetch mission (Yuan et al. §3): parse the command → screen key-points (in the named room,
//! if any) → travel to the nearest unvisited key-point (with no room named: of the room being
//! searched, until it is done, then the nearest other) → look (MACK, crop-then-match for small
//! objects) at one or more headings → when the target matches, locate it from depth → pick the
//! approach pose on the ring around it → drive there → done; or failed, with the reason.
//!
//! The mission is written against [`FetchEnv`] (navigation, localisation, an RGB-D capture) and
//! [`ObjectMatcher`], so the same code drives the embedded simulator and a ROS robot. Every
//! stage reports [`Feedback`]; the mission is bounded in time and stops the robot (zero velocity,
//! [`FetchEnv::stop`]) when cancelled, timed out or failed.

use super::approach::{approach_poses, ApproachConfig, Candidate};
use super::command::{parse_command, Command};
use super::config::{FetchConfig, FetchConfigError, RoomSpec, VisitOrder};
use super::env::{Arrival, FetchEnv, ObjectMatcher};
use super::keypoints::{screen_keypoints, Keypoints};
use super::locate::{locate_matches, relocate, Located};
use super::report::{Feedback, FetchReport, MatchRecord, Stage};
use crate::costmap::Costmap;
use crate::geometry::{normalize_angle, Pose2};
use crate::mack::Knowledge;
use crate::mack::MatchResult;
use crate::perception::RgbdCapture;
use crate::planning::{CancelToken, GlobalPlanner, PlanError};

/// Why a mission could not start at all.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FetchError {
    /// A setting is unusable.
    #[error("bad fetch config: {0}")]
    BadConfig(#[from] FetchConfigError),
}

fn p3(p: Pose2) -> [f64; 3] {
    [p.x, p.y, p.yaw]
}

struct Run<'a> {
    report: FetchReport,
    feedback: &'a mut dyn FnMut(&Feedback),
    t0: f64,
}

impl Run<'_> {
    fn say(&mut self, stage: Stage, keypoint: Option<usize>, s_max: Option<f32>, text: String) {
        self.report.log.push(format!("[{}] {}", stage.name(), text));
        (self.feedback)(&Feedback { stage, keypoint, s_max, text });
    }
}

/// Runs a fetch of `text` on `env`. `knowledge` gives the vocabulary, `matcher` the matching,
/// `planner` the paths (approach-pose reachability and path-length visit order), `rooms` the
/// named rooms. Never panics on bad input; a mission that cannot go on ends with
/// `success: false` and the reason, the robot stopped.
#[allow(clippy::too_many_arguments)] // the mission's collaborators, one each
pub fn run_fetch(
    text: &str,
    env: &mut dyn FetchEnv,
    knowledge: &Knowledge,
    matcher: &dyn ObjectMatcher,
    planner: &mut dyn GlobalPlanner,
    rooms: &[RoomSpec],
    cfg: &FetchConfig,
    cancel: &CancelToken,
    feedback: &mut dyn FnMut(&Feedback),
) -> Result<FetchReport, FetchError> {
    cfg.validate()?;
    let t0 = env.time();
    let mut run = Run {
        report: FetchReport {
            success: false,
            reason: String::new(),
            object: String::new(),
            room: None,
            keypoints: Vec::new(),
            keypoints_before: Vec::new(),
            visited: Vec::new(),
            matches: Vec::new(),
            target_map_xy: None,
            approach_pose: None,
            approach_candidates: Vec::new(),
            path_length_m: 0.0,
            time_s: 0.0,
            log: Vec::new(),
        },
        feedback,
        t0,
    };
    let outcome = mission(text, env, knowledge, matcher, planner, rooms, cfg, cancel, &mut run);
    env.stop();
    let (success, reason) = match outcome {
        Ok(reason) => (true, reason),
        Err(reason) => (false, reason),
    };
    run.report.success = success;
    run.report.reason = reason.clone();
    run.report.time_s = env.time() - run.t0;
    let stage = if success { Stage::Done } else { Stage::Failed };
    let last = run.report.matches.last().map(|m| m.s_max);
    run.say(stage, None, last, reason);
    Ok(run.report)
}

#[allow(clippy::too_many_arguments)]
fn mission(
    text: &str,
    env: &mut dyn FetchEnv,
    knowledge: &Knowledge,
    matcher: &dyn ObjectMatcher,
    planner: &mut dyn GlobalPlanner,
    rooms: &[RoomSpec],
    cfg: &FetchConfig,
    cancel: &CancelToken,
    run: &mut Run<'_>,
) -> Result<String, String> {
    let Command { object, room, .. } = parse(text, knowledge, rooms, run)?;
    let kps = keypoints(env.costmap(), room.as_deref(), rooms, cfg, run)?;
    let mut m = Mission { env, matcher, planner, cfg, cancel, run, object, projection_failures: 0 };
    let mut unvisited: Vec<usize> = (0..kps.after.len()).collect();
    // With no room named, a room is searched to its end before the next (the nearest) one, as a
    // person would: the room of each key-point (`None`: outside every room).
    let room_of: Vec<Option<usize>> = kps
        .after
        .iter()
        .map(|p| {
            if room.is_some() {
                return None;
            }
            rooms.iter().position(|r| crate::geometry::point_in_polygon(&r.polygon, p.x, p.y))
        })
        .collect();
    let mut current_room: Option<usize> = None;
    while !unvisited.is_empty() {
        m.check()?;
        let here = m.env.pose();
        let same: Vec<usize> =
            unvisited.iter().copied().filter(|&i| current_room.is_some() && room_of[i] == current_room).collect();
        let pool = if same.is_empty() { unvisited.clone() } else { same };
        let pick = next_keypoint(m.env.costmap(), m.planner, here, &kps.after, &pool, cfg.order);
        let k = pool[pick];
        unvisited.retain(|&i| i != k);
        if room_of[k].is_some() {
            current_room = room_of[k];
        }
        if let Some(done) = m.visit(k, kps.after[k])? {
            return Ok(done);
        }
    }
    let mut why = format!("'{}' not found at {} key-points", m.object, kps.after.len());
    if m.projection_failures > 0 {
        why.push_str(&format!(
            " ({} matches could not be located from depth or were another object)",
            m.projection_failures
        ));
    }
    Err(why)
}

/// Stage parse: the object and the room of the command.
fn parse(text: &str, knowledge: &Knowledge, rooms: &[RoomSpec], run: &mut Run<'_>) -> Result<Command, String> {
    let vocab = super::command::vocabulary_of(knowledge);
    let room_words: Vec<(String, Vec<String>)> = rooms.iter().map(|r| (r.name.clone(), r.synonyms.clone())).collect();
    let c = parse_command(text, &vocab, &room_words).map_err(|e| format!("command not understood: {e}"))?;
    run.report.object = c.object.clone();
    run.report.room = c.room.clone();
    let in_room = c.room.as_ref().map(|r| format!(" in the {r}")).unwrap_or_default();
    run.say(Stage::Parse, None, None, format!("'{text}' → {:?} '{}'{in_room}", c.verb, c.object));
    Ok(c)
}

/// Stage key-points: screened on the costmap, inside the named room if any; at least one.
fn keypoints(
    costmap: &Costmap,
    room: Option<&str>,
    rooms: &[RoomSpec],
    cfg: &FetchConfig,
    run: &mut Run<'_>,
) -> Result<Keypoints, String> {
    let region: Option<&[(f64, f64)]> =
        room.and_then(|r| rooms.iter().find(|s| s.name == r)).map(|s| s.polygon.as_slice());
    let kps = screen_keypoints(costmap, region, &cfg.keypoints).map_err(|e| format!("no key-points: {e}"))?;
    run.report.keypoints = kps.after.iter().copied().map(p3).collect();
    run.report.keypoints_before = kps.before.iter().copied().map(p3).collect();
    run.say(
        Stage::Keypoints,
        None,
        None,
        format!(
            "{} key-points ({} before optimisation, {} map features), density {:.1}–{:.1} m/point",
            kps.after.len(),
            kps.before.len(),
            kps.features.len(),
            cfg.keypoints.density_min,
            cfg.keypoints.density_max
        ),
    );
    if kps.after.is_empty() {
        return Err("no key-points to visit".into());
    }
    Ok(kps)
}

/// The stages after the key-points, with what they share: the robot, the matcher, the planner,
/// the settings and the report. `Err` ends the mission (cancelled, out of time); `Ok(None)` from a
/// stage means "look on".
struct Mission<'a, 'r> {
    env: &'a mut dyn FetchEnv,
    matcher: &'a dyn ObjectMatcher,
    planner: &'a mut dyn GlobalPlanner,
    cfg: &'a FetchConfig,
    cancel: &'a CancelToken,
    run: &'a mut Run<'r>,
    object: String,
    /// Matches that could not be located or were another object.
    projection_failures: usize,
}

impl Mission<'_, '_> {
    fn check(&mut self) -> Result<(), String> {
        check(self.env, self.run, self.cfg, self.cancel)
    }

    fn drive(&mut self, goal: Pose2, tolerance: f64) -> Result<Arrival, String> {
        drive(self.env, self.run, goal, self.cfg, self.cancel, Some(tolerance))
    }

    /// Stage travel, then the looks at key-point `k`: turns in place, and at most one closer look
    /// at a near miss. `Some` when the object was reached.
    fn visit(&mut self, k: usize, kp: Pose2) -> Result<Option<String>, String> {
        self.run.report.visited.push(k);
        self.run.say(Stage::Travel, Some(k), None, format!("key-point {k} at ({:.2}, {:.2})", kp.x, kp.y));
        let arrival = self.drive(kp, self.cfg.keypoint_tolerance)?;
        if !arrival.reached {
            self.run.say(Stage::Travel, Some(k), None, format!("key-point {k} not reached ({}), next", arrival.reason));
            return Ok(None);
        }
        let mut views: std::collections::VecDeque<View> =
            self.cfg.look_headings.iter().enumerate().map(|(i, &dh)| View::Turn(i, dh)).collect();
        let mut closer_done = false;
        while let Some(view) = views.pop_front() {
            self.check()?;
            let Some((cap, m)) = self.look(k, kp, view)? else {
                continue;
            };
            if !m.matched {
                if !closer_done {
                    if let Some(p) = self.closer(k, &cap, &m) {
                        closer_done = true;
                        views.push_front(View::Closer(p));
                    }
                }
                continue;
            }
            let Some(est) = self.locate(k, &cap, &m) else {
                continue;
            };
            if let Some(done) = self.approach(k, &m, est)? {
                return Ok(Some(done));
            }
        }
        Ok(None)
    }

    /// Stage match: one view (turned to, or driven to for a closer look), captured and matched
    /// against the object; `None` when the view, the camera or the matcher failed (said why).
    fn look(&mut self, k: usize, kp: Pose2, view: View) -> Result<Option<(RgbdCapture, MatchResult)>, String> {
        let goal = match view {
            View::Turn(0, _) => None,
            View::Turn(_, dh) => {
                let p = self.env.pose();
                Some(Pose2::new(p.x, p.y, normalize_angle(kp.yaw + dh)))
            }
            View::Closer(p) => Some(p),
        };
        if let Some(goal) = goal {
            let a = self.drive(goal, self.cfg.keypoint_tolerance)?;
            if !a.reached {
                self.run.say(
                    Stage::Match,
                    Some(k),
                    None,
                    format!(
                        "view ({:.2}, {:.2}, {:.0}°) not reached ({})",
                        goal.x,
                        goal.y,
                        goal.yaw.to_degrees(),
                        a.reason
                    ),
                );
                return Ok(None);
            }
        }
        let cap = match self.env.capture() {
            Ok(c) => c,
            Err(e) => {
                self.run.say(Stage::Match, Some(k), None, format!("no camera image: {e}"));
                return Ok(None);
            }
        };
        let m = match self.matcher.match_capture(&self.object, &cap) {
            Ok(m) => m,
            Err(e) => {
                self.run.say(Stage::Match, Some(k), None, format!("matching failed: {e}"));
                return Ok(None);
            }
        };
        self.run.report.matches.push(MatchRecord {
            keypoint: k,
            pose: p3(cap.robot_pose),
            s_max: m.s_max,
            delta: m.delta,
            matched: m.matched,
            bbox: m.best,
        });
        self.run.say(
            Stage::Match,
            Some(k),
            Some(m.s_max),
            format!(
                "heading {:.0}°: S_max {:.3} vs δ {:.3} → {}",
                cap.robot_pose.yaw.to_degrees(),
                m.s_max,
                m.delta,
                if m.matched { "matched" } else { "no" }
            ),
        );
        Ok(Some((cap, m)))
    }

    /// A near miss (S_max within `closer_look_margin` of δ) gets a closer look: the pose to take
    /// it from, if there is one.
    fn closer(&mut self, k: usize, cap: &RgbdCapture, m: &MatchResult) -> Option<Pose2> {
        let cfg = self.cfg;
        let near_miss = cfg.closer_look_margin > 0.0 && m.s_max >= m.delta - cfg.closer_look_margin;
        if !near_miss {
            return None;
        }
        let p = closer_view(self.env, self.planner, cap, m.best, cfg)?;
        self.run.say(
            Stage::Match,
            Some(k),
            Some(m.s_max),
            format!(
                "near miss (S_max within {:.2} of δ): a closer look from ({:.2}, {:.2})",
                cfg.closer_look_margin, p.x, p.y
            ),
        );
        Some(p)
    }

    /// Stage locate: the object cut out around each matched region (or the box median), checked
    /// against the whole vocabulary; the best one found, if any.
    fn locate(&mut self, k: usize, cap: &RgbdCapture, m: &MatchResult) -> Option<Located> {
        let (found, notes) = locate_matches(cap, self.matcher, &self.object, m, self.cfg);
        for n in notes {
            self.run.say(Stage::Locate, Some(k), Some(m.s_max), n);
        }
        let Some(est) = found.into_iter().next() else {
            self.projection_failures += 1;
            self.run.say(Stage::Locate, Some(k), Some(m.s_max), "no matched region is the target; moving on".into());
            return None;
        };
        self.run.report.target_map_xy = Some([est.map_xy.0, est.map_xy.1]);
        self.run.say(
            Stage::Locate,
            Some(k),
            Some(est.score),
            format!(
                "target at ({:.2}, {:.2}), z {:.2} m, depth {:.2} m from {} pixels ({})",
                est.map_xy.0, est.map_xy.1, est.z, est.depth_m, est.points, est.how
            ),
        );
        Some(est)
    }

    /// Stage approach: the pose on the ring around the target, driven to; from there a second
    /// look, and if the estimate moved, the better one approached (once). `Some` when reached.
    fn approach(&mut self, k: usize, m: &MatchResult, est: Located) -> Result<Option<String>, String> {
        let cfg = self.cfg;
        let here = self.env.pose();
        let appr = match approach_poses(self.env.costmap(), self.planner, here, est.map_xy, &cfg.approach) {
            Ok(a) => a,
            Err(e) => {
                self.run.report.approach_candidates = Vec::new();
                self.run.say(Stage::Approach, Some(k), Some(m.s_max), format!("{e}; moving on"));
                return Ok(None);
            }
        };
        self.run.report.approach_candidates = appr.candidates.iter().map(candidate_row).collect();
        self.run.report.approach_pose = Some(p3(appr.pose));
        self.run.say(
            Stage::Approach,
            Some(k),
            Some(m.s_max),
            format!(
                "approach pose ({:.2}, {:.2}, {:.0}°) on R = {:.2} m, path {:.2} m ({} of {} candidates valid)",
                appr.pose.x,
                appr.pose.y,
                appr.pose.yaw.to_degrees(),
                appr.radius,
                appr.path_length,
                appr.candidates.iter().filter(|c| c.valid).count(),
                appr.candidates.len()
            ),
        );
        let a = self.drive(appr.pose, cfg.approach_tolerance)?;
        if !a.reached {
            self.run.say(
                Stage::Approach,
                Some(k),
                Some(m.s_max),
                format!("approach failed ({}), looking on", a.reason),
            );
            return Ok(None);
        }
        let at = self.second_look(k, est.map_xy)?;
        Ok(Some(format!("reached the {} at ({:.2}, {:.2})", self.object, at.0, at.1)))
    }

    /// From the approach pose the object is close and large in the image: look once more and, if
    /// the estimate moved more than `relocate_threshold`, approach the better one (once). The
    /// target's final estimate.
    fn second_look(&mut self, k: usize, first: (f64, f64)) -> Result<(f64, f64), String> {
        let cfg = self.cfg;
        let Some(better) = relocate(self.env, self.matcher, &self.object, first, cfg) else {
            return Ok(first);
        };
        let better = better.map_xy;
        let moved = (better.0 - first.0).hypot(better.1 - first.1);
        self.run.say(
            Stage::Locate,
            Some(k),
            None,
            format!(
                "second look from the approach pose: target at ({:.2}, {:.2}), {moved:.2} m from the first estimate",
                better.0, better.1
            ),
        );
        if moved <= cfg.relocate_threshold {
            return Ok(first);
        }
        if let Ok(b) = approach_poses(self.env.costmap(), self.planner, self.env.pose(), better, &cfg.approach) {
            self.run.report.approach_candidates = b.candidates.iter().map(candidate_row).collect();
            self.run.report.approach_pose = Some(p3(b.pose));
            self.run.say(
                Stage::Approach,
                Some(k),
                None,
                format!("approach pose ({:.2}, {:.2}, {:.0}°)", b.pose.x, b.pose.y, b.pose.yaw.to_degrees()),
            );
            let a2 = self.drive(b.pose, cfg.approach_tolerance)?;
            if !a2.reached {
                self.run.say(
                    Stage::Approach,
                    Some(k),
                    None,
                    format!("second approach failed ({}), staying", a2.reason),
                );
            }
        }
        self.run.report.target_map_xy = Some([better.0, better.1]);
        Ok(better)
    }
}

/// One look at a key-point.
#[derive(Debug, Clone, Copy)]
enum View {
    /// The n-th look heading (relative to the key-point's heading; the first is where the robot arrived).
    Turn(usize, f64),
    /// A closer look from this pose.
    Closer(Pose2),
}

/// A pose `closer_look_distance` from where a near-miss box lies (from depth), facing it, free
/// and reachable; `None` when the box has no usable depth or no such pose exists.
fn closer_view(
    env: &dyn FetchEnv,
    planner: &mut dyn GlobalPlanner,
    cap: &RgbdCapture,
    bbox: [f32; 4],
    cfg: &FetchConfig,
) -> Option<Pose2> {
    let pose = cap.robot_pose;
    let est = cap.locate(bbox, &cfg.projection).ok()?;
    let here = (pose.x, pose.y);
    let dist = (est.map_xy.0 - here.0).hypot(est.map_xy.1 - here.1);
    if dist <= cfg.closer_look_distance + 0.3 {
        return None; // already about that close
    }
    let ring = ApproachConfig {
        radius: cfg.closer_look_distance,
        widen_step: 0.25,
        max_radius: cfg.closer_look_distance + 0.5,
        ..cfg.approach
    };
    approach_poses(env.costmap(), planner, env.pose(), est.map_xy, &ring).ok().map(|a| a.pose)
}

fn candidate_row(c: &Candidate) -> [f64; 4] {
    [c.pose.x, c.pose.y, c.pose.yaw, if c.valid { 1.0 } else { 0.0 }]
}

fn check(env: &mut dyn FetchEnv, run: &Run<'_>, cfg: &FetchConfig, cancel: &CancelToken) -> Result<(), String> {
    if cancel.is_cancelled() {
        env.stop();
        return Err("cancelled".into());
    }
    if env.time() - run.t0 > cfg.time_limit_s {
        env.stop();
        return Err(format!("time limit of {:.0} s reached", cfg.time_limit_s));
    }
    Ok(())
}

fn drive(
    env: &mut dyn FetchEnv,
    run: &mut Run<'_>,
    goal: Pose2,
    cfg: &FetchConfig,
    cancel: &CancelToken,
    tolerance: Option<f64>,
) -> Result<Arrival, String> {
    let left = cfg.time_limit_s - (env.time() - run.t0);
    let timeout = cfg.leg_timeout_s.min(left.max(1.0));
    let a = env.navigate(goal, tolerance, timeout, cancel);
    if cancel.is_cancelled() {
        env.stop();
        return Err("cancelled".into());
    }
    match a {
        Ok(a) => {
            run.report.path_length_m += a.driven_m;
            Ok(a)
        }
        Err(e) => Ok(Arrival { reached: false, reason: e, driven_m: 0.0 }),
    }
}

/// Index into `unvisited` of the next key-point to visit.
fn next_keypoint(
    costmap: &Costmap,
    planner: &mut dyn GlobalPlanner,
    here: Pose2,
    kps: &[Pose2],
    unvisited: &[usize],
    order: VisitOrder,
) -> usize {
    let euclid = |i: usize| (kps[i].x - here.x).hypot(kps[i].y - here.y);
    let cost: Vec<f64> = match order {
        VisitOrder::Euclidean => unvisited.iter().map(|&i| euclid(i)).collect(),
        VisitOrder::PathLength => unvisited
            .iter()
            .map(|&i| {
                let r: Result<_, PlanError> = planner.plan(costmap, here, kps[i], None, &CancelToken::new());
                // An unreachable key-point goes last (it is still tried: the costmap may change).
                r.map(|p| super::approach::path_length(&p.poses)).unwrap_or(f64::INFINITY)
            })
            .collect(),
    };
    let mut best = 0;
    for (j, c) in cost.iter().enumerate() {
        let tie_unreachable = c.is_infinite() && cost[best].is_infinite();
        if *c < cost[best] || (tie_unreachable && euclid(unvisited[j]) < euclid(unvisited[best])) {
            best = j;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    //! The executive's logic on a scripted robot: navigation teleports, the camera "sees" a
    //! target as a red column at its true bearing with its true depth, and the matcher finds red.
    use super::*;
    use crate::costmap::GridGeometry;
    use crate::fetch::default_room_synonyms;
    use crate::mack::EncoderInfo;
    use crate::mack::Entry;
    use crate::mack::{MackError, MatchResult, Zoom};
    use crate::perception::projection::{CameraIntrinsics, CameraMount, DepthImage};
    use crate::planning::{PlannerConfig, PotentialPlanner};
    use image::RgbImage;
    use nalgebra::Isometry3;

    struct Scripted {
        costmap: Costmap,
        pose: Pose2,
        t: f64,
        target: (f64, f64),
        depth_ok: bool,
        stopped: usize,
        goals: Vec<Pose2>,
    }

    const W: usize = 128;
    const H: usize = 96;

    fn intr() -> CameraIntrinsics {
        CameraIntrinsics::from_fov(W, H, 70.0, 60.0)
    }

    impl FetchEnv for Scripted {
        fn costmap(&self) -> &Costmap {
            &self.costmap
        }
        fn pose(&self) -> Pose2 {
            self.pose
        }
        fn time(&self) -> f64 {
            self.t
        }
        fn navigate(&mut self, goal: Pose2, _: Option<f64>, _: f64, _: &CancelToken) -> Result<Arrival, String> {
            let d = (goal.x - self.pose.x).hypot(goal.y - self.pose.y);
            self.t += d / 0.5 + 1.0;
            self.pose = goal;
            self.goals.push(goal);
            Ok(Arrival { reached: true, reason: "goal reached".into(), driven_m: d })
        }
        fn capture(&mut self) -> Result<RgbdCapture, String> {
            let k = intr();
            let mut color = RgbImage::new(W as u32, H as u32);
            let mut depth = DepthImage { width: W, height: H, data: vec![f32::NAN; W * H] };
            let (dx, dy) = (self.target.0 - self.pose.x, self.target.1 - self.pose.y);
            let bearing = normalize_angle(dy.atan2(dx) - self.pose.yaw);
            if bearing.abs() < 30f64.to_radians() {
                let z = dx.hypot(dy) * bearing.cos();
                // Optical x is to the right: a target to the left (bearing > 0) has u < cx.
                let u = (k.cx - k.fx * bearing.tan()).round() as i64;
                for du in -3..=3 {
                    let uu = u + du;
                    if uu < 0 || uu >= W as i64 {
                        continue;
                    }
                    for v in 40..56 {
                        color.put_pixel(uu as u32, v as u32, image::Rgb([255, 0, 0]));
                        if self.depth_ok {
                            depth.data[v * W + uu as usize] = z as f32;
                        }
                    }
                }
            }
            Ok(RgbdCapture {
                color,
                color_intrinsics: k,
                depth,
                depth_intrinsics: k,
                depth_to_color: Isometry3::identity(),
                // The optical centre at the height of the target's column centre (v 40..56 ≈ cy).
                depth_mount: CameraMount { z: 0.8, ..Default::default() },
                color_mount: CameraMount { z: 0.8, ..Default::default() },
                robot_pose: self.pose,
                stamp: self.t,
            })
        }
        fn stop(&mut self) {
            self.stopped += 1;
        }
    }

    struct Red;
    impl ObjectMatcher for Red {
        fn match_word(&self, word: &str, img: &RgbImage) -> Result<MatchResult, MackError> {
            let mut b = [f32::MAX, f32::MAX, f32::MIN, f32::MIN];
            for (x, y, p) in img.enumerate_pixels() {
                if p.0 == [255, 0, 0] {
                    b = [b[0].min(x as f32), b[1].min(y as f32), b[2].max(x as f32 + 1.0), b[3].max(y as f32 + 1.0)];
                }
            }
            let found = b[0] <= b[2];
            let best = if found { b } else { [0.0, 0.0, 1.0, 1.0] };
            let s = if found { 0.9 } else { 0.1 };
            Ok(MatchResult { word: word.into(), s_max: s, delta: 0.5, matched: found, best, regions: Vec::new() })
        }
    }

    fn knowledge() -> Knowledge {
        let e = |name: &str, syn: &[&str]| Entry {
            name: name.into(),
            label: String::new(),
            synonyms: syn.iter().map(|s| s.to_string()).collect(),
            small: true,
            regions: 1,
            images: 1,
            a_s_max: 0.6,
            delta: 0.5,
            calibration_images: 1,
            prototype: vec![1.0],
        };
        Knowledge {
            format: "test".into(),
            encoder: EncoderInfo { name: "t".into(), version: "t".into(), dim: 1 },
            margin: 0.1,
            center: Vec::new(),
            source: String::new(),
            entries: vec![e("cup", &["mug", "杯子"]), e("apple", &["苹果"])],
        }
    }

    fn env(depth_ok: bool) -> Scripted {
        let geo = GridGeometry { size_x: 200, size_y: 200, resolution: 0.05, origin_x: 0.0, origin_y: 0.0 };
        Scripted {
            costmap: Costmap::new(geo, 0).unwrap(),
            pose: Pose2::new(1.0, 1.0, 0.0),
            t: 0.0,
            target: (7.3, 6.1),
            depth_ok,
            stopped: 0,
            goals: Vec::new(),
        }
    }

    fn rooms() -> Vec<RoomSpec> {
        vec![RoomSpec {
            name: "kitchen".into(),
            synonyms: default_room_synonyms("kitchen"),
            polygon: vec![(5.0, 5.0), (10.0, 5.0), (10.0, 10.0), (5.0, 10.0)],
        }]
    }

    fn go(
        text: &str,
        env: &mut Scripted,
        cfg: &FetchConfig,
        cancel: &CancelToken,
        fb: &mut dyn FnMut(&Feedback),
    ) -> FetchReport {
        go_with(text, env, &Red, cfg, cancel, fb)
    }

    fn go_with(
        text: &str,
        env: &mut Scripted,
        matcher: &dyn ObjectMatcher,
        cfg: &FetchConfig,
        cancel: &CancelToken,
        fb: &mut dyn FnMut(&Feedback),
    ) -> FetchReport {
        let mut planner = PotentialPlanner::new(PlannerConfig::global_planner());
        // The scripted scene is a column of depth with nothing for it to stand on: these tests
        // locate by the box median (the paper's rule); tests/camera.rs covers segmentation.
        let cfg = FetchConfig { segment: None, ..cfg.clone() };
        run_fetch(text, env, &knowledge(), matcher, &mut planner, &rooms(), &cfg, cancel, fb).unwrap()
    }

    /// [`Red`], whose closer look finds another word fitting `factor` times better.
    struct Lookalike(f32);
    impl ObjectMatcher for Lookalike {
        fn match_word(&self, word: &str, img: &RgbImage) -> Result<MatchResult, MackError> {
            Red.match_word(word, img)
        }
        fn zoom(&self, word: &str, _img: &RgbImage, bbox: [f32; 4]) -> Result<Option<Zoom>, MackError> {
            Ok(Some(Zoom {
                word: word.into(),
                bbox,
                score: 0.9,
                delta: 0.5,
                fit: 0.1,
                rank: 2,
                rival: Some(("orange".into(), 0.1 * self.0)),
            }))
        }
    }

    #[test]
    fn a_clear_lookalike_is_not_the_target_and_a_close_one_is() {
        let mut e = env(true);
        let cfg = FetchConfig::default();
        let r = go_with("find a cup in the kitchen", &mut e, &Lookalike(5.0), &cfg, &CancelToken::new(), &mut |_| {});
        assert!(!r.success, "{}", r.reason);
        assert!(r.target_map_xy.is_none());
        assert!(r.log.iter().any(|l| l.contains("fits 'orange' far better than 'cup'")), "{:?}", r.log);
        assert!(e.stopped >= 1);
        // Fitting 'orange' only 1.5 times better (within 1/0.5) keeps the match.
        let mut e = env(true);
        let r = go_with("find a cup in the kitchen", &mut e, &Lookalike(1.5), &cfg, &CancelToken::new(), &mut |_| {});
        assert!(r.success, "{}", r.reason);
        // Without the check the clear look-alike is taken.
        let mut e = env(true);
        let off = FetchConfig { reject_lookalikes: false, ..cfg };
        let r = go_with("find a cup in the kitchen", &mut e, &Lookalike(5.0), &off, &CancelToken::new(), &mut |_| {});
        assert!(r.success, "{}", r.reason);
    }

    #[test]
    fn finds_locates_and_approaches_the_target() {
        let mut e = env(true);
        let mut stages = Vec::new();
        let r = go("去厨房拿杯子", &mut e, &FetchConfig::default(), &CancelToken::new(), &mut |f| {
            stages.push(f.stage)
        });
        assert!(r.success, "{}", r.reason);
        assert_eq!((r.object.as_str(), r.room.as_deref()), ("cup", Some("kitchen")));
        // Key-points were restricted to the kitchen.
        assert!(r.keypoints.iter().all(|k| k[0] >= 5.0 && k[1] >= 5.0), "{:?}", r.keypoints);
        let t = r.target_map_xy.unwrap();
        assert!((t[0] - 7.3).hypot(t[1] - 6.1) < 0.05, "target {t:?}");
        let a = r.approach_pose.unwrap();
        let r_ring = FetchConfig::default().approach.radius;
        assert!(((a[0] - t[0]).hypot(a[1] - t[1]) - r_ring).abs() < 1e-6, "approach {a:?} not on R = {r_ring} m");
        // Facing the target (eq. 13).
        let facing = (t[1] - a[1]).atan2(t[0] - a[0]);
        assert!(normalize_angle(facing - a[2]).abs() < 1e-6);
        // The last drive went to the approach pose; the robot was stopped at the end.
        let last = e.goals.last().unwrap();
        assert!((last.x - a[0]).abs() < 1e-9 && (last.y - a[1]).abs() < 1e-9);
        assert!(e.stopped >= 1);
        for s in
            [Stage::Parse, Stage::Keypoints, Stage::Travel, Stage::Match, Stage::Locate, Stage::Approach, Stage::Done]
        {
            assert!(stages.contains(&s), "no {s:?} feedback in {stages:?}");
        }
        let first = |s: Stage| stages.iter().position(|x| *x == s).unwrap();
        assert!(first(Stage::Parse) < first(Stage::Keypoints) && first(Stage::Keypoints) < first(Stage::Travel));
        assert!(first(Stage::Match) < first(Stage::Locate) && first(Stage::Locate) < first(Stage::Approach));
    }

    #[test]
    fn a_match_without_depth_moves_on_and_the_mission_fails_with_the_reason() {
        let mut e = env(false);
        let r = go("find a cup in the kitchen", &mut e, &FetchConfig::default(), &CancelToken::new(), &mut |_| {});
        assert!(!r.success);
        assert!(r.reason.contains("could not be located from depth"), "{}", r.reason);
        assert_eq!(r.visited.len(), r.keypoints.len(), "every key-point visited");
        assert!(r.matches.iter().any(|m| m.matched));
        assert!(r.target_map_xy.is_none());
        assert!(e.stopped >= 1);
    }

    #[test]
    fn cancel_stops_the_robot_and_ends_the_mission() {
        let mut e = env(true);
        let cancel = CancelToken::new();
        let c2 = cancel.clone();
        let r = go("find a cup", &mut e, &FetchConfig::default(), &cancel, &mut |f| {
            if f.stage == Stage::Travel {
                c2.cancel();
            }
        });
        assert!(!r.success);
        assert_eq!(r.reason, "cancelled");
        assert_eq!(r.visited.len(), 1);
        assert!(e.stopped >= 1);
    }

    #[test]
    fn the_time_limit_ends_the_mission() {
        let mut e = env(true);
        e.target = (-50.0, -50.0); // never in view
        let cfg = FetchConfig { time_limit_s: 30.0, ..Default::default() };
        let r = go("find an apple", &mut e, &cfg, &CancelToken::new(), &mut |_| {});
        assert!(!r.success);
        assert!(r.reason.starts_with("time limit of 30 s"), "{}", r.reason);
        assert!(r.visited.len() < r.keypoints.len());
    }

    #[test]
    fn unknown_objects_and_bad_settings_are_refused_with_the_reason() {
        let mut e = env(true);
        let r = go("find a spaceship", &mut e, &FetchConfig::default(), &CancelToken::new(), &mut |_| {});
        assert!(!r.success);
        assert!(r.reason.starts_with("command not understood: unknown object 'spaceship'"), "{}", r.reason);
        assert!(e.goals.is_empty(), "the robot must not move");
        let mut planner = PotentialPlanner::new(PlannerConfig::global_planner());
        let bad = FetchConfig { look_headings: vec![f64::NAN], ..Default::default() };
        let err = run_fetch(
            "find a cup",
            &mut e,
            &knowledge(),
            &Red,
            &mut planner,
            &[],
            &bad,
            &CancelToken::new(),
            &mut |_| {},
        );
        assert!(matches!(err, Err(FetchError::BadConfig(_))));
    }

    #[test]
    fn with_no_room_named_a_room_is_searched_to_its_end_before_the_next() {
        let mut e = env(true);
        e.target = (-50.0, -50.0); // never in view: every key-point is visited
        let two = vec![
            RoomSpec {
                name: "west".into(),
                synonyms: vec![],
                polygon: vec![(0.0, 0.0), (5.0, 0.0), (5.0, 10.0), (0.0, 10.0)],
            },
            RoomSpec {
                name: "east".into(),
                synonyms: vec![],
                polygon: vec![(5.0, 0.0), (10.0, 0.0), (10.0, 10.0), (5.0, 10.0)],
            },
        ];
        let mut planner = PotentialPlanner::new(PlannerConfig::global_planner());
        let cfg = FetchConfig { segment: None, ..Default::default() };
        let r = run_fetch(
            "find a cup",
            &mut e,
            &knowledge(),
            &Red,
            &mut planner,
            &two,
            &cfg,
            &CancelToken::new(),
            &mut |_| {},
        )
        .unwrap();
        assert!(!r.success);
        assert_eq!(r.visited.len(), r.keypoints.len());
        let room = |k: usize| usize::from(r.keypoints[k][0] >= 5.0);
        let order: Vec<usize> = r.visited.iter().map(|&k| room(k)).collect();
        assert!(order.contains(&0) && order.contains(&1), "{order:?}");
        let switches = order.windows(2).filter(|w| w[0] != w[1]).count();
        assert_eq!(switches, 1, "rooms interleaved: {order:?}");
    }

    #[test]
    fn path_length_order_visits_the_nearest_by_path() {
        // A wall between the robot and the nearest key-point by straight line.
        let mut c = env(true).costmap;
        for my in 0..180 {
            for mx in 60..62 {
                c.set_cost(mx, my, crate::costmap::cost::LETHAL_OBSTACLE);
            }
        }
        let kps = [Pose2::new(3.5, 1.0, 0.0), Pose2::new(1.0, 5.0, 0.0)];
        let mut planner = PotentialPlanner::new(PlannerConfig::global_planner());
        let here = Pose2::new(1.0, 1.0, 0.0);
        assert_eq!(next_keypoint(&c, &mut planner, here, &kps, &[0, 1], VisitOrder::Euclidean), 0);
        assert_eq!(next_keypoint(&c, &mut planner, here, &kps, &[0, 1], VisitOrder::PathLength), 1);
    }

    #[test]
    fn room_synonyms_cover_chinese_and_numbered_rooms() {
        assert!(default_room_synonyms("kitchen").contains(&"厨房".to_string()));
        let o2 = default_room_synonyms("office 2");
        assert!(o2.contains(&"办公室2".to_string()) && o2.contains(&"2号办公室".to_string()), "{o2:?}");
        assert!(default_room_synonyms("boiler room").is_empty());
    }
}
