//! The library of runs of Section 4.4: the reduced distributed model (Section 4.3) run to its periodic steady state
//! at every point of the screened parameter space, one steady beat of pressure kept at each measurement site.
//!
//! **What a run is** ([`run_point`]): the point's six parameters mapped to the model by
//! [`super::model_parameters`] (HR, E_lv,max, Ω, CVP, SVR; EDV through [`Circulation::Reduced`]), the
//! distributed model with the library's physics ([`LibraryPhysics`]: friction, wall law, memory terms, CFL,
//! steady-state tolerance, beat limit), probes at the network's named sites (aortic root, carotid, brachial, radial,
//! femoral, tibial in the standard case). The last (steady) beat's pressure is kept in mmHg at every site, sampled
//! every `sample_interval_s`, with its features (Figure 4.1, [`periodic_features`] with the default
//! [`FeatureOptions`]: the same code and options the estimation applies to a measured pulse, so that the reading's
//! biases cancel), and the site's velocity beat (cm/s, cross-sectional mean; issue #16's velocity features: the
//! thesis did not use velocity for estimation, Section 4.5.1). A run that
//! diverges is a [`RunOutcome::Failed`] with its reason, not an error; one that does not reach the steady state
//! within the beat limit is kept with `converged: false` and left out of the surrogates.
//!
//! **Format** (the CLI writes it, this module defines and checks it; JSON, `format` = "sphygmo-library",
//! `version` = [`LIBRARY_VERSION`]): a header [`LibraryHeader`] (`library.json`: the network's name and content hash
//! ([`network_hash`]), the physics, the sites, the space's ranges, the screening that chose the points, the feature
//! options, and the points with their grid indices), and one [`LibraryRun`] per point (`runs/point-IIII.json`, IIII
//! its grid index). Files are written whole; a build that stops keeps the runs it finished, and a restart with the
//! same header skips them. The folder itself (locking, atomic writes, sharding, merging, the Parquet table) is the
//! `sphygmo-store` crate's.
//!
//! **Planning and running** are here so that every front end builds the same library: [`plan`] screens the space and
//! makes the header, [`LibraryHeader::run`] runs one of its points (what a worker calls).
//!
//! **Shards** ([`Shard`]): a library may be built in N parts, each in its own folder, whose header is the whole
//! library's with `shard` = K/N added; such a folder holds only its shard's points ([`LibraryHeader::holds`]:
//! every N-th, from position K−1). A whole library's header has no `shard` field, so it reads as before.
//!
//! **Versions.** Version 2 added the network's content hash. A version-1 header (no hash) is still read, so that
//! an existing library can be shown and estimated from (the CLI warns that only the network's name is checked), but
//! it cannot be resumed ([`LibraryHeader::compatible`] refuses it): a resume is exactly where an edited network of
//! the same name would mix two networks' runs, and there is no way to tell.
//! The velocity beat ([`SiteBeat::velocity_cm_s`]) is an optional field of the run files, not a new version: a
//! library built before it loads as before, without velocity, and only the velocity features refuse it
//! (`EstimationError::NoVelocityBeats`: rebuild it).
//!
//! **Run files that are not whole runs** (cut short, empty, garbage, or the run of another point or library) are
//! not an error: [`Library::from_run_files`] sets them aside as [`RejectedRun`]s, so that a build runs them again
//! and a reader knows how many runs it lacks ([`Library::completeness`]).
//!
//! The library never touches files: it (de)serializes and checks; the CLI reads and writes.

use super::space::{
    model_parameters, screen, Axis, EstimationPoint, Grid, ParameterSpace, ScreeningCriteria, SpaceError,
};
use crate::analysis::features::{periodic_features, FeatureOptions, Features};
use crate::kernels::creep::CreepParameters;
use crate::lumped::Circulation;
use crate::lumped::LumpedOptions;
use crate::network::Network;
use crate::solver::{Friction, MemoryKind, Model, Parameters, Probe, Solver, SolverOptions, Wall};
use serde::{Deserialize, Serialize};
use std::time::Instant;

pub const LIBRARY_FORMAT: &str = "sphygmo-library";
/// The format version written. 2: the header carries the network's content hash ([`network_hash`]).
pub const LIBRARY_VERSION: u32 = 2;
/// The oldest version read (for show and estimation only; see the module's notes on versions).
pub const OLDEST_READABLE_VERSION: u32 = 1;

/// The content hash of a network, as the header records it: `fnv1a64:` and 16 hex digits, the 64-bit FNV-1a hash
/// of the network's validated description re-serialized as compact JSON.
///
/// **Why the description re-serialized**, not the file's text: the TOML's comments, whitespace, key order and
/// number spelling (`1` or `1.0`, a field left at its default or written out) do not reach the description, so they
/// do not change the hash, while any number, name or option that does (including the heart, the loop and the sites,
/// which set the runs' base parameters and probes) does. The derived quantities alone would miss the heart and the
/// loop. The JSON is canonical for a given build of sphygmo: fields in declaration order, sequences in file order,
/// no maps, floats printed shortest-round-trip by `ryu` (deterministic, platform-independent). A new description
/// field that is serialized when absent would change every hash; the ones added so far are skipped when absent.
///
/// **Why FNV-1a 64**: defined by a few constants (so stable across Rust releases and platforms, unlike std's
/// `DefaultHasher`) and needing no dependency. It guards against accidents (an edited network resumed under the
/// same name), not against anyone forging a collision; 64 bits make an accidental collision negligible.
pub fn network_hash(network: &Network) -> String {
    // Serializing plain data with derived `Serialize` cannot fail (no maps with non-string keys, no custom code).
    let json = serde_json::to_string(network.description()).expect("a description serializes");
    format!("fnv1a64:{:016x}", fnv1a64(json.as_bytes()))
}

/// The 64-bit FNV-1a hash (Fowler, Noll, Vo; offset basis 0xcbf29ce484222325, prime 0x100000001b3).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3))
}

