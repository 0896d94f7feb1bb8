//! Element validity of linear hexahedra (`C3D8` node order) and wedges (`C3D6`): the
//! Jacobian determinant at every corner node and integration point (2x2x2 Gauss for the
//! hexahedron; CalculiX's two-point rule for the wedge, the triangle's centroid at
//! `zeta = +-1/sqrt 3`) and the corner scaled Jacobian (determinant of the three unit edge
//! vectors leaving each corner: 1 for a right angle, 0 flat, negative inverted; at most
//! `sin 60 = 0.866` at a wedge's corners).

use maxillo_geometry::vec3::{cross, dot, normalize, sub, V3};
use serde::Serialize;

/// A linear solid cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum CellKind {
    /// 8-node hexahedron, Abaqus/CalculiX `C3D8` order (bottom face 0-3 counter-clockwise
    /// seen from the top face 4-7).
    Hex8,
    /// 6-node wedge, `C3D6` order (triangle 0-2, then 3-5 above it).
    Wedge6,
}

impl CellKind {
    pub fn nodes(self) -> usize {
        match self {
            CellKind::Hex8 => 8,
            CellKind::Wedge6 => 6,
        }
    }

    /// Corner edge table: per corner, `[corner, a, b, c]` with `(a - corner, b - corner,
    /// c - corner)` right-handed in a valid element.
    pub fn corner_edges(self) -> &'static [[usize; 4]] {
        match self {
            CellKind::Hex8 => &[
                [0, 1, 3, 4],
                [1, 2, 0, 5],
                [2, 3, 1, 6],
                [3, 0, 2, 7],
                [4, 7, 5, 0],
                [5, 4, 6, 1],
                [6, 5, 7, 2],
                [7, 6, 4, 3],
            ],
            CellKind::Wedge6 => &[
                [0, 1, 2, 3],
                [1, 2, 0, 4],
                [2, 0, 1, 5],
                [3, 5, 4, 0],
                [4, 3, 5, 1],
                [5, 4, 3, 2],
            ],
        }
    }

    /// Boundary faces (node positions in the cell), oriented outward.
    pub fn faces(self) -> &'static [&'static [usize]] {
        match self {
            CellKind::Hex8 => &[
                &[0, 3, 2, 1],
                &[4, 5, 6, 7],
                &[0, 1, 5, 4],
                &[1, 2, 6, 5],
                &[2, 3, 7, 6],
                &[3, 0, 4, 7],
            ],
            CellKind::Wedge6 => &[
                &[0, 2, 1],
                &[3, 4, 5],
                &[0, 1, 4, 3],
                &[1, 2, 5, 4],
                &[2, 0, 3, 5],
            ],
        }
    }

    /// Reference coordinates of the Jacobian sample points: corners, then integration
    /// points.
    fn samples(self) -> Vec<V3> {
        let g = 1.0 / 3f64.sqrt();
        match self {
            CellKind::Hex8 => {
                let mut v: Vec<V3> = [
                    [-1., -1., -1.],
                    [1., -1., -1.],
                    [1., 1., -1.],
                    [-1., 1., -1.],
                    [-1., -1., 1.],
                    [1., -1., 1.],
                    [1., 1., 1.],
                    [-1., 1., 1.],
                ]
                .to_vec();
                for z in [-g, g] {
                    for y in [-g, g] {
                        for x in [-g, g] {
                            v.push([x, y, z]);
                        }
                    }
                }
                v
            }
            CellKind::Wedge6 => {
                let c = 1.0 / 3.0;
                vec![
                    [0., 0., -1.],
                    [1., 0., -1.],
                    [0., 1., -1.],
                    [0., 0., 1.],
                    [1., 0., 1.],
                    [0., 1., 1.],
                    [c, c, -g],
                    [c, c, g],
                ]
            }
        }
    }

    /// Shape-function derivatives `dN_a/dxi` at reference point `xi`.
    fn dshape(self, xi: V3, out: &mut [V3; 8]) {
        match self {
            CellKind::Hex8 => {
                const S: [[f64; 3]; 8] = [
                    [-1., -1., -1.],
                    [1., -1., -1.],
                    [1., 1., -1.],
                    [-1., 1., -1.],
                    [-1., -1., 1.],
                    [1., -1., 1.],
                    [1., 1., 1.],
                    [-1., 1., 1.],
                ];
                for (a, s) in S.iter().enumerate() {
                    let f = [1.0 + s[0] * xi[0], 1.0 + s[1] * xi[1], 1.0 + s[2] * xi[2]];
                    out[a] = [
                        0.125 * s[0] * f[1] * f[2],
                        0.125 * s[1] * f[0] * f[2],
                        0.125 * s[2] * f[0] * f[1],
                    ];
                }
            }
            CellKind::Wedge6 => {
                let (r, s, z) = (xi[0], xi[1], xi[2]);
                let l = [1.0 - r - s, r, s];
                let dl = [[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]];
                for (half, sz) in [(0usize, -1.0), (3, 1.0)] {
                    let fz = 0.5 * (1.0 + sz * z);
                    for k in 0..3 {
                        out[half + k] = [dl[k][0] * fz, dl[k][1] * fz, l[k] * 0.5 * sz];
                    }
                }
            }
        }
    }
}

