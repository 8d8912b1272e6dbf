//! Import of openBF configurations (YAML, SI units) into a sphygmo network description (CGS and clinical units).
//!
//! openBF (Melis 2017; INSIGNEO/openBF, `src/vessel.jl`, `src/boundary_conditions.jl`) describes a network as a
//! list of vessels joined by node numbers: vessel `sn → tn`. Here:
//! - a node that is the `tn` of one vessel and the `sn` of one or more becomes a junction, made lossless
//!   (contraction Kc = 1, Pedley C = 0, entry lengths 0: the junction then conserves mass and total pressure, which is
//!   openBF's junction condition); a node that is the `tn` of two vessels (an anastomosis) is refused;
//! - the vessel whose `sn` is no vessel's `tn` is the root, fed by the inlet file's flow (`inlet_file`, or openBF's
//!   default `<project_name>_inlet.dat`; two columns t (s), Q [m³/s]; the period is the last time, as openBF takes
//!   it, and the last sample, at t = period, is the first of the next cycle);
//! - each vessel uses the Laplace tube law P = Pext + β(√A − √A0), β = (4/3)√π E h0/A0, with h0 given or openBF's
//!   empirical thickness h0 = R0(a·e^{bR0} + c·e^{dR0}) at each node's radius ([`ThicknessLaw::Openbf`]); the
//!   radius tapers linearly from Rp to Rd, as in openBF (`taper = "radius"`);
//! - friction is the assumed-profile form F = 2(γ+2)πμu/(ρA) with `gamma_profile` (openBF's default 9);
//! - outlets: `Rt` → a reflection-coefficient terminal; `R1, R2, Cc` → a 3-element windkessel with Z0 = R1
//!   (`inlet_impedance_matching: true` → Z0 = ρc0/A0 of the outlet instead, R2 as given); `R1, Cc` without `R2`
//!   (the 37-artery network, the Circle of Willis) → openBF's completion R2 = R1 − Zc: a 3-element windkessel of
//!   total resistance R1 behind the matched Zc = ρc0/A0 of the outlet node, Cc across R2; `R1` alone → the
//!   resistance R1, written as the reflection coefficient (R1 − Zc)/(R1 + Zc);
//! - `Pext` (equal for all vessels) becomes the reference pressure at which A0 is given, `Pout` (default 0, equal for
//!   all) the fixed outflow pressure the terminals drain to;
//! - `M` (cells per vessel) becomes the segment's `grid_intervals`; otherwise the grid is 1 mm (openBF's default
//!   M = ⌈L/1 mm⌉);
//! - `solver` (Ccfl, cycles, convergence_tolerance, jump) is returned as [`OpenbfSolver`]; `write_results` and `jump`
//!   choose openBF's outputs and have no effect on the physics.
//!
//! Differences that stay: sphygmo's numerical scheme is MacCormack (openBF's MUSCL finite volumes), and its
//! Kelvin–Voigt step solves the stated Γ (see `crate::solver::kelvin_voigt`). A key this import cannot honour is an error
//! naming it: unequal `Pext`, `Pout`, `gamma_profile` or `visco-elastic` between vessels, unknown keys.
//!
//! Every number is checked against the description's range ([`crate::network::limits`]) converted to SI, so that
//! an out-of-range value is reported with the vessel, the openBF key and its SI unit rather than as a problem of the
//! converted description; `M` is at most [`crate::network::limits::MAX_SEGMENT_NODES`] − 1 cells.
//!
//! `visco-elastic: true` (on every vessel) becomes the Kelvin–Voigt wall (`wall = "kelvin-voigt"`) with openBF's
//! Γ = b1/(2R0) + b0; sphygmo takes the stated law's viscous term by Crank–Nicolson, while openBF's discrete step
//! amounts to twice that Γ (`crate::solver::kelvin_voigt`).

use crate::network::limits::{self, Limit};
use crate::network::{
    Blood, Daughter, FrictionChoice, Grid, InletDescription, InletKind, Junction, NetworkDescription, Physics,
    Reference, Segment, Site, Taper, Terminal, ThicknessLaw, TubeLawChoice, WallChoice,
};
use crate::units::DYN_CM2_PER_MMHG;
use serde::Deserialize;
use std::collections::HashMap;

