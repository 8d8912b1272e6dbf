//! The physiological parameter space of Section 4.4, and the named presets of it ([`SpacePreset`]).
//!
//! **The six parameters** (Table 4.6), in the units the thesis gives their ranges in: heart rate HR (bpm), peak
//! isovolumic LV elastance E_lv,max (dyn/cm⁵), end-diastolic volume EDV (ml), ejection period Ω (fraction of the
//! cycle), central venous pressure CVP (mmHg) and systemic vascular resistance SVR (PRU, an absolute resistance).
//! Section 4.4's ranges: HR 40–110 bpm, E_lv,max 1000–15000 dyn/cm⁵, EDV 30–120 ml, Ω 30–60 %, CVP 0–30 mmHg,
//! SVR 0.5–2.0 PRU ([`ParameterSpace::thesis`]).
//!
//! **Presets** ([`SpacePreset`], issue #16): `thesis` is Section 4.4's space and screening exactly (MAP 50–90 mmHg,
//! CO 50–110 ml/s); `physiological`, the CLI's and Python's default, widens it to hold normotensive and
//! hypertensive adults: EDV 50–200 ml, CVP 0–20 mmHg, SVR 0.5–2.5 PRU, MAP 50–140 mmHg, CO 2.5–9 L/min
//! (41.67–150 ml/s), HR, E_lv,max and Ω as the thesis's. The thesis's space excludes sphygmo's own standard case
//! (root MAP 101.6 mmHg, EDV 131.5 ml).
//!
//! **Units at the edge.** The space, its points and a library's files keep these (the thesis's) units inside
//! ([`Axis::unit`], [`Axis::name`]); everything a user types or reads is in the clinical units
//! ([`Axis::clinical_unit`]: E_lv,max in mmHg/ml, Ω in % of the cycle) under the names [`Axis::short_name`]
//! (`hr`, `elv_max`, `edv`, `omega`, `cvp`, `svr`) or [`Axis::column_name`] (`hr_bpm`, `elv_max_mmhg_ml`, `edv_ml`,
//! `omega_percent`, `cvp_mmhg`, `svr_pru`); [`Axis::parse_user_value`] reads them (and the old `elv_max_dyn_cm5`,
//! in dyn/cm⁵) and [`Axis::to_clinical`] writes them.
//!
//! **Mapping to the model** ([`model_parameters`]): HR, E_lv,max (converted to mmHg/ml), Ω and CVP (the constant
//! venous pressure `pv` of the reduced circulation) set the parameters of those names; SVR sets
//! `svr_scale` = SVR / the network's peripheral resistance (so it scales every terminal resistance and the leakage
//! together, Table 4.6's "Φ and R_s, where ΦR_s/L = constant"); EDV is the reduced circulation's filling
//! ([`crate::lumped::Circulation::Reduced`]). Every other parameter keeps its value in the base parameters.
//!
//! **The grid**: n points per axis, endpoints included (the thesis's dimensionless 0, 1/3, 2/3, 1 for n = 4),
//! n⁶ points ordered with HR slowest and SVR fastest: index = ((((i_HR·n + i_E)·n + i_EDV)·n + i_Ω)·n + i_CVP)·n +
//! i_SVR.
//!
//! **Screening** ([`screen`]): every grid point is run to its periodic steady state in the reduced lumped
//! circulation (Section 4.3: the ventricle starts each beat at EDV, the arteries drain to CVP) and kept if its mean
//! aortic root pressure and cardiac output lie in [`ScreeningCriteria`] (thesis: MAP 50–90 mmHg, CO 50–110 ml/s).
//! The points run in parallel (rayon); each is independent and the results are collected in grid order, so the
//! outcome does not depend on the number of threads.

use crate::lumped::{LumpedError, LumpedModel, LumpedOptions};
use crate::network::Network;
use crate::solver::{ParameterError, Parameters};
use crate::units::{cgs_to_mmhg_per_ml, cgs_to_pru};
use rayon::prelude::*;
use std::fmt;

/// One of the six estimation parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    HeartRate,
    ElvMax,
    Edv,
    Omega,
    Cvp,
    Svr,
}

impl Axis {
    /// Table 4.6's order, which is also the grid's (slowest first).
    pub const ALL: [Axis; 6] = [Axis::HeartRate, Axis::ElvMax, Axis::Edv, Axis::Omega, Axis::Cvp, Axis::Svr];

