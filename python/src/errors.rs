//! The engine's errors as Python exceptions, and the guard that keeps panics out of Python.
//!
//! The command line maps an error to an exit code (`cli::is_input_error`: 2 for an input that
//! cannot be used, 3 for the machine's failures); here the same split picks the exception:
//! `speedbump.InputError` (a `ValueError`) for the input's fault, carrying the command line's
//! one-line message and its `file`, `line` and `key` (a results folder that would replace other
//! files is the input's fault too); `OSError` for results that cannot be written;
//! `RuntimeError` for everything else. Messages are the error and its causes joined by
//! `: `, as the command line prints them.
//!
//! References: `src/cli.rs` (`is_input_error`) and `src/main.rs` (how errors are printed).

use std::any::Any;
use std::error::Error;
use std::fmt::Display;
use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use speedbump::pipeline::PipelineError;
use speedbump::report::ReportError;
use speedbump::study::{self, StudyError};

create_exception!(
    speedbump,
    InputError,
    PyValueError,
    "An input the engine cannot use: a study, vehicle or polyline file, or an argument. The \
     message is the command line's, `file:line: key `k`: why`, with the valid range; the \
     attributes `file`, `line` and `key` hold its parts (None where the message has none)."
);

/// `e` and its causes, joined by `: `, as the command line prints an error.
pub(crate) fn chain(e: &dyn Error) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        out.push_str(": ");
        out.push_str(&c.to_string());
        cause = c.source();
    }
    out
}

/// An `InputError` with the engine's message and its parts.
pub(crate) fn input_error(py: Python<'_>, e: &study::InputError) -> PyErr {
    let err = InputError::new_err(e.to_string());
    let parts = || -> PyResult<()> {
        let value = err.value(py);
        value.setattr("file", e.file.to_string_lossy().into_owned())?;
        value.setattr("line", e.line)?;
        value.setattr("key", e.key.to_string())?;
        Ok(())
    };
    match parts() {
        Ok(()) => err,
        Err(other) => other,
    }
}

/// An `InputError` that has only a message: no file, line or key.
pub(crate) fn input_message(py: Python<'_>, message: impl Display) -> PyErr {
    let err = InputError::new_err(message.to_string());
    let value = err.value(py);
    for name in ["file", "line", "key"] {
        if let Err(other) = value.setattr(name, py.None()) {
            return other;
        }
    }
    err
}

/// A study that cannot be read or resolved: always the input's fault.
pub(crate) fn study_error(py: Python<'_>, e: &StudyError) -> PyErr {
    match e {
        StudyError::Input(i) => input_error(py, i),
        StudyError::Read(r) => {
            let err = input_message(py, chain(r));
            let _ = err
                .value(py)
                .setattr("file", r.file.to_string_lossy().into_owned());
            err
        }
    }
}

/// A run that failed: the input's fault when the engine says so, else the machine's.
pub(crate) fn pipeline_error(py: Python<'_>, e: &PipelineError) -> PyErr {
    if e.is_input() {
        input_message(py, chain(e))
    } else {
        PyRuntimeError::new_err(chain(e))
    }
}

/// Results that could not be written: the message names the file or folder once, as the
/// command line prints it.
pub(crate) fn report_error(e: &ReportError) -> PyErr {
    PyOSError::new_err(chain(e))
}

/// A failure of the engine's own (a table that cannot be encoded, say).
pub(crate) fn internal(what: &str, e: &dyn Error) -> PyErr {
    PyRuntimeError::new_err(format!("{what}: {}", chain(e)))
}

/// The `RuntimeError` for a caught panic, with its message.
pub(crate) fn panic_error(payload: Box<dyn Any + Send>) -> PyErr {
    let message = payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "no message".to_owned());
    PyRuntimeError::new_err(format!(
        "the speedbump engine failed ({message}); please report this with the input that caused it"
    ))
}

/// Runs `f` with the interpreter released, so that other Python threads run meanwhile; a panic
/// in `f` becomes a `RuntimeError`.
pub(crate) fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| catch_unwind(AssertUnwindSafe(f)))
        .map_err(panic_error)
}

/// Runs `f` holding the interpreter; a panic in `f` becomes a `RuntimeError`.
pub(crate) fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| Err(panic_error(payload)))
}
