//! Point-to-surface queries over a [`TriMesh`]: exact closest point, unsigned distance and,
//! for closed consistently oriented meshes, signed distance (negative inside).
//!
//! A bounding-volume hierarchy of axis-aligned boxes over the triangles (median split on
//! the longest axis of the centroids, four triangles per leaf) is searched best-first with
//! the exact point-to-box distance as the lower bound, so every answer is the exact closest
//! point. Signs come from angle-weighted vertex pseudo-normals and edge pseudo-normals
//! (Baerentzen and Aanaes 2005), exact for closed manifold meshes.

use crate::closest::{closest_on_triangle, Feature};
use crate::mesh::TriMesh;
use crate::vec3::{add, cross, dot, max, min, norm, normalize, sub, V3};

const LEAF: usize = 4;

/// Why a surface query structure could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DistanceError {
    #[error("the surface has no triangle")]
    Empty,
    #[error("triangle {triangle} names vertex {vertex}, but the surface has {vertices} vertices")]
    BadIndex {
        triangle: usize,
        vertex: u32,
        vertices: usize,
    },
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFinite { vertex: usize },
}

/// The answer to a closest-point query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    /// The closest point on the surface.
    pub point: V3,
    /// Euclidean distance from the query to `point` (>= 0).
    pub distance: f64,
    /// Index of the triangle holding `point`.
    pub triangle: usize,
    /// Barycentric coordinates of `point` on that triangle.
    pub barycentric: V3,
    pub feature: Feature,
    /// Unit pseudo-normal of the closest feature (face, edge or vertex), outward for an
    /// outward-wound mesh.
    pub normal: V3,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    lo: V3,
    hi: V3,
    /// leaf: first triangle slot in `order`; inner: index of the right child (left is next)
    start: u32,
    /// leaf: triangle count; inner: 0
    count: u32,
}

/// Exact closest-point and distance queries on a triangle mesh (mm in, mm out).
#[derive(Debug, Clone)]
pub struct SurfaceDistance {
    vertices: Vec<V3>,
    triangles: Vec<[u32; 3]>,
    nodes: Vec<Node>,
    order: Vec<u32>,
    face_normals: Vec<V3>,
    vertex_normals: Vec<V3>,
    /// per triangle, the pseudo-normal of edge k (vertex k to k + 1)
    edge_normals: Vec<[V3; 3]>,
    /// per triangle, whether edge k is used by this triangle only
    boundary_edges: Vec<[bool; 3]>,
    closed: bool,
}

fn box_dist2(p: V3, lo: V3, hi: V3) -> f64 {
    let mut d = 0.0;
    for a in 0..3 {
        let e = (lo[a] - p[a]).max(0.0).max(p[a] - hi[a]);
        d += e * e;
    }
    d
}