    /// The stored name, in the space's unit ([`Axis::unit`]): the key of the axis's range in a library's header
    /// (`library.json`) and of [`EstimationPoint`]'s fields in its files. A file format, not what a user types or
    /// reads: [`short_name`](Self::short_name) and [`column_name`](Self::column_name) are.
    pub fn name(self) -> &'static str {
        match self {
            Axis::HeartRate => "hr_bpm",
            Axis::ElvMax => "elv_max_dyn_cm5",
            Axis::Edv => "edv_ml",
            Axis::Omega => "omega",
            Axis::Cvp => "cvp_mmhg",
            Axis::Svr => "svr_pru",
        }
    }

    /// The space's (internal) unit: the thesis's, E_lv,max in dyn/cm⁵ and Ω as a fraction of the cycle.
    pub fn unit(self) -> &'static str {
        match self {
            Axis::HeartRate => "bpm",
            Axis::ElvMax => "dyn/cm⁵",
            Axis::Edv => "ml",
            Axis::Omega => "fraction of the cycle",
            Axis::Cvp => "mmHg",
            Axis::Svr => "PRU",
        }
    }

    pub fn index(self) -> usize {
        Axis::ALL.iter().position(|&a| a == self).expect("listed")
    }

    /// The parameter's name where a user gives it, in its [`clinical_unit`](Self::clinical_unit): `space --axis`,
    /// `library build --axis`, `estimate --fix`, `selftest --fix`, `simulate --reduced --set` (edv, cvp, svr),
    /// Python keywords.
    pub fn short_name(self) -> &'static str {
        match self {
            Axis::HeartRate => "hr",
            Axis::ElvMax => "elv_max",
            Axis::Edv => "edv",
            Axis::Omega => "omega",
            Axis::Cvp => "cvp",
            Axis::Svr => "svr",
        }
    }

    /// The column name of the parameter in its clinical unit (CSV and JSON headers, the Parquet table); accepted
    /// wherever [`short_name`](Self::short_name) is.
    pub fn column_name(self) -> &'static str {
        match self {
            Axis::HeartRate => "hr_bpm",
            Axis::ElvMax => "elv_max_mmhg_ml",
            Axis::Edv => "edv_ml",
            Axis::Omega => "omega_percent",
            Axis::Cvp => "cvp_mmhg",
            Axis::Svr => "svr_pru",
        }
    }

    /// The unit a user gives and reads the parameter in: bpm, mmHg/ml, ml, % of the cycle, mmHg, PRU.
    pub fn clinical_unit(self) -> &'static str {
        match self {
            Axis::ElvMax => "mmHg/ml",
            Axis::Omega => "%",
            other => other.unit(),
        }
    }

    /// The axis of a [`short_name`](Self::short_name).
    pub fn from_short_name(name: &str) -> Option<Axis> {
        Axis::ALL.iter().copied().find(|a| a.short_name() == name.trim())
    }

    /// The axis a user's name means, and the unit its value is then in: a [`short_name`](Self::short_name) or a
    /// [`column_name`](Self::column_name) (clinical unit), or the old name `elv_max_dyn_cm5` (kept as an alias,
    /// value in dyn/cm⁵). `omega` is Ω in %, as `omega_percent` is.
    pub fn from_user_name(name: &str) -> Option<(Axis, GivenUnit)> {
        let name = name.trim();
        if let Some(a) = Axis::ALL.iter().copied().find(|a| a.short_name() == name || a.column_name() == name) {
            return Some((a, GivenUnit::Clinical));
        }
        (name == Axis::ElvMax.name()).then_some((Axis::ElvMax, GivenUnit::Space))
    }

    /// Every name [`from_user_name`](Self::from_user_name) takes, for error messages.
    pub fn user_names() -> String {
        let mut names: Vec<String> =
            Axis::ALL.iter().map(|a| format!("{} ({})", a.short_name(), a.clinical_unit())).collect();
        names.push(format!("or the column names {}", Axis::ALL.map(|a| a.column_name()).join(", ")));
        names.push(format!("or the old {} (dyn/cm⁵)", Axis::ElvMax.name()));
        names.join(", ")
    }

    /// A value a user gave under `name` ([`from_user_name`](Self::from_user_name)) as the axis and the value in the
    /// space's unit. Refused: an unknown name, a non-finite value, and Ω below 1 % (Ω is given in %; a value below
    /// 1 is the old fraction of the cycle, which would otherwise be read as a hundredth of what was meant).
    pub fn parse_user_value(name: &str, value: f64) -> Result<(Axis, f64), SpaceError> {
        let (axis, given) =
            Axis::from_user_name(name).ok_or_else(|| SpaceError::UnknownName { name: name.trim().to_string() })?;
        if !value.is_finite() {
            return Err(SpaceError::NotFinite { axis, value });
        }
        if axis == Axis::Omega && value.abs() < 1.0 {
            return Err(SpaceError::OmegaAsFraction { value });
        }
        Ok(match given {
            GivenUnit::Clinical => (axis, axis.from_clinical(value)),
            GivenUnit::Space => (axis, value),
        })
    }

    /// A value in the [`clinical_unit`](Self::clinical_unit) to the space's unit.
    pub fn from_clinical(self, v: f64) -> f64 {
        match self {
            Axis::ElvMax => crate::units::mmhg_per_ml_to_cgs(v),
            Axis::Omega => v / 100.0,
            _ => v,
        }
    }

    /// A value in the space's unit to the [`clinical_unit`](Self::clinical_unit).
    pub fn to_clinical(self, v: f64) -> f64 {
        match self {
            Axis::ElvMax => cgs_to_mmhg_per_ml(v),
            Axis::Omega => 100.0 * v,
            _ => v,
        }
    }
}

