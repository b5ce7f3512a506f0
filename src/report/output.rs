//! Writing a results folder so that a reader, or an interrupted run, sees the previous complete
//! folder or the new one, never a part.
//!
//! The files are written into a hidden sibling folder, synced, and swapped in with two renames:
//! the old folder aside, the new one in place. A kill between the two leaves no folder (the
//! "none" of "previous complete results or none"), never a truncated file. Single files (shard
//! parts, a merged summary) go through a temporary name and one rename.

use std::io::Write;
use std::path::{Path, PathBuf};

/// A file or folder that could not be written, named as the user knows it (the final path, not
/// the staging one).
#[derive(Debug, thiserror::Error)]
#[error("writing {}", path.display())]
pub struct WriteError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

impl WriteError {
    /// `source` while writing `path`.
    pub fn at(path: &Path) -> impl FnOnce(std::io::Error) -> WriteError + '_ {
        move |source| WriteError {
            path: path.to_owned(),
            source,
        }
    }
}

/// A folder a run will not replace with its results: it holds other files, which the swap
/// would delete (a run replaces its results folder whole).
#[derive(Debug, thiserror::Error)]
#[error(
    "`{}` {reason}: a run replaces its results folder whole, deleting what it held, so it \
     writes only to a new or empty folder or to a results folder of its own (holding \
     `study.toml`, `calibration.toml` or a sharded run's `parts/`); give --out another folder",
    path.display()
)]
pub struct NotResults {
    pub path: PathBuf,
    pub reason: String,
}

