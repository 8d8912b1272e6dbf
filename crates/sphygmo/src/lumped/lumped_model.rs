//! The whole circulation in 0-D: the screening model of Section 4.4 (the thesis's "modification of the lumped
//! parameter model contained within networks.c"), and a test bed for the baroreflex (Section 2.5).
//!
//! It shares with the distributed model everything that is not the arterial tree, through the same code:
//! - the left ventricle (2.3.21), `heart::ventricular_pressure` with the activation E*(t) of `HeartModel`, the σ
//!   term acting during ejection only;
//! - the aortic valve: the same unsteady-Bernoulli jet (2.3.15), `heart::valve_jet_drive`, with a = 3 root radii
//!   and U = Q/A(P_a); it opens when the isovolumic ventricular pressure exceeds the arterial pressure and closes
//!   when the backflow since opening reaches the closing volume (the backflow returns to the ventricle);
//! - the mitral valve (2.3.19): q = (P_pv − P_lv)/R_pv while positive and the aortic valve is closed;
//! - the right ventricle and the venous–pulmonary loop (2.4.1)–(2.4.8), `lumped_loop::derivative`, and the same
//!   initial state `lumped_loop::initial_state` as [`crate::solver::Solver::new`] (venous pressure `pv` sets the
//!   stressed volume; arteries at [`LumpedOptions::initial_pressure_mmhg`]).
//!
//! The systemic arteries are one three-element windkessel: the root's characteristic impedance Z_c = ρc0/A0 (of
//! the root node, stiffness-scaled) in series with the compliance C and the resistance R to the veins:
//! - R = the network's peripheral resistance × `svr_scale` ([`crate::network::Network::peripheral_resistance_cgs`]);
//!   the DC resistance seen by the ventricle is R + Z_c, which stands in for the viscous losses of the tree that R
//!   (derived from the terminals' Murray flows at 100 mmHg) leaves out;
//! - C = the tree's compliance (× `length_scale` / `stiffness_scale`, as the tree's grid and wave speeds scale) +
//!   the terminals' (/ `stiffness_scale`, as `Model::new` scales Cs) + the sinus compliance (which the distributed
//!   root keeps in every phase); linear, V_a = C·P_a.
//!
//! Two circulations ([`Circulation`]):
//! - `Closed`: the arteries drain into the venous compartment of the loop, the ventricle fills from the pulmonary
//!   veins; the total blood volume is conserved exactly (the right-hand sides sum to zero at every RK4 stage);
//! - `Reduced` (Section 4.3, the estimation's model): no loop; the ventricle starts each beat filled to EDV (and is
//!   not filled otherwise), and the arteries drain to the constant central venous pressure `pv`.
//!
//! Time stepping: classical RK4 on the state (V_lv, Q_valve, V_a, backflow, ejected volume, the loop's four
//! volumes) with a fixed step per beat, at most [`LumpedOptions::max_step_s`], ending exactly on the beat's end. The
//! aortic valve opens and closes at the instant its condition is met inside a step (located by regula falsi on
//! the RK4 sub-step), not at the next step boundary: otherwise the beat map jumps by a step whenever the opening
//! instant crosses a step boundary, and some parameter sets hop between two states forever instead of settling.
//!
//! The steady state is found by the driver the distributed model uses, `crate::steady_state`: the RMS change of
//! the aortic root pressure between consecutive beats (sampled at every step end), as a fraction of pulse
//! pressure, below a tolerance. In the reduced circulation the only state a beat carries to the next is the
//! arterial volume, so the beat map is a scalar function and its fixed point is found by secant steps between beats
//! (the beat after a jump is not compared with the one before it, so the steady state is checked by a beat that
//! starts where the previous one ended).

use super::baroreflex::{Baroreflex, BaroreflexError, ReflexBaseline};
use super::lumped_loop;
use crate::network::Network;
use crate::solver::heart::{valve_jet_drive, ventricular_pressure};
use crate::solver::model::{HeartModel, LoopModel, Model, SolverOptions};
use crate::solver::parameters::Parameters;
use crate::solver::state::LumpedState;
use crate::solver::tube_law::TubeLaw;
use crate::steady_state::{self, PeriodicSystem, SteadyStateCriterion};
use crate::units::{
    cgs_to_mmhg_per_ml, cgs_to_pru, dyn_cm2_to_mmhg, ml_s_to_l_min, mmhg_per_ml_to_cgs, mmhg_to_dyn_cm2,
};

/// Which circulation the lumped model closes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Circulation {
    /// The whole loop: arteries, veins, right heart, lungs, left heart.
    Closed,
    /// Section 4.3's reduced model: the ventricle starts every beat at `edv_ml`, the arteries drain to the constant
    /// venous pressure `pv` of the parameters.
    Reduced { edv_ml: f64 },
}

