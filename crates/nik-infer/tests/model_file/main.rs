//! The model file: round trips, and clean errors (never panics) for every
//! kind of damage, each naming the file and the tensor or field; the
//! format versions in `versions`.

#[path = "../common/mod.rs"]
mod common;
mod versions;

use std::collections::HashMap;
use std::path::Path;

use nik_infer::{
    Activation, ColdStartMeta, Dense, FORMAT_VERSION, Model, ModelError, OLDEST_FORMAT_VERSION,
    OutputMode, SplitMix64, Target, bias_name, weight_name,
};
use nik_kinematics::preset;
use safetensors::{Dtype, SafeTensors, View};
use serde_json::{Value, json};

const SRC: &str = "damaged.nikm";

fn sample() -> Model {
    let robot = preset("sim").unwrap();
    let mut m = nik_infer::testing::random_model(
        &robot,
        &[16, 8],
        Activation::Swish,
        OutputMode::Residual,
        11,
    );
    let (training, metrics) = nik_infer::testing::sample_training(&m);
    (m.meta.training, m.meta.metrics) = (Some(training), Some(metrics));
    m
}

fn err_of(bytes: &[u8]) -> ModelError {
    match Model::from_bytes(bytes, SRC) {
        Ok(_) => panic!("damaged file was accepted"),
        Err(e) => e,
    }
}

/// Asserts the error names the file and contains every needle.
fn assert_err(e: &ModelError, needles: &[&str]) {
    let msg = e.to_string();
    assert!(msg.contains(SRC), "error does not name the file: {msg}");
    for n in needles {
        assert!(msg.contains(n), "error lacks `{n}`: {msg}");
    }
}

/// A tensor for hand-made files.
struct T {
    dtype: Dtype,
    shape: Vec<usize>,
    data: Vec<u8>,
}

impl View for &T {
    fn dtype(&self) -> Dtype {
        self.dtype
    }
    fn shape(&self) -> &[usize] {
        &self.shape
    }
    fn data(&self) -> std::borrow::Cow<'_, [u8]> {
        (&self.data[..]).into()
    }
    fn data_len(&self) -> usize {
        self.data.len()
    }
}

fn f32_tensor(shape: &[usize], values: &[f32]) -> T {
    T {
        dtype: Dtype::F32,
        shape: shape.to_vec(),
        data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
    }
}

/// The tensors of a model, by name, for editing.
fn tensors_of(m: &Model) -> Vec<(String, T)> {
    m.layers
        .iter()
        .enumerate()
        .flat_map(|(k, l)| {
            [
                (
                    weight_name(k),
                    f32_tensor(&[l.outputs, l.inputs], &l.weight),
                ),
                (bias_name(k), f32_tensor(&[l.outputs], &l.bias)),
            ]
        })
        .collect()
}

fn meta_of(m: &Model) -> Value {
    serde_json::to_value(&m.meta).unwrap()
}

/// A safetensors file from parts (metadata `None` = no `__metadata__`).
fn build(tensors: &[(String, T)], metadata: Option<HashMap<String, String>>) -> Vec<u8> {
    safetensors::serialize(tensors.iter().map(|(n, t)| (n.as_str(), t)), metadata).unwrap()
}

fn build_with_meta(tensors: &[(String, T)], meta: &Value) -> Vec<u8> {
    build(
        tensors,
        Some(HashMap::from([("nik".to_string(), meta.to_string())])),
    )
}

#[test]
fn save_load_round_trips_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let mut seed = 0;
    for robot in common::robots() {
        for act in Activation::ALL {
            for mode in Target::Position.output_modes().iter().copied() {
                seed += 1;
                let model = nik_infer::testing::random_model(&robot, &[7, 33], act, mode, seed);
                let path = dir.path().join(format!("m{seed}.nikm"));
                model.save(&path).unwrap();
                let back = Model::load(&path).unwrap();
                assert_eq!(back, model);
            }
        }
    }
    let m = sample();
    let p = dir.path().join("any name works.bin");
    m.save(&p).unwrap();
    assert_eq!(Model::load(&p).unwrap(), m);
}

