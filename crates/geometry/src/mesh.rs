//! Triangle surface meshes and their measures.

use crate::vec3::{cross, dot, norm, normalize, sub};

/// A triangle mesh: vertex positions (mm) and triangles as vertex-index triples, wound
/// counter-clockwise seen from outside (normals point outward).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

/// Edge statistics of a mesh: what makes it closed and manifold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EdgeStats {
    /// Distinct undirected edges.
    pub edges: usize,
    /// Edges used by one triangle only (holes).
    pub boundary: usize,
    /// Edges used by more than two triangles.
    pub non_manifold: usize,
    /// Edges traversed twice in the same direction (inconsistent orientation).
    pub misoriented: usize,
}

impl TriMesh {
    /// Sum of triangle areas, mm^2.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                0.5 * norm(cross(sub(b, a), sub(c, a)))
            })
            .sum()
    }

    /// Enclosed volume by the divergence theorem, mm^3; positive when normals point out.
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                dot(a, cross(b, c)) / 6.0
            })
            .sum()
    }

    /// Axis-aligned bounding box `(min, max)`, mm; `None` when there is no vertex.
    pub fn bounding_box(&self) -> Option<([f64; 3], [f64; 3])> {
        let first = *self.vertices.first()?;
        Some(self.vertices.iter().fold((first, first), |(lo, hi), v| {
            (
                [0, 1, 2].map(|a| lo[a].min(v[a])),
                [0, 1, 2].map(|a| hi[a].max(v[a])),
            )
        }))
    }

    /// The three corner positions of a triangle.
    #[inline]
    pub fn corners(&self, t: &[u32; 3]) -> [[f64; 3]; 3] {
        t.map(|i| self.vertices[i as usize])
    }

    /// Unit normal of triangle `t` (zero for a degenerate one).
    pub fn triangle_normal(&self, t: &[u32; 3]) -> [f64; 3] {
        let [a, b, c] = self.corners(t);
        normalize(cross(sub(b, a), sub(c, a)))
    }

    /// Area-weighted vertex normals (unit).
    pub fn vertex_normals(&self) -> Vec<[f64; 3]> {
        let mut n = vec![[0.0; 3]; self.vertices.len()];
        for t in &self.triangles {
            let [a, b, c] = self.corners(t);
            let f = cross(sub(b, a), sub(c, a));
            for &i in t {
                for k in 0..3 {
                    n[i as usize][k] += f[k];
                }
            }
        }
        n.into_iter().map(normalize).collect()
    }

    /// Counts edges, holes, non-manifold and misoriented edges.
    pub fn edge_stats(&self) -> EdgeStats {
        // directed half-edges sorted by their undirected key
        let mut half: Vec<(u64, bool)> = Vec::with_capacity(self.triangles.len() * 3);
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let (lo, hi, forward) = if a < b { (a, b, true) } else { (b, a, false) };
                half.push(((lo as u64) << 32 | hi as u64, forward));
            }
        }
        half.sort_unstable();
        let mut s = EdgeStats {
            edges: 0,
            boundary: 0,
            non_manifold: 0,
            misoriented: 0,
        };
        let mut i = 0;
        while i < half.len() {
            let mut j = i;
            while j < half.len() && half[j].0 == half[i].0 {
                j += 1;
            }
            s.edges += 1;
            match j - i {
                1 => s.boundary += 1,
                2 => {
                    if half[i].1 == half[i + 1].1 {
                        s.misoriented += 1
                    }
                }
                _ => s.non_manifold += 1,
            }
            i = j;
        }
        s
    }

    /// Euler characteristic V - E + F over the vertices used by triangles (2 per sphere-like
    /// closed component, 0 for a torus).
    pub fn euler_characteristic(&self) -> i64 {
        let mut used = vec![false; self.vertices.len()];
        for t in &self.triangles {
            for &i in t {
                used[i as usize] = true;
            }
        }
        let v = used.iter().filter(|&&u| u).count() as i64;
        v - self.edge_stats().edges as i64 + self.triangles.len() as i64
    }

    /// Connected components (through shared vertices): the component id of each triangle,
    /// with components numbered by decreasing triangle count (ties by first triangle), and
    /// the triangle count of each.
    pub fn components(&self) -> (Vec<u32>, Vec<usize>) {
        let mut parent: Vec<u32> = (0..self.vertices.len() as u32).collect();
        fn find(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                p[x as usize] = p[p[x as usize] as usize];
                x = p[x as usize];
            }
            x
        }
        for t in &self.triangles {
            let a = find(&mut parent, t[0]);
            for &v in &t[1..] {
                let b = find(&mut parent, v);
                if a != b {
                    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                    parent[hi as usize] = lo;
                }
            }
            // keep roots minimal so numbering is deterministic
            let _ = find(&mut parent, t[0]);
        }
        let mut root_id = vec![u32::MAX; self.vertices.len()];
        let mut counts: Vec<usize> = Vec::new();
        let mut first: Vec<usize> = Vec::new();
        let mut raw = Vec::with_capacity(self.triangles.len());
        for (ti, t) in self.triangles.iter().enumerate() {
            let r = find(&mut parent, t[0]) as usize;
            if root_id[r] == u32::MAX {
                root_id[r] = counts.len() as u32;
                counts.push(0);
                first.push(ti);
            }
            counts[root_id[r] as usize] += 1;
            raw.push(root_id[r]);
        }
        let mut order: Vec<usize> = (0..counts.len()).collect();
        order.sort_by(|&a, &b| counts[b].cmp(&counts[a]).then(first[a].cmp(&first[b])));
        let mut rank = vec![0u32; counts.len()];
        for (r, &c) in order.iter().enumerate() {
            rank[c] = r as u32;
        }
        let ids = raw.into_iter().map(|c| rank[c as usize]).collect();
        let sizes = order.iter().map(|&c| counts[c]).collect();
        (ids, sizes)
    }

    /// The `n` largest connected components (all when fewer), unused vertices removed.
    pub fn largest_components(&self, n: usize) -> TriMesh {
        let (ids, _) = self.components();
        let tris = self
            .triangles
            .iter()
            .zip(&ids)
            .filter(|(_, &c)| (c as usize) < n)
            .map(|(t, _)| *t)
            .collect();
        TriMesh {
            vertices: self.vertices.clone(),
            triangles: tris,
        }
        .compact()
    }

    /// Removes vertices no triangle uses, keeping the order of the rest.
    pub fn compact(self) -> TriMesh {
        let mut map = vec![u32::MAX; self.vertices.len()];
        let mut vertices = Vec::new();
        let mut triangles = self.triangles;
        for t in triangles.iter_mut() {
            for i in t.iter_mut() {
                let m = &mut map[*i as usize];
                if *m == u32::MAX {
                    *m = vertices.len() as u32;
                    vertices.push(self.vertices[*i as usize]);
                }
                *i = *m;
            }
        }
        TriMesh {
            vertices,
            triangles,
        }
    }

    /// Vertex neighbours in compressed rows: `(start, adjacent)`, neighbours of `v` are
    /// `adjacent[start[v]..start[v + 1]]`, sorted.
    pub fn vertex_neighbours(&self) -> (Vec<usize>, Vec<u32>) {
        let nv = self.vertices.len();
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(self.triangles.len() * 6);
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                pairs.push((a, b));
                pairs.push((b, a));
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut start = vec![0usize; nv + 1];
        for &(a, _) in &pairs {
            start[a as usize + 1] += 1;
        }
        for v in 0..nv {
            start[v + 1] += start[v];
        }
        (start, pairs.into_iter().map(|(_, b)| b).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube as 12 outward triangles.
    fn cube() -> TriMesh {
        let vertices = (0..8)
            .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64])
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let mut triangles = Vec::new();
        for q in quads {
            triangles.push([q[0], q[1], q[2]]);
            triangles.push([q[0], q[2], q[3]]);
        }
        TriMesh {
            vertices,
            triangles,
        }
    }

    #[test]
    fn cube_measures() {
        let m = cube();
        assert!((m.area() - 6.0).abs() < 1e-12);
        assert!((m.volume() - 1.0).abs() < 1e-12);
        let s = m.edge_stats();
        assert_eq!(
            (s.edges, s.boundary, s.non_manifold, s.misoriented),
            (18, 0, 0, 0)
        );
        assert_eq!(m.euler_characteristic(), 2);
        let n = m.triangle_normal(&m.triangles[0]);
        assert!((n[2] + 1.0).abs() < 1e-12);
        assert_eq!(m.bounding_box(), Some(([0.0; 3], [1.0; 3])));
    }

    #[test]
    fn components_and_compaction() {
        let mut m = cube();
        let big = m.clone();
        let off = m.vertices.len() as u32;
        m.vertices
            .extend(big.vertices.iter().map(|v| [v[0] + 5.0, v[1], v[2]]));
        m.triangles.extend(
            big.triangles[..2]
                .iter()
                .map(|t| [t[0] + off, t[1] + off, t[2] + off]),
        );
        let (ids, sizes) = m.components();
        assert_eq!(sizes, vec![12, 2]);
        assert_eq!(ids[0], 0);
        assert_eq!(ids[12], 1);
        let one = m.largest_components(1);
        assert_eq!(one.triangles.len(), 12);
        assert_eq!(one.vertices.len(), 8);
        let (start, adj) = one.vertex_neighbours();
        assert_eq!(start.len(), 9);
        assert!(adj.len() >= 8 * 3);
    }
}
