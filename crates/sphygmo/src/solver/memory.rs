//! The memory terms of the momentum and wall equations at every node (Section 2.2.4):
//! - Zielke's unsteady friction (2.2.20)–(2.2.25): I = ∫ u̇(t') W(μ(t − t')/(ρR0²)) dt', entering the friction as
//!   F = (8πμu + 4πμI)/(ρA), R0 the node's reference radius;
//! - Holenstein's viscoelastic wall (2.2.27)–(2.2.33): A(t) = Aᵉ(P(t)) + ∫₀^∞ J̇(s) Aᵉ(P(t − s)) ds.
//!
//! Over a step both are affine in the new value of their input: I_{n+1} = H + w·u_{n+1}, and
//! A_{n+1} = (1 + w_c)·Aᵉ(P_{n+1}) + H_c. The solver reads H and w before the step ([`Memory::begin_step`]), uses
//! them inside the MacCormack corrector and the boundary solves (so the viscoelastic inverse tube law stays
//! closed-form, P = Aᵉ⁻¹((A − H_c)/(1 + w_c))), and commits the new values after it ([`Memory::end_step`]).
//!
//! Two implementations:
//! - **recursive** (default): each kernel a sum of exponentials ([`crate::kernels`]), updated recursively in
//!   O(terms) per node and step, no history (DESIGN §11);
//! - **direct**: the thesis's history sum (2.2.26) against the exact kernels, over a stored window of past values
//!   with product-integration weights tabulated for the step, optionally keeping only every k-th step as the
//!   thesis did (the lags are then approximated by multiples of k steps). The reference the recursive form is
//!   checked and benchmarked against. The window truncates both kernels; the friction kernel's memory scales with
//!   ρR0²/μ (55 s in the aortic root), so a converged window is long. Weight tables are rebuilt when Δt changes.

use crate::kernels::{
    self, creep::CreepParameters, zielke, KernelFunction, Scale, StieltjesConvolution, ValueConvolution,
};

/// Which implementation of the memory terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MemoryKind {
    Recursive,
    /// History sums over `window_s` of past time, keeping every `stride`-th step.
    Direct {
        window_s: f64,
        stride: usize,
    },
}

/// Per-node values for the step in progress.
#[derive(Debug, Clone, Default)]
pub struct StepMemory {
    /// Friction convolution at time n (cm/s), and I_{n+1} = known + weight·u_{n+1}.
    pub friction_now: Vec<f64>,
    pub friction_known: Vec<f64>,
    pub friction_weight: Vec<f64>,
    /// Creep: A_{n+1} = gain·Aᵉ(P_{n+1}) + history. Elastic walls: gain 1, history 0.
    pub creep_gain: Vec<f64>,
    pub creep_history: Vec<f64>,
    /// Creep at time n, for boundary conditions evaluated at the old level.
    pub creep_gain_now: Vec<f64>,
    pub creep_history_now: Vec<f64>,
    /// Whether the wall creeps at all (else gain 1 and history 0 everywhere).
    pub creep: bool,
}

enum FrictionImpl {
    Recursive { conv: StieltjesConvolution, scale: Vec<f64> },
    Direct(DirectStieltjes),
}

enum CreepImpl {
    Recursive(ValueConvolution),
    Direct(DirectValue),
}

/// The memory of every node.
pub struct Memory {
    friction: Option<FrictionImpl>,
    creep: Option<CreepImpl>,
    prepared_dt: f64,
    pub step: StepMemory,
    n: usize,
}

impl Memory {
    /// `friction_scale[i]` = μ/(ρR0²) per node (1/s) if Zielke friction is on; `creep` if the wall is viscoelastic.
    pub fn new(n: usize, friction_scale: Option<Vec<f64>>, creep: Option<CreepParameters>, kind: MemoryKind) -> Self {
        let friction = friction_scale.map(|scale| match kind {
            MemoryKind::Recursive => {
                FrictionImpl::Recursive { conv: StieltjesConvolution::new(&zielke::exponential_sum(), n), scale }
            }
            MemoryKind::Direct { window_s, stride } => {
                FrictionImpl::Direct(DirectStieltjes::new(scale, window_s, stride.max(1)))
            }
        });
        let creep = creep.map(|c| match kind {
            MemoryKind::Recursive => CreepImpl::Recursive(ValueConvolution::new(&c.exponential_sum(), n)),
            MemoryKind::Direct { window_s, stride } => {
                CreepImpl::Direct(DirectValue::new(c, n, window_s, stride.max(1)))
            }
        });
        let step = StepMemory {
            friction_now: vec![0.0; n],
            friction_known: vec![0.0; n],
            friction_weight: vec![0.0; n],
            creep_gain: vec![1.0; n],
            creep_history: vec![0.0; n],
            creep_gain_now: vec![1.0; n],
            creep_history_now: vec![0.0; n],
            creep: creep.is_some(),
        };
        Memory { friction, creep, prepared_dt: f64::NAN, step, n }
    }

