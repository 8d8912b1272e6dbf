//! `sphygmo simulate`: run the model to its periodic steady state and report what a physiologist reads off it.

use crate::network_cmd::NetworkArg;
use crate::output::{column_prefix, command_line, unique_prefixes, InputRecord, OutputSet};
use crate::plot::{line_grid, line_plot, Panel, Series};
use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use sphygmo::analysis::hemodynamics::{summarize, Hemodynamics};
use sphygmo::analysis::pwv::{path_delays, PathDelay};
use sphygmo::estimate::space::{set_estimation_parameter, Axis};
use sphygmo::kernels::creep::CreepParameters;
use sphygmo::network::Network;
use sphygmo::simulation::{
    ConfigError, CFL_RANGE, DEFAULT_REDUCED_EDV_ML, DEFAULT_SET_POINT_MMHG, MAX_BEATS, SET_POINT_RANGE_MMHG,
};
use sphygmo::solver::{
    BeatObserver, CreepReference, Friction, MemoryKind, Parameters, Probe, RunResult, SolverOptions, Wall, PARAMETERS,
};
use sphygmo::{Preset, RunSummary, Simulation};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub network: NetworkArg,
    /// Set a parameter, NAME=VALUE in clinical units (repeatable); `--list-params` lists names, units and ranges.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// List the settable parameters (the 27 of Table 4.1) with their units, values (the nominal ones, after any
    /// --set and --preset) and allowed ranges, and exit.
    #[arg(long)]
    pub list_params: bool,
    /// Most beats to run before giving up on the steady state.
    #[arg(long, default_value_t = 40)]
    pub beats: usize,
    /// Steady state: RMS beat-to-beat change of the aortic root pressure, as a fraction of pulse pressure.
    #[arg(long, default_value_t = 0.005)]
    pub tolerance: f64,
    /// Fraction of the Courant limit used for the time step.
    #[arg(long, default_value_t = 0.9)]
    pub cfl: f64,
    /// Threads the run's steps use, 1 or 2 (the tree split in two halves of about equal nodes): worth it for large
    /// networks (thousands of nodes), not for the 497-node standard case.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    #[command(flatten)]
    pub physics: PhysicsArgs,
    /// Section 4.3's reduced model: no venous-pulmonary loop; the ventricle is filled to `edv` (ml) at the start of
    /// every beat and the arteries drain to a constant `cvp` (mmHg). With it, `--set` also takes the estimation
    /// parameters `edv` (ml, default 130), `cvp` (mmHg) and `svr` (PRU, absolute).
    #[arg(long)]
    pub reduced: bool,
    /// Close the baroreflex loop (Section 2.5; Davis 1991 gains and CVSim impulse responses), sensing the beat-mean
    /// pressure at the site named "carotid" (or the root): heart rate, contractility, peripheral resistance and
    /// venous volume follow beat by beat.
    #[arg(long)]
    pub baroreflex: bool,
    /// The baroreflex set point (mmHg, 20–200; default 100). Needs --baroreflex.
    #[arg(long, value_name = "MMHG")]
    pub set_point: Option<f64>,
    /// Record an extra point, SEGMENT_ID:FRACTION (0 = proximal end, 1 = distal end); repeatable.
    #[arg(long = "probe", value_name = "SEGMENT:FRACTION")]
    pub probes: Vec<String>,
    /// Write waveforms.csv (time s; pressure mmHg, velocity cm/s, flow ml/s per site) and summary.json here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also write PNG and SVG plots (needs --out): pressure, flow and velocity at the sites, pressure along the main
    /// path, the left ventricle (pressure, volume, aortic and mitral valve flow), its pressure-volume loop, and the
    /// beat-to-beat convergence.
    #[arg(long)]
    pub plot: bool,
    /// Also write report.html (needs --out; draws the plots too): one self-contained page with the summary table,
    /// the plots inline as SVG, the run's parameters and the network's name and SHA-256.
    #[arg(long)]
    pub report: bool,
    /// Accept a run that has not reached its periodic steady state within --beats: its summary and files are
    /// written, marked `converged: false`, and the exit code is 0. Without it such a run writes nothing and exits
    /// with code 3.
    #[arg(long)]
    pub allow_unconverged: bool,
}

/// Exit code of a run that did not reach its steady state (without --allow-unconverged).
pub const EXIT_NOT_CONVERGED: u8 = 3;

