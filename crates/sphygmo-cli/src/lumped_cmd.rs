//! `sphygmo lumped`: the whole circulation in 0-D (closed, or Section 4.3's reduced form) run to its steady state,
//! then optionally on in time with steps of the peripheral resistance and the baroreflex of Section 2.5.

use crate::network_cmd::NetworkArg;
use crate::output::{command_line, InputRecord, OutputSet};
use crate::plot::{line_plot, Panel, Series};
use crate::simulate_cmd::parameters_from;
use anyhow::{bail, Context, Result};
use clap::Args;
use sphygmo::solver::{
    Baroreflex, BaroreflexParams, BeatSummary, Circulation, LumpedModel, LumpedOptions, LumpedResult, SvrStep,
};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Args)]
pub struct LumpedArgs {
    #[command(flatten)]
    pub network: NetworkArg,
    /// Set a parameter, NAME=VALUE in clinical units (repeatable); `simulate --list-params` lists names, units and
    /// ranges.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Section 4.3's reduced circulation: the ventricle starts every beat filled to this end-diastolic volume (ml)
    /// and the arteries drain to the constant venous pressure `pv` (mmHg); default: the closed circulation.
    #[arg(long, value_name = "ML")]
    pub reduced_edv: Option<f64>,
    /// Turn the baroreflex on after the steady state (Table 2.1 gains; heart rate, contractility, resistance,
    /// venous zero-pressure volume).
    #[arg(long)]
    pub baroreflex: bool,
    /// Baroreflex set point (mmHg); default: the steady state's mean aortic root pressure, so that the reflex starts
    /// at rest.
    #[arg(long, value_name = "MMHG")]
    pub set_point: Option<f64>,
    /// Step the peripheral resistance by PERCENT at TIME seconds after the steady state, PERCENT%@TIMEs (e.g.
    /// -30%@10s); it takes effect at the first beat that starts at or after TIME; repeatable.
    #[arg(long = "step-svr", value_name = "PERCENT%@TIMEs", allow_hyphen_values = true)]
    pub step_svr: Vec<String>,
    /// Seconds to run on after the steady state (whole beats); default 60 s with --baroreflex or --step-svr.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Largest integration step (ms); 0.01 to 2.
    #[arg(long, default_value_t = 0.5, value_name = "MS")]
    pub step_ms: f64,
    /// Write steady_beat.csv (time s; pressures mmHg, LV volume ml, valve flow ml/s) and, after a transient,
    /// transient.csv (one row per beat: start s, HR bpm, MAP/systolic/diastolic mmHg, CO L/min, SV ml, Elv,max
    /// mmHg/ml, SVR PRU, venous zero-pressure volume change ml) into this folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also write PNG and SVG plots of the steady beat and the transient (needs --out).
    #[arg(long)]
    pub plot: bool,
    /// Accept a steady state that was not reached within the beat limit: report and write it marked as not
    /// converged, exit 0. Without it such a run writes nothing and exits with code 3.
    #[arg(long)]
    pub allow_unconverged: bool,
}

/// `-30%@10s` → factor 0.7 at 10 s.
pub fn parse_step(spec: &str) -> Result<SvrStep> {
    let (pct, time) = spec.split_once('@').with_context(|| format!("--step-svr `{spec}` is not PERCENT%@TIMEs"))?;
    let pct = pct.trim().strip_suffix('%').with_context(|| format!("--step-svr `{spec}`: the change needs a %"))?;
    let pct: f64 = pct.trim().parse().with_context(|| format!("--step-svr `{spec}`: `{pct}` is not a number"))?;
    let time = time.trim();
    let time = time.strip_suffix('s').unwrap_or(time);
    let time: f64 = time.trim().parse().with_context(|| format!("--step-svr `{spec}`: `{time}` is not a time in s"))?;
    if !(pct.is_finite() && pct > -100.0) {
        bail!("--step-svr `{spec}`: the change must be above -100 %");
    }
    if !(time.is_finite() && time >= 0.0) {
        bail!("--step-svr `{spec}`: the time must be 0 s or later");
    }
    Ok(SvrStep { time_s: time, factor: 1.0 + pct / 100.0 })
}

