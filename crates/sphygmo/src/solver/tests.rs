//! Solver tests: each boundary type against theory, conservation, grid convergence, the standard case.

use super::inlet::PeriodicWaveform;
use super::*;
use crate::network::{standard_case, Network, Terminal};
use crate::units::DYN_CM2_PER_MMHG;
use crate::verify::cases::{peak_in, pressure_histories, pulse, tube_network, wave_options, Outlet, Tube, MATCHED};

pub(crate) fn standard_simulation(options: SolverOptions) -> Solver {
    let net = standard_case();
    let params = Parameters::nominal(&net);
    Solver::new(Model::new(&net, &params, options))
}

fn site_probes(net: &Network) -> Vec<Probe> {
    net.site_probes()
}

/// The standard case run once to its periodic steady state (default options, every site recorded), shared by the
/// tests that read it: one run instead of four. The solution does not depend on which probes record it.
pub(crate) struct StandardRun {
    pub result: RunResult,
    pub hemodynamics: crate::analysis::hemodynamics::Hemodynamics,
    /// The cardiac period (s).
    pub period_s: f64,
}

pub(crate) fn standard_steady_state() -> &'static StandardRun {
    static RUN: std::sync::OnceLock<StandardRun> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let net = standard_case();
        let mut sim = standard_simulation(SolverOptions::default());
        let result = sim.run(&site_probes(&net), &mut ()).expect("the standard case runs");
        let period_s = sim.model().heart.period;
        let hemodynamics = crate::analysis::hemodynamics::summarize(&result.recording, period_s);
        StandardRun { result, hemodynamics, period_s }
    })
}

/// `tubes` as (length cm, area cm², wave speed cm/s), nearly inviscid, leaves ending in Rs = `rs_over_z0`·Z0.
fn wave_network(tubes: &[(f64, f64, f64)], rs_over_z0: f64, dx: f64) -> Network {
    let tubes: Vec<Tube> = tubes.iter().map(|&(l, a, c)| Tube::uniform(l, a, c)).collect();
    tube_network(&tubes, Outlet { rs_over_z0, ..MATCHED }, dx, 1e-6)
}

/// One probe's pressure history (mmHg above rest) with `inflow`, on the elastic Poiseuille model.
fn pressure_history(net: &Network, inflow: PeriodicWaveform, probe: &Probe, t_end: f64) -> (Vec<f64>, Vec<f64>) {
    let (t, mut p) = pressure_histories(net, wave_options(), inflow, std::slice::from_ref(probe), t_end).unwrap();
    (t, p.remove(0))
}

#[test]
fn terminal_reflection_matches_gamma_of_a_resistive_load() {
    // Γ = (Z_L − Z0)/(Z_L + Z0) with Z_L = Z0 + Rs: Γ = Rs/(Rs + 2 Z0), (2.3.25) at ω = 0. (The windkessel's
    // frequency dependence, and the junction, taper and wave-speed cases, are in `verify`, run below.)
    for rs_over_z0 in [0.0, 1.0, 4.0] {
        let outlet = Outlet { rs_over_z0, ..MATCHED };
        let net = tube_network(&[Tube::uniform(150.0, 3.0, 500.0)], outlet, 0.5, 1e-6);
        let probe = Probe { name: "m".into(), segment: 0, position: 150.0 };
        let (t, p) = pressure_history(&net, pulse(5.0, 0.05, 0.01), &probe, 0.6);
        let incident = peak_in(&t, &p, 0.15, 0.25);
        let gamma = peak_in(&t, &p, 0.45, 0.55) / incident;
        let expected = rs_over_z0 / (rs_over_z0 + 2.0);
        assert!((gamma - expected).abs() < 0.01, "Rs = {rs_over_z0} Z0: Γ = {gamma:.4}, theory {expected:.4}");
        // The incident pulse: ΔP = ρc/A · ΔQ (linear wave, Section 3.2.2).
        let linear = 1.04 * 500.0 / 3.0 * 5.0 / DYN_CM2_PER_MMHG;
        assert!((incident / linear - 1.0).abs() < 0.01, "incident {incident} mmHg, linear theory {linear}");
    }
}

/// A prescribed-inflow table for segment 1.
fn flow_inlet(time_s: Vec<f64>, flow_ml_s: Vec<f64>, period_s: f64) -> crate::network::InletDescription {
    crate::network::InletDescription {
        kind: crate::network::InletKind::Flow,
        segment: 1,
        period_s,
        time_s,
        flow_ml_s,
        interpolation: Default::default(),
    }
}

