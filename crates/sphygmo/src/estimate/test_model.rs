//! A test model for the estimation that carries its own answer: pulse features that are quadratics of the
//! dimensionless point, with a full-rank Jacobian, and a library of them at random points. Shepard surrogates
//! reproduce quadratics exactly, so an inversion on this library must recover the point it is given; the tests of
//! the inversion and of the CLI use it in place of a week of simulations.

use super::library::{
    Library, LibraryFriction, LibraryHeader, LibraryMemory, LibraryPhysics, LibraryPoint, LibraryRun, LibraryWall,
    RunOutcome, SiteBeat,
};
use super::selftest::SplitMix64;
use super::{Axis, EstimationPoint, ParameterSpace, ScreeningCriteria};
use crate::analysis::features::{FeatureOptions, Features};

/// Radial-like features, quadratic in the dimensionless point x ∈ [0, 1]⁶ (HR, Elv,max, EDV, Ω, CVP, SVR).
pub fn quadratic_features(x: &[f64; 6]) -> Features {
    let systolic = 100.0 + 20.0 * x[2] + 5.0 * x[1] + 4.0 * x[4];
    let pulse_pressure = 40.0 + 15.0 * x[2] - 5.0 * x[5] + 8.0 * x[3] * x[1];
    Features {
        mean: 80.0 + 10.0 * x[5] + 5.0 * x[2] + 3.0 * x[0],
        systolic,
        diastolic: systolic - pulse_pressure,
        pulse_pressure,
        max_dpdt: 800.0 + 500.0 * x[1] + 100.0 * x[3],
        time_to_peak_s: 0.1 + 0.05 * x[3] + 0.01 * x[1],
        period_s: 0.5 + 0.5 * x[0] + 0.05 * x[0] * x[0],
        time_to_notch_s: Some(0.2 + 0.1 * x[3] + 0.05 * x[4]),
        inflection_time_s: Some(0.08 + 0.04 * x[3] + 0.02 * x[5]),
        augmentation_index: Some(0.1 + 0.2 * x[5] - 0.1 * x[0]),
    }
}

/// A library of `runs` points drawn uniformly (seed `seed`) in the thesis's space, each "run" carrying
/// [`quadratic_features`] at a site named "radial" (no waveform), under the standard case's header.
pub fn quadratic_library(runs: usize, seed: u64) -> Library {
    let net = crate::network::standard_case();
    let space = ParameterSpace::thesis();
    let mut rng = SplitMix64::new(seed);
    let xs: Vec<[f64; 6]> = (0..runs).map(|_| std::array::from_fn(|_| rng.uniform())).collect();
    let points: Vec<LibraryPoint> = xs
        .iter()
        .enumerate()
        .map(|(index, x)| LibraryPoint {
            index,
            point: EstimationPoint::from_array(std::array::from_fn(|k| {
                let (a, b) = space.range(Axis::ALL[k]);
                a + (b - a) * x[k]
            })),
        })
        .collect();
    let physics = LibraryPhysics {
        friction: LibraryFriction::Poiseuille,
        wall: LibraryWall::Elastic,
        memory: LibraryMemory::Recursive,
        cfl: 0.9,
        steady_tolerance: 1e-3,
        max_beats: 40,
        sample_interval_s: 1e-3,
    };
    let header = LibraryHeader::new(
        &net,
        physics,
        &space,
        4,
        ScreeningCriteria::default(),
        &FeatureOptions::default(),
        points.clone(),
    );
    let runs = points
        .iter()
        .zip(&xs)
        .map(|(p, x)| LibraryRun {
            index: p.index,
            point: p.point,
            outcome: RunOutcome::Ran {
                converged: true,
                beats: 5,
                last_change: 0.0,
                period_s: 1.0,
                sample_interval_s: 1e-3,
                sites: vec![SiteBeat {
                    site: "radial".into(),
                    pressure_mmhg: vec![],
                    velocity_cm_s: None,
                    features: Ok(quadratic_features(x)),
                }],
            },
            wall_s: 0.0,
            library: None,
        })
        .collect();
    Library::new(header, runs).expect("a consistent library")
}
