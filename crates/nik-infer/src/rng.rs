//! The seeded generator of random models and test data: nik-rng's.

pub use nik_rng::SplitMix64;
