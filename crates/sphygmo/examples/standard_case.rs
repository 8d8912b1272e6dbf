//! The thesis's 28-segment standard case run to its periodic steady state with the default physics (Zielke
//! friction, viscoelastic walls), and what a physiologist reads off it.
//!
//! `cargo run --release -p sphygmo --example standard_case`

use sphygmo::{Network, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let network = Network::standard();
    let result = Simulation::builder(&network).build()?.run()?;
    let s = &result.summary;
    println!(
        "{} after {} beats ({} steps, {:.2} s): HR {:.0} bpm, CO {:.2} L/min, SV {:.1} ml, EF {:.2}",
        if s.converged { "steady" } else { "NOT steady" },
        s.beats,
        s.steps,
        s.wall_seconds,
        s.heart_rate_bpm,
        s.cardiac_output_l_min,
        s.stroke_volume_ml,
        s.ejection_fraction.unwrap_or(f64::NAN)
    );
    println!("{:<12} {:>8} {:>8} {:>8}  (mmHg)", "site", "sys", "dia", "mean");
    for (name, site) in &s.sites {
        println!("{name:<12} {:>8.1} {:>8.1} {:>8.1}", site.systolic_mmhg, site.diastolic_mmhg, site.mean_mmhg);
    }
    // The whole result serializes: the summary as `sphygmo simulate` writes it, and every waveform.
    let json = serde_json::to_string(&result)?;
    println!("serialized result: {} kB of JSON", json.len() / 1000);
    Ok(())
}
