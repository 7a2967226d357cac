//! `Robot.ik`: a batch of position or pose targets solved by a solver of
//! the registry, exactly as `nik ik --targets` solves them
//! (`nik_eval::solve_batch_parallel`, every answer judged by FK), and
//! the answers as numpy arrays (`IkResult`).

use std::path::PathBuf;
use std::str::FromStr;
use std::time::Instant;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyList;

use nik_eval::{Answer, Target as BatchTarget};
use nik_infer::{Model, SolverKind, SolverOptions, SolverSettings, Target};
use nik_kinematics::transform::normalize_quaternion;
use nik_kinematics::{MAX_POSITION_M, Robot};

use crate::arrays::{Rows, checked_rows, on_threads};
use crate::errors::{message, value_error};
use crate::model::PyModel;

/// The solver names, in the registry's order (``Robot.ik(solver=...)``).
#[pyfunction]
pub fn solvers() -> Vec<&'static str> {
    SolverKind::ALL.iter().map(|k| k.name()).collect()
}

/// The names of the solvers that `have`, comma-separated.
fn names(have: fn(SolverKind) -> bool) -> String {
    let names: Vec<&str> = SolverKind::ALL
        .iter()
        .filter(|&&k| have(k))
        .map(|k| k.name())
        .collect();
    names.join(", ")
}

/// What `Robot.ik` was asked, Python values already taken apart.
pub struct IkRequest<'a, 'py> {
    pub positions: &'a Bound<'py, PyAny>,
    pub orientations: Option<&'a Bound<'py, PyAny>>,
    pub current: Option<&'a Bound<'py, PyAny>>,
    pub solver: Option<&'a str>,
    pub model: Option<&'a Bound<'py, PyAny>>,
    pub options: SolverOptions,
    pub threads: Option<usize>,
    pub allow_other_robot: bool,
}

/// The answers of `Robot.ik` for N targets.
///
/// ``joints`` ``(N, dof)`` (NaN rows where the solver gave no joints,
/// see ``errors``), ``residual_m`` ``(N,)`` the position error by FK in
/// metres, ``residual_rad`` ``(N,)`` the orientation error in radians
/// (``None`` for position targets), ``converged`` ``(N,)`` bool: the
/// solver says so and FK confirms it within the tolerances, ``solver_stage``
/// the stage of a staged solver that answered (``None`` for one-stage
/// solvers), ``us`` ``(N,)`` each solve's wall time in µs. One target
/// (a 1-D ``positions``) gives one answer with the batch axis dropped.
#[pyclass(name = "IkResult", module = "nik", frozen)]
pub struct IkResult {
    #[pyo3(get)]
    joints: Py<PyAny>,
    #[pyo3(get)]
    residual_m: Py<PyAny>,
    #[pyo3(get)]
    residual_rad: Py<PyAny>,
    #[pyo3(get)]
    converged: Py<PyAny>,
    #[pyo3(get)]
    solver_stage: Py<PyAny>,
    #[pyo3(get)]
    us: Py<PyAny>,
    /// Why the solver gave no joints, per target (``None`` where it did).
    #[pyo3(get)]
    errors: Py<PyAny>,
    /// The solver's name.
    #[pyo3(get)]
    solver: String,
    /// Its settings in words (tolerances, restarts), as ``nik robot show``.
    #[pyo3(get)]
    settings: String,
    /// The tolerances an answer is judged by, m and rad.
    #[pyo3(get)]
    tolerance_m: f64,
    #[pyo3(get)]
    tolerance_rad: f64,
    /// Wall time of the whole batch, s.
    #[pyo3(get)]
    seconds: f64,
    n: usize,
    solved: usize,
}

#[pymethods]
impl IkResult {
    /// Share of the targets whose answer converged.
    #[getter]
    fn success_rate(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.solved as f64 / self.n as f64
        }
    }

    fn __len__(&self) -> usize {
        self.n
    }

    fn __repr__(&self) -> String {
        format!(
            "nik.IkResult({} of {} converged, solver {:?}, {:.3} s)",
            self.solved, self.n, self.solver, self.seconds
        )
    }
}

/// The model argument: a `nik.Model` or the path of a model file.
fn model_of(ob: &Bound<'_, PyAny>) -> PyResult<PyModel> {
    if let Ok(m) = ob.cast::<PyModel>() {
        return Ok(m.get().clone());
    }
    let path: PathBuf = ob.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(
            "model must be a nik.Model or the path of a model file (.nikm)",
        )
    })?;
    let model = Model::load(&path).map_err(|e| crate::errors::to_py(&e, Some(&path)))?;
    Ok(PyModel::of(model, Some(path)))
}

