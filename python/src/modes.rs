//! `modes`: a vehicle's natural frequencies, damping ratios, damped frequencies, mode shapes and
//! static axle loads at a payload, as `speedbump modes` prints them for a vehicle file.
//!
//! The model is built at the command's default time step (1 ms; only the discretisation depends
//! on it, not the modes). The rows are the engine's (`speedbump::report::modes`), so a damping
//! ratio below its undamped threshold is given as the 0 it is, as the command prints it.
//!
//! References: docs/physics.md sections 1.7 (static loads) and 5 (modes);
//! `src/report/modes.rs`.

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use pyo3::types::PyDict;
use speedbump::keypath::KeyPath;
use speedbump::report::modes::{AxleLoads, ModeRow, coordinates, mode_rows, parts};
use speedbump::sim::Plant;
use speedbump::study::check::Range;
use speedbump::study::{self, InputError, Source};

use crate::convert::to_toml;
use crate::errors::{self, detached, guarded, input_error};

/// The time step the model is built at, s: the command's default.
const DT: f64 = 1e-3;

/// The name messages give the call.
const CALL: &str = "modes()";

/// The modes and static loads of the vehicle file `vehicle` carrying `payload_kg` (None: 0 kg),
/// as a dict of lists.
#[pyfunction]
#[pyo3(signature = (vehicle, payload_kg=None))]
pub fn modes<'py>(
    py: Python<'py>,
    vehicle: PathBuf,
    payload_kg: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| modes_of(py, &vehicle, payload_kg.as_ref()))
}

fn modes_of<'py>(
    py: Python<'py>,
    vehicle: &Path,
    payload_kg: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let kg = payload(payload_kg).map_err(|e| input_error(py, &e))?;
    let v =
        detached(py, || study::load_vehicle(vehicle))?.map_err(|e| errors::study_error(py, &e))?;
    let laden = v.with_payload(kg);
    let plant = detached(py, || Plant::new(laden, DT))?
        .map_err(|e| errors::input_message(py, format!("{}: {e}", vehicle.display())))?;
    let v = &plant.vehicle;
    let dofs = coordinates(v);
    let loads = AxleLoads::new(v, &plant.static_loads);
    let rows = mode_rows(v, &plant.modes);
    let parts = parts(v);
    let out = PyDict::new(py);
    out.set_item("vehicle", &v.name)?;
    out.set_item("payload_kg", v.payload)?;
    out.set_item("total_mass_kg", v.total_mass())?;
    out.set_item(
        "axles",
        loads
            .axles
            .iter()
            .map(|a| a.name.clone())
            .collect::<Vec<_>>(),
    )?;
    out.set_item(
        "static_load_n",
        loads.axles.iter().map(|a| a.force_n).collect::<Vec<_>>(),
    )?;
    out.set_item(
        "static_load_kg",
        loads.axles.iter().map(|a| a.kg()).collect::<Vec<_>>(),
    )?;
    let column = |f: fn(&ModeRow) -> f64| rows.iter().map(f).collect::<Vec<_>>();
    out.set_item("frequency_hz", column(|r| r.frequency_hz))?;
    out.set_item("damping_ratio", column(|r| r.damping_ratio))?;
    out.set_item("damped_frequency_hz", column(|r| r.damped_frequency_hz))?;
    out.set_item(
        "shapes",
        rows.iter().map(|r| r.shape.clone()).collect::<Vec<_>>(),
    )?;
    out.set_item(
        "dominant",
        rows.iter()
            .map(|r| dofs[r.dominant].clone())
            .collect::<Vec<_>>(),
    )?;
    out.set_item(
        "energy_in",
        rows.iter()
            .map(|r| parts[r.dominant_part].clone())
            .collect::<Vec<_>>(),
    )?;
    out.set_item("energy_share", column(|r| r.energy_share))?;
    out.set_item("dofs", dofs)?;
    Ok(out)
}

/// The payload, kg: a number >= 0, taken as `simulate` takes its `payload_kg` (an int, a float
/// or a numpy scalar; not a bool, a string or a list), or 0 for None.
fn payload(value: Option<&Bound<'_, PyAny>>) -> Result<f64, InputError> {
    let call = Source::from_text(CALL, "");
    let key = KeyPath::root().key("payload_kg");
    let kg = match value.map(|v| (v, to_toml(v))) {
        None => 0.0,
        Some((_, Ok(toml::Value::Float(x)))) => x,
        // As the study reader reads an integer where a number belongs.
        Some((_, Ok(toml::Value::Integer(n)))) => n as f64,
        Some((v, _)) => {
            let type_name = v
                .get_type()
                .name()
                .map_or_else(|_| "object".into(), |n| n.to_string());
            return Err(InputError {
                file: CALL.into(),
                line: None,
                key,
                message: format!("expected a number, payload_kg >= 0 kg, got a `{type_name}`"),
            });
        }
    };
    Range::at_least(0.0)
        .unit("kg")
        .check(&call, key, kg)
        .map_err(|e| InputError { line: None, ..e })
}
