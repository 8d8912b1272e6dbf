//! The `sphygmo network` commands, run as a user runs them.

mod common;
use common::*;

use std::path::{Path, PathBuf};

fn repo_tests_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests")
}

/// Table 3.4, "calculated Q" (ml/s), elements 1..28.
const TABLE_3_4: [f64; 28] = [
    100.82, 54.00, 42.36, 16.47, 7.64, 4.07, 0.93, 22.43, 12.56, 9.88, 9.88, 14.51, 1.19, 2.74, 4.58, 5.30, 5.30, 4.58,
    2.74, 1.19, 11.63, 5.15, 15.59, 1.19, 3.57, 1.72, 0.29, 0.64,
];

#[test]
fn flows_csv_reproduces_table_3_4() {
    let out = sphygmo(&["network", "flows", "--format", "csv"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("element,name,q_ml_s"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 28);
    for (row, expected) in rows.iter().zip(TABLE_3_4) {
        let fields: Vec<&str> = row.split(',').collect();
        assert_eq!(fields.len(), 3, "{row}");
        let q: f64 = fields[2].parse().unwrap();
        assert_eq!(fields[2].split('.').nth(1).map(str::len), Some(2), "two decimals: {row}");
        assert!((q - expected).abs() <= 0.02, "{row}: expected {expected}");
    }
}

#[test]
fn every_broken_network_is_refused_with_a_message_naming_the_problem() {
    let dir = repo_tests_dir().join("broken-networks");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 12, "only {} broken networks", files.len());
    for file in files {
        let bytes = std::fs::read(&file).unwrap();
        let first = String::from_utf8_lossy(bytes.split(|&b| b == b'\n').next().unwrap()).to_string();
        let expect = first.strip_prefix("# expect: ").unwrap_or_else(|| panic!("{}: no expect line", file.display()));
        let out = sphygmo(&["network", "check", file.to_str().unwrap()]);
        // The message without the file's path, so that a file name cannot satisfy the check.
        let stdout = String::from_utf8_lossy(&out.stdout).replace(file.to_str().unwrap(), "FILE");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{}: exit code; stdout {stdout} stderr {stderr}", file.display());
        assert!(!stderr.contains("panicked"), "{}: panicked: {stderr}", file.display());
        assert!(stdout.contains(expect), "{}: expected {expect:?} in\n{stdout}", file.display());
    }
}

#[test]
fn parse_errors_give_line_and_column() {
    for name in ["bad-toml", "truncated", "mistyped-field", "unknown-field"] {
        let file = repo_tests_dir().join(format!("broken-networks/{name}.toml"));
        let out = sphygmo(&["network", "check", file.to_str().unwrap()]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains("line ") && stdout.contains("column"), "{name}: {stdout}");
    }
}

#[test]
fn valid_networks_pass_check() {
    let file = repo_tests_dir().join("networks/y-bifurcation.toml");
    let out = sphygmo(&["network", "check", file.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stdout));
}

#[test]
fn exported_standard_case_checks_clean_and_shows() {
    let out = sphygmo(&["network", "export"]);
    assert!(out.status.success());
    let path = std::env::temp_dir().join(format!("sphygmo-export-{}.toml", std::process::id()));
    std::fs::write(&path, &out.stdout).unwrap();
    let check = sphygmo(&["network", "check", path.to_str().unwrap()]);
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stdout));
    let show = sphygmo(&["network", "show", "--network", path.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&show.stdout);
    assert!(show.status.success());
    assert!(text.contains("28 segments, 12 junctions, 16 terminals"), "{text}");
    std::fs::remove_file(path).ok();
}

