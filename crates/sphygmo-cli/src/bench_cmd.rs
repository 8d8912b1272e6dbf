//! `sphygmo bench`: the performance figures of issue #13, measured in one process, one timed run after another, each
//! on one thread. Four sections, selectable with `--sections` (default all, in this order):
//!
//! - **standard**: the standard case with the default physics (Zielke friction, viscoelastic walls, recursive memory)
//!   run to its periodic steady state, and a reference run at a quarter of the default time step (CFL/4), also to
//!   its periodic state; the largest difference of every site's systolic, diastolic and mean pressure and the
//!   relative difference of the cardiac output between the two, against the goals (0.5 s wall; 0.5 mmHg and 0.5 %).
//!   Keys: `standard_case_seconds`, `standard_case_beats`, `standard_case_steps`, `standard_case_nodes`,
//!   `standard_case_converged`, `standard_case_goal_seconds`, `node_updates_per_second` (nodes·steps/wall of the
//!   standard case's run), `reference_seconds`, `reference_steps`, `reference_beats`, `reference_converged`,
//!   `max_site_pressure_difference_mmhg`, `worst_site`, `worst_measure`, `cardiac_output_relative_difference`,
//!   `passes_accuracy`. Then the stepping before issue #13 in the same process (single-rate, from the uniform
//!   start; the rest of the code as now, so the ratio understates the gain over the old code):
//!   `single_rate_uniform_start_seconds`, `_beats`, `_steps`, and `speedup_vs_single_rate_uniform_start`.
//! - **library**: 16 points of the thesis's library (`library build`'s defaults: grid 4, default ranges, screening
//!   and physics), evenly spread over the kept points (indices round(k·(n−1)/15)), run one after the other on one
//!   thread. Keys: `library_seconds_per_run` (mean of the runs' own wall times), `library_points_timed`,
//!   `library_kept_points`, `library_estimated_minutes_2_cores` (kept · seconds per run / 2 / 60),
//!   `library_goal_minutes_2_cores`, `library_mean_beats`, `library_unconverged_runs`, `library_failed_runs`,
//!   `library_screening_seconds` (the screening in the reduced lumped model, on one thread, timed apart).
//! - **adan56**: Boileau et al. 2015's ADAN56 network (elastic, `DIR/boileau2015_adan56/openbf_adan56.yaml`, `--data
//!   DIR`) run as `benchmark run` runs it, but for exactly `--adan56-cycles` cycles (not judged periodic). Keys:
//!   `adan56_seconds_per_cycle`, `adan56_node_updates_per_second`, `adan56_nodes`, `adan56_steps`, `adan56_cycles`,
//!   `adan56_root_systolic_mmhg`, `adan56_root_diastolic_mmhg` (the first segment's mid-point over the last cycle),
//!   `adan56_goal_seconds_per_cycle`; then the same on two threads (`--threads 2`): `adan56_seconds_per_cycle_2_threads`,
//!   `adan56_second_core_speedup`, `adan56_2_threads_max_root_pressure_difference_mmhg` (zero: the split computes
//!   what one thread does). Without the data, an error if the section was asked for by name; with the
//!   default sections a note on standard error and null for these keys.
//! - **memory** (slow: minutes): the standard case, fully damped, run for the same number of beats (`--beats`) from
//!   the same initial state with the thesis's direct history sums over their converged windows and with the
//!   recursive sums of exponentials; the two runs' wall times, their ratio, and how far their site pressures differ
//!   over the last beat. Keys (as before this command had sections): `beats`, `nodes`, `steps`, `direct_seconds`,
//!   `recursive_seconds`, `ratio`, `direct_node_updates_per_second`, `max_pressure_difference_mmhg`, `window_s`,
//!   `stride`, and `memory_recursive_node_updates_per_second`.
//!
//! **Changed key**: `node_updates_per_second` was the memory section's recursive-sums rate over `--beats` beats; it
//! is now the standard case's rate to its periodic state. That rate is now `memory_recursive_node_updates_per_second`;
//! when the standard section does not run but the memory section does, `node_updates_per_second` keeps the old
//! meaning (the memory section's recursive rate), and `node_updates_per_second_source` says which it is
//! (`"standard"` or `"memory"`).

