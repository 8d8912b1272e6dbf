//! The `sphygmo analyze` commands, run as a user runs them, on synthetic records written to a temporary folder.

mod common;
use common::*;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

const PERIOD: f64 = 0.8;
const DT: f64 = 1e-3;
const HARMONICS: usize = 40;
const RADIAL_DELAY: f64 = 0.060;

/// Three-element windkessel Z(f) = Rc + Rp/(1 + i2πf Rp C) as (re, im), in PRU.
fn windkessel(f: f64) -> (f64, f64) {
    let (rc, rp, c) = (0.05, 1.0, 1.2);
    let w = 2.0 * PI * f * rp * c;
    (rc + rp / (1.0 + w * w), -rp * w / (1.0 + w * w))
}

/// Fourier coefficients (re, im) of one period of the aortic flow: a 400 ml/s half sine of 0.3 s every 0.8 s.
fn flow_coefficients() -> Vec<(f64, f64)> {
    let m = 800;
    let q: Vec<f64> = (0..m)
        .map(|k| {
            let t = k as f64 * PERIOD / m as f64;
            if t < 0.3 {
                400.0 * (PI * t / 0.3).sin()
            } else {
                0.0
            }
        })
        .collect();
    (0..HARMONICS)
        .map(|h| {
            let (mut re, mut im) = (0.0, 0.0);
            for (k, v) in q.iter().enumerate() {
                let a = -2.0 * PI * (h * k) as f64 / m as f64;
                re += v * a.cos();
                im += v * a.sin();
            }
            (re / m as f64, im / m as f64)
        })
        .collect()
}

/// (pressure mmHg, flow ml/s) at time t: the flow's Fourier series and the windkessel's pressure, harmonic by
/// harmonic.
fn aortic(c: &[(f64, f64)], t: f64) -> (f64, f64) {
    let (z0, _) = windkessel(0.0);
    let (mut p, mut q) = (z0 * c[0].0, c[0].0);
    for (h, &(a, b)) in c.iter().enumerate().skip(1) {
        let (zr, zi) = windkessel(h as f64 / PERIOD);
        let w = 2.0 * PI * h as f64 * t / PERIOD;
        let (er, ei) = (w.cos(), w.sin());
        q += 2.0 * (a * er - b * ei);
        let (pa, pb) = (zr * a - zi * b, zr * b + zi * a);
        p += 2.0 * (pa * er - pb * ei);
    }
    (p, q)
}

/// A record of 8 beats in the simulator's format, starting mid-diastole; the radial pressure is the aortic one
/// 60 ms later, amplified.
fn standard_record() -> String {
    let c = flow_coefficients();
    let mut s = String::from("# synthetic: windkessel aortic root, delayed radial\n");
    s.push_str(
        "time_s,aortic_root_pressure_mmhg,aortic_root_velocity_cm_s,aortic_root_flow_ml_s,radial_pressure_mmhg\n",
    );
    for i in 0..(8.0 * PERIOD / DT) as usize {
        let t = i as f64 * DT;
        let (p, q) = aortic(&c, t + 0.5);
        let (pr, _) = aortic(&c, t + 0.5 - RADIAL_DELAY);
        s.push_str(&format!("{t:.4},{p:.6},{:.6},{q:.6},{:.6}\n", q / 6.0, 1.1 * pr - 8.0));
    }
    s
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap().split(',').map(str::to_string).collect();
    (header, lines.map(|l| l.split(',').map(str::to_string).collect()).collect())
}

