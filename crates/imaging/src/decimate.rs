//! Quadric edge-collapse decimation (Garland & Heckbert 1997) that keeps a closed
//! manifold mesh closed and manifold.
//!
//! Each vertex carries the sum of the squared-distance quadrics of its triangles' planes
//! (area-weighted). Edges collapse cheapest first to the point minimising the summed
//! quadric. A collapse is refused when it would break the link condition (the endpoints may
//! share only the two vertices opposite the edge), leave a vertex of valence below 3, or
//! flip or degenerate a triangle.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::mesh::{cross, dot, normalize, sub};
use crate::TriMesh;

#[derive(Clone, Copy, Default)]
struct Quadric([f64; 10]); // a2 ab ac ad b2 bc bd c2 cd d2

impl Quadric {
    fn plane(n: [f64; 3], d: f64, w: f64) -> Quadric {
        let [a, b, c] = n;
        Quadric(
            [
                a * a,
                a * b,
                a * c,
                a * d,
                b * b,
                b * c,
                b * d,
                c * c,
                c * d,
                d * d,
            ]
            .map(|x| x * w),
        )
    }
    fn add(&self, o: &Quadric) -> Quadric {
        let mut q = self.0;
        for (x, y) in q.iter_mut().zip(o.0) {
            *x += y;
        }
        Quadric(q)
    }
    fn eval(&self, p: [f64; 3]) -> f64 {
        let q = &self.0;
        let [x, y, z] = p;
        q[0] * x * x
            + 2.0 * q[1] * x * y
            + 2.0 * q[2] * x * z
            + 2.0 * q[3] * x
            + q[4] * y * y
            + 2.0 * q[5] * y * z
            + 2.0 * q[6] * y
            + q[7] * z * z
            + 2.0 * q[8] * z
            + q[9]
    }
    /// The minimiser, when the 3x3 system is well conditioned.
    fn optimum(&self) -> Option<[f64; 3]> {
        let q = &self.0;
        let m = [[q[0], q[1], q[2]], [q[1], q[4], q[5]], [q[2], q[5], q[7]]];
        let rhs = [-q[3], -q[6], -q[8]];
        let det = dot(m[0], cross(m[1], m[2]));
        let scale = (q[0] + q[4] + q[7]).powi(3);
        if !det.is_finite() || det.abs() <= 1e-9 * scale {
            return None;
        }
        let col = |j: usize| [m[0][j], m[1][j], m[2][j]];
        let (c0, c1, c2) = (col(0), col(1), col(2));
        let x = dot(rhs, cross(c1, c2)) / det;
        let y = dot(c0, cross(rhs, c2)) / det;
        let z = dot(c0, cross(c1, rhs)) / det;
        Some([x, y, z])
    }
}

