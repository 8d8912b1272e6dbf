//! Energy loss at a junction with Wolf's and Pedley's terms (thesis Section 2.3.1, (2.3.1)–(2.3.11); issue #14).
//!
//! **Modelled.** A parent (20 cm, 4 cm², c0 = 500 cm/s) into two daughters (20 cm, 2 cm², c0 = 600 cm/s), blood of
//! density 1.04 g/cm³ and viscosity 0.04 P (Poiseuille friction, elastic walls), entry lengths 0.5 cm, Pedley's
//! C = 1.85 on both daughters, Wolf's contraction Kc = 1 on daughter 1 and Kc = 0.8 on daughter 2. The daughters end
//! in resistive terminals that carry the reference (Murray) flow Q_ref = 100 ml/s each at the reference pressure
//! difference of 75 mmHg (80 mmHg rest pressure, 5 mmHg venous). A constant inflow Q (ramped in over 0.2 s) is run to
//! steady state (3 s: the tree's RC time is 0.26 s and its waves leave through the terminals), for Q = 2 Q_ref and
//! Q = Q_ref.
//!
//! **Measured.** The total pressure H = P + ½ρU² at the parent's end node and at each daughter's first node; the
//! drop ΔH_n = H_1 − H_n (mmHg); and the junction's mass balance (U₁A₁ − ΣU_nA_n)/(U₁A₁).
//!
//! **Oracle**, written from the thesis's text. At steady state the ∂U/∂t terms of the energy equations (2.3.8),
//! (2.3.9) vanish, and they read
//!
//!   P_n + ½ρ(U_n² f_n + U_n|U_n| k_n) − P_1 − ½ρU_1² + ½ρ U_n |U_1 U_n|^½ λ_n = 0,
//!
//! with Wolf's factors k = (1 − 1/Kc)², f = 1/Kc² (2.3.10)–(2.3.11) and Pedley's
//! λ_n = (16C/√2) [(1/Re₁)(D₁/D_n)(L_n/D_n)]^½ (2.3.6). Hence
//!
//!   ΔH_n = ½ρ [ (f_n − 1) U_n² + k_n U_n|U_n| + λ_n U_n |U_1 U_n|^½ ],
//!
//! evaluated with the measured U_1, U_n. Re₁ = U₁D₁/ν: as the model documents (DESIGN-NOTES, "Junctions are solved
//! implicitly"; Section 2.3.1.c), λ is held constant, with U₁ the parent's reference (Murray) velocity Q_ref/A₁ at its
//! distal end, D = 2√(A0/π) from the reference areas and L_n the daughter's length outside the junction's control
//! volume (20 cm less its entry length x_n = 0.5 cm: the length the model simulates; with the full 20 cm the
//! oracle's λ is 1.3 % larger and ΔH to daughter 1 misses by 1.26 %, which is how this convention was found). At Q = 2 Q_ref the instantaneous
//! Reynolds number is the reference one; at Q = Q_ref it is half, and the thesis's instantaneous λ would be √2 larger:
//! the case checks the held-constant λ the model documents.
//!
//! This compares the solver's steady state with the thesis's closed form; it verifies the implementation (the
//! constants, the sign conventions, the Newton solution and the coupling to the branches), not the physics of
//! Wolf's and Pedley's correlations themselves.

use super::cases::{constant_inflow, tube_network, wave_options, Tube, MATCHED};
use super::CaseResult;
use crate::network::Network;
use crate::solver::{Model, Parameters, Solver, SolverError};
use crate::units::DYN_CM2_PER_MMHG;

const REST_MMHG: f64 = 80.0;
const VENOUS_MMHG: f64 = 5.0;
/// Reference flow of each daughter (ml/s).
const Q_REF: f64 = 100.0;
const PEDLEY_C: f64 = 1.85;
const KC: [f64; 2] = [1.0, 0.8];
const DX_CM: f64 = 0.5;

