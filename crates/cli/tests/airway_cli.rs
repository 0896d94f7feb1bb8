//! `maxillo airway ...` through the binary: outputs, and clear errors (exit code 2,
//! nothing written) for bad input.

use std::path::Path;
use std::process::Command;

fn maxillo(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn empty(dir: &Path) -> bool {
    !dir.exists()
        || std::fs::read_dir(dir)
            .map(|mut d| d.next().is_none())
            .unwrap_or(true)
}

fn fails(args: &[&str], dir: &Path, needle: &str) {
    let (code, _, err) = maxillo(args);
    assert_eq!(code, 2, "exit code for {args:?}: {err}");
    assert!(
        err.to_lowercase().contains(&needle.to_lowercase()),
        "{args:?}: {err}"
    );
    assert!(empty(dir), "{args:?} wrote into {}", dir.display());
}

#[test]
fn simulate_writes_every_output() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fig11");
    let o = out.to_str().unwrap();
    let (code, stdout, err) = maxillo(&["airway", "simulate", "--out", o]);
    assert_eq!(code, 0, "{err}");
    println!("{stdout}");
    for f in [
        "flow.csv",
        "velum.pvd",
        "command.png",
        "outline.png",
        "flow.png",
        "summary.json",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(s["results"]["flow_limitation_index"].as_f64().unwrap() > 0.0);
    assert!(s["statistics"]["rhs_evaluations"].as_u64().unwrap() > 0);
    assert!(s["units"]["flow"].as_str().unwrap() == "m^3/s");
    let csv = std::fs::read_to_string(out.join("flow.csv")).unwrap();
    assert_eq!(csv.lines().count(), 102);
}

#[test]
fn bad_input_is_rejected_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    fails(
        &["airway", "simulate", "--width", "-0.03", "--out", o],
        &out,
        "width",
    );
    fails(
        &["airway", "simulate", "--density", "-1000", "--out", o],
        &out,
        "density",
    );
    fails(
        &["airway", "simulate", "--air-density", "0", "--out", o],
        &out,
        "air-density",
    );
    let geo = tmp.path().join("crossing.toml");
    std::fs::write(
        &geo,
        "length = 0.03\nthickness = [[0.0, 0.005], [1.0, 0.005]]\ngap = [[0.0, 0.004], [1.0, -0.001]]\n",
    )
    .unwrap();
    fails(
        &[
            "airway",
            "simulate",
            "--geometry",
            geo.to_str().unwrap(),
            "--out",
            o,
        ],
        &out,
        "crosses",
    );
    let trace = tmp.path().join("trace.csv");
    std::fs::write(&trace, "t,dp\n0,0\n0.1,abc\n").unwrap();
    fails(
        &[
            "airway",
            "simulate",
            "--trace",
            trace.to_str().unwrap(),
            "--out",
            o,
        ],
        &out,
        "line 3",
    );
    fails(
        &[
            "airway",
            "simulate",
            "--trace",
            tmp.path().join("missing.csv").to_str().unwrap(),
            "--out",
            o,
        ],
        &out,
        "cannot read",
    );
    fails(
        &["airway", "simulate", "--max-steps", "5", "--out", o],
        &out,
        "maximum",
    );
    fails(
        &["airway", "simulate", "--integrator", "euler", "--out", o],
        &out,
        "integrator",
    );
}

#[test]
fn sweep_and_pcrit() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let (code, stdout, err) = maxillo(&[
        "airway",
        "sweep",
        "--pmax",
        "200,800",
        "--young",
        "10e3,20e3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    println!("{stdout}");
    for f in ["figure11.png", "figure12.png", "sweep.csv", "summary.json"] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let out = tmp.path().join("pcrit");
    let (code, stdout, err) = maxillo(&["airway", "pcrit", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    println!("{stdout}");
    assert!(out.join("summary.json").is_file());
}
