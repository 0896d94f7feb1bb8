//! Mesh quality of solid meshes: scaled Jacobians at the corners, Jacobian ratios at the
//! Gauss points and nodes, aspect ratios, and counts by element type and set.
//!
//! The corner scaled Jacobian of an element is, at each corner, the determinant of the
//! three unit edge vectors leaving it (in the element's right-handed local order): 1 for a
//! right-angled corner, 0 for a flat one, negative for an inverted one (for wedges the
//! triangle's corners give at most sin 60 = 0.866). The Jacobian ratio is det J at each
//! stiffness Gauss point and node over its mean
//! ([`maxillo_fem::element::stiffness::check_jacobian`]). The aspect ratio is the longest
//! edge over the shortest.

use std::collections::BTreeMap;

use maxillo_fem::element::stiffness::check_jacobian;
use maxillo_fem::element::Shape;
use maxillo_fem::model::Model;
use maxillo_geometry::vec3::{det3, normalize, sub};
use maxillo_registration::CellKind;
use serde::Serialize;

/// Corner edges (three neighbours per corner, right-handed) of the solids: the
/// hexahedron's and the wedge's are Mesh-Matching's cell tables (the quadratic elements'
/// corners come first, so the same tables serve them).
fn corner_edges(shape: Shape) -> &'static [[usize; 4]] {
    match shape {
        Shape::Hex8 | Shape::Hex20 => CellKind::Hex8.corner_edges(),
        Shape::Wedge6 | Shape::Wedge15 => CellKind::Wedge6.corner_edges(),
        Shape::Tet4 | Shape::Tet10 => &[[0, 1, 2, 3], [1, 2, 0, 3], [2, 0, 1, 3], [3, 0, 2, 1]],
        // Plane elements have no corner frames of three edges.
        Shape::Tri3 | Shape::Tri6 | Shape::Quad4 | Shape::Quad8 => &[],
    }
}

/// The smallest corner scaled Jacobian of an element (corner nodes of `coords`); 1 for
/// shapes without a 3D corner table.
pub fn corner_scaled_jacobian(shape: Shape, coords: &[[f64; 3]]) -> f64 {
    let table = corner_edges(shape);
    if table.is_empty() {
        return 1.0;
    }
    table
        .iter()
        .map(|&[c, a, b, d]| {
            let edge = |o: usize| normalize(sub(coords[o], coords[c]));
            det3(edge(a), edge(b), edge(d))
        })
        .fold(f64::INFINITY, f64::min)
}

/// Longest over shortest edge of the corner-node edges.
pub fn aspect_ratio(shape: Shape, coords: &[[f64; 3]]) -> f64 {
    let mut lo = f64::INFINITY;
    let mut hi: f64 = 0.0;
    for &[c, a, b, d] in corner_edges(shape) {
        for o in [a, b, d] {
            let v = [
                coords[o][0] - coords[c][0],
                coords[o][1] - coords[c][1],
                coords[o][2] - coords[c][2],
            ];
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            lo = lo.min(l);
            hi = hi.max(l);
        }
    }
    if lo > 0.0 {
        hi / lo
    } else {
        f64::INFINITY
    }
}

/// Quality summary of a model's mesh.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quality {
    pub elements: usize,
    pub nodes: usize,
    /// Smallest and mean over elements of the smallest corner scaled Jacobian.
    pub min_scaled_jacobian: f64,
    pub mean_scaled_jacobian: f64,
    /// Smallest det J / mean det J over every element's Gauss points and nodes (negative
    /// when an element is inverted).
    pub min_jacobian_ratio: f64,
    /// Elements with a non-positive Jacobian somewhere.
    pub inverted: usize,
    pub max_aspect_ratio: f64,
    pub mean_aspect_ratio: f64,
    /// Element counts by type name (`C3D8H`, ...).
    pub by_type: BTreeMap<String, usize>,
    /// Element counts by element set.
    pub by_set: BTreeMap<String, usize>,
    /// Node counts by node set.
    pub nodes_by_set: BTreeMap<String, usize>,
}

/// Measures every element of `model`.
pub fn quality(model: &Model) -> Quality {
    let mesh = &model.mesh;
    let ne = mesh.elements.len();
    let mut q = Quality {
        elements: ne,
        nodes: mesh.num_nodes(),
        min_scaled_jacobian: f64::INFINITY,
        mean_scaled_jacobian: 0.0,
        min_jacobian_ratio: f64::INFINITY,
        inverted: 0,
        max_aspect_ratio: 0.0,
        mean_aspect_ratio: 0.0,
        by_type: BTreeMap::new(),
        by_set: model
            .element_sets
            .iter()
            .map(|(k, v)| (k.clone(), v.len()))
            .collect(),
        nodes_by_set: model
            .node_sets
            .iter()
            .map(|(k, v)| (k.clone(), v.len()))
            .collect(),
    };
    for (e, el) in mesh.elements.iter().enumerate() {
        let coords = mesh.element_coords(e);
        let sj = corner_scaled_jacobian(el.kind.shape, &coords);
        let ar = aspect_ratio(el.kind.shape, &coords);
        let ratio = match check_jacobian(el.kind.shape, &coords) {
            Ok(r) => r,
            Err(_) => {
                q.inverted += 1;
                -1.0
            }
        };
        q.min_scaled_jacobian = q.min_scaled_jacobian.min(sj);
        q.mean_scaled_jacobian += sj / ne as f64;
        q.min_jacobian_ratio = q.min_jacobian_ratio.min(ratio);
        q.max_aspect_ratio = q.max_aspect_ratio.max(ar);
        q.mean_aspect_ratio += ar / ne as f64;
        *q.by_type.entry(el.kind.name()).or_default() += 1;
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_cube_and_wedge_are_perfect() {
        let cube = [
            [0., 0., 0.],
            [1., 0., 0.],
            [1., 1., 0.],
            [0., 1., 0.],
            [0., 0., 1.],
            [1., 0., 1.],
            [1., 1., 1.],
            [0., 1., 1.],
        ];
        assert!((corner_scaled_jacobian(Shape::Hex8, &cube) - 1.0).abs() < 1e-14);
        assert!((aspect_ratio(Shape::Hex8, &cube) - 1.0).abs() < 1e-14);
        let wedge = [
            [0., 0., 0.],
            [1., 0., 0.],
            [0., 1., 0.],
            [0., 0., 1.],
            [1., 0., 1.],
            [0., 1., 1.],
        ];
        assert!(corner_scaled_jacobian(Shape::Wedge6, &wedge) > 0.7);
        let mut inverted = cube;
        inverted.swap(0, 4);
        assert!(corner_scaled_jacobian(Shape::Hex8, &inverted) < 0.0);
    }
}
