//! Library errors as Python exceptions: the whole message chain (the
//! library's words and their causes), raised as the `OSError` subclass
//! of an I/O cause (`FileNotFoundError` with `filename` set, …) and as
//! `ValueError` otherwise.

use std::error::Error;
use std::io::ErrorKind;
use std::path::Path;

use pyo3::PyErr;
use pyo3::exceptions::{
    PyFileNotFoundError, PyIsADirectoryError, PyOSError, PyPermissionError, PyValueError,
};

/// `e` and its sources, joined by ": " (each once: a wrapper that repeats
/// its source's words is skipped).
pub fn message(e: &dyn Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let words = s.to_string();
        if !text.contains(&words) {
            text.push_str(": ");
            text.push_str(&words);
        }
        source = s.source();
    }
    text
}

fn io_cause<'a>(e: &'a (dyn Error + 'static)) -> Option<&'a std::io::Error> {
    let mut next: Option<&(dyn Error + 'static)> = Some(e);
    while let Some(err) = next {
        if let Some(io) = err.downcast_ref::<std::io::Error>() {
            return Some(io);
        }
        next = err.source();
    }
    None
}

/// `e` as a Python exception; `path` is the file it is about, if any
/// (the `filename` of an `OSError`).
pub fn to_py(e: &(dyn Error + 'static), path: Option<&Path>) -> PyErr {
    let text = message(e);
    let Some(io) = io_cause(e) else {
        return PyValueError::new_err(text);
    };
    let errno = io.raw_os_error().unwrap_or(0);
    let file = path.map(|p| p.display().to_string());
    match io.kind() {
        ErrorKind::NotFound => PyFileNotFoundError::new_err((errno, text, file)),
        ErrorKind::PermissionDenied => PyPermissionError::new_err((errno, text, file)),
        ErrorKind::IsADirectory => PyIsADirectoryError::new_err((errno, text, file)),
        _ => PyOSError::new_err((errno, text, file)),
    }
}

/// A `ValueError` with `text`.
pub fn value_error(text: impl Into<String>) -> PyErr {
    PyValueError::new_err(text.into())
}
