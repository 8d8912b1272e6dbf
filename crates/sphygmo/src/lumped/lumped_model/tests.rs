//! Lumped-model tests: conservation, the periodic steady state, the windkessel's mass balance, step-size
//! convergence, agreement with the distributed model, and the baroreflex's response to a fall in resistance.

use super::*;
use crate::lumped::baroreflex::BaroreflexParams;
use crate::network::standard_case;

fn nominal() -> (Network, Parameters) {
    let net = standard_case();
    let params = Parameters::nominal(&net);
    (net, params)
}

fn mean(x: &[f64]) -> f64 {
    x[1..].iter().sum::<f64>() / (x.len() - 1) as f64
}

#[test]
fn closed_circulation_conserves_blood_volume_to_round_off() {
    let (net, params) = nominal();
    for (hr, svr) in [(72.0, 1.0), (110.0, 0.5), (45.0, 2.0)] {
        let mut p = params.clone();
        p.hr_bpm = hr;
        p.svr_scale = svr;
        let mut m = LumpedModel::new(&net, &p).unwrap();
        let v0 = m.blood_volume_ml();
        let opts = LumpedOptions { min_beats: 40, max_beats: 40, ..Default::default() };
        let r = m.run_to_steady_state(&opts).unwrap();
        assert_eq!(r.beats, 40);
        // 40 beats of ~2000 RK4 steps each; the volume moves between compartments by hundreds of ml per beat.
        assert!(r.volume_drift_ml.abs() < 1e-9 * v0, "HR {hr}, SVR ×{svr}: drift {} ml of {v0} ml", r.volume_drift_ml);
        assert!((m.blood_volume_ml() - v0 - r.volume_drift_ml).abs() < 1e-12 * v0);
    }
}

#[test]
fn reduced_circulation_balances_the_windkessel_and_its_secant_finds_the_plain_iterations_fixed_point() {
    let (net, mut params) = nominal();
    params.pv_mmhg = 10.0;
    params.svr_scale = 1.4;
    let fast =
        LumpedModel::reduced(&net, &params, 100.0).unwrap().run_to_steady_state(&LumpedOptions::default()).unwrap();
    let slow_opts = LumpedOptions { accelerate: false, steady_tolerance: 1e-9, ..Default::default() };
    let slow = LumpedModel::reduced(&net, &params, 100.0).unwrap().run_to_steady_state(&slow_opts).unwrap();
    assert!(fast.converged && slow.converged);
    assert!(fast.beats < 10 && slow.beats > 2 * fast.beats, "secant {} beats, plain {}", fast.beats, slow.beats);
    for (a, b) in [
        (fast.summary.map_mmhg, slow.summary.map_mmhg),
        (fast.summary.cardiac_output_ml_s, slow.summary.cardiac_output_ml_s),
    ] {
        assert!((a / b - 1.0).abs() < 1e-6, "secant {a}, plain iteration {b}");
    }
    // Periodic steady state: what the ventricle ejects leaves through R, mean(P_a) = CVP + R·CO, and the root adds
    // Z_c·Q, so MAP = CVP + (R + Z_c)·CO.
    let m = LumpedModel::reduced(&net, &params, 100.0).unwrap();
    let (zc, r, _) = m.windkessel();
    let s = &fast.summary;
    let pa = mean(&fast.beat.arterial_pressure_mmhg);
    assert!((pa - (10.0 + r * s.cardiac_output_ml_s)).abs() < 1e-3 * pa, "mean Pa {pa} vs CVP + R·CO");
    assert!((s.map_mmhg - (10.0 + (r + zc) * s.cardiac_output_ml_s)).abs() < 2e-3 * s.map_mmhg, "{s:?}");
    // The ventricle started at EDV and ejected at most what it had above V0.
    assert_eq!(s.edv_ml, 100.0);
    assert!(s.stroke_volume_ml > 0.0 && s.stroke_volume_ml < 100.0 - params.lv_v0_ml);
    assert!((s.stroke_volume_ml - (s.edv_ml - s.esv_ml)).abs() < 0.05 * s.stroke_volume_ml);
}

