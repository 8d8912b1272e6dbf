//! Recording a beat: probes (a segment and a fractional node position), their waveforms in clinical units, and the
//! [`Recorder`] that samples a running [`Solver`] every `SolverOptions::sample_interval_s` from the start of each
//! beat, each sample interpolated linearly in time between the steps around it and in space between the nodes
//! around the probe. It keeps the beat in progress and the one before it, which the periodic-steady-state driver
//! ([`crate::steady_state`]) compares at the aortic root. Its buffers are reused from beat to beat.

use super::driver::Solver;
use crate::units::dyn_cm2_to_mmhg;
use std::fmt;

/// A point where waveforms are recorded: a segment index and a fractional node position along it.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    pub name: String,
    pub segment: usize,
    /// Fractional node index, 0 ..= nodes − 1.
    pub position: f64,
}

impl fmt::Display for Probe {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} (segment index {}, node {:.2})", self.name, self.segment, self.position)
    }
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
    /// Flow through the mitral valve into the left ventricle (ml/s), its filling (2.3.19); zero in the reduced
    /// model (filled at the beat's start) and without a ventricle.
    pub mitral_flow_ml_s: Vec<f64>,
}

impl Recording {
    pub fn trace(&self, name: &str) -> Option<&Trace> {
        self.traces.iter().find(|t| t.name == name)
    }

    /// An empty recording with one trace per probe.
    fn empty(probes: &[Probe]) -> Recording {
        Recording {
            period_s: 0.0,
            time_s: Vec::new(),
            traces: probes
                .iter()
                .map(|p| Trace {
                    name: p.name.clone(),
                    pressure_mmhg: Vec::new(),
                    velocity_cm_s: Vec::new(),
                    flow_ml_s: Vec::new(),
                })
                .collect(),
            lv_pressure_mmhg: Vec::new(),
            lv_volume_ml: Vec::new(),
            aortic_valve_flow_ml_s: Vec::new(),
            venous_pressure_mmhg: Vec::new(),
            mitral_flow_ml_s: Vec::new(),
        }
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
        self.mitral_flow_ml_s.clear();
    }

    /// Append the sample at `time`, interpolated with weight `w` between two snapshots (see
    /// [`Recorder::snapshot`]).
    fn push_sample(&mut self, time: f64, before: &[f64], after: &[f64], w: f64) {
        let v = |k: usize| before[k] + w * (after[k] - before[k]);
        self.time_s.push(time);
        let n = self.traces.len();
        for (j, trace) in self.traces.iter_mut().enumerate() {
            trace.pressure_mmhg.push(v(3 * j));
            trace.velocity_cm_s.push(v(3 * j + 1));
            trace.flow_ml_s.push(v(3 * j + 2));
        }
        self.lv_pressure_mmhg.push(v(3 * n));
        self.lv_volume_ml.push(v(3 * n + 1));
        self.aortic_valve_flow_ml_s.push(v(3 * n + 2));
        self.venous_pressure_mmhg.push(v(3 * n + 3));
        self.mitral_flow_ml_s.push(v(3 * n + 4));
    }
}

/// The root's trace, recorded last.
fn root_pressure(r: &Recording) -> &[f64] {
    &r.traces.last().expect("the root is always recorded").pressure_mmhg
}

/// Records the beats of a run: the user's probes, then (with a baroreflex) the baroreceptor's, then the aortic
/// root's, which the steady-state criterion reads. The last two are the recorder's own and are dropped from what
/// [`Recorder::into_recording`] returns.
#[derive(Debug, Clone)]
pub struct Recorder {
    probes: Vec<Probe>,
    baroreceptor: bool,
    sample_interval: f64,
    /// The beat in progress (or just finished), and the one before it.
    current: Recording,
    previous: Recording,
    /// Snapshots before and after the step in progress.
    before: Vec<f64>,
    after: Vec<f64>,
    /// Start of the beat in progress (s), and the index of its next sample.
    beat_start: f64,
    next_sample: usize,
}

