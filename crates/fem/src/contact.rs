//! Frictionless node-to-surface contact of a linear elastic body against rigid obstacles,
//! by the augmented Lagrangian method (Uzawa iterations on a penalty).
//!
//! Each slave node `a` at `x = X + u` must stay outside the obstacle: with `c` its closest
//! point on the obstacle's surface and `n` the outward normal there, the gap
//! `g = n . (x - c)` must be `>= 0`. An active node carries the normal force
//! `p n`, `p = lambda - k g >= 0` (penalty `k`, multiplier `lambda`); nothing acts along the
//! surface, so a node slides freely. Each iteration solves the linear system with
//! `k n n^T` added at the active nodes, then updates `lambda <- max(0, lambda - k g)`,
//! the active set (nodes with `p > 0`, and nodes that penetrate) and each node's `c` and
//! `n` (the closest point follows the sliding node). It stops when no node penetrates
//! deeper than the tolerance and the active set is unchanged but for nodes within the
//! tolerance of their surface (which may flip between touching and not without changing
//! the answer beyond it).
//!
//! In a concave corner of the obstacle one plane is not enough: held on one facet, a node
//! slides into the other, and its closest point then alternates between the two without
//! any multiplier settling. A node whose closest point comes back to a facet it left
//! (one of its last four) is held on the plane it is on as well (at most three such
//! planes, each with its own multiplier, dropped when it stops pushing); its normal force
//! is then the length of the planes' summed forces.
//!
//! In large deformation ([`solve_static_contact_nonlinear`]) the same iterations run
//! around Newton's method, the planes moving with the load.
//!
//! Bilateral frictionless ties ([`Tie`]) keep a node on a plane (`n . (x - c) = 0`): free
//! along it, held across it, by a penalty `k_tie n n^T` without a multiplier, so a tie is
//! linear in the plane's position and a solve with ties alone is one linear solve
//! ([`add_ties`] adds the same terms to any assembled system).
//!
//! The pattern, ordering and symbolic factorization are built once; each iteration is one
//! numeric factorization.

mod active_set;
mod condensed;
mod nonlinear;

use active_set::{outcome, plane_gap, update_active_set, SlaveState};
pub use condensed::{flexibility, solve_contact_condensed, Flexibility};
pub use nonlinear::{solve_static_contact_nonlinear, NonlinearContactSolution};

use std::time::Instant;

use crate::assembly::{self, Dof, DofMap};
use crate::linalg::CholeskySolver;
use crate::model::{Model, Step};
use crate::solve::linear::{
    analyse, check_elements, element_stiffness, external_forces, prescribed_of, singular_error,
    Options,
};
use crate::solve::rigid;
use crate::solve::SolveError;

/// A rigid obstacle's surface as seen from a point.
pub trait Obstacle: Sync {
    /// The closest point of the surface to `x` and the unit outward normal there, or
    /// `None` when the obstacle is out of reach of `x`.
    fn closest(&self, x: [f64; 3]) -> Option<([f64; 3], [f64; 3])>;
}

/// A rigid plane through `point` with outward unit `normal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub point: [f64; 3],
    pub normal: [f64; 3],
}

impl Obstacle for Plane {
    fn closest(&self, x: [f64; 3]) -> Option<([f64; 3], [f64; 3])> {
        let n = self.normal;
        let g: f64 = (0..3).map(|k| n[k] * (x[k] - self.point[k])).sum();
        Some(([0, 1, 2].map(|k| x[k] - g * n[k]), n))
    }
}

/// A bilateral frictionless tie: `node` slides on the plane through `point` with unit
/// normal `normal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tie {
    pub node: usize,
    pub point: [f64; 3],
    pub normal: [f64; 3],
}

/// A tie's penalty over the largest diagonal stiffness of a tied dof: the tie's error is
/// about its normal force over this times that stiffness.
pub const TIE_PENALTY_FACTOR: f64 = 1e4;

/// The largest diagonal stiffness of the free dofs of `nodes` in the assembled upper
/// triangle `values` (pattern of `pattern`), at least `f64::MIN_POSITIVE`.
pub fn largest_diagonal(
    dofs: &DofMap,
    pattern: &crate::linalg::pattern::SymmetricPattern,
    values: &[f64],
    nodes: impl IntoIterator<Item = usize>,
) -> f64 {
    let mut d: f64 = f64::MIN_POSITIVE;
    for a in nodes {
        for k in 0..3 {
            if let Dof::Free(r) = dofs.dofs[3 * a + k] {
                if let Some(p) = pattern.position(r, r) {
                    d = d.max(values[p]);
                }
            }
        }
    }
    d
}

