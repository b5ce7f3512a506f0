//! The calibration file in two stages: deserialised exactly as written (unknown keys and wrong
//! types rejected), then resolved into a [`Calibration`] with the vehicle and the measured series
//! read and every value checked against the range the module table documents.
//!
//! The bump and the settings take the keys of a study's; their checks repeat the study's
//! (`study::resolve`), whose helpers are private to it, for a single bump of single numbers.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::{
    Calibration, Measured, MeasuredSignal, Parameter, ReportOptions, SolverOptions, Target,
};
use crate::keypath::KeyPath;
use crate::model::Vehicle;
use crate::road::{Contact, Profile, RoadPath};
use crate::sim::{Plant, Settings};
use crate::study::raw::{RawBumpKind, RawContact, RawReference, RawSettings, RawValues};
use crate::study::resolve::{
    MAX_PAYLOAD_FRACTION, MAX_SPEED_KMH, check_name, in_range, profile_error, read_polyline,
    resolve_settings,
};
use crate::study::source::{InputError, Source};
use crate::study::vehicle_file::vehicle_from_source;
use crate::study::{Bump, LoadAmount, ReferencePoint};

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

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMeasured {
    file: String,
    speed_kmh: f64,
    signals: Option<Vec<String>>,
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

/// Resolves a calibration from its source; `dir` is where its relative paths start.
pub(super) fn resolve(src: &Source, dir: &Path) -> Result<Calibration, InputError> {
    let raw: RawCalibration = src.parse()?;
    let root = KeyPath::root();
    check_name(src, &raw.name)?;
    let (vehicle, vehicle_file) = read_vehicle(src, dir, &raw.vehicle)?;
    let load = resolve_load(src, &raw, &vehicle)?;
    let bump = resolve_bump(src, dir, &raw.bump)?;
    let settings = resolve_settings(src, &raw.settings, vehicle.n_axles())?;
    let parameters = resolve_parameters(src, &raw.parameter, &vehicle)?;
    let targets = resolve_targets(src, &raw.target)?;
    let paths = axle_paths(&vehicle, &bump).map_err(|e| src.error(root.key("bump"), e))?;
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
    let speeds: Vec<f64> = targets
        .iter()
        .map(|t| t.speed_kmh)
        .chain(measured.iter().map(|m| m.speed_kmh))
        .chain(report.speeds_kmh.iter().copied())
        .collect();
    check_dt(src, &settings, &bump, &speeds)?;
    Ok(Calibration {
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
    })
}

fn speed(src: &Source, key: KeyPath, v: f64) -> Result<f64, InputError> {
    let range = format!("0 < speed <= {MAX_SPEED_KMH} km/h");
    in_range(src, key, v, v > 0.0 && v <= MAX_SPEED_KMH, &range)
}

fn weight(src: &Source, key: KeyPath, w: Option<f64>) -> Result<f64, InputError> {
    let w = w.unwrap_or(1.0);
    in_range(src, key, w, w > 0.0, "weight > 0")
}

fn read_vehicle(src: &Source, dir: &Path, file: &str) -> Result<(Vehicle, PathBuf), InputError> {
    let path = dir.join(file);
    let vsrc = Source::read(&path).map_err(|e| {
        src.error(
            KeyPath::root().key("vehicle"),
            format!("cannot read vehicle file {}: {}", path.display(), e.source),
        )
    })?;
    Ok((vehicle_from_source(&vsrc)?, path))
}

fn resolve_load(
    src: &Source,
    raw: &RawCalibration,
    vehicle: &Vehicle,
) -> Result<LoadAmount, InputError> {
    let root = KeyPath::root();
    match (raw.payload, raw.payload_fraction) {
        (None, None) => Ok(LoadAmount::Mass(0.0)),
        (Some(m), None) => {
            in_range(src, root.key("payload"), m, m >= 0.0, "payload >= 0 kg")?;
            Ok(LoadAmount::Mass(m))
        }
        (None, Some(f)) => {
            let key = root.key("payload_fraction");
            let range = format!("0 <= payload_fraction <= {MAX_PAYLOAD_FRACTION}");
            in_range(
                src,
                key.clone(),
                f,
                (0.0..=MAX_PAYLOAD_FRACTION).contains(&f),
                &range,
            )?;
            if vehicle.payload_bay.rated == 0.0 {
                return Err(src.error(
                    key,
                    format!(
                        "vehicle `{}` has no rated payload (payload.rated = 0): give `payload` \
                         in kg",
                        vehicle.name
                    ),
                ));
            }
            Ok(LoadAmount::Fraction(f))
        }
        (Some(_), Some(_)) => Err(src.error(
            root.key("payload_fraction"),
            "give at most one of `payload` (kg) or `payload_fraction` (of rated)",
        )),
    }
}

fn kind_name(kind: RawBumpKind) -> &'static str {
    match kind {
        RawBumpKind::Arc => "arc",
        RawBumpKind::Cosine => "cosine",
        RawBumpKind::Trapezoid => "trapezoid",
        RawBumpKind::Polyline => "polyline",
    }
}

