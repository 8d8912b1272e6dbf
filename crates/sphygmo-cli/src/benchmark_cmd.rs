//! `sphygmo benchmark`: the field's benchmark networks.
//!
//! `benchmark boileau` runs Boileau et al. 2015's Benchmarks 2 (common carotid, "cca"), 3 (upper thoracic aorta,
//! "uta") and 4 (aortic bifurcation, "ibif") from their openBF configurations (geometry, outlets, inflow, blood,
//! velocity profile) with the walls of the paper's 1-D configuration ([`PaperWall`]; `--walls openbf` keeps the YAML's,
//! which are stiffer by 1–13 %), takes the last (periodic) cycle and
//! compares pressure and flow with the 3-D fluid–structure reference (`ref/B3D_*`) at the paper's sites, with the same
//! measures for the 1-D finite-volume scheme's results (`ref/FV_*`). The measures (Boileau et al. 2015, Section 3,
//! after Xiao, Alastruey and Figueroa 2014), over the n samples of one cycle:
//!
//! - pressure: ε_RMS = √(Σ((P − P3D)/P3D)²/n), ε_MAX = max|P − P3D|/P3D, ε_SYS = |max P − max P3D|/max P3D,
//!   ε_DIAS = |min P − min P3D|/min P3D;
//! - flow, normalized by the reference's maximum: ε_RMS = √(Σ((Q − Q3D)/max Q3D)²/n), ε_MAX = max|Q − Q3D|/max Q3D,
//!   ε_SYS = |max Q − max Q3D|/max Q3D, ε_DIAS = |min Q − min Q3D|/max Q3D.
//!
//! (The definitions are as recalled from the paper; its text was not at hand to check them word for word, see
//! DESIGN-NOTES.md.)
//!
//! Alignment: the 3-D reference is one cycle at 1 ms; the FV results are several cycles from t = 0 at 1 ms, of which
//! the last complete one is taken; sphygmo's recorded beat starts at a whole number of periods of its inflow, sampled
//! every 1 ms, so sphygmo and FV share t mod T sample by sample. The 3-D cycle does not start at the same phase in
//! every case: for the carotid (B2) the FV and sphygmo waveforms both lead it by 57 ms. With `--align fv` (the
//! default) one circular shift is found, the one that minimizes the RMS pressure difference between the FV cycle and
//! the 3-D cycle (within ±200 ms), and applied to both 1-D solutions alike, so the comparison stays fair; it is
//! printed. `--align none` compares t mod T as is.
//!
//! `benchmark run FILE.yaml` imports any openBF configuration, runs it to its periodic state and reports wall time
//! and time per cycle.

use crate::import_cmd::load_openbf;
use crate::output::{command_line, InputRecord, OutputSet};
use crate::plot::{line_plot, Panel, Series};
use crate::simulate_cmd::flag_error;
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use sphygmo::network::Network;
use sphygmo::solver::{Probe, RunResult};
use sphygmo::units::DYN_CM2_PER_MMHG;
use sphygmo::verify::boileau::{
    best_shift, radial_compliance_mm_per_kpa, relative_errors, shifted, with_paper_walls, Cycle, PaperWall,
    KPA_TO_MMHG, MEASURES,
};
use sphygmo::{Simulation, SimulationBuilder};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Subcommand)]
pub enum BenchmarkCommand {
    /// Boileau et al. 2015 Benchmarks 2–4 against the 3-D reference, side by side with the FV scheme's errors.
    Boileau(BoileauArgs),
    /// Import an openBF configuration, run it to its periodic state, report wall time and time per cycle.
    Run(RunArgs),
}

#[derive(Clone, Copy, PartialEq, Debug, ValueEnum)]
pub enum Case {
    Cca,
    Uta,
    Ibif,
    All,
}

