//! Local lesions on a segment (`[[segment.lesion]]`): what they mean for the network, how they are checked, and how
//! a stenosis turns into the network the solver simulates (DESIGN-NOTES.md, "Local lesions").
//!
//! The thesis (Section 5.1) leaves stenoses and aneurysms out. Here:
//! - a **stenosis** splits its segment into two parts joined by a *stenosis junction* (zero entry lengths, Kc = 1,
//!   C = 0) whose energy equation carries Young and Tsai's lumped pressure drop (`solver::junction`); the stenosis's
//!   own length Ls is taken out of the segment (its volume, As·Ls, is not simulated: it is rigid in the law);
//! - an **aneurysm** stays on its segment and dilates the reference lumen in place (`super::derived`).
//!
//! [`expand`] is a pure rewriting of the description: a segment with k stenoses becomes k + 1 segments (the first
//! keeps the segment's id and name, the others take fresh ids above every id in use) and k stenosis junctions
//! (fresh ids); the junction, terminal and sites that named the segment are moved to the part that now holds them.
//! The rewritten description is itself a valid description, which simulates the same network. A network without
//! stenoses is not rewritten at all.

use super::description::{Daughter, Junction, JunctionStenosis, LesionKind, NetworkDescription, Segment};
use super::limits;
use super::validate::{segment_label, Problems};
use super::Topology;

/// One part of a segment split at its stenoses: its id in the simulated description and the stretch of the original
/// segment it simulates, in cm from the original's proximal end (entry lengths included, as `center_cm`).
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentPart {
    pub id: u32,
    pub from_cm: f64,
    pub to_cm: f64,
}

/// A segment of the user's description split at its stenoses.
#[derive(Debug, Clone, PartialEq)]
pub struct SplitSegment {
    /// The user's id (which the first part keeps).
    pub id: u32,
    /// The parts, proximal to distal.
    pub parts: Vec<SegmentPart>,
}

impl SplitSegment {
    /// The part holding the point at `fraction` (0 = proximal, 1 = distal end) of the original segment's simulated
    /// length, and the point's fraction along that part's. A point inside a stenosis goes to the nearer part's end.
    pub fn locate(&self, fraction: f64) -> (u32, f64) {
        let (lo, hi) = (self.parts[0].from_cm, self.parts[self.parts.len() - 1].to_cm);
        let x = lo + fraction * (hi - lo);
        let distance = |p: &SegmentPart| (p.from_cm - x).max(x - p.to_cm).max(0.0);
        let part = self.parts.iter().min_by(|a, b| distance(a).total_cmp(&distance(b))).expect("at least two parts");
        (part.id, ((x - part.from_cm) / (part.to_cm - part.from_cm)).clamp(0.0, 1.0))
    }
}

/// The entry lengths taken off segment `i`'s proximal and distal ends by its junctions (cm).
pub(crate) fn entry_lengths(d: &NetworkDescription, t: &Topology, i: usize) -> (f64, f64) {
    let proximal = t.parent_junction[i].map_or(0.0, |j| {
        let k = t.junction_daughters[j].iter().position(|&x| x == i).expect("topology is consistent");
        d.junctions[j].daughters[k].entry_length_cm
    });
    let distal = t.child_junction[i].map_or(0.0, |j| d.junctions[j].parent_entry_length_cm);
    (proximal, distal)
}

/// Does the description have any lesion?
pub(crate) fn any(d: &NetworkDescription) -> bool {
    d.segments.iter().any(|s| !s.lesions.is_empty())
}

