//! `run_study`: a study file run as `speedbump study` runs it, kept in memory as a [`StudyRun`]
//! (its summary as Parquet bytes, its time series on request) until `write` writes the command
//! line's results folder.
//!
//! The run goes on a thread of its own (`pipeline::run_until`, on the pool `threads` asks for),
//! while the calling thread waits with the interpreter released and wakes every
//! [`POLL`] to check for signals (`Python::check_signals`, which raises `KeyboardInterrupt` on
//! Ctrl-C) and to report progress. On an exception it sets the run's stop flag, waits for the
//! cases already running, and raises: nothing was written, since only `write` writes.
//!
//! References: `src/cli.rs` (`run_study`), `src/pipeline.rs` (`run_until`); the PyO3 user
//! guide, "Signal handling".

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use pyo3::prelude::*;
use pyo3::types::PyBytes;
use speedbump::optimize::design::DesignResult;
use speedbump::optimize::sensitivity::Sensitivity;
use speedbump::pipeline::{self, PipelineError, Run};
use speedbump::report::{self, summary};
use speedbump::run::{CaseRow, Par};
use speedbump::study::{self, Study};

use crate::errors::{self, detached, guarded};

/// How long the calling thread waits between checks for signals: short enough that Ctrl-C
/// answers at once, long enough that the checks cost nothing beside the cases.
const POLL: Duration = Duration::from_millis(50);

/// A study that has run: its rows, decisions and summary, held until written.
#[pyclass(frozen, module = "speedbump._native")]
pub struct StudyRun {
    study: Study,
    rows: Vec<CaseRow>,
    design: Option<DesignResult>,
    sensitivity: Option<Sensitivity>,
    /// The summary table as Parquet, the bytes `summary.parquet` holds: built on first use, so
    /// a run that is only written pays for it once.
    summary: OnceLock<Vec<u8>>,
}

#[pymethods]
impl StudyRun {
    /// The study's name (its results folder is `results/<name>`).
    #[getter]
    fn name(&self) -> &str {
        &self.study.name
    }

    /// The study file, as given.
    #[getter]
    fn file(&self) -> PathBuf {
        self.study.file.clone()
    }

    /// Number of cases run.
    fn __len__(&self) -> usize {
        self.rows.len()
    }

    /// Cases whose outcome is not `ok` (jumps, lift_off, not_settled, invalid).
    #[getter]
    fn flagged(&self) -> usize {
        pipeline::flagged(&self.rows)
    }

    /// The summary table as Parquet bytes (`summary.parquet`).
    fn summary_parquet<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        if self.summary.get().is_none() {
            let bytes = detached(py, || {
                summary::summary_frame(&self.study, &self.rows)
                    .and_then(|mut df| summary::to_parquet(&mut df))
            })?
            .map_err(|e| errors::internal("building the summary table", &e))?;
            // Another thread may have built it meanwhile: the same bytes either way.
            let _ = self.summary.set(bytes);
        }
        Ok(PyBytes::new(py, self.summary.get().expect("set above")))
    }

    /// The time series in long format as Parquet bytes (`series.parquet`), or None when the
    /// study keeps none.
    fn series_parquet<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyBytes>>> {
        if self.study.series_cases.is_empty() {
            return Ok(None);
        }
        let bytes = detached(py, || {
            summary::series_frame(&self.rows).and_then(|mut df| summary::to_parquet(&mut df))
        })?
        .map_err(|e| errors::internal("building the time series", &e))?;
        Ok(Some(PyBytes::new(py, &bytes)))
    }

    /// The decision tables beside the summary, as `(name, Parquet bytes)`: `optimize_history`
    /// and `optimum` for a study with `[optimize]`, `sensitivity` and `morris` for one with
    /// `[sensitivity]`; the results folder holds each as `<name>.csv`.
    fn tables_parquet<'py>(&self, py: Python<'py>) -> PyResult<Vec<(String, Bound<'py, PyBytes>)>> {
        let encoded = detached(py, || -> Result<Vec<(String, Vec<u8>)>, String> {
            let tables = report::optimization::decision_tables(&self.run())
                .map_err(|e| errors::chain(&e))?;
            tables
                .into_iter()
                .map(|(name, mut df)| {
                    summary::to_parquet(&mut df)
                        .map(|bytes| (name.to_owned(), bytes))
                        .map_err(|e| errors::chain(&e))
                })
                .collect()
        })?
        .map_err(|e| {
            pyo3::exceptions::PyRuntimeError::new_err(format!("building the tables: {e}"))
        })?;
        Ok(encoded
            .into_iter()
            .map(|(name, bytes)| (name, PyBytes::new(py, &bytes)))
            .collect())
    }

    /// Writes the results folder `dir` (default `results/<name>`, from the working directory)
    /// as `speedbump study` does, replacing it whole; returns the folder.
    #[pyo3(signature = (dir=None))]
    fn write(&self, py: Python<'_>, dir: Option<PathBuf>) -> PyResult<PathBuf> {
        let dir = dir.unwrap_or_else(|| Path::new("results").join(&self.study.name));
        let written = detached(py, || report::write_results(&dir, &self.run()))?;
        written
            .map(|w| w.path)
            .map_err(|e| errors::report_error(&dir, &e))
    }

    fn __repr__(&self) -> String {
        format!(
            "<StudyRun {}: {} cases, {} flagged>",
            self.study.name,
            self.rows.len(),
            pipeline::flagged(&self.rows)
        )
    }
}

