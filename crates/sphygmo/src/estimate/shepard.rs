//! Renka's modified quadratic Shepard interpolation in n dimensions: the surrogates of Section 4.5.2.
//!
//! Given N nodes p_k ∈ ℝⁿ with values f_k, the interpolant is (4.4.4)
//! F̃(p) = Σ_k W_k(p) Q_k(p) / Σ_k W_k(p), with
//!
//! - **nodal functions** (4.4.5) Q_k(p) = f_k + Σ_i c_i (p − p_k)_i + Σ_{j ≤ m} c_jm (p − p_k)_j (p − p_k)_m, M =
//!   n + n(n+1)/2 coefficients (4.4.7) (27 in 6-D), fitted by weighted least squares to the N_q nearest other
//!   nodes with the weights ((R_q − d)₊ / (R_q d))², R_q = 1.1 × the distance to the N_q-th of them. Q_k
//!   passes through (p_k, f_k) by construction. Nodes tied in distance with the N_q-th are all taken, so the fit
//!   on a regular grid does not depend on the nodes' order;
//! - **weights** (4.4.8)–(4.4.10) W_k(p) = ((R_w,k − d_k(p))₊ / (R_w,k d_k(p)))², R_w,k = 1.1 × the distance from
//!   p_k to its N_w-th nearest other node.
//!
//! This is Renka's QSHEPMD (ACM TOMS 798, 1999) in its essentials: F̃ interpolates every node exactly (W_k → ∞
//! as p → p_k) and reproduces any quadratic exactly when every nodal fit is well posed. Differences: the neighbour
//! search is a plain scan (N is a few hundred here, not 10⁵; Renka uses a cell grid), and a nodal fit that stays
//! rank-deficient (nodes of a screened grid can lie on too few levels along an axis to fix a curvature) first
//! takes more neighbours, up to 3 N_q, and is then stabilized Renka's way, by rows that damp the quadratic
//! coefficients towards zero (counted in [`Shepard::stabilized_nodes`]). The least-squares systems are solved by
//! Householder QR on columns scaled by R_q.
//!
//! Build once ([`Shepard::build`], which allocates), then [`Shepard::evaluate`] as often as wanted: it allocates
//! nothing. A point farther from every node than that node's R_w has no interpolant:
//! [`ShepardError::OutsideSupport`]. The estimation works in the dimensionless unit cube of the parameter space
//! ([`super::ParameterSpace::dimensionless`]), where every axis has the same weight.

/// What is wrong with a data set, the options, or an evaluation point.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ShepardError {
    #[error("Shepard interpolation in {dimensions} dimensions needs at least {needed} nodes, got {nodes}")]
    TooFewNodes { dimensions: usize, nodes: usize, needed: usize },
    #[error("nodes {first} and {second} coincide (distance {distance:.3e}); each node must be distinct")]
    DuplicateNodes { first: usize, second: usize, distance: f64 },
    #[error("node {node} has {got} coordinates, the interpolant has {dimensions} dimensions")]
    DimensionMismatch { node: usize, got: usize, dimensions: usize },
    #[error("node {node} has a non-finite coordinate or value")]
    NonFinite { node: usize },
    #[error("{name} = {value} is invalid: {reason}")]
    InvalidOption { name: &'static str, value: usize, reason: String },
    #[error("the point is outside the support of every node (farther from each than its radius of influence)")]
    OutsideSupport,
}

/// The neighbour counts. `None` takes the default for the dimension.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShepardOptions {
    /// Nodes in each quadratic fit (N_q ≥ M = n(n+3)/2). Default: ⌈1.5 M⌉ (41 in 6-D), at most N − 1.
    pub nq: Option<usize>,
    /// Nodes within each radius of influence (N_w ≥ 1). Default: ⌈2 M⌉ (54 in 6-D), at most N − 1.
    pub nw: Option<usize>,
}

/// Coefficients of the quadratic in n dimensions: M = n(n+3)/2.
pub fn quadratic_terms(dimensions: usize) -> usize {
    dimensions * (dimensions + 3) / 2
}

