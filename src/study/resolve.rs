//! A [`RawStudy`] resolved into a [`Study`]: vehicle and polyline files read, units converted,
//! every value checked against its documented range (`studies/README.md`). The pieces a
//! calibration file shares (bump, settings, vehicle, payload, speeds) live in their own modules.

use std::path::Path;

use super::bump::resolve_bump;
use super::check::Range;
use super::check::{check_name, non_empty, value_key};
use super::common::{payload, read_vehicle, references, speeds};
use super::raw::{RawContact, RawLoad, RawStudy};
use super::settings::{bump_support, check_dt, check_samples, resolve_scale, resolve_settings};
use super::source::{InputError, Source};
use super::spec::{DesignSpec, DesignSpeeds};
use super::{Bump, ContactKind, LoadState, Model, Study, StudyError};
use super::{drawn, models, overrides, road, series, spec, traffic};
use crate::keypath::KeyPath;
use crate::model::Vehicle;
use crate::road::{RoadPath, Shape};

/// Most cases a study may expand to without `--force`: a guard against a range written in the
/// wrong unit, not a limit of the engine (rows are small and nothing per case is kept).
pub const MAX_CASES: usize = 1_000_000;

/// Reads a study file and everything it refers to.
pub fn load_study(path: &Path) -> Result<Study, StudyError> {
    load_study_with(path, false)
}