#[test]
fn reflection_coefficient_terminal_reflects_rt() {
    // openBF's `Rt`: a resistance Z0(1 + Rt)/(1 − Rt), whose linear reflection coefficient is Rt.
    for rt in [-0.5, 0.0, 0.3, 0.8] {
        // On a 0.25 cm grid: at 0.5 cm the scheme's damping of the extra 150 cm of travel costs 1 % of the peak.
        let mut d = wave_network(&[(150.0, 3.0, 500.0)], 0.0, 0.25).description().clone();
        d.terminals[0] = Terminal {
            segment: 1,
            resistance_pru: None,
            time_constant_s: None,
            compliance_ml_mmhg: None,
            characteristic_impedance_pru: None,
            reflection_coefficient: Some(rt),
            splanchnic: false,
        };
        let net = Network::new(d).unwrap();
        let probe = Probe { name: "m".into(), segment: 0, position: 300.0 };
        let (t, h) = pressure_history(&net, pulse(5.0, 0.05, 0.01), &probe, 0.6);
        let gamma = peak_in(&t, &h, 0.45, 0.55) / peak_in(&t, &h, 0.15, 0.25);
        assert!((gamma - rt).abs() < 0.01, "Rt = {rt}: Γ = {gamma:.4}");
    }
}

#[test]
fn two_element_windkessel_reflects_as_its_resistance() {
    // Z0 = 0: the terminal is Rs ∥ Cs; with a negligible Cs, a resistive load Rs: Γ = (Rs − Zc)/(Rs + Zc), Zc = ρc/A.
    for rs_over_zc in [0.5, 1.0, 3.0] {
        let mut d = wave_network(&[(150.0, 3.0, 500.0)], rs_over_zc, 0.5).description().clone();
        d.terminals[0].characteristic_impedance_pru = Some(0.0);
        let net = Network::new(d).unwrap();
        let probe = Probe { name: "m".into(), segment: 0, position: 150.0 };
        let (t, h) = pressure_history(&net, pulse(5.0, 0.05, 0.01), &probe, 0.6);
        let gamma = peak_in(&t, &h, 0.45, 0.55) / peak_in(&t, &h, 0.15, 0.25);
        let expected = (rs_over_zc - 1.0) / (rs_over_zc + 1.0);
        assert!((gamma - expected).abs() < 0.01, "Rs = {rs_over_zc} Zc: Γ = {gamma:.4}, theory {expected:.4}");
    }
}

#[test]
fn profile_friction_gives_its_steady_pressure_drop() {
    // Steady flow Q: dP/dx = −kπμQ/A², so ΔP = kμLQ/(πR⁴), k = 2(γ + 2): 8 (Poiseuille) for γ = 2, 22 for γ = 9.
    let (length, area, q) = (100.0, 1.0, 10.0);
    for gamma in [2.0, 9.0] {
        let mut d = wave_network(&[(length, area, 500.0)], 0.0, 0.5).description().clone();
        d.blood.viscosity_poise = 0.04;
        // No loop: the outlet drains to a fixed venous pressure, so the flow can become steady.
        d.heart = None;
        d.lumped_loop = None;
        d.inlet = Some(flow_inlet(vec![0.0, 0.5], vec![q, q], 1.0));
        let net = Network::new(d).unwrap();
        let options = SolverOptions { friction: Friction::Profile { gamma }, ..wave_options() };
        let params = Parameters::nominal(&net);
        let mut sim = Solver::new(Model::new(&net, &params, options));
        while sim.state().t < 3.0 {
            sim.step().unwrap();
        }
        let n = sim.model().segments[0].nodes;
        let ends = [0.0, (n - 1) as f64].map(|position| Probe { name: "e".into(), segment: 0, position });
        let (p0, _, q0) = sim.sample(&ends[0]);
        let (p1, _, q1) = sim.sample(&ends[1]);
        assert!((q0 / q - 1.0).abs() < 1e-3 && (q1 / q - 1.0).abs() < 1e-3, "not steady: {q0} {q1}");
        // The distended area (P − P0 ≈ 5 mmHg makes A about 2 % above A0) enters as 1/A²: integrate it over the nodes.
        let a = &sim.state().a[..n];
        let dx = sim.model().segments[0].dx;
        let inv_a2: Vec<f64> = a.iter().map(|a| 1.0 / (a * a)).collect();
        let integral = dx * (0.5 * (inv_a2[0] + inv_a2[n - 1]) + inv_a2[1..n - 1].iter().sum::<f64>());
        let expected = 2.0 * (gamma + 2.0) * std::f64::consts::PI * 0.04 * q * integral;
        // At A = A0 this is the textbook ΔP = kμLQ/(πR⁴) (8μLQ/(πR⁴) for γ = 2).
        let r = (area / std::f64::consts::PI).sqrt();
        let textbook = 2.0 * (gamma + 2.0) * 0.04 * length * q / (std::f64::consts::PI * r.powi(4));
        assert!((expected / textbook - 1.0).abs() < 0.06);
        assert!(((p0 - p1) / expected - 1.0).abs() < 0.01, "γ = {gamma}: ΔP = {}, theory {expected}", p0 - p1);
    }
}

