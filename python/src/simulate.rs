//! `simulate`: one case without a study file. The call's arguments are written as a study of
//! one case (the vehicle file, one load, one bump, the model's keys when given, `[settings]`,
//! `[scale]`, its time series kept) and read by the engine's own study reader, so every check
//! and every message is the command line's; the case runs as a study's case does.
//!
//! A message about the study written in memory names the argument, not the study's key:
//! `simulate(): key `bump.height`: ...` for `bump[0].height`, `speed_kmh` for `speeds_kmh`,
//! `payload_kg` for `load[0].payload`, `contact`, `tyre` and `tyre_damping` for the model's
//! keys; a polyline's inline `points` are the study's `bump.points`, a bad one reported as
//! `bump.points[i]`. A single value has no index (`speed_kmh`, where the study's list of one
//! speed gives `speeds_kmh[0]`); an error in a polyline file keeps the file and its line and
//! names `bump.file`. The case's samples go to numpy as the engine computed them, not copied.
//!
//! References: `studies/README.md` (the study keys), `src/study/resolve.rs` (`resolve_study`).

use std::path::{Path, PathBuf};

use polars::prelude::{DataFrame, PolarsResult};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use speedbump::keypath::{KeyPath, Seg};
use speedbump::pipeline::PipelineError;
use speedbump::report::summary;
use speedbump::run::{self, CaseOutcome, Par};
use speedbump::sim::Series;
use speedbump::study::{self, InputError, Source, Study};

use crate::convert::{NotToml, Samples, dict_to_toml, row_dict, to_toml};
use crate::errors::{self, detached, input_error, input_message};

/// The name messages give the study written in memory.
const CALL: &str = "simulate()";

/// Runs one case and returns `(summary row, t, [(signal, samples)])`, the samples as
/// [`Samples`] for numpy to view without a copy: the road input under each axle
/// (`road_axle{i}`), then every output signal in the plant's order.
#[pyfunction]
#[pyo3(signature = (
    vehicle, *, speed_kmh, bump, payload_kg=None, contact=None, tyre=None, tyre_damping=None,
    settings=None, scale=None
))]
#[allow(clippy::too_many_arguments)] // the Python signature: keyword arguments, each optional
pub fn simulate<'py>(
    py: Python<'py>,
    vehicle: PathBuf,
    speed_kmh: Bound<'py, PyAny>,
    bump: Bound<'py, PyDict>,
    payload_kg: Option<Bound<'py, PyAny>>,
    contact: Option<Bound<'py, PyAny>>,
    tyre: Option<Bound<'py, PyAny>>,
    tyre_damping: Option<Bound<'py, PyAny>>,
    settings: Option<Bound<'py, PyDict>>,
    scale: Option<Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let args = Args {
        vehicle: &vehicle,
        speed_kmh: &speed_kmh,
        bump: &bump,
        payload_kg: payload_kg.as_ref(),
        model: [
            ("contact", &contact),
            ("tyre", &tyre),
            ("tyre_damping", &tyre_damping),
        ],
        settings: settings.as_ref(),
        scale: scale.as_ref(),
    };
    errors::guarded(|| simulate_case(py, &args))
}

fn simulate_case<'py>(py: Python<'py>, args: &Args<'_, 'py>) -> PyResult<Bound<'py, PyTuple>> {
    let doc = study_doc(args).map_err(|(key, e)| not_toml_error(py, &key, &e))?;
    let text = toml::to_string(&doc).expect("a table of TOML values is written");
    let src = Source::from_text(CALL, text);
    let resolved = detached(py, || study::resolve_study(&src, Path::new(""), false))?;
    let study = resolved.map_err(|e| input_error(py, &called(e, &doc)))?;
    one_case(py, &study)?;
    // The case, its summary row and the taking of its series, with the interpreter released:
    // only the row's dict and the arrays' owners are made holding it.
    let ran = detached(py, || run_one(&study))?.map_err(|e| errors::pipeline_error(py, &e))?;
    if ran.outcome == CaseOutcome::Invalid {
        return Err(input_message(
            py,
            format!("{CALL}: the case cannot be simulated: {}", ran.reason),
        ));
    }
    let df = ran
        .summary
        .map_err(|e| errors::internal("building the summary row", &e))?;
    let summary_row = row_dict(py, &df, 0)?;
    let series = ran
        .series
        .ok_or_else(|| pyo3::exceptions::PyRuntimeError::new_err("the case kept no time series"))?;
    let signals = PyList::empty(py);
    for (i, y) in series.road.into_iter().enumerate() {
        signals.append((format!("road_axle{}", i + 1), Samples::new(y)))?;
    }
    for (name, y) in ran.names.iter().zip(series.outputs) {
        signals.append((name.as_str(), Samples::new(y)))?;
    }
    PyTuple::new(
        py,
        [
            summary_row.into_any(),
            Bound::new(py, Samples::new(series.time))?.into_any(),
            signals.into_any(),
        ],
    )
}

