//! Terminal three-element windkessels (Figure 2.13, (2.3.22)–(2.3.25)), coupled to the tree by the characteristic
//! that leaves it (2.3.38)–(2.3.43).
//!
//! Z0 in series with Rs ∥ Cs: Q = (P − Pc)/Z0 (2.3.23) and, as in the thesis's discrete form (2.3.41), the
//! compliance sits across Pc − Pv, so its charge X = Pc − Pv obeys Cs dX/dt = Q − X/Rs (2.3.22).
//!
//! The terminal node's pressure comes from its outgoing characteristic and Z0, P − Pv − X = Z0·uA, which is what
//! makes a matched terminal (Z0 = ρc/A) free of reflection; the compliance is charged with what the node's half
//! cell passes on ([`super::characteristic::HalfCell`]), so that volume is conserved to round-off. Cs is integrated
//! implicitly (backward Euler in the inflow, trapezoidal in the discharge through Rs; the thesis's (2.3.41) is forward
//! Euler). The blood leaving through Rs goes to the venous compartment; Cs·X is the blood the terminal holds.
//!
//! With Z0 = 0 the same solver is a 2-element windkessel Rs∥Cs; with Rs = Cs = 0 it is a pure resistance Z0 (the
//! reflection-coefficient terminal, Z0 = ρc0/A0·(1 + Rt)/(1 − Rt)).

use super::characteristic::{Characteristic, HalfCell};
use super::model::TerminalModel;
use super::tube_law::TubeLaw;

/// The terminal node's new state and the charge across Cs.
#[derive(Debug, Clone, Copy)]
pub struct TerminalSolution {
    pub u: f64,
    pub a: f64,
    pub p: f64,
    pub charge: f64,
    /// Volume passed through Rs to the veins over the step (cm³, one copy).
    pub outflow_volume: f64,
}

/// Solve one terminal for the step `dt`, from its charge X at time n.
#[allow(clippy::too_many_arguments)]
pub fn solve(
    t: &TerminalModel,
    law: &TubeLaw,
    ch: &Characteristic,
    cell: &HalfCell,
    p_old: f64,
    charge: f64,
    pv: f64,
    dt: f64,
) -> Option<TerminalSolution> {
    // The charge X' after the step, as an affine function of the flow q' the half cell passes: X' = x0 + g·q'.
    // Cs (X' − X)/dt = q' − (X + X')/(2Rs)  ⇒  X' = (X·β + q')/α. A pure resistance (Rs = 0, the
    // reflection-coefficient terminal) stores nothing: X' = 0, and all of q' leaves the tree.
    let resistive = t.rs == 0.0;
    let (x0, g) = if resistive {
        (0.0, 0.0)
    } else {
        let alpha = t.cs / dt + 0.5 / t.rs;
        let beta = t.cs / dt - 0.5 / t.rs;
        (charge * beta / alpha, 1.0 / alpha)
    };
    let mut p = p_old;
    for _ in 0..30 {
        let u = ch.velocity(p);
        let (a, dadp) = law.area_and_compliance(p);
        let x = x0 + g * cell.face_flux(a, dt);
        // P − Pv − X' = Z0·u·A.
        let r = p - pv - x - t.z0 * u * a;
        let dr = 1.0 - g * cell.dflux_da(dt) * dadp - t.z0 * (ch.du_dp() * a + u * dadp);
        let step = -r / dr;
        p += step;
        if !p.is_finite() {
            return None;
        }
        if step.abs() <= 1e-11 * p.abs().max(super::junction::PRESSURE_TOLERANCE_FLOOR) {
            let a = law.area(p);
            let q = cell.face_flux(a, dt);
            let x = x0 + g * q;
            let outflow_volume = if resistive { dt * q } else { dt * 0.5 * (x + charge) / t.rs };
            return Some(TerminalSolution { u: ch.velocity(p), a, p, charge: x, outflow_volume });
        }
    }
    None
}
