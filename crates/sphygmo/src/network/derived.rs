//! Quantities derived from a valid description, never stored in it.
//!
//! - Grid (Section 3.1.2–3.1.3): each segment loses its junctions' entry/exit lengths (0.5 cm per junction end in the
//!   thesis), then is cut into the nearest whole number of intervals of about `grid.target_dx_cm`, with at least
//!   `grid.min_nodes` nodes. Area is linear in x between the proximal and distal areas given at P0 (or, with
//!   `taper = "radius"`, the radius is: openBF's taper).
//! - Wall thickness h = slope·r + intercept (Figure 3.2, DESIGN §3), or the segment's own `wall_thickness_cm` or
//!   `thickness_law` (openBF's empirical law at each node's radius), and
//!   the reference wave speed by Moens–Korteweg, c0 = √(E h / (2 ρ r)) (3.1.1), or a given uniform c0. A Laplace-law
//!   segment (openBF) has c0² = β√A0/(2ρ) with β = (4/3)√π E h / A0, i.e. c0 = √(2 E h / (3 ρ r)).
//! - A segment's `grid_intervals` overrides the grid spacing (openBF's M nodes per vessel).
//! - An aneurysm (`[[segment.lesion]]`, DESIGN-NOTES.md "Local lesions") multiplies A0 by a cosine bump
//!   1 + d·½(1 + cos(2π(x − c)/Ls)) over its length; thickness and c0 then follow at the dilated radius as above, while
//!   the Murray flows below use the undilated radius. (A stenosis never reaches here: [`super::lesion`] has made it a
//!   split and a stenosis junction.)
//! - Murray flows (3.1.6), DESIGN §5: at each node Q = max(K r³, Q of the next node downstream) where K > 0, and
//!   Q = Q downstream where K = 0; at the distal node, Q is exactly the sum of the daughters' inflows (a mirrored daughter
//!   counted twice), or for a terminal K r³ (or the flow its given resistance passes at P0 against Pv). This
//!   reproduces Table 3.4 exactly.
//! - Leakage (2.2.3): Ψ = Φ(z)(P − Pv), with Φ = −(dQ/dx)/(P0 − Pv) at the reference state, dQ/dx by central
//!   differences inside a segment and one-sided at its ends, so that the MacCormack scheme's steady state carries
//!   exactly the Murray flows.
//! - Terminals (DESIGN §6): Z0 = ρc0/A0 at the terminal node (matched); Rs = (P0 − Pv)/Q − Z0, so that the whole
//!   windkessel passes the terminal's Murray flow; Cs = τ/Rs. A reflection-coefficient terminal is the resistance
//!   Z0(1 + Rt)/(1 − Rt) alone (Rs = Cs = 0).
//!
//! What only the derivation can see is checked here, as validation problems ([`super::limits`]): the node counts,
//! counted in floating point and checked against the per-segment and total limits before any array proportional to
//! them is allocated; the simulated length left after the entry lengths; the wall thickness and wave speed at every
//! node; the tube law over the pressures a run can reach; and that every derived quantity is finite.

use super::description::{LesionKind, NetworkDescription, Segment, TubeLawChoice};
use super::limits;
use super::validate::{segment_label, Problems};
use super::{Problem, Topology};
use crate::solver::tube_law::TubeLaw;
use crate::units::{ml_per_mmhg_to_cgs, mmhg_to_dyn_cm2, pru_to_cgs};

/// Grid and reference-state quantities of one segment, one value per node (proximal to distal).
#[derive(Debug, Clone)]
pub struct SegmentGeometry {
    /// Simulated length, after the junctions' entry lengths are removed (cm).
    pub length_cm: f64,
    /// Node spacing (cm).
    pub dx_cm: f64,
    /// Reference area A0 at P0 (cm²).
    pub area0_cm2: Vec<f64>,
    /// Inner radius at P0 (cm).
    pub radius_cm: Vec<f64>,
    /// Wall thickness (cm); zero where c0 is given directly.
    pub thickness_cm: Vec<f64>,
    /// Reference wave speed c0 at P0 (cm/s).
    pub c0_cm_s: Vec<f64>,
    /// The segment's elastic tube law.
    pub tube_law: TubeLawChoice,
    /// Mean flow at the reference state (ml/s).
    pub murray_flow_ml_s: Vec<f64>,
    /// Leakage coefficient Φ per unit length (cm⁴/(dyn·s)): leakage Ψ = Φ(P − Pv) in cm²/s.
    pub leakage_coefficient: Vec<f64>,
}

