//! Plausibility of a measured record, checked before it is analysed, so that a wrong unit or a signal that is no
//! pulse is named instead of being turned into confident numbers.
//!
//! - [`check_time`]: a time column must be finite, strictly increasing, uniformly sampled (steps within 1 % of the
//!   mean step, or within the printed precision: [`check_time_printed`]) and look like seconds. Pulse analysis
//!   needs at least 20 Hz (a step of at most [`MAX_STEP_S`] = 50 ms: the upstroke lasts 50–150 ms, two to three
//!   steps at 20 Hz); below 100 Hz the timing features are coarse ([`coarse_sampling`], a warning). A larger step
//!   is often a column in milliseconds (a 1 kHz record in ms has a step of 1), and the message says so when the
//!   column divided by 1000 would be a plausible record (a step of at most 50 ms, a span of at least
//!   [`MIN_SPAN_S`]). A record shorter
//!   than [`MIN_SPAN_S`] holds no beat at any heart rate up to 200 bpm; in seconds that is a very short record,
//!   but a column in minutes or hours looks exactly like it, and the message says that too.
//! - [`check_pressure_mmhg`]: an arterial pressure in mmHg lies between about 0 and 300 mmHg, with a systolic
//!   peak above 40 mmHg even in shock. The record's range is compared with that: a maximum below
//!   [`MIN_PEAK_MMHG`] is named as kPa when × 7.50 would make it plausible (else as too low for an arterial
//!   pressure); a maximum above [`MAX_MMHG`] as Pa (÷ 133.3) or dyn/cm² (÷ 1333) when that would make it plausible
//!   (else as absurd); a minimum below [`MIN_MMHG`] as negative (an inverted or mean-removed signal). A constant
//!   signal passes here: it has no beats, which beat detection says.
//! - [`assess_beats`]: beats found in a record that is no clean pulse (noise, artefacts, a wrong column) are
//!   irregular or unlike each other. Two measures, each with its threshold: the coefficient of variation of the
//!   periods (above [`MAX_PERIOD_CV`] = 20 %: even marked sinus arrhythmia stays below about 10 %), and the
//!   median correlation of each beat's shape (resampled to a common length) with the mean of the other beats
//!   (below [`MIN_SHAPE_CORRELATION`] = 0.8: a pulse with 5 % noise and a heart rate varying by ±15 % keeps
//!   above 0.95, pure noise lies near 0); and where the systolic peak falls in the beat (median beyond
//!   [`MAX_PEAK_FRACTION`] = 50 % of the period: a pulse peaks at most about 40 % in, even at 200 bpm, so such a
//!   "beat" is two pulses read as one, a missed onset, which regular periods and alike shapes do not reveal; a
//!   merged pair whose first pulse is the higher is not caught). These are warnings, not errors: the caller
//!   decides.
//!
//! Nothing here prints; every problem is a value with a message in clinical units.

use super::beats::Beats;
use super::signal::{interp, median};

/// The largest time step accepted (s): 20 Hz. Coarser sampling cannot resolve the upstroke at all (it lasts
/// 50–150 ms: two or three samples at 20 Hz). Published in-vivo records are often 40 Hz (25 ms).
pub const MAX_STEP_S: f64 = 0.05;
/// Below this sampling rate (a step above 10 ms, 100 Hz) the features that depend on timing (max dP/dt, time to
/// peak, time to the notch) are coarse: [`coarse_sampling`] says so.
pub const COARSE_STEP_S: f64 = 0.01;
/// A pulse pressure below this (mmHg) is implausibly small for an arterial pulse: [`small_pulse_pressure`].
pub const MIN_PULSE_PRESSURE_MMHG: f64 = 5.0;
/// The shortest record span accepted (s): one beat at 200 bpm.
pub const MIN_SPAN_S: f64 = 0.3;
/// The lowest systolic (maximum) pressure accepted (mmHg).
pub const MIN_PEAK_MMHG: f64 = 40.0;
/// The highest pressure accepted (mmHg).
pub const MAX_MMHG: f64 = 400.0;
/// The lowest pressure accepted (mmHg): a little below zero for a transducer's offset.
pub const MIN_MMHG: f64 = -10.0;
/// mmHg per kPa.
const MMHG_PER_KPA: f64 = 7.500_62;
/// Pa per mmHg, and dyn/cm² per mmHg.
const PA_PER_MMHG: f64 = 133.322;
const DYN_CM2_PER_MMHG: f64 = 1333.22;
/// Beats whose period varies more than this (coefficient of variation) are irregular.
pub const MAX_PERIOD_CV: f64 = 0.20;
/// Beats whose systolic peak comes later than this fraction of the period (median) are missed or merged beats.
pub const MAX_PEAK_FRACTION: f64 = 0.5;
/// Beats whose shapes correlate less than this (median, each with the mean of the others) are unlike each other.
pub const MIN_SHAPE_CORRELATION: f64 = 0.8;