/// The unit of a value given under one of an axis's names ([`Axis::from_user_name`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GivenUnit {
    /// [`Axis::clinical_unit`].
    Clinical,
    /// [`Axis::unit`] (an old name kept as an alias).
    Space,
}

/// The axis's [`short_name`](Axis::short_name), the name a user gives it by.
impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.short_name())
    }
}

/// A point of the space, in the units of Section 4.4 (the space's; [`EstimationPoint::clinical`] for a user). Its
/// field names are those a library's files store.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EstimationPoint {
    pub hr_bpm: f64,
    pub elv_max_dyn_cm5: f64,
    pub edv_ml: f64,
    /// Ω, fraction of the cycle (0.3–0.6).
    pub omega: f64,
    pub cvp_mmhg: f64,
    pub svr_pru: f64,
}

impl EstimationPoint {
    pub fn get(&self, axis: Axis) -> f64 {
        self.to_array()[axis.index()]
    }

    /// The point in clinical units, keyed by [`Axis::column_name`] (`elv_max_mmhg_ml`, `omega_percent`, ...), in
    /// [`Axis::ALL`] order: what the CLI and Python print (the struct itself, in the space's units, is what a
    /// library's files store).
    pub fn clinical(&self) -> [(&'static str, f64); 6] {
        Axis::ALL.map(|a| (a.column_name(), a.to_clinical(self.get(a))))
    }

    /// The values in [`Axis::ALL`] order.
    pub fn to_array(&self) -> [f64; 6] {
        [self.hr_bpm, self.elv_max_dyn_cm5, self.edv_ml, self.omega, self.cvp_mmhg, self.svr_pru]
    }

    pub fn from_array(v: [f64; 6]) -> EstimationPoint {
        EstimationPoint {
            hr_bpm: v[0],
            elv_max_dyn_cm5: v[1],
            edv_ml: v[2],
            omega: v[3],
            cvp_mmhg: v[4],
            svr_pru: v[5],
        }
    }
}

/// What is wrong with a space, a grid or a point. Values are said in the axes' clinical units.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SpaceError {
    #[error(
        "the range of {axis} [{}, {}] {} is invalid: {why}",
        axis.to_clinical(*.min), axis.to_clinical(*.max), axis.clinical_unit()
    )]
    InvalidRange { axis: Axis, min: f64, max: f64, why: &'static str },
    #[error("a grid needs at least 2 points per axis (its endpoints) and at most 16, got {0}")]
    GridSize(usize),
    #[error("{axis} = {} {} cannot be run: {source}", axis.to_clinical(*.value), axis.clinical_unit())]
    Parameter { axis: Axis, value: f64, source: ParameterError },
    #[error("{axis} = {} {} cannot be run: {source}", axis.to_clinical(*.value), axis.clinical_unit())]
    Lumped { axis: Axis, value: f64, source: LumpedError },
    #[error("edv = {value} ml cannot be run: {source}")]
    Edv { value: f64, source: crate::simulation::ConfigError },
    #[error("the {what} range [{min}, {max}] is invalid: it needs finite bounds with min < max")]
    InvalidCriterion { what: &'static str, min: f64, max: f64 },
    #[error("unknown parameter `{name}`; the estimation parameters are {}", Axis::user_names())]
    UnknownName { name: String },
    #[error("unknown space preset `{name}`; the presets are physiological (the default) and thesis (Section 4.4)")]
    UnknownPreset { name: String },
    #[error("{axis} = {value}: not a number")]
    NotFinite { axis: Axis, value: f64 },
    #[error(
        "omega = {value} %: Ω is given in % of the cycle (the thesis's range is 30–60 %), not as a fraction; \
         for a fraction of {value} give {}",
        100.0 * .value
    )]
    OmegaAsFraction { value: f64 },
}

/// The box the estimation searches: a range per axis.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSpace {
    ranges: [(f64, f64); 6],
}

impl ParameterSpace {
    /// Section 4.4's ranges.
    pub fn thesis() -> ParameterSpace {
        ParameterSpace {
            ranges: [(40.0, 110.0), (1000.0, 15000.0), (30.0, 120.0), (0.30, 0.60), (0.0, 30.0), (0.5, 2.0)],
        }
    }

    /// A space with the given (min, max) per axis, in [`Axis::ALL`] order.
    pub fn new(ranges: [(f64, f64); 6]) -> Result<ParameterSpace, SpaceError> {
        for (axis, &(min, max)) in Axis::ALL.iter().zip(&ranges) {
            if !(min.is_finite() && max.is_finite() && min < max) {
                return Err(SpaceError::InvalidRange {
                    axis: *axis,
                    min,
                    max,
                    why: "it needs finite bounds, min < max",
                });
            }
        }
        Ok(ParameterSpace { ranges })
    }

