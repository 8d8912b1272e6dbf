//! Output files that are never seen half-written: each is written to a temporary file in the same folder, then
//! renamed over the target (a rename within one file system is atomic; the implementation is
//! `sphygmo_store::atomic`'s), and output folders' sets and manifests.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// Atomic writes (a temporary sibling, then a rename): one implementation, the library folder's.
pub use sphygmo_store::atomic::{ensure_dir, write_atomic};

/// Check, before any work, that `path` can take one output file: not a folder, not one of `inputs`, its folder
/// existing (or creatable).
pub fn check_file_target(path: &Path, flag: &str, inputs: &[&Path]) -> Result<()> {
    if path.is_dir() {
        anyhow::bail!("{flag} {} is a folder: give a file name", path.display());
    }
    if let Some(input) = inputs.iter().find(|i| same_file(path, i)) {
        anyhow::bail!("{flag} {} would replace the input {}: give another file name", path.display(), input.display());
    }
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        if parent.exists() && !parent.is_dir() {
            anyhow::bail!("{flag} {}: {} is a file, not a folder", path.display(), parent.display());
        }
        ensure_dir(parent)?;
    }
    Ok(())
}

pub use sphygmo::network::column_prefix;

/// The column prefixes of `names`, refused if two of them coincide (e.g. "l carotid" and "l,carotid") or one is
/// a prefix the file uses for its own columns.
pub fn unique_prefixes<'a>(names: impl IntoIterator<Item = &'a str>) -> Result<Vec<String>> {
    let mut seen: std::collections::HashMap<String, &str> = std::collections::HashMap::new();
    let mut out = Vec::new();
    for name in names {
        let prefix = column_prefix(name);
        if sphygmo::network::RESERVED_COLUMN_PREFIXES.iter().any(|r| prefix.eq_ignore_ascii_case(r)) {
            anyhow::bail!(
                "the site or probe \"{name}\" would be written as columns `{prefix}_…`, which the waveform file uses \
                 for its own (time_s, lv_pressure_mmhg, lv_volume_ml, aortic_valve_flow_ml_s): rename it"
            );
        }
        if let Some(other) = seen.insert(prefix.clone(), name) {
            anyhow::bail!(
                "the sites or probes \"{other}\" and \"{name}\" would both be written as columns `{prefix}_…`: \
                 rename one (column names keep letters, digits, `_`, `-` and `.`)"
            );
        }
        out.push(prefix);
    }
    Ok(out)
}

/// SHA-256 of `bytes`, as lowercase hex: the content hash of the manifest's inputs and outputs.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// The name of the manifest every output folder carries.
pub const MANIFEST: &str = "manifest.json";

/// An input a command read, for the manifest: its path as given and the SHA-256 of its content.
#[derive(Debug, Clone, serde::Serialize)]
pub struct InputRecord {
    pub what: String,
    pub path: String,
    pub sha256: String,
}

impl InputRecord {
    /// An input file, hashed.
    pub fn file(what: &str, path: &Path) -> Result<InputRecord> {
        let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
        Ok(InputRecord { what: what.into(), path: path.display().to_string(), sha256: sha256_hex(&bytes) })
    }

    /// The network description: its file, or the embedded standard case.
    pub fn network(path: Option<&Path>) -> Result<InputRecord> {
        match path {
            Some(p) => InputRecord::file("network", p),
            None => Ok(InputRecord::text("network", "(embedded standard case)", sphygmo::network::STANDARD_CASE_TOML)),
        }
    }

    /// An input that is not a file (the embedded standard case, a description built in memory): its text hashed.
    pub fn text(what: &str, label: &str, text: &str) -> InputRecord {
        InputRecord { what: what.into(), path: label.into(), sha256: sha256_hex(text.as_bytes()) }
    }
}

/// A set of output files that appears as a whole or not at all. Files are written into a hidden staging folder
/// inside the output folder (so the final renames stay on one file system); [`OutputSet::commit`] moves them into
/// place only once every file, plots included, has been written, then records them in the folder's manifest.
/// Dropped without a commit (an error, a failed run), the staging folder is removed and the folder keeps what it
/// had before.
///
/// The renames of a commit are not one atomic operation: a crash in the middle of them can leave a mixture of
/// old and new files, which the manifest (written last, with each file's hash) lets a reader recognise.
pub struct OutputSet {
    dir: PathBuf,
    staging: PathBuf,
    files: Vec<String>,
    /// The folder did not exist before: an uncommitted set removes it again if it is still empty.
    created: bool,
    committed: bool,
}

