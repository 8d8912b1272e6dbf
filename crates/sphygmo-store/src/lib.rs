//! The library folder on disk: where the runs of Section 4.4's library (defined in
//! [`sphygmo::estimate::library`]) are kept while a build runs, resumed after it stops, split into shards for a
//! cluster, merged, and tabulated as Parquet. The CLI (`sphygmo library build/merge/show`, `estimate --library`,
//! `selftest --library`) and the Python package both go through this crate, so every front end reads and writes the
//! same folders with the same code. The crate never prints: warnings come back as data (`Vec<String>`), errors are
//! [`StoreError`]s that name the file (their cause, where there is one, in [`std::error::Error::source`]).
//!
//! # The folder
//!
//! - `DIR/library.json`: the header ([`LibraryHeader`], pretty JSON), written once and never overwritten; a build
//!   with other options is refused, naming the first difference ([`LibraryHeader::compatible`]).
//! - `DIR/runs/point-IIII.json`: one [`LibraryRun`] per finished point, IIII its grid index. Every file is written to
//!   a temporary sibling and renamed ([`atomic`]), so a build stopped even by kill -9 keeps each finished run whole;
//!   the next build removes the temporary files it left. A run file that is not a whole run of its point (cut short
//!   by a crash of the machine, empty, garbage, another point's or library's) is set aside with a warning and run
//!   again; a header that cannot be read is an error naming it, and the file is left as it is.
//! - `DIR/.lock`: held by a build (and a merge, on each shard it reads) with the operating system's lock
//!   ([`lock`]); a second build is refused, naming the holder, and the lock of a build that was killed is taken over
//!   with a warning.
//! - `DIR/library.parquet`: the runs as one table ([`table`]), written when a build finishes and by a merge;
//!   [`table_status`] tells whether it is current.
//! - A new library needs a folder of its own: one holding other files is refused.
//!
//! # Shards
//!
//! A build may be split into N shards ([`Shard`], `K/N`, 1-based), each built into its own folder, e.g. by the tasks
//! of a Slurm array job: shard K runs the header's points at positions K−1, K−1+N, … (strided, which balances the
//! cost: see [`Shard`]). A shard folder's header is the whole library's with `"shard": {"index": K, "count": N}`;
//! resuming it as another shard, or as the whole library, is refused. [`merge`] makes a whole library of shard
//! folders: their headers must agree in everything but the shard, their shards must be disjoint, and every run file
//! is copied byte for byte; the merged `library.json` is, byte for byte, the one an unsharded build writes.
//!
//! # API (what the CLI and the Python binding call)
//!
//! ```text
//! pub struct Shard { pub index: usize, pub count: usize }              // "K/N".parse::<Shard>()
//! sphygmo::estimate::library::plan(&Network, LibraryPhysics, &Grid, ScreeningCriteria)
//!     -> Result<LibraryHeader, LibraryError>                             // screen, keep, header
//! LibraryDir::begin(dir: &Path, header: &LibraryHeader, shard: Option<Shard>)
//!     -> Result<(LibraryDir, Vec<LibraryPoint>, Vec<String>), StoreError> // lock, header, points still to run
//! LibraryDir::lock(dir: &Path) -> Result<(LockedDir, Vec<String>), StoreError>   // begin in two steps: the lock
//! LockedDir::begin(self, header: &LibraryHeader, shard: Option<Shard>)           // first, then plan, then this
//!     -> Result<(LibraryDir, Vec<LibraryPoint>, Vec<String>), StoreError>
//! LibraryHeader::run(&self, network: &Network, point: LibraryPoint) -> LibraryRun  // a worker's job (pure)
//! LibraryDir::write_run(&self, run: &LibraryRun) -> Result<(), StoreError>  // atomic; from many threads
//! LibraryDir::finish(self) -> Result<Library, StoreError>  // read back, write the table, release the lock
//! open(dir: &Path) -> Result<(Library, Vec<String>), StoreError>           // read-only
//! merge(out: &Path, shards: &[PathBuf]) -> Result<Library, StoreError>
//! merge_with_warnings(out: &Path, shards: &[PathBuf]) -> Result<(Library, Vec<String>), StoreError>
//! table_status(dir: &Path) -> Result<TableStatus, StoreError>
//! ```
//!
//! [`LibraryHeader`], [`LibraryPoint`] and [`LibraryRun`] are serde types: a distributed build ships the header and
//! the points to its workers as JSON, each worker calls [`LibraryHeader::run`], and the runs come back to the one
//! process that holds the [`LibraryDir`] and writes them.

