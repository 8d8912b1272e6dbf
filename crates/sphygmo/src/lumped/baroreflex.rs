//! The arterial baroreceptor reflex of Section 2.5 (DeBoer 1987, Davis 1991), as a self-contained state machine
//! that any driver (the lumped model, later the distributed one) feeds with one mean pressure per beat and asks for
//! the effector values at a beat's start. Off unless a driver creates one.
//!
//! **Error** (2.5.1): s′ = S·atan((p̄ − p₀)/S) with S = 18 mmHg, p̄ the beat's mean sensed pressure (carotid or aortic
//! root), p₀ the set point. The signal s′(t) is piecewise constant: each observed beat holds its own s′ over its
//! span, from its start to the next observed beat's start; the last one is held (zero-order hold) until the time
//! asked for; before the first observed beat s′ = 0 (the reflex starts at rest).
//!
//! **Convolutions** (2.5.2)–(2.5.5): each limb is y(t) = ∫₀^∞ h(τ) s′(t − τ) dτ with a unit-area impulse response h,
//! so that a sustained error e gives y = e and the effector moves by gain × e (Table 2.1's gains are static gains).
//! Because s′ is piecewise constant, the integral is evaluated *exactly* with the cumulative response H(τ) = ∫₀^τ h:
//! a beat holding s′ over [a, b) contributes s′·[H(t − a) − H(t − b)]. There is no sampling interval and no
//! discretization error; the cost is one pair of H evaluations per beat held in the history per limb, and the
//! history keeps only the beats whose span still overlaps the longest response (30 s), in a buffer sized once.
//!
//! **Impulse responses** (Figure 2.17): piecewise-linear triangles rising from a delay to a peak and falling to an
//! end, of unit area: parasympathetic 0.59/0.70/1.0 s, β-sympathetic 2.5/3.5/15 s, α-sympathetic 2.5/3.5/30 s
//! (DESIGN §14; CVSim, Davis 1991 and its PhysioNet successors by Heldt and Mukkamala build the same triangles and
//! normalize them to unit sum).
//!
//! **Effectors**, with Table 2.1's gains (CVSim's sign conventions; a pressure below the set point gives s′ < 0):
//! - RR interval I = I₀ + G_β·y_β + G_p·y_p, G_β = G_p = 9 ms/mmHg (Table 2.1's 18 ms/mmHg, split equally as CVSim
//!   does) (2.5.2);
//! - systolic compliances C = 1/E_max: C = C₀ + G·y_β, G = 0.007 ml/mmHg² (left), 0.021 ml/mmHg² (right) (2.5.4);
//! - peripheral resistance R = R₀ − G_R·y_α, G_R = 0.011 PRU/mmHg (the thesis's (2.5.3) acts on the arterial time
//!   constant; with the arterial compliance fixed that is the resistance);
//! - venous zero-pressure volume V₀ = V₀,nominal + G_V·y_α, G_V = 26.5 ml/mmHg (2.5.5): a pressure drop lowers it and
//!   so raises the stressed volume.
//!
//! Each effector is clamped to its parameter's allowed range ([`crate::solver::PARAMETERS`]: heart rate 20–200 bpm,
//! LV E_max up to 15000 dyn/cm⁵ (11.25 mmHg/ml), RV up to 7500 dyn/cm⁵, `svr_scale` 0.25–4), so that a huge error cannot drive the
//! model out of what it was built for.

use crate::solver::parameters::PARAMETERS;
use std::collections::VecDeque;

/// A unit-area triangular impulse response: zero before `delay_s`, rising linearly to its peak at `peak_s`, falling
/// linearly to zero at `end_s` (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpulseResponse {
    pub delay_s: f64,
    pub peak_s: f64,
    pub end_s: f64,
}

impl ImpulseResponse {
    /// Parasympathetic (vagal) limb: 0.59 / 0.70 / 1.0 s.
    pub const PARASYMPATHETIC: ImpulseResponse = ImpulseResponse { delay_s: 0.59, peak_s: 0.70, end_s: 1.0 };
    /// β-sympathetic limb: 2.5 / 3.5 / 15 s.
    pub const BETA_SYMPATHETIC: ImpulseResponse = ImpulseResponse { delay_s: 2.5, peak_s: 3.5, end_s: 15.0 };
    /// α-sympathetic limb: 2.5 / 3.5 / 30 s.
    pub const ALPHA_SYMPATHETIC: ImpulseResponse = ImpulseResponse { delay_s: 2.5, peak_s: 3.5, end_s: 30.0 };

