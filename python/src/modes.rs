//! `modes`: a vehicle's natural frequencies, damping ratios, damped frequencies, mode shapes and
//! static axle loads at a payload, as `speedbump modes` prints them for a vehicle file.
//!
//! The model is built at the command's default time step (1 ms; only the discretisation depends
//! on it, not the modes). A damping ratio below the engine's undamped threshold (`1e-9`, the
//! round-off of an undamped mode's eigenvalue) is given as the 0 it is, as the command prints it.
//!
//! References: docs/physics.md sections 1 (static loads) and 5 (modes); `src/cli.rs`
//! (`describe_modes`).

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use pyo3::types::PyDict;
use speedbump::keypath::KeyPath;
use speedbump::sim::Plant;
use speedbump::study::check::Range;
use speedbump::study::{self, InputError, Source};

use crate::errors::{self, detached, guarded, input_error};

/// The time step the model is built at, s: the command's default.
const DT: f64 = 1e-3;

/// Damping ratios below this are an undamped mode's round-off.
const UNDAMPED: f64 = 1e-9;

/// The modes and static loads of the vehicle file `vehicle` carrying `payload_kg`, as a dict of
/// lists.
#[pyfunction]
#[pyo3(signature = (vehicle, payload_kg=0.0))]
pub fn modes<'py>(
    py: Python<'py>,
    vehicle: PathBuf,
    payload_kg: f64,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| modes_of(py, &vehicle, payload_kg))
}

fn modes_of<'py>(py: Python<'py>, vehicle: &Path, payload_kg: f64) -> PyResult<Bound<'py, PyDict>> {
    let call = Source::from_text("modes()", "");
    let kg = Range::at_least(0.0)
        .unit("kg")
        .check(&call, KeyPath::root().key("payload_kg"), payload_kg)
        .map_err(|e| input_error(py, &InputError { line: None, ..e }))?;
    let v =
        detached(py, || study::load_vehicle(vehicle))?.map_err(|e| errors::study_error(py, &e))?;
    let laden = v.with_payload(kg);
    let plant = detached(py, || Plant::new(laden, DT))?
        .map_err(|e| errors::input_message(py, format!("{}: {e}", vehicle.display())))?;
    let v = &plant.vehicle;
    let dofs = v.dof_names();
    let out = PyDict::new(py);
    out.set_item("vehicle", &v.name)?;
    out.set_item("payload_kg", v.payload)?;
    out.set_item("total_mass_kg", v.total_mass())?;
    out.set_item(
        "axles",
        v.axles.iter().map(|a| a.name.clone()).collect::<Vec<_>>(),
    )?;
    out.set_item("static_load_n", plant.static_loads.tyre_force.clone())?;
    out.set_item("static_load_kg", plant.static_loads.axle_mass())?;
    let m = &plant.modes;
    out.set_item(
        "frequency_hz",
        m.iter().map(|m| m.frequency_hz).collect::<Vec<_>>(),
    )?;
    let zeta = |z: f64| if z.abs() < UNDAMPED { 0.0 } else { z };
    out.set_item(
        "damping_ratio",
        m.iter().map(|m| zeta(m.damping_ratio)).collect::<Vec<_>>(),
    )?;
    out.set_item(
        "damped_frequency_hz",
        m.iter().map(|m| m.damped_frequency_hz).collect::<Vec<_>>(),
    )?;
    out.set_item(
        "shapes",
        m.iter().map(|m| m.shape.clone()).collect::<Vec<_>>(),
    )?;
    out.set_item(
        "dominant",
        m.iter()
            .map(|m| dofs[m.dominant_dof()].clone())
            .collect::<Vec<_>>(),
    )?;
    out.set_item("dofs", dofs)?;
    Ok(out)
}