impl StudyRun {
    fn run(&self) -> Run<'_> {
        let digest = speedbump::digest::Digest::of(&self.study, &self.rows, true);
        let (traffic, drawn) = pipeline::decide(&self.study, &digest);
        Run {
            study: &self.study,
            shard: None,
            rows: self.rows.clone(),
            digest,
            design: self.design.clone(),
            sensitivity: self.sensitivity.clone(),
            traffic,
            drawn,
        }
    }
}

/// What the worker thread hands back.
type Outcome = (Vec<CaseRow>, Option<DesignResult>, Option<Sensitivity>);

/// Runs the study file `path` on `threads` worker threads (0: one per core), calling
/// `progress(done, total)` while it runs when given.
#[pyfunction]
#[pyo3(signature = (path, threads=0, progress=None))]
pub fn run_study(
    py: Python<'_>,
    path: PathBuf,
    threads: usize,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<StudyRun> {
    guarded(|| run_file(py, &path, threads, progress.as_ref()))
}

fn run_file(
    py: Python<'_>,
    path: &Path,
    threads: usize,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<StudyRun> {
    let study =
        detached(py, || study::load_study(path))?.map_err(|e| errors::study_error(py, &e))?;
    let total = study.n_cases();
    let tick = |done: usize| -> PyResult<()> {
        match progress {
            Some(f) => f.call1((done, total)).map(|_| ()),
            None => Ok(()),
        }
    };
    let par = Par::Threads(threads);
    let work = |stop: &AtomicBool, done: &AtomicUsize| -> Result<Outcome, PipelineError> {
        let count = || {
            done.fetch_add(1, Ordering::Relaxed);
        };
        let run = pipeline::run_until(&study, None, par, &count, stop)?;
        Ok((run.rows, run.design, run.sensitivity))
    };
    let (rows, design, sensitivity) =
        interruptible(py, work, tick)?.map_err(|e| errors::pipeline_error(py, &e))?;
    tick(total)?;
    Ok(StudyRun {
        study,
        rows,
        design,
        sensitivity,
        summary: OnceLock::new(),
    })
}

/// Runs `work` on a thread of its own, giving it a stop flag and a counter of cases done,
/// while this thread waits with the interpreter released. Every [`POLL`] it checks for signals
/// and calls `tick` with the count; an exception from either sets the stop flag, waits for the
/// worker to stop between cases and is raised. A panic in `work` is raised as `RuntimeError`.
fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool, &AtomicUsize) -> T + Send,
    mut tick: impl FnMut(usize) -> PyResult<()>,
) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    let done = AtomicUsize::new(0);
    let waiter = std::thread::current();
    std::thread::scope(|s| {
        let worker = s.spawn(|| {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(&stop, &done)));
            waiter.unpark();
            r
        });
        while !worker.is_finished() {
            py.detach(|| std::thread::park_timeout(POLL));
            if worker.is_finished() {
                break;
            }
            if let Err(e) = py
                .check_signals()
                .and_then(|()| tick(done.load(Ordering::Relaxed)))
            {
                stop.store(true, Ordering::Relaxed);
                // The cases already running finish; nothing they give is kept.
                let _ = py.detach(|| worker.join());
                return Err(e);
            }
        }
        match py.detach(|| worker.join()) {
            Ok(Ok(t)) => Ok(t),
            Ok(Err(payload)) | Err(payload) => Err(errors::panic_error(payload)),
        }
    })
}
