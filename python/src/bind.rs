//! Every call into the `sphygmo` crate, in plain Rust (no Python types): the binding's edge functions take and return
//! Rust values and [`Fail`]s, which `lib.rs` turns into numpy arrays, JSON text and exceptions. What the CLI does
//! around the same library calls (defaults, range checks, slicing a record to whole beats) is done here the same
//! way, so that Python and the CLI give the same numbers.

use serde_json::json;
use sphygmo::analysis::beats::{detect_beats, BeatOptions};
use sphygmo::analysis::features::{features_of_beats, FeatureOptions};
use sphygmo::analysis::impedance::input_impedance;
use sphygmo::analysis::pwv::pulse_wave_velocity;
use sphygmo::analysis::record::{check_pressure_mmhg, check_time};
use sphygmo::analysis::separation::{separate as li_separate, Separation, SeparationOptions};
use sphygmo::estimate::space::set_estimation_parameter;
use sphygmo::estimate::{Axis, SpaceError};
use sphygmo::kernels::creep::CreepParameters;
use sphygmo::network::Network;
use sphygmo::{ConfigError, Friction, Parameters, Recording, Simulation, Wall, PARAMETERS};
use std::path::Path;

/// Which exception of `sphygmo.errors` a failure raises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A description that does not parse or validate, or an import that cannot be converted (ValueError).
    Network,
    /// An unknown parameter or one outside its range (ValueError).
    Parameter,
    /// A run option, analysis option or argument that is not valid (ValueError).
    Config,
    /// A waveform that cannot be analysed (ValueError).
    Analysis,
    /// A run that diverged, did not reach its steady state, or gave an implausible result (RuntimeError).
    Solver,
    /// A library that cannot be read, built, resumed or merged (RuntimeError).
    Library,
    /// An estimate that cannot be made from this library and pulse (RuntimeError).
    Estimation,
}

impl Kind {
    pub fn class_name(self) -> &'static str {
        match self {
            Kind::Network => "NetworkError",
            Kind::Parameter => "ParameterError",
            Kind::Config => "ConfigError",
            Kind::Analysis => "AnalysisError",
            Kind::Solver => "SolverError",
            Kind::Library => "LibraryError",
            Kind::Estimation => "EstimationError",
        }
    }
}

/// A failure with the crate's message.
#[derive(Debug)]
pub struct Fail {
    pub kind: Kind,
    pub message: String,
}

pub fn fail(kind: Kind, message: impl Into<String>) -> Fail {
    Fail { kind, message: message.into() }
}

/// `kind` with the error's Display text, optionally after a context.
pub fn because(kind: Kind, context: &str) -> impl Fn(&dyn std::fmt::Display) -> Fail + '_ {
    move |e| fail(kind, if context.is_empty() { e.to_string() } else { format!("{context}: {e}") })
}

macro_rules! map_err {
    ($kind:expr, $ctx:expr) => {
        |e| $crate::bind::because($kind, $ctx)(&e)
    };
}
pub(crate) use map_err;

// ---------------------------------------------------------------------------------------------------------------
// Networks

pub fn standard() -> Network {
    sphygmo::network::standard_case()
}

pub fn from_toml(text: &str) -> Result<Network, Fail> {
    Network::from_toml(text).map_err(map_err!(Kind::Network, ""))
}

pub fn from_toml_bytes(bytes: &[u8]) -> Result<Network, Fail> {
    let d = sphygmo::network::parse_toml_bytes(bytes).map_err(map_err!(Kind::Network, ""))?;
    Network::new(d).map_err(map_err!(Kind::Network, ""))
}

pub fn from_json(text: &str) -> Result<Network, Fail> {
    let d: sphygmo::network::NetworkDescription =
        serde_json::from_str(text).map_err(map_err!(Kind::Network, "not a network description (JSON)"))?;
    Network::new(d).map_err(map_err!(Kind::Network, ""))
}

pub fn to_toml(net: &Network) -> Result<String, Fail> {
    toml::to_string(net.description()).map_err(map_err!(Kind::Network, "cannot write the description as TOML"))
}

pub fn to_json(net: &Network) -> String {
    serde_json::to_string(net.description()).expect("a description serializes")
}

