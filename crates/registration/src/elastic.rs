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
use crate::regulariser::{Smoothness, Stencils};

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

/// A point correspondence: the transform should take `source` (any point, not
/// necessarily a node) to `target`, with `weight` (> 0) on the squared 3D distance, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Correspondence {
    pub name: &'static str,
    pub source: V3,
    pub target: V3,
    pub weight: f64,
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
    /// The smoothness energy of the levels.
    pub smoothness: Smoothness,
    /// Conjugate-gradient iterations per Gauss-Newton step.
    pub cg_iterations: usize,
    /// Weight of the target-to-source term relative to the source-to-target one (0: off).
    pub symmetric_weight: f64,
    /// Target samples farther than this from the deformed source surface are ignored, mm.
    pub symmetric_max_distance: f64,
    /// Grid cell of the target sampling for the symmetric term, mm.
    pub symmetric_cell: f64,
    /// A target sample pairs with the deformed source surface only where their normals
    /// agree to this cosine.
    pub symmetric_min_cosine: f64,
    /// A target sample pairs only when the target point closest to its source point is
    /// within this fraction of their distance (plus a quarter cell) of the sample.
    pub symmetric_reciprocity: f64,
}

impl Default for ElasticOptions {
    fn default() -> Self {
        ElasticOptions {
            spacings: vec![40.0, 20.0, 10.0, 5.0],
            lambda: vec![1000.0, 300.0, 50.0, 10.0],
            smoothness: Smoothness::Bending,
            iterations: 8,
            cg_iterations: 60,
            symmetric_weight: 0.0,
            symmetric_max_distance: 4.0,
            symmetric_cell: 3.0,
            symmetric_min_cosine: 0.7,
            symmetric_reciprocity: 0.5,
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
    /// target samples (point, unit normal) of each group for the symmetric term
    pub samples: Vec<Vec<(V3, V3)>>,
    /// +1 when a group's source triangles face the way its target does, -1 when opposite
    pub orientation: Vec<f64>,
    /// correspondences: position before this level, support, target, weight
    pub pairs: Vec<(V3, Support, V3, f64)>,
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
        let sign = data.orientation[g];
        let terms: Vec<Term> = data.samples[g]
            .par_iter()
            .filter_map(|&(p, normal)| {
                let c = src.closest_within(p, opt.symmetric_max_distance)?;
                if src.on_boundary(&c) || c.distance <= 1e-9 {
                    return None;
                }
                // only the same side of the same sheet (not the far side of a thin bone)
                if sign * dot(src.face_normal(c.triangle), normal) < opt.symmetric_min_cosine {
                    return None;
                }
                // reciprocal: the target point closest to the source point is the sample
                // (else the sample is target surface the source does not cover)
                let back = group.target.closest(c.point);
                let tol = opt.symmetric_reciprocity * c.distance + 0.25 * opt.symmetric_cell;
                if maxillo_geometry::vec3::dist(back.point, p) > tol {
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

fn build_terms(data: &LevelData, pos: &[V3], c: &[V3], opt: &ElasticOptions) -> (Vec<Term>, usize) {
    let mut terms = Vec::new();
    forward_terms(data, pos, &mut terms);
    let nf = terms.len();
    symmetric_terms(data, pos, opt, &mut terms);
    let ns = terms.len() - nf;
    for (base, support, target, w) in &data.pairs {
        let mut q = *base;
        for &(k, wk) in &support.entries {
            q = add(q, scale(c[k as usize], wk));
        }
        for a in 0..3 {
            let mut n = [0.0; 3];
            n[a] = 1.0;
            terms.push(Term {
                entries: support.entries.clone(),
                n,
                r: q[a] - target[a],
                w: *w,
            });
        }
    }
    (terms, ns)
}

fn data_energy(terms: &[Term]) -> f64 {
    terms.iter().map(|t| t.w * t.r * t.r).sum()
}

/// `H v = J^T W J v + lam L v + mu v`.
fn hessian_product(terms: &[Term], reg: &Stencils, lam: f64, mu: f64, v: &[V3], out: &mut [V3]) {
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
        reg.add_product(v, lam, out);
    }
}

/// Preconditioned conjugate gradients for `H x = b` (Jacobi), from zero.
fn solve(terms: &[Term], reg: &Stencils, lam: f64, mu: f64, b: &[V3], iters: usize) -> Vec<V3> {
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
    reg.add_diagonal(lam, &mut diag);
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
        if rz.is_nan() || rz <= 0.0 || dotv(&r, &r) <= 1e-20 * b2 {
            break;
        }
        hessian_product(terms, reg, lam, mu, &p, &mut hp);
        let php = dotv(&p, &hp);
        if php.is_nan() || php <= 0.0 {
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

fn gradient(terms: &[Term], reg: &Stencils, lam: f64, c: &[V3]) -> Vec<V3> {
    let mut g = vec![[0.0; 3]; c.len()];
    for t in terms {
        let f = t.w * t.r;
        for &(k, w) in &t.entries {
            let o = &mut g[k as usize];
            *o = add(*o, scale(t.n, f * w));
        }
    }
    reg.add_product(c, lam, &mut g);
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
pub(crate) fn fit_level(
    data: &LevelData,
    lattice: &mut Lattice,
    lambda: f64,
    opt: &ElasticOptions,
) -> LevelReport {
    let reg = Stencils::new(lattice, opt.smoothness);
    let lam = lambda * reg.scale;
    let mu = 1e-6 * lam + 1e-12;
    let energy = |terms: &[Term], c: &[V3]| data_energy(terms) + lam * reg.energy(c);
    let mut c = lattice.coefficients.clone();
    let mut pos = positions(data, &c);
    let (mut terms, mut nsym) = build_terms(data, &pos, &c, opt);
    let e_start = energy(&terms, &c);
    let mut e = e_start;
    let mut done = 0;
    for _ in 0..opt.iterations {
        let g = gradient(&terms, &reg, lam, &c);
        let b: Vec<V3> = g.iter().map(|v| scale(*v, -1.0)).collect();
        let delta = solve(&terms, &reg, lam, mu, &b, opt.cg_iterations);
        let mut accepted = false;
        let mut alpha = 1.0;
        for _ in 0..6 {
            let trial: Vec<V3> = c
                .iter()
                .zip(&delta)
                .map(|(x, d)| add(*x, scale(*d, alpha)))
                .collect();
            let tpos = positions(data, &trial);
            let (tterms, tsym) = build_terms(data, &tpos, &trial, opt);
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
pub(crate) fn sample_target(
    target: &SurfaceDistance,
    pos: &[V3],
    margin: f64,
    cell: f64,
) -> Vec<(V3, V3)> {
    use std::collections::HashSet;
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in pos {
        lo = maxillo_geometry::vec3::min(lo, *p);
        hi = maxillo_geometry::vec3::max(hi, *p);
    }
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    for (i, &v) in target.vertices().iter().enumerate() {
        if (0..3).any(|a| v[a] < lo[a] - margin || v[a] > hi[a] + margin) {
            continue;
        }
        let key = [0, 1, 2].map(|a| ((v[a] - lo[a]) / cell).floor() as i64);
        if seen.insert(key) {
            out.push((v, target.vertex_normal(i)));
        }
    }
    out
}

/// +1 when the source triangles (over `pos`) face the way the target does at their closest
/// points, -1 when they face the other way (a surface of cells on a bone faces into it).
pub(crate) fn orientation(target: &SurfaceDistance, pos: &[V3], tris: &[[u32; 3]]) -> f64 {
    let s: f64 = tris
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| pos[i as usize]);
            let n = maxillo_geometry::vec3::cross(sub(b, a), sub(c, a));
            let m = scale(add(a, add(b, c)), 1.0 / 3.0);
            dot(n, target.closest(m).normal)
        })
        .sum();
    if s < 0.0 {
        -1.0
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use maxillo_geometry::shapes::icosphere;

    /// The analytic gradient of the level energy (data + membrane) against central finite
    /// differences of the energy with closest points recomputed.
    #[test]
    fn energy_gradient_matches_finite_differences() {
        let sphere = SurfaceDistance::new(&icosphere([0.0; 3], 30.0, 4)).unwrap();
        let src = icosphere([1.0, -2.0, 0.5], 24.0, 1);
        let groups = vec![Group {
            name: "S".into(),
            nodes: (0..src.vertices.len()).collect(),
            target: &sphere,
            weight: 1.0,
            surface: Vec::new(),
        }];
        let mut lattice = Lattice::covering([-30.0; 3], [30.0; 3], 20.0);
        for (i, c) in lattice.coefficients.iter_mut().enumerate() {
            let f = i as f64;
            *c = [(0.7 * f).sin(), (0.3 * f).cos(), (0.11 * f * f).sin()];
        }
        let data = LevelData {
            groups: &groups,
            index: vec![(0..src.vertices.len()).collect()],
            surfaces: vec![Vec::new()],
            base: src.vertices.clone(),
            supports: src.vertices.iter().map(|&y| lattice.support(y)).collect(),
            samples: vec![Vec::new()],
            orientation: vec![1.0],
            pairs: vec![(
                [3.0, 1.0, -2.0],
                lattice.support([3.0, 1.0, -2.0]),
                [4.0, 0.0, -1.0],
                0.3,
            )],
        };
        let opt = ElasticOptions::default();
        let lam = 0.37;
        let reg = Stencils::new(&lattice, Smoothness::Bending);
        let energy = |c: &[V3]| {
            let (t, _) = build_terms(&data, &positions(&data, c), c, &opt);
            data_energy(&t) + lam * reg.energy(c)
        };
        let c0 = lattice.coefficients.clone();
        let (terms, _) = build_terms(&data, &positions(&data, &c0), &c0, &opt);
        // E = sum w r^2 + lam c^T L c: the returned vector is half of dE/dc
        let g = gradient(&terms, &reg, lam, &c0);
        let h = 1e-6;
        let mut checked = 0;
        for k in (0..c0.len()).step_by(7) {
            for a in 0..3 {
                let (mut cp, mut cm) = (c0.clone(), c0.clone());
                cp[k][a] += h;
                cm[k][a] -= h;
                let fd = (energy(&cp) - energy(&cm)) / (2.0 * h);
                let an = 2.0 * g[k][a];
                assert!(
                    (fd - an).abs() <= 1e-5 * (1.0 + an.abs()),
                    "{k} {a}: {fd} vs {an}"
                );
                checked += 1;
            }
        }
        assert!(checked > 30);
    }
}
