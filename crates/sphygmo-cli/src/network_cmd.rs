//! `sphygmo network …`: show, flows, check and export network descriptions.

use crate::file_args::NetworkFileArg;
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
    /// leakage (ml/s), and the terminal windkessels' Z0 and Rs (PRU) and Cs (ml/mmHg); then the lesions (segment,
    /// kind, centre and length in cm, degree in %, the parts a stenosis splits its segment into).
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
        #[command(flatten)]
        file: NetworkFileArg,
    },
    /// Print the embedded standard case (TOML), to copy and edit.
    Export,
    /// The viscoelastic wall's frequency response (2.2.27)–(2.2.30), from its exact complex creep compliance: per
    /// frequency (Hz), the dynamic modulus over the static one and its phase (degrees), the modulus over Table
    /// 3.1's E and the linear phase speed over c0 under each reading of (2.2.33)–(2.2.34) (`--creep-reference`),
    /// and the amplitude left after one wavelength; with measured values to compare (Bergel 1961, Imura 1990).
    Wall {
        /// Creep amplitude a (Table 4.1, parameter 12; 0–1, default the thesis's 0.3).
        #[arg(long, default_value_t = 0.3, value_name = "A")]
        creep_amplitude: f64,
        /// Also draw the modulus ratio and phase against frequency (PNG and SVG) into this folder.
        #[arg(long, value_name = "DIR")]
        plot: Option<PathBuf>,
    },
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
        NetworkCommand::Check { file } => check(file.path()?),
        NetworkCommand::Export => {
            print!("{STANDARD_CASE_TOML}");
            Ok(ExitCode::SUCCESS)
        }
        NetworkCommand::Wall { creep_amplitude, plot } => wall_response(creep_amplitude, plot.as_deref()),
    }
}

/// Frequencies of the wall table (Hz): the heart rate's harmonics' range and the limits.
const WALL_FREQUENCIES_HZ: [f64; 12] = [0.1, 0.5, 1.2, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 1000.0];