fn resolve_bump(src: &Source, dir: &Path, b: &RawOneBump) -> Result<Bump, InputError> {
    let key = KeyPath::root().key("bump");
    let kind = kind_name(b.kind);
    let forbid = |name: &str, present: bool| -> Result<(), InputError> {
        if present {
            Err(src.error(
                key.key(name),
                format!("`{name}` does not apply to a `{kind}` bump"),
            ))
        } else {
            Ok(())
        }
    };
    let need = |name: &str, value: Option<f64>| -> Result<f64, InputError> {
        let v = value.ok_or_else(|| {
            src.error(
                key.key(name),
                format!("missing: a `{kind}` bump needs `{name}` (m)"),
            )
        })?;
        in_range(src, key.key(name), v, v > 0.0, &format!("{name} > 0 m"))
    };
    let profile = match b.kind {
        RawBumpKind::Arc | RawBumpKind::Cosine => {
            forbid("ramp", b.ramp.is_some())?;
            forbid("file", b.file.is_some())?;
            let (height, width) = (need("height", b.height)?, need("width", b.width)?);
            if b.kind == RawBumpKind::Arc {
                Profile::Arc { height, width }
            } else {
                Profile::Cosine { height, width }
            }
        }
        RawBumpKind::Trapezoid => {
            forbid("file", b.file.is_some())?;
            Profile::Trapezoid {
                height: need("height", b.height)?,
                width: need("width", b.width)?,
                ramp: need("ramp", b.ramp)?,
            }
        }
        RawBumpKind::Polyline => {
            forbid("height", b.height.is_some())?;
            forbid("width", b.width.is_some())?;
            forbid("ramp", b.ramp.is_some())?;
            let file = b.file.as_deref().ok_or_else(|| {
                src.error(
                    key.key("file"),
                    "missing: a `polyline` bump needs `file` (CSV)",
                )
            })?;
            Profile::Polyline {
                points: read_polyline(src, &key.key("file"), &dir.join(file))?,
            }
        }
    };
    RoadPath::new(profile.clone(), Contact::Point)
        .map_err(|e| profile_error(src, &key, b.file.as_deref(), dir, &e))?;
    Ok(Bump {
        name: b.name.clone().unwrap_or_else(|| kind.to_owned()),
        profile,
        rolling: b.contact == RawContact::Rolling,
    })
}

/// The road path of every axle over the bump.
pub(super) fn axle_paths(vehicle: &Vehicle, bump: &Bump) -> Result<Vec<RoadPath>, String> {
    bump.paths(vehicle).map_err(|e| e.to_string())
}

