//! Property-test fuzzing of the network parser, validator and derivation, and of the openBF import.
//!
//! Each case mutates a valid description's text — the embedded standard case, or an openBF-imported one (prescribed
//! inflow, Laplace law, Kelvin–Voigt wall) — by replacing numbers with hostile values (0, negatives, 1e30, 1e-30,
//! NaN and infinities, huge integers, arbitrary f64s), deleting lines, inserting lines that switch on options,
//! truncating and inserting junk bytes; then parses, validates and derives it, and if it is valid builds the solver's
//! model (without stepping). Nothing may panic, and whatever is accepted must have finite derived quantities and a
//! node count within the limits. The openBF test does the same to a YAML configuration through the import.
//!
//! The number of cases per test is `SPHYGMO_FUZZ_CASES` (default 3000, a few seconds each in the test profile); the
//! seed is fixed (`SPHYGMO_FUZZ_SEED` shifts it), so a run is reproducible, and failures are not persisted to files.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use sphygmo::import::openbf;
use sphygmo::network::{self, limits, Network};
use sphygmo::solver::{Model, Parameters, SolverOptions};
use std::sync::atomic::{AtomicUsize, Ordering};

const OPENBF_SINGLE: &str = include_str!("../../../tests/openbf/single.yaml");
const OPENBF_BIFURCATION: &str = include_str!("../../../tests/openbf/bifurcation.yaml");
const OPENBF_INLET: &str = include_str!("../../../tests/openbf/single_inlet.dat");

/// How many cases were refused at parsing, refused at validation, and accepted (printed with `--nocapture`).
static TALLY: [AtomicUsize; 3] = [AtomicUsize::new(0), AtomicUsize::new(0), AtomicUsize::new(0)];

fn tally(k: usize) {
    TALLY[k].fetch_add(1, Ordering::Relaxed);
}

fn cases() -> u32 {
    std::env::var("SPHYGMO_FUZZ_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(3000)
}

/// `SPHYGMO_FUZZ_SEED` (a number) shifts every test's seed, to explore beyond the fixed default.
fn runner(seed: u8) -> TestRunner {
    let shift: u8 = std::env::var("SPHYGMO_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    let seed = seed.wrapping_add(shift.wrapping_mul(16));
    let config = Config { cases: cases(), failure_persistence: None, max_shrink_iters: 2000, ..Config::default() };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]))
}

/// A hostile number as TOML (or YAML) text.
fn hostile_number() -> impl Strategy<Value = String> {
    let special = prop::sample::select(vec![
        "0",
        "0.0",
        "-0.0",
        "-1",
        "-1.0",
        "1e30",
        "-1e30",
        "1e-30",
        "-1e-30",
        "1e308",
        "-1e308",
        "1e-320",
        "nan",
        "inf",
        "-inf",
        "\"NaN\"",
        "\"1e30\"",
        "9223372036854775807",
        "-9223372036854775808",
        "18446744073709551615",
        "99999999999999999999",
        "1000000000000",
        "4294967295",
        "4294967296",
        "2",
        "1",
        "3",
        "0.5",
        "1e9",
        "1e-9",
        "true",
        "[]",
        "\"\"",
    ])
    .prop_map(str::to_string);
    prop_oneof![
        4 => special,
        3 => any::<f64>().prop_map(|x| if x.is_finite() { format!("{x:e}") } else { "nan".into() }),
        2 => (-1000i64..1000).prop_map(|k| k.to_string()),
        1 => (-30i32..30, 1u32..10).prop_map(|(e, m)| format!("{m}e{e}")),
    ]
}