/// `model`, checked to answer for `robot` with `kind` on `target`s: the
/// joint count, the geometry (unless `allow_other`) and the kind of target
/// its network learned, as the CLI checks them.
fn check_model(
    model: &PyModel,
    robot: &Robot,
    kind: SolverKind,
    target: Target,
    allow_other: bool,
) -> PyResult<()> {
    let m = &model.model;
    let label = model.label();
    let trained = m.robot();
    if trained.dof() != robot.dof() {
        return Err(value_error(format!(
            "{label} was trained for robot `{}` with {} joints, but robot `{}` has {}",
            trained.name(),
            trained.dof(),
            robot.name(),
            robot.dof()
        )));
    }
    if let Err(e) = m.check_robot(robot)
        && !allow_other
    {
        return Err(value_error(format!(
            "{label}: {}; pass allow_other_robot=True to use it anyway",
            message(&e)
        )));
    }
    match (m.target(), target) {
        (Target::Pose, Target::Position) => Err(value_error(format!(
            "{kind} needs the targets' orientations with {label} (a pose network answers full \
             poses only): give orientations=, or solve positions alone with solver=\"dls\" or \
             \"global\" and no model"
        ))),
        (Target::Position, Target::Pose) => Err(value_error(format!(
            "{kind} solves tool positions only with {label} (a position network); train a pose \
             network, or use solver=\"dls\" or \"global\" and no model"
        ))),
        _ => Ok(()),
    }
}

/// The targets of a request, checked as `nik ik --targets` checks its
/// file: finite, plausible positions, non-zero quaternions (normalised),
/// current joints inside the limits (clamped within the slack).
fn targets(
    robot: &Robot,
    positions: &Rows<'_>,
    orientations: Option<&Rows<'_>>,
    current: Option<&Rows<'_>>,
) -> PyResult<Vec<BatchTarget>> {
    let n = positions.len();
    let at = |name: &str, rows: &Rows<'_>, k: usize| {
        if rows.single {
            name.to_string()
        } else {
            format!("{name}[{k}]")
        }
    };
    // A single row of orientations or current joints goes with every target.
    let pick = |rows: &Rows<'_>, name: &str, k: usize| -> PyResult<usize> {
        match (rows.single, rows.len()) {
            (true, _) => Ok(0),
            (false, m) if m == n => Ok(k),
            (false, m) => Err(value_error(format!(
                "{name} has {m} rows but positions has {n}: give one row per target or a \
                 single row for all"
            ))),
        }
    };
    if let Some(o) = orientations {
        pick(o, "orientations", 0)?;
    }
    if let Some(c) = current {
        pick(c, "current", 0)?;
    }
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let p = positions.row(k);
        if let Some(c) = p.iter().position(|v| v.abs() > MAX_POSITION_M) {
            let at = match positions.single {
                true => format!("positions[{c}]"),
                false => format!("positions[{k}, {c}]"),
            };
            return Err(value_error(format!(
                "{at} = {:e} m is implausible: |value| must be at most {MAX_POSITION_M} m",
                p[c]
            )));
        }
        let orientation = match orientations {
            None => None,
            Some(o) => {
                let r = pick(o, "orientations", k)?;
                let q = o.row(r);
                let q = [q[0], q[1], q[2], q[3]];
                Some(
                    normalize_quaternion(q)
                        .map_err(|e| value_error(format!("{}: {e}", at("orientations", o, r))))?,
                )
            }
        };
        let current = match current {
            None => None,
            Some(c) => {
                let r = pick(c, "current", k)?;
                let q = nik_eval::current_joints(robot, c.row(r))
                    .map_err(|(_, why)| value_error(format!("{}: {why}", at("current", c, r))))?;
                Some(q)
            }
        };
        out.push(BatchTarget {
            position: [p[0], p[1], p[2]],
            orientation,
            current,
            line: 0,
        });
    }
    Ok(out)
}