/// Jacobian determinants of one cell at its corners then its integration points (same
/// units as the coordinates, cubed).
pub fn jacobians(kind: CellKind, x: &[V3]) -> Vec<f64> {
    let mut d = [[0.0; 3]; 8];
    kind.samples()
        .into_iter()
        .map(|xi| {
            kind.dshape(xi, &mut d);
            let mut j = [[0.0; 3]; 3]; // columns dx/dxi_b
            for a in 0..kind.nodes() {
                for b in 0..3 {
                    for c in 0..3 {
                        j[b][c] += x[a][c] * d[a][b];
                    }
                }
            }
            dot(j[0], cross(j[1], j[2]))
        })
        .collect()
}

/// Smallest corner scaled Jacobian of a cell.
pub fn scaled_jacobian(kind: CellKind, x: &[V3]) -> f64 {
    kind.corner_edges()
        .iter()
        .map(|&[c, a, b, d]| {
            let u = normalize(sub(x[a], x[c]));
            let v = normalize(sub(x[b], x[c]));
            let w = normalize(sub(x[d], x[c]));
            dot(u, cross(v, w))
        })
        .fold(f64::INFINITY, f64::min)
}

/// The validity of one cell.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CellQuality {
    /// Smallest det J over corners and integration points.
    pub min_det: f64,
    pub scaled_jacobian: f64,
}

impl CellQuality {
    pub fn of(kind: CellKind, x: &[V3]) -> CellQuality {
        CellQuality {
            min_det: jacobians(kind, x).into_iter().fold(f64::INFINITY, f64::min),
            scaled_jacobian: scaled_jacobian(kind, x),
        }
    }

    /// Valid: positive det J everywhere sampled and a scaled Jacobian of at least `floor`.
    pub fn is_valid(&self, floor: f64) -> bool {
        self.min_det > 0.0 && self.scaled_jacobian >= floor && self.scaled_jacobian > 0.0
    }
}

/// A cell of a mesh: its kind and node indices.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    pub kind: CellKind,
    pub nodes: Vec<usize>,
}

/// Boundary faces of a cell mesh (faces used by one cell), split into triangles, oriented
/// outward.
pub fn boundary_triangles(cells: &[Cell]) -> Vec<[usize; 3]> {
    use std::collections::HashMap;
    let mut count: HashMap<Vec<usize>, (usize, Vec<usize>)> = HashMap::new();
    for c in cells {
        for f in c.kind.faces() {
            let nodes: Vec<usize> = f.iter().map(|&k| c.nodes[k]).collect();
            let mut key = nodes.clone();
            key.sort_unstable();
            count.entry(key).or_insert((0, nodes)).0 += 1;
        }
    }
    let mut faces: Vec<Vec<usize>> = count
        .into_values()
        .filter(|(n, _)| *n == 1)
        .map(|(_, f)| f)
        .collect();
    faces.sort();
    let mut out = Vec::new();
    for f in faces {
        for k in 1..f.len() - 1 {
            out.push([f[0], f[k], f[k + 1]]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const CUBE: [V3; 8] = [
        [0., 0., 0.],
        [2., 0., 0.],
        [2., 2., 0.],
        [0., 2., 0.],
        [0., 0., 2.],
        [2., 0., 2.],
        [2., 2., 2.],
        [0., 2., 2.],
    ];

    #[test]
    fn cube_and_wedge() {
        let j = jacobians(CellKind::Hex8, &CUBE);
        assert_eq!(j.len(), 16);
        assert!(j.iter().all(|&d| (d - 1.0).abs() < 1e-12));
        assert!((scaled_jacobian(CellKind::Hex8, &CUBE) - 1.0).abs() < 1e-12);
        let w = [CUBE[0], CUBE[1], CUBE[3], CUBE[4], CUBE[5], CUBE[7]];
        let jw = jacobians(CellKind::Wedge6, &w);
        // reference wedge volume 1 (triangle 1/2 x height 2) -> physical 4
        assert!(jw.iter().all(|&d| (d - 4.0).abs() < 1e-12), "{jw:?}");
        // the right triangle's 45-degree corners
        assert!((scaled_jacobian(CellKind::Wedge6, &w) - 0.5f64.sqrt()).abs() < 1e-12);
        let mut bad = CUBE;
        bad[6] = [0.5, 0.5, 0.5];
        let q = CellQuality::of(CellKind::Hex8, &bad);
        assert!(q.min_det < 0.0 && !q.is_valid(0.0));
        assert!(CellQuality::of(CellKind::Hex8, &CUBE).is_valid(0.9));
    }

    #[test]
    fn boundary_of_two_cubes() {
        let cells = vec![
            Cell {
                kind: CellKind::Hex8,
                nodes: (0..8).collect(),
            },
            Cell {
                kind: CellKind::Hex8,
                nodes: vec![4, 5, 6, 7, 8, 9, 10, 11],
            },
        ];
        assert_eq!(boundary_triangles(&cells).len(), 20);
    }
}
