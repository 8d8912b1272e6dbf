//! Input impedance: Z(f) = P(f) / Q(f) at the harmonics of the heart rate, from pressure and flow recorded at one
//! site (thesis Section 3.2.3, Figures 3.23–3.25).
//!
//! The modulus is |P_h| / |Q_h| and the phase φ(P_h) − φ(Q_h), wrapped to (−π, π]: positive where pressure leads
//! flow (the thesis's sign convention). At 0 Hz, Z(0) = mean P / mean Q, the peripheral resistance seen from the
//! site. The spectra come from one real FFT over an integer number of whole beats, so that harmonic h of the heart
//! rate falls exactly on bin h × beats and a periodic signal leaks nothing into neighbouring bins: for a periodic
//! signal the result is exact to round-off. With beat-to-beat variation of the heart rate, the record (onset of
//! the first beat to onset of the last) is still a whole number of beats and the bins are the harmonics of the mean
//! heart rate.
//!
//! Units are the caller's: mmHg and ml/s give PRU (mmHg·s/ml); dyn/cm² and cm³/s give dyn·s/cm⁵. Frequencies are
//! in Hz (`dt` in s).
//!
//! Plan once, run many: [`ImpedanceAnalyzer`] owns the FFT plan and its buffers for one record length, so that a
//! library of simulated beats of equal length is analysed without re-planning or allocating spectra.

use std::f64::consts::PI;
use std::sync::Arc;

use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};

use super::{check_dt, check_signal, AnalysisError};

/// Impedance at one harmonic of the heart rate.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Harmonic {
    /// Harmonic number: 0 is the mean, 1 the heart rate.
    pub harmonic: usize,
    /// Frequency (Hz).
    pub frequency_hz: f64,
    /// |Z| = |P_h| / |Q_h| (pressure unit · s / volume unit; PRU for mmHg and ml/s).
    pub modulus: f64,
    /// φ(P_h) − φ(Q_h) in radians, in (−π, π]; positive where pressure leads flow. 0 (or π for a negative mean
    /// flow) at 0 Hz.
    pub phase_rad: f64,
    /// Amplitude of the pressure harmonic (one-sided: the cosine's amplitude; the mean at h = 0).
    pub pressure_amplitude: f64,
    /// Amplitude of the flow harmonic. Where it is small against the fundamental's, the modulus is noise.
    pub flow_amplitude: f64,
}

/// The input impedance at the mean and the first harmonics.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ImpedanceSpectrum {
    /// The heart rate's frequency, beats / record duration (Hz).
    pub fundamental_hz: f64,
    /// Harmonics 0, 1, …, in order.
    pub harmonics: Vec<Harmonic>,
}

/// An FFT plan and its buffers for records of one length.
pub struct ImpedanceAnalyzer {
    fft: Arc<dyn RealToComplex<f64>>,
    input: Vec<f64>,
    pressure: Vec<Complex<f64>>,
    flow: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

impl std::fmt::Debug for ImpedanceAnalyzer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImpedanceAnalyzer").field("len", &self.len()).finish()
    }
}

impl ImpedanceAnalyzer {
    /// Plan the FFT for records of `len` samples (any length; at least 4).
    pub fn new(len: usize) -> Result<ImpedanceAnalyzer, AnalysisError> {
        if len < 4 {
            return Err(AnalysisError::TooShort { what: "impedance", got: len, needed: 4 });
        }
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(len);
        Ok(ImpedanceAnalyzer {
            input: fft.make_input_vec(),
            pressure: fft.make_output_vec(),
            flow: fft.make_output_vec(),
            scratch: fft.make_scratch_vec(),
            fft,
        })
    }

    /// The record length this plan is for.
    pub fn len(&self) -> usize {
        self.input.len()
    }

