//! Inversion of a measured pulse into the six parameters (Sections 4.5.2–4.5.3): one Shepard surrogate per
//! feature built from the library, and the parameters that minimize the relative feature misfit (5.1).
//!
//! **Surrogates** ([`Surrogates`]): for each chosen feature, the library's converged runs give N pairs
//! (p_j, f_j) (4.4.1)–(4.4.3) with p_j in the dimensionless unit cube of the space (4.2.1); [`Shepard`] interpolates
//! them (4.4.4)–(4.4.10). Runs whose pulse has no dicrotic notch are left out of the notch's surrogate only.
//!
//! **Features** ([`Feature`]). The default, [`THESIS_FEATURES`], is the six the thesis used for its radial
//! estimates (Section 4.5.4, Tables 4.12–4.13): mean pressure, peak systolic pressure, pulse pressure (peak
//! systolic minus minimum diastolic), max dP/dt, time to peak, period. The period carries the heart rate; mean and
//! pulse pressure carry the flow and the resistance; max dP/dt and the time to peak the contraction. Diastolic
//! pressure and the time to the dicrotic notch (Figure 4.1) can be added or swapped in: the thesis used the notch
//! instead of the time to peak for the carotid pulse (Table 4.14). Diastolic pressure is systolic minus pulse
//! pressure, so it adds no information to the default set (it changes the misfit's weights only).
//!
//! **Misfit** (5.1): Σ_i ((F_s,i(p) − F_p,i)/F_p,i)², F_s the surrogates, F_p the measured features (so every
//! measured feature must be non-zero; the features here are positive by construction).
//!
//! **Minimization.** The thesis used MATLAB's optimization toolbox; here Nelder–Mead in the free dimensionless
//! coordinates (fixed parameters, e.g. a measured CVP or HR, are held at their values), with the coordinates
//! clamped to the unit cube before evaluation and a quadratic penalty on the excursion outside it, so the search
//! stays within the bounds. Outside the surrogates' support (far from every library point, i.e. outside the
//! physiological space) the misfit is +∞. It is multi-started from the library points whose own features match
//! best (with the fixed parameters substituted), and each start is restarted once from its result (Nelder–Mead
//! can stall on a degenerate simplex). Deterministic.
//!
//! **Trust** ([`assess`], [`library_completeness`]): an estimate always comes back, but with the reasons not to
//! trust it, as [`EstimationWarning`]s: a measured feature outside the range the library's runs span (beyond
//! [`RANGE_MARGIN`] of that range: the surrogates extrapolate), a free parameter within [`BOUND_FRACTION`] of its
//! range from a bound of the space (the minimum may lie outside it), a final misfit above what the surrogates'
//! own error explains ([`MISFIT_FACTOR`] × Σ e_i², e_i the RMS relative leave-one-out error of surrogate i at the
//! library's runs, [`Surrogates::leave_one_out_errors`]; with a floor of (0.1 %)² per feature, below any
//! measurement's precision), a library whose runs are missing, failed or unsteady relative to its header's
//! points, and fewer features matched than free parameters (underdetermined: a family of parameter sets fits
//! them, and a misfit near 0 says nothing).
//!
//! **Non-dimensionalization** (4.3.1)–(4.3.5) ([`Scaling`]): t̃ = t c0/L, P̃ = P/(ρc0²), Ã = A/L² (so volumes scale
//! as L³). A patient's features are moved to the model's scale (c0 = 462 cm/s, L = 165 cm) before the
//! inversion, and the estimated parameters moved back: HR as 1/time, E_lv,max as pressure/volume, EDV as volume,
//! CVP as pressure, SVR as pressure·time/volume, Ω unchanged. The self-test works in model units.

use super::library::{Library, LibraryError, LibraryRun, RunOutcome};
use super::shepard::{Shepard, ShepardError, ShepardOptions};
use super::space::{Axis, EstimationPoint, ParameterSpace};
use crate::analysis::beats::BeatOptions;
use crate::analysis::features::Features;
use crate::analysis::shape::{beat_shape, periodic_velocity_features, BeatShape, VelocityFeatures};
use std::fmt;

/// A pulse feature of Figure 4.1, a shape feature of the whole beat, or a velocity feature (issue #16).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Feature {
    Mean,
    Systolic,
    Diastolic,
    PulsePressure,
    MaxDpdt,
    TimeToPeak,
    Period,
    TimeToNotch,
    /// Issue #14's markers: the systolic inflection's time and the augmentation index (second-derivative method).
    InflectionTime,
    AugmentationIndex,
    /// The beat's harmonic k (2–4) relative to the first, c_k = (|H_k|/|H_1|) e^{i(φ_k − kφ_1)}
    /// ([`crate::analysis::shape`]): `HarmonicRe(k)` is 1 + Re c_k and `HarmonicIm(k)` is 1 + Im c_k. The parts
    /// of c_k are continuous where its phase wraps, but can be 0 or change sign; the offset 1 keeps the relative
    /// misfit (5.1) finite (|c_k| < 1 for a pressure pulse, whose harmonics fall off) and weighs an error of 0.01 in
    /// c_k as 1 %. Dimensionless.
    HarmonicRe(u8),
    HarmonicIm(u8),
    /// |H_k|/|H_1|, k in 2–4: positive, dimensionless.
    HarmonicAmplitude(u8),
    /// Velocity features of the site's velocity beat (cm/s; [`crate::analysis::shape::VelocityFeatures`]): the
    /// peak systolic velocity, the mean over the beat (velocity–time integral / period), and the time from the
    /// onset of the velocity upstroke to its peak (s).
    PeakVelocity,
    MeanVelocity,
    TimeToPeakVelocity,
}

/// The thesis's six features for the radial pulse (Section 4.5.4).
pub const THESIS_FEATURES: [Feature; 6] =
    [Feature::Mean, Feature::Systolic, Feature::PulsePressure, Feature::MaxDpdt, Feature::TimeToPeak, Feature::Period];

/// The beat's shape as harmonics 2–4 relative to the first, real and imaginary parts (six numbers).
pub const SHAPE_FEATURES: [Feature; 6] = [
    Feature::HarmonicRe(2),
    Feature::HarmonicIm(2),
    Feature::HarmonicRe(3),
    Feature::HarmonicIm(3),
    Feature::HarmonicRe(4),
    Feature::HarmonicIm(4),
];

/// The velocity features, in the order the CLI uses by default.
pub const VELOCITY_FEATURES: [Feature; 3] = [Feature::PeakVelocity, Feature::MeanVelocity, Feature::TimeToPeakVelocity];

/// The kind of signal a feature is read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SignalKind {
    /// Pressure (mmHg).
    Pressure,
    /// Blood velocity (cm/s), e.g. by Doppler.
    Velocity,
}

impl fmt::Display for SignalKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SignalKind::Pressure => "pressure",
            SignalKind::Velocity => "velocity",
        })
    }
}

/// How a feature scales under (4.3.1)–(4.3.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Dimension {
    Pressure,
    PressurePerTime,
    Time,
    Velocity,
    Dimensionless,
}

/// What is known of one site's beat: its pressure features, its shape, its velocity features (each where read).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Observed {
    pub pressure: Option<Features>,
    pub shape: Option<BeatShape>,
    pub velocity: Option<VelocityFeatures>,
}