/// `network check` takes the file as `--network FILE`, as every other command does, or positionally as before;
/// both at once, or neither, is refused by the parser.
#[test]
fn network_check_takes_the_network_flag_and_the_old_positional_file() {
    let out = sphygmo(&["network", "export"]);
    let path = std::env::temp_dir().join(format!("sphygmo-check-flag-{}.toml", std::process::id()));
    std::fs::write(&path, &out.stdout).unwrap();
    let p = path.to_str().unwrap();
    let flag = sphygmo(&["network", "check", "--network", p]);
    let positional = sphygmo(&["network", "check", p]);
    assert!(flag.status.success(), "{}", stderr(&flag));
    assert_eq!(flag.stdout, positional.stdout);
    assert!(stdout(&flag).contains("valid: 28 segments"), "{}", stdout(&flag));
    for args in [vec!["network", "check", "--network", p, p], vec!["network", "check"]] {
        let out = sphygmo(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(stderr(&out).contains("--network <FILE>"), "{args:?}: {}", stderr(&out));
    }
    std::fs::remove_file(path).ok();
}

/// Every column of `network show` names its quantity's unit.
#[test]
fn network_show_headers_carry_units() {
    let out = sphygmo(&["network", "show"]);
    assert!(out.status.success());
    let text = stdout(&out);
    let mut lines = text.lines().skip_while(|l| !l.trim_start().starts_with("id"));
    let (names, units) = (lines.next().unwrap(), lines.next().unwrap());
    for name in ["L (cm)", "dx (cm)", "A0 prox", "A0 dist", "E", "c0 prox", "c0 dist", "Q in", "leakage", "Z0", "Cs"] {
        assert!(names.contains(name), "{name} missing: {names}");
    }
    for unit in ["(cm²)", "(10⁶ dyn/cm²)", "(mm)", "(cm/s)", "(ml/s)", "(PRU)", "(ml/mmHg)"] {
        assert!(units.contains(unit), "{unit} missing: {units}");
    }
    assert!(!names.contains("E 1e6") && !names.contains("c0p") && !names.contains(" leak "), "{names}");
    assert!(text.contains("leakage = mean flow lost to side branches along it"), "{text}");
}

#[test]
fn a_missing_file_is_a_clear_error() {
    let out = sphygmo(&["network", "show", "--network", "/nonexistent/net.toml"]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("cannot read /nonexistent/net.toml"), "{stderr}");
}

/// The y-bifurcation with one substitution, written to a file of its own.
fn variant(dir: &Path, name: &str, from: &str, to: &str) -> PathBuf {
    let base = std::fs::read_to_string(repo_tests_dir().join("networks/y-bifurcation.toml")).unwrap();
    assert!(base.contains(from), "{name}: {from:?} is not in the y-bifurcation");
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, base.replacen(from, to, 1)).unwrap();
    path
}

/// `check` and `simulate` both refuse it: exit code 1 (not a panic's 101), the message naming `expect`.
fn assert_refused(path: &Path, expect: &str) {
    let p = path.to_str().unwrap();
    for args in [vec!["network", "check", p], vec!["simulate", "--network", p, "--beats", "1"]] {
        let out = sphygmo(&args);
        let text = format!("{}{}", stdout(&out), stderr(&out)).replace(p, "FILE");
        assert_eq!(out.status.code(), Some(1), "{args:?}: {text}");
        assert!(!text.contains("panicked"), "{args:?}: {text}");
        assert!(text.contains(expect), "{args:?}: expected {expect:?} in\n{text}");
    }
}

