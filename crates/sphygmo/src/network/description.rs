//! The network description: what a user writes (TOML) to define an arterial network, its heart and its lumped loop.
//!
//! This is data only: no derived quantity is stored here (see [`super::derived`]), and nothing is checked beyond the
//! shape of the file (see [`super::validate`]). Every field names its unit; the units are clinical where the field has
//! a clinical unit (mmHg, ml, bpm, PRU = mmHg·s/ml, ml/mmHg, mmHg/ml) and CGS otherwise (cm, cm², dyn/cm², poise).
//! Unknown fields are refused, so that a typo never passes silently.
//!
//! Every number has a documented range (the "Range:" line of its field; the values live in [`super::limits`] and
//! the table in DESIGN-NOTES.md), which validation enforces.
//!
//! The thesis's input files `element_data` and `bifurc_data` (Tables 3.1 and 3.3) map onto `[[segment]]` and
//! `[[junction]]`; Table 3.5 onto `[loop]`; Section 3.1.5 and Table 4.1 onto `[heart]`.

use serde::{Deserialize, Serialize};

/// A whole network description, as read from TOML.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkDescription {
    /// A human name for the network.
    pub name: String,
    /// Reference state: the pressure at which areas and wave speeds are given, and the venous pressure used to derive
    /// terminal resistances and leakage.
    pub reference: Reference,
    pub blood: Blood,
    /// The wall-thickness law of segments given by Young's modulus without their own `wall_thickness_cm`, and the
    /// exponential law's pressure dependence. Needed only if some segment uses it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall: Option<Wall>,
    #[serde(default)]
    pub grid: Grid,
    /// Physics the description asks for (friction model, wall law); absent, the command line's defaults apply
    /// (the thesis's Zielke friction and viscoelastic wall).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physics: Option<Physics>,
    /// The arterial segments (thesis: elements), Table 3.1.
    #[serde(rename = "segment", default)]
    pub segments: Vec<Segment>,
    /// The junctions (thesis: bifurcations), Tables 3.2 and 3.3.
    #[serde(rename = "junction", default)]
    pub junctions: Vec<Junction>,
    /// The terminal windkessels at the distal end of every leaf segment.
    #[serde(rename = "terminal", default)]
    pub terminals: Vec<Terminal>,
    /// The heart, feeding the root segment (the thesis's model). Exactly one of `[heart]` and `[inlet]` is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heart: Option<Heart>,
    /// A prescribed inflow at the root instead of the heart (the field's benchmarks).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inlet: Option<InletDescription>,
    /// The lumped venous and pulmonary loop (Table 3.5), which closes the circulation; given with `[heart]`, and
    /// absent with `[inlet]`: the terminals then drain to the fixed `reference.venous_pressure_mmhg` (openBF's
    /// `Pout`) and the blood they pass leaves the model (it is counted, so volume is still accounted for).
    #[serde(rename = "loop", default, skip_serializing_if = "Option::is_none")]
    pub lumped_loop: Option<LumpedLoop>,
    /// Named measurement sites.
    #[serde(rename = "site", default)]
    pub sites: Vec<Site>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// P0: the internal pressure at which segment areas and wave speeds are given (thesis: 100 mmHg).
    /// Range: −50 to 400 mmHg (`limits::REFERENCE_PRESSURE`).
    pub pressure_mmhg: f64,
    /// Pv: the venous pressure against which terminal resistances and leakage are derived (Table 4.1: 8 mmHg).
    /// Range: −50 to 400 mmHg, and at most `pressure_mmhg`.
    pub venous_pressure_mmhg: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Blood {
    /// ρ in g/cm³ (thesis 1.04).
    /// Range: 0.5 to 2 g/cm³.
    pub density_g_cm3: f64,
    /// μ in poise = g/(cm·s) (thesis 0.04; DESIGN §1 on the misprinted "0.04 cp").
    /// Range: 1e-6 to 1 P (the verification's nearly inviscid tubes use 1e-6).
    pub viscosity_poise: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    /// Wall thickness as a linear function of inner radius, h = slope·r + intercept (Figure 3.2; DESIGN §3).
    /// Range: 0 to 2 (with the intercept not both zero).
    pub thickness_slope: f64,
    /// Range: 0 to 5 cm.
    pub thickness_intercept_cm: f64,
    /// Relative pressure dependence of the wave speed (2.2.9): c(P) = c0·(1 + b·(P − P0)), b in 1/mmHg.
    /// With b = 0 the tube law is the plain exponential A = A0·exp((P − P0)/(ρc0²)) (DESIGN §4).
    /// Range: −0.1 to 0.1 1/mmHg, and c(P)/c0 at least 0.1 over −50…400 mmHg.
    #[serde(default)]
    pub wave_speed_pressure_slope_per_mmhg: f64,
}

