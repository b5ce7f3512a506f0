//! The command line: `speedbump study`, `check`, `merge`, `calibrate`, `export` and `modes`.
//! Each command parses its arguments, calls the library, and prints what it returns; the texts
//! and every decision a library user would want too are the library's (`report::console`,
//! `report::merge`, `report::modes`). [`is_input_error`] tells the binary which exit code an
//! error gets.

// The doc comments below are the commands' --help texts, where `<name>` means a placeholder.
#![allow(rustdoc::invalid_html_tags)]

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::export::ExportError;
use crate::model::ModelError;
use crate::optimize::{self, OptimizeError};
use crate::pipeline::PipelineError;
use crate::report::{self, MergeError, console, output, table};
use crate::road::ProfileError;
use crate::run::{Par, Shard};
use crate::study::{self, InputError, StudyError};

/// The exit statuses, for the --help of `speedbump` and of `speedbump study`.
const EXIT_STATUS: &str = "Exit status: 0 when the command has done its work (a study's flagged \
cases included: they are rows of its tables), 1 when `study --strict` found a flagged case, \
2 for input that cannot be used, 3 when the results could not be written, 130 when Ctrl-C \
stopped a study run (its results folder is left as it was; a second Ctrl-C ends it at once).";

/// Where to put a speed bump in front of a truck scale: simulates a truck crossing the bump,
/// measures how long its vibration takes to die down, and turns that into the minimum
/// bump-to-scale distance.
#[derive(Debug, Parser)]
#[command(name = "speedbump", version, about, long_about = None, after_help = EXIT_STATUS)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a study file: print the tables and write results/<study name>/.
    ///
    /// Writes summary.parquet, summary.csv, study.toml (the resolved study), report.md and the
    /// charts in plots/, series.parquet when the study asks for time series, and the
    /// optimisation and sensitivity files when it has those sections. The folder is replaced
    /// whole, so an interrupted run leaves the previous complete results or none.
    ///
    /// Cases flagged jumps, lift_off, not_settled or invalid are results too: their rows and
    /// the summary line say why, and the run exits 0 unless --strict.
    #[command(after_help = EXIT_STATUS)]
    Study {
        /// The study file (TOML), e.g. studies/paper.toml.
        file: PathBuf,
        /// Results folder [default: results/<study name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads, 0 to 1024; 0 uses every core.
        #[arg(long, default_value_t = 0, value_parser = parse_threads)]
        threads: usize,
        /// Print only where the results went and the short summary; no progress bar.
        #[arg(long, short)]
        quiet: bool,
        /// Run a study larger than the case limit (1 000 000).
        #[arg(long)]
        force: bool,
        /// Run only cases K, K+N, K+2N, ... and write <out>/parts/part-K-of-N.parquet; join
        /// the parts with `speedbump merge`.
        #[arg(long, value_name = "K/N", value_parser = parse_shard)]
        shard: Option<Shard>,
        /// Exit with status 1 when any case is flagged (jumps, lift_off, not_settled, invalid),
        /// for scripts that must stop on one; the results are written all the same.
        #[arg(long)]
        strict: bool,
    },
    /// Validate a study file and print how many cases it expands to, without running it.
    Check {
        /// The study file (TOML).
        file: PathBuf,
        /// Accept a study larger than the case limit.
        #[arg(long)]
        force: bool,
    },
    /// Join the shard parts in DIR/parts/ into DIR/summary.parquet and DIR/summary.csv, in case
    /// order.
    Merge {
        /// The results folder the shards wrote into (e.g. results/sweep).
        dir: PathBuf,
        /// The study file the shards ran, for a drawn study's quantiles, d_p and Sobol
        /// indices [default: the one the shards recorded in <dir>/parts/study-file.txt].
        #[arg(long)]
        study: Option<PathBuf>,
    },
    /// Fit vehicle parameters, within bounds, to measurements: target figures (a distance at a
    /// speed) or measured time series (CSV); writes results/<name>/calibration.md and charts.
    Calibrate {
        /// The calibration file (TOML), e.g. studies/calibrate_paper.toml.
        file: PathBuf,
        /// Results folder [default: results/<calibration name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads, 0 to 1024; 0 uses every core.
        #[arg(long, default_value_t = 0, value_parser = parse_threads)]
        threads: usize,
    },
    /// Write one case's A, B, output map, dt, input samples and the engine's accelerations to a
    /// JSON file, with the engine's time per case, for comparison with other tools
    /// (benches/peer/compare.py). A drawn case is exported with its run's values; a case on a
    /// study's rough road (`[road]`) under linear tyres as the bump's own part of each axle's
    /// road and the bump's own response, with the road it drew; under unilateral tyres it is
    /// refused, since road and bump do not superpose there.
    Export {
        /// The study file.
        file: PathBuf,
        /// The case number.
        #[arg(long, default_value_t = 0)]
        case: usize,
        /// The JSON file to write.
        #[arg(long)]
        out: PathBuf,
        /// Runs timed for the engine's median time per case, at least 1.
        #[arg(long, default_value_t = 50, value_parser = parse_repeats)]
        repeats: usize,
    },
    /// Print natural frequencies, damping ratios and static axle loads of each load state.
    ///
    /// FILE is a vehicle file (load states: curb and rated payload) or a study file (its
    /// vehicles and load states).
    Modes {
        /// A vehicle file (studies/vehicles/*.toml) or a study file.
        file: PathBuf,
        /// Time step used to build the model, s, 0 < dt <= 0.01 (only the discretisation
        /// depends on it).
        #[arg(long, default_value_t = 1e-3, value_parser = parse_dt)]
        dt: f64,
    },
}