/// What is wrong with a library.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LibraryError {
    #[error("a library cannot use {what}: only poiseuille or zielke friction with an elastic or viscoelastic wall")]
    UnsupportedPhysics { what: String },
    #[error(
        "not a sphygmo library of a version this sphygmo reads ({OLDEST_READABLE_VERSION} to {LIBRARY_VERSION}): \
         format `{format}`, version {version}"
    )]
    Format { format: String, version: u32 },
    #[error("the header is of version {LIBRARY_VERSION} but has no `network_hash`")]
    MissingNetworkHash,
    #[error(
        "the library was built by an older sphygmo (format version {version}), which did not record the network's \
         content, so a build cannot tell whether this network is the one its runs were made with; build a new \
         library into another folder (this one can still be shown and estimated from)"
    )]
    Unhashed { version: u32 },
    #[error("the library was built on the network \"{existing}\", not \"{requested}\"")]
    NetworkName { existing: String, requested: String },
    #[error(
        "the library was built on another network named \"{name}\": its content differs (library {existing}, this \
         network {requested}); an edited network needs its own library"
    )]
    NetworkContent { name: String, existing: String, requested: String },
    #[error("the library was built with a different {field}: {existing} (this build: {requested})")]
    Mismatch { field: &'static str, existing: String, requested: String },
    #[error("run for grid point {index} is not one of the library's points (or its parameters differ)")]
    ForeignRun { index: usize },
    #[error("the library has no converged run with features at site `{site}`{known}")]
    NoRuns { site: String, known: String },
    #[error("shard `{text}` is not K/N with 1 <= K <= N: {why}")]
    Shard { text: String, why: String },
    #[error("the space cannot be screened: {0}")]
    Space(#[from] SpaceError),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LibraryFriction {
    Poiseuille,
    Zielke,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LibraryWall {
    Elastic,
    Viscoelastic,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", tag = "kind")]
pub enum LibraryMemory {
    Recursive,
    Direct { window_s: f64, stride: usize },
}

/// The physics and run control every run of a library shares.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LibraryPhysics {
    pub friction: LibraryFriction,
    pub wall: LibraryWall,
    pub memory: LibraryMemory,
    pub cfl: f64,
    /// RMS beat-to-beat change of the root pressure over pulse pressure that counts as steady.
    pub steady_tolerance: f64,
    pub max_beats: usize,
    pub sample_interval_s: f64,
}

impl LibraryPhysics {
    /// The physics of solver options (the circulation and baroreflex are the library's own: reduced, none).
    pub fn from_options(o: &SolverOptions) -> Result<LibraryPhysics, LibraryError> {
        let friction = match o.friction {
            Friction::Poiseuille => LibraryFriction::Poiseuille,
            Friction::Zielke => LibraryFriction::Zielke,
            Friction::Profile { gamma } => {
                return Err(LibraryError::UnsupportedPhysics { what: format!("profile friction (γ = {gamma})") })
            }
        };
        let wall = match o.wall {
            Wall::Elastic => LibraryWall::Elastic,
            Wall::Viscoelastic(c) if c == CreepParameters::thesis() => LibraryWall::Viscoelastic,
            Wall::Viscoelastic(_) => {
                return Err(LibraryError::UnsupportedPhysics {
                    what: "creep parameters other than the thesis's".into(),
                })
            }
            Wall::KelvinVoigt { .. } => {
                return Err(LibraryError::UnsupportedPhysics { what: "the Kelvin–Voigt wall".into() })
            }
        };
        // A library's header records the static reference only (the default; `--preset thesis` is not one).
        if matches!(o.wall, Wall::Viscoelastic(_)) && o.creep_reference != crate::solver::CreepReference::Static {
            return Err(LibraryError::UnsupportedPhysics {
                what: "the instantaneous creep reference (c0 as the wall's instantaneous modulus)".into(),
            });
        }
        let memory = match o.memory {
            MemoryKind::Recursive => LibraryMemory::Recursive,
            MemoryKind::Direct { window_s, stride } => LibraryMemory::Direct { window_s, stride },
        };
        Ok(LibraryPhysics {
            friction,
            wall,
            memory,
            cfl: o.cfl,
            steady_tolerance: o.steady_tolerance,
            max_beats: o.max_beats,
            sample_interval_s: o.sample_interval_s,
        })
    }

    /// Solver options for a run of the reduced model filled to `edv_ml`.
    pub fn solver_options(&self, edv_ml: f64) -> SolverOptions {
        SolverOptions {
            cfl: self.cfl,
            friction: match self.friction {
                LibraryFriction::Poiseuille => Friction::Poiseuille,
                LibraryFriction::Zielke => Friction::Zielke,
            },
            wall: match self.wall {
                LibraryWall::Elastic => Wall::Elastic,
                LibraryWall::Viscoelastic => Wall::Viscoelastic(CreepParameters::thesis()),
            },
            memory: match self.memory {
                LibraryMemory::Recursive => MemoryKind::Recursive,
                LibraryMemory::Direct { window_s, stride } => MemoryKind::Direct { window_s, stride },
            },
            min_beats: self.max_beats.min(3),
            max_beats: self.max_beats,
            steady_tolerance: self.steady_tolerance,
            sample_interval_s: self.sample_interval_s,
            circulation: Circulation::Reduced { edv_ml },
            baroreflex: None,
            ..SolverOptions::default()
        }
    }
}

/// A point of the library with its grid index.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LibraryPoint {
    pub index: usize,
    pub point: EstimationPoint,
}

/// One of N parts of a library, for builds spread over the jobs of a cluster (a Slurm array job, say): shard K of N
/// (1-based, written `K/N`) holds the header's points at positions K−1, K−1+N, K−1+2N, … of [`LibraryHeader::points`].
///
/// **Why strided**, not contiguous blocks: the points are in grid order, and the cost of a run follows the grid (a
/// slow heart rate means long beats and more steps per beat; the heart rate is the slowest-varying axis of the grid
/// index), so a block of consecutive points would give one shard all the slow runs. Taking every N-th point gives
/// each shard the same mix, and the shards' sizes differ by at most one point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Shard {
    /// K, from 1.
    pub index: usize,
    /// N.
    pub count: usize,
}

impl Shard {
    /// Shard `index` of `count`, checked: 1 <= index <= count.
    pub fn new(index: usize, count: usize) -> Result<Shard, LibraryError> {
        if index == 0 || count == 0 || index > count {
            return Err(LibraryError::Shard {
                text: format!("{index}/{count}"),
                why: "K counts from 1 and cannot exceed N".into(),
            });
        }
        Ok(Shard { index, count })
    }

    /// Whether the point at `position` of the header's point list is this shard's.
    pub fn holds(&self, position: usize) -> bool {
        // `max(1)` and `+ 1` rather than `- 1`: a shard read from a file is checked by
        // [`LibraryHeader::check_format`], but must not panic before it is.
        position % self.count.max(1) + 1 == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = LibraryError;

    /// `K/N`, e.g. `2/4` (spaces around the numbers allowed).
    fn from_str(text: &str) -> Result<Shard, LibraryError> {
        let bad = |why: &str| LibraryError::Shard { text: text.into(), why: why.into() };
        let (k, n) = text.split_once('/').ok_or_else(|| bad("no `/`"))?;
        let k: usize = k.trim().parse().map_err(|_| bad("K is not a whole number"))?;
        let n: usize = n.trim().parse().map_err(|_| bad("N is not a whole number"))?;
        Shard::new(k, n).map_err(|_| bad("K counts from 1 and cannot exceed N"))
    }
}

/// An axis's range, for the header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisRange {
    pub axis: String,
    pub min: f64,
    pub max: f64,
}

