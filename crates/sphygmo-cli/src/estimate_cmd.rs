//! `sphygmo estimate`: the six parameters of a measured pulse (Section 4.5.3), from a library's surrogates.
//!
//! The pulse is one column of a waveform CSV (a `time_s` column and pressure in mmHg, as `simulate` writes or as
//! exported from a monitor); its features are read over all its complete beats and averaged, with the library's
//! feature options. Several signals at once (issue #16): `--pulse SITE=FILE[:COL]` repeated (pressure at several
//! sites) and `--velocity SITE=FILE[:COL]` (cm/s), one surrogate per (site, feature) and the misfit (5.1) summed
//! over them; `--features` takes the shape and velocity features too. With `--wave-speed-cm-s` and `--height-cm` the features are first moved to the model's scale
//! by (4.3.1)–(4.3.5) (c0 = 462 cm/s, L = 165 cm) and the estimates moved back to the patient's.
//!
//! The heart rate is read from the measured period (60 / the mean beat period) and held there, when the library's
//! HR range holds it (`--free-hr` estimates it with the others); the answer is checked by re-running the library's
//! model at the estimate (`sphygmo::estimate::check`; one run of the reduced distributed model, `--no-check` skips
//! it) and comparing its features with the measured ones.
//!
//! Refused (exit 1): a time column that is not in seconds (e.g. in ms), a pressure that is not plausibly in mmHg
//! (kPa, Pa, negative), and every error of the reading. Warned (standard error, and `warnings` in `--json`; with
//! `--strict` exit 2 after the estimate is printed): an incomplete library, irregular or dissimilar beats, a
//! measured feature outside the library's range, a parameter on a bound of the space, a misfit above the
//! surrogates' own error, fewer features than free parameters (see `sphygmo::estimate::inversion::assess`), a
//! sampling below 100 Hz, or too coarse for the measured upstroke (`low_sampling_rate`), a pulse pressure below
//! 5 mmHg, a measured heart rate outside the library's range (`hr_outside_space`), and a re-run at the estimate
//! that misses the measured features by more than 3 × the surrogates' error (`residual_above_surrogate_error`).

