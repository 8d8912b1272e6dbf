//! Boileau et al. 2015's benchmarks of 1-D blood flow models (Benchmarks 2–4: common carotid, upper thoracic aorta,
//! aortic bifurcation) against their 3-D fluid–structure reference: the error measures, the alignment of cycles and
//! the paper's 1-D walls. Reading the reference files and running the cases is `sphygmo benchmark boileau`'s.
//!
//! The measures (Boileau et al. 2015, Section 3, after Xiao, Alastruey and Figueroa 2014), over the n samples of
//! one cycle:
//! - pressure: ε_RMS = √(Σ((P − P3D)/P3D)²/n), ε_MAX = max|P − P3D|/P3D, ε_SYS = |max P − max P3D|/max P3D,
//!   ε_DIAS = |min P − min P3D|/min P3D;
//! - flow, normalized by the reference's maximum: ε_RMS = √(Σ((Q − Q3D)/max Q3D)²/n), ε_MAX = max|Q − Q3D|/max Q3D,
//!   ε_SYS = |max Q − max Q3D|/max Q3D, ε_DIAS = |min Q − min Q3D|/max Q3D.

use crate::network::{Network, NetworkError};
use crate::units::DYN_CM2_PER_MMHG;
use std::fmt::Write as _;

/// kPa in mmHg.
pub const KPA_TO_MMHG: f64 = 1e4 / DYN_CM2_PER_MMHG;

/// A paper wall that cannot be put on a network.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BoileauError {
    #[error("{0}")]
    Wall(String),
    #[error(transparent)]
    Network(#[from] NetworkError),
}

macro_rules! wall_error {
    ($($arg:tt)*) => { BoileauError::Wall(format!($($arg)*)) };
}

/// A vessel wall of the paper's 1-D configuration: lumen radius r_d and wall thickness h at the diastolic reference
/// pressure P_d, with the Laplace law P = P_d + β(√A − √A_d), β = (4/3)√π E h / A_d.
///
/// These are the values the paper's 1-D results obey: the FV files' radius change is zero at P = P_d (their first
/// row) and its slope dr/dP equals 3r_d²/(4Eh) to five digits (0.10750 and 0.05357 mm/kPa in B4, 0.032143 in B2,
/// 0.22500 in B3), and the zero-pressure radius r_d − P_d·3r_d²/(4Eh) is openBF's R0 to 0.01 mm. openBF's h0 is not
/// the matching zero-pressure thickness h(r0/r_d)², so its β is stiffer by 1.0 % (B3), 2.6 % (B2) and 12 % (B4).
#[derive(Debug, Clone, PartialEq)]
pub struct PaperWall {
    pub label: &'static str,
    pub radius_mm: f64,
    pub thickness_mm: f64,
    pub reference_kpa: f64,
}

/// One cycle of pressure (mmHg) and flow (ml/s) at 1 ms, and the radius change (mm) where the file has it.
#[derive(Debug, Clone, PartialEq)]
pub struct Cycle {
    pub p: Vec<f64>,
    pub q: Vec<f64>,
    pub dr: Vec<f64>,
}

