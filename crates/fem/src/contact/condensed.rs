//! Contact on a linear body factored once, through its flexibility at the slave nodes.
//!
//! With `u0` the answer without contact, a slave node `a` held on the planes `j` (normal
//! `n_j`, point `c_j`, multiplier `lambda_j`) by the penalty `k` carries the forces
//! `n_j q_j`, `q_j = lambda_j + k (t_j - n_j . u_a)`, `t_j = n_j . (c_j - X_a)`: the terms
//! [`super::solve_static_contact_tied`] adds to the system. So `u = u0 + H N q`, `H` the
//! columns of the inverse stiffness at the slave dofs and `N` the planes' normals, and
//! the forces solve the small symmetric positive definite system
//! `(I / k + N^T G N) q = lambda / k + t - N^T u0`, `G` the rows of `H` at the slave dofs
//! (Woodbury's identity). Each iteration is one dense solve of the size of the planes
//! held instead of a factorization: the same iterations, the same answer to round-off.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::{iterate, prepare, ContactError, ContactOptions, ContactSolution, Obstacle, Prepared};
use crate::assembly::{Dof, DofMap};
use crate::linalg::CholeskySolver;
use crate::model::{Model, Step};
use crate::solve::linear::singular_error;

/// Factors `model` under `step`'s constraints once: its flexibility at the `slaves` (the
/// penalty as the full solve's with `options`) and `step`'s displacements without
/// contact (3 per node), for [`solve_contact_condensed`].
///
/// # Errors
/// As [`super::solve_static_contact`] before its iterations; a slave node with a fixed
/// dof is an input error.
pub fn flexibility(
    model: &Model,
    step: &Step,
    slaves: &[usize],
    options: &ContactOptions,
) -> Result<(Flexibility, Vec<f64>), ContactError> {
    let Prepared {
        dofs,
        mut solver,
        k_values,
        mut rhs0,
        penalty,
    } = prepare(model, step, slaves, &[], options)?;
    solver
        .factor(&k_values)
        .map_err(|e| singular_error(model, &dofs, e))?;
    let flex = Flexibility::new(&solver, &dofs, slaves, penalty)?;
    solver.solve_in_place(&mut rhs0);
    Ok((flex, dofs.expand(&rhs0)))
}

/// A linear body's flexibility at its slave nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct Flexibility {
    /// The slave nodes, in column order.
    pub slaves: Vec<usize>,
    /// `3 * slaves.len()` displacement fields (3 per node; fixed dofs 0): the response to a
    /// unit force along x, y, z at each slave node in turn.
    pub columns: Vec<Vec<f64>>,
    /// The penalty of the full solve on the same body (10 times the largest diagonal
    /// stiffness of a slave dof), used unless the options give one.
    pub penalty: f64,
    /// The columns' values at the slave dofs, `(3m)^2` row-major (symmetric).
    g: Vec<f64>,
}

impl Flexibility {
    /// Solves the unit forces at the slave nodes with the factored `solver` of `dofs`;
    /// `penalty` as [`super::default_penalty`] on the same stiffness.
    ///
    /// # Errors
    /// [`ContactError::Input`] when a slave node is out of range or has a fixed dof.
    pub fn new(
        solver: &CholeskySolver,
        dofs: &DofMap,
        slaves: &[usize],
        penalty: f64,
    ) -> Result<Flexibility, ContactError> {
        let mut eqs = Vec::with_capacity(3 * slaves.len());
        for &a in slaves {
            for k in 0..3 {
                match dofs.dofs.get(3 * a + k) {
                    Some(&Dof::Free(r)) => eqs.push(r),
                    _ => {
                        return Err(ContactError::Input {
                            what: format!("slave node index {a}: not a node with three free dofs"),
                        })
                    }
                }
            }
        }
        let n = dofs.num_equations();
        let columns: Vec<Vec<f64>> = eqs
            .par_iter()
            .map(|&r| {
                let mut b = vec![0.0; n];
                b[r] = 1.0;
                solver.solve_in_place(&mut b);
                let mut u = vec![0.0; dofs.dofs.len()];
                for (eq, &g) in dofs.equations.iter().enumerate() {
                    u[g] = b[eq];
                }
                u
            })
            .collect();
        Flexibility::from_columns(slaves.to_vec(), columns, penalty)
    }