/// As `sphygmo import openbf`: the configuration, its inlet file (by default the one it names, beside it).
pub fn from_openbf(path: &Path, inlet: Option<&Path>) -> Result<Network, Fail> {
    use sphygmo::import::openbf;
    let file = path.display().to_string();
    let yaml = std::fs::read_to_string(path).map_err(map_err!(Kind::Network, &format!("cannot read {file}")))?;
    let inlet_path = match inlet {
        Some(p) => p.to_path_buf(),
        None => {
            let name = openbf::inlet_file_name(&yaml).map_err(map_err!(Kind::Network, &file))?;
            path.parent().unwrap_or(Path::new(".")).join(name)
        }
    };
    let inlet_file = inlet_path.display().to_string();
    let text = std::fs::read_to_string(&inlet_path).map_err(map_err!(
        Kind::Network,
        &format!("cannot read the inlet file {inlet_file} (give another with inlet=)")
    ))?;
    openbf::parse_inlet(&text).map_err(map_err!(Kind::Network, &inlet_file))?;
    Network::from_openbf(&yaml, &text).map_err(map_err!(Kind::Network, &file))
}

pub fn parameter_table(net: &Network) -> Vec<(String, String, f64, f64, f64, String)> {
    let nominal = Parameters::nominal(net);
    PARAMETERS
        .iter()
        .map(|p| (p.name.into(), p.unit.into(), nominal.get(p.name).expect("listed"), p.min, p.max, p.meaning.into()))
        .collect()
}

// ---------------------------------------------------------------------------------------------------------------
// Simulation

/// What `Network.simulate` asks for, as Python gave it.
pub struct SimulationRequest {
    pub parameters: Vec<(String, f64)>,
    pub friction: Option<String>,
    pub wall: Option<String>,
    pub beats: usize,
    pub tolerance: f64,
    pub cfl: f64,
    pub reduced: bool,
    pub probes: Vec<(u32, f64)>,
    pub allow_unconverged: bool,
}

/// A run checked and built: everything that can be refused is refused here, before the GIL is released.
pub struct Prepared {
    simulation: Simulation,
    tolerance: f64,
    allow_unconverged: bool,
}

/// EDV (ml) of the reduced model when `edv` is not given (the CLI's default).
pub const DEFAULT_REDUCED_EDV_ML: f64 = 130.0;

/// Parameters by name, as `simulate --set` takes them, plus the estimation parameters mapped as the library maps
/// them ([`set_estimation_parameter`]): `svr` (PRU, absolute: svr_scale = svr / the network's peripheral
/// resistance) in either model and, in the reduced model only, `edv` (ml) and `cvp` (mmHg, the `pv` slot).
pub fn parameters(net: &Network, sets: &[(String, f64)], reduced: bool) -> Result<(Parameters, f64), Fail> {
    let mut params = Parameters::nominal(net);
    let mut edv = DEFAULT_REDUCED_EDV_ML;
    let mut seen: Vec<&str> = Vec::new();
    for (name, value) in sets {
        let name = name.as_str();
        if seen.contains(&name) {
            return Err(fail(Kind::Parameter, format!("parameter `{name}` is given twice")));
        }
        seen.push(name);
        let axis = match name {
            "edv" | "cvp" if !reduced => {
                return Err(fail(
                    Kind::Parameter,
                    format!("`{name}` is an estimation parameter of the reduced model; pass reduced=True"),
                ))
            }
            "edv" => Axis::Edv,
            "cvp" => Axis::Cvp,
            "svr" => Axis::Svr,
            _ => {
                params.set(name, *value).map_err(map_err!(Kind::Parameter, ""))?;
                continue;
            }
        };
        set_estimation_parameter(net, &mut params, &mut edv, axis, *value).map_err(|e| match e {
            SpaceError::Parameter { source, .. } => {
                fail(Kind::Parameter, format!("{name} = {value} {}: {source}", axis.unit()))
            }
            e => because(Kind::Parameter, name)(&e),
        })?;
    }
    if seen.contains(&"svr") && seen.contains(&"svr_scale") {
        return Err(fail(Kind::Parameter, "give svr (PRU) or svr_scale, not both"));
    }
    Ok((params, edv))
}

pub fn friction(name: Option<&str>) -> Result<Option<Friction>, Fail> {
    match name {
        None => Ok(None),
        Some("poiseuille") => Ok(Some(Friction::Poiseuille)),
        Some("zielke") => Ok(Some(Friction::Zielke)),
        Some(other) => Err(fail(Kind::Config, format!("friction must be \"poiseuille\" or \"zielke\", not {other:?}"))),
    }
}

pub fn wall(name: Option<&str>) -> Result<Option<Wall>, Fail> {
    match name {
        None => Ok(None),
        Some("elastic") => Ok(Some(Wall::Elastic)),
        Some("viscoelastic") => Ok(Some(Wall::Viscoelastic(CreepParameters::thesis()))),
        Some(other) => Err(fail(Kind::Config, format!("wall must be \"elastic\" or \"viscoelastic\", not {other:?}"))),
    }
}