/// Physics options of a description (DESIGN-NOTES.md, "openBF and the Boileau benchmarks").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Physics {
    pub friction: FrictionChoice,
    /// γ of the assumed velocity profile (friction = "profile"): F = 2(γ+2)πμu/(ρA); 2 is Poiseuille's, 9 openBF's
    /// usual plug-like profile.
    /// Range: 0.1 to 100.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile_gamma: Option<f64>,
    pub wall: WallChoice,
    /// The Kelvin–Voigt wall's viscosity Γ = b1/(2r0) + b0 (wall = "kelvin-voigt", openBF's law): b0 in dyn·s/cm.
    /// Range: 0 to 1e7 dyn·s/cm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kelvin_voigt_b0_dyn_s_cm: Option<f64>,
    /// b1 in dyn·s (Γ's part inversely proportional to the reference radius r0).
    /// Range: 0 to 1e7 dyn·s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kelvin_voigt_b1_dyn_s: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrictionChoice {
    /// Steady Poiseuille friction, 8πμu/(ρA).
    Poiseuille,
    /// Poiseuille plus Zielke's frequency-dependent term (the thesis's).
    Zielke,
    /// An assumed velocity profile of exponent `profile_gamma` (openBF).
    Profile,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WallChoice {
    Elastic,
    /// Holenstein's creep law, the thesis's (2.2.27)–(2.2.34).
    Viscoelastic,
    /// A Kelvin–Voigt wall, P = Pe(A) + (Γ/(A0√A))·∂A/∂t (openBF's `visco-elastic: true`), with Γ from
    /// `kelvin_voigt_b0_dyn_s_cm` and `kelvin_voigt_b1_dyn_s`.
    #[serde(rename = "kelvin-voigt")]
    KelvinVoigt,
}

/// A prescribed volumetric inflow at the root segment's proximal end, periodic, interpolated between its samples as
/// `interpolation` says (linear unless given).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InletDescription {
    /// Only "flow" for now.
    pub kind: InletKind,
    /// The root segment.
    pub segment: u32,
    /// The cardiac period (s); must exceed the last sample time.
    /// Range: 0.05 to 60 s.
    pub period_s: f64,
    /// Sample times in [0, period), increasing (s).
    /// Range: finite, increasing, in [0, period); at most 1e6 samples.
    pub time_s: Vec<f64>,
    /// Flow at each sample (ml/s).
    /// Range: −1e4 to 1e4 ml/s, one per time.
    pub flow_ml_s: Vec<f64>,
    /// How the flow is read between samples: "linear" (the default), "spline" (periodic cubic) or "fourier"
    /// (trigonometric, evenly spaced samples only).
    #[serde(default, skip_serializing_if = "is_linear")]
    pub interpolation: crate::solver::Interpolation,
}

fn is_linear(i: &crate::solver::Interpolation) -> bool {
    *i == crate::solver::Interpolation::Linear
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InletKind {
    Flow,
}

/// The elastic tube law of a segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TubeLawChoice {
    /// A = A0·exp((P − P0)/(ρc0c(P))), (2.2.10): the thesis's.
    #[default]
    Exponential,
    /// P = P0 + β(√A − √A0), β = (4/3)√π E h / A0 (openBF; Boileau et al. 2015).
    Laplace,
}

impl TubeLawChoice {
    fn is_default(&self) -> bool {
        *self == TubeLawChoice::Exponential
    }
}

/// A segment's own wall-thickness law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ThicknessLaw {
    /// openBF's empirical law (its vessel.jl, when `h0` is not given): h = r(a·e^{br} + c·e^{dr}), a = 0.2802,
    /// b = −5.053 cm⁻¹, c = 0.1324, d = −0.1114 cm⁻¹.
    Openbf,
}

impl ThicknessLaw {
    /// The thickness (cm) at reference radius `r_cm`.
    pub fn thickness_cm(self, r_cm: f64) -> f64 {
        match self {
            ThicknessLaw::Openbf => {
                let (a, b, c, d) = (0.2802, -5.053, 0.1324, -0.1114);
                r_cm * (a * (b * r_cm).exp() + c * (d * r_cm).exp())
            }
        }
    }
}

