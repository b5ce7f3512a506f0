//! One study from its cases to its decisions, as one [`Run`]: the rows of its cases (every case,
//! or one [`Shard`] of them) and, for a whole study that has the sections, the bump design
//! optimisation (`[optimize]`, with the optimum run as cases of the study) and the sensitivity
//! screening (`[sensitivity]`), and for a study with a traffic mix what the traffic needs
//! (`optimize::traffic`). `report::write_results` writes a run as its results folder.
//!
//! The parts run one after the other, each on a pool of the threads [`Par`] gives (or on the
//! calling thread for [`Par::Seq`]), so a run's results are the same for every `Par`. Nothing is
//! written here: a run that fails part-way leaves the disk as it was.
//!
//! ```no_run
//! use speedbump::{pipeline, report, run, study};
//! let s = study::load_study("studies/paper.toml".as_ref())?;
//! let run = pipeline::run(&s, run::Par::Threads(0))?;
//! let written = report::write_results("results/paper".as_ref(), &run)?;
//! println!("{} cases, {} flagged; wrote {}", run.rows.len(), run.flagged(), written.path.display());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! References: the seed study (JIFS 2018, doi 10.3233/JIFS-169402) for what a case computes;
//! `optimize::design` and `optimize::sensitivity` for the decisions.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::digest::Digest;
use crate::optimize::OptimizeError;
use crate::optimize::design::{DesignResult, optimize_until};
use crate::optimize::drawn::{GroupResult, analyse_cases};
use crate::optimize::sensitivity::{Sensitivity, screen_until};
use crate::optimize::traffic::{Crossing, TrafficNeed, traffic_needs};
use crate::run::{BLOCK, CaseRow, Par, RunError, Shard, run_blocks};
use crate::study::Study;

/// What a study gave.
#[derive(Debug, Clone)]
pub struct Run<'s> {
    pub study: &'s Study,
    /// The shard that was run, `None` for the whole study.
    pub shard: Option<Shard>,
    /// One row per case run, in case order; none for a run whose rows went to a sink as they
    /// came ([`run_streamed`]).
    pub rows: Vec<CaseRow>,
    /// What the charts, the report and the decisions read of the rows.
    pub digest: Digest,
    /// The optimisation, when the study has `[optimize]` and the whole study was run.
    pub design: Option<DesignResult>,
    /// The screening, when the study has `[sensitivity]` and the whole study was run.
    pub sensitivity: Option<Sensitivity>,
    /// What the traffic needs, when the study gives a traffic mix and the whole study was run.
    pub traffic: Option<Vec<TrafficNeed>>,
    /// What a drawn study answers, per group of its listed values, when the whole study was
    /// run.
    pub drawn: Option<Vec<GroupResult>>,
}

impl Run<'_> {
    /// Cases whose outcome is not `ok` (jumps, lift_off, not_settled, invalid).
    pub fn flagged(&self) -> usize {
        self.digest.flagged()
    }
}

pub use crate::run::flagged;

/// Why a study could not be run.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    #[error(transparent)]
    Cases(#[from] RunError),
    #[error("optimisation")]
    Optimize(#[source] OptimizeError),
    #[error("sensitivity")]
    Sensitivity(#[source] OptimizeError),
}

impl PipelineError {
    /// Whether the user's input caused the error (exit code 2), such as an `[optimize]` over a
    /// study none of whose vehicle and load states can be simulated.
    pub fn is_input(&self) -> bool {
        match self {
            PipelineError::Cases(e) => e.is_input(),
            PipelineError::Optimize(e) | PipelineError::Sensitivity(e) => e.is_input(),
        }
    }
}

/// Runs the whole of `study` as `par` says.
pub fn run(study: &Study, par: Par) -> Result<Run<'_>, PipelineError> {
    run_with(study, None, par, &|| {})
}

/// Runs `shard` of `study` (the whole study for `None`), calling `done` after each case. The
/// optimisation and the screening belong to the whole study: a shard runs only its cases.
pub fn run_with<'s>(
    study: &'s Study,
    shard: Option<Shard>,
    par: Par,
    done: &(dyn Fn() + Sync),
) -> Result<Run<'s>, PipelineError> {
    run_until(study, shard, par, done, &AtomicBool::new(false))
}