#[test]
fn prescribed_inflow_without_a_loop_conserves_volume() {
    // No [heart], no [loop]: the terminals drain to the fixed venous pressure and the drained blood is counted.
    let mut d =
        wave_network(&[(40.0, 3.0, 500.0), (30.0, 1.5, 600.0), (30.0, 1.5, 600.0)], 2.0, 0.5).description().clone();
    let times: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
    let flows = times.iter().map(|t| 50.0 * (std::f64::consts::PI * t).sin().max(0.0)).collect();
    d.heart = None;
    d.lumped_loop = None;
    d.inlet = Some(flow_inlet(times, flows, 1.0));
    let net = Network::new(d).unwrap();
    let params = Parameters::nominal(&net);
    let model = Model::new(&net, &params, wave_options());
    assert!(model.lumped.is_none());
    assert!(matches!(model.inlet, Inlet::Flow(_)));
    let mut sim = Solver::new(model);
    let v0 = sim.blood_volume();
    while sim.state().t < 1.5 {
        sim.step().unwrap();
    }
    assert!((sim.blood_volume() - v0).abs() < 1e-9 * v0.abs().max(1.0), "drift {}", sim.blood_volume() - v0);
    assert!(sim.drained_volume() > 1.0, "blood drained: {}", sim.drained_volume());
}

/// Slow tier (about 30 s): `sphygmo verify` runs the same suite; `.ci/run` runs this once with `--ignored`.
#[test]
#[ignore = "slow tier: run by .ci/run (cargo test --workspace --lib -- --ignored)"]
fn every_verification_case_passes() {
    let failed: Vec<String> = crate::verify::run_all()
        .into_iter()
        .filter(|r| !r.pass)
        .map(|r| {
            format!("{} / {}: expected {}, got {} (tolerance {})", r.case, r.quantity, r.expected, r.got, r.tolerance)
        })
        .collect();
    assert!(failed.is_empty(), "{failed:#?}");
}

#[test]
fn junction_conserves_mass_to_round_off() {
    let net = standard_case();
    let params = Parameters::nominal(&net);
    let model = Model::new(&net, &params, SolverOptions::default());
    let mut sim = Solver::new(model);
    let v0 = sim.blood_volume();
    let mut worst = 0.0f64;
    for _ in 0..3000 {
        let v = sim.blood_volume();
        sim.step().unwrap();
        worst = worst.max((sim.blood_volume() - v).abs());
    }
    // Every step, the whole network's volume (tree, junction control volumes, terminals, sinus, ventricle, loop
    // and what is in transit) changes by no more than the boundary solvers' tolerance.
    eprintln!("worst step {worst:e}");
    assert!(worst < 1e-7, "largest change of blood volume in one step: {worst:e} ml of {v0:.1}");
}

#[test]
fn lumped_loop_exchanges_exactly_what_it_is_given() {
    let net = standard_case();
    let model = Model::new(&net, &Parameters::nominal(&net), SolverOptions::default());
    let s =
        state::LumpedState { venous: 500.0, right_ventricle: 120.0, pulmonary_arteries: 60.0, pulmonary_veins: 70.0 };
    for t0 in [0.0, 0.1, 0.3, 0.6] {
        let after =
            lumped_loop::advance(model.lumped.as_ref().unwrap(), &model.heart, &s, t0, 0.0023, 95.0, 310.0, 5e-4);
        let change = lumped_loop::volume(&after) - lumped_loop::volume(&s);
        assert!((change - (95.0 - 310.0) * 0.0023).abs() < 1e-11, "{change}");
    }
}

#[test]
fn standard_case_is_physiological_and_conserves_blood() {
    let StandardRun { result: r, hemodynamics: h, .. } = standard_steady_state();
    assert!(r.converged, "no steady state after {} beats (change {})", r.beats, r.last_change);
    for site in ["brachial", "radial"] {
        let s = &h.sites.iter().find(|(n, _)| n == site).unwrap().1;
        assert!((100.0..=150.0).contains(&s.systolic_mmhg), "{site} systolic {}", s.systolic_mmhg);
        assert!((55.0..=95.0).contains(&s.diastolic_mmhg), "{site} diastolic {}", s.diastolic_mmhg);
        assert!((75.0..=110.0).contains(&s.mean_mmhg), "{site} mean {}", s.mean_mmhg);
    }
    assert!((4.0..=7.5).contains(&h.cardiac_output_l_min), "CO {}", h.cardiac_output_l_min);
    assert!((0.45..=0.75).contains(&h.ejection_fraction), "EF {}", h.ejection_fraction);
    assert!(r.volume_drift_ml.abs() < 0.1, "drift {} ml", r.volume_drift_ml);
    // Pulse pressure is amplified toward the periphery (Figure 3.7).
    let pp = |n: &str| h.sites.iter().find(|(s, _)| s == n).unwrap().1.pulse_pressure_mmhg;
    assert!(pp("radial") > pp("aortic root") && pp("femoral") > pp("aortic root"));
    // Stroke volume: what the ventricle lost over ejection.
    assert!((h.stroke_volume_ml - (h.lv_edv_ml - h.lv_esv_ml)).abs() < 0.05 * h.stroke_volume_ml);
}