use crate::benchmark_cmd::{run_network, simulation_for, RunControl};
use crate::import_cmd::load_openbf;
use crate::library_cmd::BuildArgs;
use crate::simulate_cmd::flag_error;
use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, Parser, ValueEnum};
use serde_json::{json, Map, Value};
use sphygmo::estimate::library::{plan, RunOutcome};
use sphygmo::solver::{MemoryKind, Probe, RunResult};
use sphygmo::{Network, Simulation, SimulationResult};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The goals of issue #13, printed next to the figures.
const STANDARD_GOAL_SECONDS: f64 = 0.5;
const ACCURACY_GOAL_MMHG: f64 = 0.5;
const ACCURACY_GOAL_CO: f64 = 0.005;
const LIBRARY_GOAL_MINUTES_2_CORES: f64 = 2.0;
const ADAN56_GOAL_SECONDS_PER_CYCLE: f64 = 0.8;
/// Library points timed.
const LIBRARY_POINTS: usize = 16;
/// The ADAN56 configuration under `--data`.
const ADAN56_YAML: &str = "boileau2015_adan56/openbf_adan56.yaml";

#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug, ValueEnum)]
pub enum Section {
    /// The standard case to its periodic state, and its quarter-step reference.
    Standard,
    /// 16 runs of the thesis's library.
    Library,
    /// ADAN56 (elastic) for a fixed number of cycles.
    #[value(name = "adan56")]
    Adan56,
    /// Direct against recursive memory sums (minutes).
    Memory,
}

#[derive(Args)]
pub struct BenchArgs {
    /// The sections to run, a comma list of standard, library, adan56, memory (default: all, in that order; memory
    /// takes minutes).
    #[arg(long, value_enum, value_delimiter = ',', value_name = "LIST")]
    pub sections: Vec<Section>,
    /// The benchmark data folder (holding boileau2015_adan56/), for the adan56 section.
    #[arg(long, value_name = "DIR", default_value = "../shared/benchmarks")]
    pub data: PathBuf,
    /// Cardiac cycles of the adan56 section's run (exactly this many: it is not stopped at, nor judged on, its
    /// periodic state).
    #[arg(long, default_value_t = 3, value_name = "N")]
    pub adan56_cycles: usize,
    /// Beats each run of the memory section takes (both from the same initial state).
    #[arg(long, default_value_t = 3)]
    pub beats: usize,
    /// Longest history window of the direct sums (s); each node's friction window is min(this, 0.25·ρR0²/μ), the
    /// creep window min(this, 3.6·τ2), which converge the sums to about 1e-3.
    #[arg(long, default_value_t = 12.0, value_name = "SECONDS")]
    pub window: f64,
    /// The direct sums keep every k-th step, as the thesis did ("every 2 or 3 time steps"). 1 (the default) keeps
    /// all: the reference to the fits' accuracy, about 11 s a beat here. Since multirate stepping (issue #13) the
    /// standard case steps every 0.29 ms, so one kept step is already as coarse in time as every 3rd of the old
    /// 0.08 ms steps was; a stride of 3 now approximates the lags by 0.86 ms and differs from the recursive sums by
    /// 0.8 mmHg (0.25 mmHg with all steps kept).
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub stride: usize,
    /// Print one JSON object (the keys of the sections run) instead of the tables.
    #[arg(long)]
    pub json: bool,
}

/// Progress notes on standard error, for the tables only.
fn note(args: &BenchArgs, text: &str) {
    if !args.json {
        eprintln!("{text}");
    }
}

