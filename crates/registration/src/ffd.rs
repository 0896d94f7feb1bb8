//! Hierarchical cubic B-spline free-form deformations (Rueckert et al. 1999): a
//! displacement `D(y) = sum_levels sum_k B_k(y) c_k` over uniform control lattices of
//! decreasing spacing, its spatial gradient, and the similarity-then-FFD transform.

use maxillo_geometry::vec3::{add, V3};
use serde::Serialize;

use crate::similarity::Similarity;

/// Uniform cubic B-spline basis `B_0..B_3` at `t` in `[0, 1)` and their derivatives.
#[inline]
pub fn bspline(t: f64) -> ([f64; 4], [f64; 4]) {
    let s = 1.0 - t;
    let b = [
        s * s * s / 6.0,
        (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0,
        (-3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0) / 6.0,
        t * t * t / 6.0,
    ];
    let d = [
        -s * s / 2.0,
        (3.0 * t * t - 4.0 * t) / 2.0,
        (-3.0 * t * t + 2.0 * t + 1.0) / 2.0,
        t * t / 2.0,
    ];
    (b, d)
}

/// One control lattice: `dims` control points from `origin` with `spacing` (mm), each
/// with a displacement (mm). Control point `(i, j, k)` sits at `origin + spacing (i, j, k)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Lattice {
    pub origin: V3,
    pub spacing: f64,
    pub dims: [usize; 3],
    pub coefficients: Vec<V3>,
}

/// The lattice points a position depends on, with their weights.
#[derive(Debug, Clone)]
pub struct Support {
    /// (control index, weight) for up to 64 control points inside the lattice
    pub entries: Vec<(u32, f64)>,
}

impl Lattice {
    /// A zero lattice of `spacing` covering the box `[lo, hi]` so that every point of the
    /// box has all its 64 control points inside.
    pub fn covering(lo: V3, hi: V3, spacing: f64) -> Lattice {
        let origin = [0, 1, 2].map(|a| lo[a] - spacing);
        let dims = [0, 1, 2].map(|a| ((hi[a] - origin[a]) / spacing).floor() as usize + 3);
        Lattice {
            origin,
            spacing,
            dims,
            coefficients: vec![[0.0; 3]; dims[0] * dims[1] * dims[2]],
        }
    }

    pub fn len(&self) -> usize {
        self.coefficients.len()
    }

    pub fn is_empty(&self) -> bool {
        self.coefficients.is_empty()
    }

    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// Cell and local coordinates of `y`.
    #[inline]
    fn locate(&self, y: V3) -> ([i64; 3], V3) {
        let mut cell = [0i64; 3];
        let mut t = [0.0; 3];
        for a in 0..3 {
            let u = (y[a] - self.origin[a]) / self.spacing;
            let f = u.floor();
            cell[a] = f as i64;
            t[a] = u - f;
        }
        (cell, t)
    }

    /// Visits the control points of `y`: `f(index, weight, dweight/dy)`.
    #[inline]
    fn visit(&self, y: V3, mut f: impl FnMut(usize, f64, V3)) {
        let (cell, t) = self.locate(y);
        let (bx, dx) = bspline(t[0]);
        let (by, dy) = bspline(t[1]);
        let (bz, dz) = bspline(t[2]);
        let h = 1.0 / self.spacing;
        for c in 0..4 {
            let k = cell[2] - 1 + c as i64;
            if k < 0 || k >= self.dims[2] as i64 {
                continue;
            }
            for b in 0..4 {
                let j = cell[1] - 1 + b as i64;
                if j < 0 || j >= self.dims[1] as i64 {
                    continue;
                }
                for a in 0..4 {
                    let i = cell[0] - 1 + a as i64;
                    if i < 0 || i >= self.dims[0] as i64 {
                        continue;
                    }
                    let w = bx[a] * by[b] * bz[c];
                    let g = [
                        dx[a] * by[b] * bz[c] * h,
                        bx[a] * dy[b] * bz[c] * h,
                        bx[a] * by[b] * dz[c] * h,
                    ];
                    f(self.index(i as usize, j as usize, k as usize), w, g);
                }
            }
        }
    }

