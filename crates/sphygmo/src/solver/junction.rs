//! Junctions (2.3.1)–(2.3.13): one parent into any number of daughters, with Wolf's and Pedley's losses.
//!
//! At the new time level the end node of every branch k has the velocity of its outgoing characteristic
//! u_k = u*_k − σ_k g_k (P_k − P*_k) (see [`super::characteristic`]), and together the branches satisfy
//! - unsteady continuity over the control volume (2.3.3): Σ_k n_k x_k ∂A_k/∂t − Q_1 + Σ_d n_d Q_d = 0, a mirrored
//!   daughter counted twice (n_d = 2). The control volume includes the half cells of the end nodes, and the Q_k are
//!   the interior scheme's own fluxes through the first interface inside each branch, so that the junction and
//!   the segments together conserve volume to round-off ([`super::characteristic::HalfCell`]);
//! - unsteady Bernoulli with losses along each parent→daughter path (2.3.8)–(2.3.9):
//!   ρx₁∂U₁/∂t + ρxₙ∂Uₙ/∂t + Pₙ + ½ρ(Uₙ²fₙ + Uₙ|Uₙ|kₙ) − P₁ − ½ρU₁² + ½ρλₙUₙ|U₁Uₙ|^½ = 0.
//!
//! The thesis discretizes these in an explicit predictor–corrector form (2.3.12)–(2.3.13) that averages the
//! velocities the N−1 energy equations give for the parent. Here the same equations are solved together, implicitly
//! (backward Euler in the ∂/∂t terms), by Newton's method on the branch pressures with an analytic Jacobian, so that
//! continuity holds to the solver's tolerance at every step for any number of daughters (DESIGN-NOTES.md).
//!
//! A stenosis junction (one daughter) adds Young and Tsai's ΔP(Q, dQ/dt) ([`super::stenosis`]) to its energy
//! equation, Q = A₁U₁ the parent's outflow and dQ/dt by backward Euler, solved in the same Newton iteration.

use super::characteristic::{Characteristic, HalfCell};
use super::fields::NodeFields;
use super::model::JunctionModel;
use super::tube_law::TubeLaw;

/// Regularization of |U₁Uₙ|^½ at zero flow (cm/s), so that Newton's Jacobian stays finite.
const EPS_U: f64 = 1e-3;
const MAX_ITER: usize = 30;

/// Per-junction scratch, sized once.
#[derive(Debug, Clone)]
pub struct JunctionScratch {
    pub chars: Vec<Characteristic>,
    pub cells: Vec<HalfCell>,
    p: Vec<f64>,
    res: Vec<f64>,
    jac: Vec<f64>,
    /// The branches' time-n pressures of the previous call (NaN before the first): Newton starts from the
    /// pressures extrapolated linearly in time, which saves about one iteration a step.
    previous_old_p: Vec<f64>,
}

impl JunctionScratch {
    pub fn new(branches: usize) -> Self {
        let dummy = Characteristic { u_star: 0.0, p_star: 0.0, g: 0.0, sigma: 1.0 };
        let cell = HalfCell {
            end: super::characteristic::End::Distal,
            interface_flux: 0.0,
            half_dx: 0.0,
            a_old: 0.0,
            leakage: 0.0,
        };
        JunctionScratch {
            chars: vec![dummy; branches],
            cells: vec![cell; branches],
            p: vec![0.0; branches],
            res: vec![0.0; branches],
            jac: vec![0.0; branches * branches],
            previous_old_p: vec![f64::NAN; branches],
        }
    }
}

/// The solved end state of one branch.
#[derive(Debug, Clone, Copy)]
pub struct BranchEnd {
    pub u: f64,
    pub a: f64,
    pub p: f64,
}

/// The pressure scale (dyn/cm², 1 mmHg) below which the boundary Newton iterations' relative step tolerance stops
/// shrinking. Above it (every physiological state) the tolerance is relative to the pressure, as before.
pub(crate) const PRESSURE_TOLERANCE_FLOOR: f64 = crate::units::DYN_CM2_PER_MMHG;

