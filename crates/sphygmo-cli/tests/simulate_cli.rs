//! `sphygmo simulate`, run as a user runs it.

mod common;
use common::*;

use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/networks").join(name)
}

#[test]
fn unknown_and_out_of_range_parameters_are_refused() {
    let out = sphygmo(&["simulate", "--set", "heartrate=60"]);
    assert_eq!(out.status.code(), Some(1));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("unknown parameter `heartrate`") && e.contains("hr,"), "{e}");
    let out = sphygmo(&["simulate", "--set", "hr=500"]);
    assert_eq!(out.status.code(), Some(1));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("hr = 500 bpm is outside its allowed range [20, 200] bpm"), "{e}");
    let out = sphygmo(&["simulate", "--plot"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--plot needs --out"));
    let out = sphygmo(&["simulate", "--probe", "99:0.5"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("no segment with id 99"));
}

#[test]
fn list_params_names_units_and_ranges() {
    let out = sphygmo(&["simulate", "--list-params"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    // All 27 of Table 4.1, numbered in order.
    let names = [
        "hr",
        "elv_max",
        "elv_min",
        "lv_v0",
        "sigma",
        "rv_emax",
        "rv_emin",
        "rv_v0",
        "omega",
        "pth",
        "c_sinus",
        "creep_amplitude",
        "pv",
        "c_v",
        "r_v",
        "r_ro",
        "c_pa",
        "r_pa",
        "c_pv",
        "r_pv",
        "viscosity",
        "length_scale",
        "stiffness_scale",
        "svr_scale",
        "tau_wk",
        "splanchnic_scale",
        "kc",
    ];
    for (k, name) in names.iter().enumerate() {
        let line = text.lines().find(|l| l.split_whitespace().next() == Some(name));
        let line = line.unwrap_or_else(|| panic!("{name} missing:\n{text}"));
        let number = line.split_whitespace().nth(5);
        assert_eq!(number, Some((k + 1).to_string().as_str()), "{line}");
    }
    assert_eq!(text.lines().count(), 28, "{text}");
    // The listed values are the run's: after --set.
    let out = sphygmo(&["simulate", "--set", "viscosity=3.5", "--list-params"]);
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().find(|l| l.starts_with("viscosity ")).unwrap();
    assert_eq!(line.split_whitespace().nth(2), Some("3.5000"), "{line}");
    assert!(text.contains("bpm") && text.contains("mmHg/ml"));
}

#[test]
fn a_diverging_network_stops_with_where_and_when() {
    let out = sphygmo(&["simulate", "--network", fixture("diverging.toml").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!e.contains("panicked"), "{e}");
    assert!(e.contains("diverged at t = ") && e.contains("segment 1 (\"aorta\")"), "{e}");
}

#[test]
fn writes_waveforms_and_summary() {
    let dir = fresh_path("simulate");
    let out = sphygmo(&[
        "simulate",
        "--network",
        fixture("y-bifurcation.toml").to_str().unwrap(),
        "--probe",
        "2:0.5",
        "--out",
        dir.to_str().unwrap(),
        "--plot",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for plot in ["sites", "main_path_pressure", "left_ventricle", "pressure_volume_loop"] {
        for ext in ["png", "svg"] {
            let f = dir.join(format!("{plot}.{ext}"));
            assert!(std::fs::metadata(&f).map(|m| m.len() > 1000).unwrap_or(false), "{} missing or empty", f.display());
        }
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("foot-to-foot delay root → segment"), "{stdout}");
    let csv = std::fs::read_to_string(dir.join("waveforms.csv")).unwrap();
    assert!(csv.lines().any(|l| l.starts_with("# periodic_beat_s = 0.8333")), "the beat is declared periodic");
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap();
    assert!(header.starts_with("time_s,root_pressure_mmhg,root_velocity_cm_s,root_flow_ml_s,"), "{header}");
    assert!(
        header.contains("segment2_at0.5_pressure_mmhg")
            && header.ends_with("lv_pressure_mmhg,lv_volume_ml,aortic_valve_flow_ml_s")
    );
    let rows = lines.count();
    assert!((800..=860).contains(&rows), "{rows} rows for a 0.833 s beat at 1 ms");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "converged",
        "beats",
        "heart_rate_bpm",
        "cardiac_output_l_min",
        "stroke_volume_ml",
        "ejection_fraction",
        "lv_edv_ml",
        "lv_esv_ml",
        "volume_drift_ml",
        "nodes",
        "steps",
        "wall_seconds",
        "sites",
    ] {
        assert!(json.get(key).is_some(), "summary.json lacks {key}");
    }
    let root = &json["sites"]["root"];
    for key in ["systolic_mmhg", "diastolic_mmhg", "mean_mmhg", "mean_flow_ml_s"] {
        assert!(root[key].is_number(), "sites.root.{key}");
    }
    assert_eq!(json["converged"], true);
    // The simulator's own output is analysable: one declared periodic beat.
    let wf = dir.join("waveforms.csv");
    let imp =
        sphygmo(&["analyze", "impedance", wf.to_str().unwrap(), "--site", "root", "--out", dir.to_str().unwrap()]);
    assert!(imp.status.success(), "{}", String::from_utf8_lossy(&imp.stderr));
    let feat = sphygmo(&["analyze", "features", wf.to_str().unwrap(), "--column", "root", "--format", "json"]);
    assert!(feat.status.success(), "{}", String::from_utf8_lossy(&feat.stderr));
    assert!(!dir.join("waveforms.csv.partial").exists());
    std::fs::remove_dir_all(dir).ok();
}

/// The standard case exported, with one line replaced: the way a user edits a description.
fn edited_standard_case(tag: &str, from: &str, to: &str) -> PathBuf {
    let export = sphygmo(&["network", "export"]);
    assert!(export.status.success());
    let text = stdout(&export);
    let edited: Vec<String> =
        text.lines().map(|l| if l.trim_start().starts_with(from) { to.to_string() } else { l.to_string() }).collect();
    assert_ne!(edited.join("\n"), text.trim_end(), "`{from}` is not in the standard case");
    let dir = temp_dir(tag);
    let path = dir.join("edited.toml");
    std::fs::write(&path, edited.join("\n") + "\n").unwrap();
    path
}

#[test]
fn an_unconverged_run_writes_nothing_and_exits_3_unless_allowed() {
    let y = fixture("y-bifurcation.toml");
    let dir = fresh_path("unconverged");
    let out = sphygmo(&["simulate", "--network", y.to_str().unwrap(), "--beats", "2", "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(stdout(&out).contains("NOT CONVERGED after 2 beats"), "{}", stdout(&out));
    assert!(stderr(&out).contains("Nothing was written") && stderr(&out).contains("--allow-unconverged"));
    assert!(!dir.exists(), "a folder the run created is removed again when nothing is written");

    let out = sphygmo(&[
        "simulate",
        "--network",
        y.to_str().unwrap(),
        "--beats",
        "2",
        "--out",
        dir.to_str().unwrap(),
        "--allow-unconverged",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["converged"], false);
    let csv = std::fs::read_to_string(dir.join("waveforms.csv")).unwrap();
    assert!(csv.lines().take(5).any(|l| l == "# converged = false"), "{}", &csv[..300]);
    assert!(csv.lines().next().unwrap().contains("NOT CONVERGED"));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn out_into_a_file_fails_before_the_run() {
    let dir = temp_dir("out-file");
    let file = dir.join("a-file");
    std::fs::write(&file, "keep me").unwrap();
    let out = sphygmo(&["simulate", "--out", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("is a file, not a folder"), "{}", stderr(&out));
    assert!(!stdout(&out).contains("steady state"), "the run went ahead before the refusal");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep me");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_failed_run_leaves_the_previous_outputs_untouched() {
    let dir = temp_dir("keep-old");
    std::fs::write(dir.join("summary.json"), "{\"old\": true}\n").unwrap();
    let diverging = fixture("diverging.toml");
    let out =
        sphygmo(&["simulate", "--network", diverging.to_str().unwrap(), "--out", dir.to_str().unwrap(), "--plot"]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(std::fs::read_to_string(dir.join("summary.json")).unwrap(), "{\"old\": true}\n");
    let names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names, vec!["summary.json".to_string()], "nothing else, no staging folder");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn the_output_folder_carries_a_manifest_of_what_wrote_it() {
    let y = fixture("y-bifurcation.toml");
    let dir = fresh_path("manifest");
    let out = sphygmo(&["simulate", "--network", y.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    let csv = std::fs::read(dir.join("waveforms.csv")).unwrap();
    let entry = &manifest["files"]["waveforms.csv"];
    assert_eq!(entry["bytes"], csv.len());
    assert!(entry["command"].as_str().unwrap().contains("simulate"));
    assert!(entry["written_at"].as_str().unwrap().ends_with('Z'));
    let input = &entry["inputs"][0];
    assert_eq!(input["what"], "network");
    assert_eq!(input["path"], y.to_str().unwrap());
    assert_eq!(input["sha256"].as_str().unwrap().len(), 64);
    assert!(manifest["files"]["summary.json"].is_object());
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn an_implausible_result_is_an_error_not_a_summary() {
    // A sinus of Valsalva a billion times too compliant: refused by validation or, if it ran, by the result's
    // plausibility check (the ventricle's volume went negative); never a "steady state" with exit 0.
    let path = edited_standard_case("sinus", "sinus_compliance_ml_mmhg", "sinus_compliance_ml_mmhg = 1e9");
    let out = sphygmo(&["simulate", "--network", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", stdout(&out));
    let e = stderr(&out);
    assert!(!e.contains("panicked"), "{e}");
    assert!(e.contains("sinus_compliance_ml_mmhg") || e.contains("physically implausible"), "{e}");
    assert!(!stdout(&out).contains("cardiac output"), "a summary was printed: {}", stdout(&out));
    std::fs::remove_dir_all(path.parent().unwrap()).ok();
}

#[test]
fn site_names_that_would_break_the_csv_header_are_made_plain() {
    let y = std::fs::read_to_string(fixture("y-bifurcation.toml")).unwrap();
    assert!(y.contains("name = \"root\""), "the fixture names a site root");
    let dir = temp_dir("comma-site");
    let path = dir.join("net.toml");
    std::fs::write(&path, y.replacen("name = \"root\"", "name = \"root, \\\"proximal\\\"\"", 1)).unwrap();
    let out_dir = dir.join("out");
    let out = sphygmo(&["simulate", "--network", path.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = std::fs::read_to_string(out_dir.join("waveforms.csv")).unwrap();
    let header = csv.lines().find(|l| !l.starts_with('#')).unwrap();
    let rows: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).skip(1).collect();
    assert!(header.starts_with("time_s,root___proximal__pressure_mmhg,"), "{header}");
    assert_eq!(header.split(',').count(), rows[0].split(',').count(), "one column per header field");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_network_driven_by_a_prescribed_inflow_reports_no_ventricle() {
    let dir = temp_dir("inflow-summary");
    let yaml = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/openbf/single.yaml");
    let toml = dir.join("single.toml");
    let out = sphygmo(&["import", "openbf", yaml.to_str().unwrap(), "--out", toml.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let o = dir.join("out");
    let out = sphygmo(&[
        "simulate",
        "--network",
        toml.to_str().unwrap(),
        "--beats",
        "2",
        "--allow-unconverged",
        "--out",
        o.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.contains("driven by a prescribed inflow (no ventricle)"), "{text}");
    assert!(!text.contains("LV end-diastolic") && !text.contains("ejection fraction"), "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["driven_by"], "prescribed inflow");
    for key in ["ejection_fraction", "lv_edv_ml", "lv_esv_ml", "lv_peak_pressure_mmhg"] {
        assert!(json[key].is_null(), "{key} = {}", json[key]);
    }
    assert!(json["cardiac_output_l_min"].as_f64().unwrap() > 0.0);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_rerun_into_the_same_folder_leaves_no_stale_outputs_and_no_dead_staging() {
    let y = fixture("y-bifurcation.toml");
    let dir = temp_dir("stale");
    let d = dir.to_str().unwrap();
    let out = sphygmo(&["simulate", "--network", y.to_str().unwrap(), "--out", d, "--plot"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(dir.join("sites.png").exists());
    // A killed run's staging folder (its process long gone), and a file of the user's.
    std::fs::create_dir_all(dir.join(".sphygmo-staging-4000000000")).unwrap();
    std::fs::write(dir.join(".sphygmo-staging-4000000000").join("sites.png"), "partial").unwrap();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let out = sphygmo(&["simulate", "--network", y.to_str().unwrap(), "--set", "hr=90", "--out", d]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!dir.join("sites.png").exists(), "the 72 bpm plots beside the 90 bpm results");
    assert!(!dir.join(".sphygmo-staging-4000000000").exists(), "a dead run's staging folder was kept");
    assert_eq!(std::fs::read_to_string(dir.join("notes.txt")).unwrap(), "mine");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    let files = manifest["files"].as_object().unwrap();
    let mut names: Vec<&String> = files.keys().collect();
    names.sort();
    assert_eq!(names, vec!["summary.json", "waveforms.csv"]);
    assert!(files["summary.json"]["command"].as_str().unwrap().contains("hr=90"));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn no_output_replaces_an_input() {
    let dir = temp_dir("input-is-output");
    let net = dir.join("waveforms.csv");
    std::fs::copy(fixture("y-bifurcation.toml"), &net).unwrap();
    let before = std::fs::read(&net).unwrap();
    let out = sphygmo(&["simulate", "--network", net.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("would replace the input"), "{}", stderr(&out));
    assert_eq!(std::fs::read(&net).unwrap(), before);
    let yaml = dir.join("single.yaml");
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/openbf/single.yaml"), &yaml).unwrap();
    let out = sphygmo(&["import", "openbf", yaml.to_str().unwrap(), "--out", yaml.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("must name a .toml file"), "{}", stderr(&out));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_site_cannot_take_the_ventricles_columns() {
    let y = std::fs::read_to_string(fixture("y-bifurcation.toml")).unwrap();
    let dir = temp_dir("reserved-site");
    for name in ["lv", "aortic valve", "time"] {
        let path = dir.join("net.toml");
        std::fs::write(&path, y.replacen("name = \"root\"", &format!("name = \"{name}\""), 1)).unwrap();
        let out = sphygmo(&["simulate", "--network", path.to_str().unwrap(), "--out", dir.join("o").to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(1), "{name}");
        assert!(stderr(&out).contains("would be written as columns"), "{name}: {}", stderr(&out));
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn the_standard_case_states_its_calibration_and_reports_its_waveform_markers() {
    let out = sphygmo(&["simulate"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.contains("preset calibrated: Elv,max 6000 dyn/cm5"), "{text}");
    for marker in ["carotid velocity: ", "brachial flow: reverse ", "brachial - aortic root systolic", "radial pulse: "]
    {
        assert!(text.contains(marker), "{marker} missing in {text}");
    }
    // The carotid–femoral PWV, foot to foot over the sites' path difference (67.7 cm on the standard case).
    let line = text.lines().find(|l| l.starts_with("carotid-femoral pulse wave velocity")).expect("a PWV line");
    assert!(line.contains("over 67.7 cm"), "{line}");
    let pwv: f64 = line.split(": ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!((5.0..9.0).contains(&pwv), "{line}");

    // The thesis's preset says what it is and that it is not calibrated: CO and MAP high, pulse pressure low
    // (Preset's doc: CO 7.9 L/min, root 141/119 mmHg), where the calibrated case gives CO 6.1 and PP 56.
    let dir = fresh_path("preset-thesis");
    let out = sphygmo(&["simulate", "--preset", "thesis", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("preset thesis: Elv,max 1.0e4 dyn/cm5"), "{}", stdout(&out));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let root = &summary["sites"]["aortic root"];
    let (co, map, pp) = (
        summary["cardiac_output_l_min"].as_f64().unwrap(),
        root["mean_mmhg"].as_f64().unwrap(),
        root["pulse_pressure_mmhg"].as_f64().unwrap(),
    );
    assert!(co > 7.5 && map > 125.0 && pp < 25.0, "CO {co} L/min, MAP {map}, PP {pp} mmHg");
    assert_eq!(summary["parameters"]["pv"], 8.0);
}

#[test]
fn compare_puts_two_runs_side_by_side() {
    // The standard case against a wall twice as stiff: c0 scales with √E, so the carotid–femoral PWV by √2.
    let (a, b, plots) = (fresh_path("compare-a"), fresh_path("compare-b"), fresh_path("compare-plots"));
    for (dir, extra) in [(&a, None), (&b, Some("stiffness_scale=2"))] {
        let mut args = vec!["simulate", "--out", dir.to_str().unwrap()];
        if let Some(set) = extra {
            args.extend(["--set", set]);
        }
        let out = sphygmo(&args);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let out =
        sphygmo(&["compare", a.to_str().unwrap(), b.to_str().unwrap(), "--json", "--plot", plots.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let doc: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    let rows = doc["rows"].as_array().unwrap();
    let get = |q: &str| rows.iter().find(|r| r["quantity"] == q).unwrap_or_else(|| panic!("no row {q}"));
    for r in rows {
        let (x, y, d) = (r["a"].as_f64().unwrap(), r["b"].as_f64().unwrap(), r["difference"].as_f64().unwrap());
        assert!((d - (y - x)).abs() < 1e-12, "{r}");
    }
    let pwv = get("carotid-femoral PWV");
    let ratio = pwv["b"].as_f64().unwrap() / pwv["a"].as_f64().unwrap();
    assert!((ratio - 2f64.sqrt()).abs() < 0.05, "PWV ratio {ratio}");
    assert!(get("aortic root pulse pressure")["difference"].as_f64().unwrap() > 10.0);
    assert_eq!(get("cardiac output")["unit"], "L/min");
    for site in ["aortic_root", "radial"] {
        for ext in ["png", "svg"] {
            let f = plots.join(format!("compare_{site}.{ext}"));
            assert!(std::fs::metadata(&f).map(|m| m.len() > 1000).unwrap_or(false), "{} missing", f.display());
        }
    }
    // A folder that is not a run is refused, by name.
    let out = sphygmo(&["compare", a.to_str().unwrap(), plots.to_str().unwrap()]);
    assert!(!out.status.success() && stderr(&out).contains("summary.json"), "{}", stderr(&out));
    // `--run A --run B`, the flag spelling of the positional pair: the same table; one run, or both, refused.
    let (pa, pb) = (a.to_str().unwrap(), b.to_str().unwrap());
    let flags = sphygmo(&["compare", "--run", pa, "--run", pb]);
    assert!(flags.status.success(), "{}", stderr(&flags));
    assert_eq!(stdout(&flags), stdout(&sphygmo(&["compare", pa, pb])));
    let out = sphygmo(&["compare", "--run", pa]);
    assert!(out.status.code() == Some(1) && stderr(&out).contains("needs two runs' folders"), "{}", stderr(&out));
    let out = sphygmo(&["compare", "--run", pa, pb]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
}

#[test]
fn screen_json_ranks_all_27_parameters_beside_table_4_2() {
    // Loose steady state so that the 55 runs stay quick; the ranking's head does not depend on it.
    let out = sphygmo(&["screen", "--json", "--threads", "2", "--beats", "4", "--tolerance", "0.05"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["parameters"].as_array().unwrap();
    assert_eq!(rows.len(), 27);
    let mut ranks: Vec<u64> = rows.iter().map(|r| r["rank"].as_u64().unwrap()).collect();
    ranks.sort();
    assert_eq!(ranks, (1..=27).collect::<Vec<u64>>());
    for r in rows {
        for key in ["number", "name", "mean_rms_error", "rank", "thesis_rank"] {
            assert!(!r[key].is_null(), "{key} missing in {r}");
        }
    }
    let rank_of = |name: &str| rows.iter().find(|r| r["name"] == name).unwrap()["rank"].as_u64().unwrap();
    // The venous pressure (the stressed volume) leads, as in Table 4.2; zero-pressure volumes change nothing in a
    // closed loop whose stressed volume is set.
    assert!(rank_of("pv") <= 2, "{}", v);
    let lv_v0 = rows.iter().find(|r| r["name"] == "lv_v0").unwrap();
    assert!(lv_v0["mean_rms_error"].as_f64().unwrap() < 1e-3, "{lv_v0}");
    let rho = v["spearman_rho"].as_f64().unwrap();
    assert!(rho > 0.3 && rho <= 1.0, "ρ {rho}");
    assert_eq!(v["runs"].as_u64(), Some(55));
}

#[test]
fn screen_refuses_bad_steps_and_sets() {
    let out = sphygmo(&["screen", "--step", "0"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--step must lie in (0, 1]"));
    let out = sphygmo(&["screen", "--set", "kc=2"]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && e.contains("kc = 2 is outside its allowed range [0.4, 1]"), "{e}");
}

#[test]
fn screen_global_gives_sobol_indices_with_intervals() {
    // The 0-D closed loop: 8 base rows × 29 = 232 runs, a few seconds.
    let out = sphygmo(&["screen", "--global", "--model", "lumped", "--rows", "8", "--bootstrap", "50", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["parameters"].as_array().unwrap().len(), 27);
    assert_eq!(v["runs"].as_u64(), Some(8 * 29));
    let outputs = v["outputs"].as_array().unwrap();
    assert_eq!(outputs.len(), 6);
    // Some outputs may lose too many rows at N = 8 (failed runs); those that have indices carry 27 intervals.
    let with_indices: Vec<&serde_json::Value> = outputs.iter().filter(|o| o["indices"]["total"].is_array()).collect();
    assert!(!with_indices.is_empty(), "{v}");
    for o in with_indices {
        for i in o["indices"]["total"].as_array().unwrap() {
            let (lo, e, hi) = (i["lo"].as_f64().unwrap(), i["estimate"].as_f64().unwrap(), i["hi"].as_f64().unwrap());
            assert!(lo <= hi && e.is_finite(), "{i}");
        }
    }
    let split = v["influential"].as_array().unwrap().len() + v["not_influential"].as_array().unwrap().len();
    assert_eq!(split, 27);
}

#[test]
fn screen_refuses_a_network_without_the_sites_it_reads_before_any_run() {
    let net = fixture("y-bifurcation.toml");
    for extra in [&[][..], &["--global"][..]] {
        let mut args = vec!["screen", "--network", net.to_str().unwrap()];
        args.extend_from_slice(extra);
        let out = sphygmo(&args);
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && e.contains("the network has no site named") && !e.contains("panicked"), "{e}");
    }
}