#[test]
fn the_file_is_plain_safetensors_with_the_documented_layout() {
    // Read back with the safetensors crate and serde_json directly, not
    // through Model::load.
    let m = sample();
    let bytes = m.to_bytes().unwrap();
    let st = SafeTensors::deserialize(&bytes).unwrap();
    let mut names = st.names();
    names.sort();
    assert_eq!(
        names,
        [
            "layers.0.bias",
            "layers.0.weight",
            "layers.1.bias",
            "layers.1.weight",
            "layers.2.bias",
            "layers.2.weight"
        ]
    );
    for (k, l) in m.layers.iter().enumerate() {
        let w = st.tensor(&weight_name(k)).unwrap();
        assert_eq!(w.dtype(), Dtype::F32);
        assert_eq!(w.shape(), [l.outputs, l.inputs]);
        // Row-major, little-endian: element [o, i] at byte 4 (o * inputs + i).
        let (o, i) = (l.outputs - 1, l.inputs / 2);
        let at = 4 * (o * l.inputs + i);
        let v = f32::from_le_bytes(w.data()[at..at + 4].try_into().unwrap());
        assert_eq!(v, l.weight[o * l.inputs + i]);
        assert_eq!(st.tensor(&bias_name(k)).unwrap().shape(), [l.outputs]);
    }
    let (_, header) = SafeTensors::read_metadata(&bytes).unwrap();
    let meta = header.metadata().as_ref().unwrap();
    assert_eq!(meta.len(), 1);
    let json: Value = serde_json::from_str(&meta["nik"]).unwrap();
    assert_eq!(json["format_version"], FORMAT_VERSION);
    assert_eq!(json["layer_sizes"], json!([6, 16, 8, 3]));
    assert_eq!(json["activation"], "swish");
    assert_eq!(json["output_mode"], "residual");
    assert_eq!(json["robot"]["name"], "sim");
    assert_eq!(json["training"]["optimizer"], "adam");
    assert_eq!(json["nik_version"], env!("CARGO_PKG_VERSION"));
}

#[test]
fn save_is_atomic_and_refuses_invalid_models() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.nikm");
    let m = sample();
    m.save(&path).unwrap();
    let mut m2 = nik_infer::testing::random_model(
        m.robot(),
        &[4],
        Activation::Relu,
        OutputMode::Absolute,
        2,
    );
    m2.save(&path).unwrap(); // replaces
    assert_eq!(Model::load(&path).unwrap(), m2);
    // An invalid model is refused and the old file stays.
    m2.layers[0].weight[3] = f32::NAN;
    let e = m2.save(&path).unwrap_err();
    assert!(e.to_string().contains("layers.0.weight"), "{e}");
    assert!(e.to_string().contains("model.nikm"), "{e}");
    m2.layers[0].weight[3] = 0.5;
    assert_ne!(Model::load(&path).unwrap(), m2);
    let entries: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(entries.len(), 1, "temporary files left behind");
    // Unwritable destination: a clean error naming it.
    let bad = dir.path().join("no such dir").join("m.nikm");
    let e = m.save(&bad).unwrap_err();
    assert!(
        matches!(&e, ModelError::Fs(f) if f.kind() == std::io::ErrorKind::NotFound)
            && e.to_string().contains("no such dir"),
        "{e}"
    );
}

