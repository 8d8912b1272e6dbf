//! Memory kernels of the 1-D model (thesis Section 2.2.4): frequency-dependent wall friction
//! (Zielke, eqs. 2.2.19–2.2.26) and wall viscoelasticity (Holenstein/Fung creep, eqs.
//! 2.2.27–2.2.34), written as sums of exponentials so that their convolutions update
//! recursively, in O(terms) per node per step and without any stored history (DESIGN §9–§11).
//!
//! # The two convolution forms
//!
//! A kernel K(t) ≈ Σ_i w_i exp(−λ_i θ) is an [`ExponentialSum`] in its own time variable θ; the
//! physical time is t = θ / scale (for Zielke's W, θ = τ = μt/(ρR²) and the scale is μ/(ρR²) in
//! 1/s; for the creep kernel θ = t and the scale is 1). Two convolutions are needed:
//!
//! - **Stieltjes form** (friction, 2.2.20–2.2.21): I(t) = ∫_0^t f'(t') K(t − t') dt', with f the
//!   mean velocity u. With f linear within each step (f' constant), each term obeys exactly
//!   I_i(t+Δ) = e^{−x_i} I_i(t) + w_i φ(x_i) (f(t+Δ) − f(t)),  x_i = λ_i·scale·Δ,
//!   φ(x) = (1 − e^{−x})/x. Type: [`StieltjesConvolution`].
//! - **Value form** (creep, 2.2.27): I(t) = ∫_0^∞ K(s) g(t − s) ds, with g (the instantaneous
//!   elastic area Aᵉ) linear between steps. Each term obeys exactly
//!   I_i(t+Δ) = e^{−x_i} I_i(t) + w_i Δ [ψ(x_i) g(t) + (φ(x_i) − ψ(x_i)) g(t+Δ)],
//!   ψ(x) = (1 − (1 + x)e^{−x})/x². Type: [`ValueConvolution`].
//!
//! Both are linear in the new input, and both types expose that split, which an implicit
//! tube law needs: I_{n+1} = H_{n+1} + w_new · g_{n+1}, where H_{n+1}
//! ([`ValueConvolution::known_part`]) depends only on the past and w_new
//! ([`ValueConvolution::new_weight`]) is the kernel's weight on the new value.
//!
//! # State layout and the step protocol
//!
//! State is struct-of-arrays, **term-major**: the partial integral of term i at node j is
//! `state[i * n_nodes + j]`, so that the inner loop runs over nodes with the term's coefficients
//! held in registers (and vectorizes). Each step:
//! 1. `prepare(dt, scale)` computes the step coefficients, once per step: [`Scale::Uniform`]
//!    computes one set for all nodes (creep, or a uniform radius), [`Scale::PerNode`] one set per
//!    node (friction with the node's radius). Variable Δ between steps is allowed.
//! 2. optionally `known_part(out)` and `new_weight(node)` for an implicit solve;
//! 3. `advance(new_input)` commits the step (and remembers the input for the next one);
//! 4. `current(out)` gives I at the new time.
//!
//! The coefficients stay until the next `prepare`: with a fixed step, prepare once. Cost,
//! measured for 1000 nodes (test profile): the 19-term friction sum 13 ns per node and step with
//! a uniform scale, 31 ns with per-node coefficients kept, 155 ns when they are recomputed
//! every step (one `exp_m1` per term and node); the 8-term creep sum 2.5 ns. The direct sum over
//! the thesis's 0.5 s at Δt = 1 ms costs about 300 ns per node and step with one kernel shared
//! by all nodes, and 150 µs with a kernel per node (each evaluates E1 or W's antiderivatives
//! at every stored sample).
//!
//! Nothing allocates after construction. Slices of the wrong length are programming errors and
//! panic; invalid numbers (negative Δ, non-positive scales) are reported as [`KernelError`].
//!
//! # Submodules
//! - [`special`]: E1 and Gauss–Legendre nodes;
//! - [`zielke`]: Zielke's W (2.2.22–2.2.23), its exponential fit, the friction term (2.2.21);
//! - [`creep`]: Fung's creep function (2.2.28–2.2.30) and its exponential sum;
//! - [`history`]: the direct-sum reference (2.2.26): stored history, exact kernels.

