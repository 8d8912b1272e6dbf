//! Verification: the model checked against analytical and published results, as a suite a user can run
//! (`sphygmo verify`) and the tests share.
//!
//! Each case sets up a small network (or the standard case), runs the solver and compares one quantity with its
//! oracle:
//! - Green's (Lighthill's) law for a tapered tube, Section 3.2.2: the amplitude ratio (Y(x)/Y(0))^(−1/2) and the
//!   delay ∫dx/c of a step wave (the thesis prints the exponent as −1 and the factor as 1.44: misprints);
//! - reflection at a lossless junction, (3.2.6): Γ = (Y1 − ΣYd)/(Y1 + ΣYd), Y = A/(ρc);
//! - the steady energy loss at a junction, (2.3.8)–(2.3.11): Wolf's Kc and Pedley's λ ([`junction_loss`]);
//! - a stenosis's pressure drop against Young and Tsai's law, in a steady tube and in the standard case's left
//!   common carotid ([`stenosis`]);
//! - reflection at a terminal windkessel, (2.3.25): |Γ(ω)| = Rs/√((Rs + 2Z0)² + (2ωCsRsZ0)²);
//! - the linear wave speed of a small pulse in a uniform tube against c0;
//! - Womersley flow: the Zielke friction model in a nearly rigid tube against the exact oscillatory solution;
//! - the Kelvin–Voigt wall's linear wave;
//! - the creep wall's linear dispersion, (2.2.27)–(2.2.34): c(f) and α(f) at 1–20 Hz against the exact
//!   continuous-spectrum compliance ([`creep_wave`]);
//! - grid convergence: the observed order of the interior scheme on a smooth problem (about 2), and of the whole
//!   standard case's periodic state on three grids ([`standard_grid`]);
//! - conservation: the total blood volume over ten beats of the standard case;
//! - the flow distribution: the derived Murray flows against Table 3.4.

pub mod boileau;
pub mod cases;
pub mod creep_wave;
pub mod junction_loss;
pub mod standard_grid;
pub mod stenosis;

pub use cases::run_all;

/// The outcome of one verification case.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CaseResult {
    pub case: String,
    pub quantity: String,
    pub expected: f64,
    pub got: f64,
    /// |got − expected| / |expected| (or the absolute error where `expected` is 0).
    pub relative_error: f64,
    /// The tolerance on `relative_error` (absolute where `expected` is 0).
    pub tolerance: f64,
    pub pass: bool,
}

impl CaseResult {
    pub fn new(case: &str, quantity: &str, expected: f64, got: f64, tolerance: f64) -> Self {
        let relative_error = if expected == 0.0 { (got - expected).abs() } else { ((got - expected) / expected).abs() };
        CaseResult {
            case: case.to_string(),
            quantity: quantity.to_string(),
            expected,
            got,
            relative_error,
            tolerance,
            pass: relative_error.is_finite() && relative_error <= tolerance,
        }
    }
}