    pub fn range(&self, axis: Axis) -> (f64, f64) {
        self.ranges[axis.index()]
    }

    /// A point's dimensionless coordinates (4.2.1): 0 at each axis's minimum, 1 at its maximum.
    pub fn dimensionless(&self, p: &EstimationPoint) -> [f64; 6] {
        let v = p.to_array();
        std::array::from_fn(|k| (v[k] - self.ranges[k].0) / (self.ranges[k].1 - self.ranges[k].0))
    }

    /// The grid of `points_per_axis` points per axis, endpoints included.
    pub fn grid(&self, points_per_axis: usize) -> Result<Grid, SpaceError> {
        if !(2..=16).contains(&points_per_axis) {
            return Err(SpaceError::GridSize(points_per_axis));
        }
        Ok(Grid { space: self.clone(), n: points_per_axis })
    }
}

/// A named space and screening (issue #16): what `sphygmo space`, `library build --space` and Python's
/// `Library.build(space=...)` start from before any `--axis`, `--map-range` or `--co-range` override.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SpacePreset {
    /// The default: a space that contains normotensive and hypertensive adults ([`SpacePreset::space`]).
    #[default]
    Physiological,
    /// Section 4.4's space and screening, exactly ([`ParameterSpace::thesis`], [`ScreeningCriteria::thesis`]).
    Thesis,
}

impl SpacePreset {
    pub const ALL: [SpacePreset; 2] = [SpacePreset::Physiological, SpacePreset::Thesis];

    /// The name a user gives it by: `physiological`, `thesis`.
    pub fn name(self) -> &'static str {
        match self {
            SpacePreset::Physiological => "physiological",
            SpacePreset::Thesis => "thesis",
        }
    }

    /// The preset of a [`name`](Self::name).
    pub fn parse(name: &str) -> Result<SpacePreset, SpaceError> {
        SpacePreset::ALL
            .into_iter()
            .find(|p| p.name() == name.trim())
            .ok_or_else(|| SpaceError::UnknownPreset { name: name.trim().to_string() })
    }

    /// The preset's ranges. Physiological: HR 40–110 bpm, E_lv,max 1000–15000 dyn/cm⁵, Ω 30–60 % (the thesis's),
    /// EDV 50–200 ml (a normal adult's 120–140 ml near the middle, a dilated ventricle's 200 ml at the top; below
    /// 50 ml the screening keeps almost nothing at the wider MAP), CVP 0–20 mmHg (20 mmHg is severe right heart
    /// failure already; the thesis's 30 mmHg top third is never a patient's), SVR 0.5–2.5 PRU (a hypertensive's
    /// 1.6–2 PRU inside, not on the bound).
    pub fn space(self) -> ParameterSpace {
        match self {
            SpacePreset::Thesis => ParameterSpace::thesis(),
            SpacePreset::Physiological => ParameterSpace {
                ranges: [(40.0, 110.0), (1000.0, 15000.0), (50.0, 200.0), (0.30, 0.60), (0.0, 20.0), (0.5, 2.5)],
            },
        }
    }

    /// The preset's screening. Physiological: MAP 50–140 mmHg (stage-2 hypertension's mean pressure is 120–135),
    /// CO 2.5–9 L/min = 41.67–150 ml/s (a resting adult's range, issue #16).
    pub fn criteria(self) -> ScreeningCriteria {
        match self {
            SpacePreset::Thesis => ScreeningCriteria::thesis(),
            SpacePreset::Physiological => ScreeningCriteria {
                map_mmhg: (50.0, 140.0),
                co_ml_s: (crate::units::l_min_to_ml_s(2.5), crate::units::l_min_to_ml_s(9.0)),
            },
        }
    }
}

impl fmt::Display for SpacePreset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A full grid over a [`ParameterSpace`].
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    space: ParameterSpace,
    n: usize,
}

impl Grid {
    pub fn points_per_axis(&self) -> usize {
        self.n
    }

    pub fn space(&self) -> &ParameterSpace {
        &self.space
    }

    /// n⁶.
    pub fn len(&self) -> usize {
        self.n.pow(6)
    }

    pub fn is_empty(&self) -> bool {
        false
    }

    /// The value of node `j` (0 ..= n − 1) on an axis; the endpoints are the range's bounds exactly.
    pub fn node(&self, axis: Axis, j: usize) -> f64 {
        let (lo, hi) = self.space.range(axis);
        if j + 1 >= self.n {
            hi
        } else {
            lo + (hi - lo) * j as f64 / (self.n - 1) as f64
        }
    }

    /// The grid indices of point `index` per axis, in [`Axis::ALL`] order.
    pub fn coordinates(&self, index: usize) -> [usize; 6] {
        let mut rest = index;
        let mut c = [0; 6];
        for k in (0..6).rev() {
            c[k] = rest % self.n;
            rest /= self.n;
        }
        c
    }

