//! The DH fast path keeps its exact numbers: FK, the positional Jacobian,
//! batch FK and the position DLS of both presets and both example robot
//! files, at seeded random joints, hashed bit for bit. The expected hashes
//! were computed by this same file on commit b3c4c07 (before the general
//! joint model and the pose solvers); a change in any last bit fails here.
//! This file uses only the API that existed then.

use nik_kinematics::{Dls, DlsConfig, Robot, Solver, preset};

/// FNV-1a over the bits of every number.
struct Hash(u64);
impl Hash {
    fn add(&mut self, v: f64) {
        for b in v.to_bits().to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }
}

/// SplitMix64 in [0, 1) (kept here so the file stands alone).
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

fn robots() -> Vec<Robot> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    vec![
        preset("sim").unwrap(),
        preset("real").unwrap(),
        Robot::from_file(&dir.join("desk-arm.toml")).unwrap(),
        Robot::from_file(&dir.join("four-link.toml")).unwrap(),
    ]
}

fn hashes() -> Vec<(String, u64, u64)> {
    let mut out = Vec::new();
    for robot in robots() {
        let n = robot.dof();
        let mut rng = Rng(7);
        let mut fk = Hash(0xcbf2_9ce4_8422_2325);
        let mut dls_hash = Hash(0xcbf2_9ce4_8422_2325);
        let mut dls = Dls::new(&robot, DlsConfig::default());
        let mut jac = vec![0.0; 3 * n];
        let mut qs = Vec::new();
        for _ in 0..500 {
            let q: Vec<f64> = robot
                .limits()
                .map(|(lo, hi)| lo + rng.unit() * (hi - lo))
                .collect();
            for v in robot.fk(&q).unwrap() {
                fk.add(v);
            }
            for v in robot.fk_jacobian(&q, &mut jac).unwrap() {
                fk.add(v);
            }
            for &v in &jac {
                fk.add(v);
            }
            qs.extend_from_slice(&q);
            // DLS from a start up to 0.3 rad away, and from home.
            let target = robot.fk(&q).unwrap();
            let start: Vec<f64> = q
                .iter()
                .zip(robot.limits())
                .map(|(v, (lo, hi))| (v + 0.6 * (rng.unit() - 0.5)).clamp(lo, hi))
                .collect();
            for s in [&start[..], robot.home()] {
                let sol = dls.solve(target, s).unwrap();
                for &v in &sol.joints {
                    dls_hash.add(v);
                }
                dls_hash.add(sol.info.residual);
                dls_hash.add(sol.info.iterations as f64);
                dls_hash.add(sol.info.converged as u8 as f64);
            }
            // An unreachable target: the best effort is kept too.
            let far = [target[0] * 3.0, target[1] * 3.0, target[2] * 3.0];
            let sol = dls.solve(far, &start).unwrap();
            for &v in &sol.joints {
                dls_hash.add(v);
            }
            dls_hash.add(sol.info.residual);
            dls_hash.add(sol.info.iterations as f64);
        }
        let mut batch = vec![0.0; qs.len() / n * 3];
        robot.fk_batch(&qs, &mut batch).unwrap();
        for v in batch {
            fk.add(v);
        }
        out.push((robot.name().to_string(), fk.0, dls_hash.0));
    }
    out
}

#[test]
fn dh_fk_jacobian_and_dls_are_bit_identical_to_b3c4c07() {
    let got = hashes();
    for (name, fk, dls) in &got {
        println!("(\"{name}\", {fk:#018x}, {dls:#018x}),");
    }
    let want: &[(&str, u64, u64)] = &GOLDEN;
    for ((name, fk, dls), (wname, wfk, wdls)) in got.iter().zip(want) {
        assert_eq!(name, wname);
        assert_eq!(fk, wfk, "{name}: FK / Jacobian / batch bits changed");
        assert_eq!(dls, wdls, "{name}: DLS bits changed");
    }
    assert_eq!(got.len(), want.len());
}

/// Printed by this test on commit b3c4c07.
const GOLDEN: [(&str, u64, u64); 4] = [
    ("sim", 0xe8cb6eb4ed0b3006, 0xf56418c2fadd4a1a),
    ("real", 0x707447a01f116875, 0x18afd6d3308d2a76),
    ("desk-arm", 0x974c8e98f59db5a4, 0x78b30814d3feadbe),
    ("four-link", 0x9483fffe1dda16ee, 0x798b624f442df951),
];
