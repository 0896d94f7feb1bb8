//! Read -> write -> read gives the same model (nodes, elements, sets, materials, sections,
//! steps with their `INC=` and `*CONTROLS`) and the same answer, for every benchmark deck and
//! for nonlinear decks with controls.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use maxillo_fem::element::mass::MassKind;
use maxillo_fem::material::Material;
use maxillo_fem::model::{Controls, Model, Procedure};
use maxillo_fem::solve::dynamic::solve_dynamic;
use maxillo_fem::solve::linear::{solve_static, Options};
use maxillo_fem::solve::newton::{solve_static_nonlinear, StepStart, System};
use maxillo_io::deck::write::{to_string, WriteOptions};
use maxillo_io::deck::{parse_str, read};

const BENCHMARKS: &[&str] = &[
    "cantilever_hex",
    "cook_membrane_ps_16",
    "layered_slab_hexwedge",
    "square_block_seed_E6k_nu049",
    "tet10_block",
];

/// Two steps of a hyperelastic cube with controls, `INC=`, then a dynamic step.
const NONLINEAR: &str = "*HEADING
nonlinear round trip
*NODE, NSET=NALL
1, 0, 0, 0
2, 1, 0, 0
3, 1, 1, 0
4, 0, 1, 0
5, 0, 0, 1
6, 1, 0, 1
7, 1, 1, 1
8, 0, 1, 1
*ELEMENT, TYPE=C3D8, ELSET=EALL
1, 1, 2, 3, 4, 5, 6, 7, 8
*NSET, NSET=BOTTOM
1, 2, 3, 4
*NSET, NSET=TOP
5, 6, 7, 8
*MATERIAL, NAME=SKIN
*HYPERELASTIC, NEO HOOKE
0.5, 0.05
*DENSITY
1e-9
*DAMPING, ALPHA=0.1, BETA=0.001
*SOLID SECTION, ELSET=EALL, MATERIAL=SKIN
*BOUNDARY
BOTTOM, 1, 3
*STEP, NAME=press, NLGEOM, INC=40
*STATIC
0.25, 1, 1e-4, 0.5
*CONTROLS, PARAMETERS=FIELD
0.001, 0.005, , , , 1e-6
*CONTROLS, PARAMETERS=TIME INCREMENTATION
5, 9, , 20, , 5
0.5, , , , , , 1.25
*CLOAD
TOP, 3, -0.05
*END STEP
*STEP, NLGEOM, INC=250
*STATIC, DIRECT
0.2, 1
*CONTROLS, PARAMETERS=LINE SEARCH
0
*CLOAD, OP=NEW
TOP, 1, 0.02
*END STEP
*STEP, NAME=shake, NLGEOM
*DYNAMIC, ALPHA=-0.1
1e-3, 5e-3
*CONTROLS, RESET
*CLOAD
7, 2, 0.01
*END STEP
";

/// A model in terms of the deck's labels, so that a writer that groups elements by type
/// compares equal.
#[derive(Debug, PartialEq)]
struct Canon {
    nodes: Vec<(u64, [f64; 3])>,
    elements: BTreeMap<u64, (String, Vec<u64>)>,
    materials: Vec<Material>,
    sections: BTreeMap<u64, (String, Option<Vec<f64>>, f64)>,
    steps: Vec<CanonStep>,
}

#[derive(Debug, PartialEq)]
struct CanonStep {
    name: String,
    procedure: Procedure,
    nlgeom: bool,
    controls: Controls,
    max_increments: Option<usize>,
    prescribed: BTreeMap<(u64, usize), f64>,
    nodal: BTreeMap<(u64, usize), f64>,
    pressures: BTreeMap<(u64, usize), f64>,
    gravity: BTreeMap<u64, (f64, [f64; 3])>,
}

fn canon(m: &Model) -> Canon {
    let node = |n: usize| m.mesh.node_labels[n];
    let element = |e: usize| m.mesh.elements[e].label;
    Canon {
        nodes: (0..m.mesh.num_nodes())
            .map(|n| (node(n), m.mesh.coords[n]))
            .collect(),
        elements: m
            .mesh
            .elements
            .iter()
            .map(|e| {
                let nodes = e.nodes.iter().map(|&n| node(n)).collect();
                (e.label, (e.kind.name(), nodes))
            })
            .collect(),
        materials: m.materials.clone(),
        sections: m
            .sections
            .iter()
            .enumerate()
            .map(|(e, s)| {
                let axes = s.orientation.map(|o| o.axes.iter().copied().collect());
                let name = m.materials[s.material].name.clone();
                (element(e), (name, axes, s.thickness))
            })
            .collect(),
        steps: m
            .steps
            .iter()
            .map(|s| CanonStep {
                name: s.name.clone(),
                procedure: s.procedure.clone(),
                nlgeom: s.nlgeom,
                controls: s.controls,
                max_increments: s.max_increments,
                prescribed: s
                    .prescribed
                    .iter()
                    .map(|p| ((node(p.node), p.dof), p.value))
                    .collect(),
                nodal: s
                    .nodal_loads
                    .iter()
                    .map(|l| ((node(l.node), l.dof), l.value))
                    .collect(),
                pressures: s
                    .pressures
                    .iter()
                    .map(|p| ((element(p.element), p.face), p.magnitude))
                    .collect(),
                gravity: s
                    .gravity
                    .iter()
                    .map(|g| (element(g.element), (g.magnitude, g.direction)))
                    .collect(),
            })
            .collect(),
    }
}