/// A checked time column: uniform sampling from `t0` every `dt_s` seconds, `samples` of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    pub t0_s: f64,
    pub dt_s: f64,
    pub samples: usize,
}

impl Sampling {
    /// Time of the last sample (s).
    pub fn end_s(&self) -> f64 {
        self.t0_s + (self.samples.saturating_sub(1)) as f64 * self.dt_s
    }
}

/// What is wrong with a time column. Indices are 0-based sample numbers (the caller maps them to rows or lines).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TimeProblem {
    #[error("time column: {got} sample(s), need at least {needed}")]
    TooFew { got: usize, needed: usize },
    #[error("time column: sample {index} is not a finite number ({value})")]
    NonFinite { index: usize, value: f64 },
    #[error("time column is not increasing at sample {index}: {value} s after {previous} s")]
    NotIncreasing { index: usize, value: f64, previous: f64 },
    #[error(
        "time column is not uniformly sampled at sample {index}: a step of {step_s} s where the mean step is \
         {mean_step_s} s; resample the record to a uniform step"
    )]
    NotUniform { index: usize, step_s: f64, mean_step_s: f64 },
    #[error(
        "time column: a step of {step_s} s ({rate:.3} Hz) over {span_s} s; pulse analysis needs the time in seconds, \
         sampled at 20 Hz or more (a step of at most 50 ms).{hint}",
        rate = 1.0 / .step_s,
        hint = if ms_is_plausible(*.step_s, *.span_s) {
            format!(" This looks like a time column in milliseconds (a step of {} ms over {:.3} s): divide it by 1000",
                .step_s, .span_s * 1e-3)
        } else {
            " Is the column a time in seconds?".to_string()
        }
    )]
    LooksLikeMilliseconds { step_s: f64, span_s: f64 },
    #[error(
        "time column spans {span_ms:.3} ms ({samples} samples): shorter than one heart beat (0.3 s at 200 bpm); is \
         the time in seconds (not minutes or hours)?",
        span_ms = .span_s * 1e3
    )]
    TooShortSpan { span_s: f64, samples: usize },
}

/// Whether a column with this step and span, read as milliseconds, is a plausible record in seconds: a step
/// within [`MAX_STEP_S`] (and not below 1 µs) and a span of at least [`MIN_SPAN_S`]. Only then is the column
/// named as one in ms (dividing a 40 Hz column in s by 1000 gives another error, not a record).
fn ms_is_plausible(step_s: f64, span_s: f64) -> bool {
    let (step, span) = (step_s * 1e-3, span_s * 1e-3);
    (1e-6..=MAX_STEP_S).contains(&step) && span >= MIN_SPAN_S
}

/// Check a time column (module doc): at least `min_samples` samples (and 2), finite, strictly increasing, uniform,
/// in seconds.
pub fn check_time(t: &[f64], min_samples: usize) -> Result<Sampling, TimeProblem> {
    check_time_printed(t, min_samples, None)
}

