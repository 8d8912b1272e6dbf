//! `sphygmo network …`: show, flows, check and export network descriptions.

use anyhow::{Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use sphygmo::network::{self, Network, NetworkError, STANDARD_CASE_TOML};
use sphygmo::units::{cgs_to_ml_per_mmhg, cgs_to_pru, ml_s_to_l_min};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Subcommand)]
pub enum NetworkCommand {
    /// Print a table of the segments with their derived quantities: simulated length (cm), nodes, dx (cm),
    /// areas (cm²), Young's modulus (10⁶ dyn/cm²), wall thickness (mm), wave speed c0 (cm/s), mean inflow and
    /// leakage (ml/s), and the terminal windkessels' Z0 and Rs (PRU) and Cs (ml/mmHg).
    Show(NetworkArg),
    /// Print the mean flow entering each segment at the reference state (ml/s), from Murray's law (Section 3.1.4).
    Flows {
        #[command(flatten)]
        network: NetworkArg,
        /// table: aligned for reading; csv: header `element,name,q_ml_s`, flow in ml/s with two decimals.
        #[arg(long, value_enum, default_value_t = Format::Table)]
        format: Format,
    },
    /// Validate a description: print every problem found, exit 1 if there is any.
    Check {
        /// The network description (TOML).
        file: PathBuf,
    },
    /// Print the embedded standard case (TOML), to copy and edit.
    Export,
}

#[derive(Args)]
pub struct NetworkArg {
    /// Network description (TOML); the embedded 28-segment standard case if omitted.
    #[arg(long, value_name = "FILE")]
    pub network: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Format {
    Table,
    Csv,
}

/// Read and validate a description file, with the file named in every error.
pub fn load_network(path: &Path) -> Result<Network> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let description =
        network::parse_toml_bytes(&bytes).with_context(|| format!("{} is not a valid description", path.display()))?;
    Network::new(description).with_context(|| format!("{} is not a valid network", path.display()))
}

impl NetworkArg {
    pub fn load(&self) -> Result<Network> {
        match &self.network {
            Some(path) => load_network(path),
            None => Ok(network::standard_case()),
        }
    }
}

