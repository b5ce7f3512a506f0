//! The run layer: a resolved study's cases set up, simulated and reduced to rows.
//!
//! The study layer (`crate::study`) reads the input and yields a `Study`; this layer runs it.
//! [`setup`] is the one place a case becomes what the simulation needs (the vehicle in its load
//! state with its model's tyres, the plant, the road paths, the settings): the runner, export,
//! optimisation, sensitivity, calibration and the Python package all build cases through it.
//! [`cases`] runs a study's cases (all, or one [`Shard`]) sequentially or on a pool of threads
//! ([`Par`]), one row per case; [`shard`] splits a study into parts for several machines.
//!
//! References: the seed study (JIFS 2018, doi 10.3233/JIFS-169402) for what a case computes;
//! docs/physics.md for every equation.

pub mod cases;
mod rough;
pub mod setup;
pub mod shard;

pub use cases::{
    BLOCK, CaseOutcome, CaseRow, flagged, run_blocks, run_cases, run_cases_until, run_study,
};
pub use rough::{RoughSetup, rough_setup};
pub use setup::{CaseSetup, SetupError, VehicleSetup, case_setup};
pub use shard::Shard;

use rayon::prelude::*;

/// The most worker threads a run may ask for: well above any one machine's cores, and few
/// enough that starting them takes a fraction of a second (a pool of 20 000 took minutes).
pub const MAX_THREADS: usize = 1024;

/// How to run: on this thread, or on a pool of `n` threads (0: one per core).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Par {
    Seq,
    Threads(usize),
}

/// Why a study's cases could not be run: the machine's fault, never the input's.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The pool of worker threads that [`Par::Threads`] asks for could not be started.
    #[error("cannot start {}", threads_text(*.threads))]
    Threads {
        /// The thread count asked for (0: one per core).
        threads: usize,
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
    /// The caller's stop flag was set before every case had run ([`run_cases_until`]).
    #[error("stopped before every case had run")]
    Stopped,
}

impl RunError {
    /// Whether the user's input caused the error (never: a run of a resolved study fails only
    /// for want of threads, or because its caller stopped it).
    pub fn is_input(&self) -> bool {
        false
    }
}

fn threads_text(threads: usize) -> String {
    match threads {
        0 => "a worker thread per core".into(),
        1 => "1 worker thread".into(),
        n => format!("{n} worker threads"),
    }
}

impl Par {
    /// Runs `f` as `self` says: on this thread for [`Par::Seq`], or inside a pool of its own
    /// threads, so that every rayon iterator `f` runs holds to the thread count. `f` is told
    /// which (`true`: on the pool), so that it iterates plainly under `Seq`.
    pub fn install<T: Send>(self, f: impl FnOnce(bool) -> T + Send) -> Result<T, RunError> {
        match self {
            Par::Seq => Ok(f(false)),
            Par::Threads(threads) => rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map(|pool| pool.install(|| f(true)))
                .map_err(|source| RunError::Threads { threads, source }),
        }
    }
}

/// `f` over `items`, in their order: on the current pool's threads if `parallel`, else on this
/// thread. The result is the same either way.
pub(crate) fn map_items<T: Sync, R: Send>(
    parallel: bool,
    items: &[T],
    f: impl Fn(&T) -> R + Sync + Send,
) -> Vec<R> {
    if parallel {
        items.par_iter().map(f).collect()
    } else {
        items.iter().map(f).collect()
    }
}
