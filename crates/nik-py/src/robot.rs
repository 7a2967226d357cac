//! `nik.Robot`: a preset, TOML robot file or URDF chain; its joints,
//! forward kinematics and Jacobian over numpy batches.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadwriteArrayDyn};
use pyo3::prelude::*;
use rayon::prelude::*;

use nik_kinematics::{PRESETS, Robot};

use crate::arrays::{checked_rows, on_threads};
use crate::errors::{to_py, value_error};

/// Rows per parallel work item of the batch FK.
const FK_CHUNK: usize = 2048;

/// The robot names `nik.Robot(name)` knows without a file.
#[pyfunction]
pub fn presets() -> Vec<&'static str> {
    PRESETS.to_vec()
}

/// An arm: a preset (``"sim"``, ``"real"``), a TOML robot file or the
/// chain of a URDF file.
///
/// ``Robot(name)`` takes what the CLI's ROBOT argument takes: a preset
/// name, a ``.toml`` robot file or a ``.urdf`` file (the chain from
/// ``base`` to ``tip``; default the root link and its one leaf).
/// Joint values are radians (metres for prismatic joints); positions are
/// metres; orientations are unit quaternions ``(qx, qy, qz, qw)`` as in
/// the CLI.
#[pyclass(name = "Robot", module = "nik", frozen)]
#[derive(Clone)]
pub struct PyRobot {
    pub robot: Arc<Robot>,
}

impl PyRobot {
    fn of(robot: Robot) -> PyRobot {
        PyRobot {
            robot: Arc::new(robot),
        }
    }
}

fn is_urdf(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
}

fn urdf(path: &Path, base: Option<&str>, tip: Option<&str>) -> PyResult<PyRobot> {
    Robot::from_urdf_file(path, base, tip)
        .map(PyRobot::of)
        .map_err(|e| to_py(&e, Some(path)))
}

fn toml(path: &Path) -> PyResult<PyRobot> {
    Robot::from_file(path)
        .map(PyRobot::of)
        .map_err(|e| to_py(&e, Some(path)))
}

#[pymethods]
impl PyRobot {
    /// Robot(name, base=None, tip=None)
    ///
    /// A preset name, a ``.toml`` robot file or a ``.urdf`` file. ``base``
    /// and ``tip`` choose a URDF chain's first and last link.
    #[new]
    #[pyo3(signature = (name, base = None, tip = None))]
    fn new(name: PathBuf, base: Option<&str>, tip: Option<&str>) -> PyResult<PyRobot> {
        if is_urdf(&name) {
            return urdf(&name, base, tip);
        }
        if let Some(link) = base.or(tip) {
            return Err(value_error(format!(
                "base/tip {link:?} choose links of a URDF robot (a `.urdf` file); {} is a DH \
                 robot, which has no links to choose",
                name.display()
            )));
        }
        let text = name.to_string_lossy();
        if let Some(robot) = nik_kinematics::preset(&text) {
            return Ok(PyRobot::of(robot));
        }
        if name.exists() || text.contains(std::path::MAIN_SEPARATOR) || name.extension().is_some() {
            return toml(&name);
        }
        Err(value_error(format!(
            "unknown robot {text:?}: not a preset ({}) and no such file",
            PRESETS.join(", ")
        )))
    }

    /// Robot.from_urdf(path, base=None, tip=None)
    ///
    /// The chain of a URDF file from link ``base`` (default: the root) to
    /// link ``tip`` (default: the one leaf below the base; where the tree
    /// branches, e.g. at a gripper, the error lists the candidates).
    #[staticmethod]
    #[pyo3(signature = (path, base = None, tip = None))]
    fn from_urdf(path: PathBuf, base: Option<&str>, tip: Option<&str>) -> PyResult<PyRobot> {
        urdf(&path, base, tip)
    }

    /// Robot.from_toml(path)
    ///
    /// A TOML robot file (docs: README, "Robot files").
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyResult<PyRobot> {
        toml(&path)
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> &str {
        self.robot.name()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.robot.dof()
    }

    /// The joints' names, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.robot.joint_names().to_vec()
    }

