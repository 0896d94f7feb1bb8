//! Large deformation and dynamics through `maxillo solve`, against CalculiX run on the spot
//! on the same generated decks (against committed CalculiX answers where `ccx` is not installed; CI=true needs `ccx`).
//!
//! * NLGEOM statics: a block clamped at x = 0, stretched 35 % at x = L and bent by an end
//!   load, C3D8 / C3D20 / C3D10 with neo-Hooke and Mooney-Rivlin, C3D8 with `*ELASTIC`: displacements agree to
//!   1e-5 of the largest displacement.
//! * `*DYNAMIC` (HHT, alpha = -0.05): the tip history of a C3D8 cantilever under a
//!   suddenly applied end load agrees to 1e-4 of the largest tip displacement, linear and
//!   NLGEOM.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use maxillo_fem::element::ElementType;
use maxillo_fem::generate;
use maxillo_io::{calculix, csv};

/// CalculiX's displacement blocks for `deck`: `ccx` run in `dir` where it is installed, else
/// the committed answer `tests/ccx_reference/NAME.dat` (a missing `ccx` fails in CI).
fn run_ccx(deck: &str, dir: &Path, name: &str) -> Vec<csv::DatDisplacements> {
    let reference = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/ccx_reference")
        .join(calculix::reference_name(name, deck));
    calculix::answer(deck, dir, &reference).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Runs `maxillo solve` on `deck`; returns the output directory's summary.
fn run_maxillo(deck: &str, dir: &Path) -> serde_json::Value {
    let path = dir.join("ours.inp");
    std::fs::write(&path, deck).unwrap();
    let out = dir.join("out");
    // ASCII VTU: the increments' displacements are read back as text below.
    let res = Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .arg("solve")
        .arg(&path)
        .arg("--vtu")
        .arg("ascii")
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        res.status.success(),
        "maxillo failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// Nodes and elements of a generated block, as deck lines.
fn mesh_lines(kind: &str, divisions: [usize; 3], size: [f64; 3]) -> (String, Vec<(u64, [f64; 3])>) {
    let k = ElementType::from_abaqus(kind).unwrap();
    let mesh = generate::block(k, divisions, size);
    let mut s = String::from("*NODE, NSET=NALL\n");
    let mut nodes = Vec::new();
    for (i, c) in mesh.coords.iter().enumerate() {
        s.push_str(&format!(
            "{}, {:.12e}, {:.12e}, {:.12e}\n",
            mesh.node_labels[i], c[0], c[1], c[2]
        ));
        nodes.push((mesh.node_labels[i], *c));
    }
    s.push_str(&format!("*ELEMENT, TYPE={kind}, ELSET=EALL\n"));
    for e in &mesh.elements {
        let labels: Vec<String> = e
            .nodes
            .iter()
            .map(|&n| mesh.node_labels[n].to_string())
            .collect();
        // At most 16 entries per line.
        let mut fields = vec![e.label.to_string()];
        fields.extend(labels);
        for (i, chunk) in fields.chunks(15).enumerate() {
            let sep = if (i + 1) * 15 < fields.len() {
                ",\n"
            } else {
                "\n"
            };
            s.push_str(&chunk.join(", "));
            s.push_str(sep);
        }
    }
    (s, nodes)
}

fn set_of(nodes: &[(u64, [f64; 3])], pred: impl Fn([f64; 3]) -> bool) -> String {
    let v: Vec<String> = nodes
        .iter()
        .filter(|(_, c)| pred(*c))
        .map(|(l, _)| l.to_string())
        .collect();
    v.chunks(12)
        .map(|c| c.join(", "))
        .collect::<Vec<_>>()
        .join("\n")
}

fn static_deck(kind: &str, divisions: [usize; 3], material: &str) -> String {
    let (l, w, h) = (2.0, 1.0, 1.0);
    let (mesh, nodes) = mesh_lines(kind, divisions, [l, w, h]);
    let end: Vec<_> = nodes
        .iter()
        .filter(|(_, c)| (c[0] - l).abs() < 1e-9)
        .collect();
    let fz = 0.15 / end.len() as f64;
    format!(
        "*HEADING\nNLGEOM block {kind}\n{mesh}\
         *NSET, NSET=FIX\n{}\n*NSET, NSET=LOADED\n{}\n\
         *MATERIAL, NAME=TISSUE\n{material}\n\
         *SOLID SECTION, ELSET=EALL, MATERIAL=TISSUE\n\
         *BOUNDARY\nFIX, 1, 3, 0.\n\
         *STEP, NLGEOM\n*STATIC\n0.25, 1.0, 1e-5, 0.5\n\
         *CONTROLS, PARAMETERS=FIELD\n1e-9, 1e-9\n\
         *BOUNDARY\nLOADED, 1, 1, {}\n\
         *CLOAD\nLOADED, 3, {fz:.9e}\n\
         *NODE PRINT, NSET=NALL\nU\n*END STEP\n",
        set_of(&nodes, |c| c[0].abs() < 1e-9),
        set_of(&nodes, |c| (c[0] - l).abs() < 1e-9),
        0.35 * l,
    )
}

/// Largest nodal difference relative to the largest displacement.
fn relative_difference(ours: &csv::Displacements, theirs: &csv::Displacements) -> (f64, f64) {
    let umax = theirs
        .values()
        .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
        .fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for (label, u) in theirs {
        let v = ours
            .get(label)
            .unwrap_or_else(|| panic!("node {label} missing"));
        for k in 0..3 {
            worst = worst.max((u[k] - v[k]).abs());
        }
    }
    (worst / umax, umax)
}

#[test]
fn nlgeom_statics_match_calculix() {
    let neo = "*HYPERELASTIC, NEO HOOKE\n0.5, 0.2";
    let mr = "*HYPERELASTIC, MOONEY-RIVLIN\n0.35, 0.15, 0.2";
    let cases = [
        ("C3D8", [4, 2, 2], neo, "neo-Hooke"),
        ("C3D8", [4, 2, 2], mr, "Mooney-Rivlin"),
        ("C3D20", [2, 1, 1], neo, "neo-Hooke"),
        ("C3D20", [2, 1, 1], mr, "Mooney-Rivlin"),
        ("C3D10", [2, 1, 1], neo, "neo-Hooke"),
        ("C3D10", [2, 1, 1], mr, "Mooney-Rivlin"),
        ("C3D8", [4, 2, 2], "*ELASTIC\n3.0, 0.3", "St.V.-Kirchhoff"),
    ];
    let mut report = Vec::new();
    for (kind, div, material, law) in cases {
        let dir = tempfile::tempdir().unwrap();
        let deck = static_deck(kind, div, material);
        let name = format!("nlgeom_{kind}_{}", law.replace(['.', ' '], ""));
        let ccx = run_ccx(&deck, dir.path(), &name);
        let theirs = &ccx.last().expect("a displacement block").values;
        let summary = run_maxillo(&deck, dir.path());
        let ours = csv::read_displacements(&dir.path().join("out/displacements.csv")).unwrap();
        let (rel, umax) = relative_difference(&ours, theirs);
        let increments = summary["steps"][0]["increments"]
            .as_array()
            .map_or(0, Vec::len);
        assert_eq!(summary["completed"], true);
        report.push(format!("{kind:6} {law:14} |u|max {umax:.4}  rel. difference {rel:.2e}  ({increments} increments)"));
        assert!(
            rel < 1e-5,
            "{kind} {law}: {rel:e} of the largest displacement {umax}"
        );
    }
    println!("{}", report.join("\n"));
}

fn cantilever_deck(nlgeom: bool, load: f64) -> String {
    let (l, w, h) = (10.0, 1.0, 1.0);
    let (mesh, nodes) = mesh_lines("C3D8", [10, 1, 1], [l, w, h]);
    let tip: Vec<_> = nodes
        .iter()
        .filter(|(_, c)| (c[0] - l).abs() < 1e-9)
        .collect();
    format!(
        "*HEADING\ndynamic cantilever\n{mesh}\
         *NSET, NSET=FIX\n{}\n*NSET, NSET=TIP\n{}\n\
         *MATERIAL, NAME=M\n*ELASTIC\n1000., 0.3\n*DENSITY\n1e-3\n\
         *SOLID SECTION, ELSET=EALL, MATERIAL=M\n\
         *BOUNDARY\nFIX, 1, 3, 0.\n\
         *STEP{}\n*DYNAMIC, DIRECT\n0.01, 0.3\n\
         *CONTROLS, PARAMETERS=FIELD\n1e-9, 1e-9\n\
         *CLOAD\nTIP, 3, {:e}\n\
         *NODE PRINT, NSET=TIP\nU\n*END STEP\n",
        set_of(&nodes, |c| c[0].abs() < 1e-9),
        set_of(&nodes, |c| (c[0] - l).abs() < 1e-9),
        if nlgeom { ", NLGEOM" } else { "" },
        load / tip.len() as f64,
    )
}

/// The tip history from the PVD time series: (time, u of the first tip node) per increment.
fn our_history(out: &Path, node: u64) -> Vec<(f64, [f64; 3])> {
    let pvd = std::fs::read_to_string(out.join("result.pvd")).unwrap();
    let mut hist = Vec::new();
    for line in pvd.lines().filter(|l| l.contains("<DataSet")) {
        let attr = |name: &str| {
            let start = line.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
            let end = start + line[start..].find('"').unwrap();
            line[start..end].to_string()
        };
        let t: f64 = attr("timestep").parse().unwrap();
        let vtu = std::fs::read_to_string(out.join(attr("file"))).unwrap();
        hist.push((t, vtu_point(&vtu, node)));
    }
    hist
}

/// The displacement of the node with label `node` in an ASCII VTU.
fn vtu_point(vtu: &str, node: u64) -> [f64; 3] {
    let array = |name: &str| -> Vec<f64> {
        let start = vtu.find(&format!("Name=\"{name}\"")).unwrap();
        let body_start = start + vtu[start..].find('>').unwrap() + 1;
        let body_end = body_start + vtu[body_start..].find("</DataArray>").unwrap();
        vtu[body_start..body_end]
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect()
    };
    let labels = array("node_label");
    let i = labels.iter().position(|&l| l as u64 == node).unwrap();
    let u = array("displacement");
    [u[3 * i], u[3 * i + 1], u[3 * i + 2]]
}

fn compare_dynamic(nlgeom: bool, load: f64) -> (f64, f64, usize) {
    let dir = tempfile::tempdir().unwrap();
    let deck = cantilever_deck(nlgeom, load);
    let ccx = run_ccx(&deck, dir.path(), &format!("dynamic_nlgeom_{nlgeom}"));
    run_maxillo(&deck, dir.path());
    let node = *ccx[0].values.keys().next().unwrap();
    let hist = our_history(&dir.path().join("out"), node);
    let by_time: BTreeMap<i64, [f64; 3]> = hist
        .iter()
        .map(|(t, u)| ((t * 1e6).round() as i64, *u))
        .collect();
    let umax = ccx
        .iter()
        .map(|b| b.values[&node][2].abs())
        .fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for b in &ccx {
        let u = by_time
            .get(&((b.time * 1e6).round() as i64))
            .unwrap_or_else(|| panic!("no increment at t = {}", b.time));
        let c = b.values[&node];
        for k in 0..3 {
            worst = worst.max((u[k] - c[k]).abs());
        }
    }
    (worst / umax, umax, ccx.len())
}

#[test]
fn dynamic_cantilever_history_matches_calculix() {
    for (nlgeom, load) in [(false, -1.0), (true, -4.0)] {
        let (rel, umax, n) = compare_dynamic(nlgeom, load);
        println!("dynamic cantilever, NLGEOM {nlgeom}: {n} increments, tip |uz|max {umax:.4}, rel. difference {rel:.2e}");
        assert!(rel < 1e-4, "NLGEOM {nlgeom}: {rel:e} of {umax}");
    }
}