use crate::library_cmd::{library_network, load_library};
use crate::network_cmd::NetworkArg;
use crate::waveform_csv::Waveforms;
use anyhow::{bail, Context, Result};
use clap::Args;
use sphygmo::estimate::check::check_estimate;
use sphygmo::estimate::inversion::{
    EstimationError, Feature, InversionOptions, Observable, Scaling, SignalKind, SHAPE_FEATURES, THESIS_FEATURES,
    VELOCITY_FEATURES,
};
use sphygmo::estimate::mcmc::SamplerOptions;
use sphygmo::estimate::posterior::Posterior;
use sphygmo::estimate::pulse::{
    add_posterior, estimate_point, MeasuredSignal, PosteriorRequest, PulseRequest, PulseWarning, WarningSubject,
};
use sphygmo::estimate::shepard::ShepardOptions;
use sphygmo::estimate::{Axis, EstimationPoint};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub struct EstimateArgs {
    /// The library directory (`sphygmo library build`).
    #[arg(long, value_name = "DIR")]
    pub library: PathBuf,
    #[command(flatten)]
    pub network: NetworkArg,
    /// The waveform CSV: a time column (s, sampled at 20 Hz or more; below 100 Hz with a warning) and pressure
    /// columns (mmHg). Beats are detected up to 200 bpm (a faster pulse is read at half its rate). Or give the
    /// pulse(s) with --pulse.
    #[arg(long, value_name = "FILE.csv")]
    pub waveform: Option<PathBuf>,
    /// A pressure pulse at a library site, SITE=FILE[:COL] (mmHg; COL by default `{SITE}_pressure_mmhg`),
    /// instead of --waveform/--site/--column; repeatable for several sites at once (e.g. `--pulse radial=r.csv
    /// --pulse carotid=c.csv:p_mmhg`): the pressure features of --features are matched at every site, the misfit
    /// (5.1) summed over them.
    #[arg(long = "pulse", value_name = "SITE=FILE[:COL]", conflicts_with_all = ["waveform", "column"])]
    pub pulse: Vec<String>,
    /// A blood velocity at a library site, SITE=FILE[:COL] (cm/s, e.g. Doppler; COL by default
    /// `{SITE}_velocity_cm_s`; repeatable): adds the velocity features of --features (by default peak_velocity,
    /// mean_velocity, time_to_peak_velocity) at that site. Needs a library built with velocity beats.
    #[arg(long = "velocity", value_name = "SITE=FILE[:COL]")]
    pub velocity: Vec<String>,
    /// The measurement site (one of the library's sites); the column read is `{site}_pressure_mmhg` unless
    /// `--column` names another.
    #[arg(long, default_value = "radial")]
    pub site: String,
    /// The pressure column (mmHg), if not `{site}_pressure_mmhg`.
    #[arg(long, value_name = "COL")]
    pub column: Option<String>,
    /// The time column (s).
    #[arg(long, default_value = "time_s", value_name = "COL")]
    pub time: String,
    /// Hold parameters at known values, NAME=VALUE[,NAME=VALUE]: hr (bpm), elv_max (mmHg/ml), edv (ml), omega
    /// (% of the cycle), cvp (mmHg), svr (PRU), or their column names (hr_bpm, elv_max_mmhg_ml, edv_ml,
    /// omega_percent, cvp_mmhg, svr_pru); the old elv_max_dyn_cm5 (dyn/cm⁵) is still accepted; e.g.
    /// `--fix cvp=5,hr=72` (the thesis fixes CVP, or HR).
    #[arg(long = "fix", value_name = "NAME=VALUE,...")]
    pub fix: Vec<String>,
    #[command(flatten)]
    pub common: EstimationArgs,
    /// The patient's aortic wave speed (cm/s), to non-dimensionalize by (4.3.1)–(4.3.5); needs --height-cm.
    #[arg(long, value_name = "CM_S")]
    pub wave_speed_cm_s: Option<f64>,
    /// The patient's height (cm), the length scale L; needs --wave-speed-cm-s.
    #[arg(long, value_name = "CM")]
    pub height_cm: Option<f64>,
    /// Print JSON instead of a table (with a `warnings` array of {kind, message}).
    #[arg(long)]
    pub json: bool,
    /// Exit with code 2 if there is any warning (the estimate is still printed). Without it, warnings go to
    /// standard error and the exit code is 0.
    #[arg(long)]
    pub strict: bool,
    /// Skip the check (re-running the library's model at the estimate, one run, and comparing its features with the
    /// measured ones).
    #[arg(long)]
    pub no_check: bool,
}

/// Exit code of `estimate --strict` when there are warnings.
pub const EXIT_WARNINGS: u8 = 2;

/// A warning: its kind (machine-readable) and its message.
struct Warning {
    kind: &'static str,
    message: String,
}

/// Options shared by `estimate` and `selftest`.
#[derive(Args, Clone)]
pub struct EstimationArgs {
    /// The features to match, comma-separated, from: mean, systolic, diastolic, pulse_pressure (pp), max_dpdt,
    /// time_to_peak, period, time_to_notch (notch), inflection_time (the systolic inflection, s) and
    /// augmentation_index (aix; dimensionless, and matched relatively like the others, so poor near zero). A
    /// pulse or library run without the feature (no notch, no inflection) cannot use it. The beat's shape
    /// (issue #16; dimensionless): harmonic2_re, harmonic2_im, harmonic3_re, harmonic3_im, harmonic4_re,
    /// harmonic4_im (1 + the real or imaginary part of H_k/H_1 phase-normalized: c_k = (|H_k|/|H_1|)
    /// e^{i(φ_k − kφ_1)}), harmonic2_amplitude .. harmonic4_amplitude (|c_k|); `shape` = the six parts. A velocity
    /// beat's (needs a velocity signal and a library with velocity beats): peak_velocity (cm/s), mean_velocity
    /// (cm/s, VTI / period), time_to_peak_velocity (s); `velocity` = the three. Default: the thesis's six
    /// (Section 4.5.4): mean, systolic, pulse_pressure, max_dpdt, time_to_peak, period.
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub features: Vec<String>,
    /// Start points of the minimization (the best-matching library runs).
    #[arg(long, default_value_t = 6, value_name = "N")]
    pub starts: usize,
    /// Nodes in each Shepard quadratic fit (N_q ≥ 27 in 6-D); default 41.
    #[arg(long, value_name = "N")]
    pub nq: Option<usize>,
    /// Nodes within each Shepard radius of influence (N_w); default 54.
    #[arg(long, value_name = "N")]
    pub nw: Option<usize>,
    /// Estimate the heart rate with the others, rather than fix it at 60 / the measured mean beat period.
    #[arg(long)]
    pub free_hr: bool,
    /// Skip the posterior (the 90 % credible intervals, correlations and verdicts): the point estimate only.
    #[arg(long)]
    pub no_intervals: bool,
    /// Steps of the posterior's ensemble sampler kept after its burn-in (of a third as many), each moving every
    /// walker (4 per free parameter) once.
    #[arg(long, default_value_t = 2000, value_name = "N")]
    pub sampler_steps: usize,
    /// Seed of the posterior's sampler.
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub sampler_seed: u64,
}

