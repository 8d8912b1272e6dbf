//! Units: CGS inside (cm, g, s, dyn), clinical units at the edges.
//!
//! Everything the solver and the derived quantities compute is CGS: pressure in dyn/cm², flow in cm³/s (= ml/s),
//! resistance in dyn·s/cm⁵, compliance in cm⁵/dyn, elastance in dyn/cm⁵. The network description and the CLI speak
//! clinical units (mmHg, ml, L/min, bpm, PRU = mmHg·s/ml, ml/mmHg, mmHg/ml); the conversions live here and only here,
//! so that a factor of 1333.22 is never typed twice.
//!
//! DESIGN §1: 1 mmHg = 1333.22 dyn/cm².

/// dyn/cm² in one mmHg (ρ_Hg g h at 0 °C: 13.5951 g/cm³ · 980.665 cm/s² · 0.1 cm).
pub const DYN_CM2_PER_MMHG: f64 = 1333.22;

/// Pressure: mmHg → dyn/cm².
#[inline]
pub fn mmhg_to_dyn_cm2(p_mmhg: f64) -> f64 {
    p_mmhg * DYN_CM2_PER_MMHG
}

/// Pressure: dyn/cm² → mmHg.
#[inline]
pub fn dyn_cm2_to_mmhg(p: f64) -> f64 {
    p / DYN_CM2_PER_MMHG
}

/// Resistance: PRU (mmHg·s/ml) → dyn·s/cm⁵.
#[inline]
pub fn pru_to_cgs(r_pru: f64) -> f64 {
    r_pru * DYN_CM2_PER_MMHG
}

/// Resistance: dyn·s/cm⁵ → PRU (mmHg·s/ml).
#[inline]
pub fn cgs_to_pru(r: f64) -> f64 {
    r / DYN_CM2_PER_MMHG
}

/// Compliance: ml/mmHg → cm⁵/dyn.
#[inline]
pub fn ml_per_mmhg_to_cgs(c: f64) -> f64 {
    c / DYN_CM2_PER_MMHG
}

/// Compliance: cm⁵/dyn → ml/mmHg.
#[inline]
pub fn cgs_to_ml_per_mmhg(c: f64) -> f64 {
    c * DYN_CM2_PER_MMHG
}

/// Elastance: mmHg/ml → dyn/cm⁵.
#[inline]
pub fn mmhg_per_ml_to_cgs(e: f64) -> f64 {
    e * DYN_CM2_PER_MMHG
}

/// Elastance: dyn/cm⁵ → mmHg/ml.
#[inline]
pub fn cgs_to_mmhg_per_ml(e: f64) -> f64 {
    e / DYN_CM2_PER_MMHG
}

/// Flow: ml/s → L/min.
#[inline]
pub fn ml_s_to_l_min(q: f64) -> f64 {
    q * 60.0 / 1000.0
}

/// Flow: L/min → ml/s.
#[inline]
pub fn l_min_to_ml_s(q: f64) -> f64 {
    q * 1000.0 / 60.0
}

/// Heart rate (beats per minute) → cardiac period in s.
#[inline]
pub fn bpm_to_period_s(hr_bpm: f64) -> f64 {
    60.0 / hr_bpm
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn conversions_round_trip() {
        assert_relative_eq!(dyn_cm2_to_mmhg(mmhg_to_dyn_cm2(93.0)), 93.0, epsilon = 1e-12);
        assert_relative_eq!(cgs_to_pru(pru_to_cgs(1.2)), 1.2, epsilon = 1e-12);
        assert_relative_eq!(cgs_to_ml_per_mmhg(ml_per_mmhg_to_cgs(1.5)), 1.5, epsilon = 1e-12);
        assert_relative_eq!(cgs_to_mmhg_per_ml(mmhg_per_ml_to_cgs(2.5)), 2.5, epsilon = 1e-12);
    }

    #[test]
    fn thesis_values_in_clinical_units() {
        // Table 3.5: C_v = 0.075 cm⁵/dyn is 100 ml/mmHg; Section 3.1.5: 1e4 dyn/cm⁵ is 7.5 mmHg/ml.
        assert_relative_eq!(cgs_to_ml_per_mmhg(0.075), 99.99, epsilon = 0.01);
        assert_relative_eq!(cgs_to_mmhg_per_ml(1.0e4), 7.5007, epsilon = 1e-3);
        // Table 4.6: 1 PRU = 1333.2 dyn·s/cm⁵.
        assert_relative_eq!(pru_to_cgs(1.0), 1333.22, epsilon = 1e-9);
        assert_relative_eq!(ml_s_to_l_min(100.0), 6.0, epsilon = 1e-12);
    }
}