fn config_error(e: ConfigError) -> Fail {
    match e {
        ConfigError::Parameter(p) => because(Kind::Parameter, "")(&p),
        e => because(Kind::Config, "")(&e),
    }
}

/// Check a request and build the simulation (the façade's builder checks every option).
pub fn prepare_simulation(net: &Network, r: &SimulationRequest) -> Result<Prepared, Fail> {
    let (params, edv) = parameters(net, &r.parameters, r.reduced)?;
    let mut builder = Simulation::builder(net).parameters(params).cfl(r.cfl).beats(r.beats).tolerance(r.tolerance);
    if let Some(f) = friction(r.friction.as_deref())? {
        builder = builder.friction(f);
    }
    if let Some(w) = wall(r.wall.as_deref())? {
        builder = builder.wall(w);
    }
    for &(id, fraction) in &r.probes {
        let probe =
            net.probe_at(id, fraction).map_err(|why| fail(Kind::Config, format!("probe ({id}, {fraction}): {why}")))?;
        builder = builder.probe(probe);
    }
    if r.reduced {
        builder = builder.reduced(edv);
    }
    let simulation = builder.build().map_err(config_error)?;
    Ok(Prepared { simulation, tolerance: r.tolerance, allow_unconverged: r.allow_unconverged })
}

/// A finished run: the summary as `summary.json` has it (as JSON text), and the recorded beat.
pub struct Finished {
    pub summary_json: String,
    pub recording: Recording,
}

/// Run a prepared simulation (no Python here: called with the GIL released).
pub fn run_simulation(p: Prepared) -> Result<Finished, Fail> {
    let result = p.simulation.run().map_err(map_err!(Kind::Solver, "the simulation stopped"))?;
    if !result.summary.converged && !p.allow_unconverged {
        return Err(fail(
            Kind::Solver,
            format!(
                "no periodic steady state after {} beats: the last beat-to-beat change of the root pressure was \
                 {:.3} % of pulse pressure, above tolerance {:.3} %. Raise beats, loosen tolerance, or pass \
                 allow_unconverged=True to keep this beat (marked as not converged)",
                result.summary.beats,
                100.0 * result.summary.last_beat_change,
                100.0 * p.tolerance
            ),
        ));
    }
    let summary_json = serde_json::to_string(&result.summary).expect("a summary serializes");
    Ok(Finished { summary_json, recording: result.recording })
}

// ---------------------------------------------------------------------------------------------------------------
// Analysis

/// Fewer samples than this cannot hold the filters' and beat detector's windows (the CLI's minimum).
const MIN_SAMPLES: usize = 16;
/// The longest path `pwv` accepts (cm), as the CLI.
const MAX_DISTANCE_CM: f64 = 500.0;

/// A time column (s) checked as the CLI checks one: (dt, t0).
pub fn sampling(t: &[f64]) -> Result<(f64, f64), Fail> {
    let s = check_time(t, MIN_SAMPLES).map_err(map_err!(Kind::Analysis, "time"))?;
    Ok((s.dt_s, s.t0_s))
}

/// The checks the CLI makes on a record before analysing it: enough samples, a sampling interval in seconds
/// within the analyses' limits, and equal lengths where two signals go together.
fn check_record(what: &str, signals: &[(&str, &[f64])], dt: f64) -> Result<(), Fail> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(fail(
            Kind::Analysis,
            format!("{what}: dt = {dt} s must be a positive sampling interval in seconds"),
        ));
    }
    if dt > sphygmo::analysis::record::MAX_STEP_S {
        return Err(fail(
            Kind::Analysis,
            format!(
                "{what}: dt = {dt} s is coarser than {} s (20 Hz): is it in seconds (not ms)?",
                sphygmo::analysis::record::MAX_STEP_S
            ),
        ));
    }
    let (first, n) = (signals[0].0, signals[0].1.len());
    for (name, x) in signals {
        if x.len() != n {
            return Err(fail(
                Kind::Analysis,
                format!("{what}: {first} and {name} have different lengths ({n} and {} samples)", x.len()),
            ));
        }
        if x.len() < MIN_SAMPLES {
            return Err(fail(
                Kind::Analysis,
                format!("{what}: {name} has {} samples, need at least {MIN_SAMPLES}", x.len()),
            ));
        }
        if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(fail(Kind::Analysis, format!("{what}: {name}: sample {i} is not a finite number ({v})")));
        }
    }
    Ok(())
}

fn check_mmhg(what: &str, name: &str, p: &[f64]) -> Result<(), Fail> {
    check_pressure_mmhg(name, p).map(|_| ()).map_err(map_err!(Kind::Analysis, what))
}