impl SurfaceDistance {
    /// Builds the hierarchy and the pseudo-normals of `mesh`. O(n log n).
    ///
    /// # Errors
    /// [`DistanceError::Empty`] for a mesh without triangles, [`DistanceError::BadIndex`]
    /// for a triangle naming a missing vertex, [`DistanceError::NonFinite`] for a vertex
    /// with a NaN or infinite coordinate.
    pub fn new(mesh: &TriMesh) -> Result<SurfaceDistance, DistanceError> {
        if mesh.triangles.is_empty() {
            return Err(DistanceError::Empty);
        }
        let nv = mesh.vertices.len();
        for (t, tri) in mesh.triangles.iter().enumerate() {
            if let Some(&v) = tri.iter().find(|&&v| v as usize >= nv) {
                return Err(DistanceError::BadIndex {
                    triangle: t,
                    vertex: v,
                    vertices: nv,
                });
            }
        }
        if let Some(v) = mesh
            .vertices
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(DistanceError::NonFinite { vertex: v });
        }
        let stats = mesh.edge_stats();
        let closed = stats.boundary == 0 && stats.non_manifold == 0 && stats.misoriented == 0;
        let mut s = SurfaceDistance {
            vertices: mesh.vertices.clone(),
            triangles: mesh.triangles.clone(),
            nodes: Vec::new(),
            order: (0..mesh.triangles.len() as u32).collect(),
            face_normals: mesh
                .triangles
                .iter()
                .map(|t| mesh.triangle_normal(t))
                .collect(),
            vertex_normals: Vec::new(),
            edge_normals: Vec::new(),
            boundary_edges: Vec::new(),
            closed,
        };
        s.pseudo_normals();
        let centroids: Vec<V3> = s
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| s.vertices[i as usize]);
                [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0)
            })
            .collect();
        let mut order = std::mem::take(&mut s.order);
        s.build(&mut order, 0, &centroids);
        s.order = order;
        Ok(s)
    }

    fn pseudo_normals(&mut self) {
        let nt = self.triangles.len();
        let mut vn = vec![[0.0; 3]; self.vertices.len()];
        for (t, tri) in self.triangles.iter().enumerate() {
            let p = tri.map(|i| self.vertices[i as usize]);
            for k in 0..3 {
                let e1 = normalize(sub(p[(k + 1) % 3], p[k]));
                let e2 = normalize(sub(p[(k + 2) % 3], p[k]));
                let angle = dot(e1, e2).clamp(-1.0, 1.0).acos();
                let n = &mut vn[tri[k] as usize];
                *n = add(*n, crate::vec3::scale(self.face_normals[t], angle));
            }
        }
        self.vertex_normals = vn.into_iter().map(normalize).collect();
        // half-edges keyed by their undirected edge
        let mut half: Vec<(u64, u32, u8)> = Vec::with_capacity(3 * nt);
        for (t, tri) in self.triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let key = (a.min(b) as u64) << 32 | a.max(b) as u64;
                half.push((key, t as u32, k as u8));
            }
        }
        half.sort_unstable();
        self.edge_normals = self.face_normals.iter().map(|&n| [n; 3]).collect();
        self.boundary_edges = vec![[false; 3]; nt];
        let mut i = 0;
        while i < half.len() {
            let mut j = i;
            while j < half.len() && half[j].0 == half[i].0 {
                j += 1;
            }
            if j - i == 1 {
                let (_, t, k) = half[i];
                self.boundary_edges[t as usize][k as usize] = true;
            } else {
                let sum = half[i..j]
                    .iter()
                    .fold([0.0; 3], |acc, h| add(acc, self.face_normals[h.1 as usize]));
                let n = normalize(sum);
                for h in &half[i..j] {
                    self.edge_normals[h.1 as usize][h.2 as usize] = n;
                }
            }
            i = j;
        }
    }

    fn tri_box(&self, t: u32) -> (V3, V3) {
        let [a, b, c] = self.triangles[t as usize].map(|i| self.vertices[i as usize]);
        (min(a, min(b, c)), max(a, max(b, c)))
    }

    /// Builds the subtree over `order[..]` (slots from `offset`), returns its node index.
    fn build(&mut self, order: &mut [u32], offset: usize, centroids: &[V3]) -> usize {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        let (mut clo, mut chi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for &t in order.iter() {
            let (a, b) = self.tri_box(t);
            lo = min(lo, a);
            hi = max(hi, b);
            clo = min(clo, centroids[t as usize]);
            chi = max(chi, centroids[t as usize]);
        }
        let me = self.nodes.len();
        self.nodes.push(Node {
            lo,
            hi,
            start: offset as u32,
            count: order.len() as u32,
        });
        if order.len() <= LEAF {
            return me;
        }
        let ext = sub(chi, clo);
        let axis = if ext[0] >= ext[1] && ext[0] >= ext[2] {
            0
        } else if ext[1] >= ext[2] {
            1
        } else {
            2
        };
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |&a, &b| {
            centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
        });
        let (left, right) = order.split_at_mut(mid);
        self.build(left, offset, centroids);
        let r = self.build(right, offset + mid, centroids);
        self.nodes[me].start = r as u32;
        self.nodes[me].count = 0;
        me
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// Always false: a structure is never built on an empty mesh.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Whether the mesh is closed, manifold and consistently oriented (signed distances
    /// are then defined).
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// Axis-aligned bounds `(min, max)` of the surface.
    pub fn bounds(&self) -> (V3, V3) {
        (self.nodes[0].lo, self.nodes[0].hi)
    }

    /// Whether edge `k` (vertex `k` to `k + 1`) of triangle `t` lies on the surface's
    /// boundary (used by one triangle only). Panics when `t` is out of range.
    pub fn is_boundary_edge(&self, t: usize, k: usize) -> bool {
        self.boundary_edges[t][k]
    }

    /// Whether a closest point lies on the surface's boundary (a boundary edge or a vertex
    /// of one).
    pub fn on_boundary(&self, c: &Closest) -> bool {
        let b = self.boundary_edges[c.triangle];
        match c.feature {
            Feature::Face => false,
            Feature::Edge(k) => b[k as usize],
            Feature::Vertex(k) => b[k as usize] || b[(k as usize + 2) % 3],
        }
    }

    /// The exact closest point of the surface to `p`.
    pub fn closest(&self, p: V3) -> Closest {
        self.closest_within(p, f64::INFINITY)
            .unwrap_or_else(|| self.closest_brute(p))
    }

    /// The exact closest point when it is closer than `max_distance`, else `None`
    /// (faster than [`SurfaceDistance::closest`] for far points).
    pub fn closest_within(&self, p: V3, max_distance: f64) -> Option<Closest> {
        let mut best_d2 = max_distance * max_distance;
        let mut best: Option<(u32, crate::closest::TriangleClosest)> = None;
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        stack.push((0, box_dist2(p, self.nodes[0].lo, self.nodes[0].hi)));
        while let Some((ni, bound)) = stack.pop() {
            if bound > best_d2 {
                continue;
            }
            let node = self.nodes[ni as usize];
            if node.count > 0 {
                let s = node.start as usize;
                for &t in &self.order[s..s + node.count as usize] {
                    let [a, b, c] = self.triangles[t as usize].map(|i| self.vertices[i as usize]);
                    let q = closest_on_triangle(p, a, b, c);
                    let d = sub(p, q.point);
                    let d2 = dot(d, d);
                    if d2 < best_d2 || (best.is_none() && d2 <= best_d2) {
                        best_d2 = d2;
                        best = Some((t, q));
                    }
                }
                continue;
            }
            let (l, r) = (ni + 1, node.start);
            let bl = box_dist2(p, self.nodes[l as usize].lo, self.nodes[l as usize].hi);
            let br = box_dist2(p, self.nodes[r as usize].lo, self.nodes[r as usize].hi);
            // nearer child popped first
            if bl <= br {
                stack.push((r, br));
                stack.push((l, bl));
            } else {
                stack.push((l, bl));
                stack.push((r, br));
            }
        }
        best.map(|(t, q)| self.answer(p, t as usize, q))
    }

    fn answer(&self, p: V3, t: usize, q: crate::closest::TriangleClosest) -> Closest {
        let normal = match q.feature {
            Feature::Face => self.face_normals[t],
            Feature::Edge(k) => self.edge_normals[t][k as usize],
            Feature::Vertex(k) => self.vertex_normals[self.triangles[t][k as usize] as usize],
        };
        Closest {
            point: q.point,
            distance: norm(sub(p, q.point)),
            triangle: t,
            barycentric: q.barycentric,
            feature: q.feature,
            normal,
        }
    }

    /// The closest point by testing every triangle (for tests and as a fallback).
    pub fn closest_brute(&self, p: V3) -> Closest {
        let mut best: Option<(f64, usize, crate::closest::TriangleClosest)> = None;
        for (t, tri) in self.triangles.iter().enumerate() {
            let [a, b, c] = tri.map(|i| self.vertices[i as usize]);
            let q = closest_on_triangle(p, a, b, c);
            let d = sub(p, q.point);
            let d2 = dot(d, d);
            if best.is_none_or(|(bd, _, _)| d2 < bd) {
                best = Some((d2, t, q));
            }
        }
        let (_, t, q) = best.unwrap_or_else(|| unreachable!("built on a non-empty mesh"));
        self.answer(p, t, q)
    }

    /// Unsigned distance from `p` to the surface.
    pub fn distance(&self, p: V3) -> f64 {
        self.closest(p).distance
    }

    /// Signed distance, negative inside; `None` when the mesh is not closed, manifold and
    /// consistently oriented.
    pub fn signed_distance(&self, p: V3) -> Option<f64> {
        if !self.closed {
            return None;
        }
        let c = self.closest(p);
        let s = dot(sub(p, c.point), c.normal);
        Some(if s < 0.0 { -c.distance } else { c.distance })
    }

    /// The surface's vertices.
    pub fn vertices(&self) -> &[V3] {
        &self.vertices
    }

    /// The angle-weighted unit pseudo-normal of vertex `v`.
    pub fn vertex_normal(&self, v: usize) -> V3 {
        self.vertex_normals[v]
    }

    /// The surface's triangles.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The outward unit normal of triangle `t`.
    pub fn face_normal(&self, t: usize) -> V3 {
        self.face_normals[t]
    }
}