/// As [`run_with`], stopping once `stop` is set (by another thread, or by `done`): no case
/// starts after it (`run::run_cases_until`), nor a candidate of the optimisation or a factor
/// or trajectory of the screening, and the run ends with [`RunError::Stopped`]. A run that is
/// not stopped gives what [`run_with`] gives.
pub fn run_until<'s>(
    study: &'s Study,
    shard: Option<Shard>,
    par: Par,
    done: &(dyn Fn() + Sync),
    stop: &AtomicBool,
) -> Result<Run<'s>, PipelineError> {
    let mut rows = Vec::new();
    let mut run = run_streamed(study, shard, par, done, stop, &mut |block| {
        rows.extend(block);
        Ok::<(), PipelineError>(())
    })?;
    run.rows = rows;
    Ok(run)
}

/// As [`run_until`], but the rows are handed to `each` a block of [`BLOCK`] cases at a time, in
/// case order, and not kept: `each` owns them, the run keeps their digest, and its
/// [`Run::rows`] is empty. Its digest, decisions and everything else are those of
/// [`run_until`], which collects the blocks. An error of `each` ends the run at once.
pub fn run_streamed<'s, E>(
    study: &'s Study,
    shard: Option<Shard>,
    par: Par,
    done: &(dyn Fn() + Sync),
    stop: &AtomicBool,
    each: &mut (dyn FnMut(Vec<CaseRow>) -> Result<(), E> + Send),
) -> Result<Run<'s>, E>
where
    E: From<PipelineError> + From<RunError> + Send,
{
    let (first, step) = shard.map_or((0, 1), |s| (s.index(), s.count()));
    let mut indices = (first..study.n_cases()).step_by(step).peekable();
    let mut blocks = std::iter::from_fn(|| {
        indices.peek()?;
        Some(
            indices
                .by_ref()
                .take(BLOCK)
                .map(|i| study.case(i))
                .collect(),
        )
    });
    let mut digest = Digest::new(study, shard.is_none());
    digest.reserve((study.n_cases() + step - 1 - first) / step);
    run_blocks::<E>(study, &mut blocks, par, done, stop, &mut |rows| {
        for r in &rows {
            digest.add(study, r);
        }
        each(rows)
    })?;
    Ok(finish(study, shard, digest, par, stop)?)
}

/// The run of `digest`, without its rows, with the decisions of a whole run.
fn finish<'s>(
    study: &'s Study,
    shard: Option<Shard>,
    digest: Digest,
    par: Par,
    stop: &AtomicBool,
) -> Result<Run<'s>, PipelineError> {
    let stopped = || -> Result<(), PipelineError> {
        if stop.load(Ordering::Relaxed) {
            Err(RunError::Stopped.into())
        } else {
            Ok(())
        }
    };
    let whole = shard.is_none();
    let design = match (&study.optimize, whole) {
        (Some(spec), true) => {
            stopped()?;
            let design = optimize_until(study, spec, par, stop);
            stopped()?;
            Some(design.map_err(PipelineError::Optimize)?)
        }
        _ => None,
    };
    let sensitivity = match (&study.sensitivity, whole) {
        (Some(spec), true) => {
            stopped()?;
            let screening = screen_until(study, spec, par, stop);
            stopped()?;
            Some(screening.map_err(PipelineError::Sensitivity)?)
        }
        _ => None,
    };
    let (traffic, drawn) = if whole {
        decide(study, &digest)
    } else {
        (None, None)
    };
    Ok(Run {
        study,
        shard,
        rows: Vec::new(),
        digest,
        design,
        sensitivity,
        traffic,
        drawn,
    })
}

/// What the traffic needs and what a drawn study answers, from the digest of a whole run.
pub fn decide(
    study: &Study,
    digest: &Digest,
) -> (Option<Vec<TrafficNeed>>, Option<Vec<GroupResult>>) {
    let traffic = study.traffic.as_ref().and_then(|_| {
        let crossings: Vec<Crossing> = digest
            .briefs()
            .map(|b| {
                let flagged = b.flagged();
                Crossing {
                    case: b.case(),
                    flagged,
                    distance: b.distance().filter(|_| !flagged),
                    d_class: b.d_class().filter(|_| !flagged),
                }
            })
            .collect();
        traffic_needs(study, &crossings)
    });
    let drawn = digest.drawn().and_then(|drawn| {
        let case = |i: usize| digest.brief(i).case();
        analyse_cases(study, &case, drawn)
    });
    (traffic, drawn)
}
