//! Failures of nonlinear steps through `maxillo solve`: an increment that cannot converge,
//! an inverted element, invalid hyperelastic constants. Each is one clear message with exit
//! code 2; completed increments stay on disk and `summary.json` says where it stopped.

use std::path::Path;
use std::process::{Command, Output};

fn solve(deck: &str, dir: &Path) -> Output {
    let path = dir.join("deck.inp");
    std::fs::write(&path, deck).unwrap();
    Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .arg("solve")
        .arg(&path)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap()
}

/// A 2 x 1 x 1 block of 2 C3D8 elements, clamped at x = 0; `history` goes in the step.
fn deck(material: &str, history: &str) -> String {
    format!(
        "*NODE, NSET=NALL\n\
         1, 0, 0, 0\n2, 1, 0, 0\n3, 2, 0, 0\n4, 0, 1, 0\n5, 1, 1, 0\n6, 2, 1, 0\n\
         7, 0, 0, 1\n8, 1, 0, 1\n9, 2, 0, 1\n10, 0, 1, 1\n11, 1, 1, 1\n12, 2, 1, 1\n\
         *ELEMENT, TYPE=C3D8, ELSET=EALL\n1, 1, 2, 5, 4, 7, 8, 11, 10\n2, 2, 3, 6, 5, 8, 9, 12, 11\n\
         *NSET, NSET=FIX\n1, 4, 7, 10\n*NSET, NSET=TIP\n3, 6, 9, 12\n\
         *MATERIAL, NAME=SKIN\n{material}\n\
         *SOLID SECTION, ELSET=EALL, MATERIAL=SKIN\n\
         *BOUNDARY\nFIX, 1, 3\n\
         *STEP, NLGEOM\n{history}\n*END STEP\n"
    )
}

fn expect_failure(out: &Output, needles: &[&str]) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "exit code; stderr: {err}");
    // Progress lines (one per converged increment) may precede the one error paragraph.
    let errors: Vec<&str> = err.lines().filter(|l| !l.starts_with("step ")).collect();
    assert_eq!(errors.len(), 1, "one paragraph: {err}");
    assert!(errors[0].starts_with("error: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in {err:?}");
    }
    err
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap()).unwrap()
}

const NEO: &str = "*HYPERELASTIC, NEO HOOKE\n0.5, 0.2";

#[test]
fn increment_that_cannot_converge_stops_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    // Two Newton iterations allowed, fixed increments: the 60 % stretch cannot converge.
    let history = "*STATIC, DIRECT\n0.5, 1.0\n\
                   *CONTROLS, PARAMETERS=TIME INCREMENTATION\n4, 8, 9, 2\n\
                   *BOUNDARY\nTIP, 1, 1, 1.2";
    let out = solve(&deck(NEO, history), dir.path());
    let err = expect_failure(&out, &["increment 1", "did not converge"]);
    assert!(err.contains("deck.inp"), "{err}");
    let s = summary(dir.path());
    assert_eq!(s["completed"], false);
    assert_eq!(s["stopped"]["step"], 1);
}

#[test]
fn inverted_element_is_named_and_completed_increments_stay_on_disk() {
    let dir = tempfile::tempdir().unwrap();
    // Pushing the tip 2.5 towards (and past) the clamp in fixed increments, without line
    // search, turns the elements inside out.
    let history = "*STATIC, DIRECT\n0.2, 1.0\n*CONTROLS, PARAMETERS=LINE SEARCH\n0\n\
                   *BOUNDARY\nTIP, 2, 3\nTIP, 1, 1, -2.5";
    let out = solve(&deck(NEO, history), dir.path());
    let err = expect_failure(&out, &["inverted", "element"]);
    println!("{err}");
    let s = summary(dir.path());
    assert_eq!(s["completed"], false);
    let done = s["stopped"]["increments_completed"].as_u64().unwrap();
    assert!(done >= 1, "{s}");
    assert_eq!(s["steps"][0]["completed"], false);
    assert_eq!(
        s["steps"][0]["increments"].as_array().unwrap().len() as u64,
        done
    );
    let pvd = std::fs::read_to_string(dir.path().join("out/result.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count() as u64, done);
    assert!(dir.path().join("out/step-1/increment-1.vtu").exists());
}

#[test]
fn invalid_hyperelastic_constants_are_deck_errors() {
    for (material, needle) in [
        ("*HYPERELASTIC, NEO HOOKE\n-0.5, 0.2", "C10 = -0.5"),
        ("*HYPERELASTIC, NEO HOOKE\n0.5, -0.2", "D1 = -0.2"),
        ("*HYPERELASTIC, MOONEY-RIVLIN\n0.5, -0.1, 0.2", "C01 = -0.1"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = solve(&deck(material, "*STATIC\n*CLOAD\nTIP, 3, 0.01"), dir.path());
        // The constants are on line 23 of the deck.
        expect_failure(&out, &["deck.inp:23", "material SKIN", needle]);
    }
}

#[test]
fn nlgeom_step_lists_every_increment() {
    let dir = tempfile::tempdir().unwrap();
    let history = "*STATIC\n0.25, 1.0\n*BOUNDARY\nTIP, 1, 1, 0.6\n*CLOAD\nTIP, 3, 0.01";
    let out = solve(&deck(NEO, history), dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = summary(dir.path());
    assert_eq!(s["completed"], true);
    let incs = s["steps"][0]["increments"].as_array().unwrap();
    assert!(incs.len() >= 3);
    let total: f64 = incs.iter().map(|i| i["size"].as_f64().unwrap()).sum();
    assert!((total - 1.0).abs() < 1e-12);
    for i in incs {
        assert!(i["iterations"].as_u64().unwrap() >= 1);
        assert!(!i["residual_norms"].as_array().unwrap().is_empty());
    }
}
