//! nik from Python: the extension module `nik._nik` behind `import nik`
//! (python/nik): robots, forward kinematics, batched IK with every solver
//! of the registry, models, datasets and training, numpy arrays in and out.
//!
//! It is a binding, not a second implementation: every answer comes from
//! the same library call the CLI makes (`nik_infer::build` for solvers,
//! `nik_eval::solve_batch_parallel` for batches, `nik_infer::predict_rows`,
//! `nik_data::generate`, `nik_train::train`), so the Python and CLI
//! answers are equal. What is its own: turning Python values into checked
//! arrays (errors name the argument, its shape and the bad entry) and
//! results into numpy arrays, with the GIL released during the work.
//!
//! It must not depend on the CLI, plotting or ROS 2.

use pyo3::prelude::*;

mod arrays;
mod errors;
mod ik;
mod learning;
mod model;
mod robot;

/// The extension module; `python/nik/__init__.py` re-exports it.
#[pymodule]
fn _nik(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<ik::IkResult>()?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<learning::PyDataset>()?;
    m.add_function(wrap_pyfunction!(learning::dataset, m)?)?;
    m.add_function(wrap_pyfunction!(learning::train, m)?)?;
    m.add_function(wrap_pyfunction!(ik::solvers, m)?)?;
    m.add_function(wrap_pyfunction!(robot::presets, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    Ok(())
}

/// For nik's tests only: panics in Rust, which must reach Python as an
/// exception (``pyo3_runtime.PanicException``), never abort the process.
#[pyfunction]
fn _panic_for_tests(py: Python<'_>) {
    // Inside the released-GIL section, where the library's work runs.
    py.detach(|| panic!("a panic raised on purpose by nik._nik._panic_for_tests"))
}
