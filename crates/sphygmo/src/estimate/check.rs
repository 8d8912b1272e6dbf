//! The checked answer of issue #16: the library's own model re-run at the estimate, and its features compared with
//! the measured ones.
//!
//! **Why.** The inversion (5.1) matches the measured features against the Shepard surrogates (Section 4.5.2), not
//! against the model: its misfit says how well the *surrogates* fit, and where they interpolate poorly (a sparse
//! corner of the space, the edge of the library) a small misfit can hide an estimate the model itself does not
//! reproduce. The check runs the reduced distributed model once more at the estimated point, with the library's
//! physics and network ([`super::library::run_point`], exactly what a library run is), reads the same features at
//! the measurement site with the library's feature options, and reports per feature the relative residual
//! (F_resimulated − F_measured)/F_measured and their RMS.
//!
//! **When it is named** ([`CheckedEstimate::warning`]): the RMS residual above [`RESIDUAL_FACTOR`] times the RMS
//! over the features of the surrogates' leave-one-out errors ([`super::inversion::Surrogates::leave_one_out_errors`]): the model at
//! the estimate is further from the measurement than the surrogates' own error explains. The factor 3 leaves room
//! for the leave-one-out error's spread (it is an RMS over the library; the error at one point may be twice it)
//! and for the measured pulse's own reading error; a model that cannot produce the measured pulse at all misses by
//! far more (tens of %).
//!
//! **Scale.** The library's model is at the model's scale: the re-run is at the estimate at the model's scale
//! ([`super::inversion::Estimate::point`]) and compared with the measured features at that scale. The relative
//! residual is the same at either scale ((4.3.1)–(4.3.5) multiply every feature by a constant); the values are
//! reported at the patient's scale when the estimate was scaled.
//!
//! No I/O: the CLI prints.

use super::inversion::{feature_values, EstimationError, Feature, SignalKind};
use super::library::{run_point, Library, LibraryPoint, RunOutcome};
use super::pulse::{PulseEstimate, PulseRequest, PulseWarning, WarningSubject};
use super::EstimationPoint;
use crate::analysis::features::Features;
use crate::network::Network;
use crate::solver::Parameters;

/// The RMS residual of the re-run may reach this multiple of the surrogates' RMS leave-one-out error before it is
/// named (module doc).
pub const RESIDUAL_FACTOR: f64 = 3.0;

/// What stops the check.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CheckError {
    #[error("the re-run of the model at the estimate failed: {reason}")]
    RunFailed { reason: String },
    #[error("the re-run of the model at the estimate has no {site} pressure features: {reason}")]
    NoFeatures { site: String, reason: String },
    #[error(transparent)]
    Estimation(#[from] EstimationError),
}

/// One feature of the check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureResidual {
    pub feature: Feature,
    pub measured: f64,
    pub resimulated: f64,
    /// (resimulated − measured) / measured.
    pub relative: f64,
}

/// The re-run at the estimate, compared with the measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedEstimate {
    /// In the request's feature order.
    pub features: Vec<FeatureResidual>,
    /// √(mean of the relative residuals²).
    pub rms: f64,
    /// √(mean over the features of the surrogates' squared leave-one-out errors).
    pub surrogate_rms: f64,
    /// Whether the re-run reached the library's steady state within its beat limit (its last beat is used either
    /// way).
    pub converged: bool,
}

impl CheckedEstimate {
    /// The warning `residual_above_surrogate_error` when `rms` > [`RESIDUAL_FACTOR`] × `surrogate_rms`.
    pub fn warning(&self) -> Option<PulseWarning> {
        (!(self.rms <= RESIDUAL_FACTOR * self.surrogate_rms)).then(|| {
            let worst = self
                .features
                .iter()
                .max_by(|a, b| a.relative.abs().total_cmp(&b.relative.abs()))
                .map(|f| format!(" (the largest: {} by {:+.1} %)", f.feature.name(), 100.0 * f.relative))
                .unwrap_or_default();
            PulseWarning {
                kind: "residual_above_surrogate_error",
                subject: WarningSubject::Fit,
                message: format!(
                    "the model re-run at the estimate misses the measured features by {:.2} % RMS{worst}, more than \
                     {RESIDUAL_FACTOR} × the surrogates' leave-one-out error ({:.2} % RMS): the surrogates \
                     interpolate poorly there, or no point of the space reproduces this pulse",
                    100.0 * self.rms,
                    100.0 * self.surrogate_rms
                ),
            }
        })
    }
}

