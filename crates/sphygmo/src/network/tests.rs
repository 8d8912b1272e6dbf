//! Tests of the description, validation and derived quantities against the thesis's tables.

use super::*;
use crate::units::{cgs_to_ml_per_mmhg, mmhg_to_dyn_cm2};
use approx::assert_relative_eq;

/// Table 3.4, "calculated Q" (ml/s), elements 1..28.
const TABLE_3_4: [f64; 28] = [
    100.82, 54.00, 42.36, 16.47, 7.64, 4.07, 0.93, 22.43, 12.56, 9.88, 9.88, 14.51, 1.19, 2.74, 4.58, 5.30, 5.30, 4.58,
    2.74, 1.19, 11.63, 5.15, 15.59, 1.19, 3.57, 1.72, 0.29, 0.64,
];

#[test]
fn standard_case_reproduces_table_3_4_flows() {
    let net = standard_case();
    for (i, expected) in TABLE_3_4.iter().enumerate() {
        let s = net.segment_index(i as u32 + 1).unwrap();
        let q = net.inflow_ml_s(s);
        assert!((q - expected).abs() <= 0.02, "element {}: Q = {q:.3} ml/s, Table 3.4 gives {expected}", i + 1);
    }
}

#[test]
fn aortic_root_wave_speed_matches_design() {
    let net = standard_case();
    let c0 = net.geometry()[net.root()].c0_cm_s[0];
    assert!((460.0..=467.0).contains(&c0), "c0 at the aortic root = {c0} cm/s");
    // DESIGN §3: 464.5 cm/s.
    assert_relative_eq!(c0, 464.5, epsilon = 0.2);
}

#[test]
fn thickness_law_reproduces_the_taper_test_wave_speeds() {
    // Section 3.2.2: E = 4e6 dyn/cm², c0 = 466.3 cm/s at A = 6.04 cm² and 468.0 cm/s at A = 5.56 cm².
    let d = standard_case_description();
    let c = |a: f64| {
        let r = (a / std::f64::consts::PI).sqrt();
        let w = d.wall.as_ref().unwrap();
        let h = w.thickness_slope * r + w.thickness_intercept_cm;
        (4.0e6 * h / (2.0 * d.blood.density_g_cm3 * r)).sqrt()
    };
    assert_relative_eq!(c(6.04), 466.3, epsilon = 0.15);
    assert_relative_eq!(c(5.56), 468.0, epsilon = 0.15);
}

#[test]
fn grid_follows_section_3_1_2() {
    let net = standard_case();
    for (s, g) in net.geometry().iter().enumerate() {
        assert!(g.nodes() >= 3, "segment {s} has {} nodes", g.nodes());
        assert!(g.dx_cm <= 1.0 / 0.66 && g.dx_cm > 0.0, "segment {s}: dx = {}", g.dx_cm);
        assert_relative_eq!(g.dx_cm * (g.nodes() - 1) as f64, g.length_cm, epsilon = 1e-12);
    }
    // Element 2 (18.5 cm, junctions at both ends) simulates 17.5 cm; element 1 (root) 5.0 cm; element 13 22.7 cm.
    let len = |id| net.geometry()[net.segment_index(id).unwrap()].length_cm;
    assert_relative_eq!(len(2), 17.5);
    assert_relative_eq!(len(1), 5.0);
    assert_relative_eq!(len(13), 22.7);
    // Element 21 (coeliac, 1 cm, 0.5 cm simulated) gets the minimum 3 nodes, dx = 0.25 cm.
    let g21 = &net.geometry()[net.segment_index(21).unwrap()];
    assert_eq!(g21.nodes(), 3);
    assert_relative_eq!(g21.dx_cm, 0.25);
}

