//! Helpers of the CT command tests: running the binary, distances to a truth mesh.

#![allow(dead_code)]

use std::collections::HashMap;
use std::path::Path;
use std::process::{Command, Output};

use maxillo_imaging::TriMesh;

pub fn maxillo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .args(args)
        .output()
        .expect("the maxillo binary runs")
}

pub fn ok(args: &[&str]) -> Output {
    let out = maxillo(args);
    assert!(
        out.status.success(),
        "maxillo {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

pub fn p(path: &Path) -> &str {
    path.to_str().expect("utf-8 temp path")
}

/// Point-to-surface distances (mm) from `points` to `truth`, by a uniform grid of cells of
/// `cell` mm holding the triangles that overlap them; distances beyond one cell are
/// reported as `cell`.
pub fn distances(points: &[[f64; 3]], truth: &TriMesh, cell: f64) -> Vec<f64> {
    let key = |p: [f64; 3]| p.map(|x| (x / cell).floor() as i64);
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (t, tri) in truth.triangles.iter().enumerate() {
        let c = truth.corners(tri);
        let lo = key([0, 1, 2].map(|a| c[0][a].min(c[1][a]).min(c[2][a])));
        let hi = key([0, 1, 2].map(|a| c[0][a].max(c[1][a]).max(c[2][a])));
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    grid.entry([x, y, z]).or_default().push(t as u32);
                }
            }
        }
    }
    use rayon::prelude::*;
    points
        .par_iter()
        .map(|&q| {
            let k = key(q);
            let mut best = cell;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(ts) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                            for &t in ts {
                                let c = truth.corners(&truth.triangles[t as usize]);
                                best = best.min(point_triangle(q, c));
                            }
                        }
                    }
                }
            }
            best
        })
        .collect()
}

/// (mean, 95th percentile, max) of a set of distances.
pub fn stats(d: &[f64]) -> (f64, f64, f64) {
    let mut s = d.to_vec();
    s.sort_by(f64::total_cmp);
    let mean = s.iter().sum::<f64>() / s.len() as f64;
    (
        mean,
        s[(0.95 * (s.len() - 1) as f64) as usize],
        s[s.len() - 1],
    )
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Exact distance from `p` to triangle `t` (Ericson, Real-Time Collision Detection 5.1.5).
pub fn point_triangle(p: [f64; 3], t: [[f64; 3]; 3]) -> f64 {
    let [a, b, c] = t;
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    let at = |u: f64, v: f64| {
        let q = [0, 1, 2].map(|k| a[k] + u * ab[k] + v * ac[k]);
        dot(sub(p, q), sub(p, q)).sqrt()
    };
    if d1 <= 0.0 && d2 <= 0.0 {
        return at(0.0, 0.0);
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return at(1.0, 0.0);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return at(d1 / (d1 - d3), 0.0);
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return at(0.0, 1.0);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return at(0.0, d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return at(1.0 - w, w);
    }
    let denom = 1.0 / (va + vb + vc);
    at(vb * denom, vc * denom)
}
