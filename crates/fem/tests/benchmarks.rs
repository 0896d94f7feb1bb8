//! Benchmarks with published answers: Cook's membrane (plane strain and plane stress), the
//! Lamé thick cylinder (compressible and nearly incompressible) and a C3D20 cantilever
//! against Timoshenko beam theory.

mod common;

use common::*;
use maxillo_fem::element::stiffness as el;
use maxillo_fem::generate;
use maxillo_fem::material::LinearElastic;
use maxillo_fem::model::{FacePressure, Model, NodalLoad, Prescribed};
use maxillo_fem::solve::linear::{solve_static, Options, StaticSolution};

/// Adds consistent nodal loads of a uniform traction on the given faces.
fn traction(model: &mut Model, faces: &[(usize, usize)], t: [f64; 3]) {
    let dpn = model.dofs_per_node();
    for &(e, f) in faces {
        let elem = model.mesh.elements[e].clone();
        let c = model.mesh.element_coords(e);
        let fe = el::surface_load_with(elem.kind, &c, f, 1.0, |_, _| t).unwrap();
        for (a, &n) in elem.nodes.iter().enumerate() {
            for d in 0..dpn {
                if fe[a * dpn + d] != 0.0 {
                    model.steps[0].nodal_loads.push(NodalLoad {
                        node: n,
                        dof: d,
                        value: fe[a * dpn + d],
                    });
                }
            }
        }
    }
}

fn fix(model: &mut Model, nodes: &[usize], dofs: &[usize]) {
    for &n in nodes {
        for &d in dofs {
            model.steps[0].prescribed.push(Prescribed {
                node: n,
                dof: d,
                value: 0.0,
            });
        }
    }
}

fn solve(model: &Model) -> StaticSolution {
    solve_static(model, &model.steps[0], &Options::default()).unwrap()
}

/// Cook's membrane: corners (0,0), (48,44), (48,60), (0,44), clamped at x = 0, total
/// vertical shear `force` on x = 48. Returns u_y at (48, 52) and at (48, 60).
fn cook(name: &str, n: usize, young: f64, poisson: f64, force: f64) -> (f64, f64) {
    let mut mesh = generate::block(kind(name), [n, n, 1], [1.0, 1.0, 0.0]);
    generate::map_coords(&mut mesh, |p| {
        let (s, t) = (p[0], p[1]);
        [48.0 * s, (1.0 - t) * 44.0 * s + t * (44.0 + 16.0 * s), 0.0]
    });
    let mut model = model_with(mesh, LinearElastic::Isotropic { young, poisson }, None);
    let left = model.mesh.nodes_where(|p| p[0].abs() < 1e-9);
    fix(&mut model, &left, &[0, 1]);
    let right = model.mesh.faces_where(|p| (p[0] - 48.0).abs() < 1e-9);
    traction(&mut model, &right, [0.0, force / 16.0, 0.0]);
    let sol = solve(&model);
    let at = |x: f64, y: f64| {
        let i = model
            .mesh
            .nodes_where(|p| (p[0] - x).abs() < 1e-9 && (p[1] - y).abs() < 1e-9)[0];
        sol.u[2 * i + 1]
    };
    (at(48.0, 52.0), at(48.0, 60.0))
}

#[test]
fn cook_membrane_plane_strain_nearly_incompressible_hybrid() {
    for name in ["CPE4H", "CPE8H"] {
        let (_, corner) = cook(name, 32, 250.0, 0.4999, 100.0);
        println!("{name} 32x32: top corner u_y = {corner:.4} (reference 7.76)");
        assert!((corner - 7.76).abs() / 7.76 < 0.01, "{name}: {corner}");
    }
    // The plain bilinear element locks.
    let (_, locked) = cook("CPE4", 32, 250.0, 0.4999, 100.0);
    println!("CPE4 32x32: top corner u_y = {locked:.4} (locks)");
    assert!(locked < 0.8 * 7.76);
}

#[test]
fn cook_membrane_plane_stress() {
    let (mid, _) = cook("CPS8", 32, 1.0, 1.0 / 3.0, 1.0);
    println!("CPS8 32x32: u_y(48,52) = {mid:.4} (reference 23.96)");
    assert!((mid - 23.96).abs() / 23.96 < 0.005, "{mid}");
}