/// Every problem with the lesions of a structurally valid description: ranges, the fields their kind needs, inside
/// the simulated part of the segment and not overlapping.
pub(crate) fn check(d: &NetworkDescription, t: &Topology, p: &mut Problems) {
    for (i, s) in d.segments.iter().enumerate() {
        let (entry, exit) = entry_lengths(d, t, i);
        let (lo, hi) = (entry + limits::LENGTH.lo, s.length_cm - exit - limits::LENGTH.lo);
        let mut spans: Vec<(f64, f64, usize)> = Vec::new();
        for (k, lesion) in s.lesions.iter().enumerate() {
            let loc = format!("{}, lesion {}", segment_label(d, i), k + 1);
            let before = p.0.len();
            p.limit(&loc, "length_cm", lesion.length_cm, &limits::LESION_LENGTH);
            if !lesion.center_cm.is_finite() {
                p.add(&loc, Some("center_cm"), format!("must be a finite number, got {}", lesion.center_cm));
            }
            let (needed, unwanted, limit) = match lesion.kind {
                LesionKind::Stenosis => (
                    ("area_reduction_percent", lesion.area_reduction_percent),
                    ("dilation_percent", lesion.dilation_percent),
                    &limits::STENOSIS_AREA_REDUCTION,
                ),
                LesionKind::Aneurysm => (
                    ("dilation_percent", lesion.dilation_percent),
                    ("area_reduction_percent", lesion.area_reduction_percent),
                    &limits::ANEURYSM_DILATION,
                ),
            };
            let kind = match lesion.kind {
                LesionKind::Stenosis => "stenosis",
                LesionKind::Aneurysm => "aneurysm",
            };
            match needed.1 {
                Some(v) => p.limit(&loc, needed.0, v, limit),
                None => p.add(&loc, Some(needed.0), format!("is needed for {}", article(kind))),
            }
            if unwanted.1.is_some() {
                p.add(&loc, Some(unwanted.0), format!("is not a field of {} (use `{}`)", article(kind), needed.0));
            }
            if p.0.len() > before {
                continue;
            }
            let (a, b) = (lesion.center_cm - 0.5 * lesion.length_cm, lesion.center_cm + 0.5 * lesion.length_cm);
            if !(a >= lo && b <= hi) {
                p.add(
                    &loc,
                    Some("center_cm"),
                    format!(
                        "the lesion spans {} to {} cm of the segment's {} cm: it must lie within {} to {} cm, the \
                         simulated part clear of the junctions' entry lengths ({entry} cm proximal, {exit} cm distal) \
                         by at least {} cm",
                        limits::show(a),
                        limits::show(b),
                        s.length_cm,
                        limits::show(lo),
                        limits::show(hi),
                        limits::LENGTH.lo
                    ),
                );
                continue;
            }
            spans.push((a, b, k));
        }
        spans.sort_by(|x, y| x.0.total_cmp(&y.0));
        for w in spans.windows(2) {
            let ((_, b1, k1), (a2, _, k2)) = (w[0], w[1]);
            if a2 - b1 < limits::LENGTH.lo {
                p.add(
                    format!("{}, lesion {}", segment_label(d, i), k2 + 1),
                    Some("center_cm"),
                    format!(
                        "overlaps lesion {} (it ends at {} cm, this one starts at {} cm): lesions must be at least {} \
                         cm apart",
                        k1 + 1,
                        limits::show(b1),
                        limits::show(a2),
                        limits::LENGTH.lo
                    ),
                );
            }
        }
    }
}

fn article(kind: &str) -> String {
    if kind.starts_with('a') {
        format!("an {kind}")
    } else {
        format!("a {kind}")
    }
}

