//! The self-test of the estimation scheme (Section 4.5.4): parameter sets inside the physiological space are
//! simulated with the library's own model, their features read at the surrogates' sites (one site as the thesis,
//! or several, with shape and velocity features: issue #16), inverted through the library's surrogates, and the estimates compared with the truth as |estimated − true| / the parameter's range (Tables
//! 4.11–4.14). The surrogates' own accuracy is reported too: the features they predict at the true parameters
//! against the simulated ones (Table 4.10).
//!
//! Cases: the thesis's 19 of Table 4.7 ([`thesis_cases`]; case 19 is meant to be a grid point, but its SVR,
//! 626 dyn·s/cm⁵ = 0.470 PRU, lies below the space's 0.5 PRU — the table is used as printed), or N points drawn
//! uniformly in the space and kept if the reduced lumped model finds them physiological, as the library's points
//! were ([`random_cases`], a fixed seed).

use super::inversion::{invert, run_values, Estimate, InversionOptions, Surrogates};
use super::library::{run_point, LibraryPhysics, LibraryPoint};
use super::space::{evaluate, Axis, EstimationPoint, Outcome, ParameterSpace, ScreeningCriteria};
use crate::analysis::features::FeatureOptions;
use crate::lumped::LumpedOptions;
use crate::network::Network;
use crate::solver::Parameters;

/// SplitMix64 (Steele, Lea and Flood 2014): a small, seeded, reproducible source of uniform numbers.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64(seed)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal, by Box–Muller from two uniforms (the second variate is not kept).
    pub fn gaussian(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A self-test case.
#[derive(Debug, Clone, PartialEq)]
pub struct SelfTestCase {
    pub label: String,
    pub truth: EstimationPoint,
}

/// Table 4.7: HR (bpm), E_lv,max (dyn/cm⁵), EDV (ml), ejection period (%), CVP (mmHg), SVR (dyn·s/cm⁵).
const TABLE_4_7: [[f64; 6]; 19] = [
    [98.0, 8755.0, 77.0, 44.0, 13.0, 1669.0],
    [88.0, 8796.0, 73.0, 45.0, 16.0, 1142.0],
    [105.0, 5424.0, 77.0, 31.0, 2.0, 1405.0],
    [86.0, 9234.0, 105.0, 39.0, 20.0, 1077.0],
    [69.0, 8253.0, 93.0, 43.0, 6.0, 966.0],
    [89.0, 7032.0, 82.0, 52.0, 27.0, 1223.0],
    [43.0, 7256.0, 119.0, 58.0, 4.0, 1907.0],
    [92.0, 7663.0, 79.0, 58.0, 14.0, 1351.0],
    [84.0, 4910.0, 107.0, 32.0, 6.0, 1566.0],
    [93.0, 11201.0, 78.0, 41.0, 24.0, 905.0],
    [71.0, 7446.0, 85.0, 52.0, 18.0, 1544.0],
    [94.0, 8240.0, 85.0, 55.0, 0.0, 1498.0],
    [59.0, 9479.0, 116.0, 58.0, 22.0, 1002.0],
    [74.0, 10381.0, 118.0, 46.0, 20.0, 864.0],
    [62.0, 10002.0, 98.0, 38.0, 2.0, 1008.0],
    [109.0, 8646.0, 93.0, 33.0, 23.0, 679.0],
    [49.0, 10740.0, 118.0, 49.0, 0.0, 1476.0],
    [61.0, 11454.0, 97.0, 40.0, 5.0, 1577.0],
    [40.0, 10332.0, 120.0, 30.0, 30.0, 626.0],
];

/// The thesis's 19 cases (Table 4.7), SVR converted with 1 PRU = 1333.2 dyn·s/cm⁵ as the thesis states.
pub fn thesis_cases() -> Vec<SelfTestCase> {
    TABLE_4_7
        .iter()
        .enumerate()
        .map(|(i, r)| SelfTestCase {
            label: format!("{}", i + 1),
            truth: EstimationPoint {
                hr_bpm: r[0],
                elv_max_dyn_cm5: r[1],
                edv_ml: r[2],
                omega: r[3] / 100.0,
                cvp_mmhg: r[4],
                svr_pru: r[5] / 1333.2,
            },
        })
        .collect()
}

/// `count` points drawn uniformly in `space` (seeded) and kept if the reduced lumped model puts them inside
/// `criteria`, as the library's points were screened. Gives up after 200 draws per case.
pub fn random_cases(
    network: &Network,
    base: &Parameters,
    space: &ParameterSpace,
    criteria: ScreeningCriteria,
    count: usize,
    seed: u64,
) -> Vec<SelfTestCase> {
    let mut rng = SplitMix64::new(seed);
    let mut out = Vec::with_capacity(count);
    let mut draws = 0;
    while out.len() < count && draws < 200 * count.max(1) {
        draws += 1;
        let p = EstimationPoint::from_array(std::array::from_fn(|k| {
            let (a, b) = space.range(Axis::ALL[k]);
            a + (b - a) * rng.uniform()
        }));
        if let Outcome::Ran { map_mmhg, co_ml_s, converged: true, .. } =
            evaluate(network, base, &p, &LumpedOptions::default())
        {
            if criteria.accepts(map_mmhg, co_ml_s) {
                out.push(SelfTestCase { label: format!("r{}", out.len() + 1), truth: p });
            }
        }
    }
    out
}

/// Everything a case needs besides itself.
#[derive(Debug, Clone)]
pub struct SelfTestSetup<'a> {
    pub network: &'a Network,
    pub base: &'a Parameters,
    pub physics: LibraryPhysics,
    pub features: FeatureOptions,
    /// Its observables (features at sites) are those read of each simulated case.
    pub surrogates: &'a Surrogates,
    /// Which parameters are given their true value instead of being estimated.
    pub fixed: [bool; 6],
    pub inversion: InversionOptions,
}