#[test]
fn the_recording_has_the_mitral_filling_and_the_run_every_beats_change() {
    let StandardRun { result: r, .. } = standard_steady_state();
    let rec = &r.recording;
    let dt = rec.time_s[1] - rec.time_s[0];
    // Over a steady beat the ventricle takes in through the mitral valve what it ejects through the aortic one.
    let filled: f64 = rec.mitral_flow_ml_s.iter().sum::<f64>() * dt;
    let ejected: f64 = rec.aortic_valve_flow_ml_s.iter().sum::<f64>() * dt;
    assert!(filled > 30.0, "mitral filling {filled:.1} ml a beat");
    assert!((filled - ejected).abs() < 0.02 * ejected, "filled {filled:.2} ml, ejected {ejected:.2} ml");
    // The two valves are never open together.
    let both = rec.mitral_flow_ml_s.iter().zip(&rec.aortic_valve_flow_ml_s).filter(|(m, a)| **m > 1.0 && **a > 1.0);
    assert_eq!(both.count(), 0);
    // One change per beat, the first with nothing to compare with, the last the run's.
    assert_eq!(r.beat_changes.len(), r.beats);
    assert!(r.beat_changes[0].is_infinite());
    assert_eq!(*r.beat_changes.last().unwrap(), r.last_change);
    assert!(r.beat_changes[1..].iter().all(|c| c.is_finite() && *c >= 0.0));
}

#[test]
fn aortic_valve_closes_once_per_beat_with_a_dicrotic_notch() {
    let net = standard_case();
    let mut sim = standard_simulation(SolverOptions { min_beats: 4, max_beats: 4, ..Default::default() });
    let r = sim.run(&site_probes(&net), &mut ()).unwrap();
    let q = &r.recording.aortic_valve_flow_ml_s;
    // One ejection: the valve flow is positive in one contiguous run of samples.
    let starts = q.windows(2).filter(|w| w[0] <= 0.0 && w[1] > 0.0).count();
    assert_eq!(starts, 1, "the valve opened {starts} times in a beat");
    let backflow: f64 = q.iter().filter(|&&x| x < 0.0).map(|x| -x * 1e-3).sum();
    assert!((backflow - 1.5).abs() < 0.3, "closing backflow {backflow:.2} ml, closing volume 1.5 ml");
    // Dicrotic notch: after the systolic peak the root pressure has a local minimum followed by a local maximum.
    let p = &r.recording.trace("aortic root").unwrap().pressure_mmhg;
    let peak = (0..p.len()).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
    let notch = (peak + 1..p.len() - 1).find(|&k| p[k] < p[k - 1] && p[k] <= p[k + 1]);
    assert!(notch.is_some(), "no dicrotic notch after the peak at sample {peak}");
}

#[test]
fn a_diverging_run_is_a_clear_error_not_a_panic() {
    let mut sim = standard_simulation(SolverOptions { cfl: 1.6, ..Default::default() });
    let mut err = None;
    for _ in 0..20000 {
        if let Err(e) = sim.step() {
            err = Some(e);
            break;
        }
    }
    let e = err.expect("a CFL factor of 1.6 must diverge");
    let msg = e.to_string();
    assert!(msg.contains("segment") && msg.contains("t = "), "{msg}");
}

