//! The summary table: one row per case, the docs/physics.md section 8 columns first, then extras.
//!
//! Fixed columns: `case`, `vehicle`, `load`, `payload_kg`, `speed_kmh`, `bump`, `bump_height_m`,
//! `bump_width_m`, `critical_speed_kmh`, `jumps`, `lift_off`, `peak_acc_body_ms2`,
//! `peak_acc_pitch_rads2`, `peak_acc_axle{i}_ms2`, `decay_body_s`, `decay_pitch_s`,
//! `decay_axle{i}_s` (empty where a signal never settles), `required_distance_m`. Extras:
//! `bump_name`, `contact`, `model`, `outcome`, `reason`, `unsettled` (signals that never
//! settle), `min_tyre_force_axle{i}_n`, `tyre`, `peak_tyre_force_axle{i}_n`,
//! `airborne_s_axle{i}`, `switches`, `decay_definition`, `required_distance_crossing_m`,
//! `required_distance_envelope_m`, `decay_{signal}_{crossing,envelope}_s`, `t_exit_s`; with a
//! `[scale]` the weighing columns, and when the study measures comfort `seat_peak_ms2`,
//! `seat_aw_peak_ms2`, `vdv_seat_ms175`, `mtvv_seat_ms2`, `aw_rms_seat_ms2`,
//! `crest_factor_seat` (docs/physics.md section 11).
//! Vehicles with fewer axles than the study's largest leave the extra axle columns empty.
//! Every override path the study sets gets a column of its own, named by the path
//! (`tandem.damping`), placed after `required_distance_m`; `bump_ramp_m` is empty except for
//! trapezoids.

use std::path::Path;

use polars::prelude::*;

use crate::model::Signal;
use crate::run::CaseRow;
use crate::sim::CaseResult;
use crate::study::Study;

fn res(r: &CaseRow) -> Option<&CaseResult> {
    r.result.as_ref()
}

fn column_f64(name: &str, values: Vec<Option<f64>>) -> Column {
    Column::new(name.into(), values)
}

/// Signals whose decay time is empty because they never settle, space-separated.
fn unsettled(r: &CaseRow) -> String {
    res(r).map_or_else(String::new, |c| {
        c.signals
            .iter()
            .filter(|s| s.decay.is_err())
            .map(|s| s.signal.name())
            .collect::<Vec<_>>()
            .join(" ")
    })
}

/// The weighing columns (docs/physics.md section 9): `weigh_class`, `d_class_m`,
/// `planned_distance_m`, `error_vehicle_pct` and `error_axle{i}_pct` (signed, at the planned
/// distance), `error_at_decay_distance_pct` (vehicle, at v·t_s), `dlc_axle{i}`, then
/// `d_class_{class}_m` for every OIML R134 class.
fn weighing_columns(cols: &mut Vec<Column>, rows: &[CaseRow], n_axles: usize) {
    fn wg(r: &CaseRow) -> Option<&crate::sim::weigh::WeighSummary> {
        res(r).and_then(|c| c.weighing.as_ref())
    }
    let col = |f: &dyn Fn(&CaseRow) -> Option<f64>| -> Vec<Option<f64>> {
        rows.iter()
            .map(|r| f(r).filter(|v| v.is_finite()))
            .collect()
    };
    cols.push(Column::new(
        "weigh_class".into(),
        rows.iter()
            .map(|r| wg(r).map(|w| w.class.clone()))
            .collect::<Vec<_>>(),
    ));
    cols.push(column_f64(
        "d_class_m",
        col(&|r| wg(r).and_then(|w| w.d_class)),
    ));
    cols.push(column_f64(
        "planned_distance_m",
        col(&|r| wg(r).and_then(|w| w.planned)),
    ));
    cols.push(column_f64(
        "error_vehicle_pct",
        col(&|r| wg(r).map(|w| 100.0 * w.error_vehicle)),
    ));
    for i in 0..n_axles {
        cols.push(column_f64(
            &format!("error_axle{}_pct", i + 1),
            col(&|r| wg(r).and_then(|w| w.error_axles.get(i)).map(|e| 100.0 * e)),
        ));
    }
    cols.push(column_f64(
        "error_at_decay_distance_pct",
        col(&|r| wg(r).map(|w| 100.0 * w.error_at_decay_distance)),
    ));
    for i in 0..n_axles {
        cols.push(column_f64(
            &format!("dlc_axle{}", i + 1),
            col(&|r| wg(r).and_then(|w| w.dlc.get(i).copied())),
        ));
    }
    for (k, (name, _)) in crate::sim::weigh::OIML_CLASSES.iter().enumerate() {
        cols.push(column_f64(
            &format!("d_class_{name}_m"),
            col(&|r| wg(r).and_then(|w| w.d_class_all.get(k).copied().flatten())),
        ));
    }
}

