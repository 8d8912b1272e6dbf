//! Output files that are never seen half-written: each is written to a temporary file in the same folder, then
//! renamed over the target (a rename within one file system is atomic).

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// The temporary sibling of `path`, keeping its extension (plotters picks the image format from it).
pub fn temp_sibling(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    path.with_file_name(format!(".{name}.partial-{}{ext}", std::process::id()))
}

/// Move a finished temporary file into place, removing it if that fails.
pub fn commit(temp: &Path, path: &Path) -> Result<()> {
    std::fs::rename(temp, path)
        .inspect_err(|_| {
            let _ = std::fs::remove_file(temp);
        })
        .with_context(|| format!("cannot move {} into place as {}", temp.display(), path.display()))
}

/// Write `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let temp = temp_sibling(path);
    if let Err(e) = std::fs::write(&temp, bytes) {
        let _ = std::fs::remove_file(&temp);
        return Err(e).with_context(|| format!("cannot write {}", path.display()));
    }
    commit(&temp, path)
}

/// Create an output directory (and its parents), with a clear error.
pub fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create output directory {}", dir.display()))
}

/// A site or probe name as a column-name prefix: spaces become underscores.
pub fn column_prefix(name: &str) -> String {
    name.trim().replace(char::is_whitespace, "_")
}

/// Refuse to replace any of `paths` that exists, unless `force`: the error names the first one.
pub fn refuse_existing(paths: &[PathBuf], force: bool) -> Result<()> {
    if force {
        return Ok(());
    }
    match paths.iter().find(|p| p.exists()) {
        Some(p) => anyhow::bail!(
            "{} already exists: pass --force to overwrite it, or --out DIR to write elsewhere",
            p.display()
        ),
        None => Ok(()),
    }
}

/// Move finished temporary files into place, in order (put the file whose presence means "complete" last). If a
/// move fails, the temporary files not yet moved are removed.
pub fn commit_all(moves: &[(PathBuf, PathBuf)]) -> Result<()> {
    for (i, (temp, path)) in moves.iter().enumerate() {
        if let Err(e) = commit(temp, path) {
            for (t, _) in &moves[i + 1..] {
                let _ = std::fs::remove_file(t);
            }
            return Err(e);
        }
    }
    Ok(())
}
