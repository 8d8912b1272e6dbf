//! The direct-sum reference for the memory terms (thesis eq. 2.2.26, DESIGN §11): store the
//! history of the convolved quantity at every node and sum it against the exact kernel at every
//! step. This is what the thesis did (0.5 s of history, every 1st, 2nd or 3rd step, about 500
//! products per node per step); here it is the oracle for the recursive forms of [`super`] and
//! the baseline of the speed-up benchmark.
//!
//! # What is stored
//!
//! A flat ring buffer of samples (t_k, v_k) per channel, sample-major (`values[slot * n_channels +
//! channel]`), so that a push is one contiguous copy and the sum over channels for one sample
//! is contiguous too. Times are stored, so steps may vary. With `stride = k`, only every k-th
//! pushed sample is stored (the thesis's "every other or every third time step"). Samples
//! whose whole interval lies farther back than the window are dropped.
//!
//! # What is summed
//!
//! The history is read as piecewise linear between the stored samples, followed by one last
//! segment from the newest stored sample to the current value passed to the evaluation, and as
//! constant at the oldest stored value before it (a system at rest, or in a steady state, when
//! the history starts; [`super::ValueConvolution::set_steady`] is the recursive counterpart).
//! Both forms are truncated at the window T:
//! - Stieltjes: I_T(t) = ∫_{t−T}^t f'(t') K(t − t') dt';
//! - value: I_T(t) = ∫_0^T K(s) g(t − s) ds.
//!
//! Two rules ([`DirectRule`]):
//! - [`DirectRule::ProductIntegration`]: each segment is integrated exactly against K with the
//!   kernel's antiderivatives ([`KernelFunction::integral`], [`KernelFunction::first_moment`]),
//!   clipped exactly at the window. This is exact for piecewise-linear inputs, so the only
//!   errors left are the window's and the interpolation of the input: it is the oracle.
//! - [`DirectRule::Midpoint`]: the thesis's (2.2.26), Σ_k (f_{k+1} − f_k) K(t − t_{k+½}), and for
//!   the value form Σ_k ½(g_k + g_{k+1}) Δt_k K(t − t_{k+½}); a segment counts if its midpoint is
//!   inside the window. First-order accurate near the singular s^{-1/2} of Zielke's W.
//!
//! # Truncation by the window
//!
//! Truncating at T drops the tail of the kernel. For an input that has been constant for longer
//! than T (the worst case for the value form), the relative error is the kernel's tail fraction
//! ∫_T^∞ K / ∫_0^∞ K; for an oscillating input of angular frequency ω it is about
//! K(T)/|ω K̂(ω)| (integrate the tail by parts). For the thesis's kernels, with T = 0.5 s:
//! - creep, constant input: E1(T/τ2)/ln(τ2/τ1) = 0.1537/6.232 = 2.5 % at 0.5 s; 1e-3 needs
//!   T = 1.48 s (3.6 τ2). For a 1 Hz sinusoid: 1.4 % at 0.5 s; 1e-3 needs T = 1.25 s.
//! - friction, 1 Hz sinusoidal velocity (relative error of the convolution I, which dominates
//!   F in the large arteries). The window scales with ρR²/μ; 1e-3 needs τ_T = μT/(ρR²) ≈ 0.2:
//!
//!   | R (cm) | ρR²/μ (s) | error at T = 0.5 s | T for 1e-3 (s) |
//!   |--------|-----------|--------------------|----------------|
//!   | 1.45 (aorta) | 54.7 | 20 %   | 9.9  |
//!   | 1.0    | 26.0      | 16 %               | 5.15           |
//!   | 0.5    | 6.5       | 4.7 %              | 1.45           |
//!   | 0.2    | 1.04      | 1.4e-6             | 0.25           |
//!
//!   In the aorta T = 0.5 s is τ_T = 0.009, where W is still 1.9: the thesis's window drops a
//!   fifth of the frequency-dependent friction there; 1e-3 would take 10⁴ samples per node at
//!   Δt = 1 ms. The recursive form has no window at all.
//!
//! The figures are measured by the tests below (`window_truncation_*`), with the error taken
//! as the relative amplitude error for e^{iωt} (sin and cos channels together), so that it does
//! not depend on the phase at which the window cuts.

use std::ops::Range;

use super::{KernelError, KernelFunction};