/// [`check_time`] for a column printed with a known resolution (`resolution_s`: one unit of the last printed
/// decimal, e.g. 1e-4 for `0.0039`). Rounding to that resolution moves each time by up to half a unit, so a step
/// may differ from the mean step by up to one unit and a time from the uniform grid through the first sample by up
/// to one unit (the first sample is rounded too). A step is accepted when it is within 1 % of the mean step
/// (`(last − first)/(n − 1)`), or within one printed unit of it while every time lies within one printed unit
/// (plus 1 % of a step) of the uniform grid: a 256 Hz record printed with 4 decimals (steps 0.0039 and 0.0040)
/// passes, a missing sample (a step of twice the mean) does not, as long as the resolution is finer than the
/// step; a resolution as coarse as the step gives repeated times, refused as not increasing.
pub fn check_time_printed(t: &[f64], min_samples: usize, resolution_s: Option<f64>) -> Result<Sampling, TimeProblem> {
    let needed = min_samples.max(2);
    if t.len() < needed {
        return Err(TimeProblem::TooFew { got: t.len(), needed });
    }
    if let Some((index, &value)) = t.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(TimeProblem::NonFinite { index, value });
    }
    for i in 1..t.len() {
        if !(t[i] > t[i - 1]) {
            return Err(TimeProblem::NotIncreasing { index: i, value: t[i], previous: t[i - 1] });
        }
    }
    let n = t.len();
    // Halves first: the span of values near ±f64::MAX overflows.
    let span_s = 2.0 * (0.5 * t[n - 1] - 0.5 * t[0]);
    let dt = span_s / (n - 1) as f64;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(TimeProblem::NotIncreasing { index: n - 1, value: t[n - 1], previous: t[0] });
    }
    let unit = resolution_s.filter(|r| r.is_finite() && *r > 0.0 && *r < dt).unwrap_or(0.0);
    // Each step first (a gap or a jump is named where it is), then, for a rounded column, the times against the
    // uniform grid (a drift of the clock).
    let tolerance = unit * (1.0 + 1e-9) + 0.01 * dt;
    for i in 1..n {
        let step = t[i] - t[i - 1];
        if !((step - dt).abs() <= tolerance) {
            return Err(TimeProblem::NotUniform { index: i, step_s: step, mean_step_s: dt });
        }
    }
    if unit > 0.0 {
        for i in 1..n {
            if !((t[i] - (t[0] + i as f64 * dt)).abs() <= tolerance) {
                return Err(TimeProblem::NotUniform { index: i, step_s: t[i] - t[i - 1], mean_step_s: dt });
            }
        }
    }
    if dt > MAX_STEP_S {
        return Err(TimeProblem::LooksLikeMilliseconds { step_s: dt, span_s });
    }
    if span_s < MIN_SPAN_S {
        return Err(TimeProblem::TooShortSpan { span_s, samples: n });
    }
    Ok(Sampling { t0_s: t[0], dt_s: dt, samples: n })
}

/// A note that sampling every `dt_s` s is coarse for the timing features (below 100 Hz), or `None`.
pub fn coarse_sampling(dt_s: f64) -> Option<String> {
    (dt_s > COARSE_STEP_S).then(|| {
        format!(
            "sampled at {:.1} Hz (a step of {:.1} ms), below 100 Hz: max dP/dt, the time to peak and the time to the \
             notch are resolved only to about a step (the upstroke lasts 50–150 ms, {:.0}–{:.0} steps), so they are \
             coarse",
            1.0 / dt_s,
            1e3 * dt_s,
            0.05 / dt_s,
            0.15 / dt_s
        )
    })
}

/// A warning that a mean pulse pressure (mmHg) below [`MIN_PULSE_PRESSURE_MMHG`] is implausibly small, or `None`.
pub fn small_pulse_pressure(pulse_pressure_mmhg: f64) -> Option<String> {
    (!(pulse_pressure_mmhg >= MIN_PULSE_PRESSURE_MMHG)).then(|| {
        format!(
            "the pulse pressure is {pulse_pressure_mmhg:.3} mmHg, below {MIN_PULSE_PRESSURE_MMHG} mmHg: implausibly \
             small for an arterial pulse (a flat or heavily damped signal, or not a pressure pulse?)"
        )
    })
}

/// The range of a pressure record (mmHg).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureRange {
    pub min: f64,
    pub max: f64,
    pub mean: f64,
}