/// Whether the results of a run may replace `dir`: it does not exist, or it is an empty folder,
/// or a results folder this program wrote (every one holds the copy of its input at its top,
/// `study.toml` or `calibration.toml`, or a sharded run's `parts/`). A file, or a folder of
/// other files (a study's own folder, say), is refused, and nothing is deleted.
pub fn check_replaceable(dir: &Path) -> Result<(), NotResults> {
    let refused = |reason: String| NotResults {
        path: dir.to_owned(),
        reason,
    };
    let Ok(meta) = std::fs::symlink_metadata(dir) else {
        return Ok(());
    };
    if !meta.is_dir() {
        return Err(refused("is a file, not a folder".into()));
    }
    if ["study.toml", "calibration.toml"]
        .iter()
        .any(|f| dir.join(f).is_file())
        || dir.join("parts").is_dir()
    {
        return Ok(());
    }
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map_err(|e| refused(format!("cannot be read ({e})")))?
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .collect();
    names.sort();
    match names.first() {
        None => Ok(()),
        Some(first) => Err(refused(format!(
            "holds {} file(s) or folder(s) that are not a results folder's (`{first}` among them)",
            names.len()
        ))),
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let tmp = temporary(path);
    let result = (|| {
        std::fs::create_dir_all(dir)?;
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(WriteError::at(path))
}

/// Writes `path` through a temporary file in the same folder, which `write` fills (and syncs),
/// and a rename; on an error the temporary file is removed and `path` left as it was.
pub fn write_atomic_with<E: From<WriteError>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let tmp = temporary(path);
    let made = missing_ancestor(dir);
    std::fs::create_dir_all(dir).map_err(WriteError::at(path))?;
    let result = write(&tmp).and_then(|()| {
        std::fs::rename(&tmp, path)
            .map_err(WriteError::at(path))
            .map_err(E::from)
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
        unmake(dir, made.as_deref());
    }
    result
}

/// Files written beside their places under temporary names and put in place together by
/// [`Staged::commit`], so that an error while any of them is written (a full disk, a stop)
/// leaves every one of them as it was. Dropped without a commit, it removes what it wrote.
///
/// The renames of the commit are not one atomic step: a kill between two of them would leave
/// the files before it new and the others old. Each rename is within one folder, so none of
/// them fails short of the folder itself failing.
#[derive(Debug, Default)]
pub struct Staged {
    /// (temporary file, final path) in the order they were written.
    files: Vec<(PathBuf, PathBuf)>,
}

impl Staged {
    /// The temporary file to write for `path`, removed on drop unless committed.
    pub fn file_for(&mut self, path: &Path) -> PathBuf {
        let tmp = temporary(path);
        self.files.push((tmp.clone(), path.to_owned()));
        tmp
    }

    /// Writes `bytes` as `path`'s temporary file, synced.
    pub fn write(&mut self, path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
        let tmp = self.file_for(path);
        write_synced(&tmp, bytes).map_err(WriteError::at(path))
    }

    /// Puts every file written in place, in the order written; returns their paths.
    pub fn commit(mut self) -> Result<Vec<PathBuf>, WriteError> {
        let mut placed = Vec::with_capacity(self.files.len());
        while !self.files.is_empty() {
            let (tmp, path) = self.files.remove(0);
            if let Err(e) = std::fs::rename(&tmp, &path) {
                // The files not yet renamed are removed on drop.
                let _ = std::fs::remove_file(&tmp);
                return Err(WriteError::at(&path)(e));
            }
            placed.push(path);
        }
        Ok(placed)
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        for (tmp, _) in &self.files {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// The temporary name a file is written under before its rename into `path`: hidden, beside
/// it, and this process's own (`.{name}.tmp{pid}`), so that processes writing one file at once
/// (the shards of a study recording its study file) each rename a whole file of their own.
fn temporary(path: &Path) -> PathBuf {
    hidden_sibling(path, &format!("tmp{}", std::process::id()))
}

/// `.{name}.{tag}` next to `path`.
fn hidden_sibling(path: &Path, tag: &str) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let dir = path.parent().unwrap_or(Path::new("."));
    dir.join(format!(".{name}.{tag}"))
}

/// Replaces the folder `dir` with one holding exactly `files` (relative name, bytes) and what
/// `extra` writes into the staging folder it is given (charts, say); returns the relative paths
/// of every file the folder holds, sorted. On an error nothing of the new folder is left and
/// the previous one stays.
pub fn write_folder<E: From<WriteError>>(
    dir: &Path,
    files: &[(String, Vec<u8>)],
    extra: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<Vec<PathBuf>, E> {
    // The caller's check, repeated where the deleting is done, for callers of the library.
    check_replaceable(dir).map_err(|e| {
        WriteError::at(dir)(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            e.to_string(),
        ))
    })?;
    let parent = dir.parent().unwrap_or(Path::new("."));
    // Fixed names, so that what an interrupted run left behind is cleared by the next one.
    let staging = hidden_sibling(dir, "partial");
    let old = hidden_sibling(dir, "old");
    let _ = std::fs::remove_dir_all(&staging);
    let _ = std::fs::remove_dir_all(&old);
    let made = missing_ancestor(parent);
    let result = (|| {
        std::fs::create_dir_all(parent).map_err(WriteError::at(dir))?;
        std::fs::create_dir_all(&staging).map_err(WriteError::at(dir))?;
        for (name, bytes) in files {
            write_synced(&staging.join(name), bytes).map_err(WriteError::at(&dir.join(name)))?;
        }
        extra(&staging)?;
        let written = list_files(&staging).map_err(WriteError::at(dir))?;
        swap_in(&staging, dir, &old).map_err(WriteError::at(dir))?;
        Ok(written)
    })();
    if result.is_err() {
        let _ = std::fs::remove_dir_all(&staging);
        unmake(parent, made.as_deref());
    }
    result
}

/// The outermost folder of `dir` and its ancestors that does not exist yet, if any: what
/// `create_dir_all(dir)` would make.
fn missing_ancestor(dir: &Path) -> Option<PathBuf> {
    let mut missing = None;
    for a in dir.ancestors().filter(|a| !a.as_os_str().is_empty()) {
        if a.exists() {
            break;
        }
        missing = Some(a.to_path_buf());
    }
    missing
}

/// Removes the empty folders from `dir` up to `made` (what a failed write made), so that
/// nothing of it is left.
fn unmake(dir: &Path, made: Option<&Path>) {
    let Some(made) = made else { return };
    for a in dir.ancestors() {
        if std::fs::remove_dir(a).is_err() || a == made {
            break;
        }
    }
}

/// `bytes` into a new file at `path` (its folder made first), synced to disk.
fn write_synced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(p) = path.parent() {
        std::fs::create_dir_all(p)?;
    }
    let mut f = std::fs::File::create(path)?;
    f.write_all(bytes)?;
    f.sync_all()
}

/// The old `dir` aside, `staging` in its place, the old one removed.
fn swap_in(staging: &Path, dir: &Path, old: &Path) -> std::io::Result<()> {
    if dir.exists() {
        std::fs::rename(dir, old)?;
    }
    std::fs::rename(staging, dir)?;
    let _ = std::fs::remove_dir_all(old);
    Ok(())
}

/// Every file under `root`, relative to it, sorted.
fn list_files(root: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut folders = vec![root.to_path_buf()];
    while let Some(folder) = folders.pop() {
        for e in std::fs::read_dir(&folder)? {
            let path = e?.path();
            if path.is_dir() {
                folders.push(path);
            } else if let Ok(rel) = path.strip_prefix(root) {
                out.push(rel.to_path_buf());
            }
        }
    }
    out.sort();
    Ok(out)
}