/// The feature options, for the header.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FeatureSettings {
    pub lowpass_hz: f64,
    pub notch_lowpass_hz: f64,
    pub notch_window: f64,
}

impl FeatureSettings {
    pub fn of(o: &FeatureOptions) -> FeatureSettings {
        FeatureSettings { lowpass_hz: o.lowpass_hz, notch_lowpass_hz: o.notch_lowpass_hz, notch_window: o.notch_window }
    }

    pub fn options(&self) -> FeatureOptions {
        FeatureOptions {
            lowpass_hz: self.lowpass_hz,
            notch_lowpass_hz: self.notch_lowpass_hz,
            notch_window: self.notch_window,
            ..FeatureOptions::default()
        }
    }
}

/// `library.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LibraryHeader {
    pub format: String,
    pub version: u32,
    /// The network's name (its `name` field).
    pub network: String,
    /// The network's content hash, [`network_hash`]; absent in version 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network_hash: Option<String>,
    pub physics: LibraryPhysics,
    pub sites: Vec<String>,
    /// The space's ranges, in [`Axis::ALL`] order and [`Axis::name`]'s units.
    pub ranges: Vec<AxisRange>,
    pub grid_points_per_axis: usize,
    pub map_range_mmhg: (f64, f64),
    pub co_range_ml_s: (f64, f64),
    pub features: FeatureSettings,
    /// Every point of the library, in grid order (a shard's header lists them all too).
    pub points: Vec<LibraryPoint>,
    /// The part of the library this folder holds ([`Shard`]); absent for a whole library, so that a whole
    /// library's header is as it was before shards existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// The other (non-estimated) parameters drawn for every run ([`OthersPerturbation`]); absent for a library on
    /// the network's nominal parameters, so that such a library's header is as it was before the option existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perturb_others: Option<OthersPerturbation>,
}

/// A library whose runs each draw the other parameters by [`super::holdout::perturb_others`] (issue #16): every
/// one of [`super::holdout::PERTURBED_PARAMETERS`] times a factor uniform in [1 − `fraction`, 1 + `fraction`],
/// from a stream seeded by `seed` and the point's grid index ([`super::holdout::stream_rng`], stream 0), so that a
/// resumed or sharded build makes the same runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OthersPerturbation {
    pub fraction: f64,
    pub seed: u64,
}

impl OthersPerturbation {
    /// The parameters of grid point `index`'s run: `nominal` perturbed.
    pub fn parameters(&self, nominal: &Parameters, index: usize) -> Parameters {
        super::holdout::perturb_others(
            nominal,
            self.fraction,
            &mut super::holdout::stream_rng(self.seed, index as u64, 0),
        )
    }
}