pub fn run_bench(args: BenchArgs) -> Result<ExitCode> {
    if args.beats == 0 {
        bail!("--beats must be at least 1");
    }
    if !(args.window > 0.0 && args.window <= 120.0) || args.stride == 0 {
        bail!("--window must lie in (0, 120] s and --stride be at least 1");
    }
    if !(1..=1000).contains(&args.adan56_cycles) {
        bail!("--adan56-cycles must lie in 1..=1000, got {}", args.adan56_cycles);
    }
    let explicit = !args.sections.is_empty();
    let mut sections = if explicit { args.sections.clone() } else { Section::value_variants().to_vec() };
    sections.sort();
    sections.dedup();
    // The ADAN56 data are checked before any timed run, so that a missing folder fails at once.
    let adan56_yaml = args.data.join(ADAN56_YAML);
    let mut adan56 = sections.contains(&Section::Adan56);
    if adan56 && !adan56_yaml.is_file() {
        let why = format!(
            "the ADAN56 benchmark configuration {} does not exist: give the benchmark data folder (holding \
             boileau2015_adan56/) with --data DIR (default ../shared/benchmarks, from the repository root)",
            adan56_yaml.display()
        );
        if explicit {
            bail!(why);
        }
        eprintln!("note: the adan56 section is skipped: {why}");
        adan56 = false;
    }

    let mut out = Map::new();
    let mut table = String::new();
    let mut standard_rate = None;
    for section in &sections {
        match section {
            Section::Standard => {
                note(&args, "standard case to its periodic state, then its quarter-step reference…");
                let (keys, text, rate) = standard()?;
                out.extend(keys);
                table.push_str(&text);
                standard_rate = Some(rate);
            }
            Section::Library => {
                note(&args, "library: screening the space, then 16 runs…");
                let (keys, text) = library()?;
                out.extend(keys);
                table.push_str(&text);
            }
            Section::Adan56 if adan56 => {
                note(&args, &format!("ADAN56: {} cycles…", args.adan56_cycles));
                let (keys, text) = adan56_section(&adan56_yaml, args.adan56_cycles)?;
                out.extend(keys);
                table.push_str(&text);
            }
            Section::Adan56 => {
                for key in [
                    "adan56_seconds_per_cycle",
                    "adan56_node_updates_per_second",
                    "adan56_nodes",
                    "adan56_steps",
                    "adan56_cycles",
                    "adan56_root_systolic_mmhg",
                    "adan56_root_diastolic_mmhg",
                ] {
                    out.insert(key.into(), Value::Null);
                }
                out.insert("adan56_goal_seconds_per_cycle".into(), json!(ADAN56_GOAL_SECONDS_PER_CYCLE));
            }
            Section::Memory => {
                let (keys, text) = memory(&args)?;
                out.extend(keys);
                table.push_str(&text);
            }
        }
        if !args.json {
            // Each section's table as soon as it is measured.
            print!("{table}");
            table.clear();
        }
    }
    match (standard_rate, out.get("memory_recursive_node_updates_per_second").cloned()) {
        (Some(rate), _) => {
            out.insert("node_updates_per_second".into(), json!(rate));
            out.insert("node_updates_per_second_source".into(), json!("standard"));
        }
        (None, Some(rate)) => {
            out.insert("node_updates_per_second".into(), rate);
            out.insert("node_updates_per_second_source".into(), json!("memory"));
        }
        (None, None) => {}
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&Value::Object(out))?);
    }
    Ok(ExitCode::SUCCESS)
}

fn run_simulation(builder: sphygmo::SimulationBuilder<'_>, what: &str) -> Result<SimulationResult> {
    let sim = builder.build().map_err(|e| anyhow!(flag_error(&e)))?;
    sim.run().with_context(|| format!("the {what} stopped"))
}

fn rate(r: &RunResult, seconds: f64) -> f64 {
    r.nodes as f64 * r.steps as f64 / seconds
}

