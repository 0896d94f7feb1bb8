//! Hostile decks through `maxillo solve`: `--max-increments`, `--time-limit` and `--safe`
//! are validated before the deck is read and bound the work; an overflowing load, a
//! non-regular include and an empty deck are one-paragraph errors with exit code 2.

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn solve(deck: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .arg("solve")
        .arg(deck)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// Two C3D8 elements clamped at x = 0; `step` opens the step, `history` fills it.
fn deck(step: &str, history: &str) -> String {
    format!(
        "*NODE, NSET=NALL\n\
         1, 0, 0, 0\n2, 1, 0, 0\n3, 2, 0, 0\n4, 0, 1, 0\n5, 1, 1, 0\n6, 2, 1, 0\n\
         7, 0, 0, 1\n8, 1, 0, 1\n9, 2, 0, 1\n10, 0, 1, 1\n11, 1, 1, 1\n12, 2, 1, 1\n\
         *ELEMENT, TYPE=C3D8, ELSET=EALL\n1, 1, 2, 5, 4, 7, 8, 11, 10\n2, 2, 3, 6, 5, 8, 9, 12, 11\n\
         *NSET, NSET=FIX\n1, 4, 7, 10\n*NSET, NSET=TIP\n3, 6, 9, 12\n\
         *MATERIAL, NAME=SKIN\n*ELASTIC\n1, 0.3\n*DENSITY\n1e-9\n\
         *SOLID SECTION, ELSET=EALL, MATERIAL=SKIN\n\
         *BOUNDARY\nFIX, 1, 3\n\
         {step}\n{history}\n*END STEP\n"
    )
}

fn failure(out: &Output, needles: &[&str]) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "exit code; stderr: {err}");
    // Lines reporting converged increments may come first; then one error paragraph.
    let errors: Vec<&str> = err.lines().filter(|l| !l.starts_with("step ")).collect();
    assert_eq!(errors.len(), 1, "one paragraph: {err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in {err:?}");
    }
    err
}

#[test]
fn limit_flags_are_checked_before_the_deck_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.inp");
    let out = dir.path().join("out");
    for (flags, needle) in [
        (&["--max-increments", "0"][..], "--max-increments 0"),
        (&["--time-limit", "0"][..], "--time-limit 0"),
        (&["--time-limit", "-3"][..], "--time-limit -3"),
        (&["--time-limit", "NaN"][..], "--time-limit NaN"),
    ] {
        let o = solve(&missing, &out, flags);
        let err = failure(&o, &[needle]);
        assert!(!err.contains("missing.inp"), "{err}");
    }
}

#[test]
fn tiny_increments_stop_at_the_step_limit_or_the_flags() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tiny.inp");
    let out = dir.path().join("out");
    std::fs::write(
        &path,
        deck(
            "*STEP, NLGEOM",
            "*STATIC, DIRECT\n1e-7, 1\n*CLOAD\nTIP, 3, -0.001",
        ),
    )
    .unwrap();
    let t = Instant::now();
    let o = solve(&path, &out, &[]);
    failure(&o, &["Step-1", "100 increments"]);
    assert!(t.elapsed() < Duration::from_secs(60));
    // The increments done are kept, and summary.json says where the run stopped.
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"completed\": false"), "{summary}");
    let o = solve(&path, &out, &["--max-increments", "7"]);
    failure(&o, &["Step-1", "7 increments"]);
    let o = solve(&path, &out, &["--time-limit", "0.000001"]);
    failure(&o, &["Step-1", "time limit"]);
    // Dynamics with a 1e-9 s increment.
    std::fs::write(
        &path,
        deck(
            "*STEP, NLGEOM, INC=50",
            "*DYNAMIC, DIRECT\n1e-9, 1\n*CLOAD\nTIP, 3, -0.001",
        ),
    )
    .unwrap();
    let o = solve(&path, &out, &[]);
    failure(&o, &["Step-1", "50 increments"]);
}

#[test]
fn overflowing_loads_and_empty_decks_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("deck.inp");
    let out = dir.path().join("out");
    for load in [
        "*CLOAD\nTIP, 3, 1e308",
        "*DLOAD\n2, P4, 1e308",
        "*DLOAD\nEALL, GRAV, 1e300, 0, 0, -1",
    ] {
        std::fs::write(&path, deck("*STEP", &format!("*STATIC\n{load}"))).unwrap();
        let o = solve(&path, &out, &[]);
        failure(&o, &["not a finite number"]);
        assert!(!out.join("displacements.csv").exists(), "{load}");
    }
    std::fs::write(&path, "*NODE\n1, 0, 0, 0\n").unwrap();
    let o = solve(&path, &out, &[]);
    failure(&o, &["no elements"]);
}

#[test]
fn safe_mode_and_device_includes() {
    let outer = tempfile::tempdir().unwrap();
    let dir = outer.path().join("deck");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(outer.path().join("loads.inp"), "*CLOAD\nTIP, 3, -1\n").unwrap();
    let path = dir.join("deck.inp");
    let out = dir.join("out");
    std::fs::write(
        &path,
        deck("*STEP", "*STATIC\n*INCLUDE, INPUT=../loads.inp"),
    )
    .unwrap();
    let o = solve(&path, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    let o = solve(&path, &out.with_extension("safe"), &["--safe"]);
    failure(&o, &["safe mode", "deck.inp:"]);
    std::fs::write(&path, deck("*STEP", "*STATIC\n*INCLUDE, INPUT=/dev/zero")).unwrap();
    let t = Instant::now();
    let o = solve(&path, &out.with_extension("zero"), &[]);
    failure(&o, &["character device"]);
    assert!(t.elapsed() < Duration::from_secs(30));
}