#[derive(PartialEq)]
struct Candidate {
    cost: f64,
    u: u32,
    v: u32,
    stamp: (u32, u32),
}
impl Eq for Candidate {}
impl Ord for Candidate {
    fn cmp(&self, o: &Self) -> Ordering {
        // min-heap on cost, ties by indices
        o.cost
            .total_cmp(&self.cost)
            .then_with(|| (o.u, o.v).cmp(&(self.u, self.v)))
    }
}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Decimates `mesh` to at most `target` triangles where possible (collapses that would
/// break the manifold are skipped, so the result may keep more). Returns the new mesh.
pub fn decimate(mesh: &TriMesh, target: usize) -> TriMesh {
    decimate_with_progress(mesh, target, &mut |_| {})
}

/// The mesh being decimated: positions, triangles (dead ones kept, marked), the triangles
/// around each vertex, the vertices' quadrics and their change stamps.
struct Collapser {
    pos: Vec<[f64; 3]>,
    tris: Vec<[u32; 3]>,
    alive: Vec<bool>,
    incident: Vec<Vec<u32>>,
    quad: Vec<Quadric>,
    stamp: Vec<u32>,
    dead_vertex: Vec<bool>,
}

impl Collapser {
    fn new(mesh: &TriMesh) -> Collapser {
        let nv = mesh.vertices.len();
        let pos = mesh.vertices.clone();
        let tris = mesh.triangles.clone();
        let mut incident: Vec<Vec<u32>> = vec![Vec::new(); nv];
        let mut quad = vec![Quadric::default(); nv];
        for (ti, t) in tris.iter().enumerate() {
            let [a, b, c] = t.map(|i| pos[i as usize]);
            let f = cross(sub(b, a), sub(c, a));
            let area = 0.5 * dot(f, f).sqrt();
            let n = normalize(f);
            let q = Quadric::plane(n, -dot(n, a), area.max(1e-12));
            for &i in t {
                incident[i as usize].push(ti as u32);
                quad[i as usize] = quad[i as usize].add(&q);
            }
        }
        Collapser {
            alive: vec![true; tris.len()],
            pos,
            tris,
            incident,
            quad,
            stamp: vec![0u32; nv],
            dead_vertex: vec![false; nv],
        }
    }

    /// The cost and the position of the vertex that replaces the edge `u`-`v`.
    fn place(&self, u: u32, v: u32) -> (f64, [f64; 3]) {
        let q = self.quad[u as usize].add(&self.quad[v as usize]);
        let (pu, pv) = (self.pos[u as usize], self.pos[v as usize]);
        let mid = [0, 1, 2].map(|k| 0.5 * (pu[k] + pv[k]));
        let mut best = (q.eval(mid), mid);
        for p in [q.optimum(), Some(pu), Some(pv)].into_iter().flatten() {
            // keep the optimum near the edge (ill-conditioned quadrics can throw it far)
            let e = dot(sub(pv, pu), sub(pv, pu)).sqrt();
            if dot(sub(p, mid), sub(p, mid)).sqrt() > 2.0 * e {
                continue;
            }
            let c = q.eval(p);
            if c < best.0 {
                best = (c, p);
            }
        }
        (best.0.max(0.0), best.1)
    }

    /// The vertices sharing a triangle with `u`, sorted.
    fn neighbours(&self, u: u32) -> Vec<u32> {
        let mut n: Vec<u32> = self.incident[u as usize]
            .iter()
            .flat_map(|&t| self.tris[t as usize])
            .filter(|&w| w != u)
            .collect();
        n.sort_unstable();
        n.dedup();
        n
    }

    /// The candidate for the edge `u`-`v` at the vertices' current stamps.
    fn candidate(&self, a: u32, b: u32) -> Candidate {
        let (cost, _) = self.place(a, b);
        Candidate {
            cost,
            u: a,
            v: b,
            stamp: (self.stamp[a as usize], self.stamp[b as usize]),
        }
    }

    /// The two triangles of the edge `u`-`v` when collapsing it keeps the surface a
    /// manifold (an interior edge whose two opposite vertices are its only common
    /// neighbours, no vertex left with fewer than three neighbours).
    fn collapsible(&self, u: u32, v: u32) -> Option<Vec<u32>> {
        let nu = self.neighbours(u);
        let nv = self.neighbours(v);
        if nu.binary_search(&v).is_err() {
            return None;
        }
        let shared: Vec<u32> = self.incident[u as usize]
            .iter()
            .copied()
            .filter(|&t| self.tris[t as usize].contains(&v))
            .collect();
        let common: Vec<u32> = nu
            .iter()
            .copied()
            .filter(|w| nv.binary_search(w).is_ok())
            .collect();
        if shared.len() != 2 || common.len() != 2 {
            return None;
        }
        let opposite: Vec<u32> = shared
            .iter()
            .map(|&t| {
                self.tris[t as usize]
                    .iter()
                    .copied()
                    .find(|&w| w != u && w != v)
                    .unwrap_or(u)
            })
            .collect();
        if !(common.contains(&opposite[0]) && common.contains(&opposite[1])) {
            return None;
        }
        if nu.len() + nv.len() < 4 + 3 || common.iter().any(|&w| self.neighbours(w).len() < 4) {
            return None;
        }
        Some(shared)
    }

    /// Whether moving `u` and `v` to `p` keeps every surviving triangle around them from
    /// flipping or degenerating.
    fn keeps_orientation(&self, u: u32, v: u32, p: [f64; 3]) -> bool {
        for &w in &[u, v] {
            for &t in &self.incident[w as usize] {
                let tri = self.tris[t as usize];
                if tri.contains(&u) && tri.contains(&v) {
                    continue;
                }
                let old = tri.map(|i| self.pos[i as usize]);
                let new = tri.map(|i| {
                    if i == u || i == v {
                        p
                    } else {
                        self.pos[i as usize]
                    }
                });
                let n0 = cross(sub(old[1], old[0]), sub(old[2], old[0]));
                let n1 = cross(sub(new[1], new[0]), sub(new[2], new[0]));
                let l0 = dot(n0, n0).sqrt();
                let l1 = dot(n1, n1).sqrt();
                if !l1.is_finite() || l1 <= 1e-12 * (1.0 + l0) || dot(n0, n1) < 0.2 * l0 * l1 {
                    return false;
                }
            }
        }
        true
    }

    /// Collapses `v` into `u` at `p`, removing the edge's two triangles `shared`.
    fn collapse(&mut self, u: u32, v: u32, p: [f64; 3], shared: &[u32]) {
        for &t in shared {
            self.alive[t as usize] = false;
            for &w in &self.tris[t as usize] {
                self.incident[w as usize].retain(|&x| x != t);
            }
        }
        let moved = std::mem::take(&mut self.incident[v as usize]);
        for &t in &moved {
            for w in self.tris[t as usize].iter_mut() {
                if *w == v {
                    *w = u;
                }
            }
        }
        self.incident[u as usize].extend(moved);
        self.incident[u as usize].sort_unstable();
        self.dead_vertex[v as usize] = true;
        self.pos[u as usize] = p;
        self.quad[u as usize] = self.quad[u as usize].add(&self.quad[v as usize]);
        self.stamp[u as usize] += 1;
        for w in self.neighbours(u) {
            self.stamp[w as usize] += 1;
        }
    }

    fn into_mesh(self) -> TriMesh {
        let triangles = self
            .tris
            .into_iter()
            .zip(self.alive)
            .filter(|(_, a)| *a)
            .map(|(t, _)| t)
            .collect();
        TriMesh {
            vertices: self.pos,
            triangles,
        }
        .compact()
    }
}

/// As [`decimate`], calling `progress` with the fraction of the collapses done (0 to 1)
/// every 1% or so.
pub fn decimate_with_progress(
    mesh: &TriMesh,
    target: usize,
    progress: &mut dyn FnMut(f64),
) -> TriMesh {
    if mesh.triangles.len() <= target {
        return mesh.clone();
    }
    let mut m = Collapser::new(mesh);
    let mut heap = BinaryHeap::new();
    for t in &m.tris {
        for k in 0..3 {
            let (u, v) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
            if t[k] < t[(k + 1) % 3] {
                heap.push(m.candidate(u, v));
            }
        }
    }
    let mut live = m.tris.len();
    let (start, step) = (live, ((live - target) / 100).max(1));
    let mut next_report = live;
    while live > target {
        if live <= next_report {
            progress((start - live) as f64 / (start - target) as f64);
            next_report = live.saturating_sub(step);
        }
        let Some(c) = heap.pop() else { break };
        let (u, v) = (c.u, c.v);
        if m.dead_vertex[u as usize]
            || m.dead_vertex[v as usize]
            || c.stamp != (m.stamp[u as usize], m.stamp[v as usize])
        {
            continue;
        }
        let Some(shared) = m.collapsible(u, v) else {
            continue;
        };
        let (_, p) = m.place(u, v);
        if !m.keeps_orientation(u, v, p) {
            continue;
        }
        m.collapse(u, v, p, &shared);
        live -= shared.len();
        for w in m.neighbours(u) {
            for x in m.neighbours(w) {
                heap.push(m.candidate(w.min(x), w.max(x)));
            }
        }
    }
    m.into_mesh()
}