    /// Always false: a plan is for at least 4 samples.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The impedance of a record of `beats` whole beats sampled every `dt` s, at harmonics 0 to `harmonics` of
    /// the heart rate (fewer if the Nyquist frequency comes first).
    ///
    /// Errors: [`AnalysisError::LengthMismatch`] (pressure, flow and plan differ in length),
    /// [`AnalysisError::NonFinite`], [`AnalysisError::InvalidParameter`] (`dt`, `beats` = 0),
    /// [`AnalysisError::ZeroMeanFlow`].
    pub fn analyze(
        &mut self,
        pressure: &[f64],
        flow: &[f64],
        dt: f64,
        beats: usize,
        harmonics: usize,
    ) -> Result<ImpedanceSpectrum, AnalysisError> {
        let n = self.len();
        for (what, x) in [("impedance (pressure)", pressure), ("impedance (flow)", flow)] {
            if x.len() != n {
                return Err(AnalysisError::LengthMismatch { what, a: x.len(), b: n });
            }
            check_signal(what, x, 4)?;
        }
        check_dt(dt)?;
        if beats == 0 {
            return Err(AnalysisError::InvalidParameter {
                name: "beats",
                value: 0.0,
                reason: "the record must hold at least one whole beat",
            });
        }
        let mean_flow = flow.iter().sum::<f64>() / n as f64;
        let scale = flow.iter().fold(0.0f64, |m, q| m.max(q.abs()));
        // NaN-safe: a mean that is not clearly above round-off of the flow's scale is zero.
        if mean_flow.abs().partial_cmp(&(1e-12 * scale)) != Some(std::cmp::Ordering::Greater) {
            return Err(AnalysisError::ZeroMeanFlow { mean_flow });
        }

        for (x, out) in [(pressure, &mut self.pressure), (flow, &mut self.flow)] {
            self.input.copy_from_slice(x);
            self.fft
                .process_with_scratch(&mut self.input, out, &mut self.scratch)
                .expect("buffers are sized by the plan");
        }

        let duration = n as f64 * dt;
        let fundamental_hz = beats as f64 / duration;
        let last_bin = self.pressure.len() - 1;
        let top = harmonics.min(last_bin / beats);
        let mut out = Vec::with_capacity(top + 1);
        for h in 0..=top {
            let (ph, qh) = (self.pressure[h * beats], self.flow[h * beats]);
            // One-sided amplitudes: 2|X|/N, except at 0 Hz (and at Nyquist for even N, where the bin is real).
            let one_sided = if h == 0 || (n.is_multiple_of(2) && h * beats == last_bin) { 1.0 } else { 2.0 };
            let (pa, qa) = (one_sided * ph.norm() / n as f64, one_sided * qh.norm() / n as f64);
            let (modulus, phase_rad) = if h == 0 {
                let z0 = ph.re / qh.re;
                (z0.abs(), if z0 < 0.0 { PI } else { 0.0 })
            } else {
                (ph.norm() / qh.norm(), wrap(ph.arg() - qh.arg()))
            };
            out.push(Harmonic {
                harmonic: h,
                frequency_hz: h as f64 * fundamental_hz,
                modulus,
                phase_rad,
                pressure_amplitude: pa,
                flow_amplitude: qa,
            });
        }
        // Values near f64::MAX overflow the transform (the amplitudes come back inf or NaN). A harmonic the flow
        // lacks exactly may still have an infinite modulus: that is its true value, kept.
        if !(fundamental_hz.is_finite()
            && out.iter().all(|h| h.pressure_amplitude.is_finite() && h.flow_amplitude.is_finite()))
        {
            return Err(AnalysisError::NotFinite { what: "impedance" });
        }
        Ok(ImpedanceSpectrum { fundamental_hz, harmonics: out })
    }
}

/// Plan and analyse in one call: see [`ImpedanceAnalyzer::analyze`].
pub fn input_impedance(
    pressure: &[f64],
    flow: &[f64],
    dt: f64,
    beats: usize,
    harmonics: usize,
) -> Result<ImpedanceSpectrum, AnalysisError> {
    // `analyze` checks the flow's length against the plan's (the pressure's).
    ImpedanceAnalyzer::new(pressure.len())?.analyze(pressure, flow, dt, beats, harmonics)
}

