//! One-at-a-time parameter screening (Section 4.2.2): each of Table 4.1's 27 parameters moved by ±0.1 of its range
//! around the standard case, alone, and the change of the pressure and velocity waveforms at the thesis's eight
//! measurement sites measured by the error of (4.2.2), then ranked (Table 4.2).
//!
//! The error of one site's waveform, as (4.2.2)–(4.2.6) say:
//! - both beats on a dimensionless time axis of `n` = 100 points over their own period (a change of heart rate is
//!   compared shape for shape, as the thesis's dimensionless time does); the thesis splines its variable-step
//!   output, here the beats are uniformly sampled and interpolated linearly (periodically);
//! - both normalized by the *standard* beat's minimum and maximum (4.2.5)–(4.2.6);
//! - ε = (1/(n·P̄m)) Σ (Pc − Pm)² (4.2.2), P̄m the mean of the normalized standard beat, reported in percent
//!   (× 100). (4.2.2) is called a root-mean-square error but prints no root; as printed, in percent, it puts a
//!   shift of 8 % of the pulse range at about 1.7, Table 4.2's largest value, so this is taken as the table's scale.
//!   The root-mean-square difference of the normalized beats (in % of the standard range) is reported beside it.
//!
//! A parameter's score is the mean of ε over the eight site quantities and the two directions (58 runs in the
//! thesis, 54 + 1 here). A step that would leave the parameter's range stops at the bound (the step actually taken
//! is reported). The runs are independent: the model is a closure (the problem), so that this module runs whatever
//! circulation the caller builds, in parallel, and tests can hand it an analytic model.

use super::sensitivity::{scale, sobol_indices_multi, SaltelliDesign, SobolIndices, SobolOptions};
use crate::solver::{ParameterInfo, Parameters, PeriodicWaveform, Recording, PARAMETERS};
use rayon::prelude::*;
use serde::Serialize;

/// What a screened waveform is: a site's pressure or velocity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ScreenedQuantity {
    Pressure,
    Velocity,
}

/// One of the measurement site quantities the screening compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ScreenedSite {
    pub site: &'static str,
    pub quantity: ScreenedQuantity,
}

/// The thesis's eight: aortic root pressure and velocity, carotid pressure and velocity, brachial velocity, radial
/// pressure, femoral velocity, tibial velocity (Section 4.2.2), by the standard case's site names.
pub const THESIS_SCREENING_SITES: [ScreenedSite; 8] = {
    use ScreenedQuantity::{Pressure as P, Velocity as V};
    [
        ScreenedSite { site: "aortic root", quantity: P },
        ScreenedSite { site: "aortic root", quantity: V },
        ScreenedSite { site: "carotid", quantity: P },
        ScreenedSite { site: "carotid", quantity: V },
        ScreenedSite { site: "brachial", quantity: V },
        ScreenedSite { site: "radial", quantity: P },
        ScreenedSite { site: "femoral", quantity: V },
        ScreenedSite { site: "tibial", quantity: V },
    ]
};

/// Table 4.2 as printed: (Table 4.1's number, mean RMS error), largest first (the thesis's order breaks its ties).
pub const THESIS_TABLE_4_2: [(u8, f64); 27] = [
    (13, 1.70),
    (22, 1.19),
    (1, 1.10),
    (24, 1.05),
    (3, 0.91),
    (7, 0.84),
    (5, 0.55),
    (23, 0.40),
    (2, 0.36),
    (26, 0.33),
    (9, 0.25),
    (6, 0.21),
    (27, 0.20),
    (15, 0.20),
    (25, 0.18),
    (18, 0.18),
    (11, 0.18),
    (20, 0.18),
    (17, 0.17),
    (19, 0.17),
    (12, 0.17),
    (10, 0.17),
    (4, 0.17),
    (16, 0.17),
    (8, 0.17),
    (14, 0.17),
    (21, 0.15),
];

/// A parameter's place in Table 4.2 (1-based, the printed order) and its printed error.
pub fn thesis_screening(number: u8) -> Option<(usize, f64)> {
    THESIS_TABLE_4_2.iter().position(|(n, _)| *n == number).map(|k| (k + 1, THESIS_TABLE_4_2[k].1))
}

/// Points of the dimensionless time axis (Section 4.2.2: 100).
pub const SCREENING_SAMPLES: usize = 100;

