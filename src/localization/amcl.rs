//! The particle filter.

use super::beam::{self, BeamParams};
use super::field::LikelihoodField;
use super::motion::{sample, MotionModel};
use crate::geometry::LaserScan;
use crate::geometry::{normalize_angle, Pose2};
use crate::map::OccupancyGrid;
use crate::params::Value;
use crate::params::{Namespace, ParamError};
use crate::sampling::gaussian;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{HashMap, HashSet};

/// `laser_model_type`: amcl's three laser models (`AMCLLaser::BeamModel`, `LikelihoodFieldModel`,
/// `LikelihoodFieldModelProb`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LaserModel {
    /// `beam`: every used beam against the range ray cast on the map (see [`map_range`](super::map_range));
    /// 1 + Σ pz³ with pz = z_hit·N(r; r*) + z_short·λ·e^{−λr} (r < r*) + z_max (r = range_max)
    /// + z_rand / range_max (r < range_max).
    Beam,
    /// `likelihood_field`: 1 + Σ pz³ with pz = z_hit·N(d) + z_rand / range_max, d the distance from
    /// the beam's endpoint to the nearest obstacle; max-range readings are ignored.
    LikelihoodField,
    /// `likelihood_field_prob`: the same pz, multiplied (exp Σ ln pz), with optional beam skipping
    /// (`do_beamskip`).
    LikelihoodFieldProb,
}

impl LaserModel {
    /// From amcl's parameter value.
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "beam" => Self::Beam,
            "likelihood_field" => Self::LikelihoodField,
            "likelihood_field_prob" => Self::LikelihoodFieldProb,
            _ => return None,
        })
    }
}

/// amcl's parameters (names and defaults as amcl's).
#[derive(Debug, Clone, PartialEq)]
pub struct AmclConfig {
    /// `min_particles` (default: 100).
    pub min_particles: usize,
    /// `max_particles` (default: 5000).
    pub max_particles: usize,
    /// `kld_err` (default: 0.01).
    pub kld_err: f64,
    /// `kld_z` (default: 0.99).
    pub kld_z: f64,
    /// `laser_max_beams` (default: 30).
    pub laser_max_beams: usize,
    /// `laser_model_type` (default: likelihood_field).
    pub laser_model: LaserModel,
    /// `laser_z_hit` (default: 0.95).
    pub laser_z_hit: f64,
    /// `laser_z_short` (default: 0.1; beam model).
    pub laser_z_short: f64,
    /// `laser_z_max` (default: 0.05; beam model).
    pub laser_z_max: f64,
    /// `laser_z_rand` (default: 0.05).
    pub laser_z_rand: f64,
    /// `laser_sigma_hit`, m (default: 0.2).
    pub laser_sigma_hit: f64,
    /// `laser_lambda_short`, 1/m (default: 0.1; beam model).
    pub laser_lambda_short: f64,
    /// `laser_likelihood_max_dist`, m (default: 2.0).
    pub laser_likelihood_max_dist: f64,
    /// `do_beamskip` (default: false; likelihood_field_prob only).
    pub do_beamskip: bool,
    /// `beam_skip_distance`, m (default: 0.5): a beam agrees with the map for a particle when its
    /// endpoint is closer than this to an obstacle.
    pub beam_skip_distance: f64,
    /// `beam_skip_threshold` (default: 0.3): a beam is integrated only when more than this share of
    /// the particles agree with it.
    pub beam_skip_threshold: f64,
    /// `beam_skip_error_threshold` (default: 0.9): when at least this share of the beams would be
    /// skipped, all are integrated.
    pub beam_skip_error_threshold: f64,
    /// `odom_model_type` (default: diff).
    pub odom_model: MotionModel,
    /// `odom_alpha1`..`odom_alpha5` (default: 0.2 each).
    pub odom_alpha: [f64; 5],
    /// `update_min_d`, m (default: 0.2).
    pub update_min_d: f64,
    /// `update_min_a`, rad (default: π/6).
    pub update_min_a: f64,
    /// `resample_interval` (default: 2).
    pub resample_interval: usize,
    /// `recovery_alpha_slow` (default: 0, off).
    pub recovery_alpha_slow: f64,
    /// `recovery_alpha_fast` (default: 0, off).
    pub recovery_alpha_fast: f64,
    /// `initial_pose_x/y/a`.
    pub initial_pose: Pose2,
    /// `initial_cov_xx/yy/aa` (default: 0.25, 0.25, (π/12)²).
    pub initial_cov: [f64; 3],
}