#[test]
fn direct_and_recursive_memory_agree_on_a_damped_tube() {
    // A pulse through a damped tube: the direct history sums over converged windows and the recursive sums of
    // exponentials must give the same pressures (to the exponential fits' accuracy, ~1e-3 of the memory terms).
    let net = tube_network(&[Tube::uniform(60.0, 1.0, 500.0)], Outlet { rs_over_z0: 1.0, ..MATCHED }, 1.0, 0.04);
    let run = |memory: MemoryKind| -> Vec<f64> {
        let opts = SolverOptions {
            friction: Friction::Zielke,
            wall: Wall::Viscoelastic(crate::kernels::creep::CreepParameters::thesis()),
            memory,
            ..wave_options()
        };
        let model = Model::new(&net, &Parameters::nominal(&net), opts).with_prescribed_inflow(pulse(20.0, 0.05, 0.02));
        let mut sim = Solver::new(model);
        let probe = Probe { name: "m".into(), segment: 0, position: 30.0 };
        let mut out = Vec::new();
        while sim.state().t < 0.5 {
            sim.step().unwrap();
            out.push(sim.sample(&probe).0 / DYN_CM2_PER_MMHG);
        }
        out
    };
    let (rec, dir) = (run(MemoryKind::Recursive), run(MemoryKind::Direct { window_s: 3.0, stride: 1 }));
    assert_eq!(rec.len(), dir.len());
    let pulse_height = rec.iter().cloned().fold(f64::MIN, f64::max) - rec[0];
    let worst = rec.iter().zip(&dir).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(pulse_height > 1.0, "the pulse is {pulse_height} mmHg");
    eprintln!("worst {worst:e} of {pulse_height}");
    assert!(
        worst < 2e-3 * pulse_height,
        "direct and recursive differ by {worst:.2e} mmHg on a {pulse_height:.2} mmHg pulse"
    );
}

/// Largest overshoot of the pressure above its plateau after a smoothed step of inflow, as a fraction of the step's
/// pressure rise, at the middle of a tube.
fn step_overshoot(friction: Friction, wall: Wall, dx: f64) -> f64 {
    let net = tube_network(&[Tube::uniform(120.0, 2.0, 500.0)], MATCHED, dx, 0.04);
    let times: Vec<f64> = (0..4000).map(|k| k as f64 * 1e-3).collect();
    // A step of 40 ml/s rising over 2 ms at t = 20 ms, held.
    let values = times.iter().map(|&t| 40.0 * ((t - 0.02) / 0.002).clamp(0.0, 1.0)).collect();
    let inflow = PeriodicWaveform::new(4.0, times, values).unwrap();
    let opts = SolverOptions { friction, wall, ..wave_options() };
    let model = Model::new(&net, &Parameters::nominal(&net), opts).with_prescribed_inflow(inflow);
    let mut sim = Solver::new(model);
    let probe = Probe { name: "m".into(), segment: 0, position: 60.0 / dx };
    let mut p = Vec::new();
    // Until just before the front, reflected at the matched end, could return (it does not: Γ = 0).
    while sim.state().t < 0.25 {
        sim.step().unwrap();
        p.push((sim.state().t, sim.sample(&probe).0 / DYN_CM2_PER_MMHG - 5.0));
    }
    let plateau = p.iter().filter(|(t, _)| (0.22..0.25).contains(t)).map(|x| x.1).sum::<f64>()
        / p.iter().filter(|(t, _)| (0.22..0.25).contains(t)).count() as f64;
    let peak = p.iter().map(|x| x.1).fold(f64::MIN, f64::max);
    (peak - plateau) / plateau
}

#[test]
fn damping_removes_the_ringing_of_a_step_wave() {
    // Thesis Figure 3.17: behind a sharp front the undamped scheme rings (Gibbs-like overshoot, growing as the grid
    // is refined: 13 % at dx = 1 cm, 18 % at 0.5 cm); Zielke friction and the viscoelastic wall remove it.
    let creep = Wall::Viscoelastic(crate::kernels::creep::CreepParameters::thesis());
    let undamped = step_overshoot(Friction::Poiseuille, Wall::Elastic, 0.5);
    let damped = step_overshoot(Friction::Zielke, creep, 0.5);
    let friction_only = step_overshoot(Friction::Zielke, Wall::Elastic, 0.5);
    let wall_only = step_overshoot(Friction::Poiseuille, creep, 0.5);
    assert!(undamped > 0.10, "the undamped scheme should ring: overshoot {undamped:.3}");
    for (what, o) in [("both", damped), ("friction", friction_only), ("wall", wall_only)] {
        assert!(o < 0.02, "{what}: overshoot {o:.4} of the step");
    }
}