/// The screening's settings.
#[derive(Debug, Clone)]
pub struct ScreeningOptions {
    /// The step, as a fraction of each parameter's range (the thesis: 0.1).
    pub fraction_of_range: f64,
    /// The parameters screened (default: all 27 of Table 4.1).
    pub parameters: Vec<&'static ParameterInfo>,
    /// Worker threads for the runs.
    pub threads: usize,
}

impl Default for ScreeningOptions {
    fn default() -> Self {
        ScreeningOptions { fraction_of_range: 0.1, parameters: PARAMETERS.iter().collect(), threads: 1 }
    }
}

/// Why a screening could not be done.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScreeningError {
    #[error("the standard (nominal) run failed: {0}")]
    Standard(String),
    #[error("the standard run's {site} {quantity:?} is flat (min = max = {value}): (4.2.5) cannot normalize it")]
    Flat { site: &'static str, quantity: ScreenedQuantity, value: f64 },
    #[error("the step (or span) must be a fraction of the range in (0, 1], got {0}")]
    Step(f64),
    #[error("threads must be 1 or more, got {0}")]
    Threads(usize),
    #[error("could not start the worker threads: {0}")]
    Pool(String),
    #[error("the sensitivity design or estimate cannot be made: {0}")]
    Design(String),
}

/// The waveforms of one run: one periodic beat per site quantity (in the order of the sites), sampled every
/// `sample_interval_s` from the beat's start over its `period_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScreenedWaveforms {
    pub period_s: f64,
    pub sample_interval_s: f64,
    pub beats: Vec<Vec<f64>>,
}

impl ScreenedWaveforms {
    /// Each beat on the dimensionless time axis of [`SCREENING_SAMPLES`] points.
    fn dimensionless(&self) -> Vec<Vec<f64>> {
        self.beats
            .iter()
            .map(|b| dimensionless_beat(b, self.sample_interval_s, self.period_s, SCREENING_SAMPLES))
            .collect()
    }
}

/// The waveforms the screening compares, from a run's recorded beat; an error names a missing site.
pub fn screened_waveforms(
    recording: &Recording,
    sample_interval_s: f64,
    sites: &[ScreenedSite],
) -> Result<ScreenedWaveforms, String> {
    let beats = sites
        .iter()
        .map(|s| {
            let t = recording.trace(s.site).ok_or_else(|| format!("the run records no site `{}`", s.site))?;
            Ok(match s.quantity {
                ScreenedQuantity::Pressure => t.pressure_mmhg.clone(),
                ScreenedQuantity::Velocity => t.velocity_cm_s.clone(),
            })
        })
        .collect::<Result<_, String>>()?;
    Ok(ScreenedWaveforms { period_s: recording.period_s, sample_interval_s, beats })
}

/// One periodic beat (samples at t = k·dt from the beat's start) at `n` points of dimensionless time t/T = j/n,
/// read by [`PeriodicWaveform`]'s linear interpolation (past the last sample towards the next beat's first).
/// Samples at or past the period are left out; a beat that cannot be read (empty, not finite, a period or
/// interval that is not positive) gives an empty output.
pub fn dimensionless_beat(beat: &[f64], sample_interval_s: f64, period_s: f64, n: usize) -> Vec<f64> {
    if !(sample_interval_s > 0.0 && period_s > 0.0) {
        return Vec::new();
    }
    let (times, values): (Vec<f64>, Vec<f64>) = beat
        .iter()
        .enumerate()
        .map(|(k, &v)| (k as f64 * sample_interval_s, v))
        .take_while(|&(t, _)| t < period_s)
        .unzip();
    match PeriodicWaveform::new(period_s, times, values) {
        Ok(w) => (0..n).map(|j| w.at(j as f64 * period_s / n as f64)).collect(),
        Err(_) => Vec::new(),
    }
}

/// The two errors of one waveform against the standard's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WaveformError {
    /// ε of (4.2.2), in percent.
    pub eq_4_2_2_percent: f64,
    /// The root-mean-square difference of the normalized beats, in percent of the standard's range.
    pub rms_percent: f64,
}