/// A built interpolant.
#[derive(Debug, Clone, PartialEq)]
pub struct Shepard {
    n: usize,
    /// Node coordinates, row-major N × n.
    nodes: Vec<f64>,
    values: Vec<f64>,
    /// Per node, M coefficients: n linear, then the quadratic terms j ≤ m in row order.
    coefficients: Vec<f64>,
    rw: Vec<f64>,
    stabilized: usize,
    nq: usize,
    nw: usize,
}

impl Shepard {
    /// Fit the nodal functions. `nodes` holds N points of `dimensions` coordinates each.
    pub fn build(nodes: &[Vec<f64>], values: &[f64], options: ShepardOptions) -> Result<Shepard, ShepardError> {
        let n = nodes.first().map_or(0, Vec::len);
        let m = quadratic_terms(n);
        let count = nodes.len();
        if n == 0 || count < m + 1 || values.len() != count {
            return Err(ShepardError::TooFewNodes { dimensions: n, nodes: count.min(values.len()), needed: m + 1 });
        }
        for (k, p) in nodes.iter().enumerate() {
            if p.len() != n {
                return Err(ShepardError::DimensionMismatch { node: k, got: p.len(), dimensions: n });
            }
            if !(p.iter().all(|x| x.is_finite()) && values[k].is_finite()) {
                return Err(ShepardError::NonFinite { node: k });
            }
        }
        let nq = options.nq.unwrap_or((3 * m).div_ceil(2)).min(count - 1);
        let nw = options.nw.unwrap_or(2 * m).min(count - 1);
        if nq < m {
            return Err(ShepardError::InvalidOption {
                name: "nq",
                value: nq,
                reason: format!("a quadratic fit in {n} dimensions needs at least {m} neighbours"),
            });
        }
        if nw == 0 {
            return Err(ShepardError::InvalidOption { name: "nw", value: nw, reason: "must be at least 1".into() });
        }
        let flat: Vec<f64> = nodes.iter().flatten().copied().collect();
        let dist = |a: usize, b: usize| -> f64 {
            flat[a * n..(a + 1) * n]
                .iter()
                .zip(&flat[b * n..(b + 1) * n])
                .map(|(x, y)| (x - y) * (x - y))
                .sum::<f64>()
                .sqrt()
        };
        // A node's distance scale, for the duplicate test: the extent of the data.
        let extent = (0..n)
            .map(|i| {
                let (lo, hi) = (0..count).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), k| {
                    (lo.min(flat[k * n + i]), hi.max(flat[k * n + i]))
                });
                hi - lo
            })
            .fold(0.0, f64::max);
        let mut coefficients = vec![0.0; count * m];
        let mut rw = vec![0.0; count];
        let mut stabilized = 0;
        let mut order: Vec<(f64, usize)> = Vec::with_capacity(count);
        for k in 0..count {
            order.clear();
            order.extend((0..count).filter(|&j| j != k).map(|j| (dist(k, j), j)));
            order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            if order[0].0 <= 1e-12 * extent.max(f64::MIN_POSITIVE) {
                let (a, b) = (k.min(order[0].1), k.max(order[0].1));
                return Err(ShepardError::DuplicateNodes { first: a, second: b, distance: order[0].0 });
            }
            rw[k] = 1.1 * order[nw - 1].0;
            let with_ties = |q: usize| -> usize {
                let edge = order[q - 1].0 * (1.0 + 1e-9);
                order.iter().take_while(|(d, _)| *d <= edge).count()
            };
            let mut q = with_ties(nq);
            let max_q = with_ties((3 * nq).min(count - 1));
            let c = &mut coefficients[k * m..(k + 1) * m];
            loop {
                let rq = 1.1 * order[q - 1].0;
                if fit_nodal(&flat, values, n, k, &order[..q], rq, 0.0, c) {
                    break;
                }
                if q >= max_q {
                    stabilized += 1;
                    if !fit_nodal(&flat, values, n, k, &order[..q], rq, 0.01, c) {
                        c.fill(0.0);
                    }
                    break;
                }
                q = with_ties((q + m.div_ceil(2)).min(max_q));
            }
        }
        Ok(Shepard { n, nodes: flat, values: values.to_vec(), coefficients, rw, stabilized, nq, nw })
    }

    pub fn dimensions(&self) -> usize {
        self.n
    }

    pub fn len(&self) -> usize {
        self.values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The neighbour counts used (after the defaults and the cap at N − 1).
    pub fn neighbours(&self) -> (usize, usize) {
        (self.nq, self.nw)
    }

    /// Nodes whose quadratic fit stayed rank-deficient with 3 N_q neighbours and was damped.
    pub fn stabilized_nodes(&self) -> usize {
        self.stabilized
    }

    /// Node k's quadratic Q_k at p.
    pub fn nodal(&self, k: usize, p: &[f64]) -> f64 {
        let n = self.n;
        let c = &self.coefficients[k * quadratic_terms(n)..(k + 1) * quadratic_terms(n)];
        let x = &self.nodes[k * n..(k + 1) * n];
        let mut q = self.values[k];
        let mut t = n;
        for j in 0..n {
            let dj = p[j] - x[j];
            q += c[j] * dj;
            for mm in j..n {
                q += c[t] * dj * (p[mm] - x[mm]);
                t += 1;
            }
        }
        q
    }

    /// F̃(p). No allocation. At a node, its value exactly.
    pub fn evaluate(&self, p: &[f64]) -> Result<f64, ShepardError> {
        self.weighted_mean(p, None)
    }

    /// F̃(p) without node `skip`'s own term (its weight and nodal function left out), for a leave-one-out
    /// estimate of the interpolant's error at the nodes: evaluated at node `skip`, it predicts that node's value
    /// from the others. Optimistic, as the other nodes' quadratics were fitted with `skip`'s value among their
    /// neighbours. No allocation.
    pub fn evaluate_without(&self, p: &[f64], skip: usize) -> Result<f64, ShepardError> {
        self.weighted_mean(p, Some(skip))
    }

    /// The weighted mean (4.4.4), weights (4.4.8)–(4.4.10), of the nodal functions whose support holds `p`, leaving out
    /// node `skip` if given.
    fn weighted_mean(&self, p: &[f64], skip: Option<usize>) -> Result<f64, ShepardError> {
        assert_eq!(p.len(), self.n, "evaluation point of the wrong dimension");
        let n = self.n;
        let (mut sw, mut swq) = (0.0, 0.0);
        for k in (0..self.values.len()).filter(|&k| Some(k) != skip) {
            let x = &self.nodes[k * n..(k + 1) * n];
            let d = x.iter().zip(p).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
            let r = self.rw[k];
            if d >= r {
                continue;
            }
            if d == 0.0 {
                return Ok(self.values[k]);
            }
            let w = ((r - d) / (r * d)).powi(2);
            sw += w;
            swq += w * self.nodal(k, p);
        }
        if sw > 0.0 {
            Ok(swq / sw)
        } else {
            Err(ShepardError::OutsideSupport)
        }
    }
}

