//! `sphygmo bench`: the cost of the memory terms. The standard case, fully damped (Zielke friction, viscoelastic
//! walls), run for the same number of beats from the same initial state with the thesis's direct history sums over
//! their converged windows and with the recursive sums of exponentials, in one process; the two runs' wall times,
//! their ratio, and how far their site pressures differ over the last beat.

use crate::simulate_cmd::flag_error;
use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use sphygmo::solver::{MemoryKind, RunResult};
use sphygmo::{Network, Simulation};
use std::process::ExitCode;

#[derive(Args)]
pub struct BenchArgs {
    /// Beats each run takes (both from the same initial state).
    #[arg(long, default_value_t = 3)]
    pub beats: usize,
    /// Longest history window of the direct sums (s); each node's friction window is min(this, 0.25·ρR0²/μ), the
    /// creep window min(this, 3.6·τ2), which converge the sums to about 1e-3.
    #[arg(long, default_value_t = 12.0, value_name = "SECONDS")]
    pub window: f64,
    /// The direct sums keep every k-th step, as the thesis did ("every 2 or 3 time steps"); 1 keeps all (about 3
    /// minutes a beat on this machine, and the reference to the fits' accuracy).
    #[arg(long, default_value_t = 3, value_name = "K")]
    pub stride: usize,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

struct Timed {
    result: RunResult,
    seconds: f64,
}

fn run(memory: MemoryKind, beats: usize) -> Result<Timed> {
    let net = Network::standard();
    // Exactly `beats` beats: the steady-state test cannot stop a run before its least number of beats.
    let sim = Simulation::builder(&net)
        .memory(memory)
        .beats(beats)
        .min_beats(beats)
        .build()
        .map_err(|e| anyhow!(flag_error(&e)))?;
    let outcome = sim.run().context("the benchmark run stopped")?;
    Ok(Timed { seconds: outcome.summary.wall_seconds, result: outcome.run })
}

pub fn run_bench(args: BenchArgs) -> Result<ExitCode> {
    if args.beats == 0 {
        bail!("--beats must be at least 1");
    }
    if !(args.window > 0.0 && args.window <= 120.0) || args.stride == 0 {
        bail!("--window must lie in (0, 120] s and --stride be at least 1");
    }
    if !args.json {
        eprintln!("running {} beats with direct history sums (this is the slow one)…", args.beats);
    }
    let direct = run(MemoryKind::Direct { window_s: args.window, stride: args.stride }, args.beats)?;
    if !args.json {
        eprintln!("running {} beats with recursive sums…", args.beats);
    }
    let recursive = run(MemoryKind::Recursive, args.beats)?;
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
    let nodes = recursive.result.nodes as f64;
    let rate = |t: &Timed| nodes * t.result.steps as f64 / t.seconds;
    let ratio = direct.seconds / recursive.seconds;
    if args.json {
        let v = serde_json::json!({
            "beats": args.beats,
            "nodes": recursive.result.nodes,
            "steps": recursive.result.steps,
            "direct_seconds": direct.seconds,
            "recursive_seconds": recursive.seconds,
            "ratio": ratio,
            "node_updates_per_second": rate(&recursive),
            "direct_node_updates_per_second": rate(&direct),
            "max_pressure_difference_mmhg": max_diff,
            "window_s": args.window,
            "stride": args.stride,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "standard case, Zielke friction and viscoelastic walls, {} beats, {} nodes, {} steps",
            args.beats, nodes, recursive.result.steps
        );
        println!("{:<38} {:>10} {:>22}", "memory terms", "wall (s)", "node updates per s");
        println!(
            "{:<38} {:>10.2} {:>22.3e}",
            format!("direct sums (window ≤ {} s, stride {})", args.window, args.stride),
            direct.seconds,
            rate(&direct)
        );
        println!("{:<38} {:>10.3} {:>22.3e}", "recursive sums of exponentials", recursive.seconds, rate(&recursive));
        println!("ratio direct/recursive: {ratio:.1}");
        println!(
            "largest difference of the site pressures over the last beat: {max_diff:.4} mmHg (at the {worst_site})"
        );
    }
    Ok(ExitCode::SUCCESS)
}