#[test]
fn missing_file_error_names_it() {
    let e = Model::load(Path::new("/nonexistent/dir/x.nikm")).unwrap_err();
    assert!(matches!(e, ModelError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/dir/x.nikm"), "{e}");
}

#[test]
fn every_truncation_is_a_clean_error() {
    let bytes = sample().to_bytes().unwrap();
    let n = bytes.len();
    let header_len = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    // Everything around the header boundaries and the end, plus a stride
    // through the rest.
    let mut lengths: Vec<usize> = (0..=20).collect();
    lengths.extend((header_len.saturating_sub(20))..(header_len + 30).min(n));
    lengths.extend((n - 70)..n);
    lengths.extend((0..n).step_by(37));
    for len in lengths {
        let e = err_of(&bytes[..len]);
        assert_err(&e, &[]);
        assert!(
            matches!(e, ModelError::Format { .. }),
            "truncation to {len} gave {e}"
        );
    }
    // On disk too: the error names the path.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("cut.nikm");
    std::fs::write(&p, &bytes[..n / 2]).unwrap();
    let e = Model::load(&p).unwrap_err();
    assert!(
        e.to_string().contains("cut.nikm") && e.to_string().contains("truncated"),
        "{e}"
    );
}

#[test]
fn random_byte_damage_never_panics_and_never_loads_an_invalid_model() {
    let m = sample();
    let bytes = m.to_bytes().unwrap();
    let mut rng = SplitMix64::new(99);
    let header_end = 8 + u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let mut rejected = 0;
    let trials = 600;
    for t in 0..trials {
        let mut b = bytes.clone();
        // Half the flips in the header (JSON), half anywhere.
        let at = if t % 2 == 0 {
            (rng.next_u64() as usize) % header_end
        } else {
            (rng.next_u64() as usize) % b.len()
        };
        b[at] ^= 1 << (rng.next_u64() % 8);
        match Model::from_bytes(&b, SRC) {
            Ok(loaded) => {
                // Harmless damage (e.g. a digit of a weight, a letter of
                // the robot's name): whatever loads must be valid.
                loaded.validate().unwrap();
            }
            Err(e) => {
                assert_err(&e, &[]);
                rejected += 1;
            }
        }
    }
    assert!(
        rejected > trials / 4,
        "only {rejected} of {trials} damaged files rejected"
    );
}

#[test]
fn flipped_header_length_is_a_clean_error() {
    let bytes = sample().to_bytes().unwrap();
    for (at, v) in [(7usize, 0xffu8), (0, 0x00), (3, 0x01)] {
        let mut b = bytes.clone();
        b[at] = v;
        assert_err(&err_of(&b), &["not a valid safetensors file"]);
    }
    let mut b = bytes.clone();
    let len = u64::from_le_bytes(b[..8].try_into().unwrap()) + 1;
    b[..8].copy_from_slice(&len.to_le_bytes());
    assert_err(&err_of(&b), &[]);
    // A header that is not UTF-8 / not JSON.
    let mut b = bytes.clone();
    b[8] = 0xff;
    assert_err(&err_of(&b), &["not a valid safetensors file"]);
    let mut b = bytes;
    b[8] = b'[';
    assert_err(&err_of(&b), &[]);
}

#[test]
fn non_finite_weights_and_biases_name_the_tensor() {
    let m = sample();
    for (k, is_bias, bad) in [
        (1usize, false, f32::NAN),
        (0, true, f32::INFINITY),
        (2, false, f32::NEG_INFINITY),
    ] {
        let mut tensors = tensors_of(&m);
        let name = if is_bias {
            bias_name(k)
        } else {
            weight_name(k)
        };
        let t = &mut tensors.iter_mut().find(|(n, _)| *n == name).unwrap().1;
        t.data[4..8].copy_from_slice(&bad.to_le_bytes());
        let e = err_of(&build_with_meta(&tensors, &meta_of(&m)));
        assert_err(&e, &[&name, "finite"]);
    }
    // The same checks for models built in memory.
    let mut bad = m.clone();
    bad.layers[1].bias[0] = f32::NAN;
    let e = bad.validate().unwrap_err();
    assert!(e.to_string().contains("layers.1.bias"), "{e}");
}

#[test]
fn missing_extra_retyped_and_reshaped_tensors_are_named() {
    let m = sample();
    let meta = meta_of(&m);

    let mut t = tensors_of(&m);
    t.retain(|(n, _)| n != "layers.2.bias");
    assert_err(
        &err_of(&build_with_meta(&t, &meta)),
        &["layers.2.bias", "missing"],
    );

    let mut t = tensors_of(&m);
    t.push(("layers.3.weight".into(), f32_tensor(&[1], &[0.0])));
    assert_err(
        &err_of(&build_with_meta(&t, &meta)),
        &["layers.3.weight", "unexpected"],
    );

    let mut t = tensors_of(&m);
    t.push(("optimizer_state".into(), f32_tensor(&[2], &[0.0, 1.0])));
    assert_err(
        &err_of(&build_with_meta(&t, &meta)),
        &["optimizer_state", "unexpected"],
    );

    let mut t = tensors_of(&m);
    let w0 = &mut t
        .iter_mut()
        .find(|(n, _)| n == "layers.0.weight")
        .unwrap()
        .1;
    w0.dtype = Dtype::F64;
    w0.shape = vec![16, 3];
    assert_err(
        &err_of(&build_with_meta(&t, &meta)),
        &["layers.0.weight", "F64"],
    );

    // Transposed weights: right element count, wrong shape.
    let mut t = tensors_of(&m);
    let w1 = &mut t
        .iter_mut()
        .find(|(n, _)| n == "layers.1.weight")
        .unwrap()
        .1;
    w1.shape = vec![16, 8];
    assert_err(
        &err_of(&build_with_meta(&t, &meta)),
        &["layers.1.weight", "[16, 8]", "[8, 16]"],
    );
}

#[test]
fn layers_that_do_not_chain_are_rejected() {
    let m = sample();
    // layer_sizes says 6 -> 16 -> 8 -> 3, tensors say 6 -> 16 -> 12 -> 3.
    let mut t = tensors_of(&m);
    t.retain(|(n, _)| !n.starts_with("layers.1.") && !n.starts_with("layers.2."));
    t.push(("layers.1.weight".into(), f32_tensor(&[12, 16], &[0.1; 192])));
    t.push(("layers.1.bias".into(), f32_tensor(&[12], &[0.0; 12])));
    t.push(("layers.2.weight".into(), f32_tensor(&[3, 12], &[0.1; 36])));
    t.push(("layers.2.bias".into(), f32_tensor(&[3], &[0.0; 3])));
    assert_err(
        &err_of(&build_with_meta(&t, &meta_of(&m))),
        &["layers.1.weight", "shape"],
    );
    // In memory: a layer whose sizes disagree with layer_sizes.
    let mut bad = m.clone();
    bad.layers[1] = Dense {
        inputs: 16,
        outputs: 12,
        weight: vec![0.0; 192],
        bias: vec![0.0; 12],
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("layers.1.weight")
    );
    let mut bad = m.clone();
    bad.layers.pop();
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("layer_sizes")
    );
    let mut bad = m;
    bad.layers[0].bias.push(0.0);
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("layers.0.bias")
    );
}

