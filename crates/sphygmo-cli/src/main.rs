//! `sphygmo`: the command-line edge of the library. Parsing arguments, reading and writing files, printing and
//! plotting live here; the physics lives in the `sphygmo` library and never prints.

mod analyze_cmd;
mod bench_cmd;
mod benchmark_cmd;
mod compare_cmd;
mod estimate_cmd;
mod file_args;
mod holdout_cmd;
mod import_cmd;
mod library_cmd;
mod lumped_cmd;
mod network_cmd;
mod output;
mod plot;
mod report;
mod screen_cmd;
mod selftest_cmd;
mod simulate_cmd;
mod space_cmd;
mod verify_cmd;
mod waveform_csv;

use clap::{Parser, Subcommand};
use std::io::Write as _;
use std::process::ExitCode;

/// Simulate the human arterial circulation (Ozawa 1996 model) and read its hemodynamic state from the pulse.
///
/// Units at this edge are clinical: mmHg, ml, ml/s, L/min, bpm, PRU (mmHg·s/ml), ml/mmHg, mmHg/ml; lengths in cm,
/// areas in cm², wave speeds in cm/s. Inside, everything is CGS.
#[derive(Parser)]
#[command(name = "sphygmo", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect, check and export network descriptions (TOML).
    #[command(subcommand)]
    Network(network_cmd::NetworkCommand),
    /// Run the model to its periodic steady state and report pressures (mmHg), flows (ml/s), cardiac output
    /// (L/min), volumes (ml); optionally write waveforms.csv, summary.json and plots.
    Simulate(simulate_cmd::SimulateArgs),
    /// The performance figures, one single-threaded run after another: the standard case to its periodic state
    /// against a quarter-step reference (wall s, node updates per s, largest site pressure difference in mmHg),
    /// 16 library runs (s per run), ADAN56 (s per cycle) and direct against recursive memory sums (`--sections`).
    Bench(bench_cmd::BenchArgs),
    /// Check the model against theory and published values (Green's law, reflection at junctions and terminals,
    /// Wolf's and Pedley's junction losses, wave speed, Womersley flow, the Kelvin-Voigt wall, the creep wall's
    /// dispersion c(f) and attenuation α(f), grid convergence of the interior scheme and of the whole standard case,
    /// conservation, Table 3.4); exit 1 if any case fails.
    Verify(verify_cmd::VerifyArgs),
    /// Import another tool's network description: `import openbf FILE.yaml` writes sphygmo's TOML.
    #[command(subcommand)]
    Import(import_cmd::ImportCommand),
    /// The field's benchmarks: Boileau et al. 2015 B2–B4 against the 3-D reference (`benchmark boileau`), or any
    /// openBF configuration run to its periodic state with wall time per cycle (`benchmark run FILE.yaml`).
    #[command(subcommand)]
    Benchmark(benchmark_cmd::BenchmarkCommand),
    /// Analyse waveform CSVs: input impedance, wave separation, pulse wave velocity, pulse features.
    #[command(subcommand)]
    Analyze(analyze_cmd::AnalyzeCommand),
    /// The whole circulation in 0-D (closed, or the reduced form of Section 4.3) to its steady state, then
    /// optionally on in time with resistance steps and the baroreflex; pressures in mmHg, flows in ml/s and L/min,
    /// resistance in PRU.
    Lumped(lumped_cmd::LumpedArgs),
    /// The physiological parameter space (Section 4.4): a grid over HR (bpm), Elv,max (mmHg/ml), EDV (ml), Ω (%),
    /// CVP (mmHg) and SVR (PRU), each point run in the reduced lumped model, the points with physiological MAP
    /// (mmHg) and CO (ml/s) kept.
    Space(space_cmd::SpaceArgs),
    /// The library of runs (Section 4.4): the reduced distributed model at every kept point of the space, one
    /// steady beat of pressure (mmHg) and its features per site (`library build`, resumable; `library show`).
    #[command(subcommand)]
    Library(library_cmd::LibraryCommand),
    /// Estimate the six parameters (HR bpm, Elv,max mmHg/ml, EDV ml, Ω %, CVP mmHg, SVR PRU) of a measured
    /// pressure pulse (mmHg) from a library's surrogates (Section 4.5.3); any of them may be fixed.
    Estimate(estimate_cmd::EstimateArgs),
    /// The estimation's self-test (Section 4.5.4): the thesis's 19 cases or N random physiological points,
    /// simulated, estimated, and scored as |estimated − true| / range against the thesis's Tables 4.12–4.14.
    Selftest(selftest_cmd::SelftestArgs),
    /// The one-at-a-time screening of Table 4.1's 27 parameters (Section 4.2.2): each at ±0.1 of its range, the
    /// change of eight site waveforms by (4.2.2) (in %), ranked beside the thesis's Table 4.2 with Spearman's ρ;
    /// `--json`, `--out DIR` (CSV and bar charts).
    Screen(screen_cmd::ScreenArgs),
    /// Two runs of `simulate --out` side by side (`--run A --run B`, or `compare A B`): CO (L/min), SV (ml), EF, HR
    /// (bpm), LV volumes (ml), every common site's pressures (mmHg) and mean flow (ml/s), PWV (m/s) and the waveform
    /// markers, with B − A and the relative difference; `--plot DIR` overlays each site's pressure and flow;
    /// `--json`.
    Compare(compare_cmd::CompareArgs),
}

/// Standard output that cannot be written (a closed pipe, a full disk) makes `print!` panic. That is not a bug to
/// report with a backtrace but an ordinary condition: a closed pipe (`sphygmo … | head`) ends the program quietly,
/// as other command-line tools do (exit 141, 128 + SIGPIPE); any other failure is reported as an error (exit 1).
/// Every other panic keeps the default report.
fn install_stdout_failure_hook() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to stdout") {
            if message.contains("Broken pipe") {
                std::process::exit(141);
            }
            let _ =
                writeln!(std::io::stderr(), "error: cannot write to standard output: {message}; nothing more was done");
            std::process::exit(1);
        }
        default(info);
    }));
}

fn main() -> ExitCode {
    install_stdout_failure_hook();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Network(cmd) => network_cmd::run(cmd),
        Command::Simulate(args) => simulate_cmd::run(args),
        Command::Bench(args) => bench_cmd::run_bench(args),
        Command::Verify(args) => verify_cmd::run(args),
        Command::Analyze(cmd) => analyze_cmd::run(cmd),
        Command::Lumped(args) => lumped_cmd::run(args),
        Command::Space(args) => space_cmd::run(args),
        Command::Library(cmd) => library_cmd::run(cmd),
        Command::Estimate(args) => estimate_cmd::run(args),
        Command::Selftest(args) => selftest_cmd::run(args),
        Command::Compare(args) => compare_cmd::run(args),
        Command::Screen(args) => screen_cmd::run(args),
        Command::Import(cmd) => import_cmd::run(cmd),
        Command::Benchmark(cmd) => benchmark_cmd::run(cmd),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
