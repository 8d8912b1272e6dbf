//! Beat detection: the onset (foot) of each pressure upstroke and the period of each beat.
//!
//! Measured pressure carries noise, a drifting baseline and a heart rate that changes from beat to beat, so the
//! detector works on a low-pass-filtered copy (zero-phase second-order Butterworth run forward and backward,
//! [`BeatOptions::lowpass_hz`], default 10 Hz) and its derivative dP/dt:
//!
//! 1. **Candidates** are the local maxima of dP/dt > 0. Within any [`BeatOptions::max_heart_rate_bpm`] refractory
//!    period (60/HRmax s) only the steepest survives (non-maximum suppression).
//! 2. **Upstrokes** are the candidates whose slope reaches [`BeatOptions::min_slope_fraction`] (default 0.4) of the
//!    typical upstroke slope (the median of the candidates steeper than half the steepest). This drops the rise
//!    after the dicrotic notch and diastolic wiggles, whose slopes are a fraction of the upstroke's. Two upstrokes
//!    closer than half the median beat interval are one beat: the steeper is kept.
//! 3. **Foot** of each upstroke by the intersecting-tangent method: the tangent to the pressure at the point of
//!    max dP/dt (on a sharper copy, [`BeatOptions::foot_lowpass_hz`], default 20 Hz; located to a fraction of a
//!    sample by a parabola through the three samples around it) meets the horizontal line through the pressure
//!    minimum that precedes it (on the 10 Hz copy, searched back over 0.6 of the median beat interval, not past the
//!    previous upstroke). Because max dP/dt bounds the mean slope from the minimum, the
//!    foot always lies between that minimum and the point of max slope.
//!
//! Edges. An upstroke whose preceding minimum lies in the first 0.1/fc of the record (the record may begin in the
//! middle of it) gives no onset, and neither does one whose systolic peak (dP/dt back to 0) is not reached before
//! the last 0.5/fc of the record (it may be cut short). A record that begins exactly at a foot therefore loses its
//! first beat: start records in diastole, or analyse one simulated period with
//! [`super::features::periodic_features`], which repeats it.
//!
//! Times are in seconds from the first sample; the pressure may be in any unit (nothing depends on its scale).
//! Beat `i` runs from onset `i` to onset `i + 1`: `n` onsets make `n − 1` complete beats.

use super::signal::{derivative, interp, lowpass, median, parabolic_vertex};
use super::{check_dt, check_signal, AnalysisError};

/// The refractory period (60/HRmax) must span at least this many samples.
const MIN_REFRACTORY_SAMPLES: f64 = 4.0;

/// Tuning of the beat detector. The defaults suit adult pressure waveforms from 30 to 200 bpm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeatOptions {
    /// Cutoff (Hz) of the zero-phase low-pass filter applied before differentiating. Default 10 Hz: it keeps the
    /// upstroke (rise times of 50–150 ms) and removes most of the noise's derivative.
    pub lowpass_hz: f64,
    /// Cutoff (Hz) of the copy on which the tangent is drawn once an upstroke is found. Default 20 Hz: the 10 Hz
    /// copy lowers the max slope of a 140 ms upstroke by 3 % and moves its foot 1.8 ms early; at 20 Hz the bias
    /// is 0.6 ms while the noise stays small (the foot is a line fitted through the steepest point, not a
    /// single noisy sample). The pressure minimum is still taken on the smoother copy.
    pub foot_lowpass_hz: f64,
    /// The highest heart rate expected (bpm): two beats are never closer than 60/HRmax s. Default 200.
    pub max_heart_rate_bpm: f64,
    /// A slope maximum is an upstroke if it reaches this fraction of the typical upstroke's max dP/dt. Default 0.4.
    pub min_slope_fraction: f64,
}

impl Default for BeatOptions {
    fn default() -> Self {
        BeatOptions { lowpass_hz: 10.0, foot_lowpass_hz: 20.0, max_heart_rate_bpm: 200.0, min_slope_fraction: 0.4 }
    }
}