pub mod atomic;
pub mod lock;
pub mod table;

pub use atomic::{commit, ensure_dir, temp_sibling, write_atomic};
pub use lock::{Acquired, BuildLock};
pub use sphygmo::estimate::library::Shard;
pub use table::TABLE_FILE;

use sphygmo::estimate::library::{Library, LibraryError, LibraryHeader, LibraryPoint, LibraryRun};
use std::path::{Path, PathBuf};

/// The header's file name in a library folder.
pub const HEADER_FILE: &str = "library.json";
/// The folder of the run files.
pub const RUNS_DIR: &str = "runs";
/// Files a library folder may hold besides its own, which do not make it another tool's folder: the CLI's manifest.
const COMPANION_FILES: [&str; 1] = ["manifest.json"];

/// What stops a library folder's build, reading or merge.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StoreError {
    #[error("{} is not a discrepancy calibration (`sphygmo library calibrate` writes one): {source}", path.display())]
    CorruptDiscrepancy {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    #[error("cannot {action} {}", path.display())]
    Io {
        action: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot move {} into place as {}", from.display(), to.display())]
    Rename {
        from: PathBuf,
        to: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{} is a file, not a folder", path.display())]
    NotAFolder { path: PathBuf },
    #[error("cannot read {} (is {} a library? build one with `sphygmo library build`)", header.display(), dir.display())]
    NotALibrary { dir: PathBuf, header: PathBuf },
    #[error(
        "{} is not a library header (corrupt or cut short); it is left as it is: restore it, or build into another \
         folder",
        path.display()
    )]
    CorruptHeader {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    #[error("{}", path.display())]
    Header {
        path: PathBuf,
        #[source]
        source: Box<LibraryError>,
    },
    #[error("library {}", dir.display())]
    Library {
        dir: PathBuf,
        #[source]
        source: Box<LibraryError>,
    },
    #[error("cannot resume {}: use another folder, or the same options", dir.display())]
    Incompatible {
        dir: PathBuf,
        #[source]
        source: Box<LibraryError>,
    },
    #[error(
        "another library build is writing into {} ({holder}; lock file {}): wait for it to finish, or build into \
         another folder",
        dir.display(),
        lock.display()
    )]
    Locked { dir: PathBuf, holder: String, lock: PathBuf },
    #[error("cannot lock {}: the lock file keeps being replaced", lock.display())]
    LockReplaced { lock: PathBuf },
    #[error(
        "{} holds other files ({}) and no library.json: a library needs a folder of its own",
        dir.display(),
        files.join(", ")
    )]
    ForeignFolder { dir: PathBuf, files: Vec<String> },
    #[error("cannot write {}: the run of grid point {index} is not one of this folder's points", dir.display())]
    ForeignRun { dir: PathBuf, index: usize },
    #[error("cannot serialize {what}")]
    Serialize {
        what: String,
        #[source]
        source: serde_json::Error,
    },
    #[error("cannot write the Parquet table {}: {reason}", path.display())]
    Table { path: PathBuf, reason: String },
    #[error("a merge needs at least one library folder")]
    NothingToMerge,
    #[error("cannot merge {} with {}", dir.display(), first.display())]
    MergeMismatch {
        dir: PathBuf,
        first: PathBuf,
        #[source]
        source: Box<LibraryError>,
    },
    #[error(
        "cannot merge: {} and {} both hold grid point {index} (the same shard twice, or overlapping shards)",
        first.display(),
        second.display()
    )]
    MergeOverlap { index: usize, first: PathBuf, second: PathBuf },
    #[error("cannot merge: {} is given twice", dir.display())]
    MergeDuplicate { dir: PathBuf },
    #[error("cannot merge into {}: {why}", out.display())]
    MergeTarget { out: PathBuf, why: String },
}

fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> StoreError {
    let path = path.to_path_buf();
    move |source| StoreError::Io { action, path, source }
}

/// The run file of grid point `index` in library folder `dir`.
pub fn run_path(dir: &Path, index: usize) -> PathBuf {
    dir.join(RUNS_DIR).join(format!("point-{index:04}.json"))
}

/// The header as the folder stores it: pretty JSON and a newline.
fn header_text(header: &LibraryHeader) -> Result<String, StoreError> {
    serde_json::to_string_pretty(header)
        .map(|t| t + "\n")
        .map_err(|source| StoreError::Serialize { what: "the library header".into(), source })
}