/// A number of timed runs, at least 1.
fn parse_repeats(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("{s} is out of range: a whole number, repeats >= 1")),
    }
}

/// A worker-thread count, 0 (one per core) to [`crate::run::MAX_THREADS`].
fn parse_threads(s: &str) -> Result<usize, String> {
    let max = crate::run::MAX_THREADS;
    match s.parse::<usize>() {
        Ok(n) if n <= max => Ok(n),
        _ => Err(format!(
            "{s} is out of range: a whole number, 0 (one per core) <= threads <= {max}"
        )),
    }
}

/// A time step in seconds, `0 < dt <= 0.01`, as a study's `settings.dt`.
fn parse_dt(s: &str) -> Result<f64, String> {
    let dt: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if dt > 0.0 && dt <= 0.01 {
        Ok(dt)
    } else {
        Err(format!("{s} is out of range: 0 < dt <= 0.01 s"))
    }
}

/// `K/N` with 0 <= K < N.
fn parse_shard(s: &str) -> Result<Shard, String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("`{s}`: expected K/N, such as 0/4"))?;
    let k: usize = k
        .trim()
        .parse()
        .map_err(|_| format!("`{k}` is not a whole number"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("`{n}` is not a whole number"))?;
    Shard::new(k, n).ok_or_else(|| format!("{k}/{n} is out of range: 0 <= K < N"))
}

/// How a command that did its work ended, mapped to the exit code by the binary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Done (exit code 0), including a study whose flagged cases are in its results.
    Ok,
    /// `study --strict` ran and wrote its results, and some case is flagged (jumps, lift_off,
    /// not_settled, invalid): exit code 1, for scripts that stop on a flagged case.
    FlaggedUnderStrict,
}

/// Whether an error is the user's input (exit code 2) rather than the machine's (3): a study,
/// vehicle or calibration file that cannot be used, a model or bump it describes that cannot be
/// built, shard parts that do not make one set, or an error of a later stage that says its
/// input caused it.
pub fn is_input_error(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.is::<StudyError>()
            || c.is::<InputError>()
            || c.is::<ModelError>()
            || c.is::<ProfileError>()
            || c.is::<output::NotResults>()
            || c.downcast_ref::<PipelineError>()
                .is_some_and(PipelineError::is_input)
            || c.downcast_ref::<OptimizeError>()
                .is_some_and(OptimizeError::is_input)
            || c.downcast_ref::<ExportError>()
                .is_some_and(ExportError::is_input)
            || c.downcast_ref::<MergeError>()
                .is_some_and(MergeError::is_input)
            || c.downcast_ref::<report::ReportError>()
                .is_some_and(report::ReportError::is_input)
    })
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<Outcome> {
    match cli.command {
        Command::Study {
            file,
            out,
            threads,
            quiet,
            force,
            shard,
            strict,
        } => {
            let flagged = run_study(&file, out, threads, quiet, force, shard)?;
            Ok(if strict && flagged {
                Outcome::FlaggedUnderStrict
            } else {
                Outcome::Ok
            })
        }
        Command::Check { file, force } => run_check(&file, force),
        Command::Merge { dir, study } => run_merge(&dir, study),
        Command::Calibrate { file, out, threads } => run_calibrate(&file, out, threads),
        Command::Export {
            file,
            case,
            out,
            repeats,
        } => run_export(&file, case, &out, repeats),
        Command::Modes { file, dt } => run_modes(&file, dt),
    }
}