/// As `sphygmo analyze features --format json` (without the file's name): `{"beats": [...], "mean": {...}}`.
pub fn features(pressure: &[f64], dt: f64, mmhg: bool) -> Result<String, Fail> {
    check_record("features", &[("pressure", pressure)], dt)?;
    if mmhg {
        check_mmhg("features", "pressure", pressure)?;
    }
    let options = FeatureOptions::default();
    let beats = detect_beats(pressure, dt, &options.beats).map_err(map_err!(Kind::Analysis, "features"))?;
    let set = features_of_beats(pressure, dt, &beats, &options).map_err(map_err!(Kind::Analysis, "features"))?;
    let beats_json: Vec<serde_json::Value> =
        set.beats.iter().map(|b| serde_json::to_value(b).expect("serializes")).collect();
    Ok(json!({
        "beats": beats_json,
        "mean": set.mean,
        "heart_rate_bpm": beats.heart_rate_bpm(),
    })
    .to_string())
}

/// As `sphygmo analyze impedance`: over the whole beats of the record (onset of the first to onset of the last).
pub fn impedance(pressure: &[f64], flow: &[f64], dt: f64, harmonics: usize) -> Result<String, Fail> {
    check_record("impedance", &[("pressure", pressure), ("flow", flow)], dt)?;
    check_mmhg("impedance", "pressure", pressure)?;
    if harmonics == 0 || harmonics > 1000 {
        return Err(fail(Kind::Analysis, format!("impedance: harmonics must lie in 1..=1000, got {harmonics}")));
    }
    let beats = detect_beats(pressure, dt, &BeatOptions::default()).map_err(map_err!(Kind::Analysis, "impedance"))?;
    let std::ops::Range { start: i0, end: i1 } = beats.whole_beats(dt, pressure.len());
    let z = input_impedance(&pressure[i0..i1], &flow[i0..i1], dt, beats.count(), harmonics)
        .map_err(map_err!(Kind::Analysis, "impedance"))?;
    if z.harmonics.is_empty() {
        return Err(fail(Kind::Analysis, "impedance: no harmonic of the heart rate below the Nyquist frequency"));
    }
    Ok(json!({
        "fundamental_hz": z.fundamental_hz,
        "harmonics": z.harmonics,
        "beats": beats.count(),
        "heart_rate_bpm": beats.heart_rate_bpm(),
        "start_s": i0 as f64 * dt,
        "end_s": i1 as f64 * dt,
    })
    .to_string())
}

/// As `sphygmo analyze separate`: Li's forward and backward waves with Z0 from the early upstroke (or given).
pub fn separate(
    pressure: &[f64],
    flow: &[f64],
    dt: f64,
    z0: Option<f64>,
    upstroke_fraction: f64,
) -> Result<(String, Separation), Fail> {
    check_record("separate", &[("pressure", pressure), ("flow", flow)], dt)?;
    check_mmhg("separate", "pressure", pressure)?;
    let options = SeparationOptions { z0, upstroke_fraction, ..SeparationOptions::default() };
    let s = li_separate(pressure, flow, dt, &options).map_err(map_err!(Kind::Analysis, "separate"))?;
    let json = json!({
        "z0_pru": s.z0,
        "z0_per_beat_pru": s.z0_per_beat,
        "reflection_magnitude": s.reflection_magnitude,
        "reflection_per_beat": s.reflection_per_beat,
        "beats": s.beats.count(),
    })
    .to_string();
    Ok((json, s))
}

/// As `sphygmo analyze pwv`: foot-to-foot velocity over `distance_cm` from the proximal to the distal signal.
pub fn pwv(proximal: &[f64], distal: &[f64], dt: f64, distance_cm: f64) -> Result<String, Fail> {
    if !(distance_cm.is_finite() && distance_cm > 0.0 && distance_cm <= MAX_DISTANCE_CM) {
        return Err(fail(
            Kind::Analysis,
            format!(
                "pwv: distance_cm must be a path length > 0 cm and at most {MAX_DISTANCE_CM} cm (an arterial path), \
                 not {distance_cm} (is it in cm?)"
            ),
        ));
    }
    check_record("pwv", &[("proximal", proximal), ("distal", distal)], dt)?;
    let v = pulse_wave_velocity(proximal, distal, dt, distance_cm, &BeatOptions::default())
        .map_err(map_err!(Kind::Analysis, "pwv"))?;
    Ok(json!({
        "velocity_cm_s": v.velocity,
        "velocity_m_s": v.velocity / 100.0,
        "delay_s": v.transit.mean_s,
        "delay_sd_s": v.transit.sd_s,
        "delays_s": v.transit.delays_s,
        "proximal_feet_s": v.transit.proximal_feet_s,
    })
    .to_string())
}