/// Run control.
#[derive(Debug, Clone, PartialEq)]
pub struct LumpedOptions {
    /// Largest RK4 step (s).
    pub max_step_s: f64,
    pub min_beats: usize,
    pub max_beats: usize,
    /// RMS beat-to-beat change of the root pressure as a fraction of pulse pressure.
    pub steady_tolerance: f64,
    /// Arterial pressure the run starts from (mmHg), as the distributed driver's.
    pub initial_pressure_mmhg: f64,
    /// Reduced circulation: find the periodic state by secant steps on the arterial volume between beats.
    pub accelerate: bool,
}

impl Default for LumpedOptions {
    fn default() -> Self {
        LumpedOptions {
            max_step_s: 5e-4,
            min_beats: 3,
            max_beats: 400,
            steady_tolerance: 1e-4,
            initial_pressure_mmhg: SolverOptions::default().initial_pressure_mmhg,
            accelerate: true,
        }
    }
}

/// What can go wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LumpedError {
    #[error("the end-diastolic volume {edv_ml} ml must exceed the ventricle's zero-pressure volume {v0_ml} ml")]
    EdvTooSmall { edv_ml: f64, v0_ml: f64 },
    #[error("lumped model option {name} = {value} is invalid: {why}")]
    InvalidOption { name: &'static str, value: f64, why: &'static str },
    #[error("the lumped model diverged at t = {time_s:.4} s: {what}")]
    Diverged { time_s: f64, what: String },
    #[error(transparent)]
    Reflex(#[from] BaroreflexError),
    #[error("the lumped model needs a network with a heart and a [loop]; this one is driven by a prescribed inflow")]
    NoLoop,
}

/// One beat, sampled at every step end, clinical units.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LumpedBeat {
    /// Time from the beat's start (s).
    pub time_s: Vec<f64>,
    /// Aortic root pressure, P_a + Z_c·Q (mmHg).
    pub root_pressure_mmhg: Vec<f64>,
    /// Pressure across the arterial compliance (mmHg).
    pub arterial_pressure_mmhg: Vec<f64>,
    pub lv_pressure_mmhg: Vec<f64>,
    pub lv_volume_ml: Vec<f64>,
    pub valve_flow_ml_s: Vec<f64>,
    pub venous_pressure_mmhg: Vec<f64>,
}

impl LumpedBeat {
    fn clear(&mut self) {
        self.time_s.clear();
        self.root_pressure_mmhg.clear();
        self.arterial_pressure_mmhg.clear();
        self.lv_pressure_mmhg.clear();
        self.lv_volume_ml.clear();
        self.valve_flow_ml_s.clear();
        self.venous_pressure_mmhg.clear();
    }
}

/// One beat's summary, clinical units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeatSummary {
    /// Start of the beat (s, from the start of the run that produced it).
    pub start_s: f64,
    pub period_s: f64,
    pub heart_rate_bpm: f64,
    /// Mean, peak and minimum aortic root pressure (mmHg).
    pub map_mmhg: f64,
    pub systolic_mmhg: f64,
    pub diastolic_mmhg: f64,
    /// Net volume through the aortic valve (ml) and cardiac output.
    pub stroke_volume_ml: f64,
    pub cardiac_output_ml_s: f64,
    pub cardiac_output_l_min: f64,
    pub edv_ml: f64,
    pub esv_ml: f64,
    pub lv_peak_pressure_mmhg: f64,
    pub mean_venous_pressure_mmhg: f64,
    /// The effectors in force during the beat.
    pub elv_max_mmhg_ml: f64,
    pub erv_max_mmhg_ml: f64,
    pub svr_pru: f64,
    pub venous_unstressed_change_ml: f64,
}