pub mod creep;
pub mod history;
pub mod special;
pub mod zielke;

/// What can go wrong when building or advancing a kernel.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KernelError {
    /// A kernel was given no terms, or weight and rate lists of different lengths.
    #[error(
        "an exponential sum needs as many weights as rates, and at least one (got {weights} weights, {rates} rates)"
    )]
    TermCount { weights: usize, rates: usize },
    /// A rate is not positive and finite, or a weight not finite.
    #[error("term {term} of an exponential sum: weight {weight}, rate {rate} (rates must be positive and finite, weights finite)")]
    BadTerm { term: usize, weight: f64, rate: f64 },
    /// A time step that is negative or not finite.
    #[error("time step {dt} s is not a finite non-negative number")]
    BadStep { dt: f64 },
    /// A time scale (μ/(ρR²) for friction) that is not positive and finite.
    #[error("time scale {scale} 1/s at node {node} is not positive and finite")]
    BadScale { node: usize, scale: f64 },
    /// A physical or model parameter out of its domain.
    #[error("parameter {name} = {value}: {reason}")]
    BadParameter { name: &'static str, value: f64, reason: &'static str },
    /// The direct-sum history cannot hold the samples its window needs.
    #[error("history full at t = {time} s: {capacity} samples do not cover the {window_s} s window")]
    HistoryFull { time: f64, capacity: usize, window_s: f64 },
    /// Samples pushed into a history must have increasing times.
    #[error("history sample at t = {time} s is not after the previous one at {previous} s")]
    TimeNotIncreasing { time: f64, previous: f64 },
}

/// φ(x) = (1 − e^{−x})/x, the mean of e^{−s} over [0, x]: the weight of one step's constant
/// derivative in the Stieltjes update. Accurate for all x ≥ 0 (φ(0) = 1) through `exp_m1`.
#[inline]
pub fn phi(x: f64) -> f64 {
    if x == 0.0 {
        1.0
    } else {
        -(-x).exp_m1() / x
    }
}

/// ψ(x) = (1 − (1 + x)e^{−x})/x² = (1/x²)∫_0^x s e^{−s} ds: in the value-form update, the weight
/// of the value at the *start* of the step. ψ(0) = 1/2. The closed form cancels for small x
/// (relative error ~ ε/x), so below 0.1 a Taylor series is used (truncation < 3e-16).
#[inline]
pub fn psi(x: f64) -> f64 {
    psi_with(x, (-x).exp_m1())
}

/// φ(x) − ψ(x) = (x − 1 + e^{−x})/x²: the weight of the value at the *end* of the step in the
/// value-form update. Series below 0.1 for the same reason as [`psi`]; φ − ψ(0) = 1/2.
#[inline]
pub fn phi_minus_psi(x: f64) -> f64 {
    phi_minus_psi_with(x, (-x).exp_m1())
}

/// ψ(x) given em = e^{−x} − 1 (so that the step coefficients need one transcendental per term).
#[inline]
fn psi_with(x: f64, em: f64) -> f64 {
    if x < 0.1 {
        // Σ_k (−1)^k (k+1) x^k / (k+2)!
        const C: [f64; 9] = [
            1.0 / 2.0,
            -2.0 / 6.0,
            3.0 / 24.0,
            -4.0 / 120.0,
            5.0 / 720.0,
            -6.0 / 5040.0,
            7.0 / 40320.0,
            -8.0 / 362880.0,
            9.0 / 3628800.0,
        ];
        horner(&C, x)
    } else {
        (-em - x * (1.0 + em)) / (x * x)
    }
}

