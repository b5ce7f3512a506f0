//! Time-domain simulation: matrix exponential, first-order-hold discretisation, the bound of the
//! free response, and the ways of stepping a traversal (one truck driving over the bump: plain
//! stepping of every sample, and the fast modal path that evaluates only the samples that can
//! change a reported number).
//!
//! Layers, each importing only those below it: `expm`, `kernel`, `decay_bound` (the
//! exponential-sum bound of a free signal and when it falls to a threshold) and `metrics` at the
//! bottom; `discretize`, `bound` (the terms of that bound from the complex modal form) and
//! `modal` (real modal form); `plant`; `weigh`; `traversal` (settings, results, timing, horizon
//! and the assembly of a result, shared by every path); `record` (what is read off a
//! traversal's samples); then the paths, `stepped` and `fast`; and `case`, which picks one.

pub mod bound;
mod case;
mod contact;
pub mod decay_bound;
pub mod discretize;
pub mod expm;
mod fast;
mod kernel;
pub mod metrics;
pub mod modal;
pub mod plant;
mod record;
mod rough;
mod scan;
mod stepped;
mod traversal;
mod unilateral;
pub mod weigh;

pub use case::{Workspace, run_case, run_case_stepped};
pub use decay_bound::Unsettled;
pub use discretize::Discretized;
pub use plant::Plant;
pub use rough::{RoughCase, run_case_on_road};
pub use traversal::{
    COMFORT_FLOOR, CaseResult, ComfortResult, DecayCriterion, LiftOff, MTVV_WINDOW, NotSettled,
    Series, Settings, SignalResult, TyreLaw, axle_groups, road_input,
};
