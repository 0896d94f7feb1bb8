//! The elastic stage: Gauss-Newton on the control displacements of one B-spline level at a
//! time, coarse to fine, with matrix-free conjugate gradients on the normal equations.
//!
//! Energy of a level with coefficients `c` (mm):
//! `E(c) = sum_terms w_t r_t(c)^2 + lambda_h c^T L c`, where the residuals `r_t` are
//! point-to-surface distances (source node to its target surface, and target sample to the
//! deformed source surface), `L` the graph Laplacian of the control lattice (first
//! differences, a discrete membrane energy) and `lambda_h = lambda h / V` with `h` the
//! spacing and `V` the lattice volume, so that `lambda` (mm^2) prices a uniform strain `g`
//! at about `3 lambda g^2` whatever the spacing. The distance's gradient with respect to
//! the moved point is the unit vector from the closest point, so the Jacobian row of a
//! term is `n^T B_k(y)` for each of the point's 64 control points.

use maxillo_geometry::vec3::{add, dot, scale, sub, V3};
use maxillo_geometry::{SurfaceDistance, TriMesh};
use rayon::prelude::*;
use serde::Serialize;

use crate::ffd::{Lattice, Support};

/// One matched point set: source nodes, their target surface and weight, and optionally
/// the source surface's triangles over the same nodes (enables the symmetric term).
#[derive(Debug, Clone)]
pub struct Group<'a> {
    pub name: String,
    pub nodes: Vec<usize>,
    pub target: &'a SurfaceDistance,
    pub weight: f64,
    pub surface: Vec<[usize; 3]>,
}

/// Options of the elastic stage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ElasticOptions {
    /// Control spacings of the levels, mm, coarse to fine (each > 0).
    pub spacings: Vec<f64>,
    /// Regularisation weight `lambda`, mm^2 (>= 0), per level (the last value is reused
    /// for further levels).
    pub lambda: Vec<f64>,
    /// Gauss-Newton iterations per level.
    pub iterations: usize,
    /// Conjugate-gradient iterations per Gauss-Newton step.
    pub cg_iterations: usize,
    /// Weight of the target-to-source term relative to the source-to-target one (0: off).
    pub symmetric_weight: f64,
    /// Target samples farther than this from the deformed source surface are ignored, mm.
    pub symmetric_max_distance: f64,
    /// Grid cell of the target sampling for the symmetric term, mm.
    pub symmetric_cell: f64,
}

impl Default for ElasticOptions {
    fn default() -> Self {
        ElasticOptions {
            spacings: vec![40.0, 20.0, 10.0, 5.0],
            lambda: vec![2.0, 1.0, 0.3, 0.1],
            iterations: 8,
            cg_iterations: 150,
            symmetric_weight: 0.5,
            symmetric_max_distance: 4.0,
            symmetric_cell: 2.0,
        }
    }
}

/// What one level did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelReport {
    pub spacing: f64,
    pub control_points: usize,
    pub iterations: usize,
    pub energy_start: f64,
    pub energy_end: f64,
    /// Root-mean-square source-to-target distance per group after the level, mm.
    pub rms: Vec<f64>,
    pub symmetric_terms: usize,
}

/// A linearised residual: `r + n . sum_e coef_e delta_{k_e}`, weight `w`.
struct Term {
    entries: Vec<(u32, f64)>,
    n: V3,
    r: f64,
    w: f64,
}

/// The data of a level: distinct data nodes, their fixed positions before this level and
/// their supports.
pub(crate) struct LevelData<'g, 'a> {
    pub groups: &'g [Group<'a>],
    /// data index of each group node
    pub index: Vec<Vec<usize>>,
    /// deformed-surface triangles of each group as data indices
    pub surfaces: Vec<Vec<[u32; 3]>>,
    pub base: Vec<V3>,
    pub supports: Vec<Support>,
    /// target samples of each group for the symmetric term
    pub samples: Vec<Vec<V3>>,
}

fn positions(data: &LevelData, c: &[V3]) -> Vec<V3> {
    data.base
        .par_iter()
        .zip(&data.supports)
        .map(|(b, s)| {
            let mut p = *b;
            for &(k, w) in &s.entries {
                p = add(p, scale(c[k as usize], w));
            }
            p
        })
        .collect()
}

fn forward_terms(data: &LevelData, pos: &[V3], out: &mut Vec<Term>) {
    for (g, group) in data.groups.iter().enumerate() {
        let w = group.weight / group.nodes.len().max(1) as f64;
        let terms: Vec<Term> = data.index[g]
            .par_iter()
            .map(|&i| {
                let q = pos[i];
                let c = group.target.closest(q);
                let n = if c.distance > 1e-9 {
                    scale(sub(q, c.point), 1.0 / c.distance)
                } else {
                    c.normal
                };
                Term {
                    entries: data.supports[i].entries.clone(),
                    n,
                    r: c.distance,
                    w,
                }
            })
            .collect();
        out.extend(terms);
    }
}

