//! Python values to checked rows of numbers, and the thread pool a call
//! runs on.
//!
//! An argument is taken as numpy sees it (`numpy.asarray`): a float64
//! C-contiguous array is read in place, anything else (lists, other
//! dtypes, strided views) converted once. Its shape is one row `(w,)` or
//! a batch `(N, w)`; every entry must be finite. Errors name the
//! argument, the shape wanted and got, and the first bad entry.

use numpy::{AllowTypeChange, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use crate::errors::value_error;

/// Rows of `width` numbers from a Python argument.
pub struct Rows<'py> {
    /// The array, borrowed read-only while this lives.
    array: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    /// Its values in C order, when the array is not C-contiguous.
    copied: Option<Vec<f64>>,
    /// The argument was one row, `(width,)`, not a batch.
    pub single: bool,
    pub width: usize,
}

impl Rows<'_> {
    pub fn values(&self) -> &[f64] {
        match &self.copied {
            Some(v) => v,
            None => self
                .array
                .as_slice()
                .expect("checked C-contiguous when made"),
        }
    }

    pub fn len(&self) -> usize {
        self.values().len().checked_div(self.width).unwrap_or(0)
    }

    pub fn row(&self, k: usize) -> &[f64] {
        &self.values()[k * self.width..(k + 1) * self.width]
    }
}

/// The shape of an array in numpy's words: `(5, 2)`, `(3,)`, `()`.
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        s => format!(
            "({})",
            s.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// `ob` as rows of `width` numbers: shape `(width,)` or `(N, width)`.
/// `what` says what a row is (`"x, y, z"`), for the error message.
pub fn checked_rows<'py>(
    ob: &Bound<'py, PyAny>,
    name: &str,
    width: usize,
    what: &str,
) -> PyResult<Rows<'py>> {
    let array: PyArrayLikeDyn<'py, f64, AllowTypeChange> = ob.extract().map_err(|e| {
        PyTypeError::new_err(format!(
            "{name} must be an array of numbers of shape (N, {width}) ({what}), got {}: {e}",
            ob.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "?".into())
        ))
    })?;
    let shape = array.shape().to_vec();
    let single = match shape.as_slice() {
        [w] if *w == width => true,
        [_, w] if *w == width => false,
        _ => {
            return Err(value_error(format!(
                "{name} must have shape (N, {width}) or ({width},) ({what}), got {}",
                shape_text(&shape)
            )));
        }
    };
    // `as_slice` accepts Fortran order too; rows need C order.
    let copied = match array.is_c_contiguous() && array.as_slice().is_ok() {
        true => None,
        false => Some(array.as_array().iter().copied().collect()),
    };
    let rows = Rows {
        array,
        copied,
        single,
        width,
    };
    let values = rows.values();
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        let (r, c) = (k / width, k % width);
        let at = if single {
            format!("{name}[{c}]")
        } else {
            format!("{name}[{r}, {c}]")
        };
        return Err(value_error(format!(
            "{at} is {}: every value must be a finite number",
            values[k]
        )));
    }
    Ok(rows)
}

/// Runs `work` on `threads` worker threads (`None`: all cores, rayon's
/// global pool), with the GIL released.
pub fn on_threads<T, F>(py: Python<'_>, threads: Option<usize>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> T + Send,
{
    match threads {
        None => Ok(py.detach(work)),
        Some(0) => Err(value_error(
            "threads must be at least 1 (or None for all cores), got 0",
        )),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| value_error(format!("cannot start {n} threads: {e}")))?;
            Ok(py.detach(|| pool.install(work)))
        }
    }
}