#[test]
fn impedance_matches_the_windkessel_and_writes_csv_png_svg() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "rec.csv", &standard_record());
    let out = dir.path().join("out");
    let o = sphygmo(&["analyze", "impedance", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--plot"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("Z(0) = mean P / mean Q = 1.0500 PRU"), "{}", stdout(&o));
    let text = std::fs::read_to_string(out.join("rec_aortic_root_impedance.csv")).unwrap();
    let (header, rows) = parse_csv(&text);
    assert_eq!(header[..5], ["harmonic", "frequency_hz", "modulus_pru", "modulus_dyn_s_cm5", "phase_deg"]);
    assert_eq!(rows.len(), 16, "harmonics 0..=15");
    for row in &rows {
        let h: usize = row[0].parse().unwrap();
        let f: f64 = row[1].parse().unwrap();
        assert!((f - h as f64 / PERIOD).abs() < 1e-6);
        let flow_amplitude: f64 = row[6].parse().unwrap();
        if h > 0 && flow_amplitude < 1.0 {
            continue; // a harmonic the flow barely has (h = 4, 12 for this half sine): the ratio is noise
        }
        let (zr, zi) = windkessel(f);
        let modulus: f64 = row[2].parse().unwrap();
        let phase: f64 = row[4].parse().unwrap();
        let cgs: f64 = row[3].parse().unwrap();
        // The CSV input carries 6 decimals: 1e-4 relative is far above its round-off, far below any error.
        assert!((modulus / zr.hypot(zi) - 1.0).abs() < 1e-4, "harmonic {h}: |Z| {modulus} vs {}", zr.hypot(zi));
        assert!((phase - zi.atan2(zr).to_degrees()).abs() < 0.01, "harmonic {h}: phase {phase}");
        assert!((cgs / (modulus * 1333.22) - 1.0).abs() < 1e-4, "harmonic {h}: dyn·s/cm⁵ {cgs}");
    }
    for ext in ["png", "svg"] {
        let bytes = std::fs::read(out.join(format!("rec_aortic_root_impedance.{ext}"))).unwrap();
        assert!(bytes.len() > 1000, "{ext} is {} bytes", bytes.len());
        if ext == "png" {
            assert_eq!(&bytes[1..4], b"PNG");
        } else {
            let svg = String::from_utf8(bytes).unwrap();
            assert!(svg.contains("frequency (Hz)") && svg.contains("phase (degrees)"), "axis labels in the SVG");
        }
    }
    // Nothing half-written is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn separation_writes_waves_that_add_up_and_reports_z0() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "rec.csv", &standard_record());
    let o = sphygmo(&[
        "analyze",
        "separate",
        file.to_str().unwrap(),
        "--site",
        "aortic root",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = stdout(&o);
    assert!(report.contains("Z0 = ") && report.contains("PRU") && report.contains("reflection magnitude"), "{report}");
    let text = std::fs::read_to_string(dir.path().join("rec_aortic_root_separation.csv")).unwrap();
    assert!(text.lines().any(|l| l.starts_with("# Z0 = ")), "Z0 in the header comment");
    let (header, rows) = parse_csv(&text);
    assert_eq!(
        header,
        ["time_s", "p_mmhg", "p_forward_mmhg", "p_backward_mmhg", "q_ml_s", "q_forward_ml_s", "q_backward_ml_s"]
    );
    assert_eq!(rows.len(), 6400);
    for row in rows.iter().step_by(97) {
        let v: Vec<f64> = row.iter().map(|c| c.parse().unwrap()).collect();
        assert!((v[2] + v[3] - v[1]).abs() < 2e-5, "P+ + P- = P: {row:?}");
        assert!((v[5] + v[6] - v[4]).abs() < 2e-5, "Q+ + Q- = Q: {row:?}");
    }
    // A given Z0 is used as given.
    let o = sphygmo(&[
        "analyze",
        "separate",
        file.to_str().unwrap(),
        "--z0",
        "0.05",
        "--out",
        dir.path().to_str().unwrap(),
        // The first run's output is there: replacing it needs --force (without, see outputs_go_beside_the_input).
        "--force",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("Z0 = 0.05000 PRU (66.66 dyn·s/cm⁵), as given"), "{}", stdout(&o));
}

#[test]
fn pwv_of_a_delayed_copy() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "rec.csv", &standard_record());
    let o = sphygmo(&[
        "analyze",
        "pwv",
        file.to_str().unwrap(),
        "--from",
        "aortic_root",
        "--to",
        "radial_pressure_mmhg",
        "--distance-cm",
        "60",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    // 60 cm in 60 ms: 10 m/s.
    let v: f64 = text.split(": ").nth(1).unwrap().split(" m/s").next().unwrap().parse().unwrap();
    assert!((v - 10.0).abs() < 0.05, "{text}");
    assert!(text.contains("cm/s") && text.contains("foot-to-foot delay: ") && text.contains(" ms"), "{text}");
}

#[test]
fn features_as_csv_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "rec.csv", &standard_record());
    let o = sphygmo(&["analyze", "features", file.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = parse_csv(&stdout(&o));
    assert_eq!(header.len(), 12);
    assert_eq!(header[3], "mean_mmhg");
    assert_eq!(&header[10..], ["inflection_time_s", "augmentation_index"]);
    assert_eq!(rows.last().unwrap()[0], "mean");
    assert!(rows.len() >= 7, "{} rows", rows.len());
    for row in &rows {
        let period: f64 = row[2].parse().unwrap();
        assert!((period - PERIOD).abs() < 5e-3, "{row:?}");
        let mean: f64 = row[3].parse().unwrap();
        // Z(0) × mean flow: 1.05 PRU × (400 · 2 · 0.3 / π / 0.8) ml/s.
        assert!((mean - 1.05 * 400.0 * 0.6 / PI / 0.8).abs() < 0.5, "{row:?}");
    }
    let o = sphygmo(&["analyze", "features", file.to_str().unwrap(), "--column", "radial", "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(doc["column"], "radial_pressure_mmhg");
    assert_eq!(doc["unit"], "mmhg");
    assert!(doc["beats"].as_array().unwrap().len() >= 7);
    let mean = &doc["mean"];
    for key in
        ["mean", "systolic", "diastolic", "pulse_pressure", "max_dpdt", "time_to_peak_s", "period_s", "time_to_notch_s"]
    {
        assert!(mean.get(key).is_some(), "{key} in {mean}");
    }
    assert!((mean["period_s"].as_f64().unwrap() - PERIOD).abs() < 5e-3);
}

#[test]
fn flow_markers_and_amplification() {
    let dir = tempfile::tempdir().unwrap();
    let record = standard_record();
    let file = write(dir.path(), "rec.csv", &record);
    // The radial pulse is 1.1 × the root's − 8 mmHg, delayed: PP amplification 1.1, systolic difference
    // 0.1 × root systolic − 8.
    let o =
        sphygmo(&["analyze", "features", file.to_str().unwrap(), "--column", "radial", "--reference", "aortic root"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = parse_csv(&stdout(&o));
    assert_eq!(&header[12..], ["pp_amplification", "systolic_difference_mmhg"]);
    let mean = rows.last().unwrap();
    let ratio: f64 = mean[12].parse().unwrap();
    assert!((ratio - 1.1).abs() < 2e-3, "{mean:?}");
    let root = sphygmo(&["analyze", "features", file.to_str().unwrap(), "--column", "aortic root", "--format", "json"]);
    let root: serde_json::Value = serde_json::from_str(&stdout(&root)).unwrap();
    let sys = root["mean"]["systolic"].as_f64().unwrap();
    let diff: f64 = mean[13].parse().unwrap();
    assert!((diff - (0.1 * sys - 8.0)).abs() < 0.05, "{diff} vs {}", 0.1 * sys - 8.0);
    assert!(rows[..rows.len() - 1].iter().all(|r| r[12].is_empty()), "per-beat rows leave the comparison blank");

    // The root flow: one systolic peak per beat; its reverse volume is the record's −∫min(Q, 0) dt per period.
    let o = sphygmo(&["analyze", "features", file.to_str().unwrap(), "--column", "aortic_root_flow_ml_s"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = parse_csv(&stdout(&o));
    assert_eq!(
        &header[10..],
        [
            "systolic_peaks",
            "peak_times_s",
            "second_peak_prominence",
            "reverse_volume_ml",
            "reverse_start_s",
            "reverse_duration_s"
        ]
    );
    let q: Vec<f64> = record
        .lines()
        .skip(2)
        .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
        .take((PERIOD / DT).round() as usize)
        .collect();
    let reverse: f64 = q.iter().map(|x| (-x).max(0.0) * DT).sum();
    for row in &rows[..rows.len() - 1] {
        assert_eq!(row[10], "1", "{row:?}");
        let v: f64 = row[13].parse().unwrap();
        assert!((v - reverse).abs() < 0.02 * reverse.max(0.05), "{v} vs {reverse}");
    }
    let o = sphygmo(&["analyze", "features", file.to_str().unwrap(), "--min-prominence", "1.5"]);
    assert!(!o.status.success() && stderr(&o).contains("--min-prominence"), "{}", stderr(&o));
}

/// Exit code 1, a message containing every `expected` fragment, and no panic.
fn assert_clear_error(args: &[&str], expected: &[&str]) {
    let o = sphygmo(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: stdout {} stderr {err}", stdout(&o));
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    for e in expected {
        assert!(err.contains(e), "{args:?}: expected {e:?} in {err}");
    }
}

#[test]
fn bad_records_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str, text: &str| write(dir.path(), name, text).to_str().unwrap().to_string();
    let good = standard_record();

    let f = d("good.csv", &good);
    assert_clear_error(
        &["analyze", "features", &f, "--column", "nope"],
        &["no column 'nope'", "the columns are: time_s, aortic_root_pressure_mmhg"],
    );
    assert_clear_error(
        &["analyze", "impedance", &f, "--site", "femoral"],
        &["no column 'femoral'", "radial_pressure_mmhg"],
    );

    // A flat pressure: no beats.
    let mut flat = String::from("time_s,carotid_pressure_mmhg,carotid_flow_ml_s\n");
    for i in 0..3000 {
        flat.push_str(&format!("{:.3},93.0,{}\n", i as f64 * 1e-3, 80.0 + (i % 7) as f64));
    }
    let f = d("flat.csv", &flat);
    assert_clear_error(&["analyze", "features", &f], &["carotid_pressure_mmhg", "found 0 beat onset(s)"]);
    assert_clear_error(&["analyze", "impedance", &f], &["found 0 beat onset(s)"]);

    // Time going backwards at data row 101.
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    lines[102] = lines[102].replacen(&lines[102].split(',').next().unwrap().to_string(), "0.0500", 1);
    let f = d("backwards.csv", &(lines.join("\n") + "\n"));
    assert_clear_error(
        &["analyze", "features", &f],
        &["time column 'time_s' is not increasing at data row 101 (line 103)"],
    );

    // A gap: non-uniform sampling (data row 499 of the file is removed, so the new row 499 comes 2 ms later).
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    lines.remove(500);
    let f = d("gap.csv", &(lines.join("\n") + "\n"));
    assert_clear_error(
        &["analyze", "pwv", &f, "--from", "aortic_root", "--to", "radial", "--distance-cm", "60"],
        &["not uniformly sampled at data row 499 (line 501)"],
    );

    // A word and a NaN where numbers should be.
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    let cells: Vec<&str> = lines[40].split(',').collect();
    lines[40] = format!("{},oops,{}", cells[0], cells[2..].join(","));
    let f = d("word.csv", &(lines.join("\n") + "\n"));
    assert_clear_error(
        &["analyze", "features", &f],
        &["data row 39 (line 41), column 'aortic_root_pressure_mmhg': 'oops' is not a number"],
    );
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    let cells: Vec<&str> = lines[60].split(',').collect();
    lines[60] = format!("{},{},NaN,{}", cells[0], cells[1], cells[3..].join(","));
    let f = d("nan.csv", &(lines.join("\n") + "\n"));
    assert_clear_error(
        &["analyze", "features", &f, "--column", "aortic_root_velocity_cm_s"],
        &["data row 59", "NaN is not a finite number"],
    );

    // Too few rows, no such file, a bad distance.
    let f = d("short.csv", "time_s,x_pressure_mmhg\n0,80\n0.001,81\n");
    assert_clear_error(&["analyze", "features", &f], &["2 data row(s); this analysis needs at least 16"]);
    assert_clear_error(&["analyze", "features", "/nonexistent/rec.csv"], &["cannot read /nonexistent/rec.csv"]);
    let f = d("good2.csv", &good);
    assert_clear_error(
        &["analyze", "pwv", &f, "--from", "aortic_root", "--to", "radial", "--distance-cm=-3"],
        &["--distance-cm must be a path length > 0 cm"],
    );
}

#[test]
fn every_help_names_its_units() {
    for (cmd, units) in [
        ("impedance", &["Hz", "PRU", "mmHg·s/ml", "dyn·s/cm⁵", "degrees", "mmHg", "ml/s"][..]),
        ("separate", &["PRU", "mmHg", "ml/s", "(s)"][..]),
        ("pwv", &["m/s", "cm/s", "ms", "(cm)"][..]),
        ("features", &["mmHg", "(s)", "per s"][..]),
    ] {
        let o = sphygmo(&["analyze", cmd, "--help"]);
        assert!(o.status.success());
        let text = stdout(&o);
        for u in units {
            assert!(text.contains(u), "analyze {cmd} --help lacks {u}:\n{text}");
        }
    }
}

/// Run `sphygmo` in folder `cwd`; check the exit code and that nothing panicked; return (stdout, stderr).
fn run_in(cwd: &Path, args: &[&str], code: i32) -> (String, String) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_sphygmo")).args(args).current_dir(cwd).output().unwrap();
    let (out, err) = (stdout(&o), stderr(&o));
    assert_ne!(o.status.code(), Some(101), "{args:?} panicked: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert_eq!(o.status.code(), Some(code), "{args:?}: stdout {out}\nstderr {err}");
    (out, err)
}

/// The standard record with its time column scaled, or its pressure columns mapped.
fn transformed(time_scale: f64, pressure: impl Fn(f64) -> f64) -> String {
    let mut s = String::new();
    for line in standard_record().lines() {
        if line.starts_with('#') || line.starts_with("time_s") {
            s.push_str(line);
        } else {
            let v: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
            s.push_str(&format!(
                "{:.6},{:.6},{:.6},{:.6},{:.6}",
                v[0] * time_scale,
                pressure(v[1]),
                v[2],
                v[3],
                pressure(v[4])
            ));
        }
        s.push('\n');
    }
    s
}

#[test]
fn wrong_units_are_refused_by_every_analysis_that_needs_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ms = write(d, "ms.csv", &transformed(1000.0, |p| p));
    let kpa = write(d, "kpa.csv", &transformed(1.0, |p| p / 7.50062));
    let neg = write(d, "neg.csv", &transformed(1.0, |p| -p - 100.0));
    let (ms, kpa, neg) = (ms.to_str().unwrap(), kpa.to_str().unwrap(), neg.to_str().unwrap());
    for cmd in ["features", "impedance", "separate"] {
        let (_, err) = run_in(d, &["analyze", cmd, ms], 1);
        assert!(
            err.contains("a step of 1 s") && err.contains("milliseconds") && err.contains("6.399 s"),
            "{cmd}: {err}"
        );
        let (_, err) = run_in(d, &["analyze", cmd, kpa], 1);
        assert!(err.contains("looks like kPa") && err.contains("aortic_root_pressure_mmhg"), "{cmd}: {err}");
        let (_, err) = run_in(d, &["analyze", cmd, neg], 1);
        assert!(err.contains("positive") && err.contains("inverted"), "{cmd}: {err}");
    }
    // PWV needs seconds but no pressure unit (feet only): ms refused, kPa read.
    let pwv = ["analyze", "pwv", "--from", "aortic_root", "--to", "radial", "--distance-cm", "60"];
    let (_, err) = run_in(d, &[&pwv[..], &[ms]].concat(), 1);
    assert!(err.contains("milliseconds"), "{err}");
    run_in(d, &[&pwv[..], &[kpa]].concat(), 0);
    // Nothing was written by the refused analyses.
    let written: Vec<_> = std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(written.len(), 3, "{written:?}");
}

#[test]
fn noise_and_unstable_beats_are_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Uniform noise in 80–100 mmHg.
    let mut state = 99u64;
    let mut noise = String::from("time_s,x_pressure_mmhg\n");
    for i in 0..8000 {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        noise.push_str(&format!(
            "{:.3},{:.4}\n",
            i as f64 * 1e-3,
            80.0 + 20.0 * ((state >> 11) as f64 / (1u64 << 53) as f64)
        ));
    }
    let f = write(d, "noise.csv", &noise);
    let (_, err) = run_in(d, &["analyze", "features", f.to_str().unwrap()], 0);
    assert!(err.contains("warning:") && err.contains("do not look alike"), "{err}");
    // Beats of 0.5 and 1.2 s alternating (a 0.3 s systole, then an exponential decay), from 0.9 s into a pair.
    let mut irregular = String::from("time_s,a_pressure_mmhg\n");
    for i in 0..9000 {
        let t = i as f64 * 1e-3;
        let cycle = (t + 0.9) % 1.7;
        let tau = if cycle < 0.5 { cycle } else { cycle - 0.5 };
        let p = if tau < 0.3 {
            80.0 + 40.0 * (PI * tau / 0.3).sin().powf(1.5)
        } else {
            80.0 + 10.0 * (-(tau - 0.3) / 0.3).exp()
        };
        irregular.push_str(&format!("{t:.3},{p:.5}\n"));
    }
    let f = write(d, "irregular.csv", &irregular);
    let (out, err) = run_in(d, &["analyze", "features", f.to_str().unwrap()], 0);
    assert!(err.contains("unstable beat detection") && err.contains("coefficient of variation"), "{err}\n{out}");
    // The clean record: no warning.
    let f = write(d, "clean.csv", &standard_record());
    let (_, err) = run_in(d, &["analyze", "features", f.to_str().unwrap()], 0);
    assert!(!err.contains("warning"), "{err}");
}

#[test]
fn outputs_go_beside_the_input_and_are_not_overwritten_without_force() {
    let data = tempfile::tempdir().unwrap();
    let elsewhere = tempfile::tempdir().unwrap();
    let file = write(data.path(), "rec.csv", &standard_record());
    let f = file.to_str().unwrap();
    let csv = data.path().join("rec_aortic_root_impedance.csv");
    run_in(elsewhere.path(), &["analyze", "impedance", f], 0);
    assert!(csv.exists(), "beside the input");
    assert_eq!(std::fs::read_dir(elsewhere.path()).unwrap().count(), 0, "nothing in the current folder");
    let before = std::fs::read_to_string(&csv).unwrap();
    std::fs::write(&csv, "keep me").unwrap();
    for cmd in ["impedance", "separate"] {
        if cmd == "separate" {
            run_in(elsewhere.path(), &["analyze", cmd, f], 0);
        }
        let (_, err) = run_in(elsewhere.path(), &["analyze", cmd, f], 1);
        assert!(
            err.contains("already exists")
                && err.contains("--force")
                && err.contains(&format!(
                    "rec_aortic_root_{}",
                    if cmd == "impedance" { "impedance" } else { "separation" }
                )),
            "{err}"
        );
    }
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), "keep me", "not overwritten");
    run_in(elsewhere.path(), &["analyze", "impedance", f, "--force"], 0);
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), before, "overwritten with --force");
    // --plot checks the plots too: an existing PNG is named.
    let (_, err) = run_in(elsewhere.path(), &["analyze", "separate", f, "--plot"], 1);
    assert!(err.contains("rec_aortic_root_separation.csv already exists"), "{err}");
    // --out DIR: written there.
    let out = elsewhere.path().join("out");
    run_in(elsewhere.path(), &["analyze", "impedance", f, "--out", out.to_str().unwrap()], 0);
    assert!(out.join("rec_aortic_root_impedance.csv").exists());
}

#[test]
fn a_failed_plot_leaves_no_csv_behind() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "rec.csv", &standard_record());
    // A folder where the SVG should go: the plots are drawn, but the set cannot be put in place.
    std::fs::create_dir(dir.path().join("rec_aortic_root_impedance.svg")).unwrap();
    let (_, err) = run_in(dir.path(), &["analyze", "impedance", file.to_str().unwrap(), "--plot", "--force"], 1);
    assert!(err.contains("rec_aortic_root_impedance.svg"), "{err}");
    assert!(!dir.path().join("rec_aortic_root_impedance.csv").exists(), "no CSV of an incomplete set");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn output_names_from_column_names_stay_in_the_output_folder() {
    let dir = tempfile::tempdir().unwrap();
    let text = standard_record().replace("time_s,aortic_root_pressure_mmhg", "time_s,../../evil_pressure_mmhg");
    let file = write(dir.path(), "rec.csv", &text);
    let f = file.to_str().unwrap();
    run_in(
        dir.path(),
        &["analyze", "impedance", f, "--pressure", "../../evil_pressure_mmhg", "--flow", "aortic_root_flow_ml_s"],
        0,
    );
    assert!(
        dir.path().join("rec_______evil_impedance.csv").exists(),
        "{:?}",
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect::<Vec<_>>()
    );
}

#[test]
fn feature_onsets_lie_within_the_file() {
    let dir = tempfile::tempdir().unwrap();
    // One period declared periodic (as `simulate` writes it): analysed repeated, onsets folded back into it.
    let c = flow_coefficients();
    let mut s = String::from("# periodic_beat_s = 0.8\ntime_s,root_pressure_mmhg\n");
    for i in 0..800 {
        let t = 10.0 + i as f64 * DT;
        s.push_str(&format!("{t:.4},{:.6}\n", aortic(&c, i as f64 * DT + 0.5).0));
    }
    let file = write(dir.path(), "one.csv", &s);
    let (out, _) = run_in(dir.path(), &["analyze", "features", file.to_str().unwrap(), "--format", "json"], 0);
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let beats = doc["beats"].as_array().unwrap();
    assert!(!beats.is_empty());
    for b in beats {
        let onset = b["onset_s"].as_f64().unwrap();
        assert!((10.0..=10.799).contains(&onset), "onset {onset} outside the file's 10.000–10.799 s");
    }
    // A record that does not start at 0: onsets are the file's times.
    let shifted: String = standard_record()
        .lines()
        .map(|l| match l.split_once(',') {
            Some((t, rest)) if t.parse::<f64>().is_ok() => format!("{:.4},{rest}\n", t.parse::<f64>().unwrap() + 100.0),
            _ => format!("{l}\n"),
        })
        .collect();
    let file = write(dir.path(), "shifted.csv", &shifted);
    let (out, _) = run_in(dir.path(), &["analyze", "features", file.to_str().unwrap(), "--format", "json"], 0);
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    for b in doc["beats"].as_array().unwrap() {
        let onset = b["onset_s"].as_f64().unwrap();
        assert!((100.0..=106.4).contains(&onset), "onset {onset}");
    }
}

/// One period (0.8 s, 800 rows from `t0`) of the standard record's columns, optionally declared periodic with
/// `declared`, keeping the first `rows` rows.
fn one_period(t0: f64, declared: Option<f64>, rows: usize, beats: usize) -> String {
    let c = flow_coefficients();
    let mut s = match declared {
        Some(t) => format!("# periodic_beat_s = {t}\n"),
        None => String::new(),
    };
    s.push_str("time_s,aortic_root_pressure_mmhg,aortic_root_flow_ml_s,radial_pressure_mmhg\n");
    for i in 0..(800 * beats).min(rows) {
        let t = i as f64 * DT;
        let (p, q) = aortic(&c, t + 0.5);
        let (pr, _) = aortic(&c, t + 0.5 - RADIAL_DELAY);
        s.push_str(&format!("{:.4},{p:.6},{q:.6},{:.6}\n", t0 + t, 1.1 * pr - 8.0));
    }
    s
}

#[test]
fn a_declared_periodic_beat_must_be_the_whole_record() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str, text: &str| write(dir.path(), name, text).to_str().unwrap().to_string();
    // Cropped to 0.70 s of a 0.8 s beat, the comment kept.
    let f = d("cropped.csv", &one_period(0.0, Some(0.8), 700, 1));
    for cmd in [
        &["analyze", "features", &f][..],
        &["analyze", "pwv", &f, "--from", "aortic_root", "--to", "radial", "--distance-cm", "50"],
    ] {
        assert_clear_error(cmd, &["declares one periodic beat of 0.8 s", "spans 0.700000 s", "Remove the comment"]);
    }
    // A comment of 0.5 s before 1.2 beats, and of 0.8 s before 5 whole beats.
    let f = d("short.csv", &one_period(0.0, Some(0.5), 960, 2));
    assert_clear_error(&["analyze", "features", &f], &["periodic beat of 0.5 s", "spans 0.960000 s"]);
    let f = d("five.csv", &one_period(0.0, Some(0.8), 4000, 5));
    assert_clear_error(&["analyze", "features", &f], &["periodic beat of 0.8 s", "spans 4.000000 s"]);
    // Within two steps (the simulator writes 0.833333333 over 834 rows of 1 ms) it is accepted.
    let f = d("ok.csv", &one_period(0.0, Some(0.8013), 800, 1));
    let (out, _) = run_in(dir.path(), &["analyze", "features", &f], 0);
    assert!(out.contains("mean,"), "{out}");
}

#[test]
fn results_of_a_periodic_beat_lie_in_the_file_and_count_one_beat() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "beat.csv", &one_period(10.0, Some(0.8), 800, 1));
    let f = f.to_str().unwrap();
    let (out, _) = run_in(dir.path(), &["analyze", "impedance", f, "--site", "aortic_root"], 0);
    assert!(out.contains("1 declared periodic beat of 0.8 s (10.000-10.799 s)"), "{out}");
    let (out, _) = run_in(dir.path(), &["analyze", "separate", f, "--site", "aortic_root"], 0);
    assert!(out.contains("median over 1 declared periodic beat") && out.contains("mean over 1 declared"), "{out}");
    let csv = std::fs::read_to_string(dir.path().join("beat_aortic_root_separation.csv")).unwrap();
    let (_, rows) = parse_csv(&csv);
    assert_eq!(rows.len(), 800, "one period of rows");
    let times: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert!((times[0] - 10.0).abs() < 1e-9 && (times[799] - 10.799).abs() < 1e-9, "{:?}", (times[0], times[799]));
    let (out, _) =
        run_in(dir.path(), &["analyze", "pwv", f, "--from", "aortic_root", "--to", "radial", "--distance-cm", "50"], 0);
    assert!(out.contains("over 1 declared periodic beat"), "{out}");
    // `features` lists the one beat once, at the file's time.
    let (out, _) = run_in(dir.path(), &["analyze", "features", f, "--column", "aortic_root"], 0);
    let rows: Vec<&str> = out.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "one beat and the mean: {out}");
    let onset: f64 = rows[0].split(',').nth(1).unwrap().parse().unwrap();
    assert!((10.0..=10.799).contains(&onset), "{out}");
}