/// How a stored history is summed against the kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirectRule {
    /// Exact integration of each piecewise-linear segment against the kernel.
    ProductIntegration,
    /// The thesis's rule (2.2.26) on the stored samples: each segment's increment times the
    /// kernel at its midpoint (with `stride = 2` the thesis's pairs (u_{j+1} − u_{j−1}) W(jΔt),
    /// up to which parity of steps is stored).
    Midpoint,
}

/// Stored history of `n_channels` quantities for direct summation against a kernel.
#[derive(Debug, Clone)]
pub struct HistoryConvolution {
    n_channels: usize,
    window_s: f64,
    stride: usize,
    capacity: usize,
    times: Vec<f64>,
    values: Vec<f64>,
    /// Ring position of the oldest stored sample, and the number stored.
    start: usize,
    len: usize,
    /// Samples pushed so far (stored or not), for the stride.
    pushed: u64,
    last_pushed_time: f64,
}

impl HistoryConvolution {
    /// A history of `n_channels` quantities over `window_s` seconds (may be `f64::INFINITY`),
    /// storing every `stride`-th pushed sample, in a ring of `capacity` samples.
    pub fn new(n_channels: usize, window_s: f64, stride: usize, capacity: usize) -> Result<Self, KernelError> {
        if window_s.is_nan() || window_s <= 0.0 {
            return Err(KernelError::BadParameter {
                name: "window_s",
                value: window_s,
                reason: "the window must be positive",
            });
        }
        if stride == 0 {
            return Err(KernelError::BadParameter {
                name: "stride",
                value: 0.0,
                reason: "store every k-th step with k ≥ 1",
            });
        }
        if capacity < 2 {
            return Err(KernelError::BadParameter {
                name: "capacity",
                value: capacity as f64,
                reason: "at least two samples are needed",
            });
        }
        Ok(HistoryConvolution {
            n_channels,
            window_s,
            stride,
            capacity,
            times: vec![0.0; capacity],
            values: vec![0.0; capacity * n_channels],
            start: 0,
            len: 0,
            pushed: 0,
            last_pushed_time: f64::NEG_INFINITY,
        })
    }

    /// As [`HistoryConvolution::new`], with the capacity a finite window needs when no step is
    /// shorter than `min_dt` seconds.
    pub fn with_min_step(n_channels: usize, window_s: f64, stride: usize, min_dt: f64) -> Result<Self, KernelError> {
        if !(min_dt > 0.0 && window_s.is_finite()) {
            return Err(KernelError::BadParameter {
                name: "min_dt",
                value: min_dt,
                reason: "a positive step and a finite window are needed to size the history",
            });
        }
        let capacity = (window_s / (min_dt * stride as f64)).ceil() as usize + 3;
        Self::new(n_channels, window_s, stride, capacity)
    }

    pub fn n_channels(&self) -> usize {
        self.n_channels
    }

    pub fn window_s(&self) -> f64 {
        self.window_s
    }

    /// Number of samples stored.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Offer the sample (t, values) of the current step; it is stored if it is the first one or
    /// every `stride`-th one. Times must increase. Errors if the ring cannot hold the window.
    pub fn push(&mut self, t: f64, values: &[f64]) -> Result<(), KernelError> {
        assert_eq!(values.len(), self.n_channels, "one value per channel");
        if t.is_nan() || t <= self.last_pushed_time {
            return Err(KernelError::TimeNotIncreasing { time: t, previous: self.last_pushed_time });
        }
        self.last_pushed_time = t;
        let store = self.pushed.is_multiple_of(self.stride as u64);
        self.pushed += 1;
        if !store {
            return Ok(());
        }
        // Drop the oldest sample while the next one is itself outside the window: the
        // segment between them then lies wholly outside.
        while self.len >= 2 && t - self.time(1) >= self.window_s {
            self.start = (self.start + 1) % self.capacity;
            self.len -= 1;
        }
        if self.len == self.capacity {
            return Err(KernelError::HistoryFull { time: t, capacity: self.capacity, window_s: self.window_s });
        }
        let slot = (self.start + self.len) % self.capacity;
        self.times[slot] = t;
        self.values[slot * self.n_channels..(slot + 1) * self.n_channels].copy_from_slice(values);
        self.len += 1;
        Ok(())
    }