/// φ(x) − ψ(x) given em = e^{−x} − 1.
#[inline]
fn phi_minus_psi_with(x: f64, em: f64) -> f64 {
    if x < 0.1 {
        // Σ_k (−x)^k / (k+2)!
        const C: [f64; 9] = [
            1.0 / 2.0,
            -1.0 / 6.0,
            1.0 / 24.0,
            -1.0 / 120.0,
            1.0 / 720.0,
            -1.0 / 5040.0,
            1.0 / 40320.0,
            -1.0 / 362880.0,
            1.0 / 3628800.0,
        ];
        horner(&C, x)
    } else {
        (x + em) / (x * x)
    }
}

#[inline]
fn horner(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ck| acc * x + ck)
}

/// A kernel written as a sum of exponentials, K(θ) = Σ_i w_i exp(−λ_i θ), in the kernel's own
/// time variable θ (see the module doc). Weights and rates are fixed at construction.
#[derive(Debug, Clone, PartialEq)]
pub struct ExponentialSum {
    weights: Vec<f64>,
    rates: Vec<f64>,
}

impl ExponentialSum {
    /// A kernel from its weights w_i and rates λ_i > 0 (same length, at least one term).
    pub fn new(weights: Vec<f64>, rates: Vec<f64>) -> Result<Self, KernelError> {
        if weights.len() != rates.len() || weights.is_empty() {
            return Err(KernelError::TermCount { weights: weights.len(), rates: rates.len() });
        }
        for (term, (&weight, &rate)) in weights.iter().zip(&rates).enumerate() {
            if !(weight.is_finite() && rate.is_finite() && rate > 0.0) {
                return Err(KernelError::BadTerm { term, weight, rate });
            }
        }
        Ok(ExponentialSum { weights, rates })
    }

    /// Number of terms.
    pub fn len(&self) -> usize {
        self.rates.len()
    }

    /// Always false: a sum has at least one term.
    pub fn is_empty(&self) -> bool {
        false
    }

    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    pub fn rates(&self) -> &[f64] {
        &self.rates
    }

    /// K(θ) = Σ w_i e^{−λ_i θ}.
    pub fn value(&self, theta: f64) -> f64 {
        self.terms().map(|(w, l)| w * (-l * theta).exp()).sum()
    }

    /// ∫_0^θ K = Σ w_i θ φ(λ_i θ); at θ = ∞, Σ w_i/λ_i.
    pub fn integral(&self, theta: f64) -> f64 {
        if theta.is_infinite() {
            return self.total_integral();
        }
        self.terms().map(|(w, l)| w * theta * phi(l * theta)).sum()
    }

    /// ∫_0^θ s K(s) ds = Σ w_i θ² ψ(λ_i θ); at θ = ∞, Σ w_i/λ_i².
    pub fn first_moment(&self, theta: f64) -> f64 {
        if theta.is_infinite() {
            return self.terms().map(|(w, l)| w / (l * l)).sum();
        }
        self.terms().map(|(w, l)| w * theta * theta * psi(l * theta)).sum()
    }

    /// ∫_0^∞ K = Σ w_i/λ_i.
    pub fn total_integral(&self) -> f64 {
        self.terms().map(|(w, l)| w / l).sum()
    }

    fn terms(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.weights.iter().copied().zip(self.rates.iter().copied())
    }
}

/// A kernel known as a function of physical time, with the two antiderivatives that make
/// product integration exact for piecewise-linear inputs. Used by the direct-sum reference
/// ([`history::HistoryConvolution`]).
pub trait KernelFunction {
    /// K(t) for t > 0.
    fn value(&self, t: f64) -> f64;
    /// ∫_0^t K(s) ds, for 0 ≤ t ≤ ∞.
    fn integral(&self, t: f64) -> f64;
    /// ∫_0^t s K(s) ds, for 0 ≤ t < ∞.
    fn first_moment(&self, t: f64) -> f64;
}

