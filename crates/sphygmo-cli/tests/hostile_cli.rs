//! Inputs from the hostile-input reviews of issue #11, one per class, run as a user runs them: each must give a clear
//! error (exit 1, a message naming what is wrong) or a plain result, never a panic.

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(path)
}

fn refused(args: &[&str], needle: &str) {
    let out = sphygmo(args);
    let e = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{args:?}: {e}");
    assert!(!e.contains("panicked"), "{args:?}: {e}");
    assert!(e.contains(needle), "{args:?}: expected `{needle}` in: {e}");
}

#[test]
fn standard_output_that_cannot_be_written_is_an_error_not_a_panic() {
    if !Path::new("/dev/full").exists() {
        eprintln!("skipped: no /dev/full on this system");
        return;
    }
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sphygmo"))
        .args(["network", "export"])
        .stdout(Stdio::from(full))
        .output()
        .unwrap();
    let e = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{e}");
    assert!(e.contains("cannot write to standard output") && !e.contains("panicked"), "{e}");
    // A pipe closed by its reader (`sphygmo … | head -1`): a quiet end, as other tools do.
    let mut child = Command::new(env!("CARGO_BIN_EXE_sphygmo"))
        .args(["network", "show"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let e = stderr(&out);
    assert!(!e.contains("panicked"), "{e}");
    assert!(matches!(out.status.code(), Some(0) | Some(141)), "{:?}: {e}", out.status);
}

#[test]
fn a_heart_needs_a_driving_pressure() {
    let dir = temp_dir("hostile-venous");
    let y = std::fs::read_to_string(repo("tests/networks/y-bifurcation.toml")).unwrap();
    let path = dir.join("net.toml");
    std::fs::write(&path, y.replacen("venous_pressure_mmhg = 8.0", "venous_pressure_mmhg = 100.0", 1)).unwrap();
    let p = path.to_str().unwrap();
    refused(&["network", "check", p], "");
    let out = sphygmo(&["network", "check", p]);
    assert!(stdout(&out).contains("at least 1 mmHg below the reference pressure"), "{}", stdout(&out));
    refused(&["lumped", "--network", p], "at least 1 mmHg below");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_prescribed_inflow_must_carry_blood_in_and_cannot_take_heart_options() {
    let dir = temp_dir("hostile-inflow");
    let toml = dir.join("bif.toml");
    let out = sphygmo(&[
        "import",
        "openbf",
        repo("tests/openbf/bifurcation.yaml").to_str().unwrap(),
        "--out",
        toml.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&toml).unwrap();
    let line = text.lines().find(|l| l.starts_with("flow_ml_s")).expect("an inflow");
    let negative: Vec<String> = line
        .trim_start_matches("flow_ml_s = [")
        .trim_end_matches(']')
        .split(',')
        .map(|v| format!("{}", -v.trim().parse::<f64>().unwrap().abs() - 1.0))
        .collect();
    let bad = dir.join("negative.toml");
    std::fs::write(&bad, text.replace(line, &format!("flow_ml_s = [{}]", negative.join(", ")))).unwrap();
    let out = sphygmo(&["network", "check", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stdout(&out).contains("a root inflow must carry blood into the tree"), "{}", stdout(&out));
    let t = toml.to_str().unwrap();
    refused(&["simulate", "--network", t, "--baroreflex"], "--baroreflex needs a network driven by a [heart]");
    refused(&["simulate", "--network", t, "--reduced"], "--reduced needs a network driven by a [heart]");
    refused(&["simulate", "--network", t, "--set-point", "90"], "--set-point needs --baroreflex");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn run_controls_outside_their_ranges_are_refused_before_the_run() {
    let yaml = repo("tests/openbf/single.yaml");
    let y = yaml.to_str().unwrap();
    refused(&["benchmark", "run", y, "--cfl", "0"], "the CFL factor must lie in [0.01, 1]");
    refused(&["benchmark", "run", y, "--cfl", "1.5"], "the CFL factor must lie in [0.01, 1]");
    refused(&["benchmark", "run", y, "--max-cycles", "0"], "--max-cycles must lie in 1..=10000");
    refused(&["benchmark", "run", y, "--tolerance=-1"], "--tolerance must lie in (0, 1)");
    refused(&["simulate", "--cfl", "1e-9"], "--cfl must lie in [0.01, 1]");
    refused(&["lumped", "--step-ms", "10"], "--step-ms must lie in [0.01, 2] ms");
    refused(&["lumped", "--step-ms", "1e-6"], "--step-ms must lie in [0.01, 2] ms");
    refused(&["lumped", "--baroreflex", "--set-point", "1e308"], "--set-point must lie in [20, 200] mmHg");
}

#[test]
fn sites_that_would_share_columns_are_refused_by_validation() {
    let dir = temp_dir("hostile-sites");
    let y = std::fs::read_to_string(repo("tests/networks/y-bifurcation.toml")).unwrap();
    for (extra, needle) in [
        ("[[site]]\nname = \"ro ot\"\nsegment = 2\nfraction = 0.5\n[[site]]\nname = \"ro,ot\"\nsegment = 3\nfraction = 0.5\n", "the same columns"),
        ("[[site]]\nname = \"lv\"\nsegment = 2\nfraction = 0.5\n", "use for their own"),
    ] {
        let path = dir.join("net.toml");
        std::fs::write(&path, format!("{y}\n{extra}")).unwrap();
        let out = sphygmo(&["network", "check", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(1), "{extra}");
        let text = stdout(&out) + &stderr(&out);
        assert!(text.contains("would be written as") && text.contains(needle), "{text}");
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn an_inflow_that_stops_in_diastole_runs() {
    // At rest at exactly zero gauge pressure (openBF's Pext = Pout = 0) the junction's Newton iteration once asked
    // for a step below round-off and reported "no solution".
    let dir = temp_dir("hostile-zero-diastole");
    let toml = dir.join("bif.toml");
    let yaml = repo("tests/openbf/bifurcation.yaml");
    assert!(sphygmo(&["import", "openbf", yaml.to_str().unwrap(), "--out", toml.to_str().unwrap()]).status.success());
    let text = std::fs::read_to_string(&toml).unwrap();
    let line = text.lines().find(|l| l.starts_with("flow_ml_s")).unwrap().to_string();
    let n = line.matches(',').count() + 1;
    let mut flows = vec!["0.0".to_string(); n];
    flows[1] = "20.0".into();
    std::fs::write(&toml, text.replace(&line, &format!("flow_ml_s = [{}]", flows.join(", ")))).unwrap();
    let out = sphygmo(&["simulate", "--network", toml.to_str().unwrap(), "--beats", "3", "--allow-unconverged"]);
    assert!(out.status.success(), "{}", stderr(&out));
    std::fs::remove_dir_all(dir).ok();
}

/// The hold-out self-test's and the calibration's noise, drift and perturbation: refused by the parser (clap's
/// usage error, exit 2) with the range named, before any library is read.
#[test]
fn holdout_noise_drift_and_perturbation_outside_their_ranges_are_refused() {
    let usage = |args: &[&str], needle: &str| {
        let out = sphygmo(args);
        let e = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{args:?}: {e}");
        assert!(e.contains(needle), "{args:?}: expected `{needle}` in: {e}");
    };
    let lib = ["selftest", "--library", "/nonexistent"];
    let with =
        |extra: &[&'static str]| -> Vec<&'static str> { lib.iter().copied().chain(extra.iter().copied()).collect() };
    usage(&with(&["--noise-percent=-1"]), "the noise (% of the pulse pressure) must be a finite number in [0, 50]");
    usage(&with(&["--noise-percent", "NaN"]), "must be a finite number in [0, 50], got NaN");
    usage(&with(&["--noise-percent", "lots"]), "`lots` is not a number");
    usage(&with(&["--drift-mmhg=-0.5"]), "the drift (mmHg) must be a finite number in [0, 100]");
    usage(&with(&["--drift-mmhg", "inf"]), "the drift (mmHg) must be a finite number in [0, 100], got inf");
    usage(&with(&["--perturb-others", "1.5"]), "the perturbation fraction F must be a finite number in [0, 1]");
    usage(&with(&["--perturb-others", "NaN"]), "the perturbation fraction F must be a finite number in [0, 1]");
    usage(&with(&["--perturb-others=-0.1"]), "the perturbation fraction F must be a finite number in [0, 1]");
    usage(&["library", "calibrate", "--library", "/nonexistent", "--perturb-others", "2"], "fraction F must be");
    usage(&["library", "build", "--out", "/nonexistent", "--perturb-others", "1.01"], "fraction F must be");
}