impl Feature {
    pub const ALL: [Feature; 22] = [
        Feature::Mean,
        Feature::Systolic,
        Feature::Diastolic,
        Feature::PulsePressure,
        Feature::MaxDpdt,
        Feature::TimeToPeak,
        Feature::Period,
        Feature::TimeToNotch,
        Feature::InflectionTime,
        Feature::AugmentationIndex,
        Feature::HarmonicRe(2),
        Feature::HarmonicIm(2),
        Feature::HarmonicRe(3),
        Feature::HarmonicIm(3),
        Feature::HarmonicRe(4),
        Feature::HarmonicIm(4),
        Feature::HarmonicAmplitude(2),
        Feature::HarmonicAmplitude(3),
        Feature::HarmonicAmplitude(4),
        Feature::PeakVelocity,
        Feature::MeanVelocity,
        Feature::TimeToPeakVelocity,
    ];

    /// Its name with its unit, as the CLI spells it.
    pub fn name(self) -> &'static str {
        const RE: [&str; 3] = ["harmonic2_re", "harmonic3_re", "harmonic4_re"];
        const IM: [&str; 3] = ["harmonic2_im", "harmonic3_im", "harmonic4_im"];
        const AMPLITUDE: [&str; 3] = ["harmonic2_amplitude", "harmonic3_amplitude", "harmonic4_amplitude"];
        let k = |k: u8| (k.clamp(2, 4) - 2) as usize;
        match self {
            Feature::Mean => "mean_mmhg",
            Feature::Systolic => "systolic_mmhg",
            Feature::Diastolic => "diastolic_mmhg",
            Feature::PulsePressure => "pulse_pressure_mmhg",
            Feature::MaxDpdt => "max_dpdt_mmhg_s",
            Feature::TimeToPeak => "time_to_peak_s",
            Feature::Period => "period_s",
            Feature::TimeToNotch => "time_to_notch_s",
            Feature::InflectionTime => "inflection_time_s",
            Feature::AugmentationIndex => "augmentation_index",
            Feature::HarmonicRe(n) => RE[k(n)],
            Feature::HarmonicIm(n) => IM[k(n)],
            Feature::HarmonicAmplitude(n) => AMPLITUDE[k(n)],
            Feature::PeakVelocity => "peak_velocity_cm_s",
            Feature::MeanVelocity => "mean_velocity_cm_s",
            Feature::TimeToPeakVelocity => "time_to_peak_velocity_s",
        }
    }

    /// By name, with or without the unit suffix (`mean`, `mean_mmhg`, `max_dpdt`, `notch`...).
    pub fn parse(text: &str) -> Option<Feature> {
        let t = text.trim();
        Feature::ALL.iter().copied().find(|f| {
            let n = f.name();
            n == t
                || n.strip_suffix("_mmhg")
                    .or(n.strip_suffix("_mmhg_s"))
                    .or(n.strip_suffix("_cm_s"))
                    .or(n.strip_suffix("_s"))
                    == Some(t)
                || (t == "notch" && *f == Feature::TimeToNotch)
                || (t == "pp" && *f == Feature::PulsePressure)
                || (t == "aix" && *f == Feature::AugmentationIndex)
        })
    }

    /// Its value among a pulse's Figure 4.1 features (None for the shape and velocity features, which these do
    /// not hold: see [`Feature::observed`]).
    pub fn value(self, f: &Features) -> Option<f64> {
        match self {
            Feature::Mean => Some(f.mean),
            Feature::Systolic => Some(f.systolic),
            Feature::Diastolic => Some(f.diastolic),
            Feature::PulsePressure => Some(f.pulse_pressure),
            Feature::MaxDpdt => Some(f.max_dpdt),
            Feature::TimeToPeak => Some(f.time_to_peak_s),
            Feature::Period => Some(f.period_s),
            Feature::TimeToNotch => f.time_to_notch_s,
            Feature::InflectionTime => f.inflection_time_s,
            Feature::AugmentationIndex => f.augmentation_index,
            _ => None,
        }
    }

    /// Its value in what is known of a site's beat.
    pub fn observed(self, o: &Observed) -> Option<f64> {
        let part = |k: u8, im: bool| {
            let (re, i) = o.shape?.relative_harmonics[(k.clamp(2, 4) - 2) as usize];
            Some(1.0 + if im { i } else { re })
        };
        match self {
            Feature::HarmonicRe(k) => part(k, false),
            Feature::HarmonicIm(k) => part(k, true),
            Feature::HarmonicAmplitude(k) => o.shape.map(|s| s.amplitude(k.clamp(2, 4) as usize)),
            Feature::PeakVelocity => o.velocity.map(|v| v.peak),
            Feature::MeanVelocity => o.velocity.map(|v| v.mean),
            Feature::TimeToPeakVelocity => o.velocity.map(|v| v.time_to_peak_s),
            _ => self.value(o.pressure.as_ref()?),
        }
    }

    /// The signal it is read from.
    pub fn signal(self) -> SignalKind {
        match self {
            Feature::PeakVelocity | Feature::MeanVelocity | Feature::TimeToPeakVelocity => SignalKind::Velocity,
            _ => SignalKind::Pressure,
        }
    }

    /// Whether it is read from the whole beat's shape.
    pub fn is_shape(self) -> bool {
        matches!(self, Feature::HarmonicRe(_) | Feature::HarmonicIm(_) | Feature::HarmonicAmplitude(_))
    }

    fn dimension(self) -> Dimension {
        match self {
            Feature::Mean | Feature::Systolic | Feature::Diastolic | Feature::PulsePressure => Dimension::Pressure,
            Feature::MaxDpdt => Dimension::PressurePerTime,
            Feature::TimeToPeak
            | Feature::Period
            | Feature::TimeToNotch
            | Feature::InflectionTime
            | Feature::TimeToPeakVelocity => Dimension::Time,
            Feature::PeakVelocity | Feature::MeanVelocity => Dimension::Velocity,
            Feature::AugmentationIndex
            | Feature::HarmonicRe(_)
            | Feature::HarmonicIm(_)
            | Feature::HarmonicAmplitude(_) => Dimension::Dimensionless,
        }
    }
}

/// A feature at a site: one observable of the misfit (5.1).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Observable {
    pub site: String,
    pub feature: Feature,
}

impl Observable {
    pub fn new(site: &str, feature: Feature) -> Observable {
        Observable { site: site.to_string(), feature }
    }
}

impl fmt::Display for Observable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.site, self.feature)
    }
}

/// What is known of `site`'s beat in a converged library run, as far as `needed` asks (the shape and the
/// velocity features are computed from the stored beats here, so a library gains them without a rebuild; the
/// velocity needs a library that stored velocity beats). None if the run did not converge or has no readable
/// pressure features at the site; `Err(())` if a velocity feature is asked and the run kept no velocity beat.
fn run_observed(
    run: &LibraryRun,
    site: &str,
    needed: &[Feature],
    beat_options: &BeatOptions,
) -> Option<Result<Observed, ()>> {
    let RunOutcome::Ran { converged: true, sites, sample_interval_s, .. } = &run.outcome else {
        return None;
    };
    let beat = sites.iter().find(|s| s.site == site)?;
    let pressure = *beat.features.as_ref().ok()?;
    let shape = if needed.iter().any(|f| f.is_shape()) { beat_shape(&beat.pressure_mmhg).ok() } else { None };
    let velocity = if needed.iter().any(|f| f.signal() == SignalKind::Velocity) {
        match &beat.velocity_cm_s {
            None => return Some(Err(())),
            Some(v) => periodic_velocity_features(v, *sample_interval_s, beat_options).ok(),
        }
    } else {
        None
    };
    Some(Ok(Observed { pressure: Some(pressure), shape, velocity }))
}

