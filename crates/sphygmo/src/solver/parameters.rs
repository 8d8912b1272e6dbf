//! The model's parameters as a user sets them: the 27 of the thesis's Table 4.1, named, in clinical units, with
//! nominal values taken from the network description and allowed ranges from Table 4.1 (Section 4.2.1).
//!
//! This is configuration, kept apart from the solver's state (as in diffsol): a [`Parameters`] value, a
//! [`crate::network::Network`] and the solver options together determine a run completely. Parameters 1–21 replace
//! the description's own value (the heart, the loop, the wall's creep amplitude, blood viscosity). Parameters 22–27
//! are Section 4.2.1's whole-network factors, applied when the solver's model is built (`Model::new`):
//! - `length_scale` multiplies every segment length (dx), keeping the node count; Φ is divided by it so that the
//!   mean flows do not change (the thesis's "photocopy enlargement" also scales areas: here the areas stay, so that
//!   the factor is the path length alone, as the estimation's non-dimensionalization with L needs);
//! - `stiffness_scale` multiplies Young's modulus: c0 and Z0 by its square root, and divides every terminal Cs
//!   (Section 3.1.4: Cs changes inversely with E);
//! - `svr_scale` multiplies every terminal resistance Rs and every leakage resistance (divides Φ); Z0 and Cs stay;
//! - `tau_wk`, the terminals' time constant Rs·Cs: every terminal's Cs is multiplied by `tau_wk` over the network's
//!   mean time constant (0.35 s in the standard case). Table 4.1 gives 0.70 in 0.30–1.00 for a "time constant Cs"
//!   where Section 3.1.4 gives 0.35 (DESIGN §6); the range here is Table 4.1's scaled to 0.35: 0.15–0.50 s, so the
//!   nominal sits at Table 4.1's dimensionless 0.57;
//! - `splanchnic_scale`, the autonomic axis / cardiac-output distribution: the splanchnic beds' share of flow at the
//!   reference pressure (the terminals marked `splanchnic`: coeliac, superior and inferior mesenteric in the standard
//!   case) is multiplied by it: their terminal's Z0 + Rs is divided by it (Cs stays: vasomotor tone is a resistance
//!   change); 0 is taken as 0.01 (a bed nearly closed, not a division by zero);
//! - `kc`, the bifurcations' contraction coefficient: the mean of the network's non-unity Kc (0.756 in the standard
//!   case, Table 4.1's 0.75); each daughter's 1 − Kc is multiplied by (1 − kc)/(1 − nominal), so that the branches
//!   continuing their parent's axis stay lossless and kc = 1 removes the contraction losses.

use crate::network::{Network, NetworkDescription};
use crate::units::{mmhg_to_dyn_cm2, DYN_CM2_PER_MMHG as DYN};
use std::fmt;

/// One settable parameter: its Table 4.1 number, name, unit (empty for a dimensionless one), meaning and allowed
/// range.
#[derive(Debug, Clone, Copy)]
pub struct ParameterInfo {
    /// The parameter's number in Table 4.1 (1–27).
    pub number: u8,
    pub name: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
    pub min: f64,
    pub max: f64,
}

const fn info(
    number: u8,
    name: &'static str,
    unit: &'static str,
    meaning: &'static str,
    min: f64,
    max: f64,
) -> ParameterInfo {
    ParameterInfo { number, name, unit, meaning, min, max }
}

