use super::*;
use std::f64::consts::PI;

/// The outputs of `f` at every point of `design`, in order.
fn evaluate(design: &SaltelliDesign, f: impl Fn(&[f64]) -> f64) -> Vec<f64> {
    design.points().map(f).collect()
}

/// Ishigami and Homma's function, a = 7, b = 0.1, on the unit cube mapped to [−π, π]³.
fn ishigami(u: &[f64]) -> f64 {
    let (a, b) = (7.0, 0.1);
    let x: Vec<f64> = u.iter().map(|&u| scale(u, -PI, PI)).collect();
    x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin()
}

/// The Ishigami function's analytic first-order and total indices, derived from the moments of x uniform on
/// [−π, π]: E sin²x = 1/2, E sin⁴x = 3/8, E x⁴ = π⁴/5, E x⁸ = π⁸/9. With f = sin x1 (1 + b x3⁴) + a sin² x2:
/// V1 = Var E[f|x1] = E sin² · (1 + b E x⁴)²; V2 = Var E[f|x2] = a² Var sin² = a² (E sin⁴ − (E sin²)²); V3 = 0
/// (E[f|x3] = a/2); V13 = Var E[f|x1,x3] − V1 = E sin² · b² (E x⁸ − (E x⁴)²); no other interaction.
fn ishigami_analytic() -> ([f64; 3], [f64; 3]) {
    let (a, b) = (7.0, 0.1);
    let (sin2, sin4, x4, x8) = (0.5, 3.0 / 8.0, PI.powi(4) / 5.0, PI.powi(8) / 9.0);
    let v1 = sin2 * (1.0 + b * x4).powi(2);
    let v2 = a * a * (sin4 - sin2 * sin2);
    let v13 = sin2 * b * b * (x8 - x4 * x4);
    let v = v1 + v2 + v13;
    ([v1 / v, v2 / v, 0.0], [(v1 + v13) / v, v2 / v, v13 / v])
}

/// Options without a meaningful interval, for point estimates only.
fn point_estimates() -> SobolOptions {
    SobolOptions { bootstrap_resamples: 1, ..SobolOptions::default() }
}