#[test]
fn impedance_warns_where_the_flow_harmonic_is_negligible() {
    let dir = tempfile::tempdir().unwrap();
    let rewrite = |flow: &dyn Fn(f64) -> f64| {
        let mut s = String::new();
        for line in standard_record().lines() {
            if line.starts_with('#') || line.starts_with("time_s") {
                s.push_str(line);
            } else {
                let mut v: Vec<String> = line.split(',').map(str::to_string).collect();
                let t: f64 = v[0].parse().unwrap();
                v[3] = format!("{:.6}", flow(t));
                s.push_str(&v.join(","));
            }
            s.push('\n');
        }
        s
    };
    // A constant flow: no harmonic at all.
    let f = write(dir.path(), "constant.csv", &rewrite(&|_| 5.0));
    let (_, err) = run_in(dir.path(), &["analyze", "impedance", f.to_str().unwrap(), "--site", "aortic_root"], 0);
    assert!(err.contains("harmonic(s) 1, 2, 3") && err.contains("meaningless"), "{err}");
    // A pure sine at the heart rate with a tiny mean: Z(0) and harmonics 2… divide by almost nothing.
    let f = write(dir.path(), "sine.csv", &rewrite(&|t| 0.01 + 100.0 * (2.0 * PI * t / PERIOD).sin()));
    let (_, err) = run_in(dir.path(), &["analyze", "impedance", f.to_str().unwrap(), "--site", "aortic_root"], 0);
    assert!(err.contains("harmonic(s) 0 (the mean flow), 2, 3"), "{err}");
    // The ordinary record: only its 4th and 12th harmonics, where the half-sine flow's spectrum is 0, are named.
    let f = write(dir.path(), "good.csv", &standard_record());
    let (_, err) = run_in(dir.path(), &["analyze", "impedance", f.to_str().unwrap(), "--site", "aortic_root"], 0);
    assert!(err.contains("harmonic(s) 4, 12 have an amplitude below"), "{err}");
    let (_, err) = run_in(
        dir.path(),
        &["analyze", "impedance", f.to_str().unwrap(), "--site", "aortic_root", "--harmonics", "3", "--force"],
        0,
    );
    assert!(!err.contains("meaningless"), "{err}");
}