fn run_export(file: &Path, case: usize, out: &Path, repeats: usize) -> anyhow::Result<Outcome> {
    let study = study::load_study(file)?;
    let e =
        crate::export::export(&study, case, repeats).with_context(|| file.display().to_string())?;
    let json = serde_json::to_vec(&e).context("formatting the export")?;
    output::write_atomic(out, &json)?;
    let own = if e.tyre_law == "linear" {
        String::new()
    } else {
        format!(
            "; under {} tyres {} samples, {:.3} ms a case",
            e.tyre_law,
            e.t_model.len(),
            e.engine_ms_model
        )
    };
    println!(
        "wrote {} ({}: under linear tyres {} samples, engine {:.3} ms a case{own}; medians of {})",
        out.display(),
        e.description,
        e.t.len(),
        e.engine_ms,
        e.repeats
    );
    Ok(Outcome::Ok)
}

fn run_calibrate(file: &Path, out: Option<PathBuf>, threads: usize) -> anyhow::Result<Outcome> {
    use optimize::calibrate;
    let c = calibrate::load_calibration(file)?;
    let dir = out.unwrap_or_else(|| report::default_dir(c.name()));
    output::check_replaceable(&dir)?;
    let r = calibrate::run_calibration_with(&c, Par::Threads(threads))?;
    report::write_calibration(&c, &r, &dir)?;
    print!("{}", report::calibration::summary(&r));
    println!("wrote {}", dir.display());
    Ok(Outcome::Ok)
}

fn progress_bar(n: usize, quiet: bool) -> ProgressBar {
    let bar = ProgressBar::new(n as u64);
    if quiet || !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    } else {
        bar.set_draw_target(ProgressDrawTarget::stderr());
        if let Ok(style) =
            ProgressStyle::with_template("{bar:40} {pos}/{len} cases  {per_sec}  {eta} to go")
        {
            bar.set_style(style);
        }
    }
    bar
}

/// Runs a study (or one shard of it) and writes its results; returns whether a case is flagged.
fn run_study(
    file: &Path,
    out: Option<PathBuf>,
    threads: usize,
    quiet: bool,
    force: bool,
    shard: Option<Shard>,
) -> anyhow::Result<bool> {
    let study = study::load_study_with(file, force)?;
    let out_dir = out.unwrap_or_else(|| report::default_dir(&study.name));
    // A shard writes only `parts/` and leaves the rest, but the run after it would take the
    // folder for a results folder and replace it whole: a shard too writes only to a new or
    // empty folder or to a results folder.
    output::check_replaceable(&out_dir)?;
    let n = shard.map_or_else(|| study.n_cases(), |s| s.cases(&study).len());
    let bar = progress_bar(n, quiet);
    let par = Par::Threads(threads);
    stop_on_interrupt();
    let result = report::run_into(&out_dir, &study, shard, par, &|| bar.inc(1), &INTERRUPTED);
    bar.finish_and_clear();
    // A run stopped by Ctrl-C wrote nothing: whatever it ended with, that is what happened.
    if result.is_err() && INTERRUPTED.load(Ordering::SeqCst) {
        return Err(Interrupted { out: out_dir }.into());
    }
    let (run, written) = result?;
    for line in console::decision_lines(&run) {
        println!("{line}");
    }
    let n = run.digest.len();
    if !quiet && n <= MAX_PRINTED_CASES {
        print!("{}", table::render(&study, run.digest.first(n)));
        println!();
    } else if !quiet {
        println!(
            "({n} cases: tables are printed up to {MAX_PRINTED_CASES}; the summary has them all)"
        );
    }
    println!("wrote {}", written.path.display());
    println!("{}", console::Headline::new(&study, &run.digest));
    Ok(run.flagged() > 0)
}

