//! Mixed (`H`) elements under finite strain with a nearly incompressible neo-Hookean law
//! (`K / mu = 5000`, small-strain `nu = 0.4999`):
//!
//! - homogeneous uniaxial stretch and compression of a distorted block with free lateral
//!   faces, against the closed-form lateral stretch and nominal stress (every element
//!   reproduces a homogeneous state exactly, so only the Newton tolerance is left);
//! - Cook's membrane in plane strain under a shear load large enough to deflect the tip by
//!   about a third of the span: CPE4H and CPE8H converge under refinement to one value,
//!   C3D8H and C3D20H extruded one layer thick with `u_z = 0` give the same value, while the
//!   plain displacement elements (CPE4, C3D8) lock.

mod common;

use common::{distorted_block, kind};
use maxillo_fem::element::stiffness as el;
use maxillo_fem::generate;
use maxillo_fem::material::hyperelastic::{HyperelasticLaw, NeoHooke};
use maxillo_fem::material::Material;
use maxillo_fem::mesh::Mesh;
use maxillo_fem::model::{
    Controls, ElementSection, Incrementation, Model, NodalLoad, Prescribed, Procedure, Step,
};
use maxillo_fem::solve::linear::Options;
use maxillo_fem::solve::newton::{self, NonlinearSolution, StepStart, System};

/// Shear modulus and bulk modulus of the law: `K / mu = 5000`.
const MU: f64 = 1.0;
const BULK: f64 = 5000.0;

/// Neo-Hooke with `C10 = mu / 2`, `D1 = 2 / K`.
fn law() -> NeoHooke {
    NeoHooke::new("RUBBER", MU / 2.0, 2.0 / BULK).unwrap()
}

fn model_of(mesh: Mesh, step: Step) -> Model {
    let young = 9.0 * BULK * MU / (3.0 * BULK + MU);
    let poisson = (3.0 * BULK - 2.0 * MU) / (2.0 * (3.0 * BULK + MU));
    let mut material = Material::isotropic("RUBBER", young, poisson).unwrap();
    material.hyperelastic = Some(HyperelasticLaw::NeoHooke(law()));
    let ne = mesh.elements.len();
    Model {
        mesh,
        materials: vec![material],
        sections: vec![
            ElementSection {
                material: 0,
                orientation: None,
                thickness: 1.0,
            };
            ne
        ],
        steps: vec![step],
        ..Model::default()
    }
}

/// An NLGEOM static step with Newton tolerances far below the Abaqus defaults, so that the
/// comparisons below measure the discretisation and not the stopping test.
fn nlgeom_step(initial: f64) -> Step {
    Step {
        nlgeom: true,
        procedure: Procedure::Static(Incrementation {
            initial,
            maximum: 0.25,
            minimum: 1e-4,
            ..Incrementation::default()
        }),
        controls: Controls {
            residual: 1e-7,
            correction: 1e-6,
            zero_flux: 1e-12,
            // A nearly incompressible increment always needs a few extra iterations (the
            // linear predictor violates J = 1 at second order, and K / mu = 5000 amplifies
            // that), so let increments of up to 8 iterations grow the next one.
            increase_below: 8,
            ..Controls::default()
        },
        ..Step::new_static("LOAD")
    }
}

fn solve(model: &Model) -> NonlinearSolution {
    let step = &model.steps[0];
    let Procedure::Static(inc) = step.procedure else {
        unreachable!("a static step")
    };
    let mut sys = System::new(model, step, true, &Options::default()).unwrap();
    newton::solve_static_nonlinear(&mut sys, step, &inc, &StepStart::default(), &mut |_, _| {})
        .unwrap()
}

fn fix(step: &mut Step, nodes: &[usize], dof: usize, value: f64) {
    for &node in nodes {
        step.prescribed.push(Prescribed { node, dof, value });
    }
}

