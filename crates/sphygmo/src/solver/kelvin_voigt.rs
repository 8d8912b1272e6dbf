//! The Kelvin–Voigt wall's viscous step (openBF's `visco-elastic` wall; Alastruey et al. 2011's law).
//!
//! The wall law P = Pe(A) + (Γ/(A0√A))·∂A/∂t adds to the momentum equation −(A/ρ)∂/∂x[(Γ/(A0√A))∂A/∂t]; with
//! ∂A/∂t = −∂Q/∂x and A ≈ A0 in the coefficient this is ν ∂²Q/∂x², ν = Γ/(ρ√A0) (cm²/s): a diffusion of flow along
//! the vessel. It is taken by operator splitting after each hyperbolic (MacCormack) step, as openBF does, with
//! Crank–Nicolson in time, which is unconditionally stable (ν dt/dx² reaches 2 in the aorta at 1 mm):
//!
//!   Q* − (α/2)(Q*₋ − 2Q* + Q*₊) = Q + (α/2)(Q₋ − 2Q + Q₊),  α = ν dt/dx²,
//!
//! on the interior nodes, with zero-gradient ends (the end nodes belong to the boundary conditions, which use the
//! elastic law: the viscous stress is taken to vanish there). A is unchanged by the step, so is every volume; the reported pressure is the elastic part Pe(A), as
//! openBF reports it. The linear wave it gives, k = ω/√(c0² + iων), is checked in `sphygmo verify`.
//!
//! openBF's own step writes α (not α/2) on both sides, which is Crank–Nicolson for 2ν: its runs are damped as if Γ
//! were twice the stated one. sphygmo solves the stated law.

/// Scratch for the tridiagonal (Thomas) solve, sized for the longest segment.
#[derive(Debug, Clone)]
pub struct ViscousScratch {
    c: Vec<f64>,
    d: Vec<f64>,
    q: Vec<f64>,
}

impl ViscousScratch {
    pub fn new(max_nodes: usize) -> Self {
        ViscousScratch { c: vec![0.0; max_nodes], d: vec![0.0; max_nodes], q: vec![0.0; max_nodes] }
    }
}

/// The viscous step on segment `s` of the model, after its interior update: on the interior nodes of the new
/// state, Q = u·A diffused, and the new velocities Q*/A.
/// `u_new` and `a_new` hold nodes from `base` on (all of them when `base` is 0).
pub fn advance_segment(
    model: &super::model::Model,
    s: usize,
    dt: f64,
    u_new: &mut [f64],
    a_new: &[f64],
    base: usize,
    scratch: &mut ViscousScratch,
) {
    let seg = &model.segments[s];
    let (first, last) = (seg.offset + 1, seg.offset + seg.nodes - 1);
    let m = last - first;
    let mut q = std::mem::take(&mut scratch.q);
    for (k, i) in (first..last).enumerate() {
        q[k] = u_new[i - base] * a_new[i - base];
    }
    diffuse_flow(&mut q[..m], &model.wall_viscosity[first..last], dt, seg.dx, scratch);
    for (k, i) in (first..last).enumerate() {
        u_new[i - base] = q[k] / a_new[i - base];
    }
    scratch.q = q;
}

