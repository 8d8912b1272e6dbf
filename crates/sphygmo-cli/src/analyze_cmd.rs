//! `sphygmo analyze …`: waveform analysis of CSV records: input impedance, wave separation, pulse wave velocity and
//! pulse features. Units at this edge: time in s, pressure in mmHg, flow in ml/s (the simulator's CSV columns);
//! impedances in PRU (mmHg·s/ml) and dyn·s/cm⁵. The analysis itself is the library's `sphygmo::analysis`.
//!
//! Checks before any analysis: the time column must be in seconds (a column in ms is named as such), a pressure
//! column in mmHg must look like an arterial pressure in mmHg (not kPa, Pa, or negative); beats that are
//! irregular or unlike each other give a warning on standard error. Output files (`impedance`, `separate`) go
//! beside the input file unless `--out DIR`; an existing output is never replaced without `--force`. Every file
//! is written to a temporary name and renamed; with `--plot` the plots are drawn first, and the CSV is moved into
//! place last, so a failed plot leaves no CSV that looks complete.

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use sphygmo::analysis::beats::{detect_beats, BeatOptions, Beats};
use sphygmo::analysis::features::{extract_features, features_of_beats, FeatureOptions, Features};
use sphygmo::analysis::impedance::input_impedance;
use sphygmo::analysis::markers::{flow_markers_of_beats, FlowBeatMarkers};
use sphygmo::analysis::pwv::pulse_wave_velocity;
use sphygmo::analysis::record::{assess_beats, small_pulse_pressure};
use sphygmo::analysis::separation::{separate, SeparationOptions};
use sphygmo::units::pru_to_cgs;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::file_args::WaveformArg;
use crate::output::{command_line, refuse_existing, same_file, InputRecord, OutputSet};
use crate::plot::{line_plot, Panel, Series};
use crate::waveform_csv::{Sampling, Waveforms};

const PRESSURE_SUFFIX: &str = "_pressure_mmhg";
const FLOW_SUFFIX: &str = "_flow_ml_s";
/// Fewer rows than this cannot hold the filters' and beat detector's windows.
const MIN_ROWS: usize = 16;
/// The longest path accepted by `pwv --distance-cm` (cm): longer than any arterial path in a human body.
const MAX_DISTANCE_CM: f64 = 500.0;
/// The range of pulse wave velocities (m/s) outside which `pwv` warns: arterial PWV lies between about 4 m/s
/// (young aorta) and 15–20 m/s (stiff aorta, peripheral arteries of the elderly; Reference Values for Arterial
/// Stiffness' Collaboration, Eur Heart J 2010); 2–30 m/s leaves a margin either side (a documented choice).
const PWV_RANGE_M_S: (f64, f64) = (2.0, 30.0);
/// A flow harmonic (or the mean) smaller than this fraction of the flow's peak-to-peak (or, for a flow with
/// no pulsation, of its largest magnitude) makes |Z| at that harmonic a ratio to noise.
const NEGLIGIBLE_FLOW_FRACTION: f64 = 1e-3;

