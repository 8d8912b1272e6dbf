//! The driver: one [`Simulation`] owns the model, the state and all scratch, and steps them; `step()` advances one
//! time step and reports what happened, [`Simulation::run`] runs whole beats to the periodic steady state
//! (Section 2.6: until the aortic root pressure over a beat repeats the previous beat's) and records the last beat.
//! Progress is reported to a [`BeatObserver`]; the solver itself never prints.
//!
//! One step (all explicit in the time-n state, then implicit where a boundary needs it):
//! 1. Δt from the Courant condition (2.2.13) times the CFL factor, shortened to end exactly on a beat boundary;
//! 2. the outgoing characteristic at every boundary node, from the time-n state;
//! 3. MacCormack on every segment's interior nodes;
//! 4. junctions, terminals and the heart solved at the new time level;
//! 5. the lumped loop advanced, every `loop_interval_steps`, with the averaged exchange flows;
//! 6. a check for divergence (NaN, non-positive area, pressure outside −50…400 mmHg, supercritical flow, Courant
//!    number above 1).

use super::characteristic::{self, Characteristic, End, HalfCell};
use super::heart;
use super::inlet::{self, Inlet};
use super::interior::{self, InteriorScratch};
use super::junction::{self, BranchEnd, JunctionScratch};
use super::lumped_loop;
use super::lumped_model::Circulation;
use super::memory::Memory;
use super::model::Model;
use super::model::{Friction, Wall};
use super::state::{AorticValve, LeftVentricle, LumpedState, State};
use super::terminal;
use crate::units::{dyn_cm2_to_mmhg, mmhg_to_dyn_cm2};
use std::fmt;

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

/// A point where waveforms are recorded: a segment index and a fractional node position along it.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    pub name: String,
    pub segment: usize,
    /// Fractional node index, 0 ..= nodes − 1.
    pub position: f64,
}

/// One probe's waveforms over the recorded beat.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Trace {
    pub name: String,
    pub pressure_mmhg: Vec<f64>,
    pub velocity_cm_s: Vec<f64>,
    /// Flow through one copy of the vessel (a mirrored vessel's twin carries the same).
    pub flow_ml_s: Vec<f64>,
}

/// The recorded beat, in clinical units, sampled every `sample_interval_s`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Recording {
    /// Length of the recorded beat (s): the cardiac period, which the baroreflex may change from beat to beat.
    pub period_s: f64,
    /// Time from the start of the recorded beat (s).
    pub time_s: Vec<f64>,
    pub traces: Vec<Trace>,
    pub lv_pressure_mmhg: Vec<f64>,
    pub lv_volume_ml: Vec<f64>,
    pub aortic_valve_flow_ml_s: Vec<f64>,
    pub venous_pressure_mmhg: Vec<f64>,
}

impl Recording {
    pub fn trace(&self, name: &str) -> Option<&Trace> {
        self.traces.iter().find(|t| t.name == name)
    }

    fn clear(&mut self) {
        self.time_s.clear();
        for t in &mut self.traces {
            t.pressure_mmhg.clear();
            t.velocity_cm_s.clear();
            t.flow_ml_s.clear();
        }
        self.lv_pressure_mmhg.clear();
        self.lv_volume_ml.clear();
        self.aortic_valve_flow_ml_s.clear();
        self.venous_pressure_mmhg.clear();
    }
}

