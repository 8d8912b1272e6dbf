//! Waveform analysis: what a physiologist reads off pressure and flow tracings.
//!
//! - [`beats`]: beat onsets (the foot of the pressure upstroke, by the intersecting-tangent method) and periods, on
//!   measured data with noise, baseline drift and a varying heart rate;
//! - [`features`]: the pulse features of the thesis's Figure 4.1 (Section 4.5.1) for each beat and their mean: mean,
//!   systolic, diastolic and pulse pressure, max dP/dt, time to peak, period, time to the dicrotic notch;
//! - [`impedance`]: the input impedance Z(f) = P(f)/Q(f), modulus and phase per harmonic of the heart rate, from an
//!   FFT over whole beats (Section 3.2.3, Figure 3.25);
//! - [`separation`]: forward and backward pressure and flow waves by Li's time-domain method, equations
//!   (3.2.7)–(3.2.12), with Z0 from the early-systolic upstroke (Figures 3.21–3.22);
//! - [`shape`]: a beat's harmonics 2–4 relative to the first, and the features of a velocity beat (peak, mean,
//!   time to peak);
//! - [`pwv`]: foot-to-foot pulse wave velocity between two sites;
//! - [`hemodynamics`]: cardiac output, stroke volume, ejection fraction and site pressures of a recorded beat;
//! - [`record`]: plausibility of a measured record before it is analysed: a time column in seconds (not ms), a
//!   pressure in mmHg (not kPa, Pa, or negative), and whether the beats found are regular and alike.
//!
//! Conventions. Signals are slices sampled uniformly every `dt` seconds (time is always in seconds: beat
//! detection's physiological defaults, such as the highest heart rate, are stated in s and bpm). Pressure and flow
//! are in whatever units the caller uses, and every result is in those units: the CLI passes mmHg and ml/s, so
//! pressures come back in mmHg, dP/dt in mmHg/s and impedances in mmHg·s/ml (PRU); CGS input gives CGS output.
//! Nothing here prints or touches files. Every function checks its input (length, finite values, `dt > 0`) and
//! returns an [`AnalysisError`] naming what is wrong.

pub mod beats;
pub mod features;
pub mod hemodynamics;
pub mod impedance;
pub mod markers;
pub mod pwv;
pub mod record;
pub mod separation;
pub mod shape;
mod signal;
#[cfg(test)]
mod synthetic;

/// What can go wrong in waveform analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// The signal has too few samples (or too short a duration) for the analysis asked of it.
    #[error("{what}: {got} samples, need at least {needed}")]
    TooShort { what: &'static str, got: usize, needed: usize },
    /// A sample is NaN or infinite.
    #[error("{what}: sample {index} is not a finite number ({value})")]
    NonFinite { what: &'static str, index: usize, value: f64 },
    /// Two signals that must be sampled together have different lengths.
    #[error("{what}: the signals have different lengths ({a} and {b} samples)")]
    LengthMismatch { what: &'static str, a: usize, b: usize },
    /// A parameter is out of its valid range.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter { name: &'static str, value: f64, reason: &'static str },
    /// Fewer beat onsets were found than the analysis needs (a complete beat needs two onsets).
    #[error(
        "{what}: found {found} beat onset(s), need at least {needed}; is this a pulsatile pressure signal \
         covering at least {needed_beats} whole beat(s)?",
        needed_beats = .needed - 1
    )]
    NoBeats { what: &'static str, found: usize, needed: usize },
    /// The mean flow is zero (or not finite), so Z(0) = mean P / mean Q is undefined.
    #[error("the mean flow is {mean_flow}: the input impedance at 0 Hz (mean P / mean Q) is undefined")]
    ZeroMeanFlow { mean_flow: f64 },
    /// The flow does not change over the early-systolic window, so Z0 = ΔP/ΔQ cannot be estimated.
    #[error(
        "beat {beat} (onset at {onset_s:.3} s): the flow does not rise during the early-systolic upstroke, so \
         Z0 = dP/dQ cannot be estimated there; is the flow column the flow at the pressure's site?"
    )]
    NoFlowUpstroke { beat: usize, onset_s: f64 },
    /// No beat of the distal signal follows a beat of the proximal one closely enough to pair their feet.
    #[error(
        "no foot of the distal signal follows a foot of the proximal one within {max_delay_s:.3} s (half the \
         median period): are the two columns the same pulse at two sites, proximal first?"
    )]
    NoPairedFeet { max_delay_s: f64 },
    /// The sampling is too coarse for the analysis: a beat would span only a few samples. A time column in
    /// milliseconds read as seconds looks exactly like this.
    #[error(
        "{what}: a sampling interval of {dt_s} s ({rate_hz:.3} Hz) is too coarse: the analysis needs at most \
         {max_dt_s} s ({min_rate_hz:.0} Hz or more) between samples; is the time in seconds (a time column in ms \
         must be divided by 1000)?",
        rate_hz = 1.0 / .dt_s,
        min_rate_hz = 1.0 / .max_dt_s
    )]
    SamplingTooCoarse { what: &'static str, dt_s: f64, max_dt_s: f64 },
    /// The values are so large that their differences or sums overflow (or a result is not a finite number).
    #[error(
        "{what}: the result is not a finite number (values too large for their differences to be computed, or \
         a degenerate signal); is the column in the right unit?"
    )]
    NotFinite { what: &'static str },
    /// The beats given to an analysis do not fit the signal (onsets not increasing, or outside the record).
    #[error(
        "{what}: beat onset {index} at {onset_s} s does not fit a record of {duration_s} s with increasing onsets"
    )]
    BadOnsets { what: &'static str, index: usize, onset_s: f64, duration_s: f64 },
    /// The time column is not a usable time axis in seconds (see [`record::check_time`]).
    #[error("{0}")]
    Time(#[from] record::TimeProblem),
    /// The pressure is not plausibly an arterial pressure in mmHg (see [`record::check_pressure_mmhg`]).
    #[error("{0}")]
    Pressure(#[from] record::PressureProblem),
}

/// Check a signal: at least `needed` samples, every sample finite.
pub(crate) fn check_signal(what: &'static str, x: &[f64], needed: usize) -> Result<(), AnalysisError> {
    if x.len() < needed {
        return Err(AnalysisError::TooShort { what, got: x.len(), needed });
    }
    if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(AnalysisError::NonFinite { what, index, value });
    }
    Ok(())
}

/// Check beat onsets supplied with a signal of `n` samples every `dt` s: finite, increasing, within the record.
pub(crate) fn check_onsets(what: &'static str, onsets_s: &[f64], n: usize, dt: f64) -> Result<(), AnalysisError> {
    let duration_s = n.saturating_sub(1) as f64 * dt;
    for (index, &onset_s) in onsets_s.iter().enumerate() {
        let increasing = index == 0 || onset_s > onsets_s[index - 1];
        if !(onset_s.is_finite() && (0.0..=duration_s).contains(&onset_s) && increasing) {
            return Err(AnalysisError::BadOnsets { what, index, onset_s, duration_s });
        }
    }
    Ok(())
}

/// Check a sampling interval.
pub(crate) fn check_dt(dt: f64) -> Result<(), AnalysisError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(AnalysisError::InvalidParameter { name: "dt", value: dt, reason: "the sampling interval must be > 0 s" })
    }
}