impl BeatSummary {
    /// What, if anything, makes this beat physically impossible (see `crate::solver::plausibility`): a non-finite
    /// value, a mean or peak pressure outside −50…400 mmHg, a ventricle ejecting less than 1 ml. `None` if
    /// plausible. For the beats of a transient, which no steady-state check covers.
    pub fn implausibility(&self) -> Option<String> {
        use crate::solver::plausibility::{MIN_STROKE_VOLUME_ML, PRESSURE_CEILING_MMHG, PRESSURE_FLOOR_MMHG};
        let values = [
            ("heart rate", self.heart_rate_bpm, "bpm"),
            ("mean root pressure", self.map_mmhg, "mmHg"),
            ("systolic pressure", self.systolic_mmhg, "mmHg"),
            ("diastolic pressure", self.diastolic_mmhg, "mmHg"),
            ("stroke volume", self.stroke_volume_ml, "ml"),
            ("end-diastolic volume", self.edv_ml, "ml"),
            ("end-systolic volume", self.esv_ml, "ml"),
            ("mean venous pressure", self.mean_venous_pressure_mmhg, "mmHg"),
        ];
        let at = self.start_s;
        if let Some((name, v, unit)) = values.iter().find(|(_, v, _)| !v.is_finite()) {
            return Some(format!("the {name} of the beat at {at:.2} s is {v} {unit}"));
        }
        for (name, v) in [("systolic", self.systolic_mmhg), ("diastolic", self.diastolic_mmhg)] {
            if !(PRESSURE_FLOOR_MMHG..=PRESSURE_CEILING_MMHG).contains(&v) {
                return Some(format!(
                    "the {name} root pressure of the beat at {at:.2} s is {v:.1} mmHg, outside \
                     {PRESSURE_FLOOR_MMHG}…{PRESSURE_CEILING_MMHG} mmHg"
                ));
            }
        }
        if !(self.stroke_volume_ml >= MIN_STROKE_VOLUME_ML) {
            return Some(format!(
                "the left ventricle ejected {:.2} ml in the beat at {at:.2} s (at least {MIN_STROKE_VOLUME_ML} ml)",
                self.stroke_volume_ml
            ));
        }
        if self.esv_ml < 0.0 {
            return Some(format!("the ventricular volume went to {:.2} ml in the beat at {at:.2} s", self.esv_ml));
        }
        None
    }
}

/// The outcome of [`LumpedModel::run_to_steady_state`].
#[derive(Debug, Clone, PartialEq)]
pub struct LumpedResult {
    pub converged: bool,
    pub beats: usize,
    pub last_change: f64,
    /// The last beat's summary and samples.
    pub summary: BeatSummary,
    pub beat: LumpedBeat,
    /// Total blood volume at the end minus at the start (ml; closed circulation only, else 0).
    pub volume_drift_ml: f64,
    /// Total blood volume at the start (ml).
    pub blood_volume_ml: f64,
}

impl LumpedResult {
    /// What, if anything, makes this steady state physically impossible (see `crate::solver::plausibility`): a
    /// negative ventricular volume, pressures below the floor, a ventricle that never ejects, blood created or
    /// destroyed. `None` if plausible. (Not checked inside [`LumpedModel::run_to_steady_state`]: the screening of
    /// the parameter space runs it at thousands of points and discards implausible ones by their pressure and
    /// output.)
    pub fn implausibility(&self) -> Option<String> {
        use crate::solver::plausibility::{blood_volume, ejection, pressure_floor, volume, Check};
        let b = &self.beat;
        let mut c = Check::new(&b.time_s);
        c.period(self.summary.period_s);
        c.samples("the aortic root pressure", &b.root_pressure_mmhg, pressure_floor, "mmHg");
        c.samples("the arterial pressure", &b.arterial_pressure_mmhg, pressure_floor, "mmHg");
        c.samples("the left-ventricular pressure", &b.lv_pressure_mmhg, pressure_floor, "mmHg");
        c.samples("the venous pressure", &b.venous_pressure_mmhg, pressure_floor, "mmHg");
        c.samples("the left-ventricular volume", &b.lv_volume_ml, volume, "ml");
        // The reduced circulation reports no drift (its venous reservoir is unbounded): 0 passes.
        blood_volume(&mut c, self.blood_volume_ml, self.volume_drift_ml, self.beats);
        ejection(&mut c, &b.valve_flow_ml_s);
        c.finding()
    }
}

/// A step change of the peripheral resistance at a time (s from the transient's start): R ← R × factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SvrStep {
    pub time_s: f64,
    pub factor: f64,
}

const V_LV: usize = 0;
const Q: usize = 1;
const V_ART: usize = 2;
const BACKFLOW: usize = 3;
const EJECTED: usize = 4;
const VEN: usize = 5;
const RV: usize = 6;
const PA: usize = 7;
const PV: usize = 8;
const N: usize = 9;

type Y = [f64; N];

/// The lumped circulation: constants (CGS) and state.
#[derive(Debug, Clone)]
pub struct LumpedModel {
    heart: HeartModel,
    lumped: LoopModel,
    root_law: TubeLaw,
    rho: f64,
    zc: f64,
    compliance: f64,
    /// The network's peripheral resistance at svr_scale = 1, and the one in force.
    resistance_network: f64,
    resistance: f64,
    svr_scale: f64,
    /// Venous pressure: the initial one (closed) or the constant CVP (reduced), dyn/cm².
    pv: f64,
    circulation: Circulation,
    edv: f64,
    y: Y,
    valve_open: bool,
    /// Time at the start of the current beat (s).
    t: f64,
    current: LumpedBeat,
    previous: LumpedBeat,
}

fn min_max(x: &[f64]) -> (f64, f64) {
    x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)))
}

fn axpy(y: &Y, k: &Y, h: f64) -> Y {
    std::array::from_fn(|i| y[i] + h * k[i])
}