/// Cauchy principal stresses of the compressible neo-Hooke law at principal stretches `l`:
/// `sigma_i = 2 C10 / J (b̄_i - Ī1 / 3) + 2 (J - 1) / D1`.
fn neo_hooke_principal(l: [f64; 3]) -> [f64; 3] {
    let (c10, d1) = (MU / 2.0, 2.0 / BULK);
    let j = l[0] * l[1] * l[2];
    let b = l.map(|x| x * x * j.powf(-2.0 / 3.0));
    let i1 = b[0] + b[1] + b[2];
    b.map(|bi| 2.0 * c10 / j * (bi - i1 / 3.0) + 2.0 * (j - 1.0) / d1)
}

/// The lateral stretch `m` with zero lateral stress under axial stretch `lambda`: both
/// lateral stretches in 3D, the in-plane one in plane strain (out-of-plane stretch 1).
/// Newton on `sigma_22(m) = 0` with a central-difference slope.
fn lateral_stretch(lambda: f64, plane: bool) -> f64 {
    let stretches = |m: f64| [lambda, m, if plane { 1.0 } else { m }];
    let mut m = if plane {
        1.0 / lambda
    } else {
        lambda.powf(-0.5)
    };
    for _ in 0..50 {
        let s = neo_hooke_principal(stretches(m))[1];
        let h = 1e-7 * m;
        let slope = (neo_hooke_principal(stretches(m + h))[1]
            - neo_hooke_principal(stretches(m - h))[1])
            / (2.0 * h);
        let dm = s / slope;
        m -= dm;
        if dm.abs() < 1e-15 {
            break;
        }
    }
    m
}

/// Uniaxial stretch `lambda` of a distorted unit block of `name` (2 cells per side) with
/// symmetry planes x = 0, y = 0 (z = 0), the end x = 1 moved to `lambda` and the lateral
/// faces free. Returns the worst relative deviation of the nodal displacements from the
/// homogeneous closed form and the relative error of the end force (nominal stress).
fn uniaxial(name: &str, lambda: f64) -> (f64, f64) {
    let mesh = distorted_block(name, 2, 0.08);
    let plane = mesh.dim() == 2;
    let dim = mesh.dim();
    let mut step = nlgeom_step(0.1);
    for d in 0..dim {
        let on_plane = mesh.nodes_where(|p| p[d].abs() < 1e-12);
        fix(&mut step, &on_plane, d, 0.0);
    }
    let end = mesh.nodes_where(|p| (p[0] - 1.0).abs() < 1e-12);
    fix(&mut step, &end, 0, lambda - 1.0);
    let model = model_of(mesh, step);
    let sol = solve(&model);
    let m = lateral_stretch(lambda, plane);
    let stretch = [lambda, m, m];
    let mut worst: f64 = 0.0;
    for (i, p) in model.mesh.coords.iter().enumerate() {
        for d in 0..dim {
            let exact = (stretch[d] - 1.0) * p[d];
            worst = worst.max((sol.u[dim * i + d] - exact).abs() / (lambda - 1.0).abs());
        }
    }
    let force: f64 = end.iter().map(|&n| sol.reactions[dim * n]).sum();
    // Nominal stress P11 = J sigma_11 / lambda on the unit reference area.
    let sigma = neo_hooke_principal([lambda, m, if plane { 1.0 } else { m }])[0];
    let nominal = if plane { m * sigma } else { m * m * sigma };
    let iterations: usize = sol.increments.iter().map(|r| r.iterations).sum();
    let corner = model
        .mesh
        .nodes_where(|p| (0..dim).all(|d| (p[d] - 1.0).abs() < 1e-12))[0];
    println!(
        "{name:6} lambda = {lambda:.2}: lateral stretch {:.6} (closed form {m:.6}, \
         lambda^-1/2 = {:.6}, 1/lambda = {:.6}), end force {force:.6} (closed form \
         {nominal:.6}), {} increments, {iterations} iterations",
        1.0 + sol.u[dim * corner + 1],
        lambda.powf(-0.5),
        1.0 / lambda,
        sol.increments.len()
    );
    (worst, (force - nominal).abs() / nominal.abs())
}