/// The damping mechanisms of Section 2.2.4 and how their memory terms are computed.
#[derive(Args, Clone)]
pub struct PhysicsArgs {
    /// Wall friction: steady Poiseuille, or Poiseuille plus Zielke's frequency-dependent term (2.2.21). Default: the
    /// description's [physics] table if it has one, else zielke.
    #[arg(long, value_enum)]
    pub friction: Option<FrictionArg>,
    /// Wall law: elastic (2.2.10), or Holenstein's viscoelastic law with Fung's creep (2.2.27). Default: the
    /// description's [physics] table if it has one, else viscoelastic.
    #[arg(long, value_enum)]
    pub wall: Option<WallArg>,
    /// The standard case's calibration: `calibrated` (the network's own values: Elv,max 4.50 mmHg/ml = 6000
    /// dyn/cm⁵, initial venous pressure 4.5 mmHg, Table 3.1's moduli as static ones; tuned for CO about 6 L/min and
    /// MAP about 100 mmHg) or `thesis` (the thesis's printed Elv,max 7.50 mmHg/ml = 1.0e4 dyn/cm⁵ of Section
    /// 3.1.5, venous pressure 8 mmHg and the instantaneous reading of the moduli). `--set` and `--creep-reference`
    /// override it.
    #[arg(long, value_enum, default_value_t = PresetArg::Calibrated)]
    pub preset: PresetArg,
    /// Which modulus of the viscoelastic wall Table 3.1's Young's moduli are: static (the fully crept wall's: the
    /// static compliance is the elastic model's, the wall 1.2–1.5 times stiffer over 2–10 Hz), or instantaneous
    /// (the thesis's own reading: the static compliance 2.87 times the elastic model's). Default: static, or
    /// the preset's.
    #[arg(long, value_enum)]
    pub creep_reference: Option<CreepReferenceArg>,
    /// The viscoelastic wall's creep amplitude a of (2.2.28) (Table 4.1, parameter 12: 0.3, range 0–1), with the
    /// thesis's τ1 = 0.81 ms and τ2 = 0.41 s. Needs the viscoelastic wall.
    #[arg(long, value_name = "A")]
    pub creep_amplitude: Option<f64>,
    /// Memory terms: recursive sums of exponentials (fast), or the thesis's direct history sums (2.2.26).
    #[arg(long, value_enum, default_value_t = MemoryArg::Recursive)]
    pub memory: MemoryArg,
    /// History window of the direct sums (s). The thesis kept 0.5 s; friction needs about 0.2·ρR²/μ (10 s in the
    /// aortic root) to converge to 1e-3, creep about 1.3 s.
    #[arg(long, default_value_t = 10.0, value_name = "SECONDS")]
    pub window: f64,
    /// The direct sums keep every k-th step (the thesis used 2 or 3).
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub stride: usize,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
pub enum FrictionArg {
    Poiseuille,
    Zielke,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
pub enum WallArg {
    Elastic,
    Viscoelastic,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
pub enum PresetArg {
    Calibrated,
    Thesis,
}

impl PresetArg {
    pub fn preset(self) -> Preset {
        match self {
            PresetArg::Calibrated => Preset::Calibrated,
            PresetArg::Thesis => Preset::Thesis,
        }
    }
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
pub enum CreepReferenceArg {
    Static,
    Instantaneous,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
pub enum MemoryArg {
    Direct,
    Recursive,
}

impl PhysicsArgs {
    /// Apply to solver options (after the description's [physics], which the flags override), checking the window
    /// and stride.
    pub fn apply(&self, options: &mut SolverOptions, net: &Network) -> Result<()> {
        options.apply_description(net);
        options.creep_reference = self.preset.preset().creep_reference();
        match self.friction {
            Some(FrictionArg::Poiseuille) => options.friction = Friction::Poiseuille,
            Some(FrictionArg::Zielke) => options.friction = Friction::Zielke,
            None => {}
        }
        match self.wall {
            Some(WallArg::Elastic) => options.wall = Wall::Elastic,
            Some(WallArg::Viscoelastic) => options.wall = Wall::Viscoelastic(CreepParameters::thesis()),
            None => {}
        }
        if let Some(a) = self.creep_amplitude {
            if !(0.0..=1.0).contains(&a) {
                bail!("--creep-amplitude must lie in 0–1 (Table 4.1's range), got {a}");
            }
            let Wall::Viscoelastic(c) = options.wall else {
                bail!("--creep-amplitude needs the viscoelastic wall (--wall viscoelastic)");
            };
            options.wall = Wall::Viscoelastic(CreepParameters::new(a, c.tau1_s, c.tau2_s)?);
        }
        match self.creep_reference {
            Some(CreepReferenceArg::Static) => options.creep_reference = CreepReference::Static,
            Some(CreepReferenceArg::Instantaneous) => options.creep_reference = CreepReference::Instantaneous,
            None => {}
        }
        if !(self.window > 0.0 && self.window <= 120.0) {
            bail!("--window must lie in (0, 120] s, got {}", self.window);
        }
        if self.stride == 0 || self.stride > 100 {
            bail!("--stride must lie in 1..=100, got {}", self.stride);
        }
        options.memory = match self.memory {
            MemoryArg::Recursive => MemoryKind::Recursive,
            MemoryArg::Direct => MemoryKind::Direct { window_s: self.window, stride: self.stride },
        };
        Ok(())
    }
}

struct Progress(ProgressBar);

impl BeatObserver for Progress {
    fn beat_finished(&mut self, beat: usize, change: f64, _time_s: f64) {
        self.0.set_position(beat as u64);
        if change.is_finite() {
            self.0.set_message(format!("beat-to-beat change {:.3} % of pulse pressure", 100.0 * change));
        }
    }
}

/// Parse `SEGMENT:FRACTION` against a network.
pub fn parse_probe(net: &Network, spec: &str) -> Result<Probe> {
    let (id, frac) = spec.split_once(':').with_context(|| format!("probe `{spec}` is not SEGMENT:FRACTION"))?;
    let id: u32 = id.trim().parse().with_context(|| format!("probe `{spec}`: `{id}` is not a segment id"))?;
    let frac: f64 = frac.trim().parse().with_context(|| format!("probe `{spec}`: `{frac}` is not a number"))?;
    net.probe_at(id, frac).map_err(|why| anyhow::anyhow!("probe `{spec}`: {why} (0 = proximal end, 1 = distal end)"))
}

/// The network's named sites as probes, followed by the user's.
pub fn site_probes(net: &Network, extra: &[String]) -> Result<Vec<Probe>> {
    let mut probes = net.site_probes();
    for spec in extra {
        probes.push(parse_probe(net, spec)?);
    }
    Ok(probes)
}

pub fn parameters_from(net: &Network, sets: &[String]) -> Result<Parameters> {
    Ok(reduced_parameters_from(net, sets, false, Preset::Calibrated)?.0)
}

/// Parameters from `--set`, and the reduced model's EDV. The estimation parameters of Table 4.6 are accepted too,
/// mapped by [`set_estimation_parameter`]: `svr` (PRU, absolute: svr_scale = svr / the network's peripheral
/// resistance) in either circulation and, with `reduced`, `edv` (ml) and `cvp` (mmHg, the constant venous pressure:
/// the `pv` slot), as the Python package takes them. The EDV's range is checked when the simulation is built.
pub fn reduced_parameters_from(
    net: &Network,
    sets: &[String],
    reduced: bool,
    preset: Preset,
) -> Result<(Parameters, f64)> {
    let mut params = Parameters::nominal(net);
    preset.apply(&mut params).with_context(|| format!("{preset:?} preset"))?;
    let mut edv = DEFAULT_REDUCED_EDV_ML;
    for s in sets {
        let (name, value) = s.split_once('=').map(|(n, v)| (n.trim(), v.trim())).unwrap_or((s.as_str(), ""));
        let number = || value.parse::<f64>().with_context(|| format!("--set {s}: `{value}` is not a number"));
        let axis = match name {
            "edv" => Axis::Edv,
            "cvp" => Axis::Cvp,
            "svr" => Axis::Svr,
            _ => {
                params.set_from_str(s).with_context(|| format!("--set {s}"))?;
                continue;
            }
        };
        // SVR (absolute PRU) means the same in either circulation; EDV and CVP only in the reduced one.
        if !reduced && axis != Axis::Svr {
            bail!("--set {s}: `{name}` is an estimation parameter of the reduced model; add --reduced");
        }
        set_estimation_parameter(net, &mut params, &mut edv, axis, number()?).with_context(|| format!("--set {s}"))?;
    }
    Ok((params, edv))
}

/// The settable parameters, with their values in `values` (the nominal ones, after any `--set`).
pub fn list_params(values: &Parameters) -> String {
    let nominal = values;
    // The limits are printed exactly as `--set` checks them (shortest round-trip form): a printed bound is accepted.
    let mut out = format!(
        "{:<17} {:<8} {:>10} {:>20} {:>20} {:>3}  meaning (# = Table 4.1's number)\n",
        "name", "unit", "nominal", "min", "max", "#"
    );
    for p in PARAMETERS {
        let _ = writeln!(
            out,
            "{:<17} {:<8} {:>10.4} {:>20} {:>20} {:>3}  {}",
            p.name,
            if p.unit.is_empty() { "-" } else { p.unit },
            nominal.get(p.name).unwrap(),
            p.min.to_string(),
            p.max.to_string(),
            p.number,
            p.meaning
        );
    }
    out
}

pub fn run(args: SimulateArgs) -> Result<ExitCode> {
    let net = args.network.load()?;
    let (params, edv) = reduced_parameters_from(&net, &args.set, args.reduced, args.physics.preset.preset())?;
    if args.list_params {
        print!("{}", list_params(&params));
        return Ok(ExitCode::SUCCESS);
    }
    if args.plot && args.out.is_none() {
        bail!("--plot needs --out DIR to write the plots into");
    }
    if args.report && args.out.is_none() {
        bail!("--report needs --out DIR to write report.html into");
    }
    let probes = site_probes(&net, &args.probes)?;
    unique_prefixes(probes.iter().map(|p| p.name.as_str()))?;
    let n_user = probes.len();
    // The main path's segments, recorded at their proximal ends (Figure 3.7) but not written to the CSV.
    let path = net.main_path();
    let mut physics = SolverOptions::default();
    args.physics.apply(&mut physics, &net)?;
    let mut builder = Simulation::builder(&net)
        .parameters(params)
        .friction(physics.friction)
        .wall(physics.wall)
        .creep_reference(physics.creep_reference)
        .memory(physics.memory)
        .cfl(args.cfl)
        .threads(args.threads)
        .beats(args.beats)
        .tolerance(args.tolerance)
        .sites(false);
    for p in probes.iter().cloned() {
        builder = builder.probe(p);
    }
    for &s in &path {
        builder =
            builder.probe(Probe { name: format!("path segment {}", net.segments()[s].id), segment: s, position: 0.0 });
    }
    if args.reduced {
        builder = builder.reduced(edv);
    }
    if args.set_point.is_some() && !args.baroreflex {
        bail!("--set-point needs --baroreflex");
    }
    if args.baroreflex {
        builder = builder.baroreflex(args.set_point.unwrap_or(DEFAULT_SET_POINT_MMHG));
    }
    let mut sim = builder.build().map_err(|e| anyhow::anyhow!(flag_error(&e)))?;
    let parameters = sim.parameters().clone();
    // The output folder is checked before the run, not after it.
    let mut out = args.out.as_deref().map(OutputSet::prepare).transpose()?;

    let bar = ProgressBar::new(args.beats as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} beat {pos}/{len} {wide_msg} [{elapsed}]").expect("valid template"),
    );
    let outcome = sim.run_observed(&mut Progress(bar.clone()));
    bar.finish_and_clear();
    let outcome = outcome.context("the simulation stopped")?;
    let wall = outcome.summary.wall_seconds;
    let mut result = outcome.run;
    let path_traces = result.recording.traces.split_off(n_user);
    let hemo = summarize(&result.recording, result.recording.period_s);