#[test]
fn duplicate_and_ambiguous_columns_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let good = standard_record();
    let dup = good.replacen("radial_pressure_mmhg", " aortic_root_pressure_mmhg ", 1);
    let f = write(dir.path(), "dup.csv", &dup);
    assert_clear_error(
        &["analyze", "features", f.to_str().unwrap()],
        &["duplicate column name(s) 'aortic_root_pressure_mmhg' (columns 2, 5)"],
    );
    // A column `radial` beside `radial_pressure_mmhg`: `--column radial` is ambiguous.
    let amb = good.replacen("aortic_root_velocity_cm_s", "radial", 1);
    let f = write(dir.path(), "amb.csv", &amb);
    assert_clear_error(
        &["analyze", "features", f.to_str().unwrap(), "--column", "radial"],
        &["'radial' is ambiguous", "'radial_pressure_mmhg'"],
    );
    // `--site` reads only SITE_pressure_mmhg and SITE_flow_ml_s.
    let site = good.replacen("aortic_root_velocity_cm_s", "aortic_root", 1);
    let f = write(dir.path(), "site.csv", &site);
    let (out, _) = run_in(dir.path(), &["analyze", "impedance", f.to_str().unwrap(), "--site", "aortic_root"], 0);
    assert!(out.contains("pressure 'aortic_root_pressure_mmhg'"), "{out}");
}