fn symmetric_terms(data: &LevelData, pos: &[V3], opt: &ElasticOptions, out: &mut Vec<Term>) {
    if opt.symmetric_weight <= 0.0 {
        return;
    }
    for (g, group) in data.groups.iter().enumerate() {
        let tris = &data.surfaces[g];
        if tris.is_empty() || data.samples[g].is_empty() {
            continue;
        }
        let mesh = TriMesh {
            vertices: pos.to_vec(),
            triangles: tris.clone(),
        };
        let Ok(src) = SurfaceDistance::new(&mesh) else {
            continue;
        };
        let w = group.weight * opt.symmetric_weight / data.samples[g].len() as f64;
        let terms: Vec<Term> = data.samples[g]
            .par_iter()
            .filter_map(|&p| {
                let c = src.closest_within(p, opt.symmetric_max_distance)?;
                if src.on_boundary(&c) || c.distance <= 1e-9 {
                    return None;
                }
                let n = scale(sub(c.point, p), 1.0 / c.distance);
                let tri = tris[c.triangle];
                let mut entries = Vec::with_capacity(192);
                for m in 0..3 {
                    let b = c.barycentric[m];
                    if b == 0.0 {
                        continue;
                    }
                    for &(k, wk) in &data.supports[tri[m] as usize].entries {
                        entries.push((k, b * wk));
                    }
                }
                Some(Term {
                    entries,
                    n,
                    r: c.distance,
                    w,
                })
            })
            .collect();
        out.extend(terms);
    }
}

fn build_terms(data: &LevelData, pos: &[V3], opt: &ElasticOptions) -> (Vec<Term>, usize) {
    let mut terms = Vec::new();
    forward_terms(data, pos, &mut terms);
    let nf = terms.len();
    symmetric_terms(data, pos, opt, &mut terms);
    let ns = terms.len() - nf;
    (terms, ns)
}

/// `sum_edges |c_a - c_b|^2` and, with `out`, `L c` added scaled by `s`.
fn laplacian(lattice: &Lattice, c: &[V3], s: f64, out: Option<&mut [V3]>) -> f64 {
    let [nx, ny, nz] = lattice.dims;
    let mut e = 0.0;
    let mut out = out;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let a = lattice.index(i, j, k);
                let nbrs = [
                    (i + 1 < nx).then(|| lattice.index(i + 1, j, k)),
                    (j + 1 < ny).then(|| lattice.index(i, j + 1, k)),
                    (k + 1 < nz).then(|| lattice.index(i, j, k + 1)),
                ];
                for b in nbrs.into_iter().flatten() {
                    let d = sub(c[a], c[b]);
                    e += dot(d, d);
                    if let Some(o) = out.as_deref_mut() {
                        o[a] = add(o[a], scale(d, s));
                        o[b] = sub(o[b], scale(d, s));
                    }
                }
            }
        }
    }
    e
}

fn data_energy(terms: &[Term]) -> f64 {
    terms.iter().map(|t| t.w * t.r * t.r).sum()
}

/// `H v = J^T W J v + lam L v + mu v`.
fn hessian_product(terms: &[Term], lattice: &Lattice, lam: f64, mu: f64, v: &[V3], out: &mut [V3]) {
    out.iter_mut().zip(v).for_each(|(o, x)| *o = scale(*x, mu));
    for t in terms {
        let mut s = 0.0;
        for &(k, c) in &t.entries {
            s += c * dot(t.n, v[k as usize]);
        }
        let f = t.w * s;
        for &(k, c) in &t.entries {
            let o = &mut out[k as usize];
            *o = add(*o, scale(t.n, f * c));
        }
    }
    if lam > 0.0 {
        laplacian(lattice, v, lam, Some(out));
    }
}

/// Preconditioned conjugate gradients for `H x = b` (Jacobi), from zero.
fn solve(terms: &[Term], lattice: &Lattice, lam: f64, mu: f64, b: &[V3], iters: usize) -> Vec<V3> {
    let n = b.len();
    let mut diag = vec![[mu; 3]; n];
    for t in terms {
        for &(k, c) in &t.entries {
            let d = &mut diag[k as usize];
            for a in 0..3 {
                d[a] += t.w * c * c * t.n[a] * t.n[a];
            }
        }
    }
    let [nx, ny, nz] = lattice.dims;
    for kz in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let deg = [i > 0, i + 1 < nx, j > 0, j + 1 < ny, kz > 0, kz + 1 < nz]
                    .iter()
                    .filter(|&&x| x)
                    .count() as f64;
                let d = &mut diag[lattice.index(i, j, kz)];
                for a in 0..3 {
                    d[a] += lam * deg;
                }
            }
        }
    }
    let dotv = |a: &[V3], b: &[V3]| a.iter().zip(b).map(|(x, y)| dot(*x, *y)).sum::<f64>();
    let prec = |r: &[V3]| -> Vec<V3> {
        r.iter()
            .zip(&diag)
            .map(|(x, d)| [x[0] / d[0], x[1] / d[1], x[2] / d[2]])
            .collect()
    };
    let mut x = vec![[0.0; 3]; n];
    let mut r = b.to_vec();
    let mut z = prec(&r);
    let mut p = z.clone();
    let mut rz = dotv(&r, &z);
    let b2 = dotv(b, b);
    let mut hp = vec![[0.0; 3]; n];
    for _ in 0..iters {
        if !(rz > 0.0) || dotv(&r, &r) <= 1e-20 * b2 {
            break;
        }
        hessian_product(terms, lattice, lam, mu, &p, &mut hp);
        let php = dotv(&p, &hp);
        if !(php > 0.0) {
            break;
        }
        let alpha = rz / php;
        for i in 0..n {
            x[i] = add(x[i], scale(p[i], alpha));
            r[i] = sub(r[i], scale(hp[i], alpha));
        }
        z = prec(&r);
        let rz_new = dotv(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        for i in 0..n {
            p[i] = add(z[i], scale(p[i], beta));
        }
    }
    x
}

