//! The trained head: an ensemble of small MLPs (one hidden ReLU layer) over standardised cell
//! features, each predicting two logits — hazard and slow zone. The members are trained on
//! bootstrap resamples from different seeds; their spread is the model's uncertainty.
//!
//! Hand-written rather than a deep-learning crate: the head is ~5 k weights per member, trained
//! with Adam in a few minutes, and the crates that would do it (candle, burn) take longer to build
//! on the project's 2-core machines than the whole training run.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// One MLP: `in → hidden (ReLU) → 2`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mlp {
    /// Inputs.
    pub inputs: usize,
    /// Hidden units.
    pub hidden: usize,
    /// `inputs × hidden`, row-major by input.
    pub w1: Vec<f32>,
    /// `hidden`.
    pub b1: Vec<f32>,
    /// `hidden × 2`.
    pub w2: Vec<f32>,
    /// 2.
    pub b2: Vec<f32>,
}

impl Mlp {
    fn new(inputs: usize, hidden: usize, rng: &mut ChaCha8Rng) -> Self {
        let s1 = (2.0 / inputs as f32).sqrt();
        let s2 = (1.0 / hidden as f32).sqrt();
        Self {
            inputs,
            hidden,
            w1: (0..inputs * hidden).map(|_| rng.gen_range(-1.0..1.0) * s1).collect(),
            b1: vec![0.0; hidden],
            w2: (0..hidden * 2).map(|_| rng.gen_range(-1.0..1.0) * s2).collect(),
            b2: vec![0.0; 2],
        }
    }

    /// Whether the shapes agree and every weight is finite.
    pub fn is_valid(&self) -> bool {
        self.w1.len() == self.inputs * self.hidden
            && self.b1.len() == self.hidden
            && self.w2.len() == self.hidden * 2
            && self.b2.len() == 2
            && self.w1.iter().chain(&self.b1).chain(&self.w2).chain(&self.b2).all(|v| v.is_finite())
    }

    fn hidden_of(&self, x: &[f32], h: &mut [f32]) {
        h.copy_from_slice(&self.b1);
        for (i, &xi) in x.iter().enumerate() {
            if xi != 0.0 {
                let w = &self.w1[i * self.hidden..(i + 1) * self.hidden];
                h.iter_mut().zip(w).for_each(|(a, b)| *a += xi * b);
            }
        }
        h.iter_mut().for_each(|a| *a = a.max(0.0));
    }

    /// The two logits of standardised input `x`.
    pub fn forward(&self, x: &[f32], h: &mut Vec<f32>) -> [f32; 2] {
        h.resize(self.hidden, 0.0);
        self.hidden_of(x, h);
        let mut o = [self.b2[0], self.b2[1]];
        for (j, &hj) in h.iter().enumerate() {
            o[0] += hj * self.w2[j * 2];
            o[1] += hj * self.w2[j * 2 + 1];
        }
        o
    }
}

/// A training sample: standardised later; a label may be missing (`None`: not learned from).
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Raw features.
    pub x: Vec<f32>,
    /// Hazard (true) or traversable (false).
    pub hazard: Option<bool>,
    /// Slow zone or not.
    pub slow: Option<bool>,
}

/// Training settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainConfig {
    /// Ensemble members (default: 3).
    pub members: usize,
    /// Hidden units (default: 32).
    pub hidden: usize,
    /// Passes over the data (default: 12).
    pub epochs: usize,
    /// Adam step (default: 2e-3).
    pub learning_rate: f32,
    /// L2 weight decay (default: 1e-4).
    pub weight_decay: f32,
    /// Seed.
    pub seed: u64,
    /// Weight positive labels up toward the negatives' count (square root of the ratio, at most
    /// 50) (default: false: probabilities stay calibrated to the data's base rate).
    pub balance: bool,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self { members: 3, hidden: 32, epochs: 12, learning_rate: 2e-3, weight_decay: 1e-4, seed: 1, balance: false }
    }
}

/// The trained head.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ensemble {
    /// Per-input mean (standardisation).
    pub mean: Vec<f32>,
    /// Per-input standard deviation (standardisation, ≥ 1e-3).
    pub std: Vec<f32>,
    /// The members.
    pub members: Vec<Mlp>,
}

/// What the ensemble says about one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellPrediction {
    /// Mean hazard probability of the members.
    pub hazard: f32,
    /// Mean slow-zone probability.
    pub slow: f32,
    /// Standard deviation of the members' hazard probabilities.
    pub hazard_spread: f32,
}

fn sigmoid(l: f32) -> f32 {
    1.0 / (1.0 + (-l).exp())
}

impl Ensemble {
    /// Whether the shapes agree (`inputs` features) and every value is finite.
    pub fn is_valid(&self, inputs: usize) -> bool {
        self.mean.len() == inputs
            && self.std.len() == inputs
            && !self.members.is_empty()
            && self.mean.iter().chain(&self.std).all(|v| v.is_finite())
            && self.std.iter().all(|&s| s > 0.0)
            && self.members.iter().all(|m| m.inputs == inputs && m.is_valid())
    }

