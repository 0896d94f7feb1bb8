//! Similarity transforms `x -> s R x + t` and the initial alignment: Umeyama's closed form
//! from correspondences, principal axes from point clouds, and iterative closest points
//! with scale against target surfaces.

use maxillo_geometry::vec3::{add, mat_vec, scale, sub, V3};
use maxillo_geometry::SurfaceDistance;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use serde::Serialize;

/// `x -> scale * rotation * x + translation` (rotation proper, rows; scale > 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Similarity {
    pub scale: f64,
    /// Rotation matrix by rows (orthonormal, determinant +1).
    pub rotation: [[f64; 3]; 3],
    /// Translation, mm.
    pub translation: V3,
}

impl Default for Similarity {
    fn default() -> Self {
        Similarity::identity()
    }
}

fn to_na(m: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m[i][j])
}

fn from_na(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| m[(i, j)]))
}

impl Similarity {
    pub fn identity() -> Similarity {
        Similarity {
            scale: 1.0,
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            translation: [0.0; 3],
        }
    }

    /// The transformed point.
    pub fn apply(&self, x: V3) -> V3 {
        add(
            scale(mat_vec(&self.rotation, x), self.scale),
            self.translation,
        )
    }

    /// The linear part `s R` by rows.
    pub fn linear(&self) -> [[f64; 3]; 3] {
        self.rotation.map(|r| r.map(|v| v * self.scale))
    }

    /// `self` after `first`: `x -> self(first(x))`.
    pub fn compose(&self, first: &Similarity) -> Similarity {
        let r = to_na(&self.rotation) * to_na(&first.rotation);
        Similarity {
            scale: self.scale * first.scale,
            rotation: from_na(&r),
            translation: self.apply(first.translation),
        }
    }

    /// Rotation angle of `rotation`, degrees.
    pub fn angle_deg(&self) -> f64 {
        let tr = self.rotation[0][0] + self.rotation[1][1] + self.rotation[2][2];
        ((tr - 1.0) / 2.0).clamp(-1.0, 1.0).acos().to_degrees()
    }
}

/// Weighted centroid.
fn centroid(p: &[V3], w: &[f64]) -> V3 {
    let total: f64 = w.iter().sum();
    let mut c = [0.0; 3];
    for (x, &wi) in p.iter().zip(w) {
        c = add(c, scale(*x, wi / total));
    }
    c
}

/// Umeyama (1991): the similarity minimising `sum w_i |s R x_i + t - y_i|^2`. With
/// `with_scale` false the scale is 1 (rigid). Returns `None` when there are fewer than
/// three points, the weights are not positive, or the source points are all coincident.
pub fn umeyama(
    src: &[V3],
    dst: &[V3],
    weights: Option<&[f64]>,
    with_scale: bool,
) -> Option<Similarity> {
    let n = src.len();
    if n < 3 || dst.len() != n {
        return None;
    }
    let ones = vec![1.0; n];
    let w = weights.unwrap_or(&ones);
    let total: f64 = w.iter().sum();
    if w.len() != n
        || total.is_nan()
        || total <= 0.0
        || w.iter().any(|&v| v < 0.0 || !v.is_finite())
    {
        return None;
    }
    let (cs, cd) = (centroid(src, w), centroid(dst, w));
    let mut cov = Matrix3::zeros();
    let mut var = 0.0;
    for i in 0..n {
        let a = Vector3::from(sub(src[i], cs));
        let b = Vector3::from(sub(dst[i], cd));
        cov += w[i] / total * b * a.transpose();
        var += w[i] / total * a.norm_squared();
    }
    if var.is_nan() || var <= 1e-300 {
        return None;
    }
    let svd = cov.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut d = Matrix3::identity();
    if (u.determinant() * vt.determinant()) < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = u * d * vt;
    let s = if with_scale {
        (svd.singular_values.component_mul(&d.diagonal())).sum() / var
    } else {
        1.0
    };
    let rot = from_na(&r);
    let rc = scale(mat_vec(&rot, cs), s);
    Some(Similarity {
        scale: s,
        rotation: rot,
        translation: sub(cd, rc),
    })
}