/// The description the solver simulates: every stenosis replaced by a split of its segment and a stenosis junction
/// (module docs), and the splits made. A description without stenoses comes back unchanged, with no splits. The
/// description must be structurally valid and its lesions checked ([`check`]).
pub(crate) fn expand(d: &NetworkDescription, t: &Topology) -> (NetworkDescription, Vec<SplitSegment>) {
    let mut out = d.clone();
    let mut splits = Vec::new();
    let mut next_segment_id = d.segments.iter().map(|s| s.id).max().unwrap_or(0) + 1;
    let mut next_junction_id = d.junctions.iter().map(|j| j.id).max().unwrap_or(0) + 1;
    let mut segments: Vec<Segment> = Vec::with_capacity(d.segments.len());
    let mut junctions: Vec<Junction> = Vec::new();
    for (i, s) in d.segments.iter().enumerate() {
        let mut stenoses: Vec<_> = s.lesions.iter().filter(|l| l.kind == LesionKind::Stenosis).collect();
        if stenoses.is_empty() {
            segments.push(s.clone());
            continue;
        }
        stenoses.sort_by(|a, b| a.center_cm.total_cmp(&b.center_cm));
        let (entry, exit) = entry_lengths(d, t, i);
        let simulated = s.length_cm - entry - exit;
        // The anatomical spans of the parts: [0, first stenosis), between stenoses, (last stenosis, L].
        let mut bounds = vec![0.0];
        for st in &stenoses {
            bounds.push(st.center_cm - 0.5 * st.length_cm);
            bounds.push(st.center_cm + 0.5 * st.length_cm);
        }
        bounds.push(s.length_cm);
        let mut parts = Vec::with_capacity(stenoses.len() + 1);
        for k in 0..=stenoses.len() {
            let (span_lo, span_hi) = (bounds[2 * k], bounds[2 * k + 1]);
            let from = if k == 0 { entry } else { span_lo };
            let to = if k == stenoses.len() { s.length_cm - exit } else { span_hi };
            let xi = |x: f64| (x - entry) / simulated;
            let id = if k == 0 { s.id } else { next_segment_id };
            if k > 0 {
                next_segment_id += 1;
            }
            let mut part = s.clone();
            part.id = id;
            if k > 0 {
                part.name = if stenoses.len() == 1 {
                    format!("{} (distal to stenosis)", s.name)
                } else {
                    format!("{} (distal to stenosis {k})", s.name)
                };
                // The pair's copies are counted by the first part's parent junction; the parts below inherit them.
                part.mirrored = false;
            }
            part.length_cm = span_hi - span_lo;
            part.proximal_area_cm2 = s.taper.area_at(s.proximal_area_cm2, s.distal_area_cm2, xi(from));
            part.distal_area_cm2 = s.taper.area_at(s.proximal_area_cm2, s.distal_area_cm2, xi(to));
            part.grid_intervals =
                s.grid_intervals.map(|m| ((m as f64 * (to - from) / simulated).round() as usize).max(2));
            part.lesions = s
                .lesions
                .iter()
                .filter(|l| l.kind == LesionKind::Aneurysm && l.center_cm > span_lo && l.center_cm < span_hi)
                .map(|l| super::Lesion { center_cm: l.center_cm - span_lo, ..l.clone() })
                .collect();
            if k > 0 {
                let st = stenoses[k - 1];
                junctions.push(Junction {
                    id: next_junction_id,
                    parent: parts.last().map_or(s.id, |p: &SegmentPart| p.id),
                    parent_entry_length_cm: 0.0,
                    daughters: vec![Daughter { segment: id, contraction: 1.0, entry_length_cm: 0.0, pedley_c: 0.0 }],
                    stenosis: Some(JunctionStenosis {
                        length_cm: st.length_cm,
                        area_reduction_percent: st.area_reduction_percent.expect("checked"),
                    }),
                });
                next_junction_id += 1;
            }
            parts.push(SegmentPart { id, from_cm: from, to_cm: to });
            segments.push(part);
        }
        splits.push(SplitSegment { id: s.id, parts });
    }
    out.segments = segments;
    for split in &splits {
        let last = split.parts.last().expect("parts").id;
        for j in &mut out.junctions {
            if j.parent == split.id {
                j.parent = last;
            }
        }
        for term in &mut out.terminals {
            if term.segment == split.id {
                term.segment = last;
            }
        }
        for site in &mut out.sites {
            if site.segment == split.id {
                (site.segment, site.fraction) = split.locate(site.fraction);
            }
        }
    }
    out.junctions.extend(junctions);
    (out, splits)
}

#[cfg(test)]
mod tests {
    use crate::network::{standard_case, standard_case_description, Lesion, LesionKind, Network, NetworkError};