/// What can go wrong in an import.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// The YAML is malformed or has an unknown, missing or mistyped key (the message carries line and column).
    #[error("openBF configuration: {0}")]
    Yaml(String),
    /// The inlet file is not two columns of numbers.
    #[error("inlet file, line {line}: {message}")]
    Inlet { line: usize, message: String },
    /// The configuration asks for something sphygmo cannot honour.
    #[error("openBF vessel {vessel}: key `{key}`: {message}")]
    Unsupported { vessel: String, key: String, message: String },
    /// The network's topology is not a tree sphygmo can run.
    #[error("openBF network: {0}")]
    Topology(String),
    /// A number outside its range (in openBF's SI units): `place` is e.g. "vessel `aorta`", "blood", "inlet file".
    #[error("openBF {place}: key `{key}`: {message}")]
    OutOfRange { place: String, key: String, message: String },
}

/// Check one number against a description range converted to SI by `factor` (description unit → SI unit).
fn check(
    place: &str,
    key: &str,
    value: f64,
    limit: &Limit,
    factor: f64,
    unit: &'static str,
) -> Result<(), ImportError> {
    match limit.scaled(factor, unit).violation(value) {
        None => Ok(()),
        Some(message) => Err(ImportError::OutOfRange { place: place.into(), key: key.into(), message }),
    }
}

/// The ranges of every number of an openBF configuration, in its SI units, before anything is converted.
fn check_ranges(config: &Config) -> Result<(), ImportError> {
    check("blood", "rho", config.blood.rho, &limits::DENSITY, 1000.0, "kg/m³")?;
    check("blood", "mu", config.blood.mu, &limits::VISCOSITY, 0.1, "Pa·s")?;
    let s = &config.solver;
    check("solver", "Ccfl", s.Ccfl, &Limit { lo: 1e-3, hi: 1.0, unit: "" }, 1.0, "")?;
    check("solver", "convergence_tolerance", s.convergence_tolerance, &Limit { lo: 0.0, hi: 1e6, unit: "" }, 1.0, "")?;
    // Radii from the area range: r = √(A/π), cm → m.
    let radius = Limit {
        lo: (limits::AREA.lo / std::f64::consts::PI).sqrt() / 100.0,
        hi: (limits::AREA.hi / std::f64::consts::PI).sqrt() / 100.0,
        unit: "m",
    };
    let pressure = 1.0 / PA_TO_MMHG;
    for v in &config.network {
        let place = format!("vessel `{}`", v.label);
        let place = place.as_str();
        check(place, "L", v.L, &limits::LENGTH, 0.01, "m")?;
        check(place, "E", v.E, &limits::YOUNG_MODULUS, 0.1, "Pa")?;
        for (key, r) in [("R0", v.R0), ("Rp", v.Rp), ("Rd", v.Rd)] {
            if let Some(r) = r {
                check(place, key, r, &radius, 1.0, "m")?;
            }
        }
        if let Some(h) = v.h0 {
            check(place, "h0", h, &limits::WALL_THICKNESS, 0.01, "m")?;
        }
        if let Some(m) = v.M {
            if !(2..limits::MAX_SEGMENT_NODES).contains(&m) {
                return Err(ImportError::OutOfRange {
                    place: place.into(),
                    key: "M".into(),
                    message: format!(
                        "must lie in [2, {}] cells (at most {} nodes per vessel), got {m}",
                        limits::MAX_SEGMENT_NODES - 1,
                        limits::MAX_SEGMENT_NODES
                    ),
                });
            }
        }
        for (key, x) in [("Pext", v.Pext), ("Pout", v.Pout)] {
            if let Some(x) = x {
                check(place, key, x, &limits::REFERENCE_PRESSURE, pressure, "Pa")?;
            }
        }
        for (key, g) in [("gamma_profile", v.gamma_profile), ("gamma profile", v.gamma_profile_v1)] {
            if let Some(g) = g {
                check(place, key, g, &limits::PROFILE_GAMMA, 1.0, "")?;
            }
        }
        if let Some(rt) = v.Rt {
            if !(rt.is_finite() && (-1.0..1.0).contains(&rt)) {
                return Err(ImportError::OutOfRange {
                    place: place.into(),
                    key: "Rt".into(),
                    message: format!("must lie in [−1, 1), got {rt}"),
                });
            }
        }
        let resistance = 1.0 / SI_RESISTANCE_TO_PRU;
        if let Some(r1) = v.R1 {
            check(place, "R1", r1, &limits::CHARACTERISTIC_IMPEDANCE, resistance, "Pa·s/m³")?;
        }
        if let Some(r2) = v.R2 {
            check(place, "R2", r2, &limits::RESISTANCE, resistance, "Pa·s/m³")?;
        }
        if let Some(cc) = v.Cc {
            check(place, "Cc", cc, &limits::TERMINAL_COMPLIANCE, 1.0 / SI_COMPLIANCE_TO_ML_MMHG, "m³/Pa")?;
        }
    }
    Ok(())
}

