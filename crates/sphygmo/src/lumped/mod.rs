//! The zero-dimensional models: compartments of volume and pressure, no waves.
//!
//! - [`lumped_loop`]: the venous and pulmonary loop with the right ventricle (2.4.1)–(2.4.8), Figure 2.15, which
//!   closes the distributed model's circulation and the lumped model's;
//! - [`lumped_model`]: the whole circulation in 0-D, the arteries one three-element windkessel (closed, or
//!   Section 4.3's reduced form), the screening model of Section 4.4;
//! - [`baroreflex`]: the baroreceptor reflex of Section 2.5 (Table 2.1) as a per-beat state machine any driver can
//!   feed, the distributed one or the lumped one.
//!
//! They share the heart with the one-dimensional solver (`crate::solver::heart`, the time-varying elastance
//! (2.3.14)–(2.3.21), and its constants in `crate::solver::model`); the periodic steady state is found by the
//! driver both use, `crate::steady_state`. Units: CGS inside; results in clinical units.

pub mod baroreflex;
pub mod lumped_loop;
pub mod lumped_model;

pub use baroreflex::{Baroreflex, BaroreflexError, BaroreflexParams, ImpulseResponse, ReflexBaseline, ReflexEffect};
pub use lumped_model::{
    BeatSummary, Circulation, LumpedBeat, LumpedError, LumpedModel, LumpedOptions, LumpedResult, SvrStep,
};
