//! Calibration: chosen vehicle parameters fitted, within bounds, to measurements by least
//! squares.
//!
//! A calibration file names a vehicle, a load state, one bump and the parameters to fit (override
//! paths such as `tandem.damping`, each with a box `[min, max]`), and what to fit them to:
//!
//! - **target figures**, a required distance `d*` at a speed, with the relative residual
//!   `r = (d_sim - d*)/d*`;
//! - **measured time series**, a CSV of time against one or more signals (body acceleration from
//!   a test rig, say), with the residual `r_k = (y_sim(t_k) - y_meas(t_k)) / rms(y_meas)` at
//!   every measured sample time `t_k`; the simulated series is interpolated linearly to `t_k`,
//!   and `t` is measured from the front tyre meeting the bump, as in the engine's series.
//!
//! The fit minimises `S = Σ_targets w·r² + Σ_series w·mean_k(r_k²)` (so that, by default, a
//! series of any length counts as much as one target figure) over the box. The parameters are
//! mapped to the unit box; a scan of a grid over it comes first, because under the crossing
//! criterion a distance at a speed is a step-like function of every parameter (the decay time
//! jumps by half a period when an oscillation peak crosses the `ε·P` band), and even under the
//! envelope criterion parts of a box may not be simulated, so a local solver alone would stop
//! on the first plateau or edge; Nelder–Mead (argmin) then refines from the best grid point. Points outside the box
//! are evaluated at the nearest point of the box plus a quadratic penalty, so the solver is
//! pushed back inside. A parameter set that cannot be simulated (an invalid vehicle, such as a
//! negative stiffness) gives every residual the value [`INVALID_RESIDUAL`]; a decay that never
//! settles counts as the longest distance the engine could report, `v·(t_exit + max_horizon)`.
//! Either way the cost stays finite.
//!
//! Fit quality: the RMS of the residuals, `sqrt(S / Σ w)`, and for each series also
//! `R² = 1 - Σ(y_sim - y_meas)² / Σ(y_meas - mean y_meas)²`.
//!
//! # The calibration file
//!
//! TOML, read by [`load_calibration`]: its keys, their defaults and valid ranges are tabled in
//! [`crate::study::calibration`], which reads it as the study reader reads a study.
//!
//! # Results
//!
//! [`report::write_calibration`](crate::report::write_calibration) replaces the folder it is
//! given (the CLI gives `results/<name>/`) whole with `calibration.md` (fitted values, residuals, quality, the trend beside the references),
//! `calibration.csv` (one row per parameter: `path,fitted,min,max,nominal`),
//! `calibration.toml` (the calibration file as given), `residuals.csv` (when series are fitted:
//! `series,signal,t_s,measured,simulated,residual`) and `plots/calibration_fit.png`: measured
//! against simulated for series; for targets only, target and simulated distance against speed
//! with the trend line (with series and a trend, that chart is `plots/calibration_trend.png`).
//!
//! References: Nelder & Mead, "A simplex method for function minimization", Computer Journal
//! 7 (1965); argmin's `NelderMead`; the seed study (JIFS 2018, doi 10.3233/JIFS-169402) for the
//! distance criterion; docs/physics.md section 6.

mod fit;

pub use fit::{
    FitEvaluation, INVALID_RESIDUAL, NoDistance, SeriesFit, TargetFit, TrendCell, TrendPoint,
    Unsimulable, evaluate, run_calibration, run_calibration_with,
};

pub use crate::study::calibration::{
    Calibration, MAX_ITERS, MAX_SCAN_POINTS, MeasuredSeries, MeasuredSignal, Parameter,
    ReportOptions, SolverOptions, Target, load_calibration, resolve_calibration,
};

/// A fitted parameter in the result.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedParameter {
    pub path: String,
    pub value: f64,
    pub min: f64,
    pub max: f64,
    /// The value in the vehicle file.
    pub nominal: f64,
    /// Within 1e-6 of the box width of a bound: the optimum may lie outside the box.
    pub at_bound: bool,
}

/// What a calibration gives.
#[derive(Debug, Clone)]
pub struct CalibrationResult {
    pub name: String,
    pub parameters: Vec<FittedParameter>,
    /// Residuals and quality at the fitted values.
    pub fit: FitEvaluation,
    /// The same at the vehicle file's values, for comparison.
    pub nominal: FitEvaluation,
    /// Cost evaluations of the fit (scan and Nelder–Mead).
    pub evaluations: usize,
    /// Of which the scan.
    pub scan_evaluations: usize,
    /// Nelder–Mead iterations.
    pub iterations: u64,
    /// Why Nelder–Mead stopped.
    pub termination: String,
    /// Distances at `report.speeds_kmh`.
    pub trend: Vec<TrendPoint>,
}

impl CalibrationResult {
    /// RMS of the residuals at the fitted values, `sqrt(S / Σ w)`.
    pub fn rms(&self) -> f64 {
        self.fit.rms
    }

    /// The fitted values, in the order of the file's `[[parameter]]`.
    pub fn values(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.value).collect()
    }
}
