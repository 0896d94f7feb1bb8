//! `maxillo face atlas --calculix` writes a deck that CalculiX and `maxillo solve` solve to
//! the same displacements (C3D8/C3D6 with the muscles' engineering constants and per-element
//! orientations, bone-attached nodes fixed, the left zygomaticus major pulling with 1 N).

use std::process::Command;

fn run(args: &[&str]) {
    let res = Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .args(args)
        .output()
        .expect("run maxillo");
    assert!(
        res.status.success(),
        "maxillo {args:?}: {}",
        String::from_utf8_lossy(&res.stderr)
    );
}

#[test]
fn calculix_and_maxillo_agree_on_the_atlas_deck() {
    let dir = tempfile::tempdir().unwrap();
    let atlas = dir.path().join("atlas");
    run(&[
        "face",
        "atlas",
        "--calculix",
        "--out",
        atlas.to_str().unwrap(),
    ]);
    let deck = std::fs::read_to_string(atlas.join("atlas.inp")).unwrap();
    assert!(deck.contains("TYPE=C3D8,") && deck.contains("TYPE=C3D6,"));
    assert!(!deck.contains("C3D8H") && !deck.contains("C3D6H"));
    assert!(deck.contains("ENGINEERING CONSTANTS") && deck.contains("*ORIENTATION"));

    let ccx_dir = dir.path().join("ccx");
    std::fs::create_dir_all(&ccx_dir).unwrap();
    let reference = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/ccx_reference")
        .join(maxillo_io::calculix::reference_name("atlas", &deck));
    let dat = maxillo_io::calculix::answer(&deck, &ccx_dir, &reference).unwrap();
    let ccx = &dat.last().expect("a displacement block").values;

    let solved = dir.path().join("solve");
    run(&[
        "solve",
        atlas.join("atlas.inp").to_str().unwrap(),
        "--out",
        solved.to_str().unwrap(),
    ]);
    let ours = maxillo_io::csv::read_displacements(&solved.join("displacements.csv")).unwrap();
    assert_eq!(ours.len(), ccx.len());
    let umax = ours
        .values()
        .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
        .fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for (label, c) in ccx {
        let o = ours[label];
        for d in 0..3 {
            worst = worst.max((o[d] - c[d]).abs());
        }
    }
    println!(
        "{} nodes: max |u| = {umax:.6} mm, largest difference to CalculiX {worst:.3e} mm ({:.2e} of max)",
        ccx.len(),
        worst / umax
    );
    assert!(umax > 0.1);
    assert!(worst <= 1e-6 * umax, "{worst} vs {umax}");
}
