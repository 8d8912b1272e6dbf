//! Global sensitivity (issue #15): first-order and total Sobol indices of a model's outputs with respect to its
//! parameters, from a Saltelli design, with bootstrap confidence intervals. Pure numerics: no model, no files; the
//! caller evaluates the design's points (in parallel if it likes) and hands back one output value, or one vector of
//! outputs, per point.
//!
//! - **Design** ([`SaltelliDesign`]): two base matrices A and B of N rows over the unit hypercube [0, 1)^k, from one
//!   Owen-scrambled Sobol' sequence of dimension 2k (A its first k coordinates, B its last k; the `sobol_burley`
//!   crate, Burley 2020, Joe–Kuo 2008 direction numbers), and for each parameter i the matrix AB_i, A with its
//!   column i taken from B (Saltelli 2002; Saltelli et al. 2010). The points are laid out row by row: for each base
//!   row j, A_j, B_j, AB_1j … AB_kj, so N(k + 2) points; [`SaltelliDesign::index`] and [`SaltelliDesign::role`]
//!   translate between a point's position and its (row, matrix).
//! - **Estimators** ([`sobol_indices`], [`sobol_indices_multi`]), with V the variance of the pooled f(A) and f(B):
//!   first order after Saltelli et al. 2010, S_i = mean(f_B (f_ABi − f_A)) / V; total after Jansen 1999,
//!   ST_i = mean((f_A − f_ABi)²) / (2V). The outputs are first centred on their pooled mean, which
//!   leaves both estimators' expectations unchanged and makes the first-order one independent of the output's
//!   offset (a pressure of 90 ± 5 mmHg would otherwise carry a noise term in 90/5).
//! - **Confidence intervals**: the N base rows resampled with replacement (seeded), every index recomputed on each
//!   resample (V included), and the percentile interval at the requested confidence (default 95 %).
//! - **Failed runs**: an output that is not finite (NaN for a diverged or refused run, or ±∞) fails its point; every
//!   base row with a failed point among its k + 2 is dropped, for that output only, and the counts of rows used and
//!   dropped are reported. Too few rows left, or a constant output (V = 0), is an error for that output, not a
//!   division by zero.
//!
//! References: A. Saltelli, "Making best use of model evaluations to compute sensitivity indices", Comput. Phys.
//! Commun. 145 (2002) 280–297; A. Saltelli, P. Annoni, I. Azzini, F. Campolongo, M. Ratto, S. Tarantola,
//! "Variance based sensitivity analysis of model output. Design and estimator for the total sensitivity index",
//! Comput. Phys. Commun. 181 (2010) 259–270; M. J. W. Jansen, "Analysis of variance designs for model output",
//! Comput. Phys. Commun. 117 (1999) 35–43; B. Burley, "Practical hash-based Owen scrambling", J. Comput. Graph.
//! Tech. 9 (2020) 1–20; S. Joe, F. Y. Kuo, "Constructing Sobol sequences with better two-dimensional projections",
//! SIAM J. Sci. Comput. 30 (2008) 2635–2654.

use serde::Serialize;
use thiserror::Error;

use super::selftest::SplitMix64;

/// The most base rows a design can have: the `sobol_burley` sequence is 2^16 points long.
pub const MAX_BASE_ROWS: usize = 1 << 16;

/// The most parameters a design can have: the sequence has 256 dimensions and a design takes 2k of them.
pub const MAX_PARAMETERS: usize = sobol_burley::NUM_DIMENSIONS as usize / 2;

