//! The solver: the model of the thesis's Chapter 2 stepped in time.
//!
//! - [`parameters`]: the governing parameters a user sets, in clinical units, with their ranges (Table 4.1);
//! - [`model`]: a network and parameters flattened into CGS arrays (configuration, read-only while stepping);
//! - [`state`]: what evolves (struct of arrays over all nodes, terminal charges, ventricle, lumped loop);
//! - [`interior`]: MacCormack (2.2.11)–(2.2.13); [`characteristic`]: the coupling of every boundary to the interior;
//! - boundaries: [`junction`] (2.3.1)–(2.3.13), [`terminal`] (2.3.22)–(2.3.43), [`heart`] (2.3.14)–(2.3.21);
//! - [`inlet`]: the ventricle or a prescribed inflow at the root;
//! - [`memory`]: Zielke friction and viscoelastic creep at every node, recursive or by direct history sums;
//! - [`lumped_loop`]: the venous and pulmonary loop with the right ventricle (2.4.1)–(2.4.8);
//! - [`lumped_model`]: the whole circulation in 0-D (closed, or Section 4.3's reduced form), the screening model of
//!   Section 4.4;
//! - [`baroreflex`]: the baroreceptor reflex of Section 2.5 as a per-beat state machine any driver can feed;
//! - [`plausibility`]: the physical checks every finished run passes before it is reported;
//! - [`simulation`]: the driver that owns the time loop, its steady-state detection, probes and recording.
//!
//! Assumptions are those of Section 2.2.1: incompressible Newtonian blood, one-dimensional flow, linearly tapered
//! segments, leakage proportional to transmural pressure.

pub mod baroreflex;
pub mod characteristic;
pub mod heart;
pub mod inlet;
pub mod interior;
pub mod junction;
pub mod kelvin_voigt;
pub mod lumped_loop;
pub mod lumped_model;
pub mod memory;
pub mod model;
pub mod parameters;
pub mod plausibility;
pub mod simulation;
pub mod state;
pub mod terminal;
pub mod tube_law;

pub use baroreflex::{Baroreflex, BaroreflexError, BaroreflexParams, ImpulseResponse, ReflexBaseline, ReflexEffect};
pub use inlet::{Inlet, PeriodicWaveform};
pub use lumped_model::{
    BeatSummary, Circulation, LumpedBeat, LumpedError, LumpedModel, LumpedOptions, LumpedResult, SvrStep,
};
pub use memory::MemoryKind;
pub use model::{Friction, Model, SolverOptions, Wall};
pub use parameters::{ParameterError, ParameterInfo, Parameters, PARAMETERS};
pub use simulation::{BeatObserver, Probe, Recording, RunResult, Simulation, SolverError, Trace};

#[cfg(test)]
mod tests;
