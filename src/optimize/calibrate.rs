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
//! mapped to the unit box; a scan of a grid over it comes first, because a distance at a speed
//! is a step-like function of a damping (the decay time jumps by half a period when an
//! oscillation peak crosses the `ε·P` band) and a local solver alone would stop on the first
//! plateau; Nelder–Mead (argmin) then refines from the best grid point. Points outside the box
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
//! TOML; unknown keys are errors, and every rejected value is reported as
//! `file:line: key `k`: why` with the valid range (exit code 2).
//!
//! | key | type, unit | default | valid | meaning |
//! |---|---|---|---|---|
//! | `name` | string | required | letters, digits, `-`, `_` | names the results folder `results/<name>/` |
//! | `description` | string | `""` | | free text |
//! | `vehicle` | path | required | a vehicle file | relative to the calibration file |
//! | `payload` | number, kg | `0` when neither is given | >= 0; not with `payload_fraction` | payload carried |
//! | `payload_fraction` | number | | 0 to 2; the vehicle has a rated payload | payload as a fraction of `payload.rated` |
//! | `[bump]` | table | required | | the one bump: `kind`, `height`, `width`, `ramp`, `file`, `contact` as in a study's `[[bump]]` (single numbers, m), and an optional `name` |
//! | `[settings]` | table | | | `dt`, `epsilon`, `criterion`, `max_horizon`, `horizon_safety` as in a study |
//! | `[[parameter]]` | array of tables | required | at least one, paths unique | a parameter to fit |
//! | `parameter.path` | override path | required | an element and field of the vehicle (`tandem.damping`, `body.mass`) | what to fit |
//! | `parameter.min`, `parameter.max` | number, SI | required | finite, `min < max` | the box; values inside it that make the vehicle invalid are allowed and penalised |
//! | `[[target]]` | array of tables | `[]` | | a target figure: a required distance at a speed |
//! | `target.label` | string | `""` | | shown in the report |
//! | `target.speed_kmh` | number, km/h | required | 0 < v <= 200 | crossing speed |
//! | `target.distance_m` | number, m | required | > 0 | the required distance to match |
//! | `target.weight` | number | 1 | > 0 | weight `w` of its squared residual |
//! | `[[measured]]` | array of tables | `[]` | at least one `[[target]]` or `[[measured]]` | a measured time series |
//! | `measured.file` | path | required | CSV: a header `t_s,<signal>,...`, then rows of numbers; t strictly increasing, at least 3 rows, each fitted column not all zero | relative to the calibration file; `t_s` from the front tyre meeting the bump |
//! | `measured.signals` | list of column names | every column but `t_s` | output signals of the vehicle: `body`, `pitch`, `axle{i}` (accelerations), `tyre_force_axle{i}` (dynamic part, N), `deflection{s}` (m) | the columns to fit; other columns are ignored |
//! | `measured.speed_kmh` | number, km/h | required | 0 < v <= 200 | speed of the measured crossing |
//! | `measured.weight` | number | 1 | > 0 | weight `w` of each of its signals' mean squared residual |
//! | `[solver]` | table | | | |
//! | `solver.scan` | integer | 41, 11, 6, 4 points for 1, 2, 3, 4 parameters, then 3 (1 beyond 3^n > 10 000) | >= 1, `scan^n <= 100 000` | grid points per parameter, bounds included; 1 starts at the centre of the box |
//! | `solver.max_iters` | integer | 200 | 1 to 10 000 | Nelder–Mead iterations |
//! | `solver.tolerance` | number | 1e-12 | >= 0 | Nelder–Mead stops when the standard deviation of the cost over its simplex is below this |
//! | `[report]` | table | | | |
//! | `report.speeds_kmh` | values, km/h | the target and measured speeds | 0 < v <= 200 | the trend: distances at these speeds with the fitted (and the vehicle file's) parameters |
//! | `report.reference_trend` | string | `""` | | a published trend in words, printed beside the trend table |
//! | `[[report.reference]]` | `label`, `speed_kmh`, `distance_m` | `[]` | speed > 0, distance >= 0 | published or measured distances shown beside the trend |
//!
//! # Results
//!
//! [`write_calibration`] replaces the folder it is given (the CLI gives `results/<name>/`) whole
//! with `calibration.md` (fitted values, residuals, quality, the trend beside the references),
//! `calibration.csv` (one row per parameter: `path,fitted,min,max,nominal`),
//! `calibration.toml` (the calibration file as given), `residuals.csv` (when series are fitted:
//! `series,signal,t_s,measured,simulated,residual`) and `plots/calibration_fit.png`: measured
//! against simulated for series; for targets only, target and simulated distance against speed
//! with the trend line (with series and a trend, that chart is `plots/calibration_trend.png`).
//!
//! References: Nelder & Mead, "A simplex method for function minimization", Computer Journal
//! 7 (1965); argmin's `NelderMead`; the seed study (JIFS 2018, doi 10.3233/JIFS-169402) for the
//! distance criterion; MODEL.md section 6.

