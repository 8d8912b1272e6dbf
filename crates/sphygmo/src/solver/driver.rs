//! The driver of the one-dimensional model: one [`Solver`] owns the [`Model`] (as built, read-only), the [`State`]
//! (what evolves), the memory terms of friction and wall ([`Memory`]), the [`Workspace`] (per-step scratch) and the
//! [`Coupling`] (the lumped loop on its own clock, the volume bookkeeping, the baroreflex's effectors in force).
//! [`Solver::step`] advances one time step and reports what happened; [`Solver::run`] runs whole beats to the
//! periodic steady state (Section 2.6: until the aortic root pressure over a beat repeats the previous beat's) by
//! the driver the lumped model uses too ([`crate::steady_state`]), recording the last beat with a [`Recorder`].
//! Progress is reported to a [`BeatObserver`]; the solver itself never prints.
//!
//! One step (all explicit in the time-n state, then implicit where a boundary needs it), one function each:
//! 1. `plan_step`: Δt from the Courant condition (2.2.13) times the CFL factor, shortened to end exactly on a beat
//!    boundary (`begin_step` then prepares the memory terms for it and refills the reduced model's ventricle);
//! 2. `outgoing_characteristics`: the outgoing characteristic at every boundary node, from the time-n state
//!    (2.3.30)–(2.3.40);
//! 3. `advance_interior`: MacCormack on every segment's interior nodes (2.2.11)–(2.2.13);
//! 4. `solve_boundaries`: junctions (2.3.1)–(2.3.13), terminals (2.3.22)–(2.3.43) and the heart (2.3.14)–(2.3.21)
//!    at the new time level; then `advance_fast`, the short stiff segments that take substeps
//!    ([`super::multirate`]); `commit` makes it the state and commits the memory terms;
//! 5. `advance_loop`: the lumped loop (2.4.1)–(2.4.8) advanced, every `loop_interval_steps`, with the averaged
//!    exchange flows ([`Coupling`]);
//! 6. `scan`: divergence (NaN, non-positive area, pressure outside −50…400 mmHg, supercritical flow, Courant
//!    number above 1) and the Courant limits the next step is planned with; the interior nodes were tested by the
//!    corrector as it computed them, the end nodes are tested here.
//!
//! With `SolverOptions::threads` = 2, phases 3 and 4 run on two threads, each on its half of the tree
//! ([`super::pair`]), with results identical to one thread's.

use super::characteristic::{self, Characteristic, End, HalfCell};
use super::coupling::{BoundaryExchange, Coupling};
use super::fields::{NodeFields, NodeFieldsMut, StepInputs};
use super::heart;
use super::inlet::{self, Inlet};
use super::interior;
use super::junction;
use super::kelvin_voigt;
use super::memory::Memory;
use super::model::{Friction, HeartModel, JunctionModel, Model, TerminalModel, Wall};
use super::multirate::Rates;
use super::recorder::{Probe, Recorder, Recording};
use super::state::{AorticValve, LeftVentricle, LumpedState, State};
use super::terminal::{self, TerminalSolution};
use super::workspace::{InteriorPart, JunctionWork, Workspace};
use crate::lumped::baroreflex::{Baroreflex, ReflexBaseline};
use crate::lumped::lumped_loop;
use crate::lumped::lumped_model::Circulation;
use crate::steady_state::{self, PeriodicSystem, SteadyStateCriterion};
use crate::units::{dyn_cm2_to_mmhg, mmhg_to_dyn_cm2};

/// Why a run stopped early. Every variant says where and when, in the user's units.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolverError {
    #[error(
        "the run diverged at t = {time_s:.4} s: {what} at segment {segment_id} (\"{segment_name}\"), node {node} of \
         {nodes} ({position_cm:.1} cm from its proximal end). Try a smaller CFL factor, a finer grid, or parameters \
         closer to their nominal values"
    )]
    Diverged {
        time_s: f64,
        what: String,
        segment_id: u32,
        segment_name: String,
        node: usize,
        nodes: usize,
        position_cm: f64,
    },
    #[error(
        "the run diverged at t = {time_s:.4} s: {boundary} has no solution (Newton's method on its pressures \
         failed) from {state}. Try a smaller CFL factor, a finer grid, or parameters closer to their nominal values"
    )]
    BoundaryFailed { boundary: String, time_s: f64, state: String },
    #[error("the baroreflex stopped: {0}")]
    Reflex(String),
    /// The run finished but what it produced is physically impossible: reported instead of a summary, so that no
    /// caller presents it as a result.
    #[error(
        "the run finished after {beats} beats but its result is physically implausible: {what}. The description or \
         the parameters are outside what the model can represent; check them with `sphygmo network check`"
    )]
    Implausible { what: String, beats: usize },
}

/// The outcome of [`Solver::run`].
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunResult {
    /// The last beat.
    pub recording: Recording,
    pub converged: bool,
    pub beats: usize,
    /// RMS change of the root pressure between the last two beats, as a fraction of pulse pressure.
    pub last_change: f64,
    /// Every beat's change from the one before it, in order (∞ for the first, which has nothing to compare with):
    /// how the run converged; the last is `last_change`.
    pub beat_changes: Vec<f64>,
    pub steps: u64,
    pub nodes: usize,
    /// Total blood volume at the end minus at the start (ml).
    pub volume_drift_ml: f64,
    /// Total blood volume at the start (ml above the compartments' zero-pressure volumes, plus the tree's).
    pub blood_volume_ml: f64,
}

/// Told after every beat; the CLI draws a progress bar with it.
pub trait BeatObserver {
    fn beat_finished(&mut self, beat: usize, change: f64, time_s: f64);
}

impl BeatObserver for () {
    fn beat_finished(&mut self, _: usize, _: f64, _: f64) {}
}

/// What one step did.
#[derive(Debug, Clone, Copy)]
pub struct StepReport {
    pub dt: f64,
    /// The step ended exactly on the end of a beat.
    pub beat_completed: bool,
}

/// The plan of one step (phase 1).
#[derive(Debug, Clone, Copy)]
pub(super) struct StepPlan {
    /// Time at the start and at the end of the step (s), and its length.
    pub t: f64,
    pub t_new: f64,
    pub dt: f64,
    pub at_beat_start: bool,
    pub beat_completed: bool,
    /// Substeps of the fast segments ([`super::multirate`]); 1 when the run is single-rate.
    pub substeps: usize,
}

