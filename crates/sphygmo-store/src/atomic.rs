//! Files that are never seen half-written: each is written to a temporary sibling in the same folder, then renamed
//! over the target (a rename within one file system is atomic). The one implementation the CLI's outputs and the
//! library folder share.

use crate::StoreError;
use std::path::{Path, PathBuf};

/// The temporary sibling of `path`, `.NAME.partial-PID.EXT`, keeping its extension (plotters picks the image format
/// from it). A build removes the ones a killed build left ([`crate::LibraryDir`]).
pub fn temp_sibling(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    path.with_file_name(format!(".{name}.partial-{}{ext}", std::process::id()))
}

/// Whether `name` is a temporary file of [`temp_sibling`].
pub fn is_temp_name(name: &str) -> bool {
    name.starts_with('.') && name.contains(".partial-")
}

/// Move a finished temporary file into place, removing it if that fails.
pub fn commit(temp: &Path, path: &Path) -> Result<(), StoreError> {
    std::fs::rename(temp, path).map_err(|source| {
        let _ = std::fs::remove_file(temp);
        StoreError::Rename { from: temp.to_path_buf(), to: path.to_path_buf(), source }
    })
}

/// Write `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    let temp = temp_sibling(path);
    if let Err(source) = std::fs::write(&temp, bytes) {
        let _ = std::fs::remove_file(&temp);
        return Err(StoreError::Io { action: "write", path: path.to_path_buf(), source });
    }
    commit(&temp, path)
}

/// Create an output directory (and its parents), with a clear error.
pub fn ensure_dir(dir: &Path) -> Result<(), StoreError> {
    std::fs::create_dir_all(dir).map_err(|source| StoreError::Io {
        action: "create output directory",
        path: dir.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_write_replaces_whole_and_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.json");
        write_atomic(&path, b"old").unwrap();
        write_atomic(&path, b"new").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        assert!(is_temp_name(&temp_sibling(&path).file_name().unwrap().to_string_lossy()));
        let e = write_atomic(&dir.path().join("no/such/b.json"), b"x").unwrap_err();
        assert!(e.to_string().starts_with("cannot write ") && e.to_string().contains("b.json"), "{e}");
    }
}