/// The junction's network with contraction coefficients `kc` for the two daughters.
pub fn junction_network(kc: [f64; 2]) -> Network {
    let tubes = [Tube::uniform(20.0, 4.0, 500.0), Tube::uniform(20.0, 2.0, 600.0), Tube::uniform(20.0, 2.0, 600.0)];
    let mut d = tube_network(&tubes, MATCHED, DX_CM, 0.04).description().clone();
    d.reference.pressure_mmhg = REST_MMHG;
    d.reference.venous_pressure_mmhg = VENOUS_MMHG;
    (d.heart, d.lumped_loop) = (None, None);
    let rho = d.blood.density_g_cm3;
    for t in &mut d.terminals {
        // Z0 + Rs carries Q_REF at the reference pressure difference.
        let z0_pru = rho * 600.0 / 2.0 / DYN_CM2_PER_MMHG;
        t.resistance_pru = Some((REST_MMHG - VENOUS_MMHG) / Q_REF - z0_pru);
    }
    let j = &mut d.junctions[0];
    j.parent_entry_length_cm = 0.5;
    for (daughter, &k) in j.daughters.iter_mut().zip(&kc) {
        daughter.contraction = k;
        daughter.entry_length_cm = 0.5;
        daughter.pedley_c = PEDLEY_C;
    }
    // The inflow is replaced per run; a placeholder here.
    d.inlet = Some(constant_inflow(1.0));
    Network::new(d).expect("a valid junction")
}

/// The steady end states: (P mmHg·DYN, U, A) of the parent's end and of each daughter's first node, in CGS.
pub struct SteadyJunction {
    pub parent: (f64, f64, f64),
    pub daughters: [(f64, f64, f64); 2],
    /// Largest change of the end pressures over the last 0.1 s (mmHg).
    pub drift_mmhg: f64,
}

/// Run `net` with a constant inflow of `q` ml/s to steady state.
pub fn run_steady(net: &Network, q: f64) -> Result<SteadyJunction, SolverError> {
    let mut d = net.description().clone();
    d.inlet = Some(constant_inflow(q));
    let net = Network::new(d).expect("a valid junction");
    let options = crate::solver::SolverOptions { initial_pressure_mmhg: REST_MMHG, ..wave_options() };
    let mut sim = Solver::new(Model::new(&net, &Parameters::nominal(&net), options));
    let ends = |sim: &Solver| {
        let m = sim.model();
        let s = sim.state();
        let node = |i: usize| (s.p[i], s.u[i], s.a[i]);
        let parent = node(m.segments[0].offset + m.segments[0].nodes - 1);
        (parent, [node(m.segments[1].offset), node(m.segments[2].offset)])
    };
    let (t_check, t_end) = (2.9, 3.0);
    let mut before = None;
    while sim.state().t < t_end - 1e-12 {
        let t = sim.state().t;
        let limit = if t < t_check - 1e-12 { t_check - t } else { t_end - t };
        sim.step_at_most(limit)?;
        if before.is_none() && sim.state().t >= t_check - 1e-12 {
            before = Some(ends(&sim));
        }
    }
    let (parent, daughters) = ends(&sim);
    let (p0, d0) = before.expect("passed the check time");
    let drift = [(parent.0 - p0.0), (daughters[0].0 - d0[0].0), (daughters[1].0 - d0[1].0)]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        / DYN_CM2_PER_MMHG;
    Ok(SteadyJunction { parent, daughters, drift_mmhg: drift })
}

/// The thesis's steady loss ΔH_n (dyn/cm²) for a daughter of contraction `kc` and Pedley coefficient λ, at parent
/// and daughter velocities `u1`, `un`.
pub fn thesis_loss(rho: f64, kc: f64, lambda: f64, u1: f64, un: f64) -> f64 {
    let k = (1.0 - 1.0 / kc).powi(2); // (2.3.10)
    let f = (1.0 / kc).powi(2); // (2.3.11)
    0.5 * rho * ((f - 1.0) * un * un + k * un * un.abs() + lambda * un * (u1 * un).abs().sqrt())
}

/// Pedley's λ (2.3.6) of a daughter of area `an` and length `ln` below a parent of area `a1` carrying the reference
/// flow `q1` (ml/s), kinematic viscosity `nu`.
pub fn pedley_lambda(c: f64, a1: f64, an: f64, ln: f64, q1: f64, nu: f64) -> f64 {
    let (d1, dn) = (2.0 * (a1 / std::f64::consts::PI).sqrt(), 2.0 * (an / std::f64::consts::PI).sqrt());
    let re1 = (q1 / a1) * d1 / nu;
    16.0 * c / std::f64::consts::SQRT_2 * ((1.0 / re1) * (d1 / dn) * (ln / dn)).sqrt()
}

