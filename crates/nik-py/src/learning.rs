//! `nik.dataset`, `nik.Dataset` and `nik.train`: the SPEC 2 datasets and
//! training of `nik dataset` and `nik train`, from Python.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::str::FromStr;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

use nik_data::{Dataset, DatasetConfig, SPEC_EPS, SPEC_GRID, SPEC_SAMPLES, Sampling};
use nik_infer::{Activation, LossKind, OptimizerKind, Protocol, Target};
use nik_train::{EpochRecord, TableConfig, TrainConfig};

use crate::errors::{message, to_py, value_error};
use crate::model::PyModel;
use crate::robot::PyRobot;

/// A dataset: rows ``x, y, z[, qx, qy, qz, qw], q1_in..qn_in, q1..qn``
/// (the SPEC 2 columns; ``columns`` names them).
///
/// Made by ``nik.dataset`` or read by ``Dataset.load`` (``.parquet`` or
/// ``.csv``, as ``nik dataset`` writes them); ``array`` is a copy as a
/// numpy array ``(rows, width)`` (``pandas.DataFrame(d.array,
/// columns=d.columns)`` makes a data frame of it).
#[pyclass(name = "Dataset", module = "nik", frozen)]
pub struct PyDataset {
    pub data: Dataset,
}

#[pymethods]
impl PyDataset {
    /// Dataset.load(path)
    ///
    /// Reads and checks a dataset file (``.parquet`` or ``.csv``).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<PyDataset> {
        let data = nik_data::load(&path).map_err(|e| to_py(&e, Some(&path)))?;
        Ok(PyDataset { data })
    }

    /// save(path)
    ///
    /// Writes it as ``.parquet`` or ``.csv`` (by the extension), all or
    /// nothing.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        nik_data::write(&self.data, &path).map_err(|e| to_py(&e, Some(&path)))
    }

    /// The column names.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.data.column_names()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.data.dof()
    }

    /// Whether its targets are full poses (columns qx, qy, qz, qw).
    #[getter]
    fn is_pose(&self) -> bool {
        self.data.is_pose()
    }

    /// The rows as a float64 array ``(rows, width)`` (a copy).
    #[getter]
    fn array<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        PyArray1::from_slice(py, self.data.values()).reshape([self.data.rows(), self.data.width()])
    }

    fn __len__(&self) -> usize {
        self.data.rows()
    }

    fn __repr__(&self) -> String {
        format!(
            "nik.Dataset({} rows, {} joints{})",
            self.data.rows(),
            self.data.dof(),
            if self.data.is_pose() { ", pose" } else { "" }
        )
    }
}

// The signatures' defaults are written out (so that Python's signature
// shows them); they are the libraries' defaults.
const _: () = assert!(SPEC_SAMPLES == 5 && SPEC_EPS == 0.2);
const _: () = assert!(nik_train::DEFAULT_COLD_START_ROWS == 65536);

/// dataset(robot, *, grid=None, random=None, samples=5, eps=0.2, seed=0, pose=False) -> Dataset
///
/// ``nik dataset``: for every target joint vector (a full grid of
/// ``grid`` points per joint, SPEC 2's 30 by default, or ``random``
/// uniform draws inside the limits), ``samples`` rows whose current
/// joints are the target's perturbed by ``eps * (U(0,1) - 0.5)`` per
/// joint. ``pose=True`` adds the tool orientation (for pose networks).
/// The same seed gives the same bits, whatever the thread count.
#[pyfunction]
#[pyo3(signature = (robot, *, grid = None, random = None, samples = 5, eps = 0.2, seed = 0, pose = false))]
#[allow(clippy::too_many_arguments)]
pub fn dataset(
    py: Python<'_>,
    robot: &PyRobot,
    grid: Option<usize>,
    random: Option<usize>,
    samples: usize,
    eps: f64,
    seed: u64,
    pose: bool,
) -> PyResult<PyDataset> {
    let sampling = match (grid, random) {
        (Some(_), Some(_)) => {
            return Err(value_error(
                "give grid= (a full grid) or random= (random targets), not both",
            ));
        }
        (_, Some(targets)) => Sampling::Random { targets, samples },
        (g, None) => Sampling::Grid {
            points_per_joint: g.unwrap_or(SPEC_GRID),
            samples,
        },
    };
    let cfg = DatasetConfig {
        sampling,
        eps,
        seed,
    };
    let robot = &*robot.robot;
    let data = py
        .detach(|| {
            if pose {
                nik_data::generate_pose(robot, &cfg)
            } else {
                nik_data::generate(robot, &cfg)
            }
        })
        .map_err(|e| value_error(message(&e)))?;
    Ok(PyDataset { data })
}

fn named<T: FromStr>(value: &str) -> PyResult<T>
where
    T::Err: std::fmt::Display,
{
    T::from_str(value).map_err(|e| value_error(e.to_string()))
}