/// How a segment's reference lumen varies between its ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Taper {
    /// A(x) linear between the proximal and distal areas (the thesis's).
    #[default]
    Area,
    /// r(x) linear between the proximal and distal radii (openBF's).
    Radius,
}

impl Taper {
    fn is_default(&self) -> bool {
        *self == Taper::Area
    }

    /// The reference area at `xi` (0 = proximal, 1 = distal end of the simulated length) between the proximal and
    /// distal areas.
    pub fn area_at(self, proximal_cm2: f64, distal_cm2: f64, xi: f64) -> f64 {
        match self {
            Taper::Area => proximal_cm2 + (distal_cm2 - proximal_cm2) * xi,
            Taper::Radius => {
                let (rp, rd) = (proximal_cm2.sqrt(), distal_cm2.sqrt());
                (rp + (rd - rp) * xi).powi(2)
            }
        }
    }
}

/// Spatial discretization (Section 3.1.2): each segment is divided into the nearest whole number of intervals of
/// about `target_dx_cm`, with at least `min_nodes` nodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Range: 1e-3 to 100 cm; the grid it gives must have at most 1e5 nodes per segment and 1e6 in all.
    pub target_dx_cm: f64,
    /// Range: 3 to 10 000.
    pub min_nodes: usize,
}

impl Default for Grid {
    fn default() -> Self {
        Grid { target_dx_cm: 1.0, min_nodes: 3 }
    }
}

/// One arterial segment (thesis: element), linearly tapered in area between its ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    pub id: u32,
    pub name: String,
    /// Anatomical length, before the junctions' entry/exit lengths are taken off its ends (Section 3.1.3).
    /// Range: 0.01 to 1000 cm; at least 0.01 cm must remain after the entry lengths.
    pub length_cm: f64,
    /// Area at the reference pressure at the proximal and distal ends.
    /// Range: 1e-4 to 100 cm² (both ends).
    pub proximal_area_cm2: f64,
    pub distal_area_cm2: f64,
    /// Young's modulus E; c0 then follows from Moens–Korteweg (3.1.1) with the wall-thickness law.
    /// Range: 1e3 to 1e10 dyn/cm², and the c0 it gives at every node within `wave_speed_cm_s`'s range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub young_modulus_dyn_cm2: Option<f64>,
    /// Alternatively, the reference wave speed c0 directly (uniform along the segment).
    /// Range: 100 to 1e5 cm/s; the tube law must keep a positive, finite area and wave speed over −50…400 mmHg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wave_speed_cm_s: Option<f64>,
    /// The elastic tube law; the thesis's exponential law by default.
    #[serde(default, skip_serializing_if = "TubeLawChoice::is_default")]
    pub tube_law: TubeLawChoice,
    /// The wall thickness h (cm), uniform along the segment, instead of the `[wall]` thickness law (with E).
    /// Range: 1e-4 to 10 cm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_thickness_cm: Option<f64>,
    /// A thickness law of the segment's own, evaluated at each node's radius, instead of the `[wall]` law (with E).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness_law: Option<ThicknessLaw>,
    /// How the reference lumen tapers between the proximal and distal areas: linear in area (the thesis's, the
    /// default) or in radius (openBF's).
    #[serde(default, skip_serializing_if = "Taper::is_default")]
    pub taper: Taper,
    /// This many grid intervals instead of the `[grid]` spacing (openBF's `M` − 1).
    /// Range: 2 to 99 999 (at most 1e5 nodes per segment).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid_intervals: Option<usize>,
    /// Murray's-law constant K = Q/r³ (3.1.6); 0 means no transmural leakage.
    /// Range: 0 to 1e4 1/s.
    #[serde(default)]
    pub murray_k_per_s: f64,
    /// The segment stands for a symmetric left/right pair (Figure 3.1, dashed): it and everything downstream of it
    /// are simulated once, and its parent junction counts its flux twice.
    /// Range: not on the root segment; at most 10 mirrored segments on any path (1024 copies).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub mirrored: bool,
    /// Local lesions on the segment, `[[segment.lesion]]` (DESIGN-NOTES.md, "Local lesions"): a stenosis splits the
    /// segment into two parts joined by a stenosis junction (Young and Tsai's pressure drop); an aneurysm dilates its
    /// reference lumen in place. Range: inside the simulated part of the segment (clear of its junctions' entry
    /// lengths), not overlapping each other.
    #[serde(rename = "lesion", default, skip_serializing_if = "Vec::is_empty")]
    pub lesions: Vec<Lesion>,
}