#[test]
fn leakage_carries_the_flow_lost_along_each_segment() {
    let net = standard_case();
    let d = net.description();
    let dp = mmhg_to_dyn_cm2(d.reference.pressure_mmhg - d.reference.venous_pressure_mmhg);
    for (s, g) in net.geometry().iter().enumerate() {
        let n = g.nodes();
        let lost = g.murray_flow_ml_s[0] - g.murray_flow_ml_s[n - 1];
        // Steady MacCormack continuity at interior nodes: (Q[j+1] − Q[j−1])/(2dx) + Ψ[j] = 0 exactly.
        for j in 1..n - 1 {
            let flux = (g.murray_flow_ml_s[j + 1] - g.murray_flow_ml_s[j - 1]) / (2.0 * g.dx_cm);
            assert_relative_eq!(flux + g.leakage_coefficient[j] * dp, 0.0, epsilon = 1e-12);
        }
        assert!(g.leakage_coefficient.iter().all(|&phi| phi >= 0.0), "segment {s} has negative leakage");
        if d.segments[s].murray_k_per_s == 0.0 {
            assert_eq!(lost, 0.0, "segment {s} has K = 0 and must not leak");
        }
    }
}

#[test]
fn mass_balances_at_every_junction_and_overall() {
    let net = standard_case();
    for j in 0..net.junctions().len() {
        let (p, ds) = net.junction_segments(j);
        let gp = &net.geometry()[p];
        let out: f64 = ds
            .iter()
            .map(|&d| {
                let factor = if net.segments()[d].mirrored { 2.0 } else { 1.0 };
                factor * net.inflow_ml_s(d)
            })
            .sum();
        assert_relative_eq!(gp.murray_flow_ml_s[gp.nodes() - 1], out, epsilon = 1e-12);
    }
    // Cardiac output = terminal outflows + leakage, every segment counted as often as it stands for.
    let mut sink = 0.0;
    for (s, g) in net.geometry().iter().enumerate() {
        sink += net.multiplicity(s) * (g.murray_flow_ml_s[0] - g.murray_flow_ml_s[g.nodes() - 1]);
    }
    for t in net.terminals() {
        sink += net.multiplicity(t.segment) * t.flow_ml_s;
    }
    assert_relative_eq!(sink, net.total_flow_ml_s(), epsilon = 1e-9);
}

#[test]
fn terminals_are_matched_and_pass_their_murray_flow() {
    let net = standard_case();
    let d = net.description();
    let rho = d.blood.density_g_cm3;
    let dp = mmhg_to_dyn_cm2(d.reference.pressure_mmhg - d.reference.venous_pressure_mmhg);
    assert_eq!(net.terminals().len(), 16);
    for t in net.terminals() {
        let g = &net.geometry()[t.segment];
        let last = g.nodes() - 1;
        assert_relative_eq!(t.z0_cgs, rho * g.c0_cm_s[last] / g.area0_cm2[last], epsilon = 1e-9);
        assert_relative_eq!(dp / (t.z0_cgs + t.resistance_cgs), g.murray_flow_ml_s[last], max_relative = 1e-12);
        assert_relative_eq!(t.resistance_cgs * t.compliance_cgs, 0.35, epsilon = 1e-12);
        assert!(t.resistance_cgs > t.z0_cgs, "Rs should dominate Z0");
    }
    // Radial (element 13): Q = 294·r³ with A = 0.08 cm².
    let r13 = net.terminals().iter().find(|t| net.segments()[t.segment].id == 13).unwrap();
    assert_relative_eq!(r13.flow_ml_s, 294.0 * (0.08 / std::f64::consts::PI).powf(1.5), epsilon = 1e-9);
}

#[test]
fn arterial_compliance_is_physiological() {
    // Adult total arterial compliance is about 1–2.5 ml/mmHg; the thesis's own model gave 0.002 cm⁵/dyn = 2.7.
    let net = standard_case();
    let total = cgs_to_ml_per_mmhg(net.total_arterial_compliance_cgs());
    let tree = cgs_to_ml_per_mmhg(net.tree_compliance_cgs());
    assert!((0.8..=3.0).contains(&total), "total arterial compliance {total} ml/mmHg");
    assert!(tree > 0.2 && tree < total, "tree compliance {tree} ml/mmHg");
}