impl Default for AmclConfig {
    fn default() -> Self {
        Self {
            min_particles: 100,
            max_particles: 5000,
            kld_err: 0.01,
            kld_z: 0.99,
            laser_max_beams: 30,
            laser_model: LaserModel::LikelihoodField,
            laser_z_hit: 0.95,
            laser_z_short: 0.1,
            laser_z_max: 0.05,
            laser_z_rand: 0.05,
            laser_sigma_hit: 0.2,
            laser_lambda_short: 0.1,
            laser_likelihood_max_dist: 2.0,
            do_beamskip: false,
            beam_skip_distance: 0.5,
            beam_skip_threshold: 0.3,
            beam_skip_error_threshold: 0.9,
            odom_model: MotionModel::Diff,
            odom_alpha: [0.2; 5],
            update_min_d: 0.2,
            update_min_a: std::f64::consts::PI / 6.0,
            resample_interval: 2,
            recovery_alpha_slow: 0.0,
            recovery_alpha_fast: 0.0,
            initial_pose: Pose2::default(),
            initial_cov: [0.25, 0.25, (std::f64::consts::PI / 12.0).powi(2)],
        }
    }
}

impl AmclConfig {
    /// Reads amcl's namespace; unknown keys warn, wrong types name the key.
    pub fn from_params(tree: &Value) -> Result<(Self, Vec<String>), ParamError> {
        let mut c = Self::default();
        let mut warnings = Vec::new();
        if !tree.is_mapping() {
            return Ok((c, warnings));
        }
        let n = Namespace::new("", tree)?;
        for p in n.params() {
            let key = n.key_of(&p);
            let (num, count) = (|| p.f64(), || p.count());
            let err = |what: &str| p.expected(what);
            match key {
                "min_particles" => c.min_particles = count()?,
                "max_particles" => c.max_particles = count()?,
                "kld_err" => c.kld_err = num()?,
                "kld_z" => c.kld_z = num()?,
                "laser_max_beams" => c.laser_max_beams = count()?.max(2),
                "laser_z_hit" => c.laser_z_hit = num()?,
                "laser_z_short" => c.laser_z_short = num()?,
                "laser_z_max" => c.laser_z_max = num()?,
                "laser_z_rand" => c.laser_z_rand = num()?,
                "laser_sigma_hit" => c.laser_sigma_hit = num()?,
                "laser_lambda_short" => c.laser_lambda_short = num()?,
                "laser_likelihood_max_dist" => c.laser_likelihood_max_dist = num()?,
                "do_beamskip" => c.do_beamskip = p.bool()?,
                "beam_skip_distance" => c.beam_skip_distance = num()?,
                "beam_skip_threshold" => c.beam_skip_threshold = num()?,
                "beam_skip_error_threshold" => c.beam_skip_error_threshold = num()?,
                "odom_alpha1" | "odom_alpha2" | "odom_alpha3" | "odom_alpha4" | "odom_alpha5" => {
                    let i = (key.as_bytes()[10] - b'1') as usize;
                    c.odom_alpha[i] = num()?;
                }
                "odom_model_type" => {
                    let s = p.value.as_str().ok_or_else(|| err("diff, diff-corrected, omni or omni-corrected"))?;
                    c.odom_model =
                        MotionModel::parse(s).ok_or_else(|| err("diff, diff-corrected, omni or omni-corrected"))?;
                }
                "laser_model_type" => {
                    const MODELS: &str = "beam, likelihood_field or likelihood_field_prob";
                    c.laser_model = p.value.as_str().and_then(LaserModel::parse).ok_or_else(|| err(MODELS))?;
                }
                "update_min_d" => c.update_min_d = num()?,
                "update_min_a" => c.update_min_a = num()?,
                "resample_interval" => c.resample_interval = count()?,
                "recovery_alpha_slow" => c.recovery_alpha_slow = num()?,
                "recovery_alpha_fast" => c.recovery_alpha_fast = num()?,
                "initial_pose_x" => c.initial_pose.x = num()?,
                "initial_pose_y" => c.initial_pose.y = num()?,
                "initial_pose_a" => c.initial_pose.yaw = num()?,
                "initial_cov_xx" => c.initial_cov[0] = num()?,
                "initial_cov_yy" => c.initial_cov[1] = num()?,
                "initial_cov_aa" => c.initial_cov[2] = num()?,
                _ => warnings.push(Namespace::unknown(&p, "an amcl")),
            }
        }
        if c.min_particles > c.max_particles {
            return Err(ParamError { key: "min_particles".into(), reason: "must not exceed max_particles".into() });
        }
        Ok((c, warnings))
    }
}