fn steady_text(m: &LumpedModel, r: &LumpedResult, wall: f64) -> String {
    let s = &r.summary;
    let (zc, rs, c) = m.windkessel();
    let mut t = String::new();
    let kind = match m.circulation() {
        Circulation::Closed => "closed circulation".to_string(),
        Circulation::Reduced { edv_ml } => format!("reduced circulation (EDV {edv_ml} ml, constant venous pressure)"),
    };
    let _ = writeln!(
        t,
        "lumped model, {kind}: {} after {} beats ({:.2} ms wall); last beat-to-beat change {:.2e} of pulse pressure",
        if r.converged { "steady state" } else { "NOT CONVERGED" },
        r.beats,
        1e3 * wall,
        r.last_change
    );
    let _ = writeln!(t, "windkessel: Zc {zc:.4} PRU, R {rs:.4} PRU, C {c:.3} ml/mmHg");
    let _ = writeln!(
        t,
        "heart rate {:.1} bpm, cardiac output {:.3} L/min ({:.2} ml/s), stroke volume {:.2} ml",
        s.heart_rate_bpm, s.cardiac_output_l_min, s.cardiac_output_ml_s, s.stroke_volume_ml
    );
    let _ = writeln!(
        t,
        "aortic root {:.1}/{:.1} mmHg, mean {:.2} mmHg; LV EDV {:.1} ml, ESV {:.1} ml, peak {:.1} mmHg; mean venous \
         {:.2} mmHg",
        s.systolic_mmhg,
        s.diastolic_mmhg,
        s.map_mmhg,
        s.edv_ml,
        s.esv_ml,
        s.lv_peak_pressure_mmhg,
        s.mean_venous_pressure_mmhg
    );
    if matches!(m.circulation(), Circulation::Closed) {
        let _ = writeln!(t, "blood volume drift {:+.2e} ml", r.volume_drift_ml);
    }
    t
}

fn beat_csv(r: &LumpedResult) -> String {
    let b = &r.beat;
    let mut out = String::from(
        "time_s,root_pressure_mmhg,arterial_pressure_mmhg,lv_pressure_mmhg,lv_volume_ml,aortic_valve_flow_ml_s,\
         venous_pressure_mmhg\n",
    );
    for k in 0..b.time_s.len() {
        let _ = writeln!(
            out,
            "{:.5},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
            b.time_s[k],
            b.root_pressure_mmhg[k],
            b.arterial_pressure_mmhg[k],
            b.lv_pressure_mmhg[k],
            b.lv_volume_ml[k],
            b.valve_flow_ml_s[k],
            b.venous_pressure_mmhg[k]
        );
    }
    out
}

fn transient_csv(beats: &[BeatSummary]) -> String {
    let mut out = String::from(
        "start_s,heart_rate_bpm,map_mmhg,systolic_mmhg,diastolic_mmhg,cardiac_output_l_min,stroke_volume_ml,\
         elv_max_mmhg_ml,erv_max_mmhg_ml,svr_pru,venous_unstressed_change_ml\n",
    );
    for b in beats {
        let _ = writeln!(
            out,
            "{:.4},{:.3},{:.3},{:.3},{:.3},{:.4},{:.3},{:.4},{:.4},{:.5},{:.3}",
            b.start_s,
            b.heart_rate_bpm,
            b.map_mmhg,
            b.systolic_mmhg,
            b.diastolic_mmhg,
            b.cardiac_output_l_min,
            b.stroke_volume_ml,
            b.elv_max_mmhg_ml,
            b.erv_max_mmhg_ml,
            b.svr_pru,
            b.venous_unstressed_change_ml
        );
    }
    out
}

/// Longest transient (s): an hour of beats is far beyond the reflex's slowest time constant (30 s), and keeps the
/// beat-by-beat record (a few hundred bytes a beat) small.
const MAX_DURATION_S: f64 = 3600.0;

