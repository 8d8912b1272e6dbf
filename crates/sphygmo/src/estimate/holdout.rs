//! Hold-out self-tests (issue #16, items 2 and 6): cases the library did not make, estimated the way a measured
//! pulse is.
//!
//! - **Truth.** [`Truth::Reduced`]: the library's own reduced model ([`run_point`]: the ventricle filled to EDV each
//!   beat, the arteries draining to a constant CVP), the optimistic case of Section 4.5.4. [`Truth::Full`]: the
//!   standard closed-loop model (`sphygmo simulate`'s, through [`Simulation::builder`] with the library's physics):
//!   a case draws HR, E_lv,max, Ω, SVR (absolute PRU → `svr_scale`, [`set_estimation_parameter`]) and the loop's
//!   initial venous pressure `pv` (which sets its stressed blood volume, [`FULL_TRUTH_PV_RANGE_MMHG`]); after the
//!   run to its periodic steady state, EDV is read as the LV's end-diastolic (largest) volume and CVP as the mean
//!   venous pressure of the last beat (the run's [`crate::simulation::RunSummary`], what `simulate` prints). SVR's
//!   truth is the drawn value, the library's own definition of the axis (`svr_scale` × the network's peripheral
//!   resistance). A case is kept only if its read truth lies inside the library's space and its MAP (the first
//!   site's, the aortic root in the standard case) and CO pass the library's screening criteria; a draw is first
//!   screened by the closed 0-D loop ([`LumpedModel`], with a margin) so that few distributed runs are wasted.
//! - **The other parameters** ([`perturb_others`]): the protocol of the thesis's Tables 4.15–4.17. Each of Table
//!   4.1's parameters that is not estimated ([`PERTURBED_PARAMETERS`]: all but hr, elv_max, omega, pv, svr_scale;
//!   EDV is not a Table 4.1 parameter) is multiplied by a factor uniform in [1 − F, 1 + F], clamped into its Table
//!   4.1 range. A parameter whose nominal value is 0 (none in the standard case) is moved additively instead, by up
//!   to F of its range, towards the inside of the range. The library's build uses the same function
//!   ([`super::library::LibraryHeader::run`]), seeded by the grid index ([`stream_rng`]).
//! - **The record** ([`noisy_record`]): the case's periodic beat tiled into [`RECORD_BEATS`] beats, plus Gaussian
//!   white noise of standard deviation P % of the beat's pulse pressure per sample and a linear baseline drift from
//!   0 to D mmHg over the record; estimated through [`estimate_from_pulse`], the path of `sphygmo estimate` (beat
//!   detection, features averaged over the beats, warnings, and the posterior where it is sampled).
//! - **Scores** ([`HoldoutResult`], [`summarize`]): |estimated − true| / range per parameter; the same for "guessing
//!   the centre of each range"; the coverage of the 90 % intervals and their median width where a posterior is
//!   present.
//! - **Discrepancy** ([`holdout_discrepancy`]): per feature, the RMS relative residual between a full, perturbed
//!   case's simulated features and the surrogates' prediction at its truth: the model-discrepancy term of the
//!   likelihood.

use super::inversion::{observed_values, EstimationError, Feature, Observed, Surrogates};
use super::library::{run_point, Library, LibraryPhysics, LibraryPoint};
use super::pulse::{estimate_from_pulse, PulseRequest};
use super::selftest::SplitMix64;
use super::space::{
    evaluate, set_estimation_parameter, Axis, EstimationPoint, Outcome, ParameterSpace, ScreeningCriteria,
};
use crate::analysis::features::{periodic_features, FeatureOptions};
use crate::analysis::shape::beat_shape;
use crate::lumped::{LumpedModel, LumpedOptions};
use crate::network::Network;
use crate::simulation::Simulation;
use crate::solver::{parameter_info, Parameters};

/// The Table 4.1 parameters [`perturb_others`] moves: all but the estimated hr, elv_max, omega, pv (CVP in the
/// reduced model, the blood volume in the closed loop) and svr_scale.
pub const PERTURBED_PARAMETERS: [&str; 22] = [
    "elv_min",
    "lv_v0",
    "sigma",
    "rv_emax",
    "rv_emin",
    "rv_v0",
    "pth",
    "c_sinus",
    "creep_amplitude",
    "c_v",
    "r_v",
    "r_ro",
    "c_pa",
    "r_pa",
    "c_pv",
    "r_pv",
    "viscosity",
    "length_scale",
    "stiffness_scale",
    "tau_wk",
    "splanchnic_scale",
    "kc",
];

/// Beats in a hold-out case's record.
pub const RECORD_BEATS: usize = 8;

/// The full-truth cases' initial venous pressure `pv` (mmHg), uniform: it sets the loop's stressed volume and so
/// EDV and the venous pressure (the standard case's 4.5 mmHg gives EDV 131 ml). Chosen so that most draws read an
/// EDV in the thesis's 30–120 ml.
pub const FULL_TRUTH_PV_RANGE_MMHG: (f64, f64) = (0.5, 12.0);

/// Draws tried per kept case before giving up.
pub const MAX_DRAWS_PER_CASE: usize = 40;