    pub fn point(&self, index: usize) -> EstimationPoint {
        let c = self.coordinates(index);
        EstimationPoint::from_array(std::array::from_fn(|k| self.node(Axis::ALL[k], c[k])))
    }

    pub fn iter(&self) -> impl Iterator<Item = EstimationPoint> + '_ {
        (0..self.len()).map(|i| self.point(i))
    }
}

/// Set one estimation parameter (Table 4.6) on `params`, in the space's unit ([`Axis::unit`]; a user's value goes
/// through [`Axis::parse_user_value`] first): HR (bpm), E_lv,max (dyn/cm⁵, set in mmHg/ml), Ω (a fraction of the
/// cycle, set as the `omega` parameter takes it), CVP (mmHg: the `pv` slot, the reduced model's constant venous pressure), SVR (PRU, absolute:
/// `svr_scale` = SVR / the network's peripheral resistance). EDV is not a model parameter but the reduced
/// circulation's: it is stored in `edv_ml`, and checked by [`crate::simulation::check_edv`] once every parameter is
/// set (it must exceed the ventricle's zero-pressure volume). This is the one mapping from the estimation's
/// parameters to the model's: `simulate --reduced --set`, the library and the self-test all use it.
pub fn set_estimation_parameter(
    network: &Network,
    params: &mut Parameters,
    edv_ml: &mut f64,
    axis: Axis,
    value: f64,
) -> Result<(), SpaceError> {
    let (name, model_value) = match axis {
        Axis::HeartRate => ("hr", value),
        Axis::ElvMax => ("elv_max", cgs_to_mmhg_per_ml(value)),
        Axis::Omega => ("omega", 100.0 * value),
        Axis::Cvp => ("pv", value),
        Axis::Svr => ("svr_scale", value / cgs_to_pru(network.peripheral_resistance_cgs())),
        Axis::Edv => {
            *edv_ml = value;
            return Ok(());
        }
    };
    params.set(name, model_value).map_err(|source| SpaceError::Parameter { axis, value, source })
}

/// The model's parameters for a point (and the reduced circulation's EDV in ml), from `base` for everything the
/// point does not set. Values outside a parameter's allowed range are refused.
pub fn model_parameters(
    network: &Network,
    base: &Parameters,
    point: &EstimationPoint,
) -> Result<(Parameters, f64), SpaceError> {
    let mut p = base.clone();
    let mut edv_ml = f64::NAN;
    for axis in Axis::ALL {
        set_estimation_parameter(network, &mut p, &mut edv_ml, axis, point.get(axis))?;
    }
    crate::simulation::check_edv(edv_ml, &p).map_err(|source| SpaceError::Edv { value: edv_ml, source })?;
    Ok((p, edv_ml))
}

/// Which steady states are physiological: MAP (mmHg) and CO (ml/s) ranges, inclusive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreeningCriteria {
    pub map_mmhg: (f64, f64),
    pub co_ml_s: (f64, f64),
}

impl Default for ScreeningCriteria {
    /// Section 4.4's, [`ScreeningCriteria::thesis`] (the default of the type, kept for the tests and code that
    /// rely on the thesis; the CLI's default space is [`SpacePreset::Physiological`]'s).
    fn default() -> Self {
        ScreeningCriteria::thesis()
    }
}

impl ScreeningCriteria {
    /// Section 4.4: MAP 50–90 mmHg, CO 50–110 ml/s.
    pub fn thesis() -> ScreeningCriteria {
        ScreeningCriteria { map_mmhg: (50.0, 90.0), co_ml_s: (50.0, 110.0) }
    }

    pub fn new(map_mmhg: (f64, f64), co_ml_s: (f64, f64)) -> Result<ScreeningCriteria, SpaceError> {
        for (what, (min, max)) in [("MAP (mmHg)", map_mmhg), ("CO (ml/s)", co_ml_s)] {
            if !(min.is_finite() && max.is_finite() && min < max) {
                return Err(SpaceError::InvalidCriterion { what, min, max });
            }
        }
        Ok(ScreeningCriteria { map_mmhg, co_ml_s })
    }

    pub fn accepts(&self, map_mmhg: f64, co_ml_s: f64) -> bool {
        (self.map_mmhg.0..=self.map_mmhg.1).contains(&map_mmhg) && (self.co_ml_s.0..=self.co_ml_s.1).contains(&co_ml_s)
    }
}

/// What one grid point gave.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Ran {
        /// Mean aortic root pressure (mmHg), cardiac output (ml/s), stroke volume (ml).
        map_mmhg: f64,
        co_ml_s: f64,
        stroke_volume_ml: f64,
        converged: bool,
        beats: usize,
    },
    /// The run diverged; the reason in words.
    Failed { reason: String },
}

/// A kept point with its steady state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenedPoint {
    /// Its grid index.
    pub index: usize,
    pub point: EstimationPoint,
    pub map_mmhg: f64,
    pub co_ml_s: f64,
    pub stroke_volume_ml: f64,
}

