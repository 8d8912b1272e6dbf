//! Structural validation of a network description: ids, connectivity (a tree rooted at the heart), and the ranges
//! of every number ([`super::limits`]). Every problem found is reported with the element and the field it concerns,
//! in the description's units; validation does not stop at the first.

use super::description::NetworkDescription;
use super::limits::{self, Limit};
use super::Topology;
use std::collections::{HashMap, VecDeque};
use std::fmt;

/// One problem in a description: where (an element, in the user's numbering) and what.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The element concerned, e.g. `segment 12 ("l brachial")`, `junction 3`, `terminal on segment 13`.
    pub location: String,
    /// The field concerned, if one is.
    pub field: Option<String>,
    pub message: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.field {
            Some(field) => write!(f, "{}, field `{}`: {}", self.location, field, self.message),
            None => write!(f, "{}: {}", self.location, self.message),
        }
    }
}

/// Collects problems as they are found.
#[derive(Default)]
pub(crate) struct Problems(pub Vec<Problem>);

impl Problems {
    pub fn add(&mut self, location: impl Into<String>, field: Option<&str>, message: impl Into<String>) {
        self.0.push(Problem { location: location.into(), field: field.map(str::to_string), message: message.into() });
    }

    /// A number that must be finite and within its documented range, in the unit the range names.
    pub fn limit(&mut self, location: &str, field: &str, value: f64, limit: &Limit) {
        if let Some(why) = limit.violation(value) {
            self.add(location, Some(field), why);
        }
    }
}

pub(crate) fn segment_label(d: &NetworkDescription, index: usize) -> String {
    let s = &d.segments[index];
    format!("segment {} (\"{}\")", s.id, s.name)
}

