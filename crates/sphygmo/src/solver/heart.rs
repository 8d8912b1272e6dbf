//! The left ventricle and the aortic root (2.3.14)–(2.3.21), Section 2.3.2.a.
//!
//! The ventricle: P_lv = E*(t)(V − V0)(1 − σ·max(0, −dV/dt)) + Pth (2.3.21), E* a half sine between Emin and Emax
//! over the fraction Ω of the period. The σ term acts during ejection only (Suga's ejection effect; applied to
//! filling it would raise the diastolic pressure by a third at peak filling, which the thesis does not intend).
//!
//! The root node is held by the outgoing (backward) characteristic of the root segment and by:
//! - valve closed (phases 1 and 4): the sinus compliance, C_sinus dP₁/dt = −Q₁ (2.3.18), while the mitral valve
//!   fills the ventricle from the pulmonary veins, q = (P_pv − P_lv)/R_pv when positive (2.3.19);
//! - valve open (phases 2 and 3): the valve jet obeys unsteady Bernoulli, ρa dU/dt = P_lv − P₁ − ½ρU|U| (2.3.15)–
//!   (2.3.16), a = 3 root radii, and its flow Q_v = U·A₁ leaves the ventricle (2.3.17); flow reversal (phase 3)
//!   runs on the same equations until the backflow since opening reaches the valve's closing volume, then the valve
//!   closes and holds.
//!
//! The root node's velocity is its outgoing characteristic's; Q₁ is the flow its half cell takes
//! ([`super::characteristic::HalfCell`]). The sinus compliance stays on the root node in every phase,
//! Q_v = Q₁ + C_sinus dP₁/dt, so that blood volume is accounted for exactly (the thesis switches it in only in diastole, which loses or gains C_sinus·ΔP₁ each beat),
//! and the backflow of phase 3 returns to the ventricle (the thesis lets it vanish into the sinuses).
//! See DESIGN-NOTES.md for both choices. Each phase is an implicit scalar equation in the root pressure, solved by
//! Newton's method.

use super::characteristic::{Characteristic, HalfCell};
use super::model::{HeartModel, VentricleModel};
use super::state::{AorticValve, LeftVentricle};
use super::tube_law::TubeLaw;

/// The new root node state and the ventricle's.
#[derive(Debug, Clone, Copy)]
pub struct HeartSolution {
    pub u: f64,
    pub a: f64,
    pub p: f64,
    pub lv: LeftVentricle,
    /// Volume drawn from the pulmonary veins through the mitral valve over the step (cm³).
    pub mitral_volume: f64,
}

/// Ventricular pressure for volume `v`, outflow `q_out` (= −dV/dt) and activation-dependent elastance `e`.
#[inline]
pub fn ventricular_pressure(lv: &VentricleModel, e: f64, v: f64, q_out: f64, pth: f64) -> f64 {
    e * (v - lv.v0) * (1.0 - lv.sigma * q_out.max(0.0)) + pth
}

/// The valve jet's unsteady Bernoulli law (2.3.15): ρa dU/dt = P_lv − P_root − ½ρU|U|. Returns the right-hand side
/// (dyn/cm²) for jet velocity `u` (cm/s); shared by this boundary and the lumped model.
#[inline]
pub fn valve_jet_drive(rho: f64, p_lv: f64, p_root: f64, u: f64) -> f64 {
    p_lv - p_root - 0.5 * rho * u * u.abs()
}

