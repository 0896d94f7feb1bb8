//! Conjugate gradients with smoothed-aggregation multigrid for the linear solves of Newton
//! iterations and time steps. The hierarchy built from one tangent preconditions the
//! following ones while it still does so well: it is rebuilt when a solve needs more than
//! [`REBUILD_RATIO`] times the iterations of the first solve after the last rebuild, or
//! when a solve with the old hierarchy fails. A matrix conjugate gradients cannot solve (an
//! indefinite tangent, or a stalled iteration) goes to the direct solver.
//!
//! Each solve starts from the previous solution scaled to minimise the energy norm of the
//! error (x0 = s x_prev, s = x_prev . b / x_prev . A x_prev: never worse than a zero
//! start, one product). The relative change of the tangent since the hierarchy was built,
//! ||K - K_built||_F / ||K_built||_F, is recorded with each solve.

use std::time::Instant;

use super::{Failure, System};
use crate::linalg::csr::dot;
use crate::linalg::{cg, Amg, AmgOptions, CgOptions, CsrMatrix, SymmetricPattern};
use crate::solve::linear::ITERATIVE_TOLERANCE;

/// Growth of the iteration count, over its value after a rebuild, that triggers the next
/// rebuild.
pub const REBUILD_RATIO: f64 = 1.5;

/// The most iterations of one solve before it goes to the direct solver.
const MAX_ITERATIONS: usize = 500;

/// What the iterative solves of a step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IterativeRecord {
    /// Linear solves by conjugate gradients.
    pub solves: usize,
    /// Their iterations, summed.
    pub iterations: usize,
    /// Hierarchies built (the first included).
    pub rebuilds: usize,
    /// Solves that went to the direct solver.
    pub direct: usize,
    /// Wall time of the hierarchy setups, seconds.
    pub setup: f64,
    /// Iterations the warm starts saved, estimated per solve from the starting residual:
    /// log(r0 / |b|) / log(the solve's average reduction per iteration).
    pub warm_saved: f64,
    /// The largest relative change of the tangent (Frobenius norm) since the hierarchy
    /// was built under which a kept hierarchy still solved within [`REBUILD_RATIO`] of
    /// its first count; and the smallest that made it rebuild (infinite: none).
    pub largest_change_kept: f64,
    pub smallest_change_rebuilt: f64,
}

/// One solve, for the measurements of the rebuild rule.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveLog {
    /// ||K - K_built||_F / ||K_built||_F.
    pub change: f64,
    pub iterations: usize,
    /// The hierarchy was built for this solve.
    pub fresh: bool,
    /// ||b - A x0|| / ||b|| of the warm start.
    pub start_residual: f64,
}

/// The state kept between solves.
pub(crate) struct NewtonCg {
    blocks: Vec<usize>,
    null: Vec<f64>,
    modes: usize,
    matrix: CsrMatrix,
    amg: Option<Amg>,
    /// Iterations of the first solve after the last rebuild (0: none yet).
    fresh: usize,
    /// The matrix's values when the hierarchy was built (single precision: enough for the
    /// change measure) and their Frobenius norm.
    built: Vec<f32>,
    built_norm: f64,
    /// The last solution, the next solve's start.
    previous: Vec<f64>,
    /// Start each solve from the previous solution (true by default).
    pub warm_start: bool,
    pub record: IterativeRecord,
    pub log: Vec<SolveLog>,
}

impl NewtonCg {
    pub(crate) fn new(blocks: Vec<usize>, null: Vec<f64>, modes: usize) -> Self {
        NewtonCg {
            blocks,
            null,
            modes,
            matrix: CsrMatrix::default(),
            amg: None,
            fresh: 0,
            built: Vec::new(),
            built_norm: 0.0,
            previous: Vec::new(),
            warm_start: true,
            record: IterativeRecord {
                smallest_change_rebuilt: f64::INFINITY,
                ..IterativeRecord::default()
            },
            log: Vec::new(),
        }
    }

    /// Takes the matrix of the next solves (one triangle in `pattern`).
    pub(crate) fn set_matrix(&mut self, pattern: &SymmetricPattern, values: &[f64]) {
        self.matrix = CsrMatrix::from_symmetric(pattern, values);
    }

    /// The matrix's triangle in the pattern it came from, for the direct solver.
    pub(crate) fn triangle(&self) -> Vec<f64> {
        self.matrix.upper_pattern().1
    }

    fn rebuild(&mut self) -> bool {
        let t = Instant::now();
        self.amg = Amg::new(
            &self.matrix,
            self.blocks.clone(),
            self.null.clone(),
            self.modes,
            &AmgOptions::default(),
        )
        .ok();
        self.fresh = 0;
        self.built = self.matrix.values.iter().map(|&v| v as f32).collect();
        self.built_norm = frobenius(self.matrix.values.iter().copied());
        self.record.rebuilds += 1;
        self.record.setup += t.elapsed().as_secs_f64();
        self.amg.is_some()
    }