/// The values of `observables` in a library run, in their order (None where a feature is missing, e.g. no
/// notch); None if the run is not usable at every observable's site. Errors: a velocity feature asked of a run
/// without velocity beats.
pub fn run_values(
    observables: &[Observable],
    run: &LibraryRun,
    beat_options: &BeatOptions,
) -> Option<Result<Vec<Option<f64>>, EstimationError>> {
    let mut by_site: Vec<(&str, Observed)> = Vec::new();
    for o in observables {
        if by_site.iter().any(|(s, _)| *s == o.site) {
            continue;
        }
        let needed: Vec<Feature> = observables.iter().filter(|p| p.site == o.site).map(|p| p.feature).collect();
        match run_observed(run, &o.site, &needed, beat_options)? {
            Ok(observed) => by_site.push((&o.site, observed)),
            Err(()) => return Some(Err(EstimationError::NoVelocityBeats { site: o.site.clone() })),
        }
    }
    Some(Ok(observables
        .iter()
        .map(|o| by_site.iter().find(|(s, _)| *s == o.site).and_then(|(_, observed)| o.feature.observed(observed)))
        .collect()))
}

impl fmt::Display for Feature {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What stops an estimation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EstimationError {
    #[error(transparent)]
    Library(#[from] LibraryError),
    /// The measured pulse's features cannot be read.
    #[error(transparent)]
    Pulse(#[from] crate::analysis::AnalysisError),
    #[error("the surrogate of {feature} cannot be built: {source}")]
    Surrogate { feature: Feature, source: ShepardError },
    #[error("no feature chosen: the misfit needs at least one")]
    NoFeatures,
    #[error("the measured pulse has no {feature} (e.g. no dicrotic notch was found): choose other features")]
    MissingFeature { feature: Feature },
    #[error("the measured {feature} is {value}: the relative misfit (5.1) needs a finite, non-zero feature")]
    BadFeature { feature: Feature, value: f64 },
    #[error("{got} measured features for {expected} surrogates")]
    FeatureCount { got: usize, expected: usize },
    #[error("every parameter is fixed: nothing to estimate")]
    NothingFree,
    #[error(
        "the fixed {axis} = {} {unit} lies outside the library's range [{}, {}]",
        axis.to_clinical(*.value), axis.to_clinical(*.min), axis.to_clinical(*.max), unit = axis.clinical_unit()
    )]
    FixedOutOfRange { axis: Axis, value: f64, min: f64, max: f64 },
    #[error("{what} = {value} is invalid: {why}")]
    InvalidScaling { what: &'static str, value: f64, why: &'static str },
    #[error(
        "the library has no velocity beats at the {site} site: it was built before velocity was recorded; rebuild \
         it (`sphygmo library build --out NEW_DIR` with the same options) to match velocity features"
    )]
    NoVelocityBeats { site: String },
    #[error("{feature} is a {wanted} feature, but the signal at the {site} site is {given}")]
    WrongSignal { feature: Feature, site: String, wanted: SignalKind, given: SignalKind },
    #[error("the {kind} at the {site} site is given twice")]
    DuplicateSignal { site: String, kind: SignalKind },
    #[error("no pressure pulse is given: an estimate needs at least one")]
    NoPressureSignal,
    #[error("no start point has a finite misfit: the measured features lie outside what the library spans")]
    NoStart,
    /// The posterior sampler's options, likelihood or start (issue #16).
    #[error(transparent)]
    Sampler(#[from] super::mcmc::SamplerError),
}

/// A measured feature may lie this fraction of the library's range of that feature outside it before it is named.
pub const RANGE_MARGIN: f64 = 0.05;
/// A free parameter this close to a bound (fraction of its range) is named as on the bound.
pub const BOUND_FRACTION: f64 = 0.01;
/// The misfit may reach this multiple of the sum of the surrogates' squared leave-one-out errors (twice their RMS
/// error per feature) before it is named.
pub const MISFIT_FACTOR: f64 = 4.0;
/// The least misfit named, per feature: (0.1 %)².
const MISFIT_FLOOR_PER_FEATURE: f64 = 1e-6;

/// A reason not to trust an estimate (module doc). Each names what was seen and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EstimationWarning {
    #[error(
        "the library is incomplete: of its {points} points, {missing} have no run{examples}, {failed} failed and \
         {unsteady} did not reach the steady state; the surrogates cover only part of the space (resume the build)",
        examples = if .missing_examples.is_empty() { String::new() } else {
            format!(" (points {})", .missing_examples.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(", "))
        }
    )]
    IncompleteLibrary { points: usize, missing: usize, missing_examples: Vec<usize>, failed: usize, unsteady: usize },
    #[error(
        "the measured {feature} = {value:.4} lies outside the library's range {min:.4}–{max:.4} (by more than \
         {margin:.0} % of that range): the surrogates extrapolate there",
        margin = 100.0 * RANGE_MARGIN
    )]
    FeatureOutsideLibrary { feature: Feature, value: f64, min: f64, max: f64 },
    #[error(
        "the estimated {axis} = {:.4} {unit} lies on the bound of the space ({}–{} {unit}, within \
         {fraction:.0} % of its range): the best fit may lie outside the space",
        axis.to_clinical(*.value), axis.to_clinical(*.min), axis.to_clinical(*.max),
        unit = axis.clinical_unit(),
        fraction = 100.0 * BOUND_FRACTION
    )]
    OnBound { axis: Axis, value: f64, min: f64, max: f64 },
    #[error(
        "the final misfit {misfit:.3e} is above what the surrogates' own error explains ({expected:.3e}, {factor} × \
         the sum of their squared leave-one-out errors): the measured features are not matched by any point of \
         the space",
        factor = MISFIT_FACTOR
    )]
    MisfitAboveSurrogateError { misfit: f64, expected: f64 },
    #[error(
        "underdetermined: {features} feature(s) are matched for {free} free parameter(s); many parameter sets fit \
         them equally (a misfit near 0 says nothing): match at least {free} features, or fix parameters with --fix"
    )]
    Underdetermined { features: usize, free: usize },
}

impl EstimationWarning {
    /// A short machine-readable name.
    pub fn kind(&self) -> &'static str {
        match self {
            EstimationWarning::IncompleteLibrary { .. } => "incomplete_library",
            EstimationWarning::FeatureOutsideLibrary { .. } => "feature_outside_library",
            EstimationWarning::OnBound { .. } => "parameter_on_bound",
            EstimationWarning::MisfitAboveSurrogateError { .. } => "misfit_above_surrogate_error",
            EstimationWarning::Underdetermined { .. } => "underdetermined",
        }
    }
}

