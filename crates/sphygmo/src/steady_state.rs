//! The periodic steady state (DESIGN §15, the thesis's Section 2.6): run whole beats until the aortic root pressure
//! over a beat repeats the previous beat's, or until a largest number of beats. One driver for every model that
//! beats: the distributed one ([`crate::solver::Solver::run`]) and the lumped one
//! ([`crate::lumped::LumpedModel::run_to_steady_state`]). It depends on neither: a model implements
//! [`PeriodicSystem`] and this module owns the loop and the criterion.
//!
//! The criterion ([`beat_change`]): the RMS difference of the root pressure (mmHg) between two consecutive beats,
//! sample by sample over the shorter of the two, as a fraction of the later beat's pulse pressure (max − min, at
//! least 10⁻⁹ mmHg); the steady state is reached when it falls below [`SteadyStateCriterion::tolerance`] after at
//! least [`SteadyStateCriterion::min_beats`] beats. The thesis stopped at 5 %; the defaults are much tighter.
//!
//! Where the two models differ, the difference is theirs and stays with them:
//! - what the root pressure of a beat is sampled at: the distributed model records every
//!   `SolverOptions::sample_interval_s` from the beat's start (the end of the beat, which is the next beat's start,
//!   excluded); the lumped model at every RK4 step end, the beat's start included;
//! - whether two beats are comparable: the lumped model's reduced circulation may jump its state between beats
//!   (secant steps on its beat map); the beat after a jump is not compared with the one before it
//!   ([`PeriodicSystem::next_beat`] returns `false`) and its change counts as infinite, so that the steady state is
//!   never declared across a jump;
//! - what happens after each beat ([`PeriodicSystem::beat_finished`]): the distributed model reports progress and
//!   feeds its baroreflex, before the criterion is tested.

/// When the beats stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyStateCriterion {
    /// Beats at least before the steady state is accepted.
    pub min_beats: usize,
    /// Beats at most: the run gives up (not converged) after this many. With 0 no beat is run.
    pub max_beats: usize,
    /// The largest accepted beat-to-beat change ([`beat_change`]), a fraction of pulse pressure.
    pub tolerance: f64,
}

/// How a run of beats ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyStateOutcome {
    /// The change fell below the tolerance (after at least `min_beats`).
    pub converged: bool,
    /// Beats run.
    pub beats: usize,
    /// The change of the last beat from the one before it (∞ after a single beat, or after a jump).
    pub last_change: f64,
}

/// A model that runs one beat at a time and keeps the root pressure of the beat it just ran and of the one before.
pub trait PeriodicSystem {
    type Error;

    /// Run the next whole beat, from where the last one ended; it becomes the current beat.
    fn run_beat(&mut self) -> Result<(), Self::Error>;

    /// The root pressure (mmHg) over the previous beat and over the current one, as the criterion compares them.
    /// Asked only once there is a previous beat comparable with the current one.
    fn root_pressures(&self) -> (&[f64], &[f64]);

    /// Told after every beat, with its 1-based number and its change (∞ when there is nothing to compare it with),
    /// before the criterion is tested.
    fn beat_finished(&mut self, _beat: usize, _change: f64) -> Result<(), Self::Error> {
        Ok(())
    }

    /// Between two beats, when the run goes on: make the current beat the previous one. Returns whether the next
    /// beat will be comparable with it (`false` if the model has moved its state in between).
    fn next_beat(&mut self) -> bool;
}

/// Run beats until the steady state or `max_beats`. The beat that ended the run is the system's current beat.
pub fn run_to_steady_state<S: PeriodicSystem>(
    system: &mut S,
    criterion: &SteadyStateCriterion,
) -> Result<SteadyStateOutcome, S::Error> {
    let mut beats = 0;
    let mut change = f64::INFINITY;
    let mut converged = false;
    let mut comparable = false;
    while beats < criterion.max_beats {
        system.run_beat()?;
        beats += 1;
        change = if comparable {
            let (previous, current) = system.root_pressures();
            beat_change(previous, current)
        } else {
            f64::INFINITY
        };
        system.beat_finished(beats, change)?;
        if beats >= criterion.min_beats && change < criterion.tolerance {
            converged = true;
            break;
        }
        if beats >= criterion.max_beats {
            break;
        }
        comparable = system.next_beat();
    }
    Ok(SteadyStateOutcome { converged, beats, last_change: change })
}

