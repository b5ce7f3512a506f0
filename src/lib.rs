//! speedbump: where to put a speed bump in front of a truck scale.
//!
//! A pitch-plane truck model crosses a bump profile; the engine simulates the vibration with an
//! exact first-order-hold discretisation, measures how long each signal takes to decay, and turns
//! the body's decay time into the minimum bump-to-scale distance.
//!
//! References: the seed study, "Reasonable position of speed bump before truck scale based on
//! triaxial truck vibration characteristics", J. Intelligent & Fuzzy Systems, 2018,
//! doi 10.3233/JIFS-169402; N. J. Higham, "The scaling and squaring method for the matrix
//! exponential revisited", SIAM J. Matrix Anal. Appl. 26(4), 2005.

pub mod cli;
pub mod digest;
pub mod export;
pub mod keypath;
pub mod model;
pub mod optimize;
pub mod pipeline;
pub mod report;
pub mod road;
pub mod run;
pub mod samples;
pub mod sim;
pub mod study;
pub mod uq;

/// Standard gravity used throughout the engine, m/s².
pub const G: f64 = 9.81;