/// A folder read: the library, and the bytes of the run files it took (grid order).
struct Folder {
    library: Library,
    files: Vec<(usize, Vec<u8>)>,
}

impl Folder {
    fn fingerprint(&self) -> String {
        table::runs_fingerprint(self.files.iter().map(|(i, b)| (*i, b.as_slice())))
    }
}

fn read_header(dir: &Path) -> Result<LibraryHeader, StoreError> {
    let path = dir.join(HEADER_FILE);
    let bytes = match std::fs::read(&path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(StoreError::NotALibrary { dir: dir.to_path_buf(), header: path })
        }
        Err(source) => return Err(StoreError::Io { action: "read", path, source }),
    };
    let header: LibraryHeader =
        serde_json::from_slice(&bytes).map_err(|source| StoreError::CorruptHeader { path: path.clone(), source })?;
    header.check_format().map_err(|source| StoreError::Header { path, source: Box::new(source) })?;
    Ok(header)
}

/// Read a library folder: its header and every run file of its points there is. Run files that are not whole runs
/// of their point are set aside in [`Library::rejected`]; a header that cannot be read is an error naming it.
fn read_folder(dir: &Path) -> Result<Folder, StoreError> {
    let header = read_header(dir)?;
    let mut files = Vec::new();
    for p in header.folder_points() {
        let path = run_path(dir, p.index);
        match std::fs::read(&path) {
            Ok(bytes) => files.push((p.index, bytes)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(source) => return Err(StoreError::Io { action: "read", path, source }),
        }
    }
    let library = Library::from_run_files(header, files.clone())
        .map_err(|source| StoreError::Library { dir: dir.to_path_buf(), source: Box::new(source) })?;
    files.retain(|(index, _)| library.runs.iter().any(|r| r.index == *index));
    Ok(Folder { library, files })
}

/// Open a library folder to read it (nothing is written, no lock is taken): the library, and warnings, one per run
/// file set aside (naming it and why) and one if the folder is a shard.
/// The model-discrepancy calibration `sphygmo library calibrate` writes into a library folder (issue #16).
pub const DISCREPANCY_FILE: &str = "discrepancy.json";

/// The library's calibrated model discrepancy for these signals (site, features), as relative standard deviations
/// in their order, concatenated; None where there is no calibration, it is of another library or build, or it lacks
/// a site or a feature, with the reason as a note (an estimate then says `no_discrepancy`). A calibration that
/// cannot be read is an error: it was meant to be used.
pub fn discrepancy_for(
    dir: &Path,
    library: &Library,
    signals: &[(&str, &[sphygmo::estimate::inversion::Feature])],
) -> Result<(Option<Vec<f64>>, Option<String>), StoreError> {
    let path = dir.join(DISCREPANCY_FILE);
    if !path.exists() {
        return Ok((None, None));
    }
    let text = std::fs::read_to_string(&path).map_err(|source| StoreError::Io {
        action: "read",
        path: path.clone(),
        source,
    })?;
    let d: sphygmo::estimate::holdout::Discrepancy =
        serde_json::from_str(&text).map_err(|source| StoreError::CorruptDiscrepancy { path: path.clone(), source })?;
    if let Some(why) = d.stale_for(library) {
        let note = format!(
            "{} is not this library's ({why}): not used; run `sphygmo library calibrate` again",
            path.display()
        );
        return Ok((None, Some(note)));
    }
    let mut all = Vec::new();
    for (site, features) in signals {
        match d.relative_sigma(site, features) {
            Some(v) => all.extend(v),
            None => {
                let names: Vec<&str> = features.iter().map(|f| f.name()).collect();
                let note = format!(
                    "{} has no calibration for {} at the {site} site: not used (`library calibrate --site {site}`)",
                    path.display(),
                    names.join(", ")
                );
                return Ok((None, Some(note)));
            }
        }
    }
    Ok((Some(all), None))
}

pub fn open(dir: &Path) -> Result<(Library, Vec<String>), StoreError> {
    let folder = read_folder(dir)?;
    let mut warnings: Vec<String> = folder
        .library
        .rejected
        .iter()
        .map(|r| {
            format!(
                "{} {}: left out (a build with the library's options runs it again)",
                run_path(dir, r.index).display(),
                r.problem
            )
        })
        .collect();
    if let Some(shard) = folder.library.header.shard {
        warnings.push(format!(
            "{} is shard {shard} of a library ({} of its {} points): merge the shards for the whole library",
            dir.display(),
            folder.library.header.folder_points().len(),
            folder.library.header.points.len()
        ));
    }
    Ok((folder.library, warnings))
}

/// An open build of a library folder: holds the folder's lock until [`LibraryDir::finish`] or drop.
#[derive(Debug)]
pub struct LibraryDir {
    dir: PathBuf,
    header: LibraryHeader,
    _lock: BuildLock,
}

/// A library folder locked for a build, its header not yet checked: the first step of [`LibraryDir::begin`], for
/// a caller that wants the lock before planning (so that a refused build stops before the screening).
#[derive(Debug)]
pub struct LockedDir {
    dir: PathBuf,
    lock: BuildLock,
}

impl LibraryDir {
    /// Create `dir` if needed, take its lock (refused at once, naming the holder, if another build has it; the
    /// lock of a build that was killed taken over with a warning), and remove the temporary files a killed build
    /// left.
    pub fn lock(dir: &Path) -> Result<(LockedDir, Vec<String>), StoreError> {
        if dir.exists() && !dir.is_dir() {
            return Err(StoreError::NotAFolder { path: dir.to_path_buf() });
        }
        ensure_dir(dir)?;
        let (lock, acquired) = BuildLock::acquire(dir)?;
        let mut warnings = Vec::new();
        if let Acquired::TakenOver { previous } = acquired {
            warnings.push(format!(
                "took over the lock {} of a library build that is no longer running ({}); its finished runs are kept",
                BuildLock::path_in(dir).display(),
                lock::describe(&previous)
            ));
        }
        remove_partial_files(dir);
        Ok((LockedDir { dir: dir.to_path_buf(), lock }, warnings))
    }

    /// Take the lock, write the header (with `shard`, if any) or check it against an existing one (a resume), set
    /// aside bad run files; returns the open build, the points still to run (only this shard's, in grid order), and
    /// warnings. [`LibraryDir::lock`] then [`LockedDir::begin`].
    pub fn begin(
        dir: &Path,
        header: &LibraryHeader,
        shard: Option<Shard>,
    ) -> Result<(LibraryDir, Vec<LibraryPoint>, Vec<String>), StoreError> {
        let (locked, mut warnings) = LibraryDir::lock(dir)?;
        let (open, todo, more) = locked.begin(header, shard)?;
        warnings.extend(more);
        Ok((open, todo, warnings))
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The folder's header (with its shard, if any).
    pub fn header(&self) -> &LibraryHeader {
        &self.header
    }

    /// Write one run atomically (callable from many threads at once). A run that is not of one of this folder's
    /// points is refused.
    pub fn write_run(&self, run: &LibraryRun) -> Result<(), StoreError> {
        let ours = self.header.folder_points().iter().any(|p| p.index == run.index && p.point == run.point);
        if !ours {
            return Err(StoreError::ForeignRun { dir: self.dir.clone(), index: run.index });
        }
        let text = serde_json::to_string(run)
            .map_err(|source| StoreError::Serialize { what: format!("the run of grid point {}", run.index), source })?;
        write_atomic(&run_path(&self.dir, run.index), (text + "\n").as_bytes())
    }

    /// Read the folder back, write `DIR/library.parquet` (atomically), and release the lock. The library returned
    /// holds what the folder holds (with [`Library::rejected`] for run files set aside since).
    pub fn finish(self) -> Result<Library, StoreError> {
        let folder = read_folder(&self.dir)?;
        table::write_table(&self.dir.join(TABLE_FILE), &folder.library, &folder.fingerprint())?;
        Ok(folder.library)
    }
}

impl LockedDir {
    /// The rest of [`LibraryDir::begin`]: refuse a folder of other files, write or check the header, read the runs.
    pub fn begin(
        self,
        header: &LibraryHeader,
        shard: Option<Shard>,
    ) -> Result<(LibraryDir, Vec<LibraryPoint>, Vec<String>), StoreError> {
        let dir = self.dir;
        let header = header.with_shard(shard);
        let header_path = dir.join(HEADER_FILE);
        if !header_path.exists() {
            refuse_foreign_folder(&dir)?;
        }
        ensure_dir(&dir.join(RUNS_DIR))?;
        // A header that exists is never overwritten: resumed if it matches, else the build stops (a corrupt one is
        // named by read_header).
        if header_path.exists() {
            let existing = read_header(&dir)?;
            existing
                .compatible(&header)
                .map_err(|source| StoreError::Incompatible { dir: dir.clone(), source: Box::new(source) })?;
        } else {
            write_atomic(&header_path, header_text(&header)?.as_bytes())?;
        }
        let folder = read_folder(&dir)?;
        let warnings = folder
            .library
            .rejected
            .iter()
            .map(|r| format!("{} {}: set aside, to be run again", run_path(&dir, r.index).display(), r.problem))
            .collect();
        let done = &folder.library.runs;
        let todo = header.folder_points().into_iter().filter(|p| !done.iter().any(|r| r.index == p.index)).collect();
        Ok((LibraryDir { dir, header, _lock: self.lock }, todo, warnings))
    }
}

/// A new library goes into an empty folder (or one that does not exist): a folder holding other files (a
/// `simulate` output, say) is refused rather than mixed with a library.
fn refuse_foreign_folder(dir: &Path) -> Result<(), StoreError> {
    let foreign: Vec<String> = std::fs::read_dir(dir)
        .map_err(io("read", dir))?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| {
            !matches!(n.as_str(), RUNS_DIR | ".lock" | TABLE_FILE)
                && !COMPANION_FILES.contains(&n.as_str())
                && !n.starts_with(".sphygmo")
                && !atomic::is_temp_name(n)
        })
        .collect();
    if !foreign.is_empty() {
        return Err(StoreError::ForeignFolder { dir: dir.to_path_buf(), files: foreign.into_iter().take(5).collect() });
    }
    Ok(())
}

/// Remove the temporary files (`.NAME.partial-PID…`) that a killed build left in `dir` and `dir/runs`. Called with
/// the lock held, so no other build is writing them; a file that cannot be removed is left (it is never read).
fn remove_partial_files(dir: &Path) {
    for d in [dir.to_path_buf(), dir.join(RUNS_DIR)] {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for e in entries.flatten() {
            if atomic::is_temp_name(&e.file_name().to_string_lossy()) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// Whether a folder's `library.parquet` is there and made from the folder's header and run files as they are.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum TableStatus {
    Absent,
    Current,
    /// Present, but made from another header or other run files (a build that stopped before finishing, say).
    Stale,
    /// Present but not a Parquet file this crate wrote (the reason).
    Unreadable(String),
}

/// Whether `dir/library.parquet` is present and current: its recorded header and run fingerprint against the
/// folder's.
pub fn table_status(dir: &Path) -> Result<TableStatus, StoreError> {
    let path = dir.join(TABLE_FILE);
    if !path.exists() {
        return Ok(TableStatus::Absent);
    }
    let folder = read_folder(dir)?;
    Ok(match table::read_table_keys(&path) {
        Err(reason) => TableStatus::Unreadable(reason),
        Ok((Some(h), Some(runs))) if table::same_header(&h, &folder.library.header) && runs == folder.fingerprint() => {
            TableStatus::Current
        }
        Ok((Some(_), Some(_))) => TableStatus::Stale,
        Ok(_) => TableStatus::Unreadable(format!("its metadata lacks `{}`", table::HEADER_KEY)),
    })
}

/// [`merge_with_warnings`] without the warnings.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<Library, StoreError> {
    merge_with_warnings(out, shards).map(|(library, _)| library)
}

/// Merge library folders (the shards of one library, or any parts of it) into a new whole library at `out`.
///
/// Every folder's header must agree with the first's in everything but the shard (network and its content,
/// physics, sites, space, screening, features, points), and no grid point may belong to two of them. Each folder is
/// locked while it is read, so a shard still being built is refused. The run files that are whole runs are copied
/// byte for byte; those set aside are left out, with a warning. `out` must not exist, or be an empty folder: the
/// merge is written into a hidden sibling and renamed into place at the end, so a merge that fails leaves nothing
/// at `out`. A merge of shards that do not cover the library (one missing, or runs not yet made) still writes the
/// library, with those points missing: [`Library::missing`] lists them, a warning says how many, and a build into
/// `out` with the library's options runs them.
pub fn merge_with_warnings(out: &Path, shards: &[PathBuf]) -> Result<(Library, Vec<String>), StoreError> {
    let Some(first_dir) = shards.first() else { return Err(StoreError::NothingToMerge) };
    if out.exists() {
        let empty = out.is_dir() && std::fs::read_dir(out).map_err(io("read", out))?.next().is_none();
        if !empty {
            return Err(StoreError::MergeTarget {
                out: out.to_path_buf(),
                why: "it exists and is not an empty folder (a merge writes a new library)".into(),
            });
        }
    }
    for (k, dir) in shards.iter().enumerate() {
        let same = |other: &PathBuf| match (dir.canonicalize(), other.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => dir == other,
        };
        if shards[..k].iter().any(same) {
            return Err(StoreError::MergeDuplicate { dir: dir.clone() });
        }
    }
    let mut warnings = Vec::new();
    let mut locks = Vec::new();
    let mut folders = Vec::new();
    for dir in shards {
        if !dir.join(HEADER_FILE).exists() {
            // Named as a missing library, before a lock file would be created in a folder that is not one.
            read_header(dir)?;
        }
        let (lock, acquired) = BuildLock::acquire(dir)?;
        if let Acquired::TakenOver { previous } = acquired {
            warnings.push(format!(
                "took over the lock {} of a build that is no longer running ({}): its finished runs are merged",
                BuildLock::path_in(dir).display(),
                lock::describe(&previous)
            ));
        }
        locks.push(lock);
        let folder = read_folder(dir)?;
        for r in &folder.library.rejected {
            warnings.push(format!("{} {}: left out of the merge", run_path(dir, r.index).display(), r.problem));
        }
        folders.push((dir.clone(), folder));
    }
    let whole = folders[0].1.library.header.with_shard(None);
    let mut owner: Vec<Option<usize>> = vec![None; whole.points.len()];
    for (k, (dir, folder)) in folders.iter().enumerate() {
        let h = &folder.library.header;
        whole.compatible(&h.with_shard(None)).map_err(|source| StoreError::MergeMismatch {
            dir: dir.clone(),
            first: first_dir.clone(),
            source: Box::new(source),
        })?;
        for (position, p) in whole.points.iter().enumerate() {
            if !h.holds(position) {
                continue;
            }
            if let Some(j) = owner[position] {
                return Err(StoreError::MergeOverlap {
                    index: p.index,
                    first: folders[j].0.clone(),
                    second: dir.clone(),
                });
            }
            owner[position] = Some(k);
        }
    }
    let uncovered = owner.iter().filter(|o| o.is_none()).count();
    if uncovered > 0 {
        warnings.push(format!(
            "the folders merged hold {} of the library's {} points: {uncovered} belong to no folder given (a shard \
             missing?)",
            whole.points.len() - uncovered,
            whole.points.len()
        ));
    }

    // Written into a hidden sibling, renamed into place last.
    let name = out.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "library".into());
    let staging = out.with_file_name(format!(".{name}.merging-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&staging);
    let written = (|| -> Result<(), StoreError> {
        ensure_dir(&staging.join(RUNS_DIR))?;
        let mut files = Vec::new();
        for (_, folder) in &folders {
            for (index, bytes) in &folder.files {
                let path = run_path(&staging, *index);
                std::fs::write(&path, bytes).map_err(io("write", &path))?;
                files.push((*index, bytes.clone()));
            }
        }
        files.sort_by_key(|(i, _)| *i);
        let header_path = staging.join(HEADER_FILE);
        std::fs::write(&header_path, header_text(&whole)?).map_err(io("write", &header_path))?;
        let library = Library::from_run_files(whole.clone(), files.clone())
            .map_err(|source| StoreError::Library { dir: out.to_path_buf(), source: Box::new(source) })?;
        let fingerprint = table::runs_fingerprint(files.iter().map(|(i, b)| (*i, b.as_slice())));
        table::write_table(&staging.join(TABLE_FILE), &library, &fingerprint)?;
        if out.exists() {
            std::fs::remove_dir(out).map_err(io("replace the empty folder", out))?;
        }
        std::fs::rename(&staging, out).map_err(|source| StoreError::Rename {
            from: staging.clone(),
            to: out.to_path_buf(),
            source,
        })
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_dir_all(&staging);
        return Err(e);
    }
    drop(locks);
    let (library, _) = open(out)?;
    let missing = library.missing();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(20).map(|i| i.to_string()).collect();
        warnings.push(format!(
            "{} of the library's {} points have no run in {} (grid points {}{}): a build into it with the \
             library's options runs them",
            missing.len(),
            library.header.points.len(),
            out.display(),
            shown.join(", "),
            if missing.len() > shown.len() { ", …" } else { "" }
        ));
    }
    Ok((library, warnings))
}