/// The screened grid: every point's outcome, in grid order.
#[derive(Debug, Clone, PartialEq)]
pub struct Screening {
    pub grid: Grid,
    pub criteria: ScreeningCriteria,
    pub outcomes: Vec<Outcome>,
}

impl Screening {
    /// The points that ran to a steady state within the criteria, in grid order.
    pub fn kept(&self) -> Vec<ScreenedPoint> {
        self.outcomes
            .iter()
            .enumerate()
            .filter_map(|(index, o)| match *o {
                Outcome::Ran { map_mmhg, co_ml_s, stroke_volume_ml, converged: true, .. }
                    if self.criteria.accepts(map_mmhg, co_ml_s) =>
                {
                    Some(ScreenedPoint { index, point: self.grid.point(index), map_mmhg, co_ml_s, stroke_volume_ml })
                }
                _ => None,
            })
            .collect()
    }

    /// Runs that did not reach the steady state within the beat limit, and runs that failed.
    pub fn not_converged(&self) -> usize {
        self.outcomes.iter().filter(|o| matches!(o, Outcome::Ran { converged: false, .. })).count()
    }

    pub fn failed(&self) -> usize {
        self.outcomes.iter().filter(|o| matches!(o, Outcome::Failed { .. })).count()
    }
}

/// Run one point through the reduced lumped circulation.
pub fn evaluate(network: &Network, base: &Parameters, point: &EstimationPoint, options: &LumpedOptions) -> Outcome {
    let run = model_parameters(network, base, point).map_err(|e| e.to_string()).and_then(|(p, edv)| {
        LumpedModel::reduced(network, &p, edv)
            .and_then(|mut m| m.run_to_steady_state(options))
            .map_err(|e| e.to_string())
    });
    match run {
        Ok(r) => Outcome::Ran {
            map_mmhg: r.summary.map_mmhg,
            co_ml_s: r.summary.cardiac_output_ml_s,
            stroke_volume_ml: r.summary.stroke_volume_ml,
            converged: r.converged,
            beats: r.beats,
        },
        Err(reason) => Outcome::Failed { reason },
    }
}