/// The filter's estimate: mean pose and variances (xx, yy, yaw-yaw).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseEstimate {
    /// Mean pose (map frame).
    pub pose: Pose2,
    /// Variances of x, y (m²) and yaw (rad²).
    pub cov: [f64; 3],
}

/// One pose hypothesis: a cluster of particles in connected histogram bins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hypothesis {
    /// The cluster's share of the total weight.
    pub weight: f64,
    /// Its weighted mean pose and variances.
    pub estimate: PoseEstimate,
}

/// The histogram bin of a pose (amcl's kd-tree bins: 0.5 m × 0.5 m × 10°); yaw bins wrap.
fn bin_of(p: Pose2) -> (i64, i64, i64) {
    const YAW_BINS: i64 = 36;
    (
        (p.x / 0.5).floor() as i64,
        (p.y / 0.5).floor() as i64,
        ((p.yaw / 10f64.to_radians()).floor() as i64).rem_euclid(YAW_BINS),
    )
}

/// Weighted mean and variances of `(pose, weight)` samples; `None` when the weights sum to 0.
fn weighted_stats(samples: &[(Pose2, f64)]) -> Option<(f64, PoseEstimate)> {
    let (mut total, mut mx, mut my, mut ms, mut mc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (p, w) in samples {
        total += w;
        mx += w * p.x;
        my += w * p.y;
        ms += w * p.yaw.sin();
        mc += w * p.yaw.cos();
    }
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    let (mx, my) = (mx / total, my / total);
    let yaw = ms.atan2(mc);
    let (mut vx, mut vy, mut va) = (0.0, 0.0, 0.0);
    for (p, w) in samples {
        vx += w * (p.x - mx).powi(2);
        vy += w * (p.y - my).powi(2);
        va += w * normalize_angle(p.yaw - yaw).powi(2);
    }
    Some((total, PoseEstimate { pose: Pose2::new(mx, my, yaw), cov: [vx / total, vy / total, va / total] }))
}

/// The pose hypotheses, heaviest first (amcl's `pf_cluster_stats`): particles are binned,
/// bins touching in x, y or yaw (26-neighbourhood, yaw wrapping at ±180°) form one cluster,
/// and each cluster gets its weight share, weighted mean and variances.
pub fn hypotheses(particles: &[(Pose2, f64)]) -> Vec<Hypothesis> {
    let total: f64 = particles.iter().map(|s| s.1).sum();
    if total.is_nan() || total <= 0.0 {
        return Vec::new();
    }
    let mut bins: HashMap<(i64, i64, i64), usize> = HashMap::new();
    let keys: Vec<(i64, i64, i64)> = particles.iter().map(|s| bin_of(s.0)).collect();
    for k in &keys {
        let n = bins.len();
        bins.entry(*k).or_insert(n);
    }
    // Connected components over occupied bins.
    let mut label = vec![usize::MAX; bins.len()];
    let mut clusters = 0;
    let mut stack = Vec::new();
    for (&k, &i) in &bins {
        if label[i] != usize::MAX {
            continue;
        }
        label[i] = clusters;
        stack.push(k);
        while let Some((x, y, a)) = stack.pop() {
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for da in -1..=1 {
                        let n = (x + dx, y + dy, (a + da).rem_euclid(36));
                        if let Some(&j) = bins.get(&n) {
                            if label[j] == usize::MAX {
                                label[j] = clusters;
                                stack.push(n);
                            }
                        }
                    }
                }
            }
        }
        clusters += 1;
    }
    let mut members: Vec<Vec<(Pose2, f64)>> = vec![Vec::new(); clusters];
    for (s, k) in particles.iter().zip(&keys) {
        members[label[bins[k]]].push(*s);
    }
    let mut out: Vec<Hypothesis> = members
        .iter()
        .filter_map(|m| weighted_stats(m))
        .map(|(w, estimate)| Hypothesis { weight: w / total, estimate })
        .collect();
    out.sort_by(|a, b| b.weight.total_cmp(&a.weight));
    out
}

/// AMCL.
pub struct Amcl {
    cfg: AmclConfig,
    field: LikelihoodField,
    particles: Vec<(Pose2, f64)>,
    rng: ChaCha8Rng,
    odom_at_update: Option<Pose2>,
    updates: usize,
    w_slow: f64,
    w_fast: f64,
    estimate: Option<PoseEstimate>,
    force_update: bool,
    converged: bool,
    /// The last scan's beams for the likelihood field (range, cos and sin of the bearing), the
    /// laser's mounting pose and range_max: what guided random particles are scored against.
    seed_scan: (Vec<(f64, f64, f64)>, Pose2, f64),
    /// Set by `global_localization`: the next scan seeds the particles.
    seed_pending: bool,
}