/// Solves a request for `robot` (see `Robot.ik`).
pub fn solve(py: Python<'_>, robot: &Robot, request: IkRequest<'_, '_>) -> PyResult<IkResult> {
    let dof = robot.dof();
    let positions = checked_rows(request.positions, "positions", 3, "x, y, z in metres")?;
    let orientations = request
        .orientations
        .map(|o| checked_rows(o, "orientations", 4, "qx, qy, qz, qw"))
        .transpose()?;
    let current = request
        .current
        .map(|c| checked_rows(c, "current", dof, "one value per joint"))
        .transpose()?;
    let target = match orientations {
        Some(_) => Target::Pose,
        None => Target::Position,
    };
    let model = request.model.map(model_of).transpose()?;
    let kind = match request.solver {
        Some(name) => SolverKind::from_str(name).map_err(|e| value_error(e.to_string()))?,
        None => SolverKind::default_for(
            robot,
            target,
            model.is_some(),
            request.options.refine.is_some(),
        ),
    };
    if target == Target::Pose && !kind.solves_poses() {
        return Err(value_error(format!(
            "solver \"{kind}\" solves for tool positions only; orientations need a pose solver \
             ({})",
            names(SolverKind::solves_poses)
        )));
    }
    match (&model, kind.needs_model()) {
        (Some(_), false) => {
            return Err(value_error(format!(
                "model is used by the solvers {}, not by {kind}",
                names(SolverKind::needs_model)
            )));
        }
        (None, true) => {
            return Err(value_error(format!(
                "solver \"{kind}\" needs a model (model=nik.Model.load(path) or a path)"
            )));
        }
        (Some(m), true) => check_model(m, robot, kind, target, request.allow_other_robot)?,
        (None, false) => {}
    }
    let settings = SolverSettings::new(kind, target, &request.options)
        .map_err(|e| value_error(message(&e)))?;
    let batch = targets(robot, &positions, orientations.as_ref(), current.as_ref())?;
    // The model's indexed cold-start table, when it was indexed for this
    // robot (taken out while solving, so other threads' calls do not wait).
    let mut table = model.as_ref().and_then(|m| {
        let mut cache = m.cold_table.lock().unwrap_or_else(|e| e.into_inner());
        cache.take().filter(|(r, _)| r == robot).map(|(_, t)| t)
    });
    let net = model.as_ref().map(|m| &*m.model);
    let started = Instant::now();
    // One solver per thread, built on the thread pool that solves.
    let answers = on_threads(py, request.threads, || {
        let copies = rayon::current_num_threads();
        nik_infer::build_copies_over(robot, net, &settings, copies, &mut table).map(
            |mut solvers| {
                let answers = nik_eval::solve_batch_parallel(
                    &mut solvers,
                    &batch,
                    robot.home(),
                    robot,
                    settings.tolerance_m,
                    settings.tolerance_rad,
                );
                (solvers[0].name().to_string(), answers)
            },
        )
    })?
    .map_err(|e| value_error(message(&e)))?;
    if let (Some(m), Some(t)) = (&model, table) {
        *m.cold_table.lock().unwrap_or_else(|e| e.into_inner()) = Some((robot.clone(), t));
    }
    let (solver_name, answers) = answers;
    let seconds = started.elapsed().as_secs_f64();
    result(
        py,
        &answers,
        dof,
        positions.single,
        target == Target::Pose,
        solver_name,
        &settings,
        seconds,
    )
}

#[allow(clippy::too_many_arguments)]
fn result(
    py: Python<'_>,
    answers: &[Answer],
    dof: usize,
    single: bool,
    pose: bool,
    solver: String,
    settings: &SolverSettings,
    seconds: f64,
) -> PyResult<IkResult> {
    let n = answers.len();
    let mut joints = Vec::with_capacity(n * dof);
    for a in answers {
        match &a.joints {
            Some(q) => joints.extend_from_slice(q),
            None => joints.extend(std::iter::repeat_n(f64::NAN, dof)),
        }
    }
    let residual_m: Vec<f64> = answers
        .iter()
        .map(|a| a.residual_m.unwrap_or(f64::NAN))
        .collect();
    let residual_rad: Vec<f64> = answers
        .iter()
        .map(|a| a.residual_rad.unwrap_or(f64::NAN))
        .collect();
    let converged: Vec<bool> = answers.iter().map(|a| a.converged).collect();
    let us: Vec<f64> = answers.iter().map(|a| a.us).collect();
    let stages: Vec<Option<&str>> = answers.iter().map(|a| a.stage).collect();
    let errors: Vec<Option<&str>> = answers.iter().map(|a| a.error.as_deref()).collect();
    let solved = converged.iter().filter(|&&c| c).count();

    let joints = PyArray1::from_vec(py, joints);
    let (joints, residual_m, residual_rad, converged, us, stages, errors) = if single {
        (
            joints.into_any(),
            residual_m[0].into_pyobject(py)?.into_any(),
            residual_rad[0].into_pyobject(py)?.into_any(),
            converged[0].into_pyobject(py)?.to_owned().into_any(),
            us[0].into_pyobject(py)?.into_any(),
            stages[0].into_pyobject(py)?.into_any(),
            errors[0].into_pyobject(py)?.into_any(),
        )
    } else {
        (
            joints.reshape([n, dof])?.into_any(),
            PyArray1::from_vec(py, residual_m).into_any(),
            PyArray1::from_vec(py, residual_rad).into_any(),
            PyArray1::from_vec(py, converged).into_any(),
            PyArray1::from_vec(py, us).into_any(),
            PyList::new(py, stages)?.into_any(),
            PyList::new(py, errors)?.into_any(),
        )
    };
    let none = py.None().into_bound(py);
    Ok(IkResult {
        joints: joints.unbind(),
        residual_m: residual_m.unbind(),
        residual_rad: if pose { residual_rad } else { none }.unbind(),
        converged: converged.unbind(),
        solver_stage: stages.unbind(),
        us: us.unbind(),
        errors: errors.unbind(),
        solver,
        settings: settings.summary(),
        tolerance_m: settings.tolerance_m,
        tolerance_rad: settings.tolerance_rad,
        seconds,
        n,
        solved,
    })
}
