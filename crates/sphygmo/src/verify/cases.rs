//! The verification cases and the small networks they run on.

use super::CaseResult;
use crate::analytic::womersley::womersley_factor;
use crate::network::{
    standard_case, standard_case_description, Daughter, InletDescription, InletKind, Junction, Network,
    NetworkDescription, Segment, Site, Terminal,
};
use crate::solver::{Friction, Model, Parameters, PeriodicWaveform, Probe, Solver, SolverError, SolverOptions, Wall};
use crate::units::{mmhg_to_dyn_cm2, DYN_CM2_PER_MMHG};
use num_complex::Complex64;

/// One tube of a verification network: length (cm), proximal and distal area (cm²), and either a uniform wave
/// speed (cm/s) or a Young's modulus (dyn/cm², with the standard case's wall-thickness law).
#[derive(Debug, Clone, Copy)]
pub struct Tube {
    pub length_cm: f64,
    pub proximal_area_cm2: f64,
    pub distal_area_cm2: f64,
    pub wave_speed_cm_s: Option<f64>,
    pub young_modulus_dyn_cm2: Option<f64>,
}

impl Tube {
    pub fn uniform(length_cm: f64, area_cm2: f64, wave_speed_cm_s: f64) -> Tube {
        Tube {
            length_cm,
            proximal_area_cm2: area_cm2,
            distal_area_cm2: area_cm2,
            wave_speed_cm_s: Some(wave_speed_cm_s),
            young_modulus_dyn_cm2: None,
        }
    }
}

/// How the leaves of a verification network end.
#[derive(Debug, Clone, Copy)]
pub struct Outlet {
    /// Rs as a multiple of the leaf's matched Z0 (0: non-reflecting).
    pub rs_over_z0: f64,
    /// Rs·Cs (s); a negligible compliance if 0.
    pub time_constant_s: f64,
    /// Open end: Z0 = 0 and Rs ≈ 0, the pressure held at its rest value (total, inverted reflection).
    pub open: bool,
}

pub const MATCHED: Outlet = Outlet { rs_over_z0: 0.0, time_constant_s: 0.0, open: false };
pub const OPEN: Outlet = Outlet { rs_over_z0: 0.0, time_constant_s: 0.0, open: true };

/// A network of tubes at rest at 5 mmHg (their reference pressure), blood of viscosity `viscosity_poise`: tube 1 is
/// the root; the others, if any, its daughters through one lossless junction (Kc = 1, no Pedley loss, no entry
/// lengths). Every leaf ends in a terminal with a matched Z0 and the given Rs, Cs.
pub fn tube_network(tubes: &[Tube], outlet: Outlet, dx_cm: f64, viscosity_poise: f64) -> Network {
    let mut d: NetworkDescription = standard_case_description();
    d.name = "verification tubes".into();
    d.reference.pressure_mmhg = 5.0;
    d.reference.venous_pressure_mmhg = 4.0;
    d.lumped_loop.as_mut().expect("the standard case has a loop").initial_venous_pressure_mmhg = 5.0;
    d.blood.viscosity_poise = viscosity_poise;
    d.grid.target_dx_cm = dx_cm;
    d.sites = vec![Site { name: "middle".into(), segment: 1, fraction: 0.5 }];
    d.segments = tubes
        .iter()
        .enumerate()
        .map(|(k, t)| Segment {
            id: k as u32 + 1,
            name: format!("tube {}", k + 1),
            length_cm: t.length_cm,
            proximal_area_cm2: t.proximal_area_cm2,
            distal_area_cm2: t.distal_area_cm2,
            young_modulus_dyn_cm2: t.young_modulus_dyn_cm2,
            wave_speed_cm_s: t.wave_speed_cm_s,
            murray_k_per_s: 0.0,
            mirrored: false,
            tube_law: Default::default(),
            wall_thickness_cm: None,
            thickness_law: None,
            taper: Default::default(),
            grid_intervals: None,
            lesions: Vec::new(),
        })
        .collect();
    d.junctions = if tubes.len() > 1 {
        vec![Junction {
            id: 1,
            parent: 1,
            parent_entry_length_cm: 0.0,
            daughters: (2..=tubes.len() as u32)
                .map(|id| Daughter { segment: id, contraction: 1.0, entry_length_cm: 0.0, pedley_c: 0.0 })
                .collect(),
            stenosis: None,
        }]
    } else {
        vec![]
    };
    let leaves: Vec<usize> = if tubes.len() > 1 { (1..tubes.len()).collect() } else { vec![0] };
    // Z0 of a leaf: ρc0/A0 at its distal end; derive it from a first pass.
    let first = Network::new(NetworkDescription { terminals: placeholder_terminals(&leaves), ..d.clone() })
        .expect("verification networks are valid");
    d.terminals = leaves
        .iter()
        .map(|&k| {
            let g = &first.geometry()[k];
            let last = g.nodes() - 1;
            let z0_pru = d.blood.density_g_cm3 * g.c0_cm_s[last] / g.area0_cm2[last] / DYN_CM2_PER_MMHG;
            let rs = (outlet.rs_over_z0 * z0_pru).max(1e-9);
            Terminal {
                segment: k as u32 + 1,
                resistance_pru: Some(rs),
                time_constant_s: (outlet.time_constant_s > 0.0).then_some(outlet.time_constant_s),
                compliance_ml_mmhg: (outlet.time_constant_s <= 0.0).then_some(1e-9),
                characteristic_impedance_pru: outlet.open.then_some(0.0),
                reflection_coefficient: None,
                splanchnic: false,
            }
        })
        .collect();
    d.heart.as_mut().expect("the standard case has a heart").segment = 1;
    d.sites = vec![Site { name: "middle".into(), segment: 1, fraction: 0.5 }];
    Network::new(d).expect("verification networks are valid")
}