#[derive(Subcommand)]
pub enum AnalyzeCommand {
    /// Input impedance Z = P/Q per harmonic of the heart rate (thesis Section 3.2.3, Figure 3.25), from an FFT over
    /// the whole beats of the record. Writes FILE-stem_SITE_impedance.csv: harmonic, frequency (Hz), modulus (PRU
    /// = mmHg·s/ml, and dyn·s/cm⁵), phase (degrees, positive where pressure leads flow), pressure (mmHg) and flow
    /// (ml/s) amplitudes. Z(0) = mean P / mean Q.
    Impedance {
        #[command(flatten)]
        input: PairArgs,
        #[command(flatten)]
        out: OutArgs,
        /// Highest harmonic of the heart rate to report (fewer if the sampling rate's Nyquist limit comes first).
        #[arg(long, default_value_t = 15, value_name = "N")]
        harmonics: usize,
    },
    /// Forward and backward pressure and flow waves by Li's time-domain method (thesis (3.2.7)-(3.2.12), Figures
    /// 3.21-3.22): P± = (P ± Z0·Q)/2, Q± = (Q ± P/Z0)/2, Z0 from the early-systolic upstroke. Writes
    /// FILE-stem_SITE_separation.csv: time (s), P, P+, P- (mmHg), Q, Q+, Q- (ml/s), with Z0 (PRU) and the
    /// reflection magnitude (backward / forward pulse amplitude) in its header comment and on standard output.
    Separate {
        #[command(flatten)]
        input: PairArgs,
        #[command(flatten)]
        out: OutArgs,
        /// Use this characteristic impedance (PRU = mmHg·s/ml) instead of estimating it.
        #[arg(long, value_name = "PRU")]
        z0: Option<f64>,
        /// Z0 is fitted from the foot until the pressure has risen by this fraction of the pulse pressure.
        #[arg(long, default_value_t = 0.5, value_name = "FRACTION")]
        upstroke_fraction: f64,
    },
    /// Foot-to-foot pulse wave velocity between two columns of the same record (feet by the intersecting-tangent
    /// method, averaged over beats). Prints PWV in m/s and cm/s and the delay in ms.
    Pwv {
        #[command(flatten)]
        file: WaveformArg,
        /// Proximal column, or a site name (then its _pressure_mmhg column).
        #[arg(long, value_name = "COL")]
        from: String,
        /// Distal column, or a site name (then its _pressure_mmhg column).
        #[arg(long, value_name = "COL")]
        to: String,
        /// Path length from the proximal to the distal site (cm).
        #[arg(long = "distance-cm", value_name = "L")]
        distance_cm: f64,
        /// Time column (s).
        #[arg(long, default_value = "time_s", value_name = "COL")]
        time: String,
    },
    /// Pulse features of each beat and their mean (thesis Figure 4.1): mean, systolic, diastolic and pulse pressure
    /// (mmHg, or the column's unit), max dP/dt (mmHg/s, or the column's unit per s), time to peak, period and time
    /// to the dicrotic notch (s); with the markers of issue #14: the systolic inflection's time (s) and the
    /// augmentation index (second-derivative method) of a pressure, and for a velocity (cm/s) or flow (ml/s) column
    /// the systolic peaks (count, times s, the second peak's prominence as a fraction of the largest) and the
    /// reverse flow (volume in ml or cm, start and duration in s). `--reference COL` adds the pulse-pressure
    /// amplification (PP / PP of COL) and the systolic difference (mmHg) to the mean. Beats are detected up to 200
    /// bpm (a faster pulse is read at half its rate); the time column must be sampled at 20 Hz or more (below 100 Hz
    /// the timing features are coarse: a warning). Only complete beats are reported, from one detected foot to the
    /// next: a beat cut by the file's start or end is left out; onsets are times of the file.
    Features {
        #[command(flatten)]
        file: WaveformArg,
        /// Column to analyse (default: the first column ending in _pressure_mmhg), or a site name.
        #[arg(long, value_name = "COL")]
        column: Option<String>,
        /// csv: one row per beat then a `mean` row; json: {"beats": [...], "mean": {...}}.
        #[arg(long, value_enum, default_value_t = Format::Csv)]
        format: Format,
        /// Time column (s).
        #[arg(long, default_value = "time_s", value_name = "COL")]
        time: String,
        /// A second column (or site: its pressure) to compare with: the mean row gains the pulse-pressure
        /// amplification PP / PP_reference and the systolic difference (column's unit), each over its own beats.
        #[arg(long, value_name = "COL")]
        reference: Option<String>,
        /// Velocity and flow columns: the least prominence of a systolic peak, as a fraction of the beat's largest
        /// value (0–1).
        #[arg(long, default_value_t = 0.05, value_name = "FRACTION")]
        min_prominence: f64,
    },
}

/// A record with pressure and flow at one site.
#[derive(Args)]
pub struct PairArgs {
    /// The waveform CSV (`--waveform FILE`, or positional FILE): a time column (s) and pressure (mmHg) and flow
    /// (ml/s) columns.
    #[command(flatten)]
    pub file: WaveformArg,
    /// Site whose columns to use: SITE_pressure_mmhg and SITE_flow_ml_s (spaces in SITE become underscores).
    #[arg(long, value_name = "NAME", conflicts_with_all = ["pressure", "flow"])]
    pub site: Option<String>,
    /// Pressure column, in mmHg (default: the first column ending in _pressure_mmhg).
    #[arg(long, value_name = "COL")]
    pub pressure: Option<String>,
    /// Flow column, in ml/s (default: the pressure's site's _flow_ml_s column, else the first one).
    #[arg(long, value_name = "COL")]
    pub flow: Option<String>,
    /// Time column (s).
    #[arg(long, default_value = "time_s", value_name = "COL")]
    pub time: String,
}

#[derive(Args)]
pub struct OutArgs {
    /// Folder for the output files (created if missing); default: the input file's folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Overwrite existing output files (without it, an existing output is an error naming the file).
    #[arg(long)]
    pub force: bool,
    /// Also plot the result, as PNG and SVG beside the CSV.
    #[arg(long)]
    pub plot: bool,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Format {
    Csv,
    Json,
}

/// Append a line to a command's report (written to standard output once the command has succeeded).
macro_rules! outln {
    ($o:ident, $($arg:tt)*) => {{
        let _ = writeln!($o, $($arg)*);
    }};
}

/// Write a report to standard output; a closed pipe (`| head`) is not an error.
fn emit(text: &str) -> Result<()> {
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e).context("cannot write to standard output"),
        _ => Ok(()),
    }
}