/// Check the description and build its topology, or list every problem.
pub(crate) fn validate(d: &NetworkDescription) -> Result<Topology, Vec<Problem>> {
    let mut p = Problems::default();
    check_scalars(d, &mut p);

    // Segment ids.
    let mut index_of: HashMap<u32, usize> = HashMap::new();
    for (i, s) in d.segments.iter().enumerate() {
        if let Some(&first) = index_of.get(&s.id) {
            p.add(
                format!("segment {}", s.id),
                Some("id"),
                format!("duplicate id: segments \"{}\" and \"{}\" both use it", d.segments[first].name, s.name),
            );
        } else {
            index_of.insert(s.id, i);
        }
        check_segment(d, i, &mut p);
    }
    if d.segments.is_empty() {
        p.add("network", None, "has no [[segment]]");
    }

    let n = d.segments.len();
    let mut parent_junction: Vec<Option<usize>> = vec![None; n];
    let mut child_junction: Vec<Option<usize>> = vec![None; n];
    let mut junction_parent = Vec::with_capacity(d.junctions.len());
    let mut junction_daughters = Vec::with_capacity(d.junctions.len());
    let mut junction_ids: HashMap<u32, usize> = HashMap::new();

    for (j, junction) in d.junctions.iter().enumerate() {
        let loc = format!("junction {}", junction.id);
        if junction_ids.insert(junction.id, j).is_some() {
            p.add(&loc, Some("id"), "duplicate junction id");
        }
        p.limit(&loc, "parent_entry_length_cm", junction.parent_entry_length_cm, &limits::ENTRY_LENGTH);
        let parent = index_of.get(&junction.parent).copied();
        match parent {
            None => p.add(&loc, Some("parent"), format!("unknown segment id {}", junction.parent)),
            Some(pi) => {
                if let Some(other) = child_junction[pi] {
                    p.add(
                        &loc,
                        Some("parent"),
                        format!(
                            "{} is already the parent of junction {}; a segment ends in one junction",
                            segment_label(d, pi),
                            d.junctions[other].id
                        ),
                    );
                } else {
                    child_junction[pi] = Some(j);
                }
            }
        }
        if junction.daughters.is_empty() {
            p.add(&loc, Some("daughter"), "has no daughters: a junction needs at least one [[junction.daughter]]");
        }
        let mut daughters = Vec::with_capacity(junction.daughters.len());
        for (k, daughter) in junction.daughters.iter().enumerate() {
            let dloc = format!("junction {}, daughter {}", junction.id, k + 1);
            p.limit(&dloc, "contraction", daughter.contraction, &limits::CONTRACTION);
            p.limit(&dloc, "entry_length_cm", daughter.entry_length_cm, &limits::ENTRY_LENGTH);
            p.limit(&dloc, "pedley_c", daughter.pedley_c, &limits::PEDLEY_C);
            let Some(&di) = index_of.get(&daughter.segment) else {
                p.add(&dloc, Some("segment"), format!("unknown segment id {}", daughter.segment));
                continue;
            };
            if Some(di) == parent {
                p.add(&dloc, Some("segment"), format!("{} is its own daughter: a cycle", segment_label(d, di)));
                continue;
            }
            if let Some(other) = parent_junction[di] {
                let other_id = d.junctions[other].id;
                let what = if other == j {
                    "is listed twice in this junction (list a mirrored pair once and set `mirrored = true` on the segment)".to_string()
                } else {
                    format!("has two parents: it is a daughter of junctions {other_id} and {}", junction.id)
                };
                p.add(&dloc, Some("segment"), format!("{} {what}", segment_label(d, di)));
                continue;
            }
            parent_junction[di] = Some(j);
            daughters.push(di);
        }
        if let Some(st) = &junction.stenosis {
            p.limit(&loc, "stenosis.length_cm", st.length_cm, &limits::LESION_LENGTH);
            p.limit(
                &loc,
                "stenosis.area_reduction_percent",
                st.area_reduction_percent,
                &limits::STENOSIS_AREA_REDUCTION,
            );
            if junction.daughters.len() != 1 {
                p.add(
                    &loc,
                    Some("stenosis"),
                    format!("a stenosis junction joins one parent to one daughter, got {}", junction.daughters.len()),
                );
            }
            if let Some(&di) = daughters.first() {
                if d.segments[di].mirrored {
                    p.add(
                        &loc,
                        Some("stenosis"),
                        format!(
                            "the daughter of a stenosis junction, {}, cannot be mirrored (mirror the parent instead)",
                            segment_label(d, di)
                        ),
                    );
                }
            }
        }
        junction_parent.push(parent.unwrap_or(usize::MAX));
        junction_daughters.push(daughters);
    }

    // Terminals.
    let mut terminal: Vec<Option<usize>> = vec![None; n];
    for (t, term) in d.terminals.iter().enumerate() {
        let loc = format!("terminal on segment {}", term.segment);
        let Some(&si) = index_of.get(&term.segment) else {
            p.add(&loc, Some("segment"), format!("unknown segment id {}", term.segment));
            continue;
        };
        if terminal[si].is_some() {
            p.add(&loc, Some("segment"), format!("{} has two terminals", segment_label(d, si)));
        } else {
            terminal[si] = Some(t);
        }
        if let Some(j) = child_junction[si] {
            p.add(
                &loc,
                Some("segment"),
                format!(
                    "{} has daughters (it is the parent of junction {}): a terminal belongs on a leaf",
                    segment_label(d, si),
                    d.junctions[j].id
                ),
            );
        }
        if let Some(r) = term.resistance_pru {
            p.limit(&loc, "resistance_pru", r, &limits::RESISTANCE);
        }
        if let Some(z) = term.characteristic_impedance_pru {
            p.limit(&loc, "characteristic_impedance_pru", z, &limits::CHARACTERISTIC_IMPEDANCE);
        }
        if let Some(rt) = term.reflection_coefficient {
            if !(rt.is_finite() && (-1.0..1.0).contains(&rt)) {
                p.add(&loc, Some("reflection_coefficient"), format!("must lie in [−1, 1), got {rt}"));
            }
            if term.resistance_pru.is_some()
                || term.time_constant_s.is_some()
                || term.compliance_ml_mmhg.is_some()
                || term.characteristic_impedance_pru.is_some()
            {
                p.add(
                    &loc,
                    Some("reflection_coefficient"),
                    "is a terminal of its own: give no windkessel field with it",
                );
            }
            continue;
        }
        match (term.time_constant_s, term.compliance_ml_mmhg) {
            (Some(_), Some(_)) => p.add(&loc, None, "give either `time_constant_s` or `compliance_ml_mmhg`, not both"),
            (None, None) => p.add(&loc, None, "needs `time_constant_s` (Rs·Cs, in s) or `compliance_ml_mmhg`"),
            (Some(tau), None) => p.limit(&loc, "time_constant_s", tau, &limits::TIME_CONSTANT),
            (None, Some(c)) => p.limit(&loc, "compliance_ml_mmhg", c, &limits::TERMINAL_COMPLIANCE),
        }
    }

    // Leaves need terminals.
    for i in 0..n {
        if child_junction[i].is_none() && terminal[i].is_none() {
            p.add(
                segment_label(d, i),
                None,
                "is a leaf (parent of no junction) without a terminal: add a [[terminal]] with `segment = ` its id",
            );
        }
    }

    // The root: the heart's (or the prescribed inlet's) segment, which must have no parent.
    let (root_table, root_id) = match (&d.heart, &d.inlet) {
        (Some(h), None) => ("heart", Some(h.segment)),
        (None, Some(i)) => ("inlet", Some(i.segment)),
        (Some(h), Some(_)) => {
            p.add("network", None, "give either [heart] or [inlet] to drive the root, not both");
            ("heart", Some(h.segment))
        }
        (None, None) => {
            p.add("network", None, "needs [heart] (the thesis's ventricle) or [inlet] (a prescribed inflow)");
            // No sentinel id: every u32 is a valid segment id.
            ("heart", None)
        }
    };
    let root = match root_id.and_then(|id| index_of.get(&id)) {
        None => {
            if let Some(id) = root_id {
                p.add(root_table, Some("segment"), format!("unknown segment id {id}"));
            }
            None
        }
        Some(&r) => {
            if let Some(j) = parent_junction[r] {
                p.add(
                    root_table,
                    Some("segment"),
                    format!(
                        "the root {} is a daughter of junction {}: the heart must feed a segment with no parent",
                        segment_label(d, r),
                        d.junctions[j].id
                    ),
                );
            }
            // The root's multiplicity would double the heart's output into a tree that the valve, the sinus and
            // the loop see once: the blood-volume balance then drifts by litres.
            if d.segments[r].mirrored {
                p.add(
                    segment_label(d, r),
                    Some("mirrored"),
                    format!(
                        "the root segment (fed by the {root_table}) cannot be mirrored: there is one aortic root; \
                         set `mirrored = true` on its daughters instead"
                    ),
                );
            }
            Some(r)
        }
    };

    // Cycles: follow parent links upward from every segment.
    let parent_segment =
        |i: usize| -> Option<usize> { parent_junction[i].map(|j| junction_parent[j]).filter(|&pi| pi != usize::MAX) };
    let mut in_cycle = vec![false; n];
    for start in 0..n {
        let mut seen = vec![false; n];
        seen[start] = true;
        let mut i = start;
        while let Some(up) = parent_segment(i) {
            if seen[up] {
                if !in_cycle[start] && up == start {
                    let mut members = vec![d.segments[start].id];
                    let mut k = parent_segment(start).unwrap();
                    while k != start {
                        in_cycle[k] = true;
                        members.push(d.segments[k].id);
                        k = parent_segment(k).unwrap();
                    }
                    in_cycle[start] = true;
                    let list: Vec<String> = members.iter().map(|m| m.to_string()).collect();
                    p.add(
                        segment_label(d, start),
                        None,
                        format!("lies on a cycle of segments {}: the network must be a tree", list.join(" → ")),
                    );
                }
                break;
            }
            seen[up] = true;
            i = up;
        }
    }

    // Reachability from the root (breadth first), and multiplicity.
    let mut order = Vec::with_capacity(n);
    let mut multiplicity = vec![1.0; n];
    if let Some(r) = root {
        let mut reached = vec![false; n];
        let mut queue = VecDeque::from([r]);
        reached[r] = true;
        multiplicity[r] = if d.segments[r].mirrored { 2.0 } else { 1.0 };
        while let Some(i) = queue.pop_front() {
            order.push(i);
            if let Some(j) = child_junction[i] {
                for &di in &junction_daughters[j] {
                    if !reached[di] {
                        reached[di] = true;
                        multiplicity[di] = multiplicity[i] * if d.segments[di].mirrored { 2.0 } else { 1.0 };
                        if multiplicity[di] > limits::MAX_MULTIPLICITY && multiplicity[i] <= limits::MAX_MULTIPLICITY {
                            p.add(
                                segment_label(d, di),
                                Some("mirrored"),
                                format!(
                                    "stands for {} anatomical copies (mirrored segments nested too deep); at most {} \
                                     are allowed",
                                    multiplicity[di],
                                    limits::MAX_MULTIPLICITY
                                ),
                            );
                        }
                        queue.push_back(di);
                    }
                }
            }
        }
        for i in 0..n {
            if !reached[i] && !in_cycle[i] && Some(i) != root {
                p.add(
                    segment_label(d, i),
                    None,
                    format!(
                        "is disconnected: no path of junctions leads to it from the root segment {}",
                        d.segments[r].id
                    ),
                );
            }
        }
    }

    // Sites.
    let mut site_names: HashMap<&str, usize> = HashMap::new();
    let mut site_columns: HashMap<String, &str> = HashMap::new();
    for site in &d.sites {
        let loc = format!("site \"{}\"", site.name);
        if site_names.insert(site.name.as_str(), 0).is_some() {
            p.add(&loc, Some("name"), "duplicate site name");
        } else {
            // Each site becomes columns `{prefix}_pressure_mmhg`, … of the waveform files: two sites may not share a
            // prefix, nor take one the files use for their own columns.
            let prefix = super::column_prefix(&site.name);
            if super::RESERVED_COLUMN_PREFIXES.iter().any(|r| prefix.eq_ignore_ascii_case(r)) {
                p.add(
                    &loc,
                    Some("name"),
                    format!(
                        "would be written as columns `{prefix}_…`, which the waveform files use for their own \
                         (time_s, lv_pressure_mmhg, lv_volume_ml, aortic_valve_flow_ml_s): rename it"
                    ),
                );
            } else if let Some(other) = site_columns.insert(prefix.clone(), site.name.as_str()) {
                p.add(
                    &loc,
                    Some("name"),
                    format!(
                        "would be written as the same columns `{prefix}_…` as site \"{other}\" (column names keep \
                         letters, digits, `_`, `-` and `.`)"
                    ),
                );
            }
        }
        if !index_of.contains_key(&site.segment) {
            p.add(&loc, Some("segment"), format!("unknown segment id {}", site.segment));
        }
        p.limit(&loc, "fraction", site.fraction, &limits::SITE_FRACTION);
    }

    if p.0.is_empty() {
        Ok(Topology {
            root: root.expect("checked above"),
            parent_junction,
            child_junction,
            terminal,
            multiplicity,
            order,
            junction_parent,
            junction_daughters,
        })
    } else {
        Err(p.0)
    }
}