/// What a lesion is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LesionKind {
    /// A local narrowing, modelled as a lumped Young–Tsai pressure drop between two parts of the segment.
    Stenosis,
    /// A local dilation of the reference lumen, modelled by geometry (a cosine bump of A0).
    Aneurysm,
}

/// A local lesion on a segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lesion {
    pub kind: LesionKind,
    /// The lesion's centre, in cm from the segment's proximal end as written (of `length_cm`, junction entry
    /// lengths included).
    /// Range: the lesion must lie inside the simulated part, at least 0.01 cm from its ends.
    pub center_cm: f64,
    /// The lesion's length Ls.
    /// Range: 0.01 to 100 cm.
    pub length_cm: f64,
    /// A stenosis's degree: the area reduction 1 − As/A0 at its throat, in percent of the reference area.
    /// Range: (0, 99] %; only with `kind = "stenosis"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area_reduction_percent: Option<f64>,
    /// An aneurysm's peak dilation: the reference area at its centre is A0·(1 + dilation/100).
    /// Range: (0, 1000] %; only with `kind = "aneurysm"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dilation_percent: Option<f64>,
}

/// A junction (thesis: bifurcation) of one parent into one or more daughters, (2.3.1)–(2.3.13).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Junction {
    pub id: u32,
    pub parent: u32,
    /// x1: the parent's exit length into the junction's control volume.
    /// Range: 0 to 100 cm.
    pub parent_entry_length_cm: f64,
    #[serde(rename = "daughter", default)]
    pub daughters: Vec<Daughter>,
    /// A stenosis between the parent and its single daughter: Young and Tsai's lumped pressure drop (DESIGN-NOTES.md,
    /// "Local lesions"), added to the junction's energy equation. A segment's `[[segment.lesion]]` stenosis becomes
    /// such a junction, with zero entry lengths, Kc = 1 and C = 0.
    /// Range: one daughter, not mirrored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stenosis: Option<JunctionStenosis>,
}

/// The stenosis of a stenosis junction. A0 is the parent's distal reference area, As = A0·(1 − reduction/100).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JunctionStenosis {
    /// Ls, the stenosis's length.
    /// Range: 0.01 to 100 cm.
    pub length_cm: f64,
    /// 1 − As/A0 in percent.
    /// Range: (0, 99] %.
    pub area_reduction_percent: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Daughter {
    pub segment: u32,
    /// Kc, Wolf's contraction coefficient, in (0, 1]: k = (1 − 1/Kc)², f = 1/Kc² (2.3.10)–(2.3.11).
    /// Range: 0.1 to 1.
    pub contraction: f64,
    /// xn: the daughter's entry length in the control volume.
    /// Range: 0 to 100 cm.
    pub entry_length_cm: f64,
    /// C in Pedley's dissipation factor (2.3.4)–(2.3.6); 1.85 in the thesis.
    /// Range: 0 to 100.
    pub pedley_c: f64,
}

/// A terminal three-element windkessel (Figure 2.13) at the distal end of a leaf segment, (2.3.22)–(2.3.43).
/// What is not given is derived (DESIGN §6): Z0 = ρc/A of the terminal node; Rs so that the terminal's Murray flow
/// passes at the reference pressure against the venous pressure; Cs from the time constant Rs·Cs.
///
/// Variants: a given Z0 (`characteristic_impedance_pru`, openBF's R1) makes a 3-element windkessel R1 + Rs∥Cs; Z0 = 0
/// a 2-element windkessel Rs∥Cs. Alternatively, `reflection_coefficient` alone (openBF's `Rt`) makes the terminal
/// a pure resistance Z = Z0(1 + Rt)/(1 − Rt) to the venous pressure, Z0 = ρc0/A0 of the terminal node, whose
/// linear reflection coefficient is exactly Rt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Terminal {
    pub segment: u32,
    /// Rs, the peripheral resistance.
    /// Range: 1e-12 to 1e5 PRU.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resistance_pru: Option<f64>,
    /// Rs·Cs, the windkessel time constant (DESIGN §6 reads the thesis's "Cs = 0.35" as 0.35 s).
    /// Range: 1e-6 to 100 s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_constant_s: Option<f64>,
    /// Cs directly, instead of the time constant.
    /// Range: 1e-12 to 100 ml/mmHg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compliance_ml_mmhg: Option<f64>,
    /// Z0, instead of the matched ρc/A.
    /// Range: 0 to 1e5 PRU.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub characteristic_impedance_pru: Option<f64>,
    /// Rt in [−1, 1): a purely resistive terminal that reflects the fraction Rt (no other field with it).
    /// Range: [−1, 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reflection_coefficient: Option<f64>,
    /// The bed belongs to the splanchnic circulation (the gut's organs): Table 4.1's parameter 26 (the autonomic
    /// axis, `splanchnic_scale`) scales its share of the cardiac output.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub splanchnic: bool,
}

