//! A run's results folder, written as one: `summary.parquet` and `summary.csv` (docs/physics.md
//! section 8), `study.toml` (the resolved study), `series.parquet` (when the study keeps time
//! series), the charts in `plots/`, `report.md`, and the optimisation's and the screening's
//! files and sections. The folder is staged and swapped in whole (`output::write_folder`), so
//! an interrupted or failed write leaves the previous complete folder or none. A shard writes
//! only its rows, `parts/part-K-of-N.parquet` ([`super::merge::PartFile`]), for `speedbump merge`
//! to join.
//!
//! References: docs/physics.md section 8 (the summary's columns).

use std::path::{Path, PathBuf};

use super::merge::{part_frame, part_path, study_record};
use super::output::{self, WriteError};
use super::{ReportError, drawn, figures, markdown, optimization, summary, table_error, traffic};
use crate::pipeline::{self, Run};
use crate::run::CaseRow;
use crate::run::{Par, Shard};
use crate::study;

/// What [`write_results`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Written {
    /// The results folder, or a shard's part file.
    pub path: PathBuf,
    /// Every file written, sorted.
    pub files: Vec<PathBuf>,
}

/// Where the results of a study or a calibration named `name` go unless told otherwise:
/// `results/<name>`, beside the `studies/` folder the shipped files are in.
///
/// ```
/// assert_eq!(speedbump::report::default_dir("paper"), std::path::Path::new("results/paper"));
/// ```
pub fn default_dir(name: &str) -> PathBuf {
    Path::new("results").join(name)
}

/// Writes `run` into the results folder `dir`: the whole folder, replaced as one, or for a
/// shard its part file in `dir/parts/`.
pub fn write_results(dir: &Path, run: &Run<'_>) -> Result<Written, ReportError> {
    write_results_on(dir, run, Par::Seq)
}

/// [`write_results`], the charts drawn as `par` says (the files are the same for every `par`;
/// where its pool of threads cannot be started they are drawn on this thread).
pub fn write_results_on(dir: &Path, run: &Run<'_>, par: Par) -> Result<Written, ReportError> {
    match run.shard {
        Some(shard) => write_part(dir, run, shard),
        None => write_folder(dir, run, par),
    }
}

fn write_part(dir: &Path, run: &Run<'_>, shard: Shard) -> Result<Written, ReportError> {
    part_file(dir, run.study, shard, |tmp| {
        summary::write_tables(
            Some(tmp),
            None,
            run.rows.len(),
            summary::ROW_GROUP,
            &mut |r| part_frame(run.study, &run.rows[r]),
        )
        .map_err(table_error("the part file"))
    })
}

fn write_folder(dir: &Path, run: &Run<'_>, par: Par) -> Result<Written, ReportError> {
    results_folder(dir, run.study, |staging| {
        write_rest(staging, dir, run, par, || write_summary(staging, run))
    })
}

/// Shard `shard`'s part file of `study` in `dir`, which `fill` writes at the temporary path it
/// is given (moved into place once written), the study as that shard resolved it (which the
/// merge holds the other shards to), and the record of a drawn study's file.
fn part_file(
    dir: &Path,
    study: &study::Study,
    shard: Shard,
    fill: impl FnOnce(&Path) -> Result<(), ReportError>,
) -> Result<Written, ReportError> {
    let path = part_path(dir, shard);
    output::write_atomic_with(&path, fill)?;
    let ran = super::merge::part_study_path(dir, shard);
    output::write_atomic(&ran, study::copy::resolved_toml(study).as_bytes())?;
    let mut files = vec![path.clone(), ran];
    if let Some(record) = record_study(dir, study)? {
        files.push(record);
    }
    Ok(Written { files, path })
}

/// The results folder `dir` of `study`, replaced as one: its `study.toml` and what `fill`
/// writes into the staging folder it is given.
fn results_folder(
    dir: &Path,
    study: &study::Study,
    fill: impl FnOnce(&Path) -> Result<(), ReportError>,
) -> Result<Written, ReportError> {
    let files = [(
        "study.toml".to_string(),
        study::copy::resolved_toml(study).into_bytes(),
    )];
    let written = output::write_folder(dir, &files, fill)?;
    Ok(Written {
        path: dir.to_owned(),
        files: written.into_iter().map(|f| dir.join(f)).collect(),
    })
}