impl LumpedModel {
    /// The closed circulation of a network with parameters.
    pub fn new(network: &Network, params: &Parameters) -> Result<LumpedModel, LumpedError> {
        Self::build(network, params, Circulation::Closed)
    }

    /// Section 4.3's reduced circulation: EDV fixed, drainage to the constant venous pressure `params.pv_mmhg`.
    pub fn reduced(network: &Network, params: &Parameters, edv_ml: f64) -> Result<LumpedModel, LumpedError> {
        if !(edv_ml.is_finite() && edv_ml > params.lv_v0_ml) {
            return Err(LumpedError::EdvTooSmall { edv_ml, v0_ml: params.lv_v0_ml });
        }
        Self::build(network, params, Circulation::Reduced { edv_ml })
    }

    fn build(network: &Network, params: &Parameters, circulation: Circulation) -> Result<LumpedModel, LumpedError> {
        // The elastic law: its reference area and wave speed are the network's (the viscoelastic law's instantaneous
        // elastic area is A0/(1 + J∞)).
        let options = SolverOptions { wall: crate::solver::model::Wall::Elastic, ..SolverOptions::default() };
        let model = Model::new(network, params, options);
        let lumped_loop = model.lumped.ok_or(LumpedError::NoLoop)?;
        let root_law = model.law[model.heart.node];
        let terminal_compliance: f64 = model.terminals.iter().map(|t| t.multiplicity * t.cs).sum();
        let tree = network.tree_compliance_cgs() * params.length_scale / params.stiffness_scale;
        let compliance = tree + terminal_compliance + model.heart.c_sinus;
        // At svr_scale 1 (the baroreflex scales it), with the splanchnic share in force.
        let resistance_network = params.peripheral_resistance_cgs(network) / params.svr_scale;
        let edv = match circulation {
            Circulation::Reduced { edv_ml } => edv_ml,
            Circulation::Closed => 0.0,
        };
        let mut m = LumpedModel {
            zc: model.rho * root_law.c0 / root_law.a0,
            rho: model.rho,
            heart: model.heart,
            lumped: lumped_loop,
            root_law,
            compliance,
            resistance_network,
            resistance: resistance_network * params.svr_scale,
            svr_scale: params.svr_scale,
            pv: model.pv_initial,
            circulation,
            edv,
            y: [0.0; N],
            valve_open: false,
            t: 0.0,
            current: LumpedBeat::default(),
            previous: LumpedBeat::default(),
        };
        m.reset(SolverOptions::default().initial_pressure_mmhg);
        Ok(m)
    }

    /// Back to the initial state, with the arteries at `initial_pressure_mmhg`.
    pub fn reset(&mut self, initial_pressure_mmhg: f64) {
        let mut y = [0.0; N];
        y[V_ART] = self.compliance * mmhg_to_dyn_cm2(initial_pressure_mmhg);
        match self.circulation {
            Circulation::Closed => {
                let fill = lumped_loop::initial_state(&self.lumped, &self.heart, self.pv);
                y[V_LV] = fill.lv_volume;
                y[VEN] = fill.lumped.venous;
                y[RV] = fill.lumped.right_ventricle;
                y[PA] = fill.lumped.pulmonary_arteries;
                y[PV] = fill.lumped.pulmonary_veins;
            }
            Circulation::Reduced { .. } => y[V_LV] = self.edv,
        }
        self.y = y;
        self.valve_open = false;
        self.t = 0.0;
    }

    pub fn circulation(&self) -> Circulation {
        self.circulation
    }

    /// The windkessel: characteristic impedance, resistance in force and compliance (PRU, PRU, ml/mmHg).
    pub fn windkessel(&self) -> (f64, f64, f64) {
        (cgs_to_pru(self.zc), cgs_to_pru(self.resistance), crate::units::cgs_to_ml_per_mmhg(self.compliance))
    }

    /// The network's peripheral resistance at `svr_scale` = 1 (PRU).
    pub fn network_resistance_pru(&self) -> f64 {
        cgs_to_pru(self.resistance_network)
    }

    /// Total blood volume above the compartments' zero-pressure volumes (ml): ventricle, arteries and (closed)
    /// the loop.
    pub fn blood_volume_ml(&self) -> f64 {
        let y = &self.y;
        y[V_LV] + y[V_ART] + y[VEN] + y[RV] + y[PA] + y[PV]
    }

    fn loop_state(y: &Y) -> LumpedState {
        LumpedState { venous: y[VEN], right_ventricle: y[RV], pulmonary_arteries: y[PA], pulmonary_veins: y[PV] }
    }