/// The tyre law's columns (docs/physics.md section 10): `tyre` (`linear` or `unilateral`),
/// `peak_tyre_force_axle{i}_n`, `airborne_s_axle{i}` (total time off the road) and `switches`
/// (lift-offs and landings).
fn tyre_columns(cols: &mut Vec<Column>, rows: &[CaseRow], n_axles: usize) {
    let per_row = |f: &dyn Fn(&CaseResult) -> Option<f64>| -> Vec<Option<f64>> {
        rows.iter().map(|r| res(r).and_then(f)).collect()
    };
    cols.push(Column::new(
        "tyre".into(),
        rows.iter()
            .map(|r| res(r).map(|c| c.tyre.name()))
            .collect::<Vec<_>>(),
    ));
    for i in 0..n_axles {
        let name = format!("peak_tyre_force_axle{}_n", i + 1);
        cols.push(column_f64(
            &name,
            per_row(&|c| c.peak_tyre_force.get(i).copied()),
        ));
    }
    for i in 0..n_axles {
        let name = format!("airborne_s_axle{}", i + 1);
        cols.push(column_f64(&name, per_row(&|c| c.airborne.get(i).copied())));
    }
    cols.push(Column::new(
        "switches".into(),
        rows.iter()
            .map(|r| res(r).map(|c| c.switches as u64))
            .collect::<Vec<_>>(),
    ));
}

/// Both decay criteria (docs/physics.md section 12): `decay_definition` (the criterion of
/// `decay_*_s` and `required_distance_m`), then `required_distance_crossing_m`,
/// `required_distance_envelope_m` and `decay_{signal}_{crossing,envelope}_s` for the body, the
/// pitch and each axle.
fn decay_columns(cols: &mut Vec<Column>, study: &Study, rows: &[CaseRow], n_axles: usize) {
    use crate::sim::DecayCriterion::{Crossing, Envelope};
    cols.push(Column::new(
        "decay_definition".into(),
        rows.iter()
            .map(|r| res(r).map(|c| c.decay.name()))
            .collect::<Vec<_>>(),
    ));
    let criterion = study.settings.criterion;
    for (name, by) in [
        ("required_distance_crossing_m", Crossing),
        ("required_distance_envelope_m", Envelope),
    ] {
        let d = |r: &CaseRow| res(r).and_then(|c| c.distance_by(by, criterion).ok());
        cols.push(column_f64(name, rows.iter().map(d).collect()));
    }
    let mut signals = vec![
        (Signal::BodyAcc, "body".to_string()),
        (Signal::PitchAcc, "pitch".into()),
    ];
    for k in 1..study.max_bodies() {
        signals.push((Signal::BodyAccOf(k), format!("body{}", k + 1)));
        signals.push((Signal::PitchAccOf(k), format!("pitch{}", k + 1)));
    }
    signals.extend((0..n_axles).map(|i| (Signal::AxleAcc(i), format!("axle{}", i + 1))));
    for (signal, name) in signals {
        for (which, by) in [("crossing", Crossing), ("envelope", Envelope)] {
            let t = |r: &CaseRow| {
                let s = res(r)?.signal(signal)?;
                match by {
                    Crossing => s.decay_crossing.clone().ok(),
                    Envelope => s.decay_envelope.clone().ok(),
                }
            };
            let column = format!("decay_{name}_{which}_s");
            cols.push(column_f64(&column, rows.iter().map(t).collect()));
        }
    }
}

