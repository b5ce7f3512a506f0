//! A [`RawStudy`] resolved into a [`Study`]: vehicle and polyline files read, units converted,
//! every value checked against its documented range (`studies/README.md`).

use std::path::{Path, PathBuf};

use super::raw::{RawBump, RawBumpKind, RawContact, RawLoad, RawSettings, RawStudy};
use super::source::{InputError, Source};
use super::vehicle_file::vehicle_from_source;
use super::{Bump, LoadAmount, LoadState, Study, StudyError};
use crate::keypath::KeyPath;
use crate::model::{Signal, Vehicle};
use crate::road::{Contact, Profile, ProfileError, RoadPath};
use crate::sim::Settings;

/// Highest speed a study may ask for, km/h. Weigh-station approaches are slow; the limit only
/// catches unit mistakes (m/s for km/h would not trip it, a typo of 70 for 7.0 would not either,
/// but 700 would).
pub const MAX_SPEED_KMH: f64 = 200.0;

/// Largest payload fraction: overloaded trucks are what scales are for, so up to twice rated.
pub const MAX_PAYLOAD_FRACTION: f64 = 2.0;

/// Reads a study file and everything it refers to.
pub fn load_study(path: &Path) -> Result<Study, StudyError> {
    let src = Source::read(path)?;
    let raw: RawStudy = src.parse()?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let root = KeyPath::root();
    check_name(&src, &raw.name)?;

    let vehicles = resolve_vehicles(&src, &dir, &raw.vehicles)?;
    let loads = resolve_loads(&src, &raw.load, &vehicles)?;
    let bumps = raw
        .bump
        .iter()
        .enumerate()
        .map(|(i, b)| resolve_bump(&src, &dir, i, b))
        .collect::<Result<Vec<_>, _>>()?;
    non_empty(&src, root.key("bump"), bumps.len())?;
    let speeds_kmh = resolve_speeds(&src, &raw.speeds_kmh)?;
    let settings = resolve_settings(&src, &raw.settings, &vehicles)?;
    check_dt(&src, &settings, &bumps, &speeds_kmh)?;
    Ok(Study {
        name: raw.name,
        description: raw.description,
        file: path.to_owned(),
        vehicles,
        loads,
        bumps,
        speeds_kmh,
        settings,
    })
}

fn check_name(src: &Source, name: &str) -> Result<(), InputError> {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(src.error(
            KeyPath::root().key("name"),
            format!(
                "`{name}` names the results folder: use 1 or more of the letters a-z, A-Z, \
                 digits, `-` and `_`"
            ),
        ))
    }
}

fn non_empty(src: &Source, key: KeyPath, len: usize) -> Result<(), InputError> {
    if len == 0 {
        Err(src.error(key, "the list is empty: give at least one entry"))
    } else {
        Ok(())
    }
}

fn in_range(
    src: &Source,
    key: KeyPath,
    value: f64,
    ok: bool,
    range: &str,
) -> Result<f64, InputError> {
    if value.is_finite() && ok {
        Ok(value)
    } else {
        Err(src.error(key, format!("{value} is out of range: {range}")))
    }
}

fn resolve_vehicles(
    src: &Source,
    dir: &Path,
    files: &[String],
) -> Result<Vec<Vehicle>, InputError> {
    let key = KeyPath::root().key("vehicles");
    non_empty(src, key.clone(), files.len())?;
    let mut out: Vec<Vehicle> = Vec::with_capacity(files.len());
    for (i, f) in files.iter().enumerate() {
        let path: PathBuf = dir.join(f);
        let vsrc = Source::read(&path).map_err(|e| {
            src.error(
                key.index(i),
                format!("cannot read vehicle file {}: {}", path.display(), e.source),
            )
        })?;
        let v = vehicle_from_source(&vsrc)?;
        if out.iter().any(|o| o.name == v.name) {
            return Err(src.error(
                key.index(i),
                format!("two vehicles are named `{}`: names must be unique", v.name),
            ));
        }
        out.push(v);
    }
    Ok(out)
}