/// The standard case to its periodic state and its quarter-step reference: keys, table, node updates per second.
fn standard() -> Result<(Map<String, Value>, String, f64)> {
    let net = Network::standard();
    let builder = Simulation::builder(&net);
    // The default CFL factor, as the builder holds it (the library's default, or the description's own).
    let default_cfl = builder.options().cfl;
    let main = run_simulation(builder, "standard case's run")?;
    let reference = run_simulation(Simulation::builder(&net).cfl(default_cfl / 4.0), "reference run")?;
    // The stepping before issue #13, in the same process: one rate for the whole tree, the uniform start.
    let old_way =
        run_simulation(Simulation::builder(&net).multirate(false).warm_start(false), "single-rate, uniform-start run")?;
    let o = &old_way.summary;
    let (s, r) = (&main.summary, &reference.summary);
    let mut max_diff = 0.0f64;
    let mut worst_site = String::new();
    let mut worst_measure = "";
    for (name, a) in &s.sites {
        let b = r.site(name).with_context(|| format!("the reference run has no site {name}"))?;
        for (measure, x, y) in [
            ("systolic", a.systolic_mmhg, b.systolic_mmhg),
            ("diastolic", a.diastolic_mmhg, b.diastolic_mmhg),
            ("mean", a.mean_mmhg, b.mean_mmhg),
        ] {
            let d = (x - y).abs();
            // A NaN difference is the worst of all, and stays so.
            if worst_site.is_empty() || d > max_diff || (d.is_nan() && !max_diff.is_nan()) {
                max_diff = d;
                worst_site = name.clone();
                worst_measure = measure;
            }
        }
    }
    let co_diff = (s.cardiac_output_l_min - r.cardiac_output_l_min).abs() / r.cardiac_output_l_min;
    let passes = max_diff <= ACCURACY_GOAL_MMHG && co_diff <= ACCURACY_GOAL_CO;
    let nups = rate(&main.run, s.wall_seconds);
    let mut m = Map::new();
    m.insert("standard_case_seconds".into(), json!(s.wall_seconds));
    m.insert("standard_case_goal_seconds".into(), json!(STANDARD_GOAL_SECONDS));
    m.insert("standard_case_beats".into(), json!(s.beats));
    m.insert("standard_case_steps".into(), json!(s.steps));
    m.insert("standard_case_nodes".into(), json!(s.nodes));
    m.insert("standard_case_converged".into(), json!(s.converged));
    m.insert("standard_case_cfl".into(), json!(default_cfl));
    m.insert("reference_seconds".into(), json!(r.wall_seconds));
    m.insert("reference_steps".into(), json!(r.steps));
    m.insert("reference_beats".into(), json!(r.beats));
    m.insert("reference_converged".into(), json!(r.converged));
    m.insert("reference_cfl".into(), json!(default_cfl / 4.0));
    m.insert("max_site_pressure_difference_mmhg".into(), json!(max_diff));
    m.insert("worst_site".into(), json!(worst_site));
    m.insert("worst_measure".into(), json!(worst_measure));
    m.insert("cardiac_output_l_min".into(), json!(s.cardiac_output_l_min));
    m.insert("reference_cardiac_output_l_min".into(), json!(r.cardiac_output_l_min));
    m.insert("cardiac_output_relative_difference".into(), json!(co_diff));
    m.insert("passes_accuracy".into(), json!(passes));
    m.insert("single_rate_uniform_start_seconds".into(), json!(o.wall_seconds));
    m.insert("single_rate_uniform_start_beats".into(), json!(o.beats));
    m.insert("single_rate_uniform_start_steps".into(), json!(o.steps));
    m.insert("speedup_vs_single_rate_uniform_start".into(), json!(o.wall_seconds / s.wall_seconds));

    let mut t = String::new();
    let periodic = |c: bool| if c { "periodic" } else { "NOT periodic" };
    t.push_str(&format!(
        "standard case, default physics, to its periodic state ({} nodes; goal ≤ {STANDARD_GOAL_SECONDS} s wall)\n",
        s.nodes
    ));
    t.push_str(&format!(
        "{:<26} {:>6} {:>6} {:>10} {:>10} {:>20}\n",
        "run", "CFL", "beats", "steps", "wall (s)", "node updates per s"
    ));
    for (what, cfl, x, result) in [
        ("default step", default_cfl, s, &main.run),
        ("quarter step (reference)", default_cfl / 4.0, r, &reference.run),
        ("single rate, uniform start", default_cfl, o, &old_way.run),
    ] {
        t.push_str(&format!(
            "{:<26} {:>6.4} {:>6} {:>10} {:>10.3} {:>20.3e}  {}\n",
            what,
            cfl,
            x.beats,
            x.steps,
            x.wall_seconds,
            rate(result, x.wall_seconds),
            periodic(x.converged)
        ));
    }
    t.push_str(&format!(
        "largest site pressure difference to the reference: {max_diff:.4} mmHg ({worst_measure} at the {worst_site}; \
         goal ≤ {ACCURACY_GOAL_MMHG} mmHg)\ncardiac output {:.4} L/min against {:.4} L/min: {:.3} % (goal ≤ {} %); \
         accuracy goals {}\n",
        s.cardiac_output_l_min,
        r.cardiac_output_l_min,
        100.0 * co_diff,
        100.0 * ACCURACY_GOAL_CO,
        if passes { "met" } else { "NOT met" }
    ));
    t.push_str(&format!(
        "multirate and the warm start: {:.1}× faster than single-rate stepping from the uniform start, in this \
         process\n\n",
        o.wall_seconds / s.wall_seconds
    ));
    Ok((m, t, nups))
}

