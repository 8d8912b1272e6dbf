//! The estimate of Section 4.5.3 from one measured pressure pulse, end to end: the pulse features of Figure 4.1
//! averaged over its beats, optionally moved to the model's scale by (4.3.1)–(4.3.5), one Shepard surrogate per
//! feature from the library's runs at the pulse's site, the inversion of (5.1), and every reason not to trust the
//! result ([`PulseWarning`]). `sphygmo estimate` and the Python package both call [`estimate_from_pulse`]; they only
//! read the record and print. [`estimate_from_signals`] is the same from several signals at once (issue #16):
//! pressure at several sites, a velocity, the beat's shape.
//!
//! Units: the pulse in mmHg sampled every `dt` s; fixed values and the estimate in the space's units
//! ([`crate::estimate::Axis::unit`]; E_lv,max in dyn/cm⁵).

use super::inversion::{
    assess, invert, library_completeness, observed_values, Estimate, EstimationError, EstimationWarning, Feature,
    InversionOptions, Observable, Observed, Scaling, SignalKind, Surrogates,
};
use super::library::Library;
use super::shepard::ShepardOptions;
use super::EstimationPoint;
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
}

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
    /// The posterior of the free parameters (issue #16), at the patient's scale; None where it was not sampled.
    pub posterior: Option<super::posterior::Posterior>,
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
    let mut warnings = Vec::new();
    if let Some(w) = library_completeness(library) {
        warnings.push(fit_warning(w, false));
    }
    let mut fixed = request.fixed;
    if let Some((patient, model)) = &request.scaling {
        // Fixed values are the patient's: move them to the model's scale too.
        let given = EstimationPoint::from_array(std::array::from_fn(|k| fixed[k].unwrap_or(1.0)));
        let moved = patient.point_to(&given, model).to_array();
        for k in 0..6 {
            fixed[k] = fixed[k].map(|_| moved[k]);
        }
    }
    let options = library.header.features.options();
    let mut pulse: Option<FeatureSet> = None;
    let mut observables = Vec::new();
    let mut measured = Vec::new();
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
        let observed = match signal.kind {
            SignalKind::Pressure => {
                // The features in two steps, so the beats can be checked for regularity too.
                let beats = detect_beats(signal.samples, signal.dt, &options.beats)?;
                let set = features_of_beats(signal.samples, signal.dt, &beats, &options)?;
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
                pulse.get_or_insert(set);
                observed
            }
            SignalKind::Velocity => {
                let (v, _) = velocity_features(signal.samples, signal.dt, &options.beats)?;
                Observed { velocity: Some(v), ..Observed::default() }
            }
        };
        let mut values = observed_values(&signal.features, &observed)?;
        if let Some((patient, model)) = &request.scaling {
            for (f, v) in signal.features.iter().zip(values.iter_mut()) {
                *v = patient.feature_to(*f, *v, model);
            }
        }
        measured.extend(values);
        observables.extend(signal.features.iter().map(|&f| Observable::new(&signal.site, f)));
    }
    let pulse = pulse.ok_or(EstimationError::NoPressureSignal)?;
    let surrogates = Surrogates::build_observables(library, &observables, request.shepard)?;
    let estimate = invert(&surrogates, &measured, &fixed, &request.inversion)?;
    for a in assess(&surrogates, &measured, &fixed, &estimate) {
        warnings.push(fit_warning(a, request.scaling.is_some()));
    }
    let point = match &request.scaling {
        Some((patient, model)) => model.point_to(&estimate.point, patient),
        None => estimate.point,
    };
    Ok(PulseEstimate {
        point,
        estimate,
        fixed,
        measured,
        pulse,
        library_runs: surrogates.runs(),
        posterior: None,
        warnings,
    })
}