impl PressureRange {
    /// Of finite samples (non-finite ones are skipped; an empty slice gives NaN).
    pub fn of(p: &[f64]) -> PressureRange {
        let mut r = PressureRange { min: f64::INFINITY, max: f64::NEG_INFINITY, mean: 0.0 };
        let mut count = 0usize;
        for &v in p.iter().filter(|v| v.is_finite()) {
            r.min = r.min.min(v);
            r.max = r.max.max(v);
            // Scaled sum: values near f64::MAX do not overflow it.
            r.mean += v * 1e-10;
            count += 1;
        }
        r.mean = if count == 0 { f64::NAN } else { r.mean / count as f64 * 1e10 };
        r
    }
}

/// Why a pressure record is not plausibly an arterial pressure in mmHg.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PressureProblem {
    #[error("pressure '{column}' has no finite sample")]
    Empty { column: String },
    #[error(
        "pressure '{column}' ranges from {:.4} to {:.4} (mean {:.4}): too low for an arterial pressure in mmHg \
         (expected a peak between 40 and 300 mmHg).{hint}",
        .range.min, .range.max, .range.mean,
        hint = if (MIN_PEAK_MMHG..=MAX_MMHG).contains(&(.range.max * MMHG_PER_KPA)) {
            format!(" It looks like kPa (× 7.50 gives {:.1}–{:.1} mmHg): convert the column to mmHg",
                .range.min * MMHG_PER_KPA, .range.max * MMHG_PER_KPA)
        } else {
            " Is this column a pressure in mmHg?".to_string()
        }
    )]
    TooLow { column: String, range: PressureRange },
    #[error(
        "pressure '{column}' ranges from {:.6e} to {:.6e} (mean {:.6e}): too high for an arterial pressure in mmHg \
         (expected at most {MAX_MMHG} mmHg).{hint}",
        .range.min, .range.max, .range.mean,
        hint = if (MIN_PEAK_MMHG..=MAX_MMHG).contains(&(.range.max / PA_PER_MMHG)) {
            format!(" It looks like Pa (÷ 133.3 gives {:.1}–{:.1} mmHg): convert the column to mmHg",
                .range.min / PA_PER_MMHG, .range.max / PA_PER_MMHG)
        } else if (MIN_PEAK_MMHG..=MAX_MMHG).contains(&(.range.max / DYN_CM2_PER_MMHG)) {
            format!(" It looks like dyn/cm² (÷ 1333 gives {:.1}–{:.1} mmHg): convert the column to mmHg",
                .range.min / DYN_CM2_PER_MMHG, .range.max / DYN_CM2_PER_MMHG)
        } else {
            " Is this column a pressure in mmHg?".to_string()
        }
    )]
    TooHigh { column: String, range: PressureRange },
    #[error(
        "pressure '{column}' ranges from {:.3} to {:.3} mmHg (mean {:.3}): an arterial pressure is positive (at least \
         {MIN_MMHG} mmHg with a transducer's offset); is the signal inverted, or relative to its mean?",
        .range.min, .range.max, .range.mean
    )]
    Negative { column: String, range: PressureRange },
}

/// Check that `p` (the column `column`) is plausibly an arterial pressure in mmHg (module doc).
pub fn check_pressure_mmhg(column: &str, p: &[f64]) -> Result<PressureRange, PressureProblem> {
    let range = PressureRange::of(p);
    let column = column.to_string();
    if !range.max.is_finite() {
        return Err(PressureProblem::Empty { column });
    }
    if range.max > MAX_MMHG {
        return Err(PressureProblem::TooHigh { column, range });
    }
    if range.min < MIN_MMHG {
        return Err(PressureProblem::Negative { column, range });
    }
    if range.max < MIN_PEAK_MMHG {
        return Err(PressureProblem::TooLow { column, range });
    }
    Ok(range)
}