/// The 0-D pre-screen's margin: a draw goes to the distributed run if its 0-D truth lies within this fraction of
/// each range outside the space (and of each criterion outside the criteria).
const PRESCREEN_MARGIN: f64 = 0.1;

/// A reproducible stream for (`seed`, `index`, `stream`): a case's draws, its perturbation, its noise; a library
/// point's perturbation. Independent streams for neighbouring indices (SplitMix64's output function mixes them).
pub fn stream_rng(seed: u64, index: u64, stream: u64) -> SplitMix64 {
    let mut mix = SplitMix64::new(seed ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03) ^ stream.wrapping_mul(0x8CB9_2BA7));
    SplitMix64::new((mix.uniform() * (1u64 << 53) as f64) as u64 ^ index.rotate_left(32))
}

/// `base` with every one of [`PERTURBED_PARAMETERS`] multiplied by a factor uniform in [1 − `fraction`,
/// 1 + `fraction`] (`fraction` clamped into [0, 1]), clamped into its Table 4.1 range; a nominal 0 is moved by up to
/// `fraction` of the range, inwards. The estimated parameters are untouched.
pub fn perturb_others(base: &Parameters, fraction: f64, rng: &mut SplitMix64) -> Parameters {
    let fraction = if fraction.is_finite() { fraction.clamp(0.0, 1.0) } else { 0.0 };
    let mut p = base.clone();
    if fraction == 0.0 {
        // Nothing moves (and an unset optional parameter, e.g. creep_amplitude, stays unset).
        return p;
    }
    for name in PERTURBED_PARAMETERS {
        let (Some(info), Some(nominal)) = (parameter_info(name), base.get(name)) else { continue };
        let u = 2.0 * rng.uniform() - 1.0;
        let value = if nominal == 0.0 {
            let delta = u * fraction * (info.max - info.min);
            if info.min == 0.0 {
                delta.abs()
            } else if info.max == 0.0 {
                -delta.abs()
            } else {
                delta
            }
        } else {
            nominal * (1.0 + fraction * u)
        };
        // In range by construction; a value `set` still refuses leaves the base's.
        let _ = p.set(name, value.clamp(info.min, info.max));
    }
    p
}

/// `beat` (mmHg, one period sampled every `dt` s from the beat's start) tiled into `beats` beats, plus Gaussian
/// white noise of standard deviation `noise_percent` % of the beat's pulse pressure per sample and a baseline
/// rising linearly from 0 to `drift_mmhg` over the record.
pub fn noisy_record(beat: &[f64], beats: usize, noise_percent: f64, drift_mmhg: f64, rng: &mut SplitMix64) -> Vec<f64> {
    let (lo, hi) = beat.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let sd = 0.01 * noise_percent * (hi - lo);
    let n = beat.len() * beats;
    (0..n)
        .map(|j| {
            let noise = if sd > 0.0 { sd * rng.gaussian() } else { 0.0 };
            let drift = if n > 1 { drift_mmhg * j as f64 / (n - 1) as f64 } else { 0.0 };
            beat[j % beat.len()] + noise + drift
        })
        .collect()
}

/// Which model makes the truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Truth {
    Reduced,
    Full,
}

/// How the hold-out cases are made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldoutOptions {
    pub truth: Truth,
    /// White noise, % of the pulse pressure (standard deviation per sample).
    pub noise_percent: f64,
    /// Baseline drift over the record (mmHg).
    pub drift_mmhg: f64,
    /// The other parameters' fraction F ([`perturb_others`]); 0: the network's nominal ones.
    pub perturb_others: f64,
    pub seed: u64,
}

/// A simulated hold-out case: its truth and its periodic beat at the site.
#[derive(Debug, Clone, PartialEq)]
pub struct HoldoutCase {
    pub label: String,
    pub truth: EstimationPoint,
    /// The beat at the site (mmHg, every `dt` s) and its period.
    pub beat_mmhg: Vec<f64>,
    pub dt_s: f64,
    pub period_s: f64,
    /// MAP (mmHg) and CO (ml/s) of the run.
    pub map_mmhg: f64,
    pub co_ml_s: f64,
    /// Draws it took (rejected ones included).
    pub draws: usize,
    /// The simulated features at every site the run recorded (for the discrepancy).
    pub site_beats: Vec<(String, Vec<f64>)>,
}

/// A case that could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HoldoutError {
    #[error("no acceptable case in {draws} draws (last: {last})")]
    NoCase { draws: usize, last: String },
    #[error("the library's physics cannot be run by the full model: {0}")]
    Physics(String),
}

/// What the cases are made from.
#[derive(Debug, Clone)]
pub struct CaseMaker<'a> {
    pub network: &'a Network,
    /// The nominal parameters (before [`perturb_others`]).
    pub base: &'a Parameters,
    pub physics: LibraryPhysics,
    pub features: FeatureOptions,
    pub space: ParameterSpace,
    pub criteria: ScreeningCriteria,
    pub site: String,
    pub options: HoldoutOptions,
}