fn placeholder_terminals(leaves: &[usize]) -> Vec<Terminal> {
    leaves
        .iter()
        .map(|&k| Terminal {
            segment: k as u32 + 1,
            resistance_pru: Some(1.0),
            time_constant_s: None,
            compliance_ml_mmhg: Some(1e-9),
            characteristic_impedance_pru: None,
            reflection_coefficient: None,
            splanchnic: false,
        })
        .collect()
}

/// Elastic walls, Poiseuille friction, at rest at 5 mmHg: the model the linear-wave oracles are for.
pub fn wave_options() -> SolverOptions {
    SolverOptions {
        initial_pressure_mmhg: 5.0,
        cfl: 0.9,
        friction: Friction::Poiseuille,
        wall: Wall::Elastic,
        ..Default::default()
    }
}

/// A Gaussian flow pulse of `amplitude` ml/s, peak at `t0`, width `w` (s), in a 4 s period, sampled every 0.1 ms.
pub fn pulse(amplitude: f64, t0: f64, w: f64) -> PeriodicWaveform {
    let times: Vec<f64> = (0..40000).map(|k| k as f64 * 1e-4).collect();
    let values = times.iter().map(|&t| amplitude * (-((t - t0) / w).powi(2)).exp()).collect();
    PeriodicWaveform::new(4.0, times, values).expect("valid samples")
}

/// A smoothed step of flow: 0 until `t0`, rising linearly to `amplitude` ml/s over `rise` s, then held.
pub fn step(amplitude: f64, t0: f64, rise: f64) -> PeriodicWaveform {
    let times: Vec<f64> = (0..40000).map(|k| k as f64 * 1e-4).collect();
    let values = times.iter().map(|&t| amplitude * ((t - t0) / rise).clamp(0.0, 1.0)).collect();
    PeriodicWaveform::new(4.0, times, values).expect("valid samples")
}

/// Pressure above 5 mmHg (mmHg) at each probe, sampled every step until `t_end`, with `inflow` at the root.
pub fn pressure_histories(
    net: &Network,
    options: SolverOptions,
    inflow: PeriodicWaveform,
    probes: &[Probe],
    t_end: f64,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), SolverError> {
    let params = Parameters::nominal(net);
    let model = Model::new(net, &params, options).with_prescribed_inflow(inflow);
    let mut sim = Solver::new(model);
    let mut t = Vec::new();
    let mut out = vec![Vec::new(); probes.len()];
    while sim.state().t < t_end {
        sim.step()?;
        t.push(sim.state().t);
        for (o, p) in out.iter_mut().zip(probes) {
            o.push(sim.sample(p).0 / DYN_CM2_PER_MMHG - 5.0);
        }
    }
    Ok((t, out))
}

/// The largest-magnitude value of `x` for t in [t0, t1].
pub fn peak_in(t: &[f64], x: &[f64], t0: f64, t1: f64) -> f64 {
    t.iter().zip(x).filter(|(s, _)| **s >= t0 && **s <= t1).map(|(_, &v)| v).fold(0.0, |m, v| {
        if v.abs() > m.abs() {
            v
        } else {
            m
        }
    })
}