/// Advance the root and the ventricle from time t to t + dt.
#[allow(clippy::too_many_arguments)]
pub fn solve(
    h: &HeartModel,
    law: &TubeLaw,
    ch: &Characteristic,
    cell: &HalfCell,
    lv: &LeftVentricle,
    p_root_old: f64,
    p_pulmonary_veins: f64,
    r_mitral: f64,
    rho: f64,
    t_new: f64,
    dt: f64,
) -> Option<HeartSolution> {
    let e = HeartModel::elastance(&h.left, h.activation(t_new));
    let mut valve = lv.valve;
    // Opening: the ventricle, isovolumic at its present volume, exceeds the root pressure.
    if valve == AorticValve::Closed && ventricular_pressure(&h.left, e, lv.volume, 0.0, h.pth) > p_root_old {
        valve = AorticValve::Open { backflow: 0.0 };
    }
    // Flow into the root segment: what its first half cell takes from the valve side.
    let root_flow = |p: f64| cell.face_flux(law.area(p), dt);
    match valve {
        AorticValve::Closed => {
            // Root: C_sinus (P − P_old)/dt + Q₁(P) = 0.
            let p = newton(p_root_old, |p| h.c_sinus * (p - p_root_old) / dt + root_flow(p))?;
            // Mitral filling, implicit in the ventricle's volume: V' = V + dt (P_pv − P_lv(V'))/R.
            let p_iso = ventricular_pressure(&h.left, e, lv.volume, 0.0, h.pth);
            let (v, q_m) = if p_pulmonary_veins > p_iso {
                let v = (lv.volume + dt * (p_pulmonary_veins - h.pth + e * h.left.v0) / r_mitral)
                    / (1.0 + dt * e / r_mitral);
                (v, (v - lv.volume) / dt)
            } else {
                (lv.volume, 0.0)
            };
            let lv_new = LeftVentricle {
                volume: v,
                pressure: ventricular_pressure(&h.left, e, v, 0.0, h.pth),
                valve_flow: 0.0,
                valve_velocity: 0.0,
                mitral_flow: q_m,
                valve,
            };
            Some(HeartSolution { u: ch.velocity(p), a: law.area(p), p, lv: lv_new, mitral_volume: q_m * dt })
        }
        AorticValve::Open { backflow } => {
            // Valve flow from the root's balance: Q_v = C_sinus (P − P_old)/dt + Q₁(P); then Bernoulli in P.
            let valve_flow = |p: f64| h.c_sinus * (p - p_root_old) / dt + root_flow(p);
            let residual = |p: f64| {
                let qv = valve_flow(p);
                let uv = qv / law.area(p);
                let v = lv.volume - dt * qv;
                let plv = ventricular_pressure(&h.left, e, v, qv, h.pth);
                rho * h.inertance_length * (uv - lv.valve_velocity) / dt - valve_jet_drive(rho, plv, p, uv)
            };
            let p = newton(p_root_old, residual)?;
            let qv = valve_flow(p);
            let v = lv.volume - dt * qv;
            let backflow = backflow + (-qv).max(0.0) * dt;
            let valve = if backflow >= h.closing_volume && qv < 0.0 {
                AorticValve::Closed
            } else {
                AorticValve::Open { backflow }
            };
            let lv_new = LeftVentricle {
                volume: v,
                pressure: ventricular_pressure(&h.left, e, v, qv, h.pth),
                valve_flow: qv,
                valve_velocity: qv / law.area(p),
                mitral_flow: 0.0,
                valve,
            };
            Some(HeartSolution { u: ch.velocity(p), a: law.area(p), p, lv: lv_new, mitral_volume: 0.0 })
        }
    }
}

/// Scalar Newton with a central-difference derivative, from `p0`. Pressures in dyn/cm².
fn newton(p0: f64, f: impl Fn(f64) -> f64) -> Option<f64> {
    let mut p = p0;
    for _ in 0..40 {
        let r = f(p);
        let h = 1e-6 * p.abs().max(100.0);
        let d = (f(p + h) - f(p - h)) / (2.0 * h);
        if !(d.is_finite() && d != 0.0 && r.is_finite()) {
            return None;
        }
        let step = -r / d;
        p += step;
        if step.abs() <= 1e-10 * p.abs().max(super::junction::PRESSURE_TOLERANCE_FLOOR) {
            return Some(p);
        }
    }
    None
}
