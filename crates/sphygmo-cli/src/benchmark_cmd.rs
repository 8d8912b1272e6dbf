//! `sphygmo benchmark`: the field's benchmark networks.
//!
//! `benchmark boileau` runs Boileau et al. 2015's Benchmarks 2 (common carotid, "cca"), 3 (upper thoracic aorta,
//! "uta") and 4 (aortic bifurcation, "ibif") from their openBF configurations (geometry, outlets, inflow, blood,
//! velocity profile) with the walls of the paper's 1-D configuration (`PaperWall`, from the library's embedded
//! `data/boileau2015.toml`; `--walls openbf` keeps the YAML's, which are stiffer by 1–13 %), takes the last (periodic)
//! cycle and compares pressure and flow with the 3-D fluid–structure reference (`ref/B3D_*`) at the paper's sites,
//! with the same measures for the 1-D finite-volume scheme's results (`ref/FV_*`): the paper's Eqs. (10)–(13)
//! (`sphygmo::verify::boileau`).
//!
//! Alignment (`--align paper`, the default): the paper's. The 3-D cycle's t = 0 lies `phase_ms` into the inflow's
//! cycle (56 ms for B2, 2 ms for B3, 1 ms for B4), and the paper compares the FV file's last full cycle-long window
//! starting at that phase (rows 8856–9955, 18147–19101, 28601–29700). sphygmo's recorded beat starts at a whole number
//! of periods, sampled every 1 ms, so it is read from the same phase, circularly. `--align fv` fits one circular
//! shift between the FV file's last complete cycle and the 3-D one (the earlier default), `--align none` compares
//! t mod T as is.
//!
//! Self-check: whatever `--align`, the FV window of the paper's alignment is compared with the 3-D file by the same
//! code, and its signed errors must reproduce the published FVM columns of Tables IV, VI and VIII (as quoted in the
//! data file, with their sources) to ±0.01 points. Strict rule per row: sphygmo's error ≤ max(1.25 × FV, FV + 0.25
//! points), magnitudes, FV as computed here. A failing row or self-check entry exits with code 4, naming them.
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
    best_shift, paper_window_start, passes_strict, radial_compliance_mm_per_kpa, relative_errors, reproduces, shifted,
    signed_errors, strict_limit, with_paper_walls, Cycle, PaperData, KPA_TO_MMHG, MEASURES, SELF_CHECK_TOLERANCE,
    STRICT_FACTOR, STRICT_MARGIN_POINTS,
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
    /// Print the errors as JSON (a list of {case, site, measure, sphygmo, fv, limit, pass, paper_min, paper_max,
    /// fv_signed, fv_published, self_check}, errors in percent).
    #[arg(long)]
    pub json: bool,
    /// Write overlay plots (sphygmo, FV, 3-D) per case and site, and errors.json, here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// How the 1-D cycles are aligned with the 3-D reference's: the paper's (the 3-D cycle starts a published phase
    /// into the inflow's cycle), one shift fitted on the FV cycle and applied to both 1-D solutions (`fv`), or none.
    #[arg(long, value_enum, default_value_t = Align::Paper)]
    pub align: Align,
    /// The vessels' walls: the paper's 1-D configuration (radius and thickness at the diastolic reference pressure,
    /// the tube law the FV results obey), or openBF's YAML as published (its zero-pressure R0, h0).
    #[arg(long, value_enum, default_value_t = Walls::Paper)]
    pub walls: Walls,
    /// How openBF's inlet file (99 evenly spaced samples a cycle, 11.1 ms apart) is read between its samples: its
    /// trigonometric interpolant (the default: the samples are band-limited, no harmonic above the 40th of the 49
    /// they resolve, so this is the Fourier series they were sampled from, the paper's inflow formula's kind),
    /// the periodic cubic spline, or linearly (as openBF reads it, clipping the peaks between samples).
    #[arg(long, value_enum, default_value_t = InflowReading::Fourier)]
    pub inflow: InflowReading,
    #[command(flatten)]
    pub run: RunControl,
}

#[derive(Clone, Copy, PartialEq, Debug, ValueEnum)]
pub enum InflowReading {
    Linear,
    Spline,
    Fourier,
}

impl InflowReading {
    fn interpolation(self) -> sphygmo::solver::Interpolation {
        match self {
            InflowReading::Linear => sphygmo::solver::Interpolation::Linear,
            InflowReading::Spline => sphygmo::solver::Interpolation::Spline,
            InflowReading::Fourier => sphygmo::solver::Interpolation::Fourier,
        }
    }
}

