//! Wave separation by Li's time-domain method (thesis Section 3.2.2, equations (3.2.7)–(3.2.12); Li 1986):
//! the pressure and flow measured at one site split into a forward (away from the heart) and a backward
//! (reflected) wave.
//!
//! With the characteristic impedance Z0 = P₊/Q₊ (3.2.7), P = P₊ + P₋ (3.2.8), Q = Q₊ + Q₋ (3.2.9), and a
//! backward wave travelling with P₋ = −Z0 Q₋:
//!
//! - P₊ = (P + Z0 Q)/2 (3.2.11), P₋ = (P − Z0 Q)/2;
//! - Q₊ = (Q + P/Z0)/2, Q₋ = (Q − P/Z0)/2 (so that Q₊ = P₊/Z0 and Q₋ = −P₋/Z0).
//!
//! The signals are split as given: the mean pressure and flow are shared between the two waves (the thesis's
//! Figures 3.21–3.22 show it so); the reflection magnitude is offset-free.
//!
//! **Z0 from the early-systolic upstroke** (3.2.12): Z0 = ΔP/ΔQ while only the forward wave is present, before
//! the reflections return. The window of each beat runs from its pressure foot (the intersecting-tangent onset of
//! [`super::beats`]) to the first sample at which the pressure (low-pass copy of the beat detector) has risen by
//! [`SeparationOptions::upstroke_fraction`] (default 0.5) of the beat's pulse pressure. Within it, Z0 is the
//! least-squares slope of P against Q over every sample (the two-point ΔP/ΔQ of (3.2.12), made robust to noise),
//! both low-passed at [`BeatOptions::foot_lowpass_hz`] (default 20 Hz) so that noise in Q does not bias the slope.
//! The record's Z0 is the median over beats. The assumption is that no reflection arrives during the first half of
//! the upstroke: true at the aortic root where the nearest large reflections (the terminals) are 0.1 s or more
//! away in round trip; for an older, stiffer tree, or at a peripheral site, take a smaller fraction or give Z0.
//!
//! **Reflection magnitude** of a beat: (max P₋ − min P₋)/(max P₊ − min P₊) over the beat, the ratio of the backward
//! to the forward pulse amplitude (the Γ = P_r/P_f of (3.2.10)), read on the waves low-passed at 20 Hz; the
//! record's is the mean over beats. The waves returned are not filtered.
//!
//! Units are the caller's: mmHg and ml/s give Z0 in PRU (mmHg·s/ml).

use super::beats::{detect_beats, BeatOptions, Beats};
use super::signal::{lowpass, median};
use super::{check_dt, check_onsets, check_signal, AnalysisError};

/// Tuning of the separation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeparationOptions {
    /// Beat detection on the pressure.
    pub beats: BeatOptions,
    /// The Z0 window ends when the pressure has risen by this fraction of the pulse pressure. Default 0.5.
    pub upstroke_fraction: f64,
    /// A known characteristic impedance: skip the estimate (pressure unit · s / volume unit).
    pub z0: Option<f64>,
}

impl Default for SeparationOptions {
    fn default() -> Self {
        SeparationOptions { beats: BeatOptions::default(), upstroke_fraction: 0.5, z0: None }
    }
}

/// Forward and backward waves of a record.
#[derive(Debug, Clone, PartialEq)]
pub struct Separation {
    /// The characteristic impedance used.
    pub z0: f64,
    /// Z0 estimated on each beat (empty when Z0 was given).
    pub z0_per_beat: Vec<f64>,
    /// Forward pressure P₊ = (P + Z0 Q)/2, one per sample.
    pub p_forward: Vec<f64>,
    /// Backward pressure P₋ = (P − Z0 Q)/2.
    pub p_backward: Vec<f64>,
    /// Forward flow Q₊ = (Q + P/Z0)/2.
    pub q_forward: Vec<f64>,
    /// Backward flow Q₋ = (Q − P/Z0)/2.
    pub q_backward: Vec<f64>,
    /// Backward over forward pulse amplitude of each complete beat.
    pub reflection_per_beat: Vec<f64>,
    /// The mean of `reflection_per_beat`.
    pub reflection_magnitude: f64,
    /// The beats found on the pressure.
    pub beats: Beats,
}