    fn stenosis(center_cm: f64, length_cm: f64, percent: f64) -> Lesion {
        Lesion {
            kind: LesionKind::Stenosis,
            center_cm,
            length_cm,
            area_reduction_percent: Some(percent),
            dilation_percent: None,
        }
    }

    fn aneurysm(center_cm: f64, length_cm: f64, percent: f64) -> Lesion {
        Lesion {
            kind: LesionKind::Aneurysm,
            center_cm,
            length_cm,
            area_reduction_percent: None,
            dilation_percent: Some(percent),
        }
    }

    /// The standard case with `lesions` on segment `id`.
    fn with_lesions(id: u32, lesions: Vec<Lesion>) -> Result<Network, NetworkError> {
        let mut d = standard_case_description();
        d.segments.iter_mut().find(|s| s.id == id).expect("segment").lesions = lesions;
        Network::new(d)
    }

    fn problems(r: Result<Network, NetworkError>) -> Vec<String> {
        match r {
            Err(NetworkError::Invalid(p)) => p.iter().map(|p| p.to_string()).collect(),
            Err(e) => panic!("{e}"),
            Ok(_) => panic!("accepted"),
        }
    }

    #[test]
    fn a_network_without_lesions_is_not_rewritten() {
        let net = standard_case();
        assert_eq!(net.description(), net.source_description());
        assert!(net.splits().is_empty());
    }

    #[test]
    fn a_stenosis_splits_its_segment_and_moves_what_named_it() {
        let plain = standard_case();
        let net = with_lesions(11, vec![stenosis(5.5, 2.0, 75.0)]).expect("valid");
        let d = net.description();
        assert_eq!(d.segments.len(), plain.segments().len() + 1);
        assert_eq!(d.junctions.len(), plain.junctions().len() + 1);
        let split = &net.splits()[0];
        assert_eq!((split.id, split.parts[0].id, split.parts[1].id), (11, 11, 29));
        let j = d.junctions.iter().find(|j| j.stenosis.is_some()).expect("a stenosis junction");
        assert_eq!((j.parent, j.daughters[0].segment), (11, 29));
        // Its junction (id 11, to the subclavian side branches) moves to the distal part; the simulated length
        // loses the stenosis's 2 cm.
        assert_eq!(d.junctions.iter().find(|j| j.id == 11).unwrap().parent, 29);
        let length = |n: &Network, id: u32| n.geometry()[n.segment_index(id).unwrap()].length_cm;
        assert!((length(&net, 11) + length(&net, 29) + 2.0 - length(&plain, 11)).abs() < 1e-12);
        // The "carotid" site (fraction 0.5, the stenosis's centre) goes to a part's nearer end: equally near, the
        // proximal one.
        let (s, position) = net.site_location("carotid").expect("site");
        assert_eq!((net.segments()[s].id, position), (11, (net.geometry()[s].nodes() - 1) as f64));
        // Probes by the user's id and fraction land on the right part.
        let probe = |f: f64| net.probe_at(11, f).expect("probe");
        assert_eq!(net.segments()[probe(0.2).segment].id, 11);
        assert_eq!(net.segments()[probe(0.9).segment].id, 29);
        // The rewritten description is itself valid and describes the same grid.
        let again = Network::new(d.clone()).expect("valid");
        assert_eq!(again.node_count(), net.node_count());
        // Segment 11's stenosis is on the description's mean-flow path: the Murray flows are unchanged.
        assert_eq!(
            net.inflow_ml_s(net.segment_index(11).unwrap()),
            plain.inflow_ml_s(plain.segment_index(11).unwrap())
        );
    }