impl EstimationArgs {
    pub fn features(&self) -> Result<Vec<Feature>> {
        if self.features.is_empty() {
            return Ok(THESIS_FEATURES.to_vec());
        }
        let mut out = Vec::new();
        for f in &self.features {
            let group: Vec<Feature> = match f.trim() {
                "shape" => SHAPE_FEATURES.to_vec(),
                "velocity" => VELOCITY_FEATURES.to_vec(),
                "thesis" => THESIS_FEATURES.to_vec(),
                name => vec![Feature::parse(name).with_context(|| {
                    let known: Vec<&str> = Feature::ALL.iter().map(|f| f.name()).collect();
                    format!(
                        "--features: unknown feature `{f}`; known: {} (and the groups thesis, shape, velocity)",
                        known.join(", ")
                    )
                })?],
            };
            for feature in group {
                if out.contains(&feature) {
                    bail!("--features: `{}` is given twice", feature.name());
                }
                out.push(feature);
            }
        }
        Ok(out)
    }

    /// The posterior's request, with the library's calibrated model discrepancy per feature if there is one; None
    /// under --no-intervals.
    pub fn posterior(&self, discrepancy: Option<Vec<f64>>) -> Result<Option<PosteriorRequest>> {
        if self.no_intervals {
            return Ok(None);
        }
        if !(100..=100_000).contains(&self.sampler_steps) {
            bail!("--sampler-steps must lie in 100..=100000, got {}", self.sampler_steps);
        }
        let sampler = SamplerOptions {
            steps: self.sampler_steps,
            burn_in: self.sampler_steps.div_ceil(3),
            seed: self.sampler_seed,
            ..SamplerOptions::default()
        };
        Ok(Some(PosteriorRequest { sampler, discrepancy }))
    }

    pub fn shepard(&self) -> ShepardOptions {
        ShepardOptions { nq: self.nq, nw: self.nw }
    }

    pub fn inversion(&self) -> Result<InversionOptions> {
        if self.starts == 0 || self.starts > 100 {
            bail!("--starts must lie in 1..=100, got {}", self.starts);
        }
        Ok(InversionOptions { starts: self.starts, ..InversionOptions::default() })
    }
}

/// The estimation parameters' names at the command line (those of `simulate --reduced --set`) and units.
pub fn axis_flag(axis: Axis) -> (&'static str, &'static str) {
    (axis.short_name(), axis.clinical_unit())
}

/// An estimation parameter by any of its names ([`Axis::from_user_name`]).
pub fn axis_by_flag(name: &str) -> Result<Axis> {
    Axis::from_user_name(name).map(|(axis, _)| axis).with_context(|| {
        format!("unknown parameter `{}`; the estimation parameters are {}", name.trim(), Axis::user_names())
    })
}

