//! The one-dimensional solver: the arterial tree of the thesis's Chapter 2 stepped in time, coupled to the 0-D
//! models of [`crate::lumped`].
//!
//! - `parameters`: the governing parameters a user sets, in clinical units, with their ranges (Table 4.1);
//! - `model`: a network and parameters flattened into CGS arrays (configuration, read-only while stepping);
//! - `state`: what evolves (struct of arrays over all nodes, terminal charges, ventricle, lumped loop);
//! - `fields`: views of the node fields and of what one step reads, for the schemes below;
//! - `interior`: MacCormack (2.2.11)–(2.2.13); `characteristic`: the coupling of every boundary to the interior;
//! - boundaries: `junction` (2.3.1)–(2.3.13) (with `stenosis`, Young and Tsai's lumped law), `terminal` (2.3.22)–(2.3.43), `heart` (2.3.14)–(2.3.21);
//! - `inlet`: the ventricle or a prescribed inflow at the root;
//! - `memory`: Zielke friction and viscoelastic creep at every node, recursive or by direct history sums;
//! - `kelvin_voigt`: the Kelvin–Voigt wall's viscous step;
//! - `workspace`: the per-step scratch; `coupling`: the lumped loop on its own clock (2.4.1)–(2.4.8), the
//!   volume bookkeeping and the baroreflex's effectors in force;
//! - `recorder`: probes and the recording of a beat;
//! - `plausibility`: the physical checks every finished run passes before it is reported;
//! - `driver`: the [`Solver`], which owns the time loop, its phases, and runs beats to the periodic steady state
//!   with `crate::steady_state`.
//!
//! Assumptions are those of Section 2.2.1: incompressible Newtonian blood, one-dimensional flow, linearly tapered
//! segments, leakage proportional to transmural pressure.

pub(crate) mod characteristic;
pub(crate) mod coupling;
pub(crate) mod driver;
pub(crate) mod fields;
pub(crate) mod heart;
pub(crate) mod inlet;
pub(crate) mod interior;
pub(crate) mod junction;
pub(crate) mod kelvin_voigt;
pub(crate) mod memory;
pub(crate) mod model;
pub(crate) mod multirate;
pub(crate) mod pair;
pub(crate) mod parameters;
pub(crate) mod plausibility;
pub(crate) mod recorder;
pub(crate) mod state;
pub mod stenosis;
pub(crate) mod terminal;
pub(crate) mod tube_law;
pub(crate) mod workspace;

// The 0-D models' old paths (`solver::lumped_model`, `solver::baroreflex`, `solver::lumped_loop`), kept for now.
pub use crate::lumped::{baroreflex, lumped_loop, lumped_model};
pub use crate::lumped::{
    Baroreflex, BaroreflexError, BaroreflexParams, BeatSummary, Circulation, ImpulseResponse, LumpedBeat, LumpedError,
    LumpedModel, LumpedOptions, LumpedResult, ReflexBaseline, ReflexEffect, SvrStep,
};
pub use driver::{BeatObserver, RunResult, Solver, SolverError};
pub use inlet::{Inlet, Interpolation, PeriodicWaveform, WaveformError};
pub use memory::MemoryKind;
pub use model::{CreepReference, Friction, Model, SolverOptions, Wall};
pub use parameters::{parameter_info, ParameterError, ParameterInfo, Parameters, PARAMETERS};
pub use recorder::{Probe, Recording, Trace};
pub use state::WarmStart;

#[cfg(test)]
pub(crate) mod tests;