#[test]
fn halving_the_step_changes_pressure_and_output_by_less_than_a_tenth_of_a_percent() {
    let (net, mut params) = nominal();
    params.elv_max_mmhg_ml = 15000.0 / 1333.22;
    params.hr_bpm = 110.0;
    for circulation in [Circulation::Closed, Circulation::Reduced { edv_ml: 120.0 }] {
        let run = |step: f64| {
            let mut m = match circulation {
                Circulation::Closed => LumpedModel::new(&net, &params).unwrap(),
                Circulation::Reduced { edv_ml } => LumpedModel::reduced(&net, &params, edv_ml).unwrap(),
            };
            m.run_to_steady_state(&LumpedOptions { max_step_s: step, ..Default::default() }).unwrap().summary
        };
        let (a, b) = (run(5e-4), run(2.5e-4));
        for (x, y, what) in [
            (a.map_mmhg, b.map_mmhg, "MAP"),
            (a.cardiac_output_ml_s, b.cardiac_output_ml_s, "CO"),
            (a.systolic_mmhg, b.systolic_mmhg, "systolic"),
        ] {
            assert!((x / y - 1.0).abs() < 1e-3, "{circulation:?} {what}: {x} at 0.5 ms, {y} at 0.25 ms");
        }
    }
}

#[test]
fn bad_inputs_are_refused_clearly() {
    let (net, params) = nominal();
    let e = LumpedModel::reduced(&net, &params, 10.0).unwrap_err().to_string();
    assert!(e.contains("10 ml") && e.contains("15 ml"), "{e}");
    let mut m = LumpedModel::new(&net, &params).unwrap();
    let e = m.run_to_steady_state(&LumpedOptions { max_step_s: 0.0, ..Default::default() }).unwrap_err();
    assert!(e.to_string().contains("max_step_s"), "{e}");
    let e = m.run_transient(10.0, 5e-4, &[SvrStep { time_s: 1.0, factor: -1.0 }], None, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("factor"), "{e}");
}

/// The screening model against the distributed one on the standard case: mean aortic root pressure and cardiac
/// output within 10 %. (The distributed run takes about 3 s here.)
#[test]
fn lumped_matches_the_distributed_standard_case() {
    let (net, params) = nominal();
    let lumped = LumpedModel::new(&net, &params).unwrap().run_to_steady_state(&LumpedOptions::default()).unwrap();
    assert!(lumped.converged);
    // The distributed model's own steady state, shared with the solver's tests; its first site is the aortic root.
    let standard = crate::solver::tests::standard_steady_state();
    assert!(standard.result.converged);
    let h = &standard.hemodynamics;
    assert_eq!(h.sites[0].0, "aortic root");
    let map_d = h.sites[0].1.mean_mmhg;
    let (map_l, co_l, co_d) = (lumped.summary.map_mmhg, lumped.summary.cardiac_output_l_min, h.cardiac_output_l_min);
    eprintln!(
        "MAP lumped {map_l:.2} distributed {map_d:.2} mmHg ({:+.2} %); CO lumped {co_l:.3} distributed {co_d:.3} L/min \
         ({:+.2} %); EDV {:.1}/{:.1} ml, ESV {:.1}/{:.1} ml",
        100.0 * (map_l / map_d - 1.0),
        100.0 * (co_l / co_d - 1.0),
        lumped.summary.edv_ml,
        h.lv_edv_ml,
        lumped.summary.esv_ml,
        h.lv_esv_ml
    );
    assert!((map_l / map_d - 1.0).abs() < 0.10, "MAP lumped {map_l}, distributed {map_d}");
    assert!((co_l / co_d - 1.0).abs() < 0.10, "CO lumped {co_l}, distributed {co_d}");
}