/// Whether every point of the library's header has a converged run; else the warning that says what is not.
pub fn library_completeness(library: &Library) -> Option<EstimationWarning> {
    let points = library.header.points.len();
    let missing: Vec<usize> = library
        .header
        .points
        .iter()
        .filter(|p| !library.runs.iter().any(|r| r.index == p.index))
        .map(|p| p.index)
        .collect();
    let failed = library.failed();
    let unsteady = library.not_converged();
    if missing.is_empty() && failed == 0 && unsteady == 0 {
        return None;
    }
    Some(EstimationWarning::IncompleteLibrary {
        points,
        missing: missing.len(),
        missing_examples: missing.iter().take(5).copied().collect(),
        failed,
        unsteady,
    })
}

/// The reasons not to trust `estimate` of `measured` (module doc), given which parameters were `fixed`.
pub fn assess(
    surrogates: &Surrogates,
    measured: &[f64],
    fixed: &[Option<f64>; 6],
    estimate: &Estimate,
) -> Vec<EstimationWarning> {
    let mut out = Vec::new();
    let free = fixed.iter().filter(|f| f.is_none()).count();
    if surrogates.features.len() < free {
        out.push(EstimationWarning::Underdetermined { features: surrogates.features.len(), free });
    }
    for ((&feature, &value), (min, max)) in surrogates.features.iter().zip(measured).zip(surrogates.feature_ranges()) {
        let margin = RANGE_MARGIN * (max - min);
        if !(value >= min - margin && value <= max + margin) {
            out.push(EstimationWarning::FeatureOutsideLibrary { feature, value, min, max });
        }
    }
    for &axis in &Axis::ALL {
        if fixed[axis.index()].is_some() {
            continue;
        }
        let (min, max) = surrogates.space.range(axis);
        let value = estimate.point.get(axis);
        let tol = BOUND_FRACTION * (max - min);
        if value <= min + tol || value >= max - tol {
            out.push(EstimationWarning::OnBound { axis, value, min, max });
        }
    }
    let errors = surrogates.leave_one_out_errors();
    let expected =
        (MISFIT_FACTOR * errors.iter().map(|e| e * e).sum::<f64>()).max(MISFIT_FLOOR_PER_FEATURE * errors.len() as f64);
    if !(estimate.misfit <= expected) {
        out.push(EstimationWarning::MisfitAboveSurrogateError { misfit: estimate.misfit, expected });
    }
    out
}

/// One Shepard surrogate per observable (a feature at a site), over the library's dimensionless unit cube.
#[derive(Debug, Clone)]
pub struct Surrogates {
    space: ParameterSpace,
    observables: Vec<Observable>,
    /// The observables' features, in their order.
    features: Vec<Feature>,
    shepards: Vec<Shepard>,
    /// The library's points (dimensionless) with their features in `features` order (None where missing).
    library: Vec<([f64; 6], Vec<Option<f64>>)>,
    /// [`Surrogates::leave_one_out_errors`], computed once (the inversion's assessment, the posterior's likelihood
    /// and the check all read it; each computation costs one evaluation per library run and feature).
    leave_one_out: std::sync::OnceLock<Vec<f64>>,
}

impl Surrogates {
    /// Build the surrogates of `features` at `site` from the library's converged runs.
    pub fn build(
        library: &Library,
        site: &str,
        features: &[Feature],
        options: ShepardOptions,
    ) -> Result<Surrogates, EstimationError> {
        let observables: Vec<Observable> = features.iter().map(|&f| Observable::new(site, f)).collect();
        Surrogates::build_observables(library, &observables, options)
    }

    /// Build the surrogates of `observables` (features at one or several sites) from the library's converged runs
    /// that can be read at every observable's site. Shape and velocity features are computed from the stored
    /// beats ([`run_values`]).
    pub fn build_observables(
        library: &Library,
        observables: &[Observable],
        options: ShepardOptions,
    ) -> Result<Surrogates, EstimationError> {
        if observables.is_empty() {
            return Err(EstimationError::NoFeatures);
        }
        let space = library.header.space();
        for o in observables {
            library.site_features(&o.site)?;
        }
        let beat_options = library.header.features.options().beats;
        let mut rows: Vec<([f64; 6], Vec<Option<f64>>)> = Vec::new();
        for run in &library.runs {
            if let Some(values) = run_values(observables, run, &beat_options) {
                rows.push((space.dimensionless(&run.point), values?));
            }
        }
        let features: Vec<Feature> = observables.iter().map(|o| o.feature).collect();
        let mut shepards = Vec::with_capacity(features.len());
        for (i, &feature) in features.iter().enumerate() {
            let (nodes, values): (Vec<Vec<f64>>, Vec<f64>) =
                rows.iter().filter_map(|(x, v)| v[i].map(|v| (x.to_vec(), v))).unzip();
            shepards.push(
                Shepard::build(&nodes, &values, options)
                    .map_err(|source| EstimationError::Surrogate { feature, source })?,
            );
        }
        Ok(Surrogates {
            space,
            observables: observables.to_vec(),
            features,
            shepards,
            library: rows,
            leave_one_out: std::sync::OnceLock::new(),
        })
    }

    /// The observables' features, in their order (their sites: [`Surrogates::observables`]).
    pub fn features(&self) -> &[Feature] {
        &self.features
    }

    pub fn observables(&self) -> &[Observable] {
        &self.observables
    }

    pub fn space(&self) -> &ParameterSpace {
        &self.space
    }

    /// Library runs used (those with every chosen feature may be fewer: see the notch).
    pub fn runs(&self) -> usize {
        self.library.len()
    }

    /// Per feature, the least and greatest value among the library's runs.
    pub fn feature_ranges(&self) -> Vec<(f64, f64)> {
        (0..self.features.len())
            .map(|i| {
                self.library
                    .iter()
                    .filter_map(|(_, v)| v[i])
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
            })
            .collect()
    }

    /// Per feature, the RMS relative error of the surrogate at each library run predicted from the other runs
    /// ([`Shepard::evaluate_without`]); runs whose prediction has no support are left out (0 if none is left).
    pub fn leave_one_out_errors(&self) -> Vec<f64> {
        self.leave_one_out.get_or_init(|| self.compute_leave_one_out_errors()).clone()
    }

    fn compute_leave_one_out_errors(&self) -> Vec<f64> {
        (0..self.features.len())
            .map(|i| {
                let nodes = self.library.iter().filter_map(|(x, v)| v[i].map(|v| (x, v)));
                let (mut sum, mut count) = (0.0, 0usize);
                for (k, (x, value)) in nodes.enumerate() {
                    if let Ok(p) = self.shepards[i].evaluate_without(x, k) {
                        let e = (p - value) / value;
                        if e.is_finite() {
                            sum += e * e;
                            count += 1;
                        }
                    }
                }
                if count == 0 {
                    0.0
                } else {
                    (sum / count as f64).sqrt()
                }
            })
            .collect()
    }

    /// Per block of observables (the features at one site, sites in their first-seen order), the RMS of its
    /// surrogates' [`Surrogates::leave_one_out_errors`]: how well each signal's block is interpolated.
    pub fn leave_one_out_errors_by_site(&self) -> Vec<(String, f64)> {
        let errors = self.leave_one_out_errors();
        let mut sites: Vec<&str> = Vec::new();
        for o in &self.observables {
            if !sites.contains(&o.site.as_str()) {
                sites.push(&o.site);
            }
        }
        sites
            .into_iter()
            .map(|site| {
                let e: Vec<f64> =
                    self.observables.iter().zip(&errors).filter(|(o, _)| o.site == site).map(|(_, e)| *e).collect();
                (site.to_string(), (e.iter().map(|e| e * e).sum::<f64>() / e.len() as f64).sqrt())
            })
            .collect()
    }