#[derive(Args)]
pub struct BoileauArgs {
    #[arg(long, value_enum, default_value_t = Case::All)]
    pub case: Case,
    /// The benchmark data folder (holding boileau2015_common_carotid/ etc.).
    #[arg(long, value_name = "DIR", default_value = "../shared/benchmarks")]
    pub data: PathBuf,
    /// Print the errors as JSON (a list of {case, site, measure, sphygmo, fv}, errors in percent).
    #[arg(long)]
    pub json: bool,
    /// Write overlay plots (sphygmo, FV, 3-D) per case and site, and errors.json, here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// How the 1-D cycles are aligned with the 3-D reference's: one shift fitted on the FV cycle and applied to both
    /// 1-D solutions (`fv`), or none.
    #[arg(long, value_enum, default_value_t = Align::Fv)]
    pub align: Align,
    /// The vessels' walls: the paper's 1-D configuration (radius and thickness at the diastolic reference pressure,
    /// the tube law the FV results obey), or openBF's YAML as published (its zero-pressure R0, h0).
    #[arg(long, value_enum, default_value_t = Walls::Paper)]
    pub walls: Walls,
    #[command(flatten)]
    pub run: RunControl,
}

#[derive(Clone, Copy, PartialEq, Debug, ValueEnum)]
pub enum Walls {
    Paper,
    Openbf,
}

#[derive(Clone, Copy, PartialEq, Debug, ValueEnum)]
pub enum Align {
    Fv,
    None,
}

#[derive(Args)]
pub struct RunArgs {
    /// The openBF configuration (YAML).
    pub file: PathBuf,
    /// Its inlet file, if not the one it names beside it.
    #[arg(long, value_name = "FILE")]
    pub inlet: Option<PathBuf>,
    #[command(flatten)]
    pub run: RunControl,
}

#[derive(Args, Clone)]
pub struct RunControl {
    /// Grid spacing (cm) for segments without openBF's `M`; the import's default is 0.1 cm (openBF's 1 mm).
    #[arg(long, value_name = "CM")]
    pub dx_cm: Option<f64>,
    /// Fraction of the Courant limit; openBF's Ccfl if omitted.
    #[arg(long)]
    pub cfl: Option<f64>,
    /// Periodic state: RMS cycle-to-cycle change of the root pressure, as a fraction of its pulse pressure.
    #[arg(long, default_value_t = 1e-4)]
    pub tolerance: f64,
    /// Most cycles to run.
    #[arg(long, default_value_t = 60)]
    pub max_cycles: usize,
    /// Threads the run's steps use, 1 or 2 (the tree split in two halves of about equal nodes).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
}

/// The CFL factors a run accepts: at most the Courant limit, and not so small that a cycle takes millions of steps.
pub const CFL_RANGE: (f64, f64) = (0.01, 1.0);

impl RunControl {
    /// Every option in its range, checked before any work; `cfl` is the one in force (given, or openBF's).
    pub(crate) fn check(&self, cfl: f64) -> Result<()> {
        if !(cfl >= CFL_RANGE.0 && cfl <= CFL_RANGE.1) {
            bail!(
                "the CFL factor must lie in [{}, {}], got {cfl} (--cfl, or the YAML's Ccfl)",
                CFL_RANGE.0,
                CFL_RANGE.1
            );
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            bail!("--tolerance must lie in (0, 1) (a fraction of pulse pressure), got {}", self.tolerance);
        }
        if !(1..=10_000).contains(&self.max_cycles) {
            bail!("--max-cycles must lie in 1..=10000, got {}", self.max_cycles);
        }
        if let Some(dx) = self.dx_cm.filter(|dx| !(*dx >= 0.001 && *dx <= 100.0)) {
            bail!("--dx-cm must lie in [0.001, 100] cm, got {dx}");
        }
        Ok(())
    }
}

struct CaseSpec {
    key: &'static str,
    folder: &'static str,
    yaml: &'static str,
    /// (site name, vessel label, fraction along it, 3-D file, FV file)
    sites: &'static [(&'static str, &'static str, f64, &'static str, &'static str)],
    /// The paper's wall of each vessel (Young's modulus as in the YAML).
    paper_walls: &'static [PaperWall],
}

