//! Smoothness energies of a control lattice as sums of squared finite-difference stencils
//! of the control displacements: first differences (membrane) or second differences,
//! axial and mixed (thin-plate bending, whose null space is the affine maps, so a global
//! stretch or shear costs nothing and is left to the data).

use maxillo_geometry::vec3::{add, dot, scale, V3};
use serde::Serialize;

use crate::ffd::Lattice;

/// Which smoothness energy regularises the B-spline levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Smoothness {
    /// `sum |c_a - c_b|^2` over lattice edges, scaled by `h / V`.
    Membrane,
    /// `sum |second differences|^2` (axial, and mixed counted twice), scaled by
    /// `1 / (h V)`.
    Bending,
}

/// The stencils of a lattice: `energy(c) = scale sum_s |sum_k w_sk c_{i_sk}|^2`.
#[derive(Debug, Clone)]
pub struct Stencils {
    rows: Vec<([u32; 4], [f64; 4], u8)>,
    /// Factor making the energy a volume mean of the continuous one.
    pub scale: f64,
}

impl Stencils {
    pub fn new(lattice: &Lattice, kind: Smoothness) -> Stencils {
        let [nx, ny, nz] = lattice.dims;
        let h = lattice.spacing;
        let volume = (nx * ny * nz) as f64 * h * h * h;
        let mut rows = Vec::new();
        let id = |i: usize, j: usize, k: usize| lattice.index(i, j, k) as u32;
        let dims = [nx, ny, nz];
        let step = |p: [usize; 3], a: usize, d: usize| {
            let mut q = p;
            q[a] += d;
            q
        };
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let p = [i, j, k];
                    let at = |q: [usize; 3]| id(q[0], q[1], q[2]);
                    for a in 0..3 {
                        match kind {
                            Smoothness::Membrane => {
                                if p[a] + 1 < dims[a] {
                                    rows.push((
                                        [at(p), at(step(p, a, 1)), 0, 0],
                                        [1.0, -1.0, 0.0, 0.0],
                                        2,
                                    ));
                                }
                            }
                            Smoothness::Bending => {
                                if p[a] + 2 < dims[a] {
                                    rows.push((
                                        [at(p), at(step(p, a, 1)), at(step(p, a, 2)), 0],
                                        [1.0, -2.0, 1.0, 0.0],
                                        3,
                                    ));
                                }
                                for b in a + 1..3 {
                                    if p[a] + 1 < dims[a] && p[b] + 1 < dims[b] {
                                        let s = 2f64.sqrt();
                                        rows.push((
                                            [
                                                at(p),
                                                at(step(p, a, 1)),
                                                at(step(p, b, 1)),
                                                at(step(step(p, a, 1), b, 1)),
                                            ],
                                            [s, -s, -s, s],
                                            4,
                                        ));
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        let scale = match kind {
            Smoothness::Membrane => h / volume,
            Smoothness::Bending => 1.0 / (h * volume),
        };
        Stencils { rows, scale }
    }

    fn value(&self, row: &([u32; 4], [f64; 4], u8), c: &[V3]) -> V3 {
        let mut v = [0.0; 3];
        for m in 0..row.2 as usize {
            v = add(v, scale(c[row.0[m] as usize], row.1[m]));
        }
        v
    }

    /// `sum_s |D_s c|^2` (without `scale`).
    pub fn energy(&self, c: &[V3]) -> f64 {
        self.rows
            .iter()
            .map(|r| {
                let v = self.value(r, c);
                dot(v, v)
            })
            .sum()
    }

    /// Adds `s D^T D c` to `out`.
    pub fn add_product(&self, c: &[V3], s: f64, out: &mut [V3]) {
        for r in &self.rows {
            let v = self.value(r, c);
            for m in 0..r.2 as usize {
                let o = &mut out[r.0[m] as usize];
                *o = add(*o, scale(v, s * r.1[m]));
            }
        }
    }

    /// Adds `s diag(D^T D)` to `diag`.
    pub fn add_diagonal(&self, s: f64, diag: &mut [V3]) {
        for r in &self.rows {
            for m in 0..r.2 as usize {
                let w = s * r.1[m] * r.1[m];
                let d = &mut diag[r.0[m] as usize];
                *d = add(*d, [w; 3]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bending_ignores_affine_maps_membrane_does_not() {
        let mut l = Lattice::covering([0.0; 3], [30.0, 20.0, 20.0], 10.0);
        let [nx, ny, _] = l.dims;
        for (n, c) in l.coefficients.iter_mut().enumerate() {
            let (i, j, k) = (n % nx, (n / nx) % ny, n / (nx * ny));
            *c = [0.1 * i as f64 + 0.2 * k as f64, -0.3 * j as f64, 1.0];
        }
        let b = Stencils::new(&l, Smoothness::Bending);
        let m = Stencils::new(&l, Smoothness::Membrane);
        assert!(b.energy(&l.coefficients) < 1e-20);
        assert!(m.energy(&l.coefficients) > 1.0);
        // the product is the gradient of the energy / 2
        let mut g = vec![[0.0; 3]; l.len()];
        b.add_product(&l.coefficients, 1.0, &mut g);
        assert!(g.iter().all(|v| dot(*v, *v) < 1e-20));
    }
}
