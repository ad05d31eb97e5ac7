//! Deterministic pseudo-random numbers for the tests and benchmarks (splitmix64), so that they need no crate
//! and scripts/bench-smoothing can rebuild the benchmark's field in Python.

/// A sequence of numbers in [0, 1) from `seed` (splitmix64, 53 bits per number).
pub fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}