/// What one case gave.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseResult {
    pub case: SelfTestCase,
    /// The simulated features at the sites, in the surrogates' order.
    pub simulated: Option<Vec<f64>>,
    /// The surrogates' features at the true parameters (None outside their support).
    pub surrogate: Option<Vec<f64>>,
    pub estimate: Option<Estimate>,
    /// |estimated − true| / range per parameter; None where fixed or the case failed.
    pub errors: [Option<f64>; 6],
    /// Why the case has no estimate.
    pub failure: Option<String>,
    pub wall_s: f64,
}

/// Simulate, read, invert and score one case.
pub fn run_case(setup: &SelfTestSetup<'_>, case: &SelfTestCase) -> CaseResult {
    let started = std::time::Instant::now();
    let mut result = CaseResult {
        case: case.clone(),
        simulated: None,
        surrogate: None,
        estimate: None,
        errors: [None; 6],
        failure: None,
        wall_s: 0.0,
    };
    let s = setup.surrogates;
    result.surrogate = s.predict(&case.truth).ok();
    let run = run_point(
        setup.network,
        setup.base,
        &setup.physics,
        &setup.features,
        LibraryPoint { index: 0, point: case.truth },
    );
    let outcome = (|| -> Result<Estimate, String> {
        if let Some(reason) = run.failed() {
            return Err(format!("the simulation failed: {reason}"));
        }
        if !run.converged() {
            return Err("the simulation did not reach a steady state".into());
        }
        let values = run_values(s.observables(), &run, &setup.features.beats)
            .ok_or_else(|| "no features at one of the surrogates' sites".to_string())?
            .map_err(|e| e.to_string())?;
        let measured = s
            .observables()
            .iter()
            .zip(values)
            .map(|(o, v)| v.ok_or_else(|| format!("the simulated beat has no {o}")))
            .collect::<Result<Vec<f64>, String>>()?;
        result.simulated = Some(measured.clone());
        let truth = case.truth.to_array();
        let fixed: [Option<f64>; 6] = std::array::from_fn(|k| setup.fixed[k].then_some(truth[k]));
        invert(s, &measured, &fixed, &setup.inversion).map_err(|e| e.to_string())
    })();
    match outcome {
        Ok(e) => {
            let (t, g) = (case.truth.to_array(), e.point.to_array());
            for k in 0..6 {
                if !setup.fixed[k] {
                    let (a, b) = s.space().range(Axis::ALL[k]);
                    result.errors[k] = Some((g[k] - t[k]).abs() / (b - a));
                }
            }
            result.estimate = Some(e);
        }
        Err(why) => result.failure = Some(why),
    }
    result.wall_s = started.elapsed().as_secs_f64();
    result
}

/// The mean of each parameter's error over the cases that have one.
pub fn mean_errors(results: &[CaseResult]) -> [Option<f64>; 6] {
    std::array::from_fn(|k| {
        let e: Vec<f64> = results.iter().filter_map(|r| r.errors[k]).collect();
        (!e.is_empty()).then(|| e.iter().sum::<f64>() / e.len() as f64)
    })
}