fn check_segment(d: &NetworkDescription, i: usize, p: &mut Problems) {
    let s = &d.segments[i];
    let loc = segment_label(d, i);
    p.limit(&loc, "length_cm", s.length_cm, &limits::LENGTH);
    p.limit(&loc, "proximal_area_cm2", s.proximal_area_cm2, &limits::AREA);
    p.limit(&loc, "distal_area_cm2", s.distal_area_cm2, &limits::AREA);
    p.limit(&loc, "murray_k_per_s", s.murray_k_per_s, &limits::MURRAY_K);
    if s.wall_thickness_cm.is_some() && s.thickness_law.is_some() {
        p.add(&loc, Some("thickness_law"), "give either `wall_thickness_cm` or `thickness_law`, not both");
    }
    if s.thickness_law.is_some() && s.young_modulus_dyn_cm2.is_none() {
        p.add(&loc, Some("thickness_law"), "needs `young_modulus_dyn_cm2`: the thickness enters through E·h");
    }
    if let Some(h) = s.wall_thickness_cm {
        p.limit(&loc, "wall_thickness_cm", h, &limits::WALL_THICKNESS);
        if s.young_modulus_dyn_cm2.is_none() {
            p.add(&loc, Some("wall_thickness_cm"), "needs `young_modulus_dyn_cm2`: the thickness enters through E·h");
        }
    } else if s.young_modulus_dyn_cm2.is_some() && d.wall.is_none() && s.thickness_law.is_none() {
        p.add(
            &loc,
            Some("young_modulus_dyn_cm2"),
            "needs `wall_thickness_cm`, `thickness_law` or a [wall] thickness law",
        );
    }
    if let Some(m) = s.grid_intervals {
        if m < 2 {
            p.add(&loc, Some("grid_intervals"), format!("the MacCormack scheme needs at least 2 intervals, got {m}"));
        } else if m >= limits::MAX_SEGMENT_NODES {
            p.add(
                &loc,
                Some("grid_intervals"),
                format!(
                    "{m} intervals give {} nodes, more than the limit of {} nodes per segment",
                    m as u128 + 1,
                    limits::MAX_SEGMENT_NODES
                ),
            );
        }
    }
    match (s.young_modulus_dyn_cm2, s.wave_speed_cm_s) {
        (Some(_), Some(_)) => p.add(&loc, None, "give either `young_modulus_dyn_cm2` or `wave_speed_cm_s`, not both"),
        (None, None) => p.add(&loc, None, "needs `young_modulus_dyn_cm2` or `wave_speed_cm_s` for its wave speed"),
        (Some(e), None) => p.limit(&loc, "young_modulus_dyn_cm2", e, &limits::YOUNG_MODULUS),
        (None, Some(c)) => p.limit(&loc, "wave_speed_cm_s", c, &limits::WAVE_SPEED),
    }
}