    fn standardise(&self, x: &[f32], out: &mut Vec<f32>) {
        out.clear();
        out.extend(x.iter().zip(&self.mean).zip(&self.std).map(|((v, m), s)| (v - m) / s));
    }

    /// Predicts one cell from its raw features.
    pub fn predict(&self, x: &[f32]) -> CellPrediction {
        let (mut z, mut h) = (Vec::new(), Vec::new());
        self.predict_with(x, &mut z, &mut h)
    }

    /// [`Ensemble::predict`] reusing scratch buffers.
    pub fn predict_with(&self, x: &[f32], z: &mut Vec<f32>, h: &mut Vec<f32>) -> CellPrediction {
        self.standardise(x, z);
        let n = self.members.len() as f32;
        let (mut ph, mut ph2, mut ps) = (0f32, 0f32, 0f32);
        for m in &self.members {
            let o = m.forward(z, h);
            let p = sigmoid(o[0]);
            ph += p;
            ph2 += p * p;
            ps += sigmoid(o[1]);
        }
        let mean = ph / n;
        CellPrediction { hazard: mean, slow: ps / n, hazard_spread: (ph2 / n - mean * mean).max(0.0).sqrt() }
    }

    /// Trains an ensemble on `samples` (each with `inputs` features). Positive labels are
    /// weighted up when `cfg.balance` is set.
    pub fn train(samples: &[Sample], inputs: usize, cfg: &TrainConfig) -> Ensemble {
        let n = samples.len().max(1) as f64;
        let mut mean = vec![0f64; inputs];
        let mut sq = vec![0f64; inputs];
        for s in samples {
            for (k, &v) in s.x.iter().enumerate().take(inputs) {
                mean[k] += v as f64;
                sq[k] += (v as f64) * (v as f64);
            }
        }
        let mean: Vec<f32> = mean.iter().map(|m| (m / n) as f32).collect();
        let std: Vec<f32> = sq
            .iter()
            .zip(&mean)
            .map(|(s, &m)| ((s / n - (m as f64).powi(2)).max(0.0).sqrt() as f32).max(1e-3))
            .collect();
        let mut ens = Ensemble { mean, std, members: Vec::new() };
        let z: Vec<Vec<f32>> = samples
            .iter()
            .map(|s| {
                let mut out = Vec::new();
                ens.standardise(&s.x, &mut out);
                out
            })
            .collect();
        let pos_weight = |f: &dyn Fn(&Sample) -> Option<bool>| {
            let (p, q) =
                samples.iter().filter_map(f).fold((0usize, 0usize), |(p, q), l| (p + l as usize, q + !l as usize));
            if p == 0 || !cfg.balance {
                1.0
            } else {
                (q as f32 / p as f32).sqrt().clamp(1.0, 50.0)
            }
        };
        let weights = [pos_weight(&|s| s.hazard), pos_weight(&|s| s.slow)];
        for m in 0..cfg.members.max(1) {
            let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed.wrapping_mul(7919).wrapping_add(m as u64));
            let mut mlp = Mlp::new(inputs, cfg.hidden.max(1), &mut rng);
            let boot: Vec<usize> = (0..samples.len()).map(|_| rng.gen_range(0..samples.len().max(1))).collect();
            train_member(&mut mlp, &z, samples, &boot, weights, cfg, &mut rng);
            ens.members.push(mlp);
        }
        ens
    }
}

struct Adam {
    m: Vec<f32>,
    v: Vec<f32>,
    t: i32,
}

impl Adam {
    fn new(n: usize) -> Self {
        Self { m: vec![0.0; n], v: vec![0.0; n], t: 0 }
    }

    fn step(&mut self, w: &mut [f32], g: &[f32], lr: f32, decay: f32, offset: usize) {
        let (b1, b2) = (0.9f32, 0.999f32);
        let c1 = 1.0 - b1.powi(self.t);
        let c2 = 1.0 - b2.powi(self.t);
        for (k, (wk, &gk)) in w.iter_mut().zip(g).enumerate() {
            let gk = gk + decay * *wk;
            let (m, v) = (&mut self.m[offset + k], &mut self.v[offset + k]);
            *m = b1 * *m + (1.0 - b1) * gk;
            *v = b2 * *v + (1.0 - b2) * gk * gk;
            *wk -= lr * (*m / c1) / ((*v / c2).sqrt() + 1e-8);
        }
    }
}