mod fit;
mod input;
mod write;

use std::path::{Path, PathBuf};

pub use fit::{
    Evaluation, INVALID_RESIDUAL, SeriesFit, TargetFit, TrendCell, TrendPoint, evaluate,
    run_calibration, run_calibration_with,
};
pub use write::write_calibration;

use crate::model::Vehicle;
use crate::sim::Settings;
use crate::study::{Bump, LoadAmount, ReferencePoint, Source, StudyError};

/// A calibration file, resolved: the vehicle read, the measured series loaded, every value
/// checked.
#[derive(Debug, Clone)]
pub struct Calibration {
    pub name: String,
    pub description: String,
    /// The calibration file.
    pub file: PathBuf,
    /// Its text, copied into the results so the folder says how it was made.
    pub text: String,
    /// The vehicle as its file gives it (curb, no payload).
    pub vehicle: Vehicle,
    pub vehicle_file: PathBuf,
    /// The load state; a fraction is of the rated payload of the vehicle being evaluated.
    pub load: LoadAmount,
    pub bump: Bump,
    pub settings: Settings,
    pub parameters: Vec<Parameter>,
    pub targets: Vec<Target>,
    pub measured: Vec<Measured>,
    pub solver: SolverOptions,
    pub report: ReportOptions,
}

impl Calibration {
    /// The name of the calibration, which names its results folder.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Total weight `Σ w` of the fitted terms: one per target, one per measured signal.
    pub fn total_weight(&self) -> f64 {
        let t: f64 = self.targets.iter().map(|t| t.weight).sum();
        let m: f64 = self
            .measured
            .iter()
            .map(|m| m.weight * m.signals.len() as f64)
            .sum();
        t + m
    }
}

/// A fitted parameter and its box.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Override path, `element.field` (see [`Vehicle::set`]).
    pub path: String,
    /// Lower bound, in the field's SI unit.
    pub min: f64,
    /// Upper bound, > `min`.
    pub max: f64,
    /// The value in the vehicle file.
    pub nominal: f64,
}

/// A required distance to match at a speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    pub label: String,
    /// km/h, > 0.
    pub speed_kmh: f64,
    /// m, > 0.
    pub distance_m: f64,
    /// Weight of the squared residual, > 0.
    pub weight: f64,
}

/// A measured crossing: sample times and one or more signals.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// The CSV file.
    pub file: PathBuf,
    /// km/h, > 0.
    pub speed_kmh: f64,
    /// Weight of each signal's mean squared residual, > 0.
    pub weight: f64,
    /// Sample times from the front tyre meeting the bump, s, strictly increasing.
    pub time: Vec<f64>,
    pub signals: Vec<MeasuredSignal>,
}

/// One measured signal.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredSignal {
    /// Output signal name (`body`, `pitch`, `axle1`, ...).
    pub name: String,
    /// Samples at [`Measured::time`], in the signal's SI unit.
    pub values: Vec<f64>,
    /// `sqrt(mean(y²))`, > 0: the scale of the residuals.
    pub rms: f64,
}

/// How the fit searches.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverOptions {
    /// Grid points per parameter of the initial scan, bounds included; 1: the box centre only.
    pub scan: usize,
    /// Most Nelder–Mead iterations.
    pub max_iters: u64,
    /// Nelder–Mead stops when the standard deviation of the simplex's costs is below this.
    pub tolerance: f64,
}

/// What the report shows besides the fit.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportOptions {
    /// Speeds of the trend, km/h.
    pub speeds_kmh: Vec<f64>,
    /// Published or measured distances shown beside the trend.
    pub references: Vec<ReferencePoint>,
    /// A published trend in words.
    pub reference_trend: String,
}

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
    pub fit: Evaluation,
    /// The same at the vehicle file's values, for comparison.
    pub nominal: Evaluation,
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

    /// A few lines for the terminal.
    pub fn summary(&self) -> String {
        write::summary(self)
    }
}

/// Reads a calibration file and everything it refers to (vehicle file, measured series, a
/// polyline bump).
pub fn load_calibration(path: &Path) -> Result<Calibration, StudyError> {
    let src = Source::read(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok(input::resolve(&src, &dir)?)
}

/// Resolves a calibration from its text; `dir` is where its relative paths start.
pub fn resolve_calibration(
    src: &Source,
    dir: &Path,
) -> Result<Calibration, crate::study::InputError> {
    input::resolve(src, dir)
}
