//! What a study leaves behind: the summary table (docs/physics.md section 8), its console form
//! and the lines printed around it ([`console`]), the vehicles' static loads and modes
//! ([`modes`]), the time series, the charts and the Markdown report, written as one results
//! folder ([`write_results`]), or a shard's part of it joined later by [`merge()`]; the files
//! and sections of an optimisation and of a screening; and a calibration's folder
//! ([`write_calibration`]).
//!
//! References: docs/physics.md section 8 (the summary's columns).

pub mod calibration;
pub mod charts;
pub mod console;
pub mod drawn;
pub mod figures;
pub mod markdown;
pub mod merge;
pub mod modes;
pub mod optimization;
pub mod output;
pub mod results;
pub mod summary;
pub mod table;
pub mod traffic;

pub use calibration::write_calibration;
pub use merge::{MergeError, merge, part_path};
pub use output::WriteError;
pub use results::{Written, default_dir, run_into, write_results, write_results_on};

use polars::error::PolarsError;

/// Why results could not be written: never the input's fault (exit code 3), but for a run
/// written as it goes ([`run_into`]), whose cases or decisions may fail as the input says.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The run itself failed ([`run_into`]).
    #[error(transparent)]
    Run(#[from] crate::pipeline::PipelineError),
    /// A table could not be built or encoded.
    #[error("building {what}")]
    Table {
        what: String,
        #[source]
        source: PolarsError,
    },
    #[error(transparent)]
    Chart(#[from] charts::ChartError),
    #[error(transparent)]
    Write(#[from] WriteError),
}

impl ReportError {
    /// Whether the user's input caused the error: only where the run itself says so (a
    /// resolved study always has results that can be written; the disk or the folder may not
    /// take them).
    pub fn is_input(&self) -> bool {
        match self {
            ReportError::Run(e) => e.is_input(),
            _ => false,
        }
    }
}

/// The error of building or encoding the table `what`.
fn table_error(what: impl Into<String>) -> impl FnOnce(PolarsError) -> ReportError {
    let what = what.into();
    move |source| ReportError::Table { what, source }
}

impl From<crate::run::RunError> for ReportError {
    fn from(e: crate::run::RunError) -> Self {
        ReportError::Run(e.into())
    }
}