    /// Each joint's kind: ``"revolute"``, ``"continuous"`` or ``"prismatic"``.
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        (0..self.robot.dof())
            .map(|i| self.robot.joint_kind(i).as_str())
            .collect()
    }

    /// Joint limits, shape ``(dof, 2)``: ``[lower, upper]`` per joint.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self.robot.limits().flat_map(|(lo, hi)| [lo, hi]).collect();
        PyArray1::from_vec(py, flat).reshape([self.robot.dof(), 2])
    }

    /// The home joints, shape ``(dof,)``: where solvers start without
    /// current joints.
    #[getter]
    fn home<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.robot.home())
    }

    /// The robot as URDF text (a DH robot as its equivalent chain).
    fn to_urdf(&self) -> String {
        self.robot.to_chain().to_urdf()
    }

    /// The robot as TOML robot-file text; ``None`` for a URDF chain,
    /// which has no DH table.
    fn to_toml(&self) -> Option<String> {
        self.robot.to_toml()
    }

    /// fk(q, threads=None) -> (positions, quaternions)
    ///
    /// Forward kinematics of joints ``q``, shape ``(dof,)`` or
    /// ``(N, dof)``: the tool positions, ``(3,)`` or ``(N, 3)`` in metres,
    /// and orientations as unit quaternions ``(qx, qy, qz, qw)`` with
    /// ``qw >= 0``, ``(4,)`` or ``(N, 4)``. Joints outside the limits are
    /// allowed (FK is defined there); NaN or infinity is a ``ValueError``.
    /// A batch is split over ``threads`` threads (``None``: all cores) with
    /// the GIL released.
    #[pyo3(signature = (q, threads = None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        threads: Option<usize>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let n = self.robot.dof();
        let q = checked_rows(q, "q", n, "one value per joint")?;
        let count = q.len();
        let positions = PyArray2::<f64>::zeros(py, [count, 3], false);
        let quaternions = PyArray2::<f64>::zeros(py, [count, 4], false);
        {
            let mut p: PyReadwriteArrayDyn<f64> = positions.to_dyn().readwrite();
            let mut o: PyReadwriteArrayDyn<f64> = quaternions.to_dyn().readwrite();
            let (p, o) = (p.as_slice_mut()?, o.as_slice_mut()?);
            let values = q.values();
            let robot = &*self.robot;
            on_threads(py, threads, || {
                p.par_chunks_mut(3 * FK_CHUNK)
                    .zip(o.par_chunks_mut(4 * FK_CHUNK))
                    .zip(values.par_chunks(n * FK_CHUNK))
                    .for_each(|((p, o), q)| {
                        // Four rows at a time in vector lanes, the bits of
                        // `fk_pose` row by row (as `nik fk`).
                        robot
                            .fk_pose_rows(q, |row, pose, quaternion| {
                                p[3 * row..3 * row + 3].copy_from_slice(&pose.translation);
                                o[4 * row..4 * row + 4].copy_from_slice(&quaternion);
                            })
                            .expect("rows of dof joints");
                    })
            })?;
        }
        if q.single {
            Ok((
                positions.reshape([3])?.into_any(),
                quaternions.reshape([4])?.into_any(),
            ))
        } else {
            Ok((positions.into_any(), quaternions.into_any()))
        }
    }

    /// jacobian(q) -> array
    ///
    /// The 6 x dof Jacobian at the tool point in the base frame: rows 0-2
    /// the tool velocity per joint velocity (m/rad), rows 3-5 the angular
    /// velocity. ``q`` of shape ``(dof,)`` gives ``(6, dof)``, ``(N,
    /// dof)`` gives ``(N, 6, dof)``.
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.robot.dof();
        let q = checked_rows(q, "q", n, "one value per joint")?;
        let count = q.len();
        let jac = PyArray3::<f64>::zeros(py, [count, 6, n], false);
        {
            let mut j = jac.to_dyn().readwrite();
            let j = j.as_slice_mut()?;
            let values = q.values();
            let robot = &*self.robot;
            py.detach(|| {
                j.par_chunks_mut(6 * n)
                    .zip(values.par_chunks(n))
                    .for_each(|(j, q)| {
                        robot.fk_pose_jacobian(q, j).expect("rows of dof joints");
                    })
            });
        }
        if q.single {
            Ok(jac.reshape([6, n])?.into_any())
        } else {
            Ok(jac.into_any())
        }
    }

    /// ik(positions, orientations=None, current=None, *, solver=None, model=None,
    ///    tolerance=None, orientation_tolerance=None, refine=None, max_iterations=None,
    ///    net_passes=None, threads=None, allow_other_robot=False) -> IkResult
    ///
    /// Solves every target once, from its own current joints, as ``nik ik
    /// --targets`` does: ``positions`` ``(N, 3)`` (or ``(3,)``) in metres;
    /// ``orientations`` ``(N, 4)`` unit quaternions ``(qx, qy, qz, qw)``
    /// (normalised; one row for all targets allowed) for full-pose
    /// targets; ``current`` ``(N, dof)`` or ``(dof,)`` the joints each
    /// solve starts from (default: ``home``; inside the limits).
    ///
    /// ``solver`` is a name of ``nik.solvers()`` with the CLI's defaults:
    /// ``None`` picks what ``nik ik`` picks (the network with a model, else
    /// the exact solver). ``model`` (a ``nik.Model`` or a path) is needed
    /// by ``cold``, ``net``, ``net+refine`` and ``cascade``.
    /// ``tolerance``/``orientation_tolerance`` (m, rad) judge
    /// ``converged`` and stop the iterative solvers; ``refine``,
    /// ``max_iterations`` and ``net_passes`` are the CLI's ``--refine``,
    /// ``--max-iterations`` and ``--net-passes``.
    ///
    /// The batch is split over ``threads`` threads (``None``: all cores)
    /// with the GIL released; the answers do not depend on the thread
    /// count. Every answer is judged by FK.
    #[pyo3(signature = (
        positions, orientations = None, current = None, *, solver = None, model = None,
        tolerance = None, orientation_tolerance = None, refine = None, max_iterations = None,
        net_passes = None, threads = None, allow_other_robot = false
    ))]
    #[allow(clippy::too_many_arguments)]
    fn ik(
        &self,
        py: Python<'_>,
        positions: &Bound<'_, PyAny>,
        orientations: Option<&Bound<'_, PyAny>>,
        current: Option<&Bound<'_, PyAny>>,
        solver: Option<&str>,
        model: Option<&Bound<'_, PyAny>>,
        tolerance: Option<f64>,
        orientation_tolerance: Option<f64>,
        refine: Option<usize>,
        max_iterations: Option<usize>,
        net_passes: Option<usize>,
        threads: Option<usize>,
        allow_other_robot: bool,
    ) -> PyResult<crate::ik::IkResult> {
        let request = crate::ik::IkRequest {
            positions,
            orientations,
            current,
            solver,
            model,
            options: nik_infer::SolverOptions {
                tolerance_m: tolerance,
                tolerance_rad: orientation_tolerance,
                refine,
                max_iterations,
                net_passes,
            },
            threads,
            allow_other_robot,
        };
        crate::ik::solve(py, &self.robot, request)
    }

    fn __repr__(&self) -> String {
        format!(
            "nik.Robot({:?}, dof={}, joints={:?})",
            self.robot.name(),
            self.robot.dof(),
            self.robot.joint_names()
        )
    }
}