#[test]
fn mirroring_doubles_the_legs_and_kidneys() {
    let net = standard_case();
    let m = |id| net.multiplicity(net.segment_index(id).unwrap());
    assert_eq!(m(1), 1.0);
    assert_eq!(m(22), 2.0);
    for leg in [5, 6, 7, 25, 26, 27, 28] {
        assert_eq!(m(leg), 2.0, "element {leg}");
    }
}

#[test]
fn sites_resolve() {
    let net = standard_case();
    let (s, pos) = net.site_location("aortic root").unwrap();
    assert_eq!((s, pos), (net.root(), 0.0));
    let (s, pos) = net.site_location("radial").unwrap();
    assert_eq!(net.segments()[s].id, 19);
    assert_relative_eq!(pos, 0.5 * (net.geometry()[s].nodes() - 1) as f64);
    assert!(net.site_location("nowhere").is_none());
}

#[test]
fn description_round_trips_through_toml() {
    let d = standard_case_description();
    let text = toml::to_string(&d).unwrap();
    assert_eq!(parse_toml(&text).unwrap(), d);
}

// ---- Broken descriptions: each must be refused with a message naming the element. ----

fn broken(edit: impl FnOnce(&mut NetworkDescription)) -> Vec<Problem> {
    let mut d = standard_case_description();
    edit(&mut d);
    match Network::new(d) {
        Err(NetworkError::Invalid(problems)) => problems,
        Err(e) => panic!("expected validation problems, got {e}"),
        Ok(_) => panic!("a broken network was accepted"),
    }
}

fn assert_mentions(problems: &[Problem], needle: &str) {
    let all: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
    assert!(all.iter().any(|m| m.contains(needle)), "no problem mentions {needle:?}: {all:#?}");
}

#[test]
fn refuses_duplicate_and_unknown_ids() {
    let p = broken(|d| d.segments[5].id = 5);
    assert_mentions(&p, "segment 5, field `id`: duplicate id");
    let p = broken(|d| d.junctions[0].daughters[1].segment = 99);
    assert_mentions(&p, "junction 1, daughter 2, field `segment`: unknown segment id 99");
    let p = broken(|d| d.terminals[0].segment = 77);
    assert_mentions(&p, "terminal on segment 77");
}

#[test]
fn refuses_two_parents_cycles_and_disconnected_parts() {
    // Segment 13 also claimed by junction 12.
    let p = broken(|d| d.junctions[11].daughters[0].segment = 13);
    assert_mentions(&p, "has two parents");
    // A cycle: junction 2's daughter 3 replaced by segment 1 (the root).
    let p = broken(|d| d.junctions[1].daughters[0].segment = 1);
    assert!(p.iter().any(|x| x.to_string().contains("cycle") || x.to_string().contains("root")), "{p:#?}");
    // Disconnected: junction 8 removed, so 9, 10 and below hang free and 8 is a leaf.
    let p = broken(|d| {
        d.junctions.remove(7);
    });
    assert_mentions(&p, "segment 9 (\"r brachial\"): is disconnected");
    assert_mentions(&p, "segment 8 (\"brachiocephalic\"): is a leaf");
}

#[test]
fn refuses_bad_numbers() {
    let p = broken(|d| d.segments[3].length_cm = 0.0);
    assert_mentions(&p, "segment 4 (\"abdominal aorta\"), field `length_cm`: must be a positive number");
    let p = broken(|d| d.segments[12].distal_area_cm2 = -0.1);
    assert_mentions(&p, "field `distal_area_cm2`");
    let p = broken(|d| d.junctions[2].daughters[0].contraction = 1.5);
    assert_mentions(&p, "junction 3, daughter 1, field `contraction`: must lie in");
    let p = broken(|d| d.segments[20].length_cm = 0.4);
    assert_mentions(&p, "segment 21 (\"coeliac\"), field `length_cm`: 0.4 cm is used up");
}

#[test]
fn refuses_terminals_in_the_wrong_place() {
    let p = broken(|d| d.terminals[0].segment = 9);
    assert_mentions(&p, "has daughters");
    let p = broken(|d| {
        d.terminals.pop();
    });
    assert_mentions(&p, "segment 28 (\"peroneal\"): is a leaf");
    let p = broken(|d| d.junctions[5].daughters.clear());
    assert_mentions(&p, "junction 6, field `daughter`: has no daughters");
}