/// Why beats found in a record may not be a pulse's.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BeatWarning {
    #[error(
        "unstable beat detection: the {beats} beat periods vary by {:.0} % (coefficient of variation; from {:.0} to \
         {:.0} ms), more than {:.0} %: noise, artefacts or missed beats?",
        100.0 * .cv, 1e3 * .shortest_s, 1e3 * .longest_s, 100.0 * MAX_PERIOD_CV
    )]
    IrregularPeriods { beats: usize, cv: f64, shortest_s: f64, longest_s: f64 },
    #[error(
        "unstable beat detection: the {beats} beats do not look alike (median correlation of a beat's shape with \
         the others' {:.2}, below {MIN_SHAPE_CORRELATION}): is this a clean pressure pulse, or noise?",
        .median_correlation
    )]
    Dissimilar { beats: usize, median_correlation: f64 },
    #[error(
        "unstable beat detection: the systolic peak comes {:.0} % of the way through the beat (median of {beats}; \
         at most {:.0} % in a pulse): beats were probably missed, two pulses read as one",
        100.0 * .peak_fraction, 100.0 * MAX_PEAK_FRACTION
    )]
    LatePeak { beats: usize, peak_fraction: f64 },
}

/// Points each beat is resampled to for the shape comparison.
const SHAPE_POINTS: usize = 64;

/// Check the beats found in `pressure` (sampled every `dt` s) for regularity and likeness (module doc). Needs two
/// complete beats to say anything; fewer give no warning.
pub fn assess_beats(pressure: &[f64], dt: f64, beats: &Beats) -> Vec<BeatWarning> {
    let mut out = Vec::new();
    let n = beats.count();
    if n < 2 || pressure.len() < 2 || !(dt > 0.0) {
        return out;
    }
    let periods = &beats.periods_s;
    let mean = periods.iter().sum::<f64>() / n as f64;
    let sd = (periods.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let cv = sd / mean;
    if !(cv <= MAX_PERIOD_CV) {
        let (shortest_s, longest_s) =
            periods.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        out.push(BeatWarning::IrregularPeriods { beats: n, cv, shortest_s, longest_s });
    }
    // Each beat on SHAPE_POINTS points of its own normalized time, centred and scaled to unit norm.
    let shapes: Vec<(Vec<f64>, f64)> = beats
        .onsets_s
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0] / dt, w[1] / dt);
            let mut s: Vec<f64> =
                (0..SHAPE_POINTS).map(|j| interp(pressure, a + (b - a) * j as f64 / SHAPE_POINTS as f64)).collect();
            let peak = (0..SHAPE_POINTS).max_by(|&x, &y| s[x].total_cmp(&s[y])).unwrap_or(0);
            normalize(&mut s);
            (s, peak as f64 / SHAPE_POINTS as f64)
        })
        .collect();
    let peak_fraction = median(&shapes.iter().map(|(_, f)| *f).collect::<Vec<_>>());
    if peak_fraction > MAX_PEAK_FRACTION {
        out.push(BeatWarning::LatePeak { beats: n, peak_fraction });
    }
    let shapes: Vec<Vec<f64>> = shapes.into_iter().map(|(s, _)| s).collect();
    let correlations: Vec<f64> = (0..n)
        .map(|i| {
            let mut others = vec![0.0; SHAPE_POINTS];
            for (_, s) in shapes.iter().enumerate().filter(|(j, _)| *j != i) {
                others.iter_mut().zip(s).for_each(|(o, v)| *o += v);
            }
            normalize(&mut others);
            let r: f64 = shapes[i].iter().zip(&others).map(|(a, b)| a * b).sum();
            if r.is_finite() {
                r
            } else {
                0.0
            }
        })
        .collect();
    let median_correlation = median(&correlations);
    if !(median_correlation >= MIN_SHAPE_CORRELATION) {
        out.push(BeatWarning::Dissimilar { beats: n, median_correlation });
    }
    out
}