pub fn run(cmd: AnalyzeCommand) -> Result<ExitCode> {
    match cmd {
        AnalyzeCommand::Impedance { input, out, harmonics } => impedance(&input, &out, harmonics),
        AnalyzeCommand::Separate { input, out, z0, upstroke_fraction } => {
            separation(&input, &out, z0, upstroke_fraction)
        }
        AnalyzeCommand::Pwv { file, from, to, distance_cm, time } => pwv(file.path()?, &from, &to, distance_cm, &time),
        AnalyzeCommand::Features { file, column, format, time, reference, min_prominence } => {
            features(file.path()?, column.as_deref(), format, &time, reference.as_deref(), min_prominence)
        }
    }?;
    Ok(ExitCode::SUCCESS)
}

/// A pressure and a flow column at one site, read and checked.
struct Pair {
    csv: Waveforms,
    pressure_col: String,
    flow_col: String,
    sampling: Sampling,
    t0: f64,
    dt: f64,
    pressure: Vec<f64>,
    flow: Vec<f64>,
}

impl Pair {
    fn site(&self) -> &str {
        self.pressure_col.strip_suffix(PRESSURE_SUFFIX).unwrap_or(&self.pressure_col)
    }
    /// The output files "FILE-stem_SITE_what.csv" (and .png, .svg with --plot), checked not to exist.
    fn outputs(&self, out: &OutArgs, what: &str) -> Result<Outputs> {
        Outputs::new(self.csv.path(), self.site(), what, out)
    }
}

/// Where one analysis writes: `{stem}_{site}_{what}.csv`, and `.png`, `.svg` with `--plot`, in `--out DIR` or
/// beside the input file.
struct Outputs {
    /// The record the outputs are made from (hashed into the manifest).
    input: PathBuf,
    dir: PathBuf,
    name: String,
    plot: bool,
}

impl Outputs {
    fn new(input: &Path, site: &str, what: &str, out: &OutArgs) -> Result<Outputs> {
        let dir = match &out.out {
            Some(d) => d.clone(),
            None => match input.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            },
        };
        let stem = input.file_stem().map_or("record".into(), |s| s.to_string_lossy().into_owned());
        // The site comes from a column name in the file: keep it to a plain file-name part (no `/`, no `..`).
        let site: String =
            site.chars().map(|c| if c.is_alphanumeric() || c == '_' || c == '-' { c } else { '_' }).collect();
        let o = Outputs { input: input.to_path_buf(), dir, name: format!("{stem}_{site}_{what}"), plot: out.plot };
        let files = o.files();
        if files.iter().any(|f| same_file(f, input)) {
            bail!("the output {} would replace the input file: choose another --out", files[0].display());
        }
        refuse_existing(&files, out.force)?;
        Ok(o)
    }

    fn csv(&self) -> PathBuf {
        self.dir.join(format!("{}.csv", self.name))
    }

    /// CSV first, then the plots if asked.
    fn files(&self) -> Vec<PathBuf> {
        let mut v = vec![self.csv()];
        if self.plot {
            v.push(self.dir.join(format!("{}.png", self.name)));
            v.push(self.dir.join(format!("{}.svg", self.name)));
        }
        v
    }

    /// Write the CSV text and, with `--plot`, the plots that `plot` draws at a stem it is given, as one
    /// [`OutputSet`]: everything staged first and moved into place together, recorded in the folder's manifest
    /// with the input's hash. A plot that fails leaves nothing behind.
    fn write(&self, csv_text: &str, plot: impl FnOnce(&Path) -> Result<[PathBuf; 2]>) -> Result<Vec<PathBuf>> {
        let mut set = OutputSet::prepare(&self.dir)?;
        if self.plot {
            let stem = set.staging_dir().join(&self.name);
            let drawn = plot(&stem).map_err(|e| {
                e.context(format!("the plot failed, so {} was not written either", self.csv().display()))
            })?;
            set.staged_plot(&drawn);
        }
        set.write(&format!("{}.csv", self.name), csv_text.as_bytes())?;
        let inputs = [InputRecord::file("waveforms", &self.input)?];
        set.commit(&format!("analyze {}", self.name), &command_line(), &inputs)
    }
}

/// Print the warnings about the beats found (irregular, unlike each other) on standard error.
fn warn_beats(file: &str, column: &str, pressure: &[f64], dt: f64, beats: &Beats) {
    for w in assess_beats(pressure, dt, beats) {
        eprintln!("warning: {file}: column '{column}': {w}");
    }
}

/// Warn on standard error when the sampling is coarse for the timing features (below 100 Hz).
fn warn_coarse(csv: &Waveforms, sampling: &Sampling) {
    if let Some(note) = sampling.coarse_note() {
        eprintln!("warning: {}: {note}", csv.path().display());
    }
}

