//! Fuzz: damaged model files (.nikm: safetensors with the `nik` metadata
//! JSON) fed to `Model::from_bytes`. Raw byte damage, hostile numbers in
//! the metadata (robot, layer sizes, normalisation, training) and in the
//! safetensors header (shapes, offsets), re-framed so they reach the
//! validation, and poisoned weights. No panic; a refusal carries a
//! message naming the file; a model that loads has only finite numbers and
//! answers finite joints.

#[path = "../../nik-kinematics/tests/fuzz_common/mod.rs"]
mod fuzz_common;

use std::sync::OnceLock;

use fuzz_common::{apply, config, mutations, text_mutations};
use nik_infer::{Activation, Model, OutputMode};
use proptest::prelude::*;

const SRC: &str = "fuzz.nikm";

/// Valid model files: (bytes) for the sim arm and the 4-joint arm.
fn seeds() -> &'static Vec<Vec<u8>> {
    static SEEDS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let four =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/four-link.toml");
        let robots = [
            nik_kinematics::preset("sim").unwrap(),
            nik_kinematics::Robot::from_file(&four).unwrap(),
        ];
        robots
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let mut m = nik_infer::testing::random_model(
                    r,
                    &[8, 5],
                    Activation::ALL[i % 4],
                    OutputMode::ALL[i % 2],
                    7 + i as u64,
                );
                let (training, metrics) = nik_infer::testing::sample_training(&m);
                (m.meta.training, m.meta.metrics) = (Some(training), Some(metrics));
                m.to_bytes().unwrap()
            })
            .collect()
    })
}

/// (header JSON, data) of a safetensors file.
fn split(bytes: &[u8]) -> (serde_json::Value, Vec<u8>) {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    (header, bytes[8 + n..].to_vec())
}

/// A safetensors file from a header (as text) and data, framed correctly.
fn frame(header: &[u8], data: &[u8]) -> Vec<u8> {
    let mut h = header.to_vec();
    while !h.len().is_multiple_of(8) {
        h.push(b' ');
    }
    let mut out = (h.len() as u64).to_le_bytes().to_vec();
    out.extend(h);
    out.extend(data);
    out
}

fn check(bytes: &[u8], what: &str) -> Result<(), TestCaseError> {
    match Model::from_bytes(bytes, SRC) {
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(!msg.trim().is_empty(), "{what}: empty message");
            prop_assert!(msg.contains(SRC), "{what}: `{msg}` does not name the file");
        }
        Ok(m) => {
            for (k, l) in m.layers.iter().enumerate() {
                prop_assert!(
                    l.weight.iter().chain(&l.bias).all(|v| v.is_finite()),
                    "{what}: layer {k} holds a non-finite weight"
                );
            }
            let n = &m.meta.normalisation;
            for (name, v) in [
                ("input_mean", &n.input_mean),
                ("input_std", &n.input_std),
                ("output_mean", &n.output_mean),
                ("output_std", &n.output_std),
            ] {
                prop_assert!(v.iter().all(|x| x.is_finite()), "{what}: {name} {v:?}");
            }
            prop_assert!(
                n.input_std.iter().chain(&n.output_std).all(|s| *s > 0.0),
                "{what}: a zero or negative std"
            );
            let robot = m.robot();
            let home = robot.home().to_vec();
            let p = robot.fk(&home).unwrap();
            prop_assert!(p.iter().all(|v| v.is_finite()), "{what}: FK of home {p:?}");
            let mut x = p.to_vec();
            x.extend(&home);
            let y = m.forward_reference(&x);
            prop_assert!(
                y.iter().all(|v| v.is_finite()),
                "{what}: the network answers {y:?} at home"
            );
        }
    }
    Ok(())
}

/// Where the damage goes.
#[derive(Debug, Clone, Copy)]
enum Target {
    Bytes,
    Metadata,
    Header,
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn damaged_model_files_are_refused_or_sane(
        which in 0..2usize,
        target in prop_oneof![Just(Target::Bytes), Just(Target::Metadata), Just(Target::Header)],
        raw in mutations(),
        text in text_mutations(),
    ) {
        let seed = &seeds()[which];
        let bytes = match target {
            Target::Bytes => apply(seed, &raw),
            Target::Metadata => {
                let (mut header, data) = split(seed);
                let meta = header["__metadata__"]["nik"].as_str().unwrap().to_string();
                let bad = String::from_utf8_lossy(&apply(meta.as_bytes(), &text)).into_owned();
                header["__metadata__"]["nik"] = serde_json::Value::String(bad);
                frame(serde_json::to_string(&header).unwrap().as_bytes(), &data)
            }
            Target::Header => {
                let (mut header, data) = split(seed);
                let meta = header["__metadata__"].take();
                header.as_object_mut().unwrap().remove("__metadata__");
                let text_h = serde_json::to_string(&header).unwrap();
                let bad = apply(text_h.as_bytes(), &text);
                // Put the (intact) metadata back if the damaged header is still an object.
                let bad = match serde_json::from_slice::<serde_json::Value>(&bad) {
                    Ok(serde_json::Value::Object(mut o)) => {
                        o.insert("__metadata__".into(), meta);
                        serde_json::to_vec(&o).unwrap()
                    }
                    _ => bad,
                };
                frame(&bad, &data)
            }
        };
        check(&bytes, &format!("{target:?} {raw:?} {text:?}"))?;
    }

    #[test]
    fn poisoned_weights_are_refused(
        which in 0..2usize,
        at in prop::collection::vec(any::<usize>(), 1..4),
        value in prop::sample::select(vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MAX, 3e38f32, 1e-45f32, -0.0f32]),
    ) {
        let seed = &seeds()[which];
        let (header, mut data) = split(seed);
        for a in &at {
            let k = (a % (data.len() / 4)) * 4;
            data[k..k + 4].copy_from_slice(&value.to_le_bytes());
        }
        let bytes = frame(serde_json::to_string(&header).unwrap().as_bytes(), &data);
        check(&bytes, &format!("weights {at:?} = {value}"))?;
    }
}