/// Screen a grid (Section 4.4), in parallel. The grid's corners are checked against the parameters' allowed
/// ranges first, so that a bad range is one clear error rather than thousands of failed points. `progress` is
/// called once per finished point, from any thread.
pub fn screen(
    network: &Network,
    base: &Parameters,
    grid: &Grid,
    criteria: ScreeningCriteria,
    options: &LumpedOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<Screening, SpaceError> {
    let nodes = grid.points_per_axis() - 1;
    for corner in [0, nodes] {
        let p = EstimationPoint::from_array(std::array::from_fn(|k| grid.node(Axis::ALL[k], corner)));
        model_parameters(network, base, &p)?;
    }
    let outcomes = (0..grid.len())
        .into_par_iter()
        .map(|i| {
            let o = evaluate(network, base, &grid.point(i), options);
            progress();
            o
        })
        .collect();
    Ok(Screening { grid: grid.clone(), criteria, outcomes })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::standard_case;

    #[test]
    fn the_grid_includes_its_endpoints_and_orders_svr_fastest() {
        let g = ParameterSpace::thesis().grid(4).unwrap();
        assert_eq!(g.len(), 4096);
        let first = g.point(0);
        let last = g.point(4095);
        assert_eq!(first.to_array(), [40.0, 1000.0, 30.0, 0.3, 0.0, 0.5]);
        assert_eq!(last.to_array(), [110.0, 15000.0, 120.0, 0.6, 30.0, 2.0]);
        assert_eq!(g.point(1).svr_pru, 1.0);
        assert_eq!(g.point(4).cvp_mmhg, 10.0);
        assert_eq!(g.point(1024).hr_bpm, 40.0 + 70.0 / 3.0);
        // Every point once: the dimensionless coordinates are the thesis's 0, 1/3, 2/3, 1.
        let s = ParameterSpace::thesis();
        let mut seen = std::collections::HashSet::new();
        for (i, p) in g.iter().enumerate() {
            let d = s.dimensionless(&p);
            let key: Vec<i64> = d.iter().map(|x| (x * 3.0).round() as i64).collect();
            for (x, k) in d.iter().zip(&key) {
                assert!((x * 3.0 - *k as f64).abs() < 1e-12 && (0..=3).contains(k));
            }
            assert_eq!(g.coordinates(i).map(|c| c as i64).to_vec(), key);
            assert!(seen.insert(key));
        }
    }

    #[test]
    fn points_map_to_the_models_parameters() {
        let net = standard_case();
        let base = Parameters::nominal(&net);
        let p = EstimationPoint {
            hr_bpm: 60.0,
            elv_max_dyn_cm5: 6000.0,
            edv_ml: 100.0,
            omega: 0.4,
            cvp_mmhg: 5.0,
            svr_pru: 1.2,
        };
        let (m, edv) = model_parameters(&net, &base, &p).unwrap();
        assert_eq!((m.hr_bpm, m.omega_percent, m.pv_mmhg, edv), (60.0, 40.0, 5.0, 100.0));
        assert!((m.elv_max_mmhg_ml - 6000.0 / 1333.22).abs() < 1e-12);
        assert!((m.svr_scale * cgs_to_pru(net.peripheral_resistance_cgs()) - 1.2).abs() < 1e-12);
        assert_eq!(m.sigma_s_ml, base.sigma_s_ml);
        let e = model_parameters(&net, &base, &EstimationPoint { hr_bpm: 300.0, ..p }).unwrap_err().to_string();
        assert!(e.contains("hr = 300 bpm") && e.contains("[20, 200]"), "{e}");
        let e = model_parameters(&net, &base, &EstimationPoint { edv_ml: 10.0, ..p }).unwrap_err().to_string();
        assert!(e.contains("edv = 10 ml") && e.contains("zero-pressure volume"), "{e}");
    }

    /// The names a user types: the short and the column names in clinical units, the old `elv_max_dyn_cm5` in
    /// dyn/cm⁵; Ω in %, a fraction refused with the hint; unknown names listed.
    #[test]
    fn user_names_take_clinical_units_and_the_old_name_its_own() {
        let v = |name: &str, x: f64| Axis::parse_user_value(name, x);
        assert_eq!(v("elv_max", 7.5).unwrap(), (Axis::ElvMax, crate::units::mmhg_per_ml_to_cgs(7.5)));
        assert_eq!(v("elv_max_mmhg_ml", 7.5).unwrap(), v("elv_max", 7.5).unwrap());
        assert_eq!(v("elv_max_dyn_cm5", 10000.0).unwrap(), (Axis::ElvMax, 10000.0));
        assert_eq!(v(" omega ", 45.0).unwrap(), (Axis::Omega, 0.45));
        assert_eq!(v("omega_percent", 45.0).unwrap(), (Axis::Omega, 0.45));
        assert_eq!(v("hr_bpm", 72.0).unwrap(), (Axis::HeartRate, 72.0));
        assert_eq!(v("svr", 1.2).unwrap(), (Axis::Svr, 1.2));
        let e = v("omega", 0.45).unwrap_err().to_string();
        assert!(e.contains("Ω is given in %") && e.contains("give 45"), "{e}");
        let e = v("heart_rate", 72.0).unwrap_err().to_string();
        assert!(e.contains("unknown parameter `heart_rate`") && e.contains("elv_max (mmHg/ml)"), "{e}");
        assert!(e.contains("omega (%)") && e.contains("elv_max_dyn_cm5 (dyn/cm⁵)"), "{e}");
        assert!(v("cvp", f64::NAN).is_err());
        for a in Axis::ALL {
            assert!((a.from_clinical(a.to_clinical(0.4)) - 0.4).abs() < 1e-15, "{a}");
            assert_eq!(Axis::from_user_name(a.short_name()), Some((a, GivenUnit::Clinical)));
            assert_eq!(Axis::from_user_name(a.column_name()), Some((a, GivenUnit::Clinical)));
        }
        assert_eq!(Axis::Omega.to_clinical(0.3), 30.0);
        assert_eq!(Axis::Omega.clinical_unit(), "%");
    }

    #[test]
    fn bad_ranges_grids_and_criteria_are_refused() {
        let mut r = [(40.0, 110.0), (1000.0, 15000.0), (30.0, 120.0), (0.3, 0.6), (0.0, 30.0), (0.5, 2.0)];
        r[2] = (120.0, 30.0);
        let e = ParameterSpace::new(r).unwrap_err().to_string();
        assert!(e.contains("the range of edv [120, 30] ml"), "{e}");
        r[2] = (30.0, 120.0);
        r[1] = (15000.0, 1000.0);
        let e = ParameterSpace::new(r).unwrap_err().to_string();
        assert!(e.contains("elv_max [11.25") && e.contains("mmHg/ml"), "in mmHg/ml: {e}");
        assert!(ParameterSpace::thesis().grid(1).unwrap_err().to_string().contains("at least 2"));
        assert!(ScreeningCriteria::new((90.0, 50.0), (50.0, 110.0)).is_err());
        let net = standard_case();
        let base = Parameters::nominal(&net);
        r[1] = (1000.0, 15000.0);
        r[2] = (5.0, 120.0);
        let g = ParameterSpace::new(r).unwrap().grid(2).unwrap();
        let e = screen(&net, &base, &g, ScreeningCriteria::default(), &LumpedOptions::default(), &|| {});
        assert!(e.unwrap_err().to_string().contains("edv = 5 ml"));
    }

    /// The presets: the thesis's is Section 4.4's space and screening exactly; the physiological one has the
    /// issue's ranges and holds a normotensive adult (the standard case's EDV 131.5 ml, which the thesis's 30–120 ml
    /// excludes) and a hypertensive one; names parse, others are refused naming the presets.
    #[test]
    fn space_presets_have_their_ranges_and_parse_by_name() {
        assert_eq!(SpacePreset::Thesis.space(), ParameterSpace::thesis());
        assert_eq!(SpacePreset::Thesis.criteria(), ScreeningCriteria::thesis());
        assert_eq!(ScreeningCriteria::thesis(), ScreeningCriteria { map_mmhg: (50.0, 90.0), co_ml_s: (50.0, 110.0) });
        assert_eq!(ScreeningCriteria::default(), ScreeningCriteria::thesis());
        assert_eq!(SpacePreset::default(), SpacePreset::Physiological);
        let p = SpacePreset::Physiological.space();
        let clinical = |a: Axis| {
            let (lo, hi) = p.range(a);
            (a.to_clinical(lo), a.to_clinical(hi))
        };
        assert_eq!(clinical(Axis::HeartRate), (40.0, 110.0));
        assert_eq!(p.range(Axis::ElvMax), ParameterSpace::thesis().range(Axis::ElvMax));
        assert_eq!(clinical(Axis::Edv), (50.0, 200.0));
        assert_eq!(clinical(Axis::Omega), (30.0, 60.0));
        assert_eq!(clinical(Axis::Cvp), (0.0, 20.0));
        assert_eq!(clinical(Axis::Svr), (0.5, 2.5));
        let c = SpacePreset::Physiological.criteria();
        assert_eq!(c.map_mmhg, (50.0, 140.0));
        assert!((c.co_ml_s.0 - 2500.0 / 60.0).abs() < 1e-12 && (c.co_ml_s.1 - 150.0).abs() < 1e-12, "{c:?}");
        // A normotensive adult (EDV 131.5 ml, SVR 1 PRU, CVP 5 mmHg) and a hypertensive one (SVR 1.9 PRU, root
        // MAP ~120 mmHg) lie inside, not on a bound.
        for (edv, svr, map) in [(131.5, 1.0, 101.6), (140.0, 1.9, 125.0)] {
            let x = p.dimensionless(&EstimationPoint {
                edv_ml: edv,
                svr_pru: svr,
                ..EstimationPoint::from_array([75.0, 6000.0, 100.0, 0.35, 5.0, 1.0])
            });
            assert!(x.iter().all(|v| *v > 0.05 && *v < 0.95), "{edv} ml, {svr} PRU: {x:?}");
            assert!(c.map_mmhg.0 < map && map < c.map_mmhg.1);
        }
        assert!(ParameterSpace::thesis().range(Axis::Edv).1 < 131.5, "the thesis's space excludes the standard case");
        for preset in SpacePreset::ALL {
            assert_eq!(SpacePreset::parse(preset.name()).unwrap(), preset);
            assert_eq!(SpacePreset::parse(&format!(" {preset} ")).unwrap(), preset);
        }
        let e = SpacePreset::parse("Thesis2").unwrap_err();
        assert_eq!(e, SpaceError::UnknownPreset { name: "Thesis2".into() });
        let e = e.to_string();
        assert!(e.contains("unknown space preset `Thesis2`") && e.contains("physiological") && e.contains("thesis"));
    }

    /// Each kept point really is physiological, the screening is the same whatever the thread count, and the
    /// outcomes move the way the physiology says (more resistance, more pressure; more filling, more output).
    #[test]
    fn screening_a_coarse_grid_is_deterministic_and_physiological() {
        let net = standard_case();
        let base = Parameters::nominal(&net);
        let g = ParameterSpace::thesis().grid(2).unwrap();
        let opts = LumpedOptions::default();
        let a = screen(&net, &base, &g, ScreeningCriteria::default(), &opts, &|| {}).unwrap();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let b = pool.install(|| screen(&net, &base, &g, ScreeningCriteria::default(), &opts, &|| {}).unwrap());
        assert_eq!(a, b);
        assert_eq!(a.failed() + a.not_converged(), 0);
        let kept = a.kept();
        assert!(!kept.is_empty() && kept.len() < 64);
        for k in &kept {
            assert!((50.0..=90.0).contains(&k.map_mmhg) && (50.0..=110.0).contains(&k.co_ml_s), "{k:?}");
        }
        let ran = |i: usize| match a.outcomes[i] {
            Outcome::Ran { map_mmhg, co_ml_s, .. } => (map_mmhg, co_ml_s),
            _ => unreachable!(),
        };
        for i in (0..64).step_by(2) {
            // SVR is the fastest axis: i and i + 1 differ only in SVR 0.5 → 2.0 PRU.
            assert!(ran(i + 1).0 > ran(i).0, "point {i}: MAP must rise with SVR");
        }
        // EDV is axis 2 (stride 8): more filling, more output.
        for i in (0..64).filter(|i| (i / 8) % 2 == 0) {
            assert!(ran(i + 8).1 > ran(i).1, "point {i}: CO must rise with EDV");
        }
    }
}
