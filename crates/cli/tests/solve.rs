//! `maxillo solve` end to end: the benchmark decks through the binary, and every kind of bad
//! input giving one clear message, exit code 2, no output file and no panic.

use std::path::{Path, PathBuf};
use std::process::Command;

fn maxillo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_maxillo"))
}

fn bench_deck(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../benchmarks/decks")
        .join(name)
}

const GOOD: &str = "*HEADING
two C3D8 bricks
*NODE, NSET=NALL
1, 0, 0, 0
2, 1, 0, 0
3, 1, 1, 0
4, 0, 1, 0
5, 0, 0, 1
6, 1, 0, 1
7, 1, 1, 1
8, 0, 1, 1
9, 2, 0, 0
10, 2, 1, 0
11, 2, 0, 1
12, 2, 1, 1
*ELEMENT, TYPE=C3D8, ELSET=EALL
1, 1, 2, 3, 4, 5, 6, 7, 8
2, 2, 9, 10, 3, 6, 11, 12, 7
*NSET, NSET=FIXED
1, 4, 5, 8
*MATERIAL, NAME=MAT
*ELASTIC
1000, 0.3
*SOLID SECTION, ELSET=EALL, MATERIAL=MAT
*STEP
*STATIC
*BOUNDARY
FIXED, 1, 3
*CLOAD
11, 3, -1.0
12, 3, -1.0
*NODE PRINT, NSET=NALL
U
*END STEP
";

fn run_deck(text: &str) -> (i32, String, PathBuf, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let deck = dir.path().join("deck.inp");
    std::fs::write(&deck, text).unwrap();
    let out = dir.path().join("out");
    let o = maxillo()
        .arg("solve")
        .arg(&deck)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out,
        dir,
    )
}

#[test]
fn a_good_deck_writes_all_outputs() {
    let (code, err, out, _d) = run_deck(GOOD);
    assert_eq!(code, 0, "{err}");
    for f in ["displacements.csv", "result.vtu", "summary.json"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["nodes"], 12);
    assert_eq!(summary["dofs"], 24);
    assert!(summary["ignored_keywords"]
        .as_array()
        .unwrap()
        .iter()
        .any(|k| k.as_str().unwrap().contains("NODE PRINT")));
    let csv = std::fs::read_to_string(out.join("displacements.csv")).unwrap();
    assert!(csv.starts_with("node,ux,uy,uz"));
}

#[test]
fn benchmark_decks_through_the_binary_match_calculix() {
    for name in [
        "cantilever_hex",
        "layered_slab_hexwedge",
        "tet10_block",
        "cook_membrane_ps_16",
        "square_block_seed_E6k_nu049",
    ] {
        let dir = tempfile::tempdir().unwrap();
        let o = maxillo()
            .arg("solve")
            .arg(bench_deck(&format!("{name}.inp")))
            .arg("--out")
            .arg(dir.path())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let ours =
            maxillo_io::csv::read_displacements(&dir.path().join("displacements.csv")).unwrap();
        let ccx =
            maxillo_io::csv::read_displacements(&bench_deck(&format!("{name}.ccx.csv"))).unwrap();
        let (mut diff, mut scale): (f64, f64) = (0.0, 0.0);
        for (l, u) in &ccx {
            for k in 0..3 {
                diff = diff.max((ours[l][k] - u[k]).abs());
                scale = scale.max(u[k].abs());
            }
        }
        assert!(diff / scale < 1e-6, "{name}: {:e}", diff / scale);
    }
}

/// Runs a bad deck and checks the contract: exit 2, the message contains `expect` (and the
/// deck's name), nothing written.
fn bad(text: &str, expect: &[&str]) {
    let (code, err, out, _d) = run_deck(text);
    assert_eq!(code, 2, "exit code {code}, stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    for e in expect {
        assert!(err.contains(e), "message {err:?} lacks {e:?}");
    }
    assert!(
        !out.exists() || std::fs::read_dir(&out).unwrap().next().is_none(),
        "output written despite the error"
    );
}

#[test]
fn missing_node_is_named_with_its_line() {
    bad(
        &GOOD.replace("2, 2, 9, 10, 3,", "2, 2, 99, 10, 3,"),
        &["deck.inp:", "99"],
    );
}

#[test]
fn duplicate_labels() {
    bad(
        &GOOD.replace("12, 2, 1, 1\n", "12, 2, 1, 1\n12, 3, 1, 1\n"),
        &["deck.inp:", "12"],
    );
    bad(
        &GOOD.replace(
            "2, 2, 9, 10, 3, 6, 11, 12, 7",
            "1, 2, 9, 10, 3, 6, 11, 12, 7",
        ),
        &["deck.inp:"],
    );
}

#[test]
fn unknown_element_type() {
    bad(
        &GOOD.replace("TYPE=C3D8,", "TYPE=C3D27,"),
        &["deck.inp:", "C3D27"],
    );
}

