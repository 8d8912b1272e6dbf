//! The network: description (what the user writes), validation (every problem, with the element it concerns) and
//! derived quantities (grid, wall thickness, wave speed, Murray flows, leakage, terminal windkessels, compliance).
//!
//! Pipeline: TOML text → [`NetworkDescription`] ([`parse_toml`]) → [`Network`] ([`Network::new`], which validates and
//! derives). A [`Network`] can only exist if its description is valid, so the solver never re-checks it.
//!
//! The standard case of the thesis (Tables 3.1–3.3, 3.5; Section 3.1.5) is embedded: [`standard_case`].

mod derived;
mod description;
mod lesion;
pub mod limits;
mod validate;

pub use derived::{SegmentGeometry, TerminalParameters};
pub use description::*;
pub use lesion::{SegmentPart, SplitSegment};
pub use validate::Problem;

use std::fmt;

/// The standard case's description as TOML text, embedded in the library.
pub const STANDARD_CASE_TOML: &str = include_str!("standard_case.toml");

/// Prefixes the waveform files use for their own columns (`time_s`, `lv_pressure_mmhg`, `aortic_valve_flow_ml_s`):
/// no site may take them.
pub const RESERVED_COLUMN_PREFIXES: [&str; 3] = ["time", "lv", "aortic_valve"];

/// A site or probe name as the prefix of its waveform columns: whitespace and anything a CSV reader or a shell
/// could misread (commas, quotes, semicolons, control characters, non-ASCII) become underscores, so a header is
/// always one plain comma-separated line. Validation refuses two sites with one prefix.
pub fn column_prefix(name: &str) -> String {
    let mapped: String = name
        .trim()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') { c } else { '_' })
        .collect();
    if mapped.is_empty() {
        "_".to_string()
    } else {
        mapped
    }
}

/// What can go wrong when reading or validating a network description.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NetworkError {
    /// The text is not a well-formed description: bad TOML, a missing, mistyped or unknown field.
    /// The message carries line and column.
    #[error("{0}")]
    Parse(String),
    /// The description is well formed but describes no valid network; every problem found is listed.
    #[error("{}", ProblemList(.0))]
    Invalid(Vec<Problem>),
    /// Another tool's configuration could not be imported.
    #[error(transparent)]
    Import(#[from] crate::import::openbf::ImportError),
}

struct ProblemList<'a>(&'a [Problem]);

impl fmt::Display for ProblemList<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.0.len();
        write!(f, "the network has {n} problem{}:", if n == 1 { "" } else { "s" })?;
        for p in self.0 {
            write!(f, "\n  - {p}")?;
        }
        Ok(())
    }
}

/// Parse a description from TOML text. Errors carry line and column.
pub fn parse_toml(text: &str) -> Result<NetworkDescription, NetworkError> {
    toml::from_str(text).map_err(|e| NetworkError::Parse(e.to_string().trim_end().to_string()))
}

/// Parse a description from raw bytes (a file's content): non-UTF-8 input (binary junk) is reported with the line
/// and column of the first invalid byte rather than as a generic I/O failure.
pub fn parse_toml_bytes(bytes: &[u8]) -> Result<NetworkDescription, NetworkError> {
    match std::str::from_utf8(bytes) {
        Ok(text) => parse_toml(text),
        Err(e) => {
            let valid = &bytes[..e.valid_up_to()];
            let line = valid.iter().filter(|&&b| b == b'\n').count() + 1;
            let line_start = valid.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
            let column = String::from_utf8_lossy(&valid[line_start..]).chars().count() + 1;
            Err(NetworkError::Parse(format!(
                "not a text file: invalid UTF-8 at line {line}, column {column} (byte {})",
                e.valid_up_to()
            )))
        }
    }
}

/// The embedded standard case, parsed.
pub fn standard_case_description() -> NetworkDescription {
    parse_toml(STANDARD_CASE_TOML).expect("the embedded standard case parses (tested)")
}

/// The embedded standard case, validated and derived.
pub fn standard_case() -> Network {
    Network::new(standard_case_description()).expect("the embedded standard case is valid (tested)")
}