/// Where a two-thread step splits the tree: the first segment, node and junction of the second half.
#[derive(Debug, Clone, Copy)]
pub(super) struct Split {
    pub segment: usize,
    pub node: usize,
    pub junction: usize,
}

impl Split {
    /// Halves of about equal nodes (segments are contiguous in the node arrays) and of equal junction counts; none
    /// for a tree of one segment.
    fn of(model: &Model) -> Option<Split> {
        let total = model.node_count();
        let segment = model.segments.iter().position(|s| 2 * (s.offset + s.nodes) > total)? + 1;
        // The boundaries: the first junctions on one thread, the other junctions and the terminals on the other,
        // each junction costing about one terminal per branch.
        let cost: usize = model.junctions.iter().map(|j| j.branches.len()).sum::<usize>() + model.terminals.len();
        let mut before = 0;
        let junction = model
            .junctions
            .iter()
            .position(|j| {
                before += j.branches.len();
                2 * before > cost
            })
            .unwrap_or(model.junctions.len());
        (segment < model.segments.len()).then(|| Split { segment, node: model.segments[segment].offset, junction })
    }
}

/// The Courant limits of the time-n state: the smallest dx/(|u| + c) over the slow and over the fast segments'
/// nodes (s; infinite where there are none).
#[derive(Debug, Clone, Copy)]
pub(super) struct Limits {
    pub slow: f64,
    pub fast: f64,
}

/// The one-dimensional model stepped in time.
pub struct Solver {
    pub(super) model: Model,
    pub(super) state: State,
    /// Friction and wall memory of every node.
    pub(super) memory: Memory,
    pub(super) workspace: Workspace,
    pub(super) coupling: Coupling,
    /// Which segments take substeps, and their memory.
    pub(super) rates: Rates,
    /// The Courant limits of the present state, from the last step's scan (none after the state was set from
    /// outside).
    limits: Option<Limits>,
    /// Two-thread stepping: where the tree splits, and (during a run) the second thread.
    split: Option<Split>,
    pair: Option<super::pair::Pair>,
    /// The step used through the current beat: a whole number of steps per period, so that the memory terms'
    /// coefficients are prepared once per beat; and the fast segments' substeps per step.
    beat_dt: f64,
    beat_substeps: usize,
    /// The smallest slow Courant limit met so far in this beat, and over the last whole beat (s): the beat's step
    /// is sized by the last beat's, which a periodic run meets again.
    beat_limit: f64,
    last_beat_limit: Option<f64>,
    steps: u64,
}

impl Solver {
    /// A solver at its initial state: the arteries at `initial_pressure_mmhg` carrying their reference flows
    /// scaled to that pressure, the ventricles filled to their diastolic pressure-volume relation, the venous
    /// pressure `pv`.
    pub fn new(model: Model) -> Solver {
        let warm = model.options.warm_start.filter(|_| {
            model.lumped.is_some()
                && matches!(model.inlet, Inlet::Ventricle)
                && model.options.circulation == Circulation::Closed
        });
        let p_uniform = mmhg_to_dyn_cm2(model.options.initial_pressure_mmhg);
        let Some(warm) = warm else {
            return Solver::started_at(model, p_uniform);
        };
        // The blood volume of the uniform start, distributed as the 0-D periodic state: the arteries at its
        // pressure, the ventricle and the loop at its volumes, the veins holding the difference.
        let blood_volume = Solver::started_at(model.clone(), p_uniform).blood_volume();
        let mut solver = Solver::started_at(model, warm.arterial_pressure);
        let h = &solver.model.heart;
        solver.state.lv.volume = warm.lv_volume;
        solver.state.lv.pressure = heart::ventricular_pressure(&h.left, h.left.e_min, warm.lv_volume, 0.0, h.pth);
        solver.state.lumped = warm.lumped;
        solver.state.lumped.venous += blood_volume - solver.blood_volume();
        let l = solver.model.lumped.as_ref().expect("checked above");
        let pressures = lumped_loop::pressures(l, h, &solver.state.lumped, 0.0);
        solver.coupling.pv = pressures.venous;
        solver.coupling.p_pulmonary_veins = pressures.pulmonary_veins;
        solver
    }

    /// A solver with its arteries at the uniform pressure `p_init` (dyn/cm²), see [`Solver::new`].
    fn started_at(model: Model, p_init: f64) -> Solver {
        let n = model.node_count();
        let pv = model.pv_initial;
        // Flows at 90 mmHg: the reference (Murray) flows, scaled by the run's actual terminal resistance.
        let flow_scale = model
            .terminals
            .first()
            .map(|t| (p_init - pv) / (t.z0 + t.rs) / model.q_ref[t.node])
            .filter(|x| x.is_finite())
            .unwrap_or(0.0);
        // The memory terms start from a steady past at the initial state: no friction convolution, the wall fully
        // crept (A = (1 + J∞)·Aᵉ = the static law's area).
        let friction_scale = (model.options.friction == Friction::Zielke).then(|| {
            model.radius0.iter().map(|&r| crate::kernels::zielke::time_scale(r, model.rho, model.mu)).collect()
        });
        let creep = match model.options.wall {
            Wall::Viscoelastic(c) => Some(c),
            Wall::Elastic | Wall::KelvinVoigt { .. } => None,
        };
        let mut memory = Memory::new(n, friction_scale, creep, model.options.memory);
        let p = vec![p_init; n];
        let ae: Vec<f64> = (0..n).map(|i| model.law[i].elastic_area(p_init)).collect();
        let mut u = vec![0.0; n];
        for i in 0..n {
            u[i] = model.q_ref[i] * flow_scale / ae[i];
        }
        memory.set_steady(&u, &ae);
        let a: Vec<f64> = (0..n).map(|i| ae[i] + memory.step.creep_history_now[i]).collect();
        for i in 0..n {
            u[i] = model.q_ref[i] * flow_scale / a[i];
        }
        memory.set_steady(&u, &ae);
        let terminal_charge = model.terminals.iter().map(|t| t.rs * (p_init - pv) / (t.rs + t.z0)).collect();
        let h = &model.heart;
        let (lumped, lv_volume, p_pulmonary_veins) = match &model.lumped {
            Some(l) => {
                let fill = lumped_loop::initial_state(l, h, pv);
                (fill.lumped, fill.lv_volume, fill.p_pulmonary_veins)
            }
            // No loop (prescribed inflow): nothing is held outside the tree, and no ventricle.
            None => (
                LumpedState { venous: 0.0, right_ventricle: 0.0, pulmonary_arteries: 0.0, pulmonary_veins: 0.0 },
                0.0,
                pv,
            ),
        };
        let state = State {
            t: 0.0,
            u,
            a,
            p,
            terminal_charge,
            lv: LeftVentricle {
                volume: lv_volume,
                pressure: heart::ventricular_pressure(&h.left, h.left.e_min, lv_volume, 0.0, h.pth),
                valve_flow: 0.0,
                valve_velocity: 0.0,
                mitral_flow: 0.0,
                valve: AorticValve::Closed,
            },
            lumped,
        };
        let mut solver = Solver {
            workspace: Workspace::new(&model, &state),
            coupling: Coupling::new(&model, pv, p_pulmonary_veins),
            memory,
            rates: Rates::single(&model),
            limits: None,
            split: None,
            pair: None,
            beat_dt: 0.0,
            beat_substeps: 1,
            beat_limit: f64::INFINITY,
            last_beat_limit: None,
            steps: 0,
            model,
            state,
        };
        if solver.model.options.multirate {
            let limits = solver.segment_limits();
            solver.rates = Rates::new(&solver.model, &limits, &solver.state.u, &ae);
        }
        if solver.model.options.threads >= 2 {
            solver.split = Split::of(&solver.model);
        }
        solver
    }