/// Adds the ties' penalty `penalty n n^T` to the upper triangle `values` and
/// `penalty n (n . (point - X))` to `rhs` (by equation), `X` the tied node's position in
/// `coords`. Fixed dofs of a tied node move its terms to the right-hand side.
pub fn add_ties(
    dofs: &DofMap,
    pattern: &crate::linalg::pattern::SymmetricPattern,
    coords: &[[f64; 3]],
    ties: &[Tie],
    penalty: f64,
    values: Option<&mut [f64]>,
    rhs: &mut [f64],
) {
    let mut values = values;
    for t in ties {
        add_plane(
            dofs,
            pattern,
            coords,
            t,
            penalty,
            0.0,
            values.as_deref_mut(),
            rhs,
        );
    }
}

/// The penalty terms of one node held on a plane, with multiplier `lambda`.
#[allow(clippy::too_many_arguments)]
fn add_plane(
    dofs: &DofMap,
    pattern: &crate::linalg::pattern::SymmetricPattern,
    coords: &[[f64; 3]],
    t: &Tie,
    penalty: f64,
    lambda: f64,
    mut values: Option<&mut [f64]>,
    rhs: &mut [f64],
) {
    let (a, c, nv) = (t.node, t.point, t.normal);
    let x0 = coords[a];
    let target: f64 = (0..3).map(|k| nv[k] * (c[k] - x0[k])).sum();
    for p in 0..3 {
        let Dof::Free(r) = dofs.dofs[3 * a + p] else {
            continue;
        };
        rhs[r] += nv[p] * (lambda + penalty * target);
        for q in 0..3 {
            let kpq = penalty * nv[p] * nv[q];
            match dofs.dofs[3 * a + q] {
                Dof::Free(s) if r <= s => {
                    if let Some(v) = values.as_deref_mut() {
                        if let Some(pos) = pattern.position(r, s) {
                            v[pos] += kpq;
                        }
                    }
                }
                Dof::Fixed(fi) => rhs[r] -= kpq * dofs.fixed[fi].1,
                _ => {}
            }
        }
    }
}

/// Contact settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactOptions {
    /// Penalty per node, force / length; `None`: 10 times the largest diagonal stiffness
    /// of a slave dof.
    pub penalty: Option<f64>,
    /// The deepest penetration accepted, length units (> 0).
    pub tolerance: f64,
    /// The most augmented-Lagrangian iterations (>= 1).
    pub max_iterations: usize,
}

impl Default for ContactOptions {
    fn default() -> Self {
        ContactOptions {
            penalty: None,
            tolerance: 1e-3,
            max_iterations: 50,
        }
    }
}

/// The solution with contact.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSolution {
    /// Displacements by global dof (`node * 3 + d`).
    pub u: Vec<f64>,
    /// Per slave node: whether it touches, its normal force (>= 0) and its gap (negative:
    /// penetration).
    pub active: Vec<bool>,
    pub force: Vec<f64>,
    pub gap: Vec<f64>,
    /// The deepest penetration at the end (>= 0).
    pub max_penetration: f64,
    pub iterations: usize,
    pub penalty: f64,
    pub equations: usize,
    pub time_s: f64,
}

