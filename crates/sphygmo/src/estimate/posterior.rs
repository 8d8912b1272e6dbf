//! The uncertainty of an estimate (issue #16): a summary of posterior samples of the six parameters.
//!
//! The samples come from an MCMC sampler over the surrogates (the sampler lives beside this summary); this part
//! turns them into what a clinician reads: per free parameter the posterior median and the 90 % credible interval
//! (the 5 % and 95 % quantiles), the posterior correlation matrix of the free parameters with the strongly
//! correlated pairs named (a trade-off: the pulse constrains a combination, not each), and a verdict.
//!
//! **Verdict** ([`Verdict`]), from the interval's width as a fraction of the parameter's range in the space, against
//! the width a flat prior over the range gives (0.9): below [`DETERMINED_WIDTH`] the pulse determines the parameter,
//! below [`WEAKLY_DETERMINED_WIDTH`] it constrains it, above that the interval is most of the prior's and the pulse
//! says little about it. The thresholds are a convention, stated here and in DESIGN-NOTES.
//!
//! Units: the space's ([`Axis::unit`]; E_lv,max in dyn/cm⁵, Ω a fraction), like [`EstimationPoint`].

use super::space::{Axis, ParameterSpace};

/// A 90 % interval narrower than this fraction of the parameter's range: determined.
pub const DETERMINED_WIDTH: f64 = 0.25;
/// A 90 % interval narrower than this fraction of the range (and not determined): weakly determined.
pub const WEAKLY_DETERMINED_WIDTH: f64 = 0.6;
/// A posterior correlation at least this strong (in magnitude) is named as a trade-off.
pub const TRADE_OFF_CORRELATION: f64 = 0.5;

/// How well the pulse determines a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Determined,
    WeaklyDetermined,
    NotDetermined,
}

impl Verdict {
    /// From the 90 % interval's width as a fraction of the parameter's range.
    pub fn of_width(fraction_of_range: f64) -> Verdict {
        if fraction_of_range < DETERMINED_WIDTH {
            Verdict::Determined
        } else if fraction_of_range < WEAKLY_DETERMINED_WIDTH {
            Verdict::WeaklyDetermined
        } else {
            Verdict::NotDetermined
        }
    }

    /// Its name in JSON: `determined`, `weakly_determined`, `not_determined`.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Determined => "determined",
            Verdict::WeaklyDetermined => "weakly_determined",
            Verdict::NotDetermined => "not_determined",
        }
    }

    /// In plain words, as printed.
    pub fn words(self) -> &'static str {
        match self {
            Verdict::Determined => "determined",
            Verdict::WeaklyDetermined => "weakly determined",
            Verdict::NotDetermined => "not determined by this pulse",
        }
    }
}

/// One free parameter's posterior, in the space's unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParameterPosterior {
    pub axis: Axis,
    pub median: f64,
    pub lo90: f64,
    pub hi90: f64,
    /// (hi90 − lo90) / the parameter's range.
    pub width_fraction: f64,
    pub verdict: Verdict,
}

impl ParameterPosterior {
    /// Whether `value` lies within the 90 % interval.
    pub fn covers(&self, value: f64) -> bool {
        (self.lo90..=self.hi90).contains(&value)
    }
}

/// A pair of free parameters whose posterior correlation is at least [`TRADE_OFF_CORRELATION`] in magnitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TradeOff {
    pub a: Axis,
    pub b: Axis,
    pub correlation: f64,
}

/// The posterior of the free parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Posterior {
    /// Per free parameter, in [`Axis::ALL`] order.
    pub parameters: Vec<ParameterPosterior>,
    /// The correlation matrix of the free parameters, in the order of `parameters`.
    pub correlation: Vec<Vec<f64>>,
    pub trade_offs: Vec<TradeOff>,
    /// How many samples the summary is of.
    pub samples: usize,
}