#[test]
fn homogeneous_uniaxial_stretch_and_compression_match_the_closed_form() {
    for name in ["C3D8H", "C3D20H", "CPE4H", "CPE8H"] {
        for lambda in [1.5, 0.6] {
            let (u_err, f_err) = uniaxial(name, lambda);
            println!("        displacement error {u_err:.2e}, force error {f_err:.2e}");
            // The homogeneous state lies in every element's space (the constant or linear
            // pressure holds the exact constant pressure), so what is left is the Newton
            // stopping test: residual 1e-7 of the mean force, correction 1e-6 of the
            // increment, and the last iteration of a quadratic convergence is far below.
            assert!(
                u_err < 1e-7,
                "{name} lambda {lambda}: displacement {u_err:.3e}"
            );
            assert!(f_err < 1e-6, "{name} lambda {lambda}: force {f_err:.3e}");
        }
    }
    // The law is nearly incompressible: the closed-form lateral stretch is within 1e-4 of
    // the incompressible lambda^-1/2 (J - 1 = p / K with p of order mu).
    for lambda in [1.5, 0.6] {
        let m = lateral_stretch(lambda, false);
        assert!((m - lambda.powf(-0.5)).abs() < 1e-4 * m, "{lambda}: {m}");
    }
}

/// Total vertical shear on Cook's right edge (a dead load, `4 / 3 E` of the small-strain
/// modulus `E = 3 mu`): deflects the top corner by about 16, a third of the 48 span.
const COOK_FORCE: f64 = 4.0;

/// Cook's membrane (corners (0,0), (48,44), (48,60), (0,44)), `n x n` elements of `name`,
/// clamped at x = 0, total shear `COOK_FORCE` on x = 48; solid elements are one layer of
/// unit thickness with `u_z = 0` everywhere (plane strain). Returns `u_y` at (48, 60) and
/// the Newton iterations.
fn cook(name: &str, n: usize) -> (f64, usize) {
    let k = kind(name);
    let solid = k.shape.dim() == 3;
    let mut mesh = generate::block(k, [n, n, 1], [1.0, 1.0, 1.0]);
    generate::map_coords(&mut mesh, |p| {
        let (s, t) = (p[0], p[1]);
        [48.0 * s, (1.0 - t) * 44.0 * s + t * (44.0 + 16.0 * s), p[2]]
    });
    let dpn = mesh.dim();
    let mut step = nlgeom_step(0.1);
    let left = mesh.nodes_where(|p| p[0].abs() < 1e-9);
    fix(&mut step, &left, 0, 0.0);
    fix(&mut step, &left, 1, 0.0);
    if solid {
        let all: Vec<usize> = (0..mesh.num_nodes()).collect();
        fix(&mut step, &all, 2, 0.0);
    }
    let traction = [0.0, COOK_FORCE / 16.0, 0.0];
    for (e, f) in mesh.faces_where(|p| (p[0] - 48.0).abs() < 1e-9) {
        let elem = &mesh.elements[e];
        let fe = el::surface_load_with(elem.kind, &mesh.element_coords(e), f, 1.0, |_, _| traction)
            .unwrap();
        for (a, &node) in elem.nodes.iter().enumerate() {
            let value = fe[a * dpn + 1];
            if value != 0.0 {
                step.nodal_loads.push(NodalLoad {
                    node,
                    dof: 1,
                    value,
                });
            }
        }
    }
    let model = model_of(mesh, step);
    let sol = solve(&model);
    let corner = model
        .mesh
        .nodes_where(|p| (p[0] - 48.0).abs() < 1e-9 && (p[1] - 60.0).abs() < 1e-9)[0];
    let iterations = sol.increments.iter().map(|r| r.iterations).sum();
    let uy = sol.u[dpn * corner + 1];
    println!(
        "{name:6} {n:2}x{n:2}: corner u_y = {uy:.5}, {} increments, {iterations} iterations",
        sol.increments.len()
    );
    (uy, iterations)
}