impl OutputSet {
    /// Check that `dir` can take output (creating it if needed), before any work is done: a path that is a file,
    /// a folder that cannot be created or written, are errors now rather than after a long run.
    pub fn prepare(dir: &Path) -> Result<OutputSet> {
        if dir.exists() && !dir.is_dir() {
            anyhow::bail!("--out {} is a file, not a folder", dir.display());
        }
        let created = !dir.exists();
        ensure_dir(dir)?;
        remove_dead_staging(dir);
        let staging = dir.join(format!(".sphygmo-staging-{}", std::process::id()));
        if staging.exists() {
            let _ = std::fs::remove_dir_all(&staging);
        }
        std::fs::create_dir(&staging)
            .with_context(|| format!("cannot write into the output folder {}", dir.display()))?;
        Ok(OutputSet { dir: dir.to_path_buf(), staging, files: Vec::new(), created, committed: false })
    }

    /// The final folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The staging folder, for writers that name their own files (plots); register what they wrote with
    /// [`OutputSet::staged_plot`].
    pub fn staging_dir(&self) -> &Path {
        &self.staging
    }

    /// Where to write the file `name` now (inside the staging folder); registers it for the commit.
    pub fn stage(&mut self, name: &str) -> PathBuf {
        if !self.files.iter().any(|f| f == name) {
            self.files.push(name.to_string());
        }
        self.staging.join(name)
    }

    /// Write the file `name` whole.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        let path = self.stage(name);
        std::fs::write(&path, bytes).with_context(|| format!("cannot write {}", self.dir.join(name).display()))
    }

    /// The files a plot wrote (full staged paths), registered for the commit.
    pub fn staged_plot(&mut self, files: &[PathBuf]) {
        for f in files {
            if let Some(name) = f.file_name() {
                let name = name.to_string_lossy().into_owned();
                if !self.files.contains(&name) {
                    self.files.push(name);
                }
            }
        }
    }

    /// Record the staged files in the folder's manifest, then move them into place. `set` names what kind of set
    /// this is (`simulate`, `lumped`, one analysis of one input): files an earlier set of the same kind wrote and
    /// this one does not (plots of an earlier `--plot` run, say) are stale, and are removed if they are still as
    /// that set wrote them (their hash says so). No output may replace one of `inputs`. The manifest is written
    /// before the renames, so a crash among them leaves files whose hashes disagree with it, never new files it
    /// does not know. Returns the final paths.
    pub fn commit(mut self, set: &str, command: &str, inputs: &[InputRecord]) -> Result<Vec<PathBuf>> {
        let mut hashes = Vec::new();
        for name in &self.files {
            let staged = self.staging.join(name);
            let bytes = std::fs::read(&staged).with_context(|| {
                format!("output {} was registered but never written", self.dir.join(name).display())
            })?;
            hashes.push((name.clone(), bytes.len(), sha256_hex(&bytes)));
        }
        let targets: Vec<PathBuf> =
            self.files.iter().map(|n| self.dir.join(n)).chain([self.dir.join(MANIFEST)]).collect();
        for input in inputs {
            let input_path = Path::new(&input.path);
            if let Some(t) = targets.iter().find(|t| same_file(t, input_path)) {
                anyhow::bail!(
                    "the output {} would replace the input {} ({}): choose another output folder",
                    t.display(),
                    input.path,
                    input.what
                );
            }
        }
        update_manifest(&self.dir, set, command, inputs, &hashes)?;
        let mut finals = Vec::new();
        for name in &self.files {
            let target = self.dir.join(name);
            std::fs::rename(self.staging.join(name), &target)
                .with_context(|| format!("cannot move {} into place", target.display()))?;
            finals.push(target);
        }
        self.committed = true;
        Ok(finals)
    }
}

/// Whether `a` (which may not exist yet) and `b` name the same file.
pub fn same_file(a: &Path, b: &Path) -> bool {
    let Ok(b) = b.canonicalize() else { return false };
    if let Ok(a) = a.canonicalize() {
        return a == b;
    }
    match (a.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p }), a.file_name()) {
        (Some(parent), Some(name)) => parent.canonicalize().map(|p| p.join(name) == b).unwrap_or(false),
        _ => false,
    }
}

/// Remove the staging folders of runs that were killed (their process is gone), so that a killed run's partial
/// set does not linger. Only where `/proc` tells which processes live.
fn remove_dead_staging(dir: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = name.strip_prefix(".sphygmo-staging-").and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        // On success the staging folder is empty; on failure it holds the partial set, which must not survive.
        let _ = std::fs::remove_dir_all(&self.staging);
        if self.created && !self.committed {
            // Only succeeds on an empty folder: nothing of anyone else's is removed.
            let _ = std::fs::remove_dir(&self.dir);
        }
    }
}