/// The features at `site` of the library's model run at `point` (the model's scale, the space's units): the
/// library's network (`network`, checked against the header by the caller), physics and feature options.
pub fn resimulate(
    network: &Network,
    library: &Library,
    site: &str,
    point: &EstimationPoint,
) -> Result<(Features, bool), CheckError> {
    let header = &library.header;
    if !header.sites.iter().any(|s| s == site) {
        return Err(CheckError::NoFeatures {
            site: site.to_string(),
            reason: format!("not one of the library's sites ({})", header.sites.join(", ")),
        });
    }
    let base = Parameters::nominal(network);
    let run = run_point(
        network,
        &base,
        &header.physics,
        &header.features.options(),
        LibraryPoint { index: usize::MAX, point: *point },
    );
    match run.outcome {
        RunOutcome::Failed { reason } => Err(CheckError::RunFailed { reason }),
        RunOutcome::Ran { converged, sites, .. } => {
            let beat = sites.into_iter().find(|s| s.site == site).ok_or_else(|| CheckError::NoFeatures {
                site: site.to_string(),
                reason: "the network has no such site".into(),
            })?;
            let features = beat.features.map_err(|reason| CheckError::NoFeatures { site: site.to_string(), reason })?;
            Ok((features, converged))
        }
    }
}

/// Compare `measured` (values of `features`) with the features of a re-run.
pub fn compare(
    features: &[Feature],
    measured: &[f64],
    resimulated: &Features,
    surrogate_errors: &[f64],
    converged: bool,
) -> Result<CheckedEstimate, CheckError> {
    if measured.len() != features.len() {
        return Err(EstimationError::FeatureCount { got: measured.len(), expected: features.len() }.into());
    }
    let again = feature_values(features, resimulated)?;
    let residuals: Vec<FeatureResidual> = features
        .iter()
        .zip(measured)
        .zip(&again)
        .map(|((&feature, &m), &r)| FeatureResidual { feature, measured: m, resimulated: r, relative: (r - m) / m })
        .collect();
    Ok(CheckedEstimate {
        rms: rms(residuals.iter().map(|f| f.relative)),
        surrogate_rms: rms(surrogate_errors.iter().copied()),
        features: residuals,
        converged,
    })
}

/// √(mean of the squares); 0 for none.
fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    if n == 0 {
        0.0
    } else {
        (sum / n as f64).sqrt()
    }
}