#[test]
fn reduced_model_matches_the_full_model_given_its_filling() {
    // Section 4.3: the ventricle filled to EDV at each beat's start, the arteries draining to a constant CVP.
    // Given the full model's own EDV and mean venous pressure, pressures and flows agree closely; what remains is
    // the venous pressure's swing over the beat and the mitral filling that runs into isovolumic contraction,
    // both absent from the reduced model.
    let net = standard_case();
    let probes = site_probes(&net);
    let StandardRun { hemodynamics: hf, period_s: period, .. } = standard_steady_state();
    let period = *period;
    let mut params = Parameters::nominal(&net);
    params.set("pv", hf.mean_venous_pressure_mmhg).unwrap();
    let options = SolverOptions { circulation: Circulation::Reduced { edv_ml: hf.lv_edv_ml }, ..Default::default() };
    let mut reduced = Solver::new(Model::new(&net, &params, options));
    let rr = reduced.run(&probes, &mut ()).unwrap();
    assert!(rr.converged);
    assert!(rr.volume_drift_ml.abs() < 1e-6, "reduced-model accounting: drift {}", rr.volume_drift_ml);
    let hr = crate::analysis::hemodynamics::summarize(&rr.recording, period);
    assert!((hr.cardiac_output_l_min / hf.cardiac_output_l_min - 1.0).abs() < 0.01);
    for ((name, a), (_, b)) in hf.sites.iter().zip(&hr.sites) {
        for (what, x, y) in [
            ("systolic", a.systolic_mmhg, b.systolic_mmhg),
            ("diastolic", a.diastolic_mmhg, b.diastolic_mmhg),
            ("mean", a.mean_mmhg, b.mean_mmhg),
        ] {
            assert!((x - y).abs() < 1.0, "{name} {what}: full {x:.2}, reduced {y:.2} mmHg");
        }
    }
}

/// Slow tier (about 35 s: two runs of eight beats); `.ci/run` runs it once with `--ignored`.
#[test]
#[ignore = "slow tier: run by .ci/run (cargo test --workspace --lib -- --ignored)"]
fn baroreflex_defends_pressure_in_the_distributed_model() {
    // Peripheral resistance lowered by 30 %: with the reflex closed on the carotid site (set point 100 mmHg) the
    // heart speeds up and the mean pressure falls less than without it. (Timing and each limb's delay are tested
    // on the lumped model, which runs the same reflex.)
    let net = standard_case();
    let probes = site_probes(&net);
    let carotid = probes.iter().find(|p| p.name == "carotid").unwrap().clone();
    let mut params = Parameters::nominal(&net);
    params.set("svr_scale", 0.7).unwrap();
    let run = |reflex: bool| {
        let options = SolverOptions {
            min_beats: 8,
            max_beats: 8,
            steady_tolerance: 0.0,
            baroreflex: reflex.then(|| (baroreflex::BaroreflexParams::davis(100.0), carotid.clone())),
            ..Default::default()
        };
        let mut sim = Solver::new(Model::new(&net, &params, options));
        let r = sim.run(&probes, &mut ()).unwrap();
        assert!(r.volume_drift_ml.abs() < 1e-6, "drift {} ml", r.volume_drift_ml);
        crate::analysis::hemodynamics::summarize(&r.recording, r.recording.period_s)
    };
    let (open, closed) = (run(false), run(true));
    let map = |h: &crate::analysis::hemodynamics::Hemodynamics| h.sites[0].1.mean_mmhg;
    assert!(
        closed.heart_rate_bpm > open.heart_rate_bpm + 2.0,
        "HR {} vs {}",
        closed.heart_rate_bpm,
        open.heart_rate_bpm
    );
    assert!(map(&closed) > map(&open) + 3.0, "MAP {} with the reflex, {} without", map(&closed), map(&open));
    assert!(map(&closed) < 100.0, "the reflex only partly restores pressure: {}", map(&closed));
}

/// The analysis a physiologist reads off the standard case, against the thesis's Section 3.2.3 (Figures 3.23–3.25:
/// the input impedance falls from the peripheral resistance at 0 Hz to a minimum between 2 and 6 Hz, with a
/// negative phase at the lowest harmonics) and Section 3.2.2 (wave separation, Figures 3.21–3.22).
#[test]
fn input_impedance_and_wave_separation_at_the_aortic_root() {
    let StandardRun { result: r, hemodynamics: h, .. } = standard_steady_state();
    assert!(r.converged);
    let rec = &r.recording;
    let root = rec.trace("aortic root").unwrap();
    let (p, q) = (&root.pressure_mmhg, &root.flow_ml_s);
    let dt = rec.time_s[1] - rec.time_s[0];
    // Three copies of the periodic beat, analysed over whole beats.
    let tile = |x: &[f64]| -> Vec<f64> { x.iter().chain(x).chain(x).copied().collect() };
    let (p3, q3) = (tile(p), tile(q));
    let spectrum = crate::analysis::impedance::input_impedance(&p3, &q3, dt, 3, 10).unwrap();
    let site = &h.sites.iter().find(|(n, _)| n == "aortic root").unwrap().1;
    let z0 = spectrum.harmonics[0].modulus;
    let expected = site.mean_mmhg / site.mean_flow_ml_s;
    assert!((z0 / expected - 1.0).abs() < 0.02, "Z(0) = {z0:.4} PRU, mean P / mean Q = {expected:.4} PRU");
    // The minimum of |Z| over the harmonics lies between 2 and 6 Hz, well below Z(0).
    let min = spectrum.harmonics[1..].iter().min_by(|a, b| a.modulus.total_cmp(&b.modulus)).unwrap();
    assert!((2.0..=6.0).contains(&min.frequency_hz), "minimum |Z| at {:.2} Hz", min.frequency_hz);
    assert!(min.modulus < 0.2 * z0, "minimum |Z| {:.4} against Z(0) {z0:.4} PRU", min.modulus);
    // Negative phase below about 2 Hz (the first harmonic, 1.2 Hz).
    let first = &spectrum.harmonics[1];
    assert!(
        first.frequency_hz < 2.0 && first.phase_rad < 0.0,
        "phase {:.1}° at {:.2} Hz",
        first.phase_rad.to_degrees(),
        first.frequency_hz
    );
    // Wave separation: forward and backward waves add up to the measured ones, and a backward (reflected) wave
    // of a physiological size returns.
    let sep =
        crate::analysis::separation::separate(&p3, &q3, dt, &crate::analysis::separation::SeparationOptions::default())
            .unwrap();
    for k in 0..p3.len() {
        assert!((sep.p_forward[k] + sep.p_backward[k] - p3[k]).abs() < 1e-9);
    }
    assert!((0.1..=0.9).contains(&sep.reflection_magnitude), "reflection magnitude {}", sep.reflection_magnitude);
    eprintln!(
        "Z(0) {z0:.4} PRU, min |Z| {:.4} PRU at {:.2} Hz, phase at {:.2} Hz {:.1}°, Z0 {:.4} PRU, Γ {:.3}",
        min.modulus,
        min.frequency_hz,
        first.frequency_hz,
        first.phase_rad.to_degrees(),
        sep.z0,
        sep.reflection_magnitude
    );
}