/// Why a contact solve failed.
#[derive(Debug, thiserror::Error)]
pub enum ContactError {
    #[error(transparent)]
    Solve(#[from] SolveError),
    #[error("contact: {what}")]
    Input { what: String },
    #[error("contact did not settle in {iterations} iterations (deepest penetration {penetration:.3e} at node {node_label}, tolerance {tolerance:.3e}; {changed} nodes still changing contact)")]
    NotConverged {
        iterations: usize,
        penetration: f64,
        tolerance: f64,
        /// The label of the most penetrating slave node.
        node_label: u64,
        /// Slave nodes whose contact state changed in the last iteration.
        changed: usize,
    },
}

/// Solves a linear static step of a 3D model with the `slaves` nodes kept outside the
/// `obstacle`, frictionless.
///
/// # Errors
/// As [`solve_static_contact_tied`].
pub fn solve_static_contact(
    model: &Model,
    step: &Step,
    slaves: &[usize],
    obstacle: &dyn Obstacle,
    options: &ContactOptions,
) -> Result<ContactSolution, ContactError> {
    solve_static_contact_tied(model, step, slaves, obstacle, &[], options)
}

/// Solves a linear static step of a 3D model with the `slaves` nodes kept outside the
/// `obstacle`, frictionless, and the `ties` held on their planes. Without slaves it is one
/// linear solve.
///
/// # Errors
/// [`ContactError::Input`] for a plane model, a slave node out of range or bad options;
/// [`ContactError::Solve`] as `solve_static`; [`ContactError::NotConverged`] when the
/// iterations run out.
pub fn solve_static_contact_tied(
    model: &Model,
    step: &Step,
    slaves: &[usize],
    obstacle: &dyn Obstacle,
    ties: &[Tie],
    options: &ContactOptions,
) -> Result<ContactSolution, ContactError> {
    let t = Instant::now();
    let Prepared {
        dofs,
        mut solver,
        mut k_values,
        mut rhs0,
        penalty,
    } = prepare(model, step, slaves, ties, options)?;
    let n = dofs.num_equations();
    let coords = &model.mesh.coords;
    if !ties.is_empty() {
        let k_tie = TIE_PENALTY_FACTOR
            * largest_diagonal(
                &dofs,
                solver.pattern(),
                &k_values,
                ties.iter().map(|t| t.node),
            );
        add_ties(
            &dofs,
            solver.pattern(),
            coords,
            ties,
            k_tie,
            Some(&mut k_values),
            &mut rhs0,
        );
    }
    let solve = |state: &[SlaveState]| -> Result<Vec<f64>, ContactError> {
        let mut values = k_values.clone();
        let mut rhs = rhs0.clone();
        for (&node, st) in slaves.iter().zip(state) {
            for (plane, lambda) in st.planes() {
                let tie = Tie {
                    node,
                    point: plane.point,
                    normal: plane.normal,
                };
                add_plane(
                    &dofs,
                    solver.pattern(),
                    coords,
                    &tie,
                    penalty,
                    lambda,
                    Some(&mut values),
                    &mut rhs,
                );
            }
        }
        solver
            .factor(&values)
            .map_err(|e| singular_error(model, &dofs, e))?;
        solver.solve_in_place(&mut rhs);
        Ok(dofs.expand(&rhs))
    };
    let labels = &model.mesh.node_labels;
    let (u, state, iterations, deepest) =
        iterate(slaves, coords, labels, obstacle, penalty, options, solve)?;
    solver.release();
    Ok(ContactSolution::of(
        u, &state, iterations, deepest, penalty, n, t,
    ))
}

impl ContactSolution {
    /// The solution `u` found in `iterations` with the slaves in `state`, `deepest` the
    /// deepest penetration, begun at `t`.
    fn of(
        u: Vec<f64>,
        state: &[SlaveState],
        iterations: usize,
        deepest: f64,
        penalty: f64,
        equations: usize,
        t: Instant,
    ) -> ContactSolution {
        let (active, force, gap) = outcome(state);
        ContactSolution {
            u,
            force,
            active,
            gap,
            max_penetration: deepest.max(0.0),
            iterations,
            penalty,
            equations,
            time_s: t.elapsed().as_secs_f64(),
        }
    }
}

/// The augmented-Lagrangian iterations of a linear problem: `solve` gives the
/// displacements (by global dof; only the slave nodes' are read until the last) with
/// each slave node held on its planes ([`SlaveState::planes`]), the first solve without
/// contact deciding where contact starts. Returns the last displacements, the slaves'
/// states, the iteration count and the deepest penetration.
fn iterate(
    slaves: &[usize],
    coords: &[[f64; 3]],
    labels: &[u64],
    obstacle: &dyn Obstacle,
    penalty: f64,
    options: &ContactOptions,
    mut solve: impl FnMut(&[SlaveState]) -> Result<Vec<f64>, ContactError>,
) -> Result<(Vec<f64>, Vec<SlaveState>, usize, f64), ContactError> {
    let mut state: Vec<SlaveState> = slaves
        .iter()
        .map(|&a| SlaveState::new(obstacle.closest(coords[a])))
        .collect();
    for it in 1..=options.max_iterations {
        let u = solve(&state)?;
        let (changed, deepest, deepest_node) = update_active_set(
            slaves,
            coords,
            &u,
            obstacle,
            penalty,
            options.tolerance,
            &mut state,
        );
        if changed == 0 && deepest <= options.tolerance {
            return Ok((u, state, it, deepest));
        }
        if it == options.max_iterations {
            return Err(not_settled(
                labels,
                it,
                deepest,
                deepest_node,
                changed,
                options,
            ));
        }
    }
    Err(ContactError::NotConverged {
        iterations: options.max_iterations,
        penetration: f64::NAN,
        tolerance: options.tolerance,
        node_label: 0,
        changed: 0,
    })
}

/// The linear system of a contact problem before any contact: the numbering, the factor's
/// pattern, the stiffness and load, and the contact penalty.
struct Prepared {
    dofs: DofMap,
    solver: CholeskySolver,
    k_values: Vec<f64>,
    rhs0: Vec<f64>,
    penalty: f64,
}

/// Refuses a model that is not 3D, bad options and slave nodes out of range.
fn check_input<'a>(
    model: &Model,
    mut slaves: impl Iterator<Item = &'a usize>,
    options: &ContactOptions,
) -> Result<(), ContactError> {
    let input = |what: String| ContactError::Input { what };
    if model.dofs_per_node() != 3 {
        return Err(input("only 3D models".into()));
    }
    check_input_options(options)?;
    let nn = model.mesh.num_nodes();
    if let Some(&a) = slaves.find(|&&a| a >= nn) {
        return Err(input(format!("slave node index {a} beyond the {nn} nodes")));
    }
    Ok(())
}

