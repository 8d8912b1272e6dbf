//! The posterior of the six parameters over the surrogates (issue #16), sampled by the affine-invariant ensemble
//! sampler of Goodman and Weare (2010); [`super::posterior`] summarizes the samples.
//!
//! **Likelihood** ([`Likelihood`]). The relative residuals of (5.1), r_i(x) = (F_s,i(x) − F_m,i)/F_m,i (F_s the
//! surrogates, F_m the measured features), are taken as independent Gaussians of relative standard deviation σ_i:
//! log L(x) = −½ Σ (r_i/σ_i)². The caller composes σ_i² = σ_noise,i² + σ_surrogate,i² + σ_discrepancy,i²
//! ([`Likelihood::composed`]): the measurement's own noise, the surrogate's error (its leave-one-out RMS relative
//! error, [`super::inversion::Surrogates::leave_one_out_errors`]) and the model's discrepancy from the patient
//! (from hold-out cases), each a relative standard deviation; none may be zero, so each σ_i is at least
//! [`RELATIVE_SIGMA_FLOOR`] (0.1 %, the floor per feature that [`super::inversion::assess`] applies to the misfit).
//! With every σ_i equal to σ, −log L = (5.1)/(2σ²): the Nelder–Mead estimate is the posterior's mode.
//!
//! **Prior**: uniform over the unit cube of the free dimensionless coordinates (4.2.1); fixed parameters are held
//! at their values, as [`super::inversion::invert`] holds them. Outside the cube, and where the surrogates have no
//! support (`predict_dimensionless` errs: far from every library point), the log-density is −∞.
//!
//! **Sampler** ([`sample_ensemble`]): the stretch move (Goodman and Weare 2010, eq. 7–10) with a = 2, the walkers
//! split in two halves updated alternately, each walker of one half stretched along the line to a walker of the other
//! half (Foreman-Mackey et al. 2013, emcee's Algorithm 3): Y = X_j + z (X_k − X_j), z ~ g(z) ∝ 1/√z on [1/a, a],
//! accepted with probability min(1, z^(d−1) p(Y)/p(X_k)). It is invariant under affine maps of the coordinates, so a
//! strong trade-off (a long thin ridge such as CVP–SVR) costs it no more than a round posterior. Deterministic: one
//! seeded [`SplitMix64`]. The walkers start in a small ball around a given point (the Nelder–Mead estimate):
//! Gaussian, of standard deviation [`SamplerOptions::start_radius`] per coordinate, reflected into the unit cube (not
//! clamped, so no two walkers share a coordinate on a bound, which the stretch move could never leave); a start of
//! −∞ log-density is redrawn nearer the point.
//!
//! **Diagnostics** ([`SamplerDiagnostics`]), from the chain after burn-in: the acceptance fraction; per coordinate
//! the integrated autocorrelation time τ (Sokal's windowed estimate on the walker-averaged autocovariance, window the
//! least M ≥ 5 τ(M), as emcee), the effective sample size (walkers × steps / τ), and the split-R̂ of Gelman et al.
//! (BDA3 §11.4) over the walkers' chains each cut in two halves. [`SamplerDiagnostics::mixed`] says whether the
//! chain can be trusted: R̂ ≤ [`R_HAT_LIMIT`] and at least [`MIN_STEPS_PER_TAU`] τ of steps kept.
//!
//! Defaults ([`SamplerOptions::default`]) and their cost are measured in DESIGN-NOTES ("Uncertainty of an estimate
//! (issue #16)"). Numerics only: nothing here prints or touches files.

use super::inversion::{checked_inputs, EstimationError, Feature, Surrogates};
use super::posterior::Posterior;
use super::selftest::SplitMix64;
use super::space::{Axis, EstimationPoint, ParameterSpace};
use rayon::prelude::*;

/// The stretch move's scale a (Goodman and Weare's, and emcee's, default).
pub const STRETCH: f64 = 2.0;
/// The least relative standard deviation of a feature in the likelihood: 0.1 %.
pub const RELATIVE_SIGMA_FLOOR: f64 = 1e-3;
/// The split-R̂ above which a chain is said not to have mixed. Over an ensemble's walkers, which are not
/// independent chains (each moves along the others), R̂ stays above the 1.01–1.1 of independent chains long after
/// the quantiles have settled: on the standard case's radial pulse (849-run library, 2000 steps, five free) it is
/// 1.06–1.20 while the 90 % bounds move by at most 3 % of their ranges between seeds (DESIGN-NOTES).
pub const R_HAT_LIMIT: f64 = 1.25;
/// The kept steps per integrated autocorrelation time below which a chain is said not to have mixed (the same
/// case: τ ≈ 80–160 steps, so 2000 steps hold 12–25 τ).
pub const MIN_STEPS_PER_TAU: f64 = 10.0;
/// Sokal's window: the autocorrelation sum stops at the least lag M ≥ this multiple of τ(M).
const SOKAL_WINDOW: f64 = 5.0;
/// A start walker of −∞ log-density is redrawn this many times, each time nearer the start point.
const START_REDRAWS: usize = 30;

/// What stops the sampler.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SamplerError {
    #[error("{what} = {value} is invalid: {why}")]
    InvalidOption { what: &'static str, value: f64, why: &'static str },
    #[error("the relative standard deviation of feature {index} is {value}: it must be finite and non-negative")]
    BadSigma { index: usize, value: f64 },
    #[error("{got} standard deviations for {expected} features")]
    SigmaCount { got: usize, expected: usize },
    #[error("the start point has {got} coordinates for a density of {expected}")]
    StartDimension { got: usize, expected: usize },
    #[error("the log-density is not finite at the start point: the walkers cannot start there")]
    NoFiniteStart,
}