/// Centroid and principal axes (columns, by decreasing variance) of a point cloud, and
/// the standard deviations along them.
pub fn principal_axes(p: &[V3]) -> Option<(V3, Matrix3<f64>, V3)> {
    if p.len() < 3 {
        return None;
    }
    let w = vec![1.0; p.len()];
    let c = centroid(p, &w);
    let mut cov = Matrix3::zeros();
    for x in p {
        let a = Vector3::from(sub(*x, c));
        cov += a * a.transpose() / p.len() as f64;
    }
    let eig = SymmetricEigen::new(cov);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let axes = Matrix3::from_columns(&idx.map(|k| eig.eigenvectors.column(k).into_owned()));
    let sd = idx.map(|k| eig.eigenvalues[k].max(0.0).sqrt());
    Some((c, axes, sd))
}

/// The similarity mapping the principal frame of `src` onto that of `dst`: centroids
/// matched, axes matched by variance rank, scale from the ratio of the spreads. Of the
/// four proper sign choices of the axes, the rotation closest to the identity is taken,
/// so a cloud already in the same patient frame is not flipped.
pub fn principal_alignment(src: &[V3], dst: &[V3]) -> Option<Similarity> {
    let (cs, vs, ss) = principal_axes(src)?;
    let (cd, vd, sd) = principal_axes(dst)?;
    let mut best: Option<(f64, Matrix3<f64>)> = None;
    for signs in [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ] {
        let r = vd * Matrix3::from_diagonal(&Vector3::from(signs)) * vs.transpose();
        let r = if r.determinant() < 0.0 {
            vd * Matrix3::from_diagonal(&Vector3::from([signs[0], signs[1], -signs[2]]))
                * vs.transpose()
        } else {
            r
        };
        let tr = r.trace();
        if best.is_none_or(|b| tr > b.0) {
            best = Some((tr, r));
        }
    }
    let (_, r) = best?;
    let spread = |s: V3| (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
    let s = if spread(ss) > 0.0 {
        spread(sd) / spread(ss)
    } else {
        1.0
    };
    let rot = from_na(&r);
    Some(Similarity {
        scale: s,
        rotation: rot,
        translation: sub(cd, scale(mat_vec(&rot, cs), s)),
    })
}

/// Options of [`icp`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IcpOptions {
    /// Estimate a scale (similarity) rather than a rigid motion.
    pub with_scale: bool,
    /// Fraction of the worst correspondences dropped each iteration, 0 ..= 0.5.
    pub trim: f64,
    pub max_iterations: usize,
    /// Stop when no point moves by more than this, mm.
    pub tolerance: f64,
}

impl Default for IcpOptions {
    fn default() -> Self {
        IcpOptions {
            with_scale: true,
            trim: 0.1,
            max_iterations: 60,
            tolerance: 1e-4,
        }
    }
}

/// A point set to align: points (mm), their target surface and weight.
#[derive(Debug, Clone, Copy)]
pub struct IcpSet<'a> {
    pub points: &'a [V3],
    pub target: &'a SurfaceDistance,
    pub weight: f64,
}