/// The algebra of (3.2.11) and its companions: (P₊, P₋, Q₊, Q₋) for a given Z0.
pub fn split(pressure: &[f64], flow: &[f64], z0: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let pf = pressure.iter().zip(flow).map(|(p, q)| 0.5 * (p + z0 * q)).collect();
    let pb = pressure.iter().zip(flow).map(|(p, q)| 0.5 * (p - z0 * q)).collect();
    let qf = pressure.iter().zip(flow).map(|(p, q)| 0.5 * (q + p / z0)).collect();
    let qb = pressure.iter().zip(flow).map(|(p, q)| 0.5 * (q - p / z0)).collect();
    (pf, pb, qf, qb)
}

/// Z0 of each beat from the early-systolic upstroke (module doc), given the beats found on the pressure.
///
/// Errors: [`AnalysisError::NoFlowUpstroke`] when the flow does not rise with the pressure in a beat's window.
pub fn characteristic_impedance(
    pressure: &[f64],
    flow: &[f64],
    dt: f64,
    beats: &Beats,
    options: &SeparationOptions,
) -> Result<Vec<f64>, AnalysisError> {
    check_inputs(pressure, flow, dt)?;
    // Beats may come from elsewhere: onsets out of order or outside the record would index past its ends.
    check_onsets("wave separation", &beats.onsets_s, pressure.len(), dt)?;
    let f = options.upstroke_fraction;
    if !(f > 0.0 && f <= 1.0) {
        return Err(AnalysisError::InvalidParameter {
            name: "upstroke_fraction",
            value: f,
            reason: "must lie in (0, 1] (a fraction of the pulse pressure)",
        });
    }
    let smooth = lowpass(pressure, dt, options.beats.lowpass_hz);
    // The regression runs on low-passed copies: noise in Q would bias a least-squares slope low by
    // var(noise)/var(Q) (2 % noise: −3 %), and filtering both signals alike keeps their linear relation.
    let sharp_p = lowpass(pressure, dt, options.beats.foot_lowpass_hz);
    let sharp_q = lowpass(flow, dt, options.beats.foot_lowpass_hz);
    let last = pressure.len() - 1;
    let flow_scale = flow.iter().fold(0.0f64, |m, q| m.max(q.abs()));
    let mut z0 = Vec::with_capacity(beats.count());
    for (beat, w) in beats.onsets_s.windows(2).enumerate() {
        let (ia, ib) = (((w[0] / dt).floor() as usize).min(last), ((w[1] / dt).floor() as usize).min(last));
        let foot = smooth[ia];
        let peak = smooth[ia..=ib].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let level = foot + f * (peak - foot);
        let end = (ia..=ib).find(|&i| smooth[i] >= level).unwrap_or(ib);
        let (p, q) = (&sharp_p[ia..=end], &sharp_q[ia..=end]);
        let m = p.len() as f64;
        let (pm, qm) = (p.iter().sum::<f64>() / m, q.iter().sum::<f64>() / m);
        let sqq: f64 = q.iter().map(|q| (q - qm) * (q - qm)).sum();
        let spq: f64 = p.iter().zip(q).map(|(p, q)| (p - pm) * (q - qm)).sum();
        let slope = spq / sqq;
        // A flow that does not change in the window (beyond round-off of the record's flow scale) has no slope.
        let still = (sqq / m).sqrt() <= 1e-9 * flow_scale;
        if p.len() < 3 || still || !(slope.is_finite() && slope > 0.0) {
            return Err(AnalysisError::NoFlowUpstroke { beat, onset_s: w[0] });
        }
        z0.push(slope);
    }
    Ok(z0)
}