/// The hold must resolve the bump: at least 10 samples while a tyre crosses it at the fastest
/// speed (as in a study).
fn check_dt(src: &Source, s: &Settings, bump: &Bump, speeds: &[f64]) -> Result<(), InputError> {
    let v_max = speeds.iter().copied().fold(0.0, f64::max) / 3.6;
    let limit = bump.profile.width() / v_max / 10.0;
    if s.dt > limit {
        return Err(src.error(
            KeyPath::root().key("settings").key("dt"),
            format!(
                "{} s is out of range: dt <= {limit:.2e} s, a tenth of the time the fastest \
                 speed takes to cross the bump",
                s.dt
            ),
        ));
    }
    Ok(())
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
        vehicle
            .clone()
            .set(&p.path, 0.0)
            .map_err(|e| src.error(k.key("path"), e))?;
        if out.iter().any(|o| o.path == p.path) {
            return Err(src.error(
                k.key("path"),
                format!("`{}` is fitted twice: paths must be unique", p.path),
            ));
        }
        for (name, v) in [("min", p.min), ("max", p.max)] {
            in_range(src, k.key(name), v, true, "a finite number")?;
        }
        if p.min >= p.max {
            let why = if p.min == p.max {
                "the bounds are empty"
            } else {
                "the lower bound is above the upper bound"
            };
            return Err(src.error(
                k.key("min"),
                format!(
                    "{} is out of range: {why}; the box needs min < max = {}",
                    p.min, p.max
                ),
            ));
        }
        let nominal =
            parameter_value(vehicle, &p.path).expect("a path that can be set can be read");
        out.push(Parameter {
            path: p.path.clone(),
            min: p.min,
            max: p.max,
            nominal,
        });
    }
    Ok(out)
}

/// The value at an override path, the reading counterpart of [`Vehicle::set`].
pub(super) fn parameter_value(v: &Vehicle, path: &str) -> Option<f64> {
    let (element, field) = path.split_once('.')?;
    match element {
        "body" => match field {
            "mass" => Some(v.body.mass),
            "pitch_inertia" => Some(v.body.pitch_inertia),
            "cog_x" => Some(v.body.cog_x),
            "cog_height" => Some(v.body.cog_height),
            _ => None,
        },
        "payload" => match field {
            "x" => Some(v.payload_bay.x),
            "length" => Some(v.payload_bay.length),
            "rated" => Some(v.payload_bay.rated),
            "cog_height" => Some(v.payload_bay.cog_height),
            _ => None,
        },
        name => {
            if let Some(a) = v.axles.iter().find(|a| a.name == name) {
                match field {
                    "x" => Some(a.x),
                    "mass" => Some(a.mass),
                    "tyre_stiffness" => Some(a.tyre_stiffness),
                    "tyre_damping" => Some(a.tyre_damping),
                    "tyre_radius" => Some(a.tyre_radius),
                    _ => None,
                }
            } else {
                let s = v.suspensions.iter().find(|s| s.name == name)?;
                match field {
                    "stiffness" => Some(s.stiffness),
                    "damping" => Some(s.damping),
                    _ => None,
                }
            }
        }
    }
}

fn resolve_targets(src: &Source, raw: &[RawTarget]) -> Result<Vec<Target>, InputError> {
    let key = KeyPath::root().key("target");
    raw.iter()
        .enumerate()
        .map(|(i, t)| {
            let k = key.index(i);
            let d = t.distance_m;
            Ok(Target {
                label: t.label.clone(),
                speed_kmh: speed(src, k.key("speed_kmh"), t.speed_kmh)?,
                distance_m: in_range(src, k.key("distance_m"), d, d > 0.0, "distance_m > 0")?,
                weight: weight(src, k.key("weight"), t.weight)?,
            })
        })
        .collect()
}