fn outside(space: &ParameterSpace, p: &EstimationPoint, margin: f64) -> Option<Axis> {
    Axis::ALL.into_iter().find(|&a| {
        let (lo, hi) = space.range(a);
        let m = margin * (hi - lo);
        let v = p.get(a);
        !(v >= lo - m && v <= hi + m)
    })
}

fn accepts_with_margin(c: &ScreeningCriteria, map: f64, co: f64, margin: f64) -> bool {
    let widen = |(a, b): (f64, f64)| (a - margin * (b - a), b + margin * (b - a));
    ScreeningCriteria { map_mmhg: widen(c.map_mmhg), co_ml_s: widen(c.co_ml_s) }.accepts(map, co)
}

impl CaseMaker<'_> {
    /// The case numbered `index` (0-based), deterministic from the seed and the index: drawn, simulated and kept
    /// as the module describes, within [`MAX_DRAWS_PER_CASE`] draws.
    pub fn case(&self, index: usize) -> Result<HoldoutCase, HoldoutError> {
        let mut rng = stream_rng(self.options.seed, index as u64, 1);
        let mut last = String::from("none");
        for draw in 1..=MAX_DRAWS_PER_CASE {
            let base = if self.options.perturb_others > 0.0 {
                perturb_others(self.base, self.options.perturb_others, &mut rng)
            } else {
                self.base.clone()
            };
            let x: [f64; 6] = std::array::from_fn(|_| rng.uniform());
            let drawn = EstimationPoint::from_array(std::array::from_fn(|k| {
                let (a, b) = self.space.range(Axis::ALL[k]);
                a + (b - a) * x[k]
            }));
            let pv = FULL_TRUTH_PV_RANGE_MMHG.0 + (FULL_TRUTH_PV_RANGE_MMHG.1 - FULL_TRUTH_PV_RANGE_MMHG.0) * x[4];
            let made = match self.options.truth {
                Truth::Reduced => self.reduced(&base, drawn),
                Truth::Full => self.full(&base, drawn, pv),
            };
            match made {
                Ok(mut c) => {
                    c.label = format!("{}{}", if self.options.truth == Truth::Full { "f" } else { "r" }, index + 1);
                    c.draws = draw;
                    return Ok(c);
                }
                Err(why) => last = why,
            }
        }
        Err(HoldoutError::NoCase { draws: MAX_DRAWS_PER_CASE, last })
    }

    /// A reduced-model case at a given truth (e.g. one of Table 4.7's, used as printed: not screened), the other
    /// parameters perturbed as the options say, seeded by `index`.
    pub fn reduced_case_at(
        &self,
        index: usize,
        label: &str,
        point: EstimationPoint,
    ) -> Result<HoldoutCase, HoldoutError> {
        let mut rng = stream_rng(self.options.seed, index as u64, 1);
        let base = if self.options.perturb_others > 0.0 {
            perturb_others(self.base, self.options.perturb_others, &mut rng)
        } else {
            self.base.clone()
        };
        let mut c = self.run_reduced(&base, point).map_err(|last| HoldoutError::NoCase { draws: 1, last })?;
        c.label = label.to_string();
        c.draws = 1;
        Ok(c)
    }

    fn reduced(&self, base: &Parameters, point: EstimationPoint) -> Result<HoldoutCase, String> {
        match evaluate(self.network, base, &point, &LumpedOptions::default()) {
            Outcome::Ran { map_mmhg, co_ml_s, converged: true, .. } if self.criteria.accepts(map_mmhg, co_ml_s) => {}
            Outcome::Failed { reason } => return Err(format!("the 0-D screening failed: {reason}")),
            _ => return Err("outside the screening criteria (0-D)".into()),
        }
        self.run_reduced(base, point)
    }

    fn run_reduced(&self, base: &Parameters, point: EstimationPoint) -> Result<HoldoutCase, String> {
        let run = run_point(self.network, base, &self.physics, &self.features, LibraryPoint { index: 0, point });
        if let Some(reason) = run.failed() {
            return Err(format!("the run failed: {reason}"));
        }
        if !run.converged() {
            return Err("the run did not reach a steady state".into());
        }
        let super::library::RunOutcome::Ran { period_s, sample_interval_s, sites, .. } = run.outcome else {
            return Err("no run".into());
        };
        let beat = sites.iter().find(|s| s.site == self.site).ok_or_else(|| format!("no site `{}`", self.site))?;
        let map = sites.first().and_then(|s| s.features.as_ref().ok()).map_or(f64::NAN, |f| f.mean);
        Ok(HoldoutCase {
            label: String::new(),
            truth: point,
            beat_mmhg: beat.pressure_mmhg.clone(),
            dt_s: sample_interval_s,
            period_s,
            map_mmhg: map,
            co_ml_s: f64::NAN,
            draws: 0,
            site_beats: sites.iter().map(|s| (s.site.clone(), s.pressure_mmhg.clone())).collect(),
        })
    }

    fn full(&self, base: &Parameters, drawn: EstimationPoint, pv_mmhg: f64) -> Result<HoldoutCase, String> {
        let mut params = base.clone();
        let mut unused_edv = f64::NAN;
        for axis in [Axis::HeartRate, Axis::ElvMax, Axis::Omega, Axis::Svr] {
            set_estimation_parameter(self.network, &mut params, &mut unused_edv, axis, drawn.get(axis))
                .map_err(|e| e.to_string())?;
        }
        params.set("pv", pv_mmhg).map_err(|e| e.to_string())?;
        let truth_of = |edv_ml: f64, cvp_mmhg: f64| EstimationPoint { edv_ml, cvp_mmhg, ..drawn };
        // The 0-D closed loop first: cheap, and close enough to reject most bad draws.
        let lumped = LumpedModel::new(self.network, &params)
            .and_then(|mut m| m.run_to_steady_state(&LumpedOptions::default()))
            .map_err(|e| format!("the 0-D loop failed: {e}"))?;
        let s = &lumped.summary;
        if let Some(a) = outside(&self.space, &truth_of(s.edv_ml, s.mean_venous_pressure_mmhg), PRESCREEN_MARGIN) {
            return Err(format!("{} outside the space (0-D)", a.short_name()));
        }
        if !accepts_with_margin(&self.criteria, s.map_mmhg, s.cardiac_output_ml_s, PRESCREEN_MARGIN) {
            return Err("outside the screening criteria (0-D)".into());
        }
        let physics = &self.physics;
        let options = physics.solver_options(0.0);
        let r = Simulation::builder(self.network)
            .parameters(params)
            .friction(options.friction)
            .wall(options.wall)
            .memory(options.memory)
            .cfl(physics.cfl)
            .tolerance(physics.steady_tolerance)
            .beats(physics.max_beats)
            .sample_interval_s(physics.sample_interval_s)
            .build()
            .map_err(|e| e.to_string())?
            .run()
            .map_err(|e| format!("the run failed: {e}"))?;
        if !r.summary.converged {
            return Err("the run did not reach a steady state".into());
        }
        let (Some(edv), Some(cvp)) = (r.summary.lv_edv_ml, r.summary.mean_venous_pressure_mmhg) else {
            return Err("the network has no ventricle".into());
        };
        let truth = truth_of(edv, cvp);
        if let Some(a) = outside(&self.space, &truth, 0.0) {
            return Err(format!("{} = {:.3} outside the space", a.short_name(), a.to_clinical(truth.get(a))));
        }
        let map = r.summary.sites.first().map_or(f64::NAN, |(_, s)| s.mean_mmhg);
        let co = r.summary.cardiac_output_l_min * 1000.0 / 60.0;
        if !self.criteria.accepts(map, co) {
            return Err(format!("MAP {map:.1} mmHg, CO {co:.1} ml/s outside the screening criteria"));
        }
        let beat = r.recording.trace(&self.site).ok_or_else(|| format!("no site `{}`", self.site))?;
        Ok(HoldoutCase {
            label: String::new(),
            truth,
            beat_mmhg: beat.pressure_mmhg.clone(),
            dt_s: physics.sample_interval_s,
            period_s: r.recording.period_s,
            map_mmhg: map,
            co_ml_s: co,
            draws: 0,
            site_beats: r.recording.traces.iter().map(|t| (t.name.clone(), t.pressure_mmhg.clone())).collect(),
        })
    }
}

