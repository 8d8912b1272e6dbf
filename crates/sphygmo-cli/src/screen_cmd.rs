//! `sphygmo screen`: the one-at-a-time screening of Table 4.1's 27 parameters (Section 4.2.2), ranked and printed
//! beside the thesis's Table 4.2 with the rank correlation between the two; `--global` adds Sobol indices.

use crate::network_cmd::NetworkArg;
use crate::output::{command_line, InputRecord, OutputSet};
use crate::plot::{bar_chart, BarPanel};
use crate::simulate_cmd::{flag_error, reduced_parameters_from, PhysicsArgs};
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use sphygmo::analysis::features::{periodic_features, FeatureOptions};
use sphygmo::estimate::inversion::THESIS_FEATURES;
use sphygmo::estimate::screening::{
    global_sensitivity, screen_parameters, screened_waveforms, spearman, thesis_screening, GlobalOptions,
    GlobalSensitivity, ParameterScreening, ScreenedWaveforms, ScreeningOptions, THESIS_SCREENING_SITES,
    THESIS_TABLE_4_2,
};
use sphygmo::estimate::{SobolIndices, SobolOptions};
use sphygmo::lumped::{LumpedModel, LumpedOptions};
use sphygmo::network::Network;
use sphygmo::solver::{Parameters, PeriodicWaveform, SolverOptions};
use sphygmo::Simulation;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Args)]
pub struct ScreenArgs {
    #[command(flatten)]
    pub network: NetworkArg,
    /// The point screened around: NAME=VALUE in clinical units (repeatable; `simulate --list-params` lists them).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Each step as a fraction of the parameter's range (Section 4.2.2: 0.1, i.e. ±10 % of the range).
    #[arg(long, default_value_t = 0.1, value_name = "FRACTION")]
    pub step: f64,
    /// Runs at a time; each run is single-threaded.
    #[arg(long, default_value_t = 2, value_name = "N")]
    pub threads: usize,
    /// Most beats per run.
    #[arg(long, default_value_t = 40)]
    pub beats: usize,
    /// Steady state: RMS beat-to-beat change of the aortic root pressure, as a fraction of pulse pressure.
    #[arg(long, default_value_t = 0.001)]
    pub tolerance: f64,
    /// Fraction of the Courant limit used for the time step.
    #[arg(long, default_value_t = 0.9)]
    pub cfl: f64,
    #[command(flatten)]
    pub physics: PhysicsArgs,
    /// Print the result as JSON (the same fields as the table) instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write screening.csv (one row per parameter, every site's error) and screening.png/.svg (bar charts of this
    /// screening beside Table 4.2) here; with --global, sobol.csv (every output's S and ST with their intervals)
    /// and sobol_total.png/.svg.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Global sensitivity instead of the one-at-a-time screening: first-order and total Sobol indices (Saltelli
    /// design from a scrambled Sobol' sequence; Saltelli 2010 and Jansen 1999 estimators; bootstrap intervals) of
    /// the estimation's pulse features at the radial and carotid sites, every parameter uniform over its whole
    /// Table 4.1 range: --rows × 29 model runs.
    #[arg(long)]
    pub global: bool,
    /// --global: base rows N of the Saltelli design (a power of two is best); runs = N × (27 + 2).
    #[arg(long, default_value_t = 32, value_name = "N")]
    pub rows: usize,
    /// --global: the design's scrambling seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u32,
    /// --global: the model the features come from: `distributed` (the closed-loop 1-D model: radial and carotid
    /// pulses) or `lumped` (the 0-D closed circulation: the aortic root pulse only, thousands of times cheaper).
    #[arg(long, value_enum, default_value_t = GlobalModel::Distributed)]
    pub model: GlobalModel,
    /// --global: each parameter uniform over this fraction of its Table 4.1 range, centred on its nominal value
    /// (moved inside the range near a bound); 1 = the whole range. Table 4.1's whole ranges reach far outside
    /// physiology (σ up to 0.005 s/ml turns the ejection factor 1 − σQ negative; about 1 run in 10 diverges).
    #[arg(long, default_value_t = 1.0, value_name = "FRACTION")]
    pub span: f64,
    /// --global: bootstrap resamples of the base rows for the 95 % intervals.
    #[arg(long, default_value_t = 1000, value_name = "B")]
    pub bootstrap: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GlobalModel {
    Distributed,
    Lumped,
}

/// The closed circulation at `p` with the command's physics and run control, ready to run.
fn simulation(net: &Network, physics: &SolverOptions, args: &ScreenArgs, p: &Parameters) -> Result<Simulation, String> {
    Simulation::builder(net)
        .parameters(p.clone())
        .friction(physics.friction)
        .wall(physics.wall)
        .creep_reference(physics.creep_reference)
        .memory(physics.memory)
        .cfl(args.cfl)
        .beats(args.beats)
        .tolerance(args.tolerance)
        .build()
        .map_err(|e| flag_error(&e))
}

/// One model run of the screening: the closed circulation to its periodic state, its eight waveforms.
fn screened_run(
    net: &Network,
    physics: &SolverOptions,
    args: &ScreenArgs,
    p: &Parameters,
) -> Result<ScreenedWaveforms, String> {
    let sim = simulation(net, physics, args, p)?;
    let dt = sim.model().options.sample_interval_s;
    let r = sim.run().map_err(|e| e.to_string())?;
    if !r.run.converged {
        return Err(format!("no periodic state within {} beats", args.beats));
    }
    screened_waveforms(&r.run.recording, dt, &THESIS_SCREENING_SITES)
}

pub fn run(args: ScreenArgs) -> Result<ExitCode> {
    if args.global {
        return run_global(args);
    }
    if !(args.step > 0.0 && args.step <= 1.0) {
        bail!("--step must lie in (0, 1] (a fraction of each parameter's range), got {}", args.step);
    }
    if !(1..=256).contains(&args.threads) {
        bail!("--threads must lie in 1..=256, got {}", args.threads);
    }
    let net = args.network.load()?;
    let (nominal, _) = reduced_parameters_from(&net, &args.set, false, args.physics.preset.preset())?;
    let mut physics = SolverOptions::default();
    args.physics.apply(&mut physics, &net)?;
    let sites: Vec<&str> = THESIS_SCREENING_SITES.iter().map(|s| s.site).collect();
    require_sites(&net, &sites)?;
    let out = args.out.as_deref().map(OutputSet::prepare).transpose()?;

    let options = ScreeningOptions { fraction_of_range: args.step, threads: args.threads, ..Default::default() };
    let total = 1 + 2 * options.parameters.len();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} {pos}/{len} runs [{elapsed} / eta {eta}]").expect("valid template"),
    );
    let started = Instant::now();
    let screening = screen_parameters(
        &nominal,
        &THESIS_SCREENING_SITES,
        &options,
        |p| screened_run(&net, &physics, &args, p),
        &|| bar.inc(1),
    );
    bar.finish_and_clear();
    let screening = screening.context("the screening cannot be done")?;
    let wall_s = started.elapsed().as_secs_f64();
    let rho = rank_correlation(&screening);

    if args.json {
        println!("{}", serde_json::to_string_pretty(&json(&screening, rho, wall_s, args.threads))?);
    } else {
        print!("{}", table(&screening, rho, wall_s, args.threads));
    }
    if let Some(mut out) = out {
        out.write("screening.csv", csv(&screening).as_bytes())?;
        let ranked = screening.ranked();
        let labels: Vec<String> = ranked.iter().map(|p| format!("{:>2} {}", p.number, p.name)).collect();
        let thesis: Vec<f64> = ranked.iter().map(|p| thesis_screening(p.number).map_or(f64::NAN, |(_, e)| e)).collect();
        let files = bar_chart(
            &out.staging_dir().join("screening"),
            &format!("One-at-a-time screening, ±{} of each range (Section 4.2.2)", args.step),
            &labels,
            &[
                BarPanel {
                    x_label: "sphygmo: mean ε of (4.2.2), %".into(),
                    values: ranked.iter().map(|p| p.mean_rms_error).collect(),
                },
                BarPanel { x_label: "thesis, Table 4.2".into(), values: thesis },
            ],
        )?;
        out.staged_plot(&files);
        let inputs = [InputRecord::network(args.network.network.as_deref())?];
        for f in out.commit("screen", &command_line(), &inputs)? {
            eprintln!("wrote {}", f.display());
        }
    }
    let failed = screening.parameters.iter().filter(|p| p.low.errors.is_err() || p.high.errors.is_err()).count();
    if failed > 0 {
        eprintln!("warning: {failed} parameter(s) had a run that failed; their mean is over the runs that ran");
    }
    Ok(ExitCode::SUCCESS)
}

