//! The coupling of the arterial tree to what lies outside it, and the effectors the baroreflex sets between beats.
//!
//! - The lumped loop (2.4.1)–(2.4.8), [`crate::lumped::lumped_loop`], on its own clock (Section 2.4): it is advanced
//!   every `SolverOptions::loop_interval_steps` arterial steps and at every beat's end, with the arterial outflow
//!   q_b (terminals and leakage) and the mitral flow q_m averaged over the interval, so that exactly the volume the
//!   tree gave and the ventricle took is exchanged; in between, the tree sees the loop's venous and pulmonary
//!   venous pressures of the interval's start.
//! - Without a loop (a prescribed inflow): a fixed venous pressure, and what the terminals pass leaves the model.
//! - Section 4.3's reduced circulation: the ventricle refilled to EDV at each beat's start, the arteries draining to
//!   a reservoir at the constant venous pressure.
//! - The volume bookkeeping all of these need for the blood-volume balance (injected, drained, in transit).
//! - The baroreflex's effectors ([`Effectors`]): the heart's period and peak elastances, the peripheral resistance
//!   (terminals' Rs and the leakage coefficients Φ) and the veins' zero-pressure volume (Section 2.5), applied at
//!   beat boundaries. The [`super::model::Model`] stays as built; the values in force live here.

use super::model::{HeartModel, LoopModel, Model, TerminalModel};
use super::state::{AorticValve, LeftVentricle, LumpedState};
use crate::lumped::baroreflex::ReflexEffect;
use crate::lumped::lumped_loop;

/// What the baroreflex can change, as in force: the model's values until a reflex acts.
#[derive(Debug, Clone)]
pub struct Effectors {
    /// The heart: the model's, with the period, beat start and peak elastances the baroreflex set.
    pub heart: HeartModel,
    /// The terminals: the model's, with Rs scaled by the baroreflex.
    pub terminals: Vec<TerminalModel>,
    /// Per node: the leakage coefficient Φ (cm⁴/(dyn·s)), the model's divided by the same scale.
    pub phi: Vec<f64>,
    /// The resistance scale in force relative to the model's, and the shift of the veins' zero-pressure volume (ml),
    /// which moves blood from stressed to unstressed volume without changing the total.
    pub svr_scale: f64,
    pub venous_unstressed_shift: f64,
}

/// What the boundaries exchanged with the outside over one step (cm³).
#[derive(Debug, Clone, Copy)]
pub struct BoundaryExchange {
    /// Into the veins: through the terminals' Rs and by leakage.
    pub venous_inflow: f64,
    /// Out of the pulmonary veins into the ventricle, through the mitral valve.
    pub mitral_volume: f64,
}

/// The tree's coupling to the loop (or reservoir), with its clock and volume bookkeeping, and the effectors in force.
#[derive(Debug, Clone)]
pub struct Coupling {
    /// Pressures of the loop seen by the arteries during a loop interval: venous and pulmonary venous (dyn/cm²).
    pub pv: f64,
    pub p_pulmonary_veins: f64,
    /// The loop interval in progress: its length so far (s), the volumes the tree gave to the veins and the
    /// ventricle took from the pulmonary veins (cm³), and its arterial steps.
    loop_time: f64,
    loop_venous_volume: f64,
    loop_mitral_volume: f64,
    loop_steps: usize,
    /// Volume a prescribed inlet, or the reduced model's refilling of the ventricle, has injected since the start,
    /// and what has drained out of the tree since (cm³): into the reduced model's constant-pressure venous
    /// reservoir, or past the terminals when there is no loop.
    pub injected_volume: f64,
    pub drained_volume: f64,
    pub effectors: Effectors,
}

impl Coupling {
    /// At the start of a run: the loop's pressures `pv` and `p_pulmonary_veins`, nothing exchanged, the model's
    /// effectors.
    pub fn new(model: &Model, pv: f64, p_pulmonary_veins: f64) -> Coupling {
        Coupling {
            pv,
            p_pulmonary_veins,
            loop_time: 0.0,
            loop_venous_volume: 0.0,
            loop_mitral_volume: 0.0,
            loop_steps: 0,
            injected_volume: 0.0,
            drained_volume: 0.0,
            effectors: Effectors {
                heart: model.heart.clone(),
                terminals: model.terminals.clone(),
                phi: model.phi.clone(),
                svr_scale: 1.0,
                venous_unstressed_shift: 0.0,
            },
        }
    }

