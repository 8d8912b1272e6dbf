//! Physical plausibility of a finished run, distributed or lumped: what no parameter set the model can represent
//! would produce. A run that fails these checks is reported as an error naming the quantity, its value and the
//! time in the beat, never summarized as if it were a circulation.
//!
//! The checks: every sample finite; pressures (arterial, ventricular, venous) within the divergence check's window
//! of −50…400 mmHg; ventricular volume not negative; a ventricle that ejects during the recorded beat; total blood volume
//! conserved to within 0.5 ml + 1e-4 of the volume (the schemes conserve it to round-off, under 1e-4 ml per run).

/// Lowest gauge pressure (mmHg) a recorded waveform may reach: the divergence check's floor. Below it a vessel or
/// chamber would be sucking against a near-vacuum, which no part of the model represents.
pub const PRESSURE_FLOOR_MMHG: f64 = -50.0;

/// Highest pressure (mmHg) a recorded waveform may reach: the divergence check's ceiling, above anything a
/// ventricle can generate (peak systolic pressures in severe hypertension or aortic stenosis stay below 350).
pub const PRESSURE_CEILING_MMHG: f64 = 400.0;

/// Largest blood-volume drift accepted over a run (ml): 0.5 ml plus 1e-4 of the blood volume. A drift above it is
/// a model that creates or destroys blood, never a numerical effect.
pub fn drift_tolerance_ml(blood_volume_ml: f64) -> f64 {
    0.5 + 1e-4 * blood_volume_ml.abs()
}

pub(crate) fn finite(v: f64) -> bool {
    v.is_finite()
}

pub(crate) fn pressure_floor(v: f64) -> bool {
    v.is_finite() && (PRESSURE_FLOOR_MMHG..=PRESSURE_CEILING_MMHG).contains(&v)
}

pub(crate) fn volume(v: f64) -> bool {
    v.is_finite() && v >= 0.0
}

/// Collects the first implausible finding over a beat sampled at `time_s`.
pub(crate) struct Check<'a> {
    time_s: &'a [f64],
    finding: Option<String>,
}

impl<'a> Check<'a> {
    pub fn new(time_s: &'a [f64]) -> Check<'a> {
        Check { time_s, finding: None }
    }

    fn found(&mut self, what: impl FnOnce() -> String) {
        if self.finding.is_none() {
            self.finding = Some(what());
        }
    }

    pub fn period(&mut self, period_s: f64) {
        if !(period_s.is_finite() && period_s > 0.0) {
            self.found(|| format!("the recorded beat's period is {period_s} s"));
        }
    }

    /// Every sample of `values` must satisfy `ok`.
    pub fn samples(&mut self, name: &str, values: &[f64], ok: fn(f64) -> bool, unit: &str) {
        if self.finding.is_some() {
            return;
        }
        if let Some(k) = values.iter().position(|&v| !ok(v)) {
            let t = self.time_s.get(k).copied().unwrap_or(f64::NAN);
            self.found(|| format!("{name} is {:.4} {unit} at t = {t:.3} s of the recorded beat", values[k]));
        }
    }

    pub fn finding(self) -> Option<String> {
        self.finding
    }
}

/// The blood volume must be a number and conserved.
pub(crate) fn blood_volume(c: &mut Check, blood_volume_ml: f64, drift_ml: f64, beats: usize) {
    if !(blood_volume_ml.is_finite() && drift_ml.is_finite()) {
        c.found(|| format!("the blood volume is not a number (start {blood_volume_ml} ml, drift {drift_ml} ml)"));
        return;
    }
    let tolerance = drift_tolerance_ml(blood_volume_ml);
    if drift_ml.abs() > tolerance {
        c.found(|| {
            format!(
                "the total blood volume changed by {drift_ml:+.3} ml over {beats} beats (accepted: ±{tolerance:.3} \
                 ml): the model creates or destroys blood"
            )
        });
    }
}

/// Smallest stroke volume (ml) of a ventricle that ejects: below it the valve barely opens, and the "cardiac
/// output" of the beat is nothing a circulation has (a resting adult's is 60–100 ml, a neonate's about 5).
pub const MIN_STROKE_VOLUME_ML: f64 = 1.0;

/// The ventricle must eject during the beat: its stroke volume, the net volume through the aortic valve over the
/// samples `valve_flow_ml_s` at `time_s` (trapezoidal), at least [`MIN_STROKE_VOLUME_ML`].
pub(crate) fn ejection(c: &mut Check, valve_flow_ml_s: &[f64]) {
    let t = c.time_s;
    let n = t.len().min(valve_flow_ml_s.len());
    let stroke: f64 = (1..n).map(|k| 0.5 * (valve_flow_ml_s[k] + valve_flow_ml_s[k - 1]) * (t[k] - t[k - 1])).sum();
    if !(stroke >= MIN_STROKE_VOLUME_ML) {
        c.found(|| {
            format!(
                "the left ventricle did not eject during the recorded beat (stroke volume {stroke:.3} ml, below \
                 {MIN_STROKE_VOLUME_ML} ml)"
            )
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_implausible_sample_is_named_with_its_time() {
        let t = [0.0, 0.1, 0.2];
        let mut c = Check::new(&t);
        c.samples("the left-ventricular volume", &[50.0, -3.0, f64::NAN], volume, "ml");
        c.samples("the pressure at radial", &[f64::NAN; 3], pressure_floor, "mmHg");
        let what = c.finding().unwrap();
        assert!(what.contains("left-ventricular volume is -3.0000 ml at t = 0.100 s"), "{what}");
    }

    #[test]
    fn each_check_passes_plausible_and_fails_implausible_values() {
        let t = [0.0, 0.1];
        let mut c = Check::new(&t);
        c.period(0.8);
        c.samples("p", &[80.0, -49.0], pressure_floor, "mmHg");
        c.samples("v", &[0.0, 120.0], volume, "ml");
        blood_volume(&mut c, 1000.0, 0.55, 10);
        ejection(&mut c, &[0.0, 400.0]); // 20 ml
        assert_eq!(c.finding(), None);

        for case in 0..6 {
            let mut c = Check::new(&t);
            match case {
                0 => c.period(f64::NAN),
                1 => c.samples("p", &[80.0, -51.0], pressure_floor, "mmHg"),
                2 => blood_volume(&mut c, 1000.0, 0.61, 10),
                3 => blood_volume(&mut c, f64::NAN, 0.0, 10),
                4 => ejection(&mut c, &[0.0, -1.0]),
                _ => ejection(&mut c, &[0.0, 19.0]), // 0.95 ml
            }
            assert!(c.finding().is_some(), "case {case} passed");
        }
    }
}