/// (4.2.2)–(4.2.6) between a standard beat and a test beat, both on the same dimensionless time axis; `None` if
/// the standard is flat, the lengths differ, or either is empty or not finite.
pub fn waveform_error(pm: &[f64], pc: &[f64]) -> Option<WaveformError> {
    if pm.is_empty() || pm.len() != pc.len() || pm.iter().chain(pc).any(|x| !x.is_finite()) {
        return None;
    }
    let (lo, hi) = pm.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    if hi <= lo {
        return None;
    }
    let norm = |x: f64| (x - lo) / (hi - lo);
    let n = pm.len() as f64;
    let mean_m = pm.iter().map(|&x| norm(x)).sum::<f64>() / n;
    let sq: f64 = pm.iter().zip(pc).map(|(&m, &c)| (norm(c) - norm(m)).powi(2)).sum();
    Some(WaveformError { eq_4_2_2_percent: 100.0 * sq / (n * mean_m), rms_percent: 100.0 * (sq / n).sqrt() })
}

/// One direction of one parameter's step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScreenedRun {
    /// The parameter's value in the run (its unit).
    pub value: f64,
    /// Per site quantity (in the order of the sites), or why the run gave none.
    pub errors: Result<Vec<WaveformError>, String>,
}

/// One parameter's screening.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterScreen {
    /// Table 4.1's number.
    pub number: u8,
    pub name: &'static str,
    pub unit: &'static str,
    pub nominal: f64,
    pub low: ScreenedRun,
    pub high: ScreenedRun,
    /// The mean of ε (4.2.2, %) over the site quantities and both directions that ran; NaN if none did.
    pub mean_rms_error: f64,
    /// The same mean of the RMS differences (% of the standard range).
    pub mean_rms_percent: f64,
    /// Per site quantity, the mean of ε over both directions.
    pub site_errors: Vec<f64>,
    /// 1 = the largest effect; parameters whose runs all failed rank last.
    pub rank: usize,
}

/// The screening of every parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterScreening {
    pub sites: Vec<ScreenedSite>,
    pub fraction_of_range: f64,
    /// In Table 4.1's order.
    pub parameters: Vec<ParameterScreen>,
    /// Model runs made (the standard one included).
    pub runs: usize,
}

impl ParameterScreening {
    /// The parameters by rank (largest effect first).
    pub fn ranked(&self) -> Vec<&ParameterScreen> {
        let mut v: Vec<&ParameterScreen> = self.parameters.iter().collect();
        v.sort_by_key(|p| p.rank);
        v
    }
}

/// The step of a parameter: nominal ± fraction·range, stopped at the range's bounds.
pub fn screening_values(info: &ParameterInfo, nominal: f64, fraction: f64) -> (f64, f64) {
    let step = fraction * (info.max - info.min);
    ((nominal - step).clamp(info.min, info.max), (nominal + step).clamp(info.min, info.max))
}