impl BeatOptions {
    fn check(&self) -> Result<(), AnalysisError> {
        let bad = |name, value, reason| Err(AnalysisError::InvalidParameter { name, value, reason });
        if !(self.lowpass_hz > 0.0 && self.lowpass_hz.is_finite()) {
            return bad("lowpass_hz", self.lowpass_hz, "the filter cutoff must be > 0 Hz");
        }
        if !(self.foot_lowpass_hz > 0.0 && self.foot_lowpass_hz.is_finite()) {
            return bad("foot_lowpass_hz", self.foot_lowpass_hz, "the filter cutoff must be > 0 Hz");
        }
        if !(self.max_heart_rate_bpm > 0.0 && self.max_heart_rate_bpm.is_finite()) {
            return bad("max_heart_rate_bpm", self.max_heart_rate_bpm, "the highest heart rate must be > 0 bpm");
        }
        if !(self.min_slope_fraction > 0.0 && self.min_slope_fraction < 1.0) {
            return bad("min_slope_fraction", self.min_slope_fraction, "must lie strictly between 0 and 1");
        }
        Ok(())
    }
}

/// The beats found in a record.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Beats {
    /// Onset (foot) of each upstroke, s from the first sample, increasing.
    pub onsets_s: Vec<f64>,
    /// Time of max dP/dt of each upstroke (s), one per onset.
    pub max_slope_s: Vec<f64>,
    /// Max dP/dt of each upstroke on the filtered copy (pressure unit per s), one per onset.
    pub max_slope: Vec<f64>,
    /// Period of each complete beat, `onsets_s[i + 1] − onsets_s[i]` (s): one fewer than the onsets.
    pub periods_s: Vec<f64>,
}

impl Beats {
    /// The samples from the onset of the first beat to the onset of the last, of a record of `len` samples every
    /// `dt` s: a whole number of beats, what the impedance spectrum is computed over.
    pub fn whole_beats(&self, dt: f64, len: usize) -> std::ops::Range<usize> {
        let first = self.onsets_s.first().copied().unwrap_or(0.0);
        let last = self.onsets_s.last().copied().unwrap_or(0.0);
        let end = ((last / dt).round() as usize).min(len);
        let start = ((first / dt).round() as usize).min(end);
        start..end
    }

    /// Number of complete beats (onset to onset).
    pub fn count(&self) -> usize {
        self.periods_s.len()
    }

    /// Mean period of the complete beats (s).
    pub fn mean_period_s(&self) -> f64 {
        self.periods_s.iter().sum::<f64>() / self.periods_s.len() as f64
    }

    /// Mean heart rate over the complete beats (bpm).
    pub fn heart_rate_bpm(&self) -> f64 {
        60.0 / self.mean_period_s()
    }
}

/// Detect the beats of a pressure record sampled every `dt` s. Needs at least two onsets (one complete beat).
///
/// Errors: [`AnalysisError::TooShort`] (fewer than 16 samples, or shorter than two refractory periods),
/// [`AnalysisError::NonFinite`], [`AnalysisError::InvalidParameter`], [`AnalysisError::NoBeats`],
/// [`AnalysisError::SamplingTooCoarse`] (fewer than 4 samples per refractory period: 75 ms by default, which a
/// time column in ms read as s exceeds), [`AnalysisError::NotFinite`] (values so large the slope overflows).
pub fn detect_beats(pressure: &[f64], dt: f64, options: &BeatOptions) -> Result<Beats, AnalysisError> {
    let feet = find_feet(pressure, dt, options)?;
    if feet.len() < 2 {
        return Err(AnalysisError::NoBeats { what: "beat detection", found: feet.len(), needed: 2 });
    }
    let onsets_s: Vec<f64> = feet.iter().map(|f| f.foot_s).collect();
    let periods_s = onsets_s.windows(2).map(|w| w[1] - w[0]).collect();
    Ok(Beats {
        max_slope_s: feet.iter().map(|f| f.max_slope_s).collect(),
        max_slope: feet.iter().map(|f| f.max_slope).collect(),
        onsets_s,
        periods_s,
    })
}