impl LibraryHeader {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        network: &Network,
        physics: LibraryPhysics,
        space: &ParameterSpace,
        grid_points_per_axis: usize,
        criteria: ScreeningCriteria,
        features: &FeatureOptions,
        points: Vec<LibraryPoint>,
    ) -> LibraryHeader {
        LibraryHeader {
            format: LIBRARY_FORMAT.into(),
            version: LIBRARY_VERSION,
            network: network.description().name.clone(),
            network_hash: Some(network_hash(network)),
            physics,
            sites: network.description().sites.iter().map(|s| s.name.clone()).collect(),
            ranges: Axis::ALL
                .iter()
                .map(|&a| AxisRange { axis: a.name().into(), min: space.range(a).0, max: space.range(a).1 })
                .collect(),
            grid_points_per_axis,
            map_range_mmhg: criteria.map_mmhg,
            co_range_ml_s: criteria.co_ml_s,
            features: FeatureSettings::of(features),
            points,
            shard: None,
            perturb_others: None,
        }
    }

    /// The same header with its runs' other parameters drawn by `perturbation` (`None`: the nominal ones).
    pub fn with_perturbation(self, perturbation: Option<OthersPerturbation>) -> LibraryHeader {
        LibraryHeader { perturb_others: perturbation, ..self }
    }

    /// The same header for shard `shard` of the library (`None`: the whole library).
    pub fn with_shard(&self, shard: Option<Shard>) -> LibraryHeader {
        LibraryHeader { shard, ..self.clone() }
    }

    /// Whether the point at `position` of [`LibraryHeader::points`] belongs in this folder: all do in a whole
    /// library, every N-th in a shard's.
    pub fn holds(&self, position: usize) -> bool {
        self.shard.is_none_or(|s| s.holds(position))
    }

    /// The points this folder holds (all, or its shard's), in grid order.
    pub fn folder_points(&self) -> Vec<LibraryPoint> {
        self.points.iter().enumerate().filter(|(k, _)| self.holds(*k)).map(|(_, p)| *p).collect()
    }

    /// Run the library's model at `point` (one of its points): [`run_point`] with the network's nominal parameters,
    /// the header's physics and feature options, the run marked with the library's [`LibraryHeader::identity`].
    /// What a build's worker calls, in the CLI and in Python alike.
    pub fn run(&self, network: &Network, point: LibraryPoint) -> LibraryRun {
        let nominal = Parameters::nominal(network);
        let base = match &self.perturb_others {
            Some(p) => p.parameters(&nominal, point.index),
            None => nominal,
        };
        let run = run_point(network, &base, &self.physics, &self.features.options(), point);
        LibraryRun { library: Some(self.identity()), ..run }
    }

    /// Check the format and version of a header read from a file: a version this code reads, and, from version 2,
    /// a network hash.
    pub fn check_format(&self) -> Result<(), LibraryError> {
        if self.format != LIBRARY_FORMAT || !(OLDEST_READABLE_VERSION..=LIBRARY_VERSION).contains(&self.version) {
            return Err(LibraryError::Format { format: self.format.clone(), version: self.version });
        }
        if self.version >= 2 && self.network_hash.is_none() {
            return Err(LibraryError::MissingNetworkHash);
        }
        if let Some(s) = self.shard {
            Shard::new(s.index, s.count)?;
        }
        Ok(())
    }

    /// Whether `network` is the one the library was built on: the same name and, if the header records it, the same
    /// content hash. `Ok(true)`: checked by content; `Ok(false)`: by name only (a version-1 header), which the
    /// caller should say.
    pub fn check_network(&self, network: &Network) -> Result<bool, LibraryError> {
        let name = &network.description().name;
        if *name != self.network {
            return Err(LibraryError::NetworkName { existing: self.network.clone(), requested: name.clone() });
        }
        match &self.network_hash {
            None => Ok(false),
            Some(h) => {
                let requested = network_hash(network);
                if *h == requested {
                    Ok(true)
                } else {
                    Err(LibraryError::NetworkContent { name: name.clone(), existing: h.clone(), requested })
                }
            }
        }
    }

    /// Read the run file of grid point `index`: its bytes must be a whole [`LibraryRun`] of that point, with the
    /// point's parameters exactly as the header has them (so that a run of another library or point is caught).
    /// What makes runs of this library comparable: the network's content, the physics, the sites and the feature
    /// options (FNV-1a 64 of them as JSON). Every run file records it; a run with another is another library's.
    pub fn identity(&self) -> String {
        let mut json = serde_json::json!({
            "network": self.network,
            "network_hash": self.network_hash,
            "physics": self.physics,
            "sites": self.sites,
            "features": self.features,
        });
        // Only when present, so that a library without it keeps its identity.
        if let Some(p) = &self.perturb_others {
            json["perturb_others"] = serde_json::json!(p);
        }
        format!("fnv1a64:{:016x}", fnv1a64(json.to_string().as_bytes()))
    }

    pub fn read_run(&self, index: usize, bytes: &[u8]) -> Result<LibraryRun, RunProblem> {
        if bytes.iter().all(u8::is_ascii_whitespace) {
            return Err(RunProblem::Empty);
        }
        let run: LibraryRun =
            serde_json::from_slice(bytes).map_err(|e| RunProblem::Corrupt { reason: e.to_string() })?;
        if let Some(theirs) = run.library.as_deref().filter(|id| *id != self.identity()) {
            return Err(RunProblem::Corrupt {
                reason: format!(
                    "it was made for another library (identity {theirs}, this library's {}): another network, \
                     physics, sites or features",
                    self.identity()
                ),
            });
        }
        let found = self.points.iter().enumerate().find(|(_, p)| p.index == index);
        match found {
            Some((k, p)) if run.index == index && run.point == p.point && self.holds(k) => Ok(run),
            expected => Err(RunProblem::Foreign {
                found_index: run.index,
                found: run.point,
                expected: match (expected, self.shard) {
                    (Some((k, _)), Some(shard)) if !self.holds(k) => {
                        format!("no run: grid point {index} is not one of shard {shard}'s points")
                    }
                    (Some((_, p)), _) => format!("grid point {index} at {:?}", p.point),
                    (None, _) => format!("no run: grid point {index} is not one of the library's points"),
                },
            }),
        }
    }

    /// The space the library spans.
    pub fn space(&self) -> ParameterSpace {
        let ranges: [(f64, f64); 6] = std::array::from_fn(|k| (self.ranges[k].min, self.ranges[k].max));
        ParameterSpace::new(ranges).unwrap_or_else(|_| ParameterSpace::thesis())
    }

    /// Whether a build with `other` may resume this library: the same everything; else the first difference.
    pub fn compatible(&self, other: &LibraryHeader) -> Result<(), LibraryError> {
        let differ = |field: &'static str, a: String, b: String| -> Result<(), LibraryError> {
            if a == b {
                Ok(())
            } else {
                Err(LibraryError::Mismatch { field, existing: a, requested: b })
            }
        };
        self.check_format()?;
        let Some(hash) = &self.network_hash else { return Err(LibraryError::Unhashed { version: self.version }) };
        if self.network != other.network {
            return Err(LibraryError::NetworkName { existing: self.network.clone(), requested: other.network.clone() });
        }
        if Some(hash) != other.network_hash.as_ref() {
            return Err(LibraryError::NetworkContent {
                name: self.network.clone(),
                existing: hash.clone(),
                requested: other.network_hash.clone().unwrap_or_else(|| "none".into()),
            });
        }
        differ("physics", format!("{:?}", self.physics), format!("{:?}", other.physics))?;
        differ("site list", self.sites.join(", "), other.sites.join(", "))?;
        differ("space", format!("{:?}", self.ranges), format!("{:?}", other.ranges))?;
        differ(
            "screening",
            format!(
                "{} per axis, MAP {:?}, CO {:?}",
                self.grid_points_per_axis, self.map_range_mmhg, self.co_range_ml_s
            ),
            format!(
                "{} per axis, MAP {:?}, CO {:?}",
                other.grid_points_per_axis, other.map_range_mmhg, other.co_range_ml_s
            ),
        )?;
        differ("feature options", format!("{:?}", self.features), format!("{:?}", other.features))?;
        let perturbation = |p: &Option<OthersPerturbation>| {
            p.map_or("none".to_string(), |p| format!("fraction {}, seed {}", p.fraction, p.seed))
        };
        differ(
            "perturbation of the other parameters",
            perturbation(&self.perturb_others),
            perturbation(&other.perturb_others),
        )?;
        differ("point set", format!("{} points", self.points.len()), format!("{} points", other.points.len()))?;
        if self.points != other.points {
            return Err(LibraryError::Mismatch {
                field: "point set",
                existing: "other points".into(),
                requested: "these points".into(),
            });
        }
        if self.shard != other.shard {
            let name = |s: Option<Shard>| s.map_or("the whole library".to_string(), |s| format!("shard {s}"));
            return Err(LibraryError::Mismatch {
                field: "shard",
                existing: name(self.shard),
                requested: name(other.shard),
            });
        }
        Ok(())
    }
}

/// One site's steady beat.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SiteBeat {
    pub site: String,
    /// Pressure (mmHg) from the start of the beat (the start of systole), every `sample_interval_s`.
    pub pressure_mmhg: Vec<f64>,
    /// Blood velocity (cm/s, cross-sectional mean) over the same beat and samples (issue #16: a Doppler
    /// measurement's counterpart); absent in libraries built before it was recorded (rebuild to gain it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_cm_s: Option<Vec<f64>>,
    /// Its features, or why they could not be read.
    pub features: Result<Features, String>,
}

/// What a run gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "lowercase")]
pub enum RunOutcome {
    Ran {
        converged: bool,
        beats: usize,
        /// RMS change of the root pressure between the last two beats over pulse pressure.
        last_change: f64,
        period_s: f64,
        sample_interval_s: f64,
        sites: Vec<SiteBeat>,
    },
    Failed {
        reason: String,
    },
}

/// `runs/point-IIII.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LibraryRun {
    pub index: usize,
    pub point: EstimationPoint,
    pub outcome: RunOutcome,
    pub wall_s: f64,
    /// The [`LibraryHeader::identity`] of the library the run was made for, so that a run file copied from
    /// another library with the same points (another network, other physics) is recognised; absent in runs
    /// written before it was recorded, which are then checked by their point alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub library: Option<String>,
}

impl LibraryRun {
    /// The features at `site` if the run converged and they could be read.
    pub fn features(&self, site: &str) -> Option<&Features> {
        match &self.outcome {
            RunOutcome::Ran { converged: true, sites, .. } => {
                sites.iter().find(|s| s.site == site).and_then(|s| s.features.as_ref().ok())
            }
            _ => None,
        }
    }

