//! Every benchmark deck reads, with the node and element counts its description states, and
//! CalculiX's answers read back; where `ccx` is installed, running it on a deck and reading
//! its `.dat` gives the committed answers.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use maxillo_io::csv::{read_ccx_dat, read_displacements};
use maxillo_io::deck;

const CASES: &[&str] = &[
    "cantilever_hex",
    "cook_membrane_ps_16",
    "layered_slab_hexwedge",
    "square_block_seed_E6k_nu049",
    "tet10_block",
];

fn decks() -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../benchmarks/decks"
    ))
    .to_path_buf()
}

fn description(case: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(decks().join(format!("{case}.json"))).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn every_benchmark_deck_matches_its_description() {
    for case in CASES {
        let d = deck::read(&decks().join(format!("{case}.inp"))).unwrap();
        let json = description(case);
        let m = &d.model;
        assert_eq!(
            m.mesh.num_nodes() as u64,
            json["nodes"].as_u64().unwrap(),
            "{case}"
        );
        assert_eq!(m.mesh.dim() as u64, json["dim"].as_u64().unwrap(), "{case}");
        let mut counts = BTreeMap::new();
        for e in &m.mesh.elements {
            *counts.entry(e.kind.name()).or_insert(0u64) += 1;
        }
        for (kind, n) in json["elements"].as_object().unwrap() {
            assert_eq!(counts.get(kind).copied(), n.as_u64(), "{case} {kind}");
        }
        assert_eq!(counts.len(), json["elements"].as_object().unwrap().len());
        assert_eq!(m.sections.len(), m.mesh.elements.len());
        assert_eq!(m.steps.len(), 1, "{case}");
        let step = &m.steps[0];
        assert!(!step.prescribed.is_empty(), "{case}");
        assert!(
            !step.nodal_loads.is_empty()
                || !step.pressures.is_empty()
                || step.prescribed.iter().any(|p| p.value != 0.0),
            "{case} has no load"
        );
        // The probe node is where the description says.
        let probe = &json["probe"];
        let node = m
            .mesh
            .node_by_label(probe["node"].as_u64().unwrap())
            .unwrap();
        for (k, x) in probe["at"].as_array().unwrap().iter().enumerate() {
            assert!((m.mesh.coords[node][k] - x.as_f64().unwrap()).abs() < 1e-9);
        }
        // Output requests are the only things ignored.
        assert!(
            d.ignored.iter().all(|i| i.contains("output request")),
            "{case}: {:?}",
            d.ignored
        );
        let answers = read_displacements(&decks().join(format!("{case}.ccx.csv"))).unwrap();
        assert_eq!(answers.len(), m.mesh.num_nodes(), "{case}");
    }
}

#[test]
fn benchmark_details() {
    let d = deck::read(&decks().join("cook_membrane_ps_16.inp")).unwrap();
    let m = &d.model;
    assert_eq!(m.sections[0].thickness, 1.0);
    // LEFT, 1, 2 in 2D: dofs 0 and 1 of every node on x = 0.
    let left = &m.node_sets["LEFT"];
    assert_eq!(m.steps[0].prescribed.len(), 2 * left.len());
    let total: f64 = m.steps[0].nodal_loads.iter().map(|l| l.value).sum();
    assert!((total - 1.0).abs() < 1e-12);

    let d = deck::read(&decks().join("layered_slab_hexwedge.inp")).unwrap();
    let step = &d.model.steps[0];
    let indent = &d.model.node_sets["INDENT"];
    let moved: Vec<_> = step.prescribed.iter().filter(|p| p.value != 0.0).collect();
    assert_eq!(moved.len(), indent.len());
    assert!(moved.iter().all(|p| p.dof == 2 && p.value == -1.0));
    assert_eq!(d.model.materials.len(), 2);
    assert_eq!(d.model.materials[1].density, Some(1e-9));

    let d = deck::read(&decks().join("tet10_block.inp")).unwrap();
    let p = &d.model.steps[0].pressures;
    assert!(!p.is_empty());
    assert!(p.iter().all(|f| f.face == 2 && f.magnitude == 1.0));
    assert_eq!(
        d.element_location(0).unwrap(),
        format!("{}:2205", decks().join("tet10_block.inp").display())
    );
}

/// Runs CalculiX on a benchmark deck where it is installed: the `.dat` reader gives the
/// committed answers.
#[test]
fn ccx_dat_output_matches_committed_answers() {
    let Ok(status) = std::process::Command::new("ccx").arg("-v").output() else {
        eprintln!("ccx not installed: skipped");
        return;
    };
    let _ = status;
    let dir = tempfile::tempdir().unwrap();
    for case in ["cook_membrane_ps_16", "square_block_seed_E6k_nu049"] {
        std::fs::copy(
            decks().join(format!("{case}.inp")),
            dir.path().join(format!("{case}.inp")),
        )
        .unwrap();
        let out = std::process::Command::new("ccx")
            .arg(case)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
        let blocks = read_ccx_dat(&dir.path().join(format!("{case}.dat"))).unwrap();
        assert_eq!(blocks.len(), 1);
        assert_eq!(blocks[0].set, "NALL");
        assert_eq!(blocks[0].time, 1.0);
        let answers = read_displacements(&decks().join(format!("{case}.ccx.csv"))).unwrap();
        let scale = answers
            .values()
            .flat_map(|u| u.iter().map(|x| x.abs()))
            .fold(0.0, f64::max);
        assert_eq!(blocks[0].values.len(), answers.len());
        for (label, u) in &answers {
            let v = blocks[0].values[label];
            for k in 0..3 {
                assert!((u[k] - v[k]).abs() <= 1e-6 * scale, "{case} node {label}");
            }
        }
    }
}
