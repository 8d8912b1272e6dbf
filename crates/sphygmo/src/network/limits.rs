//! The physical range of every number a description may hold, and the size limits of its grid.
//!
//! Validation refuses a value outside its range with a message naming the element, the field, the value and the
//! range in the description's units; the openBF import checks the same ranges converted to SI, naming the vessel and
//! the openBF key. The ranges are generous — an order of magnitude or more around anything physiological, so that
//! every verification tube, the standard case and the openBF benchmark networks sit well inside — and exist to keep
//! the derivation and the solver away from overflow, division by zero and meaningless states (a wave speed of 1e30,
//! a ventricle whose volume goes negative), not to judge physiology. DESIGN-NOTES.md ("Network description") has the
//! table.
//!
//! The tube law is checked over [`PRESSURE_RANGE_MMHG`], the pressures a run can reach before the solver's
//! divergence check stops it: the area must stay positive and finite, and the wave speed c(P) positive, at both
//! ends (c(P) is monotone in P for both laws, so the ends suffice).

/// A closed range [lo, hi] of a field, in the unit its name carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    pub lo: f64,
    pub hi: f64,
    /// The unit, as printed after a value ("" for a pure number).
    pub unit: &'static str,
}

impl Limit {
    const fn new(lo: f64, hi: f64, unit: &'static str) -> Limit {
        Limit { lo, hi, unit }
    }

    /// Is `v` a finite number within the range?
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite() && v >= self.lo && v <= self.hi
    }

    /// The same range in another unit: `factor` converts the description's unit into it (e.g. 0.01 for cm → m).
    pub fn scaled(&self, factor: f64, unit: &'static str) -> Limit {
        Limit { lo: self.lo * factor, hi: self.hi * factor, unit }
    }

    /// Why `v` is outside the range, e.g. "must lie in [0.01, 1000] cm, got 1e30 cm"; None if it is inside.
    pub fn violation(&self, v: f64) -> Option<String> {
        if self.contains(v) {
            return None;
        }
        let u = |x: f64| if self.unit.is_empty() { show(x) } else { format!("{} {}", show(x), self.unit) };
        let (lo, hi) = (show(short(self.lo)), show(short(self.hi)));
        let range = if self.unit.is_empty() { format!("[{lo}, {hi}]") } else { format!("[{lo}, {hi}] {}", self.unit) };
        Some(if !v.is_finite() {
            format!("must be a finite number, got {v}; its range is {range}")
        } else if self.lo > 0.0 && v <= 0.0 {
            // Kept in these words: a zero or negative size is the commonest slip, and messages have said so.
            format!("must be a positive number, got {}; its range is {range}", u(v))
        } else {
            format!("must lie in {range}, got {}", u(v))
        })
    }
}

/// A bound to six significant digits: converted bounds (0.01 cm²·… in SI) print without rounding noise.
fn short(x: f64) -> f64 {
    format!("{x:.5e}").parse().unwrap_or(x)
}

