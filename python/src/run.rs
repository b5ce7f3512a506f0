//! `run_study`: a study file run as `speedbump study` runs it, kept in memory as a [`StudyRun`]
//! (its summary as Parquet bytes, its time series on request) until `write` writes the command
//! line's results folder.
//!
//! The run goes on a thread of its own (`pipeline::run_until`, on the pool `threads` asks for),
//! while the calling thread waits with the interpreter released and wakes every
//! [`POLL`] to check for signals (`Python::check_signals`, which raises `KeyboardInterrupt` on
//! Ctrl-C) and to report progress. On an exception it sets the run's stop flag, waits for the
//! cases already running (an optimisation or a screening stops at its next candidate
//! evaluation), and raises: nothing was written, since only `write` writes.
//!
//! References: `src/cli.rs` (`run_study`), `src/pipeline.rs` (`run_until`); the PyO3 user
//! guide, "Signal handling".

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes};
use speedbump::keypath::KeyPath;
use speedbump::optimize::design::DesignResult;
use speedbump::optimize::sensitivity::Sensitivity;
use speedbump::pipeline::{self, PipelineError, Run};
use speedbump::report::output::{self, NotResults};
use speedbump::report::{self, summary};
use speedbump::run::{CaseRow, MAX_THREADS, Par};
use speedbump::study::{self, Study, StudyError};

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
    /// `[sensitivity]`, `traffic` for one with traffic shares, `quantiles`, `design` and (with
    /// `sobol = true`) `sobol` for a drawn study; the results folder holds each as `<name>.csv`.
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
    /// as `speedbump study` does, replacing it whole; returns the folder. A folder that holds
    /// other files is refused, as the command line refuses it, with an `InputError`.
    #[pyo3(signature = (dir=None))]
    fn write(&self, py: Python<'_>, dir: Option<PathBuf>) -> PyResult<PathBuf> {
        let dir = dir.unwrap_or_else(|| report::default_dir(&self.study.name));
        let written = detached(py, || {
            output::check_replaceable(&dir).map_err(Refused::Folder)?;
            report::write_results(&dir, &self.run()).map_err(Refused::Write)
        })?;
        match written {
            Ok(w) => Ok(w.path),
            Err(Refused::Folder(e)) => Err(not_results(py, &e)),
            Err(Refused::Write(e)) => Err(errors::report_error(&e)),
        }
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

/// Why `write` wrote nothing.
enum Refused {
    /// The folder holds other files.
    Folder(NotResults),
    /// The results could not be written.
    Write(report::ReportError),
}

/// The `InputError` for a folder `write` will not replace, naming `write`'s own way out where
/// the command line's names `--out`.
fn not_results(py: Python<'_>, e: &NotResults) -> PyErr {
    errors::input_error(
        py,
        &study::InputError {
            file: "write()".into(),
            line: None,
            key: KeyPath::root().key("dir"),
            message: e
                .to_string()
                .replace("give --out another folder", "give write() another folder"),
        },
    )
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

/// `e` with the command line's way past the case limit, `--force`, named as `run_study` takes
/// it.
fn forced(e: StudyError) -> StudyError {
    match e {
        StudyError::Input(mut i) => {
            i.message = i.message.replace("pass --force", "pass force=True");
            StudyError::Input(i)
        }
        other => other,
    }
}

/// What the worker thread hands back.
type Outcome = (Vec<CaseRow>, Option<DesignResult>, Option<Sensitivity>);

/// Runs the study file `path` on `threads` worker threads (None or 0: one per core; any
/// integer, numpy's included, up to [`MAX_THREADS`]), calling `progress(done, total)` while it
/// runs when given. `force` runs a study larger than the case limit, as the command line's
/// `--force` does.
#[pyfunction]
#[pyo3(signature = (path, threads=None, progress=None, *, force=false))]
pub fn run_study(
    py: Python<'_>,
    path: PathBuf,
    threads: Option<Bound<'_, PyAny>>,
    progress: Option<Bound<'_, PyAny>>,
    force: bool,
) -> PyResult<StudyRun> {
    guarded(|| {
        let threads = thread_count(threads.as_ref()).map_err(|e| errors::input_error(py, &e))?;
        run_file(py, &path, threads, progress.as_ref(), force)
    })
}

/// The worker-thread count `threads` asks for, checked as the command line checks `--threads`:
/// a whole number (anything with `__index__`, not a bool), 0 (one per core) to [`MAX_THREADS`];
/// None is 0.
fn thread_count(threads: Option<&Bound<'_, PyAny>>) -> Result<usize, study::InputError> {
    let Some(value) = threads else {
        return Ok(0);
    };
    let n = if value.is_instance_of::<PyBool>() {
        None
    } else {
        value.extract::<i64>().ok()
    };
    match n.and_then(|n| usize::try_from(n).ok()) {
        Some(n) if n <= MAX_THREADS => Ok(n),
        _ => Err(study::InputError {
            file: "run_study()".into(),
            line: None,
            key: KeyPath::root().key("threads"),
            message: format!(
                "{} is out of range: a whole number, 0 (one per core) <= threads <= \
                 {MAX_THREADS}",
                value
                    .repr()
                    .map_or_else(|_| "the value".into(), |r| r.to_string())
            ),
        }),
    }
}

fn run_file(
    py: Python<'_>,
    path: &Path,
    threads: usize,
    progress: Option<&Bound<'_, PyAny>>,
    force: bool,
) -> PyResult<StudyRun> {
    let study = detached(py, || study::load_study_with(path, force))?
        .map_err(|e| errors::study_error(py, &forced(e)))?;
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