    /// Per segment, the smallest dx/(|u| + c) over its nodes at the present state (s; 0 where a node is unsound):
    /// the scan's own computation, over every node.
    fn segment_limits(&self) -> Vec<f64> {
        (0..self.model.segments.len()).map(|sn| self.segment_courant_limit(sn)).collect()
    }

    /// The segments that take substeps (indices), empty when the run is single-rate.
    pub fn fast_segments(&self) -> &[usize] {
        self.rates.cluster.as_ref().map_or(&[], |c| &c.segments)
    }

    /// The model as built (the baroreflex's changes are in [`Solver::heart`] and the coupling, not here).
    pub fn model(&self) -> &Model {
        &self.model
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    /// The heart in force: the model's, with the period, beat start and contractilities the baroreflex set.
    pub fn heart(&self) -> &HeartModel {
        &self.coupling.effectors.heart
    }

    /// The venous pressure the tree sees now (dyn/cm²).
    pub fn venous_pressure(&self) -> f64 {
        self.coupling.pv
    }

    /// Per segment: the interior scheme's effective fluxes (cm³/s) at its first and last interfaces in the last
    /// step.
    pub fn interface_flux(&self) -> &[[f64; 2]] {
        &self.workspace.interface_flux
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Volume drained to the fixed venous pressure since the start, when the model has no loop (cm³).
    pub fn drained_volume(&self) -> f64 {
        self.coupling.drained_volume
    }

    /// The tube law of node i at time n (with the wall's creep up to now).
    #[inline]
    fn law_now(&self, i: usize) -> super::tube_law::TubeLaw {
        let st = &self.memory.step;
        self.model.law[i].with_creep(st.creep_gain_now[i], st.creep_history_now[i])
    }

    /// The Courant-limited time step (2.2.13) times the CFL factor, over the slow segments (all of them in a
    /// single-rate run).
    pub fn stable_dt(&self) -> f64 {
        self.model.options.cfl * self.current_limits().slow
    }

    /// The Courant limits of the present state: the last step's scan, or computed now.
    fn current_limits(&self) -> Limits {
        self.limits.unwrap_or_else(|| {
            let per_segment = self.segment_limits();
            let mut l = Limits { slow: f64::INFINITY, fast: f64::INFINITY };
            for (s, x) in per_segment.into_iter().enumerate() {
                if self.rates.segment_fast[s] {
                    l.fast = l.fast.min(x);
                } else {
                    l.slow = l.slow.min(x);
                }
            }
            l
        })
    }

    /// Total blood volume (cm³): the tree (trapezoidal rule), the junctions' control volumes, the terminals' charge,
    /// the sinus, both ventricles, the loop and what is in transit to it, each vessel counted as often as it stands
    /// for; less what a prescribed inlet has injected, so that it is conserved whatever drives the root.
    pub fn blood_volume(&self) -> f64 {
        let m = &self.model;
        let s = &self.state;
        let c = &self.coupling;
        // Without a loop, what the terminals passed has left the model: counted in `drained_volume`.
        let mut v = c.drained_volume;
        for seg in &m.segments {
            let a = &s.a[seg.offset..seg.offset + seg.nodes];
            let inner: f64 = a[1..a.len() - 1].iter().sum();
            v += seg.multiplicity * seg.dx * (0.5 * (a[0] + a[a.len() - 1]) + inner);
        }
        for j in &m.junctions {
            for b in &j.branches {
                v += m.segments[b.segment].multiplicity * b.x * s.a[b.node];
            }
        }
        for (t, x) in m.terminals.iter().zip(&s.terminal_charge) {
            v += t.multiplicity * t.cs * x;
        }
        v += m.heart.c_sinus * s.p[m.heart.node];
        // (`v` started from what has drained out of the tree: to the reduced model's reservoir, or past the
        // terminals when there is no loop.)
        v + s.lv.volume + lumped_loop::volume(&s.lumped) + c.in_transit() - c.injected_volume
            + c.effectors.venous_unstressed_shift
    }

    /// Advance one time step.
    pub fn step(&mut self) -> Result<StepReport, SolverError> {
        self.step_at_most(f64::INFINITY)
    }

    /// Mutable access to the state, to set up verification cases with their own initial conditions.
    pub fn state_mut(&mut self) -> &mut State {
        // The limits and the interior's measured speeds no longer describe the state.
        self.limits = None;
        self.workspace.interior_speed.fill(f64::NAN);
        &mut self.state
    }

    /// Advance one time step no longer than `dt_max` (s): the phases of the module's list, in order.
    pub fn step_at_most(&mut self, dt_max: f64) -> Result<StepReport, SolverError> {
        let plan = self.plan_step(dt_max);
        self.begin_step(&plan);
        self.outgoing_characteristics(plan.dt);
        let leaked = self.advance_interior(plan.dt);
        let mut exchange = self.solve_boundaries(&plan, leaked)?;
        if self.rates.cluster.is_some() {
            exchange.venous_inflow += self.advance_fast(&plan)?;
        }
        self.commit(plan.t_new);
        self.advance_loop(&plan, exchange);
        let limits = self.scan(plan.dt, plan.dt / plan.substeps as f64)?;
        self.limits = Some(limits);
        self.beat_limit = self.beat_limit.min(limits.slow);
        if plan.beat_completed {
            self.last_beat_limit = Some(self.beat_limit);
            self.beat_limit = f64::INFINITY;
        }
        Ok(StepReport { dt: plan.dt, beat_completed: plan.beat_completed })
    }

    /// Section 4.3's reduced circulation: its EDV, or none for the closed one.
    fn reduced_edv(&self) -> Option<f64> {
        match self.model.options.circulation {
            Circulation::Reduced { edv_ml } => Some(edv_ml),
            Circulation::Closed => None,
        }
    }

    /// Phase 1: the step's length. A whole number of equal steps to the end of the beat, re-planned at each beat
    /// start and whenever the Courant limit falls below the planned step; the last one ends exactly on the beat's
    /// end.
    fn plan_step(&mut self, dt_max: f64) -> StepPlan {
        let heart = &self.coupling.effectors.heart;
        let (period, bs) = (heart.period, heart.beat_start);
        let t = self.state.t;
        let beat_end = bs + (((t - bs) / period + 1e-9).floor() + 1.0) * period;
        let limits = self.current_limits();
        let stable = self.model.options.cfl * limits.slow;
        let phase = (t - bs) / period;
        let at_beat_start = (phase - (phase + 1e-9).floor()).abs() < 1e-9;
        if at_beat_start || self.beat_dt <= 0.0 || self.beat_dt > stable {
            // As few equal steps as keep the whole beat within the Courant limit: sized by the smallest limit the
            // last beat met (a periodic run meets it again) with 2 % to spare, or, with no beat behind, by the
            // present limit with 10 % to spare for the systolic rise of the wave speed. Should the limit still
            // fall below the step, the rest of the beat is re-planned.
            let planned = match self.last_beat_limit {
                Some(last) if at_beat_start => 0.98 * self.model.options.cfl * last.min(limits.slow),
                _ => 0.9 * stable,
            };
            let steps = ((beat_end - t) / planned).ceil().max(1.0);
            self.beat_dt = (beat_end - t) / steps;
        }
        let mut dt = self.beat_dt.min(dt_max);
        let beat_completed = t + dt >= beat_end - 1e-9 * period;
        if beat_completed {
            dt = beat_end - t;
        }
        let t_new = if beat_completed { beat_end } else { t + dt };
        // The fast segments' substeps: as few as their own Courant limit allows, re-planned with the step.
        let mut substeps = 1;
        if self.rates.cluster.is_some() {
            let stable_fast = self.model.options.cfl * limits.fast;
            if at_beat_start || self.beat_dt / self.beat_substeps as f64 > stable_fast {
                self.beat_substeps = (self.beat_dt / (0.9 * stable_fast)).ceil().max(1.0) as usize;
            }
            substeps = self.beat_substeps;
        }
        StepPlan { t, t_new, dt, at_beat_start, beat_completed, substeps }
    }

    /// Before the step: the memory terms' coefficients for Δt, and in the reduced model (Section 4.3) the ventricle
    /// refilled to EDV, its valve closed, at every beat's start.
    fn begin_step(&mut self, plan: &StepPlan) {
        self.memory.begin_step(plan.dt);
        if let (Some(edv), true) = (self.reduced_edv(), plan.at_beat_start) {
            self.coupling.refill_ventricle(&mut self.state.lv, edv);
        }
    }

    /// Phase 2: the outgoing characteristics at every junction branch, terminal and the root, from the time-n
    /// state.
    fn outgoing_characteristics(&mut self, dt: f64) {
        let Solver { model: m, state, memory, workspace: w, coupling, .. } = self;
        let step = step_inputs(m, coupling, memory, dt);
        let old = NodeFields { u: &state.u, a: &state.a, p: &state.p };
        // (The junctions' and terminals' characteristics are taken with their solves, `solve_junctions`.)
        w.root_char = characteristic::outgoing(&step, m.heart.segment, End::Proximal, &old);
    }

    /// Phase 3: the interior nodes of every segment (and the Kelvin–Voigt wall's viscous step), and the leakage the
    /// tree loses over the step (cm³): interior nodes as the scheme removes it, end nodes by their half cells.
    fn advance_interior(&mut self, dt: f64) -> f64 {
        let Solver { model: m, state, memory, workspace: w, coupling, rates, split, pair, .. } = self;
        let step = step_inputs(m, coupling, memory, dt);
        let old = NodeFields { u: &state.u, a: &state.a, p: &state.p };
        let slow = |part: &mut InteriorPart, segments: std::ops::Range<usize>| -> f64 {
            segments.filter(|&s| !rates.segment_fast[s]).map(|s| advance_segment_interior(&step, s, old, part)).sum()
        };
        match (split, pair.as_ref()) {
            (Some(sp), Some(pair)) => {
                // Two threads, each its own run of segments and of the node arrays.
                let (mut lo, mut hi) = w.halves(sp.segment, sp.node);
                let n = m.segments.len();
                let (a, b) = pair.join(|| slow(&mut hi, sp.segment..n), || slow(&mut lo, 0..sp.segment));
                a + b
            }
            _ => slow(&mut w.whole(), 0..m.segments.len()),
        }
    }

    /// Phase 4: junctions, terminals and the root at the new time level, into the workspace's new fields; what
    /// went to the veins (with the tree's `leaked` volume) and came from the pulmonary veins.
    fn solve_boundaries(&mut self, plan: &StepPlan, leaked: f64) -> Result<BoundaryExchange, SolverError> {
        let venous_inflow = leaked + self.solve_junctions(plan.dt)?;
        let mitral_volume = self.solve_root(plan)?;
        Ok(BoundaryExchange { venous_inflow, mitral_volume })
    }

    /// The junctions (2.3.1)–(2.3.13), each from its branches' outgoing characteristics and half cells, and the
    /// terminals (2.3.22)–(2.3.43) with the resistances in force; on two threads, the first half of the junctions
    /// on one, the rest and the terminals on the other. Returns the volume the terminals passed to the veins (cm³).
    fn solve_junctions(&mut self, dt: f64) -> Result<f64, SolverError> {
        let Solver { model: m, state, memory, workspace: w, coupling, rates, split, pair, .. } = self;
        let step = step_inputs(m, coupling, memory, dt);
        let old = NodeFields { u: &state.u, a: &state.a, p: &state.p };
        let Workspace { junctions, interface_flux, terminal_chars, terminal_solutions, .. } = w;
        let interface_flux: &[[f64; 2]] = interface_flux;
        let solve = |works: &mut [JunctionWork], first: usize| -> Result<(), SolverError> {
            for (k, jw) in works.iter_mut().enumerate() {
                let jn = first + k;
                if rates.junction_fast[jn] {
                    continue;
                }
                let jm = &m.junctions[jn];
                for (k, b) in jm.branches.iter().enumerate() {
                    let (end, side) = if k == 0 { (End::Distal, 1) } else { (End::Proximal, 0) };
                    jw.scratch.chars[k] = characteristic::outgoing(&step, b.segment, end, &old);
                    jw.scratch.cells[k] = HalfCell::new(&step, b.segment, end, interface_flux[b.segment][side], &old);
                    jw.old[0][k] = old.u[b.node];
                    jw.old[1][k] = old.a[b.node];
                    jw.old[2][k] = old.p[b.node];
                    jw.law[k] = step_law(m, &memory.step, b.node);
                }
                let [ou, oa, op] = &jw.old;
                let branch_old = NodeFields { u: ou, a: oa, p: op };
                junction::solve(jm, &jw.law, &branch_old, m.rho, dt, &mut jw.scratch, &mut jw.ends)
                    .ok_or_else(|| junction_failed(m, state, jm))?;
            }
            Ok(())
        };
        let terminals = |chars: &mut [Characteristic], sols: &mut [TerminalSolution]| -> Result<(), SolverError> {
            for (k, tm) in coupling.effectors.terminals.iter().enumerate() {
                if rates.terminal_fast[k] {
                    continue;
                }
                let i = tm.node;
                chars[k] = characteristic::outgoing(&step, tm.segment, End::Distal, &old);
                let cell = HalfCell::new(&step, tm.segment, End::Distal, interface_flux[tm.segment][1], &old);
                let law = step_law(m, &memory.step, i);
                sols[k] = terminal::solve(tm, &law, &chars[k], &cell, old.p[i], state.terminal_charge[k], step.pv, dt)
                    .ok_or_else(|| terminal_failed(m, state, tm))?;
            }
            Ok(())
        };
        match (split, pair.as_ref()) {
            (Some(sp), Some(pair)) => {
                let (lo, hi) = junctions.split_at_mut(sp.junction);
                let ((b, t), a) = pair
                    .join(|| (solve(hi, sp.junction), terminals(terminal_chars, terminal_solutions)), || solve(lo, 0));
                a?;
                b?;
                t?;
            }
            _ => {
                solve(junctions, 0)?;
                terminals(terminal_chars, terminal_solutions)?;
            }
        }
        for (jn, (jm, jw)) in m.junctions.iter().zip(w.junctions.iter()).enumerate() {
            if rates.junction_fast[jn] {
                continue;
            }
            for (b, e) in jm.branches.iter().zip(jw.ends.iter()) {
                w.u_new[b.node] = e.u;
                w.a_new[b.node] = e.a;
                w.p_new[b.node] = e.p;
            }
        }
        let mut outflow = 0.0;
        for (k, tm) in coupling.effectors.terminals.iter().enumerate() {
            if rates.terminal_fast[k] {
                continue;
            }
            let sol = &w.terminal_solutions[k];
            w.u_new[tm.node] = sol.u;
            w.a_new[tm.node] = sol.a;
            w.p_new[tm.node] = sol.p;
            state.terminal_charge[k] = sol.charge;
            outflow += tm.multiplicity * sol.outflow_volume;
        }
        Ok(outflow)
    }

    /// The root: the ventricle and its valves (2.3.14)–(2.3.21), or a prescribed inflow; the volume the ventricle
    /// took through the mitral valve (cm³).
    fn solve_root(&mut self, plan: &StepPlan) -> Result<f64, SolverError> {
        // No mitral filling in the reduced model: the ventricle keeps its end-systolic volume until the next beat.
        let p_filling = if self.reduced_edv().is_some() { f64::NEG_INFINITY } else { self.coupling.p_pulmonary_veins };
        let Solver { model: m, state, memory, workspace: w, coupling, .. } = self;
        let (t, t_new, dt) = (plan.t, plan.t_new, plan.dt);
        let step = step_inputs(m, coupling, memory, dt);
        let old = NodeFields { u: &state.u, a: &state.a, p: &state.p };
        let i = m.heart.node;
        let root_cell =
            HalfCell::new(&step, m.heart.segment, End::Proximal, w.interface_flux[m.heart.segment][0], &old);
        let root_law = step_law(m, &memory.step, i);
        let mut mitral_volume = 0.0;
        match &m.inlet {
            Inlet::Ventricle => {
                let hs = heart::solve(
                    &coupling.effectors.heart,
                    &root_law,
                    &w.root_char,
                    &root_cell,
                    &state.lv,
                    old.p[i],
                    p_filling,
                    m.lumped.as_ref().expect("a heart comes with its loop (validated)").r_pv,
                    m.rho,
                    t_new,
                    dt,
                )
                .ok_or_else(|| boundary_failed(state, "aortic root and valve".to_string(), &[i]))?;
                w.u_new[i] = hs.u;
                w.a_new[i] = hs.a;
                w.p_new[i] = hs.p;
                state.lv = hs.lv;
                mitral_volume = hs.mitral_volume;
            }
            Inlet::Flow(wave) => {
                let (q_old, q_new) = (wave.at(t), wave.at(t_new));
                let (un, an, pn) = inlet::prescribed_flow(&root_law, &w.root_char, &root_cell, q_old, q_new, dt);
                w.u_new[i] = un;
                w.a_new[i] = an;
                w.p_new[i] = pn;
                state.lv.valve_flow = q_new;
                coupling.injected_volume += 0.5 * (q_old + q_new) * dt;
            }
        }
        Ok(mitral_volume)
    }

    /// The new time level becomes the state; the memory terms are committed with the new velocities and elastic
    /// areas.
    fn commit(&mut self, t_new: f64) {
        let Solver { model: m, state, memory, workspace: w, .. } = self;
        std::mem::swap(&mut state.u, &mut w.u_new);
        std::mem::swap(&mut state.a, &mut w.a_new);
        std::mem::swap(&mut state.p, &mut w.p_new);
        state.t = t_new;
        self.steps += 1;
        // The elastic areas only feed the wall's creep: skip them for an elastic wall. Every new area was made by
        // the step's creep form, A = gain·Aᵉ + history, so Aᵉ follows from A without the tube law's exponential.
        if memory.has_creep() {
            let st = &memory.step;
            for (i, ae) in w.elastic_area.iter_mut().enumerate() {
                *ae = (state.a[i] - st.creep_history[i]) / st.creep_gain[i];
            }
        }
        let _ = m;
        memory.end_step(&state.u, &w.elastic_area);
        // The fast nodes' memory at time n+1 is their own memory's, not the tree's.
        if let Some(c) = &self.rates.cluster {
            c.scatter_present(&mut memory.step);
        }
    }

    /// Phase 5: the loop, on its own clock; in the reduced model a reservoir at the constant venous pressure.
    fn advance_loop(&mut self, plan: &StepPlan, exchange: BoundaryExchange) {
        let reduced = self.reduced_edv().is_some();
        self.coupling.advance(
            &self.model,
            reduced,
            &mut self.state.lumped,
            plan.t_new,
            plan.dt,
            plan.beat_completed,
            exchange,
        );
    }

    /// Phase 6, in one pass over the new state: divergence (NaN, non-positive area, pressure out of range,
    /// supercritical flow, Courant number above 1 for the step each node took: `dt`, or `substep_dt` on the fast
    /// segments) and the Courant limits the next step is planned with. The pass uses only comparisons, one
    /// square root and one division per node; a node that fails is described by [`Solver::divergence`].
    fn scan(&self, dt: f64, substep_dt: f64) -> Result<Limits, SolverError> {
        let m = &self.model;
        let mut limits = Limits { slow: f64::INFINITY, fast: f64::INFINITY };
        for (sn, _) in m.segments.iter().enumerate() {
            let fast = self.rates.segment_fast[sn];
            let step = if fast { substep_dt } else { dt };
            let limit = self.segment_courant_limit(sn);
            if !(limit >= step) {
                return Err(self.divergence(sn, step));
            }
            if fast {
                limits.fast = limits.fast.min(limit);
            } else {
                limits.slow = limits.slow.min(limit);
            }
        }
        Ok(limits)
    }

    /// Segment `sn`'s Courant limit dx / max(|u| + c) at the present state (s), or NaN if any of its nodes
    /// diverged (non-positive area, pressure outside −50…400 mmHg, supercritical flow, NaN anywhere). Compiled
    /// for baseline x86-64 and for AVX2, chosen at run time.
    fn segment_courant_limit(&self, sn: usize) -> f64 {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, checked just above.
                return unsafe { self.segment_courant_limit_avx2(sn) };
            }
        }
        self.segment_courant_limit_by_law(sn)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn segment_courant_limit_avx2(&self, sn: usize) -> f64 {
        self.segment_courant_limit_by_law(sn)
    }

    #[inline(always)]
    fn segment_courant_limit_by_law(&self, sn: usize) -> f64 {
        use super::tube_law::{Exponential, Laplace, LawKind, Mixed};
        let creep = self.memory.has_creep() || self.rates.cluster.as_ref().is_some_and(|c| c.memory.has_creep());
        match (self.model.law_arrays.uniform, creep) {
            (Some(LawKind::Exponential), true) => self.courant_limit::<Exponential, true>(sn),
            (Some(LawKind::Exponential), false) => self.courant_limit::<Exponential, false>(sn),
            (Some(LawKind::Laplace), true) => self.courant_limit::<Laplace, true>(sn),
            (Some(LawKind::Laplace), false) => self.courant_limit::<Laplace, false>(sn),
            (None, _) => self.courant_limit::<Mixed, true>(sn),
        }
    }

    #[inline(always)]
    fn courant_limit<L: super::tube_law::ElasticLaw, const CREEP: bool>(&self, sn: usize) -> f64 {
        let seg = &self.model.segments[sn];
        let interior = self.workspace.interior_speed[sn];
        // The interior scheme measured its nodes' speeds unless a later phase changed them: then only the end
        // nodes, which the boundaries solved, are visited here.
        let max_speed = if interior.is_nan() {
            self.max_speed::<L, CREEP>(sn, 0..seg.nodes)
        } else {
            let ends =
                self.max_speed::<L, CREEP>(sn, 0..1).max(self.max_speed::<L, CREEP>(sn, seg.nodes - 1..seg.nodes));
            ends.max(interior)
        };
        seg.dx / max_speed
    }

    /// The largest signal speed |u| + c over nodes `nodes` (from 0) of segment `sn` at the present state (cm/s);
    /// infinite if any of them diverged (non-positive area, pressure outside −50…400 mmHg, supercritical flow,
    /// NaN).
    #[inline(always)]
    fn max_speed<L: super::tube_law::ElasticLaw, const CREEP: bool>(
        &self,
        sn: usize,
        nodes: std::ops::Range<usize>,
    ) -> f64 {
        let (m, s, st) = (&self.model, &self.state, &self.memory.step);
        let seg = &m.segments[sn];
        let (p_lo, p_hi) = (mmhg_to_dyn_cm2(-50.0), mmhg_to_dyn_cm2(400.0));
        let r = seg.offset..seg.offset + seg.nodes;
        let (u, a, p, h) = (&s.u[r.clone()], &s.a[r.clone()], &s.p[r.clone()], &st.creep_history_now[r.clone()]);
        let law = m.law_arrays.slice(r);
        let mut max_speed = 0.0f64;
        for j in nodes {
            let ce = L::elastic_wave_speed(&law, j, p[j]);
            // With creep, the instantaneous speed: ce·√(A/Aᵉ) (see `TubeLaw::wave_speed_of_state`).
            let c = if CREEP { ce * (a[j] / (a[j] - h[j])).sqrt() } else { ce };
            let sound = a[j] > 0.0 && p[j] >= p_lo && p[j] <= p_hi && u[j].abs() < c;
            max_speed = max_speed.max(if sound { u[j].abs() + c } else { f64::INFINITY });
        }
        max_speed
    }

    /// What diverged on segment `sn`, whose nodes took steps of `dt`: the first node that fails, in the user's
    /// units.
    fn divergence(&self, sn: usize, dt: f64) -> SolverError {
        let (seg, s) = (&self.model.segments[sn], &self.state);
        let (p_lo, p_hi) = (mmhg_to_dyn_cm2(-50.0), mmhg_to_dyn_cm2(400.0));
        let described = (0..seg.nodes).find_map(|j| {
            let i = seg.offset + j;
            let c = self.law_now(i).wave_speed(s.p[i]);
            let what = if !(s.a[i] > 0.0) {
                Some(format!("the area became {:.4} cm²", s.a[i]))
            } else if !s.u[i].is_finite() || !s.p[i].is_finite() {
                Some(format!("pressure {:.1} mmHg, velocity {} cm/s", dyn_cm2_to_mmhg(s.p[i]), s.u[i]))
            } else if s.p[i] < p_lo || s.p[i] > p_hi {
                Some(format!("the pressure reached {:.1} mmHg (outside −50…400 mmHg)", dyn_cm2_to_mmhg(s.p[i])))
            } else if !(s.u[i].abs() < c) {
                Some(format!(
                    "the flow became supercritical: |u| = {:.1} cm/s reached the wave speed {:.1} cm/s",
                    s.u[i].abs(),
                    c
                ))
            } else {
                let courant = (s.u[i].abs() + c) * dt / seg.dx;
                (!(courant <= 1.0)).then(|| format!("the Courant number reached {courant:.3} (> 1)"))
            };
            what.map(|w| (j, w))
        });
        let (node, what) = described.unwrap_or_else(|| (0, "the wall's creep left no elastic area".to_string()));
        SolverError::Diverged {
            time_s: s.t,
            what,
            segment_id: seg.id,
            segment_name: seg.name.clone(),
            node,
            nodes: seg.nodes,
            position_cm: node as f64 * seg.dx,
        }
    }

    /// Pressure (dyn/cm²), velocity (cm/s) and flow (cm³/s) at a probe, interpolated between nodes.
    pub fn sample(&self, probe: &Probe) -> (f64, f64, f64) {
        let seg = &self.model.segments[probe.segment];
        let pos = probe.position.clamp(0.0, (seg.nodes - 1) as f64);
        let j = (pos.floor() as usize).min(seg.nodes - 2);
        let w = pos - j as f64;
        let i = seg.offset + j;
        let s = &self.state;
        let lerp = |x: &[f64]| x[i] + w * (x[i + 1] - x[i]);
        let (p, u, a) = (lerp(&s.p), lerp(&s.u), lerp(&s.a));
        (p, u, u * a)
    }

    /// Run one whole beat from a beat boundary, recorded by `recorder`.
    fn run_beat(&mut self, recorder: &mut Recorder) -> Result<(), SolverError> {
        recorder.begin_beat(self);
        loop {
            let t_old = self.state.t;
            let report = self.step()?;
            recorder.record_step(self, t_old);
            if report.beat_completed {
                return Ok(());
            }
        }
    }

    /// Run whole beats until the periodic steady state (or `max_beats`), recording the last beat at `probes`.
    pub fn run(&mut self, probes: &[Probe], observer: &mut dyn BeatObserver) -> Result<RunResult, SolverError> {
        let opts = self.model.options.clone();
        let v_start = self.blood_volume();
        let root = Probe { name: "__root".into(), segment: self.model.heart.segment, position: 0.0 };
        // The baroreflex senses the beat-mean pressure at its probe (recorded just before the root's).
        let mut reflex = match &opts.baroreflex {
            Some((params, _)) => {
                let h = self.heart();
                let baseline = ReflexBaseline {
                    rr_interval_s: h.period,
                    elv_max_mmhg_ml: crate::units::cgs_to_mmhg_per_ml(h.left.e_max),
                    erv_max_mmhg_ml: crate::units::cgs_to_mmhg_per_ml(h.right.e_max),
                    svr_scale: 1.0,
                    peripheral_resistance_pru: self.model.peripheral_resistance_pru,
                };
                Some(Baroreflex::new(params.clone(), baseline).map_err(|e| SolverError::Reflex(e.to_string()))?)
            }
            None => None,
        };
        let sensor = opts.baroreflex.as_ref().map(|(_, sensor)| sensor);
        let mut recorder = Recorder::new(probes, sensor, root, opts.sample_interval_s);
        let criterion = SteadyStateCriterion {
            min_beats: opts.min_beats,
            max_beats: opts.max_beats,
            tolerance: opts.steady_tolerance,
        };
        // Two-thread steps: the second thread lives for the run.
        if self.split.is_some() {
            self.pair = super::pair::Pair::new();
        }
        let mut beats =
            Beats { solver: self, recorder: &mut recorder, reflex: reflex.as_mut(), observer, changes: Vec::new() };
        let outcome = steady_state::run_to_steady_state(&mut beats, &criterion);
        let beat_changes = std::mem::take(&mut beats.changes);
        self.pair = None;
        let outcome = outcome?;
        let result = RunResult {
            recording: recorder.into_recording(),
            converged: outcome.converged,
            beats: outcome.beats,
            last_change: outcome.last_change,
            beat_changes,
            steps: self.steps,
            nodes: self.model.node_count(),
            volume_drift_ml: self.blood_volume() - v_start,
            blood_volume_ml: v_start,
        };
        match implausibility(&result, matches!(self.model.inlet, Inlet::Ventricle)) {
            Some(what) => Err(SolverError::Implausible { what, beats: outcome.beats }),
            None => Ok(result),
        }
    }
}

/// The solver's beats as the periodic-steady-state driver sees them: each beat recorded, progress reported, and
/// the baroreflex fed the beat's mean pressure at its probe and applied at the beat's end.
struct Beats<'a> {
    solver: &'a mut Solver,
    recorder: &'a mut Recorder,
    reflex: Option<&'a mut Baroreflex>,
    observer: &'a mut dyn BeatObserver,
    /// Every beat's change, as the driver reported it.
    changes: Vec<f64>,
}