fn probe_at(segment: usize, x_cm: f64, dx_cm: f64) -> Probe {
    Probe { name: format!("x = {x_cm} cm"), segment, position: x_cm / dx_cm }
}

fn failed(case: &str, quantity: &str, expected: f64, tolerance: f64) -> CaseResult {
    CaseResult::new(case, quantity, expected, f64::NAN, tolerance)
}

/// Green's law (Section 3.2.2): a 1 mmHg step into the thesis's undamped aorta-like taper, 6.04 → 5.56 cm² and
/// c0 466.3 → 468.0 cm/s (E = 4e6 dyn/cm² with the wall-thickness law) over 9 cm, continued by uniform matched tubes
/// so that nothing reflects back in time. The pressure jump at the distal end over that at the proximal end is
/// (Y(L)/Y(0))^(−1/2) = 1.044 and the front's delay ∫dx/c = 0.0193 s. The thesis's own model gave 1.049.
pub fn greens_law() -> Vec<CaseResult> {
    let case = "Green's law, tapered tube (3.2.2)";
    let dx = 0.02;
    let net = tube_network(
        &[Tube {
            length_cm: 9.0,
            proximal_area_cm2: 6.04,
            distal_area_cm2: 5.56,
            wave_speed_cm_s: None,
            young_modulus_dyn_cm2: Some(4.0e6),
        }],
        MATCHED,
        dx,
        1e-6,
    );
    let g = &net.geometry()[0];
    let c_prox = g.c0_cm_s[0];
    let rho = net.description().blood.density_g_cm3;
    let y = |a: f64, c: f64| a / (rho * c);
    let expected_delay =
        (0..g.nodes() - 1).map(|j| g.dx_cm * 0.5 * (1.0 / g.c0_cm_s[j] + 1.0 / g.c0_cm_s[j + 1])).sum::<f64>();
    // A 1 mmHg step, rising over 0.5 ms: ΔQ = Y(0)·ΔP. The jump across the front is measured at 0.5 cm and 8.5 cm
    // (away from the boundary nodes) over ±0.6 ms around its half-height crossing, before the taper's distributed
    // reflections (≈ 0.5·d ln Y/dx = 0.5 % per cm) can add to it.
    let dq = y(6.04, c_prox) * DYN_CM2_PER_MMHG;
    let (xa, xb) = (0.5, 8.5);
    let at_x = |v: &[f64], x: f64| {
        let k = x / g.dx_cm;
        let j = (k.floor() as usize).min(g.nodes() - 2);
        v[j] + (k - j as f64) * (v[j + 1] - v[j])
    };
    let (ya, yb) = (y(at_x(&g.area0_cm2, xa), at_x(&g.c0_cm_s, xa)), y(at_x(&g.area0_cm2, xb), at_x(&g.c0_cm_s, xb)));
    let expected_ratio = (yb / ya).powf(-0.5);
    let probes = [probe_at(0, xa, g.dx_cm), probe_at(0, xb, g.dx_cm)];
    let Ok((t, p)) = pressure_histories(&net, wave_options(), step(dq, 0.005, 0.0005), &probes, 0.045) else {
        return vec![
            failed(case, "amplitude ratio", expected_ratio, 0.005),
            failed(case, "delay (s)", expected_delay, 0.02),
        ];
    };
    let interp = |x: &[f64], time: f64| -> f64 {
        let k = t.partition_point(|&s| s < time).clamp(1, t.len() - 1);
        x[k - 1] + (time - t[k - 1]) / (t[k] - t[k - 1]) * (x[k] - x[k - 1])
    };
    let crossing = |x: &[f64], level: f64| -> f64 {
        let k = x.iter().position(|&v| v >= level).unwrap_or(x.len() - 1).max(1);
        t[k - 1] + (level - x[k - 1]) / (x[k] - x[k - 1]) * (t[k] - t[k - 1])
    };
    let jump = |x: &[f64], tc: f64| interp(x, tc + 0.0006) - interp(x, tc - 0.0006);
    let ta = crossing(&p[0], 0.5);
    let tb = crossing(&p[1], 0.5 * expected_ratio);
    let delay_ab = expected_delay * (xb - xa) / 9.0;
    vec![
        CaseResult::new(
            case,
            "front amplitude ratio P(8.5 cm)/P(0.5 cm)",
            expected_ratio,
            jump(&p[1], tb) / jump(&p[0], ta),
            0.005,
        ),
        CaseResult::new(case, "front delay over 8 cm (s)", delay_ab, tb - ta, 0.02),
    ]
}