#[test]
fn pwv_checks_its_distance_its_columns_and_its_result() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "good.csv", &standard_record());
    let f = f.to_str().unwrap();
    let pwv = |extra: &[&str]| {
        let mut a = vec!["analyze", "pwv", f, "--from", "aortic_root"];
        a.extend(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let args = pwv(&["--to", "radial", "--distance-cm", "1e30"]);
    assert_clear_error(
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
        &["at most 500 cm", "not 1000000000000000000000000000000"],
    );
    let args = pwv(&["--to", "aortic_root_flow_ml_s", "--distance-cm", "50"]);
    assert_clear_error(&args.iter().map(String::as_str).collect::<Vec<_>>(), &["is a pressure", "a flow"]);
    // 60 ms over 2 cm: 0.33 m/s, outside 2–30 m/s, warned; over 50 cm (8.3 m/s), not.
    let (out, err) = run_in(
        dir.path(),
        &pwv(&["--to", "radial", "--distance-cm", "2"]).iter().map(String::as_str).collect::<Vec<_>>(),
        0,
    );
    assert!(out.contains("m/s") && err.contains("outside the physiological range 2–30 m/s"), "{err}");
    let (_, err) = run_in(
        dir.path(),
        &pwv(&["--to", "radial", "--distance-cm", "50"]).iter().map(String::as_str).collect::<Vec<_>>(),
        0,
    );
    assert!(!err.contains("physiological range"), "{err}");
}

/// The standard record's time column printed at `fs` Hz with `decimals` decimals (pressure and flow resampled).
fn sampled(fs: f64, decimals: usize, seconds: f64) -> String {
    let c = flow_coefficients();
    let mut s = String::from("time_s,aortic_root_pressure_mmhg,aortic_root_flow_ml_s,radial_pressure_mmhg\n");
    for i in 0..(seconds * fs) as usize {
        let t = i as f64 / fs;
        let (p, q) = aortic(&c, t + 0.5);
        let (pr, _) = aortic(&c, t + 0.5 - RADIAL_DELAY);
        s.push_str(&format!("{t:.decimals$},{p:.4},{q:.4},{:.4}\n", 1.1 * pr - 8.0));
    }
    s
}

#[test]
fn rounded_timestamps_and_coarse_in_vivo_sampling_are_accepted() {
    let dir = tempfile::tempdir().unwrap();
    for (fs, decimals) in [(256.0, 4), (128.0, 3), (360.0, 3)] {
        let f = write(dir.path(), &format!("r{fs}.csv"), &sampled(fs, decimals, 6.0));
        let (out, _) = run_in(dir.path(), &["analyze", "features", f.to_str().unwrap()], 0);
        assert!(out.contains("mean,0.8") || out.contains("mean,,0.8"), "{fs} Hz: {out}");
    }
    // Still refused: a missing sample (360 Hz, 3 decimals), a repeated one.
    let text = sampled(360.0, 3, 6.0);
    let mut lines: Vec<&str> = text.lines().collect();
    lines.remove(1001);
    let f = write(dir.path(), "gap.csv", &(lines.join("\n") + "\n"));
    assert_clear_error(&["analyze", "features", f.to_str().unwrap()], &["not uniformly sampled at data row 1001"]);
    let mut lines: Vec<&str> = text.lines().collect();
    lines.insert(1001, lines[1001]);
    let f = write(dir.path(), "dup.csv", &(lines.join("\n") + "\n"));
    assert_clear_error(&["analyze", "features", f.to_str().unwrap()], &["not increasing"]);
    // 40 Hz in seconds (the common in-vivo rate): accepted, with the warning that timing features are coarse.
    let f = write(dir.path(), "r40.csv", &sampled(40.0, 3, 8.0));
    let (out, err) = run_in(dir.path(), &["analyze", "features", f.to_str().unwrap()], 0);
    assert!(out.contains("mean,") && err.contains("sampled at 40.0 Hz") && err.contains("below 100 Hz"), "{err}");
    // 40 Hz in ms: named as ms; 10 Hz in s (dividing by 1000 would give a 8 ms record): not.
    let ms: String = sampled(40.0, 3, 8.0)
        .lines()
        .map(|l| match l.split_once(',') {
            Some((t, rest)) if t.parse::<f64>().is_ok() => format!("{},{rest}\n", t.parse::<f64>().unwrap() * 1e3),
            _ => format!("{l}\n"),
        })
        .collect();
    let f = write(dir.path(), "ms40.csv", &ms);
    assert_clear_error(&["analyze", "features", f.to_str().unwrap()], &["milliseconds", "divide it by 1000"]);
    let f = write(dir.path(), "r10.csv", &sampled(10.0, 3, 8.0));
    let o = sphygmo(&["analyze", "features", f.to_str().unwrap()]);
    let err = stderr(&o);
    assert!(!o.status.success() && err.contains("20 Hz or more") && !err.contains("milliseconds"), "{err}");
}

#[test]
fn a_tiny_pulse_pressure_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let flat = transformed(1.0, |p| 90.0 + (p - 90.0) * 0.01);
    let f = write(dir.path(), "flat.csv", &flat);
    let (_, err) = run_in(dir.path(), &["analyze", "features", f.to_str().unwrap(), "--column", "aortic_root"], 0);
    assert!(err.contains("mmHg, below 5 mmHg: implausibly small for an arterial pulse"), "{err}");
    let f = write(dir.path(), "good.csv", &standard_record());
    let (_, err) = run_in(dir.path(), &["analyze", "features", f.to_str().unwrap()], 0);
    assert!(!err.contains("implausibly small"), "{err}");
}

