//! The lock that keeps two library builds (or a build and a merge) out of one folder: `DIR/.lock`, held with the operating system's
//! exclusive advisory lock (std's `File::try_lock`: `flock` on Linux and the BSDs, `LockFileEx` on Windows).
//!
//! Why an OS lock rather than a file created with `create_new`: the kernel releases it when the process ends, however
//! it ends (kill -9, a crash, the machine's power), so a dead build never blocks the next one and no one has to judge
//! whether a recorded pid is still alive (pids are reused). The file's content, `pid N` and `started T` (Unix
//! seconds), is for the messages only. A build that ends normally, with or without an error, removes the file; one
//! that was killed leaves it behind unlocked, and the next build takes it over with a warning naming the dead
//! holder.
//!
//! The file is removed while still locked, so a second build that opened it just before may then lock a file that
//! no longer has a name; it checks, after locking, that the path still names the file it locked, and otherwise
//! starts again with the new file.

use crate::StoreError;
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// An exclusive hold on `DIR/.lock`, released (and the file removed) when dropped.
#[derive(Debug)]
pub struct BuildLock {
    path: PathBuf,
    file: File,
}

/// What [`BuildLock::acquire`] found besides the lock.
#[derive(Debug, PartialEq)]
pub enum Acquired {
    /// No lock file, or an empty one.
    Fresh,
    /// A lock file left by a build that is no longer running (its recorded content).
    TakenOver { previous: String },
}

impl BuildLock {
    /// The lock file of library folder `dir`.
    pub fn path_in(dir: &Path) -> PathBuf {
        dir.join(".lock")
    }

    /// Take the lock of `dir` (which must exist), or fail at once, naming the holder, if another process has it.
    pub fn acquire(dir: &Path) -> Result<(BuildLock, Acquired), StoreError> {
        let path = BuildLock::path_in(dir);
        // A handful of retries covers the race described in the module's notes; more would mean a file system
        // that does not behave.
        for _ in 0..10 {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|source| StoreError::Io { action: "open the lock file", path: path.clone(), source })?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let mut holder = String::new();
                    let _ = file.read_to_string(&mut holder);
                    return Err(StoreError::Locked { dir: dir.to_path_buf(), holder: describe(&holder), lock: path });
                }
                Err(TryLockError::Error(e)) => {
                    return Err(StoreError::Io { action: "lock", path, source: e });
                }
            }
            if !same_file(&file, &path) {
                continue;
            }
            let mut previous = String::new();
            let _ = file.read_to_string(&mut previous);
            let started = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
            let content = format!("pid {}\nstarted {started}\n", std::process::id());
            file.set_len(0)
                .and_then(|()| file.rewind())
                .and_then(|()| file.write_all(content.as_bytes()))
                .and_then(|()| file.sync_all())
                .map_err(|source| StoreError::Io { action: "write the lock file", path: path.clone(), source })?;
            let acquired = if previous.trim().is_empty() { Acquired::Fresh } else { Acquired::TakenOver { previous } };
            return Ok((BuildLock { path, file }, acquired));
        }
        Err(StoreError::LockReplaced { lock: path })
    }
}

impl Drop for BuildLock {
    fn drop(&mut self) {
        // Removed before the lock is released (when the file closes), so that no one can lock the file and then
        // see it vanish; see the module's notes.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

/// A lock file's content in words: "pid N, started S s ago".
pub fn describe(content: &str) -> String {
    let field = |key: &str| {
        content.lines().find_map(|l| l.strip_prefix(key).map(|v| v.trim().to_string())).filter(|v| !v.is_empty())
    };
    let pid = field("pid ").unwrap_or_else(|| "unknown".into());
    let now = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    match field("started ").and_then(|s| s.parse::<u64>().ok()) {
        Some(t) => format!("pid {pid}, started {} s ago", now.saturating_sub(t)),
        None => format!("pid {pid}"),
    }
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_file: &File, path: &Path) -> bool {
    // No inode to compare: the race of the module's notes is not guarded against here (the tool is used on Linux).
    path.exists()
}