/// What one hold-out case gave.
#[derive(Debug, Clone)]
pub struct HoldoutResult {
    pub case: HoldoutCase,
    /// The estimate (point) at the model's scale, the posterior's median and 90 % interval per parameter where
    /// present (None where fixed or not sampled).
    pub estimate: Option<EstimationPoint>,
    pub misfit: Option<f64>,
    pub posterior: [Option<(f64, f64, f64)>; 6],
    /// |estimated − true| / range; None where fixed or failed.
    pub errors: [Option<f64>; 6],
    /// |posterior median − true| / range; None where fixed, failed or not sampled.
    pub median_errors: [Option<f64>; 6],
    /// |centre − true| / range, for every free parameter.
    pub centre_errors: [Option<f64>; 6],
    /// Whether the 90 % interval covers the truth, and its width / range.
    pub covered: [Option<bool>; 6],
    pub width_fraction: [Option<f64>; 6],
    pub warnings: Vec<String>,
    pub failure: Option<String>,
    pub wall_s: f64,
}

/// Estimate a case through [`estimate_from_pulse`]: its beat tiled into [`RECORD_BEATS`] beats with the options'
/// noise and drift (seeded by the case), the `fixed` parameters given their true values.
pub fn estimate_case(
    library: &Library,
    request: &PulseRequest,
    fixed: &[bool; 6],
    options: &HoldoutOptions,
    index: usize,
    case: HoldoutCase,
) -> HoldoutResult {
    let started = std::time::Instant::now();
    let space = library.header.space();
    let truth = case.truth.to_array();
    let mut rng = stream_rng(options.seed, index as u64, 2);
    let record = noisy_record(&case.beat_mmhg, RECORD_BEATS, options.noise_percent, options.drift_mmhg, &mut rng);
    let mut request = request.clone();
    request.fixed = std::array::from_fn(|k| fixed[k].then_some(truth[k]));
    let mut r = HoldoutResult {
        case,
        estimate: None,
        misfit: None,
        posterior: [None; 6],
        errors: [None; 6],
        median_errors: [None; 6],
        centre_errors: [None; 6],
        covered: [None; 6],
        width_fraction: [None; 6],
        warnings: Vec::new(),
        failure: None,
        wall_s: 0.0,
    };
    for a in Axis::ALL {
        let (lo, hi) = space.range(a);
        if !fixed[a.index()] {
            r.centre_errors[a.index()] = Some((0.5 * (lo + hi) - truth[a.index()]).abs() / (hi - lo));
        }
    }
    match estimate_from_pulse(library, &record, r.case.dt_s, &request) {
        Ok(e) => {
            let g = e.point.to_array();
            for a in Axis::ALL {
                let k = a.index();
                if fixed[k] {
                    continue;
                }
                let (lo, hi) = space.range(a);
                r.errors[k] = Some((g[k] - truth[k]).abs() / (hi - lo));
                if let Some(p) = e.posterior.as_ref().and_then(|p| p.parameter(a)) {
                    r.posterior[k] = Some((p.median, p.lo90, p.hi90));
                    r.median_errors[k] = Some((p.median - truth[k]).abs() / (hi - lo));
                    r.covered[k] = Some(p.covers(truth[k]));
                    r.width_fraction[k] = Some(p.width_fraction);
                }
            }
            r.misfit = Some(e.estimate.misfit);
            r.estimate = Some(e.point);
            r.warnings = e.warnings.iter().map(|w| w.kind.to_string()).collect();
        }
        Err(e) => r.failure = Some(e.to_string()),
    }
    r.wall_s = started.elapsed().as_secs_f64();
    r
}