/// The inlet samples: a period in range, flows in range, not too many.
fn check_inlet(inlet: &[(f64, f64)], period: f64) -> Result<(), ImportError> {
    let place = "inlet file";
    if inlet.len() > limits::MAX_INLET_SAMPLES {
        return Err(ImportError::Inlet {
            line: 0,
            message: format!("has {} samples, more than the limit of {}", inlet.len(), limits::MAX_INLET_SAMPLES),
        });
    }
    check(place, "period (last time − first time)", period, &limits::PERIOD, 1.0, "s")?;
    for (k, (_, q)) in inlet.iter().enumerate() {
        if let Some(message) = limits::INLET_FLOW.scaled(1e-6, "m³/s").violation(*q) {
            return Err(ImportError::OutOfRange {
                place: place.into(),
                key: "Q".into(),
                message: format!("sample {} {message}", k + 1),
            });
        }
    }
    Ok(())
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Config {
    project_name: String,
    #[serde(default)]
    inlet_file: Option<String>,
    #[serde(default)]
    write_results: Option<Vec<String>>,
    blood: BloodY,
    solver: SolverY,
    network: Vec<VesselY>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BloodY {
    rho: f64,
    mu: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct SolverY {
    Ccfl: f64,
    cycles: usize,
    #[serde(default)]
    jump: Option<usize>,
    convergence_tolerance: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct VesselY {
    label: String,
    sn: u32,
    tn: u32,
    L: f64,
    E: f64,
    #[serde(default)]
    R0: Option<f64>,
    #[serde(default)]
    Rp: Option<f64>,
    #[serde(default)]
    Rd: Option<f64>,
    #[serde(default)]
    h0: Option<f64>,
    #[serde(default)]
    M: Option<usize>,
    #[serde(default)]
    Pext: Option<f64>,
    #[serde(default)]
    Pout: Option<f64>,
    #[serde(default)]
    gamma_profile: Option<f64>,
    /// openBF v1's spelling.
    #[serde(default, rename = "gamma profile")]
    gamma_profile_v1: Option<f64>,
    #[serde(default, rename = "visco-elastic")]
    visco_elastic: Option<bool>,
    #[serde(default)]
    outlet: Option<String>,
    #[serde(default)]
    Rt: Option<f64>,
    #[serde(default)]
    R1: Option<f64>,
    #[serde(default)]
    R2: Option<f64>,
    #[serde(default)]
    Cc: Option<f64>,
    #[serde(default)]
    inlet_impedance_matching: Option<bool>,
}

/// openBF's run control, for the caller to honour.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenbfSolver {
    pub cfl: f64,
    /// Most cardiac cycles openBF runs.
    pub cycles: usize,
    /// openBF's convergence tolerance between cycles (its own measure; see DESIGN-NOTES.md).
    pub convergence_tolerance: f64,
}

/// An imported configuration.
#[derive(Debug, Clone)]
pub struct Imported {
    pub description: NetworkDescription,
    pub solver: OpenbfSolver,
    /// The inlet file the configuration names (relative to the configuration's folder), or openBF's default.
    pub inlet_file: String,
    /// openBF labels in segment order (segment id = position + 1).
    pub labels: Vec<String>,
}

const PA_TO_MMHG: f64 = 10.0 / DYN_CM2_PER_MMHG;
/// Pa·s/m³ → PRU (mmHg·s/ml).
const SI_RESISTANCE_TO_PRU: f64 = 1e-5 / DYN_CM2_PER_MMHG;
/// m³/Pa → ml/mmHg.
const SI_COMPLIANCE_TO_ML_MMHG: f64 = 1e5 * DYN_CM2_PER_MMHG;

/// Which inlet file a configuration names (openBF's default `<project_name>_inlet.dat` if none), without reading
/// the rest.
pub fn inlet_file_name(yaml: &str) -> Result<String, ImportError> {
    let config: Config = serde_norway::from_str(yaml).map_err(|e| ImportError::Yaml(e.to_string()))?;
    Ok(config.inlet_file.unwrap_or_else(|| format!("{}_inlet.dat", config.project_name)))
}

/// Parse an inlet file: two whitespace-separated columns, t (s) and Q [m³/s]; `#` starts a comment.
pub fn parse_inlet(text: &str) -> Result<Vec<(f64, f64)>, ImportError> {
    let mut rows = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let cols: Vec<&str> = line.split_whitespace().collect();
        if cols.len() != 2 {
            return Err(ImportError::Inlet {
                line: k + 1,
                message: format!("expected 2 columns (t s, Q m³/s), found {}", cols.len()),
            });
        }
        let num = |s: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| ImportError::Inlet { line: k + 1, message: format!("`{s}` is not a number") })
        };
        rows.push((num(cols[0])?, num(cols[1])?));
    }
    if rows.len() < 3 {
        return Err(ImportError::Inlet { line: 0, message: format!("needs at least 3 samples, found {}", rows.len()) });
    }
    Ok(rows)
}