/// One upstroke: its intersecting-tangent foot, where its slope peaks, and that slope.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Foot {
    pub foot_s: f64,
    pub max_slope_s: f64,
    pub max_slope: f64,
}

/// The feet of every upstroke in the record (possibly none), in time order.
pub(crate) fn find_feet(pressure: &[f64], dt: f64, options: &BeatOptions) -> Result<Vec<Foot>, AnalysisError> {
    check_dt(dt)?;
    options.check()?;
    // The refractory period must span a few samples for the slope maxima and the tangent's window to mean
    // anything; a coarser sampling is nearly always a time column in ms read as s.
    let max_dt_s = 60.0 / options.max_heart_rate_bpm / MIN_REFRACTORY_SAMPLES;
    if dt > max_dt_s {
        return Err(AnalysisError::SamplingTooCoarse { what: "beat detection", dt_s: dt, max_dt_s });
    }
    let refractory = (60.0 / options.max_heart_rate_bpm / dt).round().max(1.0) as usize;
    check_signal("beat detection", pressure, 16.max(refractory.saturating_mul(2)))?;

    let p = lowpass(pressure, dt, options.lowpass_hz);
    let d = derivative(&p, dt);
    let n = p.len();
    // Values near f64::MAX overflow the filter or the differences; nothing below would mean anything.
    if !(p.iter().all(|v| v.is_finite()) && d.iter().all(|v| v.is_finite())) {
        return Err(AnalysisError::NotFinite { what: "beat detection (the filtered slope)" });
    }

    // 1. Local maxima of the slope, thinned so that no two lie within one refractory period.
    let mut cand: Vec<usize> = (1..n - 1).filter(|&i| d[i] > 0.0 && d[i] > d[i - 1] && d[i] >= d[i + 1]).collect();
    cand.sort_by(|&a, &b| d[b].total_cmp(&d[a]));
    let mut kept: Vec<usize> = Vec::new();
    for c in cand {
        if kept.iter().all(|&k| k.abs_diff(c) >= refractory) {
            kept.push(c);
        }
    }
    if kept.is_empty() {
        return Ok(Vec::new());
    }

    // 2. Upstrokes: slope at least a fraction of the typical upstroke slope.
    let steepest = d[kept[0]];
    let strong: Vec<f64> = kept.iter().map(|&k| d[k]).filter(|&s| s >= 0.5 * steepest).collect();
    let threshold = options.min_slope_fraction * median(&strong);
    let mut up: Vec<usize> = kept.into_iter().filter(|&k| d[k] >= threshold).collect();
    up.sort_unstable();
    if up.len() >= 3 {
        let intervals: Vec<f64> = up.windows(2).map(|w| (w[1] - w[0]) as f64).collect();
        let min_gap = 0.5 * median(&intervals);
        let mut merged: Vec<usize> = Vec::with_capacity(up.len());
        for k in up {
            match merged.last_mut() {
                Some(last) if ((k - *last) as f64) < min_gap => {
                    if d[k] > d[*last] {
                        *last = k;
                    }
                }
                _ => merged.push(k),
            }
        }
        up = merged;
    }

    // 3. Intersecting-tangent foot of each upstroke.
    let typical_interval = if up.len() >= 2 {
        median(&up.windows(2).map(|w| (w[1] - w[0]) as f64).collect::<Vec<_>>())
    } else {
        // One upstroke only: search back as far as a beat at half the highest heart rate could reach.
        2.0 * refractory as f64
    };
    let back = (0.6 * typical_interval).round() as usize;
    // Edges: within about 1/fc of each end the filtered slope reflects the padding, not the data.
    let guard_start = ((0.1 / options.lowpass_hz) / dt).round().max(1.0) as usize;
    let guard_end = (((0.5 / options.lowpass_hz) / dt).round() as usize).min(n - 1);
    let p2 = lowpass(pressure, dt, options.foot_lowpass_hz);
    let d2 = derivative(&p2, dt);
    // The sharper copy can overflow where the smoother one did not (found by the fuzz tests: a NaN vertex).
    if !(p2.iter().all(|v| v.is_finite()) && d2.iter().all(|v| v.is_finite())) {
        return Err(AnalysisError::NotFinite { what: "beat detection (the filtered slope)" });
    }
    let mut feet = Vec::with_capacity(up.len());
    for (j, &k) in up.iter().enumerate() {
        let lo = k.saturating_sub(back).max(if j > 0 { up[j - 1] } else { 0 });
        // lo ≤ k (the previous upstroke is earlier), so the range is never empty; k itself is the fallback.
        let (imin, pmin) = (lo..=k).map(|i| (i, p[i])).min_by(|a, b| a.1.total_cmp(&b.1)).unwrap_or((k, p[k]));
        if imin < guard_start {
            // The minimum is at the start of the record: the record may begin in the middle of this upstroke, and
            // its foot may lie before the first sample. Not an onset.
            continue;
        }
        if !(k..n - guard_end).any(|i| d[i] <= 0.0) {
            // The systolic peak that ends this upstroke is not in the record (or only in its last 0.5/fc, where
            // the filter's mirror flattens the slope): the upstroke may be cut, so its slope maximum is not known.
            continue;
        }
        // The tangent on the sharper copy, at its slope maximum nearest the detected one.
        // At least one sample each side, whatever the refractory period (a coarse record has a short one).
        let half = (refractory / 4).max(1);
        let k2 = (k.saturating_sub(half)..(k + half).min(n - 1)).max_by(|&a, &b| d2[a].total_cmp(&d2[b])).unwrap_or(k);
        let (s, slope) = parabolic_vertex(&d2, k2);
        let level = interp(&p2, s);
        // clamp panics on a NaN bound: s is finite here (finite d2), but a bound that is not is no foot.
        if !(s.is_finite() && s >= imin as f64) {
            continue;
        }
        let foot = (s - (level - pmin) / (slope * dt)).clamp(imin as f64, s);
        if !foot.is_finite() {
            // A zero slope on the sharper copy with the level at the minimum (0/0): no tangent, no foot.
            continue;
        }
        feet.push(Foot { foot_s: foot * dt, max_slope_s: s * dt, max_slope: slope });
    }
    Ok(feet)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::synthetic::{measured, Train, STANDARD};

    /// Every true beat found once, no false beat; returns the onset errors (s).
    fn onset_errors(train: &Train, beats: &Beats) -> Vec<f64> {
        let truth = train.truth_onsets(&STANDARD);
        assert_eq!(beats.onsets_s.len(), truth.len(), "onsets {:?}\ntruth {:?}", beats.onsets_s, truth);
        beats.onsets_s.iter().zip(&truth).map(|(a, b)| a - b).collect()
    }

    #[test]
    fn clean_pulse_train_onsets_are_the_intersecting_tangent_feet() {
        let dt = 1e-3;
        let train = Train::varying(8, 0.8, 0.0);
        let p = measured(&train, &STANDARD, dt, false, 0.0, 1);
        let beats = detect_beats(&p, dt, &BeatOptions::default()).unwrap();
        let err = onset_errors(&train, &beats);
        let max = err.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        // The 10 Hz filter rounds the foot a little; the tangent construction is nearly immune to that.
        eprintln!("MEASURED clean onset error {max}");
        assert!(max < 1.0e-3, "max onset error {max} s: {err:?}");
        for period in &beats.periods_s {
            assert!((period - 0.8).abs() < 1e-6, "period {period}");
        }
        assert!((beats.heart_rate_bpm() - 75.0).abs() < 1e-4);
    }

    #[test]
    fn noisy_drifting_variable_rate_record_finds_every_beat() {
        // 2 % and 5 % of the pulse pressure as white noise, drift of a few mmHg, heart rate ±15 %, three seeds.
        let dt = 1e-3;
        let train = Train::varying(12, 0.8, 0.15);
        let mut worst = 0.0f64;
        let mut sum_sq = 0.0;
        let mut count = 0usize;
        for (noise, seed) in [(0.02, 7), (0.02, 8), (0.02, 9), (0.05, 10)] {
            let p = measured(&train, &STANDARD, dt, true, noise * STANDARD.a, seed);
            let beats = detect_beats(&p, dt, &BeatOptions::default()).unwrap();
            let err = onset_errors(&train, &beats);
            for (i, e) in err.iter().enumerate() {
                worst = worst.max(e.abs());
                sum_sq += e * e;
                count += 1;
                assert!(e.abs() < 4e-3, "noise {noise} seed {seed} beat {i}: onset error {e} s");
            }
            for (i, (p, t)) in beats.periods_s.iter().zip(&train.periods[1..]).enumerate() {
                assert!((p - t).abs() < 8e-3, "noise {noise} beat {i}: period {p} vs {t}");
            }
        }
        let rms = (sum_sq / count as f64).sqrt();
        eprintln!("MEASURED rms {rms} worst {worst}");
        assert!(rms < 2e-3, "rms onset error {rms} s (worst {worst})");
    }

    #[test]
    fn record_starting_mid_upstroke_skips_the_truncated_beat() {
        let dt = 1e-3;
        let train = Train::varying(6, 0.8, 0.0);
        // Start 60 ms into the first beat: its foot (at 25 ms) is not in the record.
        let p: Vec<f64> = train.sample(&STANDARD, dt, 0.060);
        let beats = detect_beats(&p, dt, &BeatOptions::default()).unwrap();
        assert_eq!(beats.onsets_s.len(), 5, "{:?}", beats.onsets_s);
        let first = beats.onsets_s[0] + 0.060;
        assert!((first - (0.8 + STANDARD.foot())).abs() < 1e-3, "first onset {first}");
    }

    #[test]
    fn errors_name_the_problem() {
        let dt = 1e-3;
        assert!(matches!(
            detect_beats(&[1.0; 10], dt, &BeatOptions::default()),
            Err(AnalysisError::TooShort { got: 10, .. })
        ));
        // A flat line and a pure ramp have no upstroke to find.
        let flat = vec![90.0; 3000];
        assert!(matches!(
            detect_beats(&flat, dt, &BeatOptions::default()),
            Err(AnalysisError::NoBeats { found: 0, .. })
        ));
        let mut p = vec![90.0; 3000];
        p[1234] = f64::NAN;
        assert!(matches!(
            detect_beats(&p, dt, &BeatOptions::default()),
            Err(AnalysisError::NonFinite { index: 1234, .. })
        ));
        assert!(matches!(
            detect_beats(&flat, 0.0, &BeatOptions::default()),
            Err(AnalysisError::InvalidParameter { name: "dt", .. })
        ));
        // One upstroke only: one onset is no complete beat.
        let one = measured(&Train::varying(2, 1.2, 0.0), &STANDARD, dt, false, 0.0, 1);
        assert!(matches!(
            detect_beats(&one, dt, &BeatOptions::default()),
            Err(AnalysisError::NoBeats { found: 1, needed: 2, .. })
        ));
    }

    #[test]
    fn coarse_or_overflowing_records_are_errors_not_panics() {
        // A 1 kHz record whose time column was in ms: dt = 1 "s". It used to panic on an empty tangent window.
        let p = measured(&Train::varying(8, 0.8, 0.0), &STANDARD, 1e-3, false, 0.0, 1);
        let e = detect_beats(&p, 1.0, &BeatOptions::default()).unwrap_err();
        assert!(matches!(e, AnalysisError::SamplingTooCoarse { .. }), "{e}");
        assert!(e.to_string().contains("ms must be divided by 1000"), "{e}");
        // Just fine enough (4 samples per 0.3 s refractory period): no panic, whatever it finds.
        let _ = detect_beats(&p, 0.075, &BeatOptions::default());
        // A pulse scaled to near f64::MAX: its slope overflows.
        let huge: Vec<f64> = p.iter().map(|v| v * 1e306).collect();
        assert!(matches!(detect_beats(&huge, 1e-3, &BeatOptions::default()), Err(AnalysisError::NotFinite { .. })));
        // A tiny step makes the refractory period astronomically long in samples: too short, not an overflow.
        assert!(matches!(detect_beats(&p, 1e-300, &BeatOptions::default()), Err(AnalysisError::TooShort { .. })));
    }
}
