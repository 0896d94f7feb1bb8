//! Taubin (lambda | mu) smoothing: removes voxel staircase without shrinking the surface.

use rayon::prelude::*;

use crate::TriMesh;

/// Shrink step weight.
pub const LAMBDA: f64 = 0.5;
/// Inflate step weight (|mu| > lambda; pass-band frequency 1/lambda + 1/mu = 0.1).
pub const MU: f64 = -0.53;

/// Applies `iterations` Taubin steps (each a lambda step then a mu step) with uniform
/// umbrella weights. Positions move, connectivity is untouched. Deterministic.
pub fn taubin(mesh: &mut TriMesh, iterations: usize) {
    if iterations == 0 || mesh.vertices.is_empty() {
        return;
    }
    let (start, adj) = mesh.vertex_neighbours();
    let mut next = mesh.vertices.clone();
    for _ in 0..iterations {
        for w in [LAMBDA, MU] {
            let cur = &mesh.vertices;
            next.par_iter_mut().enumerate().for_each(|(v, out)| {
                let nb = &adj[start[v]..start[v + 1]];
                let p = cur[v];
                if nb.is_empty() {
                    *out = p;
                    return;
                }
                let mut c = [0.0; 3];
                for &u in nb {
                    let q = cur[u as usize];
                    for k in 0..3 {
                        c[k] += q[k];
                    }
                }
                let inv = 1.0 / nb.len() as f64;
                for k in 0..3 {
                    out[k] = p[k] + w * (c[k] * inv - p[k]);
                }
            });
            std::mem::swap(&mut mesh.vertices, &mut next);
        }
    }
}
