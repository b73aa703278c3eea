//! Random samples shared by the particle filter, its motion models and the simulator. The
//! sequence a seeded generator yields is part of every seeded run's result: changing how a sample
//! is drawn changes every `--seed` figure.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A standard normal sample (Box–Muller).
pub fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.gen::<f64>().max(1e-300);
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_seeded_sequence_is_box_muller_on_two_uniforms() {
        let mut a = ChaCha8Rng::seed_from_u64(7);
        let mut b = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..100 {
            let (u1, u2): (f64, f64) = (b.gen::<f64>().max(1e-300), b.gen());
            let want = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
            assert_eq!(gaussian(&mut a).to_bits(), want.to_bits());
        }
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| gaussian(&mut a)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.05, "mean {mean} var {var}");
    }
}
