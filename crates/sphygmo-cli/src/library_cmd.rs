//! `sphygmo library`: build the library of runs of Section 4.4 (the reduced distributed model at every kept point
//! of the screened space) into a folder, resumably and, for a cluster, in shards; merge shards; summarize one.
//!
//! The folder (`library.json`, `runs/point-IIII.json`, `library.parquet`, the `.lock`) is `sphygmo-store`'s, which
//! documents its format and guarantees (atomic writes, resume, the lock, corrupt-run handling, merging); the header
//! and the runs are defined in `sphygmo::estimate::library`. This module parses the arguments, shows progress and
//! prints what the store returns.

use crate::file_args::LibraryDirArg;
use crate::network_cmd::NetworkArg;
use crate::output::{command_line, sha256_hex, update_manifest, InputRecord};
use crate::simulate_cmd::PhysicsArgs;
use crate::space_cmd::{round_sig, ScreenedSpaceArgs};
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sphygmo::estimate::holdout::holdout_discrepancy;
use sphygmo::estimate::inversion::Feature;
use sphygmo::estimate::inversion::Surrogates;
use sphygmo::estimate::library::{
    plan, Library, LibraryHeader, LibraryPhysics, LibraryPoint, LibraryRun, OthersPerturbation,
};
use sphygmo::estimate::{Axis, SpacePreset};
use sphygmo::network::Network;
use sphygmo::solver::SolverOptions;
use sphygmo_store::{LibraryDir, Shard, TableStatus, HEADER_FILE, TABLE_FILE};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

#[derive(Subcommand)]
pub enum LibraryCommand {
    /// Run the reduced distributed model (Section 4.3) at every point of the screened space (Section 4.4) and keep
    /// one steady beat of pressure (mmHg) and its features at each site; resumable; with --shard K/N, one shard.
    Build(BuildArgs),
    /// Merge library folders (the shards of one library) into a new whole library: run files copied byte for
    /// byte, the Parquet table written; fails (after writing) if points are missing, unless --partial.
    Merge(MergeArgs),
    /// Measure the library's model discrepancy (issue #16): K hold-out cases of the full closed-loop model with the
    /// other parameters perturbed, no noise; per feature and site, the RMS relative residual between the simulated
    /// features and the surrogates' prediction at the true parameters. Written to DIR/discrepancy.json (whole,
    /// versioned, with the library's identity so that a stale one is detected).
    Calibrate(CalibrateArgs),
    /// Summarize a library: its physics, points, finished, failed, missing and unreadable runs, run times, sites,
    /// network content hash, shard, and whether its Parquet table is current.
    Show {
        #[command(flatten)]
        library: LibraryDirArg,
    },
}

#[derive(Args)]
pub struct BuildArgs {
    #[command(flatten)]
    pub network: NetworkArg,
    /// The library directory (created; an existing library there is resumed if it was built with the same options).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Runs at a time (std threads); each run is single-threaded.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub threads: usize,
    /// Run at most K of the points not yet run (in grid order), e.g. to time a few runs; the library keeps all the
    /// points, and a later build runs the rest.
    #[arg(long, value_name = "K")]
    pub limit: Option<usize>,
    /// Build only shard K of N (1-based) into --out: the points at positions K-1, K-1+N, ... of the library's
    /// point list (strided, so that every shard gets the same mix of slow and fast runs). Merge the N folders with
    /// `sphygmo library merge`. For a Slurm array job: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT with
    /// --array=1-N.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    #[command(flatten)]
    pub physics: PhysicsArgs,
    /// Fraction of the Courant limit used for the time step.
    #[arg(long, default_value_t = 0.9)]
    pub cfl: f64,
    /// Steady state: RMS beat-to-beat change of the aortic root pressure, as a fraction of pulse pressure.
    #[arg(long, default_value_t = 0.001)]
    pub tolerance: f64,
    /// Most beats per run.
    #[arg(long, default_value_t = 40)]
    pub beats: usize,
    /// The screened space (as `sphygmo space`; the screening uses the reduced lumped model).
    #[command(flatten)]
    pub screened: ScreenedSpaceArgs,
    /// Run every point with the other (non-estimated) parameters of Table 4.1 each multiplied by a factor uniform
    /// in [1 − F, 1 + F] (clamped into their allowed ranges; the thesis's Tables 4.15–4.17 protocol), drawn from
    /// --perturb-seed and the point's grid index, so that the surrogates carry the spread the unknown arteries
    /// cause. Recorded in the library's header.
    #[arg(long, value_name = "F", value_parser = crate::selftest_cmd::parse_fraction)]
    pub perturb_others: Option<f64>,
    /// Seed of --perturb-others.
    #[arg(long, default_value_t = 1, value_name = "S", requires = "perturb_others")]
    pub perturb_seed: u64,
}