/// An angle wrapped to (−π, π].
fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI {
        w - 2.0 * PI
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three-element windkessel: Z(ω) = Rc + Rp / (1 + iωRpC).
    fn windkessel(f: f64) -> Complex<f64> {
        let (rc, rp, c) = (0.05, 1.0, 1.2); // PRU, PRU, ml/mmHg
        let w = 2.0 * PI * f;
        Complex::new(rc, 0.0) + Complex::new(rp, 0.0) / Complex::new(1.0, w * rp * c)
    }

    /// Flow with harmonics 1..=10 of a heart rate of 1/period, pressure from the windkessel harmonic by harmonic.
    fn signals(beats: usize, per_beat: usize, period: f64) -> (Vec<f64>, Vec<f64>, f64) {
        let dt = period / per_beat as f64;
        let q0 = 90.0;
        let qh: Vec<Complex<f64>> =
            (1..=10).map(|h| Complex::from_polar(60.0 / h as f64, 0.7 * h as f64 - 1.0)).collect();
        let n = beats * per_beat;
        let mut p = vec![0.0; n];
        let mut q = vec![0.0; n];
        for i in 0..n {
            let t = i as f64 * dt;
            q[i] = q0;
            p[i] = windkessel(0.0).re * q0;
            for (k, a) in qh.iter().enumerate() {
                let f = (k + 1) as f64 / period;
                let e = Complex::from_polar(1.0, 2.0 * PI * f * t);
                q[i] += (a * e).re;
                p[i] += (windkessel(f) * a * e).re;
            }
        }
        (p, q, dt)
    }

    #[test]
    fn windkessel_impedance_is_recovered_to_round_off() {
        // Three beats of 0.8 s at 1 kHz (N = 2400), and an odd length (3 × 751) to exercise another FFT kernel.
        let mut worst: f64 = 0.0;
        for (beats, per_beat) in [(3, 800), (3, 751)] {
            let (p, q, dt) = signals(beats, per_beat, 0.8);
            let z = input_impedance(&p, &q, dt, beats, 10).unwrap();
            assert_eq!(z.harmonics.len(), 11);
            assert!((z.fundamental_hz - 1.25).abs() < 1e-12);
            for h in &z.harmonics {
                let exact = windkessel(h.frequency_hz);
                let rel = (h.modulus / exact.norm() - 1.0).abs();
                let dphi = (h.phase_rad - exact.arg()).abs();
                worst = worst.max(rel).max(dphi);
                assert!(rel < 1e-11, "harmonic {}: modulus {} vs {}", h.harmonic, h.modulus, exact.norm());
                assert!(dphi < 1e-11, "harmonic {}: phase {} vs {}", h.harmonic, h.phase_rad, exact.arg());
            }
            // Z(0) = mean P / mean Q = Rc + Rp; the flow amplitudes are the ones put in.
            assert!((z.harmonics[0].modulus - 1.05).abs() < 1e-12);
            assert!((z.harmonics[0].flow_amplitude - 90.0).abs() < 1e-9);
            assert!((z.harmonics[2].flow_amplitude - 30.0).abs() < 1e-9);
            // The windkessel's phase is negative (flow leads) at every frequency.
            assert!(z.harmonics[1..].iter().all(|h| h.phase_rad < 0.0));
        }
        eprintln!("MEASURED windkessel impedance: worst relative modulus / phase (rad) error {worst:.1e}");
    }

    #[test]
    fn one_plan_serves_many_records() {
        let (p, q, dt) = signals(2, 500, 0.8);
        let mut an = ImpedanceAnalyzer::new(p.len()).unwrap();
        let a = an.analyze(&p, &q, dt, 2, 5).unwrap();
        let q2: Vec<f64> = q.iter().map(|x| 2.0 * x).collect();
        let b = an.analyze(&p, &q2, dt, 2, 5).unwrap();
        for (x, y) in a.harmonics.iter().zip(&b.harmonics) {
            assert!((x.modulus / y.modulus - 2.0).abs() < 1e-12);
            assert!((x.phase_rad - y.phase_rad).abs() < 1e-12);
        }
        // Harmonics are capped at Nyquist: 1000 samples over 2 beats hold bins up to 500 = harmonic 250.
        assert_eq!(an.analyze(&p, &q, dt, 2, 10_000).unwrap().harmonics.len(), 251);
    }

    #[test]
    fn errors_name_the_problem() {
        let (p, q, dt) = signals(2, 100, 0.8);
        assert!(matches!(input_impedance(&p, &q[1..], dt, 2, 5), Err(AnalysisError::LengthMismatch { .. })));
        let q0: Vec<f64> = q.iter().map(|x| x - 90.0).collect();
        assert!(matches!(input_impedance(&p, &q0, dt, 2, 5), Err(AnalysisError::ZeroMeanFlow { .. })));
        assert!(matches!(input_impedance(&p, &q, dt, 0, 5), Err(AnalysisError::InvalidParameter { .. })));
        let mut bad = p.clone();
        bad[7] = f64::INFINITY;
        assert!(matches!(input_impedance(&bad, &q, dt, 2, 5), Err(AnalysisError::NonFinite { index: 7, .. })));
    }
}