fn train_member(
    mlp: &mut Mlp,
    z: &[Vec<f32>],
    samples: &[Sample],
    order: &[usize],
    pos_weight: [f32; 2],
    cfg: &TrainConfig,
    rng: &mut ChaCha8Rng,
) {
    const BATCH: usize = 64;
    let (ni, nh) = (mlp.inputs, mlp.hidden);
    let mut order = order.to_vec();
    let mut adam = Adam::new(ni * nh + nh + nh * 2 + 2);
    let (mut gw1, mut gb1, mut gw2) = (vec![0f32; ni * nh], vec![0f32; nh], vec![0f32; nh * 2]);
    let mut h = vec![0f32; nh];
    let mut dh = vec![0f32; nh];
    let steps_total = (cfg.epochs * order.len().div_ceil(BATCH)).max(1) as f32;
    let mut step = 0f32;
    for _ in 0..cfg.epochs {
        // Fisher–Yates with the member's generator.
        for i in (1..order.len()).rev() {
            order.swap(i, rng.gen_range(0..=i));
        }
        for batch in order.chunks(BATCH) {
            gw1.iter_mut().for_each(|g| *g = 0.0);
            gb1.iter_mut().for_each(|g| *g = 0.0);
            gw2.iter_mut().for_each(|g| *g = 0.0);
            let mut gb2 = [0f32; 2];
            for &i in batch {
                let x = &z[i];
                mlp.hidden_of(x, &mut h);
                let mut o = [mlp.b2[0], mlp.b2[1]];
                for (hj, w) in h.iter().zip(mlp.w2.chunks_exact(2)) {
                    o[0] += hj * w[0];
                    o[1] += hj * w[1];
                }
                let labels = [samples[i].hazard, samples[i].slow];
                let mut d = [0f32; 2];
                for k in 0..2 {
                    if let Some(l) = labels[k] {
                        let w = if l { pos_weight[k] } else { 1.0 };
                        d[k] = w * (sigmoid(o[k]) - f32::from(u8::from(l)));
                    }
                }
                if d == [0.0, 0.0] {
                    continue;
                }
                gb2[0] += d[0];
                gb2[1] += d[1];
                for j in 0..nh {
                    gw2[j * 2] += d[0] * h[j];
                    gw2[j * 2 + 1] += d[1] * h[j];
                    dh[j] = if h[j] > 0.0 { d[0] * mlp.w2[j * 2] + d[1] * mlp.w2[j * 2 + 1] } else { 0.0 };
                }
                for (k, &xk) in x.iter().enumerate() {
                    if xk != 0.0 {
                        let g = &mut gw1[k * nh..(k + 1) * nh];
                        g.iter_mut().zip(&dh).for_each(|(a, b)| *a += xk * b);
                    }
                }
                gb1.iter_mut().zip(&dh).for_each(|(a, b)| *a += b);
            }
            let scale = 1.0 / batch.len() as f32;
            for g in gw1.iter_mut().chain(gb1.iter_mut()).chain(gw2.iter_mut()).chain(gb2.iter_mut()) {
                *g *= scale;
            }
            // Cosine decay of the step over the run.
            let lr = cfg.learning_rate * 0.5 * (1.0 + (std::f32::consts::PI * step / steps_total).cos());
            step += 1.0;
            adam.t += 1;
            let wd = cfg.weight_decay;
            adam.step(&mut mlp.w1, &gw1, lr, wd, 0);
            adam.step(&mut mlp.b1, &gb1, lr, 0.0, ni * nh);
            adam.step(&mut mlp.w2, &gw2, lr, wd, ni * nh + nh);
            adam.step(&mut mlp.b2, &gb2, lr, 0.0, ni * nh + nh + nh * 2);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn learns_a_nonlinear_rule_and_its_members_disagree_off_the_data() {
        // Hazard when |x0| > 1 (not linearly separable); slow when x1 > 0; x2 is noise.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let samples: Vec<Sample> = (0..3000)
            .map(|_| {
                let x: Vec<f32> = (0..3).map(|_| rng.gen_range(-2.0..2.0)).collect();
                Sample { hazard: Some(x[0].abs() > 1.0), slow: Some(x[1] > 0.0), x }
            })
            .collect();
        let ens = Ensemble::train(&samples, 3, &TrainConfig { epochs: 30, ..TrainConfig::default() });
        assert!(ens.is_valid(3));
        let mut right = 0;
        for s in &samples[..500] {
            let p = ens.predict(&s.x);
            right +=
                usize::from((p.hazard > 0.5) == s.hazard.unwrap()) + usize::from((p.slow > 0.5) == s.slow.unwrap());
        }
        assert!(right as f64 / 1000.0 > 0.95, "accuracy {}", right as f64 / 1000.0);
        // Members agree where the data is clear and disagree more on the boundary.
        let clear = ens.predict(&[0.0, -1.5, 0.0]);
        let edge = ens.predict(&[1.0, -1.5, 0.0]);
        assert!(clear.hazard < 0.2 && clear.slow < 0.2, "{clear:?}");
        assert!(edge.hazard_spread > clear.hazard_spread, "{edge:?} vs {clear:?}");
    }

    #[test]
    fn missing_labels_teach_nothing_and_the_shape_check_refuses_a_mismatch() {
        let samples: Vec<Sample> = (0..400)
            .map(|i| {
                let v = i as f32 / 400.0;
                Sample { x: vec![v, 1.0 - v], hazard: Some(v > 0.5), slow: None }
            })
            .collect();
        let ens = Ensemble::train(&samples, 2, &TrainConfig::default());
        assert!(ens.predict(&[0.9, 0.1]).hazard > ens.predict(&[0.1, 0.9]).hazard);
        assert!(!ens.is_valid(3));
        let mut broken = ens.clone();
        broken.members[0].w1[0] = f32::NAN;
        assert!(!broken.is_valid(2));
    }
}