/// Uniform candidates per guided random particle (see [`Amcl::global_localization`]).
pub const GUIDED_CANDIDATES: usize = 64;

impl Amcl {
    /// A filter on `map`, particles around the configured initial pose.
    pub fn new(cfg: AmclConfig, map: &OccupancyGrid, seed: u64) -> Self {
        let field = LikelihoodField::new(map, cfg.laser_likelihood_max_dist);
        let mut a = Self {
            cfg,
            field,
            particles: Vec::new(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            odom_at_update: None,
            updates: 0,
            w_slow: 0.0,
            w_fast: 0.0,
            estimate: None,
            force_update: false,
            converged: false,
            seed_scan: (Vec::new(), Pose2::default(), 1.0),
            seed_pending: false,
        };
        let (p, c) = (a.cfg.initial_pose, a.cfg.initial_cov);
        a.set_pose(p, c);
        a
    }

    /// amcl's long- and short-term average likelihoods (w_slow, w_fast); random particles are
    /// injected at rate 1 − w_fast / w_slow.
    pub fn recovery_weights(&self) -> (f64, f64) {
        (self.w_slow, self.w_fast)
    }

    /// The likelihood field.
    pub fn field(&self) -> &LikelihoodField {
        &self.field
    }

    /// The particles (pose, weight).
    pub fn particles(&self) -> &[(Pose2, f64)] {
        &self.particles
    }

    /// `initialpose`: particles drawn around `pose` with variances `cov` (xx, yy, aa).
    pub fn set_pose(&mut self, pose: Pose2, cov: [f64; 3]) {
        let n = self.cfg.max_particles;
        let w = 1.0 / n as f64;
        self.particles = (0..n)
            .map(|_| {
                let p = Pose2::new(
                    pose.x + cov[0].max(0.0).sqrt() * gaussian(&mut self.rng),
                    pose.y + cov[1].max(0.0).sqrt() * gaussian(&mut self.rng),
                    normalize_angle(pose.yaw + cov[2].max(0.0).sqrt() * gaussian(&mut self.rng)),
                );
                (p, w)
            })
            .collect();
        self.estimate = Some(PoseEstimate { pose, cov });
        self.force_update = true;
        self.seed_pending = false;
        (self.w_slow, self.w_fast) = (0.0, 0.0);
        self.update_converged();
    }

    /// amcl's `pf_update_converged`: every particle within 0.5 m of the particles' (unweighted)
    /// mean in x and in y. Evaluated after initialisation and after every resampling, as amcl does;
    /// beam skipping happens only while it holds.
    fn update_converged(&mut self) {
        let n = self.particles.len().max(1) as f64;
        let mx = self.particles.iter().map(|s| s.0.x).sum::<f64>() / n;
        let my = self.particles.iter().map(|s| s.0.y).sum::<f64>() / n;
        self.converged = self.particles.iter().all(|s| (s.0.x - mx).abs() <= 0.5 && (s.0.y - my).abs() <= 0.5);
    }

    /// Whether the filter has converged (amcl's `pf->converged`: all particles within 0.5 m of
    /// their mean in x and y, as of the last initialisation or resampling).
    pub fn converged(&self) -> bool {
        self.converged
    }

    fn random_free_pose(&mut self) -> Pose2 {
        let f = &self.field;
        if f.free_count == 0 {
            return Pose2::default();
        }
        // Rejection sampling over the cells (the free ones are most of a map).
        let n = f.width * f.height;
        let mut i = self.rng.gen_range(0..n);
        for _ in 0..10_000 {
            if f.free[i] {
                break;
            }
            i = self.rng.gen_range(0..n);
        }
        let (x, y) = (i % f.width, i / f.width);
        Pose2::new(
            f.origin_x + (x as f64 + self.rng.gen::<f64>()) * f.resolution,
            f.origin_y + (y as f64 + self.rng.gen::<f64>()) * f.resolution,
            self.rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI),
        )
    }

