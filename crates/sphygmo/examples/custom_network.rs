//! A network of one's own: a description written as TOML (here the repository's minimal Y bifurcation, a heart
//! feeding one aorta that splits into two branches), changed in code, validated, and run with a probe of one's own.
//! Every field of a description is validated: an unphysical value is an error naming the element and field.
//! `sphygmo network export` prints the standard case as TOML to start from.
//!
//! `cargo run --release -p sphygmo --example custom_network`

use sphygmo::{Network, Simulation};

const Y_BIFURCATION: &str = include_str!("../../../tests/networks/y-bifurcation.toml");

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let network = Network::from_toml(Y_BIFURCATION)?;

    // Stiffen the right branch fourfold (its wave speed doubles) and see the pressure there change.
    let mut description = network.description().clone();
    let right = description.segments.iter_mut().find(|s| s.name == "right branch").expect("in the file");
    right.young_modulus_dyn_cm2 = right.young_modulus_dyn_cm2.map(|e| 4.0 * e);
    let stiffened = Network::new(description)?;

    // An unphysical edit is refused with the element and field named, before anything runs.
    let mut broken = network.description().clone();
    broken.segments[0].length_cm = -1.0;
    if let Err(e) = Network::new(broken) {
        println!("refused as expected: {e}");
    }

    for (label, net) in [("as written", &network), ("right branch stiffened", &stiffened)] {
        let end_of_right = net.probe_at(3, 1.0)?;
        let result = Simulation::builder(net).probe(end_of_right).build()?.run()?;
        println!("{label}: CO {:.2} L/min", result.summary.cardiac_output_l_min);
        for (name, site) in &result.summary.sites {
            println!("  {name:<16} {:.1}/{:.1} mmHg", site.systolic_mmhg, site.diastolic_mmhg);
        }
    }
    Ok(())
}