/// The largest |estimate − analytic| over the six Ishigami indices.
fn ishigami_error(indices: &SobolIndices) -> f64 {
    let (s, st) = ishigami_analytic();
    (0..3)
        .map(|i| (indices.first_order[i].estimate - s[i]).abs().max((indices.total[i].estimate - st[i]).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn ishigami_analytic_values_are_the_published_ones() {
    // Saltelli et al. 2010 and others: S = 0.3139, 0.4424, 0; ST = 0.5576, 0.4424, 0.2437.
    let (s, st) = ishigami_analytic();
    for (got, published) in s.iter().chain(&st).zip([0.3139, 0.4424, 0.0, 0.5576, 0.4424, 0.2437]) {
        assert!((got - published).abs() < 1e-4, "{got} vs {published}");
    }
}

#[test]
fn ishigami_indices_match_analytic_within_their_intervals() {
    let design = SaltelliDesign::new(3, 1 << 13, 1).unwrap();
    let outputs = evaluate(&design, ishigami);
    let indices = sobol_indices(&design, &outputs, &SobolOptions::default()).unwrap();
    let (s, st) = ishigami_analytic();
    assert_eq!((indices.rows_used, indices.rows_dropped, indices.resamples_used), (1 << 13, 0, 1000));
    for i in 0..3 {
        let (f, t) = (indices.first_order[i], indices.total[i]);
        println!(
            "Ishigami N = 8192, x{}: S {:.4} [{:.4}, {:.4}] (analytic {:.4}), ST {:.4} [{:.4}, {:.4}] (analytic {:.4})",
            i + 1,
            f.estimate,
            f.lo,
            f.hi,
            s[i],
            t.estimate,
            t.lo,
            t.hi,
            st[i]
        );
    }
    for i in 0..3 {
        for (name, got, want) in [("S", indices.first_order[i], s[i]), ("ST", indices.total[i], st[i])] {
            assert!((got.estimate - want).abs() < 0.02, "{name}{}: {got:?} vs {want}", i + 1);
            assert!(got.lo <= want && want <= got.hi, "{name}{}: {want} outside {got:?}", i + 1);
            assert!(got.lo <= got.estimate && got.estimate <= got.hi, "{name}{}: {got:?}", i + 1);
        }
    }
    // The analytic variance: V = 1/2 + a²/8 + b π⁴/5 + b² π⁸/18.
    let v = 0.5 + 49.0 / 8.0 + 0.1 * PI.powi(4) / 5.0 + 0.01 * PI.powi(8) / 18.0;
    assert!((indices.variance / v - 1.0).abs() < 0.01, "V {} vs {v}", indices.variance);
}

/// The bootstrap intervals' coverage of the analytic indices, over independent designs: 20 seeds at N = 2^10,
/// 6 indices each. Measured: 120/120, mean half-width 0.053 against an rms error of 0.0072; the bootstrap treats the
/// rows as independent draws and does not see the sequence's stratification, so on this design it is conservative.
#[test]
fn ishigami_bootstrap_intervals_cover_the_analytic_indices() {
    let (s, st) = ishigami_analytic();
    let options = SobolOptions { bootstrap_resamples: 200, ..SobolOptions::default() };
    let (mut covered, mut intervals, mut half_widths, mut squared_errors) = (0, 0, 0.0, 0.0);
    for seed in 0..20 {
        let design = SaltelliDesign::new(3, 1 << 10, seed).unwrap();
        let indices = sobol_indices(&design, &evaluate(&design, ishigami), &options).unwrap();
        for i in 0..3 {
            for (got, want) in [(indices.first_order[i], s[i]), (indices.total[i], st[i])] {
                intervals += 1;
                covered += usize::from(got.lo <= want && want <= got.hi);
                half_widths += (got.hi - got.lo) / 2.0;
                squared_errors += (got.estimate - want).powi(2);
            }
        }
    }
    let coverage = covered as f64 / intervals as f64;
    let (half_width, rms) = (half_widths / intervals as f64, (squared_errors / intervals as f64).sqrt());
    println!(
        "Ishigami 95 % bootstrap intervals at N = 1024: coverage {covered}/{intervals} = {coverage:.3}, mean \
         half-width {half_width:.4}, rms error {rms:.4}"
    );
    assert!(coverage >= 0.9, "coverage {coverage}");
}

#[test]
fn linear_model_of_27_parameters() {
    // f = Σ c_i x_i with x_i uniform and independent: S_i = ST_i = c_i² / Σ c². Distinct c_i, so a column taken
    // from the wrong parameter shows.
    let k = 27;
    let c: Vec<f64> = (1..=k).map(|i| i as f64).collect();
    let sum_squares: f64 = c.iter().map(|c| c * c).sum();
    let design = SaltelliDesign::new(k, 1 << 11, 7).unwrap();
    assert_eq!(design.len(), (1 << 11) * 29);
    let outputs = evaluate(&design, |x| x.iter().zip(&c).map(|(x, c)| c * x).sum());
    let indices =
        sobol_indices(&design, &outputs, &SobolOptions { bootstrap_resamples: 100, ..Default::default() }).unwrap();
    let mut worst: f64 = 0.0;
    for (i, c) in c.iter().enumerate() {
        let want = c * c / sum_squares;
        for got in [indices.first_order[i], indices.total[i]] {
            worst = worst.max((got.estimate - want).abs());
            assert!((got.estimate - want).abs() < 0.01, "parameter {i}: {got:?} vs {want}");
        }
    }
    println!("linear, k = 27, N = 2048: largest index error {worst:.5}");
}

#[test]
fn pure_interaction_has_no_first_order_index() {
    // f = (x1 − ½)(x2 − ½), x3 unused: S1 = S2 = 0, ST1 = ST2 = 1; x3's indices are exactly 0, since f(AB_3) = f(A).
    let design = SaltelliDesign::new(3, 1 << 12, 3).unwrap();
    let outputs = evaluate(&design, |x| (x[0] - 0.5) * (x[1] - 0.5));
    let indices =
        sobol_indices(&design, &outputs, &SobolOptions { bootstrap_resamples: 200, ..Default::default() }).unwrap();
    for i in 0..2 {
        let (s, st) = (indices.first_order[i], indices.total[i]);
        assert!(s.estimate.abs() < 0.02 && s.lo <= 0.0 && 0.0 <= s.hi, "S{}: {s:?}", i + 1);
        assert!((st.estimate - 1.0).abs() < 0.02, "ST{}: {st:?}", i + 1);
    }
    assert_eq!(indices.first_order[2], Interval { estimate: 0.0, lo: 0.0, hi: 0.0 });
    assert_eq!(indices.total[2], Interval { estimate: 0.0, lo: 0.0, hi: 0.0 });
}

#[test]
fn output_offset_does_not_change_the_indices() {
    // The first-order estimator on uncentred outputs would carry a term in offset / standard deviation.
    let design = SaltelliDesign::new(3, 1 << 9, 5).unwrap();
    let outputs = evaluate(&design, ishigami);
    let shifted: Vec<f64> = outputs.iter().map(|f| f + 1.0e4).collect();
    let options = SobolOptions { bootstrap_resamples: 50, ..Default::default() };
    let (plain, offset) =
        (sobol_indices(&design, &outputs, &options).unwrap(), sobol_indices(&design, &shifted, &options).unwrap());
    for (p, o) in plain.first_order.iter().chain(&plain.total).zip(offset.first_order.iter().chain(&offset.total)) {
        for (a, b) in [(p.estimate, o.estimate), (p.lo, o.lo), (p.hi, o.hi)] {
            assert!((a - b).abs() < 1e-8, "{p:?} vs {o:?}");
        }
    }
}

#[test]
fn failed_runs_drop_their_rows() {
    let design = SaltelliDesign::new(3, 256, 2).unwrap();
    let mut outputs = evaluate(&design, ishigami);
    let failures = [(3, PointRole::A), (10, PointRole::AB(1)), (10, PointRole::B), (50, PointRole::AB(2))];
    for (row, role) in failures {
        outputs[design.index(row, role).unwrap()] = f64::NAN;
    }
    outputs[design.index(200, PointRole::AB(0)).unwrap()] = f64::INFINITY;
    let options = SobolOptions { bootstrap_resamples: 100, ..Default::default() };
    let indices = sobol_indices(&design, &outputs, &options).unwrap();
    assert_eq!((indices.rows_used, indices.rows_dropped), (252, 4));
    // The same as the estimate on the 252 whole rows alone.
    let whole: Vec<f64> =
        outputs.chunks_exact(5).filter(|row| row.iter().all(|f| f.is_finite())).flatten().copied().collect();
    let alone = indices_of_output(3, &whole, &options).unwrap();
    assert_eq!((alone.rows_used, alone.rows_dropped), (252, 0));
    assert_eq!(
        (alone.first_order, alone.total, alone.variance),
        (indices.first_order, indices.total, indices.variance)
    );
}

#[test]
fn too_few_whole_rows_is_an_error() {
    let design = SaltelliDesign::new(2, 16, 2).unwrap();
    let mut outputs = evaluate(&design, |x| x[0] + x[1] * x[1]);
    for row in 0..9 {
        outputs[design.index(row, PointRole::AB(row % 2)).unwrap()] = f64::NAN;
    }
    let error = sobol_indices(&design, &outputs, &SobolOptions::default()).unwrap_err();
    assert_eq!(error, SensitivityError::TooFewRows { used: 7, dropped: 9, min: 8 });
    let fewer = SobolOptions { min_rows: 7, ..Default::default() };
    assert_eq!(sobol_indices(&design, &outputs, &fewer).unwrap().rows_used, 7);
}

#[test]
fn wrong_lengths_are_errors_naming_both() {
    let design = SaltelliDesign::new(3, 16, 0).unwrap();
    let outputs = evaluate(&design, ishigami);
    let error = sobol_indices(&design, &outputs[1..], &SobolOptions::default()).unwrap_err();
    assert_eq!(error, SensitivityError::OutputCount { outputs: 79, points: 80 });
    let message = error.to_string();
    assert!(message.contains("79") && message.contains("80"), "{message}");

    let mut multi: Vec<Vec<f64>> = outputs.iter().map(|&f| vec![f, 2.0 * f]).collect();
    assert!(matches!(
        sobol_indices_multi(&design, &multi[..40], &SobolOptions::default()),
        Err(SensitivityError::OutputCount { outputs: 40, points: 80 })
    ));
    multi[17].pop();
    assert_eq!(
        sobol_indices_multi(&design, &multi, &SobolOptions::default()).unwrap_err(),
        SensitivityError::RaggedOutputs { point: 17, got: 1, expected: 2 }
    );
}

#[test]
fn constant_output_is_an_error_for_that_output_only() {
    let design = SaltelliDesign::new(3, 64, 0).unwrap();
    let outputs: Vec<[f64; 2]> = design.points().map(|x| [42.0, ishigami(x)]).collect();
    let options = SobolOptions { bootstrap_resamples: 20, ..Default::default() };
    let results = sobol_indices_multi(&design, &outputs, &options).unwrap();
    assert_eq!(results.len(), 2);
    assert_eq!(results[0], Err(SensitivityError::ConstantOutput { value: 42.0, rows: 64 }));
    let single: Vec<f64> = outputs.iter().map(|o| o[1]).collect();
    assert_eq!(results[1], sobol_indices(&design, &single, &options));
    assert!(results[1].is_ok());
}

#[test]
fn bad_options_are_errors() {
    let design = SaltelliDesign::new(1, 16, 0).unwrap();
    let outputs = evaluate(&design, |x| x[0]);
    for (options, error) in [
        (SobolOptions { confidence: 1.0, ..Default::default() }, SensitivityError::Confidence(1.0)),
        (SobolOptions { bootstrap_resamples: 0, ..Default::default() }, SensitivityError::Resamples(0)),
        (SobolOptions { min_rows: 1, ..Default::default() }, SensitivityError::MinRows(1)),
    ] {
        assert_eq!(sobol_indices(&design, &outputs, &options), Err(error));
    }
    let nan = SobolOptions { confidence: f64::NAN, ..Default::default() };
    assert!(matches!(sobol_indices(&design, &outputs, &nan), Err(SensitivityError::Confidence(_))));
}

#[test]
fn design_layout_and_bounds() {
    let (k, n) = (30, 64);
    let design = SaltelliDesign::new(k, n, 9).unwrap();
    assert_eq!((design.parameters(), design.base_rows(), design.points_per_row(), design.len()), (k, n, 32, n * 32));
    assert_eq!(design.points().count(), design.len());
    assert!(design.coordinates().iter().all(|&u| (0.0..1.0).contains(&u)));
    for row in [0, 17, n - 1] {
        let a = design.point(design.index(row, PointRole::A).unwrap()).unwrap();
        let b = design.point(design.index(row, PointRole::B).unwrap()).unwrap();
        assert!(a.iter().zip(b).all(|(a, b)| a != b), "row {row}: A and B share a coordinate");
        for i in 0..k {
            let ab = design.point(design.index(row, PointRole::AB(i)).unwrap()).unwrap();
            for c in 0..k {
                assert_eq!(ab[c], if c == i { b[c] } else { a[c] }, "row {row}, AB_{i}, coordinate {c}");
            }
        }
    }
    for p in 0..design.len() {
        let (row, role) = design.role(p).unwrap();
        assert_eq!(design.index(row, role), Some(p));
    }
    assert_eq!(design.role(design.len()), None);
    assert_eq!(design.point(design.len()), None);
    assert_eq!(design.index(n, PointRole::A), None);
    assert_eq!(design.index(0, PointRole::AB(k)), None);
}

#[test]
fn base_matrices_are_stratified_in_every_coordinate() {
    // The first 2^m points of a (scrambled) Sobol' sequence put exactly one point in each interval of width 2^-m
    // of every coordinate: a pseudo-random design would not.
    let (k, n) = (27, 1 << 10);
    let design = SaltelliDesign::new(k, n, 4).unwrap();
    for (matrix, role) in [("A", PointRole::A), ("B", PointRole::B)] {
        for c in 0..k {
            let mut seen = vec![false; n];
            for row in 0..n {
                let u = design.point(design.index(row, role).unwrap()).unwrap()[c];
                seen[(u * n as f64) as usize] = true;
            }
            assert!(seen.iter().all(|&s| s), "{matrix} coordinate {c}: not one point per stratum");
        }
    }
}

#[test]
fn invalid_designs_are_errors() {
    assert_eq!(SaltelliDesign::new(0, 16, 0), Err(SensitivityError::NoParameters));
    assert_eq!(SaltelliDesign::new(129, 16, 0), Err(SensitivityError::TooManyParameters { parameters: 129 }));
    assert_eq!(SaltelliDesign::new(3, 0, 0), Err(SensitivityError::BaseRows { rows: 0 }));
    assert_eq!(SaltelliDesign::new(3, MAX_BASE_ROWS + 1, 0), Err(SensitivityError::BaseRows { rows: 65537 }));
    assert_eq!(MAX_PARAMETERS, 128);
    assert!(SaltelliDesign::new(MAX_PARAMETERS, 2, 0).is_ok());
}

#[test]
fn deterministic_for_a_seed_and_different_across_seeds() {
    let (first, again, other) =
        (SaltelliDesign::new(5, 128, 11), SaltelliDesign::new(5, 128, 11), SaltelliDesign::new(5, 128, 12));
    let (first, again, other) = (first.unwrap(), again.unwrap(), other.unwrap());
    assert_eq!(first, again);
    let differing = first.coordinates().iter().zip(other.coordinates()).filter(|(a, b)| a != b).count();
    assert!(differing > first.coordinates().len() * 9 / 10, "{differing} of {}", first.coordinates().len());

    let f = |x: &[f64]| x[0] + 2.0 * x[1] * x[2] + x[3].powi(2) - x[4];
    let outputs = evaluate(&first, f);
    let options = SobolOptions { bootstrap_resamples: 100, ..Default::default() };
    let reseeded = SobolOptions { bootstrap_seed: 1, ..options };
    let (one, two, three) = (
        sobol_indices(&first, &outputs, &options).unwrap(),
        sobol_indices(&first, &outputs, &options).unwrap(),
        sobol_indices(&first, &outputs, &reseeded).unwrap(),
    );
    assert_eq!(one, two);
    for (a, b) in one.first_order.iter().zip(&three.first_order) {
        assert_eq!(a.estimate, b.estimate);
        assert!(a.lo != b.lo && a.hi != b.hi, "{a:?} vs {b:?}");
    }
    let other_outputs = evaluate(&other, f);
    let across = sobol_indices(&other, &other_outputs, &options).unwrap();
    assert!(one.first_order.iter().zip(&across.first_order).all(|(a, b)| a.estimate != b.estimate));
}

/// The design with pseudo-random coordinates instead of the Sobol' sequence, for comparison.
fn random_design(k: usize, n: usize, seed: u64) -> SaltelliDesign {
    let mut rng = SplitMix64::new(seed);
    let mut coordinates = Vec::new();
    for _ in 0..n {
        let a: Vec<f64> = (0..k).map(|_| rng.uniform()).collect();
        let b: Vec<f64> = (0..k).map(|_| rng.uniform()).collect();
        coordinates.extend_from_slice(&a);
        coordinates.extend_from_slice(&b);
        for i in 0..k {
            let mut ab = a.clone();
            ab[i] = b[i];
            coordinates.extend_from_slice(&ab);
        }
    }
    SaltelliDesign { parameters: k, base_rows: n, seed: 0, coordinates }
}

/// The root-mean-square over 16 seeds of the largest error of the six Ishigami indices at N base rows.
fn ishigami_rms_error(n: usize, design: impl Fn(u32) -> SaltelliDesign) -> f64 {
    let squares: f64 = (0..16)
        .map(|seed| {
            let design = design(seed);
            assert_eq!(design.base_rows(), n);
            ishigami_error(&sobol_indices(&design, &evaluate(&design, ishigami), &point_estimates()).unwrap()).powi(2)
        })
        .sum();
    (squares / 16.0).sqrt()
}

#[test]
fn ishigami_error_decreases_with_base_rows_faster_than_random() {
    let sobol: Vec<f64> = [1 << 10, 1 << 12, 1 << 14]
        .iter()
        .map(|&n| ishigami_rms_error(n, |seed| SaltelliDesign::new(3, n, seed).unwrap()))
        .collect();
    let random = ishigami_rms_error(1 << 12, |seed| random_design(3, 1 << 12, u64::from(seed)));
    println!(
        "Ishigami largest index error, rms of 16 seeds: Sobol' N = 1024 {:.5}, 4096 {:.5}, 16384 {:.5}; \
         pseudo-random N = 4096 {random:.5}",
        sobol[0], sobol[1], sobol[2]
    );
    // Monte Carlo's rate would halve the error at 4N.
    assert!(sobol[1] < 0.75 * sobol[0] && sobol[2] < 0.75 * sobol[1], "{sobol:?}");
    assert!(sobol[1] < 0.5 * random, "Sobol' {} vs pseudo-random {random}", sobol[1]);
}