    pub fn failed(&self) -> Option<&str> {
        match &self.outcome {
            RunOutcome::Failed { reason } => Some(reason),
            _ => None,
        }
    }

    pub fn converged(&self) -> bool {
        matches!(self.outcome, RunOutcome::Ran { converged: true, .. })
    }
}

/// Why a run file was set aside rather than taken into a library.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RunProblem {
    #[error("is empty")]
    Empty,
    /// Not a run: cut short by a crash of the disk or the machine, garbage, or another format.
    #[error("is not a whole run ({reason})")]
    Corrupt { reason: String },
    /// A whole run, but not of this point of this library (copied from another library, or renamed).
    #[error("holds the run of another point or library (grid point {found_index} at {found:?}; expected {expected})")]
    Foreign { found_index: usize, found: EstimationPoint, expected: String },
}

/// A run file set aside: the grid index whose file it was, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct RejectedRun {
    pub index: usize,
    pub problem: RunProblem,
}

/// How complete a library is: every point of the header is exactly one of usable, not steady, failed, rejected or
/// missing, so `expected = usable + not_converged + failed + rejected + missing`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Completeness {
    /// The header's points.
    pub expected: usize,
    /// Runs that converged: the ones the surrogates may use (a site's features may still be unreadable).
    pub usable: usize,
    /// Runs that ran but did not reach the steady state within the beat limit (left out of the surrogates).
    pub not_converged: usize,
    /// Runs that failed (diverged, or the point could not be mapped to the model), with their reason.
    pub failed: usize,
    /// Run files present but set aside ([`RunProblem`]): a build runs these points again.
    pub rejected: usize,
    /// Points with no run file: not run yet.
    pub missing: usize,
}

/// Plan a library build (Section 4.4): screen `grid` with the reduced lumped model (the network's nominal
/// parameters for everything the grid does not set, [`LumpedOptions::default`]; in parallel on the current rayon
/// pool), keep the physiological points of `criteria`, and return the header of the library of those points with
/// `physics` and the default feature options: what `sphygmo library build` and the Python package both start from,
/// so that the same options give the same header, byte for byte, wherever it is planned.
pub fn plan(
    network: &Network,
    physics: LibraryPhysics,
    grid: &Grid,
    criteria: ScreeningCriteria,
) -> Result<LibraryHeader, LibraryError> {
    let base = Parameters::nominal(network);
    let screening = screen(network, &base, grid, criteria, &LumpedOptions::default(), &|| {})?;
    let points = screening.kept().iter().map(|k| LibraryPoint { index: k.index, point: k.point }).collect();
    Ok(LibraryHeader::new(
        network,
        physics,
        grid.space(),
        grid.points_per_axis(),
        criteria,
        &FeatureOptions::default(),
        points,
    ))
}

/// The network's named sites as probes ([`Network::site_probes`]).
pub fn site_probes(network: &Network) -> Vec<Probe> {
    network.site_probes()
}

/// Run the reduced distributed model at one point, with `base` for every parameter the point does not set.
pub fn run_point(
    network: &Network,
    base: &Parameters,
    physics: &LibraryPhysics,
    features: &FeatureOptions,
    library_point: LibraryPoint,
) -> LibraryRun {
    let started = Instant::now();
    let LibraryPoint { index, point } = library_point;
    let outcome = match model_parameters(network, base, &point) {
        Err(e) => RunOutcome::Failed { reason: e.to_string() },
        Ok((params, edv_ml)) => {
            let mut options = physics.solver_options(edv_ml);
            // Start where the 0-D reduced circulation's periodic state starts a beat: fewer beats to the same state.
            options.initial_pressure_mmhg = crate::simulation::reduced_start_pressure(network, &params, edv_ml);
            let model = Model::new(network, &params, options);
            let mut sim = Solver::new(model);
            let probes = site_probes(network);
            match sim.run(&probes, &mut ()) {
                Err(e) => RunOutcome::Failed { reason: e.to_string() },
                Ok(r) => {
                    let rec = &r.recording;
                    let dt = physics.sample_interval_s;
                    let sites = probes
                        .iter()
                        .filter_map(|p| rec.trace(&p.name))
                        .map(|t| SiteBeat {
                            site: t.name.clone(),
                            pressure_mmhg: t.pressure_mmhg.iter().map(|x| (x * 1e4).round() / 1e4).collect(),
                            velocity_cm_s: Some(t.velocity_cm_s.iter().map(|x| (x * 1e4).round() / 1e4).collect()),
                            features: periodic_features(&t.pressure_mmhg, dt, features).map_err(|e| e.to_string()),
                        })
                        .collect();
                    RunOutcome::Ran {
                        converged: r.converged,
                        beats: r.beats,
                        last_change: r.last_change,
                        period_s: rec.period_s,
                        sample_interval_s: dt,
                        sites,
                    }
                }
            }
        }
    };
    LibraryRun { index, point, outcome, wall_s: started.elapsed().as_secs_f64(), library: None }
}

/// A header and its runs, checked to belong together, and the run files set aside.
#[derive(Debug, Clone, PartialEq)]
pub struct Library {
    pub header: LibraryHeader,
    /// One per point at most, in grid order.
    pub runs: Vec<LibraryRun>,
    /// Run files that were not whole runs of their point, in grid order (empty from [`Library::new`]).
    pub rejected: Vec<RejectedRun>,
}

impl Library {
    /// A library from runs already read; a run that is not one of the header's points is an error.
    pub fn new(header: LibraryHeader, mut runs: Vec<LibraryRun>) -> Result<Library, LibraryError> {
        header.check_format()?;
        for r in &runs {
            if !header
                .points
                .iter()
                .enumerate()
                .any(|(k, p)| p.index == r.index && p.point == r.point && header.holds(k))
            {
                return Err(LibraryError::ForeignRun { index: r.index });
            }
        }
        runs.sort_by_key(|r| r.index);
        runs.dedup_by_key(|r| r.index);
        Ok(Library { header, runs, rejected: Vec::new() })
    }

    /// A library from the contents of its run files, `(grid index whose file it is, bytes)`: a file that is not a
    /// whole run of that point of this header is set aside as a [`RejectedRun`], not an error, so that one bad file
    /// costs one run. Only a bad header is an error.
    pub fn from_run_files(
        header: LibraryHeader,
        files: impl IntoIterator<Item = (usize, Vec<u8>)>,
    ) -> Result<Library, LibraryError> {
        header.check_format()?;
        let mut runs = Vec::new();
        let mut rejected = Vec::new();
        for (index, bytes) in files {
            match header.read_run(index, &bytes) {
                Ok(run) => runs.push(run),
                Err(problem) => rejected.push(RejectedRun { index, problem }),
            }
        }
        runs.sort_by_key(|r| r.index);
        runs.dedup_by_key(|r| r.index);
        rejected.sort_by_key(|r| r.index);
        rejected.dedup_by_key(|r| r.index);
        Ok(Library { header, runs, rejected })
    }

