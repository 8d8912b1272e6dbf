//! A stenosis's pressure drop against Young and Tsai's law (DESIGN-NOTES.md, "Local lesions"; issue #17).
//!
//! **Steady tube.** One tube (20 cm, A0 = 0.5 cm², c0 = 600 cm/s, blood 1.04 g/cm³ and 0.04 P, Poiseuille friction,
//! elastic wall) with a 75 % area-reduction stenosis 2 cm long at its middle, a resistive terminal carrying
//! Q_ref = 10 ml/s at the reference pressure difference (80 mmHg rest, 5 mmHg venous), and a constant inflow Q
//! (ramped in over 0.2 s) run to steady state (3 s), for Q = Q_ref and Q = Q_ref/2. Measured: the drop of total
//! pressure H = P + ½ρU² from the proximal part's end node to the distal part's first node, against the law's
//! steady ΔP = (Kv μ/(A0 D0)) Q + (Kt ρ/(2A0²))(A0/As − 1)² Q², written out here from the papers (not the solver's
//! function), at the measured Q = A U of the proximal node; and the lesion's mass balance.
//!
//! **Standard case.** The thesis's standard case with the same stenosis (75 %, 2 cm) at the middle of the left common
//! carotid (segment 11, 11 cm), run to its periodic state: the beat-mean static pressure drop across the stenosis
//! against the beat mean of the law's steady part at the simulated flow (the inertial term's beat mean is zero), and,
//! for the report, the law at the beat-mean flow (smaller: |Q|Q is convex), the distal carotid's mean pressure and
//! flow with and without the stenosis.

use super::cases::{constant_inflow, tube_network, wave_options, Tube, MATCHED};
use super::CaseResult;
use crate::network::{standard_case_description, Lesion, LesionKind, Network};
use crate::solver::{Model, Parameters, Probe, Solver, SolverError, SolverOptions};
use crate::units::DYN_CM2_PER_MMHG;

const REST_MMHG: f64 = 80.0;
const VENOUS_MMHG: f64 = 5.0;
const Q_REF: f64 = 10.0;
const AREA: f64 = 0.5;
const C0: f64 = 600.0;
const LENGTH: f64 = 20.0;
/// The stenosis: 2 cm long, 75 % area reduction.
pub const STENOSIS_LENGTH_CM: f64 = 2.0;
pub const AREA_REDUCTION_PERCENT: f64 = 75.0;

/// A stenosis lesion at `center_cm`.
pub fn stenosis(center_cm: f64, length_cm: f64, area_reduction_percent: f64) -> Lesion {
    Lesion {
        kind: LesionKind::Stenosis,
        center_cm,
        length_cm,
        area_reduction_percent: Some(area_reduction_percent),
        dilation_percent: None,
    }
}

/// Young and Tsai's steady ΔP (dyn/cm²) at flow `q` (ml/s), written from Stergiopulos et al. (1992), eq. (1)–(2).
pub fn young_tsai_steady(a0: f64, reduction_percent: f64, ls: f64, rho: f64, mu: f64, q: f64) -> f64 {
    let a_s = a0 * (1.0 - reduction_percent / 100.0);
    let d0 = (4.0 * a0 / std::f64::consts::PI).sqrt();
    let ds = (4.0 * a_s / std::f64::consts::PI).sqrt();
    let kv = 32.0 * (0.83 * ls + 1.64 * ds) / d0 * (a0 / a_s).powi(2);
    kv * mu / (a0 * d0) * q + 1.52 * rho / (2.0 * a0 * a0) * (a0 / a_s - 1.0).powi(2) * q.abs() * q
}

/// The steady tube with a stenosis of `reduction` percent at its middle (placeholder inflow).
pub fn stenosis_tube(reduction: f64) -> Network {
    let mut d = tube_network(&[Tube::uniform(LENGTH, AREA, C0)], MATCHED, 0.5, 0.04).description().clone();
    d.reference.pressure_mmhg = REST_MMHG;
    d.reference.venous_pressure_mmhg = VENOUS_MMHG;
    (d.heart, d.lumped_loop) = (None, None);
    let rho = d.blood.density_g_cm3;
    let z0_pru = rho * C0 / AREA / DYN_CM2_PER_MMHG;
    d.terminals[0].resistance_pru = Some((REST_MMHG - VENOUS_MMHG) / Q_REF - z0_pru);
    d.segments[0].lesions = vec![stenosis(0.5 * LENGTH, STENOSIS_LENGTH_CM, reduction)];
    d.inlet = Some(constant_inflow(1.0));
    Network::new(d).expect("a valid stenosed tube")
}