pub fn run(args: LumpedArgs) -> Result<ExitCode> {
    if args.plot && args.out.is_none() {
        bail!("--plot needs --out DIR to write the plots into");
    }
    // Below 0.01 ms a 60 s transient would take millions of steps for no accuracy gained (the RK4 loop is
    // converged to round-off at 0.5 ms); above 2 ms the stiff right heart and its valves make it diverge.
    if !(args.step_ms >= 0.01 && args.step_ms <= 2.0) {
        bail!("--step-ms must lie in [0.01, 2] ms, got {}", args.step_ms);
    }
    let steps: Vec<SvrStep> = args.step_svr.iter().map(|s| parse_step(s)).collect::<Result<_>>()?;
    let duration = match args.duration {
        Some(d) if !(d.is_finite() && d > 0.0 && d <= MAX_DURATION_S) => {
            bail!("--duration must lie in (0, {MAX_DURATION_S}] s (an hour of beats), got {d}")
        }
        Some(d) => Some(d),
        None if args.baroreflex || !steps.is_empty() => Some(60.0),
        None => None,
    };
    if args.set_point.is_some() && !args.baroreflex {
        bail!("--set-point needs --baroreflex");
    }
    if let Some(p) = args.set_point.filter(|p| !(20.0..=200.0).contains(p)) {
        bail!("--set-point must lie in [20, 200] mmHg, got {p}");
    }
    if let Some(d) = duration {
        if let Some(s) = steps.iter().find(|s| s.time_s >= d) {
            bail!("--step-svr at {} s falls after the end of the {d} s run", s.time_s);
        }
    }
    let net = args.network.load()?;
    let params = parameters_from(&net, &args.set)?;
    let mut out = args.out.as_deref().map(OutputSet::prepare).transpose()?;
    let mut model = match args.reduced_edv {
        Some(edv) => LumpedModel::reduced(&net, &params, edv).context("--reduced-edv")?,
        None => LumpedModel::new(&net, &params)?,
    };
    // Before a transient, settle the steady state tightly, so that the reflex starts at rest and what follows is
    // the response to the steps alone.
    let opts = if duration.is_some() {
        LumpedOptions { max_step_s: 1e-3 * args.step_ms, steady_tolerance: 1e-9, max_beats: 2000, ..Default::default() }
    } else {
        LumpedOptions { max_step_s: 1e-3 * args.step_ms, ..Default::default() }
    };
    let started = Instant::now();
    let steady = model.run_to_steady_state(&opts).context("the lumped model stopped")?;
    let wall = started.elapsed().as_secs_f64();
    print!("{}", steady_text(&model, &steady, wall));
    if let Some(what) = steady.implausibility() {
        bail!("the lumped model's steady state is physically implausible: {what}; nothing was written");
    }
    if !steady.converged && !args.allow_unconverged {
        eprintln!(
            "error: no periodic steady state after {} beats (last beat-to-beat change {:.2e} of pulse pressure). \
             Nothing was written; pass --allow-unconverged to keep this beat (marked as not converged)",
            steady.beats, steady.last_change
        );
        return Ok(ExitCode::from(crate::simulate_cmd::EXIT_NOT_CONVERGED));
    }

    let mut transient = Vec::new();
    if let Some(d) = duration {
        let mut reflex = if args.baroreflex {
            let set_point = args.set_point.unwrap_or(steady.summary.map_mmhg);
            Some(Baroreflex::new(BaroreflexParams::davis(set_point), model.reflex_baseline())?)
        } else {
            None
        };
        if let Some(r) = &reflex {
            println!(
                "baroreflex on: set point {:.2} mmHg, error 18·atan((P − Pset)/18) of each beat's mean root pressure",
                r.params().set_point_mmhg
            );
        }
        println!(
            "{:>7} {:>7} {:>9} {:>9} {:>9} {:>10} {:>9}",
            "t s", "HR bpm", "MAP mmHg", "CO L/min", "SV ml", "Elv mmHg/ml", "SVR PRU"
        );
        let mut next_print = 0.0;
        let mut print_row = |b: &BeatSummary| {
            if b.start_s + 1e-9 >= next_print {
                println!(
                    "{:>7.2} {:>7.1} {:>9.2} {:>9.3} {:>9.2} {:>10.3} {:>9.4}",
                    b.start_s,
                    b.heart_rate_bpm,
                    b.map_mmhg,
                    b.cardiac_output_l_min,
                    b.stroke_volume_ml,
                    b.elv_max_mmhg_ml,
                    b.svr_pru
                );
                next_print = b.start_s.floor() + 1.0;
            }
        };
        transient = model
            .run_transient(d, opts.max_step_s, &steps, reflex.as_mut(), &mut print_row)
            .context("the lumped model stopped")?;
        if let Some(what) = transient.iter().find_map(|b| b.implausibility()) {
            bail!("the transient became physically implausible: {what}; nothing was written");
        }
    }

    if let Some(mut set) = out.take() {
        set.write("steady_beat.csv", beat_csv(&steady).as_bytes())?;
        if !transient.is_empty() {
            set.write("transient.csv", transient_csv(&transient).as_bytes())?;
        }
        if args.plot {
            let dir = set.staging_dir().to_path_buf();
            let b = &steady.beat;
            let [png, svg] = line_plot(
                &dir.join("steady_beat"),
                "lumped model: one steady beat",
                "time from the start of systole (s)",
                &[
                    Panel::new(
                        "pressure (mmHg)",
                        vec![
                            Series::line("aortic root", b.time_s.clone(), b.root_pressure_mmhg.clone()),
                            Series::line("left ventricle", b.time_s.clone(), b.lv_pressure_mmhg.clone()),
                            Series::line("venous", b.time_s.clone(), b.venous_pressure_mmhg.clone()),
                        ],
                    ),
                    Panel::new(
                        "LV volume (ml)",
                        vec![Series::line("LV volume", b.time_s.clone(), b.lv_volume_ml.clone())],
                    ),
                    Panel::new(
                        "aortic valve flow (ml/s)",
                        vec![Series::line("valve flow", b.time_s.clone(), b.valve_flow_ml_s.clone())],
                    ),
                ],
            )?;
            set.staged_plot(&[png, svg]);
            if !transient.is_empty() {
                let t: Vec<f64> = transient.iter().map(|b| b.start_s).collect();
                let col = |f: fn(&BeatSummary) -> f64| transient.iter().map(f).collect::<Vec<f64>>();
                let [png, svg] = line_plot(
                    &dir.join("transient"),
                    "lumped model: beat by beat",
                    "time after the steady state (s)",
                    &[
                        Panel::new("heart rate (bpm)", vec![Series::line("HR", t.clone(), col(|b| b.heart_rate_bpm))]),
                        Panel::new(
                            "mean root pressure (mmHg)",
                            vec![Series::line("MAP", t.clone(), col(|b| b.map_mmhg))],
                        ),
                        Panel::new(
                            "LV Emax (mmHg/ml)",
                            vec![Series::line("Elv,max", t.clone(), col(|b| b.elv_max_mmhg_ml))],
                        ),
                        Panel::new("SVR (PRU)", vec![Series::line("SVR", t, col(|b| b.svr_pru))]),
                    ],
                )?;
                set.staged_plot(&[png, svg]);
            }
        }
        let dir = set.dir().to_path_buf();
        let written =
            set.commit("lumped", &command_line(), &[InputRecord::network(args.network.network.as_deref())?])?;
        let names: Vec<String> =
            written.iter().filter_map(|p| p.file_name()).map(|n| n.to_string_lossy().into()).collect();
        println!("wrote into {}: {} and {}", dir.display(), names.join(", "), crate::output::MANIFEST);
    }
    Ok(ExitCode::SUCCESS)
}