/// Runs `shard` of `study` (the whole study for `None`) and writes its results into `dir` as
/// the cases come: the summary's rows (or a shard's part file) a block of
/// [`crate::run::BLOCK`] cases at a time (`pipeline::run_streamed`), then from the run's digest
/// the time series, the charts, the decisions and the report. What is written is what
/// [`write_results_on`] writes of the same run, but the run never holds more than a block of
/// rows. The folder (or the part file) is swapped in once everything is written: a run that
/// fails or is stopped (`stop`, `RunError::Stopped`), up to the swap, leaves the previous one.
/// Returns the run,
/// whose `rows` are empty, and what was written.
pub fn run_into<'s>(
    dir: &Path,
    study: &'s study::Study,
    shard: Option<Shard>,
    par: Par,
    done: &(dyn Fn() + Sync),
    stop: &std::sync::atomic::AtomicBool,
) -> Result<(Run<'s>, Written), ReportError> {
    let what = if shard.is_some() {
        "the part file"
    } else {
        "the summary tables"
    };
    let append = |tables: &mut summary::Tables, rows: &[CaseRow]| -> Result<(), ReportError> {
        let df = match shard {
            Some(_) => part_frame(study, rows),
            None => summary::summary_frame(study, rows),
        }
        .map_err(table_error(what))?;
        tables.write(&df).map_err(table_error(what))
    };
    // The tables end with the rows held back, if any.
    let end = |mut tables: summary::Tables, held: Option<Vec<CaseRow>>| {
        if let Some(rows) = held {
            append(&mut tables, &rows)?;
        }
        tables.finish().map_err(table_error(what))
    };
    // A run of one block holds its rows back, so that `end` writes them beside the charts, on
    // the pool's other thread, rather than before them; a longer run writes each block as it
    // comes, holding no more than one. A run of no cases ends its tables with an empty frame,
    // which gives them their columns.
    let hold = study.n_cases() <= crate::run::BLOCK;
    let stream = |parquet: &Path, csv: Option<&Path>| {
        let mut tables = summary::Tables::create(Some(parquet), csv, summary::ROW_GROUP)
            .map_err(table_error(what))?;
        let mut held = None;
        let run = pipeline::run_streamed(study, shard, par, done, stop, &mut |rows| {
            if hold && held.is_none() {
                held = Some(rows);
                Ok(())
            } else {
                append(&mut tables, &rows)
            }
        })?;
        if run.digest.is_empty() && held.is_none() {
            held = Some(Vec::new());
        }
        Ok::<_, ReportError>((run, tables, held))
    };
    let mut run = None;
    let written = match shard {
        Some(shard) => part_file(dir, study, shard, |tmp| {
            let (r, tables, held) = stream(tmp, None)?;
            end(tables, held)?;
            heeded(stop)?;
            run = Some(r);
            Ok(())
        })?,
        None => results_folder(dir, study, |staging| {
            let (r, tables, held) = stream(
                &staging.join("summary.parquet"),
                Some(&staging.join("summary.csv")),
            )?;
            write_rest(staging, dir, &r, par, || end(tables, held))?;
            heeded(stop)?;
            run = Some(r);
            Ok(())
        })?,
    };
    Ok((run.expect("written"), written))
}

/// A stop that comes after the last case, while the results are written, still leaves the
/// previous ones: it is heeded up to the swap, with this check.
fn heeded(stop: &std::sync::atomic::AtomicBool) -> Result<(), ReportError> {
    if stop.load(std::sync::atomic::Ordering::SeqCst) {
        Err(crate::run::RunError::Stopped.into())
    } else {
        Ok(())
    }
}