impl PeriodicSystem for Beats<'_> {
    type Error = SolverError;

    fn run_beat(&mut self) -> Result<(), SolverError> {
        self.solver.run_beat(self.recorder)
    }

    fn root_pressures(&self) -> (&[f64], &[f64]) {
        self.recorder.root_pressures()
    }

    fn beat_finished(&mut self, beat: usize, change: f64) -> Result<(), SolverError> {
        let t = self.solver.state.t;
        self.changes.push(change);
        self.observer.beat_finished(beat, change, t);
        if let Some(reflex) = self.reflex.as_deref_mut() {
            let mean = self.recorder.baroreceptor_mean().expect("a baroreflex comes with its probe");
            let heart = self.solver.heart();
            let start = heart.beat_start.max(t - heart.period);
            reflex.observe_beat(start, t, mean).map_err(|e| SolverError::Reflex(e.to_string()))?;
            let effect = reflex.effect(t);
            let s = &mut *self.solver;
            s.coupling.apply_reflex(&effect, t, &mut s.state.lumped, s.model.lumped.as_ref());
        }
        Ok(())
    }

    fn next_beat(&mut self) -> bool {
        self.recorder.next_beat();
        true
    }
}

/// Phase 3 for one segment: its interior nodes (and the Kelvin–Voigt wall's viscous step) from `old` into the
/// workspace's new fields over the step `step`, its interface fluxes recorded; the leakage it loses over the step
/// (cm³, all its copies): interior nodes as the scheme removes it, end nodes by their half cells at the old
/// pressure.
pub(super) fn advance_segment_interior(step: &StepInputs, s: usize, old: NodeFields, w: &mut InteriorPart) -> f64 {
    let (m, dt) = (step.model, step.dt);
    let seg = &m.segments[s];
    let f = &mut w.fields;
    let new = NodeFieldsMut { u: &mut *f.u, a: &mut *f.a, p: &mut *f.p, base: f.base };
    let ex = interior::advance_segment(step, s, old, new, w.interior);
    let k = s - w.first_segment;
    w.interface_flux[k] = [ex.proximal_flux, ex.distal_flux];
    w.interior_speed[k] = ex.max_speed;
    if !m.wall_viscosity.is_empty() {
        kelvin_voigt::advance_segment(m, s, dt, f.u, f.a, f.base, w.viscous);
        w.interior_speed[k] = f64::NAN;
    }
    let (phi, pv, p) = (step.phi, step.pv, old.p);
    let ends = [seg.offset, seg.offset + seg.nodes - 1];
    let half: f64 = ends.iter().map(|&i| 0.5 * seg.dx * dt * phi[i] * (p[i] - pv)).sum();
    seg.multiplicity * (ex.leaked + half)
}

