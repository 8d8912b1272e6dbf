//! Multirate time stepping: the few short, stiff segments whose Courant limit (2.2.13) is far below the rest of
//! the tree's are advanced with k substeps of Δt/k inside each global step, so that they no longer set the step of
//! the whole network. In the standard case the anterior tibial artery (element 7, 0.5 cm simulated, dx 0.25 cm, c0
//! 1524 cm/s) and the coeliac trunk (element 21, 0.5 cm) would otherwise hold every node to Δt ≈ 78 µs; with them
//! subcycled the rest of the tree steps at about 3.6 times that.
//!
//! A fast segment, with every junction and terminal that touches it (its *cluster*), is advanced substep by
//! substep: the segment's interior by MacCormack over h = Δt/k from its substep state, its boundaries solved at
//! t_n + m·h. A slow branch of a cluster junction takes part in each substep's solve through
//! - its outgoing characteristic over m·h from its time-n state (the foot lies inside its first cell, since
//!   m·h ≤ Δt is within its own Courant limit), which is its end state at t_n + m·h to the scheme's order;
//! - its half cell's mass balance over the substep, with the interior scheme's own interface flux of the global
//!   step (MacCormack's flux is one rate over the whole step) and its time-n leakage rate, from the end area the
//!   previous substep left.
//!
//! The end areas of the slow branches' half cells telescope over the substeps, so the junction and the segments
//! conserve volume to round-off exactly as in single-rate stepping; the final substep ends on t_{n+1}, and its
//! solution is the slow branch's end state. The fast segments' memory terms (friction, creep) run on a memory of
//! their own, with coefficients for h.
//!
//! Which segments are fast is chosen once, from the initial state's Courant limits, by minimizing the node updates
//! per unit time (each boundary counted as [`BOUNDARY_COST`] nodes); the root's segment is never fast (the heart
//! is solved once per global step). The number of substeps follows the fast segments' limit, re-planned with the
//! global step.

use super::characteristic::{self, End, HalfCell};
use super::driver::{
    advance_segment_interior, junction_failed, step_inputs, step_law, terminal_failed, Solver, SolverError, StepPlan,
};
use super::fields::{NodeFields, StepInputs};
use super::junction;
use super::memory::{Memory, StepMemory};
use super::model::{Friction, Model, Wall};
use super::terminal;

/// The cost of one boundary solve (a junction's Newton iteration or a terminal's) in node updates, for the choice
/// of the fast segments.
pub const BOUNDARY_COST: f64 = 8.0;

/// The smallest saving (relative cost) for which multirate stepping is used at all: below it, one rate is simpler
/// and as fast.
const MIN_SAVING: f64 = 0.15;

/// The fast segments and what they touch, with their memory terms.
pub struct FastCluster {
    /// Segment indices of the fast segments.
    pub segments: Vec<usize>,
    /// Their nodes (global indices), segment by segment; the cluster memory's node c is `nodes[c]`.
    pub nodes: Vec<usize>,
    /// Junctions (indices into the model's) with at least one fast branch.
    pub junctions: Vec<usize>,
    /// Terminals (indices) on fast segments.
    pub terminals: Vec<usize>,
    /// The fast nodes' friction and creep memory, stepped with h.
    pub memory: Memory,
    /// Scratch: the fast nodes' new velocities and elastic areas (compact), for their memory.
    pub u_new: Vec<f64>,
    pub elastic_area_new: Vec<f64>,
}

/// Which segments, junctions and terminals step with the substeps; all false when the run is single-rate.
pub struct Rates {
    pub segment_fast: Vec<bool>,
    pub junction_fast: Vec<bool>,
    pub terminal_fast: Vec<bool>,
    pub cluster: Option<FastCluster>,
}

impl Rates {
    /// Single-rate stepping.
    pub fn single(model: &Model) -> Rates {
        Rates {
            segment_fast: vec![false; model.segments.len()],
            junction_fast: vec![false; model.junctions.len()],
            terminal_fast: vec![false; model.terminals.len()],
            cluster: None,
        }
    }