/// Trimmed iterative closest points (point-to-point) from `start`: each iteration matches
/// every transformed point to its closest target point, drops the `trim` worst and solves
/// [`umeyama`] on the rest. Returns the transform and the root-mean-square distance of the
/// kept points, mm. `None` when fewer than three points are given.
pub fn icp(sets: &[IcpSet<'_>], start: Similarity, opt: &IcpOptions) -> Option<(Similarity, f64)> {
    let all: Vec<(V3, &SurfaceDistance, f64)> = sets
        .iter()
        .flat_map(|s| s.points.iter().map(move |&p| (p, s.target, s.weight)))
        .collect();
    if all.len() < 3 {
        return None;
    }
    let mut t = start;
    let mut rms = f64::INFINITY;
    for _ in 0..opt.max_iterations.max(1) {
        let pairs: Vec<(V3, V3, f64, f64)> = {
            use rayon::prelude::*;
            all.par_iter()
                .map(|&(p, target, w)| {
                    let q = t.apply(p);
                    let c = target.closest(q);
                    (p, c.point, w, c.distance)
                })
                .collect()
        };
        let mut d: Vec<f64> = pairs.iter().map(|p| p.3).collect();
        d.sort_by(f64::total_cmp);
        let keep = ((1.0 - opt.trim.clamp(0.0, 0.5)) * d.len() as f64).ceil() as usize;
        let cut = d[keep.clamp(1, d.len()) - 1];
        let kept: Vec<&(V3, V3, f64, f64)> = pairs.iter().filter(|p| p.3 <= cut).collect();
        let src: Vec<V3> = kept.iter().map(|p| p.0).collect();
        let dst: Vec<V3> = kept.iter().map(|p| p.1).collect();
        let w: Vec<f64> = kept.iter().map(|p| p.2).collect();
        let total: f64 = w.iter().sum();
        rms = (kept.iter().map(|p| p.2 * p.3 * p.3).sum::<f64>() / total).sqrt();
        let Some(next) = umeyama(&src, &dst, Some(&w), opt.with_scale) else {
            break;
        };
        let moved = all
            .iter()
            .map(|&(p, _, _)| maxillo_geometry::vec3::dist(next.apply(p), t.apply(p)))
            .fold(0.0, f64::max);
        t = next;
        if moved < opt.tolerance {
            break;
        }
    }
    Some((t, rms))
}

#[cfg(test)]
mod tests {
    use super::*;
    use maxillo_geometry::shapes::icosphere;

    fn rot(ax: V3, deg: f64) -> [[f64; 3]; 3] {
        let r = nalgebra::Rotation3::from_axis_angle(
            &nalgebra::Unit::new_normalize(Vector3::from(ax)),
            deg.to_radians(),
        );
        from_na(r.matrix())
    }

    #[test]
    fn umeyama_recovers_a_similarity() {
        let truth = Similarity {
            scale: 1.3,
            rotation: rot([0.3, -1.0, 0.5], 27.0),
            translation: [4.0, -7.0, 12.0],
        };
        let src: Vec<V3> = icosphere([1.0, 2.0, 0.0], 30.0, 1).vertices;
        let dst: Vec<V3> = src.iter().map(|&p| truth.apply(p)).collect();
        let t = umeyama(&src, &dst, None, true).unwrap();
        assert!((t.scale - 1.3).abs() < 1e-12);
        for (a, b) in src.iter().zip(&dst) {
            assert!(maxillo_geometry::vec3::dist(t.apply(*a), *b) < 1e-9);
        }
        assert!(umeyama(&src[..2], &dst[..2], None, true).is_none());
    }

    #[test]
    fn icp_recovers_a_similarity_of_a_sphere_surface() {
        // an ellipsoid (no rotational symmetry) moved by a known similarity
        let mut shape = icosphere([0.0; 3], 1.0, 4);
        for v in shape.vertices.iter_mut() {
            *v = [60.0 * v[0], 40.0 * v[1], 25.0 * v[2]];
        }
        let truth = Similarity {
            scale: 0.85,
            rotation: rot([1.0, 0.2, 0.4], 12.0),
            translation: [5.0, 3.0, -6.0],
        };
        let mut target = shape.clone();
        for v in target.vertices.iter_mut() {
            *v = truth.apply(*v);
        }
        let sd = SurfaceDistance::new(&target).unwrap();
        // source: a third of the ellipsoid's vertices (partial, like a face on a head)
        let pts: Vec<V3> = shape
            .vertices
            .iter()
            .copied()
            .filter(|v| v[1] < 0.0)
            .collect();
        let init = principal_alignment(&shape.vertices, &target.vertices).unwrap();
        let set = IcpSet {
            points: &pts,
            target: &sd,
            weight: 1.0,
        };
        let opt = IcpOptions {
            trim: 0.0,
            max_iterations: 200,
            tolerance: 1e-9,
            ..IcpOptions::default()
        };
        let (t, rms) = icp(&[set], init, &opt).unwrap();
        assert!(rms < 1e-3, "rms {rms}");
        assert!((t.scale - 0.85).abs() < 1e-3, "scale {}", t.scale);
        for p in &pts {
            assert!(maxillo_geometry::vec3::dist(t.apply(*p), truth.apply(*p)) < 0.05);
        }
    }
}