    print!("{}", human_summary(&net, &result, &hemo, wall));
    // Calibration stated as calibration: the embedded standard case's values are tuned (issue #14).
    let preset = args.physics.preset.preset();
    // What is printed beside the table, kept for the report.
    let mut report_notes = Vec::new();
    if args.network.network.is_none() || preset != Preset::Calibrated {
        println!("{}", preset.describe());
        report_notes.push(preset.describe().to_string());
    }
    let delays = path_delays(&net, &path, &path_traces, &result.recording.time_s);
    if let Some(PathDelay {
        segment_id: seg,
        measured_s: measured,
        linear_theory_s: predicted,
        distance_cm: distance,
    }) = delays.last()
    {
        let line = format!(
            "foot-to-foot delay root → segment {seg} ({distance:.1} cm): {:.1} ms; linear theory ∫dx/c0 {:.1} ms \
             (pulse wave velocity {:.2} m/s, mean c0 {:.2} m/s)",
            1e3 * measured,
            1e3 * predicted,
            distance / measured / 100.0,
            distance / predicted / 100.0
        );
        println!("{line}");
        report_notes.push(line);
    }
    let (marker_lines, markers) = waveform_markers(&net, &result.recording, &hemo);
    for line in &marker_lines {
        println!("{line}");
    }
    report_notes.extend(marker_lines);
    if !result.converged && !args.allow_unconverged {
        report_not_converged(&result, args.tolerance);
        return Ok(ExitCode::from(EXIT_NOT_CONVERGED));
    }
    if let Some(set) = out.as_mut() {
        set.write("waveforms.csv", waveforms_csv(&result, result.recording.period_s).as_bytes())?;
        // The summary of the sites and the user's probes (not the main path's, which only the delay uses).
        let summary = RunSummary::new(&parameters, &result, &hemo, wall, net.description().heart.is_some());
        let mut value = serde_json::to_value(&summary)?;
        value["waveform_markers"] = serde_json::Value::Object(markers);
        let json = serde_json::to_string_pretty(&value)?;
        set.write("summary.json", (json + "\n").as_bytes())?;
        if args.plot || args.report {
            let dir = set.staging_dir().to_path_buf();
            let plots = write_plots(&dir, &net, &result, &path_traces, &parameters, args.tolerance)?;
            for (_, files) in &plots {
                set.staged_plot(files);
            }
            if args.report {
                let network = InputRecord::network(args.network.network.as_deref())?;
                let settings = report_settings(&args, &physics);
                let html = crate::report::run_report(&crate::report::RunReport {
                    network: net.description(),
                    network_input: &network,
                    command: &command_line(),
                    summary: &summary,
                    notes: &report_notes,
                    settings: &settings,
                    plots: &plots,
                })?;
                set.write(crate::report::REPORT, html.as_bytes())?;
            }
        }
    }
    if let Some(set) = out {
        let dir = set.dir().to_path_buf();
        let inputs = [InputRecord::network(args.network.network.as_deref())?];
        let written = set.commit("simulate", &command_line(), &inputs)?;
        let names: Vec<String> =
            written.iter().filter_map(|p| p.file_name()).map(|n| n.to_string_lossy().into()).collect();
        println!("wrote into {}: {} and {}", dir.display(), names.join(", "), crate::output::MANIFEST);
    }
    Ok(ExitCode::SUCCESS)
}

/// A configuration error in the words of the command line: the flag that set the option, its value and range.
pub fn flag_error(e: &ConfigError) -> String {
    match e {
        ConfigError::Cfl { value } => format!("--cfl must lie in [{}, {}], got {value}", CFL_RANGE.0, CFL_RANGE.1),
        ConfigError::Tolerance { value } => {
            format!("--tolerance must lie in (0, 1) (a fraction of pulse pressure), got {value}")
        }
        ConfigError::Beats { value } => format!("--beats must lie in 1..={MAX_BEATS}, got {value}"),
        ConfigError::NeedsHeart { option } => format!(
            "{} needs a network driven by a [heart]: this one is driven by a prescribed inflow ([inlet])",
            if option.contains("baroreflex") { "--baroreflex" } else { "--reduced" }
        ),
        ConfigError::Edv { .. } => format!("--set edv: {e}"),
        ConfigError::Threads { value } => format!("--threads must be 1 or 2, got {value}"),
        ConfigError::SetPoint { value } => format!(
            "--set-point must lie in [{}, {}] mmHg, got {value}",
            SET_POINT_RANGE_MMHG.0, SET_POINT_RANGE_MMHG.1
        ),
        other => other.to_string(),
    }
}

/// The model's settings for the report, in the words of the command line.
fn report_settings(args: &SimulateArgs, physics: &SolverOptions) -> Vec<(String, String)> {
    let memory = match physics.memory {
        MemoryKind::Recursive => "recursive sums of exponentials".to_string(),
        MemoryKind::Direct { window_s, stride } => format!("direct history sums, window {window_s} s, stride {stride}"),
    };
    let circulation = if args.reduced { "reduced (Section 4.3): no venous-pulmonary loop" } else { "closed" };
    let baroreflex = match (args.baroreflex, args.set_point) {
        (false, _) => "off".to_string(),
        (true, p) => format!("on, set point {} mmHg", p.unwrap_or(DEFAULT_SET_POINT_MMHG)),
    };
    [
        ("friction", format!("{:?}", physics.friction)),
        ("wall", format!("{:?}", physics.wall)),
        ("creep reference", format!("{:?}", physics.creep_reference)),
        ("memory terms", memory),
        ("preset", format!("{:?}", args.physics.preset.preset())),
        ("circulation", circulation.to_string()),
        ("baroreflex", baroreflex),
        ("time step", format!("{} of the Courant limit", args.cfl)),
        ("steady-state tolerance", format!("{} % of pulse pressure (RMS beat-to-beat change)", 100.0 * args.tolerance)),
        ("most beats", args.beats.to_string()),
        ("threads", args.threads.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// Report a run that did not reach its steady state: nothing is written, the exit code says so.
fn report_not_converged(r: &RunResult, tolerance: f64) {
    eprintln!(
        "error: no periodic steady state after {} beats: the last beat-to-beat change of the root pressure was \
         {:.3} % of pulse pressure, above --tolerance {:.3} %. Nothing was written. Raise --beats, loosen \
         --tolerance, or pass --allow-unconverged to keep this beat (marked as not converged)",
        r.beats,
        100.0 * r.last_change,
        100.0 * tolerance
    );
}

/// Draw the run's plots into `dir`; returns each plot's caption (what it shows, for the report) and its files.
fn write_plots(
    dir: &std::path::Path,
    net: &Network,
    r: &RunResult,
    path_traces: &[sphygmo::solver::Trace],
    parameters: &Parameters,
    tolerance: f64,
) -> Result<Vec<(String, [PathBuf; 2])>> {
    let rec = &r.recording;
    let t = &rec.time_s;
    let mut written = Vec::new();
    // One row per site: pressure, flow and velocity, each on its own scale, the site in the same colour throughout.
    let mut cells = Vec::new();
    for (k, tr) in rec.traces.iter().enumerate() {
        for (what, label, y) in [
            ("pressure", "pressure (mmHg)", &tr.pressure_mmhg),
            ("flow", "flow (ml/s)", &tr.flow_ml_s),
            ("velocity", "velocity (cm/s)", &tr.velocity_cm_s),
        ] {
            let series = Series::line(tr.name.clone(), t.clone(), y.clone()).colored(k);
            cells.push(Panel::new(label, vec![series]).captioned(format!("{}: {what}", tr.name)));
        }
    }
    let files = line_grid(
        &dir.join("sites"),
        &format!("{}: pressure, flow and velocity at the sites (cf. thesis Figure 3.5)", net.description().name),
        "time in the beat (s)",
        &cells,
        3,
    )?;
    written.push(("Pressure, flow and velocity over the beat at each site, each on its own scale.".into(), files));
    let main_path = net.main_path();
    let distances = net.path_distances(&main_path);
    let along: Vec<Series> = path_traces
        .iter()
        .zip(&main_path)
        .zip(&distances)
        .map(|((tr, &s), (x, _))| {
            let seg = &net.segments()[s];
            let name = if seg.name.trim().is_empty() { format!("segment {}", seg.id) } else { seg.name.clone() };
            Series::line(format!("{name} ({x:.0} cm)"), t.clone(), tr.pressure_mmhg.clone())
        })
        .collect();
    let files = line_plot(
        &dir.join("main_path_pressure"),
        "pressure along the main path from the aortic root (cf. thesis Figure 3.7)",
        "time in the beat (s)",
        &[Panel::new("pressure (mmHg)", along)],
    )?;
    written.push((
        "Pressure at the proximal end of each segment of the main path, by its distance from the aortic root.".into(),
        files,
    ));
    let root = rec.traces.first().map(|tr| tr.pressure_mmhg.clone()).unwrap_or_default();
    let mut flows = vec![Series::line("aortic valve (ejection)", t.clone(), rec.aortic_valve_flow_ml_s.clone())];
    if net.description().heart.is_some() {
        flows.push(Series::line("mitral valve (filling)", t.clone(), rec.mitral_flow_ml_s.clone()));
    }
    let files = line_plot(
        &dir.join("left_ventricle"),
        "left ventricle: pressure, volume, and flow through its valves",
        "time in the beat (s)",
        &[
            Panel::new(
                "pressure (mmHg)",
                vec![
                    Series::line("left ventricle", t.clone(), rec.lv_pressure_mmhg.clone()),
                    Series::line(rec.traces.first().map_or("root".into(), |tr| tr.name.clone()), t.clone(), root),
                ],
            ),
            Panel::new("volume (ml)", vec![Series::line("left ventricle", t.clone(), rec.lv_volume_ml.clone())]),
            Panel::new("flow (ml/s)", flows),
        ],
    )?;
    written.push((
        "The left ventricle over the beat: its pressure against the root's, its volume, and the aortic (ejection) \
         and mitral (filling) valve flows."
            .into(),
        files,
    ));
    if let Some(files) = pressure_volume_loop(dir, rec, parameters)? {
        written.push((
            "The left ventricle's pressure-volume loop with its end-diastolic and end-systolic points and the \
             end-systolic pressure-volume relation."
                .into(),
            files,
        ));
    }
    if let Some(files) = convergence_plot(dir, r, tolerance)? {
        written.push((
            "Convergence to the periodic steady state: each beat's RMS change of the aortic root pressure from the \
             beat before, as a fraction of its pulse pressure (log scale), against the tolerance."
                .into(),
            files,
        ));
    }
    Ok(written)
}

/// The steady-state driver's beat-to-beat change of the root pressure per beat against `tolerance`, on a log
/// scale. None when no beat had one before it to compare with.
fn convergence_plot(dir: &std::path::Path, r: &RunResult, tolerance: f64) -> Result<Option<[PathBuf; 2]>> {
    if !r.beat_changes.iter().any(|c| c.is_finite() && *c > 0.0) {
        return Ok(None);
    }
    let beats: Vec<f64> = (1..=r.beat_changes.len()).map(|b| b as f64).collect();
    let last = beats.len() as f64;
    let files = line_plot(
        &dir.join("convergence"),
        &format!(
            "convergence of the aortic root pressure: {} after {} beats",
            if r.converged { "steady state" } else { "NOT CONVERGED" },
            r.beats
        ),
        "beat",
        &[Panel::new(
            "RMS beat-to-beat change / pulse pressure",
            vec![
                Series::with_markers("change from the beat before", beats, r.beat_changes.clone()),
                Series::line(format!("tolerance {tolerance}"), vec![1.0, last.max(2.0)], vec![tolerance, tolerance]),
            ],
        )
        .log_y()],
    )?;
    Ok(Some(files))
}

/// The left ventricle's pressure–volume loop (issue #17) with its end-diastolic point (largest volume), its
/// end-systolic point (the largest (P − Pth)/(V − V0), where the loop meets the end-systolic pressure–volume
/// relation) and that relation's line P = Pth + Ees·(V − V0) from V0 (2.3.14). None without a ventricle.
fn pressure_volume_loop(
    dir: &std::path::Path,
    rec: &sphygmo::solver::Recording,
    parameters: &Parameters,
) -> Result<Option<[PathBuf; 2]>> {
    let (p, v) = (&rec.lv_pressure_mmhg, &rec.lv_volume_ml);
    let (Some(v0), Some(pth)) = (parameters.get("lv_v0"), parameters.get("pth")) else { return Ok(None) };
    if p.len() < 3 || p.len() != v.len() || !v.iter().all(|x| x.is_finite()) {
        return Ok(None);
    }
    // End-diastole: the largest volume, at the lowest pressure of that plateau (before isovolumic contraction).
    let v_max = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let ed = (0..v.len())
        .filter(|&i| v[i] >= v_max - 0.05)
        .min_by(|&i, &j| p[i].total_cmp(&p[j]))
        .expect("the largest volume is in the beat");
    let es = (0..v.len())
        .filter(|&i| v[i] > v0 + 1e-6)
        .max_by(|&i, &j| ((p[i] - pth) / (v[i] - v0)).total_cmp(&((p[j] - pth) / (v[j] - v0))));
    let Some(es) = es else { return Ok(None) };
    let ees = (p[es] - pth) / (v[es] - v0);
    let p_max = p.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let v_line_end = (v0 + (1.2 * p_max - pth) / ees).min(v[ed]);
    let mut closed_v = v.clone();
    let mut closed_p = p.clone();
    closed_v.push(v[0]);
    closed_p.push(p[0]);
    let files = line_plot(
        &dir.join("pressure_volume_loop"),
        &format!("left ventricle: pressure-volume loop, end-systolic elastance {ees:.2} mmHg/ml"),
        "volume (ml)",
        &[Panel::new(
            "pressure (mmHg)",
            vec![
                Series::line("loop", closed_v, closed_p),
                Series::line(
                    format!("ESPVR P = {pth:.0} + {ees:.2} (V - {v0:.0})"),
                    // Up to 1.2 × the loop's highest pressure, so the line does not set the scale.
                    vec![v0, v_line_end],
                    vec![pth, pth + ees * (v_line_end - v0)],
                ),
                Series::with_markers(
                    format!("end-systole ({:.0} ml, {:.0} mmHg)", v[es], p[es]),
                    vec![v[es]],
                    vec![p[es]],
                ),
                Series::with_markers(
                    format!("end-diastole ({:.0} ml, {:.0} mmHg)", v[ed], p[ed]),
                    vec![v[ed]],
                    vec![p[ed]],
                ),
            ],
        )],
    )?;
    Ok(Some(files))
}

/// The issue #14 markers of the recorded beat at the standard case's named sites (those the network has): the
/// carotid velocity's systolic peaks, the brachial flow's reverse flow, the brachial pulse's amplification over the
/// root's, the radial inflection, and the carotid–femoral foot-to-foot PWV over the sites' path difference.
/// Also as JSON (for summary.json and `compare`): the same values under names with their units.
fn waveform_markers(
    net: &Network,
    rec: &sphygmo::solver::Recording,
    h: &Hemodynamics,
) -> (Vec<String>, serde_json::Map<String, serde_json::Value>) {
    use sphygmo::analysis::features::{periodic_features, FeatureOptions};
    use sphygmo::analysis::markers::periodic_flow_markers;
    use sphygmo::analysis::pwv::periodic_foot_to_foot_delay;
    let mut out = Vec::new();
    let mut json = serde_json::Map::new();
    let mut put = |key: &str, v: f64| {
        json.insert(key.to_string(), serde_json::json!(v));
    };
    if rec.time_s.len() < 16 {
        return (out, serde_json::Map::new());
    }
    let dt = rec.time_s[1] - rec.time_s[0];
    let options = FeatureOptions::default();
    let features = |name: &str| rec.trace(name).and_then(|t| periodic_features(&t.pressure_mmhg, dt, &options).ok());
    if let Some(t) = rec.trace("carotid") {
        let notch = features("carotid").and_then(|f| f.time_to_notch_s);
        if let Ok(m) =
            periodic_flow_markers(&t.velocity_cm_s, dt, notch, options.notch_window, options.lowpass_hz, 0.05)
        {
            let times: Vec<String> = m.systolic_peaks.iter().map(|p| format!("{:.0}", 1e3 * p.time_s)).collect();
            put("carotid_velocity_systolic_peaks", m.systolic_peaks.len() as f64);
            put("carotid_second_peak_prominence", m.second_peak_prominence);
            out.push(format!(
                "carotid velocity: {} systolic peak(s) of prominence >= 5 % before the notch (at {} ms from its \
                 foot); second peak's prominence {:.1} % of the first",
                m.systolic_peaks.len(),
                times.join(", "),
                100.0 * m.second_peak_prominence
            ));
        }
    }
    if let Some(t) = rec.trace("brachial") {
        if let Ok(r) = sphygmo::analysis::markers::reverse_flow(&t.flow_ml_s, dt) {
            let min = t.flow_ml_s.iter().cloned().fold(f64::INFINITY, f64::min);
            put("brachial_reverse_flow_ms", 1e3 * r.duration_s);
            put("brachial_reverse_volume_ml", r.volume);
            out.push(format!(
                "brachial flow: reverse {:.0} ms in its longest run, {:.3} ml a beat (minimum flow {min:.2} ml/s)",
                1e3 * r.duration_s,
                r.volume
            ));
        }
    }
    // From the summary the site table prints, so that the two agree.
    let site = |name: &str| h.sites.iter().find(|(n, _)| n == name).map(|(_, s)| s);
    if let (Some(b), Some(root)) = (site("brachial"), site("aortic root")) {
        put("brachial_minus_root_systolic_mmhg", b.systolic_mmhg - root.systolic_mmhg);
        put("brachial_pp_amplification", b.pulse_pressure_mmhg / root.pulse_pressure_mmhg);
        out.push(format!(
            "brachial - aortic root systolic pressure: {:+.1} mmHg; pulse pressure amplification {:.3}",
            b.systolic_mmhg - root.systolic_mmhg,
            b.pulse_pressure_mmhg / root.pulse_pressure_mmhg
        ));
    }
    if let Some(r) = features("radial") {
        json.insert("radial_inflection_time_s".into(), serde_json::json!(r.inflection_time_s));
        json.insert("radial_augmentation_index".into(), serde_json::json!(r.augmentation_index));
        out.push(match (r.inflection_time_s, r.augmentation_index) {
            (Some(t), Some(aix)) => {
                format!("radial pulse: systolic inflection at {:.0} ms, augmentation index {:.3}", 1e3 * t, aix)
            }
            _ => "radial pulse: no systolic inflection or second peak (one smooth maximum)".to_string(),
        });
    }
    if let (Some(c), Some(f), Some(lc), Some(lf)) =
        (rec.trace("carotid"), rec.trace("femoral"), net.site_distance_cm("carotid"), net.site_distance_cm("femoral"))
    {
        if let Ok(d) = periodic_foot_to_foot_delay(&c.pressure_mmhg, &f.pressure_mmhg, dt) {
            json.insert("carotid_femoral_pwv_m_s".into(), serde_json::json!((lf - lc) / d.mean_s / 100.0));
            out.push(format!(
                "carotid-femoral pulse wave velocity, foot to foot: {:.2} m/s ({:.1} ms over {:.1} cm of tree)",
                (lf - lc) / d.mean_s / 100.0,
                1e3 * d.mean_s,
                lf - lc
            ));
        }
    }
    (out, json)
}

fn human_summary(net: &Network, r: &RunResult, h: &Hemodynamics, wall: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{}", net.description().name);
    let _ = writeln!(
        s,
        "{} after {} beats ({} steps, {} nodes, {:.2} s wall); last beat-to-beat change {}",
        if r.converged { "steady state" } else { "NOT CONVERGED" },
        r.beats,
        r.steps,
        r.nodes,
        wall,
        if r.last_change.is_finite() {
            format!("{:.3} % of pulse pressure", 100.0 * r.last_change)
        } else {
            "not known (one beat run: nothing to compare it with)".to_string()
        }
    );
    if net.description().heart.is_some() {
        let _ = writeln!(
            s,
            "heart rate {:.1} bpm, cardiac output {:.2} L/min, stroke volume {:.1} ml, ejection fraction {:.2}",
            h.heart_rate_bpm, h.cardiac_output_l_min, h.stroke_volume_ml, h.ejection_fraction
        );
        let _ = writeln!(
            s,
            "LV end-diastolic {:.1} ml, end-systolic {:.1} ml, peak pressure {:.1} mmHg; mean venous pressure {:.1} \
             mmHg",
            h.lv_edv_ml, h.lv_esv_ml, h.lv_peak_pressure_mmhg, h.mean_venous_pressure_mmhg
        );
    } else {
        // No ventricle: the root is fed by a prescribed inflow, which sets the rate and the output.
        let _ = writeln!(
            s,
            "driven by a prescribed inflow (no ventricle): period {:.3} s ({:.1} per min), mean inflow {:.2} L/min, \
             {:.2} ml per cycle",
            60.0 / h.heart_rate_bpm,
            h.heart_rate_bpm,
            h.cardiac_output_l_min,
            h.stroke_volume_ml
        );
    }
    let _ = writeln!(s, "blood volume drift over the run {:+.4} ml", r.volume_drift_ml);
    let _ = writeln!(
        s,
        "{:<22} {:>9} {:>9} {:>9} {:>9} {:>11}",
        "site", "sys mmHg", "dia mmHg", "mean mmHg", "PP mmHg", "flow ml/s"
    );
    for (name, site) in &h.sites {
        let _ = writeln!(
            s,
            "{:<22} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>11.2}",
            name,
            site.systolic_mmhg,
            site.diastolic_mmhg,
            site.mean_mmhg,
            site.pulse_pressure_mmhg,
            site.mean_flow_ml_s
        );
    }
    s
}

fn waveforms_csv(r: &RunResult, period: f64) -> String {
    let rec = &r.recording;
    let mut out = format!(
        "# sphygmo simulate: {} from the start of systole, sampled every {} s\n# periodic_beat_s = {period:.9}\n",
        if r.converged {
            "one steady beat".to_string()
        } else {
            format!(
                "NOT CONVERGED (last beat-to-beat change {:.3} %): the last of {} beats",
                100.0 * r.last_change,
                r.beats
            )
        },
        rec.time_s.get(1).copied().unwrap_or(0.0)
    );
    if !r.converged {
        out.push_str("# converged = false\n");
    }
    out.push_str("time_s");
    for tr in &rec.traces {
        let c = column_prefix(&tr.name);
        let _ = write!(out, ",{c}_pressure_mmhg,{c}_velocity_cm_s,{c}_flow_ml_s");
    }
    out.push_str(",lv_pressure_mmhg,lv_volume_ml,aortic_valve_flow_ml_s\n");
    for k in 0..rec.time_s.len() {
        let _ = write!(out, "{:.5}", rec.time_s[k]);
        for tr in &rec.traces {
            let _ = write!(out, ",{:.4},{:.4},{:.5}", tr.pressure_mmhg[k], tr.velocity_cm_s[k], tr.flow_ml_s[k]);
        }
        let _ = writeln!(
            out,
            ",{:.4},{:.4},{:.5}",
            rec.lv_pressure_mmhg[k], rec.lv_volume_ml[k], rec.aortic_valve_flow_ml_s[k]
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_printed_limit_is_accepted_by_set() {
        let net = sphygmo::network::standard_case();
        let list = list_params(&Parameters::nominal(&net));
        let mut checked = 0;
        for line in list.lines().skip(1) {
            let cols: Vec<&str> = line.split_whitespace().collect();
            for v in [cols[3], cols[4]] {
                let set = format!("{}={v}", cols[0]);
                assert!(parameters_from(&net, std::slice::from_ref(&set)).is_ok(), "{set} is printed but refused");
                checked += 1;
            }
        }
        assert_eq!(checked, 2 * PARAMETERS.len());
    }
}
