//! Time-domain simulation: matrix exponential, first-order-hold discretisation, stepping, the
//! free-response bound and the metrics of a crossing.

pub mod bound;
pub mod case;
pub mod discretize;
pub mod expm;
mod fast;
mod kernel;
pub mod metrics;
pub mod modal;
pub mod plant;
pub mod weigh;

pub use case::{
    CaseResult, LiftOff, NotSettled, Series, Settings, SignalResult, Workspace, run_case,
    run_case_stepped,
};
pub use discretize::Discretized;
pub use plant::Plant;