/// Every parameter `--set` accepts, in Table 4.1's order. Ranges: Table 4.1, converted to clinical units (the CGS
/// bounds exactly, so that, e.g., Section 4.4's 1000–15000 dyn/cm⁵ is inside).
pub const PARAMETERS: &[ParameterInfo] = &[
    info(1, "hr", "bpm", "heart rate", 20.0, 200.0),
    info(2, "elv_max", "mmHg/ml", "LV peak isovolumic elastance", 1000.0 / DYN, 15000.0 / DYN),
    info(3, "elv_min", "mmHg/ml", "LV diastolic elastance", 50.0 / DYN, 500.0 / DYN),
    info(4, "lv_v0", "ml", "LV zero-pressure volume", 0.0, 100.0),
    info(5, "sigma", "s/ml", "LV viscosity σ, the ejection-rate factor of (2.3.21)", 0.0, 0.005),
    info(6, "rv_emax", "mmHg/ml", "RV peak elastance", 500.0 / DYN, 7500.0 / DYN),
    info(7, "rv_emin", "mmHg/ml", "RV diastolic elastance", 50.0 / DYN, 500.0 / DYN),
    info(8, "rv_v0", "ml", "RV zero-pressure volume", 0.0, 100.0),
    info(9, "omega", "%", "systolic fraction of the cycle Ω (ejection period)", 20.0, 80.0),
    info(10, "pth", "mmHg", "transthoracic pressure", -20.0, 0.0),
    info(11, "c_sinus", "ml/mmHg", "sinus of Valsalva compliance", 1e-5 * DYN, 3e-4 * DYN),
    info(12, "creep_amplitude", "", "viscoelastic wall creep amplitude a of (2.2.28)", 0.0, 1.0),
    info(13, "pv", "mmHg", "venous pressure (the loop's initial one: it sets the stressed blood volume)", 0.0, 50.0),
    info(14, "c_v", "ml/mmHg", "venous compliance", 0.01 * DYN, 0.1 * DYN),
    info(15, "r_v", "PRU", "venous resistance (right-heart inflow)", 1.0 / DYN, 100.0 / DYN),
    info(16, "r_ro", "PRU", "right-heart outflow resistance", 1.0 / DYN, 10.0 / DYN),
    info(17, "c_pa", "ml/mmHg", "pulmonary artery compliance", 0.001 * DYN, 0.01 * DYN),
    info(18, "r_pa", "PRU", "pulmonary artery resistance", 10.0 / DYN, 500.0 / DYN),
    info(19, "c_pv", "ml/mmHg", "pulmonary venous compliance", 0.001 * DYN, 0.01 * DYN),
    info(20, "r_pv", "PRU", "pulmonary venous resistance (left-heart inflow)", 1.0 / DYN, 100.0 / DYN),
    info(21, "viscosity", "cP", "blood viscosity (Table 4.1's 0.01–0.1 poise)", 1.0, 10.0),
    info(22, "length_scale", "×", "arterial segment lengths", 0.5, 1.5),
    info(23, "stiffness_scale", "×", "arterial wall stiffness E", 0.5, 2.0),
    info(24, "svr_scale", "×", "peripheral resistance (terminal Rs and leakage)", 0.25, 4.0),
    info(25, "tau_wk", "s", "terminal windkessel time constant Rs·Cs", 0.15, 0.5),
    info(26, "splanchnic_scale", "×", "autonomic axis: the splanchnic beds' share of cardiac output", 0.0, 2.0),
    info(27, "kc", "", "bifurcation contraction coefficient (mean of the non-unity Kc)", 0.4, 1.0),
];

/// The parameter named `name`, if any.
pub fn parameter_info(name: &str) -> Option<&'static ParameterInfo> {
    PARAMETERS.iter().find(|p| p.name == name)
}

/// The splanchnic beds' flow scale is at least this (`splanchnic_scale` = 0 would divide by zero).
pub const MIN_EFFECTIVE_SPLANCHNIC_SCALE: f64 = 0.01;

/// The model's parameters of one run, in clinical units. The fields are private to the crate: values come only from
/// [`Parameters::nominal`] (the validated network's own) or [`Parameters::set`], which checks each value's range.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    pub(crate) hr_bpm: f64,
    pub(crate) elv_max_mmhg_ml: f64,
    pub(crate) elv_min_mmhg_ml: f64,
    pub(crate) lv_v0_ml: f64,
    pub(crate) sigma_s_ml: f64,
    pub(crate) rv_emax_mmhg_ml: f64,
    pub(crate) rv_emin_mmhg_ml: f64,
    pub(crate) rv_v0_ml: f64,
    pub(crate) omega_percent: f64,
    pub(crate) pth_mmhg: f64,
    pub(crate) c_sinus_ml_mmhg: f64,
    /// The wall's creep amplitude when set; `None` keeps the solver options' own (Table 4.1's 0.3 by default).
    pub(crate) creep_amplitude: Option<f64>,
    pub(crate) pv_mmhg: f64,
    pub(crate) c_v_ml_mmhg: f64,
    pub(crate) r_v_pru: f64,
    pub(crate) r_ro_pru: f64,
    pub(crate) c_pa_ml_mmhg: f64,
    pub(crate) r_pa_pru: f64,
    pub(crate) c_pv_ml_mmhg: f64,
    pub(crate) r_pv_pru: f64,
    pub(crate) viscosity_cp: f64,
    pub(crate) length_scale: f64,
    pub(crate) stiffness_scale: f64,
    pub(crate) svr_scale: f64,
    pub(crate) tau_wk_s: f64,
    pub(crate) splanchnic_scale: f64,
    pub(crate) kc: f64,
    /// The network's own mean terminal time constant (s) and mean non-unity Kc: what `tau_wk` and `kc` scale from.
    pub(crate) tau_wk_nominal_s: f64,
    pub(crate) kc_nominal: f64,
}