/// Errors of the design and of the estimation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SensitivityError {
    #[error("a Saltelli design needs at least one parameter, got 0")]
    NoParameters,
    #[error("{parameters} parameters: the Sobol' sequence has 256 dimensions and the design takes two per parameter, so at most {MAX_PARAMETERS}")]
    TooManyParameters { parameters: usize },
    #[error("{rows} base rows: a Saltelli design needs between 1 and {MAX_BASE_ROWS} (the Sobol' sequence's length)")]
    BaseRows { rows: usize },
    #[error("{outputs} outputs for {points} design points: one output is needed per point, in the design's order")]
    OutputCount { outputs: usize, points: usize },
    #[error("point {point} has {got} outputs but point 0 has {expected}: every point needs the same outputs")]
    RaggedOutputs { point: usize, got: usize, expected: usize },
    #[error(
        "{used} base rows have no failed run ({dropped} dropped for a non-finite output): at least {min} are needed"
    )]
    TooFewRows { used: usize, dropped: usize, min: usize },
    #[error("the output is constant ({value}) over the {rows} base rows used: its variance is 0 and its Sobol indices are undefined")]
    ConstantOutput { value: f64, rows: usize },
    #[error("confidence {0}: must lie strictly between 0 and 1")]
    Confidence(f64),
    #[error("{0} bootstrap resamples: at least 1 is needed")]
    Resamples(usize),
    #[error("at least {0} base rows required: must be at least 2 (a variance needs two values)")]
    MinRows(usize),
}

/// Which matrix of the Saltelli design a point belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum PointRole {
    /// The row of base matrix A.
    A,
    /// The row of base matrix B.
    B,
    /// The row of AB_i: A's row with coordinate `i` (0-based parameter index) from B's.
    AB(usize),
}

/// A Saltelli design over [0, 1)^k: N base rows, each giving k + 2 points A_j, B_j, AB_1j … AB_kj (in that order),
/// N(k + 2) points in all. Deterministic for a seed; different seeds give independently scrambled sequences.
#[derive(Debug, Clone, PartialEq)]
pub struct SaltelliDesign {
    parameters: usize,
    base_rows: usize,
    seed: u32,
    /// Row-major, `parameters` coordinates per point.
    coordinates: Vec<f64>,
}

impl SaltelliDesign {
    /// A design for `parameters` (k, 1 to [`MAX_PARAMETERS`]) parameters with `base_rows` (N, 1 to
    /// [`MAX_BASE_ROWS`]) base rows, scrambled with `seed`. A power of two for N keeps the base matrices whole
    /// Sobol' nets (the estimates converge best then); any N is accepted.
    pub fn new(parameters: usize, base_rows: usize, seed: u32) -> Result<SaltelliDesign, SensitivityError> {
        if parameters == 0 {
            return Err(SensitivityError::NoParameters);
        }
        if parameters > MAX_PARAMETERS {
            return Err(SensitivityError::TooManyParameters { parameters });
        }
        if base_rows == 0 || base_rows > MAX_BASE_ROWS {
            return Err(SensitivityError::BaseRows { rows: base_rows });
        }
        let k = parameters;
        let mut coordinates = Vec::with_capacity(base_rows * (k + 2) * k);
        let mut a = vec![0.0; k];
        let mut b = vec![0.0; k];
        for j in 0..base_rows {
            // j < 2^16 and the dimensions < 256, as the sequence requires.
            for i in 0..k {
                a[i] = f64::from(sobol_burley::sample(j as u32, i as u32, seed));
                b[i] = f64::from(sobol_burley::sample(j as u32, (k + i) as u32, seed));
            }
            coordinates.extend_from_slice(&a);
            coordinates.extend_from_slice(&b);
            for i in 0..k {
                let start = coordinates.len();
                coordinates.extend_from_slice(&a);
                coordinates[start + i] = b[i];
            }
        }
        Ok(SaltelliDesign { parameters, base_rows, seed, coordinates })
    }

    /// The number of parameters, k.
    pub fn parameters(&self) -> usize {
        self.parameters
    }

    /// The number of base rows, N.
    pub fn base_rows(&self) -> usize {
        self.base_rows
    }

    /// The seed the sequence was scrambled with.
    pub fn seed(&self) -> u32 {
        self.seed
    }

