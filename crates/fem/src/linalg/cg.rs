//! Preconditioned conjugate gradients for symmetric positive definite systems.

use super::csr::{axpby, dot, norm, LinearOperator};

/// When to stop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CgOptions {
    /// Target relative residual ||b - A x|| / ||b||.
    pub tolerance: f64,
    /// The most iterations.
    pub max_iterations: usize,
    /// Stop as stalled when the best residual has not halved over this many iterations.
    pub stall_window: usize,
}

impl Default for CgOptions {
    fn default() -> Self {
        CgOptions {
            tolerance: 1e-10,
            max_iterations: 1000,
            stall_window: 100,
        }
    }
}

/// How the iteration ended.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CgOutcome {
    pub iterations: usize,
    /// The true relative residual ||b - A x|| / ||b|| of the returned x.
    pub residual: f64,
    pub converged: bool,
}

/// Solves A x = b by conjugate gradients preconditioned by `precondition` (z = M^-1 r,
/// M symmetric positive definite), from the start `x` (the previous solution, or zeros).
/// The recursive residual is checked against the true one when it reaches the tolerance;
/// if they differ the iteration restarts from the true residual.
///
/// # Panics
/// If the lengths differ from the matrix.
pub fn solve(
    a: &impl LinearOperator,
    b: &[f64],
    x: &mut [f64],
    mut precondition: impl FnMut(&[f64], &mut [f64]),
    options: &CgOptions,
) -> CgOutcome {
    let n = b.len();
    assert_eq!(x.len(), n);
    let bnorm = norm(b);
    if bnorm == 0.0 {
        x.iter_mut().for_each(|v| *v = 0.0);
        return CgOutcome {
            iterations: 0,
            residual: 0.0,
            converged: true,
        };
    }
    let mut r = vec![0.0; n];
    let mut z = vec![0.0; n];
    let mut p = vec![0.0; n];
    let mut q = vec![0.0; n];
    let true_residual = |x: &[f64], r: &mut [f64]| {
        a.mul_into(x, r);
        axpby(1.0, b, -1.0, r);
        norm(r) / bnorm
    };
    let mut rel = true_residual(x, &mut r);
    let mut iterations = 0;
    let mut best = rel;
    let mut best_at = 0;
    let mut restarts = 0;
    while rel > options.tolerance && iterations < options.max_iterations {
        precondition(&r, &mut z);
        let mut rz = dot(&r, &z);
        p.copy_from_slice(&z);
        loop {
            a.mul_into(&p, &mut q);
            let pq = dot(&p, &q);
            if pq <= 0.0 || !pq.is_finite() {
                // Not positive definite (or the preconditioner is not).
                return CgOutcome {
                    iterations,
                    residual: true_residual(x, &mut r),
                    converged: false,
                };
            }
            let alpha = rz / pq;
            axpby(alpha, &p, 1.0, x);
            axpby(-alpha, &q, 1.0, &mut r);
            iterations += 1;
            rel = norm(&r) / bnorm;
            if rel < 0.5 * best {
                best = rel;
                best_at = iterations;
            }
            if rel <= options.tolerance
                || iterations >= options.max_iterations
                || iterations - best_at >= options.stall_window
            {
                break;
            }
            precondition(&r, &mut z);
            let rz_new = dot(&r, &z);
            axpby(1.0, &z, rz_new / rz, &mut p);
            rz = rz_new;
        }
        rel = true_residual(x, &mut r);
        if iterations - best_at >= options.stall_window || restarts >= 3 {
            break;
        }
        restarts += 1;
    }
    CgOutcome {
        iterations,
        residual: rel,
        converged: rel <= options.tolerance,
    }
}