fn gradient(terms: &[Term], lattice: &Lattice, lam: f64, c: &[V3]) -> Vec<V3> {
    let mut g = vec![[0.0; 3]; c.len()];
    for t in terms {
        let f = t.w * t.r;
        for &(k, w) in &t.entries {
            let o = &mut g[k as usize];
            *o = add(*o, scale(t.n, f * w));
        }
    }
    laplacian(lattice, c, lam, Some(&mut g));
    g
}

fn rms_per_group(data: &LevelData, pos: &[V3]) -> Vec<f64> {
    data.groups
        .iter()
        .enumerate()
        .map(|(g, group)| {
            let s: f64 = data.index[g]
                .par_iter()
                .map(|&i| group.target.closest(pos[i]).distance.powi(2))
                .sum();
            (s / data.index[g].len().max(1) as f64).sqrt()
        })
        .collect()
}

/// Fits one level's coefficients by Gauss-Newton with a backtracking line search.
pub(crate) fn fit_level(data: &LevelData, lattice: &mut Lattice, lambda: f64, opt: &ElasticOptions) -> LevelReport {
    let extent: f64 = lattice.dims.iter().map(|&d| d as f64 * lattice.spacing).product();
    let lam = lambda * lattice.spacing / extent.max(1e-12);
    let mu = 1e-3 * lam + 1e-12;
    let energy = |terms: &[Term], c: &[V3]| data_energy(terms) + lam * laplacian(lattice, c, 0.0, None);
    let mut c = lattice.coefficients.clone();
    let mut pos = positions(data, &c);
    let (mut terms, mut nsym) = build_terms(data, &pos, opt);
    let e_start = energy(&terms, &c);
    let mut e = e_start;
    let mut done = 0;
    for _ in 0..opt.iterations {
        let g = gradient(&terms, lattice, lam, &c);
        let b: Vec<V3> = g.iter().map(|v| scale(*v, -1.0)).collect();
        let delta = solve(&terms, lattice, lam, mu, &b, opt.cg_iterations);
        let mut accepted = false;
        let mut alpha = 1.0;
        for _ in 0..6 {
            let trial: Vec<V3> = c.iter().zip(&delta).map(|(x, d)| add(*x, scale(*d, alpha))).collect();
            let tpos = positions(data, &trial);
            let (tterms, tsym) = build_terms(data, &tpos, opt);
            let te = energy(&tterms, &trial);
            if te < e {
                let rel = (e - te) / e.max(1e-300);
                (c, pos, terms, nsym, e) = (trial, tpos, tterms, tsym, te);
                accepted = rel > 1e-4;
                break;
            }
            alpha *= 0.5;
        }
        done += 1;
        if !accepted {
            break;
        }
    }
    lattice.coefficients = c;
    LevelReport {
        spacing: lattice.spacing,
        control_points: lattice.len(),
        iterations: done,
        energy_start: e_start,
        energy_end: e,
        rms: rms_per_group(data, &pos),
        symmetric_terms: nsym,
    }
}

/// Target vertices near the deformed source surface of a group, thinned to one per grid
/// cell of `cell` mm (the first in vertex order, so deterministic).
pub(crate) fn sample_target(target: &SurfaceDistance, pos: &[V3], margin: f64, cell: f64) -> Vec<V3> {
    use std::collections::HashSet;
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in pos {
        lo = maxillo_geometry::vec3::min(lo, *p);
        hi = maxillo_geometry::vec3::max(hi, *p);
    }
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    for &v in target.vertices() {
        if (0..3).any(|a| v[a] < lo[a] - margin || v[a] > hi[a] + margin) {
            continue;
        }
        let key = [0, 1, 2].map(|a| ((v[a] - lo[a]) / cell).floor() as i64);
        if seen.insert(key) {
            out.push(v);
        }
    }
    out
}
