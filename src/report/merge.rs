//! A sharded study's part files and their merge: shard `K/N` writes its rows as
//! `parts/part-K-of-N.parquet` ([`PartFile`], [`part_path`]), and [`merge`] joins a complete set
//! of parts into the results folder's `summary.parquet` and `summary.csv`, in case order.
//!
//! The merge checks what the shards cannot check alone: that the parts are one set of `N` with
//! none missing, that they have the same columns, and that their case numbers are `0..cases`
//! exactly once. It writes every file under a temporary name and puts them in place together
//! (`output::Staged`), so a failed or stopped merge leaves the previous files.
//!
//! A drawn study's answer (docs/physics.md section 14: the quantiles, `d_p` and the Sobol
//! indices) needs every case at once, so no shard can give it. Its part files carry, beside
//! the summary's columns, each case's pointwise class verdicts (`within_{class}`, written as
//! hexadecimal words: [`part_frame`]); the merge reads the figures and verdicts back
//! (`drawn_cases`), runs the same analysis as a whole run and writes the same
//! `quantiles.csv`, `design.csv` and `sobol.csv`. Each shard also records the study file it
//! ran (`parts/study-file.txt`), which the merge loads unless it is given one.
//!
//! References: docs/physics.md sections 8 (the summary's columns) and 14.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use polars::error::PolarsError;
use polars::prelude::{Column, DataFrame, IdxCa, IdxSize, ParquetReader, SerReader};

use super::output::{self, WriteError};
use super::{ReportError, drawn, summary, table_error};
use crate::optimize::drawn::{
    DrawnCase, DrawnCases, GroupResult, Read, analyse_cases, figure_columns, largest_abs,
};
use crate::run::{CaseRow, Shard};
use crate::sim::weigh::OIML_CLASSES;
use crate::study::{Case, Study};

/// The folder of the results folder `dir` that holds the shards' part files.
pub fn parts_dir(dir: &Path) -> PathBuf {
    dir.join("parts")
}

/// Where a shard records the study file it ran: `dir/parts/study-file.txt`.
pub fn study_record(dir: &Path) -> PathBuf {
    parts_dir(dir).join("study-file.txt")
}

/// Where shard `K/N` of the results folder `dir` writes its rows:
/// `dir/parts/part-K-of-N.parquet`.
pub fn part_path(dir: &Path, shard: Shard) -> PathBuf {
    parts_dir(dir).join(PartFile::name(shard))
}

/// Where shard `shard` writes the study as it resolved it, `dir/parts/study-K-of-N.toml`.
pub fn part_study_path(dir: &Path, shard: Shard) -> PathBuf {
    parts_dir(dir).join(format!("study-{}-of-{}.toml", shard.index(), shard.count()))
}

/// A resolved study's text without what names where it was run from (the `source` path and
/// the comment that repeats it): the same study run from another folder reads the same.
fn run_content(resolved: &str) -> String {
    resolved
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("source = "))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every part ran the same study (each shard's `study-K-of-N.toml`, written beside its part;
/// parts written without one are not compared), and the study given, if any, is that one.
fn one_study(parts_dir: &Path, n: usize, study: Option<&Study>) -> Result<(), MergeError> {
    let ran: Vec<(usize, String)> = (0..n)
        .filter_map(|k| {
            let path = parts_dir.join(format!("study-{k}-of-{n}.toml"));
            std::fs::read_to_string(path)
                .ok()
                .map(|t| (k, run_content(&t)))
        })
        .collect();
    let Some((first, text)) = ran.first() else {
        return Ok(());
    };
    if let Some((k, _)) = ran.iter().find(|(_, t)| t != text) {
        return Err(MergeError::MixedStudies {
            dir: parts_dir.to_owned(),
            first: *first,
            other: *k,
        });
    }
    match study {
        Some(s) if run_content(&crate::study::copy::resolved_toml(s)) != *text => {
            Err(MergeError::OtherStudy {
                dir: parts_dir.to_owned(),
                study: s.file.clone(),
                why: format!(
                    "it resolves to another study than the one in study-{first}-of-{n}.toml \
                     (compare the two)"
                ),
            })
        }
        _ => Ok(()),
    }
}

/// The name of a shard's part file, `part-K-of-N.parquet`, and the `K` and `N` read back from
/// one.
///
/// ```
/// use speedbump::report::merge::PartFile;
/// use speedbump::run::Shard;
/// let name = PartFile::name(Shard::new(2, 5).unwrap());
/// assert_eq!(name, "part-2-of-5.parquet");
/// assert_eq!(PartFile::parse(&name), Some(PartFile { index: 2, count: 5 }));
/// assert_eq!(PartFile::parse("summary.parquet"), None);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct PartFile {
    /// `K`, as the name gives it.
    pub index: usize,
    /// `N`, as the name gives it.
    pub count: usize,
}