    /// Right-hand side at time `t` into the beat, with the aortic valve open or closed.
    fn derivative(&self, t: f64, y: &Y, open: bool) -> Y {
        let h = &self.heart;
        let e = HeartModel::elastance(&h.left, h.activation(t));
        let p_art = y[V_ART] / self.compliance;
        let closed_loop = self.circulation == Circulation::Closed;
        let ls = Self::loop_state(y);
        let lp = closed_loop.then(|| lumped_loop::pressures(&self.lumped, h, &ls, t));
        let p_ven = lp.map_or(self.pv, |lp| lp.venous);
        let q_b = (p_art - p_ven) / self.resistance;
        let mut d = [0.0; N];
        let q_m;
        if open {
            let q = y[Q];
            let p_root = p_art + self.zc * q;
            let area = self.root_law.area(p_art);
            let p_lv = ventricular_pressure(&h.left, e, y[V_LV], q, h.pth);
            d[Q] = area / (self.rho * h.inertance_length) * valve_jet_drive(self.rho, p_lv, p_root, q / area);
            d[V_LV] = -q;
            d[V_ART] = q - q_b;
            d[BACKFLOW] = (-q).max(0.0);
            d[EJECTED] = q;
            q_m = 0.0;
        } else {
            let p_lv = ventricular_pressure(&h.left, e, y[V_LV], 0.0, h.pth);
            q_m = lp.map_or(0.0, |lp| ((lp.pulmonary_veins - p_lv) / self.lumped.r_pv).max(0.0));
            d[V_LV] = q_m;
            d[V_ART] = -q_b;
        }
        if closed_loop {
            let dl = lumped_loop::derivative(&self.lumped, h, &ls, t, q_b, q_m);
            d[VEN] = dl.venous;
            d[RV] = dl.right_ventricle;
            d[PA] = dl.pulmonary_arteries;
            d[PV] = dl.pulmonary_veins;
        }
        d
    }

    fn record(&mut self, t: f64) {
        let h = &self.heart;
        let y = &self.y;
        let e = HeartModel::elastance(&h.left, h.activation(t));
        let p_art = y[V_ART] / self.compliance;
        let q = if self.valve_open { y[Q] } else { 0.0 };
        let p_lv = ventricular_pressure(&h.left, e, y[V_LV], q, h.pth);
        let p_ven = match self.circulation {
            Circulation::Closed => lumped_loop::pressures(&self.lumped, h, &Self::loop_state(y), t).venous,
            Circulation::Reduced { .. } => self.pv,
        };
        let b = &mut self.current;
        b.time_s.push(t);
        b.root_pressure_mmhg.push(dyn_cm2_to_mmhg(p_art + self.zc * q));
        b.arterial_pressure_mmhg.push(dyn_cm2_to_mmhg(p_art));
        b.lv_pressure_mmhg.push(dyn_cm2_to_mmhg(p_lv));
        b.lv_volume_ml.push(y[V_LV]);
        b.valve_flow_ml_s.push(q);
        b.venous_pressure_mmhg.push(dyn_cm2_to_mmhg(p_ven));
    }

    fn rk4(&self, t: f64, h: f64, y: &Y, open: bool) -> Y {
        let k1 = self.derivative(t, y, open);
        let k2 = self.derivative(t + 0.5 * h, &axpy(y, &k1, 0.5 * h), open);
        let k3 = self.derivative(t + 0.5 * h, &axpy(y, &k2, 0.5 * h), open);
        let k4 = self.derivative(t + h, &axpy(y, &k3, h), open);
        std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }

    /// Isovolumic ventricular pressure minus arterial pressure: the aortic valve opens where it turns positive.
    fn opening_margin(&self, t: f64, y: &Y) -> f64 {
        let h = &self.heart;
        let e = HeartModel::elastance(&h.left, h.activation(t));
        ventricular_pressure(&h.left, e, y[V_LV], 0.0, h.pth) - y[V_ART] / self.compliance
    }

    /// Backflow since opening minus the closing volume: the valve closes where it turns positive (during backflow).
    fn closing_margin(&self, y: &Y) -> f64 {
        y[BACKFLOW] - self.heart.closing_volume
    }

    /// The fraction θ ∈ (0, 1] of the step `h` from `y` (valve `open`) at which `g` crosses zero, g(0) ≤ 0 < g(1),
    /// by the Illinois variant of regula falsi, each trial an RK4 step of θh.
    fn locate(&self, t: f64, h: f64, y: &Y, open: bool, g: impl Fn(&Self, f64, &Y) -> f64) -> f64 {
        let (mut a, mut b) = (0.0, 1.0);
        let (mut ga, mut gb) = (g(self, t, y), g(self, t + h, &self.rk4(t, h, y, open)));
        let mut side = 0;
        for _ in 0..60 {
            let c = (a * gb - b * ga) / (gb - ga);
            if !(c > a && c < b) || b - a < 1e-12 {
                break;
            }
            let gc = g(self, t + c * h, &self.rk4(t, c * h, y, open));
            if gc > 0.0 {
                b = c;
                gb = gc;
                if side == -1 {
                    ga *= 0.5;
                }
                side = -1;
            } else {
                a = c;
                ga = gc;
                if side == 1 {
                    gb *= 0.5;
                }
                side = 1;
            }
            if gc.abs() <= 1e-12 * (1.0 + gc.abs()) {
                break;
            }
        }
        b
    }