/// Solve one junction. `law[k]` is branch k's end node's tube law over the step, and `old.u[k]`, `old.a[k]`,
/// `old.p[k]` its time-n values (indexed by branch, not by node); the characteristics and half cells are in
/// `scratch`. Writes the new end states into `out`. Returns the number of Newton iterations, or None if it did not
/// converge.
pub fn solve(
    j: &JunctionModel,
    law: &[TubeLaw],
    old: &NodeFields,
    rho: f64,
    dt: f64,
    scratch: &mut JunctionScratch,
    out: &mut [BranchEnd],
) -> Option<usize> {
    let m = j.branches.len();
    let NodeFields { u: old_u, a: old_a, p: old_p } = *old;
    let JunctionScratch { chars, cells, p, res, jac, previous_old_p } = scratch;
    for k in 0..m {
        // 2Pⁿ − Pⁿ⁻¹ where the previous call's pressures are known (only the start: the solution is Newton's).
        let guess = 2.0 * old_p[k] - previous_old_p[k];
        p[k] = if guess.is_finite() { guess } else { old_p[k] };
        previous_old_p[k] = old_p[k];
    }
    // The step tolerance is relative to the pressures, but never below 1e-11 mmHg: at rest at exactly zero gauge
    // pressure (a prescribed inflow that stops, openBF's Pext = Pout = 0), a relative tolerance of 1e-11 dyn/cm²
    // asks for more than round-off in the energy equations allows, and Newton would "fail" on a trivial state.
    let p_scale = old_p.iter().take(m).fold(0.0f64, |s, x| s.max(x.abs())).max(PRESSURE_TOLERANCE_FLOOR);
    // A stenosis junction's flow at time n, for the backward-Euler dQ/dt of its inertial term.
    let q_old = old_a[0] * old_u[0];
    for iter in 0..MAX_ITER {
        // Branch states at the current iterate.
        let u0 = chars[0].velocity(p[0]);
        let du0 = chars[0].du_dp();
        // Continuity (row 0).
        res[0] = 0.0;
        jac[..m * m].fill(0.0);
        for k in 0..m {
            let b = &j.branches[k];
            let (ak, dadp) = law[k].area_and_compliance(p[k]);
            let sign = if k == 0 { -1.0 } else { b.count };
            res[0] += b.count * b.x * (ak - old_a[k]) / dt + sign * cells[k].face_flux(ak, dt);
            jac[k] = (b.count * b.x / dt + sign * cells[k].dflux_da(dt)) * dadp;
        }
        // Energy along parent → daughter d (rows 1..m−1).
        for d in 1..m {
            let b = &j.branches[d];
            let ud = chars[d].velocity(p[d]);
            let dud = chars[d].du_dp();
            let psi = (u0 * u0 * ud * ud + EPS_U.powi(4)).sqrt().sqrt();
            let dpsi_du0 = 0.5 * u0 * ud * ud / psi.powi(3);
            let dpsi_dud = 0.5 * ud * u0 * u0 / psi.powi(3);
            let x0 = j.branches[0].x;
            res[d] = rho * x0 * (u0 - old_u[0]) / dt
                + rho * b.x * (ud - old_u[d]) / dt
                + p[d]
                + 0.5 * rho * (ud * ud * b.f + ud * ud.abs() * b.k)
                - p[0]
                - 0.5 * rho * u0 * u0
                + 0.5 * rho * b.lambda * ud * psi;
            jac[d * m] = (rho * x0 / dt - rho * u0 + 0.5 * rho * b.lambda * ud * dpsi_du0) * du0 - 1.0;
            if let Some(st) = &j.stenosis {
                // + ΔP(Q, dQ/dt), Q = A₁U₁ the parent's outflow (validated: one daughter).
                let (a0, da0) = law[0].area_and_compliance(p[0]);
                let q = a0 * u0;
                res[d] += st.pressure_drop(q, (q - q_old) / dt);
                let dq_dp0 = da0 * u0 + a0 * du0;
                jac[d * m] += (st.viscous + 2.0 * st.turbulent * q.abs() + st.inertance / dt) * dq_dp0;
            }
            jac[d * m + d] =
                (rho * b.x / dt + rho * (ud * b.f + ud.abs() * b.k) + 0.5 * rho * b.lambda * (psi + ud * dpsi_dud))
                    * dud
                    + 1.0;
        }
        // Newton step: solve jac · δ = −res in place (Gaussian elimination with partial pivoting).
        for x in res[..m].iter_mut() {
            *x = -*x;
        }
        if !solve_dense(&mut jac[..m * m], &mut res[..m], m) {
            return None;
        }
        let mut max_step = 0.0f64;
        for k in 0..m {
            p[k] += res[k];
            max_step = max_step.max(res[k].abs());
        }
        if !p[..m].iter().all(|x| x.is_finite()) {
            return None;
        }
        if max_step <= 1e-11 * p_scale {
            for k in 0..m {
                out[k] = BranchEnd { u: chars[k].velocity(p[k]), a: law[k].area(p[k]), p: p[k] };
            }
            return Some(iter + 1);
        }
    }
    None
}

/// Solve the m×m system a·x = b in place (b becomes x). Row-major a. False if singular.
fn solve_dense(a: &mut [f64], b: &mut [f64], m: usize) -> bool {
    for col in 0..m {
        let pivot = (col..m).max_by(|&r1, &r2| a[r1 * m + col].abs().total_cmp(&a[r2 * m + col].abs())).unwrap();
        if a[pivot * m + col] == 0.0 || !a[pivot * m + col].is_finite() {
            return false;
        }
        if pivot != col {
            for c in 0..m {
                a.swap(pivot * m + c, col * m + c);
            }
            b.swap(pivot, col);
        }
        let d = a[col * m + col];
        for row in col + 1..m {
            let factor = a[row * m + col] / d;
            if factor != 0.0 {
                for c in col..m {
                    a[row * m + c] -= factor * a[col * m + c];
                }
                b[row] -= factor * b[col];
            }
        }
    }
    for col in (0..m).rev() {
        let mut s = b[col];
        for c in col + 1..m {
            s -= a[col * m + c] * b[c];
        }
        b[col] = s / a[col * m + col];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dense_solver_matches_a_known_system() {
        let mut a = vec![0.0, 2.0, 1.0, 1.0, 1.0, 1.0, 2.0, 1.0, 3.0];
        let mut b = vec![5.0, 5.0, 12.0];
        assert!(solve_dense(&mut a, &mut b, 3));
        for (x, e) in b.iter().zip([1.0, 1.0, 3.0]) {
            assert!((x - e).abs() < 1e-12, "{b:?}");
        }
    }
}
