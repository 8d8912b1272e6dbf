//! `sphygmo import openbf`: convert an openBF configuration (YAML, SI) and its inlet file into a sphygmo network
//! description (TOML), printed or written atomically. The conversion itself is [`sphygmo::import::openbf`].

use crate::output::{check_file_target, write_atomic};
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use sphygmo::import::openbf::{self, Imported};
use sphygmo::network::Network;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Subcommand)]
pub enum ImportCommand {
    /// An openBF configuration (YAML, SI units) with its inlet file (t s, Q m³/s).
    Openbf(OpenbfArgs),
}

#[derive(Args)]
pub struct OpenbfArgs {
    /// The openBF configuration.
    pub file: PathBuf,
    /// The inlet file; by default the configuration's `inlet_file` (or `<project_name>_inlet.dat`) beside it.
    #[arg(long, value_name = "FILE")]
    pub inlet: Option<PathBuf>,
    /// Write the description here instead of printing it.
    #[arg(long, value_name = "FILE.toml")]
    pub out: Option<PathBuf>,
}

/// Read, convert and validate an openBF configuration and its inlet file, naming the file in every error.
pub fn load_openbf(file: &Path, inlet: Option<&Path>) -> Result<(Imported, Network)> {
    let yaml = std::fs::read_to_string(file).with_context(|| format!("cannot read {}", file.display()))?;
    let inlet_path = match inlet {
        Some(p) => p.to_path_buf(),
        None => {
            let name = openbf::inlet_file_name(&yaml).with_context(|| format!("{}", file.display()))?;
            file.parent().unwrap_or(Path::new(".")).join(name)
        }
    };
    let inlet_text = std::fs::read_to_string(&inlet_path).with_context(|| {
        format!("cannot read the inlet file {} (give another with --inlet FILE)", inlet_path.display())
    })?;
    let samples = openbf::parse_inlet(&inlet_text).with_context(|| format!("{}", inlet_path.display()))?;
    let imported = openbf::import(&yaml, &samples).with_context(|| format!("{}", file.display()))?;
    let network = Network::new(imported.description.clone())
        .with_context(|| format!("{} converts to an invalid network", file.display()))?;
    Ok((imported, network))
}

pub fn run(cmd: ImportCommand) -> Result<ExitCode> {
    match cmd {
        ImportCommand::Openbf(args) => {
            if let Some(path) = &args.out {
                // A description is TOML: the extension keeps the output off the YAML and inlet files it is made from.
                if path.extension().is_none_or(|e| !e.eq_ignore_ascii_case("toml")) {
                    anyhow::bail!("--out {} must name a .toml file (the description is TOML)", path.display());
                }
                let mut inputs = vec![args.file.as_path()];
                inputs.extend(args.inlet.as_deref());
                check_file_target(path, "--out", &inputs)?;
            }
            let (imported, _) = load_openbf(&args.file, args.inlet.as_deref())?;
            let s = &imported.solver;
            let header = format!(
                "# Imported from the openBF configuration {} by `sphygmo import openbf`.\n\
                 # openBF solver settings (not part of the description): Ccfl = {}, cycles = {}, \
                 convergence_tolerance = {}.\n",
                args.file.display(),
                s.cfl,
                s.cycles,
                s.convergence_tolerance
            );
            let body = toml::to_string(&imported.description).context("cannot write the description as TOML")?;
            let text = header + &body;
            match &args.out {
                Some(path) => {
                    write_atomic(path, text.as_bytes())?;
                    println!("wrote {}", path.display());
                }
                None => print!("{text}"),
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