#[test]
fn multirate_subcycles_the_short_segments_and_matches_single_rate_stepping() {
    // The standard case's two 0.5 cm segments (anterior tibial, element 7; coeliac, element 21) would set the
    // whole tree's step; with them subcycled the tree steps about 3.6 times less often. Same beats from the same
    // state, single- and multirate: the site pressures agree to within a fraction of a mmHg, and blood is
    // conserved to round-off either way.
    let net = standard_case();
    let options = SolverOptions { min_beats: 3, max_beats: 3, ..SolverOptions::default() };
    let mut multi = standard_simulation(options.clone());
    let ids: Vec<u32> = multi.fast_segments().iter().map(|&s| multi.model().segments[s].id).collect();
    assert_eq!(ids, [7, 21], "the fast segments");
    let mut single = standard_simulation(SolverOptions { multirate: false, ..options });
    assert!(single.fast_segments().is_empty());
    let (rm, rs) = (multi.run(&site_probes(&net), &mut ()).unwrap(), single.run(&site_probes(&net), &mut ()).unwrap());
    let ratio = rs.steps as f64 / rm.steps as f64;
    assert!(ratio > 3.0, "multirate takes {} steps, single-rate {}", rm.steps, rs.steps);
    for (a, b) in rm.recording.traces.iter().zip(&rs.recording.traces) {
        let (pa, pb) = (&a.pressure_mmhg, &b.pressure_mmhg);
        assert_eq!(pa.len(), pb.len());
        let worst = pa.iter().zip(pb).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(worst < 0.5, "{}: the waveforms differ by up to {worst:.3} mmHg", a.name);
    }
    for r in [&rm, &rs] {
        assert!(r.volume_drift_ml.abs() < 1e-6, "volume drift {} ml", r.volume_drift_ml);
    }
}

#[test]
fn fast_segments_are_chosen_by_cost_and_never_include_the_root() {
    use super::multirate::choose_fast_segments;
    let sim = standard_simulation(SolverOptions::default());
    let m = sim.model();
    let n = m.segments.len();
    // Equal limits: nothing to gain, single rate.
    assert!(choose_fast_segments(m, &vec![1e-3; n]).is_empty());
    // One segment 10 times stiffer than the rest: it alone is fast.
    let mut limits = vec![1e-3; n];
    limits[5] = 1e-4;
    assert_eq!(choose_fast_segments(m, &limits), [5]);
    // The root's segment stiffest: it would have to substep the heart, so no segment is fast.
    let mut limits = vec![1e-3; n];
    limits[m.heart.segment] = 1e-4;
    assert!(choose_fast_segments(m, &limits).is_empty());
    // A non-finite limit: single rate.
    limits[m.heart.segment] = f64::NAN;
    assert!(choose_fast_segments(m, &limits).is_empty());
}