/// Refuses bad options.
fn check_input_options(options: &ContactOptions) -> Result<(), ContactError> {
    if !(options.tolerance > 0.0 && options.max_iterations >= 1)
        || options.penalty.is_some_and(|k| !(k.is_finite() && k > 0.0))
    {
        return Err(ContactError::Input {
            what: format!("invalid options {options:?}"),
        });
    }
    Ok(())
}

/// The contact penalty when the options give none: 10 times the largest diagonal
/// stiffness (upper triangle `values` on `pattern`) of a slave node's free dof.
pub fn default_penalty(
    dofs: &DofMap,
    pattern: &crate::linalg::pattern::SymmetricPattern,
    values: &[f64],
    slaves: &[usize],
) -> f64 {
    10.0 * largest_diagonal(dofs, pattern, values, slaves.iter().copied())
}

/// The error of iterations that ran out after `it`, the deepest penetration at a slave
/// node (index `node`) and `changed` nodes still changing state.
fn not_settled(
    labels: &[u64],
    it: usize,
    deepest: f64,
    node: usize,
    changed: usize,
    options: &ContactOptions,
) -> ContactError {
    ContactError::NotConverged {
        iterations: it,
        penetration: deepest,
        tolerance: options.tolerance,
        node_label: labels.get(node).copied().unwrap_or(0),
        changed,
    }
}

/// Checks the input and assembles the system without contact.
fn prepare(
    model: &Model,
    step: &Step,
    slaves: &[usize],
    ties: &[Tie],
    options: &ContactOptions,
) -> Result<Prepared, ContactError> {
    check_input(
        model,
        slaves.iter().chain(ties.iter().map(|t| &t.node)),
        options,
    )?;
    check_elements(model)?;
    let prescribed = prescribed_of(model, step);
    let mut dofs = DofMap::new(&model.mesh, 3, &prescribed);
    let fixed: Vec<usize> = dofs.fixed.iter().map(|&(g, _)| g).collect();
    if let Some(free) = rigid::free_rigid_motion(&model.mesh, 3, &fixed) {
        return Err(SolveError::RigidBody {
            motions: free.motions.join(", "),
            node: free.node_label,
            part_nodes: free.part_nodes,
        }
        .into());
    }
    let f_ext = external_forces(model, step)?;
    let (solver, _, _, _) = analyse(model, &mut dofs, &Options::default())?;
    let n = dofs.num_equations();
    let mut k_values = vec![0.0; solver.pattern().nnz()];
    let mut rhs0 = vec![0.0; n];
    for (eq, &g) in dofs.equations.iter().enumerate() {
        rhs0[eq] = f_ext[g];
    }
    assembly::assemble(
        &model.mesh,
        &dofs,
        solver.pattern(),
        &mut k_values,
        &mut rhs0,
        |e| element_stiffness(model, e).map(|k| (k, None)),
    )?;
    let penalty = options
        .penalty
        .unwrap_or_else(|| default_penalty(&dofs, solver.pattern(), &k_values, slaves));
    Ok(Prepared {
        dofs,
        solver,
        k_values,
        rhs0,
        penalty,
    })
}