/// Ride comfort at the seat (docs/physics.md section 11): `seat_peak_ms2`, `seat_aw_peak_ms2`,
/// `vdv_seat_ms175`, `mtvv_seat_ms2`, `aw_rms_seat_ms2`, `crest_factor_seat`.
fn comfort_columns(cols: &mut Vec<Column>, rows: &[CaseRow]) {
    type Metric = fn(&crate::sim::ComfortResult) -> Option<f64>;
    let metrics: [(&str, Metric); 6] = [
        ("seat_peak_ms2", |c| Some(c.seat_peak)),
        ("seat_aw_peak_ms2", |c| Some(c.aw_peak)),
        ("vdv_seat_ms175", |c| Some(c.vdv)),
        ("mtvv_seat_ms2", |c| Some(c.mtvv)),
        ("aw_rms_seat_ms2", |c| c.aw_rms),
        ("crest_factor_seat", |c| c.crest_factor),
    ];
    for (name, metric) in metrics {
        let values = rows
            .iter()
            .map(|r| res(r).and_then(|c| c.comfort.as_ref()).and_then(metric))
            .collect();
        cols.push(column_f64(name, values));
    }
}

/// Builds the summary table of a run.
pub fn summary_frame(study: &Study, rows: &[CaseRow]) -> PolarsResult<DataFrame> {
    let n_axles = study.max_axles();
    let mut cols = Vec::new();
    case_columns(&mut cols, study, rows);
    validity_columns(&mut cols, rows);
    acceleration_columns(&mut cols, rows, n_axles);
    body_columns(&mut cols, rows, study.max_bodies());
    override_columns(&mut cols, study, rows);
    label_columns(&mut cols, study, rows);
    outcome_columns(&mut cols, rows, n_axles);
    tyre_columns(&mut cols, rows, n_axles);
    decay_columns(&mut cols, study, rows, n_axles);
    cols.push(column_f64(
        "t_exit_s",
        per_row(rows, |r| res(r).map(|c| c.t_exit)),
    ));
    if study.settings.scale.is_some() {
        weighing_columns(&mut cols, rows, n_axles);
    }
    if study.comfort {
        comfort_columns(&mut cols, rows);
    }
    DataFrame::new_infer_height(cols)
}

/// `f` of every row.
fn per_row(rows: &[CaseRow], f: impl Fn(&CaseRow) -> Option<f64>) -> Vec<Option<f64>> {
    rows.iter().map(f).collect()
}

/// What each case is: `case`, `vehicle`, `load`, `payload_kg`, `speed_kmh`, `bump` (the
/// profile's kind), `bump_height_m`, `bump_width_m`.
fn case_columns(cols: &mut Vec<Column>, study: &Study, rows: &[CaseRow]) {
    let bump = |r: &CaseRow| &study.bumps[r.case.bump];
    cols.extend([
        Column::new(
            "case".into(),
            rows.iter().map(|r| r.case.index as u64).collect::<Vec<_>>(),
        ),
        Column::new(
            "vehicle".into(),
            rows.iter()
                .map(|r| study.vehicles[r.case.vehicle].name.clone())
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "load".into(),
            rows.iter()
                .map(|r| study.loads[r.case.load].name.clone())
                .collect::<Vec<_>>(),
        ),
        column_f64("payload_kg", per_row(rows, |r| Some(r.payload_kg))),
        column_f64("speed_kmh", per_row(rows, |r| Some(r.case.speed_kmh))),
        Column::new(
            "bump".into(),
            rows.iter()
                .map(|r| bump(r).profile.kind())
                .collect::<Vec<_>>(),
        ),
        column_f64(
            "bump_height_m",
            per_row(rows, |r| Some(bump(r).profile.height())),
        ),
        column_f64(
            "bump_width_m",
            per_row(rows, |r| Some(bump(r).profile.width())),
        ),
    ]);
}