/// The flow harmonics (0 = the mean) too small against the flow's range for |Z| to mean anything (module
/// constant [`NEGLIGIBLE_FLOW_FRACTION`]); the threshold used.
fn negligible_flow_harmonics(flow: &[f64], harmonics: &[sphygmo::analysis::impedance::Harmonic]) -> (Vec<usize>, f64) {
    let (lo, hi) = flow.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &q| (lo.min(q), hi.max(q)));
    let scale = if hi - lo > 0.0 { hi - lo } else { lo.abs().max(hi.abs()) };
    let threshold = NEGLIGIBLE_FLOW_FRACTION * scale;
    let small = harmonics.iter().filter(|h| !(h.flow_amplitude.abs() > threshold)).map(|h| h.harmonic).collect();
    (small, threshold)
}

fn read_pair(args: &PairArgs) -> Result<Pair> {
    let csv = Waveforms::read(args.file.path()?)?;
    let (pressure_col, flow_col) = match &args.site {
        Some(site) => (csv.resolve_site(site, PRESSURE_SUFFIX)?, csv.resolve_site(site, FLOW_SUFFIX)?),
        None => {
            let p = match &args.pressure {
                Some(c) => csv.resolve(c, PRESSURE_SUFFIX)?,
                None => default_column(&csv, PRESSURE_SUFFIX, "--pressure")?,
            };
            let q = match &args.flow {
                Some(c) => csv.resolve(c, FLOW_SUFFIX)?,
                None => {
                    let same_site = p.strip_suffix(PRESSURE_SUFFIX).map(|s| format!("{s}{FLOW_SUFFIX}"));
                    match same_site.filter(|c| csv.has(c)) {
                        Some(c) => c,
                        None => default_column(&csv, FLOW_SUFFIX, "--flow")?,
                    }
                }
            };
            (p, q)
        }
    };
    let sampling = csv.sampling(&args.time, MIN_ROWS)?;
    warn_coarse(&csv, &sampling);
    let pressure = csv.column(&pressure_col)?;
    csv.check_mmhg(&pressure_col, &pressure)?;
    let flow = csv.column(&flow_col)?;
    Ok(Pair { csv, pressure_col, flow_col, sampling, t0: sampling.t0, dt: sampling.dt, pressure, flow })
}

fn default_column(csv: &Waveforms, suffix: &str, flag: &str) -> Result<String> {
    csv.first_with_suffix(suffix)
        .map(str::to_string)
        .with_context(|| format!("{}: no column ends in {suffix}; name one with {flag} COL", csv.path().display()))
}

