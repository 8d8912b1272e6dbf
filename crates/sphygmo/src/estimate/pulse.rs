//! The estimate of Section 4.5.3 from one measured pressure pulse, end to end: the pulse features of Figure 4.1
//! averaged over its beats, optionally moved to the model's scale by (4.3.1)–(4.3.5), one Shepard surrogate per
//! feature from the library's runs at the pulse's site, the inversion of (5.1), and every reason not to trust the
//! result ([`PulseWarning`]). `sphygmo estimate` and the Python package both call [`estimate_from_pulse`]; they only
//! read the record and print. [`estimate_from_signals`] is the same from several signals at once (issue #16):
//! pressure at several sites, a velocity, the beat's shape.
//!
//! **Uncertainty** (issue #16, [`PosteriorRequest`]): after the inversion, the posterior of the free parameters is
//! sampled over the same surrogates ([`super::mcmc::sample_posterior`], started at the Nelder–Mead estimate), with a
//! Gaussian likelihood of the relative residuals whose variance per feature is the sum of three terms:
//! - the measurement's noise: the standard error of the feature's mean over the record's beats, relative to it
//!   (sample standard deviation over the beats / √n / |mean|), never below [`NOISE_FLOOR`] (a single declared
//!   periodic beat, or beats identical to the digit, still carry the recording's calibration and sampling errors);
//! - the surrogates' own error: their leave-one-out RMS relative error over the library
//!   ([`Surrogates::leave_one_out_errors`]);
//! - the model's discrepancy from the patient, measured on hold-out cases (`sphygmo library calibrate`), given by
//!   the caller; without it the posterior is that of a patient the library's model describes exactly, and a warning
//!   `no_discrepancy` says so.
//!
//! **Heart rate from the period** (issue #16, [`PulseRequest::hr_from_period`]): the heart rate is what a pulse
//! measures best (60 / the mean beat period, to a fraction of a bpm), so by default it is not estimated but fixed
//! there, when the library's HR range holds it (else the warning `hr_outside_space`, and it is left free); the
//! other five are estimated. A value given in [`PulseRequest::fixed`] wins.
//!
//! **Sampling** (warning `low_sampling_rate`): the time to peak and max dP/dt are read on the upstroke, so the
//! upstroke must be resolved: at least [`MIN_UPSTROKE_SAMPLES`] samples over the measured time to peak (at 40 Hz
//! a 150 ms upstroke has 6, and the time to peak is known only to ±12 ms, ±8 %; at 100 Hz, 15). A 20 Hz
//! low-pass ([`crate::analysis::features::FeatureOptions::lowpass_hz`]) is applied before either is read, so
//! sampling much above it adds little; below it the filter itself cuts the upstroke.
//!
//! **The check** of the answer (the model re-run at the estimate) is [`super::check`]'s, called after this.
//!
//! Units: the pulse in mmHg sampled every `dt` s; fixed values and the estimate in the space's units
//! ([`crate::estimate::Axis::unit`]; E_lv,max in dyn/cm⁵).

use super::inversion::{
    assess, feature_values, invert, library_completeness, observed_values, Estimate, EstimationError,
    EstimationWarning, Feature, InversionOptions, Observable, Observed, Scaling, SignalKind, Surrogates,
};
use super::library::Library;
use super::mcmc::{sample_posterior, Likelihood, SamplerDiagnostics, SamplerOptions};
use super::posterior::Posterior;
use super::shepard::ShepardOptions;
use super::{Axis, EstimationPoint};
use crate::analysis::beats::detect_beats;
use crate::analysis::features::{features_of_beats, FeatureSet};
use crate::analysis::record::{assess_beats, small_pulse_pressure, BeatWarning};
use crate::analysis::shape::{shape_of_beats, velocity_features};