/// Per parameter over the cases: mean |error|/range, mean |centre − true|/range, the 90 % intervals' coverage
/// (fraction of the cases with an interval) and their median width / range.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HoldoutSummary {
    pub mean_errors: [Option<f64>; 6],
    /// The mean |posterior median − true| / range, where posteriors were sampled.
    pub mean_median_errors: [Option<f64>; 6],
    pub centre_errors: [Option<f64>; 6],
    pub coverage90: [Option<f64>; 6],
    pub median_width90: [Option<f64>; 6],
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) })
}

/// The summary of the estimated cases (the centre row over the same cases).
pub fn summarize(results: &[HoldoutResult]) -> HoldoutSummary {
    let ok: Vec<&HoldoutResult> = results.iter().filter(|r| r.estimate.is_some()).collect();
    let over = |f: &dyn Fn(&HoldoutResult) -> Option<f64>| -> Vec<f64> { ok.iter().filter_map(|r| f(r)).collect() };
    HoldoutSummary {
        mean_errors: std::array::from_fn(|k| mean(&over(&|r| r.errors[k]))),
        mean_median_errors: std::array::from_fn(|k| mean(&over(&|r| r.median_errors[k]))),
        centre_errors: std::array::from_fn(|k| mean(&over(&|r| r.centre_errors[k]))),
        coverage90: std::array::from_fn(|k| mean(&over(&|r| r.covered[k].map(|c| if c { 1.0 } else { 0.0 })))),
        median_width90: std::array::from_fn(|k| median(over(&|r| r.width_fraction[k]))),
    }
}

/// Per feature of `surrogates`, the RMS relative residual (simulated − predicted at the truth) / simulated over
/// the cases whose truth lies in the surrogates' support, and how many cases that was.
pub fn discrepancy(
    surrogates: &Surrogates,
    features: &FeatureOptions,
    site: &str,
    cases: &[HoldoutCase],
) -> Result<(Vec<f64>, usize), EstimationError> {
    let n = surrogates.features().len();
    let mut sum = vec![0.0; n];
    let mut used = 0;
    for c in cases {
        let Some((_, beat)) = c.site_beats.iter().find(|(s, _)| s == site) else { continue };
        let Ok(f) = periodic_features(beat, c.dt_s, features) else { continue };
        // The shape's features from the same periodic beat; a feature the case cannot give (a velocity: the cases
        // keep pressure only, or no notch) leaves the case out of the calibration rather than stopping it.
        let observed = Observed { pressure: Some(f), shape: beat_shape(beat).ok(), velocity: None };
        let Ok(simulated) = observed_values(surrogates.features(), &observed) else { continue };
        let Ok(predicted) = surrogates.predict(&c.truth) else { continue };
        for i in 0..n {
            let rel = (simulated[i] - predicted[i]) / simulated[i];
            sum[i] += rel * rel;
        }
        used += 1;
    }
    Ok((sum.iter().map(|s| if used > 0 { (s / used as f64).sqrt() } else { f64::NAN }).collect(), used))
}

/// `discrepancy.json`'s format name and version.
pub const DISCREPANCY_FORMAT: &str = "sphygmo-discrepancy";
pub const DISCREPANCY_VERSION: u32 = 1;

/// One site's hold-out discrepancy: per feature (by [`Feature::name`]), the RMS relative residual.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SiteDiscrepancy {
    pub site: String,
    /// Cases whose truth lay in the surrogates' support.
    pub cases_used: usize,
    /// The features, in the surrogates' order, and their RMS relative residuals (NaN: no case used).
    pub features: Vec<String>,
    pub relative_rms: Vec<f64>,
}