/// `--fix hr=72,cvp=5` to per-axis values in the space's units; a parameter given twice is an error.
fn parse_fixed(specs: &[String]) -> Result<[Option<f64>; 6]> {
    let mut fixed = [None; 6];
    for spec in specs.iter().flat_map(|s| s.split(',')).filter(|s| !s.trim().is_empty()) {
        let (name, value) =
            spec.split_once('=').with_context(|| format!("--fix `{spec}` is not NAME=VALUE (e.g. cvp=5)"))?;
        let v: f64 = value.trim().parse().with_context(|| format!("--fix `{spec}`: `{value}` is not a number"))?;
        let (axis, v) = Axis::parse_user_value(name, v).with_context(|| format!("--fix `{spec}`"))?;
        if fixed[axis.index()].is_some() {
            bail!("--fix: `{}` is fixed twice (give each parameter once)", axis_flag(axis).0);
        }
        fixed[axis.index()] = Some(v);
    }
    Ok(fixed)
}

/// The posterior as printed: per free parameter its median and 90 % credible interval in clinical units, the
/// interval's width as a fraction of the parameter's range and the verdict; then the trade-offs.
fn write_posterior(s: &mut String, post: &Posterior) {
    let _ = writeln!(
        s,
        "posterior ({} samples): {:<16} {:>10} {:>23}  {:>7}  verdict",
        post.samples, "parameter", "median", "90 % credible interval", "width"
    );
    for q in &post.parameters {
        let a = q.axis;
        let interval = format!("{:.3} – {:.3}", a.to_clinical(q.lo90), a.to_clinical(q.hi90));
        let _ = writeln!(
            s,
            "  {:<16} {:>10.3} {interval:>23} {:>4.0} %  {}  ({})",
            a.short_name(),
            a.to_clinical(q.median),
            100.0 * q.width_fraction,
            q.verdict.words(),
            a.clinical_unit()
        );
    }
    if post.trade_offs.is_empty() {
        let _ = writeln!(s, "no trade-off: no two free parameters correlate by 0.5 or more in the posterior");
    }
    for t in &post.trade_offs {
        let how = if t.correlation > 0.0 { "rise together" } else { "trade against each other" };
        let _ = writeln!(
            s,
            "trade-off: {} and {} {how} (posterior correlation {:+.2}): the pulse fixes a combination of them",
            t.a.short_name(),
            t.b.short_name(),
            t.correlation
        );
    }
}

/// One line per parameter: name, value in clinical units ([`Axis::to_clinical`]), unit.
pub fn describe_point(p: &EstimationPoint) -> Vec<(String, f64, &'static str)> {
    let words = |a: Axis| match a {
        Axis::HeartRate => "heart rate",
        Axis::ElvMax => "peak LV elastance Elv,max",
        Axis::Edv => "end-diastolic volume EDV",
        Axis::Omega => "ejection period Ω",
        Axis::Cvp => "central venous pressure CVP",
        Axis::Svr => "systemic vascular resistance SVR",
    };
    Axis::ALL
        .iter()
        .map(|&a| {
            let unit = if a == Axis::Omega { "% of the cycle" } else { a.clinical_unit() };
            (words(a).to_string(), a.to_clinical(p.get(a)), unit)
        })
        .collect()
}

/// A signal given as `SITE=FILE[:COL]` (`--pulse`, `--velocity`).
#[derive(Debug, Clone, PartialEq)]
pub struct SignalSpec {
    pub site: String,
    pub file: PathBuf,
    /// The column, if not the site's default.
    pub column: Option<String>,
}

/// Parse `SITE=FILE[:COL]` for `flag`; the site must be one of `sites` (the library's). A `:` followed by a path
/// separator (a Windows drive, `C:\x.csv`) belongs to the file.
pub fn parse_signal_spec(flag: &str, spec: &str, sites: &[String]) -> Result<SignalSpec> {
    let (site, rest) = spec
        .split_once('=')
        .with_context(|| format!("{flag} `{spec}` is not SITE=FILE[:COL] (e.g. {flag} radial=pulse.csv:p_mmhg)"))?;
    let site = site.trim();
    if site.is_empty() || rest.trim().is_empty() {
        bail!("{flag} `{spec}`: the site and the file must both be given (SITE=FILE[:COL])");
    }
    if !sites.iter().any(|s| s == site) {
        bail!("{flag} `{spec}`: unknown site `{site}`; the library's sites are {}", sites.join(", "));
    }
    let (file, column) = match rest.rsplit_once(':') {
        Some((file, col)) if !col.starts_with(['\\', '/']) => {
            if file.is_empty() || col.trim().is_empty() {
                bail!("{flag} `{spec}`: an empty file or column around `:` (SITE=FILE[:COL])");
            }
            (file, Some(col.trim().to_string()))
        }
        _ => (rest, None),
    };
    Ok(SignalSpec { site: site.to_string(), file: PathBuf::from(file), column })
}

