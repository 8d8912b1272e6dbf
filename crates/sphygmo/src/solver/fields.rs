//! Views passed to the interior scheme ([`super::interior`]) and to the boundary couplings
//! ([`super::characteristic`]) instead of long argument lists: the node fields at one time level, and what a step
//! reads besides them. Borrowed slices only; building a view allocates nothing.

use super::memory::StepMemory;
use super::model::Model;

/// The fields at one time level over all grid nodes (struct of arrays, CGS): velocity u (cm/s), area A (cm²),
/// pressure P (dyn/cm²).
#[derive(Debug, Clone, Copy)]
pub struct NodeFields<'a> {
    pub u: &'a [f64],
    pub a: &'a [f64],
    pub p: &'a [f64],
}

/// The fields at the new time level, written by a step: all nodes, or a contiguous run of them starting at node
/// `base` (one thread's share of the tree).
#[derive(Debug)]
pub struct NodeFieldsMut<'a> {
    pub u: &'a mut [f64],
    pub a: &'a mut [f64],
    pub p: &'a mut [f64],
    /// The node index of element 0.
    pub base: usize,
}

/// What one step reads besides the fields: the model, the leakage coefficients in force, the venous pressure the
/// tree leaks to, the step's length and the memory terms' coefficients of the step.
#[derive(Debug, Clone, Copy)]
pub struct StepInputs<'a> {
    pub model: &'a Model,
    /// Per node: the transmural leakage coefficient Φ in force (cm⁴/(dyn·s)), (2.2.3); the model's, divided by the
    /// baroreflex's resistance scale.
    pub phi: &'a [f64],
    /// Venous pressure Pv (dyn/cm²).
    pub pv: f64,
    /// Δt (s).
    pub dt: f64,
    /// Friction and creep coefficients of the step in progress.
    pub memory: &'a StepMemory,
}
