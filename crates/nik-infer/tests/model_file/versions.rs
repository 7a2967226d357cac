//! Format versions: files are written as format 2, format 1 still reads,
//! and a newer format is refused by name before any other field.

use super::*;

/// A model with every field format 1 lacks: a scaled pose network with a
/// cold-start table, a URDF hash and orientation metrics.
fn format_2_sample() -> Model {
    let robot = preset("sim").unwrap();
    let mut m = nik_infer::testing::random_model_for(
        &robot,
        Target::Pose,
        &[8],
        Activation::Tanh,
        OutputMode::Scaled,
        5,
    );
    let (training, mut metrics) = nik_infer::testing::sample_training(&m);
    metrics.val_orientation_error_deg_max = Some(2.5);
    metrics.val_orientation_error_deg_mean = Some(0.75);
    (m.meta.training, m.meta.metrics) = (Some(training), Some(metrics));
    m.meta.urdf_sha256 = Some("ab".repeat(32));
    m.meta.cold_start = Some(ColdStartMeta {
        rows: 2,
        seed: 3,
        held_out_success: 0.5,
    });
    let home: Vec<f32> = robot.home().iter().map(|&v| v as f32).collect();
    m.cold_start_joints = Some([home.as_slice(), home.as_slice()].concat());
    m
}

#[test]
fn files_are_written_as_format_2_and_read_back_whole() {
    assert_eq!((OLDEST_FORMAT_VERSION, FORMAT_VERSION), (1, 2));
    let m = format_2_sample();
    assert_eq!(m.meta.format_version, 2);
    let bytes = m.to_bytes().unwrap();
    let meta = meta_of(&Model::from_bytes(&bytes, SRC).unwrap());
    assert_eq!(meta["format_version"], 2);
    for field in ["target", "cold_start", "urdf_sha256"] {
        assert!(meta.get(field).is_some(), "{field} written: {meta}");
    }
    assert_eq!(meta["output_mode"], "scaled");
    assert_eq!(Model::from_bytes(&bytes, SRC).unwrap(), m);
}

#[test]
fn format_1_files_read_and_format_2_fields_under_format_1_read_as_format_2() {
    // A position network holds nothing format 1 lacks: labelled 1, it
    // reads (and writes back) as format 1.
    let m = sample();
    let mut meta = meta_of(&m);
    meta["format_version"] = json!(1);
    let v1 = Model::from_bytes(&build_with_meta(&tensors_of(&m), &meta), SRC).unwrap();
    assert_eq!(v1.meta.format_version, 1);
    assert_eq!(meta_of(&v1)["format_version"], 1);
    assert_eq!(v1.layers, m.layers);

    // nik wrote pose networks under format 1 before the bump: each
    // format-2 field alone makes such a file format 2, in memory and when
    // written again.
    let home: Vec<f32> = m.robot().home().iter().map(|&v| v as f32).collect();
    let table = || ("cold_start.joints".to_string(), f32_tensor(&[1, 3], &home));
    type AddField<'a> = &'a dyn Fn(&mut Value);
    let cases: [(&str, AddField, bool); 3] = [
        (
            "urdf_sha256",
            &|v| v["urdf_sha256"] = json!("ab".repeat(32)),
            false,
        ),
        (
            "orientation metrics",
            &|v| v["metrics"]["val_orientation_error_deg_mean"] = json!(0.5),
            false,
        ),
        (
            "cold_start",
            &|v| v["cold_start"] = json!({"rows": 1, "seed": 0, "held_out_success": 0.5}),
            true,
        ),
    ];
    for (what, add, with_table) in cases {
        let mut meta = meta_of(&m);
        meta["format_version"] = json!(1);
        add(&mut meta);
        let mut t = tensors_of(&m);
        if with_table {
            t.push(table());
        }
        let read = Model::from_bytes(&build_with_meta(&t, &meta), SRC).unwrap();
        assert_eq!(read.meta.format_version, 2, "{what}");
        let again = Model::from_bytes(&read.to_bytes().unwrap(), SRC).unwrap();
        assert_eq!(meta_of(&again)["format_version"], 2, "{what}");
        assert_eq!(again, read, "{what}");
    }

    // This nik never writes format 2 fields under format 1.
    let mut mislabelled = format_2_sample();
    mislabelled.meta.format_version = 1;
    let e = mislabelled.to_bytes().unwrap_err().to_string();
    assert!(e.contains("`target`") && e.contains("format 2"), "{e}");
    let mut only_hash = sample();
    only_hash.meta.format_version = 1;
    only_hash.meta.urdf_sha256 = Some("cd".repeat(32));
    let e = only_hash.validate().unwrap_err().to_string();
    assert!(e.contains("`urdf_sha256`") && e.contains("format 2"), "{e}");
}

#[test]
fn a_newer_format_is_refused_before_any_other_field_by_name_and_version() {
    let m = sample();
    let mut meta = meta_of(&m);
    meta["format_version"] = json!(3);
    // Whatever else format 3 changed is not read: an unknown field, a
    // missing one and a value of another type.
    meta["pose_graph"] = json!({"nodes": 4});
    meta.as_object_mut().unwrap().remove("layer_sizes");
    meta["activation"] = json!(17);
    let e = err_of(&build_with_meta(&tensors_of(&m), &meta));
    assert!(
        matches!(
            e,
            ModelError::NewerFormat {
                found: 3,
                oldest: 1,
                newest: 2,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string().starts_with(
            "model damaged.nikm was written by a newer nik (format 3); this nik reads formats 1–2"
        ),
        "{e}"
    );
    assert!(e.to_string().contains(env!("CARGO_PKG_VERSION")), "{e}");
    // The same for a model built in memory.
    let mut newer = sample();
    newer.meta.format_version = 3;
    assert!(matches!(
        newer.validate().unwrap_err(),
        ModelError::NewerFormat { found: 3, .. }
    ));
}