/// As [`load_study`]; `force` lifts the [`MAX_CASES`] limit.
pub fn load_study_with(path: &Path, force: bool) -> Result<Study, StudyError> {
    let src = Source::read(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    Ok(resolve_study(&src, &dir, force)?)
}

/// Resolves a study from its text; `dir` is where its relative paths start.
pub fn resolve_study(src: &Source, dir: &Path, force: bool) -> Result<Study, InputError> {
    let raw: RawStudy = src.parse_as("study")?;
    let root = KeyPath::root();
    check_name(src, &raw.name)?;
    let files = resolve_vehicles(src, dir, &raw.vehicles)?;
    let variants = overrides::resolve(src, &raw.overrides, &raw.zip, &files)?;
    let sobol = raw.sensitivity.as_ref().and_then(|s| s.sobol) == Some(true);
    let drawn = drawn::resolve(src, raw.sampling.as_ref(), &raw.random, &files, sobol)?;
    check_drawn(src, &raw, drawn.as_ref(), &variants.params)?;
    let loads = loads_or_drawn(src, &raw, &files, drawn.as_ref())?;
    non_empty(src, root.key("bump"), raw.bump.len())?;
    let mut bumps = Vec::new();
    for (i, b) in raw.bump.iter().enumerate() {
        bumps.extend(resolve_bump(src, dir, &root.key("bump").index(i), b)?);
    }
    let speeds_kmh = drawn_speeds(src, &raw, drawn.as_ref())?;
    let n_axles = files.iter().map(Vehicle::n_axles).min().unwrap_or(0);
    let n_bodies = files.iter().map(|v| v.bodies.len()).min().unwrap_or(0);
    let mut settings = resolve_settings(src, &raw.settings, n_bodies, n_axles)?;
    let models = models::resolve(src, &raw, settings.tyre, &variants.params)?;
    check_cams(src, &raw, &models, &files)?;
    check_dt(src, &settings, &bumps, &speeds_kmh)?;
    if let Some(raw_scale) = &raw.scale {
        settings.scale = Some(resolve_scale(src, raw_scale)?);
    }
    let reference_points = references(
        src,
        &root.key("output").key("reference"),
        &raw.output.reference,
    )?;
    let mut study = Study {
        name: raw.name.clone(),
        description: raw.description.clone(),
        file: src.path.clone(),
        vehicles: variants.vehicles,
        params: variants.params,
        param_values: variants.values,
        loads,
        models,
        bumps,
        speeds_kmh,
        settings,
        comfort: raw.settings.comfort.unwrap_or(false),
        series_cases: Vec::new(),
        reference_points,
        optimize: None,
        sensitivity: None,
        traffic: None,
        drawn,
        road: road::resolve(src, raw.road.as_ref())?,
    };
    study.traffic = traffic::resolve(src, &raw, &files, &study)?;
    check_size(src, &study, &raw, force)?;
    study.series_cases = series::resolve(src, &raw.output, &study)?;
    if let Some(o) = &raw.optimize {
        let has_scale = study.settings.scale.is_some();
        study.optimize = Some(spec::design(src, o, has_scale)?);
    }
    if let Some(s) = raw.sensitivity.as_ref().filter(|_| !sobol) {
        study.sensitivity = Some(spec::sensitivity(src, s, study.n_cases())?);
        check_base_case(src, &study)?;
    }
    if study
        .optimize
        .as_ref()
        .is_some_and(DesignSpec::needs_comfort)
    {
        study.comfort = true;
    }
    check_seats(src, &raw, &study)?;
    check_study_samples(src, &study)?;
    Ok(study)
}

/// The study's load states; with a drawn payload and no `[[load]]`, one state `drawn` whose
/// payload each case replaces.
fn loads_or_drawn(
    src: &Source,
    raw: &RawStudy,
    files: &[Vehicle],
    drawn: Option<&drawn::Drawn>,
) -> Result<Vec<LoadState>, InputError> {
    let payload_drawn = drawn.is_some_and(|d| {
        d.draws(&drawn::Target::PayloadKg) || d.draws(&drawn::Target::PayloadFraction)
    });
    if payload_drawn && raw.load.is_empty() {
        return Ok(vec![LoadState {
            name: "drawn".into(),
            payload: super::LoadAmount::Mass(0.0),
            share: None,
        }]);
    }
    resolve_loads(src, &raw.load, files)
}

/// The speeds a study lists, or for a drawn speed its two bounds (which the time-step and
/// sample-count checks need, so a drawn speed must be bounded).
fn drawn_speeds(
    src: &Source,
    raw: &RawStudy,
    drawn: Option<&drawn::Drawn>,
) -> Result<Vec<f64>, InputError> {
    let key = KeyPath::root().key("speeds_kmh");
    let Some(bounds) = drawn.and_then(|d| d.bounds(&drawn::Target::Speed)) else {
        return match &raw.speeds_kmh {
            Some(values) => speeds(src, &key, values),
            None => Err(src.error(
                key,
                "missing: give the crossing speeds, km/h, or draw them with a `[[random]]` \
                 input of path \"speed_kmh\"",
            )),
        };
    };
    let k = drawn
        .and_then(|d| d.index_of(&drawn::Target::Speed))
        .map_or(key.clone(), |i| KeyPath::root().key("random").index(i));
    let (Some(lo), Some(hi)) = bounds else {
        return Err(src.error(
            k.key("max"),
            "a drawn speed needs both bounds (`min` and `max`, which truncate a normal or \
             lognormal law), so that the time step and the samples per case can be checked",
        ));
    };
    let range = super::check::speed_range();
    range.check(src, k.key("min"), lo)?;
    range.check(src, k.key("max"), hi)?;
    Ok(vec![lo, hi])
}

/// What a drawn study cannot combine: a drawn vehicle with listed overrides (which make
/// several variants of one file), a drawn parameter also listed, a payload drawn beside listed
/// load states, a drawn speed beside listed speeds, a drawn roughness or road realisation
/// without `[road]`, and Sobol indices on a rough road whose realisation is not an input.
fn check_drawn(
    src: &Source,
    raw: &RawStudy,
    drawn: Option<&drawn::Drawn>,
    params: &[String],
) -> Result<(), InputError> {
    let Some(d) = drawn else {
        if raw.sensitivity.as_ref().and_then(|s| s.sobol) == Some(true) {
            return Err(src.error(
                KeyPath::root().key("sensitivity").key("sobol"),
                "Sobol indices need a drawn study: give `[sampling]` and `[[random]]` inputs",
            ));
        }
        return Ok(());
    };
    // A drawn study's traffic is its draws (docs/physics.md section 14): listed shares would
    // weigh its groups of runs as if each were one crossing of a listed vehicle and load.
    let drawn_traffic = "a drawn study's traffic is its draws: give the vehicles' shares as a \
                         drawn `vehicle` (`dist = \"discrete\"`, `shares`) and draw the payload, \
                         or leave out `[sampling]`";
    if raw.traffic_shares.is_some() {
        return Err(src.error(KeyPath::root().key("traffic_shares"), drawn_traffic));
    }
    if let Some(i) = raw.load.iter().position(|l| l.share.is_some()) {
        let key = KeyPath::root().key("load").index(i).key("share");
        return Err(src.error(key, drawn_traffic));
    }
    for (i, inp) in d.inputs.iter().enumerate() {
        let k = KeyPath::root().key("random").index(i).key("path");
        let clash = match &inp.target {
            drawn::Target::Vehicle if !params.is_empty() => Some(
                "a drawn vehicle cannot be combined with listed `overrides`: draw the \
                 overridden parameters instead"
                    .to_string(),
            ),
            drawn::Target::Parameter(p) if params.contains(p) => Some(format!(
                "`{p}` is both listed in `overrides` and drawn: keep one"
            )),
            drawn::Target::PayloadKg | drawn::Target::PayloadFraction if !raw.load.is_empty() => {
                Some("the payload is drawn: leave out the `[[load]]` tables".to_string())
            }
            drawn::Target::Speed if raw.speeds_kmh.is_some() => {
                Some("the speed is drawn: leave out `speeds_kmh`".to_string())
            }
            drawn::Target::RoadGd if raw.road.is_none() => Some(
                "a drawn roughness needs `[road]` (its band, waviness and approach)".to_string(),
            ),
            drawn::Target::RoadRealisation if raw.road.is_none() => Some(
                "a drawn road realisation needs `[road]` (its roughness, band and approach)"
                    .to_string(),
            ),
            _ => None,
        };
        if let Some(message) = clash {
            return Err(src.error(k, message));
        }
    }
    if d.is_saltelli() && raw.road.is_some() && !d.draws(&drawn::Target::RoadRealisation) {
        return Err(src.error(
            KeyPath::root().key("sensitivity").key("sobol"),
            "Sobol indices on a rough road need the road's realisation as one of the inputs: \
             add a `[[random]]` with path = \"road.realisation\" and dist = \"uniform\" \
             (otherwise every run crosses its own road, and that noise inflates every total \
             index; docs/physics.md section 14)",
        ));
    }
    Ok(())
}

/// Envelope contact needs a cam on every axle of every vehicle (docs/physics.md section 10): a
/// vehicle file without one is an input error at the model, bump (or design) that asks for it.
fn check_cams(
    src: &Source,
    raw: &RawStudy,
    models: &[Model],
    vehicles: &[Vehicle],
) -> Result<(), InputError> {
    let by_model = models
        .iter()
        .enumerate()
        .filter(|(_, m)| m.contact == Some(ContactKind::Envelope))
        .map(|(i, _)| KeyPath::root().key("model").index(i));
    // A bump's own contact counts where some model leaves it to the bump.
    let bumps_count = models.iter().any(|m| m.contact.is_none());
    let asks = raw
        .bump
        .iter()
        .enumerate()
        .filter(|(_, b)| bumps_count && b.contact.unwrap_or_default() == RawContact::Envelope)
        .map(|(i, _)| KeyPath::root().key("bump").index(i))
        .chain(by_model)
        .chain(
            raw.optimize
                .iter()
                .filter(|o| o.contact == RawContact::Envelope)
                .map(|_| KeyPath::root().key("optimize")),
        );
    for key in asks {
        for v in vehicles {
            if let Some(a) = v.axles.iter().find(|a| a.cam.is_none()) {
                return Err(src.error(
                    key.key("contact"),
                    format!(
                        "envelope contact (the default) needs a tyre cam on every axle, and axle \
                         `{}` of vehicle `{}` has none: add `cam = {{ a_e, b_e, c_e, l_s }}` to \
                         it in the vehicle file (docs/physics.md section 10), or choose \
                         `contact = \"point\"` or `\"rolling\"`",
                        a.name, v.name
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Ride comfort needs the driver's seat in every vehicle file (docs/physics.md section 11): a
/// vehicle without one is an input error at the key that asks for comfort.
fn check_seats(src: &Source, raw: &RawStudy, study: &Study) -> Result<(), InputError> {
    if !study.comfort {
        return Ok(());
    }
    let Some(v) = study.vehicles.iter().find(|v| v.seat.is_none()) else {
        return Ok(());
    };
    let key = if raw.settings.comfort == Some(true) {
        KeyPath::root().key("settings").key("comfort")
    } else {
        KeyPath::root().key("optimize").key("constraints")
    };
    Err(src.error(
        key,
        format!(
            "ride comfort is measured at the driver's seat, and vehicle `{}` has none: add \
             `[seat]` with `x` (m behind the front axle) to its vehicle file (docs/physics.md \
             section 11)",
            v.name
        ),
    ))
}

/// Every case the study runs, the optimiser's and the screening's included, stores at most
/// [`MAX_SAMPLES_PER_CASE`](super::settings::MAX_SAMPLES_PER_CASE) samples.
fn check_study_samples(src: &Source, study: &Study) -> Result<(), InputError> {
    let mut v_min = study
        .speeds_kmh
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    // Each bump under every contact a model puts on it.
    let mut bumps: Vec<Bump> = study
        .bumps
        .iter()
        .flat_map(|b| {
            models::contacts_on(&study.models, b.contact)
                .into_iter()
                .map(|contact| Bump {
                    contact,
                    ..b.clone()
                })
        })
        .collect();
    if let Some(o) = &study.optimize {
        // The widest candidate in the bounds (the dimensions other than the width only
        // lengthen a tyre's path, which `bump_support` bounds by the tyre's reach).
        let widest: Vec<f64> = o.bounds.iter().map(|b| b.1).collect();
        bumps.push(Bump {
            name: String::new(),
            profile: o.kind.profile(&widest),
            contact: o.contact,
        });
        match &o.speeds {
            DesignSpeeds::Speeds(v) => v_min = v.iter().copied().fold(v_min, f64::min),
            DesignSpeeds::Critical { margin } => {
                if let Some(vc) = lowest_critical_kmh(o, &study.vehicles) {
                    v_min = v_min.min(vc * margin);
                }
            }
        }
    }
    // A screening moves every length and the speed by up to ±step.
    let stretch = 1.0 + study.sensitivity.as_ref().map_or(0.0, |s| s.step);
    let longest = |f: fn(&Vehicle) -> f64| study.vehicles.iter().map(f).fold(0.0, f64::max);
    let wheelbase = longest(Vehicle::wheelbase);
    let support = bump_support(&bumps, &study.vehicles);
    let v_min = v_min * (2.0 - stretch);
    check_samples(
        src,
        &study.settings,
        v_min,
        wheelbase * stretch,
        support * stretch,
    )
}

/// The lowest critical speed of the design's candidates, km/h: the crest is sharpest at the
/// tallest height over the narrowest width (an arc at most half that width tall), under the
/// tyre of the study's vehicles whose path is sharpest; a flat-top's convex corner gives a
/// rolling tyre the curvature `1/R` whatever its dimensions. `None` when it is 0 (a flat-top under point contact), since a candidate
/// whose crossing speed is 0 is not simulated.
fn lowest_critical_kmh(o: &DesignSpec, vehicles: &[Vehicle]) -> Option<f64> {
    let (tallest, narrowest) = (o.bounds[0].1, o.bounds[1].0);
    let height = if o.kind == Shape::Arc {
        tallest.min(narrowest / 2.0)
    } else {
        tallest
    };
    let mut dims = vec![height, narrowest];
    if let Some(ramp) = o.bounds.get(2) {
        dims.push(ramp.0.min(narrowest / 2.0));
    }
    let profile = o.kind.profile(&dims);
    // The lowest over every tyre of the study's vehicles.
    let vc = vehicles
        .iter()
        .flat_map(|v| v.axles.iter())
        .filter_map(|a| {
            let contact = o.contact.of(a).ok()?;
            RoadPath::new(profile.clone(), contact).ok()
        })
        .map(|p| p.critical_speed() * 3.6)
        .fold(f64::INFINITY, f64::min);
    (vc > 0.0).then_some(vc)
}

/// The screening's base case must be a vehicle that stands under its load: every screening
/// point is a small move from it, and from an invalid one every point is invalid.
fn check_base_case(src: &Source, study: &Study) -> Result<(), InputError> {
    let Some(spec) = &study.sensitivity else {
        return Ok(());
    };
    let c = study.case(spec.case);
    let v = &study.vehicles[c.vehicle];
    let laden = v.with_payload(study.loads[c.load].payload.kg(v));
    laden
        .validate()
        .and_then(|()| laden.check_statically_stable())
        .map_err(|e| {
            src.error(
                KeyPath::root().key("sensitivity").key("case"),
                format!(
                    "case {} (`{}`, load `{}`) is not a vehicle that stands, so no screening \
                     point about it is: {e}; choose a valid case",
                    spec.case, v.name, study.loads[c.load].name
                ),
            )
        })
}

/// The grid must stay below [`MAX_CASES`] unless forced.
fn check_size(src: &Source, study: &Study, raw: &RawStudy, force: bool) -> Result<(), InputError> {
    let n = study.n_cases();
    if force || n <= MAX_CASES {
        return Ok(());
    }
    if let Some(d) = &study.drawn {
        let runs = d.n_runs();
        return Err(src.error(
            KeyPath::root().key("sampling").key("n"),
            format!(
                "the study expands to {} (of vehicles, loads, models, bumps, speeds) × {runs} \
                 drawn runs = {n} cases, more than the limit of {MAX_CASES}: draw fewer runs, \
                 list fewer values or pass --force",
                match n / runs.max(1) {
                    1 => "1 listed combination".to_string(),
                    c => format!("{c} listed combinations"),
                }
            ),
        ));
    }
    let key = if study.speeds_kmh.len() >= study.bumps.len()
        && raw.speeds_kmh.as_ref().is_some_and(|s| s.is_sweep())
    {
        KeyPath::root().key("speeds_kmh")
    } else {
        KeyPath::root().key("bump")
    };
    Err(src.error(
        key,
        format!(
            "the study expands to {} vehicle variants × {} loads × {} models × {} bumps × {} \
             speeds = {n} cases, more than the limit of {MAX_CASES}: narrow the sweep or pass \
             --force",
            study.vehicles.len(),
            study.loads.len(),
            study.models.len(),
            study.bumps.len(),
            study.speeds_kmh.len()
        ),
    ))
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
        let (v, _) = read_vehicle(src, key.index(i), dir, f)?;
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
        let (field, values, fraction) = match (&l.payload, &l.payload_fraction) {
            (Some(m), None) => ("payload", m, false),
            (None, Some(f)) => ("payload_fraction", f, true),
            _ => {
                return Err(src.error(
                    k,
                    "give exactly one of `payload` (kg) or `payload_fraction` (of rated)",
                ));
            }
        };
        let fk = k.key(field);
        let expanded = values.expand(src, &fk)?;
        for (j, &v) in expanded.iter().enumerate() {
            let vk = value_key(&fk, values.is_sweep(), j);
            let payload = payload(src, vk, &fk, v, fraction, vehicles)?;
            let name = match (values.is_sweep(), fraction) {
                (false, _) => l.name.clone(),
                (true, true) => format!("{} {}%", l.name, tidy_percent(v)),
                (true, false) => format!("{} {v} kg", l.name),
            };
            if name.is_empty() || out.iter().any(|o| o.name == name) {
                return Err(src.error(
                    k.key("name"),
                    format!("`{name}`: load names must be non-empty and unique"),
                ));
            }
            let share = match l.share {
                Some(s) => Some(Range::at_least(0.0).check(src, k.key("share"), s)?),
                None => None,
            }
            .map(|s| s / expanded.len() as f64);
            out.push(LoadState {
                name,
                payload,
                share,
            });
        }
    }
    Ok(out)
}

/// A fraction as a percentage without float noise: 0.25 -> "25".
fn tidy_percent(f: f64) -> String {
    let p: f64 = format!("{:.9}", f * 100.0).parse().unwrap_or(f * 100.0);
    p.to_string()
}
