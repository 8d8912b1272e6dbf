//! `sphygmo library build` keeping its folder whole, run as a user runs it: the network identified by content (an
//! edited network of the same name refused, a comment-only edit accepted), the build lock (a second build refused,
//! a killed build's lock taken over), a killed build resumed to the same runs as an uninterrupted one, run files cut
//! short or emptied run again, a corrupt header named and left alone, a version-1 library read but not resumed.
//!
//! Libraries are tiny: a 3-point-per-axis grid (60 kept points), a few runs (`--limit`) of the fast physics
//! (Poiseuille friction, elastic walls) to a loose steady state, about 2 s each.

mod common;
use common::*;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const SMALL: [&str; 10] =
    ["--space", "thesis", "--grid", "3", "--tolerance", "0.02", "--friction", "poiseuille", "--wall", "elastic"];

/// `library build --out DIR --limit K` on the small library, with `extra` arguments.
fn build(dir: &Path, limit: usize, extra: &[&str]) -> Output {
    let limit = limit.to_string();
    let mut args = vec!["library", "build", "--out", dir.to_str().unwrap(), "--limit", &limit];
    args.extend(SMALL);
    args.extend(extra);
    sphygmo(&args)
}

/// Exit code, not a panic (101), and the standard error.
fn failed_with(o: &Output, code: i32) -> String {
    let err = stderr(o);
    assert_ne!(o.status.code(), Some(101), "panicked: {err}");
    assert_eq!(o.status.code(), Some(code), "stdout: {}\nstderr: {err}", stdout(o));
    err
}

/// The run files of a library folder, by name, as JSON without their wall time (which differs between builds).
fn runs_without_wall_time(dir: &Path) -> Vec<(String, serde_json::Value)> {
    run_files(dir)
        .into_iter()
        .map(|path| {
            let mut v: serde_json::Value = serde_json::from_slice(&fs::read(&path).unwrap())
                .unwrap_or_else(|err| panic!("{}: {err}", path.display()));
            assert!(v["wall_s"].as_f64().is_some(), "{}", path.display());
            v.as_object_mut().unwrap().remove("wall_s");
            (path.file_name().unwrap().to_string_lossy().into_owned(), v)
        })
        .collect()
}

/// One run's radial beat as a waveform file `estimate` reads.
fn radial_waveform(run_file: &Path, out: &Path) {
    let run: serde_json::Value = serde_json::from_slice(&fs::read(run_file).unwrap()).unwrap();
    let dt = run["outcome"]["sample_interval_s"].as_f64().unwrap();
    let site = run["outcome"]["sites"].as_array().unwrap().iter().find(|s| s["site"] == "radial").unwrap();
    let p = site["pressure_mmhg"].as_array().unwrap();
    let mut csv = format!("# periodic_beat_s = {}\ntime_s,radial_pressure_mmhg\n", p.len() as f64 * dt);
    for (k, v) in p.iter().enumerate() {
        csv.push_str(&format!("{},{}\n", k as f64 * dt, v.as_f64().unwrap()));
    }
    fs::write(out, csv).unwrap();
}

/// A library folder's run files, in grid order (not the temporary files a killed build may leave).
fn run_files(lib: &Path) -> Vec<PathBuf> {
    let mut files: Vec<_> = match fs::read_dir(lib.join("runs")) {
        Ok(d) => d
            .map(|e| e.unwrap().path())
            .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.'))
            .collect(),
        Err(_) => Vec::new(),
    };
    files.sort();
    files
}