fn resolve_loads(
    src: &Source,
    raw: &[RawLoad],
    vehicles: &[Vehicle],
) -> Result<Vec<LoadState>, InputError> {
    let key = KeyPath::root().key("load");
    non_empty(src, key.clone(), raw.len())?;
    let mut out: Vec<LoadState> = Vec::with_capacity(raw.len());
    for (i, l) in raw.iter().enumerate() {
        let k = key.index(i);
        if out.iter().any(|o| o.name == l.name) || l.name.is_empty() {
            return Err(src.error(
                k.key("name"),
                format!("`{}`: load names must be non-empty and unique", l.name),
            ));
        }
        let payload = match (l.payload, l.payload_fraction) {
            (Some(m), None) => {
                in_range(src, k.key("payload"), m, m >= 0.0, "payload >= 0 kg")?;
                LoadAmount::Mass(m)
            }
            (None, Some(f)) => {
                let range = format!("0 <= payload_fraction <= {MAX_PAYLOAD_FRACTION}");
                let ok = (0.0..=MAX_PAYLOAD_FRACTION).contains(&f);
                in_range(src, k.key("payload_fraction"), f, ok, &range)?;
                LoadAmount::Fraction(f)
            }
            _ => {
                return Err(src.error(
                    k,
                    "give exactly one of `payload` (kg) or `payload_fraction` (of rated)",
                ));
            }
        };
        if let LoadAmount::Fraction(_) = payload
            && let Some(v) = vehicles.iter().find(|v| v.payload_bay.rated == 0.0)
        {
            return Err(src.error(
                k.key("payload_fraction"),
                format!(
                    "vehicle `{}` has no rated payload (payload.rated = 0)",
                    v.name
                ),
            ));
        }
        out.push(LoadState {
            name: l.name.clone(),
            payload,
        });
    }
    Ok(out)
}

fn resolve_bump(src: &Source, dir: &Path, i: usize, b: &RawBump) -> Result<Bump, InputError> {
    let key = KeyPath::root().key("bump").index(i);
    let need = |name: &str, v: Option<f64>| -> Result<f64, InputError> {
        v.ok_or_else(|| {
            src.error(
                key.key(name),
                format!("missing: a `{}` bump needs `{name}` (m)", kind_name(b.kind)),
            )
        })
    };
    let forbid = |name: &str, present: bool| -> Result<(), InputError> {
        if present {
            Err(src.error(
                key.key(name),
                format!("`{name}` does not apply to a `{}` bump", kind_name(b.kind)),
            ))
        } else {
            Ok(())
        }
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
        .map_err(|e| profile_error(src, &key, b, dir, &e))?;
    Ok(Bump {
        name: b.name.clone(),
        profile,
        rolling: b.contact == RawContact::Rolling,
    })
}

fn kind_name(kind: RawBumpKind) -> &'static str {
    match kind {
        RawBumpKind::Arc => "arc",
        RawBumpKind::Cosine => "cosine",
        RawBumpKind::Trapezoid => "trapezoid",
        RawBumpKind::Polyline => "polyline",
    }
}

/// A profile error at its key; a polyline's points are reported against its CSV file and line.
fn profile_error(
    src: &Source,
    key: &KeyPath,
    b: &RawBump,
    dir: &Path,
    e: &ProfileError,
) -> InputError {
    let field = e.field();
    if let (Some(file), Some(rest)) = (b.file.as_deref(), field.strip_prefix("points")) {
        let point: Option<usize> = rest
            .trim_start_matches('[')
            .split(']')
            .next()
            .and_then(|n| n.parse().ok());
        return InputError {
            file: dir.join(file),
            line: point.map(|p| p + 2),
            key: key.key("file"),
            message: e.to_string(),
        };
    }
    src.error(key.key(field), e.to_string())
}

/// Reads a polyline CSV: a header line, then `s_m,h_m` pairs in metres.
fn read_polyline(src: &Source, key: &KeyPath, path: &Path) -> Result<Vec<(f64, f64)>, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        src.error(
            key.clone(),
            format!("cannot read polyline file {}: {e}", path.display()),
        )
    })?;
    let mut points = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let bad = || InputError {
            file: path.to_owned(),
            line: Some(n + 1),
            key: key.clone(),
            message: format!("`{line}`: expected two numbers `s_m,h_m` (metres)"),
        };
        let mut cols = line.split(',').map(|c| c.trim().parse::<f64>());
        match (cols.next(), cols.next(), cols.next()) {
            (Some(Ok(s)), Some(Ok(h)), None) => points.push((s, h)),
            _ => return Err(bad()),
        }
    }
    Ok(points)
}