/// A parameter that cannot be set.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParameterError {
    #[error("unknown parameter `{name}`; known: {}", known_names())]
    Unknown { name: String },
    #[error("{name} = {value}{} is outside its allowed range [{min}, {max}]{}", unit_suffix(.unit), unit_suffix(.unit))]
    OutOfRange { name: &'static str, value: f64, unit: &'static str, min: f64, max: f64 },
    #[error("`{0}` is not NAME=VALUE")]
    Malformed(String),
    #[error("`{assignment}`: `{value}` is not a number ({name}: allowed range [{min}, {max}]{})", unit_suffix(.unit))]
    NotANumber { assignment: String, value: String, name: &'static str, unit: &'static str, min: f64, max: f64 },
}

/// " unit", or nothing for a dimensionless parameter.
fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

fn known_names() -> String {
    PARAMETERS.iter().map(|p| p.name).collect::<Vec<_>>().join(", ")
}

impl Parameters {
    /// The nominal parameters of a network (scale factors 1, `tau_wk` and `kc` the network's own). With a
    /// prescribed inflow and no `[heart]`, the heart rate is the inflow's, the venous pressure the fixed
    /// `reference.venous_pressure_mmhg`, and the ventricular parameters the standard case's (they are not used);
    /// without a `[loop]`, the loop's are the standard case's (not used either).
    pub fn nominal(network: &Network) -> Self {
        let mut p = Parameters::nominal_of(network.description());
        let taus: Vec<f64> = network
            .terminals()
            .iter()
            .map(|t| t.resistance_cgs * t.compliance_cgs)
            .filter(|tau| tau.is_finite() && *tau > 0.0)
            .collect();
        if !taus.is_empty() {
            p.tau_wk_nominal_s = taus.iter().sum::<f64>() / taus.len() as f64;
            p.tau_wk_s = p.tau_wk_nominal_s;
        }
        p
    }

    /// [`Parameters::nominal`] of a description (validated or not: only its heart, inlet, loop, blood, terminals and
    /// junctions are read; the time constant is the description's mean stated one).
    pub(crate) fn nominal_of(d: &NetworkDescription) -> Self {
        let standard = crate::network::standard_case_description();
        let h = d.heart.as_ref().unwrap_or_else(|| standard.heart.as_ref().expect("the standard case has a heart"));
        let l = d.lumped_loop.as_ref().unwrap_or_else(|| standard.lumped_loop.as_ref().expect("and a loop"));
        let hr_bpm = match (&d.heart, &d.inlet) {
            (None, Some(i)) => 60.0 / i.period_s,
            _ => h.heart_rate_bpm,
        };
        let pv_mmhg = match &d.lumped_loop {
            Some(l) => l.initial_venous_pressure_mmhg,
            None => d.reference.venous_pressure_mmhg,
        };
        let kcs: Vec<f64> =
            d.junctions.iter().flat_map(|j| &j.daughters).map(|x| x.contraction).filter(|&k| k < 1.0).collect();
        let kc_nominal = if kcs.is_empty() { 1.0 } else { kcs.iter().sum::<f64>() / kcs.len() as f64 };
        let stated: Vec<f64> = d.terminals.iter().filter_map(|t| t.time_constant_s).collect();
        let tau = if stated.is_empty() { 0.35 } else { stated.iter().sum::<f64>() / stated.len() as f64 };
        Parameters {
            hr_bpm,
            elv_max_mmhg_ml: h.left.e_max_mmhg_ml,
            elv_min_mmhg_ml: h.left.e_min_mmhg_ml,
            lv_v0_ml: h.left.v0_ml,
            sigma_s_ml: h.left.viscosity_s_ml,
            rv_emax_mmhg_ml: h.right.e_max_mmhg_ml,
            rv_emin_mmhg_ml: h.right.e_min_mmhg_ml,
            rv_v0_ml: h.right.v0_ml,
            omega_percent: 100.0 * h.systolic_fraction,
            pth_mmhg: h.transthoracic_pressure_mmhg,
            c_sinus_ml_mmhg: h.sinus_compliance_ml_mmhg,
            creep_amplitude: None,
            pv_mmhg,
            c_v_ml_mmhg: l.venous_compliance_ml_mmhg,
            r_v_pru: l.venous_resistance_pru,
            r_ro_pru: l.right_outflow_resistance_pru,
            c_pa_ml_mmhg: l.pulmonary_artery_compliance_ml_mmhg,
            r_pa_pru: l.pulmonary_artery_resistance_pru,
            c_pv_ml_mmhg: l.pulmonary_venous_compliance_ml_mmhg,
            r_pv_pru: l.pulmonary_venous_resistance_pru,
            viscosity_cp: 100.0 * d.blood.viscosity_poise,
            length_scale: 1.0,
            stiffness_scale: 1.0,
            svr_scale: 1.0,
            tau_wk_s: tau,
            splanchnic_scale: 1.0,
            kc: kc_nominal,
            tau_wk_nominal_s: tau,
            kc_nominal,
        }
    }