/// The Gaussian likelihood of the relative residuals, one relative standard deviation per feature.
#[derive(Debug, Clone, PartialEq)]
pub struct Likelihood {
    sigma: Vec<f64>,
}

impl Likelihood {
    /// Relative standard deviations σ_i as given, each raised to [`RELATIVE_SIGMA_FLOOR`].
    pub fn new(sigma: &[f64]) -> Result<Likelihood, SamplerError> {
        Likelihood::composed(sigma, &[], &[])
    }

    /// σ_i = √(σ_noise,i² + σ_surrogate,i² + σ_discrepancy,i²), at least [`RELATIVE_SIGMA_FLOOR`]; each a relative
    /// standard deviation per feature, in the surrogates' feature order. An empty slice stands for zeros (e.g. no
    /// discrepancy measured yet); the others must have one value per feature.
    pub fn composed(noise: &[f64], surrogate: &[f64], discrepancy: &[f64]) -> Result<Likelihood, SamplerError> {
        let n = noise.len().max(surrogate.len()).max(discrepancy.len());
        for part in [noise, surrogate, discrepancy] {
            if !part.is_empty() && part.len() != n {
                return Err(SamplerError::SigmaCount { got: part.len(), expected: n });
            }
        }
        let mut sigma = vec![0.0; n];
        for part in [noise, surrogate, discrepancy] {
            for (index, (s, &v)) in sigma.iter_mut().zip(part).enumerate() {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(SamplerError::BadSigma { index, value: v });
                }
                *s += v * v;
            }
        }
        sigma.iter_mut().for_each(|s| *s = s.sqrt().max(RELATIVE_SIGMA_FLOOR));
        Ok(Likelihood { sigma })
    }

    /// The relative standard deviations, per feature.
    pub fn sigma(&self) -> &[f64] {
        &self.sigma
    }

    /// −½ Σ ((predicted_i − measured_i)/(measured_i σ_i))². No allocation.
    pub fn log_density(&self, predicted: &[f64], measured: &[f64]) -> f64 {
        -0.5 * predicted
            .iter()
            .zip(measured)
            .zip(&self.sigma)
            .map(|((s, m), sigma)| ((s - m) / (m * sigma)).powi(2))
            .sum::<f64>()
    }
}

/// Control of the ensemble sampler.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplerOptions {
    /// Walkers; None: [`default_walkers`] of the dimension. At least 2 d + 2 and even.
    pub walkers: Option<usize>,
    /// Steps kept after the burn-in (each step moves every walker once).
    pub steps: usize,
    /// Steps discarded first.
    pub burn_in: usize,
    /// Keep every `thin`-th kept step as samples (the diagnostics use every kept step).
    pub thin: usize,
    pub seed: u64,
    /// Standard deviation of the start ball per dimensionless coordinate.
    pub start_radius: f64,
    /// Uniform draws over the cube from which every walker's start but the first is taken instead, by importance
    /// resampling (without replacement, weights ∝ the density): a ridge or a second mode far from the start point is
    /// then populated from the first step instead of after many autocorrelation times. 0: the ball only.
    pub prior_draws: usize,
}

impl Default for SamplerOptions {
    /// Measured in DESIGN-NOTES: the 5 %/95 % quantiles of a 6-parameter posterior over an 850-run library move by
    /// about 1 % of the range between seeds, in well under 1.5 s (release).
    fn default() -> Self {
        SamplerOptions {
            walkers: None,
            steps: 2000,
            burn_in: 700,
            thin: 1,
            seed: 1,
            start_radius: 0.01,
            prior_draws: 2000,
        }
    }
}

/// The default number of walkers in `dimensions` dimensions: 4 d, at least 2 d + 2, even.
pub fn default_walkers(dimensions: usize) -> usize {
    let w = (4 * dimensions).max(2 * dimensions + 2);
    w + w % 2
}

/// Whether the chain mixed, and how well.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SamplerDiagnostics {
    pub walkers: usize,
    /// Kept steps (after burn-in, before thinning).
    pub steps: usize,
    pub burn_in: usize,
    pub thin: usize,
    /// Accepted moves over proposed moves, burn-in included.
    pub acceptance_fraction: f64,
    /// Per coordinate (for a posterior: per free parameter, in [`Axis::ALL`] order), the integrated
    /// autocorrelation time in steps; infinite where a coordinate never moved.
    pub autocorrelation_steps: Vec<f64>,
    /// Per coordinate, walkers × kept steps / τ.
    pub effective_samples: Vec<f64>,
    /// Per coordinate, the split-R̂ over the walkers' chains cut in halves.
    pub split_r_hat: Vec<f64>,
    /// Log-density evaluations, burn-in included.
    pub evaluations: usize,
}

impl SamplerDiagnostics {
    /// Every R̂ at most [`R_HAT_LIMIT`] and at least [`MIN_STEPS_PER_TAU`] τ of kept steps per coordinate.
    pub fn mixed(&self) -> bool {
        self.split_r_hat.iter().all(|r| *r <= R_HAT_LIMIT)
            && self.autocorrelation_steps.iter().all(|t| self.steps as f64 >= MIN_STEPS_PER_TAU * t)
    }
}

/// The chain of [`sample_ensemble`].
#[derive(Debug, Clone, PartialEq)]
pub struct EnsembleChain {
    pub dimensions: usize,
    /// Kept positions, step-major then walker, `dimensions` values each (every kept step, not thinned).
    positions: Vec<f64>,
    pub diagnostics: SamplerDiagnostics,
}

