//! The time-integration structure: its stiffness products (banded storage after the
//! reverse Cuthill-McKee renumbering, or sparse rows) equal the assembled matrix's.

mod common;

use common::{distorted_block, model_with};
use maxillo_fem::element::mass::MassKind;
use maxillo_fem::material::{LinearElastic, Rayleigh};
use maxillo_fem::time::{LinearStructure, SecondOrderSystem};

fn check(name: &str, n: usize) {
    let mesh = distorted_block(name, n, 0.1);
    let mut model = model_with(
        mesh,
        LinearElastic::Isotropic {
            young: 10.0,
            poisson: 0.45,
        },
        None,
    );
    model.materials[0].density = Some(2.0);
    let fixed: Vec<(usize, usize)> = model
        .mesh
        .nodes_where(|p| p[0] < 1e-9)
        .into_iter()
        .flat_map(|nd| (0..model.dofs_per_node()).map(move |d| (nd, d)))
        .collect();
    let rayleigh = Rayleigh {
        alpha: 0.3,
        beta: 0.01,
    };
    let s = LinearStructure::new(&model, &fixed, MassKind::Lumped, rayleigh).unwrap();
    let n = s.dofs();
    let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.71).cos()).collect();
    let v: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let (pattern, values) = s.stiffness();
    let expected = pattern.mul(values, &x);
    let mut got = vec![0.0; n];
    s.stiffness_mul(&x, &mut got);
    let scale = expected.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    for (a, b) in got.iter().zip(&expected) {
        assert!((a - b).abs() <= 1e-13 * scale, "{name}: {a} vs {b}");
    }
    // The fused restoring force equals K u + C v.
    let (mut fused, mut scratch) = (vec![0.0; n], vec![0.0; n]);
    s.restoring_force(&x, &v, &mut fused, &mut scratch);
    let (mut ku, mut cv) = (vec![0.0; n], vec![0.0; n]);
    s.internal_force(&x, &mut ku);
    s.damping_force(&x, &v, &mut cv);
    for i in 0..n {
        assert!((fused[i] - ku[i] - cv[i]).abs() <= 1e-12 * scale, "{name}");
    }
}

#[test]
fn stiffness_products_equal_the_assembled_matrix() {
    check("CPE8H", 4);
    check("CPE4", 6);
    check("C3D8", 3);
    check("C3D20", 2);
    // Wide enough that the band would hold too many zeros: sparse rows.
    check("C3D8", 8);
}
