//! Interior nodes: the MacCormack predictor–corrector (2.2.11)–(2.2.12) on [u, A] with flux [u²/2 + P/ρ, uA] and
//! source [F, Ψ] (2.2.4)–(2.2.7), friction F = (kπμu + 4πμI)/(ρA) (2.2.25, k = 8 or 2(γ+2) for an assumed
//! profile, I the Zielke convolution, zero for steady friction) and transmural leakage Ψ = Φ(P − Pv) (2.2.3).
//! Forward differences in the predictor, backward in the corrector, as the thesis writes it. Predicted and corrected
//! areas are at the new time level, so both are turned into pressures with the wall's creep of the step
//! (A = gain·Aᵉ + history).
//!
//! One call updates the interior nodes 1..n−2 of one segment into the new fields ([`NodeFieldsMut`]); the end nodes
//! belong to the boundary conditions. No allocation: the predictor lives in caller-provided scratch.

use super::fields::{NodeFields, NodeFieldsMut, StepInputs};
use super::model::Model;
use super::tube_law::{ElasticLaw, Exponential, Laplace, LawKind, Mixed};

/// Scratch for one segment's predictor, sized for the longest segment.
#[derive(Debug, Clone)]
pub struct InteriorScratch {
    u: Vec<f64>,
    a: Vec<f64>,
    p: Vec<f64>,
    /// The corrected nodes' signal speeds |u| + c (infinite where a node is unsound).
    speed: Vec<f64>,
}

impl InteriorScratch {
    pub fn new(max_nodes: usize) -> Self {
        let v = vec![0.0; max_nodes];
        InteriorScratch { u: v.clone(), a: v.clone(), p: v.clone(), speed: v }
    }
}

/// Friction F = (kπμu + 4πμI)/(ρA) (2.2.25) in cm/s²: the steady term (k = 8, Poiseuille's, or 2(γ+2) for an
/// assumed velocity profile, [`crate::kernels::zielke::profile_steady_factor`]), and Zielke's frequency-dependent
/// term with I = ∫ u̇ W dt' (cm/s; zero for steady friction).
#[inline]
pub fn friction(model: &Model, u: f64, a: f64, convolution: f64) -> f64 {
    crate::kernels::zielke::friction_from_area(u, convolution, a, model.rho, model.mu, model.friction_steady_factor)
}

/// What the interior update of one segment exchanged over a step.
#[derive(Debug, Clone, Copy)]
pub struct InteriorExchange {
    /// Volume lost to leakage by the interior nodes (cm³, one copy), as the scheme removes it.
    pub leaked: f64,
    /// The scheme's effective fluxes (cm³/s) through its first and last interfaces: the interior nodes' volume
    /// changes by exactly dt·(proximal − distal) − leaked. MacCormack's are ½(Q₁ⁿ + Q̄₀) and ½(Qₙ₋₁ⁿ + Q̄ₙ₋₂).
    pub proximal_flux: f64,
    pub distal_flux: f64,
    /// The largest signal speed |u| + c (cm/s) over the interior nodes at the new time level, for the Courant
    /// limit of the next step; infinite if any of them diverged (non-positive area, pressure outside −50…400
    /// mmHg, supercritical flow, NaN), which the divergence scan then describes.
    pub max_speed: f64,
}

/// Advance the interior of segment `s` over the step `step`, from the time-n fields `old` into `new` (nodes
/// 1..n−2 of the segment only). One loop per kind of tube law ([`ElasticLaw`]), each compiled for baseline x86-64
/// and for AVX2 and chosen at run time (the same IEEE operations in the same order either way).
pub fn advance_segment(
    step: &StepInputs,
    s: usize,
    old: NodeFields,
    new: NodeFieldsMut,
    scratch: &mut InteriorScratch,
) -> InteriorExchange {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { advance_segment_avx2(step, s, old, new, scratch) };
        }
    }
    advance_segment_by_law(step, s, old, new, scratch)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn advance_segment_avx2(
    step: &StepInputs,
    s: usize,
    old: NodeFields,
    new: NodeFieldsMut,
    scratch: &mut InteriorScratch,
) -> InteriorExchange {
    advance_segment_by_law(step, s, old, new, scratch)
}

#[inline(always)]
fn advance_segment_by_law(
    step: &StepInputs,
    s: usize,
    old: NodeFields,
    new: NodeFieldsMut,
    scratch: &mut InteriorScratch,
) -> InteriorExchange {
    // Creep: the corrected nodes' instantaneous wave speed is ce·√(A/Aᵉ) (`TubeLaw::wave_speed_of_state`).
    let creep = step.memory.creep;
    match (step.model.law_arrays.uniform, creep) {
        (Some(LawKind::Exponential), true) => advance::<Exponential, true>(step, s, old, new, scratch),
        (Some(LawKind::Exponential), false) => advance::<Exponential, false>(step, s, old, new, scratch),
        (Some(LawKind::Laplace), true) => advance::<Laplace, true>(step, s, old, new, scratch),
        (Some(LawKind::Laplace), false) => advance::<Laplace, false>(step, s, old, new, scratch),
        (None, _) => advance::<Mixed, true>(step, s, old, new, scratch),
    }
}

