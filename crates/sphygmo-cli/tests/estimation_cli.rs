//! `sphygmo library`, `estimate` and `selftest`, run as a user runs them. The physics runs are few and use the fast
//! physics (Poiseuille friction, elastic walls); the estimation runs on the library's quadratic test model, written here.

mod common;
use common::*;

use std::path::Path;
use std::process::Output;

fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

const FAST: [&str; 4] = ["--friction", "poiseuille", "--wall", "elastic"];

#[test]
fn a_library_build_writes_its_runs_resumes_and_refuses_other_options() {
    let dir = temp_dir("library");
    let out_dir = dir.join("lib");
    let d = out_dir.to_str().unwrap();
    let mut args = vec!["library", "build", "--out", d, "--grid", "3", "--limit", "2", "--tolerance", "0.02"];
    args.extend(FAST);
    let o = sphygmo(&args);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    assert!(stdout.contains("ran 2 point(s)") && stdout.contains("0 failed"), "{stdout}");
    assert!(out_dir.join("library.json").exists());
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("manifest.json")).unwrap()).unwrap();
    let header = std::fs::read(out_dir.join("library.json")).unwrap();
    assert_eq!(manifest["files"]["library.json"]["bytes"], header.len(), "the manifest records the header");
    assert_eq!(manifest["files"]["library.json"]["inputs"][0]["what"], "network");
    let runs: Vec<_> = std::fs::read_dir(out_dir.join("runs")).unwrap().collect();
    assert_eq!(runs.len(), 2);
    // Resumed: the two are kept, one more is run.
    let points: usize = stdout
        .split("library ")
        .nth(1)
        .and_then(|s| s.split(": ").nth(1))
        .and_then(|s| s.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no point count in {stdout}"));
    assert!(points > 3, "{stdout}");
    args[7] = "1"; // --limit 1
    let o = sphygmo(&args);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    assert!(stdout.contains(&format!("2 already run, 1 to run (of {} remaining)", points - 2)), "{stdout}");
    assert_eq!(std::fs::read_dir(out_dir.join("runs")).unwrap().count(), 3);
    // Other physics: refused, naming the difference.
    let mut other = args.clone();
    let last = other.len() - 1;
    other[last] = "viscoelastic";
    let o = sphygmo(&other);
    assert!(!o.status.success());
    assert!(text(&o).1.contains("cannot resume") && text(&o).1.contains("physics"), "{}", text(&o).1);
    let o = sphygmo(&["library", "show", d]);
    assert!(o.status.success());
    assert!(
        text(&o).0.contains(&format!("3 run, 3 converged, 0 not steady, 0 failed, {} missing", points - 3)),
        "{}",
        text(&o).0
    );
    let o = sphygmo(&["library", "show", dir.to_str().unwrap()]);
    assert!(!o.status.success() && text(&o).1.contains("library build"), "{}", text(&o).1);
}

/// The library's quadratic test model (features whose inversion is known), written to disk as a build would.
fn write_synthetic_library(dir: &Path) {
    let library = sphygmo::estimate::test_model::quadratic_library(200, 3);
    std::fs::create_dir_all(dir.join("runs")).unwrap();
    std::fs::write(dir.join("library.json"), serde_json::to_string(&library.header).unwrap()).unwrap();
    for run in &library.runs {
        std::fs::write(
            dir.join("runs").join(format!("point-{:04}.json", run.index)),
            serde_json::to_string(run).unwrap(),
        )
        .unwrap();
    }
}

