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
use crate::pipeline::Run;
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
    let path = part_path(dir, shard);
    let mut files = vec![path.clone()];
    if run.study.drawn.is_some() {
        // The study file, for the merge to analyse a drawn study's parts with.
        let file = std::path::absolute(&run.study.file).unwrap_or_else(|_| run.study.file.clone());
        let record = study_record(dir);
        output::write_atomic(&record, file.to_string_lossy().as_bytes())?;
        files.push(record);
    }
    output::write_atomic_with(&path, |tmp| {
        summary::write_tables(
            Some(tmp),
            None,
            run.rows.len(),
            summary::ROW_GROUP,
            &mut |r| part_frame(run.study, &run.rows[r]),
        )
        .map_err(table_error("the part file"))
    })?;
    Ok(Written { files, path })
}

fn write_folder(dir: &Path, run: &Run<'_>, par: Par) -> Result<Written, ReportError> {
    let study = run.study;
    let mut files = vec![(
        "study.toml".to_string(),
        study::copy::resolved_toml(study).into_bytes(),
    )];
    if !study.series_cases.is_empty() {
        let mut series =
            summary::series_frame(&run.rows).map_err(table_error("the time series"))?;
        files.push((
            "series.parquet".to_string(),
            summary::to_parquet(&mut series).map_err(table_error("series.parquet"))?,
        ));
    }
    let written = output::write_folder(dir, &files, |staging| -> Result<(), ReportError> {
        write_summary(staging, run)?;
        let figures = par
            .install(|parallel| figures::draw_all_on(staging, study, &run.rows, parallel))
            .unwrap_or_else(|_| figures::draw_all(staging, study, &run.rows))?;
        let sections = decision_sections(staging, run)?;
        let command = format!("cargo run --release -- study {}", study.file.display());
        let md = markdown::report(study, &run.rows, &figures, &command, &sections);
        std::fs::write(staging.join("report.md"), md)
            .map_err(WriteError::at(&dir.join("report.md")))?;
        Ok(())
    })?;
    Ok(Written {
        path: dir.to_owned(),
        files: written.into_iter().map(|f| dir.join(f)).collect(),
    })
}

/// `summary.parquet` and `summary.csv` of `run` into `staging`, a row group at a time.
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