/// The model-discrepancy term of the likelihood (`DIR/discrepancy.json`), with the library it was measured on.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Discrepancy {
    pub format: String,
    pub format_version: u32,
    /// [`super::library::LibraryHeader::identity`] and the FNV-1a 64 of the whole header as JSON, and the
    /// library's usable runs: a calibration of another library, or of this one before it grew, is stale.
    pub library_identity: String,
    pub library_header_hash: String,
    pub library_runs: usize,
    /// Cases asked for, and made (a case that could not be made in [`MAX_DRAWS_PER_CASE`] draws is skipped).
    pub cases: usize,
    pub cases_made: usize,
    pub perturb_others: f64,
    pub seed: u64,
    pub sites: Vec<SiteDiscrepancy>,
}

/// The hash [`Discrepancy::library_header_hash`] records.
pub fn header_hash(library: &Library) -> String {
    let json = serde_json::to_vec(&library.header).unwrap_or_default();
    format!("fnv1a64:{:016x}", super::library::fnv1a64(&json))
}

impl Discrepancy {
    /// A calibration of `library` (its identity, header hash and usable runs recorded).
    pub fn new(
        library: &Library,
        cases: usize,
        cases_made: usize,
        perturb_others: f64,
        seed: u64,
        sites: Vec<SiteDiscrepancy>,
    ) -> Discrepancy {
        Discrepancy {
            format: DISCREPANCY_FORMAT.into(),
            format_version: DISCREPANCY_VERSION,
            library_identity: library.header.identity(),
            library_header_hash: header_hash(library),
            library_runs: library.completeness().usable,
            cases,
            cases_made,
            perturb_others,
            seed,
            sites,
        }
    }

    /// Why this calibration is not `library`'s (None: it is).
    pub fn stale_for(&self, library: &Library) -> Option<String> {
        if self.format != DISCREPANCY_FORMAT || self.format_version != DISCREPANCY_VERSION {
            return Some(format!("format {} version {}", self.format, self.format_version));
        }
        if self.library_identity != library.header.identity() || self.library_header_hash != header_hash(library) {
            return Some("it was measured on another library (or before the library's header changed)".into());
        }
        let runs = library.completeness().usable;
        (self.library_runs != runs)
            .then(|| format!("it was measured with {} usable runs, the library now has {runs}", self.library_runs))
    }

    /// The relative discrepancy σ of each of `features` at `site`, in their order: None if the site, or any of
    /// the features, was not calibrated (or had no case in the surrogates' support).
    pub fn relative_sigma(&self, site: &str, features: &[Feature]) -> Option<Vec<f64>> {
        let s = self.sites.iter().find(|s| s.site == site)?;
        features
            .iter()
            .map(|f| {
                let k = s.features.iter().position(|n| n == f.name())?;
                s.relative_rms.get(k).copied().filter(|r| r.is_finite())
            })
            .collect()
    }
}

/// The hold-out discrepancy of each site's surrogates (built from `library`): `cases` full-truth cases with the
/// other parameters perturbed by `fraction`, no noise, seeded by `seed` (at most [`MAX_DRAWS_PER_CASE`] draws each;
/// a case that cannot be made is skipped), the same cases for every site, and their [`discrepancy`]. The cases
/// are made in parallel (on the caller's rayon pool).
pub fn holdout_discrepancy(
    network: &Network,
    library: &Library,
    surrogates: &[(String, &Surrogates)],
    cases: usize,
    fraction: f64,
    seed: u64,
) -> Result<Discrepancy, EstimationError> {
    use rayon::prelude::*;
    let base = Parameters::nominal(network);
    let criteria = ScreeningCriteria { map_mmhg: library.header.map_range_mmhg, co_ml_s: library.header.co_range_ml_s };
    let maker = CaseMaker {
        network,
        base: &base,
        physics: library.header.physics,
        features: library.header.features.options(),
        space: library.header.space(),
        criteria,
        site: surrogates.first().map_or_else(|| "radial".to_string(), |(s, _)| s.clone()),
        options: HoldoutOptions {
            truth: Truth::Full,
            noise_percent: 0.0,
            drift_mmhg: 0.0,
            perturb_others: fraction,
            seed,
        },
    };
    let made: Vec<HoldoutCase> = (0..cases).into_par_iter().filter_map(|i| maker.case(i).ok()).collect();
    let mut sites = Vec::new();
    for (site, s) in surrogates {
        let (relative_rms, cases_used) = discrepancy(s, &maker.features, site, &made)?;
        sites.push(SiteDiscrepancy {
            site: site.clone(),
            cases_used,
            features: s.features().iter().map(|f| f.name().to_string()).collect(),
            relative_rms,
        });
    }
    Ok(Discrepancy::new(library, cases, made.len(), fraction, seed, sites))
}

#[cfg(test)]
mod tests {
    use super::*;

    const ESTIMATED: [&str; 5] = ["hr", "elv_max", "omega", "pv", "svr_scale"];