    /// One step from `t0` over `dt`, switching the aortic valve where it opens or closes inside the step (located by
    /// [`Self::locate`]), so that the beat map is continuous in the state.
    fn step(&mut self, t0: f64, dt: f64) {
        let mut t = t0;
        let mut remaining = dt;
        // At most one opening and one closing in a step.
        for _ in 0..3 {
            let open = self.valve_open;
            if !open && self.opening_margin(t, &self.y) > 0.0 {
                self.open_valve();
                continue;
            }
            let y0 = self.y;
            let y1 = self.rk4(t, remaining, &y0, open);
            let event = if open {
                y1[Q] < 0.0 && self.closing_margin(&y1) >= 0.0
            } else {
                self.opening_margin(t + remaining, &y1) > 0.0
            };
            if !event || remaining <= 1e-12 * dt {
                self.y = y1;
                return;
            }
            let theta = if open {
                self.locate(t, remaining, &y0, true, |m, _, y| m.closing_margin(y))
            } else {
                self.locate(t, remaining, &y0, false, |m, t, y| m.opening_margin(t, y))
            };
            self.y = self.rk4(t, theta * remaining, &y0, open);
            t += theta * remaining;
            remaining -= theta * remaining;
            if open {
                self.valve_open = false;
                self.y[Q] = 0.0;
            } else {
                self.open_valve();
            }
        }
        let y0 = self.y;
        self.y = self.rk4(t, remaining, &y0, self.valve_open);
    }

    fn open_valve(&mut self) {
        self.valve_open = true;
        self.y[Q] = 0.0;
        self.y[BACKFLOW] = 0.0;
    }

    /// Run one beat of the heart's current period from the current state; the samples go to `self.current`.
    fn run_beat(&mut self, max_step: f64) -> Result<BeatSummary, LumpedError> {
        let period = self.heart.period;
        let n = (period / max_step).ceil().max(1.0) as usize;
        let dt = period / n as f64;
        if let Circulation::Reduced { .. } = self.circulation {
            self.y[V_LV] = self.edv;
            self.y[Q] = 0.0;
            self.valve_open = false;
        }
        self.y[EJECTED] = 0.0;
        self.current.clear();
        self.record(0.0);
        let mut venous_integral = 0.0;
        for k in 0..n {
            let t0 = k as f64 * dt;
            self.step(t0, dt);
            if !self.y.iter().all(|v| v.is_finite()) || self.y[V_LV] <= 0.0 {
                return Err(LumpedError::Diverged {
                    time_s: self.t + t0 + dt,
                    what: format!(
                        "ventricular volume {:.3} ml, arterial pressure {:.2} mmHg, valve flow {:.3} ml/s",
                        self.y[V_LV],
                        dyn_cm2_to_mmhg(self.y[V_ART] / self.compliance),
                        self.y[Q]
                    ),
                });
            }
            self.record(t0 + dt);
            venous_integral += self.current.venous_pressure_mmhg.last().copied().unwrap_or(0.0);
        }
        let b = &self.current;
        // Samples at the step ends 1..=n cover the periodic beat once (the start sample is the previous end).
        let mean = |x: &[f64]| x[1..].iter().sum::<f64>() / (x.len() - 1) as f64;
        let (lo, hi) = min_max(&b.root_pressure_mmhg);
        let (esv, edv) = min_max(&b.lv_volume_ml);
        let sv = self.y[EJECTED];
        let summary = BeatSummary {
            start_s: self.t,
            period_s: period,
            heart_rate_bpm: 60.0 / period,
            map_mmhg: mean(&b.root_pressure_mmhg),
            systolic_mmhg: hi,
            diastolic_mmhg: lo,
            stroke_volume_ml: sv,
            cardiac_output_ml_s: sv / period,
            cardiac_output_l_min: ml_s_to_l_min(sv / period),
            edv_ml: edv,
            esv_ml: esv,
            lv_peak_pressure_mmhg: b.lv_pressure_mmhg.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            mean_venous_pressure_mmhg: venous_integral / n as f64,
            elv_max_mmhg_ml: cgs_to_mmhg_per_ml(self.heart.left.e_max),
            erv_max_mmhg_ml: cgs_to_mmhg_per_ml(self.heart.right.e_max),
            svr_pru: cgs_to_pru(self.resistance),
            venous_unstressed_change_ml: self.lumped.venous_unstressed_change,
        };
        self.t += period;
        Ok(summary)
    }