    /// The control points and weights of `y`.
    pub fn support(&self, y: V3) -> Support {
        let mut entries = Vec::with_capacity(64);
        self.visit(y, |i, w, _| entries.push((i as u32, w)));
        Support { entries }
    }

    /// Displacement at `y`, mm.
    pub fn displacement(&self, y: V3) -> V3 {
        let mut d = [0.0; 3];
        self.visit(y, |i, w, _| {
            let c = self.coefficients[i];
            for a in 0..3 {
                d[a] += w * c[a];
            }
        });
        d
    }

    /// Displacement gradient `dD_a/dy_b` at `y` (rows a), unitless.
    pub fn gradient(&self, y: V3) -> [[f64; 3]; 3] {
        let mut g = [[0.0; 3]; 3];
        self.visit(y, |i, _, dw| {
            let c = self.coefficients[i];
            for a in 0..3 {
                for b in 0..3 {
                    g[a][b] += c[a] * dw[b];
                }
            }
        });
        g
    }
}

/// The registration transform `T(x) = y + sum_l D_l(y)` with `y = S(x)`, `S` a
/// similarity and `D_l` the B-spline levels.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct ElasticTransform {
    pub similarity: Similarity,
    pub levels: Vec<Lattice>,
}

impl ElasticTransform {
    /// `T(x)`, mm.
    pub fn apply(&self, x: V3) -> V3 {
        let y = self.similarity.apply(x);
        self.levels
            .iter()
            .fold(y, |acc, l| add(acc, l.displacement(y)))
    }

    /// The deformation gradient `F = dT/dx = (I + sum_l grad D_l(y)) s R` (rows).
    #[allow(non_snake_case)]
    pub fn deformation_gradient(&self, x: V3) -> [[f64; 3]; 3] {
        let y = self.similarity.apply(x);
        let mut G = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for l in &self.levels {
            let g = l.gradient(y);
            for a in 0..3 {
                for b in 0..3 {
                    G[a][b] += g[a][b];
                }
            }
        }
        let A = self.similarity.linear();
        let mut F = [[0.0; 3]; 3];
        for a in 0..3 {
            for b in 0..3 {
                F[a][b] = (0..3).map(|k| G[a][k] * A[k][b]).sum();
            }
        }
        F
    }

    /// Maps a direction at `x` by `F` and normalises it (unit; zero stays zero).
    pub fn map_direction(&self, x: V3, d: V3) -> V3 {
        let f = self.deformation_gradient(x);
        maxillo_geometry::vec3::normalize(maxillo_geometry::vec3::mat_vec(&f, d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partition_of_unity_and_gradient() {
        for t in [0.0, 0.25, 0.5, 0.99] {
            let (b, d) = bspline(t);
            assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            assert!(d.iter().sum::<f64>().abs() < 1e-14);
        }
        let mut l = Lattice::covering([0.0; 3], [30.0, 20.0, 10.0], 10.0);
        for (i, c) in l.coefficients.iter_mut().enumerate() {
            let f = i as f64;
            *c = [(0.37 * f).sin(), (0.11 * f).cos(), (0.05 * f * f).sin()];
        }
        let y = [13.3, 7.1, 4.4];
        let g = l.gradient(y);
        let h = 1e-6;
        for b in 0..3 {
            let mut yp = y;
            let mut ym = y;
            yp[b] += h;
            ym[b] -= h;
            let (dp, dm) = (l.displacement(yp), l.displacement(ym));
            for a in 0..3 {
                assert!(((dp[a] - dm[a]) / (2.0 * h) - g[a][b]).abs() < 1e-7);
            }
        }
    }

    #[test]
    fn constant_coefficients_translate() {
        let mut l = Lattice::covering([-5.0; 3], [5.0; 3], 2.5);
        l.coefficients
            .iter_mut()
            .for_each(|c| *c = [1.0, -2.0, 0.5]);
        let d = l.displacement([1.2, -3.3, 4.9]);
        assert!((d[0] - 1.0).abs() < 1e-13 && (d[1] + 2.0).abs() < 1e-13);
        assert!(l
            .gradient([0.3, 0.1, -2.0])
            .iter()
            .flatten()
            .all(|v| v.abs() < 1e-12));
    }
}