fn check_scalars(d: &NetworkDescription, p: &mut Problems) {
    p.limit("reference", "pressure_mmhg", d.reference.pressure_mmhg, &limits::REFERENCE_PRESSURE);
    p.limit("reference", "venous_pressure_mmhg", d.reference.venous_pressure_mmhg, &limits::VENOUS_PRESSURE);
    // Equal pressures are allowed (openBF's Pext = Pout = 0): the terminals then need given resistances, which
    // the Murray-flow derivation checks.
    if d.reference.venous_pressure_mmhg > d.reference.pressure_mmhg {
        p.add(
            "reference",
            Some("venous_pressure_mmhg"),
            format!(
                "must not exceed the reference pressure {} mmHg, got {}",
                d.reference.pressure_mmhg, d.reference.venous_pressure_mmhg
            ),
        );
    } else if d.heart.is_some() && d.reference.pressure_mmhg - d.reference.venous_pressure_mmhg < 1.0 {
        // A heart drives the flow around a loop: the peripheral resistance (P0 − Pv)/Q, which the lumped model,
        // the space's SVR axis and the baroreflex use, needs a driving pressure.
        p.add(
            "reference",
            Some("venous_pressure_mmhg"),
            format!(
                "must lie at least 1 mmHg below the reference pressure {} mmHg in a network driven by a [heart] (the \
                 peripheral resistance (P0 − Pv)/Q needs a driving pressure), got {}",
                d.reference.pressure_mmhg, d.reference.venous_pressure_mmhg
            ),
        );
    }
    p.limit("blood", "density_g_cm3", d.blood.density_g_cm3, &limits::DENSITY);
    p.limit("blood", "viscosity_poise", d.blood.viscosity_poise, &limits::VISCOSITY);
    if let Some(w) = &d.wall {
        p.limit("wall", "thickness_slope", w.thickness_slope, &limits::THICKNESS_SLOPE);
        p.limit("wall", "thickness_intercept_cm", w.thickness_intercept_cm, &limits::THICKNESS_INTERCEPT);
        if w.thickness_slope == 0.0 && w.thickness_intercept_cm == 0.0 {
            p.add("wall", None, "thickness_slope and thickness_intercept_cm are both zero: the wall has no thickness");
        }
        let b = w.wave_speed_pressure_slope_per_mmhg;
        p.limit("wall", "wave_speed_pressure_slope_per_mmhg", b, &limits::WAVE_SPEED_SLOPE);
        // c(P) = c0·(1 + b·(P − P0)) must stay positive (with a margin) wherever a run can go, or the tube law has
        // no inverse there and the exponential A(P) overflows.
        let p0 = d.reference.pressure_mmhg;
        if limits::WAVE_SPEED_SLOPE.contains(b) && p0.is_finite() {
            let (lo, hi) = limits::PRESSURE_RANGE_MMHG;
            for pressure in [lo, hi] {
                let factor = 1.0 + b * (pressure - p0);
                if factor < limits::MIN_WAVE_SPEED_FACTOR {
                    p.add(
                        "wall",
                        Some("wave_speed_pressure_slope_per_mmhg"),
                        format!(
                            "{b} 1/mmHg makes c(P)/c0 = 1 + b·(P − P0) = {factor:.3} at P = {pressure} mmHg \
                             (P0 = {p0} mmHg); it must stay at least {} over the {lo}…{hi} mmHg a run can reach",
                            limits::MIN_WAVE_SPEED_FACTOR
                        ),
                    );
                    break;
                }
            }
        }
    }
    if let Some(ph) = &d.physics {
        use super::description::FrictionChoice;
        match (ph.friction, ph.profile_gamma) {
            (FrictionChoice::Profile, Some(g)) => p.limit("physics", "profile_gamma", g, &limits::PROFILE_GAMMA),
            (FrictionChoice::Profile, None) => {
                p.add("physics", Some("profile_gamma"), "is needed with friction = \"profile\"")
            }
            (_, Some(_)) => p.add("physics", Some("profile_gamma"), "applies only with friction = \"profile\""),
            (_, None) => {}
        }
        use super::description::WallChoice;
        let kv = [
            ("kelvin_voigt_b0_dyn_s_cm", ph.kelvin_voigt_b0_dyn_s_cm, &limits::KELVIN_VOIGT_B0),
            ("kelvin_voigt_b1_dyn_s", ph.kelvin_voigt_b1_dyn_s, &limits::KELVIN_VOIGT_B1),
        ];
        for (field, value, limit) in kv {
            match (ph.wall, value) {
                (WallChoice::KelvinVoigt, Some(v)) => p.limit("physics", field, v, limit),
                (WallChoice::KelvinVoigt, None) => {
                    p.add("physics", Some(field), "is needed with wall = \"kelvin-voigt\"")
                }
                (_, Some(_)) => p.add("physics", Some(field), "applies only with wall = \"kelvin-voigt\""),
                (_, None) => {}
            }
        }
    }
    if let Some(i) = &d.inlet {
        p.limit("inlet", "period_s", i.period_s, &limits::PERIOD);
        if i.time_s.len() > limits::MAX_INLET_SAMPLES {
            p.add(
                "inlet",
                Some("time_s"),
                format!("has {} samples, more than the limit of {}", i.time_s.len(), limits::MAX_INLET_SAMPLES),
            );
        }
        // The first sample out of range is enough to name; the others are likely the same slip.
        if let Some((k, q)) = i.flow_ml_s.iter().enumerate().find(|(_, q)| !limits::INLET_FLOW.contains(**q)) {
            let why = limits::INLET_FLOW.violation(*q).unwrap_or_default();
            p.add("inlet", Some("flow_ml_s"), format!("sample {} {why}", k + 1));
        }
        match crate::solver::PeriodicWaveform::new(i.period_s, i.time_s.clone(), i.flow_ml_s.clone())
            .and_then(|w| w.with_interpolation(i.interpolation))
        {
            Err(e) => p.add("inlet", None, e.to_string()),
            Ok(w) => {
                // The time average over a period (the waveform is piecewise linear: 2000 points resolve it far
                // below any sample spacing a field recording has). A root inflow that takes blood out of the tree
                // on average is no circulation: the arteries would drain below the venous pressure. A zero mean
                // (a pure oscillation, as the verification's linear-wave cases use) is allowed.
                let n = 2000;
                let mean = (0..n).map(|k| w.at((k as f64 + 0.5) * i.period_s / n as f64)).sum::<f64>() / n as f64;
                let peak = i.flow_ml_s.iter().fold(0.0f64, |m, q| m.max(q.abs()));
                if !(mean >= -1e-6 * peak) {
                    p.add(
                        "inlet",
                        Some("flow_ml_s"),
                        format!(
                            "its mean over the period is {mean:.4} ml/s, out of the tree: a root inflow must carry \
                             blood into the tree (or, for a pure oscillation, none on average)"
                        ),
                    );
                }
            }
        }
        if i.time_s.len() != i.flow_ml_s.len() {
            p.add(
                "inlet",
                Some("flow_ml_s"),
                format!("has {} samples for {} times", i.flow_ml_s.len(), i.time_s.len()),
            );
        }
    }
    match (&d.heart, &d.lumped_loop) {
        (Some(_), None) => p.add("network", None, "a [heart] needs the [loop] that closes the circulation"),
        (None, Some(_)) => p.add(
            "loop",
            None,
            "goes with [heart]; with a prescribed [inlet] the terminals drain to reference.venous_pressure_mmhg",
        ),
        _ => {}
    }
    p.limit("grid", "target_dx_cm", d.grid.target_dx_cm, &limits::TARGET_DX);
    let (min_lo, min_hi) = limits::MIN_NODES;
    if d.grid.min_nodes < min_lo {
        p.add(
            "grid",
            Some("min_nodes"),
            format!("the MacCormack scheme needs at least {min_lo} nodes, got {}", d.grid.min_nodes),
        );
    } else if d.grid.min_nodes > min_hi {
        p.add("grid", Some("min_nodes"), format!("must be at most {min_hi}, got {}", d.grid.min_nodes));
    }
    if let Some(h) = &d.heart {
        check_heart(h, p);
    }
    if let Some(l) = &d.lumped_loop {
        check_loop(l, p);
    }
}