/// Lines that switch on options or structure, with the table header they go under ("" for the end of the file).
fn hostile_line() -> impl Strategy<Value = (&'static str, &'static str)> {
    prop::sample::select(vec![
        ("[[segment]]", "mirrored = true"),
        ("[[segment]]", "grid_intervals = 1000000000000"),
        ("[[segment]]", "grid_intervals = 1"),
        ("[[segment]]", "grid_intervals = 99999"),
        ("[[segment]]", "wall_thickness_cm = 0.0"),
        ("[[segment]]", "wall_thickness_cm = 1e-30"),
        ("[[segment]]", "thickness_law = \"openbf\""),
        ("[[segment]]", "tube_law = \"laplace\""),
        ("[[segment]]", "taper = \"radius\""),
        ("[[segment]]", "wave_speed_cm_s = 1e30"),
        ("[[terminal]]", "reflection_coefficient = 1.0"),
        ("[[terminal]]", "reflection_coefficient = -1.0"),
        ("[[terminal]]", "characteristic_impedance_pru = 0.0"),
        ("[[terminal]]", "characteristic_impedance_pru = 1e30"),
        ("[[junction]]", "[[junction.daughter]]\nsegment = 1\ncontraction = 1.0\nentry_length_cm = 0.5\npedley_c = 1.85"),
        ("", "[[site]]\nname = \"x\"\nsegment = 1\nfraction = 2.0"),
        ("", "[physics]\nfriction = \"profile\"\nprofile_gamma = 1e-30\nwall = \"elastic\""),
        ("", "[[segment]]\nid = 99\nname = \"stray\"\nlength_cm = 1e30\nproximal_area_cm2 = 1.0\ndistal_area_cm2 = 1.0\nwave_speed_cm_s = 500.0"),
    ])
}

#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the value of the k-th `key = number` line (k modulo their count).
    Number(usize, String),
    DeleteLine(usize),
    InsertLine(usize, (&'static str, &'static str)),
    /// Keep this fraction of the bytes.
    Truncate(f64),
    Junk(f64, Vec<u8>),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        12 => (any::<usize>(), hostile_number()).prop_map(|(k, v)| Mutation::Number(k, v)),
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        3 => (any::<usize>(), hostile_line()).prop_map(|(k, l)| Mutation::InsertLine(k, l)),
        1 => (0.0..1.0f64).prop_map(Mutation::Truncate),
        1 => (0.0..1.0f64, prop::collection::vec(any::<u8>(), 1..8)).prop_map(|(f, b)| Mutation::Junk(f, b)),
    ]
}

/// Is this line `key = value` (or `key: value`) with a numeric value? Returns the byte offset of the value.
fn numeric_value_at(line: &str, sep: char) -> Option<usize> {
    let (key, rest) = line.split_once(sep)?;
    let key = key.trim().trim_start_matches("- ");
    if key.is_empty() || key.starts_with('#') || key.starts_with('[') {
        return None;
    }
    let value = rest.split('#').next()?.trim();
    value.parse::<f64>().ok()?;
    Some(line.len() - rest.len() + (rest.len() - rest.trim_start().len()))
}

fn apply(text: &str, mutations: &[Mutation], sep: char) -> Vec<u8> {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut bytes_ops = Vec::new();
    for m in mutations {
        match m {
            Mutation::Number(k, v) => {
                let numeric: Vec<(usize, usize)> =
                    lines.iter().enumerate().filter_map(|(i, l)| numeric_value_at(l, sep).map(|o| (i, o))).collect();
                if let Some(&(i, offset)) = numeric.get(k % numeric.len().max(1)) {
                    let line = &lines[i];
                    let end = line[offset..].find(" #").map_or(line.len(), |e| offset + e);
                    lines[i] = format!("{}{}{}", &line[..offset], v, &line[end..]);
                }
            }
            Mutation::DeleteLine(k) => {
                if !lines.is_empty() {
                    let i = k % lines.len();
                    lines.remove(i);
                }
            }
            Mutation::InsertLine(k, (header, line)) => {
                // After the k-th header of its table, where its field belongs; a whole table at the end.
                let headers: Vec<usize> = lines
                    .iter()
                    .enumerate()
                    .filter(|(_, l)| !header.is_empty() && l.trim_start().starts_with(header))
                    .map(|(i, _)| i)
                    .collect();
                let at = headers.get(k % headers.len().max(1)).map_or(lines.len(), |i| i + 1);
                lines.insert(at, line.to_string());
            }
            other => bytes_ops.push(other.clone()),
        }
    }
    let mut bytes = lines.join("\n").into_bytes();
    bytes.push(b'\n');
    for m in bytes_ops {
        match m {
            Mutation::Truncate(f) => bytes.truncate((f * bytes.len() as f64) as usize),
            Mutation::Junk(f, junk) => {
                let at = ((f * bytes.len() as f64) as usize).min(bytes.len());
                bytes.splice(at..at, junk);
            }
            _ => unreachable!(),
        }
    }
    bytes
}