/// What to estimate, and how.
#[derive(Debug, Clone)]
pub struct PulseRequest {
    /// The library site the pulse was measured at (e.g. "radial").
    pub site: String,
    pub features: Vec<Feature>,
    /// Parameters held at known values, in [`crate::estimate::Axis::ALL`] order and the space's units (the
    /// patient's scale when `scaling` is given).
    pub fixed: [Option<f64>; 6],
    /// (the patient's scale, the model's): non-dimensionalize by (4.3.1)–(4.3.5).
    pub scaling: Option<(Scaling, Scaling)>,
    pub shepard: ShepardOptions,
    pub inversion: InversionOptions,
    /// Sample the posterior after the inversion (None: the point estimate only).
    pub posterior: Option<PosteriorRequest>,
    /// Fix the heart rate at 60 / the measured mean beat period when `fixed` does not give it and the library's HR
    /// range holds it (module doc); false: estimate it with the others.
    pub hr_from_period: bool,
}

/// The least relative noise of a measured feature in the likelihood: 0.5 %.
pub const NOISE_FLOOR: f64 = 0.005;

/// How to sample the posterior of an estimate (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct PosteriorRequest {
    pub sampler: SamplerOptions,
    /// The model discrepancy per feature of the request, as a relative standard deviation; None: not calibrated.
    pub discrepancy: Option<Vec<f64>>,
}

impl Default for PosteriorRequest {
    fn default() -> Self {
        PosteriorRequest { sampler: SamplerOptions::default(), discrepancy: None }
    }
}

/// The likelihood's standard deviations per feature (relative), by source, and the sampler's diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct PosteriorSampling {
    pub noise: Vec<f64>,
    pub surrogate: Vec<f64>,
    pub discrepancy: Option<Vec<f64>>,
    pub diagnostics: SamplerDiagnostics,
}

/// The fewest samples over the measured time to peak before the warning `low_sampling_rate` (module doc).
pub const MIN_UPSTROKE_SAMPLES: f64 = 10.0;

/// What a warning is about: the library, the measured pulse, or the fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum WarningSubject {
    Library,
    Pulse,
    Fit,
}

/// A reason not to trust the estimate: a machine-readable kind, what it concerns, and the message.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PulseWarning {
    pub kind: &'static str,
    pub subject: WarningSubject,
    pub message: String,
}

/// An estimate from a pulse, with what it was made from.
#[derive(Debug, Clone)]
pub struct PulseEstimate {
    /// The estimate at the patient's scale (the model's without scaling).
    pub point: EstimationPoint,
    /// The inversion's own result, at the model's scale.
    pub estimate: Estimate,
    /// The fixed values at the model's scale.
    pub fixed: [Option<f64>; 6],
    /// The measured features, in the request's order, at the model's scale.
    pub measured: Vec<f64>,
    /// Every beat's features and their mean.
    pub pulse: FeatureSet,
    /// Library runs the surrogates were built from.
    pub library_runs: usize,
    /// The surrogates' leave-one-out RMS relative error per measured feature ([`Surrogates::leave_one_out_errors`]).
    pub surrogate_errors: Vec<f64>,
    /// The posterior of the free parameters (issue #16), at the patient's scale; None where it was not sampled.
    pub posterior: Option<Posterior>,
    /// How the posterior was sampled; None where it was not.
    pub sampling: Option<PosteriorSampling>,
    /// The heart rate (bpm, the patient's scale) read from the measured period and held fixed there
    /// ([`PulseRequest::hr_from_period`]); None where it was estimated or given.
    pub hr_from_period: Option<f64>,
    pub warnings: Vec<PulseWarning>,
}

impl PulseEstimate {
    /// Each parameter of the estimate in its clinical unit ([`crate::estimate::Axis::clinical_unit`]), in
    /// [`crate::estimate::Axis::ALL`] order: (name, value, unit, held fixed).
    pub fn clinical_parameters(&self) -> Vec<(&'static str, f64, &'static str, bool)> {
        crate::estimate::Axis::ALL
            .iter()
            .map(|&a| {
                (a.short_name(), a.to_clinical(self.point.get(a)), a.clinical_unit(), self.fixed[a.index()].is_some())
            })
            .collect()
    }
}