/// Weighted least-squares fit of node k's coefficients to its neighbours; false if the system is rank-deficient
/// (and `damping` is 0). With `damping` > 0, rows damping·e_j for each quadratic coefficient are appended.
#[allow(clippy::too_many_arguments)]
fn fit_nodal(
    nodes: &[f64],
    values: &[f64],
    n: usize,
    k: usize,
    neighbours: &[(f64, usize)],
    rq: f64,
    damping: f64,
    out: &mut [f64],
) -> bool {
    let m = quadratic_terms(n);
    let rows = neighbours.len() + if damping > 0.0 { m - n } else { 0 };
    let mut a = vec![0.0; rows * m];
    let mut b = vec![0.0; rows];
    let xk = &nodes[k * n..(k + 1) * n];
    for (r, &(d, j)) in neighbours.iter().enumerate() {
        let w = ((rq - d).max(0.0) / (rq * d)) * rq; // sqrt of the weight, scaled by R_q (only ratios matter)
        let xj = &nodes[j * n..(j + 1) * n];
        let row = &mut a[r * m..(r + 1) * m];
        let mut t = n;
        for i in 0..n {
            let di = (xj[i] - xk[i]) / rq;
            row[i] = w * di;
            for mm in i..n {
                row[t] = w * di * (xj[mm] - xk[mm]) / rq;
                t += 1;
            }
        }
        b[r] = w * (values[j] - values[k]);
    }
    if damping > 0.0 {
        // Scale the damping to the data rows' size.
        let scale = a.iter().take(neighbours.len() * m).fold(0.0f64, |s, x| s.max(x.abs()));
        for (i, r) in (neighbours.len()..rows).enumerate() {
            a[r * m + n + i] = damping * scale;
        }
    }
    let Some(c) = least_squares(&mut a, &mut b, rows, m, if damping > 0.0 { 0.0 } else { 1e-10 }) else {
        return false;
    };
    // Undo the column scaling by R_q.
    let mut t = n;
    for i in 0..n {
        out[i] = c[i] / rq;
        for _ in i..n {
            out[t] = c[t] / (rq * rq);
            t += 1;
        }
    }
    true
}

