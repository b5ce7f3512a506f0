//! Drawn (random) studies: uncertain inputs, the points at which the engine is run, and the
//! statistics of its results.
//!
//! A drawn study replaces each uncertain input of a simulation (truck mass, speed, tyre
//! stiffness, ...) by a probability law, runs the engine once per case on inputs drawn from
//! those laws, and summarises the per-case results. Its parts:
//!
//! * [`dist`]: the laws ([`Law`], truncated in a [`Distribution`]) and their inverse CDFs,
//!   which map a unit-cube coordinate to an input value.
//! * [`design`]: the unit-cube points ([`Design`]): Owen-scrambled Sobol points (Owen 1998;
//!   Burley 2020, "Practical Hash-based Owen Scrambling") or a Latin hypercube (McKay, Beckman &
//!   Conover 1979), each point computable on its own from the seed; and the [`Saltelli`]
//!   arrangement of a base design for sensitivity analysis, in SALib's run order.
//! * [`sobol`]: first-order (Saltelli et al. 2010) and total-order (Jansen 1999) Sobol indices
//!   with SALib's bootstrap intervals ([`sobol_indices`]).
//! * [`mod@quantile`]: sample quantiles with distribution-free order-statistic intervals (Hahn &
//!   Meeker, *Statistical Intervals*) ([`quantile()`]).
//!
//! Errors are `Result<_, String>` whose message names the fault and the valid range; the caller
//! adds where the value came from (file, line, key).

pub mod design;
pub mod dist;
pub mod quantile;
pub mod sobol;

pub use design::{Design, Method, Saltelli};
pub use dist::{Distribution, Law};
pub use quantile::{Quantile, quantile};
pub use sobol::{Indices, sobol_indices};
