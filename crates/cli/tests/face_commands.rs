//! `maxillo face atlas` and `maxillo face muscle` write what they promise; a smile from an
//! activations file moves both mouth corners up.

use std::process::Command;

fn run(args: &[&str]) {
    let res = Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .args(args)
        .output()
        .expect("run maxillo");
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
}

#[test]
fn atlas_and_muscle_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("atlas");
    run(&["face", "atlas", "--out", a.to_str().unwrap()]);
    for f in [
        "atlas.vtu",
        "atlas.inp",
        "atlas_front.png",
        "atlas_profile.png",
        "muscles_front.png",
        "summary.json",
    ] {
        assert!(a.join(f).is_file(), "{f}");
    }
    let vtu = std::fs::read_to_string(a.join("atlas.vtu")).unwrap();
    assert!(vtu.contains("\"fibre\"") && vtu.contains("set_ZYGOMATICUS_MAJOR_L"));
    let deck = std::fs::read_to_string(a.join("atlas.inp")).unwrap();
    assert!(deck.contains("C3D8H") && deck.contains("*BOUNDARY") && deck.contains("*CLOAD"));

    let m = dir.path().join("zm");
    run(&[
        "face",
        "muscle",
        "--muscle",
        "Zygomaticus-Major-Left",
        "--force",
        "1",
        "--out",
        m.to_str().unwrap(),
    ]);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(m.join("summary.json")).unwrap()).unwrap();
    assert!(s["max_displacement"].as_f64().unwrap() > 0.1);
    assert!(s["landmarks"]["Ch_L"]["displacement"][2].as_f64().unwrap() > 0.0);
    for f in [
        "face.vtu",
        "before_front.png",
        "after_front.png",
        "displacements.csv",
    ] {
        assert!(m.join(f).is_file(), "{f}");
    }

    // large deformation: Newton over load increments, recorded in the summary
    let nl = dir.path().join("zm_nonlinear");
    run(&[
        "face",
        "muscle",
        "--muscle",
        "zygomaticus-major-left",
        "--nonlinear",
        "--increments",
        "4",
        "--out",
        nl.to_str().unwrap(),
    ]);
    let n: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(nl.join("summary.json")).unwrap()).unwrap();
    assert!(n["analysis"].as_str().unwrap().contains("NLGEOM"));
    assert_eq!(n["solver"]["increments"].as_u64(), Some(4));
    assert!(n["solver"]["iterations"].as_u64().unwrap() >= 4);
    assert_eq!(n["solver"]["increment_log"].as_array().unwrap().len(), 4);
    let ch = |v: &serde_json::Value| v["landmarks"]["Ch_L"]["magnitude"].as_f64().unwrap();
    assert!(
        (ch(&n) - ch(&s)).abs() < 0.05 * ch(&s),
        "{} vs {}",
        ch(&n),
        ch(&s)
    );
    assert!(nl.join("face.vtu").is_file() && nl.join("after_front.png").is_file());

    let smile = dir.path().join("smile.toml");
    std::fs::write(
        &smile,
        "[[muscle]]\nname = \"zygomaticus-major\"\nforce = 1.0\nactivation = 0.5\n",
    )
    .unwrap();
    let sm = dir.path().join("smile");
    run(&[
        "face",
        "muscle",
        "--muscle",
        "all",
        "--activations",
        smile.to_str().unwrap(),
        "--out",
        sm.to_str().unwrap(),
    ]);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sm.join("summary.json")).unwrap()).unwrap();
    let l = &s["landmarks"]["Ch_L"]["displacement"];
    let r = &s["landmarks"]["Ch_R"]["displacement"];
    assert!(l[2].as_f64().unwrap() > 0.0 && r[2].as_f64().unwrap() > 0.0);
    assert!(
        (l[0].as_f64().unwrap() + r[0].as_f64().unwrap()).abs() < 1e-9,
        "symmetric smile"
    );
}