    /// Nodal fits that stayed rank-deficient and were damped, summed over the surrogates.
    pub fn stabilized_nodes(&self) -> usize {
        self.shepards.iter().map(Shepard::stabilized_nodes).sum()
    }

    pub fn shepard(&self, i: usize) -> &Shepard {
        &self.shepards[i]
    }

    /// The features predicted at a dimensionless point, into `out`. No allocation.
    pub fn predict_dimensionless(&self, x: &[f64; 6], out: &mut [f64]) -> Result<(), ShepardError> {
        for (s, o) in self.shepards.iter().zip(out.iter_mut()) {
            *o = s.evaluate(x)?;
        }
        Ok(())
    }

    /// The features predicted at a point.
    pub fn predict(&self, p: &EstimationPoint) -> Result<Vec<f64>, ShepardError> {
        let mut out = vec![0.0; self.features.len()];
        self.predict_dimensionless(&self.space.dimensionless(p), &mut out)?;
        Ok(out)
    }

    fn misfit(&self, x: &[f64; 6], measured: &[f64], scratch: &mut [f64]) -> f64 {
        match self.predict_dimensionless(x, scratch) {
            Ok(()) => scratch.iter().zip(measured).map(|(s, m)| ((s - m) / m).powi(2)).sum(),
            Err(_) => f64::INFINITY,
        }
    }
}

/// The measured values of `features` from a pulse's features.
pub fn feature_values(features: &[Feature], measured: &Features) -> Result<Vec<f64>, EstimationError> {
    observed_values(features, &Observed { pressure: Some(*measured), ..Observed::default() })
}

/// The measured values of `features` from what is known of a beat (pressure features, shape, velocity).
pub fn observed_values(features: &[Feature], observed: &Observed) -> Result<Vec<f64>, EstimationError> {
    features
        .iter()
        .map(|&feature| {
            let value = feature.observed(observed).ok_or(EstimationError::MissingFeature { feature })?;
            if !(value.is_finite() && value != 0.0) {
                return Err(EstimationError::BadFeature { feature, value });
            }
            Ok(value)
        })
        .collect()
}

/// Control of the minimization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InversionOptions {
    /// Start points (the best-matching library points).
    pub starts: usize,
    /// Misfit evaluations per Nelder–Mead run.
    pub max_evaluations: usize,
    /// Initial simplex edge in dimensionless units.
    pub initial_step: f64,
}

impl Default for InversionOptions {
    fn default() -> Self {
        InversionOptions { starts: 6, max_evaluations: 4000, initial_step: 0.1 }
    }
}

/// The result of an inversion.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    pub point: EstimationPoint,
    /// (5.1) at the estimate.
    pub misfit: f64,
    /// The surrogates' features at the estimate, in the surrogates' order.
    pub predicted: Vec<f64>,
    pub evaluations: usize,
}

/// Find the parameters whose surrogate features best match `measured` (in the surrogates' feature order), with
/// the parameters given in `fixed` (axis units) held at their values.
pub fn invert(
    surrogates: &Surrogates,
    measured: &[f64],
    fixed: &[Option<f64>; 6],
    options: &InversionOptions,
) -> Result<Estimate, EstimationError> {
    let nf = surrogates.features.len();
    let space = &surrogates.space;
    let fixed_x = checked_inputs(space, &surrogates.features, measured, fixed)?;
    let free: Vec<usize> = (0..6).filter(|&k| fixed_x[k].is_none()).collect();
    let mut scratch = vec![0.0; nf];
    let mut evaluations = 0;
    let full = |y: &[f64]| -> ([f64; 6], f64) {
        let mut x = [0.0; 6];
        let mut excursion = 0.0;
        let mut j = 0;
        for k in 0..6 {
            x[k] = match fixed_x[k] {
                Some(v) => v,
                None => {
                    let c = y[j].clamp(0.0, 1.0);
                    excursion += (y[j] - c).powi(2);
                    j += 1;
                    c
                }
            };
        }
        (x, excursion)
    };
    let mut cost = |y: &[f64]| -> f64 {
        evaluations += 1;
        let (x, excursion) = full(y);
        surrogates.misfit(&x, measured, &mut scratch) + excursion
    };

    // Start points: the library points whose own features fit best, the fixed parameters substituted.
    let mut ranked: Vec<(f64, Vec<f64>)> = surrogates
        .library
        .iter()
        .filter_map(|(x, v)| {
            let misfit: Option<f64> =
                v.iter().zip(measured).map(|(f, m)| f.map(|f| ((f - m) / m).powi(2))).sum::<Option<f64>>();
            misfit.map(|m| (m, free.iter().map(|&k| x[k]).collect::<Vec<f64>>()))
        })
        .collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut starts: Vec<Vec<f64>> = Vec::new();
    for (_, y) in ranked {
        if starts.len() >= options.starts.max(1) {
            break;
        }
        if !starts.iter().any(|s| s.iter().zip(&y).all(|(a, b)| (a - b).abs() < 1e-9)) {
            starts.push(y);
        }
    }
    let mut best: Option<(f64, Vec<f64>)> = None;
    for start in starts {
        let (mut y, mut f) = nelder_mead(&mut cost, &start, options.initial_step, options.max_evaluations);
        if f.is_finite() {
            let (y2, f2) = nelder_mead(&mut cost, &y, options.initial_step / 4.0, options.max_evaluations);
            if f2 <= f {
                (y, f) = (y2, f2);
            }
        }
        if f.is_finite() && !matches!(&best, Some(b) if b.0 <= f) {
            best = Some((f, y));
        }
    }
    let (_, y) = best.ok_or(EstimationError::NoStart)?;
    let (x, _) = full(&y);
    let mut predicted = vec![0.0; nf];
    surrogates.predict_dimensionless(&x, &mut predicted).map_err(|_| EstimationError::NoStart)?;
    let misfit = predicted.iter().zip(measured).map(|(s, m)| ((s - m) / m).powi(2)).sum();
    let point = EstimationPoint::from_array(std::array::from_fn(|k| {
        let (min, max) = space.range(Axis::ALL[k]);
        match fixed[k] {
            Some(v) => v,
            None => min + (max - min) * x[k],
        }
    }));
    Ok(Estimate { point, misfit, predicted, evaluations })
}

/// The measured features checked (one per feature, finite, non-zero) and the fixed values checked (inside the
/// space) and moved to the unit cube; at least one parameter must be free. Shared by [`invert`] and the posterior
/// sampler ([`super::mcmc::sample_posterior`]).
pub(crate) fn checked_inputs(
    space: &ParameterSpace,
    features: &[Feature],
    measured: &[f64],
    fixed: &[Option<f64>; 6],
) -> Result<[Option<f64>; 6], EstimationError> {
    if measured.len() != features.len() {
        return Err(EstimationError::FeatureCount { got: measured.len(), expected: features.len() });
    }
    for (&feature, &value) in features.iter().zip(measured) {
        if !(value.is_finite() && value != 0.0) {
            return Err(EstimationError::BadFeature { feature, value });
        }
    }
    let mut fixed_x = [None; 6];
    for (k, f) in fixed.iter().enumerate() {
        if let Some(v) = *f {
            let axis = Axis::ALL[k];
            let (min, max) = space.range(axis);
            if !(v.is_finite() && (min..=max).contains(&v)) {
                return Err(EstimationError::FixedOutOfRange { axis, value: v, min, max });
            }
            fixed_x[k] = Some((v - min) / (max - min));
        }
    }
    if fixed_x.iter().all(Option::is_some) {
        return Err(EstimationError::NothingFree);
    }
    Ok(fixed_x)
}