fn impedance(args: &PairArgs, out: &OutArgs, harmonics: usize) -> Result<()> {
    let mut o = String::new();
    let pair = read_pair(args)?;
    let file = pair.csv.path().display().to_string();
    let beats = detect_beats(&pair.pressure, pair.dt, &BeatOptions::default())
        .with_context(|| format!("{file}: column '{}'", pair.pressure_col))?;
    let outputs = pair.outputs(out, "impedance")?;
    warn_beats(&file, &pair.pressure_col, &pair.pressure, pair.dt, &beats);
    // Onset of the first beat to onset of the last: a whole number of beats (detection gives at least two onsets).
    let std::ops::Range { start: i0, end: i1 } = beats.whole_beats(pair.dt, pair.pressure.len());
    let z = input_impedance(&pair.pressure[i0..i1], &pair.flow[i0..i1], pair.dt, beats.count(), harmonics)
        .with_context(|| format!("{file}: impedance from '{}' and '{}'", pair.pressure_col, pair.flow_col))?;

    // A declared periodic beat is analysed repeated: the result is that of its one beat, over the file's span.
    let over = match pair.csv.periodic_beat_s() {
        Some(period) => {
            format!("1 declared periodic beat of {period} s ({:.3}-{:.3} s)", pair.sampling.t0, pair.sampling.end())
        }
        None => format!(
            "{} beats ({:.3}-{:.3} s)",
            beats.count(),
            pair.t0 + i0 as f64 * pair.dt,
            pair.t0 + i1 as f64 * pair.dt
        ),
    };
    let mut text = format!(
        "# sphygmo analyze impedance: {file}, pressure '{}' (mmHg), flow '{}' (ml/s), {over}, heart rate {:.1} bpm\n",
        pair.pressure_col,
        pair.flow_col,
        beats.heart_rate_bpm()
    );
    text.push_str(
        "harmonic,frequency_hz,modulus_pru,modulus_dyn_s_cm5,phase_deg,pressure_amplitude_mmhg,flow_amplitude_ml_s\n",
    );
    for h in &z.harmonics {
        let _ = writeln!(
            text,
            "{},{:.6},{:.6},{:.3},{:.3},{:.5},{:.5}",
            h.harmonic,
            h.frequency_hz,
            h.modulus,
            pru_to_cgs(h.modulus),
            h.phase_rad.to_degrees(),
            h.pressure_amplitude,
            h.flow_amplitude
        );
    }
    let Some(z0) = z.harmonics.first() else {
        bail!("{file}: no harmonic of the heart rate below the Nyquist frequency");
    };
    let (small, threshold) = negligible_flow_harmonics(&pair.flow[i0..i1], &z.harmonics);
    if !small.is_empty() {
        let names: Vec<String> =
            small.iter().map(|&h| if h == 0 { "0 (the mean flow)".to_string() } else { h.to_string() }).collect();
        eprintln!(
            "warning: {file}: flow '{}': harmonic(s) {} have an amplitude below {threshold:.3e} ml/s ({} of the flow's \
             peak-to-peak, or of its magnitude if it does not pulsate): |Z| there divides by almost nothing and is \
             meaningless",
            pair.flow_col,
            names.join(", "),
            NEGLIGIBLE_FLOW_FRACTION
        );
    }
    outln!(
        o,
        "input impedance at {}: pressure '{}', flow '{}', {over}, heart rate {:.1} bpm",
        pair.site(),
        pair.pressure_col,
        pair.flow_col,
        beats.heart_rate_bpm()
    );
    outln!(o, "Z(0) = mean P / mean Q = {:.4} PRU ({:.1} dyn·s/cm⁵)", z0.modulus, pru_to_cgs(z0.modulus));
    for h in z.harmonics.iter().skip(1).take(3) {
        outln!(
            o,
            "harmonic {} ({:.2} Hz): |Z| = {:.4} PRU ({:.1} dyn·s/cm⁵), phase {:+.1}°",
            h.harmonic,
            h.frequency_hz,
            h.modulus,
            pru_to_cgs(h.modulus),
            h.phase_rad.to_degrees()
        );
    }
    let f: Vec<f64> = z.harmonics.iter().map(|h| h.frequency_hz).collect();
    let modulus: Vec<f64> = z.harmonics.iter().map(|h| h.modulus).collect();
    let phase: Vec<f64> = z.harmonics.iter().map(|h| h.phase_rad.to_degrees()).collect();
    let counted = if pair.csv.periodic_beat_s().is_some() {
        "1 periodic beat".to_string()
    } else {
        format!("{} beats", beats.count())
    };
    let title = format!("Input impedance at {} ({counted}, {:.0} bpm)", pair.site(), beats.heart_rate_bpm());
    let files = outputs.write(&text, |stem| {
        line_plot(
            stem,
            &title,
            "frequency (Hz)",
            &[
                Panel::new("modulus |Z| (PRU = mmHg·s/ml)", vec![Series::with_markers("|Z|", f.clone(), modulus)]),
                Panel::new("phase (degrees)", vec![Series::with_markers("phase of P − phase of Q", f, phase)]),
            ],
        )
    })?;
    report_written(&mut o, &files);
    emit(&o)
}