pub fn run(cmd: NetworkCommand) -> Result<ExitCode> {
    match cmd {
        NetworkCommand::Show(arg) => {
            print!("{}", show_table(&arg.load()?));
            Ok(ExitCode::SUCCESS)
        }
        NetworkCommand::Flows { network, format } => {
            print!("{}", flows_table(&network.load()?, format));
            Ok(ExitCode::SUCCESS)
        }
        NetworkCommand::Check { file } => check(&file),
        NetworkCommand::Export => {
            print!("{STANDARD_CASE_TOML}");
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn check(path: &Path) -> Result<ExitCode> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let result = network::parse_toml_bytes(&bytes).and_then(Network::new);
    match result {
        Ok(net) => {
            println!(
                "{}: valid: {} segments, {} junctions, {} terminals, {} nodes",
                path.display(),
                net.segments().len(),
                net.junctions().len(),
                net.terminals().len(),
                net.node_count()
            );
            Ok(ExitCode::SUCCESS)
        }
        Err(NetworkError::Parse(msg)) => {
            println!("{}: parse error: {msg}", path.display());
            Ok(ExitCode::FAILURE)
        }
        Err(e) => {
            println!("{}: {e}", path.display());
            Ok(ExitCode::FAILURE)
        }
    }
}

fn flows_table(net: &Network, format: Format) -> String {
    let mut out = String::new();
    match format {
        Format::Csv => {
            out.push_str("element,name,q_ml_s\n");
            for (s, seg) in net.segments().iter().enumerate() {
                let name = if seg.name.contains([',', '"']) {
                    format!("\"{}\"", seg.name.replace('"', "\"\""))
                } else {
                    seg.name.clone()
                };
                out.push_str(&format!("{},{},{:.2}\n", seg.id, name, net.inflow_ml_s(s)));
            }
        }
        Format::Table => {
            out.push_str(&format!("{:>7}  {:<24} {:>10}\n", "element", "name", "Q (ml/s)"));
            for (s, seg) in net.segments().iter().enumerate() {
                out.push_str(&format!("{:>7}  {:<24} {:>10.2}\n", seg.id, seg.name, net.inflow_ml_s(s)));
            }
            out.push_str(&format!(
                "cardiac output at the reference state: {:.2} ml/s = {:.2} L/min\n",
                net.total_flow_ml_s(),
                ml_s_to_l_min(net.total_flow_ml_s())
            ));
        }
    }
    out
}

fn show_table(net: &Network) -> String {
    let d = net.description();
    let mut out = format!(
        "{}\nreference pressure {} mmHg, venous pressure {} mmHg; blood ρ = {} g/cm³, μ = {} P\n\n",
        d.name,
        d.reference.pressure_mmhg,
        d.reference.venous_pressure_mmhg,
        d.blood.density_g_cm3,
        d.blood.viscosity_poise
    );
    out.push_str(&format!(
        "{:>3} {:<22} {:>3} {:>6} {:>5} {:>5} {:>6} {:>6} {:>5} {:>5} {:>6} {:>6} {:>7} {:>7} {:>7} {:>7} {:>7}\n",
        "id",
        "name",
        "×",
        "L cm",
        "nodes",
        "dx cm",
        "A0p cm²",
        "A0d cm²",
        "E 1e6",
        "h mm",
        "c0p",
        "c0d",
        "Q ml/s",
        "leak",
        "Z0 PRU",
        "Rs PRU",
        "Cs ml/mmHg"
    ));
    for (s, seg) in net.segments().iter().enumerate() {
        let g = &net.geometry()[s];
        let n = g.nodes();
        let e = seg.young_modulus_dyn_cm2.map_or("-".to_string(), |e| format!("{:.1}", e / 1e6));
        let (z0, rs, cs) = match net.terminal_of(s) {
            Some(t) => {
                let t = &net.terminals()[t];
                (
                    format!("{:.4}", cgs_to_pru(t.z0_cgs)),
                    format!("{:.3}", cgs_to_pru(t.resistance_cgs)),
                    format!("{:.4}", cgs_to_ml_per_mmhg(t.compliance_cgs)),
                )
            }
            None => ("-".into(), "-".into(), "-".into()),
        };
        out.push_str(&format!(
            "{:>3} {:<22} {:>3} {:>6.2} {:>5} {:>5.3} {:>6.3} {:>6.3} {:>5} {:>5.2} {:>6.1} {:>6.1} {:>7.2} {:>7.3} {:>7} {:>7} {:>7}\n",
            seg.id,
            truncate(&seg.name, 22),
            net.multiplicity(s),
            g.length_cm,
            n,
            g.dx_cm,
            g.area0_cm2[0],
            g.area0_cm2[n - 1],
            e,
            g.thickness_cm[0] * 10.0,
            g.c0_cm_s[0],
            g.c0_cm_s[n - 1],
            g.murray_flow_ml_s[0],
            g.murray_flow_ml_s[0] - g.murray_flow_ml_s[n - 1],
            z0,
            rs,
            cs
        ));
    }
    out.push_str(&format!(
        "\n× = anatomical copies the segment stands for (mirrored pairs); leak = flow lost to side branches along it.\n\
         {} segments, {} junctions, {} terminals, {} nodes\n\
         cardiac output at the reference state: {:.2} ml/s = {:.2} L/min\n\
         peripheral resistance (P0 − Pv)/Q: {}\n\
         arterial compliance: tree {:.3} + terminals {:.3} = {:.3} ml/mmHg\n",
        net.segments().len(),
        net.junctions().len(),
        net.terminals().len(),
        net.node_count(),
        net.total_flow_ml_s(),
        ml_s_to_l_min(net.total_flow_ml_s()),
        {
            let r = cgs_to_pru(net.peripheral_resistance_cgs());
            // A network without a driving pressure (openBF's Pext = Pout) has no such resistance.
            if r.is_finite() {
                format!("{r:.3} PRU")
            } else {
                "not defined (the reference and venous pressures are equal)".to_string()
            }
        },
        cgs_to_ml_per_mmhg(net.tree_compliance_cgs()),
        cgs_to_ml_per_mmhg(net.terminal_compliance_cgs()),
        cgs_to_ml_per_mmhg(net.total_arterial_compliance_cgs()),
    ));
    out
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        s.chars().take(n - 1).collect::<String>() + "…"
    }
}