    /// How many of the header's points have a usable run, one that did not converge, a failed run, a run file set
    /// aside, or nothing; see [`Completeness`].
    pub fn completeness(&self) -> Completeness {
        let usable = self.runs.iter().filter(|r| r.converged()).count();
        let failed = self.failed();
        let not_converged = self.not_converged();
        let expected = self.header.folder_points().len();
        let rejected = self.rejected.len();
        Completeness {
            expected,
            usable,
            not_converged,
            failed,
            rejected,
            missing: expected.saturating_sub(self.runs.len() + rejected),
        }
    }

    /// The converged runs with features at `site`: (point, features).
    pub fn site_features(&self, site: &str) -> Result<Vec<(EstimationPoint, Features)>, LibraryError> {
        let out: Vec<_> = self.runs.iter().filter_map(|r| r.features(site).map(|f| (r.point, *f))).collect();
        if out.is_empty() {
            return Err(LibraryError::NoRuns {
                site: site.into(),
                known: if self.header.sites.is_empty() {
                    String::new()
                } else {
                    format!(" (its sites: {})", self.header.sites.join(", "))
                },
            });
        }
        Ok(out)
    }

    /// The grid indices of this folder's points with neither a run nor a run file set aside: not run yet.
    pub fn missing(&self) -> Vec<usize> {
        self.header
            .folder_points()
            .iter()
            .map(|p| p.index)
            .filter(|&i| !self.runs.iter().any(|r| r.index == i) && !self.rejected.iter().any(|r| r.index == i))
            .collect()
    }

    pub fn failed(&self) -> usize {
        self.runs.iter().filter(|r| r.failed().is_some()).count()
    }

    pub fn not_converged(&self) -> usize {
        self.runs.iter().filter(|r| matches!(r.outcome, RunOutcome::Ran { converged: false, .. })).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::standard_case;

    fn fast() -> LibraryPhysics {
        LibraryPhysics {
            friction: LibraryFriction::Poiseuille,
            wall: LibraryWall::Elastic,
            memory: LibraryMemory::Recursive,
            cfl: 0.9,
            steady_tolerance: 0.005,
            max_beats: 40,
            sample_interval_s: 1e-3,
        }
    }

    #[test]
    fn physics_round_trips_through_solver_options_and_json() {
        let p = fast();
        assert_eq!(LibraryPhysics::from_options(&p.solver_options(100.0)).unwrap(), p);
        let d = SolverOptions::default();
        let q = LibraryPhysics::from_options(&d).unwrap();
        assert_eq!((q.friction, q.wall), (LibraryFriction::Zielke, LibraryWall::Viscoelastic));
        let text = serde_json::to_string(&q).unwrap();
        assert_eq!(serde_json::from_str::<LibraryPhysics>(&text).unwrap(), q);
        let e =
            LibraryPhysics::from_options(&SolverOptions { friction: Friction::Profile { gamma: 9.0 }, ..d.clone() });
        assert!(e.unwrap_err().to_string().contains("profile friction"));
        let e = LibraryPhysics::from_options(&SolverOptions { wall: Wall::KelvinVoigt { b0: 0.0, b1: 0.0 }, ..d });
        assert!(e.unwrap_err().to_string().contains("Kelvin–Voigt"));
    }

    #[test]
    fn headers_refuse_another_build_and_runs_must_belong() {
        let net = standard_case();
        let space = ParameterSpace::thesis();
        let pts = vec![LibraryPoint { index: 5, point: space.grid(4).unwrap().point(5) }];
        let h = LibraryHeader::new(
            &net,
            fast(),
            &space,
            4,
            ScreeningCriteria::default(),
            &FeatureOptions::default(),
            pts.clone(),
        );
        assert_eq!(h.sites.len(), 6);
        let text = serde_json::to_string(&h).unwrap();
        let back: LibraryHeader = serde_json::from_str(&text).unwrap();
        assert!(back.compatible(&h).is_ok());
        let other = LibraryHeader { physics: LibraryPhysics { cfl: 0.5, ..fast() }, ..h.clone() };
        let e = h.compatible(&other).unwrap_err().to_string();
        assert!(e.contains("different physics"), "{e}");
        let run = LibraryRun {
            index: 6,
            point: pts[0].point,
            outcome: RunOutcome::Failed { reason: "x".into() },
            wall_s: 0.0,
            library: None,
        };
        assert_eq!(Library::new(h.clone(), vec![run]).unwrap_err(), LibraryError::ForeignRun { index: 6 });
        let bad = LibraryHeader { version: 99, ..h };
        assert!(bad.check_format().unwrap_err().to_string().contains("version 99"));
    }

    /// A header without the perturbation reads and writes as before (no field, the same identity); with it, a
    /// resume with another value is refused naming it, and each point's runs draw their own, reproducible,
    /// parameters.
    #[test]
    fn the_other_parameters_perturbation_is_an_optional_header_field() {
        let net = standard_case();
        let space = ParameterSpace::thesis();
        let pts = vec![LibraryPoint { index: 5, point: space.grid(4).unwrap().point(5) }];
        let h =
            LibraryHeader::new(&net, fast(), &space, 4, ScreeningCriteria::default(), &FeatureOptions::default(), pts);
        let text = serde_json::to_string(&h).unwrap();
        assert!(!text.contains("perturb_others"), "{text}");
        let back: LibraryHeader = serde_json::from_str(&text).unwrap();
        assert_eq!(back.perturb_others, None);
        assert_eq!(serde_json::to_string(&back).unwrap(), text);
        let p = Some(OthersPerturbation { fraction: 0.15, seed: 3 });
        let perturbed = h.clone().with_perturbation(p);
        assert_eq!(perturbed.with_perturbation(None).identity(), h.identity());
        let perturbed = h.clone().with_perturbation(p);
        assert_ne!(perturbed.identity(), h.identity());
        let text = serde_json::to_string(&perturbed).unwrap();
        assert_eq!(serde_json::from_str::<LibraryHeader>(&text).unwrap(), perturbed);
        for (a, b) in [(&h, &perturbed), (&perturbed, &h)] {
            let e = a.compatible(b).unwrap_err().to_string();
            assert!(e.contains("perturbation of the other parameters"), "{e}");
        }
        let other_seed = h.clone().with_perturbation(Some(OthersPerturbation { fraction: 0.15, seed: 4 }));
        assert!(perturbed.compatible(&other_seed).is_err());
        let nominal = Parameters::nominal(&net);
        let q = p.unwrap();
        assert_eq!(q.parameters(&nominal, 5), q.parameters(&nominal, 5));
        assert_ne!(q.parameters(&nominal, 5), q.parameters(&nominal, 6));
        assert_ne!(q.parameters(&nominal, 5), nominal);
    }

    #[test]
    fn shards_are_strided_disjoint_and_cover_the_points() {
        assert_eq!("2/4".parse::<Shard>().unwrap(), Shard { index: 2, count: 4 });
        assert_eq!(" 1 / 1 ".parse::<Shard>().unwrap().to_string(), "1/1");
        for bad in ["0/4", "5/4", "1/0", "2", "a/4", "2/b", "-1/4", ""] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(matches!(e, LibraryError::Shard { .. }) && e.to_string().contains(bad), "{bad}: {e}");
        }
        let h = one_point_header();
        assert_eq!(h.folder_points(), h.points);
        let positions = |k: usize| -> Vec<usize> {
            let s = h.with_shard(Some(Shard::new(k, 2).unwrap()));
            s.folder_points().iter().map(|p| p.index).collect()
        };
        assert_eq!(positions(1), [5, 12]);
        assert_eq!(positions(2), [9]);
        // A shard's header refuses another shard and the whole library, and its runs are only its points'.
        let one = h.with_shard(Some(Shard::new(1, 2).unwrap()));
        let two = h.with_shard(Some(Shard::new(2, 2).unwrap()));
        let e = one.compatible(&two).unwrap_err().to_string();
        assert!(e.contains("different shard: shard 1/2 (this build: shard 2/2)"), "{e}");
        assert!(h.compatible(&one).unwrap_err().to_string().contains("the whole library"));
        let run = LibraryRun {
            index: 9,
            point: h.points[1].point,
            outcome: RunOutcome::Failed { reason: "x".into() },
            wall_s: 0.0,
            library: Some(h.identity()),
        };
        let bytes = serde_json::to_vec(&run).unwrap();
        assert!(two.read_run(9, &bytes).is_ok() && h.read_run(9, &bytes).is_ok());
        let e = one.read_run(9, &bytes).unwrap_err().to_string();
        assert!(e.contains("not one of shard 1/2's points"), "{e}");
        assert_eq!(Library::new(one.clone(), vec![run.clone()]).unwrap_err(), LibraryError::ForeignRun { index: 9 });
        assert_eq!(Library::new(two, vec![run]).unwrap().completeness().expected, 1);
        // The whole library's header has no shard field; a shard's has one, and both read back.
        let text = serde_json::to_string(&h).unwrap();
        assert!(!text.contains("shard"));
        let back: LibraryHeader = serde_json::from_str(&serde_json::to_string(&one).unwrap()).unwrap();
        assert_eq!(back, one);
        // A shard edited into nonsense is refused on reading, not a panic.
        for (index, count) in [(0, 4), (5, 4), (1, 0)] {
            let bad = LibraryHeader { shard: Some(Shard { index, count }), ..h.clone() };
            assert!(!bad.holds(3) || count == 0, "{index}/{count}");
            assert!(matches!(bad.check_format(), Err(LibraryError::Shard { .. })), "{index}/{count}");
        }
    }