    /// Volume in transit between the two clocks (cm³): given by the arteries, less taken by the ventricle, during
    /// the current loop interval, and not yet passed to the loop.
    pub fn in_transit(&self) -> f64 {
        self.loop_venous_volume - self.loop_mitral_volume
    }

    /// The reduced model (Section 4.3) at a beat's start: the ventricle refilled to `edv_ml`, its valve closed; the
    /// volume added counts as injected.
    pub fn refill_ventricle(&mut self, lv: &mut LeftVentricle, edv_ml: f64) {
        self.injected_volume += edv_ml - lv.volume;
        lv.volume = edv_ml;
        lv.valve = AorticValve::Closed;
        lv.valve_velocity = 0.0;
    }

    /// After an arterial step of `dt` ending at `t_new`: what the boundaries exchanged goes to the reduced model's
    /// reservoir, out of the model (no loop), or into the loop interval, and the loop is advanced when its interval
    /// is complete (`loop_interval_steps` steps, or the end of a beat).
    #[allow(clippy::too_many_arguments)]
    pub fn advance(
        &mut self,
        model: &Model,
        reduced: bool,
        lumped: &mut LumpedState,
        t_new: f64,
        dt: f64,
        beat_completed: bool,
        exchange: BoundaryExchange,
    ) {
        if reduced {
            self.drained_volume += exchange.venous_inflow;
            return;
        }
        self.loop_time += dt;
        self.loop_venous_volume += exchange.venous_inflow;
        self.loop_mitral_volume += exchange.mitral_volume;
        self.loop_steps += 1;
        if model.lumped.is_none() {
            // Fixed venous pressure (openBF's Pout): what the terminals pass leaves the model.
            self.drained_volume += self.loop_venous_volume;
            self.end_interval();
        } else if let Some(l) =
            model.lumped.as_ref().filter(|_| self.loop_steps >= model.options.loop_interval_steps || beat_completed)
        {
            let interval = self.loop_time;
            let heart = &self.effectors.heart;
            *lumped = lumped_loop::advance(
                l,
                heart,
                lumped,
                t_new - interval,
                interval,
                self.loop_venous_volume / interval,
                self.loop_mitral_volume / interval,
                model.options.loop_max_substep_s,
            );
            let lp = lumped_loop::pressures(l, heart, lumped, t_new);
            self.pv = lp.venous;
            self.p_pulmonary_veins = lp.pulmonary_veins;
            self.end_interval();
        }
    }

    fn end_interval(&mut self) {
        self.loop_time = 0.0;
        self.loop_venous_volume = 0.0;
        self.loop_mitral_volume = 0.0;
        self.loop_steps = 0;
    }

    /// Apply the baroreflex's effect at the beat boundary `t`: the next beat's length, both ventricles' peak
    /// elastance, the peripheral resistance (terminals' Rs and the leakage), and the veins' zero-pressure volume
    /// (the venous compartment of `lumped` gives up the shift; its pressure follows, with the loop `l`).
    pub fn apply_reflex(&mut self, e: &ReflexEffect, t: f64, lumped: &mut LumpedState, l: Option<&LoopModel>) {
        let ef = &mut self.effectors;
        ef.heart.beat_start = t;
        ef.heart.period = e.rr_interval_s;
        ef.heart.left.e_max = crate::units::mmhg_per_ml_to_cgs(e.elv_max_mmhg_ml);
        ef.heart.right.e_max = crate::units::mmhg_per_ml_to_cgs(e.erv_max_mmhg_ml);
        let ratio = e.svr_scale / ef.svr_scale;
        for t in &mut ef.terminals {
            t.rs *= ratio;
        }
        for phi in &mut ef.phi {
            *phi /= ratio;
        }
        ef.svr_scale = e.svr_scale;
        let shift = e.venous_unstressed_change_ml - ef.venous_unstressed_shift;
        lumped.venous -= shift;
        ef.venous_unstressed_shift = e.venous_unstressed_change_ml;
        if let Some(l) = l {
            self.pv = lumped.venous / l.c_v;
        }
    }
}