    /// Multirate stepping for the segments [`choose_fast_segments`] picks from `limits`, with a memory for their
    /// nodes started as the tree's (`u`, `elastic_area` at every node, a steady past).
    pub fn new(model: &Model, limits: &[f64], u: &[f64], elastic_area: &[f64]) -> Rates {
        let fast = choose_fast_segments(model, limits);
        let mut rates = Rates::single(model);
        if fast.is_empty() {
            return rates;
        }
        for &s in &fast {
            rates.segment_fast[s] = true;
        }
        let junctions: Vec<usize> = (0..model.junctions.len())
            .filter(|&j| model.junctions[j].branches.iter().any(|b| rates.segment_fast[b.segment]))
            .collect();
        let terminals: Vec<usize> =
            (0..model.terminals.len()).filter(|&t| rates.segment_fast[model.terminals[t].segment]).collect();
        for &j in &junctions {
            rates.junction_fast[j] = true;
        }
        for &t in &terminals {
            rates.terminal_fast[t] = true;
        }
        let nodes: Vec<usize> = fast
            .iter()
            .flat_map(|&s| {
                let seg = &model.segments[s];
                seg.offset..seg.offset + seg.nodes
            })
            .collect();
        let friction_scale = (model.options.friction == Friction::Zielke).then(|| {
            nodes.iter().map(|&i| crate::kernels::zielke::time_scale(model.radius0[i], model.rho, model.mu)).collect()
        });
        let creep = match model.options.wall {
            Wall::Viscoelastic(c) => Some(c),
            Wall::Elastic | Wall::KelvinVoigt { .. } => None,
        };
        let mut memory = Memory::new(nodes.len(), friction_scale, creep, model.options.memory);
        let gather = |x: &[f64]| nodes.iter().map(|&i| x[i]).collect::<Vec<f64>>();
        memory.set_steady(&gather(u), &gather(elastic_area));
        let n = nodes.len();
        rates.cluster = Some(FastCluster {
            segments: fast,
            nodes,
            junctions,
            terminals,
            memory,
            u_new: vec![0.0; n],
            elastic_area_new: vec![0.0; n],
        });
        rates
    }
}

/// The fast segments for per-segment Courant limits `limits`: the set {s : limit_s < L} for the threshold L that
/// minimizes the node updates per unit of simulated time, (slow nodes)/L + k·(fast nodes and boundaries)/L with k =
/// ⌈L / (fastest limit)⌉, when that saves at least [`MIN_SAVING`] over single-rate stepping. Never the root's
/// segment, nor a segment the root's segment would have to wait for (L ≤ the root segment's limit).
pub fn choose_fast_segments(model: &Model, limits: &[f64]) -> Vec<usize> {
    let n_seg = model.segments.len();
    if n_seg < 2 || limits.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        return Vec::new();
    }
    let root_limit = limits[model.heart.segment];
    // Boundaries touching each segment (junction ends and terminals), for the cost of subcycling it.
    let mut boundary_ends = vec![0usize; n_seg];
    for j in &model.junctions {
        for b in &j.branches {
            boundary_ends[b.segment] += 1;
        }
    }
    for t in &model.terminals {
        boundary_ends[t.segment] += 1;
    }
    let weight = |s: usize| model.segments[s].nodes as f64 + BOUNDARY_COST * boundary_ends[s] as f64;
    let total: f64 = (0..n_seg).map(weight).sum();
    let fastest = limits.iter().cloned().fold(f64::INFINITY, f64::min);
    let single = total / fastest;
    let mut order: Vec<usize> = (0..n_seg).collect();
    order.sort_by(|&a, &b| limits[a].total_cmp(&limits[b]));
    let mut best = (single, 0usize);
    let mut fast_weight = 0.0;
    // The first `count` segments of `order` are fast; the threshold is the next one's limit.
    for count in 1..n_seg {
        let s = order[count - 1];
        if s == model.heart.segment {
            break;
        }
        fast_weight += weight(s);
        let threshold = limits[order[count]];
        if threshold > root_limit || threshold <= limits[s] {
            continue;
        }
        let k = (threshold / fastest).ceil();
        let cost = (total - fast_weight) / threshold + k * fast_weight / threshold;
        if cost < best.0 {
            best = (cost, count);
        }
    }
    if best.1 == 0 || best.0 > (1.0 - MIN_SAVING) * single {
        return Vec::new();
    }
    let mut fast: Vec<usize> = order[..best.1].to_vec();
    fast.sort_unstable();
    fast
}

impl FastCluster {
    /// The fast nodes' memory forms for the substep in progress, into the tree's per-node arrays (which the
    /// interior scheme and the boundary solves read).
    fn scatter_step(&self, st: &mut StepMemory) {
        let c = &self.memory.step;
        for (k, &i) in self.nodes.iter().enumerate() {
            st.friction_now[i] = c.friction_now[k];
            st.friction_known[i] = c.friction_known[k];
            st.friction_weight[i] = c.friction_weight[k];
            st.creep_gain[i] = c.creep_gain[k];
            st.creep_history[i] = c.creep_history[k];
            st.creep_gain_now[i] = c.creep_gain_now[k];
            st.creep_history_now[i] = c.creep_history_now[k];
        }
    }

    /// The fast nodes' creep at the present time, into the tree's arrays (for the divergence scan and the next
    /// step's boundaries).
    pub fn scatter_present(&self, st: &mut StepMemory) {
        let c = &self.memory.step;
        for (k, &i) in self.nodes.iter().enumerate() {
            st.creep_gain_now[i] = c.creep_gain_now[k];
            st.creep_history_now[i] = c.creep_history_now[k];
        }
    }
}