/// `library build`'s own defaults, parsed from its arguments, so that this section follows them.
#[derive(Parser)]
struct LibraryDefaults {
    #[command(flatten)]
    build: BuildArgs,
}

/// 16 points of the thesis's library, run one after the other on one thread.
fn library() -> Result<(Map<String, Value>, String)> {
    let args = LibraryDefaults::try_parse_from(["library", "--out", "unused", "--space", "thesis"])
        .context("library build's default arguments")?
        .build;
    let net = args.network.load()?;
    let physics = args.library_physics(&net)?;
    let (_space, grid, criteria) = args.screened.resolve()?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let started = Instant::now();
    let header = pool.install(|| plan(&net, physics, &grid, criteria)).context("the screening cannot run")?;
    let screening_s = started.elapsed().as_secs_f64();
    let n = header.points.len();
    if n == 0 {
        bail!("the library's screening kept no points");
    }
    let chosen: Vec<usize> =
        (0..LIBRARY_POINTS).map(|k| ((k * (n - 1)) as f64 / (LIBRARY_POINTS - 1) as f64).round() as usize).collect();
    let mut walls = Vec::new();
    let mut beats = Vec::new();
    let (mut failed, mut unconverged) = (0, 0);
    for &i in &chosen {
        let run = pool.install(|| header.run(&net, header.points[i]));
        walls.push(run.wall_s);
        match &run.outcome {
            RunOutcome::Ran { converged, beats: b, .. } => {
                beats.push(*b as f64);
                unconverged += usize::from(!converged);
            }
            _ => failed += 1,
        }
    }
    let per_run = walls.iter().sum::<f64>() / walls.len() as f64;
    let mean_beats = (!beats.is_empty()).then(|| beats.iter().sum::<f64>() / beats.len() as f64);
    let minutes = n as f64 * per_run / 2.0 / 60.0;
    let mut m = Map::new();
    m.insert("library_seconds_per_run".into(), json!(per_run));
    m.insert("library_points_timed".into(), json!(walls.len()));
    m.insert("library_kept_points".into(), json!(n));
    m.insert("library_estimated_minutes_2_cores".into(), json!(minutes));
    m.insert("library_goal_minutes_2_cores".into(), json!(LIBRARY_GOAL_MINUTES_2_CORES));
    m.insert("library_mean_beats".into(), json!(mean_beats));
    m.insert("library_unconverged_runs".into(), json!(unconverged));
    m.insert("library_failed_runs".into(), json!(failed));
    m.insert("library_screening_seconds".into(), json!(screening_s));
    let t = format!(
        "library (library build's defaults: {} of {} grid points kept, screened in {screening_s:.1} s on one \
         thread)\n{:<34} {:>14} {:>12} {:>26}\n{:<34} {:>14.3} {:>12} {:>26.1}\n{} not steady, {} failed; goal ≤ \
         {LIBRARY_GOAL_MINUTES_2_CORES} min on 2 cores\n\n",
        n,
        grid.len(),
        "runs timed (evenly spread points)",
        "wall per run (s)",
        "mean beats",
        "whole library, 2 cores (min)",
        walls.len(),
        per_run,
        mean_beats.map_or("-".into(), |b| format!("{b:.1}")),
        minutes,
        unconverged,
        failed
    );
    Ok((m, t))
}