impl BuildArgs {
    /// The physics of the library these arguments build on `net`: the run control given, the description's or the
    /// flags' friction and wall.
    pub(crate) fn library_physics(&self, net: &Network) -> Result<LibraryPhysics> {
        let mut options = SolverOptions {
            cfl: self.cfl,
            steady_tolerance: self.tolerance,
            max_beats: self.beats,
            ..Default::default()
        };
        self.physics.apply(&mut options, net)?;
        Ok(LibraryPhysics::from_options(&options)?)
    }
}

#[derive(Args)]
pub struct CalibrateArgs {
    /// The library directory (only discrepancy.json is written into it).
    #[arg(long, value_name = "DIR")]
    pub library: PathBuf,
    #[command(flatten)]
    pub network: NetworkArg,
    /// Hold-out cases (full closed-loop runs).
    #[arg(long, default_value_t = 20, value_name = "K")]
    pub cases: usize,
    /// The other parameters' perturbation, each ×U[1 − F, 1 + F] (as `selftest --perturb-others`).
    #[arg(long, default_value_t = 0.15, value_name = "F", value_parser = crate::selftest_cmd::parse_fraction)]
    pub perturb_others: f64,
    /// Seed of the cases.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Sites whose surrogates are calibrated (repeatable; default radial).
    #[arg(long = "site", value_name = "SITE")]
    pub sites: Vec<String>,
    /// Cases run at a time (a rayon pool); each run is single-threaded.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub threads: usize,
    #[command(flatten)]
    pub common: crate::estimate_cmd::EstimationArgs,
}

/// The library's calibrated model discrepancy for these signals, as [`sphygmo_store::discrepancy_for`] reads it;
/// why it is not used, if it is not, on standard error.
pub fn load_discrepancy(dir: &Path, library: &Library, signals: &[(&str, &[Feature])]) -> Result<Option<Vec<f64>>> {
    let (sigma, note) = sphygmo_store::discrepancy_for(dir, library, signals)?;
    if let Some(note) = note {
        eprintln!("note: {note}");
    }
    Ok(sigma)
}

#[derive(Args)]
pub struct MergeArgs {
    /// The merged library's folder: must not exist, or be empty.
    #[arg(long, value_name = "OUT")]
    pub out: PathBuf,
    /// The folders to merge (the shards of one library, in any order).
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Succeed even if points are missing (a shard not given, or runs a shard did not finish); a later
    /// `library build --out OUT` with the library's options runs them.
    #[arg(long)]
    pub partial: bool,
}

pub fn run(cmd: LibraryCommand) -> Result<ExitCode> {
    match cmd {
        LibraryCommand::Build(args) => build(args),
        LibraryCommand::Merge(args) => merge(args),
        LibraryCommand::Calibrate(args) => calibrate(args),
        LibraryCommand::Show { library } => show(library.path()?),
    }
}

