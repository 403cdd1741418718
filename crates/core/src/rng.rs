//! Seeded randomness, reproducible bit for bit across runs and thread counts:
//! one ChaCha8 stream per seed (`StdRng` is not stable across rand versions).

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

pub use rand::rngs::ChaCha8Rng as Rng;

/// The generator for one seed (one trial, one campaign).
pub fn seeded(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Uniform in [lo, hi).
pub fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// Standard normal by Box-Muller (no extra crate; two uniforms per draw keeps the
/// stream position simple to reason about).
pub fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // 1 - u in (0, 1] so the log is finite.
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// An independent seed for stream `stream` of a campaign seeded with `seed` (splitmix64),
/// so that adding draws to one stream never shifts another.
pub fn stream_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed.wrapping_add(stream.wrapping_mul(0x9E37_79B9_7F4A_7C15)).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream() {
        let a: Vec<f64> = (0..5)
            .map({
                let mut r = seeded(42);
                move |_| normal(&mut r)
            })
            .collect();
        let mut r = seeded(42);
        let b: Vec<f64> = (0..5).map(|_| normal(&mut r)).collect();
        assert_eq!(a, b);
    }

    #[test]
    fn normal_has_unit_variance() {
        let mut r = seeded(1);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| normal(&mut r)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.03, "{mean}");
        assert!((var - 1.0).abs() < 0.05, "{var}");
    }
}