fn separation(args: &PairArgs, out: &OutArgs, z0: Option<f64>, upstroke_fraction: f64) -> Result<()> {
    let mut o = String::new();
    let pair = read_pair(args)?;
    let file = pair.csv.path().display().to_string();
    let options = SeparationOptions { z0, upstroke_fraction, ..SeparationOptions::default() };
    let s = separate(&pair.pressure, &pair.flow, pair.dt, &options)
        .with_context(|| format!("{file}: separation of '{}' and '{}'", pair.pressure_col, pair.flow_col))?;
    let outputs = pair.outputs(out, "separation")?;
    warn_beats(&file, &pair.pressure_col, &pair.pressure, pair.dt, &s.beats);

    let periodic = pair.csv.periodic_beat_s().is_some();
    let beats_said = |n: usize| if periodic { "1 declared periodic beat".to_string() } else { format!("{n} beats") };
    let z0_line = if s.z0_per_beat.is_empty() {
        format!("Z0 = {:.5} PRU ({:.2} dyn·s/cm⁵), as given", s.z0, pru_to_cgs(s.z0))
    } else {
        let (lo, hi) =
            s.z0_per_beat.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), z| (lo.min(*z), hi.max(*z)));
        format!(
            "Z0 = {:.5} PRU ({:.2} dyn·s/cm⁵), median over {} (range {lo:.5}-{hi:.5} PRU), from the first {:.0} % \
             of each upstroke",
            s.z0,
            pru_to_cgs(s.z0),
            beats_said(s.z0_per_beat.len()),
            100.0 * upstroke_fraction
        )
    };
    let gamma_line = format!(
        "reflection magnitude (backward / forward pulse amplitude) = {:.3}, mean over {}",
        s.reflection_magnitude,
        beats_said(s.reflection_per_beat.len())
    );
    let mut text = format!(
        "# sphygmo analyze separate: {file}, pressure '{}' (mmHg), flow '{}' (ml/s)\n# {z0_line}\n# {gamma_line}\n\
         time_s,p_mmhg,p_forward_mmhg,p_backward_mmhg,q_ml_s,q_forward_ml_s,q_backward_ml_s\n",
        pair.pressure_col, pair.flow_col
    );
    // A declared periodic beat is analysed repeated three times: its one period is written (the middle copy, the
    // farthest from the repetition's ends), at the file's own times.
    let rows = if periodic { pair.sampling.rows..2 * pair.sampling.rows } else { 0..pair.pressure.len() };
    let first = rows.start;
    let time: Vec<f64> = rows.clone().map(|i| pair.t0 + (i - first) as f64 * pair.dt).collect();
    let pick = |x: &[f64]| x[rows.clone()].to_vec();
    let (p, pf, pb, q, qf, qb) = (
        pick(&pair.pressure),
        pick(&s.p_forward),
        pick(&s.p_backward),
        pick(&pair.flow),
        pick(&s.q_forward),
        pick(&s.q_backward),
    );
    for (i, t) in time.iter().enumerate() {
        let _ = writeln!(text, "{t:.6},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5}", p[i], pf[i], pb[i], q[i], qf[i], qb[i]);
    }
    outln!(o, "wave separation at {}: pressure '{}', flow '{}'", pair.site(), pair.pressure_col, pair.flow_col);
    outln!(o, "{z0_line}");
    outln!(o, "{gamma_line}");
    let title = format!("Forward and backward waves at {} (Z0 = {:.4} PRU)", pair.site(), s.z0);
    let files = outputs.write(&text, |stem| {
        line_plot(
            stem,
            &title,
            "time (s)",
            &[
                Panel::new(
                    "pressure (mmHg)",
                    vec![
                        Series::line("P measured", time.clone(), p.clone()),
                        Series::line("P+ forward", time.clone(), pf.clone()),
                        Series::line("P− backward", time.clone(), pb.clone()),
                    ],
                ),
                Panel::new(
                    "flow (ml/s)",
                    vec![
                        Series::line("Q measured", time.clone(), q.clone()),
                        Series::line("Q+ forward", time.clone(), qf.clone()),
                        Series::line("Q− backward", time, qb.clone()),
                    ],
                ),
            ],
        )
    })?;
    report_written(&mut o, &files);
    emit(&o)
}

fn pwv(path: &Path, from: &str, to: &str, distance_cm: f64, time: &str) -> Result<()> {
    let mut o = String::new();
    if !(distance_cm.is_finite() && distance_cm > 0.0 && distance_cm <= MAX_DISTANCE_CM) {
        bail!(
            "--distance-cm must be a path length > 0 cm and at most {MAX_DISTANCE_CM} cm (an arterial path), not \
             {distance_cm} (is it in cm?)"
        );
    }
    let csv = Waveforms::read(path)?;
    let (a, b) = (csv.resolve(from, PRESSURE_SUFFIX)?, csv.resolve(to, PRESSURE_SUFFIX)?);
    // Feet of different quantities (a pressure's and a flow's) are not the same wave's arrival.
    let kind = |c: &str| {
        [("_mmhg", "pressure"), ("_ml_s", "flow"), ("_cm_s", "velocity")]
            .into_iter()
            .find(|(u, _)| c.ends_with(u))
            .map(|(_, k)| k)
    };
    if let (Some(ka), Some(kb)) = (kind(&a), kind(&b)) {
        if ka != kb {
            bail!(
                "{}: '{a}' is a {ka} and '{b}' a {kb}: foot-to-foot PWV compares the same quantity at two sites",
                path.display()
            );
        }
    }
    let sampling = csv.sampling(time, MIN_ROWS)?;
    warn_coarse(&csv, &sampling);
    let (p, d) = (csv.column(&a)?, csv.column(&b)?);
    let v = pulse_wave_velocity(&p, &d, sampling.dt, distance_cm, &BeatOptions::default())
        .with_context(|| format!("{}: pulse wave velocity from '{a}' to '{b}'", path.display()))?;
    outln!(
        o,
        "pulse wave velocity from '{a}' to '{b}' over {distance_cm} cm: {:.3} m/s = {:.1} cm/s",
        v.velocity / 100.0,
        v.velocity
    );
    let over = if csv.periodic_beat_s().is_some() {
        "1 declared periodic beat".to_string()
    } else {
        format!("{} beats", v.transit.delays_s.len())
    };
    outln!(o, "foot-to-foot delay: {:.2} ms (sd {:.2} ms) over {over}", 1e3 * v.transit.mean_s, 1e3 * v.transit.sd_s);
    let m_s = v.velocity / 100.0;
    if !(PWV_RANGE_M_S.0..=PWV_RANGE_M_S.1).contains(&m_s) {
        eprintln!(
            "warning: {}: a pulse wave velocity of {m_s:.3} m/s ({:.1} ms over {distance_cm} cm) is outside the \
             physiological range {}–{} m/s: check the distance, the columns and their order",
            path.display(),
            1e3 * v.transit.mean_s,
            PWV_RANGE_M_S.0,
            PWV_RANGE_M_S.1
        );
    }
    emit(&o)
}

