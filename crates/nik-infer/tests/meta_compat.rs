//! The typed metadata against the files written before it: metadata from
//! today's writer (`nik train`, 2026-12-15, before the record was typed)
//! reads back and writes again byte for byte; metadata from before SPEC 3.1
//! (no protocol, early stopping, training rows, fresh rows, EMA or
//! position loss) still loads, with the values those models were trained
//! with, and round-trips. All three are format 1 (`format_version` 1, as
//! nik wrote them before format 2) and stay format 1 when written again.

use nik_infer::{
    Activation, LossKind, METADATA_KEY, Model, OptimizerKind, OutputMode, Protocol, Schedule,
    TrainDevice, TrainRows, testing,
};
use safetensors::SafeTensors;

/// `nik train sim --epochs 2 --threads 1 --ema 0.99 --lr 0.002
/// --fresh-rows 300 --schedule cosine --hidden 16,8` (nik protocol).
const NIK: &str = include_str!("data/meta-nik-2026-12-15.json");
/// `nik train sim --protocol seed --epochs 3 --threads 2 --optimizer nadam
/// --loss log_cosh --activation tanh` (6-128-128-64-3).
const SEED: &str = include_str!("data/meta-seed-2026-12-15.json");
/// [`NIK`] with the training record of the first format-1 files.
const PRE_3_1: &str = include_str!("data/meta-pre-3.1.json");

/// A model file with random weights of `hidden` and the metadata `json`.
fn file_with_meta(hidden: &[usize], json: &str) -> Vec<u8> {
    let robot = nik_kinematics::preset("sim").unwrap();
    let m = testing::random_model(&robot, hidden, Activation::Relu, OutputMode::Absolute, 3);
    testing::with_metadata(&m.to_bytes().unwrap(), json)
}

/// The metadata JSON inside a model file's bytes.
fn meta_text(bytes: &[u8]) -> String {
    let (_, header) = SafeTensors::read_metadata(bytes).unwrap();
    header.metadata().as_ref().unwrap()[METADATA_KEY].clone()
}

#[test]
fn todays_metadata_writes_back_byte_for_byte() {
    for (hidden, json) in [(&[16, 8][..], NIK), (&[128, 128, 64][..], SEED)] {
        assert!(json.starts_with(r#"{"format_version":1,"#));
        let model = Model::from_bytes(&file_with_meta(hidden, json), "fixture.nikm").unwrap();
        assert_eq!(model.meta.format_version, 1);
        assert_eq!(serde_json::to_string(&model.meta).unwrap(), json);
        let again = model.to_bytes().unwrap();
        assert_eq!(meta_text(&again), json);
        assert_eq!(Model::from_bytes(&again, "again.nikm").unwrap(), model);
    }
}

#[test]
fn todays_metadata_reads_as_typed_values() {
    let m = Model::from_bytes(&file_with_meta(&[16, 8], NIK), "nik.nikm").unwrap();
    let t = m.meta.training.as_ref().expect("a training record");
    assert_eq!(t.protocol, Protocol::Nik);
    assert_eq!(
        (t.optimizer, t.activation, t.loss, t.schedule),
        (
            OptimizerKind::Adam,
            Activation::Swish,
            LossKind::Mse,
            Schedule::Cosine
        )
    );
    assert_eq!((t.lr, t.epochs, t.threads), (0.002, 2, 1));
    assert_eq!((t.ema, t.fresh_rows), (Some(0.99), Some(300)));
    assert_eq!(t.rows, TrainRows::Fresh);
    assert_eq!(t.fresh_eps, [0.2, 0.02, 0.02, 0.02]);
    assert_eq!((t.position_loss, t.early_stopping), (100.0, false));
    assert_eq!(t.device, TrainDevice::Cpu);
    assert_eq!((t.train_rows, t.val_rows), (300, 154));
    let metrics = m.meta.metrics.as_ref().expect("metrics");
    assert_eq!(metrics.epochs_run, 2);
    assert!(metrics.best_val_mae_rad > 0.0);

    let s = Model::from_bytes(&file_with_meta(&[128, 128, 64], SEED), "seed.nikm").unwrap();
    let t = s.meta.training.unwrap();
    assert_eq!(t.protocol, Protocol::Seed);
    assert_eq!(
        (t.optimizer, t.activation, t.loss, t.schedule),
        (
            OptimizerKind::Nadam,
            Activation::Tanh,
            LossKind::LogCosh,
            Schedule::Constant
        )
    );
    assert_eq!(
        (t.ema, t.fresh_rows, t.rows),
        (None, None, TrainRows::Dataset)
    );
}

#[test]
fn metadata_from_before_protocols_loads_with_what_it_meant() {
    let m = Model::from_bytes(&file_with_meta(&[16, 8], PRE_3_1), "old.nikm").unwrap();
    let t = m.meta.training.as_ref().unwrap();
    // Models written before SPEC 3.1 were trained with nik's protocol, SPEC
    // 3 early stopping, the dataset's rows and no EMA or position loss.
    assert_eq!(t.protocol, Protocol::Nik);
    assert!(t.early_stopping);
    assert_eq!(
        (t.rows, t.fresh_rows, t.ema),
        (TrainRows::Dataset, None, None)
    );
    assert_eq!((t.fresh_eps.as_slice(), t.position_loss), (&[0.2][..], 0.0));
    assert_eq!(t.schedule, Schedule::ReduceOnPlateau);
    // It round-trips (now with those values written out).
    let again = m.to_bytes().unwrap();
    assert_eq!(Model::from_bytes(&again, "again.nikm").unwrap(), m);
    // Nothing else changed on the way.
    let (old, new): (serde_json::Value, serde_json::Value) = (
        serde_json::from_str(PRE_3_1).unwrap(),
        serde_json::from_str(&meta_text(&again)).unwrap(),
    );
    for (k, v) in old["training"].as_object().unwrap() {
        assert_eq!(&new["training"][k], v, "training.{k}");
    }
    assert_eq!(new["metrics"], old["metrics"]);
}

#[test]
fn untrained_models_have_no_record_and_bad_records_are_refused() {
    let robot = nik_kinematics::preset("sim").unwrap();
    let m = testing::random_model(&robot, &[4], Activation::Tanh, OutputMode::Residual, 1);
    assert_eq!((&m.meta.training, &m.meta.metrics), (&None, &None));
    let text = meta_text(&m.to_bytes().unwrap());
    assert!(
        !text.contains("training") && !text.contains("metrics"),
        "{text}"
    );
    assert_eq!(
        Model::from_bytes(&m.to_bytes().unwrap(), "m.nikm").unwrap(),
        m
    );

    for (from, to, needle) in [
        ("\"optimizer\":\"adam\"", "\"optimizer\":\"adamw\"", "adamw"),
        ("\"schedule\":\"cosine\"", "\"schedule\":\"warp\"", "warp"),
        ("\"epochs\":2", "\"epochs\":-2", "training"),
        ("\"batch\":450", "\"batch\":450,\"batches\":3", "batches"),
        ("\"epochs_run\":2", "\"epochs_run\":\"two\"", "metrics"),
    ] {
        assert!(NIK.contains(from), "{from}");
        let bad = NIK.replace(from, to);
        let e = Model::from_bytes(&file_with_meta(&[16, 8], &bad), "bad.nikm")
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.nikm") && e.contains(needle), "{to}: {e}");
    }
}