impl Posterior {
    /// Summarize samples (each a full point in the space's units, [`Axis::ALL`] order) over the `free` axes.
    /// None without at least two samples.
    pub fn summarize(samples: &[[f64; 6]], free: &[Axis], space: &ParameterSpace) -> Option<Posterior> {
        if samples.len() < 2 || free.is_empty() {
            return None;
        }
        let n = samples.len() as f64;
        let parameters: Vec<ParameterPosterior> = free
            .iter()
            .map(|&axis| {
                let mut v: Vec<f64> = samples.iter().map(|s| s[axis.index()]).collect();
                v.sort_by(f64::total_cmp);
                let (min, max) = space.range(axis);
                let (median, lo90, hi90) = (quantile(&v, 0.5), quantile(&v, 0.05), quantile(&v, 0.95));
                let width_fraction = (hi90 - lo90) / (max - min);
                ParameterPosterior {
                    axis,
                    median,
                    lo90,
                    hi90,
                    width_fraction,
                    verdict: Verdict::of_width(width_fraction),
                }
            })
            .collect();
        let means: Vec<f64> = free.iter().map(|a| samples.iter().map(|s| s[a.index()]).sum::<f64>() / n).collect();
        let cov = |i: usize, j: usize| -> f64 {
            let (a, b) = (free[i].index(), free[j].index());
            samples.iter().map(|s| (s[a] - means[i]) * (s[b] - means[j])).sum::<f64>() / (n - 1.0)
        };
        let m = free.len();
        let variances: Vec<f64> = (0..m).map(|i| cov(i, i)).collect();
        let correlation: Vec<Vec<f64>> = (0..m)
            .map(|i| {
                (0..m)
                    .map(|j| {
                        if i == j {
                            1.0
                        } else {
                            let d = (variances[i] * variances[j]).sqrt();
                            if d > 0.0 {
                                cov(i, j) / d
                            } else {
                                0.0
                            }
                        }
                    })
                    .collect()
            })
            .collect();
        let mut trade_offs = Vec::new();
        for i in 0..m {
            for j in i + 1..m {
                if correlation[i][j].abs() >= TRADE_OFF_CORRELATION {
                    trade_offs.push(TradeOff { a: free[i], b: free[j], correlation: correlation[i][j] });
                }
            }
        }
        Some(Posterior { parameters, correlation, trade_offs, samples: samples.len() })
    }

    /// The posterior of one axis, if it was free.
    pub fn parameter(&self, axis: Axis) -> Option<&ParameterPosterior> {
        self.parameters.iter().find(|p| p.axis == axis)
    }
}

/// The `q` quantile of sorted values, linearly interpolated between order statistics.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let h = q * (sorted.len() - 1) as f64;
    let (i, f) = (h.floor() as usize, h - h.floor());
    if i + 1 < sorted.len() {
        sorted[i] + f * (sorted[i + 1] - sorted[i])
    } else {
        sorted[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::selftest::SplitMix64;

    #[test]
    fn a_flat_posterior_is_not_determined_and_a_narrow_one_is() {
        let space = ParameterSpace::thesis();
        let mut rng = SplitMix64::new(7);
        // HR uniform over its whole range; SVR within ±1 % of the range around 1.2 PRU.
        let samples: Vec<[f64; 6]> = (0..4000)
            .map(|_| {
                let u = rng.uniform();
                let w = rng.uniform();
                [40.0 + 70.0 * u, 8000.0, 80.0, 0.45, 10.0, 1.2 + 0.03 * (w - 0.5)]
            })
            .collect();
        let p = Posterior::summarize(&samples, &[Axis::HeartRate, Axis::Svr], &space).unwrap();
        let hr = p.parameter(Axis::HeartRate).unwrap();
        assert!((hr.median - 75.0).abs() < 2.0, "{hr:?}");
        assert!((hr.width_fraction - 0.9).abs() < 0.03, "{hr:?}");
        assert_eq!(hr.verdict, Verdict::NotDetermined);
        let svr = p.parameter(Axis::Svr).unwrap();
        assert_eq!(svr.verdict, Verdict::Determined);
        assert!(svr.covers(1.2) && !svr.covers(1.3));
        assert!(p.trade_offs.is_empty(), "independent samples: {:?}", p.trade_offs);
    }

    #[test]
    fn correlated_parameters_are_named_as_a_trade_off() {
        let space = ParameterSpace::thesis();
        let mut rng = SplitMix64::new(3);
        let samples: Vec<[f64; 6]> = (0..2000)
            .map(|_| {
                let z = rng.uniform();
                let e = rng.uniform();
                // CVP up, SVR down: what the same mean pressure allows.
                [70.0, 8000.0, 80.0, 0.45, 30.0 * z, 2.0 - 1.5 * z + 0.1 * e]
            })
            .collect();
        let p = Posterior::summarize(&samples, &[Axis::Cvp, Axis::Svr], &space).unwrap();
        assert_eq!(p.trade_offs.len(), 1);
        assert!(p.trade_offs[0].correlation < -0.9, "{:?}", p.trade_offs);
        assert!(Posterior::summarize(&samples[..1], &[Axis::Cvp], &space).is_none());
    }
}
