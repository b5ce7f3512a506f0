//! Entries a study file and a calibration file share: a vehicle file, a payload, crossing
//! speeds and reference distances, each read and checked the same way for both.
//!
//! References: `studies/README.md` and the calibration file's table (`optimize::calibrate`).

use std::path::{Path, PathBuf};

use super::check::{MAX_PAYLOAD_FRACTION, Range, speed_range, value_key};
use super::raw::{RawReference, RawValues};
use super::source::{InputError, Source};
use super::vehicle_file::vehicle_from_source;
use super::{LoadAmount, ReferencePoint};
use crate::keypath::KeyPath;
use crate::model::Vehicle;

/// The vehicle file `file` (relative to `dir`), named at `key` of `src`; returns the vehicle and
/// the file's path.
pub fn read_vehicle(
    src: &Source,
    key: KeyPath,
    dir: &Path,
    file: &str,
) -> Result<(Vehicle, PathBuf), InputError> {
    let path = dir.join(file);
    let vsrc = Source::read(&path).map_err(|e| {
        src.error(
            key,
            format!("cannot read vehicle file {}: {}", path.display(), e.io),
        )
    })?;
    Ok((vehicle_from_source(&vsrc)?, path))
}

/// A payload value at `key`: kg (`>= 0`), or, if `fraction`, a fraction of the rated payload
/// of every one of `vehicles` (`0 <= f <= 2`, each vehicle rated). `rated_key` is where a
/// missing rating is reported.
pub fn payload(
    src: &Source,
    key: KeyPath,
    rated_key: &KeyPath,
    value: f64,
    fraction: bool,
    vehicles: &[Vehicle],
) -> Result<LoadAmount, InputError> {
    if !fraction {
        let kg = Range::at_least(0.0).unit("kg").check(src, key, value)?;
        return Ok(LoadAmount::Mass(kg));
    }
    let f = Range::closed(0.0, MAX_PAYLOAD_FRACTION).check(src, key, value)?;
    if let Some(v) = vehicles.iter().find(|v| v.payload_bay.rated == 0.0) {
        return Err(src.error(
            rated_key.clone(),
            format!(
                "vehicle `{}` has no rated payload (payload.rated = 0): give `payload` in kg",
                v.name
            ),
        ));
    }
    Ok(LoadAmount::Fraction(f))
}

/// Crossing speeds at `key`, km/h, each `0 < v <= 200`.
pub fn speeds(src: &Source, key: &KeyPath, values: &RawValues) -> Result<Vec<f64>, InputError> {
    let expanded = values.expand(src, key)?;
    for (j, &v) in expanded.iter().enumerate() {
        speed_range().check(src, value_key(key, values.is_sweep(), j), v)?;
    }
    Ok(expanded)
}

/// Published or measured distances at `key` (an array of tables `label`, `speed_kmh`,
/// `distance_m`).
pub fn references(
    src: &Source,
    key: &KeyPath,
    raw: &[RawReference],
) -> Result<Vec<ReferencePoint>, InputError> {
    raw.iter()
        .enumerate()
        .map(|(i, r)| {
            let k = key.index(i);
            Ok(ReferencePoint {
                label: r.label.clone(),
                speed_kmh: Range::above(0.0).check(src, k.key("speed_kmh"), r.speed_kmh)?,
                distance_m: Range::at_least(0.0).check(src, k.key("distance_m"), r.distance_m)?,
            })
        })
        .collect()
}