    #[test]
    fn perturb_others_moves_every_other_parameter_within_range_and_only_those() {
        let net = crate::network::standard_case();
        let base = Parameters::nominal(&net);
        // The list is Table 4.1 without the estimated five.
        let listed: Vec<&str> = crate::solver::PARAMETERS.iter().map(|p| p.name).collect();
        let mut expected: Vec<&str> = listed.iter().copied().filter(|n| !ESTIMATED.contains(n)).collect();
        let mut ours = PERTURBED_PARAMETERS.to_vec();
        expected.sort();
        ours.sort();
        assert_eq!(ours, expected);
        let p = perturb_others(&base, 0.15, &mut SplitMix64::new(4));
        for name in PERTURBED_PARAMETERS {
            let (a, b) = (base.get(name).unwrap(), p.get(name).unwrap());
            let info = parameter_info(name).unwrap();
            assert!(a != b, "{name} not moved: {a}");
            assert!((info.min..=info.max).contains(&b), "{name} = {b}");
            if a != 0.0 {
                let f = b / a;
                assert!((0.85 - 1e-12..=1.15 + 1e-12).contains(&f) || b == info.min || b == info.max, "{name}: ×{f}");
            }
        }
        for name in ESTIMATED {
            assert_eq!(base.get(name), p.get(name), "{name}");
        }
        // Seeded: the same seed the same parameters, another seed others.
        assert_eq!(p, perturb_others(&base, 0.15, &mut SplitMix64::new(4)));
        assert_ne!(p, perturb_others(&base, 0.15, &mut SplitMix64::new(5)));
        // Fraction 0: the base; a huge fraction stays in range.
        assert_eq!(perturb_others(&base, 0.0, &mut SplitMix64::new(4)), base);
        let wild = perturb_others(&base, 5.0, &mut SplitMix64::new(4));
        for name in PERTURBED_PARAMETERS {
            let info = parameter_info(name).unwrap();
            assert!((info.min..=info.max).contains(&wild.get(name).unwrap()));
        }
    }

    #[test]
    fn streams_differ_by_index_and_are_reproducible() {
        let a: Vec<f64> = (0..3).map(|i| stream_rng(1, i, 1).uniform()).collect();
        assert!(a[0] != a[1] && a[1] != a[2]);
        assert_eq!(stream_rng(1, 7, 2).uniform(), stream_rng(1, 7, 2).uniform());
        assert_ne!(stream_rng(1, 7, 2).uniform(), stream_rng(1, 7, 1).uniform());
    }

    #[test]
    fn the_noisy_record_has_the_asked_noise_and_drift() {
        // A beat of 500 samples, pulse pressure 40 mmHg.
        let beat: Vec<f64> = (0..500).map(|i| 80.0 + 20.0 * (std::f64::consts::TAU * i as f64 / 500.0).sin()).collect();
        let pp = 40.0;
        let clean = noisy_record(&beat, 8, 0.0, 0.0, &mut SplitMix64::new(1));
        assert_eq!(clean.len(), 4000);
        assert_eq!(&clean[1500..2000], &beat[..]);
        let drift = noisy_record(&beat, 8, 0.0, 3.0, &mut SplitMix64::new(1));
        assert!((drift[0] - beat[0]).abs() < 1e-12 && (drift[3999] - beat[499] - 3.0).abs() < 1e-12);
        let noisy = noisy_record(&beat, 8, 2.0, 0.0, &mut SplitMix64::new(1));
        let residual: Vec<f64> = noisy.iter().zip(&clean).map(|(a, b)| a - b).collect();
        let m = residual.iter().sum::<f64>() / residual.len() as f64;
        let sd = (residual.iter().map(|r| (r - m) * (r - m)).sum::<f64>() / (residual.len() - 1) as f64).sqrt();
        // 4000 samples: the mean within 4 standard errors of 0, the sd within 5 % of 2 % of the pulse pressure.
        assert!(m.abs() < 4.0 * 0.8 / (4000f64).sqrt(), "mean {m}");
        assert!((sd / (0.02 * pp) - 1.0).abs() < 0.05, "sd {sd}");
        // Seeded.
        assert_eq!(noisy, noisy_record(&beat, 8, 2.0, 0.0, &mut SplitMix64::new(1)));
    }