/// What one step reads besides the fields.
pub(super) fn step_inputs<'a>(model: &'a Model, coupling: &'a Coupling, memory: &'a Memory, dt: f64) -> StepInputs<'a> {
    StepInputs { model, phi: &coupling.effectors.phi, pv: coupling.pv, dt, memory: &memory.step }
}

/// What, if anything, makes a finished run physically impossible (see [`super::plausibility`]).
fn implausibility(r: &RunResult, ventricle_drives: bool) -> Option<String> {
    use super::plausibility::{blood_volume, ejection, finite, pressure_floor, volume, Check};
    let rec = &r.recording;
    let mut c = Check::new(&rec.time_s);
    c.period(rec.period_s);
    for t in &rec.traces {
        c.samples(&format!("the pressure at {}", t.name), &t.pressure_mmhg, pressure_floor, "mmHg");
        c.samples(&format!("the velocity at {}", t.name), &t.velocity_cm_s, finite, "cm/s");
        c.samples(&format!("the flow at {}", t.name), &t.flow_ml_s, finite, "ml/s");
    }
    c.samples("the venous pressure", &rec.venous_pressure_mmhg, pressure_floor, "mmHg");
    blood_volume(&mut c, r.blood_volume_ml, r.volume_drift_ml, r.beats);
    if ventricle_drives {
        c.samples("the left-ventricular volume", &rec.lv_volume_ml, volume, "ml");
        c.samples("the left-ventricular pressure", &rec.lv_pressure_mmhg, pressure_floor, "mmHg");
        c.samples("the aortic valve flow", &rec.aortic_valve_flow_ml_s, finite, "ml/s");
        ejection(&mut c, &rec.aortic_valve_flow_ml_s);
    }
    c.finding()
}

