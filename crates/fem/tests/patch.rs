//! Patch tests: every element reproduces a constant-strain state exactly on distorted
//! meshes (interior nodes moved, straight-sided elements).

mod common;

use common::*;
use maxillo_fem::material::{LinearElastic, Orientation, VOIGT};
use maxillo_fem::model::Prescribed;
use maxillo_fem::solve::linear::{nodal_strain_stress, solve_static, Options};

/// A linear displacement field u = A x + c.
fn field(p: [f64; 3], dim: usize) -> [f64; 3] {
    let a = [
        [1.0e-3, 2.0e-4, -3.0e-4],
        [-1.5e-4, -6.0e-4, 2.5e-4],
        [4.0e-4, 1.0e-4, 8.0e-4],
    ];
    let mut u = [1e-4, -2e-4, 3e-4];
    for i in 0..dim {
        for j in 0..dim {
            u[i] += a[i][j] * p[j];
        }
    }
    if dim == 2 {
        u[2] = 0.0;
    }
    u
}

fn patch(name: &str, law: LinearElastic, orientation: Option<Orientation>) {
    let mesh = distorted_block(name, 2, 0.08);
    let dim = mesh.dim();
    let mut model = model_with(mesh, law, orientation);
    let mut prescribed = Vec::new();
    for (n, p) in model.mesh.coords.iter().enumerate() {
        if on_boundary(*p, dim) {
            let u = field(*p, dim);
            for d in 0..dim {
                prescribed.push(Prescribed {
                    node: n,
                    dof: d,
                    value: u[d],
                });
            }
        }
    }
    model.steps[0].prescribed = prescribed;
    let step = model.steps[0].clone();
    let sol = solve_static(&model, &step, &Options::default()).unwrap();
    let mut max_err: f64 = 0.0;
    for (n, p) in model.mesh.coords.iter().enumerate() {
        let exact = field(*p, dim);
        for d in 0..dim {
            max_err = max_err.max((sol.u[n * dim + d] - exact[d]).abs());
        }
    }
    assert!(max_err < 1e-12, "{name}: displacement error {max_err:e}");
    // Constant strain everywhere, including the incompatible and projected parts.
    let (strain, _) = nodal_strain_stress(&model, &sol.u).unwrap();
    let g = |i: usize, j: usize| {
        field(
            [
                if j == 0 { 1.0 } else { 0.0 },
                if j == 1 { 1.0 } else { 0.0 },
                if j == 2 { 1.0 } else { 0.0 },
            ],
            dim,
        )[i] - field([0.0; 3], dim)[i]
    };
    for (a, &(i, j)) in VOIGT.iter().enumerate() {
        let exact = if i == j { g(i, i) } else { g(i, j) + g(j, i) };
        let plane_stress_zz = name.starts_with("CPS") && a == 2;
        for eps in &strain {
            if !plane_stress_zz {
                assert!(
                    (eps[a] - exact).abs() < 1e-10,
                    "{name}: strain {a} = {} vs {exact}",
                    eps[a]
                );
            }
        }
    }
}

const ALL: &[&str] = &[
    "CPE3", "CPE4", "CPE6", "CPE8", "CPE3H", "CPE4H", "CPE6H", "CPE8H", "CPE4I", "CPS3", "CPS4",
    "CPS6", "CPS8", "CPS4I", "C3D4", "C3D10", "C3D10H", "C3D6", "C3D6H", "C3D15", "C3D15H", "C3D8",
    "C3D8H", "C3D8I", "C3D20", "C3D20H",
];

#[test]
fn every_element_passes_the_patch_test_isotropic() {
    for name in ALL {
        patch(
            name,
            LinearElastic::Isotropic {
                young: 1000.0,
                poisson: 0.3,
            },
            None,
        );
    }
}

#[test]
fn every_element_passes_the_patch_test_nearly_incompressible() {
    for name in ALL.iter().filter(|n| n.ends_with('H')) {
        patch(
            name,
            LinearElastic::Isotropic {
                young: 1000.0,
                poisson: 0.4999,
            },
            None,
        );
    }
}

#[test]
fn every_element_passes_the_patch_test_rotated_orthotropic() {
    let law = LinearElastic::EngineeringConstants {
        e: [110.0, 6.2, 8.0],
        nu12: 0.3,
        nu13: 0.25,
        nu23: 0.35,
        g12: 3.0,
        g13: 2.5,
        g23: 2.8,
    };
    let o = Orientation::rectangular([1.0, 0.4, 0.2], [-0.3, 1.0, 0.5]).unwrap();
    for name in ALL {
        patch(name, law, Some(o));
    }
}

/// Mass matrices: total mass rho V in each direction, consistent and lumped, lumped
/// diagonal and positive, for every shape.
#[test]
fn mass_matrices_carry_the_total_mass() {
    use maxillo_fem::element::mass::{mass, MassKind};
    use maxillo_fem::element::stiffness::volume;
    for name in ALL {
        let mesh = distorted_block(name, 1, 0.0);
        let k = kind(name);
        let dpn = k.dofs_per_node();
        for e in 0..mesh.elements.len() {
            let c = mesh.element_coords(e);
            let v = volume(k.shape, &c, 1.0).unwrap();
            for how in [MassKind::Consistent, MassKind::Lumped] {
                let m = mass(k, &c, 2.5, 1.0, how).unwrap();
                let total: f64 = (0..m.nrows())
                    .step_by(dpn)
                    .map(|i| (0..m.ncols()).step_by(dpn).map(|j| m[(i, j)]).sum::<f64>())
                    .sum();
                assert!(
                    (total - 2.5 * v).abs() < 1e-12 * v.max(1.0),
                    "{name} {how:?}: {total} vs {}",
                    2.5 * v
                );
                if how == MassKind::Lumped {
                    for i in 0..m.nrows() {
                        assert!(m[(i, i)] > 0.0, "{name}: lumped mass {i} = {}", m[(i, i)]);
                    }
                }
            }
        }
    }
}