    fn check_options(opts: &LumpedOptions) -> Result<(), LumpedError> {
        let bad = |name, value, why| Err(LumpedError::InvalidOption { name, value, why });
        if !(opts.max_step_s > 0.0 && opts.max_step_s <= 0.01) {
            return bad("max_step_s", opts.max_step_s, "it must lie in (0, 0.01] s");
        }
        if opts.max_beats == 0 || opts.min_beats > opts.max_beats {
            return bad("max_beats", opts.max_beats as f64, "it must be at least 1 and at least min_beats");
        }
        if !(opts.steady_tolerance > 0.0) {
            return bad("steady_tolerance", opts.steady_tolerance, "it must be positive");
        }
        if !opts.initial_pressure_mmhg.is_finite() {
            return bad("initial_pressure_mmhg", opts.initial_pressure_mmhg, "it must be finite");
        }
        Ok(())
    }

    /// Run whole beats from the initial state until the periodic steady state (or `max_beats`), by the driver the
    /// distributed model uses (`steady_state::run_to_steady_state`).
    pub fn run_to_steady_state(&mut self, opts: &LumpedOptions) -> Result<LumpedResult, LumpedError> {
        Self::check_options(opts)?;
        self.reset(opts.initial_pressure_mmhg);
        let v_start = self.blood_volume_ml();
        let reduced = matches!(self.circulation, Circulation::Reduced { .. });
        let criterion = SteadyStateCriterion {
            min_beats: opts.min_beats,
            max_beats: opts.max_beats,
            tolerance: opts.steady_tolerance,
        };
        let mut run = SteadyRun {
            model: self,
            max_step_s: opts.max_step_s,
            accelerate: reduced && opts.accelerate,
            start_volume: 0.0,
            secant: None,
            summary: None,
        };
        let outcome = steady_state::run_to_steady_state(&mut run, &criterion)?;
        let summary = run.summary.expect("at least one beat: max_beats ≥ 1 is checked");
        let volume_drift_ml = match self.circulation {
            Circulation::Closed => self.blood_volume_ml() - v_start,
            Circulation::Reduced { .. } => 0.0,
        };
        Ok(LumpedResult {
            converged: outcome.converged,
            beats: outcome.beats,
            last_change: outcome.last_change,
            summary,
            beat: self.current.clone(),
            volume_drift_ml,
            blood_volume_ml: v_start,
        })
    }

    /// The state the last beat ended in, which is the next beat's start, for a distributed run of the closed
    /// circulation to start from ([`crate::solver::SolverOptions::warm_start`]). `None` for the reduced model.
    pub fn beat_start_state(&self) -> Option<crate::solver::state::WarmStart> {
        matches!(self.circulation, Circulation::Closed).then(|| crate::solver::state::WarmStart {
            arterial_pressure: self.y[V_ART] / self.compliance,
            lv_volume: self.y[V_LV],
            lumped: LumpedState {
                venous: self.y[VEN],
                right_ventricle: self.y[RV],
                pulmonary_arteries: self.y[PA],
                pulmonary_veins: self.y[PV],
            },
        })
    }

    /// Where the distributed reduced model (Section 4.3) can start its arteries (mmHg, uniform): the arterial
    /// pressure at a beat's start in the periodic state of the same reduced circulation in 0-D. The reduced model
    /// drains to a fixed venous pressure and refills to a fixed EDV, so its periodic state does not depend on where
    /// it starts; a start near it only saves the beats the windkessels would take to charge from the default 90
    /// mmHg (the library's points reach mean pressures from 50 to 90 mmHg). `None` if the 0-D run fails or does
    /// not settle, and the caller keeps its default.
    pub fn reduced_start_pressure_mmhg(network: &Network, params: &Parameters, edv_ml: f64) -> Option<f64> {
        let mut m = LumpedModel::reduced(network, params, edv_ml).ok()?;
        let r = m.run_to_steady_state(&LumpedOptions { steady_tolerance: 1e-3, ..LumpedOptions::default() }).ok()?;
        let p = *r.beat.arterial_pressure_mmhg.first()?;
        (r.converged && p.is_finite()).then_some(p)
    }

    /// The zero-error effector values of this model, for a [`Baroreflex`].
    pub fn reflex_baseline(&self) -> ReflexBaseline {
        ReflexBaseline {
            rr_interval_s: self.heart.period,
            elv_max_mmhg_ml: cgs_to_mmhg_per_ml(self.heart.left.e_max),
            erv_max_mmhg_ml: cgs_to_mmhg_per_ml(self.heart.right.e_max),
            svr_scale: self.svr_scale,
            peripheral_resistance_pru: cgs_to_pru(self.resistance_network),
        }
    }

