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

/// The largest principal strain, its element, the rotation and det(I + H) equal, bit for
/// bit, those of evaluating every eigenvalue at every point, on fields that vary from
/// element to element (the check computes eigenvalues only where they can be the largest).
#[test]
fn passing_over_points_changes_no_measure() {
    use maxillo_fem::element::{shape, stiffness};
    use maxillo_fem::quadrature;
    use nalgebra::{Matrix3, SymmetricEigen};
    for kind in ["C3D8", "C3D20", "C3D10", "C3D6"] {
        let k = ElementType::from_abaqus(kind).unwrap();
        let m = Model {
            mesh: generate::block(k, [5, 4, 3], [3.0, 2.0, 2.0]),
            ..Default::default()
        };
        for seed in 0..4u64 {
            // Smooth fields plus element-to-element roughness, some near-uniform.
            let u: Vec<f64> = (0..m.mesh.num_nodes() * 3)
                .map(|g| {
                    let x = m.mesh.coords[g / 3];
                    let rough = ((g as u64 * 2654435761 + seed * 97) % 1000) as f64 / 1e3;
                    1e-3 * (x[0] * (seed as f64 + 1.0) + x[1] * x[2]) + 1e-5 * rough * seed as f64
                })
                .collect();
            let mut want = (0.0f64, 0u64, 0.0f64, 1.0f64);
            for (e, el) in m.mesh.elements.iter().enumerate() {
                let coords = m.mesh.element_coords(e);
                let points = quadrature::stiffness_rule(el.kind.shape)
                    .into_iter()
                    .map(|q| q.xi)
                    .chain(shape::node_coords(el.kind.shape));
                let mut s = 0.0f64;
                for xi in points {
                    let g =
                        stiffness::point_geometry(el.kind.shape, &coords, xi, 1.0, 1.0).unwrap();
                    let mut h = Matrix3::<f64>::zeros();
                    for (a, &n) in el.nodes.iter().enumerate() {
                        for i in 0..3 {
                            for j in 0..3 {
                                h[(i, j)] += u[n * 3 + i] * g.dndx[a][j];
                            }
                        }
                    }
                    let eps = 0.5 * (h + h.transpose());
                    let w = 0.5 * (h - h.transpose());
                    s = SymmetricEigen::new(eps)
                        .eigenvalues
                        .iter()
                        .fold(s, |m, v| m.max(v.abs()));
                    let rot = (w[(0, 1)].powi(2) + w[(0, 2)].powi(2) + w[(1, 2)].powi(2)).sqrt();
                    want.2 = want.2.max(rot);
                    want.3 = want.3.min((Matrix3::identity() + h).determinant());
                }
                if s > want.0 {
                    want.0 = s;
                    want.1 = el.label;
                }
            }
            let got = small_strain_check(&m, &u);
            assert_eq!(got.max_strain.to_bits(), want.0.to_bits(), "{kind} {seed}");
            assert_eq!(got.max_strain_element, want.1, "{kind} {seed}");
            assert_eq!(
                got.max_rotation.to_bits(),
                want.2.to_bits(),
                "{kind} {seed}"
            );
            assert_eq!(
                got.min_deformed_jacobian.to_bits(),
                want.3.to_bits(),
                "{kind} {seed}"
            );
        }
    }
}