const CASES: &[CaseSpec] = &[
    CaseSpec {
        key: "cca",
        folder: "boileau2015_common_carotid",
        yaml: "openbf_cca.yaml",
        sites: &[("midpoint", "common_carotid_artery", 0.5, "B3D_commoncarotid.txt", "FV_carotid.dat")],
        paper_walls: &[PaperWall {
            label: "common_carotid_artery",
            radius_mm: 3.0,
            thickness_mm: 0.3,
            reference_kpa: 10.933,
        }],
    },
    CaseSpec {
        key: "uta",
        folder: "boileau2015_upper_thoracic_aorta",
        yaml: "openbf_uta.yaml",
        sites: &[("midpoint", "upper_thoracic_aorta", 0.5, "B3D_aortic.txt", "FV_aortic.dat")],
        paper_walls: &[PaperWall {
            label: "upper_thoracic_aorta",
            radius_mm: 12.0,
            thickness_mm: 1.2,
            reference_kpa: 9.4667,
        }],
    },
    CaseSpec {
        key: "ibif",
        folder: "boileau2015_aortic_bifurcation",
        yaml: "openbf_ibif.yaml",
        sites: &[
            ("aorta midpoint", "parent", 0.5, "B3D_AortaMid.txt", "FV_aorta-bif.dat"),
            ("junction", "parent", 1.0, "B3D_Junction.txt", "FV_aorta_bif-bif.dat"),
            ("iliac midpoint", "d1", 0.5, "B3D_IliacMid.txt", "FV_iliac-bif.dat"),
        ],
        paper_walls: &[
            PaperWall { label: "parent", radius_mm: 8.6, thickness_mm: 1.032, reference_kpa: 9.4667 },
            PaperWall { label: "d1", radius_mm: 6.0, thickness_mm: 0.72, reference_kpa: 9.4667 },
            PaperWall { label: "d2", radius_mm: 6.0, thickness_mm: 0.72, reference_kpa: 9.4667 },
        ],
    },
];

/// Read a reference file (t s, P kPa, Q ml/s, ...) and take its last complete cycle of `n` samples.
fn read_reference(path: &Path, n: usize) -> Result<Cycle> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut p = Vec::new();
    let mut q = Vec::new();
    let mut dr = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let cols: Vec<f64> = line
            .split_whitespace()
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{}, line {}: not numbers", path.display(), k + 1))?;
        if cols.is_empty() {
            continue;
        }
        if cols.len() < 3 {
            bail!("{}, line {}: expected t, P, Q columns", path.display(), k + 1);
        }
        p.push(cols[1] * KPA_TO_MMHG);
        q.push(cols[2]);
        if let Some(&x) = cols.get(3) {
            dr.push(x);
        }
    }
    let cycles = p.len() / n;
    if cycles == 0 {
        bail!("{} has {} rows, less than one cycle of {n}", path.display(), p.len());
    }
    let start = (cycles - 1) * n;
    let dr = if dr.len() == p.len() { dr[start..start + n].to_vec() } else { Vec::new() };
    Ok(Cycle { p: p[start..start + n].to_vec(), q: q[start..start + n].to_vec(), dr })
}