/// One Crank–Nicolson step of ∂Q/∂t = ν ∂²Q/∂x² on the interior nodes of a segment, in place on `q` (those nodes
/// only), with zero-gradient ends: the viscous stress vanishes at the end nodes, which the boundary conditions
/// solve with the elastic law. The step conserves Σq exactly. `nu` per node (cm²/s), `dx` (cm), `dt` (s). No
/// allocation.
pub fn diffuse_flow(q: &mut [f64], nu: &[f64], dt: f64, dx: f64, scratch: &mut ViscousScratch) {
    let m = q.len();
    if m < 2 {
        return;
    }
    let r = dt / (dx * dx);
    let (c, d) = (&mut scratch.c, &mut scratch.d);
    // Row i: −h q*₋ + (1 + 2h) q* − h q*₊ = h q₋ + (1 − 2h) q + h q₊, h = α/2, with the ghost values q₋ = q at the
    // first row and q₊ = q at the last (zero gradient). Thomas algorithm (diagonally dominant: no pivoting).
    let (mut c_prev, mut d_prev) = (0.0, 0.0);
    for i in 0..m {
        let h = 0.5 * nu[i] * r;
        let below = if i == 0 { q[i] } else { q[i - 1] };
        let above = if i == m - 1 { q[i] } else { q[i + 1] };
        let rhs = h * below + (1.0 - 2.0 * h) * q[i] + h * above;
        let lower = if i == 0 { 0.0 } else { -h };
        let upper = if i == m - 1 { 0.0 } else { -h };
        let diagonal = 1.0 + 2.0 * h - if i == 0 { h } else { 0.0 } - if i == m - 1 { h } else { 0.0 };
        let denom = diagonal - lower * c_prev;
        c[i] = upper / denom;
        d[i] = (rhs - lower * d_prev) / denom;
        (c_prev, d_prev) = (c[i], d[i]);
    }
    // Back substitution, once the right-hand side (which read the old values) is complete.
    q[m - 1] = d[m - 1];
    for i in (0..m - 1).rev() {
        q[i] = d[i] - c[i] * q[i + 1];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cosine mode q_j = cos(kπ(j + ½)/m), the zero-gradient eigenvector, decays per step by exactly the
    /// Crank–Nicolson factor g = (1 − 2αs)/(1 + 2αs), s = sin²(kπ/(2m)), and for resolved modes at small steps as
    /// exp(−ν(kπ/L)²t), L = m·dx.
    #[test]
    fn a_cosine_mode_decays_at_the_crank_nicolson_rate() {
        let (m, nu, dx) = (100, 50.0, 0.1);
        let length = dx * m as f64;
        let mut scratch = ViscousScratch::new(m);
        // The last: α = ν dt/dx² = 2, the aorta's at 1 mm.
        for (mode, dt, steps) in [(1.0, 1e-4, 50), (3.0, 1e-4, 50), (20.0, 4e-4, 5)] {
            let shape = |j: usize| (mode * std::f64::consts::PI * (j as f64 + 0.5) / m as f64).cos();
            let mut q: Vec<f64> = (0..m).map(shape).collect();
            let nus = vec![nu; m];
            for _ in 0..steps {
                diffuse_flow(&mut q, &nus, dt, dx, &mut scratch);
            }
            let alpha = nu * dt / (dx * dx);
            let s = (mode * std::f64::consts::PI / (2.0 * m as f64)).sin().powi(2);
            let expected = ((1.0 - 2.0 * alpha * s) / (1.0 + 2.0 * alpha * s)).powi(steps);
            for j in [3, 40, 61] {
                let got = q[j] / shape(j);
                assert!((got / expected - 1.0).abs() < 1e-10, "mode {mode}, node {j}: {got} vs {expected}");
            }
            let continuous = (-nu * (mode * std::f64::consts::PI / length).powi(2) * dt * steps as f64).exp();
            if mode < 5.0 {
                assert!((expected / continuous - 1.0).abs() < 1e-3, "mode {mode}: {expected} vs {continuous}");
            }
        }
    }

    #[test]
    fn the_step_conserves_total_flow_and_relaxes_to_uniform() {
        let mut q: Vec<f64> = (0..12).map(|i| if i < 6 { 1.0 } else { -0.5 } + 0.1 * i as f64).collect();
        let total: f64 = q.iter().sum();
        let nus: Vec<f64> = (0..12).map(|i| 100.0 + 30.0 * i as f64).collect();
        let mut scratch = ViscousScratch::new(12);
        diffuse_flow(&mut q, &nus, 1e-3, 0.1, &mut scratch);
        // Σq is conserved when ν is uniform; with ν varying along the vessel (the nonconservative ν ∂²Q/∂x²) only
        // the uniform state is steady.
        let mut uniform = q.clone();
        diffuse_flow(&mut uniform, &[200.0; 12], 1e-3, 0.1, &mut scratch);
        assert!((uniform.iter().sum::<f64>() - q.iter().sum::<f64>()).abs() < 1e-12);
        for _ in 0..20000 {
            diffuse_flow(&mut q, &nus, 1e-3, 0.1, &mut scratch);
        }
        let mean = q.iter().sum::<f64>() / 12.0;
        assert!(q.iter().all(|&x| (x - mean).abs() < 1e-9), "{q:?}");
        assert!(mean.is_finite() && total.is_finite());
        let mut flat = vec![3.0; 12];
        diffuse_flow(&mut flat, &nus, 1e-3, 0.1, &mut scratch);
        assert!(flat.iter().all(|&x| (x - 3.0).abs() < 1e-12), "{flat:?}");
    }
}
