//! The shape of a beat beyond the scalar features of Figure 4.1, and the features of a velocity beat (Doppler),
//! for the estimator's extra observables (issue #16).
//!
//! **Harmonic shape** ([`BeatShape`]): the DFT of one beat over its own samples (one period, taken as periodic),
//! H_k = Σ_j p_j e^{−2πi jk/n}, and for k = 2, 3, 4 the harmonic relative to the first,
//! c_k = (H_k / |H_1|) · (conj(H_1)/|H_1|)^k = (|H_k|/|H_1|) e^{i(φ_k − kφ_1)}. Its modulus is the amplitude
//! relative to the first harmonic and its argument the phase relative to the first's, both independent of where
//! the beat starts (a delay τ turns φ_k into φ_k − kωτ) and of the pressure's scale and offset: dimensionless
//! under (4.3.1)–(4.3.5). The phase itself wraps at ±π (a sawtooth-like pulse has φ_3 − 3φ_1 = π, right at the
//! wrap), so the estimator reads c_k's real and imaginary parts instead, which are continuous; see
//! `estimate::inversion::Feature` for the offset that keeps them away from 0 in the relative misfit (5.1).
//! Over several measured beats c_k is averaged beat by beat (onset to onset).
//!
//! **Velocity** ([`VelocityFeatures`]): over one beat from its onset (the foot of the velocity upstroke, found by
//! the pressure pulse's own intersecting-tangent method of [`crate::analysis::beats`], which needs only a sharp
//! upstroke), the peak systolic velocity, the mean velocity (the velocity–time integral over the period, divided
//! by the period) and the time from the onset to the peak. Units are the caller's (cm/s at the CLI); velocities
//! scale as c0 under (4.3.1)–(4.3.5), times as L/c0.

use super::beats::{detect_beats, BeatOptions, Beats};
use super::signal::repeat_period;
use super::{check_dt, check_signal, AnalysisError};
use std::f64::consts::PI;

/// Harmonics 2–4 of a beat relative to the first (module doc): `(re, im)` of c_k for k = 2, 3, 4.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BeatShape {
    pub relative_harmonics: [(f64, f64); 3],
}

impl BeatShape {
    /// |c_k| = |H_k|/|H_1|, k in 2..=4.
    pub fn amplitude(&self, k: usize) -> f64 {
        let (re, im) = self.relative_harmonics[k - 2];
        re.hypot(im)
    }

    /// arg c_k = φ_k − kφ_1 in (−π, π], k in 2..=4.
    pub fn phase(&self, k: usize) -> f64 {
        let (re, im) = self.relative_harmonics[k - 2];
        im.atan2(re)
    }
}

fn dft(x: &[f64], k: usize) -> (f64, f64) {
    let n = x.len() as f64;
    x.iter().enumerate().fold((0.0, 0.0), |(re, im), (j, v)| {
        let a = -2.0 * PI * (j * k) as f64 / n;
        (re + v * a.cos(), im + v * a.sin())
    })
}

/// The shape of one period of a beat (`one_beat` holds exactly one period, wherever it starts). Errors: fewer than
/// 16 samples, a non-finite sample, or no first harmonic (a constant signal).
pub fn beat_shape(one_beat: &[f64]) -> Result<BeatShape, AnalysisError> {
    check_signal("beat shape", one_beat, 16)?;
    let (r1, i1) = dft(one_beat, 1);
    let a1 = r1.hypot(i1);
    if !(a1.is_finite() && a1 > 1e-12 * one_beat.iter().fold(0.0f64, |m, v| m.max(v.abs())) * one_beat.len() as f64) {
        return Err(AnalysisError::InvalidParameter {
            name: "first harmonic amplitude",
            value: a1,
            reason: "the beat has no first harmonic (a constant signal): its shape is undefined",
        });
    }
    // unit = conj(H_1)/|H_1|; c_k = H_k · unit^k / |H_1|.
    let (ur, ui) = (r1 / a1, -i1 / a1);
    let mut out = [(0.0, 0.0); 3];
    for (slot, k) in out.iter_mut().zip(2..=4usize) {
        let (hr, hi) = dft(one_beat, k);
        let angle = k as f64 * ui.atan2(ur);
        let (cr, ci) = (angle.cos(), angle.sin());
        *slot = ((hr * cr - hi * ci) / a1, (hr * ci + hi * cr) / a1);
    }
    Ok(BeatShape { relative_harmonics: out })
}

