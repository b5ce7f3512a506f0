//! A calibration's measured series: a CSV of time against one or more output signals, read
//! and checked (a header `t_s,<signal>,...`, times strictly increasing, at least 3 rows, each
//! fitted column not all zero, the last time within what the engine simulates).
//!
//! References: the calibration file's table (`study::calibration`); docs/physics.md section 6.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::keypath::KeyPath;
use crate::model::Vehicle;
use crate::road::RoadPath;
use crate::sim::{Plant, Settings};
use crate::study::check::{Range, num, speed_range};
use crate::study::csv_file::{CsvTable, parse_numeric};
use crate::study::source::{InputError, Source};

/// A `[[measured]]` entry as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMeasured {
    file: String,
    speed_kmh: f64,
    signals: Option<Vec<String>>,
    weight: Option<f64>,
}

/// A measured crossing: sample times and one or more signals.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredSeries {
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
    /// Samples at [`MeasuredSeries::time`], in the signal's SI unit.
    pub values: Vec<f64>,
    /// `sqrt(mean(y²))`, > 0: the scale of the residuals.
    pub rms: f64,
}

/// The weight of a fitted term: 1 unless written, > 0.
pub(super) fn weight(src: &Source, key: KeyPath, w: Option<f64>) -> Result<f64, InputError> {
    Range::above(0.0).check(src, key, w.unwrap_or(1.0))
}

/// The `i`-th `[[measured]]` series of a calibration of `vehicle` over the bump its axles
/// follow along `paths`.
pub(super) fn resolve_measured(
    src: &Source,
    dir: &Path,
    i: usize,
    m: &RawMeasured,
    vehicle: &Vehicle,
    paths: &[RoadPath],
    settings: &Settings,
) -> Result<MeasuredSeries, InputError> {
    let key = KeyPath::root().key("measured").index(i);
    let speed_kmh = speed_range().check(src, key.key("speed_kmh"), m.speed_kmh)?;
    let weight = weight(src, key.key("weight"), m.weight)?;
    let path = dir.join(&m.file);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        src.error(
            key.key("file"),
            format!("cannot read measured series {}: {e}", path.display()),
        )
    })?;
    let fk = key.key("file");
    let table = parse_numeric(&text, &path, &fk, None)?;
    check_header(&table, &fk)?;
    let valid = Plant::signal_names(vehicle);
    let columns = select_columns(src, &key, m.signals.as_deref(), &table, &valid)?;
    let time = check_times(&table, &fk)?;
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
    let within = Range::at_most(t_limit)
        .unit("s")
        .note("the last tyre leaving the bump plus settings.max_horizon");
    if !within.contains(last_row[0]) {
        let message = format!("t_s = {}", within.out_of_range(last_row[0], "t_s"));
        return Err(table.error(&fk, *last_line, message));
    }
    let mut signals = Vec::with_capacity(columns.len());
    for c in columns {
        let values: Vec<f64> = table.rows.iter().map(|r| r.1[c]).collect();
        let rms = (values.iter().map(|y| y * y).sum::<f64>() / values.len() as f64).sqrt();
        if rms == 0.0 {
            let message = format!(
                "column `{}` is zero throughout: its residuals are scaled by its RMS, which \
                 must be > 0",
                table.names[c]
            );
            return Err(table.error(&fk, table.header_line, message));
        }
        signals.push(MeasuredSignal {
            name: table.names[c].clone(),
            values,
            rms,
        });
    }
    Ok(MeasuredSeries {
        file: path,
        speed_kmh,
        weight,
        time,
        signals,
    })
}

/// The header names `t_s` first, then unique, non-empty column names.
fn check_header(table: &CsvTable, key: &KeyPath) -> Result<(), InputError> {
    let names = &table.names;
    if names[0] != "t_s" {
        let message = format!(
            "the first column is `{}`: it must be `t_s`, the time from the front tyre meeting \
             the bump in s",
            names[0]
        );
        return Err(table.error(key, table.header_line, message));
    }
    if let Some((j, n)) = names
        .iter()
        .enumerate()
        .find(|(j, n)| n.is_empty() || names[..*j].contains(n))
    {
        let message = format!(
            "column {} (`{n}`): column names must be non-empty and unique",
            j + 1
        );
        return Err(table.error(key, table.header_line, message));
    }
    Ok(())
}

/// The sample times: at least 3, strictly increasing.
fn check_times(table: &CsvTable, key: &KeyPath) -> Result<Vec<f64>, InputError> {
    let time: Vec<f64> = table.rows.iter().map(|r| r.1[0]).collect();
    if time.len() < 3 {
        let message = format!("{} rows: a series needs at least 3 samples", time.len());
        return Err(table.error(key, table.header_line, message));
    }
    if let Some(w) = table.rows.windows(2).find(|w| w[1].1[0] <= w[0].1[0]) {
        let message = format!(
            "t_s = {} s after {} s: times must increase strictly",
            num(w[1].1[0]),
            num(w[0].1[0])
        );
        return Err(table.error(key, w[1].0, message));
    }
    Ok(time)
}

/// The columns to fit: those `signals` names, or every column but `t_s`; each must be an
/// output signal of the vehicle.
fn select_columns(
    src: &Source,
    key: &KeyPath,
    signals: Option<&[String]>,
    table: &CsvTable,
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
