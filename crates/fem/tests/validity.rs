//! The small-strain validity check measures strain, rotation and inversion exactly on
//! homogeneous fields.

use maxillo_fem::element::ElementType;
use maxillo_fem::generate;
use maxillo_fem::model::Model;
use maxillo_fem::validity::small_strain_check;

fn block(kind: &str) -> Model {
    let kind = ElementType::from_abaqus(kind).unwrap();
    Model {
        mesh: generate::block(kind, [3, 2, 2], [3.0, 2.0, 2.0]),
        ..Default::default()
    }
}

/// The dofs of u = H x on every node.
fn field(model: &Model, h: [[f64; 3]; 3]) -> Vec<f64> {
    let dpn = model.dofs_per_node();
    let mut u = vec![0.0; model.mesh.num_nodes() * dpn];
    for (n, x) in model.mesh.coords.iter().enumerate() {
        for i in 0..dpn {
            u[n * dpn + i] = (0..3).map(|j| h[i][j] * x[j]).sum();
        }
    }
    u
}

#[test]
fn homogeneous_fields_are_measured_exactly() {
    for kind in ["C3D8", "C3D20", "C3D10", "C3D6"] {
        let m = block(kind);
        let small = small_strain_check(&m, &field(&m, [[0.01, 0.0, 0.0], [0.0; 3], [0.0; 3]]));
        assert!((small.max_strain - 0.01).abs() < 1e-12, "{kind}: {small:?}");
        assert!(small.warnings().is_empty(), "{kind}");
        let large = small_strain_check(&m, &field(&m, [[0.0; 3], [0.0, -0.12, 0.0], [0.0; 3]]));
        assert!((large.max_strain - 0.12).abs() < 1e-12, "{kind}");
        assert_eq!(large.warnings().len(), 1, "{kind}: {:?}", large.warnings());
        assert!(large.warnings()[0].contains("NLGEOM"));
        // A linearised rotation of 0.3 rad: no strain, but outside linear kinematics.
        let rot = small_strain_check(
            &m,
            &field(&m, [[0.0, -0.3, 0.0], [0.3, 0.0, 0.0], [0.0; 3]]),
        );
        assert!(
            rot.max_strain < 1e-12 && (rot.max_rotation - 0.3).abs() < 1e-12,
            "{kind}"
        );
        assert_eq!(rot.warnings().len(), 1);
        // Compressed by 130%: every element inverted.
        let inv = small_strain_check(&m, &field(&m, [[0.0; 3], [0.0; 3], [0.0, 0.0, -1.3]]));
        assert_eq!(inv.inverted_elements.len(), m.mesh.elements.len(), "{kind}");
        assert!((inv.min_deformed_jacobian + 0.3).abs() < 1e-12);
        assert!(inv.warnings()[0].contains("inverted"));
    }
}