    /// Run on from the current state for `duration_s` (whole beats), with steps of the peripheral resistance and,
    /// if given, the baroreflex setting each beat's period, contractilities, resistance and venous zero-pressure
    /// volume at the beat's start and observing the beat's mean root pressure at its end. Times in the summaries
    /// and the steps are from the start of this call; a step takes effect at the first beat that starts at or after
    /// its time. `on_beat` sees each beat as it finishes.
    pub fn run_transient(
        &mut self,
        duration_s: f64,
        max_step_s: f64,
        steps: &[SvrStep],
        mut reflex: Option<&mut Baroreflex>,
        on_beat: &mut dyn FnMut(&BeatSummary),
    ) -> Result<Vec<BeatSummary>, LumpedError> {
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(LumpedError::InvalidOption {
                name: "duration_s",
                value: duration_s,
                why: "it must be positive",
            });
        }
        if let Some(s) = steps.iter().find(|s| !(s.factor.is_finite() && s.factor > 0.0)) {
            return Err(LumpedError::InvalidOption {
                name: "svr step factor",
                value: s.factor,
                why: "it must be positive",
            });
        }
        let origin = self.t;
        let mut applied = vec![false; steps.len()];
        let mut out = Vec::new();
        while self.t - origin < duration_s - 1e-9 {
            let now = self.t - origin;
            for (k, s) in steps.iter().enumerate() {
                if !applied[k] && now + 1e-9 >= s.time_s {
                    applied[k] = true;
                    self.svr_scale *= s.factor;
                    if let Some(r) = reflex.as_deref_mut() {
                        let mut b = *r.baseline();
                        b.svr_scale *= s.factor;
                        r.set_baseline(b);
                    }
                }
            }
            let mut svr_scale = self.svr_scale;
            if let Some(r) = reflex.as_deref() {
                let e = r.effect(self.t);
                self.heart.period = e.rr_interval_s;
                self.heart.left.e_max = mmhg_per_ml_to_cgs(e.elv_max_mmhg_ml);
                self.heart.right.e_max = mmhg_per_ml_to_cgs(e.erv_max_mmhg_ml);
                svr_scale = e.svr_scale;
                if self.circulation == Circulation::Closed {
                    self.lumped.venous_unstressed_change = e.venous_unstressed_change_ml;
                }
            }
            self.resistance = self.resistance_network * svr_scale;
            let start = self.t;
            let mut summary = self.run_beat(max_step_s)?;
            if let Some(r) = reflex.as_deref_mut() {
                r.observe_beat(start, self.t, summary.map_mmhg)?;
            }
            summary.start_s = start - origin;
            std::mem::swap(&mut self.current, &mut self.previous);
            on_beat(&summary);
            out.push(summary);
        }
        Ok(out)
    }
}

/// The lumped model's beats as the periodic-steady-state driver sees them, with the reduced circulation's secant
/// acceleration between beats. In the reduced circulation the only state a beat carries to the next is the arterial
/// volume, so the beat map is a scalar function x ↦ F(x) (arterial volume at the beat's start and end) and its fixed
/// point is found by secant steps on g(x) = F(x) − x; the beat after a jump starts where no beat ended, and is not
/// compared with the one before it.
struct SteadyRun<'a> {
    model: &'a mut LumpedModel,
    max_step_s: f64,
    /// Secant steps between beats (reduced circulation with [`LumpedOptions::accelerate`]).
    accelerate: bool,
    /// Arterial volume at the start of the beat just run (cm³).
    start_volume: f64,
    /// The last beat's (x, g(x)).
    secant: Option<(f64, f64)>,
    /// The summary of the beat just run.
    summary: Option<BeatSummary>,
}

impl PeriodicSystem for SteadyRun<'_> {
    type Error = LumpedError;

    fn run_beat(&mut self) -> Result<(), LumpedError> {
        self.start_volume = self.model.y[V_ART];
        self.summary = Some(self.model.run_beat(self.max_step_s)?);
        Ok(())
    }

    fn root_pressures(&self) -> (&[f64], &[f64]) {
        (&self.model.previous.root_pressure_mmhg, &self.model.current.root_pressure_mmhg)
    }

    fn next_beat(&mut self) -> bool {
        let m = &mut *self.model;
        std::mem::swap(&mut m.current, &mut m.previous);
        if !self.accelerate {
            return true;
        }
        let x = self.start_volume;
        let fx = m.y[V_ART];
        let g = fx - x;
        let mut jumped = false;
        if let Some((x0, g0)) = self.secant {
            if (g - g0).abs() > 0.0 && (x - x0).abs() > 0.0 {
                let next = x - g * (x - x0) / (g - g0);
                // Only jump where it helps: a relative step the natural iteration would take long to make.
                if next.is_finite() && next > 0.0 && (next - fx).abs() > 1e-9 * fx.abs() {
                    m.y[V_ART] = next;
                    jumped = true;
                }
            }
        }
        self.secant = Some((x, g));
        !jumped
    }
}

#[cfg(test)]
mod tests;
