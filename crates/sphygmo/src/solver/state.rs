//! The solver's state: everything that evolves in time, in CGS, struct of arrays over all grid nodes.
//! Configuration lives in [`super::model::Model`]; the state holds no parameters.

/// Aortic valve state (Section 2.3.2.a, phases 1–4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AorticValve {
    /// Phases 1 and 4: closed, the root held by the sinus compliance (2.3.18).
    Closed,
    /// Phases 2 and 3: open; `backflow` is the volume that has flowed back through it since it opened (cm³).
    Open { backflow: f64 },
}

/// Left ventricle state.
#[derive(Debug, Clone, Copy)]
pub struct LeftVentricle {
    /// Volume (cm³).
    pub volume: f64,
    /// Pressure at the end of the last step (dyn/cm²), for output.
    pub pressure: f64,
    /// Flow through the aortic valve (cm³/s), positive out of the ventricle.
    pub valve_flow: f64,
    /// Velocity of the valve jet (cm/s), the state of the unsteady-Bernoulli root condition (2.3.15).
    pub valve_velocity: f64,
    /// Flow through the mitral valve (cm³/s).
    pub mitral_flow: f64,
    pub valve: AorticValve,
}

/// Lumped venous and pulmonary loop: compartment volumes (cm³) above zero-pressure volume (2.4.1)–(2.4.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LumpedState {
    pub venous: f64,
    pub right_ventricle: f64,
    pub pulmonary_arteries: f64,
    pub pulmonary_veins: f64,
}

#[derive(Debug, Clone)]
pub struct State {
    /// Time (s).
    pub t: f64,
    /// Per node: velocity (cm/s), area (cm²), pressure (dyn/cm²).
    pub u: Vec<f64>,
    pub a: Vec<f64>,
    pub p: Vec<f64>,
    /// Per terminal: pressure across its compliance, Pc − Pv (dyn/cm²), (2.3.41).
    pub terminal_charge: Vec<f64>,
    pub lv: LeftVentricle,
    pub lumped: LumpedState,
}

/// Where a closed-circulation run starts its blood: the periodic state of the same circulation in 0-D at a beat's
/// start (from [`crate::lumped::LumpedModel::beat_start_state`]). The solver keeps the blood volume its
/// `initial_pressure_mmhg` fill defines and only distributes it as this state does (the veins take the
/// difference), so the periodic state it reaches is the same, in fewer beats.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WarmStart {
    /// The arteries' pressure (dyn/cm², uniform over the tree).
    pub arterial_pressure: f64,
    /// The left ventricle's volume (cm³).
    pub lv_volume: f64,
    /// The loop's compartments.
    pub lumped: LumpedState,
}