/// The samples of each complete beat of `beats` in a record sampled every `dt` (onset to the sample before the
/// next onset), skipping beats of fewer than 16 samples.
fn beat_segments<'a>(signal: &'a [f64], dt: f64, beats: &'a Beats) -> impl Iterator<Item = &'a [f64]> + 'a {
    beats.onsets_s.windows(2).filter_map(move |w| {
        let a = ((w[0] / dt).round() as usize).min(signal.len());
        let b = ((w[1] / dt).round() as usize).min(signal.len());
        (b >= a + 16).then(|| &signal[a..b])
    })
}

/// The mean shape over the complete beats of a measured record (c_k averaged beat by beat).
pub fn shape_of_beats(signal: &[f64], dt: f64, beats: &Beats) -> Result<BeatShape, AnalysisError> {
    check_dt(dt)?;
    let shapes: Vec<BeatShape> = beat_segments(signal, dt, beats).map(beat_shape).collect::<Result<_, _>>()?;
    if shapes.is_empty() {
        return Err(AnalysisError::NoBeats { what: "beat shape", found: beats.onsets_s.len(), needed: 2 });
    }
    let n = shapes.len() as f64;
    let mut mean = [(0.0, 0.0); 3];
    for s in &shapes {
        for (m, c) in mean.iter_mut().zip(s.relative_harmonics) {
            m.0 += c.0 / n;
            m.1 += c.1 / n;
        }
    }
    Ok(BeatShape { relative_harmonics: mean })
}

/// The velocity features of one beat (module doc), in the signal's units.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VelocityFeatures {
    /// Peak systolic velocity.
    pub peak: f64,
    /// Mean velocity over the beat: the velocity–time integral divided by the period.
    pub mean: f64,
    /// From the onset of the velocity upstroke to the peak (s).
    pub time_to_peak_s: f64,
    /// Onset to onset (s).
    pub period_s: f64,
}

/// The features of one beat `segment` starting at its onset, sampled every `dt` (trapezoidal integral; the period
/// is the segment's length).
pub fn velocity_of_beat(segment: &[f64], dt: f64) -> Result<VelocityFeatures, AnalysisError> {
    check_dt(dt)?;
    check_signal("velocity beat", segment, 16)?;
    let n = segment.len();
    let period_s = n as f64 * dt;
    // The beat is periodic: the interval from its last sample back to the next beat's first belongs to it too.
    let integral: f64 = (0..n).map(|j| 0.5 * (segment[j] + segment[(j + 1) % n]) * dt).sum();
    let (k, peak) =
        segment.iter().copied().enumerate().fold((0, f64::NEG_INFINITY), |b, (j, v)| if v > b.1 { (j, v) } else { b });
    Ok(VelocityFeatures { peak, mean: integral / period_s, time_to_peak_s: k as f64 * dt, period_s })
}

fn mean_velocity_features(all: &[VelocityFeatures]) -> VelocityFeatures {
    let n = all.len() as f64;
    let m = |f: fn(&VelocityFeatures) -> f64| all.iter().map(f).sum::<f64>() / n;
    VelocityFeatures {
        peak: m(|v| v.peak),
        mean: m(|v| v.mean),
        time_to_peak_s: m(|v| v.time_to_peak_s),
        period_s: m(|v| v.period_s),
    }
}