fn resolve_speeds(src: &Source, speeds: &[f64]) -> Result<Vec<f64>, InputError> {
    let key = KeyPath::root().key("speeds_kmh");
    non_empty(src, key.clone(), speeds.len())?;
    let range = format!("0 < speed <= {MAX_SPEED_KMH} km/h");
    for (i, &v) in speeds.iter().enumerate() {
        in_range(src, key.index(i), v, v > 0.0 && v <= MAX_SPEED_KMH, &range)?;
    }
    Ok(speeds.to_vec())
}

fn resolve_settings(
    src: &Source,
    raw: &RawSettings,
    vehicles: &[Vehicle],
) -> Result<Settings, InputError> {
    let key = KeyPath::root().key("settings");
    let d = Settings::default();
    let dt = raw.dt.unwrap_or(d.dt);
    in_range(
        src,
        key.key("dt"),
        dt,
        dt > 0.0 && dt <= 0.01,
        "0 < dt <= 0.01 s",
    )?;
    let epsilon = raw.epsilon.unwrap_or(d.epsilon);
    in_range(
        src,
        key.key("epsilon"),
        epsilon,
        epsilon > 0.0 && epsilon < 1.0,
        "0 < epsilon < 1",
    )?;
    let max_horizon = raw.max_horizon.unwrap_or(d.max_horizon);
    let ok = max_horizon > 0.0 && max_horizon <= 3600.0;
    in_range(
        src,
        key.key("max_horizon"),
        max_horizon,
        ok,
        "0 < max_horizon <= 3600 s",
    )?;
    let horizon_safety = raw.horizon_safety.unwrap_or(d.horizon_safety);
    let ok = (1.0..=10.0).contains(&horizon_safety);
    in_range(
        src,
        key.key("horizon_safety"),
        horizon_safety,
        ok,
        "1 <= horizon_safety <= 10",
    )?;
    let n_axles = vehicles.iter().map(Vehicle::n_axles).min().unwrap_or(0);
    let criterion = match raw.criterion.as_deref() {
        None => d.criterion,
        Some(name) => parse_criterion(name, n_axles).ok_or_else(|| {
            src.error(
                key.key("criterion"),
                format!(
                    "`{name}` is not a signal: use `body`, `pitch` or `axle1` to `axle{n_axles}`"
                ),
            )
        })?,
    };
    Ok(Settings {
        dt,
        epsilon,
        criterion,
        max_horizon,
        horizon_safety,
        keep_series: false,
    })
}

/// A criterion signal by name: `body`, `pitch`, or `axle{i}` with 1 <= i <= n_axles.
pub fn parse_criterion(name: &str, n_axles: usize) -> Option<Signal> {
    match name {
        "body" => Some(Signal::BodyAcc),
        "pitch" => Some(Signal::PitchAcc),
        _ => {
            let i: usize = name.strip_prefix("axle")?.parse().ok()?;
            (1..=n_axles).contains(&i).then(|| Signal::AxleAcc(i - 1))
        }
    }
}

/// The hold must resolve the bump: at least 10 samples while a tyre crosses it at the fastest
/// speed.
fn check_dt(src: &Source, s: &Settings, bumps: &[Bump], speeds: &[f64]) -> Result<(), InputError> {
    let v_max = speeds.iter().copied().fold(0.0, f64::max) / 3.6;
    let narrowest = bumps
        .iter()
        .map(|b| b.profile.width())
        .fold(f64::INFINITY, f64::min);
    let limit = narrowest / v_max / 10.0;
    if s.dt > limit {
        return Err(src.error(
            KeyPath::root().key("settings").key("dt"),
            format!(
                "{} s is out of range: dt <= {limit:.2e} s, a tenth of the time the fastest \
                 speed takes to cross the narrowest bump",
                s.dt
            ),
        ));
    }
    Ok(())
}