fn wall_response(a: f64, plot: Option<&Path>) -> Result<ExitCode> {
    use sphygmo::kernels::creep::CreepParameters;
    if !(0.0..=1.0).contains(&a) {
        anyhow::bail!("--creep-amplitude must lie in 0–1 (Table 4.1's range), got {a}");
    }
    let thesis = CreepParameters::thesis();
    let creep = CreepParameters::new(a, thesis.tau1_s, thesis.tau2_s)?;
    let j = creep.total_creep();
    // Linear waves without friction: k = (ω/c0)·√(C(ω)/C_ref), C(ω) ∝ 1 + Ĵ(ω); C_ref = the static compliance
    // (1 + J∞) under the static reading, the instantaneous one (1) under the other.
    let speed = |f: f64, reference: f64| -> (f64, f64) {
        let z = (creep.complex_compliance(2.0 * std::f64::consts::PI * f) / reference).sqrt();
        (1.0 / z.re, (-2.0 * std::f64::consts::PI * z.im.abs() / z.re).exp())
    };
    println!(
        "viscoelastic wall: a = {a}, tau1 = {:.2} ms, tau2 = {} s, J_inf = a ln(tau2/tau1) = {j:.4}, creep factor 1 + J_inf = {:.4}",
        1e3 * creep.tau1_s,
        creep.tau2_s,
        1.0 + j
    );
    println!(
        "{:>8} {:>12} {:>10} | {:>14} {:>12} | {:>14} {:>12} {:>14}",
        "f_hz", "E/E_static", "phase_deg", "static:E/E_tab", "c/c0", "instant:E/E_tab", "c/c0", "amp_per_wave"
    );
    let mut rows = Vec::new();
    for f in WALL_FREQUENCIES_HZ {
        let (ratio, phase) = creep.dynamic_modulus(f);
        let (c_static, amp) = speed(f, 1.0 + j);
        let (c_inst, _) = speed(f, 1.0);
        println!(
            "{f:>8} {ratio:>12.4} {:>10.2} | {ratio:>14.4} {c_static:>12.4} | {:>15.4} {c_inst:>12.4} {amp:>14.3}",
            phase.to_degrees(),
            ratio / (1.0 + j)
        );
        rows.push((f, ratio, phase.to_degrees()));
    }
    println!(
        "measured: Bergel 1961 (dog arteries in vitro, 2-20 Hz): E_dyn/E_stat about 1.1-1.5, rising little above \
         2 Hz, the diameter lagging pressure by a small phase; Imura et al. 1990 (human abdominal aorta in vivo, \
         1.2 Hz): phase lag 6.7 +/- 2.1 degrees. Static reading: Table 3.1's E is E_static; instantaneous reading: \
         Table 3.1's E is the 1000 Hz modulus (the thesis's total compliance 0.002 cm5/dyn)"
    );
    if let Some(dir) = plot {
        use crate::plot::{line_plot, Panel, Series};
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let f: Vec<f64> = (0..=60).map(|k| 10f64.powf(-1.0 + 4.0 * k as f64 / 60.0)).collect();
        let (ratio, phase): (Vec<f64>, Vec<f64>) = f
            .iter()
            .map(|&x| {
                let (r, p) = creep.dynamic_modulus(x);
                (r, p.to_degrees())
            })
            .unzip();
        let log_f: Vec<f64> = f.iter().map(|x| x.log10()).collect();
        let written = line_plot(
            &dir.join("wall_modulus"),
            &format!("viscoelastic wall (a = {a}): dynamic modulus against frequency"),
            "log10 frequency (Hz)",
            &[
                Panel::new(
                    "E*/E_static",
                    vec![
                        Series::line("model", log_f.clone(), ratio),
                        Series::with_markers(
                            "Bergel 1961 range (1.1, 1.5 at 2-20 Hz)",
                            vec![2f64.log10(), 20f64.log10(), 2f64.log10(), 20f64.log10()],
                            vec![1.1, 1.1, 1.5, 1.5],
                        ),
                    ],
                ),
                Panel::new(
                    "phase (degrees)",
                    vec![
                        Series::line("model", log_f.clone(), phase),
                        Series::with_markers(
                            "Imura 1990, 1.2 Hz (6.7 +/- 2.1)",
                            vec![1.2f64.log10(); 3],
                            vec![4.6, 6.7, 8.8],
                        ),
                    ],
                ),
            ],
        )?;
        println!("wrote {} and {}", written[0].display(), written[1].display());
    }
    Ok(ExitCode::SUCCESS)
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
        "{:>3} {:<22} {:>3} {:>6} {:>5} {:>7} {:>8} {:>8} {:>13} {:>6} {:>8} {:>8} {:>9} {:>9} {:>8} {:>8} {:>10}\n",
        "id",
        "name",
        "×",
        "L (cm)",
        "nodes",
        "dx (cm)",
        "A0 prox",
        "A0 dist",
        "E",
        "h",
        "c0 prox",
        "c0 dist",
        "Q in",
        "leakage",
        "Z0",
        "Rs",
        "Cs"
    ));
    out.push_str(&format!(
        "{:>3} {:<22} {:>3} {:>6} {:>5} {:>7} {:>8} {:>8} {:>13} {:>6} {:>8} {:>8} {:>9} {:>9} {:>8} {:>8} {:>10}\n",
        "",
        "",
        "",
        "",
        "",
        "",
        "(cm²)",
        "(cm²)",
        "(10⁶ dyn/cm²)",
        "(mm)",
        "(cm/s)",
        "(cm/s)",
        "(ml/s)",
        "(ml/s)",
        "(PRU)",
        "(PRU)",
        "(ml/mmHg)"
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
            "{:>3} {:<22} {:>3} {:>6.2} {:>5} {:>7.3} {:>8.3} {:>8.3} {:>13} {:>6.2} {:>8.1} {:>8.1} {:>9.2} {:>9.3} {:>8} {:>8} {:>10}\n",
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
    out.push_str(&lesion_table(net));
    out.push_str(&format!(
        "\n× = anatomical copies the segment stands for (mirrored pairs); prox/dist = at the proximal/distal end; E = \
         Young's modulus; h = wall thickness; c0 = wave speed at the reference pressure; Q in = mean flow entering \
         the segment (Murray's law); leakage = mean flow lost to side branches along it; Z0, Rs, Cs = the terminal \
         windkessel's characteristic impedance, resistance and compliance.\n\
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

/// The lesions as the user wrote them (empty without any): segment, kind, centre and length (cm), degree (%), and
/// the parts a stenosis splits its segment into.
fn lesion_table(net: &Network) -> String {
    let source = net.source_description();
    if source.segments.iter().all(|s| s.lesions.is_empty()) {
        return String::new();
    }
    let mut out = format!(
        "\nlesions (a stenosis splits its segment; the parts are listed above):\n{:>3} {:<22} {:<9} {:>9} {:>9} {:>24} {:>8}\n",
        "id", "segment", "kind", "centre cm", "length cm", "degree", "parts"
    );
    for seg in &source.segments {
        for l in &seg.lesions {
            let (kind, degree) = match l.kind {
                network::LesionKind::Stenosis => {
                    ("stenosis", format!("{} % area reduction", l.area_reduction_percent.unwrap_or(f64::NAN)))
                }
                network::LesionKind::Aneurysm => {
                    ("aneurysm", format!("+{} % area (peak)", l.dilation_percent.unwrap_or(f64::NAN)))
                }
            };
            let parts = match (l.kind, net.splits().iter().find(|s| s.id == seg.id)) {
                (network::LesionKind::Stenosis, Some(split)) => {
                    split.parts.iter().map(|p| p.id.to_string()).collect::<Vec<_>>().join("→")
                }
                _ => "-".to_string(),
            };
            out.push_str(&format!(
                "{:>3} {:<22} {:<9} {:>9.2} {:>9.2} {:>24} {:>8}\n",
                seg.id,
                truncate(&seg.name, 22),
                kind,
                l.center_cm,
                l.length_cm,
                degree,
                parts
            ));
        }
    }
    out
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        s.chars().take(n - 1).collect::<String>() + "…"
    }
}