#[test]
fn parse_errors_carry_line_and_column() {
    let text = STANDARD_CASE_TOML.replace("length_cm = 5.5", "length_cm = \"long\"");
    let e = parse_toml(&text).unwrap_err().to_string();
    assert!(e.contains("line") && e.contains("column"), "{e}");
    let text = STANDARD_CASE_TOML.replace("murray_k_per_s = 294.0", "muray_k_per_s = 294.0");
    let e = parse_toml(&text).unwrap_err().to_string();
    assert!(e.contains("muray_k_per_s"), "unknown field not named: {e}");
    let e = parse_toml_bytes(b"name = \"x\"\n\xff\xfe\x00junk").unwrap_err().to_string();
    assert!(e.contains("line 2, column 1"), "{e}");
}

#[test]
fn main_path_follows_the_aorta_into_the_leg() {
    let net = standard_case();
    let ids: Vec<u32> = net.main_path().iter().map(|&s| net.segments()[s].id).collect();
    assert_eq!(ids, vec![1, 2, 3, 4, 5, 6, 26]);
    let d = net.path_distances(&net.main_path());
    // Element 2 starts after element 1's 5 cm and the junction's 0.5 + 0.5 cm.
    assert!((d[1].0 - 6.0).abs() < 1e-12);
    // Travel time over element 1 alone is about 5 cm / 470 cm/s.
    assert!((d[1].1 - (5.0 / 470.0 + 0.5 / 475.8 + 0.5 / 478.0)).abs() < 2e-4, "{:?}", d[1]);
    assert!(d.windows(2).all(|w| w[1].0 > w[0].0 && w[1].1 > w[0].1));
}

#[test]
fn refuses_incomplete_kelvin_voigt_walls_and_conflicting_thickness() {
    use crate::network::{FrictionChoice, Physics, ThicknessLaw, WallChoice};
    let physics = |wall, b0: Option<f64>, b1: Option<f64>| Physics {
        friction: FrictionChoice::Poiseuille,
        profile_gamma: None,
        wall,
        kelvin_voigt_b0_dyn_s_cm: b0,
        kelvin_voigt_b1_dyn_s: b1,
    };
    let p = broken(|d| d.physics = Some(physics(WallChoice::KelvinVoigt, Some(600.0), None)));
    assert_mentions(&p, "`kelvin_voigt_b1_dyn_s`: is needed with wall = \"kelvin-voigt\"");
    let p = broken(|d| d.physics = Some(physics(WallChoice::Elastic, Some(600.0), Some(150.0))));
    assert_mentions(&p, "`kelvin_voigt_b0_dyn_s_cm`: applies only with wall = \"kelvin-voigt\"");
    let p = broken(|d| d.physics = Some(physics(WallChoice::KelvinVoigt, Some(-1.0), Some(150.0))));
    assert_mentions(&p, "kelvin_voigt_b0_dyn_s_cm");
    let p = broken(|d| {
        d.segments[0].wall_thickness_cm = Some(0.1);
        d.segments[0].thickness_law = Some(ThicknessLaw::Openbf);
    });
    assert_mentions(&p, "give either `wall_thickness_cm` or `thickness_law`, not both");
    // A complete Kelvin–Voigt wall is accepted.
    let mut d = standard_case_description();
    d.physics = Some(physics(WallChoice::KelvinVoigt, Some(600.0), Some(150.0)));
    Network::new(d).expect("a complete Kelvin–Voigt wall");
}

/// A chain of `n` segments, each the only daughter of the one before, the last with a terminal; `mirrored` on all
/// but the root.
fn mirrored_chain(n: u32) -> NetworkDescription {
    let mut d = standard_case_description();
    let template = d.segments[0].clone();
    d.segments = (1..=n)
        .map(|id| Segment { id, name: format!("link {id}"), length_cm: 2.0, mirrored: id > 1, ..template.clone() })
        .collect();
    d.junctions = (1..n)
        .map(|id| Junction {
            id,
            parent: id,
            parent_entry_length_cm: 0.0,
            daughters: vec![Daughter { segment: id + 1, contraction: 1.0, entry_length_cm: 0.0, pedley_c: 0.0 }],
            stenosis: None,
        })
        .collect();
    let mut terminal = d.terminals[0].clone();
    terminal.segment = n;
    terminal.resistance_pru = Some(1.0);
    d.terminals = vec![terminal];
    d.sites.clear();
    d
}