    #[inline]
    fn slot(&self, k: usize) -> usize {
        (self.start + k) % self.capacity
    }

    #[inline]
    fn time(&self, k: usize) -> f64 {
        self.times[self.slot(k)]
    }

    #[cfg(test)]
    fn value(&self, k: usize, channel: usize) -> f64 {
        self.values[self.slot(k) * self.n_channels + channel]
    }

    /// The segments of the history as seen from t_now: (k, s_new, s_old) for each stored
    /// segment k → k+1 (s = t_now − t), oldest first, then the segment from the newest sample to
    /// now (k = len − 1), skipping empty ones.
    fn segments(&self, t_now: f64) -> impl Iterator<Item = (usize, f64, f64)> + '_ {
        assert!(self.len > 0, "the history is empty: push a sample first");
        let newest = self.time(self.len - 1);
        assert!(t_now >= newest, "evaluation at {t_now} s before the newest sample {newest} s");
        (0..self.len).filter_map(move |k| {
            let s_old = t_now - self.time(k);
            let s_new = if k + 1 < self.len { t_now - self.time(k + 1) } else { 0.0 };
            (s_old > s_new).then_some((k, s_new, s_old))
        })
    }

    /// The stored values of sample k, channels `channels`.
    #[inline]
    fn row(&self, k: usize, channels: &Range<usize>) -> &[f64] {
        let base = self.slot(k) * self.n_channels;
        &self.values[base + channels.start..base + channels.end]
    }

    /// The values at both ends of segment k: (older, newer), the newer being the current values
    /// for the last segment.
    #[inline]
    fn ends<'a>(&'a self, k: usize, channels: &Range<usize>, now: &'a [f64]) -> (&'a [f64], &'a [f64]) {
        let newer = if k + 1 < self.len { self.row(k + 1, channels) } else { now };
        (self.row(k, channels), newer)
    }

    fn stieltjes_range(
        &self,
        kernel: &impl KernelFunction,
        rule: DirectRule,
        t_now: f64,
        channels: Range<usize>,
        f_now: &[f64],
        out: &mut [f64],
    ) {
        out.fill(0.0);
        let window = self.window_s;
        for (k, s_new, s_old) in self.segments(t_now) {
            // f' is constant on the segment: (Δf/Δt) ∫ K over the part inside the window.
            let factor = match rule {
                DirectRule::ProductIntegration => {
                    if s_new >= window {
                        continue;
                    }
                    let s_clip = s_old.min(window);
                    (kernel.integral(s_clip) - kernel.integral(s_new)) / (s_old - s_new)
                }
                DirectRule::Midpoint => {
                    let mid = 0.5 * (s_old + s_new);
                    if mid >= window {
                        continue;
                    }
                    kernel.value(mid)
                }
            };
            let (older, newer) = self.ends(k, &channels, f_now);
            for ((o, a), b) in out.iter_mut().zip(older).zip(newer) {
                *o += factor * (b - a);
            }
        }
    }

    fn value_range(
        &self,
        kernel: &impl KernelFunction,
        rule: DirectRule,
        t_now: f64,
        channels: Range<usize>,
        g_now: &[f64],
        out: &mut [f64],
    ) {
        out.fill(0.0);
        let window = self.window_s;
        for (k, s_new, s_old) in self.segments(t_now) {
            let dt = s_old - s_new;
            let (older, newer) = self.ends(k, &channels, g_now);
            let it = out.iter_mut().zip(older).zip(newer);
            match rule {
                DirectRule::ProductIntegration => {
                    if s_new >= window {
                        continue;
                    }
                    // g(s) = g_new + (g_old − g_new)(s − s_new)/Δt on [s_new, s_old]:
                    // ∫ K g = g_new ∫K + (g_old − g_new)/Δt · ∫ (s − s_new) K.
                    let s_clip = s_old.min(window);
                    let k0 = kernel.integral(s_clip) - kernel.integral(s_new);
                    let k1 = kernel.first_moment(s_clip) - kernel.first_moment(s_new) - s_new * k0;
                    let slope = k1 / dt;
                    for ((o, g_old), g_new) in it {
                        *o += g_new * k0 + (g_old - g_new) * slope;
                    }
                }
                DirectRule::Midpoint => {
                    let mid = 0.5 * (s_old + s_new);
                    if mid >= window {
                        continue;
                    }
                    let factor = 0.5 * dt * kernel.value(mid);
                    for ((o, g_old), g_new) in it {
                        *o += factor * (g_new + g_old);
                    }
                }
            }
        }
        // Before the oldest sample: constant at its value, up to the window.
        let s_first = t_now - self.time(0);
        if s_first < window {
            let tail = kernel.integral(window) - kernel.integral(s_first);
            for (o, g) in out.iter_mut().zip(self.row(0, &channels)) {
                *o += tail * g;
            }
        }
    }

    /// Stieltjes form ∫_{t−T}^t f'(t') K(t − t') dt' for every channel, with f_now the current
    /// values at t_now (≥ the newest stored time).
    pub fn stieltjes(
        &self,
        kernel: &impl KernelFunction,
        rule: DirectRule,
        t_now: f64,
        f_now: &[f64],
        out: &mut [f64],
    ) {
        assert_eq!(f_now.len(), self.n_channels, "one current value per channel");
        assert_eq!(out.len(), self.n_channels, "one output per channel");
        self.stieltjes_range(kernel, rule, t_now, 0..self.n_channels, f_now, out)
    }

    /// The Stieltjes form for one channel with its own kernel (e.g. its own radius).
    pub fn stieltjes_channel(
        &self,
        kernel: &impl KernelFunction,
        rule: DirectRule,
        t_now: f64,
        channel: usize,
        f_now: f64,
    ) -> f64 {
        assert!(channel < self.n_channels, "channel {channel} out of range");
        let mut out = [0.0];
        self.stieltjes_range(kernel, rule, t_now, channel..channel + 1, &[f_now], &mut out);
        out[0]
    }

    /// Value form ∫_0^T K(s) g(t − s) ds for every channel, with g_now the current values at
    /// t_now; before the oldest stored sample, g is taken as constant at that sample's value.
    pub fn value_form(
        &self,
        kernel: &impl KernelFunction,
        rule: DirectRule,
        t_now: f64,
        g_now: &[f64],
        out: &mut [f64],
    ) {
        assert_eq!(g_now.len(), self.n_channels, "one current value per channel");
        assert_eq!(out.len(), self.n_channels, "one output per channel");
        self.value_range(kernel, rule, t_now, 0..self.n_channels, g_now, out)
    }

    /// The value form for one channel with its own kernel.
    pub fn value_form_channel(
        &self,
        kernel: &impl KernelFunction,
        rule: DirectRule,
        t_now: f64,
        channel: usize,
        g_now: f64,
    ) -> f64 {
        assert!(channel < self.n_channels, "channel {channel} out of range");
        let mut out = [0.0];
        self.value_range(kernel, rule, t_now, channel..channel + 1, &[g_now], &mut out);
        out[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::creep::CreepParameters;
    use crate::kernels::zielke;
    use crate::kernels::{ExponentialSum, Scale, StieltjesConvolution, TimeScaled, ValueConvolution};

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// A test signal: sinusoids of two frequencies on a mean (velocity-like or area-like).
    fn signal(t: f64) -> f64 {
        1.0 + 0.5 * (2.0 * std::f64::consts::PI * t).sin() + 0.2 * (13.0 * t).cos()
    }

    /// Variable steps: dt oscillating between 0.5 and 1.5 of `dt0`.
    fn step(n: usize, dt0: f64) -> f64 {
        dt0 * (1.0 + 0.5 * (0.37 * n as f64).sin())
    }

    #[test]
    fn rejects_bad_configuration() {
        assert!(HistoryConvolution::new(1, 0.0, 1, 10).is_err());
        assert!(HistoryConvolution::new(1, 1.0, 0, 10).is_err());
        assert!(HistoryConvolution::new(1, 1.0, 1, 1).is_err());
        let mut h = HistoryConvolution::new(1, 1.0, 1, 4).unwrap();
        h.push(0.0, &[1.0]).unwrap();
        assert!(matches!(h.push(0.0, &[1.0]), Err(KernelError::TimeNotIncreasing { .. })));
        // Four samples 0.1 s apart fit; a fifth inside the 1 s window does not.
        for k in 1..4 {
            h.push(0.1 * k as f64, &[1.0]).unwrap();
        }
        assert!(matches!(h.push(0.4, &[1.0]), Err(KernelError::HistoryFull { .. })));
    }

    #[test]
    fn ring_drops_samples_outside_the_window_and_honours_the_stride() {
        let mut h = HistoryConvolution::with_min_step(2, 0.1, 3, 0.01).unwrap();
        for k in 0..100 {
            let t = 0.01 * k as f64;
            h.push(t, &[t, -t]).unwrap();
        }
        // Every third sample is stored (t = 0, 0.03, …, 0.99); those kept span the window.
        assert!(h.time(0) <= 0.99 - 0.1 && h.time(1) > 0.99 - 0.1);
        assert!((h.time(h.len() - 1) - 0.99).abs() < 1e-12);
        assert!((h.time(1) - h.time(0) - 0.03).abs() < 1e-12);
        assert_eq!(h.value(h.len() - 1, 1), -h.time(h.len() - 1));
    }

    /// With the exponential sum as the kernel of both, the direct sum over an infinite window
    /// and the recursive update compute the same integral of the same piecewise-linear input:
    /// they must agree to round-off, with variable steps and per-node scales.
    #[test]
    fn direct_equals_recursive_for_an_exponential_kernel() {
        let kernel = ExponentialSum::new(vec![1.0, 3.0, 20.0], vec![0.7, 9.0, 400.0]).unwrap();
        let scales = [1.0, 2.5];
        let mut fr = StieltjesConvolution::new(&kernel, 2);
        let mut vr = ValueConvolution::new(&kernel, 2);
        let mut hist = HistoryConvolution::new(2, f64::INFINITY, 1, 2000).unwrap();
        let f = |t: f64| [signal(t), 2.0 * signal(0.7 * t)];
        let f0 = f(0.0);
        fr.set_steady(&f0, Scale::PerNode(&scales)).unwrap();
        vr.set_steady(&f0, Scale::PerNode(&scales)).unwrap();
        hist.push(0.0, &f0).unwrap();
        let mut t = 0.0;
        let (mut direct, mut recursive) = ([0.0; 2], [0.0; 2]);
        for n in 0..1500 {
            let dt = step(n, 1e-3);
            t += dt;
            let fn1 = f(t);
            fr.prepare(dt, Scale::PerNode(&scales)).unwrap();
            fr.advance(&fn1);
            vr.prepare(dt, Scale::PerNode(&scales)).unwrap();
            vr.advance(&fn1);
            hist.push(t, &fn1).unwrap();
        }
        let t_now = t;
        for (c, &s) in scales.iter().enumerate() {
            let k = TimeScaled { kernel: kernel.clone(), scale: s };
            let mut one = [0.0; 2];
            hist.stieltjes(&k, DirectRule::ProductIntegration, t_now, &f(t_now), &mut one);
            direct[c] = one[c];
            recursive[c] = fr.current_at(c);
            assert!((direct[c] - recursive[c]).abs() < 1e-10 * direct[c].abs().max(1.0));
            hist.value_form(&k, DirectRule::ProductIntegration, t_now, &f(t_now), &mut one);
            assert!(rel(vr.current_at(c), one[c]) < 1e-11, "{} vs {}", vr.current_at(c), one[c]);
        }
    }

    /// Direct (exact kernel, long window) and recursive (exponential fit) agree for a test
    /// signal to the accuracy of the fit: creep and friction.
    #[test]
    fn direct_with_exact_kernels_agrees_with_recursive_fits() {
        // Creep: the direct sum against J̇ (2.2.30), window 5 s (tail E1(12.2) ≈ 4e-7).
        let creep = CreepParameters::thesis();
        let sum = creep.exponential_sum();
        let mut vr = ValueConvolution::new(&sum, 1);
        let mut hist = HistoryConvolution::new(1, 5.0, 1, 12_000).unwrap();
        vr.set_steady(&[signal(0.0)], Scale::Uniform(1.0)).unwrap();
        hist.push(0.0, &[signal(0.0)]).unwrap();
        let mut t = 0.0;
        for n in 0..8000 {
            let dt = step(n, 1e-3);
            t += dt;
            vr.prepare(dt, Scale::Uniform(1.0)).unwrap();
            vr.advance(&[signal(t)]);
            hist.push(t, &[signal(t)]).unwrap();
        }
        let mut direct = [0.0];
        hist.value_form(&creep, DirectRule::ProductIntegration, t, &[signal(t)], &mut direct);
        let e = rel(vr.current_at(0), direct[0]);
        assert!(e < 1e-3, "creep: recursive {} direct {} ({e:e})", vr.current_at(0), direct[0]);

        // Friction in a small artery (R = 0.2 cm: ρR²/μ = 1.04 s), window 10 s (τ_T = 9.6,
        // W ≈ e^{−253}), the integral of u̇ = signal'.
        let scale = zielke::time_scale(0.2, 1.04, 0.04);
        let w = zielke::exponential_sum();
        let mut fr = StieltjesConvolution::new(&w, 1);
        let mut hist = HistoryConvolution::new(1, 10.0, 1, 12_000).unwrap();
        fr.set_steady(&[signal(0.0)], Scale::Uniform(scale)).unwrap();
        hist.push(0.0, &[signal(0.0)]).unwrap();
        let mut t = 0.0;
        for n in 0..8000 {
            let dt = step(n, 1e-3);
            t += dt;
            fr.prepare(dt, Scale::Uniform(scale)).unwrap();
            fr.advance(&[signal(t)]);
            hist.push(t, &[signal(t)]).unwrap();
        }
        let exact = zielke::exact_kernel(scale);
        let mut direct = [0.0];
        hist.stieltjes(&exact, DirectRule::ProductIntegration, t, &[signal(t)], &mut direct);
        let e = rel(fr.current_at(0), direct[0]);
        assert!(e < 2e-3, "friction: recursive {} direct {} ({e:e})", fr.current_at(0), direct[0]);
    }

    /// The thesis's midpoint rule converges to the product-integration value as the steps
    /// shrink, at first order near W's s^{-1/2} singularity (the error halves with the step
    /// only as √Δ: it is dominated by the newest segment).
    #[test]
    fn thesis_midpoint_rule_converges() {
        let scale = zielke::time_scale(0.5, 1.04, 0.04);
        let exact = zielke::exact_kernel(scale);
        let mut errors = vec![];
        for &dt in &[4e-3, 1e-3, 2.5e-4] {
            let n = (1.0 / dt) as usize;
            let mut hist = HistoryConvolution::new(1, 2.0, 1, n + 10).unwrap();
            for k in 0..=n {
                let t = k as f64 * dt;
                hist.push(t, &[signal(t)]).unwrap();
            }
            let t = n as f64 * dt;
            let (mut pi, mut mid) = ([0.0], [0.0]);
            hist.stieltjes(&exact, DirectRule::ProductIntegration, t, &[signal(t)], &mut pi);
            hist.stieltjes(&exact, DirectRule::Midpoint, t, &[signal(t)], &mut mid);
            errors.push(rel(mid[0], pi[0]));
        }
        assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
        // A 16-fold smaller step must reduce the error at least 3-fold (√16 = 4 expected).
        assert!(errors[2] < errors[0] / 3.0, "{errors:?}");
    }

    /// The stride (every k-th step stored) converges too: the input between stored samples is
    /// interpolated linearly, an O((kΔ)²) error.
    #[test]
    fn stride_costs_second_order_accuracy() {
        let creep = CreepParameters::thesis();
        let dt = 5e-4;
        let eval = |stride: usize| {
            let mut hist = HistoryConvolution::new(1, 3.0, stride, 10_000).unwrap();
            let n = 4000;
            for k in 0..=n {
                let t = k as f64 * dt;
                hist.push(t, &[signal(t)]).unwrap();
            }
            let t = n as f64 * dt;
            let mut out = [0.0];
            hist.value_form(&creep, DirectRule::ProductIntegration, t, &[signal(t)], &mut out);
            out[0]
        };
        let reference = eval(1);
        let e2 = rel(eval(2), reference);
        let e4 = rel(eval(4), reference);
        assert!(e2 < 1e-5 && e4 < 4e-5, "stride errors {e2:e}, {e4:e}");
        assert!(e4 > 2.0 * e2, "error should grow with the stride: {e2:e}, {e4:e}");
    }

    /// A 30 s history of sin(ωt) and cos(ωt), ω = 2π (1 Hz), at Δt = 2 ms: the two channels
    /// are the real and imaginary parts of e^{iωt}, so the norm of the two convolutions is the
    /// amplitude of the response, whatever the phase at which the window cuts.
    fn one_hertz_history() -> (HistoryConvolution, f64, [f64; 2]) {
        let (dt, n) = (2e-3, 15_000);
        let w = 2.0 * std::f64::consts::PI;
        let mut hist = HistoryConvolution::new(2, f64::INFINITY, 1, n + 10).unwrap();
        for k in 0..=n {
            let t = k as f64 * dt;
            hist.push(t, &[(w * t).sin(), (w * t).cos()]).unwrap();
        }
        let t = n as f64 * dt;
        (hist, t, [(w * t).sin(), (w * t).cos()])
    }

    /// Relative amplitude error of the windowed convolution against the whole history.
    fn truncation_error(hist: &HistoryConvolution, window: f64, eval: &dyn Fn(&HistoryConvolution, &mut [f64])) -> f64 {
        let mut h = hist.clone();
        let (mut full, mut cut) = ([0.0; 2], [0.0; 2]);
        h.window_s = f64::INFINITY;
        eval(&h, &mut full);
        h.window_s = window;
        eval(&h, &mut cut);
        ((full[0] - cut[0]).powi(2) + (full[1] - cut[1]).powi(2)).sqrt() / (full[0].powi(2) + full[1].powi(2)).sqrt()
    }

    /// The figures of the module doc: the error of the thesis's 0.5 s window, and the window
    /// that 1e-3 needs (checked to ±0.05 s, or ±5 %: below it the error exceeds 1e-3).
    #[test]
    fn window_truncation_creep() {
        let creep = CreepParameters::thesis();
        // Constant input: the relative error is the kernel's tail fraction E1(T/τ2)/ln(τ2/τ1).
        let tail =
            |window: f64| crate::kernels::special::e1(window / creep.tau2_s) / (creep.tau2_s / creep.tau1_s).ln();
        let mut hist = HistoryConvolution::new(1, 0.5, 1, 1000).unwrap();
        for k in 0..=500 {
            hist.push(k as f64 * 2e-3, &[1.0]).unwrap();
        }
        let mut cut = [0.0];
        hist.value_form(&creep, DirectRule::ProductIntegration, 1.0, &[1.0], &mut cut);
        assert!(rel(cut[0], creep.total_creep() * (1.0 - tail(0.5))) < 1e-12);
        assert!((tail(0.5) - 0.0247).abs() < 1e-4, "{}", tail(0.5));
        assert!(tail(1.48) < 1e-3 && tail(1.47) > 1e-3);
        // 1 Hz sinusoid.
        let (hist, t, now) = one_hertz_history();
        let eval = |h: &HistoryConvolution, out: &mut [f64]| {
            h.value_form(&creep, DirectRule::ProductIntegration, t, &now, out)
        };
        let e05 = truncation_error(&hist, 0.5, &eval);
        assert!((e05 - 0.0142).abs() < 5e-4, "0.5 s: {e05:e}");
        assert!(truncation_error(&hist, 1.25, &eval) < 1e-3);
        assert!(truncation_error(&hist, 1.20, &eval) > 1e-3);
    }

    #[test]
    fn window_truncation_friction() {
        let (hist, t, now) = one_hertz_history();
        // (radius cm, error at 0.5 s, window for 1e-3 in s)
        let cases = [(1.45, 0.202, 9.9), (1.0, 0.159, 5.15), (0.5, 0.0467, 1.45), (0.2, 1.4e-6, 0.25)];
        for (radius, e05_doc, window_doc) in cases {
            let kernel = zielke::exact_kernel(zielke::time_scale(radius, 1.04, 0.04));
            let eval = |h: &HistoryConvolution, out: &mut [f64]| {
                h.stieltjes(&kernel, DirectRule::ProductIntegration, t, &now, out)
            };
            let e05 = truncation_error(&hist, 0.5, &eval);
            assert!(rel(e05, e05_doc) < 0.02, "R = {radius}: 0.5 s gives {e05:e}");
            assert!(truncation_error(&hist, window_doc, &eval) < 1e-3, "R = {radius}");
            let shorter = (window_doc - 0.05).min(0.95 * window_doc);
            assert!(truncation_error(&hist, shorter, &eval) > 1e-3, "R = {radius}");
        }
    }
}