/// ADAN56 (elastic) as `benchmark run` runs it, for exactly `cycles` cycles: on one thread, then with the second
/// core (`--threads 2`), from the same start; the root pressures of the two runs agree to round-off.
fn adan56_section(yaml: &Path, cycles: usize) -> Result<(Map<String, Value>, String)> {
    let (imported, net) = load_openbf(yaml, None)?;
    let root = Probe {
        name: net.segments()[0].name.clone(),
        segment: 0,
        position: 0.5 * (net.geometry()[0].nodes() - 1) as f64,
    };
    let run = |threads: usize| -> Result<(RunResult, f64)> {
        let control = RunControl { dx_cm: None, cfl: None, tolerance: 1e-4, max_cycles: cycles, threads };
        control.check(imported.solver.cfl)?;
        // Exactly `cycles` cycles: the periodic-state test cannot stop a run before its least number of cycles.
        let builder = simulation_for(&net, imported.solver.cfl, &control).min_beats(cycles).beats(cycles);
        run_network(builder, std::slice::from_ref(&root))
    };
    let (result, wall) = run(1)?;
    let (result2, wall2) = run(2)?;
    let p = &result.recording.traces[0].pressure_mmhg;
    let (lo, hi) = p.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
    let two_thread_difference =
        p.iter().zip(&result2.recording.traces[0].pressure_mmhg).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let per_cycle = wall / result.beats as f64;
    let per_cycle2 = wall2 / result2.beats as f64;
    let nups = rate(&result, wall);
    let mut m = Map::new();
    m.insert("adan56_seconds_per_cycle".into(), json!(per_cycle));
    m.insert("adan56_goal_seconds_per_cycle".into(), json!(ADAN56_GOAL_SECONDS_PER_CYCLE));
    m.insert("adan56_node_updates_per_second".into(), json!(nups));
    m.insert("adan56_nodes".into(), json!(result.nodes));
    m.insert("adan56_steps".into(), json!(result.steps));
    m.insert("adan56_cycles".into(), json!(result.beats));
    m.insert("adan56_root_systolic_mmhg".into(), json!(hi));
    m.insert("adan56_root_diastolic_mmhg".into(), json!(lo));
    m.insert("adan56_seconds_per_cycle_2_threads".into(), json!(per_cycle2));
    m.insert("adan56_second_core_speedup".into(), json!(per_cycle / per_cycle2));
    m.insert("adan56_2_threads_max_root_pressure_difference_mmhg".into(), json!(two_thread_difference));
    let t = format!(
        "ADAN56, elastic ({}; {} segments, {} nodes), {} cycles from the same start as `benchmark run`\n{:>8} {:>8} \
         {:>10} {:>10} {:>16} {:>20} {:>28}\n{:>8} {:>8} {:>10} {:>10.2} {:>16.3} {:>20.3e} {:>28}\n{:>8} {:>8} {:>10} \
         {:>10.2} {:>16.3} {:>20.3e} {:>28}\nsecond core: {:.2}× (root pressures within {:.1e} mmHg); goal ≤ \
         {ADAN56_GOAL_SECONDS_PER_CYCLE} s per cycle\n\n",
        yaml.display(),
        net.segments().len(),
        result.nodes,
        result.beats,
        "threads",
        "cycles",
        "steps",
        "wall (s)",
        "per cycle (s)",
        "node updates per s",
        "root pressure, last (mmHg)",
        1,
        result.beats,
        result.steps,
        wall,
        per_cycle,
        nups,
        format!("{lo:.2}–{hi:.2}"),
        2,
        result2.beats,
        result2.steps,
        wall2,
        per_cycle2,
        rate(&result2, wall2),
        "",
        per_cycle / per_cycle2,
        two_thread_difference,
    );
    Ok((m, t))
}