/// A number as a user reads it: 1e30 rather than thirty-one digits, 0.25 as it is.
pub fn show(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// The pressures a run can reach (mmHg): the solver's divergence check stops a run outside −50…400 mmHg.
pub const PRESSURE_RANGE_MMHG: (f64, f64) = (-50.0, 400.0);

/// At most this many grid nodes in one segment (openBF's `M` at most this minus one).
pub const MAX_SEGMENT_NODES: usize = 100_000;
/// At most this many grid nodes in the whole network: the solver's state is a few dozen f64 per node.
pub const MAX_NODES: usize = 1_000_000;
/// At most this many samples in a prescribed inflow.
pub const MAX_INLET_SAMPLES: usize = 1_000_000;
/// A segment stands for at most this many anatomical copies (2 per mirrored segment on its path: 10 nested
/// mirrorings).
pub const MAX_MULTIPLICITY: f64 = 1024.0;

// [reference]
pub const REFERENCE_PRESSURE: Limit = Limit::new(-50.0, 400.0, "mmHg");
pub const VENOUS_PRESSURE: Limit = Limit::new(-50.0, 400.0, "mmHg");
// [blood]
pub const DENSITY: Limit = Limit::new(0.5, 2.0, "g/cm³");
/// Down to 1e-6 P: the verification's nearly inviscid tubes.
pub const VISCOSITY: Limit = Limit::new(1e-6, 1.0, "P");
// [wall]
pub const THICKNESS_SLOPE: Limit = Limit::new(0.0, 2.0, "");
pub const THICKNESS_INTERCEPT: Limit = Limit::new(0.0, 5.0, "cm");
/// b in c(P) = c0·(1 + b·(P − P0)); with P0 it must also keep c(P) ≥ [`MIN_WAVE_SPEED_FACTOR`]·c0 over
/// [`PRESSURE_RANGE_MMHG`].
pub const WAVE_SPEED_SLOPE: Limit = Limit::new(-0.1, 0.1, "1/mmHg");
/// c(P)/c0 at the ends of [`PRESSURE_RANGE_MMHG`] at least this.
pub const MIN_WAVE_SPEED_FACTOR: f64 = 0.1;
// [grid]
pub const TARGET_DX: Limit = Limit::new(1e-3, 100.0, "cm");
pub const MIN_NODES: (usize, usize) = (3, 10_000);
// [[segment]]
pub const LENGTH: Limit = Limit::new(0.01, 1000.0, "cm");
/// Radii of about 56 µm to 5.6 cm.
pub const AREA: Limit = Limit::new(1e-4, 100.0, "cm²");
pub const YOUNG_MODULUS: Limit = Limit::new(1e3, 1e10, "dyn/cm²");
/// Given, or derived at every node from E and h (1 to 1000 m/s). The verification's rigid tubes use 50 m/s.
pub const WAVE_SPEED: Limit = Limit::new(100.0, 1e5, "cm/s");
pub const WALL_THICKNESS: Limit = Limit::new(1e-4, 10.0, "cm");
pub const MURRAY_K: Limit = Limit::new(0.0, 1e4, "1/s");
// [[junction]]
pub const ENTRY_LENGTH: Limit = Limit::new(0.0, 100.0, "cm");
/// Kc: 1/Kc² multiplies kinetic energy, so Kc near 0 is an infinite loss.
pub const CONTRACTION: Limit = Limit::new(0.1, 1.0, "");
pub const PEDLEY_C: Limit = Limit::new(0.0, 100.0, "");
// [[terminal]]; down to 1e-9 PRU and ml/mmHg: the verification's non-reflecting outlets.
pub const RESISTANCE: Limit = Limit::new(1e-12, 1e5, "PRU");
pub const TIME_CONSTANT: Limit = Limit::new(1e-6, 100.0, "s");
pub const TERMINAL_COMPLIANCE: Limit = Limit::new(1e-12, 100.0, "ml/mmHg");
pub const CHARACTERISTIC_IMPEDANCE: Limit = Limit::new(0.0, 1e5, "PRU");
// [heart]
pub const HEART_RATE: Limit = Limit::new(10.0, 300.0, "bpm");
pub const SYSTOLIC_FRACTION: Limit = Limit::new(0.05, 0.95, "");
pub const TRANSTHORACIC_PRESSURE: Limit = Limit::new(-50.0, 20.0, "mmHg");
/// Table 4.1's 0.0133–0.4 ml/mmHg, widened; 1e9 drove the left ventricle's volume negative.
pub const SINUS_COMPLIANCE: Limit = Limit::new(0.005, 1.0, "ml/mmHg");
pub const VALVE_INERTANCE_LENGTH: Limit = Limit::new(0.1, 20.0, "radii");
pub const VALVE_CLOSING_VOLUME: Limit = Limit::new(0.0, 20.0, "ml");
pub const E_MAX: Limit = Limit::new(0.05, 50.0, "mmHg/ml");
pub const E_MIN: Limit = Limit::new(0.001, 5.0, "mmHg/ml");
pub const V0: Limit = Limit::new(0.0, 300.0, "ml");
pub const VENTRICLE_VISCOSITY: Limit = Limit::new(0.0, 0.05, "s/ml");
// [loop]
pub const INITIAL_VENOUS_PRESSURE: Limit = Limit::new(0.0, 50.0, "mmHg");
pub const LOOP_COMPLIANCE: Limit = Limit::new(0.1, 1000.0, "ml/mmHg");
pub const LOOP_RESISTANCE: Limit = Limit::new(1e-4, 10.0, "PRU");
// [inlet]
pub const PERIOD: Limit = Limit::new(0.05, 60.0, "s");
pub const INLET_FLOW: Limit = Limit::new(-1e4, 1e4, "ml/s");
// [physics]
pub const PROFILE_GAMMA: Limit = Limit::new(0.1, 100.0, "");
pub const KELVIN_VOIGT_B0: Limit = Limit::new(0.0, 1e7, "dyn·s/cm");
pub const KELVIN_VOIGT_B1: Limit = Limit::new(0.0, 1e7, "dyn·s");
// [[segment.lesion]] and a junction's `stenosis`
pub const LESION_LENGTH: Limit = Limit::new(0.01, 100.0, "cm");
/// (0, 99] %: the lower end is the smallest reduction that is not zero to the printed precision.
pub const STENOSIS_AREA_REDUCTION: Limit = Limit::new(1e-3, 99.0, "%");
pub const ANEURYSM_DILATION: Limit = Limit::new(1e-3, 1000.0, "%");
/// An aneurysm must span at least this many grid intervals, so that the grid resolves its bump of A0.
pub const ANEURYSM_MIN_INTERVALS: f64 = 4.0;
// [[site]]
pub const SITE_FRACTION: Limit = Limit::new(0.0, 1.0, "");
