//! The matrix-free element product (B^T D B u summed over the quadrature points) equals the
//! element stiffness matrix times u, for every element type, on distorted elements with an
//! anisotropic material.

mod common;

use common::{distorted_block, kind};
use maxillo_fem::element::stiffness as el;
use maxillo_fem::material::LinearElastic;

const ALL: &[&str] = &[
    "CPE3", "CPE4", "CPE6", "CPE8", "CPE3H", "CPE4H", "CPE6H", "CPE8H", "CPE4I", "CPS3", "CPS4",
    "CPS6", "CPS8", "CPS4I", "C3D4", "C3D10", "C3D10H", "C3D6", "C3D6H", "C3D15", "C3D15H", "C3D8",
    "C3D8H", "C3D8I", "C3D20", "C3D20H",
];

#[test]
fn matrix_free_product_equals_the_stiffness_matrix() {
    let d = LinearElastic::EngineeringConstants {
        e: [3.0, 1.5, 2.0],
        nu12: 0.3,
        nu13: 0.2,
        nu23: 0.25,
        g12: 0.9,
        g13: 0.7,
        g23: 0.8,
    }
    .stiffness();
    for name in ALL {
        let mesh = distorted_block(name, 1, 0.15);
        for (e, elem) in mesh.elements.iter().enumerate() {
            let coords = mesh.element_coords(e);
            let k = el::stiffness(kind(name), &coords, &d, 1.3).unwrap();
            let u: Vec<f64> = (0..k.ncols())
                .map(|i| ((i * 7 + e * 3) as f64 * 0.37).sin())
                .collect();
            let expected = &k * nalgebra::DVector::from_column_slice(&u);
            let got = el::stiffness_apply(elem.kind, &coords, &d, 1.3, &u).unwrap();
            let scale = expected.amax();
            for (a, b) in got.iter().zip(expected.iter()) {
                assert!((a - b).abs() <= 1e-12 * scale, "{name}: {a} vs {b}");
            }
        }
    }
}