fn sets_by_label(
    sets: &BTreeMap<String, Vec<usize>>,
    label: impl Fn(usize) -> u64,
) -> BTreeMap<String, BTreeSet<u64>> {
    sets.iter()
        .map(|(k, v)| (k.clone(), v.iter().map(|&i| label(i)).collect()))
        .collect()
}

/// Displacements of every step, by node label, solving the steps in sequence.
fn answers(m: &Model) -> Vec<BTreeMap<u64, Vec<f64>>> {
    let options = Options::default();
    let dpn = m.dofs_per_node();
    let mut start = StepStart::default();
    let mut v0: Option<Vec<f64>> = None;
    let mut out = Vec::new();
    for step in &m.steps {
        let u = match &step.procedure {
            Procedure::Static(_) if !step.nlgeom => {
                let u = solve_static(m, step, &options).unwrap().u;
                start = StepStart {
                    u: Some(u.clone()),
                    f_ext: None,
                };
                u
            }
            Procedure::Static(inc) => {
                let mut sys = System::new(m, step, true, &options).unwrap();
                let s = solve_static_nonlinear(&mut sys, step, inc, &start, &mut |_, _| {})
                    .unwrap_or_else(|e| panic!("step {}: {e}", step.name));
                start = StepStart {
                    u: Some(s.u.clone()),
                    f_ext: Some(s.f_ext),
                };
                s.u
            }
            Procedure::Dynamic(d) => {
                let mut sys = System::new(m, step, step.nlgeom, &options).unwrap();
                let s = solve_dynamic(
                    &mut sys,
                    step,
                    d,
                    &start,
                    v0.as_deref(),
                    MassKind::Consistent,
                    &mut |_, _| {},
                )
                .unwrap_or_else(|e| panic!("step {}: {e}", step.name));
                v0 = Some(s.state.v.clone());
                s.state.u
            }
        };
        out.push(
            (0..m.mesh.num_nodes())
                .map(|n| (m.mesh.node_labels[n], u[n * dpn..(n + 1) * dpn].to_vec()))
                .collect(),
        );
    }
    out
}

fn round_trip(name: &str, text: &str) {
    let first = parse_str(text, format!("{name}.inp")).unwrap_or_else(|e| panic!("{e}"));
    let written = to_string(&first.model, &WriteOptions::default()).unwrap();
    let second =
        parse_str(&written, format!("{name}-written.inp")).unwrap_or_else(|e| panic!("{e}"));
    let (a, b) = (&first.model, &second.model);
    assert_eq!(canon(a), canon(b), "{name}");
    // Every set of the deck survives with the same members; the writer only adds NALL, EALL
    // and its SECTION_n sets.
    let nodes = |m: &Model| sets_by_label(&m.node_sets, |n| m.mesh.node_labels[n]);
    let elements = |m: &Model| sets_by_label(&m.element_sets, |e| m.mesh.elements[e].label);
    for (sa, sb) in [(nodes(a), nodes(b)), (elements(a), elements(b))] {
        for (set, members) in &sa {
            assert_eq!(Some(members), sb.get(set), "{name}: set {set}");
        }
        for set in sb.keys().filter(|s| !sa.contains_key(*s)) {
            assert!(
                set == "NALL" || set == "EALL" || set.starts_with("SECTION_"),
                "{name}: set {set} appeared"
            );
        }
    }
    // Writing again changes nothing.
    let again = to_string(b, &WriteOptions::default()).unwrap();
    let third = parse_str(&again, format!("{name}-again.inp")).unwrap();
    assert!(
        third.model == *b,
        "{name}: a second round trip changed the model"
    );
    assert_eq!(
        again.len(),
        written.len(),
        "{name}: the written deck is not a fixed point"
    );
    // The same answer.
    for (k, (ua, ub)) in answers(a).iter().zip(answers(b)).enumerate() {
        let scale = ua.values().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(scale > 0.0, "{name}: step {k} gives no displacement");
        for (node, va) in ua {
            for (x, y) in va.iter().zip(&ub[node]) {
                assert!(
                    (x - y).abs() <= 1e-12 * scale,
                    "{name}: step {k}, node {node}: {x} vs {y}"
                );
            }
        }
    }
}

#[test]
fn benchmark_decks_survive_a_round_trip() {
    let dir = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../benchmarks/decks"
    ));
    for case in BENCHMARKS {
        let path = dir.join(format!("{case}.inp"));
        let text = std::fs::read_to_string(&path).unwrap();
        read(&path).unwrap();
        round_trip(case, &text);
    }
}

#[test]
fn controls_and_increment_limits_survive_a_round_trip() {
    round_trip("nonlinear", NONLINEAR);
    let d = parse_str(NONLINEAR, "nonlinear.inp").unwrap();
    let s = &d.model.steps;
    assert_eq!(s[0].controls.residual, 0.001);
    assert_eq!(s[0].controls.max_iterations, 20);
    assert_eq!(s[0].controls.growth, 1.25);
    assert_eq!(s[0].max_increments, Some(40));
    // Controls carry over to the next step and add the line search setting...
    assert_eq!(s[1].controls.residual, 0.001);
    assert!(!s[1].controls.line_search);
    assert_eq!(s[1].max_increments, Some(250));
    // ...until reset.
    assert_eq!(s[2].controls, Controls::default());
    assert_eq!(s[2].max_increments, Some(100));
    let written = to_string(&d.model, &WriteOptions::default()).unwrap();
    assert!(written.contains("*CONTROLS, PARAMETERS=FIELD"), "{written}");
    assert!(written.contains("INC=40"), "{written}");
    assert!(written.contains("NAME=press"), "{written}");
}