/// Area of triangle `(a, b, c)`.
pub fn triangle_area(a: V3, b: V3, c: V3) -> f64 {
    0.5 * norm(cross(sub(b, a), sub(c, a)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::icosphere;

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64) / ((1u64 << 53) as f64)
    }

    #[test]
    fn hierarchy_matches_brute_force() {
        let mut mesh = icosphere([0.0; 3], 20.0, 4);
        // a wavy, open surface: drop a cap and perturb
        mesh.triangles
            .retain(|t| mesh.vertices[t[0] as usize][2] < 15.0);
        for v in mesh.vertices.iter_mut() {
            v[0] += 2.0 * (0.3 * v[2]).sin();
        }
        let s = SurfaceDistance::new(&mesh).unwrap();
        assert!(!s.is_closed());
        let mut st = 11u64;
        for _ in 0..2000 {
            let p = [0, 1, 2].map(|_| 80.0 * lcg(&mut st) - 40.0);
            let a = s.closest(p);
            let b = s.closest_brute(p);
            assert!((a.distance - b.distance).abs() < 1e-12, "{a:?} {b:?}");
            assert!(crate::vec3::dist(a.point, p) - a.distance < 1e-12);
        }
        assert!(s.closest_within([100.0, 0.0, 0.0], 5.0).is_none());
        assert!(s.signed_distance([0.0; 3]).is_none());
    }

    #[test]
    fn signed_distance_of_a_sphere() {
        let s = SurfaceDistance::new(&icosphere([1.0, -2.0, 0.5], 10.0, 4)).unwrap();
        assert!(s.is_closed());
        let mut st = 5u64;
        for _ in 0..2000 {
            let p = [0, 1, 2].map(|_| 40.0 * lcg(&mut st) - 20.0);
            let r = crate::vec3::dist(p, [1.0, -2.0, 0.5]);
            let d = s.signed_distance(p).unwrap();
            // chordal error of 20 480 triangles on a 10 mm sphere is below 0.02 mm
            assert!((d - (r - 10.0)).abs() < 0.03, "{p:?}: {d} vs {}", r - 10.0);
        }
        // vertices and edges: exactly on the surface, the sign still correct nearby
        let on = s.closest([1.0, -2.0, 30.0]);
        assert!(on.distance > 0.0 && s.signed_distance(on.point).unwrap().abs() < 1e-12);
    }

    #[test]
    fn bad_meshes_are_errors() {
        assert_eq!(
            SurfaceDistance::new(&TriMesh::default()).unwrap_err(),
            DistanceError::Empty
        );
        let bad = TriMesh {
            vertices: vec![[0.0; 3]; 2],
            triangles: vec![[0, 1, 2]],
        };
        assert!(matches!(
            SurfaceDistance::new(&bad),
            Err(DistanceError::BadIndex { vertex: 2, .. })
        ));
        let nan = TriMesh {
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, f64::NAN, 0.0]],
            triangles: vec![[0, 1, 2]],
        };
        assert!(matches!(
            SurfaceDistance::new(&nan),
            Err(DistanceError::NonFinite { vertex: 2 })
        ));
    }
}