impl EnsembleChain {
    /// The samples: every walker's position at every `thin`-th kept step.
    pub fn samples(&self) -> impl Iterator<Item = &[f64]> + '_ {
        let w = self.diagnostics.walkers;
        let thin = self.diagnostics.thin;
        self.positions
            .chunks_exact(w * self.dimensions)
            .step_by(thin)
            .flat_map(move |s| s.chunks_exact(self.dimensions))
    }

    pub fn sample_count(&self) -> usize {
        self.diagnostics.steps.div_ceil(self.diagnostics.thin) * self.diagnostics.walkers
    }
}

/// Sample the density `exp(log_density)` over the unit cube [0, 1]^d (d = `start.len()`; the density must be −∞
/// where it is not defined, outside the cube included) by the stretch move, the walkers starting in a ball around
/// `start` (module doc).
pub fn sample_ensemble(
    log_density: impl Fn(&[f64]) -> f64 + Sync,
    start: &[f64],
    options: &SamplerOptions,
) -> Result<EnsembleChain, SamplerError> {
    let d = start.len();
    if d == 0 {
        return Err(SamplerError::StartDimension { got: 0, expected: 1 });
    }
    let walkers = options.walkers.unwrap_or_else(|| default_walkers(d));
    if walkers < 2 * d + 2 || walkers % 2 != 0 {
        return Err(SamplerError::InvalidOption {
            what: "walkers",
            value: walkers as f64,
            why: "needs an even number, at least twice the free dimensions plus 2",
        });
    }
    if options.steps < 4 {
        return Err(SamplerError::InvalidOption {
            what: "steps",
            value: options.steps as f64,
            why: "needs at least 4 kept steps",
        });
    }
    if options.thin == 0 {
        return Err(SamplerError::InvalidOption { what: "thin", value: 0.0, why: "needs at least 1" });
    }
    if !(options.start_radius.is_finite() && options.start_radius > 0.0) {
        return Err(SamplerError::InvalidOption {
            what: "start radius",
            value: options.start_radius,
            why: "must be finite and positive",
        });
    }
    let finite = |v: f64| if v.is_nan() { f64::NEG_INFINITY } else { v };
    let mut start_in = start.to_vec();
    start_in.iter_mut().for_each(|x| *x = x.clamp(0.0, 1.0));
    let start_logp = finite(log_density(&start_in));
    if start_logp == f64::NEG_INFINITY {
        return Err(SamplerError::NoFiniteStart);
    }
    let mut rng = SplitMix64::new(options.seed);
    let mut evaluations = 1;
    let mut positions = vec![0.0; walkers * d];
    let mut logp = vec![0.0; walkers];
    for k in 0..walkers {
        let x = &mut positions[k * d..(k + 1) * d];
        let mut radius = options.start_radius;
        let mut lp = f64::NEG_INFINITY;
        for _ in 0..START_REDRAWS {
            for (xi, &c) in x.iter_mut().zip(&start_in) {
                *xi = reflect_into_unit(c + radius * rng.gaussian());
            }
            lp = finite(log_density(x));
            evaluations += 1;
            if lp > f64::NEG_INFINITY {
                break;
            }
            radius /= 2.0;
        }
        if lp == f64::NEG_INFINITY {
            x.copy_from_slice(&start_in);
            lp = start_logp;
        }
        logp[k] = lp;
    }
    if options.prior_draws > 0 {
        // Importance resampling from the uniform prior for every walker but the first, which stays at the start
        // point's ball (so the mode the minimizer found is always held). The draws are made in order from the one
        // seeded stream and evaluated in parallel: the result does not depend on the threads.
        let xs: Vec<f64> = (0..options.prior_draws * d).map(|_| rng.uniform()).collect();
        let lps: Vec<f64> = xs.par_chunks(d).map(|x| finite(log_density(x))).collect();
        evaluations += options.prior_draws;
        let draws: Vec<(Vec<f64>, f64)> =
            xs.chunks(d).zip(lps).filter(|(_, lp)| *lp > f64::NEG_INFINITY).map(|(x, lp)| (x.to_vec(), lp)).collect();
        let top = draws.iter().fold(f64::NEG_INFINITY, |m, (_, lp)| m.max(*lp));
        let mut weights: Vec<f64> = draws.iter().map(|(_, lp)| (lp - top).exp()).collect();
        for k in 1..walkers {
            let total: f64 = weights.iter().sum();
            if !(total > 0.0) {
                break;
            }
            let mut u = rng.uniform() * total;
            let mut pick = weights.len() - 1;
            for (i, w) in weights.iter().enumerate() {
                if u < *w {
                    pick = i;
                    break;
                }
                u -= w;
            }
            positions[k * d..(k + 1) * d].copy_from_slice(&draws[pick].0);
            logp[k] = draws[pick].1;
            weights[pick] = 0.0;
        }
    }

    let half = walkers / 2;
    // One half's proposals are made in order from the seeded stream, their densities evaluated in parallel (each
    // walker of a half moves along the other half, so they are independent), then accepted in order.
    let mut proposals = vec![0.0; half * d];
    let mut stretches = vec![0.0; half];
    let mut proposed_logp = vec![0.0; half];
    let mut chain = Vec::with_capacity(options.steps * walkers * d);
    let (mut accepted, mut proposed) = (0usize, 0usize);
    for step in 0..options.burn_in + options.steps {
        for h in 0..2 {
            let (active, other) = if h == 0 { (0, half) } else { (half, 0) };
            for m in 0..half {
                let k = active + m;
                let j = other + ((rng.uniform() * half as f64) as usize).min(half - 1);
                let z = ((STRETCH - 1.0) * rng.uniform() + 1.0).powi(2) / STRETCH;
                stretches[m] = z;
                for i in 0..d {
                    let xj = positions[j * d + i];
                    proposals[m * d + i] = xj + z * (positions[k * d + i] - xj);
                }
            }
            proposals.par_chunks(d).zip(proposed_logp.par_iter_mut()).for_each(|(x, lp)| *lp = finite(log_density(x)));
            evaluations += half;
            proposed += half;
            for m in 0..half {
                let k = active + m;
                let lp = proposed_logp[m];
                let log_ratio = (d as f64 - 1.0) * stretches[m].ln() + lp - logp[k];
                if lp > f64::NEG_INFINITY && (1.0 - rng.uniform()).ln() < log_ratio {
                    positions[k * d..(k + 1) * d].copy_from_slice(&proposals[m * d..(m + 1) * d]);
                    logp[k] = lp;
                    accepted += 1;
                }
            }
        }
        if step >= options.burn_in {
            chain.extend_from_slice(&positions);
        }
    }
    let n = options.steps;
    let series = |w: usize, i: usize| chain.iter().skip(w * d + i).step_by(walkers * d).copied();
    let mut autocorrelation_steps = Vec::with_capacity(d);
    let mut split_r_hat = Vec::with_capacity(d);
    let mut buffer = vec![0.0; n];
    let mut chains: Vec<Vec<f64>> = vec![Vec::with_capacity(n); walkers];
    for i in 0..d {
        for (w, c) in chains.iter_mut().enumerate() {
            c.clear();
            c.extend(series(w, i));
        }
        autocorrelation_steps.push(integrated_autocorrelation(&chains, &mut buffer));
        split_r_hat.push(split_r_hat_of(&chains));
    }
    let effective_samples = autocorrelation_steps.iter().map(|t| (walkers * n) as f64 / t).collect();
    Ok(EnsembleChain {
        dimensions: d,
        positions: chain,
        diagnostics: SamplerDiagnostics {
            walkers,
            steps: n,
            burn_in: options.burn_in,
            thin: options.thin,
            acceptance_fraction: accepted as f64 / proposed.max(1) as f64,
            autocorrelation_steps,
            effective_samples,
            split_r_hat,
            evaluations,
        },
    })
}

