//! The calibration file: read in two stages, as a study file is (deserialised exactly as
//! written, unknown keys and wrong types rejected; then resolved into a [`Calibration`] with the
//! vehicle and the measured series read and every value checked against the range the table
//! below documents). Its bump, load, settings, speeds and references are resolved by the same
//! functions as a study's. The calibration in the other layers: `optimize::calibrate` fits the
//! parameters, `report::calibration` writes the results; `measured` reads the measured series.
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
//! | `tyre_damping` | number, N·s/m | each axle's, from the vehicle file | 0 to 1e5 | the damping of every tyre, as a study's `[[model]]` sets it (the paper's assumption: 0) |
//! | `[bump]` | table | required | | the one bump: `kind`, `height`, `width`, `ramp`, `file`, `contact` as in a study's `[[bump]]` (single numbers, m), and an optional `name` |
//! | `[settings]` | table | | | `dt`, `epsilon`, `criterion`, `max_horizon`, `horizon_safety`, `tyre`, `decay` as in a study |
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
//!
//! References: `studies/README.md` (the keys a study shares); docs/physics.md section 6.

mod measured;

pub use measured::{MeasuredSeries, MeasuredSignal};

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::keypath::KeyPath;
use crate::model::{ParamId, Vehicle};
use crate::sim::Settings;
use crate::study::bump::resolve_bump;
use crate::study::check::{Range, check_name, speed_range};
use crate::study::common::{payload, read_vehicle, references, speeds};
use crate::study::models::MAX_TYRE_DAMPING;
use crate::study::raw::{RawBump, RawBumpKind, RawContact, RawReference, RawSettings, RawValues};
use crate::study::settings::{bump_support, check_dt, check_samples, resolve_settings};
use crate::study::source::{InputError, Source};
use crate::study::{Bump, LoadAmount, ReferencePoint, StudyError};
use measured::{RawMeasured, resolve_measured, weight};

/// Most grid points the initial scan may take: a guard against `scan` written for one parameter
/// and applied to many.
pub const MAX_SCAN_POINTS: usize = 100_000;

/// Most Nelder–Mead iterations a file may ask for.
pub const MAX_ITERS: i64 = 10_000;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCalibration {
    name: String,
    #[serde(default)]
    description: String,
    /// Vehicle file, relative to the calibration file.
    vehicle: String,
    /// kg.
    payload: Option<f64>,
    /// Of the rated payload.
    payload_fraction: Option<f64>,
    /// Damping of every tyre, N·s/m, as a study's `[[model]]` sets it.
    tyre_damping: Option<f64>,
    bump: RawOneBump,
    #[serde(default)]
    settings: RawSettings,
    parameter: Vec<RawParameter>,
    #[serde(default)]
    target: Vec<RawTarget>,
    #[serde(default)]
    measured: Vec<RawMeasured>,
    #[serde(default)]
    solver: RawSolver,
    #[serde(default)]
    report: RawReport,
}