fn warn(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

/// Read a library folder for `estimate`, `selftest` and `show`, with a warning on standard error for every run
/// file set aside (and for a shard's folder).
pub fn load_library(dir: &Path) -> Result<Library> {
    let (library, warnings) = sphygmo_store::open(dir)?;
    warn(&warnings);
    Ok(library)
}

/// The library's network (the embedded standard case unless --network), checked against the header: by name and
/// content hash, or by name only, with a warning, for a version-1 library.
pub fn library_network(arg: &NetworkArg, library: &Library) -> Result<Network> {
    let net = arg.load()?;
    let by_content = library.header.check_network(&net).context("pass the library's own network with --network")?;
    if !by_content {
        eprintln!(
            "warning: the library was built by an older sphygmo (format version {}), which did not record its \
             network's content: only the network's name, \"{}\", is checked",
            library.header.version, library.header.network
        );
    }
    Ok(net)
}

fn build(args: BuildArgs) -> Result<ExitCode> {
    if args.threads == 0 || args.threads > 256 {
        bail!("--threads must lie in 1..=256, got {}", args.threads);
    }
    if !(args.cfl > 0.0 && args.cfl <= 1.0) {
        bail!("--cfl must lie in (0, 1], got {}", args.cfl);
    }
    if !(args.tolerance > 0.0 && args.tolerance < 1.0) {
        bail!("--tolerance must lie in (0, 1), got {}", args.tolerance);
    }
    if args.beats < 2 {
        bail!("--beats must be at least 2");
    }
    let perturbation = match args.perturb_others {
        None => None,
        // Validated into [0, 1] by the parser; 0 is the nominal parameters.
        Some(f) if f > 0.0 => Some(OthersPerturbation { fraction: f, seed: args.perturb_seed }),
        Some(_) => None,
    };
    let net = args.network.load()?;
    let physics = args.library_physics(&net)?;
    let (_space, grid, criteria) = args.screened.resolve()?;
    // The arguments checked, the lock before anything reads or writes the folder (and before the screening, so that
    // a refused build stops at once).
    let (locked, warnings) = LibraryDir::lock(&args.out)?;
    warn(&warnings);

    let started = Instant::now();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build()?;
    let header = pool
        .install(|| plan(&net, physics, &grid, criteria))
        .context("the screening cannot run")?
        .with_perturbation(perturbation);
    println!(
        "screened {} grid points in the reduced lumped model: {} kept ({:.1} s)",
        grid.len(),
        header.points.len(),
        started.elapsed().as_secs_f64()
    );
    let (dir, mut todo, warnings) = locked.begin(&header, args.shard)?;
    warn(&warnings);
    let header = dir.header().clone();
    let held = header.folder_points().len();
    let remaining = todo.len();
    let done = held - remaining;
    if let Some(k) = args.limit {
        todo.truncate(k);
    }
    let what = match header.shard {
        None => format!("{held} points"),
        Some(s) => format!("shard {s}, {held} of {} points", header.points.len()),
    };
    println!(
        "library {}: {what}, {done} already run, {} to run (of {remaining} remaining) on {} thread(s); physics {:?} \
         friction, {:?} wall, steady to {} of pulse pressure",
        args.out.display(),
        todo.len(),
        args.threads,
        physics.friction,
        physics.wall,
        physics.steady_tolerance
    );

    let bar = ProgressBar::new(todo.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} {pos}/{len} runs {wide_msg} [{elapsed} / eta {eta}]")
            .expect("valid template"),
    );
    let next = AtomicUsize::new(0);
    let finished: Mutex<Vec<LibraryRun>> = Mutex::new(Vec::new());
    let error: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    let runs_started = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..args.threads {
            s.spawn(|| loop {
                if error.lock().expect("not poisoned").is_some() {
                    break;
                }
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(&p): Option<&LibraryPoint> = todo.get(i) else { break };
                let run = header.run(&net, p);
                if let Err(e) = dir.write_run(&run) {
                    *error.lock().expect("not poisoned") = Some(e.into());
                    break;
                }
                if let Some(reason) = run.failed() {
                    bar.println(format!("point {} failed: {reason}", p.index));
                }
                bar.set_message(format!("last: point {} in {:.1} s", p.index, run.wall_s));
                bar.inc(1);
                finished.lock().expect("not poisoned").push(run);
            });
        }
    });
    bar.finish_and_clear();
    if let Some(e) = error.into_inner().expect("not poisoned") {
        return Err(e.context("the library build stopped (finished runs are kept; run the same command to resume)"));
    }
    let wall = runs_started.elapsed().as_secs_f64();
    let finished = finished.into_inner().expect("not poisoned");
    let failed = finished.iter().filter(|r| r.failed().is_some()).count();
    let unconverged = finished.iter().filter(|r| !r.converged() && r.failed().is_none()).count();
    if finished.is_empty() {
        println!("nothing run: {done} of {held} points are in the library");
    } else {
        let per_run = finished.iter().map(|r| r.wall_s).sum::<f64>() / finished.len() as f64;
        println!(
            "ran {} point(s) in {:.1} s wall on {} thread(s): {:.2} s per run (each single-threaded), {:.2} s wall per \
             run; {} failed, {} not steady within {} beats",
            finished.len(),
            wall,
            args.threads,
            per_run,
            wall / finished.len() as f64,
            failed,
            unconverged,
            args.beats
        );
    }
    // Read back, the Parquet table written, the lock released.
    let library = dir.finish()?;
    for r in &library.rejected {
        eprintln!(
            "warning: {} {}: left out (a build with the library's options runs it again)",
            sphygmo_store::run_path(&args.out, r.index).display(),
            r.problem
        );
    }
    print!("{}", summary(&library));
    // The folder's manifest records the header (which lists the points; each run file is checked against it on
    // reading) and the table, with the build's command and the network's file hash.
    record(&args.out, "library build", &[InputRecord::network(args.network.network.as_deref())?])?;
    Ok(ExitCode::SUCCESS)
}