#[test]
fn a_robot_with_another_dof_is_rejected() {
    let m = sample(); // 6 inputs, 3 outputs
    let mut meta = meta_of(&m);
    meta["robot"] = serde_json::to_value(common::five_joint()).unwrap();
    let e = err_of(&build_with_meta(&tensors_of(&m), &meta));
    assert_err(&e, &["layer_sizes[0]", "five", "5 joints"]);
    // Right input count, wrong output count.
    let mut bad = nik_infer::testing::random_model(
        &common::five_joint(),
        &[4],
        Activation::Relu,
        OutputMode::Absolute,
        1,
    );
    bad.meta.layer_sizes = vec![8, 4, 3];
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("layer_sizes[2]")
    );
}

#[test]
fn bad_metadata_is_a_clean_error_naming_the_field() {
    let m = sample();
    let t = tensors_of(&m);

    assert_err(&err_of(&build(&t, None)), &["no `nik` entry"]);
    let other = HashMap::from([("format".to_string(), "pt".to_string())]);
    assert_err(&err_of(&build(&t, Some(other))), &["no `nik` entry"]);
    let garbage = HashMap::from([("nik".to_string(), "{not json".to_string())]);
    assert_err(&err_of(&build(&t, Some(garbage))), &["not valid JSON"]);
    let array = HashMap::from([("nik".to_string(), "[1, 2]".to_string())]);
    assert_err(&err_of(&build(&t, Some(array))), &["not a JSON object"]);

    let edit = |f: &dyn Fn(&mut Value)| {
        let mut meta = meta_of(&m);
        f(&mut meta);
        err_of(&build_with_meta(&t, &meta))
    };
    let e = edit(&|v| v["format_version"] = json!(FORMAT_VERSION + 1));
    assert!(matches!(e, ModelError::NewerFormat { .. }));
    assert_err(&e, &["newer nik", "upgrade"]);
    // A newer file may have changed anything else: the version decides first.
    let e = edit(&|v| {
        v["format_version"] = json!(7);
        v["layers_v7"] = json!("whatever");
        v.as_object_mut().unwrap().remove("seed");
    });
    assert!(matches!(e, ModelError::NewerFormat { found: 7, .. }), "{e}");
    assert_err(
        &edit(&|v| v["format_version"] = json!(0)),
        &["format_version", "formats 1–2"],
    );
    assert_err(
        &edit(&|v| v["format_version"] = json!("one")),
        &["format_version"],
    );
    assert_err(
        &edit(&|v| {
            v.as_object_mut().unwrap().remove("format_version");
        }),
        &["format_version", "missing"],
    );
    assert_err(
        &edit(&|v| {
            v.as_object_mut().unwrap().remove("seed");
        }),
        &["`seed`", "missing"],
    );
    // The URDF's hash is 64 hex digits, or absent.
    assert_err(
        &edit(&|v| v["urdf_sha256"] = json!("abc")),
        &["urdf_sha256", "64 hexadecimal"],
    );
    assert_err(&edit(&|v| v["urdf_sha256"] = json!(7)), &["urdf_sha256"]);
    // Scaled outputs need a pose network's inputs.
    assert_err(
        &edit(&|v| v["output_mode"] = json!("scaled")),
        &["output_mode", "pose network"],
    );
    assert_err(
        &edit(&|v| v["activation"] = json!("gelu")),
        &["`activation`", "gelu"],
    );
    assert_err(&edit(&|v| v["output_mode"] = json!(3)), &["`output_mode`"]);
    assert_err(
        &edit(&|v| v["layer_sizes"] = json!([6, -16, 8, 3])),
        &["`layer_sizes`"],
    );
    assert_err(&edit(&|v| v["layer_sizes"] = json!([6])), &["layer_sizes"]);
    assert_err(
        &edit(&|v| v["layer_sizes"] = json!([6, 0, 8, 3])),
        &["layer_sizes[1]"],
    );
    assert_err(
        &edit(&|v| v["extra_field"] = json!(1)),
        &["extra_field", "unknown"],
    );
    assert_err(
        &edit(&|v| v["robot"]["joint"][0]["min"] = json!(5.0)),
        &["`robot`", "joint[1].min"],
    );
    assert_err(&edit(&|v| v["robot"] = json!("sim")), &["`robot`"]);
    assert_err(
        &edit(&|v| v["normalisation"]["input_mean"] = json!([0.0, 1.0])),
        &["normalisation.input_mean", "2 values, expected 6"],
    );
    assert_err(
        &edit(&|v| v["normalisation"]["input_std"][2] = json!(0.0)),
        &["normalisation.input_std[2]", "> 0"],
    );
    assert_err(
        &edit(&|v| v["normalisation"]["output_std"][1] = json!(-1.0)),
        &["normalisation.output_std[1]"],
    );
    assert_err(
        &edit(&|v| v["normalisation"]["output_mean"][0] = json!(1e39)),
        &["normalisation.output_mean[0]", "finite"],
    );
    assert_err(
        &edit(&|v| v["normalisation"]["output_mean"] = json!("x")),
        &["normalisation.output_mean"],
    );
    assert_err(
        &edit(&|v| v["normalisation"]["scale"] = json!(1)),
        &["normalisation.scale", "unknown"],
    );
    assert_err(
        &edit(&|v| v["normalisation"] = json!(null)),
        &["normalisation"],
    );
}