/// (P, U, A) in CGS of the proximal part's end node and the distal part's first node at steady state under a
/// constant inflow `q`.
pub fn run_steady(net: &Network, q: f64) -> Result<[(f64, f64, f64); 2], SolverError> {
    let mut d = net.source_description().clone();
    d.inlet = Some(constant_inflow(q));
    let net = Network::new(d).expect("a valid stenosed tube");
    let options = SolverOptions { initial_pressure_mmhg: REST_MMHG, ..wave_options() };
    let mut sim = Solver::new(Model::new(&net, &Parameters::nominal(&net), options));
    while sim.state().t < 3.0 - 1e-12 {
        let t = sim.state().t;
        sim.step_at_most(3.0 - t)?;
    }
    let (m, s) = (sim.model(), sim.state());
    let node = |i: usize| (s.p[i], s.u[i], s.a[i]);
    Ok([node(m.segments[0].offset + m.segments[0].nodes - 1), node(m.segments[1].offset)])
}

/// ΔH relative to the law; the mass balance absolute. The law is the junction's own equation at steady state, so
/// only the ∂/∂t terms left at 3 s and Newton's tolerance separate them.
pub const LAW_TOLERANCE: f64 = 1e-5;
pub const MASS_TOLERANCE: f64 = 1e-6;

/// The steady tube's ΔH against the law at two flows, with `reduction_oracle` percent in the oracle.
pub fn steady_tube_with(reduction_model: f64, reduction_oracle: f64) -> Vec<CaseResult> {
    let case = "stenosis, steady flow (Young & Tsai)";
    let net = stenosis_tube(reduction_model);
    let d = net.description();
    let (rho, mu) = (d.blood.density_g_cm3, d.blood.viscosity_poise);
    let mut out = Vec::new();
    for q in [Q_REF, 0.5 * Q_REF] {
        let names = [format!("Q = {q} ml/s: ΔH across the stenosis (mmHg)"), format!("Q = {q} ml/s: mass imbalance")];
        let Ok([(p1, u1, a1), (p2, u2, a2)]) = run_steady(&net, q) else {
            out.push(CaseResult::new(case, &names[0], 1.0, f64::NAN, LAW_TOLERANCE));
            out.push(CaseResult::new(case, &names[1], 0.0, f64::NAN, MASS_TOLERANCE));
            continue;
        };
        let got = (p1 + 0.5 * rho * u1 * u1 - p2 - 0.5 * rho * u2 * u2) / DYN_CM2_PER_MMHG;
        let expected =
            young_tsai_steady(AREA, reduction_oracle, STENOSIS_LENGTH_CM, rho, mu, a1 * u1) / DYN_CM2_PER_MMHG;
        out.push(CaseResult::new(case, &names[0], expected, got, LAW_TOLERANCE));
        out.push(CaseResult::new(case, &names[1], 0.0, (a1 * u1 - a2 * u2) / (a1 * u1), MASS_TOLERANCE));
    }
    out
}

/// The case as `sphygmo verify` runs it.
pub fn steady_tube() -> Vec<CaseResult> {
    steady_tube_with(AREA_REDUCTION_PERCENT, AREA_REDUCTION_PERCENT)
}

/// The left common carotid's id in the standard case, and where the stenosis sits (its middle).
pub const CAROTID_ID: u32 = 11;
pub const CAROTID_CENTER_CM: f64 = 5.5;