    fn height(&self) -> f64 {
        2.0 / (self.end_s - self.delay_s)
    }

    /// h(τ) (1/s).
    pub fn value(&self, tau: f64) -> f64 {
        let (d, p, e, h) = (self.delay_s, self.peak_s, self.end_s, self.height());
        if tau <= d || tau >= e {
            0.0
        } else if tau < p {
            h * (tau - d) / (p - d)
        } else {
            h * (e - tau) / (e - p)
        }
    }

    /// H(τ) = ∫₀^τ h: 0 up to the delay, 1 from the end on.
    pub fn cumulative(&self, tau: f64) -> f64 {
        let (d, p, e, h) = (self.delay_s, self.peak_s, self.end_s, self.height());
        if tau <= d {
            0.0
        } else if tau >= e {
            1.0
        } else if tau < p {
            0.5 * h * (tau - d).powi(2) / (p - d)
        } else {
            1.0 - 0.5 * h * (e - tau).powi(2) / (e - p)
        }
    }

    fn check(&self, name: &'static str) -> Result<(), BaroreflexError> {
        let ok = [self.delay_s, self.peak_s, self.end_s].iter().all(|x| x.is_finite())
            && self.delay_s >= 0.0
            && self.delay_s <= self.peak_s
            && self.peak_s <= self.end_s
            && self.delay_s < self.end_s;
        if ok {
            Ok(())
        } else {
            Err(BaroreflexError::InvalidResponse {
                name,
                delay_s: self.delay_s,
                peak_s: self.peak_s,
                end_s: self.end_s,
            })
        }
    }
}

/// Set point, error scale, gains and impulse responses, in clinical units.
#[derive(Debug, Clone, PartialEq)]
pub struct BaroreflexParams {
    /// p₀ of (2.5.1) (mmHg).
    pub set_point_mmhg: f64,
    /// S of (2.5.1) (mmHg): the error saturates at ±S·π/2.
    pub error_scale_mmhg: f64,
    /// RR-interval gains of the β-sympathetic and parasympathetic limbs (s/mmHg).
    pub rr_beta_gain_s_per_mmhg: f64,
    pub rr_parasympathetic_gain_s_per_mmhg: f64,
    /// Systolic-compliance gains (ml/mmHg per mmHg of error).
    pub lv_compliance_gain_ml_per_mmhg2: f64,
    pub rv_compliance_gain_ml_per_mmhg2: f64,
    /// Peripheral-resistance gain (PRU/mmHg), positive: resistance rises as pressure falls.
    pub resistance_gain_pru_per_mmhg: f64,
    /// Venous zero-pressure-volume gain (ml/mmHg), positive: the volume falls as pressure falls.
    pub venous_volume_gain_ml_per_mmhg: f64,
    pub parasympathetic: ImpulseResponse,
    pub beta_sympathetic: ImpulseResponse,
    pub alpha_sympathetic: ImpulseResponse,
}

impl BaroreflexParams {
    /// Table 2.1 (Davis 1991) with the given set point.
    pub fn davis(set_point_mmhg: f64) -> BaroreflexParams {
        BaroreflexParams {
            set_point_mmhg,
            error_scale_mmhg: 18.0,
            rr_beta_gain_s_per_mmhg: 0.009,
            rr_parasympathetic_gain_s_per_mmhg: 0.009,
            lv_compliance_gain_ml_per_mmhg2: 0.007,
            rv_compliance_gain_ml_per_mmhg2: 0.021,
            resistance_gain_pru_per_mmhg: 0.011,
            venous_volume_gain_ml_per_mmhg: 26.5,
            parasympathetic: ImpulseResponse::PARASYMPATHETIC,
            beta_sympathetic: ImpulseResponse::BETA_SYMPATHETIC,
            alpha_sympathetic: ImpulseResponse::ALPHA_SYMPATHETIC,
        }
    }

