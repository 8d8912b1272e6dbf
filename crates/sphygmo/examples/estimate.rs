//! The estimation scheme of Chapter 4 in miniature, in memory: plan a library over a coarse grid of the thesis's
//! parameter space (screened in the reduced lumped model), run the reduced distributed model at every kept point
//! (in parallel), simulate a "patient" at a point the library does not hold, and estimate its six parameters from
//! its radial pulse alone, with the warnings that say how far to trust the estimate.
//!
//! Elastic walls and Poiseuille friction keep it to about a minute on two cores; `sphygmo library build` is the
//! same build on disk (resumable, sharded), with the default physics.
//!
//! `cargo run --release -p sphygmo --example estimate`

use rayon::prelude::*;
use sphygmo::estimate::inversion::{InversionOptions, THESIS_FEATURES};
use sphygmo::estimate::library::{plan, Library, LibraryPhysics};
use sphygmo::estimate::pulse::{estimate_from_pulse, PosteriorRequest, PulseRequest};
use sphygmo::estimate::shepard::ShepardOptions;
use sphygmo::estimate::{Axis, ParameterSpace, ScreeningCriteria};
use sphygmo::solver::SolverOptions;
use sphygmo::{Friction, Network, Simulation, Wall};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let network = Network::standard();
    let options = SolverOptions { friction: Friction::Poiseuille, wall: Wall::Elastic, ..SolverOptions::default() };
    let physics = LibraryPhysics::from_options(&options)?;
    let grid = ParameterSpace::thesis().grid(3)?;
    let header = plan(&network, physics, &grid, ScreeningCriteria::default())?;
    println!("{} grid points screened, {} physiological: running them", grid.len(), header.points.len());
    let runs: Vec<_> = header.points.par_iter().map(|&p| header.run(&network, p)).collect();
    let library = Library::new(header, runs)?;

    // The "patient": the reduced model at a point between the grid's nodes.
    let truth = [("hr", 80.0), ("elv_max", 5.0), ("omega", 42.0), ("cvp", 6.0), ("svr", 1.1)];
    let mut patient = Simulation::builder(&network).friction(Friction::Poiseuille).wall(Wall::Elastic).reduced(80.0);
    let mut parameters = sphygmo::Parameters::nominal(&network);
    let mut edv_ml = 80.0;
    for (name, value) in truth {
        let axis = Axis::from_short_name(name).expect("an estimation parameter");
        sphygmo::estimate::space::set_estimation_parameter(
            &network,
            &mut parameters,
            &mut edv_ml,
            axis,
            axis.from_clinical(value),
        )?;
    }
    patient = patient.parameters(parameters);
    let measured = patient.build()?.run()?;
    let radial = measured.recording.trace("radial").expect("a site of the standard case");
    let dt = measured.recording.time_s[1] - measured.recording.time_s[0];
    // Three periods of the steady beat, as a monitor would record them.
    let pulse: Vec<f64> = radial.pressure_mmhg.iter().cycle().take(3 * radial.pressure_mmhg.len()).copied().collect();

    let request = PulseRequest {
        site: "radial".into(),
        features: THESIS_FEATURES.to_vec(),
        fixed: [None, None, None, None, Some(6.0), None], // CVP known, as in the thesis
        scaling: None,
        shepard: ShepardOptions::default(),
        inversion: InversionOptions::default(),
        posterior: Some(PosteriorRequest::default()),
        hr_from_period: true,
    };
    let result = estimate_from_pulse(&library, &pulse, dt, &request)?;
    println!("{:<10} {:>10} {:>10} {:>23}  unit", "parameter", "true", "estimate", "90 % credible interval");
    let true_values = [80.0, 5.0, 80.0, 42.0, 6.0, 1.1];
    for (axis, truth) in Axis::ALL.iter().zip(true_values) {
        let estimate = axis.to_clinical(result.point.get(*axis));
        let interval = match result.posterior.as_ref().and_then(|p| p.parameter(*axis)) {
            Some(q) => format!("{:.3} – {:.3}", axis.to_clinical(q.lo90), axis.to_clinical(q.hi90)),
            None => "(fixed)".to_string(),
        };
        println!("{:<10} {truth:>10.3} {estimate:>10.3} {interval:>23}  {}", axis.short_name(), axis.clinical_unit());
    }
    println!("misfit (5.1) {:.3e} from {} library runs", result.estimate.misfit, result.library_runs);
    for w in &result.warnings {
        println!("warning ({}): {}", w.kind, w.message);
    }
    Ok(())
}