fn resolve_measured(
    src: &Source,
    dir: &Path,
    i: usize,
    m: &RawMeasured,
    vehicle: &Vehicle,
    paths: &[RoadPath],
    settings: &Settings,
) -> Result<Measured, InputError> {
    let key = KeyPath::root().key("measured").index(i);
    let speed_kmh = speed(src, key.key("speed_kmh"), m.speed_kmh)?;
    let weight = weight(src, key.key("weight"), m.weight)?;
    let path = dir.join(&m.file);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        src.error(
            key.key("file"),
            format!("cannot read measured series {}: {e}", path.display()),
        )
    })?;
    let table = Csv::parse(&text, &path, &key.key("file"))?;
    let valid = Plant::signal_names(vehicle);
    let columns = select_columns(src, &key, m.signals.as_deref(), &table, &valid)?;
    let time: Vec<f64> = table.rows.iter().map(|r| r.1[0]).collect();
    let csv_error = |line: usize, message: String| InputError {
        file: path.clone(),
        line: Some(line),
        key: key.key("file"),
        message,
    };
    if time.len() < 3 {
        return Err(csv_error(
            table.header_line,
            format!("{} rows: a series needs at least 3 samples", time.len()),
        ));
    }
    if let Some(w) = table.rows.windows(2).find(|w| w[1].1[0] <= w[0].1[0]) {
        return Err(csv_error(
            w[1].0,
            format!(
                "t_s = {} s after {} s: times must increase strictly",
                w[1].1[0], w[0].1[0]
            ),
        ));
    }
    // The series ends where the engine could last simulate: after the last tyre leaves the
    // bump, at most `max_horizon` more.
    let v = speed_kmh / 3.6;
    let t_exit = vehicle
        .axles
        .iter()
        .zip(paths)
        .map(|(a, p)| (a.x + p.support().1) / v)
        .fold(0.0, f64::max);
    let t_limit = t_exit + settings.max_horizon;
    let (last_line, last_row) = table.rows.last().expect("at least 3 rows");
    if last_row[0] > t_limit {
        return Err(csv_error(
            *last_line,
            format!(
                "t_s = {} s is out of range: t_s <= {t_limit:.3} s, the last tyre leaving the \
                 bump plus settings.max_horizon",
                last_row[0]
            ),
        ));
    }
    let mut signals = Vec::with_capacity(columns.len());
    for c in columns {
        let values: Vec<f64> = table.rows.iter().map(|r| r.1[c]).collect();
        let rms = (values.iter().map(|y| y * y).sum::<f64>() / values.len() as f64).sqrt();
        if rms == 0.0 {
            return Err(csv_error(
                table.header_line,
                format!(
                    "column `{}` is zero throughout: its residuals are scaled by its RMS, which \
                     must be > 0",
                    table.names[c]
                ),
            ));
        }
        signals.push(MeasuredSignal {
            name: table.names[c].clone(),
            values,
            rms,
        });
    }
    Ok(Measured {
        file: path,
        speed_kmh,
        weight,
        time,
        signals,
    })
}

/// The columns to fit: those `signals` names, or every column but `t_s`; each must be an
/// output signal of the vehicle.
fn select_columns(
    src: &Source,
    key: &KeyPath,
    signals: Option<&[String]>,
    table: &Csv,
    valid: &[String],
) -> Result<Vec<usize>, InputError> {
    let valid_list = valid.join(", ");
    let Some(signals) = signals else {
        let mut out = Vec::new();
        for (c, name) in table.names.iter().enumerate().skip(1) {
            if !valid.contains(name) {
                return Err(InputError {
                    file: table.file.clone(),
                    line: Some(table.header_line),
                    key: key.key("file"),
                    message: format!(
                        "column `{name}` is not a signal of the vehicle: use one of \
                         {valid_list}, or list the columns to fit in `signals`"
                    ),
                });
            }
            out.push(c);
        }
        if out.is_empty() {
            return Err(InputError {
                file: table.file.clone(),
                line: Some(table.header_line),
                key: key.key("file"),
                message: format!("no signal column after `t_s`: add one of {valid_list}"),
            });
        }
        return Ok(out);
    };
    let sk = key.key("signals");
    if signals.is_empty() {
        return Err(src.error(sk, "the list is empty: name at least one column to fit"));
    }
    let mut out: Vec<usize> = Vec::with_capacity(signals.len());
    for (j, name) in signals.iter().enumerate() {
        if !valid.contains(name) {
            return Err(src.error(
                sk.index(j),
                format!("`{name}` is not a signal of the vehicle: use one of {valid_list}"),
            ));
        }
        let c = table
            .names
            .iter()
            .skip(1)
            .position(|n| n == name)
            .map(|c| c + 1)
            .ok_or_else(|| {
                src.error(
                    sk.index(j),
                    format!(
                        "`{name}` is not a column of {}; its columns are: {}",
                        table.file.display(),
                        table.names.join(", ")
                    ),
                )
            })?;
        if out.contains(&c) {
            return Err(src.error(sk.index(j), format!("`{name}` is listed twice")));
        }
        out.push(c);
    }
    Ok(out)
}

/// A numeric CSV: a header naming the columns, `t_s` first, then rows of finite numbers.
#[derive(Debug)]
struct Csv {
    file: PathBuf,
    names: Vec<String>,
    /// 1-based line of the header.
    header_line: usize,
    /// (1-based line, values).
    rows: Vec<(usize, Vec<f64>)>,
}