/// A run of an imported network: openBF's CFL, the description's physics, 1 ms samples, and a start at the mean
/// pressure the terminals impose on the mean inflow (so that the windkessels need few cycles to charge). The mean
/// inflow is the time average over one period ([`period_mean`]), not the plain average of the samples, which an
/// unevenly sampled inlet biases (ADAN56's: 225.9 ml/s against 112.9 ml/s).
pub(crate) fn simulation_for<'n>(net: &'n Network, cfl: f64, control: &RunControl) -> SimulationBuilder<'n> {
    let d = net.description();
    let mut builder = Simulation::builder(net)
        .cfl(cfl)
        .min_beats(control.max_cycles.min(3))
        .beats(control.max_cycles)
        .tolerance(control.tolerance)
        .threads(control.threads)
        .sample_interval_s(1e-3)
        .sites(false);
    if let Some(inlet) = &d.inlet {
        let q_mean = period_mean(&inlet.time_s, &inlet.flow_ml_s, inlet.period_s);
        let conductance: f64 = net.terminals().iter().map(|t| 1.0 / (t.z0_cgs + t.resistance_cgs)).sum();
        if q_mean.is_finite() && conductance.is_finite() && conductance > 0.0 {
            builder = builder
                .initial_pressure_mmhg(d.reference.venous_pressure_mmhg + q_mean / conductance / DYN_CM2_PER_MMHG);
        }
    }
    builder
}

/// The time average over one period of the periodic, linearly interpolated waveform through samples `values` at
/// `times` (in [0, period), increasing), as the solver drives it: the trapezoidal rule over the samples, the period
/// closed by the segment from the last sample to the first one at its time + period.
fn period_mean(times: &[f64], values: &[f64], period: f64) -> f64 {
    let n = times.len().min(values.len());
    if n == 0 || period.is_nan() || period <= 0.0 {
        return f64::NAN;
    }
    let mut integral = 0.5 * (values[n - 1] + values[0]) * (times[0] + period - times[n - 1]);
    for k in 1..n {
        integral += 0.5 * (values[k - 1] + values[k]) * (times[k] - times[k - 1]);
    }
    integral / period
}

fn with_grid(mut net: Network, dx_cm: Option<f64>) -> Result<Network> {
    if let Some(dx) = dx_cm {
        if !(dx > 0.0 && dx <= 5.0) {
            bail!("--dx-cm must lie in (0, 5], got {dx}");
        }
        let mut d = net.description().clone();
        d.grid.target_dx_cm = dx;
        net = Network::new(d)?;
    }
    Ok(net)
}

pub(crate) fn run_network(builder: SimulationBuilder<'_>, probes: &[Probe]) -> Result<(RunResult, f64)> {
    let builder = probes.iter().cloned().fold(builder, |b, p| b.probe(p));
    let outcome =
        builder.build().map_err(|e| anyhow::anyhow!(flag_error(&e)))?.run().context("the simulation stopped")?;
    Ok((outcome.run, outcome.summary.wall_seconds))
}

pub fn run(cmd: BenchmarkCommand) -> Result<ExitCode> {
    match cmd {
        BenchmarkCommand::Boileau(args) => boileau(args),
        BenchmarkCommand::Run(args) => run_file(args),
    }
}