/// Householder QR least squares of the row-major rows × cols system; None if some |R_ii| < tol × max |R_ii|.
fn least_squares(a: &mut [f64], b: &mut [f64], rows: usize, cols: usize, tol: f64) -> Option<Vec<f64>> {
    if rows < cols {
        return None;
    }
    let mut diag = vec![0.0; cols];
    for j in 0..cols {
        let norm = (j..rows).map(|r| a[r * cols + j].powi(2)).sum::<f64>().sqrt();
        if norm == 0.0 {
            diag[j] = 0.0;
            continue;
        }
        let alpha = if a[j * cols + j] > 0.0 { -norm } else { norm };
        // v = x − alpha e1, stored in place in column j from row j.
        a[j * cols + j] -= alpha;
        let vnorm2 = (j..rows).map(|r| a[r * cols + j].powi(2)).sum::<f64>();
        if vnorm2 > 0.0 {
            for c in j + 1..cols {
                let s = (j..rows).map(|r| a[r * cols + j] * a[r * cols + c]).sum::<f64>() * 2.0 / vnorm2;
                for r in j..rows {
                    a[r * cols + c] -= s * a[r * cols + j];
                }
            }
            let s = (j..rows).map(|r| a[r * cols + j] * b[r]).sum::<f64>() * 2.0 / vnorm2;
            for r in j..rows {
                b[r] -= s * a[r * cols + j];
            }
        }
        diag[j] = alpha;
    }
    let big = diag.iter().fold(0.0f64, |s, d| s.max(d.abs()));
    if big == 0.0 || diag.iter().any(|d| d.abs() <= tol * big) {
        return None;
    }
    let mut x = vec![0.0; cols];
    for j in (0..cols).rev() {
        let s: f64 = (j + 1..cols).map(|c| a[j * cols + c] * x[c]).sum();
        x[j] = (b[j] - s) / diag[j];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::estimate::selftest::SplitMix64 as Rng;

    fn quadratic(p: &[f64]) -> f64 {
        let mut f = 1.5;
        for (i, x) in p.iter().enumerate() {
            f += (i as f64 - 2.0) * x + 0.3 * (i as f64 + 1.0) * x * x;
            for (j, y) in p.iter().enumerate().skip(i + 1) {
                f += 0.1 * ((i + 2 * j) % 5) as f64 * x * y;
            }
        }
        f
    }

    fn random_points(rng: &mut Rng, count: usize, n: usize) -> Vec<Vec<f64>> {
        (0..count).map(|_| (0..n).map(|_| rng.uniform()).collect()).collect()
    }

    #[test]
    fn reproduces_a_quadratic_to_round_off_in_six_dimensions() {
        let mut rng = Rng::new(7);
        let nodes = random_points(&mut rng, 300, 6);
        let values: Vec<f64> = nodes.iter().map(|p| quadratic(p)).collect();
        let s = Shepard::build(&nodes, &values, ShepardOptions::default()).unwrap();
        assert_eq!(s.stabilized_nodes(), 0);
        assert_eq!(s.neighbours(), (41, 54));
        let scale = values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut worst = 0.0f64;
        let mut evaluated = 0;
        for _ in 0..500 {
            let p: Vec<f64> = (0..6).map(|_| 0.1 + 0.8 * rng.uniform()).collect();
            if let Ok(v) = s.evaluate(&p) {
                worst = worst.max((v - quadratic(&p)).abs() / scale);
                evaluated += 1;
            }
        }
        assert!(evaluated > 400, "{evaluated}");
        eprintln!(
            "quadratic reproduction: max relative error {worst:.2e} ({:.1} machine epsilon)",
            worst / f64::EPSILON
        );
        assert!(worst < 1e-10, "max relative error {worst:e}");
    }

    #[test]
    fn interpolates_the_data_at_the_nodes_and_is_smooth_between() {
        let mut rng = Rng::new(11);
        let nodes = random_points(&mut rng, 120, 3);
        let f = |p: &[f64]| (3.0 * p[0]).sin() + (p[1] * p[2]).exp();
        let values: Vec<f64> = nodes.iter().map(|p| f(p)).collect();
        let s = Shepard::build(&nodes, &values, ShepardOptions::default()).unwrap();
        for (p, v) in nodes.iter().zip(&values) {
            assert_eq!(s.evaluate(p).unwrap(), *v);
            // Just off a node, the interpolant is continuous.
            let q: Vec<f64> = p.iter().map(|x| x + 1e-7).collect();
            assert!((s.evaluate(&q).unwrap() - v).abs() < 1e-5);
        }
        // A smooth non-quadratic function is approximated, not reproduced.
        let mut worst = 0.0f64;
        for _ in 0..200 {
            let p: Vec<f64> = (0..3).map(|_| 0.2 + 0.6 * rng.uniform()).collect();
            worst = worst.max((s.evaluate(&p).unwrap() - f(&p)).abs());
        }
        assert!(worst < 0.05, "{worst}");
    }

    #[test]
    fn a_grid_with_rank_deficient_fits_is_stabilized_and_still_interpolates() {
        // Two levels along the last axis cannot fix its curvature: the fit is damped, not refused.
        let mut nodes = Vec::new();
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..2 {
                    nodes.push(vec![i as f64 / 3.0, j as f64 / 3.0, k as f64]);
                }
            }
        }
        let values: Vec<f64> = nodes.iter().map(|p| p[0] + 2.0 * p[1] * p[1] + p[2]).collect();
        let s = Shepard::build(&nodes, &values, ShepardOptions::default()).unwrap();
        assert!(s.stabilized_nodes() > 0);
        for (p, v) in nodes.iter().zip(&values) {
            assert_eq!(s.evaluate(p).unwrap(), *v);
        }
        let v = s.evaluate(&[0.5, 0.5, 0.5]).unwrap();
        assert!((v - (0.5 + 0.5 + 0.5)).abs() < 0.1, "{v}");
    }

    #[test]
    fn bad_data_is_refused_with_typed_errors() {
        let mut rng = Rng::new(3);
        let nodes = random_points(&mut rng, 27, 6);
        let values = vec![1.0; 27];
        assert_eq!(
            Shepard::build(&nodes, &values, ShepardOptions::default()).unwrap_err(),
            ShepardError::TooFewNodes { dimensions: 6, nodes: 27, needed: 28 }
        );
        let mut nodes = random_points(&mut rng, 40, 2);
        nodes[17] = nodes[4].clone();
        let values = vec![1.0; 40];
        assert!(matches!(
            Shepard::build(&nodes, &values, ShepardOptions::default()).unwrap_err(),
            ShepardError::DuplicateNodes { first: 4, second: 17, .. }
        ));
        nodes[17][0] += 0.5;
        nodes[3].push(0.0);
        assert!(matches!(
            Shepard::build(&nodes, &values, ShepardOptions::default()).unwrap_err(),
            ShepardError::DimensionMismatch { node: 3, got: 3, dimensions: 2 }
        ));
        nodes[3].pop();
        let mut bad = values.clone();
        bad[9] = f64::NAN;
        assert_eq!(
            Shepard::build(&nodes, &bad, ShepardOptions::default()).unwrap_err(),
            ShepardError::NonFinite { node: 9 }
        );
        let e = Shepard::build(&nodes, &values, ShepardOptions { nq: Some(3), nw: None }).unwrap_err();
        assert!(e.to_string().contains("at least 5 neighbours"), "{e}");
        let s = Shepard::build(&nodes, &values, ShepardOptions::default()).unwrap();
        assert_eq!(s.evaluate(&[40.0, 40.0]), Err(ShepardError::OutsideSupport));
    }
}