impl KernelFunction for ExponentialSum {
    fn value(&self, t: f64) -> f64 {
        ExponentialSum::value(self, t)
    }
    fn integral(&self, t: f64) -> f64 {
        ExponentialSum::integral(self, t)
    }
    fn first_moment(&self, t: f64) -> f64 {
        ExponentialSum::first_moment(self, t)
    }
}

/// K(t) = k(scale · t): a kernel given in its own time variable θ = scale·t, seen in physical
/// time (e.g. Zielke's W(τ) with τ = μt/(ρR²), scale = μ/(ρR²)).
#[derive(Debug, Clone)]
pub struct TimeScaled<K> {
    pub kernel: K,
    /// θ per second (1/s).
    pub scale: f64,
}

impl<K: KernelFunction> KernelFunction for TimeScaled<K> {
    fn value(&self, t: f64) -> f64 {
        self.kernel.value(self.scale * t)
    }
    fn integral(&self, t: f64) -> f64 {
        self.kernel.integral(self.scale * t) / self.scale
    }
    fn first_moment(&self, t: f64) -> f64 {
        self.kernel.first_moment(self.scale * t) / (self.scale * self.scale)
    }
}

/// The time scale of a step: θ per second, the same for every node or one per node.
#[derive(Debug, Clone, Copy)]
pub enum Scale<'a> {
    Uniform(f64),
    PerNode(&'a [f64]),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Form {
    Stieltjes,
    Value,
}

/// The recursion both forms share: I_i ← d_i I_i + a_i·(last input) + b_i·(new input).
#[derive(Debug, Clone)]
struct Recursive {
    form: Form,
    weights: Vec<f64>,
    rates: Vec<f64>,
    n_nodes: usize,
    /// Partial integrals, term-major: `state[i * n_nodes + j]`.
    state: Vec<f64>,
    /// The input at the end of the last committed step, per node.
    last: Vec<f64>,
    /// Whether the coefficients below hold one value per term (false) or per term and node.
    per_node: bool,
    /// e^{−x}, and the weights on the last and the new input; `n_terms` or `n_terms × n_nodes`.
    decay: Vec<f64>,
    on_last: Vec<f64>,
    on_new: Vec<f64>,
    /// Σ_i on_new: one value, or one per node.
    new_weight: Vec<f64>,
    /// Σ_i on_last: one value, or one per node.
    on_last_sum: Vec<f64>,
    /// Per node: I = Σ_i I_i now, and the known part of the next step, Σ_i decay_i·I_i + Σ_i on_last_i·last, both
    /// accumulated by `advance` in the same pass (the known part with the coefficients in force, so it is valid
    /// until the next `prepare`).
    sum_now: Vec<f64>,
    known_next: Vec<f64>,
    known_valid: bool,
}

impl Recursive {
    fn new(form: Form, kernel: &ExponentialSum, n_nodes: usize) -> Self {
        let m = kernel.len();
        // At least one node's worth of coefficients, which the uniform mode uses.
        let cells = m * n_nodes.max(1);
        Recursive {
            form,
            weights: kernel.weights.clone(),
            rates: kernel.rates.clone(),
            n_nodes,
            state: vec![0.0; m * n_nodes],
            last: vec![0.0; n_nodes],
            per_node: false,
            decay: vec![1.0; cells],
            on_last: vec![0.0; cells],
            on_new: vec![0.0; cells],
            new_weight: vec![0.0; n_nodes.max(1)],
            on_last_sum: vec![0.0; n_nodes.max(1)],
            sum_now: vec![0.0; n_nodes],
            known_next: vec![0.0; n_nodes],
            known_valid: false,
        }
    }

    fn n_terms(&self) -> usize {
        self.rates.len()
    }