    /// A random particle guided by the last scan: the best-scoring of [`GUIDED_CANDIDATES`]
    /// poses drawn uniformly over the free space, scored with the likelihood field (1 + Σ pz³)
    /// whatever `laser_model_type`; uniform when there is no scan to score against.
    fn guided_free_pose(&mut self) -> Pose2 {
        let (beams, laser, range_max) = std::mem::take(&mut self.seed_scan);
        let pose = if beams.is_empty() {
            self.random_free_pose()
        } else {
            let yaw = laser.yaw.sin_cos();
            let mut best = (f64::NEG_INFINITY, Pose2::default());
            for _ in 0..GUIDED_CANDIDATES {
                let p = self.random_free_pose();
                let score = self.likelihood(Self::laser_in_map(p, laser, yaw), &beams, range_max);
                if score > best.0 {
                    best = (score, p);
                }
            }
            best.1
        };
        self.seed_scan = (beams, laser, range_max);
        pose
    }

    /// `global_localization`: particles uniform over the free space, as amcl; the next scan then
    /// re-draws them guided by that scan.
    ///
    /// Deviation from amcl: every random particle — these, and those recovery injects — is the
    /// best of `GUIDED_CANDIDATES` uniform candidates under the latest scan's likelihood field
    /// (sensor-resetting localisation, Lenser and Veloso 2000), not a single uniform draw: with
    /// `max_particles` uniform particles a 40 m × 25 m office holds only a handful near the true
    /// pose, and in about half the trials none close enough to win.
    pub fn global_localization(&mut self) {
        let n = self.cfg.max_particles;
        let w = 1.0 / n as f64;
        self.particles = (0..n).map(|_| (self.random_free_pose(), w)).collect();
        self.estimate = None;
        self.force_update = true;
        self.seed_pending = true;
        (self.w_slow, self.w_fast) = (0.0, 0.0);
        self.update_converged();
    }

    /// The beams the likelihood field scores for `scan` (subsampled to `laser_max_beams` as
    /// amcl's likelihood_field model; max-range, below-range_min and NaN readings dropped).
    fn field_beams(&self, scan: &LaserScan) -> Vec<(f64, f64, f64)> {
        let n = scan.ranges.len();
        let (range_min, range_max) = (scan.range_min as f64, scan.range_max as f64);
        let step = ((n.saturating_sub(1)) / self.cfg.laser_max_beams.saturating_sub(1).max(1)).max(1);
        (0..n)
            .step_by(step)
            .filter_map(|i| {
                let r = scan.ranges[i] as f64;
                let b = scan.angle_min as f64 + i as f64 * scan.angle_increment as f64;
                (r > range_min && r < range_max).then(|| (r, b.cos(), b.sin()))
            })
            .collect()
    }

    /// `request_nomotion_update`: the next scan updates even without motion.
    pub fn request_nomotion_update(&mut self) {
        self.force_update = true;
    }

    /// The estimate of the last filter update (amcl's last published pose), as it was then.
    pub fn last_estimate(&self) -> Option<PoseEstimate> {
        self.estimate
    }

    /// The current estimate, moved by the odometry since the last update (the map → odom
    /// correction applied to `odom_now`).
    pub fn pose(&self, odom_now: Pose2) -> Option<PoseEstimate> {
        let e = self.estimate?;
        let Some(o) = self.odom_at_update else { return Some(e) };
        // delta in the odom frame at the last update, expressed in the robot frame, re-applied.
        let (s, c) = (-o.yaw).sin_cos();
        let (dx, dy) = (odom_now.x - o.x, odom_now.y - o.y);
        let (bx, by) = (c * dx - s * dy, s * dx + c * dy);
        let (s2, c2) = e.pose.yaw.sin_cos();
        let pose = Pose2::new(
            e.pose.x + c2 * bx - s2 * by,
            e.pose.y + s2 * bx + c2 * by,
            normalize_angle(e.pose.yaw + normalize_angle(odom_now.yaw - o.yaw)),
        );
        Some(PoseEstimate { pose, cov: e.cov })
    }

    /// The laser's pose in the map for particle `p`: position and heading (cosine, sine), from its
    /// mounting pose `laser` on the base and that pose's heading (sine, cosine).
    #[inline]
    fn laser_in_map(p: Pose2, laser: Pose2, (lys, lyc): (f64, f64)) -> (f64, f64, f64, f64) {
        let (s, c) = p.yaw.sin_cos();
        (p.x + c * laser.x - s * laser.y, p.y + s * laser.x + c * laser.y, c * lyc - s * lys, s * lyc + c * lys)
    }

