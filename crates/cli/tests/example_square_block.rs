//! `maxillo example square-block`: the paper's Figures 1-2, checked on their headline numbers.

use std::path::Path;
use std::process::Command;

fn run(out: &Path, force: &str) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .args(["example", "square-block", "--force", force, "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("square_block.png").exists());
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn top_centre(summary: &serde_json::Value, case: &str) -> f64 {
    summary["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["case"] == case)
        .unwrap()["top_centre_uy_mm"]
        .as_f64()
        .unwrap()
}

#[test]
fn square_block_matches_calculix_and_the_papers_trends() {
    let dir = tempfile::tempdir().unwrap();
    // With the benchmark deck's load (0.01 N on the 21 top nodes), the E = 6 kPa, nu = 0.49
    // case is that deck: CalculiX gives u_y = -1.056572 mm at the top centre (node 431).
    let s = run(dir.path(), "0.01");
    let soft = top_centre(&s, "E6k_nu049");
    assert!((soft - -1.056572).abs() < 2e-6, "{soft}");
    // Figure 1: ten times stiffer, ten times less deflection (linear elasticity).
    let stiff = top_centre(&s, "E60k_nu049");
    assert!((soft / stiff - 10.0).abs() < 1e-9, "{}", soft / stiff);
    // Figure 2: a more compressible square sinks more under the same load.
    let compressible = top_centre(&s, "E6k_nu02");
    assert!(compressible < soft, "{compressible} vs {soft}");
    for case in ["E60k_nu049", "E6k_nu049", "E6k_nu02"] {
        assert!(dir.path().join(format!("{case}.vtu")).exists());
    }
}

#[test]
fn square_block_rejects_bad_options() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for args in [
        ["--element", "C3D8"],
        ["--element", "Q4"],
        ["--divisions", "0"],
        ["--size", "-1"],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_maxillo"))
            .args(["example", "square-block"])
            .args(args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(!out.exists(), "{args:?} wrote output");
    }
}