#[test]
fn an_edited_network_of_the_same_name_is_refused_and_a_comment_only_edit_is_accepted() {
    let tmp = temp_dir("library-network");
    let lib = tmp.join("lib");
    let o = build(&lib, 1, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let header = fs::read_to_string(lib.join("library.json")).unwrap();
    assert!(header.contains("\"version\": 2") && header.contains("\"network_hash\": \"fnv1a64:"), "{header}");
    let exported = stdout(&sphygmo(&["network", "export"]));
    let commented = tmp.join("commented.toml");
    fs::write(&commented, format!("# my copy, with a note\n\n{}\n# the end\n", exported.replace(" = ", "  =  ")))
        .unwrap();
    let edited = tmp.join("edited.toml");
    let edited_text = exported.replace("density_g_cm3 = 1.04", "density_g_cm3 = 1.05");
    assert_ne!(edited_text, exported);
    fs::write(&edited, edited_text).unwrap();

    // Comments and spacing: the same network, resumed.
    let o = build(&lib, 0, &["--network", commented.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("1 already run, 0 to run"), "{}", stdout(&o));
    // One number changed, the name kept: refused, saying it is the content that differs; nothing written.
    let o = build(&lib, 1, &["--network", edited.to_str().unwrap()]);
    let err = failed_with(&o, 1);
    assert!(
        err.contains("cannot resume")
            && err.contains("another network named \"Ozawa")
            && err.contains("content differs"),
        "{err}"
    );
    assert_eq!(fs::read_dir(lib.join("runs")).unwrap().count(), 1);
    assert_eq!(fs::read_to_string(lib.join("library.json")).unwrap(), header);
    assert!(!lib.join(".lock").exists(), "the lock is removed on an error too");

    // estimate and selftest are refused the edited network too; with the library's own network estimate runs.
    let wave = tmp.join("radial.csv");
    radial_waveform(&run_files(&lib)[0], &wave);
    let (l, w, e) = (lib.to_str().unwrap(), wave.to_str().unwrap(), edited.to_str().unwrap());
    let o = sphygmo(&["estimate", "--library", l, "--waveform", w, "--network", e]);
    let err = failed_with(&o, 1);
    assert!(err.contains("content differs") && err.contains("--network"), "{err}");
    let o = sphygmo(&["selftest", "--library", l, "--cases", "1", "--network", e]);
    let err = failed_with(&o, 1);
    assert!(err.contains("content differs"), "{err}");
    let c = commented.to_str().unwrap();
    let o = sphygmo(&["estimate", "--library", l, "--waveform", w, "--network", c]);
    // One run is too few for surrogates: whatever estimate says of that, it is not about the network.
    assert_ne!(o.status.code(), Some(101), "{}", stderr(&o));
    assert!(!stderr(&o).contains("content differs") && !stderr(&o).contains("built on"), "{}", stderr(&o));
}

#[test]
fn a_second_build_is_refused_while_the_lock_is_held_and_a_dead_builds_lock_is_taken_over() {
    let tmp = temp_dir("library-lock");
    let lib = tmp.join("lib");
    fs::create_dir_all(&lib).unwrap();
    let lock_path = lib.join(".lock");
    // Another build, played by this process: the OS lock held, its pid in the file.
    let lock = fs::OpenOptions::new().read(true).write(true).create(true).truncate(true).open(&lock_path).unwrap();
    lock.try_lock().expect("the lock is free");
    fs::write(&lock_path, format!("pid {}\nstarted 1700000000\n", std::process::id())).unwrap();
    let o = build(&lib, 0, &[]);
    let err = failed_with(&o, 1);
    assert!(
        err.contains("another library build is writing into")
            && err.contains(&format!("pid {}", std::process::id()))
            && err.contains(".lock"),
        "{err}"
    );
    assert!(!lib.join("library.json").exists(), "nothing is written under another build's lock");
    assert!(lock_path.exists(), "another build's lock file is not removed");
    drop(lock);

    // A build that died (kill -9) left its file behind, unlocked: taken over with a warning naming it.
    let dead = Command::new("true").spawn().unwrap();
    let dead_pid = dead.id();
    dead.wait_with_output().unwrap();
    fs::write(&lock_path, format!("pid {dead_pid}\nstarted 1700000000\n")).unwrap();
    let o = build(&lib, 0, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("took over the lock") && err.contains(&format!("pid {dead_pid}")), "{err}");
    assert!(lib.join("library.json").exists());
    assert!(!lock_path.exists(), "a finished build removes its lock file");
}

#[test]
fn a_killed_build_and_a_cut_run_file_resume_to_the_runs_of_an_uninterrupted_build() {
    let tmp = temp_dir("library-kill");
    let whole = tmp.join("whole");
    let o = build(&whole, 3, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let expected = runs_without_wall_time(&whole);
    assert_eq!(expected.len(), 3);

    // The same build, killed (SIGKILL) once its first run is written.
    let lib = tmp.join("lib");
    let l = lib.to_str().unwrap();
    let mut args = vec!["library", "build", "--out", l, "--limit", "3"];
    args.extend(SMALL);
    let mut child = Command::new(env!("CARGO_BIN_EXE_sphygmo"))
        .args(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while run_files(&lib).is_empty() {
        assert!(started.elapsed() < Duration::from_secs(120), "no run written");
        assert!(child.try_wait().unwrap().is_none(), "the build ended before its first run was written");
        std::thread::sleep(Duration::from_millis(20));
    }
    // While it runs, a second build into the folder is refused.
    let o = build(&lib, 3, &[]);
    let err = failed_with(&o, 1);
    assert!(err.contains("another library build is writing into") && err.contains(&format!("pid {}", child.id())));
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), None, "killed by a signal, not finished");
    assert!(lib.join(".lock").exists(), "a killed build cannot remove its lock file");
    let written = run_files(&lib).len();
    assert!((1..3).contains(&written), "{written} runs written before the kill");

    // The first run's file cut in half, as a crash of the machine (not of the process) might leave it.
    let first = run_files(&lib).remove(0);
    let bytes = fs::read(&first).unwrap();
    fs::write(&first, &bytes[..bytes.len() / 2]).unwrap();
    let first_name = first.file_name().unwrap().to_string_lossy().into_owned();

    // show says so, naming the file; the library has one whole run fewer.
    let o = sphygmo(&["library", "show", l]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains(&first_name) && stderr(&o).contains("is not a whole run"), "{}", stderr(&o));
    assert!(
        stdout(&o).contains(&format!("{} run, {} converged", written - 1, written - 1))
            && stdout(&o).contains(&format!("{} missing, 1 unreadable", 60 - written)),
        "{}",
        stdout(&o)
    );

    // Resumed: the dead build's lock taken over, the cut file run again with a warning naming it, and the rest of
    // the first three points run (they are the first three not yet run, in grid order).
    let o = build(&lib, 3 - (written - 1), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("took over the lock"), "{err}");
    assert!(err.contains(&first_name) && err.contains("is not a whole run") && err.contains("run again"), "{err}");
    assert!(stdout(&o).contains(&format!("{} already run", written - 1)), "{}", stdout(&o));
    assert!(stdout(&o).contains("3 run, 3 converged, 0 not steady, 0 failed, 57 missing, 0 unreadable"));
    // The same runs, to the last digit, as the uninterrupted build; no temporary file and no lock left behind.
    assert_eq!(runs_without_wall_time(&lib), expected);
    let left: Vec<_> = fs::read_dir(&lib)
        .unwrap()
        .chain(fs::read_dir(lib.join("runs")).unwrap())
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    assert_eq!(fs::read(whole.join("library.json")).unwrap(), fs::read(lib.join("library.json")).unwrap());
}

#[test]
fn an_empty_run_file_and_another_points_run_are_run_again() {
    let tmp = temp_dir("library-foreign");
    let lib = tmp.join("lib");
    let o = build(&lib, 2, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let expected = runs_without_wall_time(&lib);
    let files = run_files(&lib);
    // The second point's run copied over the first's file (a run of another point); the second's emptied.
    fs::copy(&files[1], &files[0]).unwrap();
    fs::write(&files[1], "").unwrap();
    let o = build(&lib, 2, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    let name = |k: usize| files[k].file_name().unwrap().to_string_lossy().into_owned();
    assert!(err.contains(&format!("{} holds the run of another point or library", name(0))), "{err}");
    assert!(err.contains(&format!("{} is empty", name(1))), "{err}");
    assert_eq!(runs_without_wall_time(&lib), expected);
}

#[test]
fn a_corrupt_header_is_named_and_left_as_it_is() {
    let tmp = temp_dir("library-header");
    let lib = tmp.join("lib");
    let o = build(&lib, 0, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let header = fs::read(lib.join("library.json")).unwrap();
    let l = lib.to_str().unwrap();
    for bad in [&header[..header.len() / 2], b"", b"\xff\x00 not json"] {
        fs::write(lib.join("library.json"), bad).unwrap();
        let o = build(&lib, 1, &[]);
        let err = failed_with(&o, 1);
        assert!(err.contains("library.json is not a library header") && err.contains("left as it is"), "{err}");
        assert_eq!(fs::read(lib.join("library.json")).unwrap(), bad, "the header is not overwritten");
        assert_eq!(fs::read_dir(lib.join("runs")).unwrap().count(), 0, "nothing is run");
        let o = sphygmo(&["library", "show", l]);
        let err = failed_with(&o, 1);
        assert!(err.contains("library.json is not a library header"), "{err}");
    }
    // A header of a version this sphygmo does not know.
    let mut v: serde_json::Value = serde_json::from_slice(&header).unwrap();
    v["version"] = 99.into();
    fs::write(lib.join("library.json"), serde_json::to_vec(&v).unwrap()).unwrap();
    let err = failed_with(&sphygmo(&["library", "show", l]), 1);
    assert!(err.contains("version 99"), "{err}");
}

#[test]
fn a_version_1_library_is_shown_but_not_resumed() {
    let tmp = temp_dir("library-v1");
    let lib = tmp.join("lib");
    let o = build(&lib, 1, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut v: serde_json::Value = serde_json::from_slice(&fs::read(lib.join("library.json")).unwrap()).unwrap();
    v["version"] = 1.into();
    v.as_object_mut().unwrap().remove("network_hash");
    let old = serde_json::to_vec_pretty(&v).unwrap();
    fs::write(lib.join("library.json"), &old).unwrap();
    // A version-1 library's runs did not record their library's identity either.
    for path in run_files(&lib) {
        let mut run: serde_json::Value = serde_json::from_slice(&fs::read(&path).unwrap()).unwrap();
        assert!(run.as_object_mut().unwrap().remove("library").is_some(), "a new run records its library");
        fs::write(&path, serde_json::to_vec(&run).unwrap()).unwrap();
    }
    let o = sphygmo(&["library", "show", lib.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("1 run, 1 converged") && stdout(&o).contains("not recorded (format version 1"));
    let o = build(&lib, 1, &[]);
    let err = failed_with(&o, 1);
    assert!(err.contains("older sphygmo (format version 1)") && err.contains("another folder"), "{err}");
    assert_eq!(fs::read(lib.join("library.json")).unwrap(), old);
    assert_eq!(fs::read_dir(lib.join("runs")).unwrap().count(), 1);
}

#[test]
fn a_new_library_is_not_mixed_into_a_folder_of_other_outputs() {
    let dir = temp_dir("library-foreign");
    fs::write(dir.join("waveforms.csv"), "time_s\n").unwrap();
    let err = failed_with(&build(&dir, 1, &[]), 1);
    assert!(err.contains("holds other files (waveforms.csv) and no library.json"), "{err}");
    assert!(!dir.join("library.json").exists() && !dir.join("runs").exists(), "something was written");
    fs::remove_dir_all(dir).ok();
}

/// The runs of a library folder's run files, by name, as bytes.
fn run_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
    run_files(dir)
        .into_iter()
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), fs::read(&p).unwrap()))
        .collect()
}

#[test]
fn four_shards_merged_are_the_unsharded_build_point_by_point() {
    let tmp = temp_dir("library-shards");
    // The unsharded build of the first four points, and four shards of one run each: shard K's first point is the
    // library's (K-1)-th (strided), so together they run the same four points.
    let whole = tmp.join("whole");
    let o = build(&whole, 4, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let shards: Vec<PathBuf> = (1..=4).map(|k| tmp.join(format!("shard-{k}"))).collect();
    for (k, dir) in shards.iter().enumerate() {
        let shard = format!("{}/4", k + 1);
        let o = build(dir, 1, &["--shard", &shard]);
        assert!(o.status.success(), "{}", stderr(&o));
        let said = stdout(&o);
        assert!(said.contains(&format!("shard {shard}, 15 of 60 points, 0 already run, 1 to run")), "{said}");
        let o = sphygmo(&["library", "show", dir.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stdout(&o).contains(&format!("shard {shard}: 15 of 60 points")), "{}", stdout(&o));
        assert!(stdout(&o).contains("library.parquet, current"), "{}", stdout(&o));
        assert!(stdout(&o).contains("1 run, 1 converged, 0 not steady, 0 failed, 14 missing"), "{}", stdout(&o));
    }
    // A shard folder resumed as another shard: refused, nothing run.
    let err = failed_with(&build(&shards[0], 1, &["--shard", "2/4"]), 1);
    assert!(err.contains("cannot resume") && err.contains("shard: shard 1/4 (this build: shard 2/4)"), "{err}");
    let err = failed_with(&build(&shards[0], 1, &["--shard", "5/4"]), 2);
    assert!(err.contains("5/4"), "{err}");

    // Merged without --partial: written, the 56 missing points named, exit 1.
    let merged = tmp.join("merged");
    let mut args = vec!["library", "merge", "--out", merged.to_str().unwrap()];
    args.extend(shards.iter().map(|s| s.to_str().unwrap()));
    let err = failed_with(&sphygmo(&args), 1);
    assert!(err.contains("56 of the library's 60 points are missing") && err.contains("--partial"), "{err}");
    assert!(merged.join("library.json").exists());
    // The merged run files are the shards' byte for byte, and the unsharded build's point by point (all but the
    // wall time); the header is the unsharded build's byte for byte.
    let mut from_shards: Vec<_> = shards.iter().flat_map(|s| run_bytes(s)).collect();
    from_shards.sort();
    assert_eq!(run_bytes(&merged), from_shards);
    assert_eq!(runs_without_wall_time(&merged), runs_without_wall_time(&whole));
    assert_eq!(runs_without_wall_time(&merged).len(), 4);
    assert_eq!(fs::read(merged.join("library.json")).unwrap(), fs::read(whole.join("library.json")).unwrap());
    let o = sphygmo(&["library", "show", merged.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("4 run, 4 converged, 0 not steady, 0 failed, 56 missing"), "{}", stdout(&o));
    let said = stdout(&o);
    assert!(!said.lines().any(|l| l.starts_with("shard")) && said.contains("library.parquet, current"), "{said}");
    // With --partial it succeeds (into a new folder); into a folder that is not empty it is refused.
    let partial = tmp.join("partial");
    let mut args = vec!["library", "merge", "--partial", "--out", partial.to_str().unwrap()];
    args.extend(shards.iter().map(|s| s.to_str().unwrap()));
    let o = sphygmo(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(run_bytes(&partial), from_shards);
    let err = failed_with(&sphygmo(&args), 1);
    assert!(err.contains("not an empty folder"), "{err}");
    // A folder given twice, or folders that overlap (a shard and the whole library): refused, nothing written.
    let twice = tmp.join("twice");
    let (s1, t, w) = (shards[0].to_str().unwrap(), twice.to_str().unwrap(), whole.to_str().unwrap());
    let err = failed_with(&sphygmo(&["library", "merge", "--out", t, s1, s1]), 1);
    assert!(err.contains("is given twice"), "{err}");
    let err = failed_with(&sphygmo(&["library", "merge", "--out", t, s1, w]), 1);
    assert!(err.contains("both hold grid point"), "{err}");
    assert!(!twice.exists());
    // A merged library is a whole one: a build resumes it.
    let o = build(&merged, 0, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("library ") && stdout(&o).contains("60 points, 4 already run"), "{}", stdout(&o));
}

/// `--perturb-others F`: recorded in the header (shown), each run's other parameters drawn from it; a resume with
/// another F, or without one, is refused naming the perturbation, and nothing is run.
#[test]
fn a_library_built_with_the_other_parameters_perturbed_records_it_and_refuses_another() {
    let tmp = temp_dir("library-perturbed");
    let dir = tmp.join("lib");
    let o = build(&dir, 1, &["--perturb-others", "0.1", "--perturb-seed", "7"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let header: serde_json::Value = serde_json::from_slice(&fs::read(dir.join("library.json")).unwrap()).unwrap();
    assert_eq!(header["perturb_others"], serde_json::json!({"fraction": 0.1, "seed": 7}), "{header}");
    let o = sphygmo(&["library", "show", dir.to_str().unwrap()]);
    assert!(
        stdout(&o).contains("other parameters: each run's drawn within ±10 % of nominal (seed 7"),
        "{}",
        stdout(&o)
    );
    let runs = run_files(&dir).len();
    for extra in [&["--perturb-others", "0.2", "--perturb-seed", "7"][..], &["--perturb-others", "0.1"][..], &[][..]] {
        let err = failed_with(&build(&dir, 2, extra), 1);
        assert!(
            err.contains("cannot resume") && err.contains("perturbation of the other parameters"),
            "{extra:?}: {err}"
        );
        assert_eq!(run_files(&dir).len(), runs, "{extra:?}: nothing run");
    }
}