/// Tolerances: ΔH relative, mass balance absolute. Measured: 7e-7 and 2e-7 (the ∂U/∂t and ∂A/∂t terms left at 3 s,
/// where the end pressures still move by 2e-4 mmHg in 0.1 s; Newton's tolerance is 1e-11). Leaving out Pedley's
/// term, or Kc = 0.75 in the model against 0.8 in the oracle, misses by percents (`a_perturbed_model_or_oracle_fails`).
pub const LOSS_TOLERANCE: f64 = 1e-5;
pub const MASS_TOLERANCE: f64 = 1e-6;

/// ΔH to each daughter at two flows against the thesis's closed form, and the junction's mass balance.
pub fn junction_losses_with(kc_model: [f64; 2], kc_oracle: [f64; 2]) -> Vec<CaseResult> {
    let case = "junction losses (2.3.8)-(2.3.11)";
    let net = junction_network(kc_model);
    let d = net.description();
    let (rho, nu) = (d.blood.density_g_cm3, d.blood.viscosity_poise / d.blood.density_g_cm3);
    let q1_ref = 2.0 * Q_REF;
    let mut out = Vec::new();
    for q in [2.0 * Q_REF, Q_REF] {
        let label = |what: &str| format!("Q = {q} ml/s: {what}");
        let quantities = [
            label(&format!("ΔH to daughter 1, Kc = {} (mmHg)", kc_oracle[0])),
            label(&format!("ΔH to daughter 2, Kc = {} (mmHg)", kc_oracle[1])),
            label("mass imbalance (relative)"),
        ];
        let Ok(s) = run_steady(&net, q) else {
            for qn in &quantities {
                out.push(CaseResult::new(case, qn, 1.0, f64::NAN, LOSS_TOLERANCE));
            }
            continue;
        };
        let (p1, u1, a1) = s.parent;
        let h1 = p1 + 0.5 * rho * u1 * u1;
        let mut inflow_out = 0.0;
        for (n, &(pn, un, an)) in s.daughters.iter().enumerate() {
            // L_n: the daughter's length outside the junction's control volume, which takes its entry length x_n.
            let entry = d.junctions[0].daughters[n].entry_length_cm;
            let ln = d.segments[n + 1].length_cm - entry;
            let (a1_ref, an_ref) = (d.segments[0].distal_area_cm2, d.segments[n + 1].proximal_area_cm2);
            let lambda = pedley_lambda(PEDLEY_C, a1_ref, an_ref, ln, q1_ref, nu);
            let expected = thesis_loss(rho, kc_oracle[n], lambda, u1, un) / DYN_CM2_PER_MMHG;
            let got = (h1 - (pn + 0.5 * rho * un * un)) / DYN_CM2_PER_MMHG;
            out.push(CaseResult::new(case, &quantities[n], expected, got, LOSS_TOLERANCE));
            inflow_out += un * an;
        }
        out.push(CaseResult::new(case, &quantities[2], 0.0, (u1 * a1 - inflow_out) / (u1 * a1), MASS_TOLERANCE));
    }
    out
}

/// The case as `sphygmo verify` runs it.
pub fn junction_losses() -> Vec<CaseResult> {
    junction_losses_with(KC, KC)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_case_passes_and_reaches_a_steady_state() {
        let r = junction_losses();
        assert!(r.iter().all(|c| c.pass), "{r:#?}");
        let s = run_steady(&junction_network(KC), 2.0 * Q_REF).expect("runs");
        assert!(s.drift_mmhg < 1e-3, "{}", s.drift_mmhg);
        // The losses are not small: Wolf's and Pedley's terms move the daughters' total pressure by mmHg.
        assert!(r[0].expected > 0.5 && r[1].expected > r[0].expected, "{r:#?}");
    }

    #[test]
    fn a_perturbed_model_or_oracle_fails() {
        // The model with Kc = 0.75 on daughter 2 against the oracle's 0.8.
        let r = junction_losses_with([1.0, 0.75], KC);
        assert!(!r[1].pass && !r[4].pass, "{r:#?}");
        // The oracle without Pedley's term.
        let net = junction_network(KC);
        let rho = net.description().blood.density_g_cm3;
        let s = run_steady(&net, 2.0 * Q_REF).expect("runs");
        let (p1, u1, _) = s.parent;
        let (pn, un, _) = s.daughters[0];
        let got = p1 + 0.5 * rho * u1 * u1 - (pn + 0.5 * rho * un * un);
        let without = thesis_loss(rho, 1.0, 0.0, u1, un);
        assert!((got - without).abs() > 0.1 * got.abs(), "{got} {without}");
    }
}