/// Centre and scale to unit Euclidean norm; a constant vector becomes zeros.
fn normalize(v: &mut [f64]) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    v.iter_mut().for_each(|x| *x -= m);
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm > 0.0 && norm.is_finite() {
        v.iter_mut().for_each(|x| *x /= norm);
    } else {
        v.iter_mut().for_each(|x| *x = 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::beats::{detect_beats, BeatOptions};
    use crate::analysis::synthetic::{measured, Train, STANDARD};

    #[test]
    fn time_columns_in_seconds_pass_and_others_are_named() {
        let t: Vec<f64> = (0..3000).map(|i| i as f64 * 1e-3).collect();
        let s = check_time(&t, 16).unwrap();
        assert!((s.dt_s - 1e-3).abs() < 1e-12 && s.t0_s == 0.0 && s.samples == 3000);
        let ms: Vec<f64> = t.iter().map(|t| t * 1e3).collect();
        let e = check_time(&ms, 16).unwrap_err();
        assert!(matches!(e, TimeProblem::LooksLikeMilliseconds { .. }), "{e}");
        let text = e.to_string();
        assert!(
            text.contains("milliseconds") && text.contains("divide it by 1000") && text.contains("2.999 s"),
            "{text}"
        );
        let minutes: Vec<f64> = t.iter().map(|t| t / 60.0).collect();
        assert!(check_time(&minutes, 16).unwrap_err().to_string().contains("not minutes or hours"));
        let mut dup = t.clone();
        dup[10] = dup[9];
        assert!(matches!(check_time(&dup, 16), Err(TimeProblem::NotIncreasing { index: 10, .. })));
        let mut gap = t.clone();
        gap[100] += 5e-4;
        assert!(matches!(check_time(&gap, 16), Err(TimeProblem::NotUniform { index: 100, .. })));
        let mut nan = t.clone();
        nan[7] = f64::NAN;
        assert!(matches!(check_time(&nan, 16), Err(TimeProblem::NonFinite { index: 7, .. })));
        assert!(matches!(check_time(&t[..3], 16), Err(TimeProblem::TooFew { got: 3, needed: 16 })));
        assert!(check_time(&[-f64::MAX, f64::MAX], 2).is_err());
    }

    #[test]
    fn rounded_columns_coarse_rates_and_the_ms_hint() {
        // 256 Hz printed with 4 decimals: steps of 0.0039 and 0.0040 (2.4 % from the mean step).
        let t: Vec<f64> = (0..2000).map(|i| (i as f64 / 256.0 * 1e4).round() / 1e4).collect();
        assert!(matches!(check_time(&t, 16), Err(TimeProblem::NotUniform { .. })), "strict without the precision");
        let s = check_time_printed(&t, 16, Some(1e-4)).unwrap();
        assert!((s.dt_s - 1.0 / 256.0).abs() < 1e-7, "{s:?}");
        // A missing sample, a drifting clock: still refused.
        let mut gap = t.clone();
        gap.remove(1000);
        assert!(matches!(check_time_printed(&gap, 16, Some(1e-4)), Err(TimeProblem::NotUniform { index: 1000, .. })));
        let drift: Vec<f64> =
            (0..2000).map(|i| ((i as f64 + if i > 1000 { 0.5 } else { 0.0 }) / 256.0 * 1e4).round() / 1e4).collect();
        assert!(check_time_printed(&drift, 16, Some(1e-4)).is_err());
        // 40 Hz in s: accepted, coarse; in ms: named as ms; 10 Hz in s (÷ 1000 gives 8 ms): not named as ms.
        let t40: Vec<f64> = (0..320).map(|i| i as f64 * 0.025).collect();
        let s = check_time(&t40, 16).unwrap();
        assert!(coarse_sampling(s.dt_s).unwrap().contains("40.0 Hz"));
        assert!(coarse_sampling(1e-3).is_none());
        let ms: Vec<f64> = t40.iter().map(|t| t * 1e3).collect();
        assert!(check_time(&ms, 16).unwrap_err().to_string().contains("divide it by 1000"));
        let t10: Vec<f64> = (0..80).map(|i| i as f64 * 0.1).collect();
        let e = check_time(&t10, 16).unwrap_err().to_string();
        assert!(!e.contains("milliseconds") && e.contains("Is the column a time in seconds"), "{e}");
        assert!(small_pulse_pressure(0.45).unwrap().contains("implausibly small"));
        assert!(small_pulse_pressure(40.0).is_none() && small_pulse_pressure(f64::NAN).is_some());
    }

    #[test]
    fn pressures_in_other_units_or_negative_are_named() {
        let p: Vec<f64> = (0..1000).map(|i| 90.0 + 20.0 * (i as f64 * 0.01).sin()).collect();
        assert!(check_pressure_mmhg("p", &p).is_ok());
        let kpa: Vec<f64> = p.iter().map(|x| x / 7.50062).collect();
        let e = check_pressure_mmhg("p", &kpa).unwrap_err().to_string();
        assert!(e.contains("looks like kPa") && e.contains("70.0–110.0 mmHg"), "{e}");
        let pa: Vec<f64> = p.iter().map(|x| x * 133.322).collect();
        assert!(check_pressure_mmhg("p", &pa).unwrap_err().to_string().contains("looks like Pa"));
        let dyn_: Vec<f64> = p.iter().map(|x| x * 1333.22).collect();
        assert!(check_pressure_mmhg("p", &dyn_).unwrap_err().to_string().contains("dyn/cm²"));
        let neg: Vec<f64> = p.iter().map(|x| -x - 110.0).collect();
        let e = check_pressure_mmhg("p", &neg).unwrap_err().to_string();
        assert!(e.contains("positive") && e.contains("inverted"), "{e}");
        let tiny = vec![1e-3; 10];
        assert!(check_pressure_mmhg("p", &tiny).unwrap_err().to_string().contains("Is this column a pressure"));
        let huge = vec![1e300; 10];
        assert!(check_pressure_mmhg("p", &huge).unwrap_err().to_string().contains("too high"));
        assert!(matches!(check_pressure_mmhg("p", &[]), Err(PressureProblem::Empty { .. })));
    }

    #[test]
    fn regular_pulses_pass_and_noise_or_irregular_beats_are_flagged() {
        let dt = 1e-3;
        let train = Train::varying(12, 0.8, 0.15);
        let p = measured(&train, &STANDARD, dt, true, 0.05 * STANDARD.a, 3);
        let beats = detect_beats(&p, dt, &BeatOptions::default()).unwrap();
        assert_eq!(assess_beats(&p, dt, &beats), vec![], "a noisy, drifting, varying pulse is still a pulse");
        // Noise: uniform in 80–100 mmHg (a fixed generator).
        let mut state = 12345u64;
        let noise: Vec<f64> = (0..10_000)
            .map(|_| {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                80.0 + 20.0 * ((state >> 11) as f64 / (1u64 << 53) as f64)
            })
            .collect();
        if let Ok(beats) = detect_beats(&noise, dt, &BeatOptions::default()) {
            let w = assess_beats(&noise, dt, &beats);
            assert!(w.iter().any(|w| matches!(w, BeatWarning::Dissimilar { .. })), "{w:?}");
        }
        // Every other onset missed: beats of two pulses each, the second a little higher (drift upwards).
        let train = Train::varying(12, 0.8, 0.0);
        let p: Vec<f64> = measured(&train, &STANDARD, dt, false, 0.0, 1)
            .iter()
            .enumerate()
            .map(|(i, v)| v + 2e-3 * i as f64)
            .collect();
        let mut merged = detect_beats(&p, dt, &BeatOptions::default()).unwrap();
        merged.onsets_s = merged.onsets_s.iter().step_by(2).copied().collect();
        merged.periods_s = merged.onsets_s.windows(2).map(|w| w[1] - w[0]).collect();
        let w = assess_beats(&p, dt, &merged);
        assert!(w.iter().any(|w| matches!(w, BeatWarning::LatePeak { .. })), "{w:?}");
        assert!(w[0].to_string().contains("two pulses read as one"), "{w:?}");
        // Beats of very different length: periods 0.5 and 1.2 s alternating.
        let periods: Vec<f64> = (0..10).map(|i| if i % 2 == 0 { 0.5 } else { 1.2 }).collect();
        let starts = periods
            .iter()
            .scan(0.0, |s, p| {
                let t = *s;
                *s += p;
                Some(t)
            })
            .collect();
        let train = Train { starts, periods };
        let p = measured(&train, &STANDARD, dt, false, 0.0, 1);
        let beats = detect_beats(&p, dt, &BeatOptions::default()).unwrap();
        let w = assess_beats(&p, dt, &beats);
        let text = w.iter().map(|w| w.to_string()).collect::<Vec<_>>().join("; ");
        assert!(w.iter().any(|w| matches!(w, BeatWarning::IrregularPeriods { .. })), "{text}");
        assert!(text.contains("coefficient of variation"), "{text}");
    }
}