/// Set by the first Ctrl-C (SIGINT) during a `study` run or a `merge`: no case (no group of a
/// merge's cases) starts after it, and the command ends without its results, leaving the
/// folder as it was. A second Ctrl-C ends the process at once.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// A `study` run or a `merge` stopped by Ctrl-C (exit code 130, the shell's for an interrupt).
#[derive(Debug, thiserror::Error)]
#[error("interrupted: no results written, {} is as it was", out.display())]
pub struct Interrupted {
    out: PathBuf,
}

/// From here on the first Ctrl-C sets [`INTERRUPTED`] instead of ending the process.
fn stop_on_interrupt() {
    #[cfg(unix)]
    // SAFETY: the handler only swaps an atomic and, the second time, restores the default
    // action and raises the signal again, all async-signal-safe.
    unsafe {
        libc::signal(
            libc::SIGINT,
            on_interrupt as extern "C" fn(libc::c_int) as libc::sighandler_t,
        );
    }
}

#[cfg(unix)]
extern "C" fn on_interrupt(_: libc::c_int) {
    if INTERRUPTED.swap(true, Ordering::SeqCst) {
        // SAFETY: signal(2) and raise(3) are async-signal-safe.
        unsafe {
            libc::signal(libc::SIGINT, libc::SIG_DFL);
            libc::raise(libc::SIGINT);
        }
    }
}

/// Whether `e` is a run stopped by Ctrl-C.
pub fn is_interrupted(e: &anyhow::Error) -> bool {
    e.chain().any(|c| c.is::<Interrupted>())
}

/// Largest run whose tables are printed; beyond it they would bury the summary.
const MAX_PRINTED_CASES: usize = crate::digest::KEPT_FIRST;

fn run_check(file: &Path, force: bool) -> anyhow::Result<Outcome> {
    let s = study::load_study_with(file, force)?;
    print!("{}", console::check_text(file, &s));
    Ok(Outcome::Ok)
}

fn run_merge(dir: &Path, study: Option<PathBuf>) -> anyhow::Result<Outcome> {
    // The study given, or else the one the shards recorded, if it is still there.
    let recorded = std::fs::read_to_string(report::merge::study_record(dir))
        .ok()
        .map(PathBuf::from);
    let file = study.or_else(|| recorded.clone().filter(|f| f.is_file()));
    let study = file.map(|f| study::load_study_with(&f, true)).transpose()?;
    stop_on_interrupt();
    let group = report::summary::ROW_GROUP;
    let merged = match report::merge::merge_by(dir, study.as_ref(), group, &INTERRUPTED) {
        Err(report::merge::MergeError::Stopped { .. }) => {
            return Err(Interrupted {
                out: dir.to_owned(),
            }
            .into());
        }
        Err(e @ report::merge::MergeError::NeedsStudy { .. }) => {
            // Say why the recorded study was not used, when the shards recorded one.
            return Err(match recorded.filter(|f| !f.is_file()) {
                Some(gone) => anyhow::Error::new(e).context(format!(
                    "the shards ran {}, which is no longer there",
                    gone.display()
                )),
                None => e.into(),
            });
        }
        merged => merged?,
    };
    println!(
        "merged {} parts, {} cases, into {}",
        merged.parts,
        merged.cases,
        merged.path.display()
    );
    if study.as_ref().is_some_and(|s| s.traffic.is_some()) {
        println!(
            "the traffic's table (traffic.csv) and the report are made by a whole run, not from \
             the parts: run the study without --shard for them"
        );
    }
    if let (Some(study), Some(groups)) = (&study, &merged.drawn) {
        for line in report::drawn::drawn_lines(study, groups) {
            println!("{line}");
        }
    }
    Ok(Outcome::Ok)
}

fn run_modes(file: &Path, dt: f64) -> anyhow::Result<Outcome> {
    for state in report::modes::loaded_vehicles(file)? {
        // A study's variant that cannot be built is an `invalid` case of the study, not an
        // error of it: said where its modes would be, and the others still given.
        match report::modes::modes_text(&state.vehicle, &state.label, dt) {
            Ok(text) => print!("{text}"),
            Err(e) => println!(
                "{} · {}: no modes, the vehicle cannot be built: {e} (a study runs its cases \
                 as `invalid`)\n",
                state.vehicle.name, state.label
            ),
        }
    }
    Ok(Outcome::Ok)
}