    pub fn has_creep(&self) -> bool {
        self.creep.is_some()
    }

    /// Start from a steady past: velocity `u` and elastic area `ae` held at all past times. Sets the creep of the
    /// present (history and gain at time n) so that A = (1 + total creep)·Aᵉ.
    pub fn set_steady(&mut self, u: &[f64], ae: &[f64]) {
        match &mut self.friction {
            Some(FrictionImpl::Recursive { conv, scale }) => {
                conv.set_steady(u, Scale::PerNode(scale)).expect("valid scales");
            }
            Some(FrictionImpl::Direct(d)) => d.set_steady(u),
            None => {}
        }
        match &mut self.creep {
            Some(CreepImpl::Recursive(conv)) => {
                conv.set_steady(ae, Scale::Uniform(1.0)).expect("valid scale");
                conv.current(&mut self.step.creep_history_now);
            }
            Some(CreepImpl::Direct(d)) => {
                d.set_steady(ae);
                for i in 0..self.n {
                    self.step.creep_history_now[i] = d.total_truncated * ae[i];
                }
            }
            None => {}
        }
        // At time n the whole creep integral counts as history: A_n = Aᵉ_n + I_n.
        self.step.creep_gain_now.fill(1.0);
        if self.creep.is_none() {
            self.step.creep_history_now.fill(0.0);
        }
        self.step.friction_now.fill(0.0);
    }

    /// Coefficients and per-node affine forms for a step of `dt`.
    pub fn begin_step(&mut self, dt: f64) {
        let redo = dt != self.prepared_dt;
        let st = &mut self.step;
        match &mut self.friction {
            Some(FrictionImpl::Recursive { conv, scale }) => {
                if redo {
                    conv.prepare(dt, Scale::PerNode(scale)).expect("positive step");
                }
                conv.current(&mut st.friction_now);
                conv.known_part(&mut st.friction_known);
                for i in 0..self.n {
                    st.friction_weight[i] = conv.new_weight(i);
                }
            }
            Some(FrictionImpl::Direct(d)) => {
                if redo {
                    d.prepare(dt);
                }
                d.forms(&mut st.friction_now, &mut st.friction_known, &mut st.friction_weight);
            }
            None => {}
        }
        match &mut self.creep {
            Some(CreepImpl::Recursive(conv)) => {
                if redo {
                    conv.prepare(dt, Scale::Uniform(1.0)).expect("positive step");
                }
                conv.known_part(&mut st.creep_history);
                let w = conv.new_weight(0);
                st.creep_gain.fill(1.0 + w);
            }
            Some(CreepImpl::Direct(d)) => {
                if redo {
                    d.prepare(dt);
                }
                let w = d.forms(&mut st.creep_history);
                st.creep_gain.fill(1.0 + w);
            }
            None => {}
        }
        self.prepared_dt = dt;
    }

    /// Commit the step: the new velocities and elastic areas.
    pub fn end_step(&mut self, u: &[f64], ae: &[f64]) {
        match &mut self.friction {
            Some(FrictionImpl::Recursive { conv, .. }) => conv.advance(u),
            Some(FrictionImpl::Direct(d)) => d.advance(u),
            None => {}
        }
        match &mut self.creep {
            Some(CreepImpl::Recursive(conv)) => {
                conv.advance(ae);
                conv.current(&mut self.step.creep_history_now);
                // I_n includes the present value: A_n = Aᵉ_n + I_n.
            }
            Some(CreepImpl::Direct(d)) => {
                d.advance(ae);
                d.current(&mut self.step.creep_history_now);
            }
            None => {}
        }
    }
}

/// Ring buffers of past inputs, one per node with its own length, most recent first, with the thesis's stride: the
/// newest slot always holds the present value, and a new slot opens every `stride` steps. When the layout changes
/// (a new Δt), the buffers restart as a steady past at the present values.
struct History {
    stride: usize,
    /// Per node: offset into `data` and number of slots.
    offset: Vec<usize>,
    len: Vec<usize>,
    data: Vec<f64>,
    /// Slots advance together: one head for all nodes (slot index modulo each node's length).
    head: usize,
    since_store: usize,
    present: Vec<f64>,
}