/// Whether the linear model holds (docs/physics.md sections 2.5 and 2.6):
/// `critical_speed_kmh`, `jumps`, `lift_off`.
fn validity_columns(cols: &mut Vec<Column>, rows: &[CaseRow]) {
    cols.extend([
        column_f64(
            "critical_speed_kmh",
            per_row(rows, |r| res(r).map(|c| c.critical_speed * 3.6)),
        ),
        Column::new(
            "jumps".into(),
            rows.iter()
                .map(|r| res(r).map(|c| c.jumps))
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "lift_off".into(),
            rows.iter()
                .map(|r| res(r).map(|c| c.lift_off.is_some()))
                .collect::<Vec<_>>(),
        ),
    ]);
}

/// A case's peak of signal `s`.
fn peak(s: Signal) -> impl Fn(&CaseRow) -> Option<f64> {
    move |r| res(r).and_then(|c| c.signal(s)).map(|x| x.peak)
}

/// A case's decay time of signal `s` by the study's criterion (`None`: it never settles).
fn decay(s: Signal) -> impl Fn(&CaseRow) -> Option<f64> {
    move |r| {
        res(r)
            .and_then(|c| c.signal(s))
            .and_then(|x| x.decay.clone().ok())
    }
}

/// The figures of docs/physics.md section 8: `peak_acc_body_ms2`, `peak_acc_pitch_rads2`,
/// `peak_acc_axle{i}_ms2`, `decay_body_s`, `decay_pitch_s`, `decay_axle{i}_s` (by the study's
/// decay criterion, empty where a signal never settles) and `required_distance_m`.
fn acceleration_columns(cols: &mut Vec<Column>, rows: &[CaseRow], n_axles: usize) {
    cols.push(column_f64(
        "peak_acc_body_ms2",
        per_row(rows, peak(Signal::BodyAcc)),
    ));
    cols.push(column_f64(
        "peak_acc_pitch_rads2",
        per_row(rows, peak(Signal::PitchAcc)),
    ));
    for i in 0..n_axles {
        let name = format!("peak_acc_axle{}_ms2", i + 1);
        cols.push(column_f64(&name, per_row(rows, peak(Signal::AxleAcc(i)))));
    }
    cols.push(column_f64(
        "decay_body_s",
        per_row(rows, decay(Signal::BodyAcc)),
    ));
    cols.push(column_f64(
        "decay_pitch_s",
        per_row(rows, decay(Signal::PitchAcc)),
    ));
    for i in 0..n_axles {
        let name = format!("decay_axle{}_s", i + 1);
        cols.push(column_f64(&name, per_row(rows, decay(Signal::AxleAcc(i)))));
    }
    cols.push(column_f64(
        "required_distance_m",
        per_row(rows, |r| {
            res(r).and_then(|c| c.required_distance.clone().ok())
        }),
    ));
}

/// Each further body's figures (docs/physics.md section 13), for k = 2 to `n_bodies` in file
/// order: `peak_acc_body{k}_ms2`, `peak_acc_pitch{k}_rads2`, `decay_body{k}_s`, `decay_pitch{k}_s`
/// (by the study's decay criterion). None for a study of rigid vehicles.
fn body_columns(cols: &mut Vec<Column>, rows: &[CaseRow], n_bodies: usize) {
    for k in 1..n_bodies {
        let (bounce, pitch) = (Signal::BodyAccOf(k), Signal::PitchAccOf(k));
        let n = k + 1;
        cols.push(column_f64(
            &format!("peak_acc_body{n}_ms2"),
            per_row(rows, peak(bounce)),
        ));
        cols.push(column_f64(
            &format!("peak_acc_pitch{n}_rads2"),
            per_row(rows, peak(pitch)),
        ));
        cols.push(column_f64(
            &format!("decay_body{n}_s"),
            per_row(rows, decay(bounce)),
        ));
        cols.push(column_f64(
            &format!("decay_pitch{n}_s"),
            per_row(rows, decay(pitch)),
        ));
    }
}