/// Reflection at a lossless junction for three admittance ratios, one of them matched (3.2.6).
pub fn junction_reflection() -> Vec<CaseResult> {
    let case = "junction reflection (3.2.6)";
    let dx = 0.25;
    let mut out = Vec::new();
    for (a_d, c_d) in [(1.5, 500.0), (1.0, 500.0), (0.5, 700.0)] {
        let net = tube_network(
            &[Tube::uniform(100.0, 3.0, 500.0), Tube::uniform(150.0, a_d, c_d), Tube::uniform(150.0, a_d, c_d)],
            MATCHED,
            dx,
            1e-6,
        );
        let (y1, yd) = (3.0 / 500.0, 2.0 * a_d / c_d);
        let expected = (y1 - yd) / (y1 + yd);
        let quantity = format!("Γ, ΣYd/Y1 = {:.3}", yd / y1);
        match pressure_histories(&net, wave_options(), pulse(5.0, 0.05, 0.01), &[probe_at(0, 50.0, dx)], 0.45) {
            Ok((t, p)) => {
                let gamma = peak_in(&t, &p[0], 0.3, 0.4) / peak_in(&t, &p[0], 0.1, 0.2);
                // A matched junction has Γ = 0: compare absolutely.
                out.push(CaseResult::new(case, &quantity, expected, gamma, if expected == 0.0 { 0.005 } else { 0.01 }));
            }
            Err(_) => out.push(failed(case, &quantity, expected, 0.01)),
        }
    }
    out
}

/// |Γ(ω)| of a terminal windkessel (2.3.25): a short pulse into a uniform tube ending in Z0 (matched) in series with
/// Rs ∥ Cs; the reflected and incident pulses' Fourier amplitudes at several frequencies.
pub fn terminal_reflection() -> Vec<CaseResult> {
    let case = "terminal windkessel |Γ(ω)| (2.3.25)";
    let dx = 0.1;
    let (rs_over_z0, tau) = (4.0, 0.01);
    let net = tube_network(
        &[Tube::uniform(100.0, 3.0, 500.0)],
        Outlet { rs_over_z0, time_constant_s: tau, open: false },
        dx,
        1e-6,
    );
    let t = &net.terminals()[0];
    let (z0, rs, cs) = (t.z0_cgs, t.resistance_cgs, t.compliance_cgs);
    let freqs = [2.0, 10.0, 25.0, 50.0];
    let theory = |f: f64| {
        let w = 2.0 * std::f64::consts::PI * f;
        rs / ((rs + 2.0 * z0).powi(2) + (2.0 * w * cs * rs * z0).powi(2)).sqrt()
    };
    // Probe 40 cm before the terminal: the incident pulse passes at about 0.17 s, its reflection 0.16 s later.
    let probe = probe_at(0, 60.0, dx);
    let Ok((time, p)) = pressure_histories(&net, wave_options(), pulse(5.0, 0.05, 0.003), &[probe], 0.5) else {
        return freqs.iter().map(|&f| failed(case, &format!("|Γ| at {f} Hz"), theory(f), 0.02)).collect();
    };
    let spectrum = |f: f64, t0: f64, t1: f64| -> f64 {
        let w = 2.0 * std::f64::consts::PI * f;
        let mut s = Complex64::new(0.0, 0.0);
        for k in 1..time.len() {
            if time[k] >= t0 && time[k] < t1 {
                s += Complex64::from_polar(p[0][k] * (time[k] - time[k - 1]), -w * time[k]);
            }
        }
        s.norm()
    };
    freqs
        .iter()
        .map(|&f| {
            let inc = spectrum(f, 0.10, 0.25);
            // Before the reflection, reflected again by the inlet, passes the probe a second time (0.57 s).
            let refl = spectrum(f, 0.25, 0.50);
            CaseResult::new(case, &format!("|Γ| at {f} Hz"), theory(f), refl / inc, 0.02)
        })
        .collect()
}

