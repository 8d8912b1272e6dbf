//! `sphygmo import openbf` and `sphygmo benchmark`, run as a user runs them, on the small fixtures in tests/openbf/.

mod common;
use common::*;

use std::path::Path;

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/openbf").join(name).display().to_string()
}

#[test]
fn import_writes_a_description_that_simulates() {
    let dir = temp_dir("import");
    let toml = dir.join("single.toml");
    let out = sphygmo(&["import", "openbf", &fixture("single.yaml"), "--out", toml.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&toml).unwrap();
    assert!(text.contains("tube_law = \"laplace\"") && text.contains("[inlet]") && text.contains("Ccfl = 0.9"));
    assert!(!text.contains("[heart]") && !text.contains("[loop]"));
    let sim = dir.join("sim");
    let out =
        sphygmo(&["simulate", "--network", toml.to_str().unwrap(), "--beats", "4", "--out", sim.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(sim.join("waveforms.csv").exists());
    // Printed when --out is not given.
    let out = sphygmo(&["import", "openbf", &fixture("bifurcation.yaml")]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("reflection_coefficient = 0.3"));
}

#[test]
fn import_errors_are_clear() {
    let out = sphygmo(&["import", "openbf", &fixture("malformed.yaml")]);
    assert_eq!(out.status.code(), Some(1));
    let e = stderr(&out);
    assert!(e.contains("malformed.yaml") && e.contains("line"), "{e}");
    let out = sphygmo(&["import", "openbf", &fixture("unknown_key.yaml")]);
    let e = stderr(&out);
    assert!(e.contains("unknown field `thickness`"), "{e}");
    let out = sphygmo(&["import", "openbf", &fixture("viscoelastic.yaml")]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("wall = \"kelvin-voigt\""), "{}", stderr(&out));
    let out = sphygmo(&["import", "openbf", &fixture("single.yaml"), "--inlet", "/nonexistent/inlet.dat"]);
    let e = stderr(&out);
    assert!(e.contains("cannot read the inlet file /nonexistent/inlet.dat"), "{e}");
    let out = sphygmo(&["import", "openbf", "/nonexistent/net.yaml"]);
    assert!(stderr(&out).contains("cannot read /nonexistent/net.yaml"));
}

#[test]
fn benchmark_without_its_data_says_where_it_looked() {
    let out = sphygmo(&["benchmark", "boileau", "--data", "/nonexistent/benchmarks"]);
    assert_eq!(out.status.code(), Some(1));
    let e = stderr(&out);
    assert!(e.contains("/nonexistent/benchmarks does not exist") && e.contains("--data"), "{e}");
}

#[test]
fn benchmark_run_reports_time_per_cycle() {
    let out = sphygmo(&["benchmark", "run", &fixture("bifurcation.yaml"), "--max-cycles", "30", "--tolerance", "1e-3"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}{text}", stderr(&out));
    assert!(text.contains("per cardiac cycle") && text.contains("(periodic)"), "{text}");
}

/// The single-vessel fixture with one substitution and its inlet beside it; `import` and `benchmark run` must both
/// refuse it with exit code 1 (not a panic's 101), naming `expect`.
fn assert_import_refused(dir: &std::path::Path, name: &str, from: &str, to: &str, expect: &str) {
    let base = std::fs::read_to_string(fixture("single.yaml")).unwrap();
    assert!(base.contains(from), "{name}: {from:?} not in single.yaml");
    let yaml = dir.join(format!("{name}.yaml"));
    std::fs::write(&yaml, base.replacen(from, to, 1)).unwrap();
    std::fs::copy(fixture("single_inlet.dat"), dir.join("single_inlet.dat")).unwrap();
    let y = yaml.to_str().unwrap();
    for args in [vec!["import", "openbf", y], vec!["benchmark", "run", y, "--max-cycles", "1"]] {
        let out = sphygmo(&args);
        let e = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{args:?}: {e}");
        assert!(e.contains(expect), "{args:?}: expected {expect:?} in\n{e}");
    }
}

#[test]
fn import_refuses_huge_grids_and_out_of_range_values() {
    let dir = temp_dir("import-ranges");
    let cases = [
        // M = 1e12 used to abort the import allocating the grid.
        ("huge-m", "    L: 0.1\n", "    L: 0.1\n    M: 1000000000000\n", "openBF vessel `tube`: key `M`: must lie in [2, 99999] cells (at most 100000 nodes per vessel), got 1000000000000"),
        ("long", "L: 0.1", "L: 100.0", "openBF vessel `tube`: key `L`: must lie in [1e-4, 10] m, got 100 m"),
        ("huge-l", "L: 0.1", "L: 1.0e30", "key `L`: must lie in [1e-4, 10] m, got 1e30 m"),
        ("nan-e", "E: 700.0e3", "E: .nan", "key `E`: must be a finite number"),
        ("radius", "R0: 2.5e-3", "R0: -2.5e-3", "key `R0`: must be a positive number"),
        ("thickness", "h0: 0.3e-3", "h0: 0.0", "key `h0`: must be a positive number"),
        ("rho", "rho: 1060.0", "rho: 1.0e30", "openBF blood: key `rho`: must lie in [500, 2000] kg/m³, got 1e30 kg/m³"),
        ("cc", "Cc: 1.75e-10", "Cc: -1.0", "key `Cc`: must be a positive number"),
        ("gamma", "gamma_profile: 2", "gamma_profile: 1.0e9", "key `gamma_profile`: must lie in [0.1, 100], got 1e9"),
    ];
    for (name, from, to, expect) in cases {
        assert_import_refused(&dir, name, from, to, expect);
    }
    std::fs::remove_dir_all(dir).ok();
}