#[test]
fn names_parse_and_print() {
    for a in Activation::ALL {
        assert_eq!(a.to_string().parse::<Activation>().unwrap(), a);
        assert_eq!(
            serde_json::to_value(a).unwrap(),
            json!(a.name()),
            "serde and Display agree"
        );
    }
    for m in OutputMode::ALL {
        assert_eq!(m.to_string().parse::<OutputMode>().unwrap(), m);
        assert_eq!(serde_json::to_value(m).unwrap(), json!(m.name()));
    }
    assert_eq!("Swish".parse::<Activation>().unwrap(), Activation::Swish);
    let e = "gelu".parse::<Activation>().unwrap_err().to_string();
    assert!(
        e.contains("gelu") && e.contains("relu, tanh, swish, sigmoid"),
        "{e}"
    );
    assert!("delta".parse::<OutputMode>().is_err());
}

#[test]
fn forward_reference_matches_a_hand_computation() {
    // 1 hidden relu layer of 2 units on the sim robot, residual mode.
    let robot = preset("sim").unwrap();
    let mut m =
        nik_infer::testing::random_model(&robot, &[2], Activation::Relu, OutputMode::Residual, 1);
    m.layers[0].weight = vec![
        1.0, 0.0, 0.0, 0.0, 0.0, 0.0, //
        0.0, -1.0, 0.0, 0.0, 0.0, 2.0,
    ];
    m.layers[0].bias = vec![0.5, 0.0];
    m.layers[1].weight = vec![1.0, 1.0, 2.0, 0.0, 0.0, -1.0];
    m.layers[1].bias = vec![0.0, 1.0, 0.0];
    let n = &mut m.meta.normalisation;
    n.input_mean = vec![0.1, 0.0, 0.0, 0.0, 0.0, 1.0];
    n.input_std = vec![0.5, 2.0, 1.0, 1.0, 1.0, 0.5];
    n.output_mean = vec![0.0, 0.5, -0.5];
    n.output_std = vec![2.0, 1.0, 0.5];
    m.validate().unwrap();
    let x = [0.3, 0.4, 0.0, 0.1, 0.2, 1.25];
    // x_norm = (0.4, 0.2, 0, 0.1, 0.2, 0.5)
    // h = relu(0.4 + 0.5, -0.2 + 1.0) = (0.9, 0.8)
    // y = (1.7, 1.8 + 1, -0.8) -> * std + mean = (3.4, 3.3, -0.9) -> + q_in
    let want = [3.4 + 0.1, 3.3 + 0.2, -0.9 + 1.25];
    let got = m.forward_reference(&x);
    for j in 0..3 {
        assert!((got[j] - want[j]).abs() < 1e-6, "{got:?} vs {want:?}");
    }
}