    /// A flexibility from its columns (as [`Flexibility::columns`], e.g. read back).
    ///
    /// # Errors
    /// [`ContactError::Input`] for a column count other than three per slave, columns of
    /// unequal length or too short for a slave, or a penalty that is not positive.
    pub fn from_columns(
        slaves: Vec<usize>,
        columns: Vec<Vec<f64>>,
        penalty: f64,
    ) -> Result<Flexibility, ContactError> {
        let input = |what: String| ContactError::Input { what };
        let len = columns.first().map_or(0, Vec::len);
        if columns.len() != 3 * slaves.len() || columns.iter().any(|c| c.len() != len) {
            return Err(input(format!(
                "{} flexibility columns for {} slave nodes (expected three each, of equal length)",
                columns.len(),
                slaves.len()
            )));
        }
        if slaves.iter().any(|&a| 3 * a + 2 >= len) {
            return Err(input(format!(
                "a slave node beyond the columns' {} values",
                len
            )));
        }
        if !(penalty.is_finite() && penalty > 0.0) {
            return Err(input(format!("penalty {penalty}: expected > 0")));
        }
        let m3 = columns.len();
        let mut g = vec![0.0; m3 * m3];
        for (d, col) in columns.iter().enumerate() {
            for (i, &a) in slaves.iter().enumerate() {
                for k in 0..3 {
                    g[(3 * i + k) * m3 + d] = col[3 * a + k];
                }
            }
        }
        Ok(Flexibility {
            slaves,
            columns,
            penalty,
            g,
        })
    }
}

/// Solves contact on the body of `flex` from `u0`, its displacements (3 per node) without
/// contact: the iterations of [`super::solve_static_contact_tied`], each a dense solve of
/// the planes held (see the module). `coords` the nodes at rest, `labels` their labels
/// (for the error). `equations` in the solution is 0.
///
/// # Errors
/// [`ContactError::Input`] for bad options or `u0` shorter than the columns;
/// [`ContactError::NotConverged`] as the full solve.
pub fn solve_contact_condensed(
    u0: &[f64],
    coords: &[[f64; 3]],
    labels: &[u64],
    flex: &Flexibility,
    obstacle: &dyn Obstacle,
    options: &ContactOptions,
) -> Result<ContactSolution, ContactError> {
    let t = std::time::Instant::now();
    super::check_input_options(options)?;
    let len = flex.columns.first().map_or(u0.len(), Vec::len);
    if u0.len() != len || coords.len() * 3 != len {
        return Err(ContactError::Input {
            what: format!(
                "{} displacements and {} nodes for flexibility columns of {len}",
                u0.len(),
                coords.len()
            ),
        });
    }
    let penalty = options.penalty.unwrap_or(flex.penalty);
    let (slaves, m3) = (&flex.slaves[..], flex.columns.len());
    // the planes' forces of the last solve, by slave dof
    let mut last_w = vec![0.0; m3];
    let solve = |state: &[super::SlaveState]| -> Result<Vec<f64>, ContactError> {
        let mut planes = Vec::new();
        for (i, st) in state.iter().enumerate() {
            planes.extend(st.planes().map(|(p, lambda)| (i, p, lambda)));
        }
        let p = planes.len();
        let mut w = vec![0.0; m3];
        if p > 0 {
            let mut m = DMatrix::<f64>::zeros(p, p);
            let mut b = DVector::<f64>::zeros(p);
            for (j, &(i, pj, lambda)) in planes.iter().enumerate() {
                let x0 = coords[slaves[i]];
                let nj = pj.normal;
                let target: f64 = (0..3).map(|k| nj[k] * (pj.point[k] - x0[k])).sum();
                let un: f64 = (0..3).map(|k| nj[k] * u0[3 * slaves[i] + k]).sum();
                b[j] = lambda / penalty + target - un;
                for (l, &(il, pl, _)) in planes.iter().enumerate().skip(j) {
                    let mut v = 0.0;
                    for a in 0..3 {
                        for c in 0..3 {
                            v += nj[a] * flex.g[(3 * i + a) * m3 + 3 * il + c] * pl.normal[c];
                        }
                    }
                    m[(j, l)] = v;
                    m[(l, j)] = v;
                }
                m[(j, j)] += 1.0 / penalty;
            }
            let q = m
                .cholesky()
                .ok_or_else(|| ContactError::Input {
                    what: "the condensed contact system is not positive definite".into(),
                })?
                .solve(&b);
            for (j, &(i, pj, _)) in planes.iter().enumerate() {
                for k in 0..3 {
                    w[3 * i + k] += pj.normal[k] * q[j];
                }
            }
        }
        let mut u = u0.to_vec();
        let forced: Vec<usize> = (0..m3).filter(|&d| w[d] != 0.0).collect();
        for (i, &a) in slaves.iter().enumerate() {
            for k in 0..3 {
                let row = &flex.g[(3 * i + k) * m3..(3 * i + k + 1) * m3];
                u[3 * a + k] += forced.iter().map(|&d| row[d] * w[d]).sum::<f64>();
            }
        }
        last_w = w;
        Ok(u)
    };
    let (mut u, state, iterations, deepest) =
        iterate(slaves, coords, labels, obstacle, penalty, options, solve)?;
    // the whole field of the last solve's forces (the slaves' dofs have it already)
    u.copy_from_slice(u0);
    for (col, &w) in flex.columns.iter().zip(&last_w) {
        if w != 0.0 {
            for (x, &h) in u.iter_mut().zip(col) {
                *x += h * w;
            }
        }
    }
    Ok(ContactSolution::of(
        u, &state, iterations, deepest, penalty, 0, t,
    ))
}
