//! Library errors as Python exceptions, with the command line's words: the message is what
//! `promptnav` prints after `promptnav: error: ` (the error's cause chain, `{:#}` as anyhow
//! formats it), and the class follows the error's own [`Classify`]: bad input is a
//! `ValueError` (a `FileNotFoundError` where a file the caller named is missing), a failure
//! while working a `RuntimeError`.

use promptnav::error::{Classified, Classify};
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyValueError};
use pyo3::PyErr;

/// `e` as a Python exception; `missing` says a file the caller named does not exist.
pub fn to_py<E>(e: E, missing: bool) -> PyErr
where
    E: Classify + std::error::Error + Send + Sync + 'static,
{
    let bad = e.is_bad_input();
    let msg = format!("{:#}", anyhow::Error::new(Classified::new(e)));
    if missing {
        PyFileNotFoundError::new_err(msg)
    } else if bad {
        PyValueError::new_err(msg)
    } else {
        PyRuntimeError::new_err(msg)
    }
}

/// A library error whose class decides (no missing-file case).
pub fn lib_err<E>(e: E) -> PyErr
where
    E: Classify + std::error::Error + Send + Sync + 'static,
{
    to_py(e, false)
}

/// Bad input described in words (an argument only the Python API has).
pub fn bad(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// Refuses use of an object in a process other than the one that made it: its worker
/// threads (and their EGL contexts) did not survive `fork`, so a call would wait forever.
pub fn check_process(made_in: u32, what: &str) -> Result<(), PyErr> {
    let now = std::process::id();
    if now == made_in {
        Ok(())
    } else {
        Err(PyRuntimeError::new_err(format!(
            "this {what} was made in process {made_in} and cannot be used in process {now} \
             (after fork its worker threads and EGL contexts are gone); make it in the process \
             that uses it"
        )))
    }
}