/// A signal read from its file: its spec, kind, column, samples and sampling.
struct ReadSignal {
    spec: SignalSpec,
    kind: SignalKind,
    column: String,
    samples: Vec<f64>,
    waveforms: Waveforms,
    sampling: crate::waveform_csv::Sampling,
}

fn read_signal(spec: SignalSpec, kind: SignalKind, time: &str) -> Result<ReadSignal> {
    let w = Waveforms::read(&spec.file)?;
    let suffix = match kind {
        SignalKind::Pressure => "_pressure_mmhg",
        SignalKind::Velocity => "_velocity_cm_s",
    };
    let column = match &spec.column {
        Some(c) => c.clone(),
        None => w.resolve_site(&spec.site, suffix)?,
    };
    let sampling = w.sampling(time, 16)?;
    let samples = w.column(&column)?;
    if kind == SignalKind::Pressure {
        // The library is in mmHg: a pulse in another unit would be matched, confidently, to the wrong state.
        w.check_mmhg(&column, &samples)?;
    }
    Ok(ReadSignal { spec, kind, column, samples, waveforms: w, sampling })
}

pub fn run(args: EstimateArgs) -> Result<ExitCode> {
    let library = load_library(&args.library)?;
    let net = library_network(&args.network, &library)?;
    let features = args.common.features()?;
    let fixed = parse_fixed(&args.fix)?;
    let scaling = match (args.wave_speed_cm_s, args.height_cm) {
        (None, None) => None,
        (Some(c), Some(l)) => {
            let rho = net.description().blood.density_g_cm3;
            Some((Scaling::new(c, l, rho)?, Scaling::model(rho)))
        }
        _ => bail!("--wave-speed-cm-s and --height-cm go together (the scales c0 and L of (4.3.1)–(4.3.5))"),
    };
    // The signals: the old single pulse (--waveform, --site, --column) or the --pulse list, and the velocities.
    let sites = &library.header.sites;
    let mut specs: Vec<(SignalSpec, SignalKind)> = Vec::new();
    match (&args.waveform, args.pulse.is_empty()) {
        (Some(file), true) => specs.push((
            SignalSpec { site: args.site.clone(), file: file.clone(), column: args.column.clone() },
            SignalKind::Pressure,
        )),
        (None, false) => {
            for p in &args.pulse {
                specs.push((parse_signal_spec("--pulse", p, sites)?, SignalKind::Pressure));
            }
        }
        (Some(_), false) => bail!("--waveform and --pulse are two ways to give the pulse: use one"),
        (None, true) => bail!("no pulse: give --waveform FILE (with --site, --column) or --pulse SITE=FILE[:COL]"),
    }
    for v in &args.velocity {
        specs.push((parse_signal_spec("--velocity", v, sites)?, SignalKind::Velocity));
    }
    let pressure_features: Vec<Feature> =
        features.iter().copied().filter(|f| f.signal() == SignalKind::Pressure).collect();
    let mut velocity_features: Vec<Feature> =
        features.iter().copied().filter(|f| f.signal() == SignalKind::Velocity).collect();
    if args.velocity.is_empty() && !velocity_features.is_empty() {
        bail!("--features: the velocity features need a velocity signal (--velocity SITE=FILE[:COL])");
    }
    if velocity_features.is_empty() {
        velocity_features = VELOCITY_FEATURES.to_vec();
    }
    let read: Vec<ReadSignal> =
        specs.into_iter().map(|(spec, kind)| read_signal(spec, kind, &args.time)).collect::<Result<_>>()?;
    let signals: Vec<MeasuredSignal<'_>> = read
        .iter()
        .map(|r| MeasuredSignal {
            site: r.spec.site.clone(),
            kind: r.kind,
            samples: &r.samples,
            dt: r.sampling.dt,
            features: match r.kind {
                SignalKind::Pressure => pressure_features.clone(),
                SignalKind::Velocity => velocity_features.clone(),
            },
        })
        .collect();
    let observables: Vec<Observable> =
        signals.iter().flat_map(|s| s.features.iter().map(|&f| Observable::new(&s.site, f))).collect();
    // The calibrated discrepancy of every signal's features, or none (`no_discrepancy`) if one lacks it.
    let blocks: Vec<(&str, &[Feature])> = signals.iter().map(|s| (s.site.as_str(), s.features.as_slice())).collect();
    let discrepancy = crate::library_cmd::load_discrepancy(&args.library, &library, &blocks)?;
    let request = PulseRequest {
        site: read[0].spec.site.clone(),
        features: pressure_features.clone(),
        fixed,
        scaling,
        shepard: args.common.shepard(),
        inversion: args.common.inversion()?,
        posterior: args.common.posterior(discrepancy)?,
        hr_from_period: !args.common.free_hr,
    };
    let mut point = estimate_point(&library, &signals, &request).map_err(|e| match e {
        EstimationError::Pulse(_) if read.len() == 1 => anyhow::Error::new(e).context(format!(
            "{}: cannot read the pulse features of '{}'",
            read[0].waveforms.path().display(),
            read[0].column
        )),
        EstimationError::Pulse(_) => {
            let which: Vec<String> =
                read.iter().map(|r| format!("{} '{}'", r.waveforms.path().display(), r.column)).collect();
            anyhow::Error::new(e).context(format!("cannot read the features of one of {}", which.join(", ")))
        }
        other => other.into(),
    })?;
    // The check (one run of the library's model at the point estimate) and the posterior (the sampler over the
    // surrogates) are independent: on two threads, the estimate costs the longer of them, not their sum.
    let at_point = point.estimate.clone();
    let (checked, sampled) = rayon::join(
        || (!args.no_check).then(|| check_estimate(&net, &library, &request, &at_point)),
        || add_posterior(&mut point, &request),
    );
    sampled?;
    let result = point.estimate;
    let (w, column) = (&read[0].waveforms, read[0].column.clone());
    let several = read.len() > 1;
    // The library's warnings, the record's sampling, then the pulse's and the fit's, each named by what it concerns.
    let mut warnings: Vec<Warning> = Vec::new();
    let said = |pw: &PulseWarning| {
        let message = match pw.subject {
            WarningSubject::Library => format!("library {}: {}", args.library.display(), pw.message),
            WarningSubject::Pulse if several => pw.message.clone(),
            WarningSubject::Pulse => format!("{}: '{column}': {}", w.path().display(), pw.message),
            WarningSubject::Fit => pw.message.clone(),
        };
        Warning { kind: pw.kind, message }
    };
    let (library_warnings, others): (Vec<&PulseWarning>, Vec<&PulseWarning>) =
        result.warnings.iter().partition(|pw| pw.subject == WarningSubject::Library);
    warnings.extend(library_warnings.into_iter().map(said));
    // The estimate's own low_sampling_rate (the upstroke's samples) says more than the record's coarse_sampling.
    let low = others.iter().any(|pw| pw.kind == "low_sampling_rate");
    for r in read.iter().filter(|_| !low) {
        if let Some(note) = r.sampling.coarse_note() {
            let message = format!("{}: {note}", r.waveforms.path().display());
            if !warnings.iter().any(|w| w.message == message) {
                warnings.push(Warning { kind: "coarse_sampling", message });
            }
        }
    }
    warnings.extend(others.into_iter().map(said));
    // A re-run that fails (the estimate's point diverges, say) is a reason not to trust the estimate, not a reason
    // to withhold it: a warning, as the other reasons are.
    let check = match checked {
        None => None,
        Some(Ok(checked)) => {
            if let Some(pw) = checked.warning() {
                warnings.push(said(&pw));
            }
            Some(checked)
        }
        Some(Err(e)) => {
            warnings.push(Warning {
                kind: "check_failed",
                message: format!("the library's model re-run at the estimate failed, so it is unchecked: {e}"),
            });
            None
        }
    };

    for w in &warnings {
        eprintln!("warning: {}", w.message);
    }
    let code = if args.strict && !warnings.is_empty() { ExitCode::from(EXIT_WARNINGS) } else { ExitCode::SUCCESS };
    let (point, estimate, measured, set, fixed) =
        (result.point, &result.estimate, result.measured.as_slice(), &result.pulse, result.fixed);
    let scaling = &request.scaling;

    if args.json {
        let params = result.parameters_json();
        let feats: Vec<serde_json::Value> = observables
            .iter()
            .zip(measured)
            .zip(&estimate.predicted)
            .map(|((o, m), p)| {
                serde_json::json!({"site": o.site, "feature": o.feature.name(), "measured": m, "surrogate": p})
            })
            .collect();
        let signals_json: Vec<serde_json::Value> = read
            .iter()
            .map(|r| {
                serde_json::json!({"site": r.spec.site, "signal": r.kind.to_string(),
                    "file": r.waveforms.path().display().to_string(), "column": r.column})
            })
            .collect();
        let out = serde_json::json!({
            "site": read[0].spec.site,
            "column": column,
            "signals": signals_json,
            "beats": if w.periodic_beat_s().is_some() { 1 } else { set.beats.len() },
            "periodic_beat": w.periodic_beat_s().is_some(),
            "parameters": params,
            "features": feats,
            "misfit": estimate.misfit,
            "model_scale": scaling.is_some(),
            "library_runs": result.library_runs,
            "posterior": result.posterior_json(&observables.iter().map(|o| o.to_string()).collect::<Vec<_>>()),
            "hr_from_period": result.hr_from_period,
            "check": check.as_ref().map(|c| serde_json::json!({
                "features": c.features.iter().map(|f| serde_json::json!({
                    "name": f.feature.name(),
                    "measured": f.measured,
                    "resimulated": f.resimulated,
                    "relative": f.relative,
                })).collect::<Vec<_>>(),
                "rms": c.rms,
                "surrogate_rms": c.surrogate_rms,
                "converged": c.converged,
            })),
            "warnings": warnings
                .iter()
                .map(|w| serde_json::json!({"kind": w.kind, "message": w.message}))
                .collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(code);
    }
    let mut s = String::new();
    let beats_said = match w.periodic_beat_s() {
        Some(period) => format!("1 declared periodic beat of {period} s"),
        None => format!("{} beats", set.beats.len()),
    };
    let moved = if scaling.is_some() { " (features moved to the model's scale by (4.3.1)–(4.3.5))" } else { "" };
    if several {
        for r in &read {
            let _ = writeln!(s, "{} {}: {} '{}'", r.spec.site, r.kind, r.waveforms.path().display(), r.column);
        }
        let _ = writeln!(
            s,
            "first pulse: {beats_said}; {} surrogates from {} library runs, misfit summed over the signals{moved}",
            observables.len(),
            result.library_runs,
        );
    } else {
        let _ = writeln!(
            s,
            "{}: '{column}', {beats_said}; {} surrogates from {} library runs at the {} site{moved}",
            w.path().display(),
            observables.len(),
            result.library_runs,
            read[0].spec.site,
        );
    }
    if let Some(hr) = result.hr_from_period {
        let _ = writeln!(s, "HR {hr:.1} bpm (from the measured period)");
    }
    let _ = writeln!(s, "{:<34} {:>10}  unit", "parameter", "estimate");
    for (k, (name, v, unit)) in describe_point(&point).into_iter().enumerate() {
        let tag = match (fixed[k].is_some(), k == Axis::HeartRate.index() && result.hr_from_period.is_some()) {
            (true, true) => "  (fixed at the measured period's)",
            (true, false) => "  (fixed)",
            _ => "",
        };
        let _ = writeln!(s, "{name:<34} {v:>10.3}  {unit}{tag}");
    }
    if let Some(post) = &result.posterior {
        write_posterior(&mut s, post);
    }
    let width = if several { 32 } else { 22 };
    let _ = writeln!(s, "{:<width$} {:>12} {:>12} {:>9}", "feature", "measured", "surrogate", "rel. err");
    for ((o, m), p) in observables.iter().zip(measured).zip(&estimate.predicted) {
        let name = if several { o.to_string() } else { o.feature.name().to_string() };
        let _ = writeln!(s, "{name:<width$} {m:>12.4} {p:>12.4} {:>8.2}%", 100.0 * (p - m) / m);
    }
    let _ = writeln!(
        s,
        "misfit (5.1) Σ((F_s − F_p)/F_p)² = {:.3e} ({} evaluations)",
        estimate.misfit, estimate.evaluations
    );
    if let Some(c) = &check {
        let _ = writeln!(
            s,
            "check: the model re-run at the estimate{}",
            if c.converged { "" } else { " (not steady within the library's beat limit)" }
        );
        let _ = writeln!(s, "{:<22} {:>12} {:>12} {:>9}", "feature", "measured", "re-run", "rel. err");
        for f in &c.features {
            let _ = writeln!(
                s,
                "{:<22} {:>12.4} {:>12.4} {:>8.2}%",
                f.feature.name(),
                f.measured,
                f.resimulated,
                100.0 * f.relative
            );
        }
        let _ = writeln!(
            s,
            "residual {:.2} % RMS; the surrogates' leave-one-out error {:.2} % RMS",
            100.0 * c.rms,
            100.0 * c.surrogate_rms
        );
    }
    if !warnings.is_empty() {
        let _ = writeln!(s, "{} warning(s) on standard error: read them before using this estimate", warnings.len());
    }
    print!("{s}");
    Ok(code)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sites() -> Vec<String> {
        vec!["radial".into(), "carotid".into()]
    }

    #[test]
    fn a_signal_is_site_equals_file_with_an_optional_column() {
        let s = parse_signal_spec("--pulse", "radial=data/r.csv:p_mmhg", &sites()).unwrap();
        assert_eq!(s, SignalSpec { site: "radial".into(), file: "data/r.csv".into(), column: Some("p_mmhg".into()) });
        let s = parse_signal_spec("--velocity", "carotid=c.csv", &sites()).unwrap();
        assert_eq!((s.site.as_str(), s.file.to_str(), s.column), ("carotid", Some("c.csv"), None));
        // A Windows drive's colon belongs to the file.
        let s = parse_signal_spec("--pulse", r"radial=C:\data\r.csv", &sites()).unwrap();
        assert_eq!((s.file.to_str(), s.column), (Some(r"C:\data\r.csv"), None));
        for (bad, needle) in [
            ("r.csv", "is not SITE=FILE[:COL]"),
            ("radial=", "must both be given"),
            ("=r.csv", "must both be given"),
            ("radial=r.csv:", "empty file or column"),
            ("radial=:p", "empty file or column"),
            ("femoral=f.csv", "unknown site `femoral`; the library's sites are radial, carotid"),
        ] {
            let e = parse_signal_spec("--pulse", bad, &sites()).unwrap_err().to_string();
            assert!(e.contains(needle) && e.contains("--pulse"), "{bad}: {e}");
        }
    }

    #[test]
    fn features_accept_the_shape_and_velocity_names_and_groups() {
        fn args(list: &[&str]) -> EstimationArgs {
            EstimationArgs {
                features: list.iter().map(|s| s.to_string()).collect(),
                starts: 6,
                nq: None,
                nw: None,
                free_hr: false,
                no_intervals: false,
                sampler_steps: 2000,
                sampler_seed: 1,
            }
        }
        let f = args(&["mean", "harmonic2_re", "peak_velocity"]).features().unwrap();
        assert_eq!(f, vec![Feature::Mean, Feature::HarmonicRe(2), Feature::PeakVelocity]);
        let f = args(&["thesis", "shape", "velocity"]).features().unwrap();
        assert_eq!(f.len(), 6 + 6 + 3);
        assert!(args(&["shape", "harmonic3_im"]).features().unwrap_err().to_string().contains("given twice"));
        assert!(args(&["harmonic9_re"]).features().unwrap_err().to_string().contains("unknown feature"));
    }
}
