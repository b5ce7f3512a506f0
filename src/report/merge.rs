//! A sharded study's part files and their merge: shard `K/N` writes its rows as
//! `parts/part-K-of-N.parquet` ([`PartFile`], [`part_path`]), and [`merge`] joins a complete set
//! of parts into the results folder's `summary.parquet` and `summary.csv`, in case order.
//!
//! The merge checks what the shards cannot check alone: that the parts are one set of `N` with
//! none missing, that they have the same columns, and that their case numbers are `0..cases`
//! exactly once. It writes each summary file whole (`output::write_atomic`), so a failed merge
//! leaves the previous files.
//!
//! References: docs/physics.md section 8 (the summary's columns).

use std::path::{Path, PathBuf};

use polars::error::PolarsError;
use polars::prelude::DataFrame;

use super::output::{self, WriteError};
use super::summary;
use crate::run::Shard;

/// The folder of the results folder `dir` that holds the shards' part files.
pub fn parts_dir(dir: &Path) -> PathBuf {
    dir.join("parts")
}

/// Where shard `K/N` of the results folder `dir` writes its rows:
/// `dir/parts/part-K-of-N.parquet`.
pub fn part_path(dir: &Path, shard: Shard) -> PathBuf {
    parts_dir(dir).join(PartFile::name(shard))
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
    /// `N` that have no file (empty when every one has, and parts of another `N` are there too).
    #[error(
        "{}: the parts do not make one set of {count} (missing shards: {}; or parts of different N)",
        dir.display(),
        list_or_none(missing)
    )]
    NotOneSet {
        dir: PathBuf,
        count: usize,
        missing: Vec<usize>,
    },
    /// The parts hold a case twice or leave one out: parts of different studies.
    #[error(
        "{}: the parts' case numbers are not 0..{cases} exactly once",
        dir.display()
    )]
    CaseNumbers { dir: PathBuf, cases: usize },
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
    /// The joined table could not be sorted by its `case` column.
    #[error("sorting by case")]
    Sort(#[source] PolarsError),
    /// The joined table has no `case` column of whole numbers.
    #[error(transparent)]
    CaseColumn(PolarsError),
    /// The merged summary could not be encoded.
    #[error(transparent)]
    Encode(PolarsError),
    #[error(transparent)]
    Write(#[from] WriteError),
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
        )
    }
}

/// What [`merge`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Merged {
    /// How many parts were joined (`N`).
    pub parts: usize,
    /// How many cases the merged summary has.
    pub cases: usize,
    /// The merged `summary.parquet` (`summary.csv` is beside it).
    pub path: PathBuf,
}

/// Joins the parts in `dir/parts/` into `dir/summary.parquet` and `dir/summary.csv`, in case
/// order, once they prove to be one complete set.
pub fn merge(dir: &Path) -> Result<Merged, MergeError> {
    let parts_dir = parts_dir(dir);
    let parts = one_set(&parts_dir, list_parts(&parts_dir)?)?;
    let mut df = join(&parts)?
        .sort(["case"], Default::default())
        .map_err(MergeError::Sort)?;
    let cases = df.height();
    check_case_numbers(&df, &parts_dir)?;
    let csv = summary::to_csv(&mut df).map_err(MergeError::Encode)?;
    let parquet = summary::to_parquet(&mut df).map_err(MergeError::Encode)?;
    let path = dir.join("summary.parquet");
    output::write_atomic(&path, &parquet)?;
    output::write_atomic(&dir.join("summary.csv"), &csv)?;
    Ok(Merged {
        parts: parts.len(),
        cases,
        path,
    })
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
        return Err(MergeError::NotOneSet {
            dir: parts_dir.to_owned(),
            count,
            missing: (0..count).filter(|k| !have.contains(k)).collect(),
        });
    }
    Ok(parts.into_iter().map(|(_, path)| path).collect())
}

/// The parts' rows one after the other, in the order given; `paths` is not empty.
fn join(paths: &[PathBuf]) -> Result<DataFrame, MergeError> {
    let read = |path: &PathBuf| {
        summary::read_parquet(path).map_err(|source| MergeError::Read {
            path: path.clone(),
            source,
        })
    };
    let mut merged = read(&paths[0])?;
    for path in &paths[1..] {
        merged
            .vstack_mut(&read(path)?)
            .map_err(|source| MergeError::Columns {
                path: path.clone(),
                source,
            })?;
    }
    Ok(merged)
}

/// Checks that the sorted table's case numbers are `0..rows`, each once.
fn check_case_numbers(df: &DataFrame, parts_dir: &Path) -> Result<(), MergeError> {
    let cases = df
        .column("case")
        .and_then(|c| c.u64())
        .map_err(MergeError::CaseColumn)?;
    if cases.iter().enumerate().any(|(i, c)| c != Some(i as u64)) {
        return Err(MergeError::CaseNumbers {
            dir: parts_dir.to_owned(),
            cases: df.height(),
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