    #[test]
    fn fnv1a64_matches_the_published_test_vectors() {
        // From the FNV reference (Noll's test suite): "", "a", "foobar".
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    /// The hash follows the description, not the text: comments, spacing and `1` for `1.0` leave it; a number, or
    /// the name, changes it. And the standard case's hash is pinned, so that a change of the serialization (which
    /// would refuse every existing library's resume) cannot pass unnoticed.
    #[test]
    fn the_network_hash_ignores_comments_and_spacing_and_sees_every_number() {
        use crate::network::STANDARD_CASE_TOML;
        let net = standard_case();
        let h = network_hash(&net);
        assert_eq!(h.len(), "fnv1a64:".len() + 16);
        assert_eq!(
            h, "fnv1a64:474fff4f05a06169",
            "the standard case's hash changed: its description or its serialization did; libraries built before \
             cannot be resumed (a deliberate change updates this value and says so in DESIGN-NOTES)"
        );
        let commented = format!("# a note\n\n{}\n# another\n", STANDARD_CASE_TOML.replace(" = ", "   =   "));
        let commented = commented.replace("density_g_cm3   =   1.04", "density_g_cm3 = 1.04 # edited comment");
        assert_ne!(commented, STANDARD_CASE_TOML);
        assert_eq!(network_hash(&Network::from_toml(&commented).unwrap()), h);
        let spelled = STANDARD_CASE_TOML.replace("pressure_mmhg = 100.0 ", "pressure_mmhg = 100 ");
        assert_ne!(spelled, STANDARD_CASE_TOML);
        assert_eq!(network_hash(&Network::from_toml(&spelled).unwrap()), h);
        let edited = STANDARD_CASE_TOML.replace("density_g_cm3 = 1.04", "density_g_cm3 = 1.05");
        assert_ne!(edited, STANDARD_CASE_TOML);
        assert_ne!(network_hash(&Network::from_toml(&edited).unwrap()), h);
        let renamed = STANDARD_CASE_TOML.replace("name = \"Ozawa", "name = \"Edited Ozawa");
        assert_ne!(network_hash(&Network::from_toml(&renamed).unwrap()), h);
    }

    fn one_point_header() -> LibraryHeader {
        let space = ParameterSpace::thesis();
        let pts = vec![
            LibraryPoint { index: 5, point: space.grid(4).unwrap().point(5) },
            LibraryPoint { index: 9, point: space.grid(4).unwrap().point(9) },
            LibraryPoint { index: 12, point: space.grid(4).unwrap().point(12) },
        ];
        LibraryHeader::new(
            &standard_case(),
            fast(),
            &space,
            4,
            ScreeningCriteria::default(),
            &FeatureOptions::default(),
            pts,
        )
    }

    #[test]
    fn an_edited_network_of_the_same_name_is_refused_and_a_version_1_header_cannot_be_resumed() {
        use crate::network::STANDARD_CASE_TOML;
        let h = one_point_header();
        let edited =
            Network::from_toml(&STANDARD_CASE_TOML.replace("density_g_cm3 = 1.04", "density_g_cm3 = 1.05")).unwrap();
        assert_eq!(h.check_network(&standard_case()), Ok(true));
        let e = h.check_network(&edited).unwrap_err();
        assert!(matches!(e, LibraryError::NetworkContent { .. }), "{e:?}");
        assert!(e.to_string().contains("its content differs"), "{e}");
        let other = LibraryHeader { network_hash: Some(network_hash(&edited)), ..h.clone() };
        let e = h.compatible(&other).unwrap_err().to_string();
        assert!(e.contains("another network named") && e.contains(other.network_hash.as_ref().unwrap()), "{e}");
        let renamed = LibraryHeader { network: "x".into(), ..h.clone() };
        assert!(h.compatible(&renamed).unwrap_err().to_string().contains("not \"x\""));
        // Version 1: no hash. Read (check_format passes, the network is checked by name only), not resumed.
        let mut v1: serde_json::Value = serde_json::to_value(&h).unwrap();
        v1["version"] = 1.into();
        v1.as_object_mut().unwrap().remove("network_hash");
        let v1: LibraryHeader = serde_json::from_value(v1).unwrap();
        assert_eq!(v1.network_hash, None);
        assert!(v1.check_format().is_ok());
        assert_eq!(v1.check_network(&standard_case()), Ok(false));
        assert_eq!(v1.check_network(&edited), Ok(false));
        let e = v1.compatible(&h).unwrap_err();
        assert_eq!(e, LibraryError::Unhashed { version: 1 });
        assert!(e.to_string().contains("another folder"), "{e}");
        // Version 2 without a hash is not a header this code wrote.
        let bad = LibraryHeader { network_hash: None, ..h.clone() };
        assert_eq!(bad.check_format(), Err(LibraryError::MissingNetworkHash));
    }

    #[test]
    fn run_files_that_are_not_whole_runs_of_their_point_are_set_aside_and_counted() {
        let h = one_point_header();
        let run = |index: usize, k: usize| LibraryRun {
            index,
            point: h.points[k].point,
            outcome: RunOutcome::Failed { reason: "x".into() },
            wall_s: 0.5,
            library: Some(h.identity()),
        };
        let good = serde_json::to_vec(&run(5, 0)).unwrap();
        assert_eq!(h.read_run(5, &good), Ok(run(5, 0)));
        // The same point made for another library (other physics): refused, naming both identities.
        let other = LibraryHeader { physics: LibraryPhysics { cfl: 0.5, ..h.physics }, ..h.clone() };
        assert_ne!(other.identity(), h.identity());
        let theirs = serde_json::to_vec(&LibraryRun { library: Some(other.identity()), ..run(5, 0) }).unwrap();
        let e = h.read_run(5, &theirs).unwrap_err().to_string();
        assert!(e.contains("another library"), "{e}");
        // A run written before the identity was recorded is checked by its point alone.
        let old = serde_json::to_vec(&LibraryRun { library: None, ..run(5, 0) }).unwrap();
        assert!(h.read_run(5, &old).is_ok());
        assert_eq!(h.read_run(5, b""), Err(RunProblem::Empty));
        assert_eq!(h.read_run(5, b" \n"), Err(RunProblem::Empty));
        let cut = h.read_run(5, &good[..good.len() / 2]).unwrap_err();
        assert!(matches!(cut, RunProblem::Corrupt { .. }) && cut.to_string().contains("EOF"), "{cut}");
        assert!(matches!(h.read_run(5, b"\xff\xfe garbage"), Err(RunProblem::Corrupt { .. })));
        // The run of point 9 in point 5's file, and a run of point 5 with other parameters (another library).
        let moved = h.read_run(5, &serde_json::to_vec(&run(9, 1)).unwrap()).unwrap_err();
        assert!(moved.to_string().contains("grid point 9"), "{moved}");
        let mut alien = run(5, 0);
        alien.point.hr_bpm += 1.0;
        assert!(matches!(h.read_run(5, &serde_json::to_vec(&alien).unwrap()), Err(RunProblem::Foreign { .. })));
        let lib = Library::from_run_files(
            h.clone(),
            vec![(5, good.clone()), (9, good[..10].to_vec()), (12, serde_json::to_vec(&run(12, 2)).unwrap())],
        )
        .unwrap();
        assert_eq!(lib.runs.iter().map(|r| r.index).collect::<Vec<_>>(), [5, 12]);
        assert_eq!(lib.rejected.iter().map(|r| r.index).collect::<Vec<_>>(), [9]);
        let c = lib.completeness();
        assert_eq!(c, Completeness { expected: 3, usable: 0, not_converged: 0, failed: 2, rejected: 1, missing: 0 });
        let c = Library::from_run_files(h.clone(), vec![(9, good)]).unwrap().completeness();
        assert_eq!(c, Completeness { expected: 3, usable: 0, not_converged: 0, failed: 0, rejected: 1, missing: 2 });
        // A bad header is still an error.
        let bad = LibraryHeader { version: 99, ..h };
        assert!(Library::from_run_files(bad, vec![]).is_err());
    }

    /// One quick run (Poiseuille friction, elastic walls): it converges, keeps a beat at every site, and its
    /// features are physiological and survive JSON.
    #[test]
    fn a_run_keeps_a_steady_beat_and_its_features_at_every_site() {
        let net = standard_case();
        let base = Parameters::nominal(&net);
        let point = EstimationPoint {
            hr_bpm: 75.0,
            elv_max_dyn_cm5: 8000.0,
            edv_ml: 100.0,
            omega: 0.4,
            cvp_mmhg: 5.0,
            svr_pru: 1.0,
        };
        let physics = LibraryPhysics { steady_tolerance: 0.02, ..fast() };
        let run = run_point(&net, &base, &physics, &FeatureOptions::default(), LibraryPoint { index: 0, point });
        assert!(run.converged(), "{:?}", run.failed());
        let f = run.features("radial").expect("radial features");
        assert!((f.period_s - 0.8).abs() < 0.01, "{f:?}");
        // The velocity beat is kept beside the pressure beat, sample for sample, and forward on average.
        let RunOutcome::Ran { sites, .. } = &run.outcome else { unreachable!("converged") };
        let radial = sites.iter().find(|s| s.site == "radial").unwrap();
        let v = radial.velocity_cm_s.as_ref().expect("a velocity beat");
        assert_eq!(v.len(), radial.pressure_mmhg.len());
        let mean_v = v.iter().sum::<f64>() / v.len() as f64;
        assert!(mean_v > 1.0 && mean_v < 100.0, "mean radial velocity {mean_v} cm/s");
        assert!(f.mean > 50.0 && f.mean < 110.0 && f.pulse_pressure > 20.0, "{f:?}");
        // JSON keeps the run (serde_json's parser may differ from the printed value in the last bit).
        let back: LibraryRun = serde_json::from_str(&serde_json::to_string(&run).unwrap()).unwrap();
        assert_eq!((back.index, back.point, back.converged()), (run.index, run.point, true));
        let g = back.features("radial").unwrap();
        assert!(
            (g.max_dpdt - f.max_dpdt).abs() < 1e-9 * f.max_dpdt
                && g.time_to_notch_s.is_some() == f.time_to_notch_s.is_some()
        );
        let bad = run_point(
            &net,
            &base,
            &physics,
            &FeatureOptions::default(),
            LibraryPoint { index: 1, point: EstimationPoint { edv_ml: 5.0, ..point } },
        );
        assert!(bad.failed().unwrap().contains("edv = 5 ml"));
    }
}