/// The tube law of node i over the step in progress (area at the new time level, with the wall's creep).
#[inline]
pub(super) fn step_law(m: &Model, st: &super::memory::StepMemory, i: usize) -> super::tube_law::TubeLaw {
    m.law[i].with_creep(st.creep_gain[i], st.creep_history[i])
}

/// A junction whose Newton iteration failed, named by its parent segment.
pub(super) fn junction_failed(m: &Model, state: &State, jm: &JunctionModel) -> SolverError {
    let seg = &m.segments[jm.branches[0].segment];
    let nodes: Vec<usize> = jm.branches.iter().map(|b| b.node).collect();
    boundary_failed(state, format!("junction {} (parent segment {} \"{}\")", jm.id, seg.id, seg.name), &nodes)
}

/// A terminal whose Newton iteration failed, named by its segment.
pub(super) fn terminal_failed(m: &Model, state: &State, tm: &TerminalModel) -> SolverError {
    let seg = &m.segments[tm.segment];
    boundary_failed(state, format!("terminal on segment {} (\"{}\")", seg.id, seg.name), &[tm.node])
}

/// A boundary that failed, with the time-n state of its end nodes in clinical units.
pub(super) fn boundary_failed(s: &State, boundary: String, nodes: &[usize]) -> SolverError {
    let list = |f: &dyn Fn(usize) -> String| nodes.iter().map(|&i| f(i)).collect::<Vec<_>>().join(", ");
    SolverError::BoundaryFailed {
        boundary,
        time_s: s.t,
        state: format!(
            "end-node pressures {} mmHg and velocities {} cm/s",
            list(&|i| format!("{:.1}", dyn_cm2_to_mmhg(s.p[i]))),
            list(&|i| format!("{:.1}", s.u[i]))
        ),
    }
}