    #[test]
    fn bad_lesions_are_reported_with_segment_and_field() {
        let p = problems(with_lesions(11, vec![stenosis(5.5, 2.0, 0.0)]));
        assert!(p[0].contains("segment 11 (\"l common carotid\"), lesion 1, field `area_reduction_percent`"), "{p:?}");
        let p = problems(with_lesions(11, vec![stenosis(5.5, 2.0, 99.5)]));
        assert!(p[0].contains("area_reduction_percent") && p[0].contains("99"), "{p:?}");
        // Into the 0.5 cm entry length of its parent junction.
        let p = problems(with_lesions(11, vec![stenosis(1.2, 2.0, 50.0)]));
        assert!(p[0].contains("field `center_cm`") && p[0].contains("entry lengths (0.5 cm proximal"), "{p:?}");
        // Past the distal end.
        let p = problems(with_lesions(11, vec![stenosis(10.5, 2.0, 50.0)]));
        assert!(p[0].contains("spans 9.5 to 11.5 cm"), "{p:?}");
        let p = problems(with_lesions(11, vec![stenosis(4.0, 2.0, 50.0), stenosis(5.5, 2.0, 50.0)]));
        assert!(p[0].contains("lesion 2, field `center_cm`: overlaps lesion 1"), "{p:?}");
        let mut wrong = stenosis(5.5, 2.0, 50.0);
        wrong.dilation_percent = Some(20.0);
        let p = problems(with_lesions(11, vec![wrong]));
        assert!(p[0].contains("field `dilation_percent`: is not a field of a stenosis"), "{p:?}");
        let mut missing = aneurysm(5.5, 2.0, 50.0);
        missing.dilation_percent = None;
        let p = problems(with_lesions(11, vec![missing]));
        assert!(p[0].contains("field `dilation_percent`: is needed for an aneurysm"), "{p:?}");
        // 2 cm at the standard grid's 1 cm spacing is too coarse for an aneurysm's bump.
        let p = problems(with_lesions(11, vec![aneurysm(5.5, 2.0, 100.0)]));
        assert!(p[0].contains("lesion 1, field `length_cm`: the aneurysm spans"), "{p:?}");
        let p = problems(with_lesions(11, vec![stenosis(5.5, 0.0, 50.0)]));
        assert!(p[0].contains("field `length_cm`"), "{p:?}");
    }

    #[test]
    fn a_mirrored_segment_keeps_its_copies_in_both_parts() {
        // Segment 5 (the common iliac pair) is mirrored.
        let plain = standard_case();
        let i = plain.segment_index(5).unwrap();
        assert_eq!(plain.multiplicity(i), 2.0);
        let net = with_lesions(5, vec![stenosis(10.0, 2.0, 50.0)]).expect("valid");
        assert!(net.description().segments[i].mirrored && !net.description().segments[i + 1].mirrored);
        for part in &net.splits()[0].parts {
            assert_eq!(net.multiplicity(net.segment_index(part.id).unwrap()), 2.0);
        }
    }

    #[test]
    fn an_aneurysm_dilates_the_lumen_but_not_the_murray_flow() {
        let plain = standard_case();
        // Segment 12, the left brachial (44.4 cm, tapered, with leakage): 8 cm at 1 cm spacing, doubled area.
        let net = with_lesions(12, vec![aneurysm(20.0, 8.0, 100.0)]).expect("valid");
        let (i, k) = (net.segment_index(12).unwrap(), plain.segment_index(12).unwrap());
        let (g, g0) = (&net.geometry()[i], &plain.geometry()[k]);
        assert_eq!(g.murray_flow_ml_s, g0.murray_flow_ml_s);
        assert_eq!(g.leakage_coefficient, g0.leakage_coefficient);
        // The node nearest the centre (x = 0.5 entry length + j·dx ≈ 20 cm) is about doubled; the ends are not.
        let j = ((20.0 - 0.5) / g.dx_cm).round() as usize;
        let ratio = g.area0_cm2[j] / g0.area0_cm2[j];
        assert!(ratio > 1.95 && ratio <= 2.0, "{ratio}");
        assert_eq!(g.area0_cm2[0], g0.area0_cm2[0]);
        assert!(net.tree_compliance_cgs() > plain.tree_compliance_cgs());
    }
}
