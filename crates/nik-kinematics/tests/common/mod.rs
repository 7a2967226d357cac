//! Helpers shared by this crate's integration tests (`mod common;`): the
//! seeded random numbers and the robots and URDF fixtures they load.
//!
//! `tests/dh_golden.rs` keeps its own copy of the generator on purpose: it
//! uses only the API of commit b3c4c07, so it can be run there unchanged.
// Each test binary compiles this file and uses a subset of it.
#![allow(dead_code)]

use std::path::PathBuf;

use nik_kinematics::{Chain, Kinematics, Robot, preset};

/// The workspace root (where `robots/` is).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A file in this crate's `tests/fixtures`.
pub fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// Both presets and both example robot files.
pub fn dh_robots() -> Vec<Robot> {
    vec![
        preset("sim").unwrap(),
        preset("real").unwrap(),
        Robot::from_file(&root().join("robots/desk-arm.toml")).unwrap(),
        Robot::from_file(&root().join("robots/four-link.toml")).unwrap(),
    ]
}

/// The skewed test chain (`tests/fixtures/skew.urdf`).
pub fn skew() -> Chain {
    Chain::from_urdf_file(&fixture("skew.urdf"), None, None).unwrap()
}

/// nik's own six-axis arm (`robots/six-axis.urdf`).
pub fn six_axis() -> Chain {
    Chain::from_urdf_file(&root().join("robots/six-axis.urdf"), None, None).unwrap()
}

/// The Panda fixture, from its root to the link `tip`.
pub fn panda(tip: &str) -> Chain {
    Chain::from_urdf_file(&fixture("panda.urdf"), None, Some(tip)).unwrap()
}

/// SplitMix64 in [0, 1): every random step here is seeded.
pub struct Rng(pub u64);
impl Rng {
    pub fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Joints drawn uniformly inside `k`'s limits.
    pub fn within<K: Kinematics>(&mut self, k: &K) -> Vec<f64> {
        (0..k.dof())
            .map(|i| {
                let (lo, hi) = k.limits(i);
                lo + self.unit() * (hi - lo)
            })
            .collect()
    }
}