impl History {
    fn new(n: usize, stride: usize) -> Self {
        History {
            stride,
            offset: vec![0; n],
            len: vec![0; n],
            data: Vec::new(),
            head: 0,
            since_store: 0,
            present: vec![0.0; n],
        }
    }

    /// Lay out `lens[i]` slots at node i, restarting as a steady past if the layout changes.
    fn resize(&mut self, lens: &[usize]) {
        if lens != self.len.as_slice() {
            self.len.copy_from_slice(lens);
            let mut total = 0;
            for (o, &l) in self.offset.iter_mut().zip(lens) {
                *o = total;
                total += l;
            }
            self.data = vec![0.0; total];
            let present = self.present.clone();
            self.set_steady(&present);
        }
    }

    fn set_steady(&mut self, x: &[f64]) {
        self.present.copy_from_slice(x);
        for i in 0..x.len() {
            let (o, l) = (self.offset[i], self.len[i]);
            self.data[o..o + l].fill(x[i]);
        }
        self.head = 0;
        self.since_store = 0;
    }

    /// Σ_j coeff[j]·(value j slots back at node i), over j < coeff.len() ≤ the node's length. Slots are stored
    /// newest first (the head moves down), so lags ascend through memory: one pass over two contiguous runs.
    #[inline]
    fn dot(&self, i: usize, coeff: &[f64]) -> f64 {
        let (o, l) = (self.offset[i], self.len[i]);
        let ring = &self.data[o..o + l];
        let h = (l - self.head % l) % l;
        // Lags 0..l−h are ring[h..l]; lags l−h.. are ring[0..h].
        let first = (l - h).min(coeff.len());
        dot(&coeff[..first], &ring[h..h + first]) + dot(&coeff[first..], &ring[..coeff.len() - first])
    }

    fn push(&mut self, x: &[f64]) {
        self.present.copy_from_slice(x);
        self.since_store += 1;
        if self.since_store >= self.stride {
            self.since_store = 0;
            self.head += 1;
        }
        for i in 0..x.len() {
            let l = self.len[i];
            if l > 0 {
                self.data[self.offset[i] + (l - self.head % l) % l] = x[i];
            }
        }
    }
}

/// Σ a_k b_k with four independent accumulators, so that the loop vectorizes.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    acc[0] + acc[1] + acc[2] + acc[3] + tail
}

/// Direct-sum friction: I_{n+1} = Σ_j (u_{n+1−j} − u_{n−j})·W̄_j, W̄_j = (1/Δt)∫_{jΔt}^{(j+1)Δt} W(μs/(ρR0²)) ds
/// (product integration, exact for u piecewise linear in time), with per-node weight tables. With a stride k only
/// every k-th past velocity is kept and the lags are taken as multiples of k steps, as the thesis did. Each node's
/// window is min(`window_s`, 0.25·ρR0²/μ): the friction kernel's memory scales with ρR0²/μ, and a window of 0.25 of
/// it converges the sum to about 1e-3 (measured in `kernels::history`), so only the aortic nodes need long ones.
struct DirectStieltjes {
    scale: Vec<f64>,
    window_s: f64,
    /// Per node: weights W̄_j for lags 0..m_i, at `offset[i]`, and their differences d_j = W̄_{j+1} − W̄_j
    /// (W̄_m = 0), with which I_{n+1} = Σ_j d_j u_{n−j} + W̄_0 u_{n+1} (summation by parts).
    weights: Vec<f64>,
    diffs: Vec<f64>,
    offset: Vec<usize>,
    m: Vec<usize>,
    history: History,
    /// I at the end of the last step, per node.
    last: Vec<f64>,
}

/// The friction window a node needs: 0.25·ρR0²/μ = 0.25/scale.
fn friction_window(scale: f64, cap: f64) -> f64 {
    (0.25 / scale).min(cap)
}

impl DirectStieltjes {
    fn new(scale: Vec<f64>, window_s: f64, stride: usize) -> Self {
        let n = scale.len();
        DirectStieltjes {
            scale,
            window_s,
            weights: Vec::new(),
            diffs: Vec::new(),
            offset: vec![0; n],
            m: vec![0; n],
            history: History::new(n, stride),
            last: vec![0.0; n],
        }
    }

