//! Helpers shared by the engine's tests (included with `mod common;`).
#![allow(dead_code)]

use maxillo_fem::element::ElementType;
use maxillo_fem::generate;
use maxillo_fem::material::{LinearElastic, Material, Orientation};
use maxillo_fem::mesh::Mesh;
use maxillo_fem::model::{ElementSection, Model, Step};

/// A model of `mesh` with one material for every element.
pub fn model_with(mesh: Mesh, law: LinearElastic, orientation: Option<Orientation>) -> Model {
    let n = mesh.elements.len();
    Model {
        heading: String::new(),
        mesh,
        materials: vec![Material {
            elastic: Some(law),
            density: Some(1.0),
            ..Material::new("M")
        }],
        sections: vec![
            ElementSection {
                material: 0,
                orientation,
                thickness: 1.0,
            };
            n
        ],
        node_sets: Default::default(),
        element_sets: Default::default(),
        steps: vec![Step::new_static("STEP-1")],
    }
}

pub fn kind(name: &str) -> ElementType {
    ElementType::from_abaqus(name).unwrap()
}

/// A unit block of `kind` with `n` cells per side, interior nodes displaced smoothly
/// (boundary nodes stay on the box faces).
pub fn distorted_block(name: &str, n: usize, amount: f64) -> Mesh {
    let k = kind(name);
    let mut mesh = generate::block(k, [n, n, n], [1.0, 1.0, 1.0]);
    let dim = k.shape.dim();
    generate::map_coords(&mut mesh, |p| {
        let s = |t: f64| (std::f64::consts::PI * t).sin();
        let bump = if dim == 2 {
            s(p[0]) * s(p[1])
        } else {
            s(p[0]) * s(p[1]) * s(p[2])
        };
        let mut q = p;
        q[0] += amount * bump * (0.7 + 0.3 * p[1]);
        q[1] -= amount * bump * (0.4 + 0.5 * p[0]);
        if dim == 3 {
            q[2] += amount * bump * 0.6;
        }
        q
    });
    generate::straighten_edges(&mut mesh);
    mesh
}

/// True when node position `p` is on the boundary of the unit box.
pub fn on_boundary(p: [f64; 3], dim: usize) -> bool {
    (0..dim).any(|k| p[k].abs() < 1e-12 || (p[k] - 1.0).abs() < 1e-12)
}