/// The outcome of [`Simulation::run`].
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunResult {
    /// The last beat.
    pub recording: Recording,
    pub converged: bool,
    pub beats: usize,
    /// RMS change of the root pressure between the last two beats, as a fraction of pulse pressure.
    pub last_change: f64,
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

pub struct Simulation {
    model: Model,
    state: State,
    u_new: Vec<f64>,
    a_new: Vec<f64>,
    p_new: Vec<f64>,
    interior: InteriorScratch,
    viscous: super::kelvin_voigt::ViscousScratch,
    junction_scratch: Vec<JunctionScratch>,
    junction_law: Vec<Vec<super::tube_law::TubeLaw>>,
    junction_old: Vec<[Vec<f64>; 3]>,
    junction_ends: Vec<Vec<BranchEnd>>,
    terminal_chars: Vec<Characteristic>,
    /// Per segment: the interior scheme's effective fluxes at its first and last interfaces in the last step.
    pub interface_flux: Vec<[f64; 2]>,
    /// Pressures of the loop seen by the arteries during a loop interval: venous and pulmonary venous.
    pv: f64,
    p_pulmonary_veins: f64,
    loop_time: f64,
    loop_venous_volume: f64,
    loop_mitral_volume: f64,
    loop_steps: usize,
    steps: u64,
    /// Volume a prescribed inlet, or the reduced model's refilling of the ventricle, has injected since the start,
    /// and what has drained out of the tree since (cm³): into the reduced model's constant-pressure venous
    /// reservoir, or past the terminals when there is no loop.
    injected_volume: f64,
    drained_volume: f64,
    /// Friction and wall memory of every node.
    memory: Memory,
    /// Scratch: the new elastic areas, committed to the wall memory after each step.
    elastic_area: Vec<f64>,
    /// The step used through the current beat: a whole number of steps per period, so that the memory terms'
    /// coefficients are prepared once per beat.
    beat_dt: f64,
    /// What the baroreflex has set: the resistance scale relative to the model's, and the shift of the veins'
    /// zero-pressure volume (ml), which moves blood from stressed to unstressed volume without changing the total.
    reflex_svr_scale: f64,
    venous_unstressed_shift: f64,
    /// Recording buffers, reused every step.
    snap_before: Vec<f64>,
    snap_after: Vec<f64>,
}

impl Simulation {
    /// A simulation at its initial state: the arteries at `initial_pressure_mmhg` carrying their reference flows
    /// scaled to that pressure, the ventricles filled to their diastolic pressure-volume relation, the venous
    /// pressure `pv`.
    pub fn new(model: Model) -> Simulation {
        let n = model.node_count();
        let p_init = mmhg_to_dyn_cm2(model.options.initial_pressure_mmhg);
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
        let max_nodes = model.segments.iter().map(|s| s.nodes).max().unwrap_or(3);
        let junction_scratch = model.junctions.iter().map(|j| JunctionScratch::new(j.branches.len())).collect();
        let junction_law =
            model.junctions.iter().map(|j| j.branches.iter().map(|b| model.law[b.node]).collect()).collect();
        let junction_old =
            model.junctions.iter().map(|j| std::array::from_fn(|_| vec![0.0; j.branches.len()])).collect();
        let junction_ends =
            model.junctions.iter().map(|j| vec![BranchEnd { u: 0.0, a: 0.0, p: 0.0 }; j.branches.len()]).collect();
        let terminal_chars =
            vec![Characteristic { u_star: 0.0, p_star: 0.0, g: 0.0, sigma: 1.0 }; model.terminals.len()];
        Simulation {
            u_new: state.u.clone(),
            a_new: state.a.clone(),
            p_new: state.p.clone(),
            interior: InteriorScratch::new(max_nodes),
            viscous: super::kelvin_voigt::ViscousScratch::new(max_nodes),
            junction_scratch,
            junction_law,
            junction_old,
            junction_ends,
            terminal_chars,
            interface_flux: vec![[0.0; 2]; model.segments.len()],
            pv,
            p_pulmonary_veins,
            loop_time: 0.0,
            loop_venous_volume: 0.0,
            loop_mitral_volume: 0.0,
            loop_steps: 0,
            steps: 0,
            injected_volume: 0.0,
            drained_volume: 0.0,
            memory,
            elastic_area: vec![0.0; n],
            beat_dt: 0.0,
            reflex_svr_scale: 1.0,
            venous_unstressed_shift: 0.0,
            snap_before: Vec::new(),
            snap_after: Vec::new(),
            model,
            state,
        }
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Volume drained to the fixed venous pressure since the start, when the model has no loop (cm³).
    pub fn drained_volume(&self) -> f64 {
        self.drained_volume
    }

    /// The tube law of node i at time n (with the wall's creep up to now).
    #[inline]
    fn law_now(&self, i: usize) -> super::tube_law::TubeLaw {
        let st = &self.memory.step;
        self.model.law[i].with_creep(st.creep_gain_now[i], st.creep_history_now[i])
    }

    /// The Courant-limited time step (2.2.13) times the CFL factor.
    pub fn stable_dt(&self) -> f64 {
        let m = &self.model;
        let mut dt = f64::INFINITY;
        for seg in &m.segments {
            for i in seg.offset..seg.offset + seg.nodes {
                let speed = self.state.u[i].abs() + self.law_now(i).wave_speed(self.state.p[i]);
                dt = dt.min(seg.dx / speed);
            }
        }
        m.options.cfl * dt
    }

    /// Total blood volume (cm³): the tree (trapezoidal rule), the junctions' control volumes, the terminals' charge,
    /// the sinus, both ventricles, the loop and what is in transit to it, each vessel counted as often as it stands
    /// for; less what a prescribed inlet has injected, so that it is conserved whatever drives the root.
    pub fn blood_volume(&self) -> f64 {
        let m = &self.model;
        let s = &self.state;
        // Without a loop, what the terminals passed has left the model: counted in `drained_volume`.
        let mut v = self.drained_volume;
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
        // Volume in transit between the two clocks: given by the arteries, or taken by the ventricle, during the
        // current loop interval, and not yet passed to the loop.
        let in_transit = self.loop_venous_volume - self.loop_mitral_volume;
        // (`v` started from what has drained out of the tree: to the reduced model's reservoir, or past the
        // terminals when there is no loop.)
        v + s.lv.volume + lumped_loop::volume(&s.lumped) + in_transit - self.injected_volume
            + self.venous_unstressed_shift
    }

    /// Advance one time step.
    pub fn step(&mut self) -> Result<StepReport, SolverError> {
        self.step_at_most(f64::INFINITY)
    }

    /// Mutable access to the state, to set up verification cases with their own initial conditions.
    pub fn state_mut(&mut self) -> &mut State {
        &mut self.state
    }

    /// Advance one time step no longer than `dt_max` (s).
    pub fn step_at_most(&mut self, dt_max: f64) -> Result<StepReport, SolverError> {
        let period = self.model.heart.period;
        let t = self.state.t;
        let bs = self.model.heart.beat_start;
        let beat_end = bs + (((t - bs) / period + 1e-9).floor() + 1.0) * period;
        // A whole number of equal steps to the end of the beat, re-planned at each beat start and whenever the
        // Courant limit falls below the planned step.
        let stable = self.stable_dt();
        let phase = (t - bs) / period;
        let at_beat_start = (phase - (phase + 1e-9).floor()).abs() < 1e-9;
        if at_beat_start || self.beat_dt <= 0.0 || self.beat_dt > stable {
            let steps = ((beat_end - t) / (0.9 * stable)).ceil().max(1.0);
            self.beat_dt = (beat_end - t) / steps;
        }
        let mut dt = self.beat_dt.min(dt_max);
        let beat_completed = t + dt >= beat_end - 1e-9 * period;
        if beat_completed {
            dt = beat_end - t;
        }
        let t_new = if beat_completed { beat_end } else { t + dt };
        self.memory.begin_step(dt);
        // The reduced model (Section 4.3): the ventricle starts every beat at EDV, its valve closed.
        let reduced_edv = match self.model.options.circulation {
            Circulation::Reduced { edv_ml } => Some(edv_ml),
            Circulation::Closed => None,
        };
        if let (Some(edv), true) = (reduced_edv, at_beat_start) {
            self.injected_volume += edv - self.state.lv.volume;
            self.state.lv.volume = edv;
            self.state.lv.valve = AorticValve::Closed;
            self.state.lv.valve_velocity = 0.0;
        }
        // No mitral filling in the reduced model: the ventricle keeps its end-systolic volume until the next beat.
        let p_filling = if reduced_edv.is_some() { f64::NEG_INFINITY } else { self.p_pulmonary_veins };

        let m = &self.model;
        let (u, a, p) = (&self.state.u, &self.state.a, &self.state.p);
        let pv = self.pv;

        // 2. Outgoing characteristics, from the time-n state.
        for (jm, sc) in m.junctions.iter().zip(self.junction_scratch.iter_mut()) {
            for (k, b) in jm.branches.iter().enumerate() {
                let end = if k == 0 { End::Distal } else { End::Proximal };
                sc.chars[k] = characteristic::outgoing(m, b.segment, end, dt, pv, u, a, p, &self.memory.step);
            }
        }
        for (tm, ch) in m.terminals.iter().zip(self.terminal_chars.iter_mut()) {
            *ch = characteristic::outgoing(m, tm.segment, End::Distal, dt, pv, u, a, p, &self.memory.step);
        }
        let heart_char =
            characteristic::outgoing(m, m.heart.segment, End::Proximal, dt, pv, u, a, p, &self.memory.step);

        // 3. Interior nodes, and the leakage the tree loses (interior nodes as the scheme removes it, end nodes by
        //    their half cells).
        let mut leaked = 0.0;
        for (s, seg) in m.segments.iter().enumerate() {
            let ex = interior::advance_segment(
                m,
                s,
                dt,
                pv,
                u,
                a,
                p,
                &mut self.u_new,
                &mut self.a_new,
                &mut self.p_new,
                &self.memory.step,
                &mut self.interior,
            );
            self.interface_flux[s] = [ex.proximal_flux, ex.distal_flux];
            if !m.wall_viscosity.is_empty() {
                super::kelvin_voigt::advance_segment(m, s, dt, &mut self.u_new, &self.a_new, &mut self.viscous);
            }
            let lost = ex.leaked;
            let ends = [seg.offset, seg.offset + seg.nodes - 1];
            let half: f64 = ends.iter().map(|&i| 0.5 * seg.dx * dt * m.phi[i] * (p[i] - pv)).sum();
            leaked += seg.multiplicity * (lost + half);
        }

        // 4. Boundaries at the new time level.
        for (jn, jm) in m.junctions.iter().enumerate() {
            let old = &mut self.junction_old[jn];
            for (k, b) in jm.branches.iter().enumerate() {
                let (end, side) = if k == 0 { (End::Distal, 1) } else { (End::Proximal, 0) };
                self.junction_scratch[jn].cells[k] =
                    HalfCell::new(m, b.segment, end, self.interface_flux[b.segment][side], pv, a, p);
                old[0][k] = u[b.node];
                old[1][k] = a[b.node];
                old[2][k] = p[b.node];
                let st = &self.memory.step;
                self.junction_law[jn][k] = m.law[b.node].with_creep(st.creep_gain[b.node], st.creep_history[b.node]);
            }
            let ends = &mut self.junction_ends[jn];
            junction::solve(
                jm,
                &self.junction_law[jn],
                &old[0],
                &old[1],
                &old[2],
                m.rho,
                dt,
                &mut self.junction_scratch[jn],
                ends,
            )
            .ok_or_else(|| {
                let seg = &m.segments[jm.branches[0].segment];
                let nodes: Vec<usize> = jm.branches.iter().map(|b| b.node).collect();
                boundary_failed(
                    &self.state,
                    format!("junction {} (parent segment {} \"{}\")", jm.id, seg.id, seg.name),
                    &nodes,
                )
            })?;
            for (b, e) in jm.branches.iter().zip(ends.iter()) {
                self.u_new[b.node] = e.u;
                self.a_new[b.node] = e.a;
                self.p_new[b.node] = e.p;
            }
        }
        let mut venous_inflow = leaked;
        for (k, tm) in m.terminals.iter().enumerate() {
            let i = tm.node;
            let cell = HalfCell::new(m, tm.segment, End::Distal, self.interface_flux[tm.segment][1], pv, a, p);
            let law = step_law(m, &self.memory.step, i);
            let sol =
                terminal::solve(tm, &law, &self.terminal_chars[k], &cell, p[i], self.state.terminal_charge[k], pv, dt)
                    .ok_or_else(|| {
                        let seg = &m.segments[tm.segment];
                        boundary_failed(&self.state, format!("terminal on segment {} (\"{}\")", seg.id, seg.name), &[i])
                    })?;
            self.u_new[i] = sol.u;
            self.a_new[i] = sol.a;
            self.p_new[i] = sol.p;
            self.state.terminal_charge[k] = sol.charge;
            venous_inflow += tm.multiplicity * sol.outflow_volume;
        }
        let i = m.heart.node;
        let root_cell =
            HalfCell::new(m, m.heart.segment, End::Proximal, self.interface_flux[m.heart.segment][0], pv, a, p);
        let mut mitral_volume = 0.0;
        let root_law = step_law(m, &self.memory.step, i);
        match &m.inlet {
            Inlet::Ventricle => {
                let hs = heart::solve(
                    &m.heart,
                    &root_law,
                    &heart_char,
                    &root_cell,
                    &self.state.lv,
                    p[i],
                    p_filling,
                    m.lumped.as_ref().expect("a heart comes with its loop (validated)").r_pv,
                    m.rho,
                    t_new,
                    dt,
                )
                .ok_or_else(|| boundary_failed(&self.state, "aortic root and valve".to_string(), &[i]))?;
                self.u_new[i] = hs.u;
                self.a_new[i] = hs.a;
                self.p_new[i] = hs.p;
                self.state.lv = hs.lv;
                mitral_volume = hs.mitral_volume;
            }
            Inlet::Flow(w) => {
                let (q_old, q_new) = (w.at(t), w.at(t_new));
                let (un, an, pn) = inlet::prescribed_flow(&root_law, &heart_char, &root_cell, q_old, q_new, dt);
                self.u_new[i] = un;
                self.a_new[i] = an;
                self.p_new[i] = pn;
                self.state.lv.valve_flow = q_new;
                self.injected_volume += 0.5 * (q_old + q_new) * dt;
            }
        }

        std::mem::swap(&mut self.state.u, &mut self.u_new);
        std::mem::swap(&mut self.state.a, &mut self.a_new);
        std::mem::swap(&mut self.state.p, &mut self.p_new);
        self.state.t = t_new;
        self.steps += 1;
        // Commit the memory terms with the new velocities and elastic areas.
        // The elastic areas only feed the wall's creep: skip them for an elastic wall.
        if self.memory.has_creep() {
            for (i, ae) in self.elastic_area.iter_mut().enumerate() {
                *ae = m.law[i].elastic_area(self.state.p[i]);
            }
        }
        self.memory.end_step(&self.state.u, &self.elastic_area);

        // 5. The loop, on its own clock; in the reduced model a reservoir at the constant venous pressure.
        if reduced_edv.is_some() {
            self.drained_volume += venous_inflow;
            self.check(dt)?;
            return Ok(StepReport { dt, beat_completed });
        }
        self.loop_time += dt;
        self.loop_venous_volume += venous_inflow;
        self.loop_mitral_volume += mitral_volume;
        self.loop_steps += 1;
        if m.lumped.is_none() {
            // Fixed venous pressure (openBF's Pout): what the terminals pass leaves the model.
            self.drained_volume += self.loop_venous_volume;
            self.loop_time = 0.0;
            self.loop_venous_volume = 0.0;
            self.loop_mitral_volume = 0.0;
            self.loop_steps = 0;
        } else if let Some(lumped) =
            m.lumped.as_ref().filter(|_| self.loop_steps >= m.options.loop_interval_steps || beat_completed)
        {
            let interval = self.loop_time;
            self.state.lumped = lumped_loop::advance(
                lumped,
                &m.heart,
                &self.state.lumped,
                t_new - interval,
                interval,
                self.loop_venous_volume / interval,
                self.loop_mitral_volume / interval,
                m.options.loop_max_substep_s,
            );
            let lp = lumped_loop::pressures(lumped, &m.heart, &self.state.lumped, t_new);
            self.pv = lp.venous;
            self.p_pulmonary_veins = lp.pulmonary_veins;
            self.loop_time = 0.0;
            self.loop_venous_volume = 0.0;
            self.loop_mitral_volume = 0.0;
            self.loop_steps = 0;
        }

        self.check(dt)?;
        Ok(StepReport { dt, beat_completed })
    }

    /// Divergence: NaN, non-positive area, pressure out of range, Courant number above 1.
    fn check(&self, dt: f64) -> Result<(), SolverError> {
        let m = &self.model;
        let s = &self.state;
        let (p_lo, p_hi) = (mmhg_to_dyn_cm2(-50.0), mmhg_to_dyn_cm2(400.0));
        for (sn, seg) in m.segments.iter().enumerate() {
            for j in 0..seg.nodes {
                let i = seg.offset + j;
                let what = if !(s.a[i] > 0.0) {
                    Some(format!("the area became {:.4} cm²", s.a[i]))
                } else if !s.u[i].is_finite() || !s.p[i].is_finite() {
                    Some(format!("pressure {:.1} mmHg, velocity {} cm/s", dyn_cm2_to_mmhg(s.p[i]), s.u[i]))
                } else if s.p[i] < p_lo || s.p[i] > p_hi {
                    Some(format!("the pressure reached {:.1} mmHg (outside −50…400 mmHg)", dyn_cm2_to_mmhg(s.p[i])))
                } else if s.u[i].abs() >= self.law_now(i).wave_speed(s.p[i]) {
                    Some(format!(
                        "the flow became supercritical: |u| = {:.1} cm/s reached the wave speed {:.1} cm/s",
                        s.u[i].abs(),
                        self.law_now(i).wave_speed(s.p[i])
                    ))
                } else {
                    let courant = (s.u[i].abs() + self.law_now(i).wave_speed(s.p[i])) * dt / seg.dx;
                    (courant > 1.0).then(|| format!("the Courant number reached {courant:.3} (> 1)"))
                };
                if let Some(what) = what {
                    let _ = sn;
                    return Err(SolverError::Diverged {
                        time_s: s.t,
                        what,
                        segment_id: seg.id,
                        segment_name: seg.name.clone(),
                        node: j,
                        nodes: seg.nodes,
                        position_cm: j as f64 * seg.dx,
                    });
                }
            }
        }
        Ok(())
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

    /// Everything recorded at one instant, in recording order: per probe pressure (mmHg), velocity (cm/s) and flow
    /// (ml/s), then LV pressure, LV volume, valve flow and venous pressure.
    fn snapshot(&self, probes: &[Probe], out: &mut Vec<f64>) {
        out.clear();
        for probe in probes {
            let (p, u, q) = self.sample(probe);
            out.extend_from_slice(&[dyn_cm2_to_mmhg(p), u, q]);
        }
        out.extend_from_slice(&[
            dyn_cm2_to_mmhg(self.state.lv.pressure),
            self.state.lv.volume,
            self.state.lv.valve_flow,
            dyn_cm2_to_mmhg(self.pv),
        ]);
    }

    fn push_sample(rec: &mut Recording, time: f64, before: &[f64], after: &[f64], w: f64) {
        let v = |k: usize| before[k] + w * (after[k] - before[k]);
        rec.time_s.push(time);
        let n = rec.traces.len();
        for (j, trace) in rec.traces.iter_mut().enumerate() {
            trace.pressure_mmhg.push(v(3 * j));
            trace.velocity_cm_s.push(v(3 * j + 1));
            trace.flow_ml_s.push(v(3 * j + 2));
        }
        rec.lv_pressure_mmhg.push(v(3 * n));
        rec.lv_volume_ml.push(v(3 * n + 1));
        rec.aortic_valve_flow_ml_s.push(v(3 * n + 2));
        rec.venous_pressure_mmhg.push(v(3 * n + 3));
    }

    /// Run one whole beat from a beat boundary, sampling every `sample_interval_s` from its start, each sample
    /// interpolated linearly between the steps around it.
    fn run_beat(&mut self, probes: &[Probe], rec: &mut Recording) -> Result<(), SolverError> {
        rec.clear();
        let start = self.state.t;
        let period = self.model.heart.period;
        rec.period_s = period;
        let dts = self.model.options.sample_interval_s;
        let (mut before, mut after) = (std::mem::take(&mut self.snap_before), std::mem::take(&mut self.snap_after));
        self.snapshot(probes, &mut before);
        Self::push_sample(rec, 0.0, &before, &before, 0.0);
        let mut k = 1usize;
        let result = loop {
            let t_old = self.state.t - start;
            let report = match self.step() {
                Ok(r) => r,
                Err(e) => break Err(e),
            };
            let t_new = self.state.t - start;
            self.snapshot(probes, &mut after);
            while (k as f64) * dts <= t_new + 1e-12 && (k as f64) * dts < period - 1e-9 {
                let ts = k as f64 * dts;
                Self::push_sample(rec, ts, &before, &after, (ts - t_old) / (t_new - t_old));
                k += 1;
            }
            std::mem::swap(&mut before, &mut after);
            if report.beat_completed {
                break Ok(());
            }
        };
        self.snap_before = before;
        self.snap_after = after;
        result
    }

    /// Apply the baroreflex's effect at a beat boundary: the next beat's length, both ventricles' peak elastance,
    /// the peripheral resistance (terminals' Rs and the leakage), and the veins' zero-pressure volume.
    fn apply_reflex(&mut self, e: &super::baroreflex::ReflexEffect) {
        let m = &mut self.model;
        m.heart.beat_start = self.state.t;
        m.heart.period = e.rr_interval_s;
        m.heart.left.e_max = crate::units::mmhg_per_ml_to_cgs(e.elv_max_mmhg_ml);
        m.heart.right.e_max = crate::units::mmhg_per_ml_to_cgs(e.erv_max_mmhg_ml);
        let ratio = e.svr_scale / self.reflex_svr_scale;
        for t in &mut m.terminals {
            t.rs *= ratio;
        }
        for phi in &mut m.phi {
            *phi /= ratio;
        }
        self.reflex_svr_scale = e.svr_scale;
        let shift = e.venous_unstressed_change_ml - self.venous_unstressed_shift;
        self.state.lumped.venous -= shift;
        self.venous_unstressed_shift = e.venous_unstressed_change_ml;
        if let Some(l) = &m.lumped {
            self.pv = self.state.lumped.venous / l.c_v;
        }
    }

    /// Run whole beats until the periodic steady state (or `max_beats`), recording the last beat at `probes`.
    pub fn run(&mut self, probes: &[Probe], observer: &mut dyn BeatObserver) -> Result<RunResult, SolverError> {
        let opts = self.model.options.clone();
        let v_start = self.blood_volume();
        let empty = |name: &str| Trace {
            name: name.to_string(),
            pressure_mmhg: Vec::new(),
            velocity_cm_s: Vec::new(),
            flow_ml_s: Vec::new(),
        };
        let root_probe = Probe { name: "__root".into(), segment: self.model.heart.segment, position: 0.0 };
        let mut all_probes = probes.to_vec();
        // The baroreflex senses the beat-mean pressure at its probe (recorded just before the root's).
        let mut reflex = match &opts.baroreflex {
            Some((params, sensor)) => {
                let h = &self.model.heart;
                let baseline = super::baroreflex::ReflexBaseline {
                    rr_interval_s: h.period,
                    elv_max_mmhg_ml: crate::units::cgs_to_mmhg_per_ml(h.left.e_max),
                    erv_max_mmhg_ml: crate::units::cgs_to_mmhg_per_ml(h.right.e_max),
                    svr_scale: 1.0,
                    peripheral_resistance_pru: self.model.peripheral_resistance_pru,
                };
                all_probes.push(Probe { name: "__baroreceptor".into(), ..sensor.clone() });
                Some(
                    super::baroreflex::Baroreflex::new(params.clone(), baseline)
                        .map_err(|e| SolverError::Reflex(e.to_string()))?,
                )
            }
            None => None,
        };
        all_probes.push(root_probe);
        let new_recording = || Recording {
            period_s: 0.0,
            time_s: Vec::new(),
            traces: all_probes.iter().map(|p| empty(&p.name)).collect(),
            lv_pressure_mmhg: Vec::new(),
            lv_volume_ml: Vec::new(),
            aortic_valve_flow_ml_s: Vec::new(),
            venous_pressure_mmhg: Vec::new(),
        };
        let mut current = new_recording();
        let mut previous = new_recording();
        let mut change = f64::INFINITY;
        let mut beats = 0;
        let mut converged = false;
        while beats < opts.max_beats {
            self.run_beat(&all_probes, &mut current)?;
            beats += 1;
            if beats > 1 {
                change = beat_change(
                    &previous.traces.last().unwrap().pressure_mmhg,
                    &current.traces.last().unwrap().pressure_mmhg,
                );
            }
            observer.beat_finished(beats, change, self.state.t);
            if let Some(reflex) = reflex.as_mut() {
                let sensed = &current.traces[current.traces.len() - 2].pressure_mmhg;
                let mean = sensed.iter().sum::<f64>() / sensed.len().max(1) as f64;
                let start = self.model.heart.beat_start.max(self.state.t - self.model.heart.period);
                reflex.observe_beat(start, self.state.t, mean).map_err(|e| SolverError::Reflex(e.to_string()))?;
                let effect = reflex.effect(self.state.t);
                self.apply_reflex(&effect);
            }
            if beats >= opts.min_beats && change < opts.steady_tolerance {
                converged = true;
                break;
            }
            std::mem::swap(&mut current, &mut previous);
        }
        if !converged {
            // The last beat run is in `previous` after the swap.
            std::mem::swap(&mut current, &mut previous);
        }
        current.traces.pop();
        if opts.baroreflex.is_some() {
            current.traces.pop();
        }
        let result = RunResult {
            recording: current,
            converged,
            beats,
            last_change: change,
            steps: self.steps,
            nodes: self.model.node_count(),
            volume_drift_ml: self.blood_volume() - v_start,
            blood_volume_ml: v_start,
        };
        match implausibility(&result, matches!(self.model.inlet, Inlet::Ventricle)) {
            Some(what) => Err(SolverError::Implausible { what, beats }),
            None => Ok(result),
        }
    }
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
fn step_law(m: &Model, st: &super::memory::StepMemory, i: usize) -> super::tube_law::TubeLaw {
    m.law[i].with_creep(st.creep_gain[i], st.creep_history[i])
}

/// A boundary that failed, with the time-n state of its end nodes in clinical units.
fn boundary_failed(s: &State, boundary: String, nodes: &[usize]) -> SolverError {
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

/// RMS difference of two beats' root pressure as a fraction of the later beat's pulse pressure (the steady-state
/// criterion, shared with the lumped model).
pub(crate) fn beat_change(previous: &[f64], current: &[f64]) -> f64 {
    let n = previous.len().min(current.len());
    if n == 0 {
        return f64::INFINITY;
    }
    let rms = (previous[..n].iter().zip(&current[..n]).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / n as f64).sqrt();
    let (lo, hi) = current.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
    rms / (hi - lo).max(1e-9)
}

impl fmt::Display for Probe {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} (segment index {}, node {:.2})", self.name, self.segment, self.position)
    }
}