impl SegmentGeometry {
    pub fn nodes(&self) -> usize {
        self.area0_cm2.len()
    }

    /// Position of node j from the proximal end (cm).
    pub fn x_cm(&self, j: usize) -> f64 {
        j as f64 * self.dx_cm
    }

    /// Compliance ∫ A0/(ρc0²) dx by the trapezoidal rule (cm⁵/dyn).
    pub fn compliance_cgs(&self, rho: f64) -> f64 {
        let f: Vec<f64> = self.area0_cm2.iter().zip(&self.c0_cm_s).map(|(a, c)| a / (rho * c * c)).collect();
        trapezoid(&f, self.dx_cm)
    }

    /// Volume at the reference state ∫ A0 dx (ml).
    pub fn volume0_ml(&self) -> f64 {
        trapezoid(&self.area0_cm2, self.dx_cm)
    }
}

/// The derived parameters of one terminal windkessel, in CGS.
#[derive(Debug, Clone)]
pub struct TerminalParameters {
    /// Index of the segment whose distal node it terminates.
    pub segment: usize,
    /// Z0, characteristic impedance (dyn·s/cm⁵).
    pub z0_cgs: f64,
    /// Rs, peripheral resistance (dyn·s/cm⁵).
    pub resistance_cgs: f64,
    /// Cs, compliance (cm⁵/dyn).
    pub compliance_cgs: f64,
    /// The mean flow it passes at the reference state (ml/s).
    pub flow_ml_s: f64,
    /// A splanchnic bed (the description's `splanchnic`).
    pub splanchnic: bool,
}

fn trapezoid(f: &[f64], dx: f64) -> f64 {
    match f.len() {
        0 | 1 => 0.0,
        n => dx * (0.5 * (f[0] + f[n - 1]) + f[1..n - 1].iter().sum::<f64>()),
    }
}