/// A study's `[[bump]]` keys, single numbers, `name` optional.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOneBump {
    name: Option<String>,
    kind: RawBumpKind,
    height: Option<f64>,
    width: Option<f64>,
    ramp: Option<f64>,
    file: Option<String>,
    #[serde(default)]
    contact: RawContact,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParameter {
    path: String,
    min: f64,
    max: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTarget {
    #[serde(default)]
    label: String,
    speed_kmh: f64,
    distance_m: f64,
    weight: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSolver {
    scan: Option<i64>,
    max_iters: Option<i64>,
    tolerance: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReport {
    speeds_kmh: Option<RawValues>,
    #[serde(default)]
    reference_trend: String,
    #[serde(default)]
    reference: Vec<RawReference>,
}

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
    pub measured: Vec<MeasuredSeries>,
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
    /// Where the path sits in [`Calibration::vehicle`].
    pub id: ParamId,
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

impl RawOneBump {
    /// The same bump as a study's `[[bump]]` of single numbers, named after its kind unless
    /// named, so that one function resolves both.
    fn as_study_bump(&self) -> RawBump {
        RawBump {
            name: self
                .name
                .clone()
                .unwrap_or_else(|| self.kind.name().to_owned()),
            kind: self.kind,
            height: self.height.map(RawValues::One),
            width: self.width.map(RawValues::One),
            ramp: self.ramp.map(RawValues::One),
            zip: Vec::new(),
            file: self.file.clone(),
            points: None,
            contact: Some(self.contact),
        }
    }
}

/// Reads a calibration file and everything it refers to (vehicle file, measured series, a
/// polyline bump).
pub fn load_calibration(path: &Path) -> Result<Calibration, StudyError> {
    let src = Source::read(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok(resolve_calibration(&src, &dir)?)
}

/// Resolves a calibration from its text; `dir` is where its relative paths start.
pub fn resolve_calibration(src: &Source, dir: &Path) -> Result<Calibration, InputError> {
    let raw: RawCalibration = src.parse_as("calibration")?;
    let root = KeyPath::root();
    check_name(src, &raw.name)?;
    let (mut vehicle, vehicle_file) = read_vehicle(src, root.key("vehicle"), dir, &raw.vehicle)?;
    if let Some(ct) = raw.tyre_damping {
        let range = Range::closed(0.0, MAX_TYRE_DAMPING).unit("N·s/m");
        let ct = range.check(src, root.key("tyre_damping"), ct)?;
        for a in &mut vehicle.axles {
            a.tyre_damping = ct;
        }
    }
    let load = resolve_load(src, &raw, &vehicle)?;
    let bump = resolve_bump(src, dir, &root.key("bump"), &raw.bump.as_study_bump())?
        .pop()
        .expect("a bump of single numbers has one variant");
    let settings = resolve_settings(src, &raw.settings, vehicle.bodies.len(), vehicle.n_axles())?;
    let parameters = resolve_parameters(src, &raw.parameter, &vehicle)?;
    let targets = resolve_targets(src, &raw.target)?;
    let paths = bump
        .paths(&vehicle)
        .map_err(|e| src.error(root.key("bump"), e.to_string()))?;
    let measured = raw
        .measured
        .iter()
        .enumerate()
        .map(|(i, m)| resolve_measured(src, dir, i, m, &vehicle, &paths, &settings))
        .collect::<Result<Vec<_>, _>>()?;
    if targets.is_empty() && measured.is_empty() {
        return Err(src.error(
            root.key("target"),
            "nothing to fit: give at least one [[target]] (a distance at a speed) or \
             [[measured]] (a time series)",
        ));
    }
    let solver = resolve_solver(src, &raw.solver, parameters.len())?;
    let report = resolve_report(src, &raw.report, &targets, &measured)?;
    let c = Calibration {
        name: raw.name.clone(),
        description: raw.description.clone(),
        file: src.path.clone(),
        text: src.text.clone(),
        vehicle,
        vehicle_file,
        load,
        bump,
        settings,
        parameters,
        targets,
        measured,
        solver,
        report,
    };
    check_time_step(src, &c)?;
    Ok(c)
}

/// The time step resolves the bump at the fastest speed and keeps every case of the fit within
/// the sample limit at the slowest, with the fitted lengths at the ends of their boxes.
fn check_time_step(src: &Source, c: &Calibration) -> Result<(), InputError> {
    let speeds: Vec<f64> = c
        .targets
        .iter()
        .map(|t| t.speed_kmh)
        .chain(c.measured.iter().map(|m| m.speed_kmh))
        .chain(c.report.speeds_kmh.iter().copied())
        .collect();
    let bumps = std::slice::from_ref(&c.bump);
    check_dt(src, &c.settings, bumps, &speeds)?;
    let v = &c.vehicle;
    let fitted_max = |field: &str, value: f64| {
        c.parameters
            .iter()
            .filter(|p| {
                v.axles
                    .iter()
                    .any(|a| p.path == format!("{}.{field}", a.name))
            })
            .map(|p| p.max)
            .fold(value, f64::max)
    };
    // The vehicle as far-reaching as the fit may make it: its largest fitted tyre radius and
    // cam lengths on every axle.
    let mut widest = v.clone();
    let radius = v.axles.iter().map(|a| a.tyre_radius).fold(0.0, f64::max);
    let radius = fitted_max("tyre_radius", radius);
    for a in &mut widest.axles {
        a.tyre_radius = radius;
        if let Some(cam) = &mut a.cam {
            cam.a_e = fitted_max("cam_a_e", cam.a_e);
            cam.l_s = fitted_max("cam_l_s", cam.l_s);
        }
    }
    let support = bump_support(bumps, &[widest]);
    let v_min = speeds.iter().copied().fold(f64::INFINITY, f64::min);
    let wheelbase = fitted_max("x", v.wheelbase());
    check_samples(src, &c.settings, v_min, wheelbase, support)
}

fn resolve_load(
    src: &Source,
    raw: &RawCalibration,
    vehicle: &Vehicle,
) -> Result<LoadAmount, InputError> {
    let root = KeyPath::root();
    let vehicles = std::slice::from_ref(vehicle);
    match (raw.payload, raw.payload_fraction) {
        (None, None) => Ok(LoadAmount::Mass(0.0)),
        (Some(m), None) => payload(src, root.key("payload"), &root, m, false, vehicles),
        (None, Some(f)) => {
            let key = root.key("payload_fraction");
            payload(src, key.clone(), &key, f, true, vehicles)
        }
        (Some(_), Some(_)) => Err(src.error(
            root.key("payload_fraction"),
            "give at most one of `payload` (kg) or `payload_fraction` (of rated)",
        )),
    }
}

fn resolve_parameters(
    src: &Source,
    raw: &[RawParameter],
    vehicle: &Vehicle,
) -> Result<Vec<Parameter>, InputError> {
    let key = KeyPath::root().key("parameter");
    if raw.is_empty() {
        return Err(src.error(
            key,
            "the list is empty: give at least one [[parameter]] to fit",
        ));
    }
    let mut out: Vec<Parameter> = Vec::with_capacity(raw.len());
    for (i, p) in raw.iter().enumerate() {
        let k = key.index(i);
        let id = vehicle
            .locate(&p.path)
            .map_err(|e| src.error(k.key("path"), e.to_string()))?;
        if let Some(o) = out.iter().find(|o| o.id == id) {
            let why = if o.path == p.path {
                format!("`{}` is fitted twice: paths must be unique", p.path)
            } else {
                format!(
                    "`{}` and `{}` name the same parameter (the root body's own name and \
                     `body` are one): fit it once",
                    o.path, p.path
                )
            };
            return Err(src.error(k.key("path"), why));
        }
        for (name, v) in [("min", p.min), ("max", p.max)] {
            Range::finite().check(src, k.key(name), v)?;
        }
        let why = if p.min == p.max {
            "the bounds are empty"
        } else {
            "the lower bound is above the upper bound"
        };
        Range::below(p.max)
            .note(format!("{why}: the box needs min < max"))
            .check(src, k.key("min"), p.min)?;
        out.push(Parameter {
            path: p.path.clone(),
            id,
            min: p.min,
            max: p.max,
            nominal: vehicle.value(id),
        });
    }
    Ok(out)
}

fn resolve_targets(src: &Source, raw: &[RawTarget]) -> Result<Vec<Target>, InputError> {
    let key = KeyPath::root().key("target");
    raw.iter()
        .enumerate()
        .map(|(i, t)| {
            let k = key.index(i);
            Ok(Target {
                label: t.label.clone(),
                speed_kmh: speed_range().check(src, k.key("speed_kmh"), t.speed_kmh)?,
                distance_m: Range::above(0.0).check(src, k.key("distance_m"), t.distance_m)?,
                weight: weight(src, k.key("weight"), t.weight)?,
            })
        })
        .collect()
}

fn resolve_solver(src: &Source, raw: &RawSolver, n: usize) -> Result<SolverOptions, InputError> {
    let key = KeyPath::root().key("solver");
    // The most points per parameter with scan^n <= MAX_SCAN_POINTS.
    let fits = |s: usize| (s as f64).powi(n as i32) <= MAX_SCAN_POINTS as f64;
    let most = (1..=MAX_SCAN_POINTS)
        .take_while(|&s| fits(s))
        .last()
        .unwrap_or(1) as f64;
    let scan = match raw.scan {
        Some(s) => Range::closed(1.0, most)
            .note(format!(
                "scan^{n} <= {MAX_SCAN_POINTS} grid points for {n} parameters"
            ))
            .check_whole(src, key.key("scan"), s)?,
        None => default_scan(n),
    };
    let iters = Range::closed(1.0, MAX_ITERS as f64);
    let max_iters = iters.check_whole(src, key.key("max_iters"), raw.max_iters.unwrap_or(200))?;
    let tolerance = raw.tolerance.unwrap_or(1e-12);
    let tolerance = Range::at_least(0.0).check(src, key.key("tolerance"), tolerance)?;
    Ok(SolverOptions {
        scan,
        max_iters: max_iters as u64,
        tolerance,
    })
}

/// Grid points per parameter when the file does not say: fine in one dimension, where the scan
/// is what finds the right plateau of a step-like distance, and coarser as the grid multiplies.
fn default_scan(n: usize) -> usize {
    match n {
        1 => 41,
        2 => 11,
        3 => 6,
        4 => 4,
        _ if 3f64.powi(n as i32) <= 10_000.0 => 3,
        _ => 1,
    }
}

fn resolve_report(
    src: &Source,
    raw: &RawReport,
    targets: &[Target],
    measured: &[MeasuredSeries],
) -> Result<ReportOptions, InputError> {
    let key = KeyPath::root().key("report");
    let speeds_kmh = match &raw.speeds_kmh {
        Some(values) => speeds(src, &key.key("speeds_kmh"), values)?,
        None => {
            let mut v: Vec<f64> = targets
                .iter()
                .map(|t| t.speed_kmh)
                .chain(measured.iter().map(|m| m.speed_kmh))
                .collect();
            v.sort_by(f64::total_cmp);
            v.dedup();
            v
        }
    };
    Ok(ReportOptions {
        speeds_kmh,
        references: references(src, &key.key("reference"), &raw.reference)?,
        reference_trend: raw.reference_trend.clone(),
    })
}