/// Spearman's ρ between this screening's mean errors and Table 4.2's (ties at average ranks).
fn rank_correlation(s: &ParameterScreening) -> f64 {
    let pairs: Vec<(f64, f64)> = s
        .parameters
        .iter()
        .filter(|p| p.mean_rms_error.is_finite())
        .filter_map(|p| thesis_screening(p.number).map(|(_, e)| (p.mean_rms_error, e)))
        .collect();
    let (a, b): (Vec<f64>, Vec<f64>) = pairs.into_iter().unzip();
    spearman(&a, &b)
}

fn failure(p: &sphygmo::estimate::screening::ParameterScreen) -> Option<String> {
    let mut why = Vec::new();
    for (side, r) in [("low", &p.low), ("high", &p.high)] {
        if let Err(e) = &r.errors {
            why.push(format!("{side} ({}): {e}", r.value));
        }
    }
    (!why.is_empty()).then(|| why.join("; "))
}

fn table(s: &ParameterScreening, rho: f64, wall_s: f64, threads: usize) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "one-at-a-time screening (Section 4.2.2): each parameter at ±{} of its range, ε of (4.2.2) in % averaged over \
         {} site quantities and both directions",
        s.fraction_of_range,
        s.sites.len()
    );
    let _ = writeln!(
        out,
        "{:>4} {:>3} {:<17} {:<8} {:>11} {:>11} {:>11} {:>9} {:>9}   {:>6} {:>9}",
        "rank", "#", "name", "unit", "nominal", "low", "high", "ε (%)", "RMS (%)", "thesis", "thesis ε"
    );
    for p in s.ranked() {
        let (tr, te) = thesis_screening(p.number)
            .map_or((String::new(), String::new()), |(r, e)| (r.to_string(), format!("{e:.2}")));
        let _ = writeln!(
            out,
            "{:>4} {:>3} {:<17} {:<8} {:>11.5} {:>11.5} {:>11.5} {:>9.3} {:>9.3}   {:>6} {:>9}{}",
            p.rank,
            p.number,
            p.name,
            p.unit,
            p.nominal,
            p.low.value,
            p.high.value,
            p.mean_rms_error,
            p.mean_rms_percent,
            tr,
            te,
            failure(p).map(|f| format!("  failed: {f}")).unwrap_or_default()
        );
    }
    let ours: Vec<String> = s.ranked().iter().take(6).map(|p| p.name.to_string()).collect();
    let thesis: Vec<String> = THESIS_TABLE_4_2
        .iter()
        .take(6)
        .filter_map(|(n, _)| s.parameters.iter().find(|p| p.number == *n).map(|p| p.name.to_string()))
        .collect();
    let common = ours.iter().filter(|n| thesis.contains(n)).count();
    let _ =
        writeln!(out, "Spearman ρ against Table 4.2: {rho:.3} (over the parameters that ran; ties at average ranks)");
    let _ = writeln!(out, "top six: {} | Table 4.2: {} ({common} in common)", ours.join(", "), thesis.join(", "));
    let _ = writeln!(out, "{} model runs in {wall_s:.1} s on {threads} thread(s)", s.runs);
    out
}

