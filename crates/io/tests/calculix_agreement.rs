//! Agreement with CalculiX 2.20 on the same decks: the benchmark decks against their
//! committed `.ccx.csv` answers, and decks generated here (every element type CalculiX
//! shares with maxillo, every load and boundary kind, orthotropic material with an
//! orientation) against `ccx` run on the spot (against committed CalculiX answers where `ccx` is absent; CI=true needs `ccx`).

use std::path::{Path, PathBuf};

use maxillo_fem::element::ElementType;
use maxillo_fem::generate;
use maxillo_fem::material::{LinearElastic, Material, Orientation};
use maxillo_fem::model::{
    ElementSection, FacePressure, Gravity, Model, NodalLoad, Prescribed, Step,
};
use maxillo_fem::solve::linear::{solve_static, Options};
use maxillo_io::calculix;
use maxillo_io::csv::{self, Displacements};
use maxillo_io::deck::{self, write::WriteOptions};

fn bench_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../benchmarks/decks")
}

/// Solves every step of a model and returns the last step's displacements by label.
fn maxillo_displacements(model: &Model) -> Displacements {
    let step = model.steps.last().unwrap();
    let sol = solve_static(model, step, &Options::default()).unwrap();
    let dpn = sol.dpn;
    let mut out = Displacements::new();
    for (i, &l) in model.mesh.node_labels.iter().enumerate() {
        let mut u = [0.0; 3];
        u[..dpn].copy_from_slice(&sol.u[i * dpn..(i + 1) * dpn]);
        out.insert(l, u);
    }
    out
}

/// max |a - b| / max |b| over the nodes of `b` (plane models compare ux, uy).
fn relative_difference(a: &Displacements, b: &Displacements, dims: usize) -> f64 {
    let mut scale: f64 = 0.0;
    let mut diff: f64 = 0.0;
    for (label, ub) in b {
        let ua = a
            .get(label)
            .unwrap_or_else(|| panic!("node {label} missing"));
        for k in 0..dims {
            scale = scale.max(ub[k].abs());
            diff = diff.max((ua[k] - ub[k]).abs());
        }
    }
    diff / scale
}

#[test]
fn benchmark_decks_match_calculix_answers() {
    for name in [
        "cantilever_hex",
        "cook_membrane_ps_16",
        "layered_slab_hexwedge",
        "square_block_seed_E6k_nu049",
        "tet10_block",
    ] {
        let d = deck::read(&bench_dir().join(format!("{name}.inp"))).unwrap();
        let ours = maxillo_displacements(&d.model);
        let theirs = csv::read_displacements(&bench_dir().join(format!("{name}.ccx.csv"))).unwrap();
        let rel = relative_difference(&ours, &theirs, d.model.dofs_per_node());
        println!("{name}: max difference / max displacement = {rel:.2e}");
        assert!(rel < 1e-6, "{name}: {rel:e}");
    }
}

/// CalculiX's last displacement block for the deck text: `ccx` run in `dir` where it is
/// installed, else the committed answer `tests/ccx_reference/NAME.dat` (CI=true needs `ccx`).
fn run_ccx(text: &str, dir: &Path, name: &str) -> Displacements {
    let reference = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/ccx_reference")
        .join(calculix::reference_name(name, text));
    let blocks = calculix::answer(text, dir, &reference).unwrap_or_else(|e| panic!("{name}: {e}"));
    blocks.last().expect("a displacement block").values.clone()
}

/// How the generated block is shaped.
#[derive(Clone, Copy)]
struct Shape {
    /// A curved distortion (otherwise an affine one: parallelepiped elements).
    curved: bool,
    /// Section thickness of plane elements.
    thickness: f64,
}

const CURVED: Shape = Shape {
    curved: true,
    thickness: 1.5,
};

/// A distorted block of `kind` with a clamped face, a prescribed displacement, a nodal
/// force, a face pressure and gravity.
fn generated_model(
    kind: ElementType,
    law: LinearElastic,
    orientation: Option<Orientation>,
    shape: Shape,
) -> Model {
    let dim = kind.shape.dim();
    let mut mesh = generate::block(kind, [3, 2, 2], [3.0, 2.0, 2.0]);
    // Sets from the undistorted box, then distort.
    let clamped = mesh.nodes_where(|p| p[0].abs() < 1e-9);
    let far = mesh.nodes_where(|p| (p[0] - 3.0).abs() < 1e-9);
    let top = mesh.faces_where(|p| (p[1] - 2.0).abs() < 1e-9);
    generate::map_coords(&mut mesh, |p| {
        let mut q = p;
        if shape.curved {
            q[0] += 0.1 * p[1] * p[1] - 0.05 * p[2];
            q[1] += 0.08 * p[0] * (2.0 - p[0] / 3.0);
            if dim == 3 {
                q[2] += 0.06 * p[0] * p[1];
            }
        } else {
            q[0] += 0.2 * p[1] - 0.1 * p[2];
            q[1] += 0.1 * p[0];
            if dim == 3 {
                q[2] += 0.05 * p[0] + 0.1 * p[1];
            }
        }
        q
    });
    generate::straighten_edges(&mut mesh);
    let ne = mesh.elements.len();
    let mut step = Step::new_static("LOADS");
    for &n in &clamped {
        for dof in 0..dim {
            step.prescribed.push(Prescribed {
                node: n,
                dof,
                value: 0.0,
            });
        }
    }
    step.prescribed.push(Prescribed {
        node: far[0],
        dof: 0,
        value: 0.01,
    });
    step.nodal_loads.push(NodalLoad {
        node: far[far.len() - 1],
        dof: 1,
        value: -0.5,
    });
    for (e, f) in top {
        step.pressures.push(FacePressure {
            element: e,
            face: f,
            magnitude: 0.3,
        });
    }
    let direction = if dim == 3 {
        [0.0, -0.6, -0.8]
    } else {
        [0.0, -1.0, 0.0]
    };
    for e in 0..ne {
        step.gravity.push(Gravity {
            element: e,
            magnitude: 9.81,
            direction,
        });
    }
    Model {
        heading: format!("generated {kind}"),
        mesh,
        materials: vec![Material {
            elastic: Some(law),
            density: Some(0.2),
            ..Material::new("MAT")
        }],
        sections: vec![
            ElementSection {
                material: 0,
                orientation,
                thickness: shape.thickness
            };
            ne
        ],
        steps: vec![step],
        ..Default::default()
    }
}

