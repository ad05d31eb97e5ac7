//! Maps keyed by LAMMPS atom tags, which the coupling fills and reads for every grain at every CFD step.
//!
//! Tags are positive integers LAMMPS gives out, not keys an adversary picks, so the standard library's
//! flooding-resistant SipHash costs more than it buys here: the tag is hashed by one multiplication by 2^64 / phi
//! (Fibonacci hashing), which spreads consecutive tags over the whole table.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A hash map from atom tags.
pub type TagMap<V> = HashMap<i32, V, BuildHasherDefault<TagHasher>>;

/// The hasher of [`TagMap`].
#[derive(Clone, Copy, Default)]
pub struct TagHasher(u64);

const FIBONACCI: u64 = 0x9E37_79B9_7F4A_7C15;

impl Hasher for TagHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(FIBONACCI);
        }
    }
    fn write_i32(&mut self, tag: i32) {
        self.0 = (self.0 ^ u64::from(tag as u32)).wrapping_mul(FIBONACCI);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Consecutive tags land in distinct buckets of a table their size: no more collisions than chance.
    #[test]
    fn consecutive_tags_spread_over_the_table() {
        let n = 1 << 16;
        let buckets = n as u64;
        let mut used = vec![false; n];
        for tag in 1..=n as i32 {
            let mut h = TagHasher::default();
            h.write_i32(tag);
            used[(h.finish() >> 48) as usize % buckets as usize] = true;
        }
        let filled = used.iter().filter(|u| **u).count() as f64 / n as f64;
        // n keys thrown at random into n buckets fill 1 − 1/e = 63% of them
        assert!(filled > 0.6, "{filled}");
    }
}