    /// Points per base row, k + 2.
    pub fn points_per_row(&self) -> usize {
        self.parameters + 2
    }

    /// The number of points to evaluate, N(k + 2).
    pub fn len(&self) -> usize {
        self.base_rows * self.points_per_row()
    }

    /// Never true: a design has at least one row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Point `index` (k coordinates in [0, 1)), or `None` past the end.
    pub fn point(&self, index: usize) -> Option<&[f64]> {
        let k = self.parameters;
        self.coordinates.get(index * k..(index + 1) * k)
    }

    /// All points in order, k coordinates each.
    pub fn points(&self) -> std::slice::ChunksExact<'_, f64> {
        self.coordinates.chunks_exact(self.parameters)
    }

    /// All coordinates, row-major (point `p`'s are `[p k, (p + 1) k)`), e.g. for `par_chunks(k)`.
    pub fn coordinates(&self) -> &[f64] {
        &self.coordinates
    }

    /// The position of base row `row`'s point of matrix `role`, or `None` if either is out of range.
    pub fn index(&self, row: usize, role: PointRole) -> Option<usize> {
        let offset = match role {
            PointRole::A => 0,
            PointRole::B => 1,
            PointRole::AB(i) if i < self.parameters => 2 + i,
            PointRole::AB(_) => return None,
        };
        (row < self.base_rows).then(|| row * self.points_per_row() + offset)
    }

    /// The base row and matrix of point `index`, or `None` past the end.
    pub fn role(&self, index: usize) -> Option<(usize, PointRole)> {
        if index >= self.len() {
            return None;
        }
        let row = index / self.points_per_row();
        let role = match index % self.points_per_row() {
            0 => PointRole::A,
            1 => PointRole::B,
            offset => PointRole::AB(offset - 2),
        };
        Some((row, role))
    }
}

/// `u` in [0, 1) mapped linearly onto [lo, hi).
pub fn scale(u: f64, lo: f64, hi: f64) -> f64 {
    lo + u * (hi - lo)
}

/// The estimation's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SobolOptions {
    /// The confidence of the percentile intervals, strictly between 0 and 1 (default 0.95).
    pub confidence: f64,
    /// The number of bootstrap resamples of the base rows (default 1000).
    pub bootstrap_resamples: usize,
    /// The seed of the resampling (default 0).
    pub bootstrap_seed: u64,
    /// The fewest base rows without a failed run for an output's indices to be computed (default 8, at least 2).
    pub min_rows: usize,
}

impl Default for SobolOptions {
    fn default() -> SobolOptions {
        SobolOptions { confidence: 0.95, bootstrap_resamples: 1000, bootstrap_seed: 0, min_rows: 8 }
    }
}

impl SobolOptions {
    fn validate(&self) -> Result<(), SensitivityError> {
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return Err(SensitivityError::Confidence(self.confidence));
        }
        if self.bootstrap_resamples == 0 {
            return Err(SensitivityError::Resamples(self.bootstrap_resamples));
        }
        if self.min_rows < 2 {
            return Err(SensitivityError::MinRows(self.min_rows));
        }
        Ok(())
    }
}

/// An index's estimate from all rows used and its bootstrap percentile interval [lo, hi].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// The index from all rows used.
    pub estimate: f64,
    /// The interval's lower bound (NaN if no resample gave an index).
    pub lo: f64,
    /// The interval's upper bound (NaN if no resample gave an index).
    pub hi: f64,
}

/// The Sobol indices of one output, per parameter in the design's order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SobolIndices {
    /// First-order indices S_i (Saltelli et al. 2010).
    pub first_order: Vec<Interval>,
    /// Total indices ST_i (Jansen 1999).
    pub total: Vec<Interval>,
    /// The output's variance V over the pooled f(A) and f(B) of the rows used (the output's units squared).
    pub variance: f64,
    /// Base rows used: those whose k + 2 points all have a finite output.
    pub rows_used: usize,
    /// Base rows dropped for a non-finite output at one of their points.
    pub rows_dropped: usize,
    /// Bootstrap resamples that gave an index (a resample of rows all with one output value has no variance and
    /// is left out; normally all of them). If none did, every `lo` and `hi` is NaN.
    pub resamples_used: usize,
}