/// Richardson extrapolation of three results on meshes refined by 2, with the observed
/// rate; returns the limit and the ratio of successive differences.
fn extrapolate(q: &[f64]) -> (f64, f64) {
    let ratio = (q[1] - q[0]) / (q[2] - q[1]);
    (q[2] + (q[2] - q[1]) / (ratio - 1.0), ratio)
}

#[test]
fn cook_membrane_large_deflection_hybrid_converges_plain_locks() {
    let q4: Vec<f64> = [8, 16, 32].iter().map(|&n| cook("CPE4H", n).0).collect();
    let q8: Vec<f64> = [4, 8, 16].iter().map(|&n| cook("CPE8H", n).0).collect();
    let (limit4, ratio4) = extrapolate(&q4);
    let (limit8, ratio8) = extrapolate(&q8);
    let reference = 0.5 * (limit4 + limit8);
    println!(
        "extrapolated corner u_y: CPE4H {limit4:.4} (differences shrink by {ratio4:.2} per \
         refinement), CPE8H {limit8:.4} (by {ratio8:.2}); reference {reference:.4}"
    );
    // Large deflection: a third of the 48 span, where the small-strain solution of the same
    // load would be 19.4 F / E = 25.9; the rotating membrane stiffens.
    assert!(reference > 14.0 && reference < 20.0, "{reference}");
    // Both hybrid elements converge monotonically from below. The re-entrant clamped
    // corner at (0, 44) is a stress singularity, so the rate is below the smooth-solution
    // rates (differences shrink by 2^1.5 to 2^2 rather than 2^2 and 2^4).
    for (q, ratio) in [(&q4, ratio4), (&q8, ratio8)] {
        assert!(q[0] < q[1] && q[1] < q[2], "{q:?}");
        assert!(ratio > 2.5, "{q:?}: {ratio}");
    }
    // To the same limit: the two extrapolations agree to a fraction of the remaining
    // discretisation error, and the finest meshes are within 1 % of it.
    assert!(
        (limit4 - limit8).abs() < 0.005 * reference,
        "{limit4} {limit8}"
    );
    assert!((q4[2] - reference).abs() < 0.01 * reference, "{q4:?}");
    assert!((q8[2] - reference).abs() < 0.01 * reference, "{q8:?}");

    // The same discretisations in 3D, one layer with u_z = 0, give the plane-strain
    // answers: C3D8H is CPE4H (constant pressure, the same 2x2 rule in each z layer),
    // C3D20H is CPE8H (its linear pressure's z term vanishes). Both stop at the same
    // Newton tolerance, hence 1e-5 rather than round-off.
    let (h8, _) = cook("C3D8H", 16);
    let (h20, _) = cook("C3D20H", 8);
    assert!(
        (h8 - q4[1]).abs() < 1e-5 * q4[1],
        "C3D8H {h8} CPE4H {}",
        q4[1]
    );
    assert!(
        (h20 - q8[1]).abs() < 1e-5 * q8[1],
        "C3D20H {h20} CPE8H {}",
        q8[1]
    );

    // The plain displacement elements lock: refining does not help.
    let (cpe4, _) = cook("CPE4", 32);
    let (c3d8, _) = cook("C3D8", 16);
    println!(
        "locking: CPE4 32x32 {:.3}, C3D8 16x16 {:.3} of the reference",
        cpe4 / reference,
        c3d8 / reference
    );
    assert!(cpe4 < 0.8 * reference, "CPE4 {cpe4} vs {reference}");
    assert!(c3d8 < 0.8 * reference, "C3D8 {c3d8} vs {reference}");
}