impl Recorder {
    /// A recorder for `probes`, the baroreceptor's probe if there is a baroreflex, and the aortic root, sampling
    /// every `sample_interval_s`.
    pub fn new(probes: &[Probe], baroreceptor: Option<&Probe>, root: Probe, sample_interval_s: f64) -> Recorder {
        let mut all = probes.to_vec();
        if let Some(sensor) = baroreceptor {
            all.push(Probe { name: "__baroreceptor".into(), ..sensor.clone() });
        }
        all.push(Probe { name: "__root".into(), ..root });
        Recorder {
            current: Recording::empty(&all),
            previous: Recording::empty(&all),
            probes: all,
            baroreceptor: baroreceptor.is_some(),
            sample_interval: sample_interval_s,
            before: Vec::new(),
            after: Vec::new(),
            beat_start: 0.0,
            next_sample: 0,
        }
    }

    /// Everything recorded at one instant, in recording order: per probe pressure (mmHg), velocity (cm/s) and flow
    /// (ml/s), then LV pressure, LV volume, valve flow, venous pressure and mitral flow.
    fn snapshot(probes: &[Probe], solver: &Solver, out: &mut Vec<f64>) {
        out.clear();
        for probe in probes {
            let (p, u, q) = solver.sample(probe);
            out.extend_from_slice(&[dyn_cm2_to_mmhg(p), u, q]);
        }
        let lv = &solver.state().lv;
        out.extend_from_slice(&[
            dyn_cm2_to_mmhg(lv.pressure),
            lv.volume,
            lv.valve_flow,
            dyn_cm2_to_mmhg(solver.venous_pressure()),
            lv.mitral_flow,
        ]);
    }

    /// A beat starts (at a beat boundary): its first sample is the state now.
    pub fn begin_beat(&mut self, solver: &Solver) {
        self.current.clear();
        self.beat_start = solver.state().t;
        self.current.period_s = solver.heart().period;
        Self::snapshot(&self.probes, solver, &mut self.before);
        self.current.push_sample(0.0, &self.before, &self.before, 0.0);
        self.next_sample = 1;
    }

    /// A step from `t_old` (s) to the solver's time has been taken: the samples it spans, short of the beat's end.
    pub fn record_step(&mut self, solver: &Solver, t_old: f64) {
        let t_old = t_old - self.beat_start;
        let t_new = solver.state().t - self.beat_start;
        let (dts, period) = (self.sample_interval, self.current.period_s);
        Self::snapshot(&self.probes, solver, &mut self.after);
        let mut k = self.next_sample;
        while (k as f64) * dts <= t_new + 1e-12 && (k as f64) * dts < period - 1e-9 {
            let ts = k as f64 * dts;
            self.current.push_sample(ts, &self.before, &self.after, (ts - t_old) / (t_new - t_old));
            k += 1;
        }
        self.next_sample = k;
        std::mem::swap(&mut self.before, &mut self.after);
    }

    /// The aortic root pressure (mmHg) over the previous beat and the current one.
    pub fn root_pressures(&self) -> (&[f64], &[f64]) {
        (root_pressure(&self.previous), root_pressure(&self.current))
    }

    /// The mean pressure (mmHg) over the current beat at the baroreceptor's probe, if there is one.
    pub fn baroreceptor_mean(&self) -> Option<f64> {
        self.baroreceptor.then(|| {
            let sensed = &self.current.traces[self.current.traces.len() - 2].pressure_mmhg;
            sensed.iter().sum::<f64>() / sensed.len().max(1) as f64
        })
    }

    /// The current beat becomes the previous one.
    pub fn next_beat(&mut self) {
        std::mem::swap(&mut self.current, &mut self.previous);
    }

    /// The current beat at the user's probes.
    pub fn into_recording(self) -> Recording {
        let mut r = self.current;
        r.traces.pop();
        if self.baroreceptor {
            r.traces.pop();
        }
        r
    }
}