/// The Sobol indices of one output: `outputs[p]` is the model's output at the design's point `p`, NaN (or any
/// non-finite value) for a failed run.
pub fn sobol_indices(
    design: &SaltelliDesign,
    outputs: &[f64],
    options: &SobolOptions,
) -> Result<SobolIndices, SensitivityError> {
    options.validate()?;
    if outputs.len() != design.len() {
        return Err(SensitivityError::OutputCount { outputs: outputs.len(), points: design.len() });
    }
    indices_of_output(design.parameters, outputs, options)
}

/// The Sobol indices of several outputs at once: `outputs[p][m]` is output `m` at the design's point `p` (any
/// slice-like per point: `Vec<f64>`, `[f64; M]`, `&[f64]`). The outer error is for inputs that fit no output (wrong
/// counts, bad options); each output then has its own result, so a constant or mostly failed output does not hide
/// the others. Rows with a failed run are dropped per output.
pub fn sobol_indices_multi<O: AsRef<[f64]>>(
    design: &SaltelliDesign,
    outputs: &[O],
    options: &SobolOptions,
) -> Result<Vec<Result<SobolIndices, SensitivityError>>, SensitivityError> {
    options.validate()?;
    if outputs.len() != design.len() {
        return Err(SensitivityError::OutputCount { outputs: outputs.len(), points: design.len() });
    }
    let count = outputs.first().map_or(0, |o| o.as_ref().len());
    if let Some((point, o)) = outputs.iter().enumerate().find(|(_, o)| o.as_ref().len() != count) {
        return Err(SensitivityError::RaggedOutputs { point, got: o.as_ref().len(), expected: count });
    }
    let mut column = vec![0.0; outputs.len()];
    Ok((0..count)
        .map(|m| {
            for (c, o) in column.iter_mut().zip(outputs) {
                *c = o.as_ref()[m];
            }
            indices_of_output(design.parameters, &column, options)
        })
        .collect())
}

/// One output's indices; `outputs` has the design's length.
fn indices_of_output(k: usize, outputs: &[f64], options: &SobolOptions) -> Result<SobolIndices, SensitivityError> {
    let per_row = k + 2;
    let all_rows = outputs.len() / per_row;
    let mut rows: Vec<f64> = Vec::with_capacity(outputs.len());
    for row in outputs.chunks_exact(per_row) {
        if row.iter().all(|f| f.is_finite()) {
            rows.extend_from_slice(row);
        }
    }
    let used = rows.len() / per_row;
    let dropped = all_rows - used;
    if used < options.min_rows {
        return Err(SensitivityError::TooFewRows { used, dropped, min: options.min_rows });
    }
    // Centre on the pooled mean of f(A) and f(B) (see the module's comment).
    let pooled = rows.chunks_exact(per_row).map(|r| r[0] + r[1]).sum::<f64>() / (2 * used) as f64;
    if rows.chunks_exact(per_row).all(|r| r[0] == rows[0] && r[1] == rows[0]) {
        return Err(SensitivityError::ConstantOutput { value: rows[0], rows: used });
    }
    rows.iter_mut().for_each(|f| *f -= pooled);

    let mut sums = Sums::new(k);
    let (first, total, variance) =
        sums.indices(&rows, k, 0..used).ok_or(SensitivityError::ConstantOutput { value: pooled, rows: used })?;

    let mut rng = SplitMix64::new(options.bootstrap_seed);
    let mut first_samples: Vec<Vec<f64>> = vec![Vec::with_capacity(options.bootstrap_resamples); k];
    let mut total_samples: Vec<Vec<f64>> = vec![Vec::with_capacity(options.bootstrap_resamples); k];
    let mut draws = vec![0usize; used];
    for _ in 0..options.bootstrap_resamples {
        for d in draws.iter_mut() {
            *d = ((rng.uniform() * used as f64) as usize).min(used - 1);
        }
        if let Some((s, st, _)) = sums.indices(&rows, k, draws.iter().copied()) {
            for i in 0..k {
                first_samples[i].push(s[i]);
                total_samples[i].push(st[i]);
            }
        }
    }
    let resamples_used = first_samples[0].len();
    let interval = |estimate: f64, samples: &mut Vec<f64>| {
        let (lo, hi) = percentile_interval(samples, options.confidence);
        Interval { estimate, lo, hi }
    };
    Ok(SobolIndices {
        first_order: first.iter().zip(first_samples.iter_mut()).map(|(&e, s)| interval(e, s)).collect(),
        total: total.iter().zip(total_samples.iter_mut()).map(|(&e, s)| interval(e, s)).collect(),
        variance,
        rows_used: used,
        rows_dropped: dropped,
        resamples_used,
    })
}

