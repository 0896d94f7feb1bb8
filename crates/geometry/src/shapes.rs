//! Simple closed surfaces for tests and examples.

use crate::mesh::TriMesh;
use crate::vec3::{add, normalize, scale, V3};
use std::collections::HashMap;

/// A sphere of `radius` about `centre` as a subdivided icosahedron: `20 4^subdivisions`
/// triangles, outward, closed and manifold. `subdivisions` is capped at 8.
pub fn icosphere(centre: V3, radius: f64, subdivisions: usize) -> TriMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<V3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .map(normalize)
    .to_vec();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions.min(8) {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(f.len() * 4);
        let mut midpoint = |a: u32, b: u32, v: &mut Vec<V3>| {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                v.push(normalize(scale(add(v[a as usize], v[b as usize]), 0.5)));
                (v.len() - 1) as u32
            })
        };
        for [a, b, c] in f {
            let ab = midpoint(a, b, &mut v);
            let bc = midpoint(b, c, &mut v);
            let ca = midpoint(c, a, &mut v);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    TriMesh {
        vertices: v
            .into_iter()
            .map(|p| add(centre, scale(p, radius)))
            .collect(),
        triangles: f,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn icosphere_is_closed_and_outward() {
        let s = icosphere([1.0, 2.0, 3.0], 10.0, 3);
        assert_eq!(s.triangles.len(), 20 * 64);
        let e = s.edge_stats();
        assert_eq!((e.boundary, e.non_manifold, e.misoriented), (0, 0, 0));
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 1000.0;
        assert!(s.volume() > 0.97 * exact && s.volume() < exact);
    }
}