    /// The longest impulse response (s): how far back the history must reach.
    pub fn memory_s(&self) -> f64 {
        self.parasympathetic.end_s.max(self.beta_sympathetic.end_s).max(self.alpha_sympathetic.end_s)
    }
}

impl Default for BaroreflexParams {
    /// Table 2.1 with CVSim's arterial set point of 90 mmHg; drivers usually set the set point to their own
    /// baseline mean pressure.
    fn default() -> Self {
        BaroreflexParams::davis(90.0)
    }
}

/// The effector values at zero error: the model's own, in clinical units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReflexBaseline {
    pub rr_interval_s: f64,
    pub elv_max_mmhg_ml: f64,
    pub erv_max_mmhg_ml: f64,
    pub svr_scale: f64,
    /// The network's peripheral resistance at `svr_scale` = 1 (PRU), to turn the resistance gain into a scale.
    pub peripheral_resistance_pru: f64,
}

/// What the reflex sets, in clinical units, and the three convolved errors (mmHg) that set it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReflexEffect {
    pub rr_interval_s: f64,
    pub elv_max_mmhg_ml: f64,
    pub erv_max_mmhg_ml: f64,
    pub svr_scale: f64,
    /// Change of the venous zero-pressure volume from its nominal value (ml).
    pub venous_unstressed_change_ml: f64,
    pub parasympathetic_mmhg: f64,
    pub beta_mmhg: f64,
    pub alpha_mmhg: f64,
}

impl ReflexEffect {
    pub fn heart_rate_bpm(&self) -> f64 {
        60.0 / self.rr_interval_s
    }
}