#[inline(always)]
fn advance<L: ElasticLaw, const CREEP: bool>(
    step: &StepInputs,
    s: usize,
    old: NodeFields,
    new: NodeFieldsMut,
    scratch: &mut InteriorScratch,
) -> InteriorExchange {
    let StepInputs { model, phi, pv, dt, memory: mem } = *step;
    let NodeFieldsMut { u: u_new, a: a_new, p: p_new, base } = new;
    let seg = &model.segments[s];
    let (o, n) = (seg.offset, seg.nodes);
    let r = dt / seg.dx;
    let inv_rho = 1.0 / model.rho;
    let law = model.law_arrays.slice(o..o + n);
    let phi = &phi[o..o + n];
    let (u, a, p) = (&old.u[o..o + n], &old.a[o..o + n], &old.p[o..o + n]);
    let (pu, pa, pp, speed) = (&mut scratch.u[..n], &mut scratch.a[..n], &mut scratch.p[..n], &mut scratch.speed[..n]);
    let (p_lo, p_hi) = (crate::units::mmhg_to_dyn_cm2(-50.0), crate::units::mmhg_to_dyn_cm2(400.0));
    let (i_now, i_known, i_weight) =
        (&mem.friction_now[o..o + n], &mem.friction_known[o..o + n], &mem.friction_weight[o..o + n]);
    let (gain, hist) = (&mem.creep_gain[o..o + n], &mem.creep_history[o..o + n]);
    let local = o - base..o - base + n;
    let (u_new, a_new, p_new) = (&mut u_new[local.clone()], &mut a_new[local.clone()], &mut p_new[local]);

    // The loops below are elementwise (no reduction, no early exit), so that they vectorize.
    let (pi_mu, steady, rho) = (std::f64::consts::PI * model.mu, model.friction_steady_factor, model.rho);
    // Friction F = πμ(k·u + 4I)/(ρA) (2.2.25), as `friction`, with the constants hoisted.
    let friction = |u: f64, a: f64, conv: f64| pi_mu * (steady * u + 4.0 * conv) / (rho * a);
    let (u, a, p, phi) = (&u[..n], &a[..n], &p[..n], &phi[..n]);
    let (i_now, i_known, i_weight, gain, hist) = (&i_now[..n], &i_known[..n], &i_weight[..n], &gain[..n], &hist[..n]);

    // Predictor, nodes 0..n−2 (forward differences).
    for j in 0..n - 1 {
        let b_here = 0.5 * u[j] * u[j] + p[j] * inv_rho;
        let b_next = 0.5 * u[j + 1] * u[j + 1] + p[j + 1] * inv_rho;
        let f = friction(u[j], a[j], i_now[j]);
        let psi = phi[j] * (p[j] - pv);
        pu[j] = u[j] - r * (b_next - b_here) - dt * f;
        pa[j] = a[j] - r * (u[j + 1] * a[j + 1] - u[j] * a[j]) - dt * psi;
        // Without creep the elastic area is the area (gain 1, history 0): no division.
        pp[j] = L::pressure(&law, j, if CREEP { (pa[j] - hist[j]) / gain[j] } else { pa[j] });
    }
    // Corrector, interior nodes 1..n−2 (backward differences on the predicted values).
    let (pu, pa, pp) = (&pu[..n], &pa[..n], &pp[..n]);
    for j in 1..n - 1 {
        let b_here = 0.5 * pu[j] * pu[j] + pp[j] * inv_rho;
        let b_prev = 0.5 * pu[j - 1] * pu[j - 1] + pp[j - 1] * inv_rho;
        let f = friction(pu[j], pa[j], i_known[j] + i_weight[j] * pu[j]);
        let psi_pred = phi[j] * (pp[j] - pv);
        let un = 0.5 * (u[j] + pu[j] - r * (b_here - b_prev) - dt * f);
        let an = 0.5 * (a[j] + pa[j] - r * (pu[j] * pa[j] - pu[j - 1] * pa[j - 1]) - dt * psi_pred);
        let ae = if CREEP { (an - hist[j]) / gain[j] } else { an };
        let pn = L::pressure(&law, j, ae);
        u_new[j] = un;
        a_new[j] = an;
        p_new[j] = pn;
        let ce = L::elastic_wave_speed(&law, j, pn);
        let c = if CREEP { ce * (an / ae).sqrt() } else { ce };
        let sound = an > 0.0 && pn >= p_lo && pn <= p_hi && un.abs() < c;
        speed[j] = if sound { un.abs() + c } else { f64::INFINITY };
    }
    // The volume the interior nodes leak, as the scheme removes it (most segments do not leak).
    let mut leaked = 0.0;
    if phi[1..n - 1].iter().any(|&x| x != 0.0) {
        for j in 1..n - 1 {
            let (psi_now, psi_pred) = (phi[j] * (p[j] - pv), phi[j] * (pp[j] - pv));
            leaked += 0.5 * dt * (psi_now + psi_pred) * seg.dx;
        }
    }
    InteriorExchange {
        max_speed: max_of(&speed[1..n - 1]),
        leaked,
        proximal_flux: 0.5 * (u[1] * a[1] + pu[0] * pa[0]),
        distal_flux: 0.5 * (u[n - 1] * a[n - 1] + pu[n - 2] * pa[n - 2]),
    }
}

/// The largest of `x` (−∞ if empty; NaN-free input), in four lanes so that it vectorizes.
#[inline(always)]
fn max_of(x: &[f64]) -> f64 {
    let mut lanes = [f64::NEG_INFINITY; 4];
    let chunks = x.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            lanes[k] = if c[k] > lanes[k] { c[k] } else { lanes[k] };
        }
    }
    rest.iter().chain(&lanes).fold(f64::NEG_INFINITY, |m, &v| if v > m { v } else { m })
}
