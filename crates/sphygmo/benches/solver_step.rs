//! Criterion benchmark of one solver step on the 28-segment standard case (497 nodes), for each combination of
//! friction and wall law with recursive memory, from a state one beat into the run. `cargo bench -p sphygmo`.

use criterion::{criterion_group, criterion_main, Criterion};
use sphygmo::kernels::creep::CreepParameters;
use sphygmo::network::standard_case;
use sphygmo::solver::{Friction, Model, Parameters, Solver, SolverOptions, Wall};
use std::hint::black_box;

fn simulation(friction: Friction, wall: Wall) -> Solver {
    let net = standard_case();
    let params = Parameters::nominal(&net);
    let mut sim = Solver::new(Model::new(&net, &params, SolverOptions { friction, wall, ..Default::default() }));
    // Into systole of the second beat, where every mechanism is active.
    while sim.state().t < 0.95 {
        sim.step().expect("the standard case runs");
    }
    sim
}

fn bench_step(c: &mut Criterion) {
    let creep = Wall::Viscoelastic(CreepParameters::thesis());
    for (name, friction, wall) in [
        ("poiseuille+elastic", Friction::Poiseuille, Wall::Elastic),
        ("zielke+elastic", Friction::Zielke, Wall::Elastic),
        ("zielke+viscoelastic", Friction::Zielke, creep),
    ] {
        let mut sim = simulation(friction, wall);
        c.bench_function(&format!("step/{name}"), |b| b.iter(|| black_box(sim.step().expect("runs"))));
    }
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