    /// Solves in place; false (and `rhs` unchanged) when the direct solver must answer.
    pub(crate) fn solve(&mut self, rhs: &mut [f64]) -> bool {
        let options = CgOptions {
            tolerance: ITERATIVE_TOLERANCE,
            max_iterations: MAX_ITERATIONS,
            ..CgOptions::default()
        };
        let mut fresh_hierarchy = false;
        if self.amg.is_none() {
            if !self.rebuild() {
                self.record.direct += 1;
                return false;
            }
            fresh_hierarchy = true;
        }
        loop {
            let Some(amg) = &self.amg else {
                self.record.direct += 1;
                return false;
            };
            let a = &self.matrix;
            let change = if fresh_hierarchy || self.built.len() != a.values.len() {
                0.0
            } else {
                frobenius(
                    a.values
                        .iter()
                        .zip(&self.built)
                        .map(|(&v, &w)| v - f64::from(w)),
                ) / self.built_norm.max(f64::MIN_POSITIVE)
            };
            let (mut x, start_residual) = self.start(rhs);
            let outcome = cg::solve(a, rhs, &mut x, |r, z| amg.apply(a, r, z), &options);
            self.record.iterations += outcome.iterations;
            if outcome.converged {
                self.record.solves += 1;
                if start_residual < 1.0 && outcome.iterations > 0 {
                    let per = (outcome.residual.max(1e-300) / start_residual).ln()
                        / outcome.iterations as f64;
                    if per < 0.0 {
                        self.record.warm_saved += start_residual.ln() / per;
                    }
                }
                self.log.push(SolveLog {
                    change,
                    iterations: outcome.iterations,
                    fresh: fresh_hierarchy || self.fresh == 0,
                    start_residual,
                });
                if fresh_hierarchy || self.fresh == 0 {
                    self.fresh = outcome.iterations.max(1);
                } else if outcome.iterations as f64 > REBUILD_RATIO * self.fresh as f64 {
                    // Good enough for this solve; the next one gets a new hierarchy.
                    self.record.smallest_change_rebuilt =
                        self.record.smallest_change_rebuilt.min(change);
                    self.amg = None;
                } else {
                    self.record.largest_change_kept = self.record.largest_change_kept.max(change);
                }
                self.previous.clone_from(&x);
                rhs.copy_from_slice(&x);
                return true;
            }
            if fresh_hierarchy || !self.rebuild() {
                self.record.direct += 1;
                return false;
            }
            fresh_hierarchy = true;
        }
    }

    /// The start of a solve and its relative residual: the previous solution scaled to
    /// minimise the energy norm of the error, or zero (residual 1) without one or when
    /// the scaled start is no better.
    fn start(&self, rhs: &[f64]) -> (Vec<f64>, f64) {
        let n = rhs.len();
        if !self.warm_start || self.previous.len() != n {
            return (vec![0.0; n], 1.0);
        }
        let mut ap = vec![0.0; n];
        self.matrix.mul_into(&self.previous, &mut ap);
        let pap = dot(&self.previous, &ap);
        let bnorm = dot(rhs, rhs).sqrt();
        if pap.is_nan() || pap <= 0.0 || bnorm == 0.0 {
            return (vec![0.0; n], 1.0);
        }
        let s = dot(&self.previous, rhs) / pap;
        let x: Vec<f64> = self.previous.iter().map(|v| s * v).collect();
        let r2: f64 = rhs
            .iter()
            .zip(&ap)
            .map(|(b, q)| (b - s * q) * (b - s * q))
            .sum();
        let rel = r2.sqrt() / bnorm;
        if rel < 1.0 {
            (x, rel)
        } else {
            (vec![0.0; n], 1.0)
        }
    }
}

/// The Frobenius norm of the entries (both triangles: the measure of a change of the
/// matrix).
fn frobenius(values: impl Iterator<Item = f64>) -> f64 {
    values.map(|v| v * v).sum::<f64>().sqrt()
}

impl System<'_> {
    /// Factors `values` (the free-free matrix in this system's pattern) by Cholesky, or as
    /// L D L^T when it is not positive definite (a tangent that lost definiteness at an
    /// iterate, as nearly incompressible materials do far from equilibrium); returns true
    /// in that case. A singular matrix is a failure.
    pub(crate) fn factor(&mut self, values: Option<&[f64]>) -> Result<bool, Failure> {
        let t = Instant::now();
        if let Some(cg) = &mut self.cg {
            cg.set_matrix(&self.pattern, values.unwrap_or(&self.values));
            self.timings.factor += t.elapsed().as_secs_f64();
            return Ok(false);
        }
        self.factor_direct(values, t)
    }

    fn factor_direct(&mut self, values: Option<&[f64]>, t: Instant) -> Result<bool, Failure> {
        let v = values.unwrap_or(&self.values);
        let r = match self.solver.factor(v) {
            Ok(()) => Ok(false),
            Err(_) => self
                .solver
                .factor_indefinite(v)
                .map(|()| true)
                .map_err(|_| Failure::NotPositiveDefinite),
        };
        self.timings.factor += t.elapsed().as_secs_f64();
        r
    }

    /// Solves with the matrix of the last [`Self::factor`]: by conjugate gradients when this
    /// system uses them, by the factorization otherwise or when they fail.
    ///
    /// # Errors
    /// [`Failure::NotPositiveDefinite`] when the direct solver, taking over, meets a
    /// singular matrix.
    pub(crate) fn solve(&mut self, rhs: &mut [f64]) -> Result<(), Failure> {
        let t = Instant::now();
        if let Some(cg) = &mut self.cg {
            if cg.solve(rhs) {
                self.timings.solve += t.elapsed().as_secs_f64();
                return Ok(());
            }
            let triangle = cg.triangle();
            self.factor_direct(Some(&triangle), Instant::now())?;
        }
        self.solver.solve_in_place(rhs);
        self.timings.solve += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// What the iterative solves did so far (`None` for a system that factors).
    pub fn iterative_record(&self) -> Option<IterativeRecord> {
        self.cg.as_ref().map(|c| c.record)
    }

    /// Each iterative solve so far: the tangent's change since the hierarchy was built,
    /// the iterations, and the warm start's residual (empty for a system that factors).
    pub fn iterative_log(&self) -> &[SolveLog] {
        self.cg.as_ref().map_or(&[], |c| &c.log)
    }

    /// Starts each iterative solve from the previous solution (the default) or from zero.
    pub fn set_warm_start(&mut self, warm: bool) {
        if let Some(cg) = &mut self.cg {
            cg.warm_start = warm;
        }
    }
}