/// Every analysis takes the record as `--waveform FILE`, as `estimate` does, or positionally as before: the same
/// output either way; both at once, or neither, refused by the parser.
#[test]
fn analyses_take_the_waveform_flag_and_the_old_positional_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "rec.csv", &standard_record());
    let f = file.to_str().unwrap();
    let pwv = ["--from", "aortic_root", "--to", "radial", "--distance-cm", "60"];
    for (cmd, extra) in [("features", &[][..]), ("pwv", &pwv[..])] {
        let mut flag = vec!["analyze", cmd, "--waveform", f];
        flag.extend(extra);
        let mut positional = vec!["analyze", cmd, f];
        positional.extend(extra);
        let (a, _) = run_in(dir.path(), &flag, 0);
        let (b, _) = run_in(dir.path(), &positional, 0);
        assert_eq!(a, b, "{cmd}");
        let mut both = vec!["analyze", cmd, "--waveform", f, f];
        both.extend(extra);
        let (_, err) = run_in(dir.path(), &both, 2);
        assert!(err.contains("--waveform <FILE>"), "{err}");
    }
    for cmd in ["impedance", "separate"] {
        let out = dir.path().join(cmd);
        let (a, _) = run_in(dir.path(), &["analyze", cmd, "--waveform", f, "--out", out.to_str().unwrap()], 0);
        assert!(a.contains("wrote"), "{a}");
        let (_, err) = run_in(dir.path(), &["analyze", cmd, "--out", out.to_str().unwrap()], 2);
        assert!(err.contains("--waveform <FILE>"), "{err}");
    }
}