pub(crate) fn derive(
    d: &NetworkDescription,
    t: &Topology,
) -> Result<(Vec<SegmentGeometry>, Vec<TerminalParameters>), Vec<Problem>> {
    let mut p = Problems::default();
    let rho = d.blood.density_g_cm3;
    let mut geometry: Vec<SegmentGeometry> = Vec::with_capacity(d.segments.len());

    // The grid: simulated lengths and interval counts, all checked before any per-node array is allocated.
    let mut grid: Vec<(f64, usize, f64)> = Vec::with_capacity(d.segments.len());
    let mut total_nodes: usize = 0;
    for (i, s) in d.segments.iter().enumerate() {
        let (entry, exit) = super::lesion::entry_lengths(d, t, i);
        let length = s.length_cm - entry - exit;
        if !(length >= limits::LENGTH.lo) {
            p.add(
                segment_label(d, i),
                Some("length_cm"),
                format!(
                    "{} cm is used up by its junctions' entry lengths, leaving {length:.3} cm to simulate (at least \
                     {} cm must remain)",
                    s.length_cm,
                    limits::LENGTH.lo
                ),
            );
            continue;
        }
        // Counted in f64: a huge length over a tiny spacing must be reported, not wrapped or saturated.
        let (intervals, field) = match s.grid_intervals {
            Some(m) => (m as f64, "grid_intervals"),
            None => {
                ((length / d.grid.target_dx_cm).round().max(d.grid.min_nodes.saturating_sub(1) as f64), "length_cm")
            }
        };
        let nodes = intervals + 1.0;
        if !(nodes <= limits::MAX_SEGMENT_NODES as f64) {
            let why = match s.grid_intervals {
                Some(m) => format!("{m} intervals give {nodes:.0} nodes"),
                None => {
                    format!("{length} cm at [grid] target_dx_cm = {} cm gives {nodes:.3e} nodes", d.grid.target_dx_cm)
                }
            };
            p.add(
                segment_label(d, i),
                Some(field),
                format!(
                    "{why}, more than the limit of {} nodes per segment (raise target_dx_cm or give grid_intervals)",
                    limits::MAX_SEGMENT_NODES
                ),
            );
            continue;
        }
        let intervals = intervals as usize;
        total_nodes = total_nodes.saturating_add(intervals + 1);
        for (k, lesion) in s.lesions.iter().enumerate() {
            let spanned = lesion.length_cm / (length / intervals as f64);
            if lesion.kind == LesionKind::Aneurysm && spanned < limits::ANEURYSM_MIN_INTERVALS {
                p.add(
                    format!("{}, lesion {}", segment_label(d, i), k + 1),
                    Some("length_cm"),
                    format!(
                        "the aneurysm spans {spanned:.2} grid intervals, fewer than the {} that resolve its dilation \
                         (refine [grid] target_dx_cm or give the segment grid_intervals)",
                        limits::ANEURYSM_MIN_INTERVALS
                    ),
                );
            }
        }
        grid.push((length, intervals, entry));
    }
    if p.0.is_empty() && total_nodes > limits::MAX_NODES {
        p.add(
            "grid",
            Some("target_dx_cm"),
            format!(
                "{} cm gives {total_nodes} nodes over the {} segments, more than the limit of {} in total",
                d.grid.target_dx_cm,
                d.segments.len(),
                limits::MAX_NODES
            ),
        );
    }
    if !p.0.is_empty() {
        return Err(p.0);
    }

    let b = d.wall.as_ref().map_or(0.0, |w| w.wave_speed_pressure_slope_per_mmhg) / crate::units::DYN_CM2_PER_MMHG;
    let p0 = mmhg_to_dyn_cm2(d.reference.pressure_mmhg);
    // The radii Murray's law (3.1.6) sees: an aneurysm's dilation carries no more flow than the vessel it dilates.
    let mut murray_radius: Vec<Vec<f64>> = vec![Vec::new(); d.segments.len()];
    for (i, s) in d.segments.iter().enumerate() {
        let (length, intervals, entry) = grid[i];
        let nodes = intervals + 1;
        let dx = length / intervals as f64;
        let mut g = SegmentGeometry {
            length_cm: length,
            dx_cm: dx,
            area0_cm2: Vec::with_capacity(nodes),
            radius_cm: Vec::with_capacity(nodes),
            thickness_cm: Vec::with_capacity(nodes),
            c0_cm_s: Vec::with_capacity(nodes),
            tube_law: s.tube_law,
            murray_flow_ml_s: vec![0.0; nodes],
            leakage_coefficient: vec![0.0; nodes],
        };
        for j in 0..nodes {
            let xi = j as f64 / intervals as f64;
            let undilated = s.taper.area_at(s.proximal_area_cm2, s.distal_area_cm2, xi);
            let a = undilated * aneurysm_factor(s, entry + j as f64 * dx);
            let r = (a / std::f64::consts::PI).sqrt();
            murray_radius[i].push((undilated / std::f64::consts::PI).sqrt());
            let (h, c) = match (s.young_modulus_dyn_cm2, s.wave_speed_cm_s) {
                (Some(e), _) => {
                    let h = match (s.wall_thickness_cm, &d.wall) {
                        (Some(h), _) => h,
                        (None, _) if s.thickness_law.is_some() => s.thickness_law.expect("checked").thickness_cm(r),
                        (None, Some(w)) => w.thickness_slope * r + w.thickness_intercept_cm,
                        (None, None) => unreachable!("validated: E comes with a thickness"),
                    };
                    let c = match s.tube_law {
                        TubeLawChoice::Exponential => (e * h / (2.0 * rho * r)).sqrt(),
                        TubeLawChoice::Laplace => (2.0 * e * h / (3.0 * rho * r)).sqrt(),
                    };
                    (h, c)
                }
                (None, Some(c)) => (0.0, c),
                (None, None) => unreachable!("validated: a segment has E or c0"),
            };
            g.area0_cm2.push(a);
            g.radius_cm.push(r);
            g.thickness_cm.push(h);
            g.c0_cm_s.push(c);
        }
        check_wall(d, i, &g, b, p0, &mut p);
        geometry.push(g);
    }
    if !p.0.is_empty() {
        return Err(p.0);
    }

    // Murray flows, daughters before parents.
    let dp_ref = mmhg_to_dyn_cm2(d.reference.pressure_mmhg - d.reference.venous_pressure_mmhg);
    let mut terminals: Vec<Option<TerminalParameters>> = vec![None; d.terminals.len()];
    for &i in t.order.iter().rev() {
        let s = &d.segments[i];
        let k = s.murray_k_per_s;
        let last = geometry[i].nodes() - 1;
        let r3 = |_: &SegmentGeometry, j: usize| murray_radius[i][j].powi(3);

        let downstream = if let Some(ti) = t.terminal[i] {
            let term = &d.terminals[ti];
            let g = &geometry[i];
            if let Some(rt) = term.reflection_coefficient {
                // A resistive load Z = Z0(1 + Rt)/(1 − Rt) reflects Γ = (Z − Z0)/(Z + Z0) = Rt.
                let z0 = rho * g.c0_cm_s[last] / g.area0_cm2[last];
                let load = z0 * (1.0 + rt) / (1.0 - rt);
                let flow = if load > 0.0 { dp_ref / load } else { 0.0 };
                terminals[ti] = Some(TerminalParameters {
                    segment: i,
                    z0_cgs: load,
                    resistance_cgs: 0.0,
                    compliance_cgs: 0.0,
                    flow_ml_s: flow,
                    splanchnic: term.splanchnic,
                });
                flow
            } else {
                let z0 = term
                    .characteristic_impedance_pru
                    .map(pru_to_cgs)
                    .unwrap_or(rho * g.c0_cm_s[last] / g.area0_cm2[last]);
                let (flow, rs) = match term.resistance_pru {
                    Some(r) => {
                        let rs = pru_to_cgs(r);
                        (dp_ref / (z0 + rs), rs)
                    }
                    None if k > 0.0 => {
                        let q = k * r3(g, last);
                        (q, dp_ref / q - z0)
                    }
                    None => {
                        p.add(
                            format!("terminal on segment {}", term.segment),
                            Some("resistance_pru"),
                            "is needed: its segment has murray_k_per_s = 0, so no Murray flow sets Rs",
                        );
                        (f64::NAN, f64::NAN)
                    }
                };
                if rs.is_finite() && rs <= 0.0 {
                    p.add(
                    format!("terminal on segment {}", term.segment),
                    None,
                    format!(
                        "the derived Rs is {:.4} PRU: the Murray flow {flow:.3} ml/s needs less resistance than Z0 = {:.4} PRU alone; \
                         lower murray_k_per_s or give resistance_pru",
                        rs / crate::units::DYN_CM2_PER_MMHG,
                        z0 / crate::units::DYN_CM2_PER_MMHG
                    ),
                );
                }
                let compliance = match (term.time_constant_s, term.compliance_ml_mmhg) {
                    (_, Some(c)) => ml_per_mmhg_to_cgs(c),
                    (Some(tau), None) => tau / rs,
                    (None, None) => unreachable!("validated: a terminal has τ or Cs"),
                };
                terminals[ti] = Some(TerminalParameters {
                    segment: i,
                    z0_cgs: z0,
                    resistance_cgs: rs,
                    compliance_cgs: compliance,
                    flow_ml_s: flow,
                    splanchnic: term.splanchnic,
                });
                flow
            }
        } else {
            let j = t.child_junction[i].expect("validated: a segment has a terminal or daughters");
            t.junction_daughters[j]
                .iter()
                .map(|&di| {
                    let factor = if d.segments[di].mirrored { 2.0 } else { 1.0 };
                    factor * geometry[di].murray_flow_ml_s[0]
                })
                .sum()
        };

        let g = &mut geometry[i];
        // The distal node carries exactly what the junction or terminal takes, so that steady flow is continuous.
        let mut q = downstream;
        g.murray_flow_ml_s[last] = q;
        for j in (0..last).rev() {
            if k > 0.0 {
                q = q.max(k * r3(g, j));
            }
            g.murray_flow_ml_s[j] = q;
        }
        let n = g.nodes();
        for j in 0..n {
            let dq_dx = if j == 0 {
                (g.murray_flow_ml_s[1] - g.murray_flow_ml_s[0]) / g.dx_cm
            } else if j == n - 1 {
                (g.murray_flow_ml_s[n - 1] - g.murray_flow_ml_s[n - 2]) / g.dx_cm
            } else {
                (g.murray_flow_ml_s[j + 1] - g.murray_flow_ml_s[j - 1]) / (2.0 * g.dx_cm)
            };
            // No leakage where the flow does not change (also when P0 = Pv, openBF's Pext = Pout).
            g.leakage_coefficient[j] = if dq_dx == 0.0 { 0.0 } else { -dq_dx / dp_ref };
        }
    }

    if p.0.is_empty() {
        check_finite(d, &geometry, &terminals, &mut p);
    }
    if p.0.is_empty() {
        Ok((geometry, terminals.into_iter().map(|t| t.expect("every terminal derived")).collect()))
    } else {
        Err(p.0)
    }
}