fn json(s: &ParameterScreening, rho: f64, wall_s: f64, threads: usize) -> serde_json::Value {
    let sites: Vec<String> = s.sites.iter().map(|x| format!("{} {:?}", x.site, x.quantity).to_lowercase()).collect();
    let rows: Vec<serde_json::Value> = s
        .parameters
        .iter()
        .map(|p| {
            let (tr, te) = thesis_screening(p.number).map_or((None, None), |(r, e)| (Some(r), Some(e)));
            serde_json::json!({
                "number": p.number,
                "name": p.name,
                "unit": p.unit,
                "nominal": p.nominal,
                "low": p.low.value,
                "high": p.high.value,
                "mean_rms_error": finite(p.mean_rms_error),
                "mean_rms_percent": finite(p.mean_rms_percent),
                "rank": p.rank,
                "thesis_rank": tr,
                "thesis_mean_rms_error": te,
                "site_errors": sites.iter().zip(&p.site_errors).map(|(k, v)| (k.clone(), finite(*v))).collect::<serde_json::Map<_, _>>(),
                "failed": failure(p),
            })
        })
        .collect();
    serde_json::json!({
        "method": "one-at-a-time, Section 4.2.2; mean_rms_error = mean eps of (4.2.2) in percent",
        "fraction_of_range": s.fraction_of_range,
        "sites": sites,
        "parameters": rows,
        "spearman_rho": finite(rho),
        "runs": s.runs,
        "threads": threads,
        "wall_s": wall_s,
    })
}