/// A column per override path the study sets, named by the path: the value of each case's
/// vehicle variant.
fn override_columns(cols: &mut Vec<Column>, study: &Study, rows: &[CaseRow]) {
    for (p, name) in study.params.iter().enumerate() {
        cols.push(column_f64(
            name,
            per_row(rows, |r| Some(study.param_values[r.case.vehicle][p])),
        ));
    }
    drawn_columns(cols, study, rows);
}

/// In a drawn study, the run of the design (`draw`) and each drawn value that no other column
/// holds (a parameter by its path, `payload_fraction`, `road_gd_n0_m3`; the drawn speed,
/// payload and vehicle are in their own columns).
fn drawn_columns(cols: &mut Vec<Column>, study: &Study, rows: &[CaseRow]) {
    use crate::study::drawn::Target;
    let Some(d) = &study.drawn else {
        return;
    };
    cols.push(column_f64(
        "draw",
        per_row(rows, |r| r.case.draw.map(|j| j as f64)),
    ));
    // Each row's values once, not once per column.
    let values: Vec<Option<Vec<f64>>> = rows
        .iter()
        .map(|r| r.case.draw.map(|j| d.values(j)))
        .collect();
    for (k, inp) in d.inputs.iter().enumerate() {
        if matches!(
            inp.target,
            Target::Speed | Target::PayloadKg | Target::Vehicle
        ) {
            continue;
        }
        let column = values.iter().map(|v| v.as_ref().map(|v| v[k])).collect();
        cols.push(column_f64(&inp.target.column(), column));
    }
}

/// How each case was set up beyond the fixed columns: `bump_ramp_m` (trapezoids only),
/// `bump_name`, `contact`, `model`.
fn label_columns(cols: &mut Vec<Column>, study: &Study, rows: &[CaseRow]) {
    let bump = |r: &CaseRow| &study.bumps[r.case.bump];
    cols.extend([
        column_f64(
            "bump_ramp_m",
            per_row(rows, |r| match bump(r).profile {
                crate::road::Profile::Trapezoid { ramp, .. } => Some(ramp),
                _ => None,
            }),
        ),
        Column::new(
            "bump_name".into(),
            rows.iter()
                .map(|r| bump(r).name.clone())
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "contact".into(),
            rows.iter()
                .map(|r| study.contact(&r.case).name())
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "model".into(),
            rows.iter()
                .map(|r| study.models[r.case.model].name.clone())
                .collect::<Vec<_>>(),
        ),
    ]);
}