/// The command line as run, for the manifest.
pub fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// Record `files` (name, bytes, SHA-256) in `dir/manifest.json` as the set `set`: each file's entry says which
/// command wrote it, when, and from which inputs. Entries of other sets (other commands writing into the same
/// folder) are kept. Files of an earlier set of the same kind that this one does not rewrite are stale: removed
/// with their entries if unchanged since (same hash), else only their entries are dropped (the manifest no longer
/// vouches for them). An unreadable manifest is replaced, since it describes nothing reliably.
pub fn update_manifest(
    dir: &Path,
    set: &str,
    command: &str,
    inputs: &[InputRecord],
    files: &[(String, usize, String)],
) -> Result<()> {
    let path = dir.join(MANIFEST);
    let mut manifest: serde_json::Value = std::fs::read_to_string(&path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .filter(|v: &serde_json::Value| v.get("files").is_some_and(|f| f.is_object()))
        .unwrap_or_else(|| serde_json::json!({ "format": "sphygmo-manifest/1", "files": {} }));
    let written_at = utc_timestamp(std::time::SystemTime::now());
    let entries = manifest["files"].as_object_mut().expect("checked above");
    let stale: Vec<String> = entries
        .iter()
        .filter(|(name, e)| e.get("set").and_then(|s| s.as_str()) == Some(set) && !files.iter().any(|f| &f.0 == *name))
        .map(|(name, _)| name.clone())
        .collect();
    for name in stale {
        let recorded = entries.get(&name).and_then(|e| e.get("sha256")).and_then(|s| s.as_str()).map(str::to_string);
        let file = dir.join(&name);
        // Only plain names: a manifest edited to point outside the folder removes nothing.
        let plain = Path::new(&name).file_name().is_some_and(|f| f == name.as_str());
        if plain && std::fs::read(&file).ok().map(|b| sha256_hex(&b)) == recorded && recorded.is_some() {
            let _ = std::fs::remove_file(&file);
        }
        entries.remove(&name);
    }
    for (name, bytes, sha) in files {
        entries.insert(
            name.clone(),
            serde_json::json!({
                "set": set,
                "written_by": format!("sphygmo {}", env!("CARGO_PKG_VERSION")),
                "command": command,
                "written_at": written_at,
                "bytes": bytes,
                "sha256": sha,
                "inputs": inputs,
            }),
        );
    }
    let text = serde_json::to_string_pretty(&manifest)? + "\n";
    Ok(write_atomic(&path, text.as_bytes())?)
}

/// `time` as an ISO 8601 UTC timestamp (seconds), without a date-time dependency.
pub fn utc_timestamp(time: std::time::SystemTime) -> String {
    let secs = time.duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs() as i64).unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem % 3600 / 60, rem % 60)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_prefix_keeps_headers_plain() {
        assert_eq!(column_prefix("aortic root"), "aortic_root");
        assert_eq!(column_prefix("l,carotid \"x\""), "l_carotid__x_");
        assert_eq!(column_prefix("  "), "_");
        assert!(unique_prefixes(["a b", "a,b"]).is_err());
        assert_eq!(unique_prefixes(["root", "radial"]).unwrap(), vec!["root", "radial"]);
    }

    #[test]
    fn timestamps_are_civil_utc() {
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(951_782_400); // 2000-02-29 00:00:00
        assert_eq!(utc_timestamp(t), "2000-02-29T00:00:00Z");
        // `date -u -d @1797379199` and `@1000000000`.
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_797_379_199);
        assert_eq!(utc_timestamp(t), "2026-12-15T23:59:59Z");
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_000_000_000);
        assert_eq!(utc_timestamp(t), "2001-09-09T01:46:40Z");
    }

    #[test]
    fn sha256_of_abc() {
        assert_eq!(sha256_hex(b"abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    }

    #[test]
    fn a_set_appears_whole_or_not_at_all() {
        let dir = std::env::temp_dir().join(format!("sphygmo-outputset-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("a.csv"), "old").unwrap();
        {
            let mut set = OutputSet::prepare(&dir).unwrap();
            set.write("a.csv", b"new").unwrap();
            set.write("b.csv", b"new").unwrap();
            // Dropped without commit: the failure case.
        }
        assert_eq!(std::fs::read_to_string(dir.join("a.csv")).unwrap(), "old");
        assert!(!dir.join("b.csv").exists());
        let mut set = OutputSet::prepare(&dir).unwrap();
        set.write("a.csv", b"new").unwrap();
        set.write("b.csv", b"newer").unwrap();
        set.commit("test", "test", &[]).unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("a.csv")).unwrap(), "new");
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(MANIFEST)).unwrap()).unwrap();
        assert_eq!(manifest["files"]["b.csv"]["sha256"], sha256_hex(b"newer"));
        assert_eq!(manifest["files"]["a.csv"]["bytes"], 3);
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
            .collect();
        assert!(leftovers.is_empty(), "staging left behind");
        assert!(OutputSet::prepare(&dir.join("a.csv")).is_err(), "a file is not a folder");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