    /// The likelihood-field weight factor of one laser pose: 1 + Σ pz³.
    #[inline]
    fn likelihood(&self, (lx, ly, lc, ls): (f64, f64, f64, f64), beams: &[(f64, f64, f64)], range_max: f64) -> f64 {
        let denom = 2.0 * self.cfg.laser_sigma_hit * self.cfg.laser_sigma_hit;
        let rand = self.cfg.laser_z_rand / range_max;
        let mut total = 1.0;
        for &(r, bc, bs) in beams {
            // beam direction = laser yaw + bearing
            let (dc, ds) = (lc * bc - ls * bs, ls * bc + lc * bs);
            let z = self.field.at(lx + r * dc, ly + r * ds);
            let pz = self.cfg.laser_z_hit * (-(z * z) / denom).exp() + rand;
            total += pz * pz * pz;
        }
        total
    }

    /// KLD-sampling's bound for `k` occupied bins (amcl's `pf_resample_limit`).
    fn resample_limit(&self, k: usize) -> usize {
        if k <= 1 {
            return self.cfg.max_particles;
        }
        let (a, b) = (1.0, 2.0 / (9.0 * (k as f64 - 1.0)));
        let c = (2.0 / (9.0 * (k as f64 - 1.0))).sqrt() * self.cfg.kld_z;
        let x = a - b + c;
        let n = ((k as f64 - 1.0) / (2.0 * self.cfg.kld_err) * x * x * x).ceil() as usize;
        n.clamp(self.cfg.min_particles, self.cfg.max_particles)
    }

    fn resample(&mut self) {
        let w_diff = if self.w_slow > 0.0 { (1.0 - self.w_fast / self.w_slow).max(0.0) } else { 0.0 };
        let mut cumulative = Vec::with_capacity(self.particles.len());
        let mut acc = 0.0;
        for (_, w) in &self.particles {
            acc += w;
            cumulative.push(acc);
        }
        let mut out: Vec<(Pose2, f64)> = Vec::with_capacity(self.cfg.max_particles);
        let mut bins: HashSet<(i64, i64, i64)> = HashSet::new();
        while out.len() < self.cfg.max_particles {
            let p = if self.rng.gen::<f64>() < w_diff {
                self.guided_free_pose()
            } else {
                let r = self.rng.gen::<f64>() * acc;
                let i = cumulative.partition_point(|&c| c < r).min(self.particles.len() - 1);
                self.particles[i].0
            };
            bins.insert(bin_of(p));
            out.push((p, 1.0));
            if out.len() >= self.resample_limit(bins.len()) {
                break;
            }
        }
        let w = 1.0 / out.len() as f64;
        for s in &mut out {
            s.1 = w;
        }
        self.particles = out;
        if w_diff > 0.0 {
            // Deviation from amcl, which resets both averages to 0 here: the next update would
            // then restart w_slow from a population diluted by the random particles, far below
            // the level of a tracked pose, and a filter that then locked onto a wrong pose that
            // fits moderately would never inject again. Only w_fast restarts, from w_slow: the
            // injection stops until fresh scans pull w_fast below the long-term level again.
            self.w_fast = self.w_slow;
        }
        self.update_converged();
    }

    /// The pose hypotheses of the current particle set, heaviest first (see [`hypotheses`]).
    pub fn hypotheses(&self) -> Vec<Hypothesis> {
        hypotheses(&self.particles)
    }

    /// The estimate is the heaviest hypothesis, as amcl publishes.
    fn update_estimate(&mut self) {
        if let Some(h) = self.hypotheses().first() {
            self.estimate = Some(h.estimate);
        }
    }

