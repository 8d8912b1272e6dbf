//! `sphygmo library`: build the library of runs of Section 4.4 (the reduced distributed model at every kept point
//! of the screened space) into a directory, resumably, and summarize one.
//!
//! Layout of `--out DIR` (format defined in `sphygmo::estimate::library`): `library.json` (the header: format,
//! version, network name and content hash, physics, sites, space, screening, feature options, points) and
//! `runs/point-IIII.json`, one per finished run, IIII its grid index. Each file is written to a temporary name and
//! renamed, so a build that is stopped, even by kill -9, keeps every finished run whole; a restart with the same
//! options (and the same network, by content) skips them.
//!
//! While a build runs it holds `DIR/.lock` ([`crate::build_lock`]): a second build into the same folder is refused,
//! and the lock of a build that was killed is taken over with a warning. A run file that is not a whole run of its
//! point (cut short by a crash of the machine, emptied, garbage, copied from another library) is set aside with a
//! warning naming it and run again; a header that cannot be read stops the build, naming the file, which is never
//! overwritten.

use crate::build_lock::{describe, Acquired, BuildLock};
use crate::network_cmd::NetworkArg;
use crate::output::{command_line, ensure_dir, sha256_hex, update_manifest, write_atomic, InputRecord};
use crate::simulate_cmd::PhysicsArgs;
use crate::space_cmd::ScreenedSpaceArgs;
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sphygmo::analysis::features::FeatureOptions;
use sphygmo::estimate::library::{run_point, Library, LibraryHeader, LibraryPhysics, LibraryPoint, LibraryRun};
use sphygmo::estimate::screen;
use sphygmo::network::Network;
use sphygmo::solver::{LumpedOptions, Parameters, SolverOptions};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