/// Everything of a results folder but its summary tables and study copy, from the run's
/// digest: `series.parquet`, the charts, the decisions' files and `report.md`.
///
/// `tables` (the summary's writing, or what is left of it) runs beside the charts, on the
/// pool's threads when there are several.
fn write_rest(
    staging: &Path,
    dir: &Path,
    run: &Run<'_>,
    par: Par,
    tables: impl FnOnce() -> Result<(), ReportError> + Send,
) -> Result<(), ReportError> {
    let study = run.study;
    if !study.series_cases.is_empty() {
        let mut series = summary::series_frame(
            run.digest
                .kept()
                .filter(|r| r.result.as_ref().is_some_and(|c| c.series.is_some())),
        )
        .map_err(table_error("the time series"))?;
        let bytes = summary::to_parquet(&mut series).map_err(table_error("series.parquet"))?;
        std::fs::write(staging.join("series.parquet"), bytes)
            .map_err(WriteError::at(&dir.join("series.parquet")))?;
    }
    let draw = |parallel| figures::draw_all_on(staging, study, &run.digest, parallel);
    let mut tables = Some(tables);
    let (written, figures) = par
        .install(|parallel| {
            let tables = tables.take().expect("not yet run");
            if parallel {
                rayon::join(tables, || draw(true))
            } else {
                (tables(), draw(false))
            }
        })
        .unwrap_or_else(|_| {
            let tables = tables.take().expect("not run: the pool was not built");
            (tables(), draw(false))
        });
    written?;
    let figures = figures?;
    let sections = decision_sections(staging, run)?;
    let command = format!("cargo run --release -- study {}", study.file.display());
    let md = markdown::report(study, &run.digest, &figures, &command, &sections);
    std::fs::write(staging.join("report.md"), md)
        .map_err(WriteError::at(&dir.join("report.md")))?;
    Ok(())
}

/// `summary.parquet` and `summary.csv` of `run`'s rows into `staging`, a row group at a time.
fn write_summary(staging: &Path, run: &Run<'_>) -> Result<(), ReportError> {
    summary::write_tables(
        Some(&staging.join("summary.parquet")),
        Some(&staging.join("summary.csv")),
        run.rows.len(),
        summary::ROW_GROUP,
        &mut |r| summary::summary_frame(run.study, &run.rows[r]),
    )
    .map_err(table_error("the summary tables"))
}

/// A drawn study's shard records the study file it ran, for the merge to analyse its parts
/// with: `parts/study-file.txt`, returned; nothing for a listed study.
fn record_study(dir: &Path, study: &study::Study) -> Result<Option<PathBuf>, ReportError> {
    if study.drawn.is_none() {
        return Ok(None);
    }
    let file = std::path::absolute(&study.file).unwrap_or_else(|_| study.file.clone());
    let record = study_record(dir);
    output::write_atomic(&record, file.to_string_lossy().as_bytes())?;
    Ok(Some(record))
}

/// The optimisation's and the screening's files, written into `staging`, and their report
/// sections.
fn decision_sections(staging: &Path, run: &Run<'_>) -> Result<Vec<String>, ReportError> {
    let study = run.study;
    let mut sections = Vec::new();
    if let (Some(spec), Some(r)) = (&study.optimize, &run.design) {
        sections.push(optimization::design_outputs(staging, study, spec, r)?);
    }
    if let (Some(spec), Some(r)) = (&study.sensitivity, &run.sensitivity) {
        sections.push(optimization::sensitivity_outputs(
            staging, study, spec.step, spec.case, r,
        )?);
    }
    if let Some(groups) = &run.drawn {
        for (name, df) in drawn::drawn_tables(groups)? {
            optimization::write_csv(&staging.join(format!("{name}.csv")), df)?;
        }
        drawn::drawn_charts(staging, study, groups)?;
        sections.push(drawn::drawn_section(study, groups));
    }
    if let Some(needs) = &run.traffic {
        optimization::write_csv(
            &staging.join("traffic.csv"),
            traffic::traffic_table(study, needs)?,
        )?;
        sections.push(traffic::traffic_section(study, needs));
    }
    Ok(sections)
}
