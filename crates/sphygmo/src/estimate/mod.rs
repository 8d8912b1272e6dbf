//! Estimation (Chapter 4): from pulse waveforms back to the hemodynamic state.
//!
//! - [`space`]: the six estimation parameters of Table 4.6 with the ranges of Section 4.4, their grid, and the
//!   physiological screening of the grid with the reduced lumped circulation (Section 4.4: keep the points whose
//!   mean arterial pressure and cardiac output are physiological).
//! - [`library`]: the reduced distributed model run at every kept point, one steady beat per site and its
//!   features (Section 4.4), with its versioned JSON format.
//! - [`pulse`]: the estimate from one measured pressure pulse, end to end, with every warning;
//! - [`mcmc`]: the posterior over the surrogates sampled by the affine-invariant ensemble sampler (issue #16);
//! - [`check`]: the checked answer: the library's model re-run at the estimate, its features against the measured
//!   ones (issue #16).
//! - [`posterior`]: the uncertainty of an estimate: posterior medians, 90 % credible intervals, correlations and
//!   trade-offs, and a verdict per parameter (issue #16).
//! - [`shepard`]: Renka's modified quadratic Shepard interpolation in n dimensions, the surrogates of Section 4.5.2.
//! - [`inversion`]: one surrogate per pulse feature, and the bounded minimization of the relative feature misfit
//!   (5.1) with any parameters fixed (Section 4.5.3); the non-dimensionalization (4.3.1)–(4.3.5).
//! - [`screening`]: the one-at-a-time screening of Table 4.1's 27 parameters (Section 4.2.2, Table 4.2).
//! - [`sensitivity`]: global sensitivity (issue #15): the Saltelli design over the unit hypercube from an
//!   Owen-scrambled Sobol' sequence, first-order and total Sobol indices with bootstrap confidence intervals.
//! - [`holdout`]: the hold-out self-tests of issue #16: full-model truth, noise and drift, the other parameters
//!   perturbed ([`holdout::perturb_others`], also the library's option), and the hold-out model discrepancy.
//! - [`selftest`]: the self-test of Section 4.5.4 on the thesis's Table 4.7 or on random physiological points.
//! - `test_model` (with the `test-utils` feature, and in the crate's tests): quadratic features and a library of
//!   them, whose inversion is known exactly.

pub mod check;
pub mod holdout;
pub mod inversion;
pub mod library;
pub mod mcmc;
pub mod posterior;
pub mod pulse;
pub mod screening;
pub mod selftest;
pub mod sensitivity;
pub mod shepard;
pub mod space;
#[cfg(any(test, feature = "test-utils"))]
pub mod test_model;

pub use sensitivity::{
    scale, sobol_indices, sobol_indices_multi, Interval, PointRole, SaltelliDesign, SensitivityError, SobolIndices,
    SobolOptions,
};
pub use space::{
    evaluate, model_parameters, screen, Axis, EstimationPoint, Grid, Outcome, ParameterSpace, ScreenedPoint, Screening,
    ScreeningCriteria, SpaceError, SpacePreset,
};