/// Detect the beats on the pressure, estimate Z0 (unless given) and split both signals into forward and backward
/// waves.
///
/// Errors: those of [`detect_beats`], [`AnalysisError::LengthMismatch`], [`AnalysisError::NoFlowUpstroke`],
/// [`AnalysisError::InvalidParameter`] (a given Z0 ≤ 0, or the upstroke fraction).
pub fn separate(
    pressure: &[f64],
    flow: &[f64],
    dt: f64,
    options: &SeparationOptions,
) -> Result<Separation, AnalysisError> {
    check_inputs(pressure, flow, dt)?;
    let beats = detect_beats(pressure, dt, &options.beats)?;
    let (z0, z0_per_beat) = match options.z0 {
        Some(z) if z.is_finite() && z > 0.0 => (z, Vec::new()),
        Some(z) => {
            return Err(AnalysisError::InvalidParameter {
                name: "z0",
                value: z,
                reason: "the characteristic impedance must be > 0",
            })
        }
        None => {
            let per_beat = characteristic_impedance(pressure, flow, dt, &beats, options)?;
            (median(&per_beat), per_beat)
        }
    };
    let (p_forward, p_backward, q_forward, q_backward) = split(pressure, flow, z0);
    let last = pressure.len() - 1;
    let amplitude = |x: &[f64]| {
        let (lo, hi) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
        hi - lo
    };
    // Amplitudes on low-passed copies: max − min of a noisy trace is biased up by a few noise deviations.
    let (pf_smooth, pb_smooth) = (
        lowpass(&p_forward, dt, options.beats.foot_lowpass_hz),
        lowpass(&p_backward, dt, options.beats.foot_lowpass_hz),
    );
    let reflection_per_beat: Vec<f64> = beats
        .onsets_s
        .windows(2)
        .map(|w| {
            let (ia, ib) = (((w[0] / dt).round() as usize).min(last), ((w[1] / dt).round() as usize).min(last));
            amplitude(&pb_smooth[ia..=ib]) / amplitude(&pf_smooth[ia..=ib])
        })
        .collect();
    let reflection_magnitude = reflection_per_beat.iter().sum::<f64>() / reflection_per_beat.len() as f64;
    // A forward wave without amplitude (0/0), or values so large that P ± Z0·Q overflows: no result.
    let finite = |x: &[f64]| x.iter().all(|v| v.is_finite());
    if !(reflection_magnitude.is_finite()
        && finite(&p_forward)
        && finite(&p_backward)
        && finite(&q_forward)
        && finite(&q_backward))
    {
        return Err(AnalysisError::NotFinite { what: "wave separation" });
    }
    Ok(Separation {
        z0,
        z0_per_beat,
        p_forward,
        p_backward,
        q_forward,
        q_backward,
        reflection_per_beat,
        reflection_magnitude,
        beats,
    })
}