#[test]
fn refuses_mirroring_nested_beyond_the_limit_and_a_mirrored_root() {
    // 10 nested mirrorings (1024 copies) are allowed, 11 are not.
    Network::new(mirrored_chain(11)).expect("1024 copies");
    let p = match Network::new(mirrored_chain(12)) {
        Err(NetworkError::Invalid(p)) => p,
        other => panic!("expected problems, got {other:?}"),
    };
    assert_mentions(&p, "segment 12 (\"link 12\"), field `mirrored`: stands for 2048 anatomical copies");
    let p = broken(|d| d.segments[0].mirrored = true);
    assert_mentions(
        &p,
        "segment 1 (\"ascending aorta\"), field `mirrored`: the root segment (fed by the heart) cannot",
    );
}

#[test]
fn grid_limits_are_checked_before_allocation() {
    // 1e30 cm is out of range; within range, 1000 cm at 1e-3 cm is 1e6 nodes in one segment.
    let p = broken(|d| d.segments[3].length_cm = 1e30);
    assert_mentions(&p, "segment 4 (\"abdominal aorta\"), field `length_cm`: must lie in [0.01, 1000] cm, got 1e30 cm");
    let p = broken(|d| {
        d.grid.target_dx_cm = 1e-3;
        d.segments[3].length_cm = 1000.0;
    });
    assert_mentions(&p, "more than the limit of 100000 nodes per segment");
    let p = broken(|d| d.segments[3].grid_intervals = Some(usize::MAX));
    assert_mentions(&p, "field `grid_intervals`: 18446744073709551615 intervals give 18446744073709551616 nodes");
    // Every segment within its limit, the network over the total.
    let p = broken(|d| d.segments.iter_mut().for_each(|s| s.grid_intervals = Some(50_000)));
    assert_mentions(&p, "nodes over the 28 segments, more than the limit of 1000000 in total");
}

#[test]
fn range_messages_name_value_and_unit() {
    let p = broken(|d| d.heart.as_mut().unwrap().sinus_compliance_ml_mmhg = 1e9);
    assert_mentions(&p, "heart, field `sinus_compliance_ml_mmhg`: must lie in [0.005, 1] ml/mmHg, got 1e9 ml/mmHg");
    let p = broken(|d| d.blood.viscosity_poise = f64::NAN);
    assert_mentions(&p, "blood, field `viscosity_poise`: must be a finite number, got NaN");
    let p = broken(|d| d.junctions[0].daughters[0].pedley_c = 1e308);
    assert_mentions(&p, "junction 1, daughter 1, field `pedley_c`: must lie in [0, 100], got 1e308");
}

#[test]
fn site_distances_follow_the_tree() {
    // The standard case: the carotid site halfway along the left common carotid (10 cm simulated), the femoral
    // halfway along the femoral (42.2 cm); junction entry lengths 0.5 cm on each side.
    let n = Network::standard();
    let root = n.site_distance_cm("aortic root").unwrap();
    assert_eq!(root, 0.0);
    let carotid = n.site_distance_cm("carotid").unwrap();
    assert!((carotid - (5.0 + 1.0 + 5.0)).abs() < 1e-9, "{carotid}");
    let femoral = n.site_distance_cm("femoral").unwrap();
    // 5 + 17.5 + 3.3 + 8.6 + 18.2 simulated, four junctions of 2 × 0.5 cm, then 21.1 cm into the femoral.
    assert!((femoral - (5.0 + 17.5 + 3.3 + 8.6 + 18.2 + 5.0 + 21.1)).abs() < 1e-9, "{femoral}");
    assert_eq!(n.site_distance_cm("nowhere"), None);
}