/// The heart: a time-varying-elastance left ventricle feeding the root segment (2.3.14)–(2.3.21), and the right
/// ventricle of the lumped loop (2.4.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Heart {
    /// The root segment, whose proximal end is the aortic valve.
    pub segment: u32,
    /// Range: 10 to 300 bpm.
    pub heart_rate_bpm: f64,
    /// Ω: the fraction of the cardiac cycle taken by the half-sine isovolumic elastance E*(t).
    /// Range: 0.05 to 0.95.
    pub systolic_fraction: f64,
    /// Pth, the transthoracic pressure (negative).
    /// Range: −50 to 20 mmHg.
    pub transthoracic_pressure_mmhg: f64,
    /// C_sinus, the aortic root compliance once the valve leaflets are fully distended (2.3.18).
    /// Range: 0.005 to 1 ml/mmHg (Table 4.1: 0.0133–0.4).
    pub sinus_compliance_ml_mmhg: f64,
    /// The unsteady-Bernoulli length a of the root condition (2.3.15), in aortic-root radii (thesis: 3).
    /// Range: 0.1 to 20 radii.
    pub valve_inertance_length_radii: f64,
    /// Backflow through the aortic valve before its leaflets are fully distended and hold (end of phase 3,
    /// Section 2.3.2.a; the thesis gives no criterion, see DESIGN-NOTES.md).
    /// Range: 0 to 20 ml.
    pub valve_closing_volume_ml: f64,
    pub left: Ventricle,
    pub right: Ventricle,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ventricle {
    /// Peak isovolumic elastance of E*(t).
    /// Range: 0.05 to 50 mmHg/ml.
    pub e_max_mmhg_ml: f64,
    /// Diastolic elastance.
    /// Range: 0.001 to 5 mmHg/ml, and below `e_max_mmhg_ml`.
    pub e_min_mmhg_ml: f64,
    /// Zero-pressure filling volume V0.
    /// Range: 0 to 300 ml.
    pub v0_ml: f64,
    /// σ in (2.3.21), the ejection-rate (myocardial viscosity) factor; the right ventricle has none in the thesis.
    /// Range: 0 to 0.05 s/ml.
    #[serde(default)]
    pub viscosity_s_ml: f64,
}

/// The lumped venous and pulmonary loop, Figure 2.15 and Table 3.5.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LumpedLoop {
    /// The venous pressure the loop starts from. With C_v dominating the loop, this fixes the stressed blood
    /// volume, and so, through venous return, the cardiac output of the closed circulation.
    /// Range: 0 to 50 mmHg.
    pub initial_venous_pressure_mmhg: f64,
    /// C_v, systemic venous compliance.
    /// Range: 0.1 to 1000 ml/mmHg.
    pub venous_compliance_ml_mmhg: f64,
    /// R_v (thesis R_ri), systemic venous resistance into the right ventricle.
    /// Range: 1e-4 to 10 PRU.
    pub venous_resistance_pru: f64,
    /// R_ro, right heart outflow resistance.
    /// Range: 1e-4 to 10 PRU.
    pub right_outflow_resistance_pru: f64,
    /// Range: 0.1 to 1000 ml/mmHg.
    pub pulmonary_artery_compliance_ml_mmhg: f64,
    /// Range: 1e-4 to 10 PRU.
    pub pulmonary_artery_resistance_pru: f64,
    /// Range: 0.1 to 1000 ml/mmHg.
    pub pulmonary_venous_compliance_ml_mmhg: f64,
    /// R_pv (thesis R_li), pulmonary venous resistance into the left ventricle through the mitral valve.
    /// Range: 1e-4 to 10 PRU.
    pub pulmonary_venous_resistance_pru: f64,
}

/// A named measurement site: a point at `fraction` (0 = proximal end, 1 = distal end) along a segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Site {
    pub name: String,
    pub segment: u32,
    /// Range: 0 to 1.
    pub fraction: f64,
}

impl NetworkDescription {
    /// The id of the root segment: the heart's, or the prescribed inlet's (the heart's if both are given, which
    /// validation refuses).
    pub fn root_segment_id(&self) -> Option<u32> {
        self.heart.as_ref().map(|h| h.segment).or(self.inlet.as_ref().map(|i| i.segment))
    }
}
