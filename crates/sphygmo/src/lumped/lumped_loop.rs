//! The lumped venous and pulmonary loop with the right ventricle (2.4.1)–(2.4.8), Figure 2.15, on RK4.
//!
//! Compartments hold volume above their zero-pressure volume: venous V_v = C_v P_v, pulmonary arteries C_pa P_pa,
//! pulmonary veins C_pv P_pv; the right ventricle P_rv = E_rv(t)(V_rv − V0) + Pth with the left ventricle's
//! normalized activation (Section 2.4). Writing the right ventricle in volume rather than the thesis's
//! compliance form (2.4.2) is the same law and conserves volume exactly. The tricuspid and pulmonary valves are
//! diodes (2.4.5)–(2.4.6).
//!
//! The loop runs on its own clock (every few arterial steps, Section 2.4), driven by the arterial outflow q_b and the
//! mitral flow q_m averaged over its interval, so that exactly the volume the tree gave and the ventricle took is
//! exchanged: RK4 is linear in the right-hand side, and the compartments' derivatives sum to q_b − q_m at every
//! stage, so the loop's volume changes by exactly (q_b − q_m)·Δt. Stiffness (R_ro with the systolic right
//! ventricle: ~1 ms) is met by sub-steps.
//!
//! The baroreflex's venous limb (2.5.5) moves the venous zero-pressure volume by
//! `LoopModel::venous_unstressed_change`: the venous compartment keeps its volume, measured above the *nominal*
//! zero-pressure volume, and its pressure is (V_v − ΔV0)/C_v, so no blood is created or destroyed.
//!
//! [`initial_state`] is the starting point both the distributed driver and the lumped model use: venous pressure
//! `pv` (which sets the stressed blood volume), the right ventricle filled to its diastolic pressure–volume relation,
//! pulmonary veins 2 mmHg above the veins, pulmonary arteries 6 mmHg above those, the left ventricle filled to the
//! pulmonary venous pressure.

use crate::solver::model::{HeartModel, LoopModel};
use crate::solver::state::LumpedState;
use crate::units::mmhg_to_dyn_cm2;

/// Pressures and flows of the loop at one instant (dyn/cm², cm³/s).
#[derive(Debug, Clone, Copy)]
pub struct LoopPressures {
    pub venous: f64,
    pub right_ventricle: f64,
    pub pulmonary_arteries: f64,
    pub pulmonary_veins: f64,
}

pub fn pressures(l: &LoopModel, h: &HeartModel, s: &LumpedState, t: f64) -> LoopPressures {
    let e = HeartModel::elastance(&h.right, h.activation(t));
    LoopPressures {
        venous: (s.venous - l.venous_unstressed_change) / l.c_v,
        right_ventricle: e * (s.right_ventricle - h.right.v0) + h.pth,
        pulmonary_arteries: s.pulmonary_arteries / l.c_pa,
        pulmonary_veins: s.pulmonary_veins / l.c_pv,
    }
}

/// The loop's right-hand side (2.4.1)–(2.4.8) in volume form, driven by the arterial outflow q_b and the mitral
/// flow q_m (cm³/s); its components sum to q_b − q_m.
pub fn derivative(l: &LoopModel, h: &HeartModel, s: &LumpedState, t: f64, q_b: f64, q_m: f64) -> LumpedState {
    let p = pressures(l, h, s, t);
    let q_ri = ((p.venous - p.right_ventricle) / l.r_v).max(0.0);
    let q_ro = ((p.right_ventricle - p.pulmonary_arteries) / l.r_ro).max(0.0);
    let q_pa = (p.pulmonary_arteries - p.pulmonary_veins) / l.r_pa;
    LumpedState {
        venous: q_b - q_ri,
        right_ventricle: q_ri - q_ro,
        pulmonary_arteries: q_ro - q_pa,
        pulmonary_veins: q_pa - q_m,
    }
}

fn axpy(s: &LumpedState, k: &LumpedState, h: f64) -> LumpedState {
    LumpedState {
        venous: s.venous + h * k.venous,
        right_ventricle: s.right_ventricle + h * k.right_ventricle,
        pulmonary_arteries: s.pulmonary_arteries + h * k.pulmonary_arteries,
        pulmonary_veins: s.pulmonary_veins + h * k.pulmonary_veins,
    }
}

/// The run's starting point (see the module documentation), CGS.
#[derive(Debug, Clone, Copy)]
pub struct InitialFill {
    pub lumped: LumpedState,
    /// Left ventricular volume (cm³).
    pub lv_volume: f64,
    /// Pulmonary venous pressure (dyn/cm²).
    pub p_pulmonary_veins: f64,
}

/// The loop and left ventricle at the start of a run, from the venous pressure `pv` (dyn/cm²).
pub fn initial_state(l: &LoopModel, h: &HeartModel, pv: f64) -> InitialFill {
    let p_pulmonary_veins = pv + mmhg_to_dyn_cm2(2.0);
    InitialFill {
        lumped: LumpedState {
            venous: l.c_v * pv + l.venous_unstressed_change,
            right_ventricle: h.right.v0 + (pv - h.pth) / h.right.e_min,
            pulmonary_arteries: l.c_pa * (p_pulmonary_veins + mmhg_to_dyn_cm2(6.0)),
            pulmonary_veins: l.c_pv * p_pulmonary_veins,
        },
        lv_volume: h.left.v0 + (p_pulmonary_veins - h.pth) / h.left.e_min,
        p_pulmonary_veins,
    }
}

/// Advance the loop from `t` over `interval` with constant inflow q_b (from the arteries) and outflow q_m (to the
/// left ventricle).
pub fn advance(
    l: &LoopModel,
    h: &HeartModel,
    s: &LumpedState,
    t: f64,
    interval: f64,
    q_b: f64,
    q_m: f64,
    max_substep: f64,
) -> LumpedState {
    let n = (interval / max_substep).ceil().max(1.0) as usize;
    let dt = interval / n as f64;
    let mut y = *s;
    for i in 0..n {
        let t0 = t + i as f64 * dt;
        let k1 = derivative(l, h, &y, t0, q_b, q_m);
        let k2 = derivative(l, h, &axpy(&y, &k1, 0.5 * dt), t0 + 0.5 * dt, q_b, q_m);
        let k3 = derivative(l, h, &axpy(&y, &k2, 0.5 * dt), t0 + 0.5 * dt, q_b, q_m);
        let k4 = derivative(l, h, &axpy(&y, &k3, dt), t0 + dt, q_b, q_m);
        y = LumpedState {
            venous: y.venous + dt / 6.0 * (k1.venous + 2.0 * k2.venous + 2.0 * k3.venous + k4.venous),
            right_ventricle: y.right_ventricle
                + dt / 6.0
                    * (k1.right_ventricle + 2.0 * k2.right_ventricle + 2.0 * k3.right_ventricle + k4.right_ventricle),
            pulmonary_arteries: y.pulmonary_arteries
                + dt / 6.0
                    * (k1.pulmonary_arteries
                        + 2.0 * k2.pulmonary_arteries
                        + 2.0 * k3.pulmonary_arteries
                        + k4.pulmonary_arteries),
            pulmonary_veins: y.pulmonary_veins
                + dt / 6.0
                    * (k1.pulmonary_veins + 2.0 * k2.pulmonary_veins + 2.0 * k3.pulmonary_veins + k4.pulmonary_veins),
        };
    }
    y
}

/// Total volume held by the loop (cm³).
pub fn volume(s: &LumpedState) -> f64 {
    s.venous + s.right_ventricle + s.pulmonary_arteries + s.pulmonary_veins
}