/// The arrival times of a small pulse at 40 and 160 cm along a uniform tube give its speed, against c0.
pub fn wave_speed() -> Vec<CaseResult> {
    let case = "linear wave speed";
    let dx = 0.5;
    let c0 = 600.0;
    let net = tube_network(&[Tube::uniform(200.0, 3.0, c0)], MATCHED, dx, 1e-6);
    let probes = [probe_at(0, 40.0, dx), probe_at(0, 160.0, dx)];
    let Ok((t, p)) = pressure_histories(&net, wave_options(), pulse(5.0, 0.05, 0.01), &probes, 0.4) else {
        return vec![failed(case, "c (cm/s)", c0, 0.01)];
    };
    let t_peak = |x: &[f64]| t[(0..x.len()).max_by(|&a, &b| x[a].total_cmp(&x[b])).unwrap_or(0)];
    vec![CaseResult::new(case, "pulse speed (cm/s)", c0, 120.0 / (t_peak(&p[1]) - t_peak(&p[0])), 0.01)]
}

/// Womersley flow: an oscillating inflow of 1 Hz through a short, nearly rigid tube (c0 = 50 m/s, 6 cm: ωL/c =
/// 0.0075) open at its end (constant pressure) with Zielke friction;
/// the pressure gradient's amplitude and phase relative to the flow against the exact solution,
/// −∂P/∂x = iωρū/F(α), for α = 1, 3, 10 and 20 (the radius set for each α).
pub fn womersley() -> Vec<CaseResult> {
    let case = "Womersley flow, Zielke friction";
    let (rho, mu) = (1.04, 0.04);
    let f = 1.0;
    let w = 2.0 * std::f64::consts::PI * f;
    let mut out = Vec::new();
    for alpha in [1.0, 3.0, 10.0, 20.0] {
        let radius = alpha / (w * rho / mu).sqrt();
        let area = std::f64::consts::PI * radius * radius;
        let (dx, length) = (0.25, 6.0);
        let net = tube_network(&[Tube::uniform(length, area, 5_000.0)], OPEN, dx, mu);
        // Flow amplitude: 20 cm/s of mean velocity, riding on none.
        let q_amp = 20.0 * area;
        let times: Vec<f64> = (0..1000).map(|k| k as f64 * 1e-3).collect();
        let values = times.iter().map(|&t| q_amp * (w * t).sin()).collect();
        let inflow = PeriodicWaveform::new(1.0, times, values).expect("valid");
        let opts = SolverOptions { friction: Friction::Zielke, wall: Wall::Elastic, ..wave_options() };
        let params = Parameters::nominal(&net);
        let model = Model::new(&net, &params, opts).with_prescribed_inflow(inflow);
        let mut sim = Solver::new(model);
        let (x1, x2) = (1.5, 4.5);
        let probes = [probe_at(0, x1, dx), probe_at(0, x2, dx), probe_at(0, 3.0, dx)];
        // Ten periods to forget the start, then one recorded.
        let (mut g_hat, mut u_hat) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
        let mut ok = true;
        while sim.state().t < 11.0 {
            let t_old = sim.state().t;
            if sim.step().is_err() {
                ok = false;
                break;
            }
            let t = sim.state().t;
            if t > 10.0 {
                let dt = t - t_old;
                let (p1, _, _) = sim.sample(&probes[0]);
                let (p2, _, _) = sim.sample(&probes[1]);
                let (_, u, _) = sim.sample(&probes[2]);
                let e = Complex64::from_polar(dt, -w * t);
                g_hat += e * ((p1 - p2) / (x2 - x1));
                u_hat += e * u;
            }
        }
        let factor = womersley_factor(alpha).expect("α > 0");
        let predicted = Complex64::new(0.0, w * rho) * u_hat / factor;
        let q = format!("α = {alpha}");
        if !ok {
            out.push(failed(case, &format!("{q}: |−∂P/∂x| / theory"), 1.0, 0.03));
            continue;
        }
        out.push(CaseResult::new(case, &format!("{q}: |−∂P/∂x| / theory"), 1.0, g_hat.norm() / predicted.norm(), 0.03));
        let phase = (g_hat / predicted).arg().to_degrees();
        out.push(CaseResult::new(case, &format!("{q}: phase error (degrees)"), 0.0, phase, 3.0));
    }
    out
}