/// Screen the parameters around `nominal`: `run` simulates one parameter set and returns its waveforms in the order
/// of `sites` (or why it could not). `progress` is called once per finished run (from worker threads).
pub fn screen_parameters<F>(
    nominal: &Parameters,
    sites: &[ScreenedSite],
    options: &ScreeningOptions,
    run: F,
    progress: &(dyn Fn() + Sync),
) -> Result<ParameterScreening, ScreeningError>
where
    F: Fn(&Parameters) -> Result<ScreenedWaveforms, String> + Sync,
{
    let fraction = options.fraction_of_range;
    if !(fraction > 0.0 && fraction <= 1.0) {
        return Err(ScreeningError::Step(fraction));
    }
    if options.threads == 0 {
        return Err(ScreeningError::Threads(0));
    }
    // Every run: None for the standard, (parameter index, value) otherwise.
    let mut jobs: Vec<Option<(usize, f64)>> = vec![None];
    for (k, info) in options.parameters.iter().enumerate() {
        let v0 = nominal.get(info.name).expect("a listed parameter");
        let (lo, hi) = screening_values(info, v0, fraction);
        jobs.push(Some((k, lo)));
        jobs.push(Some((k, hi)));
    }
    let pool = worker_pool(options.threads)?;
    let outputs: Vec<Result<ScreenedWaveforms, String>> = pool.install(|| {
        jobs.par_iter()
            .map(|job| {
                let out = match job {
                    None => run(nominal),
                    Some((k, value)) => {
                        let mut p = nominal.clone();
                        match p.set(options.parameters[*k].name, *value) {
                            Ok(()) => run(&p),
                            Err(e) => Err(e.to_string()),
                        }
                    }
                };
                progress();
                out
            })
            .collect()
    });
    let standard = outputs[0].clone().map_err(ScreeningError::Standard)?.dimensionless();
    for (s, w) in sites.iter().zip(&standard) {
        let (lo, hi) = w.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        if !(hi > lo) {
            return Err(ScreeningError::Flat { site: s.site, quantity: s.quantity, value: lo });
        }
    }
    let compare = |value: f64, out: &Result<ScreenedWaveforms, String>| ScreenedRun {
        value,
        errors: out.as_ref().map_err(Clone::clone).and_then(|w| {
            standard
                .iter()
                .zip(&w.dimensionless())
                .zip(sites)
                .map(|((m, c), s)| {
                    waveform_error(m, c)
                        .ok_or_else(|| format!("the {} {:?} waveform is empty or not finite", s.site, s.quantity))
                })
                .collect()
        }),
    };
    let mut parameters: Vec<ParameterScreen> = options
        .parameters
        .iter()
        .enumerate()
        .map(|(k, info)| {
            let (Some((_, lo)), Some((_, hi))) = (jobs[1 + 2 * k], jobs[2 + 2 * k]) else { unreachable!() };
            let low = compare(lo, &outputs[1 + 2 * k]);
            let high = compare(hi, &outputs[2 + 2 * k]);
            let ran: Vec<&Vec<WaveformError>> = [&low, &high].iter().filter_map(|r| r.errors.as_ref().ok()).collect();
            let mean = |f: fn(&WaveformError) -> f64| {
                let all: Vec<f64> = ran.iter().flat_map(|e| e.iter().map(f)).collect();
                if all.is_empty() {
                    f64::NAN
                } else {
                    all.iter().sum::<f64>() / all.len() as f64
                }
            };
            let site_errors = (0..sites.len())
                .map(|i| {
                    let v: Vec<f64> = ran.iter().map(|e| e[i].eq_4_2_2_percent).collect();
                    if v.is_empty() {
                        f64::NAN
                    } else {
                        v.iter().sum::<f64>() / v.len() as f64
                    }
                })
                .collect();
            ParameterScreen {
                number: info.number,
                name: info.name,
                unit: info.unit,
                nominal: nominal.get(info.name).expect("listed"),
                mean_rms_error: mean(|e| e.eq_4_2_2_percent),
                mean_rms_percent: mean(|e| e.rms_percent),
                site_errors,
                low,
                high,
                rank: 0,
            }
        })
        .collect();
    let mut order: Vec<usize> = (0..parameters.len()).collect();
    // Largest first; a NaN (every run failed) last.
    order.sort_by(|&a, &b| {
        let (x, y) = (parameters[a].mean_rms_error, parameters[b].mean_rms_error);
        x.is_nan().cmp(&y.is_nan()).then(y.total_cmp(&x))
    });
    for (r, &k) in order.iter().enumerate() {
        parameters[k].rank = r + 1;
    }
    Ok(ParameterScreening { sites: sites.to_vec(), fraction_of_range: fraction, parameters, runs: jobs.len() })
}

/// A pool of `threads` workers for the runs.
fn worker_pool(threads: usize) -> Result<rayon::ThreadPool, ScreeningError> {
    if threads == 0 {
        return Err(ScreeningError::Threads(0));
    }
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| ScreeningError::Pool(e.to_string()))
}

/// Spearman's rank correlation of two samples (average ranks for ties); NaN if fewer than two or either constant.
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() || a.len() < 2 {
        return f64::NAN;
    }
    let (ra, rb) = (average_ranks(a), average_ranks(b));
    pearson(&ra, &rb)
}

fn average_ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&i, &j| x[i].total_cmp(&x[j]));
    let mut ranks = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        let r = 0.5 * (i + j) as f64 + 1.0;
        for &k in &idx[i..=j] {
            ranks[k] = r;
        }
        i = j + 1;
    }
    ranks
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    if saa == 0.0 || sbb == 0.0 {
        return f64::NAN;
    }
    sab / (saa * sbb).sqrt()
}

