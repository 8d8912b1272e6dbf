//! The model's governing parameters as a user sets them: named, in clinical units, with nominal values taken from
//! the network description and allowed ranges from the thesis's Table 4.1.
//!
//! This is configuration, kept apart from the solver's state (as in diffsol): a [`Parameters`] value and a
//! [`crate::network::Network`] together determine a run completely. Scale factors (`svr_scale`, `stiffness_scale`,
//! `length_scale`) act on the derived quantities when the solver's model is built (Table 4.1, parameters 22–24):
//! - `svr_scale` multiplies every terminal resistance Rs and every leakage resistance (divides Φ); Z0 and Cs stay;
//! - `stiffness_scale` multiplies Young's modulus: c0 by its square root, and divides every terminal Cs (Section
//!   3.1.4: Cs changes inversely with E);
//! - `length_scale` multiplies every segment length (dx), keeping the node count; Φ is divided by it so that the
//!   mean flows do not change.

use crate::network::NetworkDescription;
use std::fmt;

/// One settable parameter: its name, unit, meaning and allowed range.
#[derive(Debug, Clone, Copy)]
pub struct ParameterInfo {
    pub name: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
    pub min: f64,
    pub max: f64,
}

const DYN: f64 = crate::units::DYN_CM2_PER_MMHG;

/// Every parameter `--set` accepts. Ranges: Table 4.1, converted to clinical units (the elastances' dyn/cm⁵ bounds
/// exactly, so that Section 4.4's 1000–15000 dyn/cm⁵ is inside).
pub const PARAMETERS: &[ParameterInfo] = &[
    ParameterInfo { name: "hr", unit: "bpm", meaning: "heart rate", min: 20.0, max: 200.0 },
    ParameterInfo {
        name: "elv_max",
        unit: "mmHg/ml",
        meaning: "LV peak isovolumic elastance",
        min: 1000.0 / DYN,
        max: 15000.0 / DYN,
    },
    ParameterInfo {
        name: "elv_min",
        unit: "mmHg/ml",
        meaning: "LV diastolic elastance",
        min: 50.0 / DYN,
        max: 500.0 / DYN,
    },
    ParameterInfo { name: "lv_v0", unit: "ml", meaning: "LV zero-pressure volume", min: 0.0, max: 100.0 },
    ParameterInfo { name: "sigma", unit: "s/ml", meaning: "LV ejection-rate factor σ (2.3.21)", min: 0.0, max: 0.005 },
    ParameterInfo { name: "omega", unit: "1", meaning: "systolic fraction of the cycle Ω", min: 0.2, max: 0.8 },
    ParameterInfo { name: "pth", unit: "mmHg", meaning: "transthoracic pressure", min: -20.0, max: 0.0 },
    ParameterInfo {
        name: "pv",
        unit: "mmHg",
        meaning: "initial venous pressure (sets the stressed blood volume)",
        min: 0.0,
        max: 50.0,
    },
    ParameterInfo {
        name: "rv_emax",
        unit: "mmHg/ml",
        meaning: "RV peak elastance",
        min: 500.0 / DYN,
        max: 7500.0 / DYN,
    },
    ParameterInfo {
        name: "rv_emin",
        unit: "mmHg/ml",
        meaning: "RV diastolic elastance",
        min: 50.0 / DYN,
        max: 500.0 / DYN,
    },
    ParameterInfo { name: "c_sinus", unit: "ml/mmHg", meaning: "sinus of Valsalva compliance", min: 0.0133, max: 0.4 },
    ParameterInfo {
        name: "svr_scale",
        unit: "×",
        meaning: "peripheral resistance (Rs and leakage)",
        min: 0.25,
        max: 4.0,
    },
    ParameterInfo { name: "stiffness_scale", unit: "×", meaning: "arterial wall stiffness E", min: 0.5, max: 2.0 },
    ParameterInfo { name: "length_scale", unit: "×", meaning: "arterial segment lengths", min: 0.5, max: 1.5 },
];

/// The governing parameters of one run, in clinical units. The fields are private to the crate: values come only from
/// [`Parameters::nominal`] (the validated network's own) or [`Parameters::set`], which checks each value's range.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    pub(crate) hr_bpm: f64,
    pub(crate) elv_max_mmhg_ml: f64,
    pub(crate) elv_min_mmhg_ml: f64,
    pub(crate) lv_v0_ml: f64,
    pub(crate) sigma_s_ml: f64,
    pub(crate) omega: f64,
    pub(crate) pth_mmhg: f64,
    pub(crate) pv_mmhg: f64,
    pub(crate) rv_emax_mmhg_ml: f64,
    pub(crate) rv_emin_mmhg_ml: f64,
    pub(crate) c_sinus_ml_mmhg: f64,
    pub(crate) svr_scale: f64,
    pub(crate) stiffness_scale: f64,
    pub(crate) length_scale: f64,
}