/// A record whose first beat is cut (it starts in the upstroke, 30 ms after a foot): only complete beats, from one
/// detected foot to the next, are reported, so the cut beat is left out rather than given an onset before the
/// file's first sample or at it; every onset is a time of the file, in pressure and in flow.
#[test]
fn a_record_whose_first_beat_is_cut_reports_only_its_complete_beats() {
    let dir = tempfile::tempdir().unwrap();
    let c = flow_coefficients();
    // The flow starts at phase 0 of each period: with t + 0.03, the record begins 30 ms into an ejection. The
    // time column starts at 5 s, so that the file's span is not the signal's.
    let mut s = String::from("time_s,aortic_root_pressure_mmhg,aortic_root_flow_ml_s\n");
    let rows = (6.0 * PERIOD / DT) as usize;
    for i in 0..rows {
        let t = i as f64 * DT;
        let (p, q) = aortic(&c, t + 0.03);
        s.push_str(&format!("{:.4},{p:.6},{q:.6}\n", 5.0 + t));
    }
    let file = write(dir.path(), "cut.csv", &s);
    let (t0, end) = (5.0, 5.0 + (rows - 1) as f64 * DT);
    for column in ["aortic_root_pressure_mmhg", "aortic_root_flow_ml_s"] {
        let (out, _) = run_in(
            dir.path(),
            &["analyze", "features", "--waveform", file.to_str().unwrap(), "--column", column, "--format", "json"],
            0,
        );
        let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
        let beats = doc["beats"].as_array().unwrap();
        // Six periods, the first cut: the feet of periods 2..6 bound four complete beats.
        assert_eq!(beats.len(), 4, "{column}: {out}");
        for b in beats {
            let onset = b["onset_s"].as_f64().unwrap();
            assert!((t0..=end).contains(&onset), "{column}: onset {onset} outside the file's {t0}–{end} s");
            assert!((b["period_s"].as_f64().unwrap() - PERIOD).abs() < 2e-3, "{column}: {b}");
        }
        // The first onset is the first whole beat's foot: the next ejection starts 0.77 s into the file (one period
        // less the 30 ms cut); the pressure's foot follows it by some 20 ms.
        let first = beats[0]["onset_s"].as_f64().unwrap() - t0;
        assert!((0.74..0.80).contains(&first), "{column}: first onset {first} s into the file");
    }
}