fn finite(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

fn csv(s: &ParameterScreening) -> String {
    let mut out = String::from("number,name,unit,nominal,low,high,mean_eps_4_2_2_percent,mean_rms_percent,rank,thesis_rank,thesis_mean_rms_error");
    for x in &s.sites {
        let _ = write!(out, ",eps_{}_{}_percent", x.site.replace(' ', "_"), format!("{:?}", x.quantity).to_lowercase());
    }
    out.push_str(",failed\n");
    for p in &s.parameters {
        let (tr, te) =
            thesis_screening(p.number).map_or((String::new(), String::new()), |(r, e)| (r.to_string(), e.to_string()));
        let _ = write!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{}",
            p.number,
            p.name,
            p.unit,
            p.nominal,
            p.low.value,
            p.high.value,
            p.mean_rms_error,
            p.mean_rms_percent,
            p.rank,
            tr,
            te
        );
        for e in &p.site_errors {
            let _ = write!(out, ",{e}");
        }
        let _ = writeln!(out, ",\"{}\"", failure(p).unwrap_or_default().replace('"', "'"));
    }
    out
}

/// The features the global analysis reads at each site (the estimation's six, Section 4.5.4) and the sites.
const GLOBAL_SITES: [&str; 2] = ["radial", "carotid"];
/// A feature must reach this total index at some radial feature for the radial pulse to be said to carry it.
const IDENTIFIABLE_TOTAL_INDEX: f64 = 0.05;

fn feature_values(pressure_mmhg: &[f64], dt: f64) -> Vec<f64> {
    match periodic_features(pressure_mmhg, dt, &FeatureOptions::default()) {
        Ok(f) => THESIS_FEATURES.iter().map(|x| x.value(&f).unwrap_or(f64::NAN)).collect(),
        Err(_) => vec![f64::NAN; THESIS_FEATURES.len()],
    }
}

/// The distributed closed loop at one point: the six features at each of [`GLOBAL_SITES`]. A run that has not
/// settled within --beats still gives its last beat (the analysis would lose a whole row of 29 runs to it).
fn global_distributed_run(
    net: &Network,
    physics: &SolverOptions,
    args: &ScreenArgs,
    p: &Parameters,
) -> Result<Vec<f64>, String> {
    let sim = simulation(net, physics, args, p)?;
    let dt = sim.model().options.sample_interval_s;
    let r = sim.run().map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    for site in GLOBAL_SITES {
        let t = r.run.recording.trace(site).ok_or_else(|| format!("the network has no site `{site}`"))?;
        out.extend(feature_values(&t.pressure_mmhg, dt));
    }
    Ok(out)
}

/// The 0-D closed circulation at one point: the six features of its aortic root pulse, read every 1 ms.
fn global_lumped_run(net: &Network, p: &Parameters) -> Result<Vec<f64>, String> {
    let mut m = LumpedModel::new(net, p).map_err(|e| e.to_string())?;
    let options = LumpedOptions { steady_tolerance: 1e-3, max_beats: 200, ..LumpedOptions::default() };
    let r = m.run_to_steady_state(&options).map_err(|e| e.to_string())?;
    let period = 60.0 / p.hr_bpm();
    // The beat is sampled at the solver's step ends; the samples inside the period make one periodic waveform.
    let (times, values): (Vec<f64>, Vec<f64>) = r
        .beat
        .time_s
        .iter()
        .zip(&r.beat.root_pressure_mmhg)
        .filter(|(t, _)| **t < period)
        .map(|(&t, &y)| (t, y))
        .unzip();
    let beat = PeriodicWaveform::new(period, times, values).map_err(|e| format!("the lumped beat: {e}"))?;
    let dt = 1e-3;
    let uniform: Vec<f64> = (0..(period / dt).floor() as usize).map(|j| beat.at(j as f64 * dt)).collect();
    Ok(feature_values(&uniform, dt))
}

/// The sites a command reads, checked before any run: a network without them is refused by name.
fn require_sites(net: &Network, sites: &[&str]) -> Result<()> {
    let have: Vec<String> = net.site_probes().into_iter().map(|p| p.name).collect();
    let missing: Vec<&str> = sites.iter().copied().filter(|s| !have.iter().any(|h| h == s)).collect();
    if !missing.is_empty() {
        bail!(
            "the network has no site named {} (it has: {}); the screening reads the standard case's sites",
            missing.join(", "),
            have.join(", ")
        );
    }
    Ok(())
}