fn unsupported(v: &VesselY, key: &str, message: impl Into<String>) -> ImportError {
    ImportError::Unsupported { vessel: v.label.clone(), key: key.into(), message: message.into() }
}

/// openBF's Kelvin–Voigt wall viscosity Γ = b1/(2R0) + b0 (hard-coded in its vessel.jl: b0 = 0.6 Pa·s·m,
/// b1 = 0.0015 Pa·s·m²), in CGS: 1 Pa·s·m = 1000 dyn·s/cm, 1 Pa·s·m² = 1e5 dyn·s.
pub const OPENBF_KELVIN_VOIGT_B0_DYN_S_CM: f64 = 0.6 * 1000.0;
pub const OPENBF_KELVIN_VOIGT_B1_DYN_S: f64 = 0.0015 * 1e5;

/// All vessels must agree on a per-vessel key sphygmo holds once per network.
fn common(network: &[VesselY], key: &str, get: impl Fn(&VesselY) -> f64) -> Result<f64, ImportError> {
    let first = get(&network[0]);
    for v in network {
        if get(v) != first {
            return Err(unsupported(
                v,
                key,
                format!("is {} here but {first} in `{}`: sphygmo holds it once per network", get(v), network[0].label),
            ));
        }
    }
    Ok(first)
}