/// The standard-case carotid run's figures (mmHg, ml/s).
#[derive(Debug, Clone)]
pub struct CarotidFigures {
    /// Beat means of the static pressure drop and of the law's steady part at the simulated flow.
    pub mean_drop_mmhg: f64,
    pub mean_law_mmhg: f64,
    /// The law at the beat-mean flow.
    pub law_at_mean_flow_mmhg: f64,
    pub mean_flow_ml_s: f64,
    /// At the distal carotid (its distal end), with the stenosis and without.
    pub distal_pressure_mmhg: f64,
    pub distal_flow_ml_s: f64,
    pub distal_pressure_without_mmhg: f64,
    pub distal_flow_without_ml_s: f64,
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Run the standard case with and without the carotid stenosis to its periodic state.
pub fn carotid_run(options: SolverOptions) -> Result<CarotidFigures, SolverError> {
    let mut d = standard_case_description();
    let i = d.segments.iter().position(|s| s.id == CAROTID_ID).expect("the standard case has segment 11");
    let plain = Network::new(d.clone()).expect("the standard case is valid");
    d.segments[i].lesions = vec![stenosis(CAROTID_CENTER_CM, STENOSIS_LENGTH_CM, AREA_REDUCTION_PERCENT)];
    let net = Network::new(d).expect("a valid stenosis");
    let split = net.splits()[0].clone();
    let (proximal, distal) =
        (net.segment_index(split.parts[0].id).expect("part"), net.segment_index(split.parts[1].id).expect("part"));
    let probes = [
        Probe { name: "proximal".into(), segment: proximal, position: (net.geometry()[proximal].nodes() - 1) as f64 },
        Probe { name: "distal".into(), segment: distal, position: 0.0 },
        Probe { name: "end".into(), segment: distal, position: (net.geometry()[distal].nodes() - 1) as f64 },
    ];
    let run = |net: &Network, probes: &[Probe]| {
        Solver::new(Model::new(net, &Parameters::nominal(net), options.clone())).run(probes, &mut ())
    };
    let r = run(&net, &probes)?.recording;
    let trace = |name: &str| r.trace(name).expect("probed");
    let (p1, p2, q) = (&trace("proximal").pressure_mmhg, &trace("distal").pressure_mmhg, &trace("proximal").flow_ml_s);
    let rho = net.description().blood.density_g_cm3;
    let mu = net.description().blood.viscosity_poise;
    let a0 = net.geometry()[proximal].area0_cm2[net.geometry()[proximal].nodes() - 1];
    let law = |q: f64| young_tsai_steady(a0, AREA_REDUCTION_PERCENT, STENOSIS_LENGTH_CM, rho, mu, q) / DYN_CM2_PER_MMHG;
    let drops: Vec<f64> = p1.iter().zip(p2).map(|(a, b)| a - b).collect();
    let laws: Vec<f64> = q.iter().map(|&x| law(x)).collect();
    let mean_flow = mean(q);
    let end = trace("end");
    let plain_index = plain.segment_index(CAROTID_ID).expect("segment 11");
    let plain_probe = Probe {
        name: "end".into(),
        segment: plain_index,
        position: (plain.geometry()[plain_index].nodes() - 1) as f64,
    };
    let r0 = run(&plain, std::slice::from_ref(&plain_probe))?.recording;
    let end0 = r0.trace("end").expect("probed");
    Ok(CarotidFigures {
        mean_drop_mmhg: mean(&drops),
        mean_law_mmhg: mean(&laws),
        law_at_mean_flow_mmhg: law(mean_flow),
        mean_flow_ml_s: mean_flow,
        distal_pressure_mmhg: mean(&end.pressure_mmhg),
        distal_flow_ml_s: mean(&end.flow_ml_s),
        distal_pressure_without_mmhg: mean(&end0.pressure_mmhg),
        distal_flow_without_ml_s: mean(&end0.flow_ml_s),
    })
}

/// The criterion: the beat-mean drop within 5 % of the beat mean of the law.
pub const CAROTID_TOLERANCE: f64 = 0.05;

/// The standard-case carotid stenosis as `sphygmo verify` runs it.
pub fn carotid() -> Vec<CaseResult> {
    let case = "stenosis, 75 % left common carotid (standard case)";
    let names = [
        "beat-mean ΔP vs beat mean of the law (mmHg)",
        "distal mean flow, stenosis vs none (ml/s; must be less)",
        "distal mean pressure, stenosis vs none (mmHg; must be less)",
    ];
    match carotid_run(SolverOptions::default()) {
        Ok(f) => vec![
            CaseResult::new(case, names[0], f.mean_law_mmhg, f.mean_drop_mmhg, CAROTID_TOLERANCE),
            less(case, names[1], f.distal_flow_without_ml_s, f.distal_flow_ml_s),
            less(case, names[2], f.distal_pressure_without_mmhg, f.distal_pressure_mmhg),
        ],
        Err(_) => names.iter().map(|n| CaseResult::new(case, n, 1.0, f64::NAN, CAROTID_TOLERANCE)).collect(),
    }
}

/// A row that passes when `got` is below `reference` (its relative difference shown, no tolerance on it).
fn less(case: &str, quantity: &str, reference: f64, got: f64) -> CaseResult {
    let mut r = CaseResult::new(case, quantity, reference, got, f64::INFINITY);
    r.pass = got < reference;
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_steady_tube_matches_the_law() {
        let r = steady_tube();
        assert!(r.iter().all(|c| c.pass), "{r:#?}");
        // Not a small effect: mmHg at 10 ml/s.
        assert!(r[0].expected > 2.0, "{r:#?}");
    }

    #[test]
    fn a_wrong_degree_fails() {
        let r = steady_tube_with(75.0, 70.0);
        assert!(!r[0].pass, "{r:#?}");
    }

    #[test]
    fn an_aneurysm_runs_stably_and_conserves_volume() {
        use crate::verify::cases::{pulse, Outlet};
        // A 20 cm tube with a 4 cm aneurysm of threefold area (8 intervals across it), a 10 ml/s pulse, a
        // reflecting windkessel; with a stenosis too, distal of it.
        let outlet = Outlet { rs_over_z0: 5.0, time_constant_s: 0.5, open: false };
        let mut d = tube_network(&[Tube::uniform(LENGTH, AREA, C0)], outlet, 0.5, 0.04).description().clone();
        // The terminal drains to the fixed venous pressure (no loop), the pulse below replacing this inflow.
        (d.heart, d.lumped_loop, d.inlet) = (None, None, Some(constant_inflow(1.0)));
        d.segments[0].lesions = vec![
            Lesion {
                kind: LesionKind::Aneurysm,
                center_cm: 7.0,
                length_cm: 4.0,
                area_reduction_percent: None,
                dilation_percent: Some(200.0),
            },
            stenosis(15.0, 1.0, 60.0),
        ];
        let net = Network::new(d).expect("valid lesions");
        let g = &net.geometry()[0];
        assert!(g.area0_cm2.iter().fold(0.0f64, |m, &a| m.max(a)) > 2.9 * AREA);
        let model =
            Model::new(&net, &Parameters::nominal(&net), wave_options()).with_prescribed_inflow(pulse(10.0, 0.1, 0.03));
        let mut sim = Solver::new(model);
        let v0 = sim.blood_volume();
        while sim.state().t < 1.0 {
            sim.step().expect("stable");
        }
        let drift = (sim.blood_volume() - v0) / v0;
        assert!(drift.abs() < 1e-10, "{drift:e}");
        assert!(sim.state().p.iter().all(|p| p.is_finite()));
        // The pulse passed: the windkessel holds more than at rest.
        assert!(sim.state().p.iter().any(|&p| p > 5.1 * DYN_CM2_PER_MMHG));
    }

    // Slow tier: two standard-case runs to the periodic state (3 s in the test profile, more in a plain debug build).
    #[test]
    #[ignore]
    fn the_carotid_stenosis_matches_the_law_and_lowers_the_distal_flow() {
        let f = carotid_run(SolverOptions::default()).expect("runs");
        eprintln!("{f:#?}");
        assert!((f.mean_drop_mmhg / f.mean_law_mmhg - 1.0).abs() < CAROTID_TOLERANCE, "{f:#?}");
        assert!(f.mean_drop_mmhg > 1.0, "a 75 % stenosis drops mmHg: {f:#?}");
        assert!(f.distal_flow_ml_s < f.distal_flow_without_ml_s, "{f:#?}");
        assert!(f.distal_pressure_mmhg < f.distal_pressure_without_mmhg, "{f:#?}");
    }
}