fn check_inputs(pressure: &[f64], flow: &[f64], dt: f64) -> Result<(), AnalysisError> {
    check_dt(dt)?;
    if pressure.len() != flow.len() {
        return Err(AnalysisError::LengthMismatch { what: "wave separation", a: pressure.len(), b: flow.len() });
    }
    check_signal("wave separation (pressure)", pressure, 16)?;
    check_signal("wave separation (flow)", flow, 16)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::synthetic::Noise;
    use std::f64::consts::PI;

    const Z0: f64 = 0.06; // PRU
    const GAMMA: f64 = 0.45;
    const DELAY: f64 = 0.12; // s: the reflection returns after the first half of the upstroke (at 78 ms)

    /// A forward pressure wave (45 mmHg + a 30 mmHg raised-cosine bump of 0.3 s in each 0.8 s beat) and its
    /// reflection, 0.45 times as large and 120 ms later, riding on 40 mmHg. Returns P, Q, P₊, P₋.
    fn waves(n: usize, dt: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let bump = |t: f64| {
            let tau = (t - 0.35).rem_euclid(0.8);
            if tau < 0.3 {
                30.0 * 0.5 * (1.0 - (2.0 * PI * tau / 0.3).cos())
            } else {
                0.0
            }
        };
        let pf: Vec<f64> = (0..n).map(|i| 45.0 + bump(i as f64 * dt)).collect();
        let pb: Vec<f64> = (0..n).map(|i| 40.0 + GAMMA * bump(i as f64 * dt - DELAY)).collect();
        let p = pf.iter().zip(&pb).map(|(f, b)| f + b).collect();
        let q = pf.iter().zip(&pb).map(|(f, b)| (f - b) / Z0).collect();
        (p, q, pf, pb)
    }

    #[test]
    fn known_forward_and_backward_waves_are_recovered() {
        let dt = 1e-3;
        let n = 8000;
        let (p, q, pf, pb) = waves(n, dt);
        // The algebra with the true Z0 gives the waves back to round-off.
        let err = |a: &[f64], b: &[f64]| a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        let (xf, xb, yf, yb) = split(&p, &q, Z0);
        let qf: Vec<f64> = pf.iter().map(|x| x / Z0).collect();
        let qb: Vec<f64> = pb.iter().map(|x| -x / Z0).collect();
        assert!(err(&xf, &pf) < 1e-12 && err(&xb, &pb) < 1e-12, "P± {} {}", err(&xf, &pf), err(&xb, &pb));
        assert!(err(&yf, &qf) < 1e-10 && err(&yb, &qb) < 1e-10, "Q± {} {}", err(&yf, &qf), err(&yb, &qb));

        let s = separate(&p, &q, dt, &SeparationOptions::default()).unwrap();
        assert!(s.beats.count() >= 8, "{} beats", s.beats.count());
        // Before the reflection returns, P and Q are exactly proportional, so a raw regression would give Z0 to
        // round-off; the 20 Hz copies it runs on reach about 4 filter time constants ahead, into the reflection
        // that starts 42 ms after the window: 2e-4.
        let (e_pf, e_pb) = (err(&s.p_forward, &pf), err(&s.p_backward, &pb));
        eprintln!(
            "MEASURED separation, clean: Z0 relative error {:.1e}, P+ {e_pf:.1e} mmHg, P- {e_pb:.1e} mmHg, Γ {:.1e}",
            (s.z0 / Z0 - 1.0).abs(),
            (s.reflection_magnitude - GAMMA).abs()
        );
        assert!((s.z0 / Z0 - 1.0).abs() < 5e-4, "Z0 {}", s.z0);
        assert!(e_pf < 0.01 && e_pb < 0.01, "P+ error {e_pf}, P- error {e_pb} mmHg");
        assert!((s.reflection_magnitude - GAMMA).abs() < 1e-3, "Γ {}", s.reflection_magnitude);
    }

    #[test]
    fn noisy_signals_give_z0_and_reflection_within_a_few_percent() {
        let dt = 1e-3;
        let n = 8000;
        let (p, q, pf, _) = waves(n, dt);
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        for seed in [31, 32, 33] {
            // 2 % of each signal's pulse amplitude as white noise.
            let mut noise = Noise::new(seed);
            let q_amp =
                q.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v)) - q.iter().fold(f64::INFINITY, |m, v| m.min(*v));
            let pn: Vec<f64> = p.iter().map(|x| x + 0.02 * 36.0 * noise.gauss()).collect();
            let qn: Vec<f64> = q.iter().map(|x| x + 0.02 * q_amp * noise.gauss()).collect();
            let s = separate(&pn, &qn, dt, &SeparationOptions::default()).unwrap();
            let rms = (s.p_forward.iter().zip(&pf).map(|(a, b)| (a - b) * (a - b)).sum::<f64>() / n as f64).sqrt();
            worst.0 = worst.0.max((s.z0 / Z0 - 1.0).abs());
            worst.1 = worst.1.max((s.reflection_magnitude - GAMMA).abs());
            worst.2 = worst.2.max(rms / 30.0);
        }
        eprintln!(
            "MEASURED separation, 2 % noise: Z0 relative error {:.2e}, Γ absolute error {:.2e}, P+ rms error / \
             amplitude {:.2e}",
            worst.0, worst.1, worst.2
        );
        assert!(worst.0 < 0.02, "Z0 relative error {}", worst.0);
        assert!(worst.1 < 0.015, "Γ error {}", worst.1);
        assert!(worst.2 < 0.02, "P+ rms error / amplitude {}", worst.2);
    }

    #[test]
    fn a_given_z0_is_used_and_flow_without_upstroke_is_refused() {
        let dt = 1e-3;
        let (p, q, _, _) = waves(4000, dt);
        let s = separate(&p, &q, dt, &SeparationOptions { z0: Some(0.1), ..SeparationOptions::default() }).unwrap();
        assert_eq!(s.z0, 0.1);
        assert!(s.z0_per_beat.is_empty());
        // A constant flow: no ΔQ during the upstroke.
        let flat = vec![80.0; p.len()];
        assert!(matches!(
            separate(&p, &flat, dt, &SeparationOptions::default()),
            Err(AnalysisError::NoFlowUpstroke { beat: 0, .. })
        ));
        assert!(matches!(
            separate(&p, &q, dt, &SeparationOptions { z0: Some(-1.0), ..SeparationOptions::default() }),
            Err(AnalysisError::InvalidParameter { name: "z0", .. })
        ));
        assert!(matches!(
            separate(&p, &q[1..], dt, &SeparationOptions::default()),
            Err(AnalysisError::LengthMismatch { .. })
        ));
    }
}