fn run_global(args: ScreenArgs) -> Result<ExitCode> {
    if !(1..=65536).contains(&args.rows) {
        bail!("--rows must lie in 1..=65536, got {}", args.rows);
    }
    if !(1..=256).contains(&args.threads) {
        bail!("--threads must lie in 1..=256, got {}", args.threads);
    }
    if args.bootstrap == 0 {
        bail!("--bootstrap must be at least 1");
    }
    if !(args.span > 0.0 && args.span <= 1.0) {
        bail!("--span must lie in (0, 1] (a fraction of each parameter's range), got {}", args.span);
    }
    let net = args.network.load()?;
    let (nominal, _) = reduced_parameters_from(&net, &args.set, false, args.physics.preset.preset())?;
    let mut physics = SolverOptions::default();
    args.physics.apply(&mut physics, &net)?;
    match args.model {
        GlobalModel::Distributed => require_sites(&net, &GLOBAL_SITES)?,
        // The 0-D model needs a heart and a loop: one run at nominal says so before thousands.
        GlobalModel::Lumped => {
            global_lumped_run(&net, &nominal).map_err(|e| anyhow::anyhow!("the lumped model cannot run: {e}"))?;
        }
    }
    let out = args.out.as_deref().map(OutputSet::prepare).transpose()?;
    let sites: Vec<&str> = match args.model {
        GlobalModel::Distributed => GLOBAL_SITES.to_vec(),
        GlobalModel::Lumped => vec!["aortic root (0-D)"],
    };
    let names: Vec<String> =
        sites.iter().flat_map(|s| THESIS_FEATURES.iter().map(move |f| format!("{s} {}", f.name()))).collect();
    let options = GlobalOptions {
        base_rows: args.rows,
        seed: args.seed,
        span: args.span,
        threads: args.threads,
        sobol: SobolOptions { bootstrap_resamples: args.bootstrap, ..SobolOptions::default() },
        ..GlobalOptions::default()
    };
    let runs = args.rows * (options.parameters.len() + 2);
    let bar = ProgressBar::new(runs as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} {pos}/{len} runs [{elapsed} / eta {eta}]").expect("valid template"),
    );
    let started = Instant::now();
    let g = match args.model {
        GlobalModel::Distributed => global_sensitivity(
            &nominal,
            &names,
            &options,
            |p| global_distributed_run(&net, &physics, &args, p),
            &|| bar.inc(1),
        ),
        GlobalModel::Lumped => {
            global_sensitivity(&nominal, &names, &options, |p| global_lumped_run(&net, p), &|| bar.inc(1))
        }
    };
    bar.finish_and_clear();
    let g = g.context("the global sensitivity cannot be computed")?;
    let wall_s = started.elapsed().as_secs_f64();
    let (carried, not_carried) = identifiability(&g, sites[0]);
    if args.json {
        let v = serde_json::json!({
            "method": "Sobol indices: Saltelli design (Owen-scrambled Sobol' sequence), first order Saltelli 2010, \
                       total Jansen 1999, 95 % bootstrap percentile intervals over the base rows",
            "model": format!("{:?}", args.model).to_lowercase(),
            "base_rows": g.base_rows,
            "span": args.span,
            "runs": g.runs,
            "failed_runs": g.failed_runs,
            "failures": g.failures,
            "wall_s": wall_s,
            "threads": args.threads,
            "parameters": g.parameters,
            "outputs": g.outputs.iter().map(|o| serde_json::json!({
                "output": o.output,
                "indices": match &o.indices {
                    Ok(s) => serde_json::to_value(s).expect("serializable"),
                    Err(e) => serde_json::json!({ "error": e }),
                },
            })).collect::<Vec<_>>(),
            "influential_at": sites[0],
            "influential": carried,
            "not_influential": not_carried,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", global_table(&g, args.span, sites[0], &carried, &not_carried, wall_s, args.threads));
    }
    if let Some(mut out) = out {
        out.write("sobol.csv", global_csv(&g).as_bytes())?;
        // Total indices of the first site's features, parameters in Table 4.1's order, one panel per feature.
        let labels: Vec<String> = options.parameters.iter().map(|p| format!("{:>2} {}", p.number, p.name)).collect();
        let panels: Vec<BarPanel> = g
            .outputs
            .iter()
            .filter(|o| o.output.starts_with(sites[0]))
            .map(|o| BarPanel {
                x_label: format!("ST, {}", o.output.trim_start_matches(sites[0]).trim()),
                values: match &o.indices {
                    Ok(s) => s.total.iter().map(|i| i.estimate.max(0.0)).collect(),
                    Err(_) => vec![f64::NAN; labels.len()],
                },
            })
            .collect();
        let files = bar_chart(
            &out.staging_dir().join("sobol_total"),
            &format!("Total Sobol indices of the {} pulse's features ({} runs)", sites[0], g.runs),
            &labels,
            &panels,
        )?;
        out.staged_plot(&files);
        let inputs = [InputRecord::network(args.network.network.as_deref())?];
        for f in out.commit("screen-global", &command_line(), &inputs)? {
            eprintln!("wrote {}", f.display());
        }
    }
    if g.failed_runs > 0 {
        eprintln!(
            "warning: {} of {} runs failed (their rows are left out of every index): {}",
            g.failed_runs,
            g.runs,
            g.failures.join("; ")
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The parameters whose total index reaches [`IDENTIFIABLE_TOTAL_INDEX`] at some feature of `site`, and the rest.
fn identifiability(g: &GlobalSensitivity, site: &str) -> (Vec<&'static str>, Vec<&'static str>) {
    let at_site: Vec<&SobolIndices> =
        g.outputs.iter().filter(|o| o.output.starts_with(site)).filter_map(|o| o.indices.as_ref().ok()).collect();
    let carried = |k: usize| at_site.iter().any(|s| s.total[k].estimate >= IDENTIFIABLE_TOTAL_INDEX);
    let (mut yes, mut no) = (Vec::new(), Vec::new());
    for (k, &name) in g.parameters.iter().enumerate() {
        if carried(k) {
            yes.push(name)
        } else {
            no.push(name)
        }
    }
    (yes, no)
}

fn global_table(
    g: &GlobalSensitivity,
    span: f64,
    site: &str,
    carried: &[&str],
    not_carried: &[&str],
    wall_s: f64,
    threads: usize,
) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "global sensitivity: first-order S and total ST Sobol indices with 95 % bootstrap intervals, every parameter \
         uniform over {} of its Table 4.1 range; parameters with ST ≥ 0.02 shown",
        if span >= 1.0 { "the whole".to_string() } else { format!("{span} (around nominal)") }
    );
    for o in &g.outputs {
        match &o.indices {
            Err(e) => {
                let _ = writeln!(out, "\n{}: no indices ({e})", o.output);
            }
            Ok(s) => {
                let _ = writeln!(
                    out,
                    "\n{} (variance {:.4e}, {} of {} rows used)",
                    o.output,
                    s.variance,
                    s.rows_used,
                    s.rows_used + s.rows_dropped
                );
                let mut order: Vec<usize> = (0..g.parameters.len()).collect();
                order.sort_by(|&a, &b| s.total[b].estimate.total_cmp(&s.total[a].estimate));
                for k in order.into_iter().filter(|&k| s.total[k].estimate >= 0.02) {
                    let (f, t) = (s.first_order[k], s.total[k]);
                    let _ = writeln!(
                        out,
                        "  {:<17} S {:>6.3} [{:>6.3}, {:>6.3}]   ST {:>6.3} [{:>6.3}, {:>6.3}]",
                        g.parameters[k], f.estimate, f.lo, f.hi, t.estimate, t.lo, t.hi
                    );
                }
            }
        }
    }
    let _ = writeln!(
        out,
        "\nthe {site} pulse's features carry (ST ≥ {IDENTIFIABLE_TOTAL_INDEX} at some feature): {}",
        carried.join(", ")
    );
    let _ = writeln!(
        out,
        "and cannot identify (ST < {IDENTIFIABLE_TOTAL_INDEX} at every feature): {}",
        not_carried.join(", ")
    );
    let _ = writeln!(
        out,
        "{} model runs ({} failed) in {wall_s:.1} s on {threads} thread(s); the bootstrap intervals treat the \
         Sobol' rows as independent and are conservative (about 7× the actual error on the Ishigami test)",
        g.runs, g.failed_runs
    );
    out
}

fn global_csv(g: &GlobalSensitivity) -> String {
    let mut out =
        String::from("output,parameter,first_order,first_order_lo,first_order_hi,total,total_lo,total_hi,rows_used\n");
    for o in &g.outputs {
        if let Ok(s) = &o.indices {
            for (k, name) in g.parameters.iter().enumerate() {
                let (f, t) = (s.first_order[k], s.total[k]);
                let _ = writeln!(
                    out,
                    "{},{name},{},{},{},{},{},{},{}",
                    o.output, f.estimate, f.lo, f.hi, t.estimate, t.lo, t.hi, s.rows_used
                );
            }
        }
    }
    out
}