    fn prepare(&mut self, dt: f64) {
        let lag = dt * self.history.stride as f64;
        let n = self.scale.len();
        let mut total = 0;
        for i in 0..n {
            self.m[i] = ((friction_window(self.scale[i], self.window_s) / lag).ceil() as usize).max(1);
            self.offset[i] = total;
            total += self.m[i];
        }
        self.weights = vec![0.0; total];
        for i in 0..n {
            let k = kernels::TimeScaled { kernel: zielke::ZielkeW, scale: self.scale[i] };
            let mut prev = 0.0;
            for j in 0..self.m[i] {
                let next = k.integral((j + 1) as f64 * lag);
                self.weights[self.offset[i] + j] = (next - prev) / lag;
                prev = next;
            }
        }
        self.diffs = vec![0.0; total];
        for i in 0..n {
            let (o, m) = (self.offset[i], self.m[i]);
            for j in 0..m {
                let next = if j + 1 < m { self.weights[o + j + 1] } else { 0.0 };
                self.diffs[o + j] = next - self.weights[o + j];
            }
        }
        let lens: Vec<usize> = self.m.iter().map(|m| m + 1).collect();
        self.history.resize(&lens);
    }

    fn set_steady(&mut self, u: &[f64]) {
        self.history.set_steady(u);
        self.last.fill(0.0);
    }

    /// I at time n, and the affine form of I_{n+1} in u_{n+1}.
    fn forms(&self, now: &mut [f64], known: &mut [f64], weight: &mut [f64]) {
        for i in 0..self.scale.len() {
            let (o, m) = (self.offset[i], self.m[i]);
            now[i] = self.last[i];
            known[i] = self.history.dot(i, &self.diffs[o..o + m]);
            weight[i] = self.weights[o];
        }
    }

    fn advance(&mut self, u: &[f64]) {
        for i in 0..self.scale.len() {
            let (o, m) = (self.offset[i], self.m[i]);
            self.last[i] = self.history.dot(i, &self.diffs[o..o + m]) + self.weights[o] * u[i];
        }
        self.history.push(u);
    }
}

/// The creep window: min(`cap`, 3.6 τ2), beyond which J̇ holds less than 1e-3 of the total creep for a steady
/// input (J̇ ∝ e^{−t/τ2}/t at long times; measured in `kernels::history`).
fn creep_window(c: &CreepParameters, cap: f64) -> f64 {
    (3.6 * c.tau2_s).min(cap)
}

/// Direct-sum creep: I_{n+1} = ∫₀^window J̇(s) g(t_{n+1} − s) ds with g linear between stored values; one weight
/// table for all nodes (J̇ has no node-dependent scale). The window truncates the kernel, as in the thesis.
struct DirectValue {
    creep: CreepParameters,
    window_s: f64,
    /// Weights on the values at lags 0..=m.
    weights: Vec<f64>,
    m: usize,
    history: History,
    /// ∫₀^window J̇: what the truncated sum gives for a steady input.
    total_truncated: f64,
}

impl DirectValue {
    fn new(creep: CreepParameters, n: usize, window_s: f64, stride: usize) -> Self {
        DirectValue {
            creep,
            window_s,
            weights: Vec::new(),
            m: 0,
            history: History::new(n, stride),
            total_truncated: creep.integral(creep_window(&creep, window_s)),
        }
    }

    fn prepare(&mut self, dt: f64) {
        let lag = dt * self.history.stride as f64;
        let m = ((creep_window(&self.creep, self.window_s) / lag).ceil() as usize).max(1);
        self.m = m;
        self.weights = vec![0.0; m + 1];
        let k = &self.creep;
        for j in 0..m {
            let (s0, s1) = (j as f64 * lag, (j + 1) as f64 * lag);
            let k0 = k.integral(s1) - k.integral(s0);
            let k1 = k.first_moment(s1) - k.first_moment(s0);
            // g(s) = g_j + (g_{j+1} − g_j)(s − s0)/lag on [s0, s1].
            let on_far = (k1 - s0 * k0) / lag;
            self.weights[j] += k0 - on_far;
            self.weights[j + 1] += on_far;
        }
        self.total_truncated = self.weights.iter().sum();
        let lens = vec![m + 1; self.history.present.len()];
        self.history.resize(&lens);
    }

    fn set_steady(&mut self, g: &[f64]) {
        self.history.set_steady(g);
    }

    /// The history part of I_{n+1} per node; returns the weight of the new value.
    fn forms(&self, history: &mut [f64]) -> f64 {
        for (i, out) in history.iter_mut().enumerate() {
            *out = self.history.dot(i, &self.weights[1..]);
        }
        self.weights[0]
    }

    /// I at time n: the same sum with the present as lag 0.
    fn current(&self, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = if self.m == 0 || self.history.len[i] == 0 {
                self.total_truncated * self.history.present[i]
            } else {
                self.history.dot(i, &self.weights)
            };
        }
    }

    fn advance(&mut self, g: &[f64]) {
        self.history.push(g);
    }
}