impl PulseEstimate {
    /// The parameters as `sphygmo estimate --json` and Python's `estimate` give them, keyed by short name: `value`
    /// (the point estimate), `unit` (clinical), `fixed`, and for a free parameter with a posterior its `median`,
    /// `lo90`, `hi90` (the same unit), `interval_fraction_of_range` and `verdict`.
    pub fn parameters_json(&self) -> serde_json::Map<String, serde_json::Value> {
        self.clinical_parameters()
            .into_iter()
            .zip(Axis::ALL)
            .map(|((name, value, unit, fixed), axis)| {
                let mut p = serde_json::json!({"value": value, "unit": unit, "fixed": fixed});
                if let Some(q) = self.posterior.as_ref().and_then(|post| post.parameter(axis)) {
                    p["median"] = axis.to_clinical(q.median).into();
                    p["lo90"] = axis.to_clinical(q.lo90).into();
                    p["hi90"] = axis.to_clinical(q.hi90).into();
                    p["interval_fraction_of_range"] = q.width_fraction.into();
                    p["verdict"] = q.verdict.name().into();
                }
                (name.to_string(), p)
            })
            .collect()
    }

    /// The posterior as `estimate --json` gives it (None without one): the free parameters in order, their
    /// correlation matrix, the trade-offs, the likelihood's relative standard deviations per measured feature
    /// (`feature_names`, in the order of [`PulseEstimate::measured`]) by source, and the sampler's diagnostics.
    pub fn posterior_json(&self, feature_names: &[String]) -> Option<serde_json::Value> {
        let post = self.posterior.as_ref()?;
        let names: Vec<&str> = post.parameters.iter().map(|q| q.axis.short_name()).collect();
        let mut out = serde_json::json!({
            "samples": post.samples,
            "free": names,
            "correlation": post.correlation,
            "trade_offs": post.trade_offs.iter().map(|t| serde_json::json!({
                "a": t.a.short_name(), "b": t.b.short_name(), "correlation": t.correlation
            })).collect::<Vec<_>>(),
        });
        if let Some(sm) = &self.sampling {
            let d = &sm.diagnostics;
            out["likelihood_relative_sigma"] = (0..sm.noise.len())
                .map(|i| {
                    serde_json::json!({
                        "feature": feature_names.get(i),
                        "noise": sm.noise[i],
                        "surrogate": sm.surrogate.get(i),
                        "discrepancy": sm.discrepancy.as_ref().map(|v| v[i]),
                    })
                })
                .collect::<Vec<_>>()
                .into();
            out["sampler"] = serde_json::json!({
                "walkers": d.walkers, "steps": d.steps, "burn_in": d.burn_in,
                "acceptance_fraction": d.acceptance_fraction,
                "autocorrelation_steps": d.autocorrelation_steps,
                "effective_samples": d.effective_samples,
                "split_r_hat": d.split_r_hat,
                "mixed": d.mixed(),
            });
        }
        Some(out)
    }
}

fn beat_warning(w: &BeatWarning) -> &'static str {
    match w {
        BeatWarning::IrregularPeriods { .. } => "irregular_beats",
        BeatWarning::Dissimilar { .. } => "dissimilar_beats",
        BeatWarning::LatePeak { .. } => "missed_beats",
    }
}

fn fit_warning(w: EstimationWarning, scaled: bool) -> PulseWarning {
    let subject = match w {
        EstimationWarning::IncompleteLibrary { .. } => WarningSubject::Library,
        _ => WarningSubject::Fit,
    };
    let suffix = if scaled && subject == WarningSubject::Fit { " (at the model's scale)" } else { "" };
    PulseWarning { kind: w.kind(), subject, message: format!("{w}{suffix}") }
}