/// A validated network with its derived quantities. Segment, junction and terminal indices are positions in the
/// description's lists.
#[derive(Debug, Clone)]
pub struct Network {
    /// The description simulated: the user's, with every stenosis made a split and a stenosis junction
    /// ([`lesion`]); the user's itself when it has none.
    description: NetworkDescription,
    /// The description as the user gave it.
    source: NetworkDescription,
    /// The segments split at stenoses.
    splits: Vec<SplitSegment>,
    topology: Topology,
    geometry: Vec<SegmentGeometry>,
    terminals: Vec<TerminalParameters>,
}

/// Connectivity, by index into the description's lists.
#[derive(Debug, Clone)]
pub(crate) struct Topology {
    /// Index of the root segment (fed by the heart).
    pub root: usize,
    /// For each segment, the junction of which it is a daughter.
    pub parent_junction: Vec<Option<usize>>,
    /// For each segment, the junction of which it is the parent.
    pub child_junction: Vec<Option<usize>>,
    /// For each segment, its terminal.
    pub terminal: Vec<Option<usize>>,
    /// For each segment, how many anatomical copies it stands for (2 per mirrored segment on its path).
    pub multiplicity: Vec<f64>,
    /// Segments in breadth-first order from the root (parents before daughters).
    pub order: Vec<usize>,
    /// For each junction, the parent segment and its daughter segments.
    pub junction_parent: Vec<usize>,
    pub junction_daughters: Vec<Vec<usize>>,
}

impl Network {
    /// Validate a description and derive its quantities. Every problem found is reported, not just the first.
    pub fn new(description: NetworkDescription) -> Result<Network, NetworkError> {
        let topology = validate::validate(&description).map_err(NetworkError::Invalid)?;
        if !lesion::any(&description) {
            let (geometry, terminals) = derived::derive(&description, &topology).map_err(NetworkError::Invalid)?;
            let source = description.clone();
            return Ok(Network { description, source, splits: Vec::new(), topology, geometry, terminals });
        }
        let mut problems = validate::Problems::default();
        lesion::check(&description, &topology, &mut problems);
        if !problems.0.is_empty() {
            return Err(NetworkError::Invalid(problems.0));
        }
        let (simulated, splits) = lesion::expand(&description, &topology);
        let topology = validate::validate(&simulated).map_err(NetworkError::Invalid)?;
        let (geometry, terminals) = derived::derive(&simulated, &topology).map_err(NetworkError::Invalid)?;
        Ok(Network { description: simulated, source: description, splits, topology, geometry, terminals })
    }

    /// Parse and validate TOML text.
    pub fn from_toml(text: &str) -> Result<Network, NetworkError> {
        Network::new(parse_toml(text)?)
    }

    /// The embedded 28-segment standard case of the thesis (Tables 3.1–3.3, 3.5).
    pub fn standard() -> Network {
        standard_case()
    }

    /// Import an openBF configuration (YAML text, SI units) driven by its inlet file's text (two columns: t in s,
    /// Q in m³/s). openBF's own run control (CFL, cycles) is in [`crate::import::openbf::import`]'s result.
    pub fn from_openbf(yaml: &str, inlet: &str) -> Result<Network, NetworkError> {
        let samples = crate::import::openbf::parse_inlet(inlet)?;
        Network::new(crate::import::openbf::import(yaml, &samples)?.description)
    }

    /// The network's named measurement sites as probes, in the description's order.
    pub fn site_probes(&self) -> Vec<crate::solver::Probe> {
        self.description
            .sites
            .iter()
            .filter_map(|site| {
                let (segment, position) = self.site_location(&site.name)?;
                Some(crate::solver::Probe { name: site.name.clone(), segment, position })
            })
            .collect()
    }

    /// A probe at `fraction` (0 = proximal end, 1 = distal) along the segment with id `segment_id`, named
    /// `segment{id}_at{fraction}`.
    pub fn probe_at(&self, segment_id: u32, fraction: f64) -> Result<crate::solver::Probe, String> {
        if !(0.0..=1.0).contains(&fraction) {
            return Err(format!("the fraction along the segment must lie in [0, 1], got {fraction}"));
        }
        let (id, part_fraction) = match self.splits.iter().find(|s| s.id == segment_id) {
            Some(split) => split.locate(fraction),
            None => (segment_id, fraction),
        };
        let s = self.segment_index(id).ok_or_else(|| format!("no segment with id {segment_id}"))?;
        let nodes = self.geometry[s].nodes();
        Ok(crate::solver::Probe {
            name: format!("segment{segment_id}_at{fraction}"),
            segment: s,
            position: part_fraction * (nodes - 1) as f64,
        })
    }