/// Settings of the global sensitivity analysis.
#[derive(Debug, Clone)]
pub struct GlobalOptions {
    /// Base rows N of the Saltelli design: N(k + 2) model runs for k parameters.
    pub base_rows: usize,
    /// The design's scrambling seed.
    pub seed: u32,
    /// The parameters varied (default: all 27).
    pub parameters: Vec<&'static ParameterInfo>,
    /// Each parameter is uniform over this fraction of its Table 4.1 range, centred on its nominal value and
    /// shifted inside the range where it would cross a bound (1 = the whole range, the default).
    pub span: f64,
    pub threads: usize,
    pub sobol: SobolOptions,
}

impl Default for GlobalOptions {
    fn default() -> Self {
        GlobalOptions {
            base_rows: 32,
            seed: 1,
            parameters: PARAMETERS.iter().collect(),
            span: 1.0,
            threads: 1,
            sobol: SobolOptions::default(),
        }
    }
}

/// One output's indices, per parameter in the order of [`GlobalSensitivity::parameters`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputSensitivity {
    pub output: String,
    /// The indices, or why they could not be computed (a constant output, too many failed runs).
    pub indices: Result<SobolIndices, String>,
}

/// The global sensitivity of every output to every parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GlobalSensitivity {
    /// The parameters' names, in the design's order.
    pub parameters: Vec<&'static str>,
    pub base_rows: usize,
    pub outputs: Vec<OutputSensitivity>,
    /// Model runs made, and how many failed (every output of a failed run is NaN).
    pub runs: usize,
    pub failed_runs: usize,
    /// Up to five reasons the failed runs gave.
    pub failures: Vec<String>,
}

/// The interval a parameter is sampled over: `span` of its range centred on `nominal`, moved inside the range.
pub fn sampled_interval(info: &ParameterInfo, nominal: f64, span: f64) -> (f64, f64) {
    let width = span * (info.max - info.min);
    // min/max rather than clamp: at span 1, max − width may round below min.
    let lo = (nominal - 0.5 * width).min(info.max - width).max(info.min);
    (lo, (lo + width).min(info.max))
}

