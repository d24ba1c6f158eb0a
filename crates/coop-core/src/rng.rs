//! Named random streams derived from one master seed.
//!
//! Every random number in coop comes from a [`Stream`]: a ChaCha8 generator
//! whose 256-bit key is derived from the master seed and a label path such as
//! `("cooperative", "comms", 0)`. The derivation is SplitMix64 over the FNV-1a
//! hash of the labels, so it is portable across platforms, Rust versions and
//! thread counts, and adding a stream never shifts the numbers of another.

use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};

/// A portable, seedable random stream.
#[derive(Clone, Debug)]
pub struct Stream {
    rng: ChaCha8Rng,
}

fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Stream {
    /// The stream named `label` / `index` under the master `seed`.
    pub fn derive(seed: u64, label: &str, index: u64) -> Self {
        let mut h = fnv1a(&seed.to_le_bytes(), 0xcbf2_9ce4_8422_2325);
        h = fnv1a(label.as_bytes(), h);
        h = fnv1a(&[0xff], h);
        h = fnv1a(&index.to_le_bytes(), h);
        let mut state = h;
        let mut key = [0u8; 32];
        for chunk in key.chunks_mut(8) {
            chunk.copy_from_slice(&splitmix64(&mut state).to_le_bytes());
        }
        Self {
            rng: ChaCha8Rng::from_seed(key),
        }
    }

    /// A uniform sample in [0, 1) with 53 bits of precision.
    pub fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform sample in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A uniform integer in [0, n), without modulo bias. `n` must be > 0.
    pub fn below(&mut self, n: u64) -> u64 {
        debug_assert!(n > 0);
        let zone = u64::MAX - (u64::MAX % n);
        loop {
            let v = self.rng.next_u64();
            if v < zone {
                return v % n;
            }
        }
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        p > 0.0 && self.uniform() < p
    }

    /// A point uniformly distributed in the disc of radius `r`.
    pub fn in_disc(&mut self, r: f64) -> (f64, f64) {
        if r <= 0.0 {
            return (0.0, 0.0);
        }
        let rho = r * self.uniform().sqrt();
        let phi = std::f64::consts::TAU * self.uniform();
        (rho * phi.cos(), rho * phi.sin())
    }

    /// A standard normal sample (Box-Muller; portable, no tables).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_label_same_numbers_other_label_other_numbers() {
        let a: Vec<u64> = (0..4)
            .map(|_| Stream::derive(7, "x", 1).below(1000))
            .collect();
        let mut s1 = Stream::derive(7, "x", 1);
        let mut s2 = Stream::derive(7, "x", 1);
        let mut s3 = Stream::derive(7, "x", 2);
        let mut s4 = Stream::derive(8, "x", 1);
        let v1: Vec<f64> = (0..8).map(|_| s1.uniform()).collect();
        let v2: Vec<f64> = (0..8).map(|_| s2.uniform()).collect();
        let v3: Vec<f64> = (0..8).map(|_| s3.uniform()).collect();
        let v4: Vec<f64> = (0..8).map(|_| s4.uniform()).collect();
        assert_eq!(v1, v2);
        assert_ne!(v1, v3);
        assert_ne!(v1, v4);
        assert!(a.iter().all(|&x| x < 1000));
        assert!(v1.iter().all(|&x| (0.0..1.0).contains(&x)));
    }

    #[test]
    fn below_is_roughly_uniform() {
        let mut s = Stream::derive(1, "u", 0);
        let mut counts = [0u32; 3];
        for _ in 0..30_000 {
            counts[s.below(3) as usize] += 1;
        }
        for c in counts {
            assert!((9_500..10_500).contains(&c), "{counts:?}");
        }
    }
}