    /// The description simulated: the user's ([`Self::source_description`]) with every stenosis made a split of
    /// its segment and a stenosis junction (DESIGN-NOTES.md, "Local lesions"); the user's itself without stenoses.
    /// Segment and junction indices everywhere are positions in its lists.
    pub fn description(&self) -> &NetworkDescription {
        &self.description
    }

    /// The description as the user gave it, lesions on their segments.
    pub fn source_description(&self) -> &NetworkDescription {
        &self.source
    }

    /// The segments split at stenoses, with their parts in [`Self::description`].
    pub fn splits(&self) -> &[SplitSegment] {
        &self.splits
    }

    pub fn segments(&self) -> &[Segment] {
        &self.description.segments
    }

    pub fn junctions(&self) -> &[Junction] {
        &self.description.junctions
    }

    pub fn geometry(&self) -> &[SegmentGeometry] {
        &self.geometry
    }

    pub fn terminals(&self) -> &[TerminalParameters] {
        &self.terminals
    }

    /// Index of the root segment.
    pub fn root(&self) -> usize {
        self.topology.root
    }

    /// Segment indices, parents before daughters.
    pub fn order(&self) -> &[usize] {
        &self.topology.order
    }

    /// The junction index of which segment `s` is the parent, if any.
    pub fn child_junction(&self, s: usize) -> Option<usize> {
        self.topology.child_junction[s]
    }

    /// The junction index of which segment `s` is a daughter, if any.
    pub fn parent_junction(&self, s: usize) -> Option<usize> {
        self.topology.parent_junction[s]
    }

    /// The terminal index on segment `s`, if any.
    pub fn terminal_of(&self, s: usize) -> Option<usize> {
        self.topology.terminal[s]
    }

    /// Parent segment index and daughter segment indices of junction `j`.
    pub fn junction_segments(&self, j: usize) -> (usize, &[usize]) {
        (self.topology.junction_parent[j], &self.topology.junction_daughters[j])
    }

    /// How many anatomical copies segment `s` stands for (mirroring, Figure 3.1).
    pub fn multiplicity(&self, s: usize) -> f64 {
        self.topology.multiplicity[s]
    }

    /// Index of the segment with this id.
    pub fn segment_index(&self, id: u32) -> Option<usize> {
        self.description.segments.iter().position(|s| s.id == id)
    }

    /// Total number of grid nodes over all segments.
    pub fn node_count(&self) -> usize {
        self.geometry.iter().map(|g| g.nodes()).sum()
    }

    /// Mean flow entering each segment at the reference state (ml/s): the Murray flow at its proximal node
    /// (Table 3.4's "calculated Q").
    pub fn inflow_ml_s(&self, s: usize) -> f64 {
        self.geometry[s].murray_flow_ml_s[0]
    }

    /// Cardiac output implied by the flow distribution (ml/s): the root segment's inflow.
    pub fn total_flow_ml_s(&self) -> f64 {
        self.inflow_ml_s(self.topology.root)
    }

    /// Compliance of the distributed tree at the reference pressure (cm⁵/dyn): ∫ A0/(ρc0²) dx over every segment
    /// and every junction's entry lengths, each counted as many times as it stands for.
    pub fn tree_compliance_cgs(&self) -> f64 {
        let rho = self.description.blood.density_g_cm3;
        let mut total = 0.0;
        for (s, g) in self.geometry.iter().enumerate() {
            total += self.multiplicity(s) * g.compliance_cgs(rho);
        }
        for (j, junction) in self.description.junctions.iter().enumerate() {
            let (p, ds) = self.junction_segments(j);
            let gp = &self.geometry[p];
            let last = gp.nodes() - 1;
            total += self.multiplicity(p) * junction.parent_entry_length_cm * gp.area0_cm2[last]
                / (rho * gp.c0_cm_s[last].powi(2));
            for (d, daughter) in ds.iter().zip(&junction.daughters) {
                let gd = &self.geometry[*d];
                total +=
                    self.multiplicity(*d) * daughter.entry_length_cm * gd.area0_cm2[0] / (rho * gd.c0_cm_s[0].powi(2));
            }
        }
        total
    }