#[test]
fn out_of_range_fields_are_refused_with_field_value_and_unit() {
    let dir = temp_dir("ranges");
    let cases = [
        (
            "length",
            "length_cm = 15.0",
            "length_cm = 1e30",
            "field `length_cm`: must lie in [0.01, 1000] cm, got 1e30 cm",
        ),
        ("nan", "distal_area_cm2 = 2.0", "distal_area_cm2 = nan", "field `distal_area_cm2`: must be a finite number"),
        (
            "sinus",
            "sinus_compliance_ml_mmhg = 0.0667",
            "sinus_compliance_ml_mmhg = 1e9",
            "heart, field `sinus_compliance_ml_mmhg`: must lie in [0.005, 1] ml/mmHg, got 1e9 ml/mmHg",
        ),
        (
            "density",
            "density_g_cm3 = 1.04",
            "density_g_cm3 = 1e-30",
            "blood, field `density_g_cm3`: must lie in [0.5, 2] g/cm³, got 1e-30 g/cm³",
        ),
        (
            "modulus",
            "young_modulus_dyn_cm2 = 4.0e6",
            "young_modulus_dyn_cm2 = 1e30",
            "segment 1 (\"aorta\"), field `young_modulus_dyn_cm2`: must lie in [1000, 1e10] dyn/cm², got 1e30",
        ),
        (
            "loop",
            "venous_compliance_ml_mmhg = 100.0",
            "venous_compliance_ml_mmhg = -3",
            "loop, field `venous_compliance_ml_mmhg`: must be a positive number",
        ),
        (
            "fraction",
            "fraction = 0.0",
            "fraction = -0.5",
            "site \"root\", field `fraction`: must lie in [0, 1], got -0.5",
        ),
        ("emin", "e_min_mmhg_ml = 0.1", "e_min_mmhg_ml = 1e300", "heart.left, field `e_min_mmhg_ml`"),
        (
            "soft",
            "young_modulus_dyn_cm2 = 4.0e6",
            "young_modulus_dyn_cm2 = 1.0e4",
            "field `young_modulus_dyn_cm2`: gives the reference wave speed c0 at node 0",
        ),
    ];
    for (name, from, to, expect) in cases {
        assert_refused(&variant(&dir, name, from, to), expect);
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn grids_too_large_are_refused_before_allocation() {
    let dir = temp_dir("grids");
    // 46 M nodes used to pass `check` and abort `simulate` allocating 5.4 GB.
    let tiny_dx = variant(&dir, "tiny-dx", "[heart]", "[grid]\ntarget_dx_cm = 1e-5\nmin_nodes = 3\n\n[heart]");
    assert_refused(&tiny_dx, "grid, field `target_dx_cm`: must lie in [0.001, 100] cm, got 1e-5 cm");
    let intervals = variant(&dir, "intervals", "length_cm = 15.0", "length_cm = 15.0\ngrid_intervals = 1000000000000");
    assert_refused(&intervals, "field `grid_intervals`: 1000000000000 intervals give 1000000000001 nodes, more than the limit of 100000 nodes per segment");
    let min_nodes = variant(
        &dir,
        "min-nodes",
        "[heart]",
        "[grid]\ntarget_dx_cm = 1.0\nmin_nodes = 18446744073709551615\n\n[heart]",
    );
    assert_refused(&min_nodes, "grid, field `min_nodes`: must be at most 10000");
    // In range field by field, too many nodes together: 28 segments of 100 000 nodes.
    let total = repo_tests_dir().join("broken-networks/huge-total-nodes.toml");
    assert_refused(&total, "more than the limit of 1000000 in total");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn structural_nonsense_is_refused() {
    let dir = temp_dir("structure");
    let cases = [
        (
            "mirrored-root",
            "length_cm = 20.0",
            "length_cm = 20.0\nmirrored = true",
            "segment 1 (\"aorta\"), field `mirrored`: the root segment (fed by the heart) cannot be mirrored",
        ),
        (
            "root-daughter",
            "[heart]\nsegment = 1",
            "[heart]\nsegment = 3",
            "the root segment 3 (\"right branch\") is a daughter of junction 1",
        ),
        (
            "u32-max",
            "[heart]\nsegment = 1",
            "[heart]\nsegment = 4294967295",
            "heart, field `segment`: unknown segment id 4294967295",
        ),
        (
            "entry",
            "parent_entry_length_cm = 0.5",
            "parent_entry_length_cm = 25.0",
            "segment 1 (\"aorta\"), field `length_cm`: 20 cm is used up by its junctions' entry lengths",
        ),
        (
            "entry-sum",
            "\nentry_length_cm = 0.5",
            "\nentry_length_cm = 14.996",
            "segment 2 (\"left branch\"), field `length_cm`: 15 cm is used up",
        ),
    ];
    for (name, from, to, expect) in cases {
        assert_refused(&variant(&dir, name, from, to), expect);
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn show_lists_a_stenosis_and_the_parts_it_splits_its_segment_into() {
    let text = std::fs::read_to_string(repo_tests_dir().join("networks/y-bifurcation.toml")).unwrap();
    let at = text.find("[[segment]]\nid = 3").expect("segment 3 follows segment 2");
    let lesion = "[[segment.lesion]]\nkind = \"stenosis\"\ncenter_cm = 7.5\nlength_cm = 2.0\n\
                  area_reduction_percent = 75\n\n";
    let dir = temp_dir("lesion-show");
    let file = dir.join("stenosis.toml");
    std::fs::write(&file, format!("{}{lesion}{}", &text[..at], &text[at..])).unwrap();
    let out = sphygmo(&["network", "show", "--network", file.to_str().unwrap()]);
    let shown = stdout(&out);
    assert!(out.status.success(), "{}", stderr(&out));
    // The distal part takes the next free id, 4, and the table of lesions names segment, kind, degree and parts.
    assert!(shown.contains("  4 left branch (distal t"), "{shown}");
    assert!(shown.contains("centre cm") && shown.contains("length cm"), "{shown}");
    let row = shown.lines().find(|l| l.contains(" stenosis ") && l.contains("%")).expect("a lesion row");
    assert!(row.contains("left branch") && row.contains("7.50") && row.contains("75 % area reduction"), "{row}");
    assert!(row.trim_end().ends_with("2→4"), "{row}");
}