/// The network with its prescribed inflow read by `reading`.
fn with_inflow(net: Network, reading: InflowReading) -> Result<Network> {
    let mut d = net.description().clone();
    match d.inlet.as_mut() {
        Some(i) if i.interpolation != reading.interpolation() => i.interpolation = reading.interpolation(),
        _ => return Ok(net),
    }
    Ok(Network::new(d)?)
}

#[derive(Clone, Copy, PartialEq, Debug, ValueEnum)]
pub enum Walls {
    Paper,
    Openbf,
}

#[derive(Clone, Copy, PartialEq, Debug, ValueEnum)]
pub enum Align {
    Paper,
    Fv,
    None,
}

/// The exit code of a `benchmark boileau` run with a row failing the strict rule or a failing self-check.
pub const EXIT_BENCHMARK_FAILED: u8 = 4;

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
    /// (site name, vessel label, fraction along it, 3-D file, FV file); the paper's walls, alignment and published
    /// errors are the data file's (`PaperData`), by key and site name.
    sites: &'static [(&'static str, &'static str, f64, &'static str, &'static str)],
}

const CASES: &[CaseSpec] = &[
    CaseSpec {
        key: "cca",
        folder: "boileau2015_common_carotid",
        yaml: "openbf_cca.yaml",
        sites: &[("midpoint", "common_carotid_artery", 0.5, "B3D_commoncarotid.txt", "FV_carotid.dat")],
    },
    CaseSpec {
        key: "uta",
        folder: "boileau2015_upper_thoracic_aorta",
        yaml: "openbf_uta.yaml",
        sites: &[("midpoint", "upper_thoracic_aorta", 0.5, "B3D_aortic.txt", "FV_aortic.dat")],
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
    },
];

/// Read a reference file (t s, P kPa, Q ml/s, ...) whole, at its 1 ms rows.
fn read_series(path: &Path) -> Result<Cycle> {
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
    Ok(Cycle { p, q, dr })
}

/// The last complete cycle of `n` samples of a series that starts at a cycle boundary.
fn last_cycle(series: &Cycle, n: usize, path: &Path) -> Result<Cycle> {
    let cycles = series.p.len().checked_div(n).unwrap_or(0);
    if cycles == 0 {
        bail!("{} has {} rows, less than one cycle of {n}", path.display(), series.p.len());
    }
    Ok(series.window((cycles - 1) * n, n).expect("a whole cycle inside the series"))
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
    /// Magnitudes (percent) under `--align`.
    sphygmo: f64,
    fv: f64,
    limit: f64,
    pass: bool,
    /// The six schemes' published range of magnitudes, where the data file has it.
    paper: Option<(f64, f64)>,
    /// FV's signed error with the paper's alignment, and the published FVM value (signed, as printed).
    fv_signed: f64,
    fv_published: Option<f64>,
}

impl Row {
    fn self_check(&self) -> Option<bool> {
        self.fv_published.map(|p| reproduces(self.fv_signed, p))
    }

    fn label(&self) -> String {
        format!("{} {} {}", self.case, self.site, self.measure)
    }
}