/// First-order and total Sobol indices of `run`'s outputs (named `outputs`, one value each per run, NaN where a run
/// has no value) over the parameters' ranges (or `options.span` of each around nominal, [`sampled_interval`]): a
/// Saltelli design mapped linearly onto them, every point
/// run from `nominal` with the point's values set, in parallel. `progress` is called once per finished run.
pub fn global_sensitivity<F>(
    nominal: &Parameters,
    outputs: &[String],
    options: &GlobalOptions,
    run: F,
    progress: &(dyn Fn() + Sync),
) -> Result<GlobalSensitivity, ScreeningError>
where
    F: Fn(&Parameters) -> Result<Vec<f64>, String> + Sync,
{
    if options.threads == 0 {
        return Err(ScreeningError::Threads(0));
    }
    if !(options.span > 0.0 && options.span <= 1.0) {
        return Err(ScreeningError::Step(options.span));
    }
    let intervals: Vec<(f64, f64)> = options
        .parameters
        .iter()
        .map(|info| sampled_interval(info, nominal.get(info.name).expect("listed"), options.span))
        .collect();
    let k = options.parameters.len();
    let design =
        SaltelliDesign::new(k, options.base_rows, options.seed).map_err(|e| ScreeningError::Design(e.to_string()))?;
    let pool = worker_pool(options.threads)?;
    let points: Vec<&[f64]> = design.points().collect();
    let results: Vec<Result<Vec<f64>, String>> = pool.install(|| {
        points
            .par_iter()
            .map(|u| {
                let mut p = nominal.clone();
                let set =
                    options.parameters.iter().zip(&intervals).zip(u.iter()).try_for_each(|((info, &(lo, hi)), &x)| {
                        p.set(info.name, scale(x, lo, hi).clamp(info.min, info.max))
                    });
                let out = match set {
                    Ok(()) => run(&p).and_then(|v| {
                        if v.len() == outputs.len() {
                            Ok(v)
                        } else {
                            Err(format!("the run gave {} outputs for {} names", v.len(), outputs.len()))
                        }
                    }),
                    Err(e) => Err(e.to_string()),
                };
                progress();
                out
            })
            .collect()
    });
    let mut failures = Vec::new();
    let mut failed_runs = 0;
    let values: Vec<Vec<f64>> = results
        .into_iter()
        .map(|r| match r {
            Ok(v) => v,
            Err(e) => {
                failed_runs += 1;
                if failures.len() < 5 && !failures.contains(&e) {
                    failures.push(e);
                }
                vec![f64::NAN; outputs.len()]
            }
        })
        .collect();
    let per_output =
        sobol_indices_multi(&design, &values, &options.sobol).map_err(|e| ScreeningError::Design(e.to_string()))?;
    Ok(GlobalSensitivity {
        parameters: options.parameters.iter().map(|p| p.name).collect(),
        base_rows: options.base_rows,
        outputs: outputs
            .iter()
            .zip(per_output)
            .map(|(name, r)| OutputSensitivity { output: name.clone(), indices: r.map_err(|e| e.to_string()) })
            .collect(),
        runs: design.len(),
        failed_runs,
        failures,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::parameter_info;

    #[test]
    fn dimensionless_beat_interpolates_periodically() {
        let beat = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(dimensionless_beat(&beat, 0.25, 1.0, 8), vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 1.5]);
        // A period that is not a whole number of samples: the last stretch is shorter.
        let b = dimensionless_beat(&beat, 0.3, 1.0, 10);
        assert!((b[3] - 1.0).abs() < 1e-12 && (b[9] - 3.0).abs() < 1e-12, "{b:?}");
        assert!(dimensionless_beat(&[], 0.1, 1.0, 5).is_empty() && dimensionless_beat(&beat, 0.0, 1.0, 5).is_empty());
    }

    #[test]
    fn waveform_error_of_a_shift_is_its_square_over_the_mean() {
        // A sine normalized to [0, 1] has mean 0.5; a shift of δ of the range gives ε = δ²/0.5 (× 100).
        let m: Vec<f64> = (0..100).map(|k| (2.0 * std::f64::consts::PI * k as f64 / 100.0).sin()).collect();
        let c: Vec<f64> = m.iter().map(|x| x + 0.2).collect(); // δ = 0.1 of the range 2
        let e = waveform_error(&m, &c).unwrap();
        assert!((e.rms_percent - 10.0).abs() < 1e-9, "{e:?}");
        // The 100-point grid's sine has mean exactly 0.5 of its own range.
        assert!((e.eq_4_2_2_percent - 2.0).abs() < 1e-3, "{e:?}");
        assert_eq!(waveform_error(&m, &m).unwrap().rms_percent, 0.0);
        assert!(waveform_error(&[1.0; 10], &m).is_none());
        assert!(waveform_error(&m, &[f64::NAN; 100]).is_none() && waveform_error(&m, &m[..50]).is_none());
    }

    #[test]
    fn spearman_of_known_rankings() {
        assert!((spearman(&[1.0, 2.0, 3.0, 4.0], &[10.0, 20.0, 30.0, 40.0]) - 1.0).abs() < 1e-12);
        assert!((spearman(&[1.0, 2.0, 3.0, 4.0], &[4.0, 3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
        // The classic textbook example (no ties): ρ = 1 − 6Σd²/(n(n²−1)).
        let a = [106.0, 86.0, 100.0, 101.0, 99.0, 103.0, 97.0, 113.0, 112.0, 110.0];
        let b = [7.0, 0.0, 27.0, 50.0, 28.0, 29.0, 20.0, 12.0, 6.0, 17.0];
        assert!((spearman(&a, &b) - (-29.0 / 165.0)).abs() < 1e-12);
        // Ties get average ranks.
        assert_eq!(average_ranks(&[3.0, 1.0, 3.0, 2.0]), vec![3.5, 1.0, 3.5, 2.0]);
        assert!(spearman(&[1.0, 1.0], &[1.0, 2.0]).is_nan());
    }

    /// An analytic "model": each waveform's amplitude and offset depend on a few parameters with known strengths,
    /// so the ranking is known; one parameter makes its runs fail.
    #[test]
    fn screening_ranks_an_analytic_model_and_reports_failures() {
        let net = crate::network::standard_case();
        let nominal = Parameters::nominal(&net);
        let sites = &THESIS_SCREENING_SITES[..2];
        let run = |p: &Parameters| -> Result<ScreenedWaveforms, String> {
            if p.get("kc").unwrap() > 0.8 {
                return Err("diverged".into());
            }
            let hr = p.get("hr").unwrap() / 72.0;
            let sv = p.get("svr_scale").unwrap();
            let pv = p.get("pv").unwrap();
            let beat = |gain: f64| -> Vec<f64> {
                (0..100)
                    .map(|k| 80.0 + 4.0 * pv + gain * 40.0 * sv * (6.0 * k as f64 / 100.0).sin().max(0.0) * hr.sqrt())
                    .collect()
            };
            Ok(ScreenedWaveforms {
                period_s: 60.0 / p.get("hr").unwrap(),
                sample_interval_s: 0.6 / p.get("hr").unwrap(),
                beats: vec![beat(1.0), beat(0.5)],
            })
        };
        let options = ScreeningOptions { threads: 2, ..ScreeningOptions::default() };
        let counted = std::sync::atomic::AtomicUsize::new(0);
        let s = screen_parameters(&nominal, sites, &options, run, &|| {
            counted.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(s.runs, 55);
        assert_eq!(counted.into_inner(), 55);
        assert_eq!(s.parameters.len(), 27);
        let by = |n: &str| s.parameters.iter().find(|p| p.name == n).unwrap();
        // pv moves the offset by 4·5 = 20 mmHg per step, svr the amplitude by 37.5 %, hr by about 12 %.
        let (pv, svr, hr) = (by("pv"), by("svr_scale"), by("hr"));
        assert!(pv.rank < svr.rank && svr.rank < hr.rank && hr.rank <= 3, "{} {} {}", pv.rank, svr.rank, hr.rank);
        assert_eq!(by("elv_max").mean_rms_error, 0.0);
        // kc 0.756 ± 0.06: the upper run fails, the lower runs, so the mean is over one direction.
        let kc = by("kc");
        assert!(kc.high.errors.is_err() && kc.low.errors.is_ok());
        // pv's nominal 4.5 mmHg minus 5 stops at 0.
        assert_eq!(pv.low.value, 0.0);
        let ranks: Vec<usize> = s.ranked().iter().map(|p| p.rank).collect();
        assert_eq!(ranks, (1..=27).collect::<Vec<_>>());
    }

    #[test]
    fn sampled_intervals_stay_inside_the_range() {
        let hr = parameter_info("hr").unwrap();
        assert_eq!(sampled_interval(hr, 72.0, 1.0), (20.0, 200.0));
        assert_eq!(sampled_interval(hr, 72.0, 0.2), (54.0, 90.0));
        // Near a bound the interval keeps its width and moves inside.
        assert_eq!(sampled_interval(hr, 25.0, 0.2), (20.0, 56.0));
        let pv = parameter_info("pv").unwrap();
        assert_eq!(sampled_interval(pv, 4.5, 0.2), (0.0, 10.0));
    }

    /// The global analysis over a linear "model" of two parameters, in units of their ranges: S = ST = 1/5 and 4/5,
    /// every other parameter 0; one output constant (an error of its own); runs failing in a corner are dropped.
    #[test]
    fn global_sensitivity_of_a_linear_model_and_its_failures() {
        let net = crate::network::standard_case();
        let nominal = Parameters::nominal(&net);
        let unit = |p: &Parameters, name: &str| {
            let i = parameter_info(name).unwrap();
            (p.get(name).unwrap() - i.min) / (i.max - i.min)
        };
        let outputs = vec!["linear".to_string(), "constant".to_string()];
        let options = GlobalOptions { base_rows: 512, threads: 2, ..GlobalOptions::default() };
        let g = global_sensitivity(
            &nominal,
            &outputs,
            &options,
            |p| {
                if unit(p, "kc") > 0.995 {
                    return Err("diverged".into());
                }
                Ok(vec![unit(p, "hr") + 2.0 * unit(p, "svr_scale"), 7.0])
            },
            &|| {},
        )
        .unwrap();
        assert_eq!(g.runs, 512 * 29);
        assert!(g.failed_runs > 0 && g.failures == vec!["diverged".to_string()]);
        let s = g.outputs[0].indices.as_ref().unwrap();
        assert!(s.rows_dropped > 0 && s.rows_used + s.rows_dropped == 512);
        let k = |name: &str| g.parameters.iter().position(|n| *n == name).unwrap();
        for (name, want) in [("hr", 0.2), ("svr_scale", 0.8), ("pv", 0.0), ("kc", 0.0)] {
            let (first, total) = (s.first_order[k(name)].estimate, s.total[k(name)].estimate);
            assert!((first - want).abs() < 0.03 && (total - want).abs() < 0.03, "{name}: S {first} ST {total}");
        }
        assert!(g.outputs[1].indices.is_err());
    }
}