/// `library show` takes `--library DIR`, as `estimate` and `selftest` do, or the folder positionally as before, and
/// prints the space in clinical units. A header as older sphygmos wrote it still loads: the stored names and units
/// are the same (`elv_max_dyn_cm5` in dyn/cm⁵, `omega` a fraction of the cycle: a file format, not what a user
/// types), and a version-1 header (no network hash) is shown with the same space.
#[test]
fn library_show_takes_the_library_flag_and_reads_an_old_header_in_clinical_units() {
    let dir = temp_dir("library-show");
    let lib = dir.join("lib");
    write_synthetic_library(&lib);
    let l = lib.to_str().unwrap();
    let flag = sphygmo(&["library", "show", "--library", l]);
    let positional = sphygmo(&["library", "show", l]);
    assert!(flag.status.success(), "{}", text(&flag).1);
    assert_eq!(flag.stdout, positional.stdout);
    let space = "space: hr 40–110 bpm, elv_max 0.750064–11.250956 mmHg/ml, edv 30–120 ml, omega 30–60 %, cvp 0–30 \
                 mmHg, svr 0.5–2 PRU; 4 points per axis";
    assert!(text(&flag).0.contains(space), "{}", text(&flag).0);
    assert!(text(&flag).0.contains("CO 50–110 ml/s (the thesis preset)"), "{}", text(&flag).0);
    let both = sphygmo(&["library", "show", "--library", l, l]);
    assert_eq!(both.status.code(), Some(2), "{}", text(&both).1);
    // The header as stored, by the names it has always had.
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(lib.join("library.json")).unwrap()).unwrap();
    let axes: Vec<&str> = v["ranges"].as_array().unwrap().iter().map(|r| r["axis"].as_str().unwrap()).collect();
    assert_eq!(axes, ["hr_bpm", "elv_max_dyn_cm5", "edv_ml", "omega", "cvp_mmhg", "svr_pru"]);
    assert_eq!((v["ranges"][1]["max"].as_f64(), v["ranges"][3]["max"].as_f64()), (Some(15000.0), Some(0.6)));
    let point = &v["points"][0]["point"];
    assert!(point["elv_max_dyn_cm5"].as_f64().unwrap() >= 1000.0 && point["omega"].as_f64().unwrap() < 1.0);
    // Version 1, as the first libraries were written.
    v["version"] = 1.into();
    v.as_object_mut().unwrap().remove("network_hash");
    std::fs::write(lib.join("library.json"), serde_json::to_vec_pretty(&v).unwrap()).unwrap();
    let old = sphygmo(&["library", "show", "--library", l]);
    assert!(old.status.success(), "{}", text(&old).1);
    assert!(text(&old).0.contains(space) && text(&old).0.contains("format version 1"), "{}", text(&old).0);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn estimate_and_selftest_run_on_a_library_and_report_clearly() {
    let dir = temp_dir("estimate");
    let lib = dir.join("lib");
    write_synthetic_library(&lib);
    let l = lib.to_str().unwrap();
    // A measured pulse: the reduced model's radial pressure.
    let sim = dir.join("sim");
    let mut args = vec!["simulate", "--reduced", "--set", "edv=100", "--set", "cvp=5", "--out", sim.to_str().unwrap()];
    args.extend(FAST);
    let o = sphygmo(&args);
    assert!(o.status.success(), "{}", text(&o).1);
    let wave = sim.join("waveforms.csv");
    let w = wave.to_str().unwrap();
    let o = sphygmo(&["estimate", "--library", l, "--waveform", w, "--site", "radial"]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    for needle in [
        "heart rate",
        "end-diastolic volume EDV",
        "systemic vascular resistance SVR",
        "misfit (5.1)",
        "90 % credible interval",
        "bpm (from the measured period)",
        "(fixed at the measured period's)",
        "check: the model re-run at the estimate",
        "% RMS; the surrogates' leave-one-out error",
    ] {
        assert!(stdout.contains(needle), "{needle}: {stdout}");
    }
    // The quadratic test model is no model of the pulse: re-run at its estimate, the model misses it.
    assert!(stderr.contains("the model re-run at the estimate misses the measured features"), "{stderr}");
    let o = sphygmo(&["estimate", "--library", l, "--waveform", w, "--fix", "cvp=5,hr=72", "--json", "--no-check"]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["parameters"]["cvp"]["value"], 5.0);
    assert_eq!(v["parameters"]["hr"]["fixed"], true);
    assert!(v["misfit"].as_f64().unwrap().is_finite());
    // Issue #16: each free parameter carries its posterior median and 90 % interval in its own unit, and a
    // verdict; a fixed one carries none.
    for (name, p) in v["parameters"].as_object().unwrap() {
        if p["fixed"] == true {
            assert!(p.get("median").is_none() && p.get("verdict").is_none(), "{name}: {p}");
            continue;
        }
        let (lo, median, hi) =
            (p["lo90"].as_f64().unwrap(), p["median"].as_f64().unwrap(), p["hi90"].as_f64().unwrap());
        assert!(lo <= median && median <= hi && lo < hi, "{name}: {p}");
        let verdict = p["verdict"].as_str().unwrap();
        assert!(["determined", "weakly_determined", "not_determined"].contains(&verdict), "{name}: {p}");
    }
    assert_eq!(v["posterior"]["free"].as_array().unwrap().len(), 4, "{}", v["posterior"]);
    assert_eq!(v["posterior"]["correlation"].as_array().unwrap().len(), 4);
    assert!(warning_kinds(&stdout).contains(&"no_discrepancy".to_string()), "{stdout}");
    let o = sphygmo(&["estimate", "--library", l, "--waveform", w, "--fix", "cvp=5,hr=72", "--json", "--no-intervals"]);
    let bare: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap();
    assert!(bare["parameters"]["edv"].get("median").is_none() && bare["posterior"].is_null(), "{bare}");
    assert_eq!(bare["parameters"]["edv"]["value"], v["parameters"]["edv"]["value"], "the point estimate is the same");
    // Ω in %, Elv,max in mmHg/ml, in and out; the old elv_max_dyn_cm5 in dyn/cm⁵; a fraction for Ω refused.
    assert_eq!(v["parameters"]["omega"]["unit"], "%");
    assert_eq!(v["parameters"]["elv_max"]["unit"], "mmHg/ml");
    let omega = v["parameters"]["omega"]["value"].as_f64().unwrap();
    assert!((30.0..=60.0).contains(&omega), "Ω in % of the cycle: {omega}");
    let fixed = |fix: &str| -> serde_json::Value {
        let o = sphygmo(&["estimate", "--library", l, "--waveform", w, "--fix", fix, "--json", "--no-check"]);
        assert!(o.status.success(), "{fix}: {}", text(&o).1);
        serde_json::from_str(&text(&o).0).unwrap()
    };
    let v = fixed("omega=45,elv_max=6");
    assert!((v["parameters"]["omega"]["value"].as_f64().unwrap() - 45.0).abs() < 1e-9, "{}", v["parameters"]);
    assert!((v["parameters"]["elv_max"]["value"].as_f64().unwrap() - 6.0).abs() < 1e-9);
    let old = fixed("omega_percent=45,elv_max_dyn_cm5=7999.32");
    assert!((old["parameters"]["omega"]["value"].as_f64().unwrap() - 45.0).abs() < 1e-9, "{}", old["parameters"]);
    assert!((old["parameters"]["elv_max"]["value"].as_f64().unwrap() - 6.0).abs() < 1e-9);
    let o = sphygmo(&["estimate", "--library", l, "--waveform", w, "--fix", "omega=0.45"]);
    assert!(!o.status.success() && text(&o).1.contains("Ω is given in % of the cycle"), "{}", text(&o).1);
    // Non-dimensionalized: twice the model's wave speed at its height.
    let o = sphygmo(&[
        "estimate",
        "--library",
        l,
        "--waveform",
        w,
        "--wave-speed-cm-s",
        "924",
        "--height-cm",
        "165",
        "--no-check",
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(text(&o).0.contains("moved to the model's scale"));
    // Clear errors.
    let o = sphygmo(&["estimate", "--library", l, "--waveform", w, "--fix", "heart=70"]);
    assert!(!o.status.success() && text(&o).1.contains("unknown parameter `heart`"), "{}", text(&o).1);
    let o = sphygmo(&["estimate", "--library", l, "--waveform", w, "--site", "carotid"]);
    assert!(!o.status.success() && text(&o).1.contains("no converged run"), "{}", text(&o).1);
    let o = sphygmo(&["estimate", "--library", l, "--waveform", w, "--features", "mean,bogus"]);
    assert!(!o.status.success() && text(&o).1.contains("unknown feature `bogus`"), "{}", text(&o).1);
    let o = sphygmo(&["estimate", "--library", l, "--waveform", w, "--wave-speed-cm-s", "500"]);
    assert!(!o.status.success() && text(&o).1.contains("go together"), "{}", text(&o).1);
    // The self-test on one random case, with CVP fixed: a table with the thesis's row beside it.
    let o = sphygmo(&["selftest", "--library", l, "--cases", "1", "--fix", "cvp"]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stdout.contains("Table 4.13") && stdout.contains("mean") && stdout.contains("surrogate accuracy"),
        "{stdout}"
    );
    // Its JSON in clinical units, by the column names.
    let o = sphygmo(&["selftest", "--library", l, "--cases", "1", "--fix", "cvp_mmhg", "--json"]);
    assert!(o.status.success(), "{}", text(&o).1);
    let v: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap();
    let names = ["hr_bpm", "elv_max_mmhg_ml", "edv_ml", "omega_percent", "cvp_mmhg", "svr_pru"];
    assert_eq!(v["parameters"], serde_json::json!(names));
    assert_eq!(v["fixed"], serde_json::json!(["cvp"]));
    let truth = &v["cases"][0]["truth"];
    assert!((0.75..=11.26).contains(&truth["elv_max_mmhg_ml"].as_f64().unwrap()), "{truth}");
    assert!((30.0..=60.0).contains(&truth["omega_percent"].as_f64().unwrap()), "{truth}");
}

/// A radial-like pulse (mmHg) at 75 bpm: `pressure(t)` for t in s. `irregular` alternates 0.5 s and 1.2 s beats.
fn pulse_at(t: f64, irregular: bool) -> f64 {
    let (mut start, mut k, mut period) = (0.0, 0usize, 0.8);
    if irregular {
        loop {
            period = if k % 2 == 0 { 0.5 } else { 1.2 };
            if t < start + period {
                break;
            }
            start += period;
            k += 1;
        }
    } else {
        start = (t / period).floor() * period;
    }
    let tau = t - start;
    let f = 0.3 * period / 0.8;
    if tau < f {
        80.0 + 40.0 * (std::f64::consts::PI * tau / f).sin().powf(1.5)
    } else {
        80.0 + 10.0 * (-(tau - f) / 0.3).exp()
    }
}

/// A CSV of 8 s at 1 kHz: `time_s` (× `time_scale`) and `radial_pressure_mmhg` = `map(pressure)`.
fn pulse_csv(
    dir: &Path,
    name: &str,
    time_scale: f64,
    mut map: impl FnMut(f64, usize) -> f64,
    irregular: bool,
) -> String {
    let mut s = String::from("time_s,radial_pressure_mmhg\n");
    for i in 0..8000 {
        let t = i as f64 * 1e-3;
        s.push_str(&format!("{:.6},{:.5}\n", t * time_scale, map(pulse_at(t, irregular), i)));
    }
    let path = dir.join(name);
    std::fs::write(&path, s).unwrap();
    path.to_str().unwrap().to_string()
}

/// A library whose surrogates reproduce exactly (quadratics) and whose runs' features equal the features of the
/// clean pulse of `pulse_csv` at the centre of the space: that pulse is matched there with no warning.
fn write_matching_library(dir: &Path, clean: &str) {
    use sphygmo::analysis::features::{extract_features, FeatureOptions};
    let text = std::fs::read_to_string(clean).unwrap();
    let p: Vec<f64> = text.lines().skip(1).map(|l| l.split(',').nth(1).unwrap().parse().unwrap()).collect();
    let m = extract_features(&p, 1e-3, &FeatureOptions::default()).unwrap().mean;
    let mut library = sphygmo::estimate::test_model::quadratic_library(200, 3);
    let space = library.header.space();
    let centre = sphygmo::estimate::test_model::quadratic_features(&[0.5; 6]);
    for run in &mut library.runs {
        let q = sphygmo::estimate::test_model::quadratic_features(&space.dimensionless(&run.point));
        if let sphygmo::estimate::library::RunOutcome::Ran { sites, .. } = &mut run.outcome {
            let f = sites[0].features.as_mut().unwrap();
            // Each feature scaled by a constant: still a quadratic of the point.
            f.mean = m.mean * q.mean / centre.mean;
            f.systolic = m.systolic * q.systolic / centre.systolic;
            f.pulse_pressure = m.pulse_pressure * q.pulse_pressure / centre.pulse_pressure;
            f.diastolic = f.systolic - f.pulse_pressure;
            f.max_dpdt = m.max_dpdt * q.max_dpdt / centre.max_dpdt;
            f.time_to_peak_s = m.time_to_peak_s * q.time_to_peak_s / centre.time_to_peak_s;
            f.period_s = m.period_s * q.period_s / centre.period_s;
        }
    }
    std::fs::create_dir_all(dir.join("runs")).unwrap();
    std::fs::write(dir.join("library.json"), serde_json::to_string(&library.header).unwrap()).unwrap();
    for run in &library.runs {
        std::fs::write(
            dir.join("runs").join(format!("point-{:04}.json", run.index)),
            serde_json::to_string(run).unwrap(),
        )
        .unwrap();
    }
}

/// Run `estimate`; check the exit code and that nothing panicked; return (stdout, stderr).
fn estimate_exits(args: &[&str], code: i32) -> (String, String) {
    let mut all = vec!["estimate"];
    all.extend(args);
    let o = sphygmo(&all);
    let (out, err) = text(&o);
    assert_ne!(o.status.code(), Some(101), "{args:?} panicked: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert_eq!(o.status.code(), Some(code), "{args:?}: stdout {out}\nstderr {err}");
    (out, err)
}

fn warning_kinds(json: &str) -> Vec<String> {
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    v["warnings"].as_array().unwrap().iter().map(|w| w["kind"].as_str().unwrap().to_string()).collect()
}

#[test]
fn estimate_refuses_wrong_units_and_warns_on_untrustworthy_estimates() {
    let dir = temp_dir("estimate-guards");
    let clean = pulse_csv(&dir, "clean.csv", 1.0, |p, _| p, false);
    let lib = dir.join("lib");
    write_matching_library(&lib, &clean);
    let l = lib.to_str().unwrap();

    // The clean pulse: matched at the centre, no warning, so --strict exits 0; the JSON keeps its shape. (The
    // check is skipped: the quadratic test model is not the model the check re-runs.)
    let (out, err) = estimate_exits(
        &["--library", l, "--waveform", &clean, "--json", "--strict", "--no-check", "--no-intervals"],
        0,
    );
    assert!(!err.contains("warning"), "{err}");
    assert_eq!(warning_kinds(&out), Vec::<String>::new());
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["check"], serde_json::Value::Null);
    // The heart rate read from the 75 bpm pulse's period and held there.
    let hr = v["parameters"]["hr"]["value"].as_f64().unwrap();
    assert!((hr - 75.0).abs() < 0.5, "hr {hr} from the 0.8 s period");
    assert_eq!(v["parameters"]["hr"]["unit"], "bpm");
    assert_eq!(v["parameters"]["hr"]["fixed"], true);
    assert_eq!(v["hr_from_period"].as_f64(), Some(hr));
    let (out, _) = estimate_exits(&["--library", l, "--waveform", &clean, "--no-check"], 0);
    assert!(out.contains("HR 75.0 bpm (from the measured period)"), "{out}");
    // --free-hr: estimated with the others (at the centre of 40–110 bpm, where the library matches this pulse).
    let (out, _) = estimate_exits(&["--library", l, "--waveform", &clean, "--json", "--free-hr", "--no-check"], 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let hr = v["parameters"]["hr"]["value"].as_f64().unwrap();
    assert!((hr - 75.0).abs() < 0.5 && v["parameters"]["hr"]["fixed"] == false, "{}", v["parameters"]);
    assert_eq!(v["hr_from_period"], serde_json::Value::Null);

    // Refused, exit 1: time in ms, pressure in kPa, a negative pulse.
    let ms = pulse_csv(&dir, "ms.csv", 1000.0, |p, _| p, false);
    let (_, err) = estimate_exits(&["--library", l, "--waveform", &ms], 1);
    assert!(err.contains("milliseconds") && err.contains("divide it by 1000"), "{err}");
    let kpa = pulse_csv(&dir, "kpa.csv", 1.0, |p, _| p / 7.50062, false);
    let (_, err) = estimate_exits(&["--library", l, "--waveform", &kpa], 1);
    assert!(err.contains("looks like kPa") && err.contains("80.0–120.0 mmHg"), "{err}");
    let neg = pulse_csv(&dir, "neg.csv", 1.0, |p, _| -p - 80.0, false);
    let (_, err) = estimate_exits(&["--library", l, "--waveform", &neg], 1);
    assert!(err.contains("-200.000") && err.contains("positive"), "{err}");

    // Warned: features outside the library's range (a pulse 1.5 times as high) — exit 0, or 2 with --strict.
    let high = pulse_csv(&dir, "high.csv", 1.0, |p, _| 1.5 * p, false);
    let (out, err) = estimate_exits(&["--library", l, "--waveform", &high, "--no-check"], 0);
    assert!(err.contains("warning: the measured mean_mmhg") && err.contains("outside the library's range"), "{err}");
    assert!(out.contains("warning(s) on standard error"), "{out}");
    let (out, err) = estimate_exits(&["--library", l, "--waveform", &high, "--json", "--strict"], 2);
    let kinds = warning_kinds(&out);
    assert!(kinds.contains(&"feature_outside_library".to_string()), "{kinds:?}");
    assert!(kinds.contains(&"misfit_above_surrogate_error".to_string()), "{kinds:?}");
    assert!(kinds.contains(&"parameter_on_bound".to_string()), "{kinds:?}");
    for feature in ["mean_mmhg", "systolic_mmhg"] {
        assert!(err.contains(&format!("the measured {feature}")), "{feature} named: {err}");
    }
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["parameters"]["svr"]["value"].as_f64().unwrap().is_finite(), "the estimate is still printed");
    // Checked (the default): the model re-run at the estimate, per feature, against the measurement; the quadratic
    // test model's surrogates are exact (leave-one-out error ~0), the model's features are not its.
    let check = &v["check"];
    let names: Vec<&str> = check["features"].as_array().unwrap().iter().map(|f| f["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        ["mean_mmhg", "systolic_mmhg", "pulse_pressure_mmhg", "max_dpdt_mmhg_s", "time_to_peak_s", "period_s"]
    );
    for f in check["features"].as_array().unwrap() {
        let (m, r, rel) =
            (f["measured"].as_f64().unwrap(), f["resimulated"].as_f64().unwrap(), f["relative"].as_f64().unwrap());
        assert!((rel - (r - m) / m).abs() < 1e-12, "{f}");
    }
    let (rms, surrogate) = (check["rms"].as_f64().unwrap(), check["surrogate_rms"].as_f64().unwrap());
    assert!(rms > 3.0 * surrogate, "rms {rms}, surrogate {surrogate}");
    assert!(kinds.contains(&"residual_above_surrogate_error".to_string()), "{kinds:?}");

    // Noise and unstable beats.
    let mut state = 7u64;
    let noise = pulse_csv(
        &dir,
        "noise.csv",
        1.0,
        move |_, _| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            80.0 + 20.0 * ((state >> 11) as f64 / (1u64 << 53) as f64)
        },
        false,
    );
    let (out, err) = estimate_exits(
        &["--library", l, "--waveform", &noise, "--json", "--strict", "--no-check", "--no-intervals"],
        2,
    );
    assert!(warning_kinds(&out).contains(&"dissimilar_beats".to_string()), "{out}");
    assert!(err.contains("do not look alike"), "{err}");
    let irregular = pulse_csv(&dir, "irregular.csv", 1.0, |p, _| p, true);
    let (out, err) = estimate_exits(
        &["--library", l, "--waveform", &irregular, "--json", "--strict", "--no-check", "--no-intervals"],
        2,
    );
    assert!(warning_kinds(&out).contains(&"irregular_beats".to_string()), "{out}");
    assert!(err.contains("coefficient of variation"), "{err}");

    // An incomplete library: one run file removed.
    std::fs::remove_file(lib.join("runs").join("point-0007.json")).unwrap();
    let (_, err) = estimate_exits(&["--library", l, "--waveform", &clean, "--no-check"], 0);
    assert!(err.contains("the library is incomplete: of its 200 points, 1 have no run (points 7)"), "{err}");
    let (out, _) = estimate_exits(
        &["--library", l, "--waveform", &clean, "--json", "--strict", "--no-check", "--no-intervals"],
        2,
    );
    assert_eq!(warning_kinds(&out), vec!["incomplete_library".to_string()]);
    let help = sphygmo(&["estimate", "--help"]);
    assert!(text(&help).0.contains("--strict") && text(&help).0.contains("code 2"), "{}", text(&help).0);
    assert!(text(&help).0.contains("--free-hr") && text(&help).0.contains("--no-check"), "{}", text(&help).0);
}

#[test]
fn estimate_names_underdetermined_fits_repeated_fixes_small_pulses_and_ambiguous_columns() {
    let dir = temp_dir("estimate-issue-classes");
    let clean = pulse_csv(&dir, "clean.csv", 1.0, |p, _| p, false);
    let lib = dir.join("lib");
    write_matching_library(&lib, &clean);
    let l = lib.to_str().unwrap();

    // Fewer features than free parameters: a misfit near 0 says nothing; warned, naming both counts.
    for features in ["period", "mean,systolic"] {
        let (out, err) = estimate_exits(
            &[
                "--library",
                l,
                "--waveform",
                &clean,
                "--features",
                features,
                "--json",
                "--strict",
                "--free-hr",
                "--no-check",
            ],
            2,
        );
        assert!(warning_kinds(&out).contains(&"underdetermined".to_string()), "{features}: {out}");
        let n = features.split(',').count();
        assert!(err.contains(&format!("{n} feature(s) are matched for 6 free parameter(s)")), "{err}");
    }
    // Six features for five free parameters is not underdetermined.
    let (out, _) = estimate_exits(
        &["--library", l, "--waveform", &clean, "--fix", "cvp=5", "--json", "--free-hr", "--no-check"],
        0,
    );
    assert!(!warning_kinds(&out).contains(&"underdetermined".to_string()), "{out}");
    // With the heart rate held at the period's, five free: two features are named against five.
    let (_, err) =
        estimate_exits(&["--library", l, "--waveform", &clean, "--features", "mean,systolic", "--no-check"], 0);
    assert!(err.contains("2 feature(s) are matched for 5 free parameter(s)"), "{err}");

    // A parameter fixed twice is an error naming it.
    let (_, err) = estimate_exits(&["--library", l, "--waveform", &clean, "--fix", "hr=72,hr=80"], 1);
    assert!(err.contains("`hr` is fixed twice"), "{err}");
    let (_, err) = estimate_exits(&["--library", l, "--waveform", &clean, "--fix", "cvp=5", "--fix", "cvp=6"], 1);
    assert!(err.contains("`cvp` is fixed twice"), "{err}");

    // A pulse pressure of 0.45 mmHg: warned.
    let flat = pulse_csv(&dir, "flat.csv", 1.0, |p, _| 90.0 + (p - 80.0) * 0.45 / 40.0, false);
    let (out, err) =
        estimate_exits(&["--library", l, "--waveform", &flat, "--json", "--strict", "--no-check", "--no-intervals"], 2);
    assert!(warning_kinds(&out).contains(&"small_pulse_pressure".to_string()), "{out}");
    assert!(err.contains("implausibly small for an arterial pulse"), "{err}");

    // `--site radial` reads `radial_pressure_mmhg`, not a column named `radial`; duplicate names are refused.
    let text_of = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
    let mut two = String::from("time_s,radial,radial_pressure_mmhg\n");
    for line in text_of("clean.csv").lines().skip(1) {
        let (t, p) = line.split_once(',').unwrap();
        let p: f64 = p.parse().unwrap();
        two.push_str(&format!("{t},{:.5},{p:.5}\n", 0.5 * p));
    }
    std::fs::write(dir.join("two.csv"), &two).unwrap();
    let two_path = dir.join("two.csv");
    let (out, _) =
        estimate_exits(&["--library", l, "--waveform", two_path.to_str().unwrap(), "--json", "--no-check"], 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["column"], "radial_pressure_mmhg");
    let dup =
        two.replacen("time_s,radial,radial_pressure_mmhg", "time_s,radial_pressure_mmhg, radial_pressure_mmhg", 1);
    std::fs::write(dir.join("dup.csv"), dup).unwrap();
    let (_, err) = estimate_exits(&["--library", l, "--waveform", dir.join("dup.csv").to_str().unwrap()], 1);
    assert!(err.contains("duplicate column name(s) 'radial_pressure_mmhg' (columns 2, 3)"), "{err}");

    // The in-vivo brachial record of Zambanini et al. (pylsewave's data; 40 Hz, one beat of 0.8 s, 80 mmHg at
    // both ends), as a CSV declaring its one beat periodic: estimated, with the low-sampling warning (its 150 ms
    // upstroke spans 6 samples; it stands in for the record's coarse-sampling one). Before, the 25 ms step was
    // refused as a time column in milliseconds.
    let invivo = "0.0,80.\n0.025,79.0\n0.05,77.0\n0.075,75.0\n0.1,75.0\n0.125,80.0\n0.15,90.\n0.175,110.\n0.2,115.0\n\
                  0.225,115.0\n0.25,116.0\n0.275,115.0\n0.3,112.5\n0.325,111.0\n0.35,110.0\n0.375,108.0\n0.4,105.\n\
                  0.425,99.0\n0.45,98.8\n0.475,99.0\n0.5,99.0\n0.525,99.0\n0.55,99.0\n0.575,97.0\n0.6,95.0\n\
                  0.625,92.5\n0.65,90.0\n0.675,89.0\n0.7,88.0\n0.725,86.0\n0.75,85.0\n0.775,84.0\n";
    let path = dir.join("invivo.csv");
    std::fs::write(&path, format!("# periodic_beat_s = 0.8\ntime_s,brachial_pressure_mmhg\n{invivo}")).unwrap();
    let (out, err) = estimate_exits(
        &[
            "--library",
            l,
            "--waveform",
            path.to_str().unwrap(),
            "--column",
            "brachial_pressure_mmhg",
            "--json",
            "--no-check",
        ],
        0,
    );
    let kinds = warning_kinds(&out);
    assert!(
        kinds.contains(&"low_sampling_rate".to_string()) && !kinds.contains(&"coarse_sampling".to_string()),
        "{out}"
    );
    assert!(
        err.contains("sampled at 40.0 Hz") && err.contains("fewer than 10") && !err.contains("milliseconds"),
        "{err}"
    );
    // The 1 kHz clean pulse is not named.
    let (fine, _) = estimate_exits(&["--library", l, "--waveform", &clean, "--json", "--no-check"], 0);
    assert!(!warning_kinds(&fine).contains(&"low_sampling_rate".to_string()), "{fine}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["beats"], 1, "one declared periodic beat: {out}");
    assert!(v["parameters"]["hr"]["value"].as_f64().unwrap().is_finite());
}