/// A 30 % fall of the peripheral resistance with the baroreflex on: heart rate and contractility rise and the
/// resistance partly recovers, each after its limb's delay, and the mean pressure returns toward its set point.
#[test]
fn baroreflex_answers_a_fall_in_resistance_with_its_delays() {
    let (net, params) = nominal();
    let mut m = LumpedModel::new(&net, &params).unwrap();
    let tight = LumpedOptions { steady_tolerance: 1e-11, max_beats: 2000, ..Default::default() };
    let steady = m.run_to_steady_state(&tight).unwrap();
    assert!(steady.converged, "{} beats, change {}", steady.beats, steady.last_change);
    let base = steady.summary;
    let r0 = base.svr_pru;
    let step = [SvrStep { time_s: 5.0, factor: 0.7 }];
    let mut open_loop = m.clone();
    let mut reflex = Baroreflex::new(BaroreflexParams::davis(base.map_mmhg), m.reflex_baseline()).unwrap();
    let beats = m.run_transient(70.0, 5e-4, &step, Some(&mut reflex), &mut |_| {}).unwrap();
    let open = open_loop.run_transient(70.0, 5e-4, &step, None, &mut |_| {}).unwrap();
    let t_step = beats.iter().find(|b| b.start_s >= 5.0 - 1e-9).unwrap().start_s;
    let at = |t: f64| beats.iter().rev().find(|b| b.start_s <= t_step + t).unwrap();
    // Started from a tightly converged steady state at its own set point, nothing moves (beyond a millionth)
    // before each limb's delay.
    for b in &beats {
        let since = b.start_s - t_step;
        if since < 0.59 {
            assert!((b.heart_rate_bpm - base.heart_rate_bpm).abs() < 1e-6, "HR moved {since:.2} s after the step");
        }
        if since < 2.5 {
            assert!((b.elv_max_mmhg_ml - base.elv_max_mmhg_ml).abs() < 1e-6, "Elv moved {since:.2} s after the step");
            let nominal = if since < 0.0 { r0 } else { 0.7 * r0 };
            assert!((b.svr_pru - nominal).abs() < 1e-6 * r0, "SVR moved {since:.2} s after the step");
        }
    }
    // The parasympathetic limb acts within a second or two, before any sympathetic effect.
    assert!(at(2.4).heart_rate_bpm > base.heart_rate_bpm + 1.0, "HR {} at 2.4 s", at(2.4).heart_rate_bpm);
    // Sympathetic effects build over seconds.
    assert!(at(5.0).elv_max_mmhg_ml < at(15.0).elv_max_mmhg_ml && at(15.0).elv_max_mmhg_ml > base.elv_max_mmhg_ml);
    assert!(at(5.0).svr_pru < at(20.0).svr_pru && at(20.0).svr_pru < at(40.0).svr_pru);
    let end = beats.last().unwrap();
    assert!(end.heart_rate_bpm > base.heart_rate_bpm + 5.0 && end.elv_max_mmhg_ml > 1.05 * base.elv_max_mmhg_ml);
    // Partial recovery: above the stepped 0.7·R0 by more than 2 % of R0, still below R0.
    assert!(end.svr_pru > 0.72 * r0 && end.svr_pru < r0, "SVR {} of {r0}", end.svr_pru);
    let lowest = beats.iter().map(|b| b.map_mmhg).fold(f64::INFINITY, f64::min);
    let set = base.map_mmhg;
    assert!((set - end.map_mmhg) < 0.6 * (set - lowest), "MAP set {set}, lowest {lowest}, end {}", end.map_mmhg);
    assert!(end.map_mmhg > open.last().unwrap().map_mmhg + 5.0, "the reflex must hold the pressure up");
    for t in [-1.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 30.0, 60.0] {
        let b = at(t);
        eprintln!(
            "t{t:+5.1} s: HR {:6.1} bpm  Elv {:5.2} mmHg/ml  SVR {:.3} PRU  MAP {:6.1} mmHg  CO {:.2} L/min",
            b.heart_rate_bpm, b.elv_max_mmhg_ml, b.svr_pru, b.map_mmhg, b.cardiac_output_l_min
        );
    }
}