    /// Compliance of all terminal windkessels together (cm⁵/dyn).
    pub fn terminal_compliance_cgs(&self) -> f64 {
        self.terminals.iter().map(|t| self.multiplicity(t.segment) * t.compliance_cgs).sum()
    }

    /// Total arterial compliance, tree plus terminals (cm⁵/dyn). The thesis found 0.002 cm⁵/dyn (Section 3.1.5).
    pub fn total_arterial_compliance_cgs(&self) -> f64 {
        self.tree_compliance_cgs() + self.terminal_compliance_cgs()
    }

    /// The peripheral resistance seen from the root at the reference state (dyn·s/cm⁵): (P0 − Pv)/Q_root, leakage
    /// and terminals in parallel.
    pub fn peripheral_resistance_cgs(&self) -> f64 {
        let r = &self.description.reference;
        crate::units::mmhg_to_dyn_cm2(r.pressure_mmhg - r.venous_pressure_mmhg) / self.total_flow_ml_s()
    }

    /// The main path from the root: at each junction, the daughter with the largest proximal area (in the standard
    /// case the aorta, iliac and femoral arteries, then the posterior tibial). Segment indices, root first.
    pub fn main_path(&self) -> Vec<usize> {
        let mut path = vec![self.topology.root];
        while let Some(j) = self.child_junction(*path.last().unwrap()) {
            let next = self.topology.junction_daughters[j]
                .iter()
                .copied()
                .max_by(|&a, &b| self.geometry[a].area0_cm2[0].total_cmp(&self.geometry[b].area0_cm2[0]))
                .expect("a junction has daughters");
            path.push(next);
        }
        path
    }

    /// Distance along the tree from the root's proximal end to the proximal end of each segment of `path` (cm),
    /// counting the junctions' entry lengths, and the linear travel time ∫dx/c0 over the same stretch (s).
    pub fn path_distances(&self, path: &[usize]) -> Vec<(f64, f64)> {
        let mut out = vec![(0.0, 0.0)];
        let (mut x, mut t) = (0.0, 0.0);
        for w in path.windows(2) {
            let (s, next) = (w[0], w[1]);
            let g = &self.geometry[s];
            x += g.length_cm;
            t += (0..g.nodes() - 1).map(|j| g.dx_cm * 0.5 * (1.0 / g.c0_cm_s[j] + 1.0 / g.c0_cm_s[j + 1])).sum::<f64>();
            let j = self.child_junction(s).expect("consecutive path segments meet at a junction");
            let junction = &self.description.junctions[j];
            let k = self.topology.junction_daughters[j].iter().position(|&d| d == next).expect("on the path");
            let (xp, xd) = (junction.parent_entry_length_cm, junction.daughters[k].entry_length_cm);
            x += xp + xd;
            t += xp / g.c0_cm_s[g.nodes() - 1] + xd / self.geometry[next].c0_cm_s[0];
            // A stenosis's length is not simulated, but the path runs through it (at the parent's end speed).
            if let Some(st) = &junction.stenosis {
                x += st.length_cm;
                t += st.length_cm / g.c0_cm_s[g.nodes() - 1];
            }
            out.push((x, t));
        }
        out
    }

    /// Distance along the tree from the root's proximal end to a named site (cm), junction entry lengths
    /// included (as [`Self::path_distances`]): the path length a foot-to-foot PWV between two sites divides by.
    pub fn site_distance_cm(&self, name: &str) -> Option<f64> {
        let site = self.description.sites.iter().find(|s| s.name == name)?;
        let s = self.segment_index(site.segment)?;
        let mut path = vec![s];
        while let Some(j) = self.parent_junction(*path.last().expect("not empty")) {
            path.push(self.junction_segments(j).0);
            if path.len() > self.geometry.len() {
                return None;
            }
        }
        path.reverse();
        let (to_segment, _) = *self.path_distances(&path).last()?;
        Some(to_segment + site.fraction * self.geometry[s].length_cm)
    }

    /// Location of a named measurement site: segment index and (fractional) node position.
    pub fn site_location(&self, name: &str) -> Option<(usize, f64)> {
        let site = self.description.sites.iter().find(|s| s.name == name)?;
        let s = self.segment_index(site.segment)?;
        Some((s, site.fraction * (self.geometry[s].nodes() - 1) as f64))
    }
}

#[cfg(test)]
mod tests;
