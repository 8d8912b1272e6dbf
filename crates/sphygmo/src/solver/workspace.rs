//! The solver's scratch: everything a step writes before it commits, sized once when the solver is built and reused
//! by every step, so that the time loop never allocates. Nothing here carries information from one step to the
//! next: a step writes every value before it reads it (the state is in [`super::state`], the memory terms in
//! [`super::memory`], the coupling to the loop in [`super::coupling`]).

use super::characteristic::Characteristic;
use super::fields::NodeFieldsMut;
use super::interior::InteriorScratch;
use super::junction::{BranchEnd, JunctionScratch};
use super::kelvin_voigt::ViscousScratch;
use super::model::Model;
use super::state::State;
use super::terminal::TerminalSolution;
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
    /// The same for the second thread of a two-thread step ([`super::model::SolverOptions::threads`]).
    pub interior_b: InteriorScratch,
    pub viscous_b: ViscousScratch,
    pub junctions: Vec<JunctionWork>,
    /// The outgoing characteristics of the step at every terminal and at the root.
    pub terminal_chars: Vec<Characteristic>,
    /// The terminals' solutions of the step, before they are written into the new fields.
    pub terminal_solutions: Vec<TerminalSolution>,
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

/// One thread's share of the interior phase: the new fields of a contiguous run of segments (their nodes from
/// `fields.base` on), their interface fluxes and interior speeds (from segment `first_segment` on), and scratch.
pub struct InteriorPart<'a> {
    pub fields: NodeFieldsMut<'a>,
    pub first_segment: usize,
    pub interface_flux: &'a mut [[f64; 2]],
    pub interior_speed: &'a mut [f64],
    pub interior: &'a mut InteriorScratch,
    pub viscous: &'a mut ViscousScratch,
}

impl Workspace {
    /// The whole tree as one part.
    pub fn whole(&mut self) -> InteriorPart<'_> {
        InteriorPart {
            fields: NodeFieldsMut { u: &mut self.u_new, a: &mut self.a_new, p: &mut self.p_new, base: 0 },
            first_segment: 0,
            interface_flux: &mut self.interface_flux,
            interior_speed: &mut self.interior_speed,
            interior: &mut self.interior,
            viscous: &mut self.viscous,
        }
    }

    /// The tree in two parts, the segments before `segment` (whose nodes end at `node`) and the rest.
    pub fn halves(&mut self, segment: usize, node: usize) -> (InteriorPart<'_>, InteriorPart<'_>) {
        let (u0, u1) = self.u_new.split_at_mut(node);
        let (a0, a1) = self.a_new.split_at_mut(node);
        let (p0, p1) = self.p_new.split_at_mut(node);
        let (f0, f1) = self.interface_flux.split_at_mut(segment);
        let (s0, s1) = self.interior_speed.split_at_mut(segment);
        (
            InteriorPart {
                fields: NodeFieldsMut { u: u0, a: a0, p: p0, base: 0 },
                first_segment: 0,
                interface_flux: f0,
                interior_speed: s0,
                interior: &mut self.interior,
                viscous: &mut self.viscous,
            },
            InteriorPart {
                fields: NodeFieldsMut { u: u1, a: a1, p: p1, base: node },
                first_segment: segment,
                interface_flux: f1,
                interior_speed: s1,
                interior: &mut self.interior_b,
                viscous: &mut self.viscous_b,
            },
        )
    }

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
            interior_b: InteriorScratch::new(max_nodes),
            viscous_b: ViscousScratch::new(max_nodes),
            junctions,
            terminal_chars: vec![no_char; model.terminals.len()],
            terminal_solutions: vec![
                TerminalSolution { u: 0.0, a: 0.0, p: 0.0, charge: 0.0, outflow_volume: 0.0 };
                model.terminals.len()
            ],
            root_char: no_char,
            interface_flux: vec![[0.0; 2]; model.segments.len()],
            elastic_area: vec![0.0; model.node_count()],
            interior_speed: vec![f64::NAN; model.segments.len()],
        }
    }
}