/// Estimate the six parameters from `pressure` (mmHg, every `dt` s; the caller has checked the units), measured at
/// `request.site`, matching `request.features`: [`estimate_from_signals`] with that one signal.
pub fn estimate_from_pulse(
    library: &Library,
    pressure: &[f64],
    dt: f64,
    request: &PulseRequest,
) -> Result<PulseEstimate, EstimationError> {
    let signal = MeasuredSignal {
        site: request.site.clone(),
        kind: SignalKind::Pressure,
        samples: pressure,
        dt,
        features: request.features.clone(),
    };
    estimate_from_signals(library, std::slice::from_ref(&signal), request)
}

/// A measured signal (issue #16): a pressure pulse (mmHg) or a blood velocity (cm/s, e.g. Doppler) at a library
/// site, sampled every `dt` s, with the features to match from it (each of its kind: [`Feature::signal`]).
#[derive(Debug, Clone)]
pub struct MeasuredSignal<'a> {
    pub site: String,
    pub kind: SignalKind,
    pub samples: &'a [f64],
    pub dt: f64,
    pub features: Vec<Feature>,
}

/// Estimate the six parameters from several signals at once (e.g. radial and carotid pressure, a radial velocity):
/// one surrogate per (site, feature), and the misfit (5.1) summed over all of them, i.e. over the signals' blocks.
/// `request.site` and `request.features` are not read (each signal carries its own); the rest of the request is.
/// The first pressure signal's beats are the estimate's [`PulseEstimate::pulse`]; `measured` and the estimate's
/// `predicted` follow the signals' order, each signal's features in its order. Errors: no pressure signal, a
/// feature of the other kind than its signal, a site given twice for the same kind, and those of one pulse.
pub fn estimate_from_signals(
    library: &Library,
    signals: &[MeasuredSignal<'_>],
    request: &PulseRequest,
) -> Result<PulseEstimate, EstimationError> {
    let mut point = estimate_point(library, signals, request)?;
    add_posterior(&mut point, request)?;
    Ok(point.estimate)
}

/// [`estimate_from_signals`] up to the point estimate: its posterior is not sampled ([`add_posterior`]).
pub fn estimate_point(
    library: &Library,
    signals: &[MeasuredSignal<'_>],
    request: &PulseRequest,
) -> Result<PointEstimate, EstimationError> {
    let mut warnings = Vec::new();
    if let Some(w) = library_completeness(library) {
        warnings.push(fit_warning(w, false));
    }
    let options = library.header.features.options();
    // Each signal's features and their noise; the first pressure pulse's beats are the estimate's pulse.
    let mut pulse: Option<FeatureSet> = None;
    let mut observables = Vec::new();
    let mut measured = Vec::new();
    let mut noise = Vec::new();
    for (i, signal) in signals.iter().enumerate() {
        if signals[..i].iter().any(|s| s.site == signal.site && s.kind == signal.kind) {
            return Err(EstimationError::DuplicateSignal { site: signal.site.clone(), kind: signal.kind });
        }
        for &feature in &signal.features {
            if feature.signal() != signal.kind {
                return Err(EstimationError::WrongSignal {
                    feature,
                    site: signal.site.clone(),
                    wanted: feature.signal(),
                    given: signal.kind,
                });
            }
        }
        // With several signals, a warning about one names it.
        let named = |m: String| if signals.len() > 1 { format!("{} {}: {m}", signal.site, signal.kind) } else { m };
        let (observed, signal_noise) = match signal.kind {
            SignalKind::Pressure => {
                // The features in two steps, so the beats can be checked for regularity too.
                let beats = detect_beats(signal.samples, signal.dt, &options.beats)?;
                let set = features_of_beats(signal.samples, signal.dt, &beats, &options)?;
                if let Some(mut w) = low_sampling_rate(signal.dt, set.mean.time_to_peak_s) {
                    w.message = named(w.message);
                    warnings.push(w);
                }
                for b in assess_beats(signal.samples, signal.dt, &beats) {
                    warnings.push(PulseWarning {
                        kind: beat_warning(&b),
                        subject: WarningSubject::Pulse,
                        message: named(b.to_string()),
                    });
                }
                if let Some(message) = small_pulse_pressure(set.mean.pulse_pressure) {
                    warnings.push(PulseWarning {
                        kind: "small_pulse_pressure",
                        subject: WarningSubject::Pulse,
                        message: named(message),
                    });
                }
                let shape = if signal.features.iter().any(|f| f.is_shape()) {
                    Some(shape_of_beats(signal.samples, signal.dt, &beats)?)
                } else {
                    None
                };
                let observed = Observed { pressure: Some(set.mean), shape, velocity: None };
                let signal_noise = relative_noise(&signal.features, &set)?;
                pulse.get_or_insert(set);
                (observed, signal_noise)
            }
            SignalKind::Velocity => {
                let (v, _) = velocity_features(signal.samples, signal.dt, &options.beats)?;
                (Observed { velocity: Some(v), ..Observed::default() }, vec![NOISE_FLOOR; signal.features.len()])
            }
        };
        let mut values = observed_values(&signal.features, &observed)?;
        if let Some((patient, model)) = &request.scaling {
            for (f, v) in signal.features.iter().zip(values.iter_mut()) {
                *v = patient.feature_to(*f, *v, model);
            }
        }
        measured.extend(values);
        noise.extend(signal_noise);
        observables.extend(signal.features.iter().map(|&f| Observable::new(&signal.site, f)));
    }
    let pulse = pulse.ok_or(EstimationError::NoPressureSignal)?;
    let mut fixed = request.fixed;
    let hr_measured = 60.0 / pulse.mean.period_s;
    let hr_from_period = request.hr_from_period && fixed[Axis::HeartRate.index()].is_none();
    if hr_from_period {
        fixed[Axis::HeartRate.index()] = Some(hr_measured);
    }
    if let Some((patient, model)) = &request.scaling {
        // Fixed values are the patient's: move them to the model's scale too.
        let given = EstimationPoint::from_array(std::array::from_fn(|k| fixed[k].unwrap_or(1.0)));
        let moved = patient.point_to(&given, model).to_array();
        for k in 0..6 {
            fixed[k] = fixed[k].map(|_| moved[k]);
        }
    }
    let hr_from_period =
        if hr_from_period { heart_rate_in_space(library, &mut fixed, hr_measured, &mut warnings) } else { None };
    let surrogates = Surrogates::build_observables(library, &observables, request.shepard)?;
    let estimate = invert(&surrogates, &measured, &fixed, &request.inversion)?;
    for a in assess(&surrogates, &measured, &fixed, &estimate) {
        warnings.push(fit_warning(a, request.scaling.is_some()));
    }
    let point = match &request.scaling {
        Some((patient, model)) => model.point_to(&estimate.point, patient),
        None => estimate.point,
    };
    let estimate = PulseEstimate {
        point,
        estimate,
        fixed,
        measured,
        pulse,
        library_runs: surrogates.runs(),
        surrogate_errors: surrogates.leave_one_out_errors(),
        posterior: None,
        sampling: None,
        hr_from_period,
        warnings,
    };
    Ok(PointEstimate { estimate, surrogates, noise })
}

/// The inversion's result before its posterior: the estimate, the surrogates it was made with, and the measured
/// features' relative noise ([`relative_noise`]). [`add_posterior`] completes it; the split lets a caller run
/// something else at the point estimate (the check, [`super::check`]) while the posterior is sampled.
pub struct PointEstimate {
    pub estimate: PulseEstimate,
    pub surrogates: Surrogates,
    pub noise: Vec<f64>,
}

/// Sample the posterior of a point estimate as `request.posterior` asks (nothing without it) and add it, with its
/// warnings (`no_discrepancy`, `posterior_not_mixed`), to the estimate.
pub fn add_posterior(point: &mut PointEstimate, request: &PulseRequest) -> Result<(), EstimationError> {
    let Some(p) = &request.posterior else {
        return Ok(());
    };
    let PointEstimate { estimate: result, surrogates, noise } = point;
    let (measured, fixed, warnings) = (&result.measured, &result.fixed, &mut result.warnings);
    let noise = noise.clone();
    let surrogate = surrogates.leave_one_out_errors();
    let discrepancy = p.discrepancy.clone();
    if let Some(d) = &discrepancy {
        if d.len() != measured.len() {
            return Err(super::mcmc::SamplerError::SigmaCount { got: d.len(), expected: measured.len() }.into());
        }
    } else {
        warnings.push(PulseWarning {
            kind: "no_discrepancy",
            subject: WarningSubject::Library,
            message: "no model discrepancy is calibrated for this library (`sphygmo library calibrate`): the \
                      intervals assume the patient is the library's model, and are too narrow for anyone else"
                .to_string(),
        });
    }
    let likelihood = Likelihood::composed(&noise, &surrogate, discrepancy.as_deref().unwrap_or(&[]))?;
    let sampled = sample_posterior(&surrogates, &measured, &fixed, &result.estimate.point, &likelihood, &p.sampler)?;
    if !sampled.diagnostics.mixed() {
        warnings.push(PulseWarning {
            kind: "posterior_not_mixed",
            subject: WarningSubject::Fit,
            message: format!(
                "the posterior sampler has not mixed (largest split-R̂ {:.2}, fewest steps per autocorrelation \
                 time {:.0}): its intervals are not to be trusted",
                sampled.diagnostics.split_r_hat.iter().fold(0.0f64, |m, &r| m.max(r)),
                sampled
                    .diagnostics
                    .autocorrelation_steps
                    .iter()
                    .map(|&tau| sampled.diagnostics.steps as f64 / tau)
                    .fold(f64::INFINITY, f64::min)
            ),
        });
    }
    let mut summary = sampled.posterior;
    if let Some((patient, model)) = &request.scaling {
        // Each parameter's scale is a positive factor of its own (HR as 1/time, E_lv,max as pressure/volume, …):
        // quantiles move with it, the correlations and the width as a fraction of the range do not.
        let factor = model.point_to(&EstimationPoint::from_array([1.0; 6]), patient).to_array();
        for q in &mut summary.parameters {
            let f = factor[q.axis.index()];
            q.median *= f;
            q.lo90 *= f;
            q.hi90 *= f;
        }
    }
    result.posterior = Some(summary);
    result.sampling = Some(PosteriorSampling { noise, surrogate, discrepancy, diagnostics: sampled.diagnostics });
    Ok(())
}

/// Keep the heart rate read from the period (`fixed`'s, at the model's scale) if the library's HR range holds it;
/// else free it, with the warning `hr_outside_space`. The measured rate (bpm, the patient's scale) when kept.
fn heart_rate_in_space(
    library: &Library,
    fixed: &mut [Option<f64>; 6],
    measured_bpm: f64,
    warnings: &mut Vec<PulseWarning>,
) -> Option<f64> {
    let k = Axis::HeartRate.index();
    let hr = fixed[k]?;
    let (lo, hi) = library.header.space().range(Axis::HeartRate);
    if hr.is_finite() && (lo..=hi).contains(&hr) {
        return Some(measured_bpm);
    }
    fixed[k] = None;
    warnings.push(PulseWarning {
        kind: "hr_outside_space",
        subject: WarningSubject::Fit,
        message: format!(
            "the measured heart rate {measured_bpm:.1} bpm (60 / the mean beat period{}) lies outside the library's \
             range {lo}–{hi} bpm: it is estimated with the others instead of fixed, and the estimate is an \
             extrapolation",
            if (hr - measured_bpm).abs() > 1e-9 * measured_bpm.abs() {
                format!("; {hr:.1} bpm at the model's scale")
            } else {
                String::new()
            }
        ),
    });
    None
}

/// The measurement's relative noise per feature of one pressure pulse: the standard error of the mean over the
/// beats, relative to the mean, at least [`NOISE_FLOOR`] (module doc); a feature not read beat by beat (the shape's
/// harmonics, a velocity) at the floor. Dimensionless, so the same at either scale.
pub fn relative_noise(features: &[Feature], pulse: &FeatureSet) -> Result<Vec<f64>, EstimationError> {
    let n = pulse.beats.len();
    features
        .iter()
        .map(|&f| {
            if n < 2 || f.is_shape() || f.signal() != SignalKind::Pressure {
                return Ok(NOISE_FLOOR);
            }
            let mean = feature_values(&[f], &pulse.mean)?[0];
            let mut sum_sq = 0.0;
            for beat in &pulse.beats {
                let v = feature_values(&[f], &beat.features)?[0];
                sum_sq += (v - mean) * (v - mean);
            }
            let standard_error = (sum_sq / (n - 1) as f64).sqrt() / (n as f64).sqrt();
            Ok(NOISE_FLOOR.max(standard_error / mean.abs()))
        })
        .collect()
}

/// The warning `low_sampling_rate` when a step of `dt` s leaves fewer than [`MIN_UPSTROKE_SAMPLES`] samples over
/// the measured time to peak (module doc).
pub fn low_sampling_rate(dt: f64, time_to_peak_s: f64) -> Option<PulseWarning> {
    let samples = time_to_peak_s / dt;
    (!(samples >= MIN_UPSTROKE_SAMPLES)).then(|| PulseWarning {
        kind: "low_sampling_rate",
        subject: WarningSubject::Pulse,
        message: format!(
            "sampled at {:.1} Hz: the upstroke (time to peak {:.0} ms) spans {samples:.1} samples, fewer than \
             {MIN_UPSTROKE_SAMPLES}: the time to peak and max dP/dt are resolved only to about a step ({:.1} ms); \
             record at {:.0} Hz or more",
            1.0 / dt,
            1e3 * time_to_peak_s,
            1e3 * dt,
            (MIN_UPSTROKE_SAMPLES / time_to_peak_s).ceil()
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::features::{BeatFeatures, Features};
    use crate::estimate::inversion::THESIS_FEATURES;
    use crate::estimate::test_model::quadratic_library;

    fn features(mean: f64, period_s: f64) -> Features {
        Features {
            mean,
            systolic: 120.0,
            diastolic: 80.0,
            pulse_pressure: 40.0,
            max_dpdt: 900.0,
            time_to_peak_s: 0.12,
            period_s,
            time_to_notch_s: None,
            inflection_time_s: None,
            augmentation_index: None,
        }
    }

    #[test]
    fn the_noise_is_the_relative_standard_error_over_the_beats_with_a_floor() {
        // Means 98, 100, 102 (sample sd 2, standard error 2/√3): 1.155 % of 100; the period varies by 0.1 % only,
        // below the floor; the rest are identical.
        let beats: Vec<BeatFeatures> = [(98.0, 0.8), (100.0, 0.8008), (102.0, 0.7992)]
            .iter()
            .enumerate()
            .map(|(i, &(m, t))| BeatFeatures { onset_s: i as f64, features: features(m, t) })
            .collect();
        let set = FeatureSet { beats, mean: features(100.0, 0.8) };
        let noise = relative_noise(&THESIS_FEATURES, &set).unwrap();
        assert!((noise[0] - 2.0 / 3f64.sqrt() / 100.0).abs() < 1e-12, "{noise:?}");
        for (i, n) in noise.iter().enumerate().skip(1) {
            assert_eq!(*n, NOISE_FLOOR, "feature {i}: {noise:?}");
        }
        // One beat (a declared periodic beat): the floor throughout.
        let one = FeatureSet { beats: set.beats[..1].to_vec(), mean: features(100.0, 0.8) };
        assert_eq!(relative_noise(&THESIS_FEATURES, &one).unwrap(), vec![NOISE_FLOOR; 6]);
    }

    /// A radial-like pulse (mmHg) of `seconds` s at `bpm`, sampled at `hz`: a sine-shaped systole peaking at its
    /// middle (150 ms at 75 bpm), an exponential diastolic decay.
    fn pulse(bpm: f64, hz: f64, seconds: f64) -> (Vec<f64>, f64) {
        let (period, dt) = (60.0 / bpm, 1.0 / hz);
        let systole = 0.3 * period / 0.8;
        let p = (0..(seconds * hz) as usize)
            .map(|i| {
                let tau = (i as f64 * dt) % period;
                if tau < systole {
                    80.0 + 40.0 * (std::f64::consts::PI * tau / systole).sin().powf(1.5)
                } else {
                    80.0 + 10.0 * (-(tau - systole) / 0.3).exp()
                }
            })
            .collect();
        (p, dt)
    }

    fn request(hr_from_period: bool) -> PulseRequest {
        PulseRequest {
            site: "radial".into(),
            features: THESIS_FEATURES.to_vec(),
            fixed: [None; 6],
            scaling: None,
            shepard: ShepardOptions::default(),
            inversion: InversionOptions::default(),
            posterior: None,
            hr_from_period,
        }
    }

    fn kinds(e: &PulseEstimate) -> Vec<&'static str> {
        e.warnings.iter().map(|w| w.kind).collect()
    }

    #[test]
    fn the_heart_rate_is_read_from_the_period_and_fixed_there() {
        let library = quadratic_library(200, 3);
        let hr = Axis::HeartRate.index();
        let (p, dt) = pulse(75.0, 500.0, 8.0);
        let e = estimate_from_pulse(&library, &p, dt, &request(true)).unwrap();
        let read = e.hr_from_period.expect("fixed from the period");
        assert!((read - 75.0).abs() < 0.5, "HR {read} bpm from a 75 bpm pulse");
        assert_eq!(e.fixed[hr], Some(read));
        assert_eq!(e.point.hr_bpm, read, "held where it was read");
        assert!(!kinds(&e).contains(&"hr_outside_space"), "{:?}", e.warnings);
        // --free-hr: estimated; a value given wins over the period's.
        let free = estimate_from_pulse(&library, &p, dt, &request(false)).unwrap();
        assert_eq!((free.hr_from_period, free.fixed[hr]), (None, None));
        let given = PulseRequest { fixed: [Some(72.0), None, None, None, None, None], ..request(true) };
        let e = estimate_from_pulse(&library, &p, dt, &given).unwrap();
        assert_eq!((e.hr_from_period, e.fixed[hr], e.point.hr_bpm), (None, Some(72.0), 72.0));
        // 150 bpm lies outside the library's 40–110 bpm: warned, and left free.
        let (fast, dt) = pulse(150.0, 500.0, 8.0);
        let e = estimate_from_pulse(&library, &fast, dt, &request(true)).unwrap();
        assert_eq!((e.hr_from_period, e.fixed[hr]), (None, None));
        let w = e.warnings.iter().find(|w| w.kind == "hr_outside_space").expect("hr_outside_space");
        assert!(w.message.contains("150.0 bpm") && w.message.contains("40–110 bpm"), "{}", w.message);
    }

    #[test]
    fn a_record_too_coarse_for_the_upstroke_is_named() {
        let library = quadratic_library(200, 3);
        let (p, dt) = pulse(75.0, 40.0, 8.0);
        let coarse = estimate_from_pulse(&library, &p, dt, &request(true)).unwrap();
        let w = coarse.warnings.iter().find(|w| w.kind == "low_sampling_rate").expect("low_sampling_rate at 40 Hz");
        assert_eq!(w.subject, WarningSubject::Pulse);
        assert!(w.message.contains("40.0 Hz") && w.message.contains("fewer than 10"), "{}", w.message);
        let (p, dt) = pulse(75.0, 500.0, 8.0);
        let fine = estimate_from_pulse(&library, &p, dt, &request(true)).unwrap();
        assert!(!kinds(&fine).contains(&"low_sampling_rate"), "{:?}", fine.warnings);
        // The threshold: 10 samples over the time to peak.
        assert!(low_sampling_rate(0.01, 0.101).is_none());
        assert!(low_sampling_rate(0.01, 0.099).is_some());
        assert!(low_sampling_rate(0.01, f64::NAN).is_some());
    }
}
