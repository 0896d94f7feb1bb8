//! Absurd but parseable option values fail at once (exit 2, one line naming the option and
//! its range, nothing written) instead of running for minutes or writing NaN.

use std::process::Command;
use std::time::{Duration, Instant};

#[test]
fn absurd_values_fail_in_milliseconds_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["airway", "simulate", "--poisson", "0.4999999999"],
            "--poisson",
        ),
        (&["airway", "simulate", "--rtol", "1e-300"], "--rtol"),
        (&["airway", "simulate", "--density", "1e-300"], "--density"),
        (&["airway", "simulate", "--pmax", "1e308"], "--pmax"),
        (&["airway", "simulate", "--width", "1e-300"], "--width"),
        (&["airway", "sweep", "--pmax", "1e308"], "--pmax"),
        (&["airway", "pcrit", "--young", "-5"], "--young"),
        (
            &[
                "face",
                "muscle",
                "--muscle",
                "zygomaticus_major_l",
                "--force",
                "1e308",
            ],
            "force",
        ),
        (
            &[
                "ct",
                "surfaces",
                "missing.nii.gz",
                "--smooth",
                "18446744073709551615",
            ],
            "--smooth",
        ),
        (&["solve", "missing.inp", "--threads", "0"], "--threads"),
        // A negative number reaches the range check (not "unexpected argument '-1'").
        (&["ct", "phantom", "--voxel", "-1"], "--voxel -1"),
        (&["ct", "phantom", "--noise", "-5"], "--noise -5"),
    ];
    for (k, (args, needle)) in cases.iter().enumerate() {
        let out = tmp.path().join(format!("out-{k}"));
        let t = Instant::now();
        let o = Command::new(env!("CARGO_BIN_EXE_maxillo"))
            .args(*args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let elapsed = t.elapsed();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(needle) && err.trim().lines().count() == 1,
            "{args:?}: {err}"
        );
        assert!(err.len() < 300, "{args:?}: a short message: {err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
        assert!(
            elapsed < Duration::from_secs(2),
            "{args:?} took {elapsed:?}"
        );
    }
}

#[test]
fn a_fine_voxel_is_not_refused_through_an_option_never_set() {
    // --voxel 0.3 once failed on the default truth resolution (voxel / 2 < 0.2).
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fine.nii.gz");
    let o = Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .args([
            "ct", "phantom", "--voxel", "0.3", "--fov", "12,12,12", "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.is_file());
}