/// The factor an aneurysm multiplies the reference area by at `x_cm` from the segment's proximal end (as written):
/// a cosine bump 1 + δ·½(1 + cos(2π(x − c)/Ls)) over |x − c| < Ls/2, δ the dilation; 1 elsewhere. Smooth (C¹) at
/// its ends, so the grid sees no step in A0.
fn aneurysm_factor(s: &Segment, x_cm: f64) -> f64 {
    let mut factor = 1.0;
    for l in s.lesions.iter().filter(|l| l.kind == LesionKind::Aneurysm) {
        let z = (x_cm - l.center_cm) / l.length_cm;
        if z.abs() < 0.5 {
            let delta = l.dilation_percent.expect("validated") / 100.0;
            factor *= 1.0 + delta * 0.5 * (1.0 + (2.0 * std::f64::consts::PI * z).cos());
        }
    }
    factor
}

/// The wall of segment `i` at every node: a positive thickness, a wave speed within its range, and a tube law whose
/// area stays positive and finite and whose wave speed stays positive over the pressures a run can reach. One
/// problem per segment, at its first offending node.
fn check_wall(d: &NetworkDescription, i: usize, g: &SegmentGeometry, b: f64, p0: f64, p: &mut Problems) {
    let s = &d.segments[i];
    let rho = d.blood.density_g_cm3;
    let field = if s.young_modulus_dyn_cm2.is_some() { "young_modulus_dyn_cm2" } else { "wave_speed_cm_s" };
    let (lo, hi) = limits::PRESSURE_RANGE_MMHG;
    for j in 0..g.nodes() {
        let (h, c) = (g.thickness_cm[j], g.c0_cm_s[j]);
        if s.young_modulus_dyn_cm2.is_some() && !(h.is_finite() && h > 0.0) {
            p.add(
                segment_label(d, i),
                Some(field),
                format!("the wall thickness at node {j} is {h} cm: it must be positive"),
            );
            return;
        }
        if let Some(why) = limits::WAVE_SPEED.violation(c) {
            p.add(
                segment_label(d, i),
                Some(field),
                format!(
                    "gives the reference wave speed c0 at node {j} (r = {:.4} cm, h = {h} cm), which {why}",
                    g.radius_cm[j]
                ),
            );
            return;
        }
        let law = match g.tube_law {
            TubeLawChoice::Exponential => TubeLaw::elastic(g.area0_cm2[j], c, p0, b, rho),
            TubeLawChoice::Laplace => TubeLaw::laplace(g.area0_cm2[j], c, p0, rho),
        };
        for pressure in [lo, hi] {
            let x = mmhg_to_dyn_cm2(pressure);
            let (a, speed) = (law.area(x), law.wave_speed(x));
            if !(a.is_finite() && a > 0.0 && speed.is_finite() && speed > 0.0) {
                p.add(
                    segment_label(d, i),
                    Some(field),
                    format!(
                        "its tube law at node {j} (c0 = {c:.1} cm/s, A0 = {:.4} cm²) gives area {a:.4e} cm² and wave \
                         speed {speed:.4e} cm/s at {pressure} mmHg: both must stay positive and finite over the \
                         {lo}…{hi} mmHg a run can reach (stiffen the wall)",
                        g.area0_cm2[j]
                    ),
                );
                return;
            }
        }
    }
}

