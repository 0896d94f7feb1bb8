//! Bad input to `maxillo face ...`: one clear paragraph, exit code 2, nothing written.

use std::path::Path;
use std::process::{Command, Output};

fn maxillo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .args(args)
        .output()
        .expect("run maxillo")
}

fn expect_failure(args: &[&str], out: &Path, needles: &[&str]) {
    let res = maxillo(args);
    let err = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(2), "exit code; stderr: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one paragraph: {err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in {err:?}");
    }
    assert!(!out.exists(), "nothing written in --out");
}

#[test]
fn unknown_muscle_lists_the_valid_names() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    expect_failure(
        &[
            "face", "muscle", "--muscle", "masseter", "--force", "1", "--out", o,
        ],
        &out,
        &[
            "masseter",
            "ZYGOMATICUS_MAJOR_L",
            "ORBICULARIS_ORIS",
            "BUCCINATOR_R",
        ],
    );
}

#[test]
fn negative_force_and_activation_out_of_range() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    expect_failure(
        &[
            "face",
            "muscle",
            "--muscle",
            "zygomaticus-major-left",
            "--force",
            "-1",
            "--out",
            o,
        ],
        &out,
        &["force -1", "0 ..= 1000 N"],
    );
    for a in ["1.5", "-0.1"] {
        expect_failure(
            &[
                "face",
                "muscle",
                "--muscle",
                "risorius",
                "--activation",
                a,
                "--out",
                o,
            ],
            &out,
            &["activation", "0 (rest) ..= 1"],
        );
    }
}

#[test]
fn increments_out_of_range() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    expect_failure(
        &[
            "face",
            "muscle",
            "--muscle",
            "zygomaticus-major-left",
            "--nonlinear",
            "--increments",
            "0",
            "--out",
            o,
        ],
        &out,
        &["--increments 0", "1 ..= 1000"],
    );
}

#[test]
fn a_bad_activations_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let file = dir.path().join("smile.toml");
    std::fs::write(
        &file,
        "[[muscle]]\nname = \"zygomaticus-major\"\nforce = 1.0\nactivation = 2.0\n",
    )
    .unwrap();
    let o = out.to_str().unwrap();
    expect_failure(
        &[
            "face",
            "muscle",
            "--muscle",
            "all",
            "--activations",
            file.to_str().unwrap(),
            "--out",
            o,
        ],
        &out,
        &["smile.toml", "muscle entry 1", "activation 2"],
    );
}

#[test]
fn a_resolution_that_inverts_elements_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    expect_failure(
        &[
            "face",
            "atlas",
            "--columns",
            "4",
            "--rows",
            "200",
            "--out",
            o,
        ],
        &out,
        &["4 columns, 200 rows", "inverted"],
    );
    expect_failure(
        &["face", "atlas", "--columns", "7", "--out", o],
        &out,
        &["columns = 7", "even"],
    );
    expect_failure(
        &[
            "face", "muscle", "--muscle", "risorius", "--refine", "0", "--out", o,
        ],
        &out,
        &["--refine 0"],
    );
}