/// x reflected at 0 and 1 until inside [0, 1].
fn reflect_into_unit(mut x: f64) -> f64 {
    if !x.is_finite() {
        return 0.5;
    }
    x = x.rem_euclid(2.0);
    if x > 1.0 {
        2.0 - x
    } else {
        x
    }
}

/// The integrated autocorrelation time of equal-length chains, in steps: the autocovariance averaged over the
/// chains (each about its own mean), normalized at lag 0, summed to Sokal's window. `buffer` holds the averaged
/// autocovariance (one chain's length). Infinite if no chain moved.
fn integrated_autocorrelation(chains: &[Vec<f64>], buffer: &mut [f64]) -> f64 {
    let n = chains[0].len();
    let means: Vec<f64> = chains.iter().map(|c| c.iter().sum::<f64>() / n as f64).collect();
    let lag = |t: usize| -> f64 {
        chains
            .iter()
            .zip(&means)
            .map(|(c, m)| c[..n - t].iter().zip(&c[t..]).map(|(a, b)| (a - m) * (b - m)).sum::<f64>())
            .sum::<f64>()
            / (n * chains.len()) as f64
    };
    let c0 = lag(0);
    if !(c0 > 0.0) {
        return f64::INFINITY;
    }
    buffer[0] = 1.0;
    let mut tau = 1.0;
    for t in 1..n / 2 {
        buffer[t] = lag(t) / c0;
        tau += 2.0 * buffer[t];
        if t as f64 >= SOKAL_WINDOW * tau {
            break;
        }
    }
    tau.max(1.0)
}

/// Split-R̂ (Gelman et al., BDA3 §11.4) over the chains each cut into two halves.
fn split_r_hat_of(chains: &[Vec<f64>]) -> f64 {
    let l = chains[0].len() / 2;
    let halves = chains.iter().flat_map(|c| [&c[..l], &c[l..2 * l]]);
    let (mut means, mut variances) = (Vec::new(), Vec::new());
    for h in halves {
        let m = h.iter().sum::<f64>() / l as f64;
        means.push(m);
        variances.push(h.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (l - 1) as f64);
    }
    let m = means.len() as f64;
    let grand = means.iter().sum::<f64>() / m;
    let between = l as f64 * means.iter().map(|x| (x - grand).powi(2)).sum::<f64>() / (m - 1.0);
    let within = variances.iter().sum::<f64>() / m;
    let pooled = (l as f64 - 1.0) / l as f64 * within + between / l as f64;
    if within > 0.0 {
        (pooled / within).sqrt()
    } else if pooled > 0.0 {
        f64::INFINITY
    } else {
        1.0
    }
}

/// A sampled posterior: its summary, the sampler's diagnostics, and the samples (full points in the space's units,
/// the fixed values substituted; every walker at every `thin`-th kept step).
#[derive(Debug, Clone, PartialEq)]
pub struct SampledPosterior {
    pub posterior: Posterior,
    pub diagnostics: SamplerDiagnostics,
    pub samples: Vec<[f64; 6]>,
}

/// The posterior of the free parameters given `measured` features (in the surrogates' order, the model's scale),
/// with the parameters in `fixed` held (space units), sampled from walkers around `start` (the Nelder–Mead estimate;
/// clamped into the space). The integrator's entry point.
pub fn sample_posterior(
    surrogates: &Surrogates,
    measured: &[f64],
    fixed: &[Option<f64>; 6],
    start: &EstimationPoint,
    likelihood: &Likelihood,
    options: &SamplerOptions,
) -> Result<SampledPosterior, EstimationError> {
    sample_posterior_of(
        |x, out| surrogates.predict_dimensionless(x, out).is_ok(),
        surrogates.space(),
        surrogates.features(),
        measured,
        fixed,
        start,
        likelihood,
        options,
    )
}