    /// (decay, on_last, on_new) for one term over a step dt at the given scale.
    #[inline]
    fn coefficients(form: Form, w: f64, lambda: f64, scale: f64, dt: f64) -> (f64, f64, f64) {
        let x = lambda * scale * dt;
        // One transcendental per term: em = e^{−x} − 1 gives the decay 1 + em and φ = −em/x to
        // full relative precision, and keeps x·φ = 1 − decay exactly, so that a steady history
        // stays steady to round-off.
        let em = (-x).exp_m1();
        let decay = 1.0 + em;
        match form {
            Form::Stieltjes => {
                let c = if x == 0.0 { w } else { -w * em / x };
                (decay, -c, c)
            }
            Form::Value => (decay, w * dt * psi_with(x, em), w * dt * phi_minus_psi_with(x, em)),
        }
    }

    fn prepare(&mut self, dt: f64, scale: Scale<'_>) -> Result<(), KernelError> {
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(KernelError::BadStep { dt });
        }
        let m = self.n_terms();
        let n = self.n_nodes;
        match scale {
            Scale::Uniform(s) => {
                check_scale(0, s)?;
                self.per_node = false;
                let (mut total, mut total_last) = (0.0, 0.0);
                for i in 0..m {
                    let (d, a, b) = Self::coefficients(self.form, self.weights[i], self.rates[i], s, dt);
                    self.decay[i] = d;
                    self.on_last[i] = a;
                    self.on_new[i] = b;
                    total += b;
                    total_last += a;
                }
                self.new_weight[0] = total;
                self.on_last_sum[0] = total_last;
            }
            Scale::PerNode(scales) => {
                assert_eq!(scales.len(), n, "one scale per node");
                for (node, &s) in scales.iter().enumerate() {
                    check_scale(node, s)?;
                }
                self.per_node = true;
                self.new_weight.fill(0.0);
                self.on_last_sum.fill(0.0);
                for i in 0..m {
                    let (w, l) = (self.weights[i], self.rates[i]);
                    let rows = i * n..(i + 1) * n;
                    let d = &mut self.decay[rows.clone()];
                    let a = &mut self.on_last[rows.clone()];
                    let b = &mut self.on_new[rows];
                    for j in 0..n {
                        let (dj, aj, bj) = Self::coefficients(self.form, w, l, scales[j], dt);
                        d[j] = dj;
                        a[j] = aj;
                        b[j] = bj;
                        self.new_weight[j] += bj;
                        self.on_last_sum[j] += aj;
                    }
                }
            }
        }
        self.known_valid = false;
        Ok(())
    }

    fn new_weight(&self, node: usize) -> f64 {
        assert!(node < self.n_nodes, "node {node} out of range");
        if self.per_node {
            self.new_weight[node]
        } else {
            self.new_weight[0]
        }
    }

    /// H = Σ_i (decay_i·I_i + on_last_i·last): what the last `advance` accumulated if the coefficients have not
    /// changed since, else one pass over the terms.
    fn known_part(&self, out: &mut [f64]) {
        let n = self.n_nodes;
        assert_eq!(out.len(), n, "one output per node");
        if self.known_valid {
            out.copy_from_slice(&self.known_next);
            return;
        }
        out.fill(0.0);
        for i in 0..self.n_terms() {
            let state = &self.state[i * n..(i + 1) * n];
            if self.per_node {
                let d = &self.decay[i * n..(i + 1) * n];
                for ((o, s), d) in out.iter_mut().zip(state).zip(d) {
                    *o += d * s;
                }
            } else {
                let d = self.decay[i];
                for (o, s) in out.iter_mut().zip(state) {
                    *o += d * s;
                }
            }
        }
        self.add_on_last(out);
    }

    /// out += Σ_i on_last_i · last, per node.
    fn add_on_last(&self, out: &mut [f64]) {
        if self.per_node {
            for ((o, l), a) in out.iter_mut().zip(&self.last).zip(&self.on_last_sum) {
                *o += a * l;
            }
        } else {
            let a = self.on_last_sum[0];
            for (o, l) in out.iter_mut().zip(&self.last) {
                *o += a * l;
            }
        }
    }

    /// Commit a step: every term advanced, and in the same pass the new I and the next step's known part.
    /// Compiled twice, for baseline x86-64 and for AVX2 (chosen at run time by the CPU's features, so the binary
    /// runs on any x86-64); both do the same IEEE operations in the same order, so their results are identical.
    fn advance(&mut self, new_input: &[f64]) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, checked just above.
                return unsafe { self.advance_avx2(new_input) };
            }
        }
        self.advance_portable(new_input)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn advance_avx2(&mut self, new_input: &[f64]) {
        self.advance_portable(new_input)
    }

    #[inline(always)]
    fn advance_portable(&mut self, new_input: &[f64]) {
        let n = self.n_nodes;
        assert_eq!(new_input.len(), n, "one input per node");
        let stieltjes = self.form == Form::Stieltjes;
        let (sum, known) = (&mut self.sum_now, &mut self.known_next);
        sum.fill(0.0);
        known.fill(0.0);
        for i in 0..self.rates.len() {
            let state = &mut self.state[i * n..(i + 1) * n];
            let acc = sum.iter_mut().zip(known.iter_mut());
            if self.per_node {
                let rows = i * n..(i + 1) * n;
                let d = &self.decay[rows.clone()];
                let b = &self.on_new[rows.clone()];
                let it = state.iter_mut().zip(d).zip(b).zip(&self.last).zip(new_input).zip(acc);
                if stieltjes {
                    // b (f_new − f_last): the difference first, so that a small change of a
                    // large velocity keeps its digits.
                    for (((((s, d), b), l), g), (sm, kn)) in it {
                        *s = d * *s + b * (g - l);
                        *sm += *s;
                        *kn += d * *s;
                    }
                } else {
                    let a = &self.on_last[rows];
                    for ((((((s, d), b), l), g), (sm, kn)), a) in it.zip(a) {
                        *s = d * *s + a * l + b * g;
                        *sm += *s;
                        *kn += d * *s;
                    }
                }
            } else {
                let (d, a, b) = (self.decay[i], self.on_last[i], self.on_new[i]);
                let it = state.iter_mut().zip(&self.last).zip(new_input).zip(acc);
                if stieltjes {
                    for (((s, l), g), (sm, kn)) in it {
                        *s = d * *s + b * (g - l);
                        *sm += *s;
                        *kn += d * *s;
                    }
                } else {
                    for (((s, l), g), (sm, kn)) in it {
                        *s = d * *s + a * l + b * g;
                        *sm += *s;
                        *kn += d * *s;
                    }
                }
            }
        }
        self.last.copy_from_slice(new_input);
        let mut known = std::mem::take(&mut self.known_next);
        self.add_on_last(&mut known);
        self.known_next = known;
        self.known_valid = true;
    }

    fn current(&self, out: &mut [f64]) {
        assert_eq!(out.len(), self.n_nodes, "one output per node");
        out.copy_from_slice(&self.sum_now);
    }

    fn current_at(&self, node: usize) -> f64 {
        assert!(node < self.n_nodes, "node {node} out of range");
        self.sum_now[node]
    }

    /// A constant input for all past times: I_i = 0 (Stieltjes) or w_i/(λ_i·scale)·g (value).
    fn set_steady(&mut self, input: &[f64], scale: Scale<'_>) -> Result<(), KernelError> {
        let n = self.n_nodes;
        assert_eq!(input.len(), n, "one input per node");
        if let Scale::PerNode(s) = scale {
            assert_eq!(s.len(), n, "one scale per node");
        }
        for j in 0..n {
            let s = match scale {
                Scale::Uniform(s) => s,
                Scale::PerNode(s) => s[j],
            };
            check_scale(j, s)?;
            for i in 0..self.n_terms() {
                self.state[i * n + j] = match self.form {
                    Form::Stieltjes => 0.0,
                    Form::Value => self.weights[i] / (self.rates[i] * s) * input[j],
                };
            }
        }
        self.last.copy_from_slice(input);
        self.known_valid = false;
        for j in 0..n {
            self.sum_now[j] = (0..self.n_terms()).map(|i| self.state[i * n + j]).sum();
        }
        Ok(())
    }
}