/// The Kelvin–Voigt wall's linear wave: a 5 Hz oscillating inflow into a long uniform tube (c0 = 500 cm/s, 3 cm²,
/// negligible blood viscosity) with ν = Γ/(ρ√A0) = 800 cm²/s, so that ων/c0² = 0.1. Linearized,
/// Q_tt = c0² Q_xx + ν Q_xxt, whose forward wave e^{i(ωt − kx)} has k = ω/√(c0² + iων) and impedance
/// Zc = ρω/(kA): over 100 cm its pressure falls to |e^{−ikΔx}| = 0.731 and lags by Re(k)Δx = 358.6° (an elastic
/// wall: 1 and 360°; twice the viscosity, openBF's discrete step: 0.55). The terminal's real Z0 = ρc0/A reflects
/// 2.5 % of this wave, so the forward wave is separated at each probe, P₊ = (P + Zc·Q)/2, before the ratio is taken.
pub fn kelvin_voigt_wave() -> Vec<CaseResult> {
    let case = "Kelvin-Voigt wall, linear wave";
    let (c0, area, dx, nu, length) = (500.0, 3.0, 0.25, 800.0, 200.0);
    let w = 2.0 * std::f64::consts::PI * 5.0;
    let times: Vec<f64> = (0..1000).map(|k| k as f64 * 1e-3).collect();
    let values: Vec<f64> = times.iter().map(|&t| (w * t).sin()).collect();
    // No loop (whose venous pressure wanders and would drain the tube under the wave): a prescribed inflow, and the
    // terminal draining to the rest pressure itself, so that nothing but the 5 Hz wave moves.
    let mut d = tube_network(&[Tube::uniform(length, area, c0)], MATCHED, dx, 1e-6).description().clone();
    d.reference.venous_pressure_mmhg = d.reference.pressure_mmhg;
    (d.heart, d.lumped_loop) = (None, None);
    d.inlet = Some(InletDescription {
        kind: InletKind::Flow,
        segment: 1,
        period_s: 1.0,
        time_s: times,
        flow_ml_s: values,
        interpolation: Default::default(),
    });
    let net = Network::new(d).expect("a valid tube");
    let rho = net.description().blood.density_g_cm3;
    let options = SolverOptions { wall: Wall::KelvinVoigt { b0: nu * rho * area.sqrt(), b1: 0.0 }, ..wave_options() };
    let mut sim = Solver::new(Model::new(&net, &Parameters::nominal(&net), options));
    let (x1, x2) = (40.0, 140.0);
    let probes = [probe_at(0, x1, dx), probe_at(0, x2, dx)];
    let k = w / Complex64::new(c0 * c0, w * nu).sqrt();
    let zc = rho * w / (k * area);
    // The start's front and its 2.5 % echo are gone by 2L/c0 = 0.8 s; five periods from 1 s are transformed.
    let mut forward = [Complex64::new(0.0, 0.0); 2];
    while sim.state().t < 2.0 {
        let t_old = sim.state().t;
        if sim.step().is_err() {
            return vec![failed(case, "amplitude ratio over 100 cm", 0.73, 0.01)];
        }
        let t = sim.state().t;
        if t > 1.0 {
            let e = Complex64::from_polar(t - t_old, -w * t);
            for (f, probe) in forward.iter_mut().zip(&probes) {
                let (p, _, q) = sim.sample(probe);
                *f += e * 0.5 * (p + zc * q);
            }
        }
    }
    let theory = (Complex64::new(0.0, -1.0) * k * (x2 - x1)).exp();
    let got = forward[1] / forward[0];
    // The lag is about one wavelength: unwrap the measured phase to the 2π branch nearest the theory's.
    let lag = k.re * (x2 - x1);
    let tau = 2.0 * std::f64::consts::PI;
    let got_lag = lag + (-got.arg() - lag + 0.5 * tau).rem_euclid(tau) - 0.5 * tau;
    vec![
        CaseResult::new(case, "forward-wave amplitude ratio over 100 cm", theory.norm(), got.norm(), 0.005),
        CaseResult::new(
            case,
            "forward-wave phase lag over 100 cm (degrees)",
            lag.to_degrees(),
            got_lag.to_degrees(),
            0.002,
        ),
    ]
}

