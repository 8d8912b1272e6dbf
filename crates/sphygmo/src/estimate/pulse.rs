//! The estimate of Section 4.5.3 from one measured pressure pulse, end to end: the pulse features of Figure 4.1
//! averaged over its beats, optionally moved to the model's scale by (4.3.1)–(4.3.5), one Shepard surrogate per
//! feature from the library's runs at the pulse's site, the inversion of (5.1), and every reason not to trust the
//! result ([`PulseWarning`]). `sphygmo estimate` and the Python package both call [`estimate_from_pulse`]; they only
//! read the record and print.
//!
//! Units: the pulse in mmHg sampled every `dt` s; fixed values and the estimate in the space's units
//! ([`crate::estimate::Axis::unit`]; E_lv,max in dyn/cm⁵).

use super::inversion::{
    assess, feature_values, invert, library_completeness, Estimate, EstimationError, EstimationWarning, Feature,
    InversionOptions, Scaling, Surrogates,
};
use super::library::Library;
use super::shepard::ShepardOptions;
use super::EstimationPoint;
use crate::analysis::beats::detect_beats;
use crate::analysis::features::{features_of_beats, FeatureSet};
use crate::analysis::record::{assess_beats, small_pulse_pressure, BeatWarning};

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

/// Estimate the six parameters from `pressure` (mmHg, every `dt` s; the caller has checked the units).
pub fn estimate_from_pulse(
    library: &Library,
    pressure: &[f64],
    dt: f64,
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
    // The features in two steps, so the beats can be checked for regularity too.
    let beats = detect_beats(pressure, dt, &options.beats)?;
    let pulse = features_of_beats(pressure, dt, &beats, &options)?;
    for b in assess_beats(pressure, dt, &beats) {
        warnings.push(PulseWarning { kind: beat_warning(&b), subject: WarningSubject::Pulse, message: b.to_string() });
    }
    if let Some(message) = small_pulse_pressure(pulse.mean.pulse_pressure) {
        warnings.push(PulseWarning { kind: "small_pulse_pressure", subject: WarningSubject::Pulse, message });
    }
    let mut measured = feature_values(&request.features, &pulse.mean)?;
    if let Some((patient, model)) = &request.scaling {
        for (f, v) in request.features.iter().zip(measured.iter_mut()) {
            *v = patient.feature_to(*f, *v, model);
        }
    }
    let surrogates = Surrogates::build(library, &request.site, &request.features, request.shepard)?;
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