/// train(robot, data, *, optimizer="adam", activation="swish", loss="mse", seed=0,
///       protocol="nik", epochs=None, batch=None, lr=None, hidden=None, patience=None,
///       early_stopping=None, threads=None, cold_start=False, cold_start_rows=65536,
///       progress=None) -> Model
///
/// ``nik train``: trains a network on ``data`` (a ``nik.Dataset``) for
/// ``robot`` and returns the model of its best epoch. Unset values are the
/// protocol's defaults (``"nik"``, nik's recipe; ``"seed"``, the seed's
/// Keras setup). ``cold_start=True`` also learns a cold-start table of
/// ``cold_start_rows`` rows (``solver="cold"``). ``progress``, if given,
/// is called after every epoch with a dict (``epoch``, ``train_loss``,
/// ``val_loss``, ``val_mae_rad``, ``lr``, ``seconds``); an exception it
/// raises (or Ctrl-C) stops the training after that epoch and is raised
/// here. The GIL is
/// released while training.
#[pyfunction]
#[pyo3(signature = (
    robot, data, *, optimizer = "adam", activation = "swish", loss = "mse", seed = 0,
    protocol = "nik", epochs = None, batch = None, lr = None, hidden = None, patience = None,
    early_stopping = None, threads = None, cold_start = false,
    cold_start_rows = 65536, progress = None
))]
#[allow(clippy::too_many_arguments)]
pub fn train(
    py: Python<'_>,
    robot: &PyRobot,
    data: &PyDataset,
    optimizer: &str,
    activation: &str,
    loss: &str,
    seed: u64,
    protocol: &str,
    epochs: Option<usize>,
    batch: Option<usize>,
    lr: Option<f64>,
    hidden: Option<Vec<usize>>,
    patience: Option<usize>,
    early_stopping: Option<bool>,
    threads: Option<usize>,
    cold_start: bool,
    cold_start_rows: usize,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyModel> {
    let protocol: Protocol = named(protocol)?;
    let target = if data.data.is_pose() {
        Target::Pose
    } else {
        Target::Position
    };
    let d = TrainConfig::for_target(protocol, target);
    let cfg = TrainConfig {
        optimizer: named::<OptimizerKind>(optimizer)?,
        activation: named::<Activation>(activation)?,
        loss: named::<LossKind>(loss)?,
        seed,
        epochs: epochs.unwrap_or(d.epochs),
        batch: batch.unwrap_or(d.batch),
        lr: lr.or(d.lr),
        hidden: hidden.unwrap_or_else(|| d.hidden.clone()),
        patience: patience.unwrap_or(d.patience),
        early_stopping: early_stopping.unwrap_or(d.early_stopping),
        // 0: all cores.
        threads: threads.unwrap_or(0),
        ..d
    };
    cfg.validate().map_err(|e| value_error(message(&e)))?;
    if cold_start && !(1..=nik_train::MAX_COLD_START_ROWS).contains(&cold_start_rows) {
        return Err(value_error(format!(
            "cold_start_rows = {cold_start_rows}: must be 1 to {}",
            nik_train::MAX_COLD_START_ROWS
        )));
    }
    let robot = &*robot.robot;
    let dataset = &data.data;
    // The callback's exception (or Ctrl-C): the run stops after the
    // epoch, and it is raised.
    let mut raised: Option<PyErr> = None;
    let outcome = py.detach(|| {
        let mut on_epoch = |r: &EpochRecord| {
            Python::attach(|py| {
                let result = py.check_signals().and_then(|()| match &progress {
                    Some(f) => {
                        let record = pyo3::types::PyDict::new(py);
                        record.set_item("epoch", r.epoch)?;
                        record.set_item("train_loss", r.train_loss)?;
                        record.set_item("val_loss", r.val_loss)?;
                        record.set_item("val_mae_rad", r.val_mae_rad)?;
                        record.set_item("lr", r.lr)?;
                        record.set_item("seconds", r.seconds)?;
                        f.call1(py, (record,)).map(|_| ())
                    }
                    None => Ok(()),
                });
                match result {
                    Ok(()) => ControlFlow::Continue(()),
                    Err(e) => {
                        raised = Some(e);
                        ControlFlow::Break(())
                    }
                }
            })
        };
        nik_train::train_until(robot, dataset, &cfg, &mut on_epoch)
    });
    if let Some(e) = raised {
        return Err(e);
    }
    let mut model = outcome.map_err(|e| value_error(message(&e)))?.model;
    if cold_start {
        let table = TableConfig::for_rows(cold_start_rows, seed);
        py.detach(|| nik_train::add_cold_start(&mut model, robot, &table, &mut |_, _| {}))
            .map_err(|e| value_error(message(&e)))?;
    }
    Ok(PyModel::of(model, None))
}