/// The velocity features of a measured record, averaged over its complete beats (onsets by
/// [`detect_beats`] on the velocity itself), and the beats.
pub fn velocity_features(
    velocity: &[f64],
    dt: f64,
    options: &BeatOptions,
) -> Result<(VelocityFeatures, Beats), AnalysisError> {
    let beats = detect_beats(velocity, dt, options)?;
    let all: Vec<VelocityFeatures> =
        beat_segments(velocity, dt, &beats).map(|s| velocity_of_beat(s, dt)).collect::<Result<_, _>>()?;
    if all.is_empty() {
        return Err(AnalysisError::NoBeats { what: "velocity features", found: beats.onsets_s.len(), needed: 2 });
    }
    Ok((mean_velocity_features(&all), beats))
}

/// The velocity features of one period of a periodic velocity (a simulated steady beat), wherever it starts: as
/// [`crate::analysis::features::periodic_features`], the period is repeated four times and the beat whose onset
/// falls in the second copy is read.
pub fn periodic_velocity_features(
    one_period: &[f64],
    dt: f64,
    options: &BeatOptions,
) -> Result<VelocityFeatures, AnalysisError> {
    check_signal("periodic velocity features", one_period, 16)?;
    let n = one_period.len();
    let tiled = repeat_period(one_period, 4);
    let beats = detect_beats(&tiled, dt, options)?;
    let second = (n as f64 * dt, 2.0 * n as f64 * dt);
    let onset = beats
        .onsets_s
        .iter()
        .copied()
        .find(|&t| t >= second.0 && t < second.1)
        .ok_or(AnalysisError::NoBeats { what: "periodic velocity features", found: 0, needed: 2 })?;
    let a = (onset / dt).round() as usize;
    velocity_of_beat(&tiled[a..a + n], dt)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pulse(t: f64, period: f64) -> f64 {
        // A sharp upstroke and a slow decay, plus a small reflected wave.
        let x = (t / period).rem_euclid(1.0);
        80.0 + 40.0 * (x / 0.1).min(1.0) * (-(x - 0.1).max(0.0) * 5.0).exp() + 5.0 * (2.0 * PI * 3.0 * x).sin()
    }

    #[test]
    fn the_shape_is_independent_of_where_the_beat_starts_and_of_scale_and_offset() {
        let n = 400;
        let one: Vec<f64> = (0..n).map(|j| pulse(j as f64 / n as f64, 1.0)).collect();
        let s = beat_shape(&one).unwrap();
        for shift in [37, 150, 333] {
            let moved: Vec<f64> = (0..n).map(|j| 3.0 * one[(j + shift) % n] - 20.0).collect();
            let m = beat_shape(&moved).unwrap();
            for k in 0..3 {
                let (a, b) = (s.relative_harmonics[k], m.relative_harmonics[k]);
                assert!(
                    (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9,
                    "shift {shift}, k {}: {a:?} {b:?}",
                    k + 2
                );
            }
        }
        // A pure second harmonic at twice the first's amplitude, in phase: c_2 = 2.
        let two: Vec<f64> = (0..n)
            .map(|j| {
                let x = 2.0 * PI * j as f64 / n as f64;
                x.cos() + 2.0 * (2.0 * x).cos()
            })
            .collect();
        let c = beat_shape(&two).unwrap();
        assert!((c.amplitude(2) - 2.0).abs() < 1e-9 && c.phase(2).abs() < 1e-9, "{c:?}");
        assert!(c.amplitude(3) < 1e-9);
        assert!(beat_shape(&[5.0; 32]).is_err());
    }

    #[test]
    fn measured_beats_give_the_periodic_beats_shape_and_velocity() {
        let dt = 2e-3;
        let period = 0.8;
        let record: Vec<f64> = (0..2500).map(|j| pulse(j as f64 * dt, period)).collect();
        let beats = detect_beats(&record, dt, &BeatOptions::default()).unwrap();
        let one: Vec<f64> = (0..400).map(|j| pulse(j as f64 * dt, period)).collect();
        let (a, b) = (shape_of_beats(&record, dt, &beats).unwrap(), beat_shape(&one).unwrap());
        for k in 2..=4 {
            assert!((a.amplitude(k) - b.amplitude(k)).abs() < 0.02, "k {k}: {a:?} {b:?}");
        }
        // Velocity: the same pulse read as cm/s; mean = VTI / period.
        let (v, _) = velocity_features(&record, dt, &BeatOptions::default()).unwrap();
        let p = periodic_velocity_features(&one, dt, &BeatOptions::default()).unwrap();
        let exact_mean = one.iter().sum::<f64>() / one.len() as f64;
        assert!((p.mean - exact_mean).abs() < 1e-9, "{p:?} vs {exact_mean}");
        assert!((v.mean - p.mean).abs() < 0.5 && (v.peak - p.peak).abs() < 0.5, "{v:?} {p:?}");
        assert!(
            (v.period_s - period).abs() < 0.01 && (p.time_to_peak_s - v.time_to_peak_s).abs() < 0.01,
            "{v:?} {p:?}"
        );
        assert!(p.time_to_peak_s > 0.05 && p.time_to_peak_s < 0.15, "{p:?}");
    }

    #[test]
    fn a_sum_of_harmonics_gives_the_analytic_c_k_whatever_its_delay_scale_and_offset() {
        // p(θ) = Σ a_k cos(kθ + φ_k): c_k = (a_k/a_1) e^{i(φ_k − kφ_1)}.
        let (a, phi) = ([2.0, 0.9, 0.5, 0.2], [0.3, -1.1, 2.5, 0.7]);
        let n = 256;
        let beat = |delay: f64, scale: f64, offset: f64| -> Vec<f64> {
            (0..n)
                .map(|j| {
                    let theta = 2.0 * PI * (j as f64 / n as f64 - delay);
                    offset + scale * (0..4).map(|k| a[k] * ((k + 1) as f64 * theta + phi[k]).cos()).sum::<f64>()
                })
                .collect()
        };
        for (delay, scale, offset) in [(0.0, 1.0, 0.0), (0.137, 1.0, 0.0), (0.61, 40.0, 90.0), (0.25, 0.01, -3.0)] {
            let c = beat_shape(&beat(delay, scale, offset)).unwrap();
            for k in 2..=4usize {
                let ratio = a[k - 1] / a[0];
                let angle = phi[k - 1] - k as f64 * phi[0];
                let (re, im) = c.relative_harmonics[k - 2];
                assert!(
                    (re - ratio * angle.cos()).abs() < 1e-9 && (im - ratio * angle.sin()).abs() < 1e-9,
                    "delay {delay}, k {k}: ({re}, {im}) vs |c| {ratio}, arg {angle}"
                );
                assert!((c.amplitude(k) - ratio).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn a_half_sine_velocity_beat_has_the_analytic_peak_mean_and_time_to_peak() {
        // v = V sin(πt/T_s) over systole T_s, 0 in diastole: peak V at T_s/2, mean (2/π) V T_s / T.
        let (v_peak, systole, period, dt): (f64, f64, f64, f64) = (80.0, 0.3, 0.8, 1e-3);
        let n = (period / dt).round() as usize;
        let one: Vec<f64> = (0..n)
            .map(|j| {
                let t = j as f64 * dt;
                if t < systole {
                    v_peak * (PI * t / systole).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let check = |f: &VelocityFeatures, what: &str| {
            assert!((f.peak - v_peak).abs() < 1e-3 * v_peak, "{what}: {f:?}");
            let mean = 2.0 / PI * v_peak * systole / period;
            assert!((f.mean - mean).abs() < 1e-4 * mean, "{what}: {f:?} vs mean {mean}");
            assert!((f.time_to_peak_s - systole / 2.0).abs() <= 1.5 * dt, "{what}: {f:?}");
            assert!((f.period_s - period).abs() < 1e-9, "{what}: {f:?}");
        };
        check(&velocity_of_beat(&one, dt).unwrap(), "from its onset");
        // The periodic reading finds the onset itself, wherever the period starts.
        let rotated: Vec<f64> = (0..n).map(|j| one[(j + 317) % n]).collect();
        check(&periodic_velocity_features(&rotated, dt, &BeatOptions::default()).unwrap(), "periodic");
        assert!(velocity_of_beat(&one[..10], dt).is_err());
        assert!(velocity_of_beat(&one, 0.0).is_err());
    }
}