/// [`sample_posterior`] over any model of the features: `model(x, out)` writes the features at the dimensionless
/// point x into `out` (in `features` order) and says whether it could.
#[allow(clippy::too_many_arguments)]
pub fn sample_posterior_of(
    model: impl Fn(&[f64; 6], &mut [f64]) -> bool + Sync,
    space: &ParameterSpace,
    features: &[Feature],
    measured: &[f64],
    fixed: &[Option<f64>; 6],
    start: &EstimationPoint,
    likelihood: &Likelihood,
    options: &SamplerOptions,
) -> Result<SampledPosterior, EstimationError> {
    let fixed_x = checked_inputs(space, features, measured, fixed)?;
    if likelihood.sigma.len() != features.len() {
        return Err(SamplerError::SigmaCount { got: likelihood.sigma.len(), expected: features.len() }.into());
    }
    let free: Vec<Axis> = Axis::ALL.iter().copied().filter(|a| fixed_x[a.index()].is_none()).collect();
    let full = |y: &[f64]| -> [f64; 6] {
        let mut x = [0.0; 6];
        let mut j = 0;
        for (k, xk) in x.iter_mut().enumerate() {
            *xk = fixed_x[k].unwrap_or_else(|| {
                j += 1;
                y[j - 1]
            });
        }
        x
    };
    let log_density = |y: &[f64]| -> f64 {
        if y.iter().any(|v| !(0.0..=1.0).contains(v)) {
            return f64::NEG_INFINITY;
        }
        // A buffer per evaluation: the evaluations run in parallel (six numbers, against a Shepard evaluation's
        // tens of microseconds).
        let mut scratch = vec![0.0; features.len()];
        if model(&full(y), &mut scratch) {
            likelihood.log_density(&scratch, measured)
        } else {
            f64::NEG_INFINITY
        }
    };
    let start_x = space.dimensionless(start);
    let start_y: Vec<f64> = free.iter().map(|a| start_x[a.index()].clamp(0.0, 1.0)).collect();
    let chain = sample_ensemble(log_density, &start_y, options)?;
    let samples: Vec<[f64; 6]> = chain
        .samples()
        .map(|y| {
            let x = full(y);
            std::array::from_fn(|k| {
                let (min, max) = space.range(Axis::ALL[k]);
                fixed[k].unwrap_or(min + (max - min) * x[k])
            })
        })
        .collect();
    let posterior = Posterior::summarize(&samples, &free, space).expect("at least 4 kept steps of 4 walkers");
    Ok(SampledPosterior { posterior, diagnostics: chain.diagnostics, samples })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::inversion::{feature_values, invert, InversionOptions, THESIS_FEATURES};
    use crate::estimate::posterior::Verdict;
    use crate::estimate::shepard::ShepardOptions;
    use crate::estimate::test_model::{quadratic_features, quadratic_library};

    /// Mean and covariance of coordinates `i`, `j` of samples.
    fn moments(samples: &[Vec<f64>], i: usize, j: usize) -> (f64, f64, f64, f64, f64) {
        let n = samples.len() as f64;
        let mi = samples.iter().map(|s| s[i]).sum::<f64>() / n;
        let mj = samples.iter().map(|s| s[j]).sum::<f64>() / n;
        let c = |a: usize, ma: f64, b: usize, mb: f64| {
            samples.iter().map(|s| (s[a] - ma) * (s[b] - mb)).sum::<f64>() / (n - 1.0)
        };
        (mi, mj, c(i, mi, i, mi), c(j, mj, j, mj), c(i, mi, j, mj))
    }

    #[test]
    fn the_stretch_move_reproduces_a_correlated_gaussian() {
        let (mu, sd, rho) = ([0.4, 0.6], [0.05, 0.03], 0.8);
        let log_density = |x: &[f64]| -> f64 {
            if x.iter().any(|v| !(0.0..=1.0).contains(v)) {
                return f64::NEG_INFINITY;
            }
            let (a, b) = ((x[0] - mu[0]) / sd[0], (x[1] - mu[1]) / sd[1]);
            -0.5 * (a * a - 2.0 * rho * a * b + b * b) / (1.0 - rho * rho)
        };
        let options = SamplerOptions { steps: 4000, burn_in: 500, seed: 11, ..SamplerOptions::default() };
        // Started off the mode: the burn-in must carry the walkers there.
        let chain = sample_ensemble(log_density, &[0.3, 0.7], &options).unwrap();
        let dg = &chain.diagnostics;
        assert_eq!(dg.walkers, 8);
        assert!(dg.mixed(), "{dg:?}");
        assert!((0.3..0.9).contains(&dg.acceptance_fraction), "{dg:?}");
        let ess = dg.effective_samples.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(ess > 500.0, "{dg:?}");
        let samples: Vec<Vec<f64>> = chain.samples().map(|s| s.to_vec()).collect();
        assert_eq!(samples.len(), chain.sample_count());
        assert_eq!(samples.len(), 8 * 4000);
        let (m0, m1, v0, v1, c01) = moments(&samples, 0, 1);
        // Four Monte-Carlo standard errors at the chain's own effective sample size.
        let k = 4.0 / ess.sqrt();
        assert!((m0 - mu[0]).abs() < k * sd[0] && (m1 - mu[1]).abs() < k * sd[1], "means {m0} {m1}, ESS {ess}");
        assert!((v0 / (sd[0] * sd[0]) - 1.0).abs() < k * 2f64.sqrt(), "variance {v0}");
        assert!((v1 / (sd[1] * sd[1]) - 1.0).abs() < k * 2f64.sqrt(), "variance {v1}");
        let r = c01 / (v0 * v1).sqrt();
        assert!((r - rho).abs() < k * (1.0 - rho * rho), "correlation {r}");
        // Seeded: the same seed gives the same chain, another seed another.
        let again = sample_ensemble(log_density, &[0.3, 0.7], &options).unwrap();
        assert_eq!(again, chain);
        let other = sample_ensemble(log_density, &[0.3, 0.7], &SamplerOptions { seed: 12, ..options }).unwrap();
        assert_ne!(other.samples().next(), chain.samples().next());
        // Thinning keeps every thin-th step.
        let thinned = sample_ensemble(log_density, &[0.3, 0.7], &SamplerOptions { thin: 7, ..options }).unwrap();
        assert_eq!(thinned.samples().count(), 8 * 4000usize.div_ceil(7));
        assert_eq!(thinned.samples().nth(8).unwrap(), samples[7 * 8].as_slice());
    }

    #[test]
    fn bad_options_and_a_start_of_zero_density_are_refused() {
        let flat = |x: &[f64]| if x.iter().all(|v| (0.0..=1.0).contains(v)) { 0.0 } else { f64::NEG_INFINITY };
        let o = SamplerOptions::default();
        let refused =
            |o: SamplerOptions| matches!(sample_ensemble(flat, &[0.5; 3], &o), Err(SamplerError::InvalidOption { .. }));
        assert!(refused(SamplerOptions { walkers: Some(7), ..o }));
        assert!(refused(SamplerOptions { walkers: Some(6), ..o }));
        assert!(refused(SamplerOptions { thin: 0, ..o }));
        assert!(refused(SamplerOptions { steps: 2, ..o }));
        assert!(refused(SamplerOptions { start_radius: 0.0, ..o }));
        assert_eq!(default_walkers(1), 4);
        assert_eq!(default_walkers(6), 24);
        let nowhere = |_: &[f64]| f64::NAN;
        assert_eq!(sample_ensemble(nowhere, &[0.5; 2], &o), Err(SamplerError::NoFiniteStart));
        // A start on a bound: walkers are reflected inside, not stacked on it, so the flat density is still filled.
        let short = SamplerOptions { steps: 2000, burn_in: 200, ..o };
        let chain = sample_ensemble(flat, &[0.0, 1.0], &short).unwrap();
        let samples: Vec<Vec<f64>> = chain.samples().map(|s| s.to_vec()).collect();
        let (m0, m1, v0, _, _) = moments(&samples, 0, 1);
        assert!((m0 - 0.5).abs() < 0.05 && (m1 - 0.5).abs() < 0.05 && (v0 - 1.0 / 12.0).abs() < 0.01, "{m0} {m1} {v0}");
        // The likelihood's σ: composed in quadrature, floored, checked.
        let l = Likelihood::composed(&[0.03, 0.0], &[0.04, 0.0], &[]).unwrap();
        assert!((l.sigma()[0] - 0.05).abs() < 1e-15 && l.sigma()[1] == RELATIVE_SIGMA_FLOOR, "{l:?}");
        assert_eq!(
            Likelihood::composed(&[0.01], &[0.01, 0.02], &[]),
            Err(SamplerError::SigmaCount { got: 1, expected: 2 })
        );
        assert!(
            matches!(Likelihood::new(&[f64::NAN]), Err(SamplerError::BadSigma { index: 0, value }) if value.is_nan())
        );
        assert!(matches!(Likelihood::new(&[-0.1]), Err(SamplerError::BadSigma { index: 0, .. })));
        assert!((l.log_density(&[105.0, 1.0], &[100.0, 1.0]) + 0.5).abs() < 1e-12);
    }

    /// Features F_i(x) = m_i (1 + J_i·y − c_i) of the free coordinates y: relative residuals J y − c exactly.
    struct Linear {
        measured: Vec<f64>,
        jacobian: Vec<Vec<f64>>,
        offset: Vec<f64>,
        free: Vec<usize>,
    }

    impl Linear {
        fn model(&self) -> impl Fn(&[f64; 6], &mut [f64]) -> bool + Sync + '_ {
            move |x, out| {
                for (i, o) in out.iter_mut().enumerate() {
                    let r: f64 = self.free.iter().zip(&self.jacobian[i]).map(|(&k, j)| j * x[k]).sum();
                    *o = self.measured[i] * (1.0 + r - self.offset[i]);
                }
                true
            }
        }
    }

    /// The inverse of a small symmetric positive-definite matrix (Gauss–Jordan).
    fn inverse(a: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let n = a.len();
        let mut m: Vec<Vec<f64>> = a
            .iter()
            .enumerate()
            .map(|(i, r)| r.iter().copied().chain((0..n).map(|j| f64::from(u8::from(i == j)))).collect())
            .collect();
        for c in 0..n {
            let p = m[c][c];
            m[c].iter_mut().for_each(|v| *v /= p);
            for r in 0..n {
                if r != c {
                    let f = m[r][c];
                    let pivot = m[c].clone();
                    m[r].iter_mut().zip(&pivot).for_each(|(v, p)| *v -= f * p);
                }
            }
        }
        m.into_iter().map(|r| r[n..].to_vec()).collect()
    }

    #[test]
    fn a_linear_gaussian_problem_has_the_analytic_posterior() {
        let space = ParameterSpace::thesis();
        // HR, EDV, SVR free; the rest fixed (and substituted exactly in the samples).
        let fixed = [None, Some(6000.0), None, Some(0.45), Some(8.0), None];
        let free = vec![0, 2, 5];
        let jacobian = vec![vec![0.5, 0.1, 0.0], vec![0.2, 0.4, -0.3], vec![0.0, 0.3, 0.5], vec![0.3, -0.2, 0.2]];
        let sigma: [f64; 4] = [0.01, 0.02, 0.015, 0.01];
        let y0 = [0.45, 0.55, 0.5];
        let delta = [0.004, -0.006, 0.003, 0.002];
        let offset: Vec<f64> =
            jacobian.iter().zip(delta).map(|(j, d)| j.iter().zip(y0).map(|(a, b)| a * b).sum::<f64>() + d).collect();
        let linear = Linear { measured: vec![90.0, 40.0, 900.0, 0.8], jacobian, offset, free };
        // Analytic: precision JᵀΣ⁻¹J, mean C JᵀΣ⁻¹ c.
        let precision: Vec<Vec<f64>> = (0..3)
            .map(|a| {
                (0..3)
                    .map(|b| (0..4).map(|i| linear.jacobian[i][a] * linear.jacobian[i][b] / sigma[i].powi(2)).sum())
                    .collect()
            })
            .collect();
        let cov = inverse(&precision);
        let rhs: Vec<f64> =
            (0..3).map(|a| (0..4).map(|i| linear.jacobian[i][a] * linear.offset[i] / sigma[i].powi(2)).sum()).collect();
        let mean: Vec<f64> = (0..3).map(|a| (0..3).map(|b| cov[a][b] * rhs[b]).sum()).collect();
        let likelihood = Likelihood::new(&sigma).unwrap();
        let start = EstimationPoint::from_array([70.0, 6000.0, 80.0, 0.45, 8.0, 1.2]);
        let options = SamplerOptions { steps: 3000, burn_in: 500, seed: 5, ..SamplerOptions::default() };
        let s = sample_posterior_of(
            linear.model(),
            &space,
            &THESIS_FEATURES[..4],
            &linear.measured,
            &fixed,
            &start,
            &likelihood,
            &options,
        )
        .unwrap();
        assert!(s.diagnostics.mixed(), "{:?}", s.diagnostics);
        assert!(s.samples.iter().all(|p| p[1] == 6000.0 && p[3] == 0.45 && p[4] == 8.0));
        let y: Vec<Vec<f64>> = s
            .samples
            .iter()
            .map(|p| {
                let x = space.dimensionless(&EstimationPoint::from_array(*p));
                vec![x[0], x[2], x[5]]
            })
            .collect();
        let ess = s.diagnostics.effective_samples.iter().copied().fold(f64::INFINITY, f64::min);
        let k = 4.0 / ess.sqrt();
        for a in 0..3 {
            for b in a..3 {
                let (ma, mb, va, vb, cab) = moments(&y, a, b);
                let (sa, sb) = (cov[a][a].sqrt(), cov[b][b].sqrt());
                assert!((ma - mean[a]).abs() < k * sa && (mb - mean[b]).abs() < k * sb, "means {ma} {mb} vs {mean:?}");
                assert!(
                    (va / cov[a][a] - 1.0).abs() < k * 2f64.sqrt() && (vb / cov[b][b] - 1.0).abs() < k * 2f64.sqrt(),
                    "variances {va} {vb} vs {cov:?}"
                );
                let (r, r0) = (cab / (va * vb).sqrt(), cov[a][b] / (sa * sb));
                assert!((r - r0).abs() < k * (1.0 - r0 * r0).max(0.1), "correlation {a}{b}: {r} vs {r0}");
            }
        }
        // The summary names the free parameters in order, each determined.
        let names: Vec<Axis> = s.posterior.parameters.iter().map(|p| p.axis).collect();
        assert_eq!(names, vec![Axis::HeartRate, Axis::Edv, Axis::Svr]);
        assert!(s.posterior.parameters.iter().all(|p| p.verdict == Verdict::Determined), "{:?}", s.posterior);
        // Errors: the likelihood's length, the inputs' checks shared with the inversion.
        let two = Likelihood::new(&[0.01, 0.01]).unwrap();
        assert!(matches!(
            sample_posterior_of(
                linear.model(),
                &space,
                &THESIS_FEATURES[..4],
                &linear.measured,
                &fixed,
                &start,
                &two,
                &options
            ),
            Err(EstimationError::Sampler(SamplerError::SigmaCount { got: 2, expected: 4 }))
        ));
        let mut zero = linear.measured.clone();
        zero[1] = 0.0;
        assert!(matches!(
            sample_posterior_of(
                linear.model(),
                &space,
                &THESIS_FEATURES[..4],
                &zero,
                &fixed,
                &start,
                &likelihood,
                &options
            ),
            Err(EstimationError::BadFeature { .. })
        ));
    }

    #[test]
    fn a_parameter_the_features_ignore_spans_its_range_and_is_not_determined() {
        let space = ParameterSpace::thesis();
        // Five free (HR fixed); CVP's column of the Jacobian is zero.
        let fixed = [Some(70.0), None, None, None, None, None];
        let free = vec![1, 2, 3, 4, 5];
        let jacobian = vec![
            vec![0.5, 0.1, 0.0, 0.0, 0.2],
            vec![0.1, 0.5, 0.1, 0.0, 0.0],
            vec![0.0, 0.1, 0.5, 0.0, 0.1],
            vec![0.2, 0.0, 0.1, 0.0, 0.5],
            vec![0.1, 0.2, 0.3, 0.0, 0.1],
        ];
        let offset: Vec<f64> = jacobian.iter().map(|j| j.iter().map(|a| 0.5 * a).sum()).collect();
        let linear = Linear { measured: vec![90.0, 120.0, 40.0, 900.0, 0.2], jacobian, offset, free };
        let likelihood = Likelihood::new(&[0.01; 5]).unwrap();
        let start = EstimationPoint::from_array([70.0, 8000.0, 75.0, 0.45, 12.0, 1.25]);
        let options = SamplerOptions { steps: 3000, burn_in: 500, seed: 2, ..SamplerOptions::default() };
        let s = sample_posterior_of(
            linear.model(),
            &space,
            &THESIS_FEATURES[..5],
            &linear.measured,
            &fixed,
            &start,
            &likelihood,
            &options,
        )
        .unwrap();
        let cvp = s.posterior.parameter(Axis::Cvp).unwrap();
        assert_eq!(cvp.verdict, Verdict::NotDetermined, "{cvp:?}");
        assert!((cvp.width_fraction - 0.9).abs() < 0.05, "{cvp:?} {:?}", s.diagnostics);
        for axis in [Axis::ElvMax, Axis::Edv, Axis::Omega, Axis::Svr] {
            assert_eq!(s.posterior.parameter(axis).unwrap().verdict, Verdict::Determined, "{:?}", s.posterior);
        }
        assert!(s.posterior.parameter(Axis::HeartRate).is_none());
    }

    #[test]
    fn the_90_percent_intervals_cover_the_truth_about_90_percent_of_the_time() {
        let space = ParameterSpace::thesis();
        // E_lv,max and Ω free, three nonlinear features with 5 % relative noise.
        let fixed = [Some(70.0), None, Some(80.0), None, Some(8.0), Some(1.2)];
        let model = |x: &[f64; 6], out: &mut [f64]| {
            let (a, b) = (x[1], x[3]);
            out[0] = 1.0 + a + 0.5 * b;
            out[1] = 2.0 + a * b + b * b;
            out[2] = 1.0 + 0.3 * (1.5 * a).exp() - 0.4 * b;
            true
        };
        let sigma = 0.05;
        let likelihood = Likelihood::new(&[sigma; 3]).unwrap();
        let options = SamplerOptions { steps: 400, burn_in: 200, seed: 0, ..SamplerOptions::default() };
        let mut rng = SplitMix64::new(2024);
        let (mut covered, mut intervals) = ([0usize; 2], 0usize);
        for replicate in 0..100 {
            let truth = [0.5, rng.uniform(), 0.5, rng.uniform(), 0.5, 0.5];
            let mut data = [0.0; 3];
            model(&truth, &mut data);
            data.iter_mut().for_each(|d| *d *= 1.0 + sigma * rng.gaussian());
            // The start: the best point of a coarse grid (the inversion's role).
            let mut best = (f64::NEG_INFINITY, [0.0; 6]);
            let mut out = [0.0; 3];
            for i in 0..=10 {
                for j in 0..=10 {
                    let x = [0.5, i as f64 / 10.0, 0.5, j as f64 / 10.0, 0.5, 0.5];
                    model(&x, &mut out);
                    let l = likelihood.log_density(&out, &data);
                    if l > best.0 {
                        best = (l, x);
                    }
                }
            }
            let start = EstimationPoint::from_array(std::array::from_fn(|k| {
                let (min, max) = space.range(Axis::ALL[k]);
                min + (max - min) * best.1[k]
            }));
            let options = SamplerOptions { seed: replicate, ..options };
            let s =
                sample_posterior_of(model, &space, &THESIS_FEATURES[..3], &data, &fixed, &start, &likelihood, &options)
                    .unwrap();
            for (c, axis) in covered.iter_mut().zip([Axis::ElvMax, Axis::Omega]) {
                let (min, max) = space.range(axis);
                if s.posterior.parameter(axis).unwrap().covers(min + (max - min) * truth[axis.index()]) {
                    *c += 1;
                }
            }
            intervals += 1;
        }
        for c in covered {
            let fraction = c as f64 / intervals as f64;
            assert!((0.80..=0.97).contains(&fraction), "coverage {covered:?} of {intervals}");
        }
    }

    #[test]
    fn over_exact_surrogates_the_median_lies_at_the_truth() {
        let library = quadratic_library(250, 5);
        let s = Surrogates::build(&library, "radial", &THESIS_FEATURES, ShepardOptions::default()).unwrap();
        let truth = [0.42, 0.61, 0.37, 0.55, 0.28, 0.47];
        let measured = feature_values(&THESIS_FEATURES, &quadratic_features(&truth)).unwrap();
        let estimate = invert(&s, &measured, &[None; 6], &InversionOptions::default()).unwrap();
        let likelihood = Likelihood::composed(&[0.005; 6], &s.leave_one_out_errors(), &[]).unwrap();
        let options = SamplerOptions { steps: 300, burn_in: 200, seed: 3, ..SamplerOptions::default() };
        let p = sample_posterior(&s, &measured, &[None; 6], &estimate.point, &likelihood, &options).unwrap();
        assert_eq!(p.posterior.parameters.len(), 6);
        let space = s.space();
        let hr = p.posterior.parameter(Axis::HeartRate).unwrap();
        assert_eq!(hr.verdict, Verdict::Determined, "{hr:?}");
        for q in &p.posterior.parameters {
            let (min, max) = space.range(q.axis);
            let t = min + (max - min) * truth[q.axis.index()];
            assert!(q.covers(t), "{q:?} vs {t}");
            if q.verdict == Verdict::Determined {
                assert!((q.median - t).abs() < 0.02 * (max - min), "{q:?} vs {t}");
            }
        }
    }
}