#[test]
fn undefined_set_and_material() {
    bad(
        &GOOD.replace("FIXED, 1, 3", "NOSUCHSET, 1, 3"),
        &["deck.inp:", "NOSUCHSET"],
    );
    bad(
        &GOOD.replace("MATERIAL=MAT", "MATERIAL=STEEL"),
        &["deck.inp:", "STEEL"],
    );
}

#[test]
fn non_numeric_and_nan_fields() {
    bad(&GOOD.replace("1000, 0.3", "1000, abc"), &["deck.inp:"]);
    bad(&GOOD.replace("11, 3, -1.0", "11, 3, NaN"), &["deck.inp:"]);
    bad(
        &GOOD.replace("3, 1, 1, 0\n", "3, 1, inf, 0\n"),
        &["deck.inp:"],
    );
}

#[test]
fn invalid_elastic_constants() {
    bad(&GOOD.replace("1000, 0.3", "1000, 0.5"), &["MAT", "nu"]);
    bad(&GOOD.replace("1000, 0.3", "-5, 0.3"), &["MAT", "E"]);
}

#[test]
fn inverted_element_is_named_with_its_jacobian() {
    // Swap two nodes of element 2 so it is turned inside out.
    bad(
        &GOOD.replace(
            "2, 2, 9, 10, 3, 6, 11, 12, 7",
            "2, 6, 11, 12, 7, 2, 9, 10, 3",
        ),
        &["deck.inp:", "element 2", "Jacobian"],
    );
}

#[test]
fn zero_volume_element() {
    bad(
        &GOOD.replace(
            "9, 2, 0, 0\n10, 2, 1, 0\n11, 2, 0, 1\n12, 2, 1, 1",
            "9, 1, 0, 0\n10, 1, 1, 0\n11, 1, 0, 1\n12, 1, 1, 1",
        ),
        &["element 2", "Jacobian"],
    );
}

#[test]
fn no_constraints_names_the_free_motion() {
    bad(
        &GOOD.replace("*BOUNDARY\nFIXED, 1, 3\n", ""),
        &["rigid-body", "translation along x"],
    );
    bad(
        &GOOD.replace("FIXED, 1, 3", "FIXED, 1, 2"),
        &["translation along z"],
    );
}

#[test]
fn truncated_file() {
    let cut = &GOOD[..GOOD.find("*ELASTIC").unwrap() + "*ELASTIC\n".len()];
    bad(cut, &["deck.inp:"]);
    bad(&GOOD[..GOOD.find("*END STEP").unwrap()], &["deck.inp:"]);
}

#[test]
fn missing_include() {
    bad(
        &GOOD.replace(
            "*NSET, NSET=FIXED",
            "*INCLUDE, INPUT=nodes_that_are_not_there.inp\n*NSET, NSET=FIXED",
        ),
        &["nodes_that_are_not_there.inp"],
    );
}

#[test]
fn missing_deck_file() {
    let dir = tempfile::tempdir().unwrap();
    let o = maxillo()
        .arg("solve")
        .arg(dir.path().join("nope.inp"))
        .arg("--out")
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.inp"));
    assert!(!dir.path().join("out").exists());
}

/// Every data array name of each section of a VTU file.
fn array_names(xml: &str, section: &str) -> Vec<String> {
    let open = format!("<{section}>");
    let close = format!("</{section}>");
    let body = &xml[xml.find(&open).unwrap()..xml.find(&close).unwrap()];
    body.split("Name=\"")
        .skip(1)
        .map(|s| s[..s.find('"').unwrap()].to_string())
        .collect()
}

#[test]
fn vtu_arrays_appear_once_each() {
    let (code, err, out, _d) = run_deck(GOOD);
    assert_eq!(code, 0, "{err}");
    let xml = std::fs::read_to_string(out.join("result.vtu")).unwrap();
    for section in ["PointData", "CellData"] {
        let names = array_names(&xml, section);
        let mut unique = names.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "{section}: {names:?}");
    }
    assert!(array_names(&xml, "PointData").contains(&"node_label".to_string()));
    assert!(array_names(&xml, "CellData").contains(&"element_label".to_string()));
}

#[test]
fn a_small_strain_answer_at_large_strain_is_a_warning() {
    // The same bricks pushed down by 40% of their height: exit 0, but stderr and
    // summary.json say the answer is outside small-strain theory and suggest NLGEOM.
    let deck = GOOD.replace("11, 3, -1.0\n12, 3, -1.0", "11, 3, -400.0\n12, 3, -400.0");
    let (code, err, out, _d) = run_deck(&deck);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("warning:") && err.contains("NLGEOM"), "{err}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let w = s["warnings"].as_array().unwrap();
    assert!(!w.is_empty());
    assert!(
        s["steps"][0]["small_strain_check"]["max_strain"]
            .as_f64()
            .unwrap()
            > 0.05
    );
    // and the original load stays quiet.
    let (code, err, out, _d) = run_deck(GOOD);
    assert_eq!(code, 0);
    assert!(!err.contains("warning:"), "{err}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["warnings"].as_array().unwrap().len(), 0);
}