fn calibrate(args: CalibrateArgs) -> Result<ExitCode> {
    if args.cases == 0 || args.cases > 10_000 {
        bail!("--cases must lie in 1..=10000, got {}", args.cases);
    }
    if args.threads == 0 || args.threads > 256 {
        bail!("--threads must lie in 1..=256, got {}", args.threads);
    }
    let library = load_library(&args.library)?;
    let net = library_network(&args.network, &library)?;
    let features = args.common.features()?;
    let sites = if args.sites.is_empty() { vec!["radial".to_string()] } else { args.sites.clone() };
    let mut built = Vec::new();
    for site in &sites {
        built.push((site.clone(), Surrogates::build(&library, site, &features, args.common.shepard())?));
    }
    let surrogates: Vec<(String, &Surrogates)> = built.iter().map(|(s, x)| (s.clone(), x)).collect();
    let started = Instant::now();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build()?;
    let d =
        pool.install(|| holdout_discrepancy(&net, &library, &surrogates, args.cases, args.perturb_others, args.seed))?;
    let path = args.library.join(sphygmo_store::DISCREPANCY_FILE);
    sphygmo_store::write_atomic(&path, serde_json::to_string_pretty(&d)?.as_bytes())?;
    println!(
        "{} of {} hold-out cases made (full model, other parameters ±{} %, seed {}) in {:.1} s; written {}",
        d.cases_made,
        d.cases,
        100.0 * d.perturb_others,
        d.seed,
        started.elapsed().as_secs_f64(),
        path.display()
    );
    for site in &d.sites {
        println!("  {} ({} cases in the surrogates' support): RMS relative residual", site.site, site.cases_used);
        for (f, r) in site.features.iter().zip(&site.relative_rms) {
            println!("    {f:<22} {:>7.2} %", 100.0 * r);
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Record a library folder's header and table in its manifest as the set `set`.
fn record(dir: &Path, set: &str, inputs: &[InputRecord]) -> Result<()> {
    let mut files = Vec::new();
    for name in [HEADER_FILE, TABLE_FILE] {
        let path = dir.join(name);
        let bytes = std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        files.push((name.to_string(), bytes.len(), sha256_hex(&bytes)));
    }
    update_manifest(dir, set, &command_line(), inputs, &files)
}

fn merge(args: MergeArgs) -> Result<ExitCode> {
    let (library, warnings) = sphygmo_store::merge_with_warnings(&args.out, &args.dirs)?;
    warn(&warnings);
    let inputs = args
        .dirs
        .iter()
        .map(|d| InputRecord::file("library header", &d.join(HEADER_FILE)))
        .collect::<Result<Vec<_>>>()?;
    record(&args.out, "library merge", &inputs)?;
    println!("merged {} folder(s) into {}", args.dirs.len(), args.out.display());
    print!("{}", summary(&library));
    let missing = library.missing();
    if !missing.is_empty() && !args.partial {
        bail!(
            "{} of the library's {} points are missing from {} (written all the same): merge the missing shards' \
             folders too, build them into it (`sphygmo library build --out {}` with the library's options), or \
             pass --partial to accept a partial library",
            missing.len(),
            library.header.points.len(),
            args.out.display(),
            args.out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn summary(library: &Library) -> String {
    let h = &library.header;
    let runs = &library.runs;
    let c = library.completeness();
    // A fold from +0.0: the float `sum` of no runs is -0.0, which printed as "-0.0 s".
    let total_wall = runs.iter().map(|r| r.wall_s).fold(0.0, |a, b| a + b);
    let mut s = format!(
        "library of {} points on \"{}\" ({:?} friction, {:?} wall, {:?} memory, CFL {}, steady to {}): {} run, \
         {} converged, {} not steady, {} failed, {} missing, {} unreadable; {:.1} s of runs in all ({:.2} s per \
         run)\n",
        c.expected,
        h.network,
        h.physics.friction,
        h.physics.wall,
        h.physics.memory,
        h.physics.cfl,
        h.physics.steady_tolerance,
        runs.len(),
        c.usable,
        c.not_converged,
        c.failed,
        c.missing,
        c.rejected,
        total_wall,
        total_wall / runs.len().max(1) as f64
    );
    for r in runs {
        if let Some(reason) = r.failed() {
            s.push_str(&format!("  point {} failed: {reason}\n", r.index));
        }
    }
    for r in &library.rejected {
        s.push_str(&format!("  point {} unreadable: its file {}\n", r.index, r.problem));
    }
    s
}

/// The library's space and screening in clinical units (the header stores the space's internal units, E_lv,max
/// in dyn/cm⁵ and Ω as a fraction; a header of any version reads the same way).
fn space_line(h: &LibraryHeader) -> String {
    let space = h.space();
    let axes: Vec<String> = Axis::ALL
        .iter()
        .map(|&a| {
            let (lo, hi) = space.range(a);
            format!(
                "{} {}–{} {}",
                a.short_name(),
                round_sig(a.to_clinical(lo), 6),
                round_sig(a.to_clinical(hi), 6),
                a.clinical_unit()
            )
        })
        .collect();
    // The preset it is, if it is one (the header stores the ranges and the screening, not a name).
    let preset = SpacePreset::ALL.into_iter().find(|p| {
        let c = p.criteria();
        p.space() == space && c.map_mmhg == h.map_range_mmhg && c.co_ml_s == h.co_range_ml_s
    });
    format!(
        "space: {}; {} points per axis; kept where MAP {}–{} mmHg and CO {}–{} ml/s{}",
        axes.join(", "),
        h.grid_points_per_axis,
        h.map_range_mmhg.0,
        h.map_range_mmhg.1,
        h.co_range_ml_s.0,
        h.co_range_ml_s.1,
        preset.map(|p| format!(" (the {p} preset)")).unwrap_or_default()
    )
}

fn show(dir: &Path) -> Result<ExitCode> {
    let library = load_library(dir)?;
    print!("{}", summary(&library));
    println!("{}", space_line(&library.header));
    println!("sites: {}", library.header.sites.join(", "));
    if let Some(p) = library.header.perturb_others {
        println!(
            "other parameters: each run's drawn within ±{} % of nominal (seed {}; `sphygmo selftest --perturb-others`)",
            100.0 * p.fraction,
            p.seed
        );
    }
    match &library.header.network_hash {
        Some(h) => println!("network content: {h}"),
        None => println!(
            "network content: not recorded (format version {}: estimate and selftest check the network by name \
             only; a resume is refused)",
            library.header.version
        ),
    }
    if let Some(shard) = library.header.shard {
        println!(
            "shard {shard}: {} of {} points (merge the shards with `sphygmo library merge`)",
            library.header.folder_points().len(),
            library.header.points.len()
        );
    }
    let table = dir.join(TABLE_FILE);
    match sphygmo_store::table_status(dir)? {
        TableStatus::Absent => println!("table: none ({TABLE_FILE} is written when a build finishes, and by a merge)"),
        TableStatus::Current => println!("table: {}, current", table.display()),
        TableStatus::Stale => println!(
            "table: {}, stale (made from other runs: a build with the library's options rewrites it)",
            table.display()
        ),
        TableStatus::Unreadable(why) => println!("table: {}, unreadable ({why})", table.display()),
        _ => println!("table: {}", table.display()),
    }
    Ok(ExitCode::SUCCESS)
}
