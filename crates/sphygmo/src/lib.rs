//! sphygmo: a one-dimensional model of the human arterial circulation, driven by a time-varying-elastance left
//! ventricle and closed through a lumped venous and pulmonary loop, after E. T. Ozawa, "A Numerical Model of the
//! Cardiovascular System for Clinical Assessment of the Hemodynamic State" (MIT, 1996).
//!
//! The modules follow the pipeline:
//! - [`units`]: CGS inside, clinical units at the edges;
//! - [`network`]: the description of an arterial network (TOML), its validation and derived quantities, and the
//!   embedded 28-segment standard case;
//! - [`kernels`]: the memory kernels of friction (Zielke) and wall viscoelasticity (creep) as sums of exponentials
//!   with recursive updates, and their direct-sum references;
//! - [`solver`]: the one-dimensional arterial model with its heart, terminals and lumped loop, stepped in time;
//! - [`analysis`]: what a physiologist reads off waveforms and runs: beats, pulse features, input impedance, wave
//!   separation, pulse wave velocity, the hemodynamic summary of a run;
//! - [`estimate`]: the estimation scheme of Chapter 4: the physiological parameter space and its screening;
//! - [`analytic`]: analytic solutions used as oracles (Womersley flow);
//! - [`verify`]: the model checked against theory and published values (`sphygmo verify`).
//!
//! The library never prints and never touches files: input and output live in the `sphygmo` command-line tool.

// `!(x > 0.0)` is how this crate rejects NaN along with non-positive values: keep it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod analysis;
pub mod analytic;
pub mod estimate;
pub mod import;
pub mod kernels;
pub mod network;
pub mod simulation;
pub mod solver;
pub mod units;
pub mod verify;

pub use network::{Network, NetworkError};
pub use simulation::{ConfigError, RunSummary, Simulation, SimulationBuilder, SimulationResult};
pub use solver::{
    BeatObserver, Friction, MemoryKind, ParameterError, ParameterInfo, Parameters, Probe, Recording, SolverError,
    Trace, Wall, PARAMETERS,
};
