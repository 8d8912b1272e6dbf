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
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use sphygmo::network::Network;
use sphygmo::solver::{Model, Parameters, Probe, RunResult, Simulation, SolverOptions};
use sphygmo::units::DYN_CM2_PER_MMHG;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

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

/// The circular shift s (samples, |s| ≤ 200) for which x[(i − s) mod n] best matches r[i] in RMS.
fn best_shift(x: &[f64], r: &[f64]) -> isize {
    let n = x.len().min(r.len());
    let rms = |s: isize| -> f64 {
        (0..n).map(|i| (x[(i as isize - s).rem_euclid(n as isize) as usize] - r[i]).powi(2)).sum::<f64>()
    };
    (-200..=200).min_by(|&a, &b| rms(a).total_cmp(&rms(b))).unwrap_or(0)
}

fn shifted(c: &Cycle, s: isize) -> Cycle {
    let n = c.p.len() as isize;
    let pick = |v: &[f64]| (0..n).map(|i| v[(i - s).rem_euclid(n) as usize]).collect();
    Cycle { p: pick(&c.p), q: pick(&c.q), dr: if c.dr.is_empty() { Vec::new() } else { pick(&c.dr) } }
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
}

/// The CFL factors a run accepts: at most the Courant limit, and not so small that a cycle takes millions of steps.
pub const CFL_RANGE: (f64, f64) = (0.01, 1.0);

