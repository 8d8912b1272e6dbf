//! The solver's scratch: everything a step writes before it commits, sized once when the solver is built and reused
//! by every step, so that the time loop never allocates. Nothing here carries information from one step to the
//! next: a step writes every value before it reads it (the state is in [`super::state`], the memory terms in
//! [`super::memory`], the coupling to the loop in [`super::coupling`]).

use super::characteristic::Characteristic;
use super::interior::InteriorScratch;
use super::junction::{BranchEnd, JunctionScratch};
use super::kelvin_voigt::ViscousScratch;
use super::model::Model;
use super::state::State;
use super::tube_law::TubeLaw;

/// One junction's scratch: its Newton solver's, and its branches' time-n end values, tube laws over the step and
/// solved end states.
#[derive(Debug, Clone)]
pub struct JunctionWork {
    pub scratch: JunctionScratch,
    pub law: Vec<TubeLaw>,
    /// Per branch: u, A and P of its end node at time n.
    pub old: [Vec<f64>; 3],
    pub ends: Vec<BranchEnd>,
}

/// Scratch buffers, predictor arrays and per-boundary intermediate results of one step.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// The fields at the new time level (per node), swapped with the state's when a step commits.
    pub u_new: Vec<f64>,
    pub a_new: Vec<f64>,
    pub p_new: Vec<f64>,
    /// The interior scheme's predictor, and the Kelvin–Voigt wall's tridiagonal solve (sized for the longest
    /// segment).
    pub interior: InteriorScratch,
    pub viscous: ViscousScratch,
    pub junctions: Vec<JunctionWork>,
    /// The outgoing characteristics of the step at every terminal and at the root.
    pub terminal_chars: Vec<Characteristic>,
    pub root_char: Characteristic,
    /// Per segment: the interior scheme's effective fluxes at its first and last interfaces in the last step.
    pub interface_flux: Vec<[f64; 2]>,
    /// Per segment: the largest signal speed over its interior nodes after the last step (infinite if one
    /// diverged), from the interior scheme; NaN where a later phase changed them (the Kelvin–Voigt wall's viscous
    /// step), so the divergence scan visits every node.
    pub interior_speed: Vec<f64>,
    /// The new elastic areas, committed to the wall memory after each step.
    pub elastic_area: Vec<f64>,
}

impl Workspace {
    /// Scratch for `model`, the new-level fields starting as `state`'s.
    pub fn new(model: &Model, state: &State) -> Workspace {
        let max_nodes = model.segments.iter().map(|s| s.nodes).max().unwrap_or(3);
        let no_char = Characteristic { u_star: 0.0, p_star: 0.0, g: 0.0, sigma: 1.0 };
        let junctions = model
            .junctions
            .iter()
            .map(|j| {
                let m = j.branches.len();
                JunctionWork {
                    scratch: JunctionScratch::new(m),
                    law: j.branches.iter().map(|b| model.law[b.node]).collect(),
                    old: std::array::from_fn(|_| vec![0.0; m]),
                    ends: vec![BranchEnd { u: 0.0, a: 0.0, p: 0.0 }; m],
                }
            })
            .collect();
        Workspace {
            u_new: state.u.clone(),
            a_new: state.a.clone(),
            p_new: state.p.clone(),
            interior: InteriorScratch::new(max_nodes),
            viscous: ViscousScratch::new(max_nodes),
            junctions,
            terminal_chars: vec![no_char; model.terminals.len()],
            root_char: no_char,
            interface_flux: vec![[0.0; 2]; model.segments.len()],
            elastic_area: vec![0.0; model.node_count()],
            interior_speed: vec![f64::NAN; model.segments.len()],
        }
    }
}