fn compare_generated(
    name: &str,
    law: LinearElastic,
    orientation: Option<Orientation>,
    shape: Shape,
) -> f64 {
    let kind = ElementType::from_abaqus(name).unwrap();
    let model = generated_model(kind, law, orientation, shape);
    let text = deck::write::to_string(&model, &WriteOptions::default()).unwrap();
    // Round trip through our own reader: the same model solves to the same answer.
    let back = deck::parse_str(&text, "generated.inp").unwrap();
    let ours = maxillo_displacements(&back.model);
    let direct = maxillo_displacements(&model);
    assert!(
        relative_difference(&ours, &direct, kind.dofs_per_node()) < 1e-12,
        "{name}: round trip changed the answer"
    );
    let dir = tempfile::tempdir().unwrap();
    let theirs = run_ccx(&text, dir.path(), name);
    let rel = relative_difference(&ours, &theirs, kind.dofs_per_node());
    println!("{name}: max difference / max displacement vs ccx = {rel:.2e}");
    rel
}

/// Element types whose formulation is the same in maxillo and CalculiX on any mesh.
const SHARED: &[&str] = &[
    "CPE3", "CPE4", "CPE6", "CPE8", "C3D4", "C3D10", "C3D6", "C3D15", "C3D8", "C3D20",
];

const STEEL: LinearElastic = LinearElastic::Isotropic {
    young: 210.0,
    poisson: 0.3,
};

#[test]
fn generated_decks_match_calculix_isotropic() {
    let mut worst: Vec<(String, f64)> = Vec::new();
    for name in SHARED {
        worst.push((
            name.to_string(),
            compare_generated(name, STEEL, None, CURVED),
        ));
    }
    for (name, rel) in &worst {
        assert!(*rel < 1e-6, "{name}: {rel:e} vs ccx");
    }
}

#[test]
fn generated_decks_match_calculix_orthotropic_with_orientation() {
    let law = LinearElastic::EngineeringConstants {
        e: [110.0, 6.2, 8.0],
        nu12: 0.3,
        nu13: 0.25,
        nu23: 0.35,
        g12: 3.0,
        g13: 2.5,
        g23: 2.8,
    };
    let mut worst = Vec::new();
    for name in ["C3D8", "C3D20", "C3D10", "C3D6", "CPE4", "CPE8"] {
        let o = if name.starts_with("CP") {
            Orientation::rectangular([1.0, 0.6, 0.0], [-0.6, 1.0, 0.0])
        } else {
            Orientation::rectangular([1.0, 0.4, 0.2], [-0.3, 1.0, 0.5])
        };
        worst.push((name, compare_generated(name, law, o, CURVED)));
    }
    for (name, rel) in &worst {
        assert!(*rel < 1e-6, "{name}: {rel:e} vs ccx");
    }
}

/// CalculiX's C3D8I leaves out Taylor's det J0 / det J factor on the incompatible modes
/// (maxillo keeps it, so the element passes the patch test on any distortion); on
/// parallelepipeds det J is constant and the two elements are the same.
#[test]
fn incompatible_modes_match_calculix_on_parallelepipeds() {
    let affine = Shape {
        curved: false,
        thickness: 1.5,
    };
    let rel = compare_generated("C3D8I", STEEL, None, affine);
    assert!(rel < 1e-6, "C3D8I: {rel:e} vs ccx");
}

/// CalculiX models a plane-stress element as a layer of 3D elements of the section's
/// thickness with free faces; maxillo's CPS elements are exact plane stress. The answers
/// differ by the 3D effect of the thickness, which vanishes as the layer gets thin.
#[test]
fn plane_stress_approaches_calculix_as_the_layer_thins() {
    for name in ["CPS6", "CPS8"] {
        let thick = compare_generated(name, STEEL, None, CURVED);
        let thin = compare_generated(
            name,
            STEEL,
            None,
            Shape {
                curved: true,
                thickness: 0.01,
            },
        );
        println!("{name}: difference {thick:.2e} at t = 1.5, {thin:.2e} at t = 0.01");
        assert!(
            thick < 0.05 && thin < 0.1 * thick,
            "{name}: {thick:e} -> {thin:e}"
        );
    }
}