/// The running sums of the estimators, reused across resamples.
struct Sums {
    first: Vec<f64>,
    total: Vec<f64>,
    difference: Vec<f64>,
}

impl Sums {
    fn new(k: usize) -> Sums {
        Sums { first: vec![0.0; k], total: vec![0.0; k], difference: vec![0.0; k] }
    }

    /// (S, ST, V) over the given base rows of `rows` (k + 2 outputs each, centred near 0), repeats allowed; `None`
    /// if the selected rows' variance is 0.
    fn indices(
        &mut self,
        rows: &[f64],
        k: usize,
        selection: impl Iterator<Item = usize>,
    ) -> Option<(Vec<f64>, Vec<f64>, f64)> {
        let per_row = k + 2;
        self.first.iter_mut().for_each(|s| *s = 0.0);
        self.total.iter_mut().for_each(|s| *s = 0.0);
        self.difference.iter_mut().for_each(|s| *s = 0.0);
        let (mut sum, mut sum_squares, mut n) = (0.0, 0.0, 0usize);
        for j in selection {
            let row = &rows[j * per_row..(j + 1) * per_row];
            let (fa, fb) = (row[0], row[1]);
            sum += fa + fb;
            sum_squares += fa * fa + fb * fb;
            n += 1;
            for (i, &fab) in row[2..].iter().enumerate() {
                let d = fab - fa;
                self.first[i] += fb * d;
                self.difference[i] += d;
                self.total[i] += d * d;
            }
        }
        let count = n as f64;
        let mean = sum / (2.0 * count);
        let variance = sum_squares / (2.0 * count) - mean * mean;
        if !(variance > 0.0) {
            return None;
        }
        // mean((f_B − mean)(f_AB − f_A)) = mean(f_B (f_AB − f_A)) − mean · mean(f_AB − f_A).
        let first = (0..k).map(|i| (self.first[i] - mean * self.difference[i]) / count / variance).collect();
        let total = self.total.iter().map(|t| t / count / (2.0 * variance)).collect();
        Some((first, total, variance))
    }
}

/// The percentile interval of `samples` at `confidence` (linear interpolation between order statistics), NaN to
/// NaN if there are none; sorts `samples`.
fn percentile_interval(samples: &mut [f64], confidence: f64) -> (f64, f64) {
    if samples.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    samples.sort_by(f64::total_cmp);
    let quantile = |p: f64| {
        let position = p * (samples.len() - 1) as f64;
        let below = position.floor() as usize;
        let above = (below + 1).min(samples.len() - 1);
        let fraction = position - below as f64;
        samples[below] + fraction * (samples[above] - samples[below])
    };
    let tail = (1.0 - confidence) / 2.0;
    (quantile(tail), quantile(1.0 - tail))
}

#[cfg(test)]
mod tests;