fn changed_lines(base: &str, bytes: &[u8]) -> String {
    let text = String::from_utf8_lossy(bytes);
    let old: std::collections::HashSet<&str> = base.lines().collect();
    let new: Vec<&str> = text.lines().filter(|l| !old.contains(l)).take(6).collect();
    format!("{new:?}")
}

fn finite_all(what: &str, values: &[f64]) -> Result<(), TestCaseError> {
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(TestCaseError::fail(format!("accepted, but {what} has {v}")));
    }
    Ok(())
}

/// What a valid network must satisfy, and that the solver's model builds from it.
fn check_valid(net: &Network) -> Result<(), TestCaseError> {
    prop_assert!(net.node_count() <= limits::MAX_NODES, "{} nodes", net.node_count());
    for (s, g) in net.geometry().iter().enumerate() {
        prop_assert!(g.nodes() >= 3 && g.nodes() <= limits::MAX_SEGMENT_NODES, "segment {s}: {} nodes", g.nodes());
        prop_assert!(g.length_cm.is_finite() && g.length_cm > 0.0 && g.dx_cm.is_finite() && g.dx_cm > 0.0);
        for (what, v) in [
            ("area", &g.area0_cm2),
            ("radius", &g.radius_cm),
            ("thickness", &g.thickness_cm),
            ("c0", &g.c0_cm_s),
            ("Murray flow", &g.murray_flow_ml_s),
            ("leakage", &g.leakage_coefficient),
        ] {
            finite_all(what, v)?;
        }
        prop_assert!(g.area0_cm2.iter().chain(&g.c0_cm_s).all(|&x| x > 0.0), "segment {s}: area or c0 ≤ 0");
    }
    for t in net.terminals() {
        finite_all("terminal", &[t.z0_cgs, t.resistance_cgs, t.compliance_cgs, t.flow_ml_s])?;
        prop_assert!(t.z0_cgs >= 0.0 && t.resistance_cgs >= 0.0 && t.compliance_cgs >= 0.0);
    }
    finite_all("compliance", &[net.tree_compliance_cgs(), net.terminal_compliance_cgs()])?;
    for s in 0..net.segments().len() {
        prop_assert!(net.multiplicity(s) <= limits::MAX_MULTIPLICITY);
    }

    let params = Parameters::nominal(net);
    let mut options = SolverOptions::default();
    options.apply_description(net);
    let model = Model::new(net, &params, options);
    prop_assert_eq!(model.node_count(), net.node_count());
    finite_all("model c0", &model.law.iter().map(|l| l.c0).collect::<Vec<_>>())?;
    finite_all("model A0", &model.law.iter().map(|l| l.a0).collect::<Vec<_>>())?;
    finite_all("model phi", &model.phi)?;
    for j in &model.junctions {
        for b in &j.branches {
            finite_all("junction", &[b.x, b.f, b.k, b.lambda])?;
        }
    }
    for t in &model.terminals {
        finite_all("model terminal", &[t.z0, t.rs, t.cs])?;
    }
    prop_assert!(model.heart.period.is_finite() && model.heart.period > 0.0);
    finite_all("heart", &[model.heart.inertance_length, model.heart.c_sinus, model.heart.pth])?;
    Ok(())
}