#[derive(Subcommand)]
pub enum LibraryCommand {
    /// Run the reduced distributed model (Section 4.3) at every point of the screened space (Section 4.4) and keep
    /// one steady beat of pressure (mmHg) and its features at each site; resumable.
    Build(BuildArgs),
    /// Summarize a library: its physics, points, finished, failed, missing and unreadable runs, run times, sites and
    /// network content hash.
    Show {
        /// The library directory.
        dir: PathBuf,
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
}

pub fn run(cmd: LibraryCommand) -> Result<ExitCode> {
    match cmd {
        LibraryCommand::Build(args) => build(args),
        LibraryCommand::Show { dir } => show(&dir),
    }
}

fn run_path(dir: &Path, index: usize) -> PathBuf {
    dir.join("runs").join(format!("point-{index:04}.json"))
}

/// Read a library directory: its header and every run file there is. A run file that is not a whole run of its point
/// (cut short, empty, garbage, another point's or library's) is set aside in [`Library::rejected`], not an error; a
/// header that cannot be read is an error naming it, and the file is left as it is.
fn read_library(dir: &Path) -> Result<Library> {
    let path = dir.join("library.json");
    let bytes = match std::fs::read(&path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!(
            "cannot read {} (is {} a library? build one with `sphygmo library build`)",
            path.display(),
            dir.display()
        ),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let header: LibraryHeader = serde_json::from_slice(&bytes).with_context(|| {
        format!(
            "{} is not a library header (corrupt or cut short); it is left as it is: restore it, or build into \
             another folder",
            path.display()
        )
    })?;
    header.check_format().with_context(|| path.display().to_string())?;
    let mut files = Vec::new();
    for p in &header.points {
        let path = run_path(dir, p.index);
        match std::fs::read(&path) {
            Ok(bytes) => files.push((p.index, bytes)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
        }
    }
    Library::from_run_files(header, files).with_context(|| format!("library {}", dir.display()))
}

/// [`read_library`], with a warning on standard error for every run file set aside (the readers: `library show`,
/// `estimate`, `selftest`).
pub fn load_library(dir: &Path) -> Result<Library> {
    let library = read_library(dir)?;
    for r in &library.rejected {
        eprintln!(
            "warning: {} {}: left out (`sphygmo library build` with the library's options runs it again)",
            run_path(dir, r.index).display(),
            r.problem
        );
    }
    Ok(library)
}

/// A new library goes into an empty folder (or one that does not exist): a folder holding other files (a
/// `simulate` output, say) is refused rather than mixed with a library.
fn refuse_foreign_folder(dir: &Path, header_path: &Path) -> Result<()> {
    if header_path.exists() || !dir.exists() {
        return Ok(());
    }
    if !dir.is_dir() {
        bail!("--out {} is a file, not a folder", dir.display());
    }
    let foreign: Vec<String> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read {}", dir.display()))?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !matches!(n.as_str(), "runs" | ".lock" | crate::output::MANIFEST) && !n.starts_with(".sphygmo"))
        .collect();
    if !foreign.is_empty() {
        bail!(
            "--out {} holds other files ({}) and no library.json: a library needs a folder of its own",
            dir.display(),
            foreign.iter().take(5).cloned().collect::<Vec<_>>().join(", ")
        );
    }
    Ok(())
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
    let net = args.network.load()?;
    let base = Parameters::nominal(&net);
    let mut options =
        SolverOptions { cfl: args.cfl, steady_tolerance: args.tolerance, max_beats: args.beats, ..Default::default() };
    args.physics.apply(&mut options, &net)?;
    let physics = LibraryPhysics::from_options(&options)?;
    let (space, grid, criteria) = args.screened.resolve()?;
    // The arguments checked, the lock before anything reads or writes the folder (and before the screening,
    // so that a refused build stops at once).
    ensure_dir(&args.out)?;
    let (_lock, acquired) = BuildLock::acquire(&args.out)?;
    if let Acquired::TakenOver { previous } = acquired {
        eprintln!(
            "warning: took over the lock {} of a library build that is no longer running ({}); its finished runs \
             are kept",
            BuildLock::path_in(&args.out).display(),
            describe(&previous)
        );
    }
    remove_partial_files(&args.out);

    let started = Instant::now();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build()?;
    let screening = pool
        .install(|| screen(&net, &base, &grid, criteria, &LumpedOptions::default(), &|| {}))
        .context("the screening cannot run")?;
    let kept = screening.kept();
    println!(
        "screened {} grid points in the reduced lumped model: {} kept ({:.1} s)",
        grid.len(),
        kept.len(),
        started.elapsed().as_secs_f64()
    );
    let points: Vec<LibraryPoint> = kept.iter().map(|k| LibraryPoint { index: k.index, point: k.point }).collect();
    let features = FeatureOptions::default();
    let header = LibraryHeader::new(&net, physics, &space, args.screened.grid, criteria, &features, points);

    let header_path = args.out.join("library.json");
    refuse_foreign_folder(&args.out, &header_path)?;
    ensure_dir(&args.out.join("runs"))?;
    // A header that exists is never overwritten: resumed if it matches, else the build stops (read_library names a
    // corrupt one).
    if header_path.exists() {
        let existing = read_library(&args.out)?;
        existing
            .header
            .compatible(&header)
            .with_context(|| format!("cannot resume {}: use another --out, or the same options", args.out.display()))?;
    } else {
        write_atomic(&header_path, (serde_json::to_string_pretty(&header)? + "\n").as_bytes())?;
    }
    let existing = read_library(&args.out)?;
    for r in &existing.rejected {
        eprintln!("warning: {} {}: set aside, to be run again", run_path(&args.out, r.index).display(), r.problem);
    }
    let done: Vec<usize> = existing.runs.iter().map(|r| r.index).collect();
    let mut todo: Vec<LibraryPoint> = header.points.iter().filter(|p| !done.contains(&p.index)).copied().collect();
    let remaining = todo.len();
    if let Some(k) = args.limit {
        todo.truncate(k);
    }
    println!(
        "library {}: {} points, {} already run, {} to run (of {remaining} remaining) on {} thread(s); physics {:?} \
         friction, {:?} wall, steady to {} of pulse pressure",
        args.out.display(),
        header.points.len(),
        done.len(),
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
    let identity = header.identity();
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
                let Some(&p) = todo.get(i) else { break };
                let run =
                    LibraryRun { library: Some(identity.clone()), ..run_point(&net, &base, &physics, &features, p) };
                let written = serde_json::to_string(&run)
                    .map_err(anyhow::Error::from)
                    .and_then(|text| write_atomic(&run_path(&args.out, p.index), (text + "\n").as_bytes()));
                if let Err(e) = written {
                    *error.lock().expect("not poisoned") = Some(e);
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
        println!("nothing run: {} of {} points are in the library", done.len(), header.points.len());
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
    let library = load_library(&args.out)?;
    print!("{}", summary(&library));
    // The folder's manifest records the header (which lists the points; each run file is checked against it on
    // reading) with the build's command and the network's file hash.
    let header_bytes = std::fs::read(&header_path).with_context(|| format!("cannot read {}", header_path.display()))?;
    update_manifest(
        &args.out,
        "library build",
        &command_line(),
        &[InputRecord::network(args.network.network.as_deref())?],
        &[("library.json".to_string(), header_bytes.len(), sha256_hex(&header_bytes))],
    )?;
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

/// Remove the temporary files (`.NAME.partial-PID…`) that a killed build left in `dir` and `dir/runs`. Called with
/// the lock held, so no other build is writing them; a file that cannot be removed is left (it is never read).
fn remove_partial_files(dir: &Path) {
    for d in [dir.to_path_buf(), dir.join("runs")] {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for e in entries.flatten() {
            let name = e.file_name();
            let name = name.to_string_lossy();
            if name.starts_with('.') && name.contains(".partial-") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

fn show(dir: &Path) -> Result<ExitCode> {
    let library = load_library(dir)?;
    print!("{}", summary(&library));
    println!("sites: {}", library.header.sites.join(", "));
    match &library.header.network_hash {
        Some(h) => println!("network content: {h}"),
        None => println!(
            "network content: not recorded (format version {}: estimate and selftest check the network by name \
             only; a resume is refused)",
            library.header.version
        ),
    }
    Ok(ExitCode::SUCCESS)
}
