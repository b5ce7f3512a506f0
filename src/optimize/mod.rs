//! Decisions from the model: bump design optimisation, sensitivity of the results to every
//! parameter, and calibration of vehicle parameters to measurements.
//!
//! This layer computes; the report layer writes what it found (`report::optimization`,
//! `report::calibration`). Every search takes a [`Par`](crate::run::Par): its candidates are
//! evaluated on a pool of that many threads, or all on the calling thread, with the same result.

pub mod calibrate;
pub mod design;
pub mod drawn;
pub mod sensitivity;
pub mod traffic;

use crate::model::ModelError;
use crate::run::RunError;

/// Why an optimisation, a screening or a calibration could not be done.
#[derive(Debug, thiserror::Error)]
pub enum OptimizeError {
    /// No (vehicle, load) of the study gives a model that can be simulated: named the first,
    /// with why.
    #[error(
        "no valid vehicle and load state to optimise for (vehicle `{vehicle}` with load `{load}`)"
    )]
    NoValidPlant {
        vehicle: String,
        load: String,
        #[source]
        source: ModelError,
    },
    /// The screening's base case is not a case of the study.
    #[error("case {case} is out of range: the study has {cases} cases")]
    CaseOutOfRange { case: usize, cases: usize },
    /// The solver failed (argmin's error).
    #[error("the optimiser failed")]
    Solver(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// The solver ended without a best point.
    #[error("the optimiser returned no point")]
    NoPoint,
    #[error(transparent)]
    Run(#[from] RunError),
}

impl OptimizeError {
    /// Whether the user's input caused the error (exit code 2): a study with no vehicle and load
    /// state that can be simulated, or a base case that is not one of its cases.
    pub fn is_input(&self) -> bool {
        match self {
            OptimizeError::NoValidPlant { .. } | OptimizeError::CaseOutOfRange { .. } => true,
            OptimizeError::Run(e) => e.is_input(),
            OptimizeError::Solver(_) | OptimizeError::NoPoint => false,
        }
    }
}