/// What the one case gave: its outcome, its summary row, its series (moved out of the row,
/// not copied) and the names of its output signals.
struct Ran {
    outcome: CaseOutcome,
    reason: String,
    summary: PolarsResult<DataFrame>,
    series: Option<Series>,
    names: Vec<String>,
}

/// Runs the study's one case. The engine's runner alone: a study written by `simulate` has no
/// optimisation, screening, traffic mix or draws, so the pipeline would add nothing but a copy
/// of the row, series and all, for the digest of a run.
fn run_one(study: &Study) -> Result<Ran, PipelineError> {
    let mut rows = run::run_study(study, Par::Seq)?;
    let summary = summary::summary_frame(study, &rows);
    let row = rows.swap_remove(0);
    let mut result = row.result;
    // Named from the case's own plant: a comfort plant adds `seat` and `seat_weighted`.
    let names = result
        .as_ref()
        .map(|r| r.signals.iter().map(|s| s.signal.name()).collect())
        .unwrap_or_default();
    Ok(Ran {
        outcome: row.outcome,
        reason: row.reason,
        summary,
        series: result.as_mut().and_then(|r| r.series.take()),
        names,
    })
}

/// The arguments that become the study's keys.
struct Args<'a, 'py> {
    vehicle: &'a Path,
    speed_kmh: &'a Bound<'py, PyAny>,
    bump: &'a Bound<'py, PyDict>,
    payload_kg: Option<&'a Bound<'py, PyAny>>,
    model: [(&'static str, &'a Option<Bound<'py, PyAny>>); 3],
    settings: Option<&'a Bound<'py, PyDict>>,
    scale: Option<&'a Bound<'py, PyDict>>,
}

/// The study of one case the arguments describe, as a TOML document; a value TOML cannot hold
/// is returned with the argument's name.
fn study_doc(args: &Args<'_, '_>) -> Result<toml::Table, (String, NotToml)> {
    let at = |key: &str| {
        let key = key.to_owned();
        move |e: NotToml| (key, e)
    };
    let mut doc = toml::Table::new();
    doc.insert("name".into(), "simulate".into());
    doc.insert(
        "vehicles".into(),
        toml::Value::Array(vec![args.vehicle.to_string_lossy().into_owned().into()]),
    );
    doc.insert(
        "speeds_kmh".into(),
        to_toml(args.speed_kmh).map_err(at("speed_kmh"))?,
    );
    let mut load = toml::Table::new();
    load.insert("name".into(), "payload".into());
    let payload = match args.payload_kg {
        Some(p) => to_toml(p).map_err(at("payload_kg"))?,
        None => toml::Value::Float(0.0),
    };
    load.insert("payload".into(), payload);
    doc.insert("load".into(), toml::Value::Array(vec![load.into()]));
    let mut bump = dict_to_toml(args.bump).map_err(at("bump"))?;
    if !bump.contains_key("name") {
        let kind = bump
            .get("kind")
            .and_then(toml::Value::as_str)
            .unwrap_or("bump");
        bump.insert("name".into(), kind.to_owned().into());
    }
    doc.insert("bump".into(), toml::Value::Array(vec![bump.into()]));
    let mut model = toml::Table::new();
    for (key, value) in args.model {
        if let Some(v) = value {
            model.insert(key.into(), to_toml(v).map_err(at(key))?);
        }
    }
    if !model.is_empty() {
        model.insert("name".into(), "simulate".into());
        doc.insert("model".into(), toml::Value::Array(vec![model.into()]));
    }
    for (key, table) in [("settings", args.settings), ("scale", args.scale)] {
        if let Some(t) = table {
            doc.insert(key.into(), dict_to_toml(t).map_err(at(key))?.into());
        }
    }
    let mut output = toml::Table::new();
    output.insert("series_cases".into(), toml::Value::Array(vec![0.into()]));
    doc.insert("output".into(), output.into());
    Ok(doc)
}

/// The `InputError` for an argument TOML cannot hold.
fn not_toml_error(py: Python<'_>, key: &str, e: &NotToml) -> PyErr {
    let (key, message) = e.describe(key);
    input_error(
        py,
        &InputError {
            file: CALL.into(),
            line: None,
            key,
            message,
        },
    )
}

/// One case, or an input error naming the argument that sweeps.
fn one_case(py: Python<'_>, study: &Study) -> PyResult<()> {
    let counts = [
        ("speed_kmh", study.speeds_kmh.len()),
        ("payload_kg", study.loads.len()),
        ("bump", study.bumps.len()),
    ];
    match counts.iter().find(|(_, n)| *n != 1) {
        None => Ok(()),
        Some((key, n)) => Err(input_error(
            py,
            &InputError {
                file: CALL.into(),
                line: None,
                key: KeyPath::root().key(key),
                message: format!(
                    "{n} values: simulate() runs one case (a list or range sweeps; \
                     run_study runs sweeps)"
                ),
            },
        )),
    }
}

/// `e` as the caller wrote it: an error in the study written in memory (`doc`) names the
/// argument and no line; one in a polyline file the bump's points came from keeps its file and
/// line and names the argument's key (`bump.file`). An index the engine gives a single value
/// (`speeds_kmh[0]` for `speeds_kmh = nan`) is dropped where the argument was no list.
fn called(e: InputError, doc: &toml::Table) -> InputError {
    let key = argument_key(&as_given(&e.key, doc));
    if e.file != Path::new(CALL) {
        // Only the study and its polyline files have a `bump`; a vehicle file's keys stay.
        return match e.key.0.first() {
            Some(Seg::Key(k)) if k == "bump" => InputError { key, ..e },
            _ => e,
        };
    }
    InputError {
        file: e.file,
        line: None,
        key,
        message: e
            .message
            .replace("`bump[0].", "`bump.")
            .replace("`model[0].", "`"),
    }
}

/// `key` without the indices that `doc` does not have: an index into a value that is no list.
fn as_given(key: &KeyPath, doc: &toml::Table) -> KeyPath {
    let mut at: Option<&toml::Value> = None;
    let mut out = Vec::new();
    for (n, seg) in key.0.iter().enumerate() {
        let next = match (seg, at) {
            (Seg::Key(k), None) => doc.get(k),
            (Seg::Key(k), Some(toml::Value::Table(t))) => t.get(k),
            (Seg::Index(i), Some(toml::Value::Array(a))) => a.get(*i),
            (Seg::Index(_), Some(_)) => continue,
            _ => None,
        };
        out.push(seg.clone());
        match next {
            Some(v) => at = Some(v),
            None => {
                // Past what the document holds: the rest is the engine's own.
                out.extend(key.0[n + 1..].iter().cloned());
                break;
            }
        }
    }
    KeyPath(out)
}

/// The argument a key of the study written in memory came from.
fn argument_key(key: &KeyPath) -> KeyPath {
    let segs = &key.0;
    let first = match segs.first() {
        Some(Seg::Key(k)) => k.as_str(),
        _ => return key.clone(),
    };
    let rest = |from: usize| KeyPath(segs.get(from..).unwrap_or_default().to_vec());
    match first {
        "vehicles" => KeyPath::root().key("vehicle"),
        "speeds_kmh" => KeyPath::root().key("speed_kmh").join(&rest(1)),
        "load" => KeyPath::root().key("payload_kg"),
        // `bump[0].height` is the bump dict's `height`.
        "bump" => KeyPath::root().key("bump").join(&rest(2)),
        // `model[0].tyre` is the `tyre` argument.
        "model" => rest(2),
        _ => key.clone(),
    }
}