fn boileau(args: BoileauArgs) -> Result<ExitCode> {
    if !args.data.is_dir() {
        bail!(
            "the benchmark data folder {} does not exist (it is ../shared/benchmarks from the repository root); give it \
             with --data DIR",
            args.data.display()
        );
    }
    let paper =
        PaperData::embedded().context("the embedded Boileau 2015 data (crates/sphygmo/data/boileau2015.toml)")?;
    let mut out = args.out.as_deref().map(OutputSet::prepare).transpose()?;
    let mut inputs = Vec::new();
    let mut not_periodic = 0;
    let mut rows = Vec::new();
    let mut notes = String::new();
    for spec in CASES.iter().filter(|c| args.case == Case::All || c.key == format!("{:?}", args.case).to_lowercase()) {
        let paper_case = paper.case(spec.key).with_context(|| format!("the data file has no case {}", spec.key))?;
        let folder = args.data.join(spec.folder);
        let (imported, net) = load_openbf(&folder.join(spec.yaml), None)?;
        args.run.check(args.run.cfl.unwrap_or(imported.solver.cfl))?;
        if out.is_some() {
            inputs.push(InputRecord::file("openBF configuration", &folder.join(spec.yaml))?);
        }
        let net = match args.walls {
            Walls::Paper => {
                let (net, note) = with_paper_walls(net, &paper_case.wall)?;
                let _ = write!(notes, "{}: the paper's walls\n{note}", spec.key);
                net
            }
            Walls::Openbf => {
                let _ = writeln!(notes, "{}: openBF's walls ({} as published)", spec.key, spec.yaml);
                net
            }
        };
        let net = with_inflow(with_grid(net, args.run.dx_cm)?, args.inflow)?;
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
            "{}: {} nodes (dx {:.3} cm), inflow read {}, {} cycles ({}), last change {:.4} %, {wall:.2} s",
            spec.key,
            result.nodes,
            net.geometry()[0].dx_cm,
            format!("{:?}", args.inflow).to_lowercase(),
            result.beats,
            if result.converged { "periodic" } else { "NOT periodic" },
            100.0 * result.last_change
        );
        let phase = paper_case.phase_ms;
        for (k, (site, _, _, b3d, fv)) in spec.sites.iter().enumerate() {
            let published = paper_case.site(site);
            let tr = &result.recording.traces[k];
            let ours = Cycle { p: tr.pressure_mmhg.clone(), q: tr.flow_ml_s.clone(), dr: Vec::new() };
            let (b3d_path, fv_path) = (folder.join("ref").join(b3d), folder.join("ref").join(fv));
            let reference = last_cycle(&read_series(&b3d_path)?, n, &b3d_path)?;
            let fv_series = read_series(&fv_path)?;
            // The paper's FV window: the last full cycle starting `phase` ms into a cycle (Boileau et al. 2015's
            // alignment of the 3-D cycle), for the self-check whatever --align.
            let start = paper_window_start(fv_series.p.len(), n, phase).with_context(|| {
                format!(
                    "{} has {} rows, no full cycle of {n} at the paper's phase {phase} ms",
                    fv_path.display(),
                    fv_series.p.len()
                )
            })?;
            let fv_paper = fv_series.window(start, n).expect("the window fits");
            let (ours, fv_cycle, how) = match args.align {
                Align::Paper => (
                    shifted(&ours, -(phase as isize)),
                    fv_paper.clone(),
                    format!(
                        "the paper's alignment: 3-D t = 0 at {phase} ms into the cycle (FV rows {start}–{})",
                        start + n - 1
                    ),
                ),
                Align::Fv => {
                    let last = last_cycle(&fv_series, n, &fv_path)?;
                    let shift = best_shift(&last.p, &reference.p);
                    (
                        shifted(&ours, shift),
                        shifted(&last, shift),
                        format!("1-D cycles shifted by {shift} ms (fitted on FV)"),
                    )
                }
                Align::None => (ours, last_cycle(&fv_series, n, &fv_path)?, "no shift (t mod T)".to_string()),
            };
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
                "  {site}: {how}; pressure sphygmo {}, FV {}, 3-D {} mmHg",
                range(&ours),
                range(&fv_cycle),
                range(&reference)
            );
            // sphygmo against FV under the same alignment: how far apart the two 1-D solutions are, and whether a
            // shift would bring them closer (a phase difference of the inflows rather than of the schemes).
            let e_vs_fv = relative_errors(&ours, &fv_cycle);
            let _ = writeln!(
                notes,
                "  {site}: sphygmo against FV: P RMS {:.3} %, Q RMS {:.3} % of FV's peak flow; best shift of sphygmo's flow \
                 onto FV's {} ms",
                e_vs_fv[0],
                e_vs_fv[4],
                best_shift(&ours.q, &fv_cycle.q)
            );
            let e_ours = relative_errors(&ours, &reference);
            let e_fv = relative_errors(&fv_cycle, &reference);
            let e_fv_paper = signed_errors(&fv_paper, &reference);
            for (m, measure) in MEASURES.iter().enumerate() {
                let row = published.and_then(|s| s.published(measure));
                rows.push(Row {
                    case: spec.key,
                    site,
                    measure,
                    sphygmo: e_ours[m],
                    fv: e_fv[m],
                    limit: strict_limit(e_fv[m]),
                    pass: passes_strict(e_ours[m], e_fv[m]),
                    paper: row.and_then(|r| r.paper_range()),
                    fv_signed: e_fv_paper[m],
                    fv_published: row.and_then(|r| r.fv()),
                });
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
            serde_json::json!({
                "case": r.case, "site": r.site, "measure": r.measure, "sphygmo": r.sphygmo, "fv": r.fv,
                "limit": r.limit, "pass": r.pass, "paper_min": r.paper.map(|p| p.0), "paper_max": r.paper.map(|p| p.1),
                "fv_signed": r.fv_signed, "fv_published": r.fv_published, "self_check": r.self_check(),
            })
        })
        .collect();
    let json_text = serde_json::to_string_pretty(&json)? + "\n";
    let failing: Vec<&Row> = rows.iter().filter(|r| !r.pass).collect();
    let checked: Vec<&Row> = rows.iter().filter(|r| r.fv_published.is_some()).collect();
    let check_failing: Vec<&Row> = checked.iter().copied().filter(|r| r.self_check() == Some(false)).collect();
    let worst = checked
        .iter()
        .map(|r| (r, (r.fv_signed - r.fv_published.unwrap_or(f64::NAN)).abs()))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    if args.json {
        print!("{json_text}");
    } else {
        print!("{notes}");
        println!(
            "{:<5} {:<15} {:<7} {:>10} {:>8} {:>8}  {:>13}  pass",
            "case", "site", "measure", "sphygmo %", "FV %", "limit %", "paper range %"
        );
        for r in &rows {
            let paper = r.paper.map_or("–".to_string(), |(lo, hi)| format!("{lo:.2}–{hi:.2}"));
            println!(
                "{:<5} {:<15} {:<7} {:>10.3} {:>8.3} {:>8.3}  {:>13}  {}",
                r.case,
                r.site,
                r.measure,
                r.sphygmo,
                r.fv,
                r.limit,
                paper,
                if r.pass { "yes" } else { "NO" }
            );
        }
        println!(
            "strict rule (sphygmo ≤ max({STRICT_FACTOR} × FV, FV + {STRICT_MARGIN_POINTS} points), magnitudes): {} of {} \
             rows pass; paper range: the six schemes' published |ε| (– where the sources do not give it)",
            rows.len() - failing.len(),
            rows.len()
        );
        println!(
            "self-check: FV against 3-D with the paper's alignment, signed, against the published FVM column (Boileau \
             et al. 2015 Tables IV, VI, VIII; sources in crates/sphygmo/data/boileau2015.toml)"
        );
        println!(
            "{:<5} {:<15} {:<7} {:>9} {:>11} {:>13}  ok",
            "case", "site", "measure", "FV here %", "published %", "deviation pts"
        );
        for r in &checked {
            let p = r.fv_published.unwrap_or(f64::NAN);
            println!(
                "{:<5} {:<15} {:<7} {:>9.4} {:>11.2} {:>+13.4}  {}",
                r.case,
                r.site,
                r.measure,
                r.fv_signed,
                p,
                r.fv_signed - p,
                if r.self_check() == Some(true) { "yes" } else { "NO" }
            );
        }
        if let Some((r, d)) = worst {
            println!(
                "self-check: {} of {} published entries reproduced to ±{SELF_CHECK_TOLERANCE} points; largest deviation \
                 {d:.4} ({}); {} rows have no published FVM value in the sources",
                checked.len() - check_failing.len(),
                checked.len(),
                r.label(),
                rows.len() - checked.len()
            );
        }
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
    if !failing.is_empty() {
        let list: Vec<String> =
            failing.iter().map(|r| format!("{} ({:.3} % > limit {:.3} %)", r.label(), r.sphygmo, r.limit)).collect();
        eprintln!("error: {} row(s) fail the strict rule: {}", failing.len(), list.join("; "));
    }
    if !check_failing.is_empty() {
        let list: Vec<String> = check_failing
            .iter()
            .map(|r| {
                format!("{} (here {:.4}, published {:.2})", r.label(), r.fv_signed, r.fv_published.unwrap_or(f64::NAN))
            })
            .collect();
        eprintln!(
            "error: the self-check fails: {} FV value(s) do not reproduce the published ones to ±{SELF_CHECK_TOLERANCE} \
             points: {}",
            check_failing.len(),
            list.join("; ")
        );
    }
    if !failing.is_empty() || !check_failing.is_empty() {
        return Ok(ExitCode::from(EXIT_BENCHMARK_FAILED));
    }
    Ok(ExitCode::SUCCESS)
}
