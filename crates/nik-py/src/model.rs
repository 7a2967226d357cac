//! `nik.Model`: a trained network file (`.nikm`), its metadata, the
//! batch forward pass of `nik predict`, and saving.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

use nik_infer::{ColdTable, Model, Target};
use nik_kinematics::Robot;

use crate::arrays::{checked_rows, on_threads};
use crate::errors::{to_py, value_error};
use crate::robot::PyRobot;

/// A trained model (a ``.nikm`` file).
///
/// ``Model.load(path)`` reads one; ``nik.train`` makes one. ``metadata``
/// is what the file records (the robot, the network's layers, how it was
/// trained and how well); ``predict`` is ``nik predict``; a model goes
/// to ``Robot.ik(..., model=m)`` for the solvers ``cold``, ``net``,
/// ``net+refine`` and ``cascade``.
#[pyclass(name = "Model", module = "nik", frozen)]
#[derive(Clone)]
pub struct PyModel {
    pub model: Arc<Model>,
    /// The file it was read from, for messages.
    pub path: Option<PathBuf>,
    /// The cold-start table indexed for the robot it last answered for
    /// (`Robot.ik` calls with the same robot reuse it instead of indexing
    /// the table again, tens of ms each).
    pub cold_table: Arc<Mutex<Option<(Robot, ColdTable)>>>,
}

impl PyModel {
    pub fn of(model: Model, path: Option<PathBuf>) -> PyModel {
        PyModel {
            model: Arc::new(model),
            path,
            cold_table: Arc::default(),
        }
    }

    /// How messages name the model: its file, or "the model".
    pub fn label(&self) -> String {
        match &self.path {
            Some(p) => format!("model {}", p.display()),
            None => "the model".into(),
        }
    }
}

#[pymethods]
impl PyModel {
    /// Model.load(path)
    ///
    /// Reads and checks a model file; a missing file is a
    /// ``FileNotFoundError``, a corrupt one a ``ValueError`` naming it.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<PyModel> {
        let model = Model::load(&path).map_err(|e| to_py(&e, Some(&path)))?;
        Ok(PyModel::of(model, Some(path)))
    }

    /// save(path)
    ///
    /// Writes the model file, all or nothing (an existing file is
    /// replaced only when the new one is complete).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.model.save(&path).map_err(|e| to_py(&e, Some(&path)))
    }

    /// The robot the model was trained for.
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot {
            robot: Arc::new(self.model.robot().clone()),
        }
    }

    /// ``"position"`` or ``"pose"``: what the network's targets are.
    #[getter]
    fn target(&self) -> &'static str {
        match self.model.target() {
            Target::Position => "position",
            Target::Pose => "pose",
        }
    }

    /// Whether it has a cold-start table (``solver="cold"``).
    #[getter]
    fn has_cold_start(&self) -> bool {
        self.model.cold_start_joints.is_some()
    }

    /// What the file records, as a dict: the robot, the layers, the
    /// activation, how it was trained and what its training measured,
    /// its cold-start table (docs/MODEL_FORMAT.md).
    #[getter]
    fn metadata<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text =
            serde_json::to_string(&self.model.meta).map_err(|e| value_error(e.to_string()))?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// predict(rows, threads=None) -> (joints, errors_m, errors_rad)
    ///
    /// One forward pass per row, as ``nik predict``: ``rows`` of shape
    /// ``(N, w)`` hold ``x, y, z`` (then ``qx, qy, qz, qw`` for a pose
    /// network), then the current joints ``q1_in..qn_in``; further columns
    /// are ignored, so a dataset's rows go in as they are. Returns the
    /// joints ``(N, dof)`` (clamped to the limits), the position error of
    /// each by FK ``(N,)`` in metres, and for a pose network the
    /// orientation error ``(N,)`` in radians (else ``None``).
    #[pyo3(signature = (rows, threads = None))]
    #[allow(clippy::type_complexity)]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        rows: &Bound<'py, PyAny>,
        threads: Option<usize>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Option<Bound<'py, PyArray1<f64>>>,
    )> {
        let model = &*self.model;
        let dof = model.robot().dof();
        let (target, lead, what) = match model.target() {
            Target::Position => (Target::Position, 3, "x, y, z, q1_in..qn_in"),
            Target::Pose => (Target::Pose, 7, "x, y, z, qx, qy, qz, qw, q1_in..qn_in"),
        };
        let width = match rows
            .getattr("shape")
            .and_then(|s| s.extract::<Vec<usize>>())
        {
            Ok(shape) if shape.len() == 2 && shape[1] >= lead + dof => shape[1],
            _ => lead + dof,
        };
        let data = checked_rows(rows, "rows", width, what)?;
        let values = data.values();
        let predictions = on_threads(py, threads, || {
            nik_infer::predict_rows(model, values, width, target)
        })?
        .map_err(|e| to_py(&e, None))?;
        let joints = PyArray1::from_vec(py, predictions.joints).reshape([data.len(), dof])?;
        let errors_m = PyArray1::from_vec(py, predictions.errors_m);
        let errors_rad = predictions.errors_rad.map(|e| PyArray1::from_vec(py, e));
        Ok((joints, errors_m, errors_rad))
    }

    fn __repr__(&self) -> String {
        format!(
            "nik.Model(robot={:?}, target={:?}, layers={:?}, cold_start={})",
            self.model.robot().name(),
            self.target(),
            self.model.meta.layer_sizes,
            self.has_cold_start()
        )
    }
}