fn features(
    path: &Path,
    column: Option<&str>,
    format: Format,
    time: &str,
    reference: Option<&str>,
    min_prominence: f64,
) -> Result<()> {
    if !(0.0..=1.0).contains(&min_prominence) {
        bail!("--min-prominence {min_prominence}: must be a fraction of the beat's largest value, within 0–1");
    }
    let mut o = String::new();
    let csv = Waveforms::read(path)?;
    let col = match column {
        Some(c) => csv.resolve(c, PRESSURE_SUFFIX)?,
        None => default_column(&csv, PRESSURE_SUFFIX, "--column")?,
    };
    let sampling = csv.sampling(time, MIN_ROWS)?;
    warn_coarse(&csv, &sampling);
    let x = csv.column(&col)?;
    if col.ends_with("_mmhg") {
        csv.check_mmhg(&col, &x)?;
    }
    let file = path.display().to_string();
    let options = FeatureOptions::default();
    // As extract_features does, in two steps: the beats are checked for regularity too.
    let beats = detect_beats(&x, sampling.dt, &options.beats).with_context(|| format!("{file}: column '{col}'"))?;
    let mut set =
        features_of_beats(&x, sampling.dt, &beats, &options).with_context(|| format!("{file}: column '{col}'"))?;
    warn_beats(&file, &col, &x, sampling.dt, &beats);
    // A declared periodic beat is analysed repeated: its copies are one beat, listed once (the mean is theirs).
    if csv.periodic_beat_s().is_some() {
        set.beats.truncate(1);
    }
    if col.ends_with("_mmhg") {
        if let Some(w) = small_pulse_pressure(set.mean.pulse_pressure) {
            eprintln!("warning: {file}: column '{col}': {w}");
        }
    }
    // Onsets as times of the file (a declared periodic beat is analysed repeated: folded back into its period).
    let onset = |b: &sphygmo::analysis::features::BeatFeatures| csv.file_time(&sampling, b.onset_s);
    if let Some(b) = set.beats.iter().find(|b| !(sampling.t0..=sampling.end()).contains(&onset(b))) {
        bail!(
            "{file}: column '{col}': internal error: a beat onset at {} s lies outside the file's time span \
             ({} to {} s)",
            onset(b),
            sampling.t0,
            sampling.end()
        );
    }
    let unit = ["mmhg", "cm_s", "ml_s"].into_iter().find(|u| col.ends_with(&format!("_{u}"))).unwrap_or("unit");
    // A velocity or flow: its systolic peaks and reverse flow, the systolic window ending at the same site's
    // pressure notch where the file has that pressure (a velocity's own dips are not the valve's closure).
    let flow = if unit == "cm_s" || unit == "ml_s" {
        let pressure_col = ["_velocity_cm_s", "_flow_ml_s"]
            .iter()
            .find_map(|suffix| col.strip_suffix(suffix))
            .map(|site| format!("{site}{PRESSURE_SUFFIX}"))
            .filter(|c| csv.has(c));
        let systole_end_s = match &pressure_col {
            Some(pc) => {
                let p = csv.column(pc)?;
                extract_features(&p, sampling.dt, &options)
                    .with_context(|| format!("{file}: column '{pc}' (the systolic window of '{col}')"))?
                    .mean
                    .time_to_notch_s
            }
            None => None,
        };
        let mut m = flow_markers_of_beats(
            &x,
            sampling.dt,
            &beats.onsets_s,
            systole_end_s,
            options.notch_window,
            options.lowpass_hz,
            min_prominence,
        )
        .with_context(|| format!("{file}: column '{col}'"))?;
        if csv.periodic_beat_s().is_some() {
            m.truncate(1);
        }
        Some(m)
    } else {
        None
    };
    // The amplification against a reference column, each over its own beats.
    let amplification = match reference {
        Some(r) => {
            let rc = csv.resolve(r, PRESSURE_SUFFIX)?;
            let rx = csv.column(&rc)?;
            let rm = extract_features(&rx, sampling.dt, &options)
                .with_context(|| format!("{file}: reference column '{rc}'"))?
                .mean;
            Some((rc, set.mean.pulse_pressure / rm.pulse_pressure, set.mean.systolic - rm.systolic))
        }
        None => None,
    };
    let volume_unit = if unit == "ml_s" { "ml" } else { "cm" };
    match format {
        Format::Json => {
            let beats: Vec<_> = set
                .beats
                .iter()
                .map(|b| {
                    let mut v = serde_json::to_value(b).expect("features serialize");
                    v["onset_s"] = serde_json::json!(onset(b));
                    v
                })
                .collect();
            let mut doc = serde_json::json!({
                "file": path.display().to_string(),
                "column": col,
                "unit": unit,
                "beats": beats,
                "mean": set.mean,
            });
            if let Some(m) = &flow {
                let mut m = serde_json::to_value(m).expect("markers serialize");
                for b in m.as_array_mut().into_iter().flatten() {
                    let t = b["onset_s"].as_f64().unwrap_or(f64::NAN);
                    b["onset_s"] = serde_json::json!(csv.file_time(&sampling, t));
                }
                doc["flow_markers"] = m;
            }
            if let Some((rc, ratio, diff)) = &amplification {
                doc["amplification"] = serde_json::json!({
                    "reference": rc,
                    "pulse_pressure_ratio": ratio,
                    "systolic_difference": diff,
                });
            }
            outln!(o, "{}", serde_json::to_string_pretty(&doc).expect("json"));
        }
        Format::Csv => {
            let mut header = format!(
                "beat,onset_s,period_s,mean_{unit},systolic_{unit},diastolic_{unit},pulse_pressure_{unit},\
                 max_dpdt_{unit}_s,time_to_peak_s,time_to_notch_s"
            );
            if flow.is_some() {
                header += &format!(
                    ",systolic_peaks,peak_times_s,second_peak_prominence,reverse_volume_{volume_unit},\
                     reverse_start_s,reverse_duration_s"
                );
            } else {
                header += ",inflection_time_s,augmentation_index";
            }
            if amplification.is_some() {
                header += &format!(",pp_amplification,systolic_difference_{unit}");
            }
            outln!(o, "{header}");
            let extra = |i: Option<usize>, f: &Features| -> String {
                match (&flow, i) {
                    (Some(m), Some(i)) => m.get(i).map_or(",,,,,".to_string(), flow_cells),
                    (Some(m), None) => flow_mean_cells(m),
                    (None, _) => format!(
                        ",{},{}",
                        f.inflection_time_s.map_or(String::new(), |t| format!("{t:.4}")),
                        f.augmentation_index.map_or(String::new(), |a| format!("{a:.4}"))
                    ),
                }
            };
            let blank_amplification = if amplification.is_some() { ",," } else { "" };
            for (i, b) in set.beats.iter().enumerate() {
                outln!(
                    o,
                    "{},{:.4},{}{}{blank_amplification}",
                    i + 1,
                    onset(b),
                    feature_cells(&b.features),
                    extra(Some(i), &b.features)
                );
            }
            let amp = amplification.as_ref().map_or(String::new(), |(_, r, d)| format!(",{r:.4},{d:.3}"));
            outln!(o, "mean,,{}{}{amp}", feature_cells(&set.mean), extra(None, &set.mean));
        }
    }
    emit(&o)
}