impl Solver {
    /// The fast segments and their boundaries over the step `plan`, in `plan.substeps` substeps (see the module
    /// documentation), after the slow segments and boundaries: their new values into the workspace's new fields
    /// (and, between substeps, into the state's fast nodes). Returns the volume they passed to the veins over the
    /// step (leakage and terminal outflow, cm³).
    pub(super) fn advance_fast(&mut self, plan: &StepPlan) -> Result<f64, SolverError> {
        let k = plan.substeps.max(1);
        let h = plan.dt / k as f64;
        let Solver { model: m, state, memory, workspace: w, coupling, rates, .. } = self;
        let Rates { segment_fast, cluster, .. } = rates;
        let cluster = cluster.as_mut().expect("advance_fast runs with a fast cluster");
        // Every branch's end state as the substeps go: the time-n values to start.
        for &jn in &cluster.junctions {
            let (jm, jw) = (&m.junctions[jn], &mut w.junctions[jn]);
            for (kb, b) in jm.branches.iter().enumerate() {
                jw.old[0][kb] = state.u[b.node];
                jw.old[1][kb] = state.a[b.node];
                jw.old[2][kb] = state.p[b.node];
            }
        }
        let mut to_veins = 0.0;
        for sub in 1..=k {
            cluster.memory.begin_step(h);
            cluster.scatter_step(&mut memory.step);
            let step = step_inputs(m, coupling, memory, h);
            // The fast nodes hold their substep state; the slow ones still hold time n.
            let old = NodeFields { u: &state.u, a: &state.a, p: &state.p };
            let mut whole = w.whole();
            for &s in &cluster.segments {
                to_veins += advance_segment_interior(&step, s, old, &mut whole);
            }
            for &jn in &cluster.junctions {
                let jm = &m.junctions[jn];
                let jw = &mut w.junctions[jn];
                for (kb, b) in jm.branches.iter().enumerate() {
                    let (end, side) = if kb == 0 { (End::Distal, 1) } else { (End::Proximal, 0) };
                    let flux = w.interface_flux[b.segment][side];
                    if segment_fast[b.segment] {
                        jw.scratch.chars[kb] = characteristic::outgoing(&step, b.segment, end, &old);
                        jw.scratch.cells[kb] = HalfCell::new(&step, b.segment, end, flux, &old);
                    } else {
                        // A slow branch: its characteristic over the time since t_n, its half cell from the end
                        // area the last substep left, with its interior's flux and time-n leakage rate.
                        let since_n = StepInputs { dt: sub as f64 * h, ..step };
                        jw.scratch.chars[kb] = characteristic::outgoing(&since_n, b.segment, end, &old);
                        let mut cell = HalfCell::new(&step, b.segment, end, flux, &old);
                        cell.a_old = jw.old[1][kb];
                        jw.scratch.cells[kb] = cell;
                    }
                    jw.law[kb] = step_law(m, &memory.step, b.node);
                }
                let [ou, oa, op] = &jw.old;
                let branch_old = NodeFields { u: ou, a: oa, p: op };
                junction::solve(jm, &jw.law, &branch_old, m.rho, h, &mut jw.scratch, &mut jw.ends)
                    .ok_or_else(|| junction_failed(m, state, jm))?;
                for (kb, (b, e)) in jm.branches.iter().zip(jw.ends.iter()).enumerate() {
                    w.u_new[b.node] = e.u;
                    w.a_new[b.node] = e.a;
                    w.p_new[b.node] = e.p;
                    jw.old[0][kb] = e.u;
                    jw.old[1][kb] = e.a;
                    jw.old[2][kb] = e.p;
                }
            }
            for &tk in &cluster.terminals {
                let tm = &coupling.effectors.terminals[tk];
                let i = tm.node;
                let ch = characteristic::outgoing(&step, tm.segment, End::Distal, &old);
                let cell = HalfCell::new(&step, tm.segment, End::Distal, w.interface_flux[tm.segment][1], &old);
                let law = step_law(m, &memory.step, i);
                let sol = terminal::solve(tm, &law, &ch, &cell, old.p[i], state.terminal_charge[tk], step.pv, h)
                    .ok_or_else(|| terminal_failed(m, state, tm))?;
                w.terminal_chars[tk] = ch;
                w.u_new[i] = sol.u;
                w.a_new[i] = sol.a;
                w.p_new[i] = sol.p;
                state.terminal_charge[tk] = sol.charge;
                to_veins += tm.multiplicity * sol.outflow_volume;
            }
            // The fast nodes' memory takes the substep; between substeps their new values become their state.
            let st = &memory.step;
            for (c, &i) in cluster.nodes.iter().enumerate() {
                cluster.u_new[c] = w.u_new[i];
                cluster.elastic_area_new[c] = (w.a_new[i] - st.creep_history[i]) / st.creep_gain[i];
            }
            cluster.memory.end_step(&cluster.u_new, &cluster.elastic_area_new);
            if sub < k {
                for &i in &cluster.nodes {
                    state.u[i] = w.u_new[i];
                    state.a[i] = w.a_new[i];
                    state.p[i] = w.p_new[i];
                }
                cluster.scatter_present(&mut memory.step);
            }
        }
        Ok(to_veins)
    }
}
