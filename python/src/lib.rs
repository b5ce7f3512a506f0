//! The Python module `speedbump._native`: a study run as the command line runs it, one case
//! without a study file, and a vehicle's modes, for `speedbump/__init__.py` to hand to Python as
//! polars frames and numpy arrays.
//!
//! Every input goes through the engine's own readers (a single case is a study written in memory
//! from the call's arguments), so a bad input raises `speedbump.InputError` with the command
//! line's `file:line: key` message. A study runs on a thread of its own while the calling thread
//! waits with the interpreter released, checking for signals between waits, so other Python
//! threads keep running and Ctrl-C stops the run with `KeyboardInterrupt`: between cases, and
//! in an optimisation or a screening between candidate evaluations. A single case and the
//! modes also run with the interpreter released. A panic anywhere below is caught and raised as
//! `RuntimeError`; none unwinds into Python.
//!
//! References: the PyO3 user guide, "Parallelism" (`Python::detach`) and "Signal handling"
//! (`Python::check_signals`); the CPython C API manual, "Thread State and the Global Interpreter
//! Lock".

mod convert;
mod errors;
mod modes;
mod run;
mod simulate;

use pyo3::prelude::*;

/// The extension module: `InputError`, `StudyRun`, `Samples`, `MAX_THREADS` and the three entry
/// points.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InputError", m.py().get_type::<errors::InputError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MAX_THREADS", speedbump::run::MAX_THREADS)?;
    m.add_class::<run::StudyRun>()?;
    m.add_class::<convert::Samples>()?;
    m.add_function(wrap_pyfunction!(run::run_study, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(modes::modes, m)?)?;
    Ok(())
}