/// RMS difference of two beats' root pressure as a fraction of the later beat's pulse pressure: the steady-state
/// criterion. Over the first min(len) samples of each; ∞ if either is empty.
pub fn beat_change(previous: &[f64], current: &[f64]) -> f64 {
    let n = previous.len().min(current.len());
    if n == 0 {
        return f64::INFINITY;
    }
    let rms = (previous[..n].iter().zip(&current[..n]).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / n as f64).sqrt();
    let (lo, hi) = current.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
    rms / (hi - lo).max(1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A beat map x ↦ x/2 whose "root pressure" is a sine of amplitude 1 offset by x: the change is |x_k − x_{k−1}|
    /// relative to the pulse pressure 2, halving every beat.
    struct Halving {
        x: f64,
        previous: Vec<f64>,
        current: Vec<f64>,
        finished: Vec<(usize, f64)>,
        jump_at: Option<usize>,
        beats: usize,
    }

    impl Halving {
        fn new(jump_at: Option<usize>) -> Self {
            Halving { x: 1.0, previous: Vec::new(), current: Vec::new(), finished: Vec::new(), jump_at, beats: 0 }
        }
    }

    impl PeriodicSystem for Halving {
        type Error = String;
        fn run_beat(&mut self) -> Result<(), String> {
            self.x *= 0.5;
            self.beats += 1;
            self.current = (0..8).map(|k| self.x + (k as f64 * std::f64::consts::FRAC_PI_4).sin()).collect();
            Ok(())
        }
        fn root_pressures(&self) -> (&[f64], &[f64]) {
            (&self.previous, &self.current)
        }
        fn beat_finished(&mut self, beat: usize, change: f64) -> Result<(), String> {
            self.finished.push((beat, change));
            Ok(())
        }
        fn next_beat(&mut self) -> bool {
            std::mem::swap(&mut self.previous, &mut self.current);
            self.jump_at != Some(self.beats)
        }
    }

    #[test]
    fn beats_run_until_the_change_is_below_the_tolerance() {
        let mut s = Halving::new(None);
        let out = run_to_steady_state(&mut s, &SteadyStateCriterion { min_beats: 3, max_beats: 50, tolerance: 1e-3 })
            .unwrap();
        // Beat k changes by 2^-k over a pulse pressure of 2: 2^-(k+1) < 1e-3 first at k = 9.
        assert!(out.converged);
        assert_eq!(out.beats, 9);
        assert!((out.last_change - 0.5f64.powi(10)).abs() < 1e-15, "{}", out.last_change);
        assert_eq!(s.finished.len(), 9);
        assert!(s.finished[0].1.is_infinite());
        assert!((s.finished[1].1 - 0.125).abs() < 1e-15);
    }

    #[test]
    fn min_and_max_beats_bound_the_run() {
        let mut s = Halving::new(None);
        let out = run_to_steady_state(&mut s, &SteadyStateCriterion { min_beats: 12, max_beats: 50, tolerance: 1.0 })
            .unwrap();
        assert!(out.converged);
        assert_eq!(out.beats, 12);
        let mut s = Halving::new(None);
        let out =
            run_to_steady_state(&mut s, &SteadyStateCriterion { min_beats: 1, max_beats: 4, tolerance: 1e-6 }).unwrap();
        assert!(!out.converged);
        assert_eq!(out.beats, 4);
        // The last beat run stays the current one.
        assert!((s.current[0] - 0.0625).abs() < 1e-15);
        let mut s = Halving::new(None);
        let out =
            run_to_steady_state(&mut s, &SteadyStateCriterion { min_beats: 0, max_beats: 0, tolerance: 1.0 }).unwrap();
        assert_eq!((out.converged, out.beats, s.beats), (false, 0, 0));
        assert!(out.last_change.is_infinite());
    }

    #[test]
    fn a_beat_after_a_jump_is_not_compared() {
        let mut s = Halving::new(Some(2));
        let out =
            run_to_steady_state(&mut s, &SteadyStateCriterion { min_beats: 1, max_beats: 3, tolerance: 1.0 }).unwrap();
        // Beat 2 converges already (change 1/8 < 1): the jump is never reached.
        assert_eq!(out.beats, 2);
        let mut s = Halving::new(Some(1));
        let out =
            run_to_steady_state(&mut s, &SteadyStateCriterion { min_beats: 1, max_beats: 3, tolerance: 1.0 }).unwrap();
        assert!(s.finished[1].1.is_infinite(), "{:?}", s.finished);
        assert_eq!(out.beats, 3);
    }

    #[test]
    fn the_change_is_rms_over_pulse_pressure() {
        assert_eq!(beat_change(&[], &[1.0]), f64::INFINITY);
        // RMS of (1, 1, 1) over the shorter length, pulse pressure 4 − 0.
        assert!((beat_change(&[1.0, 5.0, 2.0, 9.0], &[0.0, 4.0, 1.0]) - 0.25).abs() < 1e-15);
        // A flat beat: the pulse pressure floor keeps the change finite.
        assert_eq!(beat_change(&[1.0], &[1.0]), 0.0);
    }
}
