//! `sphygmo space` and `sphygmo lumped`, run as a user runs them.

mod common;
use common::*;

#[test]
fn space_keeps_only_physiological_points_and_writes_them_with_their_projections() {
    let dir = temp_dir("space");
    let csv = dir.join("kept.csv");
    let out = sphygmo(&["space", "--space", "thesis", "--grid", "2", "--out", csv.to_str().unwrap(), "--plot"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let kept: usize = text
        .split("kept ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no count in {text}"));
    assert!(text.contains(&format!("kept {kept} of 64 grid points")) && text.contains("s wall"), "{text}");
    let body = std::fs::read_to_string(&csv).unwrap();
    let mut lines = body.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        [
            "index",
            "hr_bpm",
            "elv_max_mmhg_ml",
            "edv_ml",
            "omega_percent",
            "cvp_mmhg",
            "svr_pru",
            "map_mmhg",
            "co_ml_s",
            "co_l_min",
            "stroke_volume_ml"
        ]
    );
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), kept);
    assert!(kept > 0);
    for r in &rows {
        assert!((50.0..=90.0).contains(&r[7]) && (50.0..=110.0).contains(&r[8]), "{r:?}");
        assert!([40.0, 110.0].contains(&r[1]) && [30.0, 60.0].contains(&r[4]) && [0.5, 2.0].contains(&r[6]), "{r:?}");
        // E_lv,max in mmHg/ml: the thesis's 1000 and 15000 dyn/cm⁵.
        assert!([1000.0, 15000.0].iter().any(|e| (r[2] * 1333.22 - e).abs() < 1e-6), "{r:?}");
        assert!((r[9] - r[8] * 0.06).abs() < 1e-4, "{r:?}");
    }
    for ext in ["png", "svg"] {
        let f = dir.join(format!("kept_projections.{ext}"));
        assert!(std::fs::metadata(&f).map(|m| m.len() > 1000).unwrap_or(false), "{} missing", f.display());
    }
    // Narrower criteria keep a subset.
    let out = sphygmo(&["space", "--space", "thesis", "--grid", "2", "--map-range", "60,80", "--co-range", "60,100"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let narrow: usize =
        String::from_utf8_lossy(&out.stdout).split("kept ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!(narrow <= kept);
    std::fs::remove_dir_all(dir).ok();
}

/// The default space is the physiological preset (issue #16): its corners and its screening, in the CSV; the thesis's
/// is `--space thesis`; --axis and --map-range override either; an unknown preset is refused naming both.
#[test]
fn the_default_space_is_the_physiological_preset_and_flags_override_it() {
    let dir = temp_dir("space-presets");
    let csv = dir.join("kept.csv");
    let out = sphygmo(&["space", "--grid", "2", "--out", csv.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(text.contains("space: physiological preset\n"), "{text}");
    let rows = |path: &std::path::Path| -> Vec<Vec<f64>> {
        let body = std::fs::read_to_string(path).unwrap();
        body.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect()
    };
    let physiological = rows(&csv);
    assert!(!physiological.is_empty(), "{text}");
    for r in &physiological {
        assert!((50.0..=140.0).contains(&r[7]) && (2.5..=9.0).contains(&r[9]), "MAP, CO in L/min: {r:?}");
        assert!([50.0, 200.0].contains(&r[3]) && [0.0, 20.0].contains(&r[5]) && [0.5, 2.5].contains(&r[6]), "{r:?}");
    }
    let out =
        sphygmo(&["space", "--space", "physiological", "--grid", "2", "--axis", "edv=60,180", "--map-range", "60,130"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("space: physiological preset, overridden"));
    let out = sphygmo(&["space", "--space", "thesis2", "--grid", "2"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("physiological") && stderr(&out).contains("thesis"), "{}", stderr(&out));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn space_refuses_bad_ranges_clearly() {
    for (args, expected) in [
        (vec!["space", "--map-range", "90,50"], "--map-range `90,50`: needs finite MIN < MAX"),
        (vec!["space", "--co-range", "50"], "--co-range `50` is not MIN,MAX"),
        (vec!["space", "--grid", "1"], "at least 2 points per axis"),
        (vec!["space", "--grid", "2", "--axis", "edv_ml=5,120"], "edv = 5 ml"),
        (vec!["space", "--axis", "heart=40,110"], "unknown parameter `heart`; the estimation parameters are hr (bpm)"),
        (vec!["space", "--grid", "2", "--axis", "hr_bpm=40,300"], "hr = 300 bpm"),
        (vec!["space", "--grid", "2", "--axis", "hr=40,300"], "hr = 300 bpm"),
        // Ω is in %: the old fraction is refused with the value to give.
        (vec!["space", "--axis", "omega=0.3,0.6"], "Ω is given in % of the cycle"),
        (vec!["space", "--axis", "elv_max=15,1"], "--axis elv_max `15,1`: needs finite MIN < MAX"),
        (vec!["space", "--plot"], "--plot needs --out FILE"),
    ] {
        let out = sphygmo(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let e = stderr(&out);
        assert!(e.contains(expected) && !e.contains("panicked"), "{args:?}: {e}");
    }
}

/// `--axis` takes the clinical names and units (elv_max in mmHg/ml, omega in %), the column names, and the old
/// `elv_max_dyn_cm5` in dyn/cm⁵: the same range by each name screens the same points.
#[test]
fn space_axes_take_clinical_names_and_the_old_name_in_its_unit() {
    let dir = temp_dir("space-axes");
    let kept = |tag: &str, axes: &[&str]| -> String {
        let csv = dir.join(format!("{tag}.csv"));
        let mut args = vec!["space", "--grid", "2", "--out", csv.to_str().unwrap()];
        for a in axes {
            args.extend(["--axis", a]);
        }
        let out = sphygmo(&args);
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(text.contains("elv_max_mmhg_ml") && text.contains("omega_percent"), "{text}");
        std::fs::read_to_string(csv).unwrap()
    };
    let new = kept("new", &["elv_max=6,9", "omega=35,45", "hr=60,80"]);
    let columns = kept("columns", &["elv_max_mmhg_ml=6,9", "omega_percent=35,45", "hr_bpm=60,80"]);
    let old = kept("old", &["elv_max_dyn_cm5=7999.32,11998.98", "omega_percent=35,45", "hr_bpm=60,80"]);
    assert_eq!(new, columns);
    let rows = |csv: &str| -> Vec<Vec<f64>> {
        csv.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect()
    };
    let (new, old) = (rows(&new), rows(&old));
    assert!(!new.is_empty() && new.len() == old.len(), "{new:?} {old:?}");
    for (a, b) in new.iter().zip(&old) {
        assert!([6.0, 9.0].iter().any(|e| (a[2] - e).abs() < 1e-12), "elv_max in mmHg/ml: {a:?}");
        assert!([35.0, 45.0].contains(&a[4]), "omega in %: {a:?}");
        assert!((a[2] - b[2]).abs() < 1e-9 && a[4] == b[4] && (a[7] - b[7]).abs() < 1e-3, "{a:?} {b:?}");
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn help_names_the_units() {
    let out = sphygmo(&["space", "--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    for unit in ["mmHg", "ml/s", "PRU", "mmHg/ml", "bpm", "% of the cycle", "elv_max_dyn_cm5 with MIN,MAX in dyn/cm⁵"]
    {
        assert!(text.contains(unit), "space --help lacks {unit}:\n{text}");
    }
    let out = sphygmo(&["lumped", "--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    for unit in ["mmHg", "(ml)", "PRU", "L/min", "bpm", "(ms)", "seconds"] {
        assert!(text.contains(unit), "lumped --help lacks {unit}:\n{text}");
    }
}

#[test]
fn lumped_reports_its_steady_state_and_the_reflex_answers_a_resistance_step() {
    let out = sphygmo(&["lumped"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("closed circulation: steady state") && text.contains("blood volume drift"), "{text}");
    let out = sphygmo(&["lumped", "--reduced-edv", "110", "--set", "pv=8"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("reduced circulation (EDV 110 ml"));

    let dir = temp_dir("lumped");
    let out = sphygmo(&[
        "lumped",
        "--baroreflex",
        "--step-svr=-30%@2s",
        "--duration",
        "15",
        "--out",
        dir.to_str().unwrap(),
        "--plot",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = std::fs::read_to_string(dir.join("transient.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    let first = &rows[0];
    let last = rows.last().unwrap();
    assert!(last[0] > 13.0 && last[0] < 15.0, "beats up to the duration: {last:?}");
    // After the step: resistance down by 30 % and partly back, heart rate up.
    assert!(last[9] < 0.8 * first[9] && last[9] > 0.7 * first[9], "SVR {} → {}", first[9], last[9]);
    assert!(last[1] > first[1] + 3.0, "HR {} → {}", first[1], last[1]);
    for f in ["steady_beat.csv", "steady_beat.png", "steady_beat.svg", "transient.png", "transient.svg"] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn lumped_refuses_bad_arguments_clearly() {
    for (args, expected) in [
        (vec!["lumped", "--step-svr", "30@2"], "the change needs a %"),
        (vec!["lumped", "--step-svr=-120%@2s"], "above -100 %"),
        (vec!["lumped", "--step-svr=-30%@20s", "--duration", "10"], "falls after the end of the 10 s run"),
        (vec!["lumped", "--reduced-edv", "10"], "zero-pressure volume 15 ml"),
        (vec!["lumped", "--duration", "0"], "--duration must lie in (0, 3600] s"),
        (vec!["lumped", "--set-point", "90"], "--set-point needs --baroreflex"),
        (vec!["lumped", "--plot"], "--plot needs --out"),
    ] {
        let out = sphygmo(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let e = stderr(&out);
        assert!(e.contains(expected) && !e.contains("panicked"), "{args:?}: {e}");
    }
}

/// The presets' full 4⁶ grids (release, about 7 s each on 2 cores; `cargo test --release -p sphygmo-cli --
/// --ignored`): the thesis's keeps exactly its 364 points (Section 4.4), the physiological one several times more.
#[test]
#[ignore]
fn the_thesis_preset_keeps_the_thesiss_364_points() {
    let count = |preset: &str| -> usize {
        let out = sphygmo(&["space", "--space", preset]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        text.split("kept ").nth(1).and_then(|s| s.split_whitespace().next()).and_then(|n| n.parse().ok()).unwrap()
    };
    assert_eq!(count("thesis"), 364);
    let physiological = count("physiological");
    assert!((700..=1000).contains(&physiological), "{physiological} kept of the physiological preset's 4096");
}

/// The thesis's 4096-point screening, timed (about 7 s in release on 2 cores; run with
/// `cargo test --release -p sphygmo-cli -- --ignored`).
#[test]
#[ignore]
fn the_full_grid_screens_in_under_30_seconds() {
    let started = std::time::Instant::now();
    let out = sphygmo(&["space"]);
    let wall = started.elapsed().as_secs_f64();
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}");
    assert!(text.contains("of 4096 grid points"));
    assert!(wall < 30.0, "{wall:.1} s");
}

#[test]
fn single_file_outputs_are_checked_before_the_work() {
    let dir = temp_dir("file-target");
    let out = sphygmo(&["space", "--grid", "2", "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("is a folder: give a file name"), "{}", stderr(&out));
    assert!(!stdout(&out).contains("kept"), "the screening ran before the refusal");
    let file = dir.join("a-file");
    std::fs::write(&file, "keep").unwrap();
    let yaml = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/openbf/single.yaml");
    let out = sphygmo(&["import", "openbf", yaml.to_str().unwrap(), "--out", file.join("x.toml").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("is a file, not a folder"), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn an_implausible_transient_or_an_endless_one_is_refused() {
    let out = sphygmo(&["lumped", "--step-svr=1e6%@1s", "--duration", "20"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("the transient became physically implausible"), "{}", stderr(&out));
    let out = sphygmo(&["lumped", "--baroreflex", "--duration", "1e9"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("--duration must lie in (0, 3600]"), "{}", stderr(&out));
}