    #[test]
    fn summaries_average_what_is_there() {
        let case = HoldoutCase {
            label: "x".into(),
            truth: EstimationPoint::from_array([70.0, 6000.0, 80.0, 0.4, 5.0, 1.0]),
            beat_mmhg: vec![],
            dt_s: 1e-3,
            period_s: 1.0,
            map_mmhg: 80.0,
            co_ml_s: 80.0,
            draws: 1,
            site_beats: vec![],
        };
        let result = |e: f64, covered: Option<bool>| HoldoutResult {
            case: case.clone(),
            estimate: Some(case.truth),
            misfit: Some(0.0),
            posterior: [None; 6],
            errors: [Some(e), None, None, None, None, None],
            median_errors: [Some(2.0 * e), None, None, None, None, None],
            centre_errors: [Some(0.5), None, None, None, None, None],
            covered: [covered, None, None, None, None, None],
            width_fraction: [covered.map(|_| e), None, None, None, None, None],
            warnings: vec![],
            failure: None,
            wall_s: 0.0,
        };
        let s = summarize(&[result(0.1, Some(true)), result(0.3, Some(false)), result(0.2, Some(true))]);
        assert!((s.mean_errors[0].unwrap() - 0.2).abs() < 1e-12);
        assert!((s.mean_median_errors[0].unwrap() - 0.4).abs() < 1e-12);
        assert_eq!(s.centre_errors[0], Some(0.5));
        assert!((s.coverage90[0].unwrap() - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(s.median_width90[0], Some(0.2));
        assert_eq!((s.mean_errors[1], s.coverage90[1]), (None, None));
    }

    #[test]
    fn the_discrepancy_is_looked_up_by_site_and_feature_and_knows_its_library() {
        let lib = crate::estimate::test_model::quadratic_library(20, 1);
        let site = SiteDiscrepancy {
            site: "radial".into(),
            cases_used: 5,
            features: vec!["mean_mmhg".into(), "pulse_pressure_mmhg".into(), "period_s".into()],
            relative_rms: vec![0.02, 0.05, f64::NAN],
        };
        let d = Discrepancy::new(&lib, 6, 5, 0.15, 1, vec![site]);
        assert_eq!(d.stale_for(&lib), None);
        // In the asked order, whatever the stored one.
        assert_eq!(d.relative_sigma("radial", &[Feature::PulsePressure, Feature::Mean]), Some(vec![0.05, 0.02]));
        assert_eq!(d.relative_sigma("radial", &[Feature::Mean, Feature::MaxDpdt]), None);
        assert_eq!(d.relative_sigma("radial", &[Feature::Period]), None, "no case used: no σ");
        assert_eq!(d.relative_sigma("carotid", &[Feature::Mean]), None);
        // Another library (other points), or the file's format changed: stale, saying why.
        let other = crate::estimate::test_model::quadratic_library(21, 1);
        assert!(d.stale_for(&other).unwrap().contains("another library"));
        let old = Discrepancy { format_version: DISCREPANCY_VERSION + 1, ..d.clone() };
        assert!(old.stale_for(&lib).unwrap().contains("version"));
        let fewer = Discrepancy { library_runs: d.library_runs - 1, ..d.clone() };
        assert!(fewer.stale_for(&lib).unwrap().contains("usable runs"));
        // Round trip through its JSON (NaN written as null and read back as missing).
        let text = serde_json::to_string(&Discrepancy { sites: vec![], ..d.clone() }).unwrap();
        assert_eq!(serde_json::from_str::<Discrepancy>(&text).unwrap().stale_for(&lib), None);
    }

    #[test]
    fn gaussian_deviates_have_unit_variance() {
        let mut rng = SplitMix64::new(9);
        let x: Vec<f64> = (0..20_000).map(|_| rng.gaussian()).collect();
        let m = x.iter().sum::<f64>() / x.len() as f64;
        let v = x.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (x.len() - 1) as f64;
        assert!(m.abs() < 4.0 / (x.len() as f64).sqrt(), "mean {m}");
        assert!((v - 1.0).abs() < 0.04, "variance {v}");
    }

    /// The full model's truth: EDV and CVP read from the run (the LV's largest volume, the last beat's mean venous
    /// pressure) and the drawn parameters kept. Slow in debug (several distributed closed-loop runs): the slow tier.
    #[test]
    #[ignore]
    fn full_truth_reads_edv_and_cvp_from_the_run() {
        let net = crate::network::standard_case();
        let base = Parameters::nominal(&net);
        let physics = LibraryPhysics {
            friction: super::super::library::LibraryFriction::Poiseuille,
            wall: super::super::library::LibraryWall::Elastic,
            memory: super::super::library::LibraryMemory::Recursive,
            cfl: 0.9,
            steady_tolerance: 1e-2,
            max_beats: 30,
            sample_interval_s: 2e-3,
        };
        let maker = CaseMaker {
            network: &net,
            base: &base,
            physics,
            features: FeatureOptions::default(),
            space: ParameterSpace::thesis(),
            criteria: ScreeningCriteria::default(),
            site: "radial".into(),
            options: HoldoutOptions {
                truth: Truth::Full,
                noise_percent: 0.0,
                drift_mmhg: 0.0,
                perturb_others: 0.0,
                seed: 3,
            },
        };
        let started = std::time::Instant::now();
        let c = maker.case(0).expect("a case");
        eprintln!("full-truth case: {} draw(s), {:.1} s", c.draws, started.elapsed().as_secs_f64());
        let space = ParameterSpace::thesis();
        assert!(space.dimensionless(&c.truth).iter().all(|x| (0.0..=1.0).contains(x)), "{:?}", c.truth);
        assert!(ScreeningCriteria::default().accepts(c.map_mmhg, c.co_ml_s));
        assert!((c.period_s - 60.0 / c.truth.hr_bpm).abs() < 1e-6);
        assert!(!c.beat_mmhg.is_empty());
    }
}