fn check_scale(node: usize, scale: f64) -> Result<(), KernelError> {
    if scale.is_finite() && scale > 0.0 {
        Ok(())
    } else {
        Err(KernelError::BadScale { node, scale })
    }
}

macro_rules! convolution_type {
    ($name:ident, $form:expr, $doc:literal, $input:literal) => {
        #[doc = $doc]
        #[derive(Debug, Clone)]
        pub struct $name {
            core: Recursive,
        }

        impl $name {
            /// State for `n_nodes` nodes, all partial integrals zero: the input was zero at all
            /// past times. Allocates `3 × terms × nodes` coefficients once (enough for
            /// per-node scales) and never again.
            pub fn new(kernel: &ExponentialSum, n_nodes: usize) -> Self {
                $name { core: Recursive::new($form, kernel, n_nodes) }
            }

            pub fn n_nodes(&self) -> usize {
                self.core.n_nodes
            }

            pub fn n_terms(&self) -> usize {
                self.core.n_terms()
            }

            /// Compute the coefficients of the next step, of length `dt` seconds (≥ 0, may
            /// differ from step to step), at the given time scale (θ per second).
            pub fn prepare(&mut self, dt: f64, scale: Scale<'_>) -> Result<(), KernelError> {
                self.core.prepare(dt, scale)
            }

            /// The part of I at the end of the prepared step known before the new input:
            /// I_{n+1} = known_part + new_weight · (new input). One value per node.
            pub fn known_part(&self, out: &mut [f64]) {
                self.core.known_part(out)
            }

            /// The weight of the new input in I at the end of the prepared step.
            pub fn new_weight(&self, node: usize) -> f64 {
                self.core.new_weight(node)
            }

            #[doc = concat!("Commit the prepared step with the ", $input, " at its end, one per node.")]
            pub fn advance(&mut self, new_input: &[f64]) {
                self.core.advance(new_input)
            }

            /// I at the end of the last committed step, one value per node.
            pub fn current(&self, out: &mut [f64]) {
                self.core.current(out)
            }

            /// I at one node.
            pub fn current_at(&self, node: usize) -> f64 {
                self.core.current_at(node)
            }

            /// The input remembered from the last committed step (the start of the next).
            pub fn last_input(&self) -> &[f64] {
                &self.core.last
            }

            #[doc = concat!("Start from a ", $input, " held constant at all past times.")]
            pub fn set_steady(&mut self, input: &[f64], scale: Scale<'_>) -> Result<(), KernelError> {
                self.core.set_steady(input, scale)
            }

            /// The partial integrals, term-major (`[term * n_nodes + node]`), for checkpoints.
            pub fn state(&self) -> &[f64] {
                &self.core.state
            }
        }
    };
}

convolution_type!(
    StieltjesConvolution,
    Form::Stieltjes,
    "Recursive Stieltjes convolution I(t) = ∫_0^t f'(t') K(t − t') dt' (friction, thesis 2.2.20), \
     exact for f linear within each step. See the module doc for the step protocol.",
    "f (e.g. the mean velocity u)"
);

convolution_type!(
    ValueConvolution,
    Form::Value,
    "Recursive value convolution I(t) = ∫_0^∞ K(s) g(t − s) ds (creep, thesis 2.2.27), exact for \
     g linear within each step. See the module doc for the step protocol.",
    "g (e.g. the instantaneous elastic area Aᵉ)"
);

#[cfg(test)]
mod tests;
