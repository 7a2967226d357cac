//! Seeds for nik: every random step takes a seed, and every seed nik
//! derives from another (a training's init/shuffle/split streams, a search
//! repeat's seed, a random model's weights) goes through this crate's
//! SplitMix64 (Steele, Lea & Flood 2014; the generator Java's
//! `SplittableRandom` and the xoshiro authors use to seed others).
//!
//! This crate depends on nothing; it must stay that way (every crate may
//! use it).

/// The golden-ratio increment of SplitMix64.
pub const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's finaliser: a bijective, well-mixing map of 64 bits.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A seed for stream `tag` of `seed` (distinct tags give unrelated
/// streams, even for consecutive seeds).
#[inline]
pub fn derive_seed(seed: u64, tag: u64) -> u64 {
    mix64(seed ^ tag.wrapping_mul(GOLDEN))
}

/// Output number `k` (1-based) of a SplitMix64 generator seeded with
/// `seed`, without running the first `k - 1`.
#[inline]
pub fn nth_output(seed: u64, k: u64) -> u64 {
    mix64(seed.wrapping_add(GOLDEN.wrapping_mul(k)))
}

/// SplitMix64: fast, and good enough for weight initialisation and test
/// data.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GOLDEN);
        mix64(self.0)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_published_splitmix64_sequence() {
        // First outputs for seed 1234567 (the reference C implementation,
        // as quoted in the xoshiro test vectors).
        let mut g = SplitMix64::new(1234567);
        let first = [
            6457827717110365317u64,
            3203168211198807973,
            9817491932198370423,
        ];
        for (k, &want) in first.iter().enumerate() {
            assert_eq!(g.next_u64(), want);
            assert_eq!(nth_output(1234567, k as u64 + 1), want);
        }
    }

    #[test]
    fn streams_differ() {
        assert_ne!(derive_seed(0, 1), derive_seed(0, 2));
        assert_ne!(derive_seed(0, 1), derive_seed(1, 1));
    }
}