    /// The slot of a parameter stored as a plain value (all but `creep_amplitude`).
    fn slot(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "hr" => &mut self.hr_bpm,
            "elv_max" => &mut self.elv_max_mmhg_ml,
            "elv_min" => &mut self.elv_min_mmhg_ml,
            "lv_v0" => &mut self.lv_v0_ml,
            "sigma" => &mut self.sigma_s_ml,
            "rv_emax" => &mut self.rv_emax_mmhg_ml,
            "rv_emin" => &mut self.rv_emin_mmhg_ml,
            "rv_v0" => &mut self.rv_v0_ml,
            "omega" => &mut self.omega_percent,
            "pth" => &mut self.pth_mmhg,
            "c_sinus" => &mut self.c_sinus_ml_mmhg,
            "pv" => &mut self.pv_mmhg,
            "c_v" => &mut self.c_v_ml_mmhg,
            "r_v" => &mut self.r_v_pru,
            "r_ro" => &mut self.r_ro_pru,
            "c_pa" => &mut self.c_pa_ml_mmhg,
            "r_pa" => &mut self.r_pa_pru,
            "c_pv" => &mut self.c_pv_ml_mmhg,
            "r_pv" => &mut self.r_pv_pru,
            "viscosity" => &mut self.viscosity_cp,
            "length_scale" => &mut self.length_scale,
            "stiffness_scale" => &mut self.stiffness_scale,
            "svr_scale" => &mut self.svr_scale,
            "tau_wk" => &mut self.tau_wk_s,
            "splanchnic_scale" => &mut self.splanchnic_scale,
            "kc" => &mut self.kc,
            _ => return None,
        })
    }

    /// Heart rate (bpm).
    pub fn hr_bpm(&self) -> f64 {
        self.hr_bpm
    }

    /// The left ventricle's zero-pressure volume (ml).
    pub fn lv_v0_ml(&self) -> f64 {
        self.lv_v0_ml
    }

    /// The venous pressure (mmHg): the lumped loop's initial venous pressure, or the reduced model's CVP.
    pub fn pv_mmhg(&self) -> f64 {
        self.pv_mmhg
    }

    /// The scale of every peripheral resistance (terminals and leakage).
    pub fn svr_scale(&self) -> f64 {
        self.svr_scale
    }

    /// The systolic fraction Ω of the cycle (a fraction, not %).
    pub fn systolic_fraction(&self) -> f64 {
        0.01 * self.omega_percent
    }

    /// Blood viscosity (poise, CGS).
    pub fn viscosity_poise(&self) -> f64 {
        0.01 * self.viscosity_cp
    }

    /// The wall's creep amplitude, if set (else the solver options' own stands).
    pub fn creep_amplitude(&self) -> Option<f64> {
        self.creep_amplitude
    }

    /// The factor on the splanchnic beds' flow (`splanchnic_scale`, at least [`MIN_EFFECTIVE_SPLANCHNIC_SCALE`]).
    pub fn effective_splanchnic_scale(&self) -> f64 {
        self.splanchnic_scale.max(MIN_EFFECTIVE_SPLANCHNIC_SCALE)
    }

    /// The factor on every terminal's Cs from `tau_wk`.
    pub(crate) fn terminal_compliance_factor(&self) -> f64 {
        if self.tau_wk_nominal_s > 0.0 {
            self.tau_wk_s / self.tau_wk_nominal_s
        } else {
            1.0
        }
    }

    /// A daughter's contraction coefficient under `kc`: its 1 − Kc scaled by (1 − kc)/(1 − the network's mean).
    pub(crate) fn contraction_coefficient(&self, network_kc: f64) -> f64 {
        if network_kc >= 1.0 || self.kc_nominal >= 1.0 {
            return network_kc;
        }
        1.0 - (1.0 - network_kc) * (1.0 - self.kc) / (1.0 - self.kc_nominal)
    }

    /// The peripheral resistance seen from the root at the reference state under these parameters (dyn·s/cm⁵): the
    /// network's, with the splanchnic beds' flow scaled by `splanchnic_scale`, times `svr_scale`.
    pub fn peripheral_resistance_cgs(&self, network: &Network) -> f64 {
        let r = &network.description().reference;
        let splanchnic: f64 = network
            .terminals()
            .iter()
            .filter(|t| t.splanchnic)
            .map(|t| network.multiplicity(t.segment) * t.flow_ml_s)
            .sum();
        let total = network.total_flow_ml_s() + (self.effective_splanchnic_scale() - 1.0) * splanchnic;
        self.svr_scale * mmhg_to_dyn_cm2(r.pressure_mmhg - r.venous_pressure_mmhg) / total
    }

    /// The current value of a named parameter (`creep_amplitude`: Table 4.1's 0.3 where not set).
    pub fn get(&self, name: &str) -> Option<f64> {
        if name == "creep_amplitude" {
            return Some(self.creep_amplitude.unwrap_or(crate::kernels::creep::CreepParameters::thesis().a));
        }
        self.clone().slot(name).map(|v| *v)
    }

    /// Set a named parameter, checking its range.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParameterError> {
        let info = parameter_info(name).ok_or_else(|| ParameterError::Unknown { name: name.to_string() })?;
        if !(value.is_finite() && value >= info.min && value <= info.max) {
            return Err(ParameterError::OutOfRange {
                name: info.name,
                value,
                unit: info.unit,
                min: info.min,
                max: info.max,
            });
        }
        if name == "creep_amplitude" {
            self.creep_amplitude = Some(value);
        } else {
            *self.slot(name).expect("every listed parameter has a slot") = value;
        }
        Ok(())
    }

    /// Parse and apply `NAME=VALUE`.
    pub fn set_from_str(&mut self, assignment: &str) -> Result<(), ParameterError> {
        let (name, value) =
            assignment.split_once('=').ok_or_else(|| ParameterError::Malformed(assignment.to_string()))?;
        let (name, value) = (name.trim(), value.trim());
        let info = parameter_info(name).ok_or_else(|| ParameterError::Unknown { name: name.to_string() })?;
        let number: f64 = value.parse().map_err(|_| ParameterError::NotANumber {
            assignment: assignment.to_string(),
            value: value.to_string(),
            name: info.name,
            unit: info.unit,
            min: info.min,
            max: info.max,
        })?;
        self.set(name, number)
    }
}

