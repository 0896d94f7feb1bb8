//! Chebyshev smoothing of a symmetric positive definite operator, preconditioned by its
//! diagonal, and the estimate of the largest eigenvalue of D^-1 A it needs.

use nalgebra::{DMatrix, SymmetricEigen};
use rayon::prelude::*;

use super::csr::{dot, LinearOperator};

/// Lanczos steps of the eigenvalue estimate.
const LANCZOS_STEPS: usize = 10;
/// Margin on the estimate (Ritz values approach the largest eigenvalue from below).
const UPPER_MARGIN: f64 = 1.1;
/// Ratio of the largest to the smallest eigenvalue the smoother damps.
const LOWER_RATIO: f64 = 30.0;

/// Largest eigenvalue of D^-1 A (A symmetric positive definite, `inv_diag` = 1 / diag A),
/// by Lanczos on the symmetric D^-1/2 A D^-1/2 from a fixed start vector.
pub fn largest_eigenvalue(a: &impl LinearOperator, inv_diag: &[f64]) -> f64 {
    let n = a.size();
    if n == 0 {
        return 1.0;
    }
    let scale: Vec<f64> = inv_diag.iter().map(|d| d.sqrt()).collect();
    // A start vector with every mode present, deterministic.
    let mut v: Vec<f64> = (0..n)
        .map(|i| 1.0 + 0.5 * (((i as u64).wrapping_mul(2_654_435_761) % 1000) as f64 / 1000.0))
        .collect();
    let nv = dot(&v, &v).sqrt();
    v.iter_mut().for_each(|x| *x /= nv);
    let mut v_prev = vec![0.0; n];
    let mut w = vec![0.0; n];
    let mut tmp = vec![0.0; n];
    let (mut alphas, mut betas) = (Vec::new(), Vec::new());
    let mut beta = 0.0;
    for _ in 0..LANCZOS_STEPS.min(n) {
        // w = S A S v, S = D^-1/2.
        tmp.par_iter_mut()
            .zip(&v)
            .zip(&scale)
            .for_each(|((t, x), s)| *t = x * s);
        a.mul_into(&tmp, &mut w);
        w.par_iter_mut().zip(&scale).for_each(|(x, s)| *x *= s);
        let alpha = dot(&w, &v);
        w.par_iter_mut()
            .zip(&v)
            .zip(&v_prev)
            .for_each(|((x, vi), pi)| *x -= alpha * vi + beta * pi);
        alphas.push(alpha);
        beta = dot(&w, &w).sqrt();
        if beta <= 1e-12 * alpha.abs() {
            break;
        }
        betas.push(beta);
        std::mem::swap(&mut v_prev, &mut v);
        v.par_iter_mut().zip(&w).for_each(|(x, wi)| *x = wi / beta);
    }
    let m = alphas.len();
    let t = DMatrix::from_fn(m, m, |i, j| {
        if i == j {
            alphas[i]
        } else if i + 1 == j || j + 1 == i {
            betas[i.min(j)]
        } else {
            0.0
        }
    });
    let largest = SymmetricEigen::new(t)
        .eigenvalues
        .iter()
        .copied()
        .fold(0.0_f64, f64::max);
    largest * UPPER_MARGIN
}

/// A Chebyshev polynomial smoother for D^-1 A on [lambda_max / 30, lambda_max].
#[derive(Clone, Debug)]
pub struct Chebyshev {
    pub degree: usize,
    /// Upper end of the damped interval (the eigenvalue estimate with its margin).
    pub upper: f64,
    lower: f64,
}

impl Chebyshev {
    pub fn new(degree: usize, largest: f64) -> Self {
        Chebyshev {
            degree: degree.max(1),
            upper: largest,
            lower: largest / LOWER_RATIO,
        }
    }

    /// Improves `x` towards A x = b; `zero` says `x` is zero on entry (saves a product).
    /// `r` and `d` are work vectors of the length of `x`.
    pub fn smooth(
        &self,
        a: &impl LinearOperator,
        inv_diag: &[f64],
        b: &[f64],
        x: &mut [f64],
        zero: bool,
        r: &mut [f64],
        d: &mut [f64],
    ) {
        let theta = 0.5 * (self.upper + self.lower);
        let delta = 0.5 * (self.upper - self.lower);
        let sigma = theta / delta;
        let mut rho = 1.0 / sigma;
        if zero {
            r.copy_from_slice(b);
        } else {
            a.mul_into(x, r);
            r.par_iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
        }
        d.par_iter_mut()
            .zip(&*r)
            .zip(inv_diag)
            .for_each(|((di, ri), gi)| *di = ri * gi / theta);
        for _ in 1..self.degree {
            x.par_iter_mut().zip(&*d).for_each(|(xi, di)| *xi += di);
            a.mul_add(-1.0, d, r);
            let rho_new = 1.0 / (2.0 * sigma - rho);
            let (c1, c2) = (rho_new * rho, 2.0 * rho_new / delta);
            d.par_iter_mut()
                .zip(&*r)
                .zip(inv_diag)
                .for_each(|((di, ri), gi)| *di = c1 * *di + c2 * ri * gi);
            rho = rho_new;
        }
        x.par_iter_mut().zip(&*d).for_each(|(xi, di)| *xi += di);
    }
}