/// A last guard: every derived number the solver reads is finite (and sizes are not negative).
fn check_finite(
    d: &NetworkDescription,
    geometry: &[SegmentGeometry],
    terminals: &[Option<TerminalParameters>],
    p: &mut Problems,
) {
    for (i, g) in geometry.iter().enumerate() {
        let per_node = [("Murray flow", &g.murray_flow_ml_s), ("leakage coefficient", &g.leakage_coefficient)];
        for (what, values) in per_node {
            if let Some(j) = values.iter().position(|v| !v.is_finite()) {
                p.add(
                    segment_label(d, i),
                    Some("murray_k_per_s"),
                    format!("the derived {what} at node {j} is {}: not a finite number", values[j]),
                );
            }
        }
    }
    for t in terminals.iter().flatten() {
        let loc = format!("terminal on segment {}", d.segments[t.segment].id);
        let values = [
            ("Z0", t.z0_cgs / crate::units::DYN_CM2_PER_MMHG, "PRU"),
            ("Rs", t.resistance_cgs / crate::units::DYN_CM2_PER_MMHG, "PRU"),
            ("Cs", t.compliance_cgs * crate::units::DYN_CM2_PER_MMHG, "ml/mmHg"),
            ("flow", t.flow_ml_s, "ml/s"),
        ];
        for (what, v, unit) in values {
            if !v.is_finite() || (what != "flow" && v < 0.0) {
                p.add(&loc, None, format!("the derived {what} is {v} {unit}: not a finite, non-negative number"));
            }
        }
    }
}