impl Csv {
    /// Parses `text`; blank lines and lines starting with `#` are skipped.
    fn parse(text: &str, file: &Path, key: &KeyPath) -> Result<Csv, InputError> {
        let error = |line: usize, message: String| InputError {
            file: file.to_owned(),
            line: Some(line),
            key: key.clone(),
            message,
        };
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(n, l)| (n + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (header_line, header) = lines.next().ok_or_else(|| {
            error(
                1,
                "the file is empty: expected a header `t_s,<signal>,...`".into(),
            )
        })?;
        let names: Vec<String> = header.split(',').map(|c| c.trim().to_owned()).collect();
        if names[0] != "t_s" {
            return Err(error(
                header_line,
                format!(
                    "the first column is `{}`: it must be `t_s`, the time from the front tyre \
                     meeting the bump in s",
                    names[0]
                ),
            ));
        }
        if let Some((j, n)) = names
            .iter()
            .enumerate()
            .find(|(j, n)| n.is_empty() || names[..*j].contains(n))
        {
            return Err(error(
                header_line,
                format!(
                    "column {} (`{n}`): column names must be non-empty and unique",
                    j + 1
                ),
            ));
        }
        let mut rows = Vec::new();
        for (n, line) in lines {
            let values: Vec<Option<f64>> = line
                .split(',')
                .map(|c| c.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
                .collect();
            if values.len() != names.len() || values.iter().any(Option::is_none) {
                return Err(error(
                    n,
                    format!(
                        "`{line}`: expected {} finite numbers ({})",
                        names.len(),
                        names.join(", ")
                    ),
                ));
            }
            rows.push((n, values.into_iter().flatten().collect()));
        }
        Ok(Csv {
            file: file.to_owned(),
            names,
            header_line,
            rows,
        })
    }
}

fn resolve_solver(src: &Source, raw: &RawSolver, n: usize) -> Result<SolverOptions, InputError> {
    let key = KeyPath::root().key("solver");
    let points = |scan: usize| (scan as f64).powi(n as i32);
    let scan = match raw.scan {
        Some(s) => {
            let ok = s >= 1 && points(s as usize) <= MAX_SCAN_POINTS as f64;
            in_range(
                src,
                key.key("scan"),
                s as f64,
                ok,
                &format!(
                    "1 <= scan and scan^{n} <= {MAX_SCAN_POINTS} grid points for {n} parameters"
                ),
            )?;
            s as usize
        }
        None => default_scan(n),
    };
    let max_iters = raw.max_iters.unwrap_or(200);
    in_range(
        src,
        key.key("max_iters"),
        max_iters as f64,
        (1..=MAX_ITERS).contains(&max_iters),
        &format!("1 <= max_iters <= {MAX_ITERS}"),
    )?;
    let tolerance = raw.tolerance.unwrap_or(1e-12);
    in_range(
        src,
        key.key("tolerance"),
        tolerance,
        tolerance >= 0.0,
        "tolerance >= 0",
    )?;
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
    measured: &[Measured],
) -> Result<ReportOptions, InputError> {
    let key = KeyPath::root().key("report");
    let speeds_kmh = match &raw.speeds_kmh {
        Some(values) => {
            let k = key.key("speeds_kmh");
            let expanded = values.expand(src, &k)?;
            for (j, &v) in expanded.iter().enumerate() {
                let vk = if values.is_sweep() {
                    k.index(j)
                } else {
                    k.clone()
                };
                speed(src, vk, v)?;
            }
            expanded
        }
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
    let mut references = Vec::with_capacity(raw.reference.len());
    for (i, r) in raw.reference.iter().enumerate() {
        let k = key.key("reference").index(i);
        let (v, d) = (r.speed_kmh, r.distance_m);
        in_range(src, k.key("speed_kmh"), v, v > 0.0, "speed_kmh > 0")?;
        in_range(src, k.key("distance_m"), d, d >= 0.0, "distance_m >= 0")?;
        references.push(ReferencePoint {
            label: r.label.clone(),
            speed_kmh: v,
            distance_m: d,
        });
    }
    Ok(ReportOptions {
        speeds_kmh,
        references,
        reference_trend: raw.reference_trend.clone(),
    })
}