/// "wrote A" or "wrote A, B and C".
fn report_written(o: &mut String, files: &[PathBuf]) {
    let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    match names.split_last() {
        Some((last, [])) => outln!(o, "wrote {last}"),
        Some((last, rest)) => outln!(o, "wrote {} and {last}", rest.join(", ")),
        None => {}
    }
}

/// A velocity or flow beat's marker cells (CSV, leading comma).
fn flow_cells(m: &FlowBeatMarkers) -> String {
    let times: Vec<String> = m.systolic_peaks.iter().map(|p| format!("{:.4}", p.time_s)).collect();
    let r = &m.reverse_flow;
    format!(
        ",{},{},{:.4},{:.4},{},{:.4}",
        m.systolic_peaks.len(),
        times.join(";"),
        m.second_peak_prominence,
        r.volume,
        if r.duration_s > 0.0 { format!("{:.4}", r.start_s) } else { String::new() },
        r.duration_s
    )
}

/// The mean over beats of a velocity or flow's marker cells (peak count, second-peak prominence, reverse volume
/// and duration; times are per beat only).
fn flow_mean_cells(m: &[FlowBeatMarkers]) -> String {
    let n = m.len().max(1) as f64;
    let avg = |f: fn(&FlowBeatMarkers) -> f64| m.iter().map(f).sum::<f64>() / n;
    format!(
        ",{:.3},,{:.4},{:.4},,{:.4}",
        avg(|b| b.systolic_peaks.len() as f64),
        avg(|b| b.second_peak_prominence),
        avg(|b| b.reverse_flow.volume),
        avg(|b| b.reverse_flow.duration_s)
    )
}

fn feature_cells(f: &Features) -> String {
    format!(
        "{:.4},{:.3},{:.3},{:.3},{:.3},{:.1},{:.4},{}",
        f.period_s,
        f.mean,
        f.systolic,
        f.diastolic,
        f.pulse_pressure,
        f.max_dpdt,
        f.time_to_peak_s,
        f.time_to_notch_s.map_or(String::new(), |t| format!("{t:.4}"))
    )
}