impl fmt::Display for Parameters {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for info in PARAMETERS {
            writeln!(f, "{:<16} {:>10.4} {}", info.name, self.get(info.name).unwrap(), info.unit)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::standard_case_description;

    #[test]
    fn every_listed_parameter_round_trips_and_nominal_is_in_range() {
        let d = standard_case_description();
        let nominal = Parameters::nominal_of(&d);
        for info in PARAMETERS {
            let v = nominal.get(info.name).unwrap();
            assert!(v >= info.min && v <= info.max, "{} nominal {v} outside [{}, {}]", info.name, info.min, info.max);
            let mut p = nominal.clone();
            let mid = 0.5 * (info.min + info.max);
            p.set(info.name, mid).unwrap();
            assert_eq!(p.get(info.name), Some(mid));
        }
    }

    #[test]
    fn the_27_parameters_of_table_4_1_in_order() {
        assert_eq!(PARAMETERS.len(), 27);
        for (k, p) in PARAMETERS.iter().enumerate() {
            assert_eq!(p.number as usize, k + 1, "{}", p.name);
            assert!(p.min < p.max, "{}", p.name);
            assert_eq!(PARAMETERS.iter().filter(|q| q.name == p.name).count(), 1, "{} listed twice", p.name);
        }
        // The thesis's CGS bounds, exactly.
        let c_v = parameter_info("c_v").unwrap();
        assert_eq!((c_v.min, c_v.max), (0.01 * DYN, 0.1 * DYN));
        let r_pa = parameter_info("r_pa").unwrap();
        assert!((r_pa.max * DYN - 500.0).abs() < 1e-9);
        // The standard case's nominal values where Table 4.1 states them.
        let p = Parameters::nominal(&crate::network::standard_case());
        for (name, table_4_1) in [
            ("hr", 72.0),
            ("omega", 50.0),
            ("pth", -5.0),
            ("viscosity", 4.0),
            ("creep_amplitude", 0.3),
            ("c_v", 0.075 * DYN),
            ("r_pa", 106.66 / DYN),
            ("tau_wk", 0.35),
        ] {
            let v = p.get(name).unwrap();
            assert!((v - table_4_1).abs() < 1e-3 * table_4_1.abs(), "{name}: {v} vs {table_4_1}");
        }
        // Kc: the mean of the non-unity coefficients, 0.85 three times and 0.7 five times.
        assert!((p.get("kc").unwrap() - (3.0 * 0.85 + 5.0 * 0.7) / 8.0).abs() < 1e-12);
    }