    /// The sensor update alone: multiplies every particle's weight by its likelihood for `scan`
    /// under `laser_model_type`; returns the new weight sum, the old one and the number of beams
    /// used.
    ///
    /// Readings at or below `range_min` count as `range_max` readings, as amcl_node maps them. The
    /// likelihood-field models ignore max-range readings; the beam model uses them (z_max) and
    /// ignores +∞ readings, whose pz is 0 in amcl. NaN readings are ignored by every model (amcl's
    /// beam model would turn the weights into NaN).
    pub fn weigh(&mut self, scan: &LaserScan, laser_in_base: Pose2) -> (f64, f64, usize) {
        let n = scan.ranges.len();
        let (range_min, range_max) = (scan.range_min as f64, scan.range_max as f64);
        let model = self.cfg.laser_model;
        // (range, cos and sin of the bearing) of reading i; None when the model ignores it.
        let reading = |i: usize| {
            let r = scan.ranges[i] as f64;
            let r = if r <= range_min { range_max } else { r };
            let ignored = r.is_nan() || if model == LaserModel::Beam { r == f64::INFINITY } else { r >= range_max };
            let b = scan.angle_min as f64 + i as f64 * scan.angle_increment as f64;
            (!ignored).then(|| (r, b.cos(), b.sin()))
        };
        let yaw = laser_in_base.yaw.sin_cos();
        if model == LaserModel::LikelihoodFieldProb {
            // amcl's LikelihoodFieldModelProb subsamples differently: ceil(n / max_beams).
            let max_beams = self.cfg.laser_max_beams.max(1);
            let slots: Vec<Option<(f64, f64, f64)>> =
                (0..n).step_by(n.div_ceil(max_beams).max(1)).map(reading).collect();
            return self.weigh_prob(&slots, laser_in_base, yaw, range_max);
        }
        // Beams, subsampled as amcl does.
        let step = ((n.saturating_sub(1)) / self.cfg.laser_max_beams.saturating_sub(1).max(1)).max(1);
        let beams: Vec<(f64, f64, f64)> = (0..n).step_by(step).filter_map(reading).collect();
        let params = BeamParams {
            z_hit: self.cfg.laser_z_hit,
            z_short: self.cfg.laser_z_short,
            z_max: self.cfg.laser_z_max,
            z_rand: self.cfg.laser_z_rand,
            sigma_hit: self.cfg.laser_sigma_hit,
            lambda_short: self.cfg.laser_lambda_short,
        };
        let (mut total, mut prior) = (0.0, 0.0);
        for i in 0..self.particles.len() {
            let (p, w) = self.particles[i];
            let at = Self::laser_in_map(p, laser_in_base, yaw);
            let l = if model == LaserModel::Beam {
                beam::weight(&self.field, &params, at.0, at.1, at.2, at.3, &beams, range_max)
            } else {
                self.likelihood(at, &beams, range_max)
            };
            self.particles[i].1 = w * l;
            total += w * l;
            prior += w;
        }
        (total, prior, beams.len())
    }

    /// amcl's `LikelihoodFieldModelProb` over `slots` (one per subsampled beam, `None` for
    /// ignored readings): every particle's weight is multiplied by exp Σ ln pz.
    ///
    /// With `do_beamskip`, and only while the filter has [converged](Self::converged), a beam is
    /// integrated only if its endpoint lies on the map within `beam_skip_distance` of an obstacle
    /// for more than `beam_skip_threshold` of the particles; the others are skipped for every
    /// particle. If at least `beam_skip_error_threshold` of the `laser_max_beams` slots would be
    /// skipped — amcl counts slots beyond the subsampled beams and ignored readings as skipped —
    /// the filter has probably converged to a wrong pose and every beam is integrated. Deviation:
    /// in that fallback amcl also multiplies in stale per-beam values for ignored (max-range or NaN)
    /// readings; here they stay ignored.
    fn weigh_prob(
        &mut self,
        slots: &[Option<(f64, f64, f64)>],
        laser: Pose2,
        yaw: (f64, f64),
        range_max: f64,
    ) -> (f64, f64, usize) {
        let c = &self.cfg;
        let denom = 2.0 * c.laser_sigma_hit * c.laser_sigma_hit;
        let rand = c.laser_z_rand / range_max;
        let max_dist_prob = (-(self.field.max_dist * self.field.max_dist) / denom).exp();
        let (z_hit, skip_distance) = (c.laser_z_hit, c.beam_skip_distance);
        let field = &self.field;
        // pz of one beam from laser pose `at`, and whether its endpoint agrees with the map.
        let pz = |at: (f64, f64, f64, f64), (r, bc, bs): (f64, f64, f64)| {
            let (dc, ds) = (at.2 * bc - at.3 * bs, at.3 * bc + at.2 * bs);
            match field.get(at.0 + r * dc, at.1 + r * ds) {
                Some(z) => (z_hit * (-(z * z) / denom).exp() + rand, z < skip_distance),
                None => (z_hit * max_dist_prob + rand, false),
            }
        };
        let (mut total, mut prior) = (0.0, 0.0);
        if !(c.do_beamskip && self.converged) || slots.is_empty() {
            for s in &mut self.particles {
                let at = Self::laser_in_map(s.0, laser, yaw);
                let log_p: f64 = slots.iter().flatten().map(|&b| pz(at, b).0.ln()).sum();
                prior += s.1;
                s.1 *= log_p.exp();
                total += s.1;
            }
            return (total, prior, slots.iter().flatten().count());
        }
        let (nb, np) = (slots.len(), self.particles.len());
        let mut temp = vec![0.0; nb * np];
        let mut agree = vec![0usize; nb];
        for (s, row) in self.particles.iter().zip(temp.chunks_mut(nb.max(1))) {
            let at = Self::laser_in_map(s.0, laser, yaw);
            for (b, slot) in slots.iter().enumerate() {
                if let Some(beam) = *slot {
                    let (p, ok) = pz(at, beam);
                    row[b] = p;
                    agree[b] += ok as usize;
                }
            }
        }
        let max_beams = c.laser_max_beams.max(nb);
        let integrate: Vec<bool> = agree.iter().map(|&a| a as f64 / np.max(1) as f64 > c.beam_skip_threshold).collect();
        let skipped = max_beams - nb + integrate.iter().filter(|&&i| !i).count();
        let all = skipped as f64 >= max_beams as f64 * c.beam_skip_error_threshold;
        let used: Vec<bool> = slots.iter().zip(&integrate).map(|(s, &i)| s.is_some() && (all || i)).collect();
        for (s, row) in self.particles.iter_mut().zip(temp.chunks(nb.max(1))) {
            let log_p: f64 = row.iter().zip(&used).filter(|(_, &u)| u).map(|(p, _)| p.ln()).sum();
            prior += s.1;
            s.1 *= log_p.exp();
            total += s.1;
        }
        (total, prior, used.iter().filter(|&&u| u).count())
    }

