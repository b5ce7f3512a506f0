//! Writing a results folder so that a reader, or an interrupted run, sees the previous complete
//! folder or the new one, never a part.
//!
//! The files are written into a hidden sibling folder, synced, and swapped in with two renames:
//! the old folder aside, the new one in place. A kill between the two leaves no folder (the
//! "none" of "previous complete results or none"), never a truncated file. Single files (shard
//! parts, a merged summary) go through a temporary name and one rename.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let tmp = hidden_sibling(path, "tmp");
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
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
/// `extra` writes into the staging folder it is given (charts, say).
pub fn write_folder(
    dir: &Path,
    files: &[(String, Vec<u8>)],
    extra: impl FnOnce(&Path) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let parent = dir.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent)?;
    // Fixed names, so that what an interrupted run left behind is cleared by the next one.
    let staging = hidden_sibling(dir, "partial");
    let old = hidden_sibling(dir, "old");
    let _ = std::fs::remove_dir_all(&staging);
    let _ = std::fs::remove_dir_all(&old);
    let result = (|| {
        std::fs::create_dir_all(&staging)?;
        for (name, bytes) in files {
            let path = staging.join(name);
            if let Some(p) = path.parent() {
                std::fs::create_dir_all(p)?;
            }
            let mut f = std::fs::File::create(&path)?;
            f.write_all(bytes)?;
            f.sync_all()?;
        }
        extra(&staging)?;
        if dir.exists() {
            std::fs::rename(dir, &old)?;
        }
        std::fs::rename(&staging, dir)?;
        let _ = std::fs::remove_dir_all(&old);
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_dir_all(&staging);
    }
    result
}