/// How each case ended: `outcome`, `reason`, `unsettled` (the signals that never settle) and
/// `min_tyre_force_axle{i}_n` (below zero where a tyre would pull).
fn outcome_columns(cols: &mut Vec<Column>, rows: &[CaseRow], n_axles: usize) {
    cols.extend([
        Column::new(
            "outcome".into(),
            rows.iter().map(|r| r.outcome.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "reason".into(),
            rows.iter().map(|r| r.reason.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "unsettled".into(),
            rows.iter().map(unsettled).collect::<Vec<_>>(),
        ),
    ]);
    for i in 0..n_axles {
        let name = format!("min_tyre_force_axle{}_n", i + 1);
        let f = move |r: &CaseRow| res(r).and_then(|c| c.min_tyre_force.get(i).copied());
        cols.push(column_f64(&name, per_row(rows, f)));
    }
}

/// Rows of a summary's Parquet row group (the last fewer): no more are held as a table at a
/// time, so that writing a large run's tables costs memory for one row group, not for every
/// case. A run of fewer cases is one row group, as [`to_parquet`] writes it.
pub const ROW_GROUP: usize = 16_384;

/// Writes a table of `rows` rows, `frame(range)` giving the rows of each range of at most
/// `group` rows in turn, as Parquet to `parquet` (one row group per range) and as CSV to `csv`,
/// either or both, each file synced to disk. The files are those [`to_parquet`] and [`to_csv`]
/// give of the whole table when it fits one range, and the CSV is always the same bytes. Every
/// range's columns must have the first range's types.
pub fn write_tables<E: From<PolarsError>>(
    parquet: Option<&Path>,
    csv: Option<&Path>,
    rows: usize,
    group: usize,
    frame: &mut dyn FnMut(std::ops::Range<usize>) -> Result<DataFrame, E>,
) -> Result<(), E> {
    let mut tables = Tables::create(parquet, csv, group)?;
    let mut start = 0;
    while start < rows {
        let end = (start + group).min(rows);
        tables.write(&frame(start..end)?)?;
        start = end;
    }
    if rows == 0 {
        tables.write(&frame(0..0)?)?;
    }
    Ok(tables.finish()?)
}

/// A file being written through a buffer that the table writers and [`Tables::finish`] share,
/// so that the end can flush it and sync it to disk, errors and all.
#[derive(Clone)]
struct Shared(std::sync::Arc<std::sync::Mutex<std::io::BufWriter<std::fs::File>>>);

impl Shared {
    fn create(path: &Path) -> std::io::Result<Self> {
        let f = std::fs::File::create(path)?;
        Ok(Self(std::sync::Arc::new(std::sync::Mutex::new(
            std::io::BufWriter::new(f),
        ))))
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, std::io::BufWriter<std::fs::File>> {
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    fn sync(&self) -> std::io::Result<()> {
        use std::io::Write;
        let mut w = self.lock();
        w.flush()?;
        w.get_ref().sync_all()
    }
}

impl std::io::Write for Shared {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.lock().write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.lock().flush()
    }
}

type ParquetBatches = polars::io::parquet::write::BatchedWriter<Shared>;
type CsvBatches = polars::io::csv::write::BatchedWriter<Shared>;

/// A summary table written as its rows come: to Parquet, CSV or both. Each frame
/// [`Tables::write`] is given is appended to the CSV at once, and to the Parquet file a row
/// group at a time: frames are held until they make `group` rows. Every frame's columns must
/// have the first's types. [`Tables::finish`] ends the files and syncs them to disk.
pub struct Tables {
    files: [Option<Shared>; 2],
    writers: Option<(Option<ParquetBatches>, Option<CsvBatches>, Schema)>,
    group: usize,
    pending: Option<DataFrame>,
}

impl Tables {
    /// Creates `parquet` and `csv`, either or both; the Parquet file's row groups hold `group`
    /// rows (the last fewer) when the frames written come in sizes that add up to it.
    pub fn create(parquet: Option<&Path>, csv: Option<&Path>, group: usize) -> PolarsResult<Self> {
        let open = |p: Option<&Path>| -> PolarsResult<Option<Shared>> {
            Ok(p.map(Shared::create).transpose()?)
        };
        Ok(Self {
            files: [open(parquet)?, open(csv)?],
            writers: None,
            group,
            pending: None,
        })
    }

    /// Appends `df`'s rows.
    pub fn write(&mut self, df: &DataFrame) -> PolarsResult<()> {
        if self.writers.is_none() {
            let schema = df.schema().as_ref().clone();
            let [p, c] = self.files.clone();
            // Both encode on the calling thread. Handed to polars' own pool, the writing would
            // wait on it inside ours, and a thread of ours that waits takes up the charts' jobs
            // meanwhile: the tables, written beside the charts, would end only after them.
            let pw = p
                .map(|w| ParquetWriter::new(w).set_parallel(false).batched(&schema))
                .transpose()?;
            let cw = c.map(|w| CsvWriter::new(w).n_threads(1).batched(&schema));
            self.writers = Some((pw, cw.transpose()?, schema));
        }
        let (pw, cw, schema) = self.writers.as_mut().expect("made above");
        if df.schema().as_ref() != schema {
            polars_bail!(SchemaMismatch: "a later part of the table has other column types");
        }
        if let Some(w) = cw {
            w.write_batch(df)?;
        }
        if pw.is_some() {
            match &mut self.pending {
                None => self.pending = Some(df.clone()),
                Some(p) => {
                    p.vstack_mut(df)?;
                }
            }
            if self
                .pending
                .as_ref()
                .is_some_and(|p| p.height() >= self.group)
            {
                self.write_group()?;
            }
        }
        Ok(())
    }

    /// The held frames as one Parquet row group.
    fn write_group(&mut self) -> PolarsResult<()> {
        let (Some(mut df), Some((Some(w), _, _))) = (self.pending.take(), self.writers.as_mut())
        else {
            return Ok(());
        };
        df.rechunk_mut();
        w.write_batch(&df)
    }

    /// Ends the files and syncs them to disk; a table that was given no frame has nothing to
    /// end and is an error.
    pub fn finish(mut self) -> PolarsResult<()> {
        if self.writers.is_none() {
            polars_bail!(NoData: "a table with no columns");
        }
        self.write_group()?;
        let (pw, cw, _) = self.writers.as_mut().expect("checked above");
        if let Some(w) = pw {
            w.finish()?;
        }
        if let Some(w) = cw {
            w.finish()?;
        }
        self.writers = None;
        for f in self.files.iter().flatten() {
            f.sync()?;
        }
        Ok(())
    }
}

/// A table as CSV bytes.
pub fn to_csv(df: &mut DataFrame) -> PolarsResult<Vec<u8>> {
    let mut buf = Vec::new();
    CsvWriter::new(&mut buf).finish(df)?;
    Ok(buf)
}

/// A table as Parquet bytes.
pub fn to_parquet(df: &mut DataFrame) -> PolarsResult<Vec<u8>> {
    let mut buf = Vec::new();
    ParquetWriter::new(&mut buf).finish(df)?;
    Ok(buf)
}

/// Reads a Parquet file.
pub fn read_parquet(path: &Path) -> PolarsResult<DataFrame> {
    let f = std::fs::File::open(path)?;
    ParquetReader::new(f).finish()
}

/// Time series of the cases that kept them, in long format: `case`, `t_s`, `signal`, `value`.
/// Signals are `road_axle{i}` (the road input, m) and every output signal of the case's plant by
/// its name (`body`, `pitch`, `axle{i}`, `tyre_force_axle{i}`, `deflection{s}`, and on a comfort
/// plant `seat` and `seat_weighted`), in SI units.
pub fn series_frame<'r>(rows: impl IntoIterator<Item = &'r CaseRow>) -> PolarsResult<DataFrame> {
    let mut case = Vec::new();
    let mut t = Vec::new();
    // Each row's signal as an index into `names`, so that a million rows are not a million
    // strings.
    let mut names: Vec<String> = Vec::new();
    let mut signal: Vec<usize> = Vec::new();
    let mut value = Vec::new();
    for r in rows {
        let Some((c, series)) = r
            .result
            .as_ref()
            .and_then(|c| c.series.as_ref().map(|s| (c, s)))
        else {
            continue;
        };
        let road = series
            .road
            .iter()
            .enumerate()
            .map(|(i, y)| (format!("road_axle{}", i + 1), y));
        let outputs = c
            .signals
            .iter()
            .map(|s| s.signal.name())
            .zip(series.outputs.iter());
        for (name, y) in road.chain(outputs) {
            let i = names.iter().position(|n| *n == name).unwrap_or_else(|| {
                names.push(name);
                names.len() - 1
            });
            for (k, v) in y.iter().enumerate() {
                case.push(r.case.index as u64);
                t.push(series.time[k]);
                signal.push(i);
                value.push(*v);
            }
        }
    }
    let signal: Vec<&str> = signal.iter().map(|&i| names[i].as_str()).collect();
    DataFrame::new_infer_height(vec![
        Column::new("case".into(), case),
        Column::new("t_s".into(), t),
        Column::new("signal".into(), signal),
        Column::new("value".into(), value),
    ])
}