fn run_description(bytes: &[u8]) -> Result<(), TestCaseError> {
    let Ok(description) = network::parse_toml_bytes(bytes) else {
        tally(0);
        return Ok(());
    };
    match Network::new(description) {
        Ok(net) => {
            tally(2);
            check_valid(&net)
        }
        Err(e) => {
            tally(1);
            // Every refusal names something: an element and a message.
            prop_assert!(!e.to_string().trim().is_empty());
            Ok(())
        }
    }
}

fn fuzz_text(seed: u8, base: &str, sep: char, run: impl Fn(&[u8]) -> Result<(), TestCaseError>) {
    let strategy = prop::collection::vec(mutation(), 1..4);
    let result = runner(seed).run(&strategy, |mutations| {
        let bytes = apply(base, &mutations, sep);
        // A failure names the lines that changed, to make a regression fixture of it.
        run(&bytes).map_err(|e| TestCaseError::fail(format!("{e}; changed lines: {}", changed_lines(base, &bytes))))
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let [parse, invalid, valid] = TALLY.each_ref().map(|t| t.swap(0, Ordering::Relaxed));
    eprintln!("seed {seed}: {parse} not parsed, {invalid} refused, {valid} accepted");
}

#[test]
fn mutated_standard_cases_are_refused_or_run() {
    fuzz_text(1, network::STANDARD_CASE_TOML, '=', run_description);
}

#[test]
fn mutated_imported_descriptions_are_refused_or_run() {
    // An openBF import as TOML: the prescribed inflow, the Laplace law, openBF's thickness law and terminals.
    let inlet = openbf::parse_inlet(OPENBF_INLET).expect("the fixture's inlet");
    let mut d = openbf::import(OPENBF_BIFURCATION, &inlet).expect("the fixture imports").description;
    d.physics.as_mut().expect("imports set physics").wall = network::WallChoice::KelvinVoigt;
    let physics = d.physics.as_mut().expect("set");
    physics.kelvin_voigt_b0_dyn_s_cm = Some(openbf::OPENBF_KELVIN_VOIGT_B0_DYN_S_CM);
    physics.kelvin_voigt_b1_dyn_s = Some(openbf::OPENBF_KELVIN_VOIGT_B1_DYN_S);
    let text = toml::to_string(&d).expect("serializes");
    Network::from_toml(&text).expect("the unmutated import is valid");
    fuzz_text(2, &text, '=', run_description);
}

#[test]
fn mutated_openbf_configurations_are_refused_or_run() {
    let run = |yaml: &[u8], inlet: &str| -> Result<(), TestCaseError> {
        let Ok(yaml) = std::str::from_utf8(yaml) else { return Ok(()) };
        let Ok(samples) = openbf::parse_inlet(inlet) else { return Ok(()) };
        match openbf::import(yaml, &samples) {
            Ok(imported) => match Network::new(imported.description) {
                Ok(net) => {
                    tally(2);
                    check_valid(&net)
                }
                Err(_) => {
                    tally(1);
                    Ok(())
                }
            },
            Err(e) => {
                tally(if matches!(e, openbf::ImportError::Yaml(_)) { 0 } else { 1 });
                prop_assert!(!e.to_string().trim().is_empty());
                Ok(())
            }
        }
    };
    for (seed, base) in [(3, OPENBF_SINGLE), (4, OPENBF_BIFURCATION)] {
        fuzz_text(seed, base, ':', |yaml| run(yaml, OPENBF_INLET));
    }
    // The inlet file too: its numbers mutated, the configuration intact.
    fuzz_text(5, OPENBF_INLET, ' ', |inlet| run(OPENBF_SINGLE.as_bytes(), &String::from_utf8_lossy(inlet)));
}