/// Plane-strain thick cylinder a = 10, b = 20 under internal pressure p = 1, a quarter with
/// symmetry conditions; radial displacement against Lamé's solution.
fn lame(name: &str, poisson: f64) -> f64 {
    let (a, b, p, young) = (10.0, 20.0, 1.0, 1000.0);
    let mut mesh = generate::block(kind(name), [8, 16, 1], [1.0, 1.0, 0.0]);
    generate::map_coords(&mut mesh, |q| {
        let r = a + (b - a) * q[0];
        let th = std::f64::consts::FRAC_PI_2 * q[1];
        [r * th.cos(), r * th.sin(), 0.0]
    });
    let mut model = model_with(mesh, LinearElastic::Isotropic { young, poisson }, None);
    let on_x = model.mesh.nodes_where(|q| q[1].abs() < 1e-9);
    fix(&mut model, &on_x, &[1]);
    let on_y = model.mesh.nodes_where(|q| q[0].abs() < 1e-9);
    fix(&mut model, &on_y, &[0]);
    let inner = model
        .mesh
        .faces_where(|q| ((q[0] * q[0] + q[1] * q[1]).sqrt() - a).abs() < 1e-9);
    for (e, f) in inner {
        model.steps[0].pressures.push(FacePressure {
            element: e,
            face: f,
            magnitude: p,
        });
    }
    let sol = solve(&model);
    let exact = |r: f64| {
        (1.0 + poisson) / young * a * a * p / (b * b - a * a)
            * ((1.0 - 2.0 * poisson) * r + b * b / r)
    };
    let mut worst: f64 = 0.0;
    for (i, q) in model.mesh.coords.iter().enumerate() {
        let r = (q[0] * q[0] + q[1] * q[1]).sqrt();
        let ur = (sol.u[2 * i] * q[0] + sol.u[2 * i + 1] * q[1]) / r;
        worst = worst.max((ur - exact(r)).abs() / exact(a));
    }
    println!(
        "{name} nu={poisson}: worst radial displacement error {:.3}%",
        100.0 * worst
    );
    worst
}

#[test]
fn lame_thick_cylinder_compressible_and_nearly_incompressible() {
    assert!(lame("CPE8", 0.3) < 0.005);
    assert!(lame("CPE4", 0.3) < 0.005);
    assert!(lame("CPE8H", 0.4999) < 0.005);
    assert!(lame("CPE4H", 0.4999) < 0.005);
}

#[test]
fn cantilever_c3d20_matches_timoshenko() {
    let (l, h, force) = (100.0, 10.0, 100.0);
    let (young, poisson) = (200000.0, 0.3);
    let mesh = generate::block(kind("C3D20"), [40, 4, 4], [l, h, h]);
    let mut model = model_with(mesh, LinearElastic::Isotropic { young, poisson }, None);
    let root = model.mesh.nodes_where(|p| p[0].abs() < 1e-9);
    fix(&mut model, &root, &[0, 1, 2]);
    let tip = model.mesh.faces_where(|p| (p[0] - l).abs() < 1e-9);
    traction(&mut model, &tip, [0.0, 0.0, -force / (h * h)]);
    let sol = solve(&model);
    let i = model.mesh.nodes_where(|p| {
        (p[0] - l).abs() < 1e-9 && (p[1] - h / 2.0).abs() < 1e-9 && (p[2] - h / 2.0).abs() < 1e-9
    })[0];
    let uz = sol.u[3 * i + 2];
    let inertia = h * h * h * h / 12.0;
    let shear_modulus = young / (2.0 * (1.0 + poisson));
    let kappa = 10.0 * (1.0 + poisson) / (12.0 + 11.0 * poisson);
    let timoshenko = -(force * l * l * l / (3.0 * young * inertia)
        + force * l / (kappa * shear_modulus * h * h));
    println!("C3D20 40x4x4 tip u_z = {uz:.5}, Timoshenko {timoshenko:.5}");
    assert!((uz - timoshenko).abs() / timoshenko.abs() < 0.01);
}