/// The surrogates' mean relative error per feature (|surrogate − simulated| / simulated), as Table 4.10.
pub fn surrogate_errors(results: &[CaseResult]) -> Vec<Option<f64>> {
    let n = results.iter().find_map(|r| r.simulated.as_ref().map(Vec::len)).unwrap_or(0);
    (0..n)
        .map(|i| {
            let e: Vec<f64> = results
                .iter()
                .filter_map(|r| match (&r.simulated, &r.surrogate) {
                    (Some(a), Some(b)) => Some(((b[i] - a[i]) / a[i]).abs()),
                    _ => None,
                })
                .collect();
            (!e.is_empty()).then(|| e.iter().sum::<f64>() / e.len() as f64)
        })
        .collect()
}

/// A row of the thesis's self-test results (`thesis-results.csv`): mean error per parameter as a fraction of its
/// range, None where the parameter was held fixed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThesisResult {
    pub table: &'static str,
    pub site: &'static str,
    pub fixed: &'static str,
    pub errors: [Option<f64>; 6],
}

/// Tables 4.12–4.14 and 4.17.
pub const THESIS_RESULTS: [ThesisResult; 4] = [
    ThesisResult {
        table: "4.12",
        site: "radial",
        fixed: "none",
        errors: [Some(0.29), Some(0.55), Some(0.55), Some(0.42), Some(0.22), Some(0.23)],
    },
    ThesisResult {
        table: "4.13",
        site: "radial",
        fixed: "cvp",
        errors: [Some(0.05), Some(0.13), Some(0.12), Some(0.17), None, Some(0.08)],
    },
    ThesisResult {
        table: "4.14",
        site: "carotid",
        fixed: "cvp",
        errors: [Some(0.04), Some(0.13), Some(0.08), Some(0.07), None, Some(0.03)],
    },
    ThesisResult {
        table: "4.17",
        site: "radial (27 parameters randomized)",
        fixed: "hr,cvp",
        errors: [None, Some(0.32), Some(0.28), Some(0.38), None, Some(0.17)],
    },
];

/// Table 4.10's mean surrogate errors (%), radial: mean pressure, pulse pressure, max dP/dt, time to peak, period.
pub const THESIS_SURROGATE_ERRORS_PERCENT: [(&str, f64); 5] = [
    ("mean_mmhg", 1.1),
    ("pulse_pressure_mmhg", 2.6),
    ("max_dpdt_mmhg_s", 1.6),
    ("time_to_peak_s", 1.3),
    ("period_s", 1.8),
];

/// The thesis row to compare a run with: same site and same fixed set, if there is one.
pub fn thesis_result(site: &str, fixed: &[bool; 6]) -> Option<&'static ThesisResult> {
    let names: Vec<&str> = Axis::ALL
        .iter()
        .zip(fixed)
        .filter(|(_, &f)| f)
        .map(|(a, _)| match a {
            Axis::HeartRate => "hr",
            Axis::Cvp => "cvp",
            _ => "other",
        })
        .collect();
    let key = if names.is_empty() { "none".to_string() } else { names.join(",") };
    THESIS_RESULTS.iter().find(|r| r.site == site && r.fixed == key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thesis_cases_are_table_4_7_in_the_spaces_units() {
        let c = thesis_cases();
        assert_eq!(c.len(), 19);
        assert_eq!(c[0].truth.hr_bpm, 98.0);
        assert!((c[0].truth.svr_pru - 1669.0 / 1333.2).abs() < 1e-12);
        assert_eq!(c[18].truth.omega, 0.30);
        let space = ParameterSpace::thesis();
        // Every case lies in the space but case 19's SVR (0.470 PRU < 0.5).
        for case in &c[..18] {
            assert!(space.dimensionless(&case.truth).iter().all(|x| (0.0..=1.0).contains(x)), "{case:?}");
        }
        assert!(space.dimensionless(&c[18].truth)[5] < 0.0);
    }

    #[test]
    fn random_cases_are_reproducible_and_physiological() {
        let net = crate::network::standard_case();
        let base = Parameters::nominal(&net);
        let space = ParameterSpace::thesis();
        let a = random_cases(&net, &base, &space, ScreeningCriteria::default(), 3, 9);
        let b = random_cases(&net, &base, &space, ScreeningCriteria::default(), 3, 9);
        assert_eq!(a, b);
        assert_eq!(a.len(), 3);
        for c in &a {
            match evaluate(&net, &base, &c.truth, &LumpedOptions::default()) {
                Outcome::Ran { map_mmhg, co_ml_s, .. } => {
                    assert!(ScreeningCriteria::default().accepts(map_mmhg, co_ml_s))
                }
                o => panic!("{o:?}"),
            }
        }
        let mut fixed = [false; 6];
        fixed[4] = true;
        assert_eq!(thesis_result("radial", &fixed).unwrap().table, "4.13");
        assert_eq!(thesis_result("carotid", &[false; 6]), None);
    }
}