impl RunControl {
    /// Every option in its range, checked before any work; `cfl` is the one in force (given, or openBF's).
    fn check(&self, cfl: f64) -> Result<()> {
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

/// A vessel wall of the paper's 1-D configuration: lumen radius r_d and wall thickness h at the diastolic reference
/// pressure P_d, with the Laplace law P = P_d + β(√A − √A_d), β = (4/3)√π E h / A_d.
///
/// These are the values the paper's 1-D results obey: the FV files' radius change is zero at P = P_d (their first
/// row) and its slope dr/dP equals 3r_d²/(4Eh) to five digits (0.10750 and 0.05357 mm/kPa in B4, 0.032143 in B2,
/// 0.22500 in B3), and the zero-pressure radius r_d − P_d·3r_d²/(4Eh) is openBF's R0 to 0.01 mm. openBF's h0 is not
/// the matching zero-pressure thickness h(r0/r_d)², so its β is stiffer by 1.0 % (B3), 2.6 % (B2) and 12 % (B4).
struct PaperWall {
    label: &'static str,
    radius_mm: f64,
    thickness_mm: f64,
    reference_kpa: f64,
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

/// One cycle of pressure (mmHg) and flow (ml/s) at 1 ms, and the radius change (mm) where the file has it.
#[derive(Clone)]
struct Cycle {
    p: Vec<f64>,
    q: Vec<f64>,
    dr: Vec<f64>,
}

/// The least-squares slope of the radius change against pressure (mm/kPa): the wall's radial compliance. For the
/// Laplace law r = r0 + (P − P0)/(β√π), a constant.
fn radial_compliance_mm_per_kpa(c: &Cycle) -> Option<f64> {
    if c.dr.len() != c.p.len() || c.p.is_empty() {
        return None;
    }
    let n = c.p.len() as f64;
    let p: Vec<f64> = c.p.iter().map(|x| x / KPA_TO_MMHG).collect();
    let (mp, md) = (p.iter().sum::<f64>() / n, c.dr.iter().sum::<f64>() / n);
    let sxy: f64 = p.iter().zip(&c.dr).map(|(x, y)| (x - mp) * (y - md)).sum();
    let sxx: f64 = p.iter().map(|x| (x - mp).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

const KPA_TO_MMHG: f64 = 1e4 / DYN_CM2_PER_MMHG;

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

const MEASURES: [&str; 8] = ["P RMS", "P MAX", "P SYS", "P DIAS", "Q RMS", "Q MAX", "Q SYS", "Q DIAS"];

/// The eight relative errors (percent) of `x` against the reference `r`, in [`MEASURES`] order.
fn errors(x: &Cycle, r: &Cycle) -> [f64; 8] {
    let n = r.p.len().min(x.p.len()) as f64;
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let pairs = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(a, b)| (*a, *b)).collect::<Vec<_>>();
    let pp = pairs(&x.p, &r.p);
    let qq = pairs(&x.q, &r.q);
    let qmax = max(&r.q);
    let p_rms = (pp.iter().map(|(a, b)| ((a - b) / b).powi(2)).sum::<f64>() / n).sqrt();
    let p_max = pp.iter().map(|(a, b)| ((a - b) / b).abs()).fold(0.0, f64::max);
    let p_sys = ((max(&x.p) - max(&r.p)) / max(&r.p)).abs();
    let p_dias = ((min(&x.p) - min(&r.p)) / min(&r.p)).abs();
    let q_rms = (qq.iter().map(|(a, b)| ((a - b) / qmax).powi(2)).sum::<f64>() / n).sqrt();
    let q_max = qq.iter().map(|(a, b)| ((a - b) / qmax).abs()).fold(0.0, f64::max);
    let q_sys = ((max(&x.q) - qmax) / qmax).abs();
    let q_dias = ((min(&x.q) - min(&r.q)) / qmax).abs();
    [p_rms, p_max, p_sys, p_dias, q_rms, q_max, q_sys, q_dias].map(|e| 100.0 * e)
}

/// Solver options for an imported network: openBF's CFL, the description's physics, 1 ms samples, and a start at
/// the mean pressure the terminals impose on the mean inflow (so that the windkessels need few cycles to charge).
fn options_for(net: &Network, cfl: f64, control: &RunControl) -> SolverOptions {
    let d = net.description();
    let mut options = SolverOptions {
        cfl,
        min_beats: 3,
        max_beats: control.max_cycles,
        steady_tolerance: control.tolerance,
        sample_interval_s: 1e-3,
        ..Default::default()
    };
    options.apply_description(d);
    if let Some(inlet) = &d.inlet {
        let q_mean = inlet.flow_ml_s.iter().sum::<f64>() / inlet.flow_ml_s.len() as f64;
        let conductance: f64 = net.terminals().iter().map(|t| 1.0 / (t.z0_cgs + t.resistance_cgs)).sum();
        if conductance.is_finite() && conductance > 0.0 {
            options.initial_pressure_mmhg = d.reference.venous_pressure_mmhg + q_mean / conductance / DYN_CM2_PER_MMHG;
        }
    }
    options
}

/// Replace the imported walls by the paper's: the same Laplace law written about P = 0 (sphygmo's reference
/// pressure for imported networks, openBF's Pext), with the zero-pressure radius r0 = r_d − P_d/(β√π) and the
/// thickness h·(r0/r_d)², which keep β = (4/3)√π E h / A_d. Returns the network and a line per vessel saying how much
/// stiffer openBF's YAML wall was.
fn with_paper_walls(net: Network, walls: &[PaperWall]) -> Result<(Network, String)> {
    let mut d = net.description().clone();
    let mut note = String::new();
    for wall in walls {
        let Some(seg) = d.segments.iter_mut().find(|s| s.name == wall.label) else {
            bail!("the benchmark's vessel {} is not in the configuration", wall.label);
        };
        let (Some(e), Some(h_yaml)) = (seg.young_modulus_dyn_cm2, seg.wall_thickness_cm) else {
            bail!("vessel {}: the configuration gives no Young's modulus and wall thickness", wall.label);
        };
        let (r_d, h, p_d) = (0.1 * wall.radius_mm, 0.1 * wall.thickness_mm, 1e4 * wall.reference_kpa);
        let compliance = 3.0 * r_d * r_d / (4.0 * e * h); // dr/dP = 1/(β√π), cm per dyn/cm²
        let r0 = r_d - p_d * compliance;
        let r_yaml = (seg.proximal_area_cm2 / std::f64::consts::PI).sqrt();
        if seg.proximal_area_cm2 != seg.distal_area_cm2 {
            bail!("vessel {}: the configuration tapers it, but the paper's vessel is uniform", wall.label);
        }
        if (r0 / r_yaml - 1.0).abs() > 0.01 {
            bail!(
                "vessel {}: the configuration's radius {:.4} mm is not the paper's zero-pressure radius {:.4} mm",
                wall.label,
                10.0 * r_yaml,
                10.0 * r0
            );
        }
        let compliance_yaml = 3.0 * r_yaml * r_yaml / (4.0 * e * h_yaml);
        let _ = writeln!(
            note,
            "  {}: paper wall r {:.2} mm, h {:.3} mm at {:.2} kPa (zero-pressure r0 {:.4} mm, h0 {:.4} mm); openBF's \
             R0 {:.4} mm, h0 {:.4} mm: β {:+.1} %",
            wall.label,
            wall.radius_mm,
            wall.thickness_mm,
            wall.reference_kpa,
            10.0 * r0,
            10.0 * h * (r0 / r_d).powi(2),
            10.0 * r_yaml,
            10.0 * h_yaml,
            100.0 * (compliance / compliance_yaml - 1.0)
        );
        let area = std::f64::consts::PI * r0 * r0;
        seg.proximal_area_cm2 = area;
        seg.distal_area_cm2 = area;
        seg.wall_thickness_cm = Some(h * (r0 / r_d).powi(2));
    }
    Ok((Network::new(d)?, note))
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

fn run_network(net: &Network, options: SolverOptions, probes: &[Probe]) -> Result<(RunResult, f64)> {
    let params = Parameters::nominal(net.description());
    let mut sim = Simulation::new(Model::new(net, &params, options));
    let started = Instant::now();
    let result = sim.run(probes, &mut ()).context("the simulation stopped")?;
    Ok((result, started.elapsed().as_secs_f64()))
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
    let options = options_for(&net, args.run.cfl.unwrap_or(imported.solver.cfl), &args.run);
    let probes: Vec<Probe> = (0..net.segments().len())
        .map(|s| Probe {
            name: net.segments()[s].name.clone(),
            segment: s,
            position: 0.5 * (net.geometry()[s].nodes() - 1) as f64,
        })
        .collect();
    let (result, wall) = run_network(&net, options, &probes)?;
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
        let options = options_for(&net, args.run.cfl.unwrap_or(imported.solver.cfl), &args.run);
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
        let (result, wall) = run_network(&net, options, &probes)?;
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
            let e_ours = errors(&ours, &reference);
            let e_fv = errors(&fv_cycle, &reference);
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

#[cfg(test)]
mod tests {
    use super::*;
    use sphygmo::import::openbf;

    /// Benchmark 4's parent vessel as openBF's YAML gives it, alone, with a resistance outlet.
    fn parent_vessel(r0_m: f64) -> Network {
        let yaml = format!(
            "project_name: t\ninlet_file: t.dat\nblood:\n  rho: 1060.0\n  mu: 4.0e-3\nsolver:\n  Ccfl: 0.9\n  \
             cycles: 10\n  convergence_tolerance: 1.0\nnetwork:\n  - label: parent\n    sn: 1\n    tn: 2\n    \
             L: 8.6e-2\n    E: 500.0e3\n    R0: {r0_m}\n    h0: 0.9e-3\n    Rt: 0.0\n"
        );
        let samples = openbf::parse_inlet("0.0 1e-6\n0.5 2e-6\n1.0 1e-6\n").unwrap();
        Network::new(openbf::import(&yaml, &samples).unwrap().description).unwrap()
    }

    /// β of segment 0's Laplace law as the solver holds it (through c0 and A0), and the pressure it gives at area a.
    fn law(net: &Network) -> (f64, impl Fn(f64) -> f64) {
        let g = &net.geometry()[0];
        let rho = net.description().blood.density_g_cm3;
        let (beta, a0) = (2.0 * rho * g.c0_cm_s[0].powi(2) / g.area0_cm2[0].sqrt(), g.area0_cm2[0]);
        (beta, move |a: f64| beta * (a.sqrt() - a0.sqrt()))
    }

    #[test]
    fn the_paper_wall_passes_through_its_diastolic_point_with_its_compliance() {
        let wall = PaperWall { label: "parent", radius_mm: 8.6, thickness_mm: 1.032, reference_kpa: 9.4667 };
        let (net, note) = with_paper_walls(parent_vessel(0.7581e-2), std::slice::from_ref(&wall)).unwrap();
        let (beta, pressure) = law(&net);
        // P(A_d) = P_d, and dr/dP = 1/(β√π) = 3 r_d²/(4 E h) = 0.10750 mm/kPa (the FV file's slope).
        let r_d = 0.86;
        let p_d = pressure(std::f64::consts::PI * r_d * r_d);
        assert!((p_d / 9.4667e4 - 1.0).abs() < 1e-9, "P(r_d) = {p_d} dyn/cm²");
        let mm_per_kpa = 1e4 * 10.0 / (beta * std::f64::consts::PI.sqrt());
        assert!((mm_per_kpa - 0.107500).abs() < 1e-6, "{mm_per_kpa}");
        // openBF's h0 = 0.9 mm made β 12.2 % stiffer than this.
        assert!(note.contains("β +12.2 %"), "{note}");
    }

    #[test]
    fn a_paper_wall_for_another_vessel_is_refused() {
        let wall = PaperWall { label: "parent", radius_mm: 8.6, thickness_mm: 1.032, reference_kpa: 9.4667 };
        let e = with_paper_walls(parent_vessel(0.6e-2), &[wall]).expect_err("a 6 mm vessel is not the paper's");
        assert!(e.to_string().contains("not the paper's zero-pressure radius 7.5823 mm"), "{e}");
        let other = PaperWall { label: "d1", radius_mm: 6.0, thickness_mm: 0.72, reference_kpa: 9.4667 };
        let e = with_paper_walls(parent_vessel(0.7581e-2), &[other]).expect_err("no vessel d1");
        assert!(e.to_string().contains("d1 is not in the configuration"), "{e}");
    }
}