fn check_heart(h: &super::description::Heart, p: &mut Problems) {
    p.limit("heart", "heart_rate_bpm", h.heart_rate_bpm, &limits::HEART_RATE);
    p.limit("heart", "systolic_fraction", h.systolic_fraction, &limits::SYSTOLIC_FRACTION);
    p.limit("heart", "transthoracic_pressure_mmhg", h.transthoracic_pressure_mmhg, &limits::TRANSTHORACIC_PRESSURE);
    p.limit("heart", "sinus_compliance_ml_mmhg", h.sinus_compliance_ml_mmhg, &limits::SINUS_COMPLIANCE);
    p.limit("heart", "valve_inertance_length_radii", h.valve_inertance_length_radii, &limits::VALVE_INERTANCE_LENGTH);
    p.limit("heart", "valve_closing_volume_ml", h.valve_closing_volume_ml, &limits::VALVE_CLOSING_VOLUME);
    for (name, v) in [("heart.left", &h.left), ("heart.right", &h.right)] {
        p.limit(name, "e_max_mmhg_ml", v.e_max_mmhg_ml, &limits::E_MAX);
        p.limit(name, "e_min_mmhg_ml", v.e_min_mmhg_ml, &limits::E_MIN);
        p.limit(name, "v0_ml", v.v0_ml, &limits::V0);
        p.limit(name, "viscosity_s_ml", v.viscosity_s_ml, &limits::VENTRICLE_VISCOSITY);
        if v.e_min_mmhg_ml >= v.e_max_mmhg_ml {
            p.add(
                name,
                Some("e_min_mmhg_ml"),
                format!("must be below e_max_mmhg_ml ({}), got {}", v.e_max_mmhg_ml, v.e_min_mmhg_ml),
            );
        }
    }
}

fn check_loop(l: &super::description::LumpedLoop, p: &mut Problems) {
    p.limit("loop", "initial_venous_pressure_mmhg", l.initial_venous_pressure_mmhg, &limits::INITIAL_VENOUS_PRESSURE);
    let (c, r) = (&limits::LOOP_COMPLIANCE, &limits::LOOP_RESISTANCE);
    for (field, v, limit) in [
        ("venous_compliance_ml_mmhg", l.venous_compliance_ml_mmhg, c),
        ("venous_resistance_pru", l.venous_resistance_pru, r),
        ("right_outflow_resistance_pru", l.right_outflow_resistance_pru, r),
        ("pulmonary_artery_compliance_ml_mmhg", l.pulmonary_artery_compliance_ml_mmhg, c),
        ("pulmonary_artery_resistance_pru", l.pulmonary_artery_resistance_pru, r),
        ("pulmonary_venous_compliance_ml_mmhg", l.pulmonary_venous_compliance_ml_mmhg, c),
        ("pulmonary_venous_resistance_pru", l.pulmonary_venous_resistance_pru, r),
    ] {
        p.limit("loop", field, v, limit);
    }
}