    #[test]
    fn whole_network_factors_map_as_documented() {
        let net = crate::network::standard_case();
        let mut p = Parameters::nominal(&net);
        // Kc: nominal keeps every coefficient, 1 removes the losses, the continuing daughters stay 1.
        assert!((p.contraction_coefficient(0.7) - 0.7).abs() < 1e-12);
        p.set("kc", 1.0).unwrap();
        assert_eq!((p.contraction_coefficient(0.7), p.contraction_coefficient(1.0)), (1.0, 1.0));
        p.set("kc", 0.4).unwrap();
        let k = p.contraction_coefficient(0.85);
        assert!(k > 0.0 && k < 0.85);
        // τ: Cs scales with it.
        p.set("tau_wk", 0.5).unwrap();
        assert!((p.terminal_compliance_factor() - 0.5 / 0.35).abs() < 1e-12);
        // The splanchnic share: the peripheral resistance rises when the beds close, by their share of the flow.
        let r0 = Parameters::nominal(&net).peripheral_resistance_cgs(&net);
        assert!((r0 - net.peripheral_resistance_cgs()).abs() < 1e-9 * r0);
        p.set("splanchnic_scale", 0.0).unwrap();
        let spl: f64 = net.terminals().iter().filter(|t| t.splanchnic).map(|t| t.flow_ml_s).sum();
        assert!(spl > 5.0, "the standard case marks its splanchnic beds: {spl} ml/s");
        let q = net.total_flow_ml_s();
        let expected = r0 * q / (q - (1.0 - MIN_EFFECTIVE_SPLANCHNIC_SCALE) * spl) * p.svr_scale;
        assert!((p.peripheral_resistance_cgs(&net) - expected).abs() < 1e-9 * expected);
    }

    #[test]
    fn bad_assignments_are_refused_clearly() {
        let mut p = Parameters::nominal_of(&standard_case_description());
        let e = p.set_from_str("heart_rate=70").unwrap_err().to_string();
        assert!(e.contains("unknown parameter `heart_rate`") && e.contains("hr"), "{e}");
        let e = p.set_from_str("hr=500").unwrap_err().to_string();
        assert!(e.contains("hr = 500 bpm is outside its allowed range [20, 200] bpm"), "{e}");
        let e = p.set_from_str("c_v=lots").unwrap_err().to_string();
        assert!(e.contains("`lots` is not a number") && e.contains("ml/mmHg") && e.contains("[13.3322"), "{e}");
        let e = p.set_from_str("omega=0.4").unwrap_err().to_string();
        assert!(e.contains("omega = 0.4 % is outside its allowed range [20, 80] %"), "{e}");
        assert!(p.set_from_str("hr").is_err());
        p.set_from_str(" hr = 60 ").unwrap();
        assert_eq!(p.hr_bpm, 60.0);
    }
}
