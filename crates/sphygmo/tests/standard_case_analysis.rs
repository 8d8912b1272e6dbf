//! The analysis a physiologist reads off the standard case, against the thesis's Section 3.2.3 (Figures 3.23–3.25:
//! the input impedance falls from the peripheral resistance at 0 Hz to a minimum between 2 and 6 Hz, with a
//! negative phase at the lowest harmonics) and Section 3.2.2 (wave separation, Figures 3.21–3.22).

use sphygmo::analysis::hemodynamics::summarize;
use sphygmo::analysis::impedance::input_impedance;
use sphygmo::analysis::separation::{separate, SeparationOptions};
use sphygmo::network::standard_case;
use sphygmo::solver::{Model, Parameters, Probe, Solver, SolverOptions};

#[test]
fn input_impedance_and_wave_separation_at_the_aortic_root() {
    let net = standard_case();
    let params = Parameters::nominal(&net);
    let mut sim = Solver::new(Model::new(&net, &params, SolverOptions::default()));
    let (s, pos) = net.site_location("aortic root").unwrap();
    let probe = Probe { name: "aortic root".into(), segment: s, position: pos };
    let r = sim.run(&[probe], &mut ()).unwrap();
    assert!(r.converged);
    let period = sim.model().heart.period;
    let rec = &r.recording;
    let (p, q) = (&rec.traces[0].pressure_mmhg, &rec.traces[0].flow_ml_s);
    let dt = rec.time_s[1] - rec.time_s[0];
    // Three copies of the periodic beat, analysed over whole beats.
    let tile = |x: &[f64]| -> Vec<f64> { x.iter().chain(x).chain(x).copied().collect() };
    let (p3, q3) = (tile(p), tile(q));
    let spectrum = input_impedance(&p3, &q3, dt, 3, 10).unwrap();
    let h = summarize(rec, period);
    let site = &h.sites[0].1;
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
    let sep = separate(&p3, &q3, dt, &SeparationOptions::default()).unwrap();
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