/// Re-run the library's model at `estimate` (made by [`super::pulse::estimate_from_pulse`] from `request`) and
/// compare it with the measured features; values at the patient's scale when the estimate was scaled.
pub fn check_estimate(
    network: &Network,
    library: &Library,
    request: &PulseRequest,
    estimate: &PulseEstimate,
) -> Result<CheckedEstimate, CheckError> {
    // The first signal is the pressure pulse at `request.site` with `request.features` (estimate_from_pulse's one, or
    // estimate_from_signals's first): its scalar features are checked; the shape's harmonics and the other signals'
    // features are not (their re-run values are not read here).
    let n = request.features.len().min(estimate.measured.len()).min(estimate.surrogate_errors.len());
    let mut checked_features = Vec::new();
    let (mut measured, mut surrogate_errors) = (Vec::new(), Vec::new());
    for (k, &f) in request.features[..n].iter().enumerate() {
        if !f.is_shape() && f.signal() == SignalKind::Pressure {
            checked_features.push(f);
            measured.push(estimate.measured[k]);
            surrogate_errors.push(estimate.surrogate_errors[k]);
        }
    }
    let (features, converged) = resimulate(network, library, &request.site, &estimate.estimate.point)?;
    let mut checked = compare(&checked_features, &measured, &features, &surrogate_errors, converged)?;
    if let Some((patient, model)) = &request.scaling {
        for f in &mut checked.features {
            f.measured = model.feature_to(f.feature, f.measured, patient);
            f.resimulated = model.feature_to(f.feature, f.resimulated, patient);
        }
    }
    Ok(checked)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::beats::detect_beats;
    use crate::analysis::features::features_of_beats;
    use crate::estimate::inversion::THESIS_FEATURES;
    use crate::estimate::library::{LibraryFriction, LibraryWall};

    fn library() -> Library {
        let mut library = crate::estimate::test_model::quadratic_library(30, 5);
        // The fast physics, steady to 2 %, as the CLI tests build their libraries.
        library.header.physics.friction = LibraryFriction::Poiseuille;
        library.header.physics.wall = LibraryWall::Elastic;
        library.header.physics.steady_tolerance = 0.02;
        library
    }

    #[test]
    fn the_library_runs_own_pulse_is_resimulated_with_no_residual() {
        let net = crate::network::standard_case();
        let library = library();
        let point = EstimationPoint {
            hr_bpm: 75.0,
            elv_max_dyn_cm5: 6000.0,
            edv_ml: 110.0,
            omega: 0.35,
            cvp_mmhg: 5.0,
            svr_pru: 1.1,
        };
        // The "measured" pulse: the library's run at the point, its steady beat repeated eight times and read as
        // a measured record is (beats detected, features averaged).
        let h = &library.header;
        let run = run_point(
            &net,
            &Parameters::nominal(&net),
            &h.physics,
            &h.features.options(),
            LibraryPoint { index: 0, point },
        );
        let RunOutcome::Ran { sites, sample_interval_s: dt, .. } = run.outcome else { panic!("the run failed") };
        let beat = &sites.iter().find(|s| s.site == "radial").unwrap().pressure_mmhg;
        let record: Vec<f64> = (0..8).flat_map(|_| beat.iter().copied()).collect();
        let options = h.features.options();
        let beats = detect_beats(&record, dt, &options.beats).unwrap();
        let set = features_of_beats(&record, dt, &beats, &options).unwrap();
        let measured = feature_values(&THESIS_FEATURES, &set.mean).unwrap();

        let (again, converged) = resimulate(&net, &library, "radial", &point).unwrap();
        let errors = [0.01; 6];
        let checked = compare(&THESIS_FEATURES, &measured, &again, &errors, converged).unwrap();
        assert!(checked.rms < 5e-3, "RMS residual {} at the library's own point: {:?}", checked.rms, checked.features);
        assert!((checked.surrogate_rms - 0.01).abs() < 1e-12);
        assert!(checked.warning().is_none());

        // Another point's pulse is not reproduced at this point: named.
        let other = EstimationPoint { edv_ml: 70.0, svr_pru: 1.8, ..point };
        let (far, _) = resimulate(&net, &library, "radial", &other).unwrap();
        let checked = compare(&THESIS_FEATURES, &measured, &far, &errors, true).unwrap();
        assert!(checked.rms > 0.05, "RMS residual {} between two distant points", checked.rms);
        let w = checked.warning().expect("a residual above 3 × the surrogates' error is named");
        assert_eq!(w.kind, "residual_above_surrogate_error");
        assert!(w.message.contains("RMS"), "{}", w.message);
    }

    #[test]
    fn a_missing_site_and_a_wrong_count_are_errors() {
        let net = crate::network::standard_case();
        let library = library();
        let f = crate::estimate::test_model::quadratic_features(&[0.5; 6]);
        assert!(matches!(
            compare(&THESIS_FEATURES, &[1.0; 3], &f, &[0.01; 6], true),
            Err(CheckError::Estimation(EstimationError::FeatureCount { got: 3, expected: 6 }))
        ));
        let p = library.runs[0].point;
        assert!(matches!(resimulate(&net, &library, "nowhere", &p), Err(CheckError::NoFeatures { .. })));
    }
}