impl PartFile {
    /// The file name shard `shard` writes its rows under.
    pub fn name(shard: Shard) -> String {
        format!("part-{}-of-{}.parquet", shard.index(), shard.count())
    }

    /// `K` and `N` of a part file's name; `None` for any other name. The numbers are kept as
    /// written, even `K >= N`, which no shard writes: [`merge`] names such a part as not
    /// belonging to the set rather than passing over it.
    pub fn parse(name: &str) -> Option<Self> {
        let kn = name.strip_prefix("part-")?.strip_suffix(".parquet")?;
        let (k, n) = kn.split_once("-of-")?;
        Some(Self {
            index: k.parse().ok()?,
            count: n.parse().ok()?,
        })
    }
}

/// Why the parts could not be merged. The first four are the user's (exit code 2): the shards
/// have not all run, or the folder holds parts of different runs.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// The parts folder cannot be listed, most often because no shard has run.
    #[error("cannot read {}: {io} (run the shards first)", dir.display())]
    NoPartsFolder { dir: PathBuf, io: std::io::Error },
    /// The parts folder holds no part file.
    #[error("no part-K-of-N.parquet files in {}", dir.display())]
    NoParts { dir: PathBuf },
    /// The parts are not shards `0..N` of one `N`: `missing` are the shards of the first part's
    /// `N` that have no file, `counts` every `N` the parts were run with.
    #[error(
        "{}: the parts do not make one set of {count} ({})",
        dir.display(),
        why_not_one_set(*count, missing, counts)
    )]
    NotOneSet {
        dir: PathBuf,
        count: usize,
        missing: Vec<usize>,
        counts: Vec<usize>,
    },
    /// The parts hold a case twice or leave one out: parts of different studies.
    #[error(
        "{}: the parts' case numbers are not 0..{cases} exactly once",
        dir.display()
    )]
    CaseNumbers { dir: PathBuf, cases: usize },
    /// The parts are of a drawn study and no study file was given or recorded to analyse them.
    #[error(
        "{}: the parts are of a drawn study; give its study file (`speedbump merge {} --study FILE`)",
        dir.display(),
        dir.parent().map_or_else(String::new, |d| d.display().to_string())
    )]
    NeedsStudy { dir: PathBuf },
    /// Two parts were run from different studies.
    #[error(
        "{}: parts {first} and {other} were run from different studies (see study-{first}-of-N.toml \
         and study-{other}-of-N.toml beside them): run every shard of one study into one folder",
        dir.display()
    )]
    MixedStudies {
        dir: PathBuf,
        first: usize,
        other: usize,
    },
    /// The study given is not the one the parts were run from.
    #[error("{}: the parts were not run from {}: {why}", dir.display(), study.display())]
    OtherStudy {
        dir: PathBuf,
        study: PathBuf,
        why: String,
    },
    /// An entry of the parts folder could not be read.
    #[error(transparent)]
    List(std::io::Error),
    /// A part file is not a readable Parquet table.
    #[error("reading {}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: PolarsError,
    },
    /// A part's columns differ from the first part's.
    #[error("{} has other columns than the first part", path.display())]
    Columns {
        path: PathBuf,
        #[source]
        source: PolarsError,
    },
    /// The parts' rows could not be put in case order.
    #[error("sorting by case")]
    Sort(#[source] PolarsError),
    /// The joined table has no `case` column of whole numbers.
    #[error(transparent)]
    CaseColumn(PolarsError),
    /// The merged summary could not be encoded.
    #[error(transparent)]
    Encode(#[from] PolarsError),
    /// The merged summary could not be written (a full disk, say): the system's error, or the
    /// table writer's.
    #[error("writing {} and summary.csv beside it", parquet.display())]
    WriteSummary {
        parquet: PathBuf,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The merge was stopped (Ctrl-C) before its files were put in place.
    #[error("stopped: {} is as it was", dir.display())]
    Stopped { dir: PathBuf },
    /// A drawn study's tables could not be made.
    #[error(transparent)]
    Tables(#[from] ReportError),
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// An error of the summary's writers (the only source of a polars error there), named by the
/// files it was writing: a polars I/O error as its system error, which polars would otherwise
/// print twice (as itself and as its source); any other (the Parquet writer's own, as a full
/// disk can give) as it is.
fn write_summary_error(parquet: &Path, e: MergeError) -> MergeError {
    let source: Box<dyn std::error::Error + Send + Sync> = match e {
        MergeError::Encode(PolarsError::IO { error, .. }) => {
            Box::new(std::io::Error::new(error.kind(), error.to_string()))
        }
        MergeError::Encode(other) => Box::new(other),
        e => return e,
    };
    MergeError::WriteSummary {
        parquet: parquet.to_owned(),
        source,
    }
}

impl MergeError {
    /// Whether the user's input caused the error (exit code 2): parts missing, or not of one
    /// run. A part that cannot be read or written is the machine's (exit code 3).
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            MergeError::NoPartsFolder { .. }
                | MergeError::NoParts { .. }
                | MergeError::NotOneSet { .. }
                | MergeError::CaseNumbers { .. }
                | MergeError::NeedsStudy { .. }
                | MergeError::OtherStudy { .. }
                | MergeError::MixedStudies { .. }
        )
    }
}

/// What [`merge`] wrote.
#[derive(Debug, Clone)]
pub struct Merged {
    /// How many parts were joined (`N`).
    pub parts: usize,
    /// How many cases the merged summary has.
    pub cases: usize,
    /// The merged `summary.parquet` (`summary.csv` is beside it).
    pub path: PathBuf,
    /// A drawn study's analysis, whose tables were written beside the summary.
    pub drawn: Option<Vec<GroupResult>>,
}

/// Joins the parts in `dir/parts/` into `dir/summary.parquet` and `dir/summary.csv`, in case
/// order, once they prove to be one complete set. The parts of a drawn study are analysed as
/// one run of `study` would analyse them, and its tables written beside the summary; `study`
/// must then be the study the parts were run from.
///
/// The parts are read and the summary written [`summary::ROW_GROUP`] cases at a time, so the
/// merge holds one row group of the summary, not the whole of it: shard `K` of `N` holds cases
/// `K, K + N, ...` in order, and each range of cases takes its consecutive rows from every part.
pub fn merge(dir: &Path, study: Option<&Study>) -> Result<Merged, MergeError> {
    merge_by(dir, study, summary::ROW_GROUP, &NEVER)
}

/// A stop that is never set.
static NEVER: AtomicBool = AtomicBool::new(false);

/// [`merge`], reading and writing `group` cases at a time (`summary.csv` is the same for every
/// `group`; `summary.parquet` has row groups of `group` cases), and ending with
/// [`MergeError::Stopped`] at the next group once `stop` is set. Every file is written under a
/// temporary name and put in place only when all are written ([`output::Staged`]), so a merge
/// that fails or is stopped leaves the folder's files as they were.
pub fn merge_by(
    dir: &Path,
    study: Option<&Study>,
    group: usize,
    stop: &AtomicBool,
) -> Result<Merged, MergeError> {
    let parts_dir = parts_dir(dir);
    let parts = one_set(&parts_dir, list_parts(&parts_dir)?)?;
    one_study(&parts_dir, parts.len(), study)?;
    let cases = count_cases(&parts, &parts_dir)?;
    let (drawn_study, mut drawn) = drawn_of(&parts[0], &parts_dir, study, cases)?;
    let other = |study: &Study, why: String| MergeError::OtherStudy {
        dir: parts_dir.clone(),
        study: study.file.clone(),
        why,
    };
    let verdicts = within_names();
    let heeded = || {
        if stop.load(Ordering::SeqCst) {
            Err(MergeError::Stopped {
                dir: dir.to_owned(),
            })
        } else {
            Ok(())
        }
    };
    let mut range = |r: std::ops::Range<usize>| -> Result<DataFrame, MergeError> {
        heeded()?;
        let df = read_range(&parts, r.clone())?;
        check_case_numbers(&df, r.start, &parts_dir)?;
        if let Some(study) = drawn_study {
            let study_cases: Vec<Case> = r.map(|i| study.case(i)).collect();
            let read = drawn_cases(study, &study_cases, &df).map_err(|w| other(study, w))?;
            read.into_iter().for_each(|c| drawn.push(c));
        }
        Ok(df.drop_many(verdicts.iter().filter(|n| df.column(n).is_ok()).cloned()))
    };
    let path = dir.join("summary.parquet");
    let csv = dir.join("summary.csv");
    let mut staged = output::Staged::default();
    let (tp, tc) = (staged.file_for(&path), staged.file_for(&csv));
    summary::write_tables(Some(&tp), Some(&tc), cases, group, &mut range)
        .map_err(|e| write_summary_error(&path, e))?;
    let drawn = drawn_study.and_then(|study| analyse_cases(study, &|i| study.case(i), &drawn));
    if let Some(groups) = &drawn {
        for (name, mut t) in drawn::drawn_tables(groups)? {
            let bytes = summary::to_csv(&mut t).map_err(table_error(format!("{name}.csv")))?;
            staged.write(&dir.join(format!("{name}.csv")), &bytes)?;
        }
    }
    heeded()?;
    let written = staged.commit()?;
    clear_others(dir, &written)?;
    Ok(Merged {
        parts: parts.len(),
        cases,
        path,
        drawn,
    })
}

/// The study a drawn study's parts are analysed as, when they are a drawn study's (`first` is
/// the first part), and room for its `cases` cases' figures.
fn drawn_of<'s>(
    first: &PathBuf,
    parts_dir: &Path,
    study: Option<&'s Study>,
    cases: usize,
) -> Result<(Option<&'s Study>, DrawnCases), MergeError> {
    match (is_drawn(first)?, study) {
        (false, _) => Ok((None, DrawnCases::default())),
        (true, None) => Err(MergeError::NeedsStudy {
            dir: parts_dir.to_owned(),
        }),
        (true, Some(study)) if study.n_cases() != cases => Err(MergeError::OtherStudy {
            dir: parts_dir.to_owned(),
            study: study.file.clone(),
            why: format!("it has {} cases, the parts {cases}", study.n_cases()),
        }),
        (true, Some(study)) => {
            let mut drawn = DrawnCases::new(study);
            drawn.reserve(cases);
            Ok((Some(study), drawn))
        }
    }
}

/// Removes what `dir` held beside `parts/` and the files the merge wrote (`written`): an
/// earlier run's report, charts, record or tables, which would contradict the merged summary
/// (a merge, like a run, makes its folder whole). Hidden entries (another process's temporary
/// files) are left.
fn clear_others(dir: &Path, written: &[PathBuf]) -> Result<(), WriteError> {
    let entries = std::fs::read_dir(dir).map_err(WriteError::at(dir))?;
    for entry in entries {
        let entry = entry.map_err(WriteError::at(dir))?;
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if name == "parts" || name.starts_with('.') || written.contains(&path) {
            continue;
        }
        let removed = if entry.file_type().is_ok_and(|t| t.is_dir()) {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        removed.map_err(WriteError::at(&path))?;
    }
    Ok(())
}

/// How many cases the parts (shards `0..N` in order) hold, once each holds its own: shard K
/// the cases `c` with `c % N == K`.
fn count_cases(parts: &[PathBuf], parts_dir: &Path) -> Result<usize, MergeError> {
    let heights = parts
        .iter()
        .map(part_height)
        .collect::<Result<Vec<_>, _>>()?;
    let cases: usize = heights.iter().sum();
    let n = parts.len();
    let in_shard = |k: usize| (cases + n - 1 - k) / n;
    if heights.iter().enumerate().any(|(k, h)| *h != in_shard(k)) {
        return Err(MergeError::CaseNumbers {
            dir: parts_dir.to_owned(),
            cases,
        });
    }
    Ok(cases)
}

/// `read` of the part file `path`, its errors named by the part.
fn with_part<T>(
    path: &PathBuf,
    read: impl FnOnce(ParquetReader<std::fs::File>) -> Result<T, PolarsError>,
) -> Result<T, MergeError> {
    std::fs::File::open(path)
        .map_err(PolarsError::from)
        .and_then(|f| read(ParquetReader::new(f)))
        .map_err(|source| MergeError::Read {
            path: path.clone(),
            source,
        })
}

/// The number of rows of a part file.
fn part_height(path: &PathBuf) -> Result<usize, MergeError> {
    with_part(path, |mut r| r.num_rows())
}

/// Whether a part file is of a drawn study (it has a `draw` column).
fn is_drawn(path: &PathBuf) -> Result<bool, MergeError> {
    with_part(path, |mut r| Ok(r.schema()?.contains("draw")))
}

/// Cases `range` of the parts (shards `0..N` in order), in case order: each part's rows of
/// the range, read alone, interleaved.
fn read_range(parts: &[PathBuf], range: std::ops::Range<usize>) -> Result<DataFrame, MergeError> {
    let n = parts.len();
    let below = |k: usize, c: usize| (c + n - 1 - k) / n;
    let mut stacked: Option<DataFrame> = None;
    let mut offsets = Vec::with_capacity(n);
    for (k, path) in parts.iter().enumerate() {
        let (first, end) = (below(k, range.start), below(k, range.end));
        let df = with_part(path, |r| r.with_slice(Some((first, end - first))).finish())?;
        offsets.push((first, stacked.as_ref().map_or(0, DataFrame::height)));
        match &mut stacked {
            None => stacked = Some(df),
            Some(all) => {
                all.vstack_mut(&df).map_err(|source| MergeError::Columns {
                    path: path.clone(),
                    source,
                })?;
            }
        }
    }
    let stacked = stacked.expect("one part at least");
    let order: Vec<IdxSize> = range
        .map(|c| {
            let (first, at) = offsets[c % n];
            (at + c / n - first) as IdxSize
        })
        .collect();
    stacked
        .take(&IdxCa::from_vec("order".into(), order))
        .map_err(MergeError::Sort)
}

/// The names of the part files' verdict columns, one per OIML class: `within_{class}`.
fn within_names() -> Vec<String> {
    OIML_CLASSES
        .iter()
        .map(|(name, _)| format!("within_{name}"))
        .collect()
}

/// A shard's part file: the summary's columns and, in a drawn study with a scale, each case's
/// pointwise class verdicts, `within_{class}`: its words of
/// [`crate::sim::weigh::WeighSummary::within`] as 16 hexadecimal digits each, empty where the
/// case has no weighing.
pub fn part_frame(study: &Study, rows: &[CaseRow]) -> Result<DataFrame, PolarsError> {
    let mut df = summary::summary_frame(study, rows)?;
    if study.drawn.is_some() && study.settings.scale.is_some() {
        for (k, name) in within_names().into_iter().enumerate() {
            let words: Vec<Option<String>> = rows
                .iter()
                .map(|r| {
                    let w = r.result.as_ref()?.weighing.as_ref()?;
                    Some(w.within.get(k).map_or_else(String::new, |ws| {
                        ws.iter().map(|w| format!("{w:016x}")).collect()
                    }))
                })
                .collect();
            df.with_column(Column::new(name.into(), words))?;
        }
    }
    Ok(df)
}

/// What the analysis of a drawn study reads of each case, from the merged parts (in case
/// order): the same as [`DrawnCase::of`] gives of the rows. Fails, saying why, where the parts
/// do not fit `study`: another number of cases, other draws or speeds, a missing column.
fn drawn_cases(study: &Study, cases: &[Case], df: &DataFrame) -> Result<Vec<DrawnCase>, String> {
    let f64s = |name: &str| -> Result<Vec<Option<f64>>, String> {
        let c = df
            .column(name)
            .map_err(|_| format!("the parts have no `{name}` column"))?;
        let c = c
            .f64()
            .map_err(|_| format!("`{name}` is not a number column"))?;
        Ok(c.iter().collect())
    };
    let draw = f64s("draw")?;
    let speed = f64s("speed_kmh")?;
    for (i, c) in cases.iter().enumerate() {
        if draw[i] != c.draw.map(|j| j as f64) || speed[i] != Some(c.speed_kmh) {
            return Err(format!("case {} has another draw or speed", c.index));
        }
    }
    let figures = figure_columns(study)
        .into_iter()
        .map(|read| match read {
            Read::Column { name, abs } => Ok(f64s(name)?
                .into_iter()
                .map(|x| if abs { x.map(f64::abs) } else { x })
                .collect::<Vec<_>>()),
            Read::LargestAbs(names) => {
                let cols = names
                    .iter()
                    .map(|n| f64s(n))
                    .collect::<Result<Vec<_>, String>>()?;
                Ok((0..cases.len())
                    .map(|i| largest_abs(cols.iter().map(|c| c[i])))
                    .collect())
            }
        })
        .collect::<Result<Vec<_>, String>>()?;
    let outcome = df
        .column("outcome")
        .and_then(|c| c.str().cloned())
        .map_err(|_| "the parts have no `outcome` column".to_string())?;
    let within = if study.settings.scale.is_some() {
        let names = within_names();
        let cols = names
            .iter()
            .map(|n| {
                df.column(n).and_then(|c| c.str().cloned()).map_err(|_| {
                    format!("the parts have no `{n}` column (shards of an older build?)")
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        Some(cols)
    } else {
        None
    };
    (0..cases.len())
        .map(|i| {
            let within = match &within {
                None => None,
                Some(cols) => cols
                    .iter()
                    .map(|c| c.get(i).map(hex_words))
                    .collect::<Option<Result<Vec<_>, String>>>()
                    .transpose()?,
            };
            Ok(DrawnCase {
                flagged: outcome.get(i) != Some("ok"),
                figures: figures.iter().map(|f| f[i]).collect(),
                within,
            })
        })
        .collect()
}

/// The words of a verdict column's entry, 16 hexadecimal digits each.
fn hex_words(text: &str) -> Result<Vec<u64>, String> {
    let bytes = text.as_bytes();
    if !bytes.len().is_multiple_of(16) {
        return Err(format!(
            "a verdict of {} digits, not whole words",
            bytes.len()
        ));
    }
    bytes
        .chunks(16)
        .map(|w| {
            std::str::from_utf8(w)
                .ok()
                .and_then(|w| u64::from_str_radix(w, 16).ok())
                .ok_or_else(|| "a verdict that is not hexadecimal".to_string())
        })
        .collect()
}

/// The part files in `parts_dir`, sorted by `K` then `N`; other files are left alone.
fn list_parts(parts_dir: &Path) -> Result<Vec<(PartFile, PathBuf)>, MergeError> {
    let entries = std::fs::read_dir(parts_dir).map_err(|io| MergeError::NoPartsFolder {
        dir: parts_dir.to_owned(),
        io,
    })?;
    let mut parts = Vec::new();
    for e in entries {
        let path = e.map_err(MergeError::List)?.path();
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if let Some(part) = PartFile::parse(&name) {
            parts.push((part, path));
        }
    }
    parts.sort();
    Ok(parts)
}

/// Why parts are not one set of `count`: its missing shards, and the other `N`s beside it.
fn why_not_one_set(count: usize, missing: &[usize], counts: &[usize]) -> String {
    let mut why = Vec::new();
    if !missing.is_empty() {
        why.push(format!("missing shards: {}", list_or_none(missing)));
    }
    if counts.len() > 1 {
        let ns: Vec<String> = counts.iter().map(usize::to_string).collect();
        why.push(format!(
            "the folder holds parts of runs split {} ways: remove the parts of all but one \
             run, or run each into a folder of its own",
            ns.join(" and ")
        ));
    }
    if why.is_empty() {
        why.push(format!("shards 0..{count} are not each there once"));
    }
    why.join("; ")
}

/// The part files' paths in shard order, when they are shards `0..N` of one `N`.
fn one_set(parts_dir: &Path, parts: Vec<(PartFile, PathBuf)>) -> Result<Vec<PathBuf>, MergeError> {
    let count = parts
        .first()
        .map(|(p, _)| p.count)
        .ok_or_else(|| MergeError::NoParts {
            dir: parts_dir.to_owned(),
        })?;
    let have: Vec<usize> = parts
        .iter()
        .filter(|(p, _)| p.count == count)
        .map(|(p, _)| p.index)
        .collect();
    if parts.iter().any(|(p, _)| p.count != count) || have != (0..count).collect::<Vec<_>>() {
        let mut counts: Vec<usize> = parts.iter().map(|(p, _)| p.count).collect();
        counts.sort_unstable();
        counts.dedup();
        return Err(MergeError::NotOneSet {
            dir: parts_dir.to_owned(),
            count,
            missing: (0..count).filter(|k| !have.contains(k)).collect(),
            counts,
        });
    }
    Ok(parts.into_iter().map(|(_, path)| path).collect())
}

/// Checks that the table's case numbers are `start, start + 1, ...`, one a row.
fn check_case_numbers(df: &DataFrame, start: usize, parts_dir: &Path) -> Result<(), MergeError> {
    let cases = df
        .column("case")
        .and_then(|c| c.u64())
        .map_err(MergeError::CaseColumn)?;
    if cases
        .iter()
        .enumerate()
        .any(|(i, c)| c != Some((start + i) as u64))
    {
        return Err(MergeError::CaseNumbers {
            dir: parts_dir.to_owned(),
            cases: start + df.height(),
        });
    }
    Ok(())
}

/// `1, 3`, or `none` for no shard.
fn list_or_none(shards: &[usize]) -> String {
    if shards.is_empty() {
        "none".into()
    } else {
        let words: Vec<String> = shards.iter().map(usize::to_string).collect();
        words.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A full disk under the merged summary's writers reads as the files it was writing, with
    /// the system's reason once (it came as polars' error, printed as itself and again as its
    /// source, with no path).
    #[test]
    fn a_write_error_of_the_summary_names_its_files_and_says_why_once() {
        let full = std::io::Error::from_raw_os_error(28);
        let why = full.to_string();
        let e = write_summary_error(
            Path::new("out/summary.parquet"),
            MergeError::Encode(PolarsError::from(full)),
        );
        let text = format!("{:#}", anyhow::Error::from(e));
        assert_eq!(
            text,
            format!("writing out/summary.parquet and summary.csv beside it: {why}")
        );
        // The Parquet writer's own error on a full disk names no file either.
        let thrift = PolarsError::ComputeError("parquet: Invalid thrift: transport error".into());
        let e = write_summary_error(Path::new("out/summary.parquet"), MergeError::Encode(thrift));
        let text = format!("{:#}", anyhow::Error::from(e));
        assert!(
            text.starts_with("writing out/summary.parquet and summary.csv beside it: ")
                && text.matches("thrift").count() == 1,
            "{text}"
        );
    }
}
