//! Young and Tsai's lumped pressure drop across a stenosis (Young & Tsai 1973, J Biomech 6:395 and 6:547), in the
//! form Stergiopulos, Young and Rogge (1992, J Biomech 25:1477) couple to a 1-D arterial model:
//!
//!   ΔP = (Kv μ / (A0 D0)) Q + (Kt ρ / (2 A0²)) (A0/As − 1)² |Q| Q + (Ku ρ Ls / A0) dQ/dt,
//!
//! with Kv = 32 (0.83 Ls + 1.64 Ds) (A0/As)² / D0 (the viscous term of a Poiseuille flow through an effective length
//! La = 0.83 Ls + 1.64 Ds of the throat), Kt = 1.52 (the expansion loss of the jet past the throat) and Ku = 1.2 (the
//! inertia of the blood in and around the stenosis). A0, D0 are the unobstructed vessel's reference area and
//! diameter, As, Ds the throat's, Ls the stenosis's length; ΔP = P_proximal − P_distal, Q > 0 toward the distal part.
//! The viscous and turbulent terms are odd in Q, so reversed flow drops the pressure the other way (the sign
//! convention of Stergiopulos et al.; the law's fit was made for forward flow).
//!
//! The solver adds ΔP to the energy equation of a stenosis junction ([`super::junction`]), with dQ/dt by backward
//! Euler over the step, so the inertial term is integrated implicitly (unconditionally stable).

/// Kt, the turbulent (expansion) coefficient.
pub const KT: f64 = 1.52;
/// Ku, the inertial coefficient.
pub const KU: f64 = 1.2;

/// The law's three coefficients for one stenosis, CGS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StenosisModel {
    /// Kv μ / (A0 D0) (dyn·s/cm⁵).
    pub viscous: f64,
    /// Kt ρ (A0/As − 1)² / (2 A0²) (dyn·s²/cm⁸).
    pub turbulent: f64,
    /// Ku ρ Ls / A0 (dyn·s²/cm⁵).
    pub inertance: f64,
}

impl StenosisModel {
    /// The law for a stenosis of length `ls_cm` reducing the reference area `a0_cm2` by `area_reduction` (a
    /// fraction in (0, 1)), in blood of density `rho` and viscosity `mu` (P).
    pub fn young_tsai(a0_cm2: f64, area_reduction: f64, ls_cm: f64, rho: f64, mu: f64) -> StenosisModel {
        let as_cm2 = a0_cm2 * (1.0 - area_reduction);
        let diameter = |a: f64| 2.0 * (a / std::f64::consts::PI).sqrt();
        let (d0, ds) = (diameter(a0_cm2), diameter(as_cm2));
        let ratio = a0_cm2 / as_cm2;
        let kv = 32.0 * (0.83 * ls_cm + 1.64 * ds) * ratio * ratio / d0;
        StenosisModel {
            viscous: kv * mu / (a0_cm2 * d0),
            turbulent: KT * rho / (2.0 * a0_cm2 * a0_cm2) * (ratio - 1.0).powi(2),
            inertance: KU * rho * ls_cm / a0_cm2,
        }
    }

    /// ΔP (dyn/cm²) at flow `q` (ml/s) changing at `dq_dt` (ml/s²).
    #[inline]
    pub fn pressure_drop(&self, q: f64, dq_dt: f64) -> f64 {
        self.viscous * q + self.turbulent * q.abs() * q + self.inertance * dq_dt
    }

    /// The steady part of ΔP (no dQ/dt).
    #[inline]
    pub fn steady_pressure_drop(&self, q: f64) -> f64 {
        self.pressure_drop(q, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coefficients_match_a_hand_computation() {
        // A0 = π cm² (D0 = 2 cm), 75 % reduction: As = π/4 cm², Ds = 1 cm, A0/As = 4; Ls = 2 cm.
        let m = StenosisModel::young_tsai(std::f64::consts::PI, 0.75, 2.0, 1.0, 0.04);
        let kv = 32.0 * (0.83 * 2.0 + 1.64 * 1.0) * 16.0 / 2.0; // 844.8
        assert!((m.viscous - kv * 0.04 / (std::f64::consts::PI * 2.0)).abs() < 1e-9 * m.viscous);
        let pi2 = std::f64::consts::PI.powi(2);
        assert!((m.turbulent - 1.52 * 9.0 / (2.0 * pi2)).abs() < 1e-12);
        assert!((m.inertance - 1.2 * 2.0 / std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn reversed_flow_reverses_the_drop() {
        let m = StenosisModel::young_tsai(0.5, 0.75, 2.0, 1.04, 0.04);
        assert!(m.steady_pressure_drop(5.0) > 0.0);
        assert_eq!(m.steady_pressure_drop(-5.0), -m.steady_pressure_drop(5.0));
    }
}
