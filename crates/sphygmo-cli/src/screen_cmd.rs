//! `sphygmo screen`: the one-at-a-time screening of Table 4.1's 27 parameters (Section 4.2.2), ranked and printed
//! beside the thesis's Table 4.2 with the rank correlation between the two; `--global` adds Sobol indices.

use crate::network_cmd::NetworkArg;
use crate::output::{command_line, InputRecord, OutputSet};
use crate::plot::{bar_chart, BarPanel};
use crate::simulate_cmd::{flag_error, reduced_parameters_from, PhysicsArgs};
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use sphygmo::estimate::screening::{
    screen_parameters, screened_waveforms, spearman, thesis_screening, ParameterScreening, ScreenedWaveforms,
    ScreeningOptions, THESIS_SCREENING_SITES, THESIS_TABLE_4_2,
};
use sphygmo::network::Network;
use sphygmo::solver::{Parameters, SolverOptions};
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
    /// screening beside Table 4.2) here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// One model run of the screening: the closed circulation to its periodic state, its eight waveforms.
fn screened_run(
    net: &Network,
    physics: &SolverOptions,
    args: &ScreenArgs,
    p: &Parameters,
) -> Result<ScreenedWaveforms, String> {
    let sim = Simulation::builder(net)
        .parameters(p.clone())
        .friction(physics.friction)
        .wall(physics.wall)
        .creep_reference(physics.creep_reference)
        .memory(physics.memory)
        .cfl(args.cfl)
        .beats(args.beats)
        .tolerance(args.tolerance)
        .build()
        .map_err(|e| flag_error(&e))?;
    let dt = sim.model().options.sample_interval_s;
    let r = sim.run().map_err(|e| e.to_string())?;
    if !r.run.converged {
        return Err(format!("no periodic state within {} beats", args.beats));
    }
    screened_waveforms(&r.run.recording, dt, &THESIS_SCREENING_SITES)
}

pub fn run(args: ScreenArgs) -> Result<ExitCode> {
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