fn run_file(args: RunArgs) -> Result<ExitCode> {
    let (imported, net) = load_openbf(&args.file, args.inlet.as_deref())?;
    args.run.check(args.run.cfl.unwrap_or(imported.solver.cfl))?;
    let net = with_grid(net, args.run.dx_cm)?;
    let builder = simulation_for(&net, args.run.cfl.unwrap_or(imported.solver.cfl), &args.run);
    let probes: Vec<Probe> = (0..net.segments().len())
        .map(|s| Probe {
            name: net.segments()[s].name.clone(),
            segment: s,
            position: 0.5 * (net.geometry()[s].nodes() - 1) as f64,
        })
        .collect();
    let (result, wall) = run_network(builder, &probes)?;
    let root = &result.recording.traces[0];
    let (lo, hi) =
        root.pressure_mmhg.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
    println!(
        "{}: {} segments, {} nodes; {} cycles ({}), last change {:.4} % of pulse pressure; {} steps",
        net.description().name,
        net.segments().len(),
        result.nodes,
        result.beats,
        if result.converged { "periodic" } else { "NOT periodic" },
        100.0 * result.last_change,
        result.steps
    );
    println!(
        "wall time {wall:.2} s, {:.3} s per cardiac cycle; root mid-point pressure {lo:.1}–{hi:.1} mmHg; volume drift {:.2e} ml",
        wall / result.beats as f64,
        result.volume_drift_ml
    );
    Ok(if result.converged { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

struct Row {
    case: &'static str,
    site: &'static str,
    measure: &'static str,
    sphygmo: f64,
    fv: f64,
}

fn boileau(args: BoileauArgs) -> Result<ExitCode> {
    if !args.data.is_dir() {
        bail!(
            "the benchmark data folder {} does not exist (it is ../shared/benchmarks from the repository root); give it \
             with --data DIR",
            args.data.display()
        );
    }
    let mut out = args.out.as_deref().map(OutputSet::prepare).transpose()?;
    let mut inputs = Vec::new();
    let mut not_periodic = 0;
    let mut rows = Vec::new();
    let mut notes = String::new();
    for spec in CASES.iter().filter(|c| args.case == Case::All || c.key == format!("{:?}", args.case).to_lowercase()) {
        let folder = args.data.join(spec.folder);
        let (imported, net) = load_openbf(&folder.join(spec.yaml), None)?;
        args.run.check(args.run.cfl.unwrap_or(imported.solver.cfl))?;
        if out.is_some() {
            inputs.push(InputRecord::file("openBF configuration", &folder.join(spec.yaml))?);
        }
        let net = match args.walls {
            Walls::Paper => {
                let (net, note) = with_paper_walls(net, spec.paper_walls)?;
                let _ = write!(notes, "{}: the paper's walls\n{note}", spec.key);
                net
            }
            Walls::Openbf => {
                let _ = writeln!(notes, "{}: openBF's walls ({} as published)", spec.key, spec.yaml);
                net
            }
        };
        let net = with_grid(net, args.run.dx_cm)?;
        let builder = simulation_for(&net, args.run.cfl.unwrap_or(imported.solver.cfl), &args.run);
        let probes: Vec<Probe> = spec
            .sites
            .iter()
            .map(|(name, label, fraction, _, _)| {
                let s = imported.labels.iter().position(|l| l == label).expect("the benchmark's vessel");
                Probe {
                    name: name.to_string(),
                    segment: s,
                    position: fraction * (net.geometry()[s].nodes() - 1) as f64,
                }
            })
            .collect();
        let (result, wall) = run_network(builder, &probes)?;
        not_periodic += usize::from(!result.converged);
        let n = result.recording.time_s.len();
        let _ = writeln!(
            notes,
            "{}: {} nodes (dx {:.3} cm), {} cycles ({}), last change {:.4} %, {wall:.2} s",
            spec.key,
            result.nodes,
            net.geometry()[0].dx_cm,
            result.beats,
            if result.converged { "periodic" } else { "NOT periodic" },
            100.0 * result.last_change
        );
        for (k, (site, _, _, b3d, fv)) in spec.sites.iter().enumerate() {
            let tr = &result.recording.traces[k];
            let ours = Cycle { p: tr.pressure_mmhg.clone(), q: tr.flow_ml_s.clone(), dr: Vec::new() };
            let reference = read_reference(&folder.join("ref").join(b3d), n)?;
            let fv_cycle = read_reference(&folder.join("ref").join(fv), n)?;
            let shift = if args.align == Align::Fv { best_shift(&fv_cycle.p, &reference.p) } else { 0 };
            let (ours, fv_cycle) = (shifted(&ours, shift), shifted(&fv_cycle, shift));
            let range = |c: &Cycle| {
                let (lo, hi) = c.p.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
                format!("{lo:.2}–{hi:.2}")
            };
            // The wall's radial compliance: the 3-D solution's dr/dP against the imported Laplace law's 1/(β√π).
            let probe = &probes[k];
            let g = &net.geometry()[probe.segment];
            let j = (probe.position.round() as usize).min(g.nodes() - 1);
            let rho = net.description().blood.density_g_cm3;
            let beta = 2.0 * rho * g.c0_cm_s[j].powi(2) / g.area0_cm2[j].sqrt();
            let model_slope = 1e4 * 10.0 / (beta * std::f64::consts::PI.sqrt());
            let slope = |c: &Cycle| radial_compliance_mm_per_kpa(c).map_or("-".into(), |s| format!("{s:.5}"));
            let _ = writeln!(
                notes,
                "  {site}: wall radial compliance dr/dP (mm/kPa): 3-D {}, FV {}, sphygmo's Laplace law {model_slope:.5}",
                slope(&reference),
                slope(&fv_cycle)
            );
            let _ = writeln!(
                notes,
                "  {site}: 1-D cycles shifted by {shift} ms to the 3-D reference's; pressure sphygmo {}, FV {}, 3-D {} \
                 mmHg",
                range(&ours),
                range(&fv_cycle),
                range(&reference)
            );
            let e_ours = relative_errors(&ours, &reference);
            let e_fv = relative_errors(&fv_cycle, &reference);
            for (m, measure) in MEASURES.iter().enumerate() {
                rows.push(Row { case: spec.key, site, measure, sphygmo: e_ours[m], fv: e_fv[m] });
            }
            if let Some(set) = out.as_mut() {
                let dir = set.staging_dir().to_path_buf();
                let t = result.recording.time_s.clone();
                let series = |f: &dyn Fn(&Cycle) -> Vec<f64>| {
                    // sphygmo drawn last, on top: where it and FV agree to the line width, FV is under it.
                    vec![
                        Series::line("3-D reference", t.clone(), f(&reference)),
                        Series::line("FV (Boileau 2015)", t.clone(), f(&fv_cycle)),
                        Series::line("sphygmo", t.clone(), f(&ours)),
                    ]
                };
                let files = line_plot(
                    &dir.join(format!("{}_{}", spec.key, crate::output::column_prefix(site))),
                    &format!("Boileau 2015 {}: {site}", spec.key),
                    "time in the cycle (s)",
                    &[
                        Panel::new("pressure (mmHg)", series(&|c| c.p.clone())),
                        Panel::new("flow (ml/s)", series(&|c| c.q.clone())),
                    ],
                )?;
                set.staged_plot(&files);
            }
        }
    }
    let json: Vec<serde_json::Value> = rows
        .iter()
        .map(|r| {
            serde_json::json!({"case": r.case, "site": r.site, "measure": r.measure, "sphygmo": r.sphygmo, "fv": r.fv})
        })
        .collect();
    let json_text = serde_json::to_string_pretty(&json)? + "\n";
    let mut failing = 0;
    if args.json {
        print!("{json_text}");
    } else {
        print!("{notes}");
        println!("{:<5} {:<15} {:<7} {:>10} {:>10}  within", "case", "site", "measure", "sphygmo %", "FV %");
        for r in &rows {
            let ok = r.sphygmo <= r.fv + 1.0;
            failing += usize::from(!ok);
            println!(
                "{:<5} {:<15} {:<7} {:>10.3} {:>10.3}  {}",
                r.case,
                r.site,
                r.measure,
                r.sphygmo,
                r.fv,
                if ok { "yes" } else { "NO" }
            );
        }
        println!("{} of {} measures no worse than FV + 1 percentage point", rows.len() - failing, rows.len());
    }
    if let Some(mut set) = out {
        set.write("errors.json", json_text.as_bytes())?;
        set.commit("benchmark boileau", &command_line(), &inputs)?;
    }
    if not_periodic > 0 {
        eprintln!(
            "error: {not_periodic} case(s) did not reach their periodic state: their errors are not the benchmark's \
             (raise --max-cycles or loosen --tolerance)"
        );
        return Ok(ExitCode::from(crate::simulate_cmd::EXIT_NOT_CONVERGED));
    }
    Ok(ExitCode::SUCCESS)
}