/// A reflex that cannot be built or fed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BaroreflexError {
    #[error("baroreflex {name} = {value} is invalid: {why}")]
    InvalidParameter { name: &'static str, value: f64, why: &'static str },
    #[error(
        "baroreflex {name} impulse response delay/peak/end {delay_s}/{peak_s}/{end_s} s must satisfy 0 ≤ delay ≤ peak \
         ≤ end and delay < end"
    )]
    InvalidResponse { name: &'static str, delay_s: f64, peak_s: f64, end_s: f64 },
    #[error("baroreflex: a beat from {start_s} s to {end_s} s with mean {mean_mmhg} mmHg cannot be observed: {why}")]
    BadBeat { start_s: f64, end_s: f64, mean_mmhg: f64, why: &'static str },
}

#[derive(Debug, Clone, Copy)]
struct HeldError {
    start_s: f64,
    error_mmhg: f64,
}

/// The reflex: parameters, baseline and the history of per-beat errors.
#[derive(Debug, Clone)]
pub struct Baroreflex {
    params: BaroreflexParams,
    baseline: ReflexBaseline,
    history: VecDeque<HeldError>,
    last_end_s: f64,
}

fn range_of(name: &str) -> (f64, f64) {
    let p = PARAMETERS.iter().find(|p| p.name == name).expect("a listed parameter");
    (p.min, p.max)
}

impl Baroreflex {
    /// A reflex at rest (no error yet) around `baseline`.
    pub fn new(params: BaroreflexParams, baseline: ReflexBaseline) -> Result<Baroreflex, BaroreflexError> {
        let positive = |name: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(BaroreflexError::InvalidParameter { name, value, why: "it must be positive and finite" })
            }
        };
        let finite = |name: &'static str, value: f64| {
            if value.is_finite() {
                Ok(())
            } else {
                Err(BaroreflexError::InvalidParameter { name, value, why: "it must be finite" })
            }
        };
        finite("set point (mmHg)", params.set_point_mmhg)?;
        positive("error scale (mmHg)", params.error_scale_mmhg)?;
        finite("RR β gain (s/mmHg)", params.rr_beta_gain_s_per_mmhg)?;
        finite("RR parasympathetic gain (s/mmHg)", params.rr_parasympathetic_gain_s_per_mmhg)?;
        finite("LV compliance gain (ml/mmHg²)", params.lv_compliance_gain_ml_per_mmhg2)?;
        finite("RV compliance gain (ml/mmHg²)", params.rv_compliance_gain_ml_per_mmhg2)?;
        finite("resistance gain (PRU/mmHg)", params.resistance_gain_pru_per_mmhg)?;
        finite("venous volume gain (ml/mmHg)", params.venous_volume_gain_ml_per_mmhg)?;
        params.parasympathetic.check("parasympathetic")?;
        params.beta_sympathetic.check("β-sympathetic")?;
        params.alpha_sympathetic.check("α-sympathetic")?;
        positive("baseline RR interval (s)", baseline.rr_interval_s)?;
        positive("baseline LV Emax (mmHg/ml)", baseline.elv_max_mmhg_ml)?;
        positive("baseline RV Emax (mmHg/ml)", baseline.erv_max_mmhg_ml)?;
        positive("baseline svr_scale", baseline.svr_scale)?;
        positive("peripheral resistance (PRU)", baseline.peripheral_resistance_pru)?;
        // Beats of at least 0.3 s (200 bpm) over the memory, plus the one being held and slack.
        let capacity = (params.memory_s() / 0.3).ceil() as usize + 4;
        Ok(Baroreflex { params, baseline, history: VecDeque::with_capacity(capacity), last_end_s: f64::NEG_INFINITY })
    }

    pub fn params(&self) -> &BaroreflexParams {
        &self.params
    }

    pub fn baseline(&self) -> &ReflexBaseline {
        &self.baseline
    }

    /// Change the effectors' zero-error values, e.g. when an intervention changes the nominal resistance.
    pub fn set_baseline(&mut self, baseline: ReflexBaseline) {
        self.baseline = baseline;
    }

    /// The error (2.5.1) for a mean pressure (mmHg).
    pub fn error_mmhg(&self, mean_pressure_mmhg: f64) -> f64 {
        let s = self.params.error_scale_mmhg;
        s * ((mean_pressure_mmhg - self.params.set_point_mmhg) / s).atan()
    }

    /// Feed one beat: its start and end (s) and its mean sensed pressure (mmHg). Beats come in time order; a gap
    /// between beats holds the previous beat's error.
    pub fn observe_beat(&mut self, start_s: f64, end_s: f64, mean_mmhg: f64) -> Result<(), BaroreflexError> {
        let bad = |why| Err(BaroreflexError::BadBeat { start_s, end_s, mean_mmhg, why });
        if !(start_s.is_finite() && end_s.is_finite() && mean_mmhg.is_finite()) {
            return bad("its times and mean pressure must be finite");
        }
        if end_s <= start_s {
            return bad("it must end after it starts");
        }
        if start_s < self.last_end_s - 1e-9 {
            return bad("it starts before the previous beat ended");
        }
        let memory = self.params.memory_s();
        // Drop beats whose span (up to the next beat's start) lies wholly more than the memory before this beat.
        while self.history.len() >= 2 && self.history[1].start_s <= start_s - memory {
            self.history.pop_front();
        }
        self.history.push_back(HeldError { start_s, error_mmhg: self.error_mmhg(mean_mmhg) });
        self.last_end_s = end_s;
        Ok(())
    }

    fn convolve(&self, h: &ImpulseResponse, t: f64) -> f64 {
        let mut y = 0.0;
        let mut next_start = f64::INFINITY;
        for held in self.history.iter().rev() {
            let a = held.start_s;
            let upper = h.cumulative(t - a);
            let lower = if next_start.is_finite() { h.cumulative(t - next_start) } else { h.cumulative(0.0) };
            y += held.error_mmhg * (upper - lower);
            next_start = a;
            if t - a >= h.end_s {
                break;
            }
        }
        y
    }

    /// The effector values at time `t_s` (s), normally a beat's start, from the errors observed so far.
    pub fn effect(&self, t_s: f64) -> ReflexEffect {
        let p = &self.params;
        let b = &self.baseline;
        let y_p = self.convolve(&p.parasympathetic, t_s);
        let y_b = self.convolve(&p.beta_sympathetic, t_s);
        let y_a = self.convolve(&p.alpha_sympathetic, t_s);
        let (hr_min, hr_max) = range_of("hr");
        let rr = (b.rr_interval_s + p.rr_beta_gain_s_per_mmhg * y_b + p.rr_parasympathetic_gain_s_per_mmhg * y_p)
            .clamp(60.0 / hr_max, 60.0 / hr_min);
        let elastance = |e0: f64, gain: f64, name: &str| {
            let (lo, hi) = range_of(name);
            let c = 1.0 / e0 + gain * y_b;
            if c > 0.0 {
                (1.0 / c).clamp(lo, hi)
            } else {
                hi
            }
        };
        let elv = elastance(b.elv_max_mmhg_ml, p.lv_compliance_gain_ml_per_mmhg2, "elv_max");
        let erv = elastance(b.erv_max_mmhg_ml, p.rv_compliance_gain_ml_per_mmhg2, "rv_emax");
        let (svr_lo, svr_hi) = range_of("svr_scale");
        let svr =
            (b.svr_scale - p.resistance_gain_pru_per_mmhg * y_a / b.peripheral_resistance_pru).clamp(svr_lo, svr_hi);
        ReflexEffect {
            rr_interval_s: rr,
            elv_max_mmhg_ml: elv,
            erv_max_mmhg_ml: erv,
            svr_scale: svr,
            venous_unstressed_change_ml: p.venous_volume_gain_ml_per_mmhg * y_a,
            parasympathetic_mmhg: y_p,
            beta_mmhg: y_b,
            alpha_mmhg: y_a,
        }
    }

    /// Beats held in the history (bounded by the memory over the shortest beat).
    pub fn history_len(&self) -> usize {
        self.history.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn baseline() -> ReflexBaseline {
        ReflexBaseline {
            rr_interval_s: 60.0 / 72.0,
            elv_max_mmhg_ml: 4.5,
            erv_max_mmhg_ml: 2.25,
            svr_scale: 1.0,
            peripheral_resistance_pru: 0.9125,
        }
    }

    #[test]
    fn impulse_responses_have_unit_area_and_their_cumulative_integrates_them() {
        for h in
            [ImpulseResponse::PARASYMPATHETIC, ImpulseResponse::BETA_SYMPATHETIC, ImpulseResponse::ALPHA_SYMPATHETIC]
        {
            // Midpoint rule on a fine grid against the closed-form cumulative.
            let n = 200_000;
            let dt = (h.end_s + 1.0) / n as f64;
            let mut integral = 0.0;
            for k in 0..n {
                let tau = (k as f64 + 0.5) * dt;
                integral += h.value(tau) * dt;
                if k % 20_000 == 19_999 {
                    let upto = (k + 1) as f64 * dt;
                    assert!((integral - h.cumulative(upto)).abs() < 1e-7, "{h:?} at {upto}: {integral}");
                }
            }
            assert!((integral - 1.0).abs() < 1e-7, "{h:?}: area {integral}");
            assert_eq!(h.cumulative(h.delay_s), 0.0);
            assert_eq!(h.cumulative(h.end_s), 1.0);
            // The peak is where it says.
            assert!(h.value(h.peak_s) > h.value(h.peak_s - 0.01) && h.value(h.peak_s) > h.value(h.peak_s + 0.01));
        }
    }

    #[test]
    fn error_is_the_arctangent_of_the_deviation_and_saturates() {
        let r = Baroreflex::new(BaroreflexParams::davis(93.0), baseline()).unwrap();
        assert!((r.error_mmhg(93.0)).abs() < 1e-15);
        assert!((r.error_mmhg(94.0) - 18.0 * (1.0f64 / 18.0).atan()).abs() < 1e-12);
        assert!(r.error_mmhg(1000.0) < 18.0 * std::f64::consts::FRAC_PI_2);
        assert!(r.error_mmhg(-1000.0) > -18.0 * std::f64::consts::FRAC_PI_2);
    }

    /// A step of the mean pressure from the set point to 20 mmHg below it at t0 = 16 s, in beats of 0.8 s: every
    /// effector follows gain × s′ × H(t − t0) exactly, nothing moves before each limb's delay.
    #[test]
    fn step_response_is_the_cumulative_impulse_response_with_each_limbs_delay() {
        let p = BaroreflexParams::davis(100.0);
        let b = baseline();
        let mut r = Baroreflex::new(p.clone(), b).unwrap();
        let period = 0.8;
        let t0 = 16.0;
        let s = r.error_mmhg(80.0);
        let mut t = 0.0;
        let mut checked = 0;
        while t < 60.0 - 1e-9 {
            let e = r.effect(t);
            let x = t - t0;
            let (hp, hb, ha) = if x > 0.0 {
                (p.parasympathetic.cumulative(x), p.beta_sympathetic.cumulative(x), p.alpha_sympathetic.cumulative(x))
            } else {
                (0.0, 0.0, 0.0)
            };
            let rr = b.rr_interval_s + s * (p.rr_parasympathetic_gain_s_per_mmhg * hp + p.rr_beta_gain_s_per_mmhg * hb);
            assert!((e.rr_interval_s - rr).abs() < 1e-12, "t {t}: RR {} expected {rr}", e.rr_interval_s);
            let elv = 1.0 / (1.0 / b.elv_max_mmhg_ml + p.lv_compliance_gain_ml_per_mmhg2 * s * hb);
            assert!((e.elv_max_mmhg_ml - elv).abs() < 1e-12, "t {t}: Elv {} expected {elv}", e.elv_max_mmhg_ml);
            let svr = b.svr_scale - p.resistance_gain_pru_per_mmhg * s * ha / b.peripheral_resistance_pru;
            assert!((e.svr_scale - svr).abs() < 1e-12);
            assert!((e.venous_unstressed_change_ml - p.venous_volume_gain_ml_per_mmhg * s * ha).abs() < 1e-9);
            // Timing: nothing before the parasympathetic delay; nothing sympathetic before 2.5 s.
            if x < 0.59 {
                assert_eq!(e.rr_interval_s, b.rr_interval_s, "t {t}");
            }
            if x < 2.5 {
                assert_eq!(e.elv_max_mmhg_ml, b.elv_max_mmhg_ml, "t {t}");
                assert_eq!(e.svr_scale, b.svr_scale, "t {t}");
            }
            if x > 1.0 {
                assert!(e.rr_interval_s < b.rr_interval_s - 0.1, "t {t}: RR {}", e.rr_interval_s);
            }
            let mean = if t + 1e-9 >= t0 { 80.0 } else { 100.0 };
            r.observe_beat(t, t + period, mean).unwrap();
            t += period;
            checked += 1;
        }
        assert!(checked > 70);
        // Full static gains after 30 s.
        let e = r.effect(t0 + 31.0);
        assert!((e.rr_interval_s - (b.rr_interval_s + 0.018 * s)).abs() < 1e-12);
        // Bounded history: only the beats within the 30 s memory (and the one held).
        assert!(r.history_len() <= (30.0 / period) as usize + 2, "{}", r.history_len());
    }

    #[test]
    fn effectors_stay_in_their_parameter_ranges() {
        let mut r = Baroreflex::new(BaroreflexParams::davis(100.0), baseline()).unwrap();
        // An implausible, sustained drop: saturated error, clamped effects.
        let mut t = 0.0;
        for _ in 0..100 {
            r.observe_beat(t, t + 0.5, 0.0).unwrap();
            t += 0.5;
        }
        let e = r.effect(t);
        assert!(
            e.rr_interval_s >= 0.3 - 1e-12 && e.elv_max_mmhg_ml <= 15000.0 / 1333.22 + 1e-12 && e.svr_scale <= 4.0,
            "{e:?}"
        );
        assert!(e.heart_rate_bpm() > 72.0 && e.elv_max_mmhg_ml > 4.5 && e.svr_scale > 1.0);
    }

    #[test]
    fn bad_parameters_and_beats_are_refused_clearly() {
        let mut p = BaroreflexParams::davis(95.0);
        p.beta_sympathetic.peak_s = 20.0;
        let e = Baroreflex::new(p, baseline()).unwrap_err().to_string();
        assert!(e.contains("β-sympathetic") && e.contains("2.5/20/15"), "{e}");
        let mut p = BaroreflexParams::davis(95.0);
        p.error_scale_mmhg = 0.0;
        assert!(Baroreflex::new(p, baseline()).unwrap_err().to_string().contains("error scale"));
        let mut r = Baroreflex::new(BaroreflexParams::davis(95.0), baseline()).unwrap();
        r.observe_beat(0.0, 0.8, 95.0).unwrap();
        let e = r.observe_beat(0.5, 1.3, 95.0).unwrap_err().to_string();
        assert!(e.contains("before the previous beat ended"), "{e}");
        assert!(r.observe_beat(1.0, 0.9, 95.0).is_err());
        assert!(r.observe_beat(1.0, 1.9, f64::NAN).is_err());
    }
}