/// Observed order of the interior scheme: a smooth pulse released in the middle of a long tube with Poiseuille
/// friction, on grids of 1, 0.5 and 0.25 cm at a fixed CFL factor, compared on the coarse nodes before it reaches
/// either end.
pub fn grid_convergence() -> Vec<CaseResult> {
    let case = "grid convergence, interior scheme";
    let run = |dx: f64| -> Result<Vec<f64>, SolverError> {
        let net = tube_network(&[Tube::uniform(200.0, 3.0, 500.0)], MATCHED, dx, 0.04);
        let params = Parameters::nominal(&net);
        let zero = PeriodicWaveform::new(4.0, vec![0.0, 1.0], vec![0.0, 0.0]).expect("valid");
        let model = Model::new(&net, &params, wave_options()).with_prescribed_inflow(zero);
        let mut sim = Solver::new(model);
        let n = sim.state().a.len();
        for i in 0..n {
            let x = i as f64 * dx;
            let law = sim.model().law[i];
            let p = mmhg_to_dyn_cm2(5.0 + 20.0 * (-((x - 100.0) / 8.0).powi(2)).exp());
            sim.state_mut().p[i] = p;
            sim.state_mut().a[i] = law.area(p);
        }
        let t_end = 0.08;
        while sim.state().t < t_end - 1e-12 {
            sim.step_at_most(t_end - sim.state().t)?;
        }
        let stride = (1.0 / dx).round() as usize;
        Ok(sim.state().p.iter().step_by(stride).map(|p| p / DYN_CM2_PER_MMHG).collect())
    };
    let (Ok(c), Ok(m), Ok(f)) = (run(1.0), run(0.5), run(0.25)) else {
        return vec![failed(case, "observed order", 2.0, 0.1)];
    };
    let err =
        |a: &[f64], b: &[f64]| (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
    vec![CaseResult::new(case, "observed order", 2.0, (err(&c, &m) / err(&m, &f)).log2(), 0.1)]
}

/// Total blood volume over ten beats of the fully damped standard case (tree, junctions, terminals, sinus,
/// ventricles, loop): its relative change, against zero.
pub fn conservation() -> Vec<CaseResult> {
    let case = "blood volume, standard case, 10 beats";
    let net = standard_case();
    let params = Parameters::nominal(&net);
    let options = SolverOptions { min_beats: 10, max_beats: 10, steady_tolerance: 0.0, ..Default::default() };
    let mut sim = Solver::new(Model::new(&net, &params, options));
    match sim.run(&[], &mut ()) {
        Ok(r) => {
            vec![CaseResult::new(case, "relative change of volume", 0.0, r.volume_drift_ml / r.blood_volume_ml, 1e-9)]
        }
        Err(_) => vec![failed(case, "relative change of volume", 0.0, 1e-9)],
    }
}

/// The derived flow distribution against Table 3.4's calculated flows (largest difference, ml/s).
pub fn table_3_4() -> Vec<CaseResult> {
    const TABLE_3_4: [f64; 28] = [
        100.82, 54.00, 42.36, 16.47, 7.64, 4.07, 0.93, 22.43, 12.56, 9.88, 9.88, 14.51, 1.19, 2.74, 4.58, 5.30, 5.30,
        4.58, 2.74, 1.19, 11.63, 5.15, 15.59, 1.19, 3.57, 1.72, 0.29, 0.64,
    ];
    let net = standard_case();
    let worst = TABLE_3_4
        .iter()
        .enumerate()
        .map(|(k, q)| (net.inflow_ml_s(net.segment_index(k as u32 + 1).expect("28 elements")) - q).abs())
        .fold(0.0, f64::max);
    vec![CaseResult::new("flow distribution (Table 3.4)", "largest |Q − Table 3.4| (ml/s)", 0.0, worst, 0.02)]
}

/// Every case, in the order the verification table lists them.
pub fn run_all() -> Vec<CaseResult> {
    let mut out = Vec::new();
    for case in [
        greens_law,
        junction_reflection,
        super::junction_loss::junction_losses,
        super::stenosis::steady_tube,
        super::stenosis::carotid,
        terminal_reflection,
        wave_speed,
        womersley,
        kelvin_voigt_wave,
        super::creep_wave::creep_dispersion,
        grid_convergence,
        super::standard_grid::standard_grid_convergence,
        conservation,
        table_3_4,
    ] {
        out.extend(case());
    }
    out
}

/// A flow ramped from 0 to `q` ml/s over 0.2 s, then held (a 10 s period, held to its last sample: the runs stop
/// at 3 s).
pub(crate) fn constant_inflow(q: f64) -> InletDescription {
    InletDescription {
        kind: InletKind::Flow,
        segment: 1,
        period_s: 10.0,
        time_s: vec![0.0, 0.2, 9.9],
        flow_ml_s: vec![0.0, q, q],
        interpolation: Default::default(),
    }
}