/// Nelder–Mead (reflection 1, expansion 2, contraction ½, shrink ½) from `x0` with edge `step`; returns the best
/// vertex and its value. Stops when the values and the simplex have collapsed or after `max_evaluations`.
pub fn nelder_mead(f: &mut dyn FnMut(&[f64]) -> f64, x0: &[f64], step: f64, max_evaluations: usize) -> (Vec<f64>, f64) {
    let n = x0.len();
    let mut simplex: Vec<Vec<f64>> = vec![x0.to_vec()];
    for i in 0..n {
        let mut v = x0.to_vec();
        v[i] += if v[i] + step <= 1.0 { step } else { -step };
        simplex.push(v);
    }
    let mut values: Vec<f64> = simplex.iter().map(|v| f(v)).collect();
    let mut evaluations = n + 1;
    let mut centroid = vec![0.0; n];
    let point = |c: &[f64], w: &[f64], t: f64| -> Vec<f64> { c.iter().zip(w).map(|(c, w)| c + t * (w - c)).collect() };
    while evaluations < max_evaluations {
        let mut order: Vec<usize> = (0..=n).collect();
        order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        simplex = order.iter().map(|&i| simplex[i].clone()).collect();
        values = order.iter().map(|&i| values[i]).collect();
        let (lo, hi) = (values[0], values[n]);
        let size = simplex[1..]
            .iter()
            .map(|v| v.iter().zip(&simplex[0]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        if (hi - lo).abs() <= 1e-14 + 1e-10 * lo.abs() && size < 1e-8 {
            break;
        }
        if size < 1e-12 {
            break;
        }
        centroid.iter_mut().for_each(|c| *c = 0.0);
        for v in &simplex[..n] {
            for (c, x) in centroid.iter_mut().zip(v) {
                *c += x / n as f64;
            }
        }
        let worst = simplex[n].clone();
        let reflected = point(&centroid, &worst, -1.0);
        let fr = f(&reflected);
        evaluations += 1;
        if fr < values[0] {
            let expanded = point(&centroid, &worst, -2.0);
            let fe = f(&expanded);
            evaluations += 1;
            if fe < fr {
                (simplex[n], values[n]) = (expanded, fe);
            } else {
                (simplex[n], values[n]) = (reflected, fr);
            }
        } else if fr < values[n - 1] {
            (simplex[n], values[n]) = (reflected, fr);
        } else {
            let (candidate, fc) = if fr < values[n] {
                let c = point(&centroid, &reflected, 0.5);
                let fc = f(&c);
                (c, fc)
            } else {
                let c = point(&centroid, &worst, 0.5);
                let fc = f(&c);
                (c, fc)
            };
            evaluations += 1;
            if fc < values[n].min(fr) {
                (simplex[n], values[n]) = (candidate, fc);
            } else {
                let best = simplex[0].clone();
                for i in 1..=n {
                    simplex[i] = point(&best, &simplex[i], 0.5);
                    values[i] = f(&simplex[i]);
                }
                evaluations += n;
            }
        }
    }
    let i = (0..=n).min_by(|&a, &b| values[a].total_cmp(&values[b])).expect("non-empty");
    (simplex[i].clone(), values[i])
}

/// The scales of (4.3.1)–(4.3.5): a reference wave speed c0 (cm/s), a length L (cm) and the blood density ρ
/// (g/cm³).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scaling {
    pub wave_speed_cm_s: f64,
    pub length_cm: f64,
    pub density_g_cm3: f64,
}

impl Scaling {
    /// The model's: c0 = 462 cm/s (aortic root), L = 165 cm (the aorta's length; an individual of that height),
    /// with the given density.
    pub fn model(density_g_cm3: f64) -> Scaling {
        Scaling { wave_speed_cm_s: 462.0, length_cm: 165.0, density_g_cm3 }
    }

    pub fn new(wave_speed_cm_s: f64, length_cm: f64, density_g_cm3: f64) -> Result<Scaling, EstimationError> {
        for (what, value) in
            [("wave speed (cm/s)", wave_speed_cm_s), ("length (cm)", length_cm), ("density (g/cm³)", density_g_cm3)]
        {
            if !(value.is_finite() && value > 0.0) {
                return Err(EstimationError::InvalidScaling { what, value, why: "must be finite and positive" });
            }
        }
        Ok(Scaling { wave_speed_cm_s, length_cm, density_g_cm3 })
    }

    fn pressure(&self) -> f64 {
        self.density_g_cm3 * self.wave_speed_cm_s.powi(2)
    }

    fn time(&self) -> f64 {
        self.length_cm / self.wave_speed_cm_s
    }

    fn volume(&self) -> f64 {
        self.length_cm.powi(3)
    }

    /// A feature value measured at this scale, expressed at scale `to` (same dimensionless value).
    pub fn feature_to(&self, feature: Feature, value: f64, to: &Scaling) -> f64 {
        let p = to.pressure() / self.pressure();
        let t = to.time() / self.time();
        match feature.dimension() {
            Dimension::Pressure => value * p,
            Dimension::PressurePerTime => value * p / t,
            Dimension::Time => value * t,
            Dimension::Velocity => value * (to.length_cm / self.length_cm) / t,
            Dimension::Dimensionless => value,
        }
    }

    /// The six parameters at this scale, expressed at scale `to`.
    pub fn point_to(&self, point: &EstimationPoint, to: &Scaling) -> EstimationPoint {
        let p = to.pressure() / self.pressure();
        let t = to.time() / self.time();
        let v = to.volume() / self.volume();
        EstimationPoint {
            hr_bpm: point.hr_bpm / t,
            elv_max_dyn_cm5: point.elv_max_dyn_cm5 * p / v,
            edv_ml: point.edv_ml * v,
            omega: point.omega,
            cvp_mmhg: point.cvp_mmhg * p,
            svr_pru: point.svr_pru * p * t / v,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::test_model::{quadratic_features as synthetic, quadratic_library};

    fn synthetic_library() -> Library {
        quadratic_library(250, 5)
    }

    #[test]
    fn the_inversion_recovers_a_point_from_exact_surrogates_with_and_without_a_fixed_parameter() {
        let library = synthetic_library();
        let s = Surrogates::build(&library, "radial", &THESIS_FEATURES, ShepardOptions::default()).unwrap();
        let truth = [0.42, 0.61, 0.37, 0.55, 0.28, 0.47];
        let measured = feature_values(&THESIS_FEATURES, &synthetic(&truth)).unwrap();
        let predicted = s.predict_dimensionless(&truth, &mut [0.0; 6]);
        assert!(predicted.is_ok());
        let e = invert(&s, &measured, &[None; 6], &InversionOptions::default()).unwrap();
        let got = s.space().dimensionless(&e.point);
        for k in 0..6 {
            assert!((got[k] - truth[k]).abs() < 1e-3, "axis {k}: {got:?} vs {truth:?} (misfit {})", e.misfit);
        }
        assert!(e.misfit < 1e-12, "{}", e.misfit);
        // CVP fixed at its true value (axis 4): the other five are found, CVP is returned as given.
        let cvp = 0.0 + 30.0 * truth[4];
        let mut fixed = [None; 6];
        fixed[4] = Some(cvp);
        let e = invert(&s, &measured, &fixed, &InversionOptions::default()).unwrap();
        assert_eq!(e.point.cvp_mmhg, cvp);
        let got = s.space().dimensionless(&e.point);
        assert!(got.iter().zip(&truth).all(|(a, b)| (a - b).abs() < 1e-3), "{got:?}");
        // Errors: a fixed value outside the range, everything fixed, a missing feature, a zero feature.
        fixed[4] = Some(40.0);
        assert!(matches!(
            invert(&s, &measured, &fixed, &InversionOptions::default()),
            Err(EstimationError::FixedOutOfRange { axis: Axis::Cvp, .. })
        ));
        let all = [Some(60.0), Some(5000.0), Some(80.0), Some(0.4), Some(5.0), Some(1.0)];
        assert_eq!(invert(&s, &measured, &all, &InversionOptions::default()), Err(EstimationError::NothingFree));
        let no_notch = Features { time_to_notch_s: None, ..synthetic(&truth) };
        assert_eq!(
            feature_values(&[Feature::TimeToNotch], &no_notch),
            Err(EstimationError::MissingFeature { feature: Feature::TimeToNotch })
        );
        let mut zero = measured.clone();
        zero[0] = 0.0;
        assert!(matches!(
            invert(&s, &zero, &[None; 6], &InversionOptions::default()),
            Err(EstimationError::BadFeature { .. })
        ));
        assert!(matches!(
            Surrogates::build(&library, "carotid", &THESIS_FEATURES, ShepardOptions::default()),
            Err(EstimationError::Library(LibraryError::NoRuns { .. }))
        ));
    }

    #[test]
    fn nelder_mead_finds_the_minimum_of_a_quadratic_bowl() {
        let mut f = |x: &[f64]| (x[0] - 0.3).powi(2) + 10.0 * (x[1] - 0.7).powi(2) + (x[0] - x[2]).powi(2);
        let (x, v) = nelder_mead(&mut f, &[0.5, 0.5, 0.5], 0.1, 5000);
        assert!(v < 1e-12, "{v}");
        assert!((x[0] - 0.3).abs() < 1e-5 && (x[1] - 0.7).abs() < 1e-5 && (x[2] - 0.3).abs() < 1e-5, "{x:?}");
    }

    #[test]
    fn features_parse_by_name_and_scale_by_dimension() {
        assert_eq!(Feature::parse("mean"), Some(Feature::Mean));
        assert_eq!(Feature::parse("max_dpdt_mmhg_s"), Some(Feature::MaxDpdt));
        assert_eq!(Feature::parse("max_dpdt"), Some(Feature::MaxDpdt));
        assert_eq!(Feature::parse("notch"), Some(Feature::TimeToNotch));
        assert_eq!(Feature::parse("period"), Some(Feature::Period));
        assert_eq!(Feature::parse("inflection_time"), Some(Feature::InflectionTime));
        assert_eq!(Feature::parse("aix"), Some(Feature::AugmentationIndex));
        assert_eq!(Feature::parse("augmentation_index"), Some(Feature::AugmentationIndex));
        assert_eq!(Feature::parse("nope"), None);
        let model = Scaling::model(1.05);
        let patient = Scaling::new(2.0 * 462.0, 165.0, 1.05).unwrap();
        // Twice the wave speed: pressures ×4, times ×½, dP/dt ×8 — from the model to that patient.
        assert!((model.feature_to(Feature::Mean, 100.0, &patient) - 400.0).abs() < 1e-9);
        assert!((model.feature_to(Feature::Period, 0.8, &patient) - 0.4).abs() < 1e-12);
        assert!((model.feature_to(Feature::MaxDpdt, 1000.0, &patient) - 8000.0).abs() < 1e-9);
        let p = EstimationPoint {
            hr_bpm: 60.0,
            elv_max_dyn_cm5: 5000.0,
            edv_ml: 100.0,
            omega: 0.4,
            cvp_mmhg: 5.0,
            svr_pru: 1.0,
        };
        let q = model.point_to(&p, &patient);
        assert_eq!((q.hr_bpm, q.edv_ml, q.omega, q.cvp_mmhg, q.svr_pru), (120.0, 100.0, 0.4, 20.0, 2.0));
        let back = patient.point_to(&q, &model);
        assert!((back.elv_max_dyn_cm5 - p.elv_max_dyn_cm5).abs() < 1e-9);
        assert!(Scaling::new(-1.0, 165.0, 1.05).is_err());
    }

    #[test]
    fn fewer_features_than_free_parameters_is_named_underdetermined() {
        let library = synthetic_library();
        let features = [Feature::Period];
        let s = Surrogates::build(&library, "radial", &features, ShepardOptions::default()).unwrap();
        let truth = [0.42, 0.61, 0.37, 0.55, 0.28, 0.47];
        let measured = feature_values(&features, &synthetic(&truth)).unwrap();
        let e = invert(&s, &measured, &[None; 6], &InversionOptions::default()).unwrap();
        let w = assess(&s, &measured, &[None; 6], &e);
        assert!(w.contains(&EstimationWarning::Underdetermined { features: 1, free: 6 }), "{w:?}");
        let text = w.iter().map(|w| w.to_string()).collect::<Vec<_>>().join("\n");
        assert!(text.contains("1 feature(s) are matched for 6 free parameter(s)"), "{text}");
        assert_eq!(EstimationWarning::Underdetermined { features: 1, free: 6 }.kind(), "underdetermined");
        // With five parameters fixed, one feature for one parameter is determined.
        let mut fixed = [None; 6];
        for (k, f) in fixed.iter_mut().enumerate().skip(1) {
            *f = Some(e.point.to_array()[k]);
        }
        assert!(!assess(&s, &measured, &fixed, &e)
            .iter()
            .any(|w| matches!(w, EstimationWarning::Underdetermined { .. })));
    }

    #[test]
    fn assessments_name_what_is_out_of_range_on_a_bound_or_unexplained() {
        let library = synthetic_library();
        let s = Surrogates::build(&library, "radial", &THESIS_FEATURES, ShepardOptions::default()).unwrap();
        // Quadratics are reproduced exactly: the leave-one-out errors are round-off.
        let loo = s.leave_one_out_errors();
        assert!(loo.iter().all(|e| *e < 1e-6), "{loo:?}");
        // An interior point, matched exactly: nothing to say.
        let truth = [0.42, 0.61, 0.37, 0.55, 0.28, 0.47];
        let measured = feature_values(&THESIS_FEATURES, &synthetic(&truth)).unwrap();
        let e = invert(&s, &measured, &[None; 6], &InversionOptions::default()).unwrap();
        assert_eq!(assess(&s, &measured, &[None; 6], &e), vec![]);
        assert_eq!(library_completeness(&library), None);
        // Features far outside the library's: named, with the misfit it leaves.
        let mut far = measured.clone();
        far[3] *= 3.0; // max dP/dt
        let e = invert(&s, &far, &[None; 6], &InversionOptions::default()).unwrap();
        let w = assess(&s, &far, &[None; 6], &e);
        assert!(
            w.iter().any(|w| matches!(w, EstimationWarning::FeatureOutsideLibrary { feature: Feature::MaxDpdt, .. })),
            "{w:?}"
        );
        assert!(w.iter().any(|w| matches!(w, EstimationWarning::MisfitAboveSurrogateError { .. })), "{w:?}");
        assert!(w.iter().any(|w| matches!(w, EstimationWarning::OnBound { .. })), "{w:?}");
        let text = w.iter().map(|w| w.to_string()).collect::<Vec<_>>().join("\n");
        assert!(text.contains("outside the library's range") && text.contains("on the bound"), "{text}");
        // A point on a bound of the space (HR at its minimum): named, the fixed parameters are not.
        let edge = [0.0, 0.61, 0.37, 0.55, 0.28, 0.47];
        let measured = feature_values(&THESIS_FEATURES, &synthetic(&edge)).unwrap();
        let e = invert(&s, &measured, &[None; 6], &InversionOptions::default()).unwrap();
        let w = assess(&s, &measured, &[None; 6], &e);
        assert!(w.iter().any(|w| matches!(w, EstimationWarning::OnBound { axis: Axis::HeartRate, .. })), "{w:?}");
        let mut fixed = [None; 6];
        fixed[0] = Some(e.point.hr_bpm);
        assert!(!assess(&s, &measured, &fixed, &e)
            .iter()
            .any(|w| matches!(w, EstimationWarning::OnBound { axis: Axis::HeartRate, .. })));
        // A library with runs missing and one failed.
        let mut partial = synthetic_library();
        partial.runs.retain(|r| r.index % 10 != 3);
        partial.runs[0].outcome = super::super::library::RunOutcome::Failed { reason: "diverged".into() };
        let w = library_completeness(&partial).expect("incomplete");
        let text = w.to_string();
        assert!(text.contains("of its 250 points, 25 have no run (points 3, 13, 23, 33, 43), 1 failed"), "{text}");
    }

    #[test]
    fn two_sites_inverted_together_recover_the_truth_neither_determines_alone() {
        // A second site, "carotid", whose features are the test model's at a reflected SVR: quadratic in the
        // point too, so its surrogates are exact as well.
        let mut library = synthetic_library();
        for run in &mut library.runs {
            let x = library.header.space().dimensionless(&run.point);
            let RunOutcome::Ran { sites, .. } = &mut run.outcome else { unreachable!("every test run ran") };
            let y = [x[0], x[1], x[2], x[3], x[4], 1.0 - x[5]];
            sites.push(super::super::library::SiteBeat {
                site: "carotid".into(),
                pressure_mmhg: vec![],
                velocity_cm_s: None,
                features: Ok(synthetic(&y)),
            });
        }
        let radial = [Feature::Mean, Feature::Systolic, Feature::Period];
        let carotid = [Feature::PulsePressure, Feature::MaxDpdt, Feature::TimeToPeak];
        let observables: Vec<Observable> = radial
            .iter()
            .map(|&f| Observable::new("radial", f))
            .chain(carotid.iter().map(|&f| Observable::new("carotid", f)))
            .collect();
        let s = Surrogates::build_observables(&library, &observables, ShepardOptions::default()).unwrap();
        let truth = [0.42, 0.61, 0.37, 0.55, 0.28, 0.47];
        let reflected = [0.42, 0.61, 0.37, 0.55, 0.28, 0.53];
        let mut measured = feature_values(&radial, &synthetic(&truth)).unwrap();
        measured.extend(feature_values(&carotid, &synthetic(&reflected)).unwrap());
        let e = invert(&s, &measured, &[None; 6], &InversionOptions::default()).unwrap();
        let got = s.space().dimensionless(&e.point);
        for k in 0..6 {
            assert!((got[k] - truth[k]).abs() < 1e-3, "axis {k}: {got:?} vs {truth:?} (misfit {})", e.misfit);
        }
        assert!(e.misfit < 1e-12, "{}", e.misfit);
        assert_eq!(assess(&s, &measured, &[None; 6], &e), vec![]);
        // The misfit is the sum of the two blocks': the carotid block alone at the truth leaves the radial one.
        let blocks = s.leave_one_out_errors_by_site();
        assert_eq!(blocks.iter().map(|(site, _)| site.as_str()).collect::<Vec<_>>(), ["radial", "carotid"]);
        assert!(blocks.iter().all(|(_, e)| *e < 1e-6), "{blocks:?}");
        // Each block alone is three features for six parameters: underdetermined.
        let alone = Surrogates::build(&library, "radial", &radial, ShepardOptions::default()).unwrap();
        let e = invert(&alone, &measured[..3], &[None; 6], &InversionOptions::default()).unwrap();
        assert!(assess(&alone, &measured[..3], &[None; 6], &e)
            .contains(&EstimationWarning::Underdetermined { features: 3, free: 6 }));
        // A velocity feature of a library without velocity beats: the error says to rebuild.
        let v = [Observable::new("radial", Feature::PeakVelocity)];
        assert_eq!(
            Surrogates::build_observables(&library, &v, ShepardOptions::default()).unwrap_err(),
            EstimationError::NoVelocityBeats { site: "radial".into() }
        );
    }

    #[test]
    fn the_new_features_parse_by_name_and_are_read_from_their_signal() {
        assert_eq!(Feature::parse("harmonic2_re"), Some(Feature::HarmonicRe(2)));
        assert_eq!(Feature::parse("harmonic4_im"), Some(Feature::HarmonicIm(4)));
        assert_eq!(Feature::parse("harmonic3_amplitude"), Some(Feature::HarmonicAmplitude(3)));
        assert_eq!(Feature::parse("peak_velocity"), Some(Feature::PeakVelocity));
        assert_eq!(Feature::parse("mean_velocity_cm_s"), Some(Feature::MeanVelocity));
        assert_eq!(Feature::parse("time_to_peak_velocity"), Some(Feature::TimeToPeakVelocity));
        assert_eq!(Feature::parse("time_to_peak"), Some(Feature::TimeToPeak));
        for f in Feature::ALL {
            assert_eq!(Feature::parse(f.name()), Some(f), "{f}");
        }
        assert_eq!(Feature::PeakVelocity.signal(), SignalKind::Velocity);
        assert_eq!(Feature::HarmonicRe(3).signal(), SignalKind::Pressure);
        let shape = BeatShape { relative_harmonics: [(0.5, -0.25), (0.1, 0.2), (0.0, 0.0)] };
        let o = Observed { shape: Some(shape), ..Observed::default() };
        assert_eq!(Feature::HarmonicRe(2).observed(&o), Some(1.5));
        assert_eq!(Feature::HarmonicIm(2).observed(&o), Some(0.75));
        assert_eq!(Feature::Mean.observed(&o), None);
        // Velocities scale as c0: twice the wave speed, twice the velocity.
        let patient = Scaling::new(2.0 * 462.0, 165.0, 1.05).unwrap();
        assert!((Scaling::model(1.05).feature_to(Feature::PeakVelocity, 50.0, &patient) - 100.0).abs() < 1e-9);
    }
}