#[test]
fn a_warm_start_keeps_the_blood_volume_and_reaches_the_same_periodic_state_sooner() {
    // The closed circulation started with its blood distributed as the 0-D model's periodic state: the same
    // blood volume as the uniform start at 90 mmHg, fewer beats, and the same periodic state.
    use crate::lumped::{LumpedModel, LumpedOptions};
    let net = standard_case();
    let params = Parameters::nominal(&net);
    let mut lumped = LumpedModel::new(&net, &params).unwrap();
    assert!(lumped.run_to_steady_state(&LumpedOptions::default()).unwrap().converged);
    let warm = lumped.beat_start_state().expect("a closed circulation");
    let cold = standard_steady_state();
    let options = SolverOptions { warm_start: Some(warm), ..SolverOptions::default() };
    let mut sim = Solver::new(Model::new(&net, &params, options));
    let uniform = standard_simulation(SolverOptions::default());
    assert!(
        (sim.blood_volume() - uniform.blood_volume()).abs() < 1e-9 * uniform.blood_volume(),
        "warm {} ml, uniform {} ml",
        sim.blood_volume(),
        uniform.blood_volume()
    );
    let r = sim.run(&site_probes(&net), &mut ()).unwrap();
    assert!(r.converged && r.beats < cold.result.beats, "{} beats warm, {} cold", r.beats, cold.result.beats);
    assert!(r.volume_drift_ml.abs() < 1e-6);
    // The cold run stops at 0.5 % of pulse pressure beat to beat, still settling by about as much again: the two
    // agree to that.
    for (a, b) in r.recording.traces.iter().zip(&cold.result.recording.traces) {
        let worst = a.pressure_mmhg.iter().zip(&b.pressure_mmhg).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(worst < 1.0, "{}: {worst:.3} mmHg apart", a.name);
    }
}

#[test]
fn two_threads_give_the_one_thread_result_exactly() {
    // Each segment and junction is computed by the same arithmetic whichever thread runs it, so a two-thread run
    // reproduces the one-thread run bit for bit, conservation included.
    let net = standard_case();
    let options = SolverOptions { min_beats: 1, max_beats: 1, ..SolverOptions::default() };
    let mut one = standard_simulation(options.clone());
    let mut two = standard_simulation(SolverOptions { threads: 2, ..options });
    let (r1, r2) = (one.run(&site_probes(&net), &mut ()).unwrap(), two.run(&site_probes(&net), &mut ()).unwrap());
    assert_eq!(r1.steps, r2.steps);
    for (a, b) in r1.recording.traces.iter().zip(&r2.recording.traces) {
        assert_eq!(a.pressure_mmhg, b.pressure_mmhg, "{}", a.name);
        assert_eq!(a.flow_ml_s, b.flow_ml_s, "{}", a.name);
    }
    assert_eq!(one.state().terminal_charge, two.state().terminal_charge);
    assert!(r2.volume_drift_ml.abs() < 1e-6);
}

#[test]
fn the_inlet_interpolation_is_a_description_option() {
    use crate::solver::Interpolation;
    let base = || {
        let mut d = wave_network(&[(50.0, 1.0, 500.0)], 0.0, 0.5).description().clone();
        d.heart = None;
        d.lumped_loop = None;
        d
    };
    // Linear is the default and is not written, so existing descriptions serialize as before.
    let mut d = base();
    d.inlet = Some(flow_inlet(vec![0.0, 0.25, 0.5, 0.75], vec![1.0, 5.0, 2.0, 1.0], 1.0));
    let text = toml::to_string(d.inlet.as_ref().unwrap()).unwrap();
    assert!(!text.contains("interpolation"), "{text}");
    // The others are written and read back by name, and the model's inflow follows them.
    for (how, name) in [(Interpolation::Spline, "spline"), (Interpolation::Fourier, "fourier")] {
        d.inlet.as_mut().unwrap().interpolation = how;
        let text = toml::to_string(d.inlet.as_ref().unwrap()).unwrap();
        assert!(text.contains(&format!("interpolation = \"{name}\"")), "{text}");
        let back: crate::network::InletDescription = toml::from_str(&text).unwrap();
        assert_eq!(back.interpolation, how);
        let net = Network::new(d.clone()).unwrap();
        let model = Model::new(&net, &Parameters::nominal(&net), wave_options());
        let crate::solver::Inlet::Flow(w) = &model.inlet else { panic!("a prescribed inflow") };
        assert_eq!(w.interpolation, how);
        assert!((w.at(0.25) - 5.0).abs() < 1e-12 && w.at(0.3) != 5.0 + (2.0 - 5.0) * 0.2);
    }
    // Fourier needs evenly spaced samples: validation says so.
    let mut d = base();
    let mut inlet = flow_inlet(vec![0.0, 0.3, 0.5, 0.75], vec![1.0, 5.0, 2.0, 1.0], 1.0);
    inlet.interpolation = Interpolation::Fourier;
    d.inlet = Some(inlet);
    let e = Network::new(d).unwrap_err().to_string();
    assert!(e.contains("evenly spaced"), "{e}");
}