/// Convert an openBF configuration and its inlet samples into a description.
pub fn import(yaml: &str, inlet: &[(f64, f64)]) -> Result<Imported, ImportError> {
    let config: Config = serde_norway::from_str(yaml).map_err(|e| ImportError::Yaml(e.to_string()))?;
    let _ = (&config.write_results, config.solver.jump);
    let net = &config.network;
    if net.is_empty() {
        return Err(ImportError::Topology("`network` lists no vessel".into()));
    }
    check_ranges(&config)?;
    let rho = config.blood.rho / 1000.0;
    let mu = config.blood.mu * 10.0;

    for v in net {
        if v.gamma_profile.is_some() && v.gamma_profile_v1.is_some() {
            return Err(unsupported(v, "gamma profile", "given twice (`gamma_profile` and `gamma profile`)"));
        }
        match (v.R0, v.Rp, v.Rd) {
            (Some(_), None, None) | (None, Some(_), Some(_)) => {}
            _ => return Err(unsupported(v, "R0", "give either R0, or both Rp and Rd")),
        }
        if let Some(o) = &v.outlet {
            if o != "wk3" && o != "reflection" {
                return Err(unsupported(
                    v,
                    "outlet",
                    format!("`{o}` is not an outlet sphygmo knows (wk3, reflection)"),
                ));
            }
        }
    }
    let gamma = common(net, "gamma_profile", |v| v.gamma_profile.or(v.gamma_profile_v1).unwrap_or(9.0))?;
    let pext = common(net, "Pext", |v| v.Pext.unwrap_or(0.0))?;
    let pout = common(net, "Pout", |v| v.Pout.unwrap_or(0.0))?;
    let kelvin_voigt = net[0].visco_elastic == Some(true);
    if let Some(v) = net.iter().find(|v| (v.visco_elastic == Some(true)) != kelvin_voigt) {
        return Err(unsupported(
            v,
            "visco-elastic",
            format!(
                "is {} here but {kelvin_voigt} in `{}`: sphygmo's wall law is one per network",
                !kelvin_voigt, net[0].label
            ),
        ));
    }

    // Topology from the node numbers.
    let mut ending_at: HashMap<u32, usize> = HashMap::new();
    for (i, v) in net.iter().enumerate() {
        if let Some(&other) = ending_at.get(&v.tn) {
            return Err(ImportError::Topology(format!(
                "node {} ends both `{}` and `{}` (an anastomosis): sphygmo's networks are trees",
                v.tn, net[other].label, v.label
            )));
        }
        ending_at.insert(v.tn, i);
    }
    let roots: Vec<usize> = (0..net.len()).filter(|&i| !ending_at.contains_key(&net[i].sn)).collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => return Err(ImportError::Topology("every vessel's sn is another's tn: no root (a cycle)".into())),
        many => {
            let names: Vec<&str> = many.iter().map(|&i| net[i].label.as_str()).collect();
            return Err(ImportError::Topology(format!(
                "{} vessels start at nodes no vessel ends at ({}): a network has one inlet",
                many.len(),
                names.join(", ")
            )));
        }
    };

    let mut segments = Vec::with_capacity(net.len());
    let mut junctions = Vec::new();
    let mut terminals = Vec::new();
    let mut sites = Vec::new();
    for (i, v) in net.iter().enumerate() {
        let (rp, rd) = match (v.R0, v.Rp, v.Rd) {
            (Some(r), _, _) => (r, r),
            (None, Some(p), Some(d)) => (p, d),
            _ => unreachable!("checked above"),
        };
        // openBF's thickness: h0 if given, else its empirical law at each node's radius.
        let thickness_law = v.h0.is_none().then_some(ThicknessLaw::Openbf);
        let h_m = |r_m: f64| v.h0.unwrap_or_else(|| 0.01 * ThicknessLaw::Openbf.thickness_cm(100.0 * r_m));
        let area = |r_m: f64| std::f64::consts::PI * (100.0 * r_m).powi(2);
        segments.push(Segment {
            id: i as u32 + 1,
            name: v.label.clone(),
            length_cm: 100.0 * v.L,
            proximal_area_cm2: area(rp),
            distal_area_cm2: area(rd),
            young_modulus_dyn_cm2: Some(10.0 * v.E),
            wave_speed_cm_s: None,
            tube_law: TubeLawChoice::Laplace,
            wall_thickness_cm: v.h0.map(|h| 100.0 * h),
            thickness_law,
            taper: Taper::Radius,
            grid_intervals: v.M,
            murray_k_per_s: 0.0,
            mirrored: false,
            lesions: Vec::new(),
        });
        sites.push(Site { name: format!("{}_mid", v.label), segment: i as u32 + 1, fraction: 0.5 });

        let daughters: Vec<usize> = (0..net.len()).filter(|&k| net[k].sn == v.tn).collect();
        let has_outlet_keys = v.Rt.is_some() || v.R1.is_some() || v.R2.is_some() || v.Cc.is_some();
        if !daughters.is_empty() {
            if has_outlet_keys || v.outlet.is_some() {
                return Err(unsupported(v, "outlet", "outlet parameters on a vessel that has daughters"));
            }
            junctions.push(Junction {
                id: junctions.len() as u32 + 1,
                parent: i as u32 + 1,
                parent_entry_length_cm: 0.0,
                daughters: daughters
                    .iter()
                    .map(|&k| Daughter { segment: k as u32 + 1, contraction: 1.0, entry_length_cm: 0.0, pedley_c: 0.0 })
                    .collect(),
                stenosis: None,
            });
            continue;
        }
        // An outlet: the outlet node's reference impedance, as the description derives it (Laplace law).
        let r_cm = 100.0 * rd;
        let c0 = (2.0 * 10.0 * v.E * 100.0 * h_m(rd) / (3.0 * rho * r_cm)).sqrt();
        let zc_pru = rho * c0 / area(rd) / DYN_CM2_PER_MMHG;
        let id = i as u32 + 1;
        let blank = Terminal {
            segment: id,
            resistance_pru: None,
            time_constant_s: None,
            compliance_ml_mmhg: None,
            characteristic_impedance_pru: None,
            reflection_coefficient: None,
            splanchnic: false,
        };
        let terminal = match (v.Rt, v.R1, v.R2, v.Cc) {
            (Some(rt), None, None, None) => Terminal { reflection_coefficient: Some(rt), ..blank },
            (None, r1, Some(r2), Some(cc)) => {
                let matched = v.inlet_impedance_matching.unwrap_or(false);
                let z0 = match (matched, r1) {
                    (true, _) => None,
                    (false, Some(r1)) => Some(r1 * SI_RESISTANCE_TO_PRU),
                    (false, None) => {
                        return Err(unsupported(v, "R1", "is needed unless inlet_impedance_matching is true"))
                    }
                };
                Terminal {
                    characteristic_impedance_pru: z0,
                    resistance_pru: Some(r2 * SI_RESISTANCE_TO_PRU),
                    compliance_ml_mmhg: Some(cc * SI_COMPLIANCE_TO_ML_MMHG),
                    ..blank
                }
            }
            (None, Some(r1), None, cc) => {
                if v.inlet_impedance_matching == Some(true) {
                    return Err(unsupported(v, "inlet_impedance_matching", "needs R2 to take the matched R1 from"));
                }
                let r = r1 * SI_RESISTANCE_TO_PRU;
                match cc {
                    // openBF (vessel.jl) completes a missing R2 as R1 − ρc/A0: R1 is the total resistance, behind
                    // the outlet's matched impedance, with the compliance across R2.
                    Some(cc) if r > zc_pru => Terminal {
                        characteristic_impedance_pru: None,
                        resistance_pru: Some(r - zc_pru),
                        compliance_ml_mmhg: Some(cc * SI_COMPLIANCE_TO_ML_MMHG),
                        ..blank
                    },
                    Some(_) => {
                        return Err(unsupported(
                            v,
                            "R1",
                            format!(
                                "without R2, R1 is the total resistance, but {:.4e} Pa·s/m³ is below the outlet's \
                                 characteristic impedance ρc/A0 = {:.4e}",
                                r1,
                                zc_pru / SI_RESISTANCE_TO_PRU
                            ),
                        ))
                    }
                    None => Terminal { reflection_coefficient: Some((r - zc_pru) / (r + zc_pru)), ..blank },
                }
            }
            (None, None, None, None) => {
                return Err(unsupported(
                    v,
                    "outlet",
                    format!("the vessel ends at node {} but has no outlet (Rt or R1, R2, Cc)", v.tn),
                ))
            }
            _ => return Err(unsupported(v, "Rt", "give either Rt, or R1, R2 and Cc (or R1 alone)")),
        };
        terminals.push(terminal);
    }

    // The inflow: the period is the last time; the sample at t = period starts the next cycle.
    let Some((&(t0, _), &(t_last, _))) = inlet.first().zip(inlet.last()) else {
        return Err(ImportError::Inlet { line: 0, message: "has no samples".into() });
    };
    let period = t_last - t0;
    check_inlet(inlet, period)?;
    let samples: Vec<(f64, f64)> = inlet.iter().filter(|(t, _)| *t - t0 < period).copied().collect();
    let description = NetworkDescription {
        name: config.project_name.clone(),
        reference: Reference { pressure_mmhg: pext * PA_TO_MMHG, venous_pressure_mmhg: pout * PA_TO_MMHG },
        blood: Blood { density_g_cm3: rho, viscosity_poise: mu },
        wall: None,
        grid: Grid { target_dx_cm: 0.1, min_nodes: 5 },
        physics: Some(Physics {
            friction: FrictionChoice::Profile,
            profile_gamma: Some(gamma),
            wall: if kelvin_voigt { WallChoice::KelvinVoigt } else { WallChoice::Elastic },
            kelvin_voigt_b0_dyn_s_cm: kelvin_voigt.then_some(OPENBF_KELVIN_VOIGT_B0_DYN_S_CM),
            kelvin_voigt_b1_dyn_s: kelvin_voigt.then_some(OPENBF_KELVIN_VOIGT_B1_DYN_S),
        }),
        segments,
        junctions,
        terminals,
        heart: None,
        inlet: Some(InletDescription {
            kind: InletKind::Flow,
            segment: root as u32 + 1,
            period_s: period,
            time_s: samples.iter().map(|(t, _)| t - t0).collect(),
            flow_ml_s: samples.iter().map(|(_, q)| q * 1e6).collect(),
            interpolation: Default::default(),
        }),
        lumped_loop: None,
        sites,
    };
    Ok(Imported {
        description,
        solver: OpenbfSolver {
            cfl: config.solver.Ccfl,
            cycles: config.solver.cycles,
            convergence_tolerance: config.solver.convergence_tolerance,
        },
        inlet_file: config.inlet_file.unwrap_or_else(|| format!("{}_inlet.dat", config.project_name)),
        labels: net.iter().map(|v| v.label.clone()).collect(),
    })
}

#[cfg(test)]
mod tests;