/// A parameter that cannot be set.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParameterError {
    #[error("unknown parameter `{name}`; known: {}", known_names())]
    Unknown { name: String },
    #[error("{name} = {value} {unit} is outside its allowed range [{min}, {max}] {unit}")]
    OutOfRange { name: &'static str, value: f64, unit: &'static str, min: f64, max: f64 },
    #[error("`{0}` is not NAME=VALUE")]
    Malformed(String),
}

fn known_names() -> String {
    PARAMETERS.iter().map(|p| p.name).collect::<Vec<_>>().join(", ")
}

impl Parameters {
    /// The nominal parameters of a description (scale factors 1). With a prescribed inflow and no `[heart]`, the
    /// heart rate is the inflow's, the venous pressure the fixed `reference.venous_pressure_mmhg`, and the
    /// ventricular parameters the standard case's (they are not used).
    pub fn nominal(network: &crate::network::Network) -> Self {
        Parameters::nominal_of(network.description())
    }

    /// [`Parameters::nominal`] of a description (validated or not: only its heart, inlet and loop are read).
    pub(crate) fn nominal_of(d: &NetworkDescription) -> Self {
        let standard;
        let h = match &d.heart {
            Some(h) => h,
            None => {
                standard = crate::network::standard_case_description().heart.expect("the standard case has a heart");
                &standard
            }
        };
        let hr_bpm = match (&d.heart, &d.inlet) {
            (None, Some(i)) => 60.0 / i.period_s,
            _ => h.heart_rate_bpm,
        };
        let pv_mmhg = match &d.lumped_loop {
            Some(l) => l.initial_venous_pressure_mmhg,
            None => d.reference.venous_pressure_mmhg,
        };
        Parameters {
            hr_bpm,
            elv_max_mmhg_ml: h.left.e_max_mmhg_ml,
            elv_min_mmhg_ml: h.left.e_min_mmhg_ml,
            lv_v0_ml: h.left.v0_ml,
            sigma_s_ml: h.left.viscosity_s_ml,
            omega: h.systolic_fraction,
            pth_mmhg: h.transthoracic_pressure_mmhg,
            pv_mmhg,
            rv_emax_mmhg_ml: h.right.e_max_mmhg_ml,
            rv_emin_mmhg_ml: h.right.e_min_mmhg_ml,
            c_sinus_ml_mmhg: h.sinus_compliance_ml_mmhg,
            svr_scale: 1.0,
            stiffness_scale: 1.0,
            length_scale: 1.0,
        }
    }

    fn slot(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "hr" => &mut self.hr_bpm,
            "elv_max" => &mut self.elv_max_mmhg_ml,
            "elv_min" => &mut self.elv_min_mmhg_ml,
            "lv_v0" => &mut self.lv_v0_ml,
            "sigma" => &mut self.sigma_s_ml,
            "omega" => &mut self.omega,
            "pth" => &mut self.pth_mmhg,
            "pv" => &mut self.pv_mmhg,
            "rv_emax" => &mut self.rv_emax_mmhg_ml,
            "rv_emin" => &mut self.rv_emin_mmhg_ml,
            "c_sinus" => &mut self.c_sinus_ml_mmhg,
            "svr_scale" => &mut self.svr_scale,
            "stiffness_scale" => &mut self.stiffness_scale,
            "length_scale" => &mut self.length_scale,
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

    /// The current value of a named parameter.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.clone().slot(name).map(|v| *v)
    }

    /// Set a named parameter, checking its range.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParameterError> {
        let info = PARAMETERS
            .iter()
            .find(|p| p.name == name)
            .ok_or_else(|| ParameterError::Unknown { name: name.to_string() })?;
        if !(value.is_finite() && value >= info.min && value <= info.max) {
            return Err(ParameterError::OutOfRange {
                name: info.name,
                value,
                unit: info.unit,
                min: info.min,
                max: info.max,
            });
        }
        *self.slot(name).expect("every listed parameter has a slot") = value;
        Ok(())
    }

    /// Parse and apply `NAME=VALUE`.
    pub fn set_from_str(&mut self, assignment: &str) -> Result<(), ParameterError> {
        let (name, value) =
            assignment.split_once('=').ok_or_else(|| ParameterError::Malformed(assignment.to_string()))?;
        let value: f64 = value.trim().parse().map_err(|_| ParameterError::Malformed(assignment.to_string()))?;
        self.set(name.trim(), value)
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
    fn bad_assignments_are_refused_clearly() {
        let mut p = Parameters::nominal_of(&standard_case_description());
        let e = p.set_from_str("heart_rate=70").unwrap_err().to_string();
        assert!(e.contains("unknown parameter `heart_rate`") && e.contains("hr"), "{e}");
        let e = p.set_from_str("hr=500").unwrap_err().to_string();
        assert!(e.contains("hr = 500 bpm is outside its allowed range [20, 200] bpm"), "{e}");
        assert!(p.set_from_str("hr=fast").is_err());
        assert!(p.set_from_str("hr").is_err());
        p.set_from_str(" hr = 60 ").unwrap();
        assert_eq!(p.hr_bpm, 60.0);
    }
}