struct Timed {
    result: RunResult,
    seconds: f64,
}

fn memory_run(memory: MemoryKind, beats: usize) -> Result<Timed> {
    let net = Network::standard();
    // Exactly `beats` beats: the steady-state test cannot stop a run before its least number of beats.
    let builder = Simulation::builder(&net).memory(memory).beats(beats).min_beats(beats);
    let outcome = run_simulation(builder, "benchmark run")?;
    Ok(Timed { seconds: outcome.summary.wall_seconds, result: outcome.run })
}

/// Direct against recursive memory sums over `--beats` beats of the standard case.
fn memory(args: &BenchArgs) -> Result<(Map<String, Value>, String)> {
    note(args, &format!("memory: {} beats with direct history sums (this is the slow one)…", args.beats));
    let direct = memory_run(MemoryKind::Direct { window_s: args.window, stride: args.stride }, args.beats)?;
    note(args, &format!("memory: {} beats with recursive sums…", args.beats));
    let recursive = memory_run(MemoryKind::Recursive, args.beats)?;
    let mut max_diff = 0.0f64;
    let mut worst_site = String::new();
    for (a, b) in direct.result.recording.traces.iter().zip(&recursive.result.recording.traces) {
        for (x, y) in a.pressure_mmhg.iter().zip(&b.pressure_mmhg) {
            if (x - y).abs() > max_diff {
                max_diff = (x - y).abs();
                worst_site = a.name.clone();
            }
        }
    }
    let timed_rate = |t: &Timed| rate(&t.result, t.seconds);
    let ratio = direct.seconds / recursive.seconds;
    let mut m = Map::new();
    m.insert("beats".into(), json!(args.beats));
    m.insert("nodes".into(), json!(recursive.result.nodes));
    m.insert("steps".into(), json!(recursive.result.steps));
    m.insert("direct_seconds".into(), json!(direct.seconds));
    m.insert("recursive_seconds".into(), json!(recursive.seconds));
    m.insert("ratio".into(), json!(ratio));
    m.insert("memory_recursive_node_updates_per_second".into(), json!(timed_rate(&recursive)));
    m.insert("direct_node_updates_per_second".into(), json!(timed_rate(&direct)));
    m.insert("max_pressure_difference_mmhg".into(), json!(max_diff));
    m.insert("window_s".into(), json!(args.window));
    m.insert("stride".into(), json!(args.stride));
    let mut t = format!(
        "memory terms: standard case, Zielke friction and viscoelastic walls, {} beats, {} nodes, {} steps\n",
        args.beats, recursive.result.nodes, recursive.result.steps
    );
    t.push_str(&format!("{:<38} {:>10} {:>22}\n", "memory terms", "wall (s)", "node updates per s"));
    t.push_str(&format!(
        "{:<38} {:>10.2} {:>22.3e}\n",
        format!("direct sums (window ≤ {} s, stride {})", args.window, args.stride),
        direct.seconds,
        timed_rate(&direct)
    ));
    t.push_str(&format!(
        "{:<38} {:>10.3} {:>22.3e}\n",
        "recursive sums of exponentials",
        recursive.seconds,
        timed_rate(&recursive)
    ));
    t.push_str(&format!("ratio direct/recursive: {ratio:.1}\n"));
    t.push_str(&format!(
        "largest difference of the site pressures over the last beat: {max_diff:.4} mmHg (at the {worst_site})\n\n"
    ));
    Ok((m, t))
}