/// The least-squares slope of the radius change against pressure (mm/kPa): the wall's radial compliance. For the
/// Laplace law r = r0 + (P − P0)/(β√π), a constant.
pub fn radial_compliance_mm_per_kpa(c: &Cycle) -> Option<f64> {
    if c.dr.len() != c.p.len() || c.p.is_empty() {
        return None;
    }
    let n = c.p.len() as f64;
    let p: Vec<f64> = c.p.iter().map(|x| x / KPA_TO_MMHG).collect();
    let (mp, md) = (p.iter().sum::<f64>() / n, c.dr.iter().sum::<f64>() / n);
    let sxy: f64 = p.iter().zip(&c.dr).map(|(x, y)| (x - mp) * (y - md)).sum();
    let sxx: f64 = p.iter().map(|x| (x - mp).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The circular shift s (samples, |s| ≤ 200) for which x[(i − s) mod n] best matches r(i) in RMS.
pub fn best_shift(x: &[f64], r: &[f64]) -> isize {
    let n = x.len().min(r.len());
    let rms = |s: isize| -> f64 {
        (0..n).map(|i| (x[(i as isize - s).rem_euclid(n as isize) as usize] - r[i]).powi(2)).sum::<f64>()
    };
    (-200..=200).min_by(|&a, &b| rms(a).total_cmp(&rms(b))).unwrap_or(0)
}

pub fn shifted(c: &Cycle, s: isize) -> Cycle {
    let n = c.p.len() as isize;
    let pick = |v: &[f64]| (0..n).map(|i| v[(i - s).rem_euclid(n) as usize]).collect();
    Cycle { p: pick(&c.p), q: pick(&c.q), dr: if c.dr.is_empty() { Vec::new() } else { pick(&c.dr) } }
}

pub const MEASURES: [&str; 8] = ["P RMS", "P MAX", "P SYS", "P DIAS", "Q RMS", "Q MAX", "Q SYS", "Q DIAS"];

/// The eight relative errors (percent) of `x` against the reference `r`, in [`MEASURES`] order.
pub fn relative_errors(x: &Cycle, r: &Cycle) -> [f64; 8] {
    let n = r.p.len().min(x.p.len()) as f64;
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let pairs = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(a, b)| (*a, *b)).collect::<Vec<_>>();
    let pp = pairs(&x.p, &r.p);
    let qq = pairs(&x.q, &r.q);
    let qmax = max(&r.q);
    let p_rms = (pp.iter().map(|(a, b)| ((a - b) / b).powi(2)).sum::<f64>() / n).sqrt();
    let p_max = pp.iter().map(|(a, b)| ((a - b) / b).abs()).fold(0.0, f64::max);
    let p_sys = ((max(&x.p) - max(&r.p)) / max(&r.p)).abs();
    let p_dias = ((min(&x.p) - min(&r.p)) / min(&r.p)).abs();
    let q_rms = (qq.iter().map(|(a, b)| ((a - b) / qmax).powi(2)).sum::<f64>() / n).sqrt();
    let q_max = qq.iter().map(|(a, b)| ((a - b) / qmax).abs()).fold(0.0, f64::max);
    let q_sys = ((max(&x.q) - qmax) / qmax).abs();
    let q_dias = ((min(&x.q) - min(&r.q)) / qmax).abs();
    [p_rms, p_max, p_sys, p_dias, q_rms, q_max, q_sys, q_dias].map(|e| 100.0 * e)
}

/// Replace the imported walls by the paper's: the same Laplace law written about P = 0 (sphygmo's reference
/// pressure for imported networks, openBF's Pext), with the zero-pressure radius r0 = r_d − P_d/(β√π) and the
/// thickness h·(r0/r_d)², which keep β = (4/3)√π E h / A_d. Returns the network and a line per vessel saying how much
/// stiffer openBF's YAML wall was.
pub fn with_paper_walls(net: Network, walls: &[PaperWall]) -> Result<(Network, String), BoileauError> {
    let mut d = net.description().clone();
    let mut note = String::new();
    for wall in walls {
        let Some(seg) = d.segments.iter_mut().find(|s| s.name == wall.label) else {
            return Err(wall_error!("the benchmark's vessel {} is not in the configuration", wall.label));
        };
        let (Some(e), Some(h_yaml)) = (seg.young_modulus_dyn_cm2, seg.wall_thickness_cm) else {
            return Err(wall_error!(
                "vessel {}: the configuration gives no Young's modulus and wall thickness",
                wall.label
            ));
        };
        let (r_d, h, p_d) = (0.1 * wall.radius_mm, 0.1 * wall.thickness_mm, 1e4 * wall.reference_kpa);
        let compliance = 3.0 * r_d * r_d / (4.0 * e * h); // dr/dP = 1/(β√π), cm per dyn/cm²
        let r0 = r_d - p_d * compliance;
        let r_yaml = (seg.proximal_area_cm2 / std::f64::consts::PI).sqrt();
        if seg.proximal_area_cm2 != seg.distal_area_cm2 {
            return Err(wall_error!(
                "vessel {}: the configuration tapers it, but the paper's vessel is uniform",
                wall.label
            ));
        }
        if (r0 / r_yaml - 1.0).abs() > 0.01 {
            return Err(wall_error!(
                "vessel {}: the configuration's radius {:.4} mm is not the paper's zero-pressure radius {:.4} mm",
                wall.label,
                10.0 * r_yaml,
                10.0 * r0
            ));
        }
        let compliance_yaml = 3.0 * r_yaml * r_yaml / (4.0 * e * h_yaml);
        let _ = writeln!(
            note,
            "  {}: paper wall r {:.2} mm, h {:.3} mm at {:.2} kPa (zero-pressure r0 {:.4} mm, h0 {:.4} mm); openBF's \
             R0 {:.4} mm, h0 {:.4} mm: β {:+.1} %",
            wall.label,
            wall.radius_mm,
            wall.thickness_mm,
            wall.reference_kpa,
            10.0 * r0,
            10.0 * h * (r0 / r_d).powi(2),
            10.0 * r_yaml,
            10.0 * h_yaml,
            100.0 * (compliance / compliance_yaml - 1.0)
        );
        let area = std::f64::consts::PI * r0 * r0;
        seg.proximal_area_cm2 = area;
        seg.distal_area_cm2 = area;
        seg.wall_thickness_cm = Some(h * (r0 / r_d).powi(2));
    }
    Ok((Network::new(d)?, note))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import::openbf;

    /// Benchmark 4's parent vessel as openBF's YAML gives it, alone, with a resistance outlet.
    fn parent_vessel(r0_m: f64) -> Network {
        let yaml = format!(
            "project_name: t\ninlet_file: t.dat\nblood:\n  rho: 1060.0\n  mu: 4.0e-3\nsolver:\n  Ccfl: 0.9\n  \
             cycles: 10\n  convergence_tolerance: 1.0\nnetwork:\n  - label: parent\n    sn: 1\n    tn: 2\n    \
             L: 8.6e-2\n    E: 500.0e3\n    R0: {r0_m}\n    h0: 0.9e-3\n    Rt: 0.0\n"
        );
        let samples = openbf::parse_inlet("0.0 1e-6\n0.5 2e-6\n1.0 1e-6\n").unwrap();
        Network::new(openbf::import(&yaml, &samples).unwrap().description).unwrap()
    }

    /// β of segment 0's Laplace law as the solver holds it (through c0 and A0), and the pressure it gives at area a.
    fn law(net: &Network) -> (f64, impl Fn(f64) -> f64) {
        let g = &net.geometry()[0];
        let rho = net.description().blood.density_g_cm3;
        let (beta, a0) = (2.0 * rho * g.c0_cm_s[0].powi(2) / g.area0_cm2[0].sqrt(), g.area0_cm2[0]);
        (beta, move |a: f64| beta * (a.sqrt() - a0.sqrt()))
    }

    #[test]
    fn the_paper_wall_passes_through_its_diastolic_point_with_its_compliance() {
        let wall = PaperWall { label: "parent", radius_mm: 8.6, thickness_mm: 1.032, reference_kpa: 9.4667 };
        let (net, note) = with_paper_walls(parent_vessel(0.7581e-2), std::slice::from_ref(&wall)).unwrap();
        let (beta, pressure) = law(&net);
        // P(A_d) = P_d, and dr/dP = 1/(β√π) = 3 r_d²/(4 E h) = 0.10750 mm/kPa (the FV file's slope).
        let r_d = 0.86;
        let p_d = pressure(std::f64::consts::PI * r_d * r_d);
        assert!((p_d / 9.4667e4 - 1.0).abs() < 1e-9, "P(r_d) = {p_d} dyn/cm²");
        let mm_per_kpa = 1e4 * 10.0 / (beta * std::f64::consts::PI.sqrt());
        assert!((mm_per_kpa - 0.107500).abs() < 1e-6, "{mm_per_kpa}");
        // openBF's h0 = 0.9 mm made β 12.2 % stiffer than this.
        assert!(note.contains("β +12.2 %"), "{note}");
    }

    #[test]
    fn a_paper_wall_for_another_vessel_is_refused() {
        let wall = PaperWall { label: "parent", radius_mm: 8.6, thickness_mm: 1.032, reference_kpa: 9.4667 };
        let e = with_paper_walls(parent_vessel(0.6e-2), &[wall]).expect_err("a 6 mm vessel is not the paper's");
        assert!(e.to_string().contains("not the paper's zero-pressure radius 7.5823 mm"), "{e}");
        let other = PaperWall { label: "d1", radius_mm: 6.0, thickness_mm: 0.72, reference_kpa: 9.4667 };
        let e = with_paper_walls(parent_vessel(0.7581e-2), &[other]).expect_err("no vessel d1");
        assert!(e.to_string().contains("d1 is not in the configuration"), "{e}");
    }
}