    /// The configuration.
    pub fn config(&self) -> &AmclConfig {
        &self.cfg
    }

    /// A laser scan with the odometry pose at its time and the laser's mounting pose on the base.
    /// Returns whether the filter updated (amcl updates after `update_min_d` / `update_min_a` of
    /// motion, or when asked).
    pub fn on_scan(&mut self, scan: &LaserScan, laser_in_base: Pose2, odom: Pose2) -> bool {
        let Some(old) = self.odom_at_update else {
            self.odom_at_update = Some(odom);
            return false;
        };
        let moved = (odom.x - old.x).hypot(odom.y - old.y) >= self.cfg.update_min_d
            || normalize_angle(odom.yaw - old.yaw).abs() >= self.cfg.update_min_a;
        if !moved && !self.force_update {
            return false;
        }
        self.force_update = false;
        self.seed_scan = (self.field_beams(scan), laser_in_base, scan.range_max as f64);
        if moved {
            let (model, a) = (self.cfg.odom_model, self.cfg.odom_alpha);
            for i in 0..self.particles.len() {
                let p = self.particles[i].0;
                self.particles[i].0 = sample(model, a, p, old, odom, &mut self.rng);
            }
        }
        if self.seed_pending {
            // after the motion update: the seeds are drawn for this scan's pose
            self.seed_pending = false;
            let n = self.particles.len();
            let w = 1.0 / n.max(1) as f64;
            self.particles = (0..n).map(|_| (self.guided_free_pose(), w)).collect();
            self.update_converged();
        }
        let (total, prior, beams) = self.weigh(scan, laser_in_base);
        if total > 0.0 {
            // The weighted mean likelihood per beam (amcl divides the weight sum by the particle
            // count, so its averages jump whenever KLD-sampling changes the count and recovery
            // triggers or not for that reason alone): for the summing models (1 + Σ pz³) the
            // mean over the beams, for the product (likelihood_field_prob) the geometric mean —
            // amcl's averages of products fall by orders of magnitude with a few bad beams.
            let mean = total / prior.max(f64::MIN_POSITIVE);
            let b = beams.max(1) as f64;
            let w_avg =
                if self.cfg.laser_model == LaserModel::LikelihoodFieldProb { (mean.ln() / b).exp() } else { mean / b };
            for s in &mut self.particles {
                s.1 /= total;
            }
            if self.w_slow == 0.0 {
                self.w_slow = w_avg;
            } else {
                self.w_slow += self.cfg.recovery_alpha_slow * (w_avg - self.w_slow);
            }
            if self.w_fast == 0.0 {
                self.w_fast = w_avg;
            } else {
                self.w_fast += self.cfg.recovery_alpha_fast * (w_avg - self.w_fast);
            }
        } else {
            let w = 1.0 / self.particles.len() as f64;
            self.particles.iter_mut().for_each(|s| s.1 = w);
        }
        self.update_estimate();
        self.updates += 1;
        if self.updates % self.cfg.resample_interval == 0 {
            self.resample();
        }
        self.odom_at_update = Some(odom);
        true
    }
}
