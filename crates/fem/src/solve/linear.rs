//! The linear static solver: assemble, eliminate prescribed dofs, factor, solve, recover
//! reactions and stresses.

use std::time::Instant;

use nalgebra::{DMatrix, Matrix6};
use rayon::prelude::*;

use super::finite::{check_finite, check_work, non_finite};
use super::rigid;
use super::SolveError;
use crate::assembly::{self, Dof, DofMap};
use crate::element::stiffness as el;
use crate::element::{faces, Analysis, Technique};
use crate::linalg::ordering;
use crate::linalg::{CgOptions, CholeskySolver, Ordering, SparseError};
use crate::model::{Model, Step};

/// Which fill-reducing ordering to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OrderingChoice {
    /// Nested dissection (METIS) for 3D models, minimum degree for plane ones.
    #[default]
    Auto,
    Amd,
    NestedDissection,
}

/// The arithmetic of the factorization.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PrecisionChoice {
    /// Mixed precision (single-precision factor, double-precision refinement) for systems of
    /// at least [`MIXED_PRECISION_EQUATIONS`] equations, double precision below.
    #[default]
    Auto,
    Double,
    Mixed,
}

/// Size from which [`PrecisionChoice::Auto`] factors in single precision.
pub const MIXED_PRECISION_EQUATIONS: usize = 100_000;

/// The linear solver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SolverChoice {
    /// Conjugate gradients for 3D models of first-order, displacement-only elements with at
    /// least [`Options::iterative_equations`] equations, the direct solver otherwise and
    /// whenever conjugate gradients stall (reported in [`Stats::note`]). Hybrid elements
    /// mean a nearly incompressible material: conjugate gradients need 3 times (nu = 0.49)
    /// to 10 times (0.499) the iterations, and the face atlas (C3D8H/C3D6H, nu = 0.49)
    /// solves 3 times faster by the direct solver.
    #[default]
    Auto,
    /// Sparse Cholesky.
    Direct,
    /// Conjugate gradients preconditioned by smoothed-aggregation algebraic multigrid, to a
    /// relative residual of [`ITERATIVE_TOLERANCE`].
    Cg,
}

/// Size from which [`SolverChoice::Auto`] solves 3D models by conjugate gradients. Measured
/// on the C3D8 block at nu = 0.3 (`block_iterative` bench, this 2-core AVX-512 machine):
/// CG takes 0.96x the direct solve's time at 13,872 equations, 0.97x at 26,460, 0.67x at
/// 45,000 and 0.56x at 70,644, in about half the memory at every size; the crossover is
/// between 14k and 26k equations.
pub const ITERATIVE_EQUATIONS: usize = 20_000;

/// The largest [`effective_poisson`] of a material [`SolverChoice::Auto`] sends to
/// conjugate gradients. The C3D8 block at N = 20 needs 18, 30, 67, 203 and 618 iterations
/// at nu = 0.3, 0.45, 0.49, 0.499, 0.4999; at 0.45 CG still matches the direct solve at
/// 26k equations, while the face atlas at refinement 4 (C3D8/C3D6, nu = 0.49, 139,290
/// equations) takes 243 iterations and 35.8 s against 12.8 s direct.
pub const ITERATIVE_POISSON: f64 = 0.45;

/// Relative residual ||b - K u|| / ||b|| conjugate gradients reach.
pub const ITERATIVE_TOLERANCE: f64 = 1e-10;

/// Iterations after which [`SolverChoice::Auto`] gives up on conjugate gradients (5 times
/// what the C3D8 block needs at nu = 0.3, from N = 10 to N = 40).
pub const AUTO_MAX_ITERATIONS: usize = 100;

/// Solver settings.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    pub solver: SolverChoice,
    /// Equations from which [`SolverChoice::Auto`] tries conjugate gradients (3D models of
    /// first-order elements).
    pub iterative_equations: usize,
    /// The largest [`effective_poisson`] of a material for which [`SolverChoice::Auto`]
    /// tries conjugate gradients.
    pub iterative_poisson: f64,
    pub ordering: OrderingChoice,
    pub precision: PrecisionChoice,
    /// Threads for the factorization and assembly (the rayon pool is used for assembly).
    pub threads: usize,
    /// The most increments of a nonlinear step; `Some` replaces the step's own limit
    /// (`Step::max_increments`).
    pub max_increments: Option<usize>,
    /// Wall-clock deadline for nonlinear steps, checked before each increment
    /// ([`SolveError::TimeLimit`] once passed).
    pub deadline: Option<Instant>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            solver: SolverChoice::Auto,
            iterative_equations: ITERATIVE_EQUATIONS,
            iterative_poisson: ITERATIVE_POISSON,
            ordering: OrderingChoice::Auto,
            precision: PrecisionChoice::Auto,
            threads: rayon::current_num_threads(),
            max_increments: None,
            deadline: None,
        }
    }
}

mod direct;
mod iterative;

pub use iterative::{rigid_body_modes, LinearCache};

/// Wall time of each phase, seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timings {
    pub assemble: f64,
    pub order: f64,
    pub symbolic: f64,
    pub factor: f64,
    /// Setup of the multigrid hierarchy (iterative solves).
    pub precondition: f64,
    pub solve: f64,
    pub recover: f64,
}

/// Size and cost figures of a solve.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stats {
    pub equations: usize,
    /// Stored entries of one triangle of K.
    pub nonzeros: usize,
    pub factor_nonzeros: usize,
    pub factor_flops: f64,
    pub ordering: String,
    /// "double" or "mixed" (single-precision factor refined to double accuracy).
    pub precision: String,
    /// Iterative-refinement sweeps of a mixed-precision solve.
    pub refinements: usize,
    /// "direct" or "cg".
    pub solver: String,
    /// The preconditioner of an iterative solve (empty for a direct one).
    pub preconditioner: String,
    /// Conjugate-gradient iterations (0 for a direct solve).
    pub iterations: usize,
    /// Final relative residual ||b - K u|| / ||b|| of an iterative solve (0 for a direct
    /// one).
    pub residual: f64,
    /// Why the solver that ran is not the one first chosen (empty otherwise).
    pub note: String,
    /// The iterative solve took the stiffness and multigrid hierarchy of the previous
    /// linear step (the same stiffness, other loads) instead of building its own.
    pub hierarchy_reused: bool,
    pub timings: Timings,
}

/// The result of a linear static step. Vectors are indexed by global dof
/// `node * dpn + d`.
#[derive(Clone, Debug)]
pub struct StaticSolution {
    pub dpn: usize,
    pub u: Vec<f64>,
    /// Reaction forces at prescribed dofs (zero elsewhere).
    pub reactions: Vec<f64>,
    pub stats: Stats,
}

/// The element's material stiffness in global axes.
///
/// # Errors
/// [`SolveError::NoElastic`] when the material has no linear elastic constants.
pub fn element_material(model: &Model, e: usize) -> Result<Matrix6<f64>, SolveError> {
    let sec = &model.sections[e];
    let mat = &model.materials[sec.material];
    let law = mat.elastic.ok_or_else(|| SolveError::NoElastic {
        element: model.mesh.elements[e].label,
        material: mat.name.clone(),
    })?;
    let d = law.stiffness();
    Ok(match (&sec.orientation, law.is_isotropic()) {
        (Some(o), false) => o.rotate_stiffness(&d),
        _ => d,
    })
}

fn element_error(model: &Model, e: usize, source: el::ElementError) -> SolveError {
    let elem = &model.mesh.elements[e];
    SolveError::Element {
        element: elem.label,
        kind: elem.kind.name(),
        source,
    }
}

/// The small-strain stiffness of element `e`.
///
/// # Errors
/// [`SolveError`] for a missing material or a non-positive Jacobian.
pub fn element_stiffness(model: &Model, e: usize) -> Result<DMatrix<f64>, SolveError> {
    let d = element_material(model, e)?;
    let elem = &model.mesh.elements[e];
    let coords = model.mesh.element_coords(e);
    el::stiffness(elem.kind, &coords, &d, model.sections[e].thickness)
        .map_err(|s| element_error(model, e, s))
}

/// Checks the model's invariants ([`Model::check`]), then every element's Jacobian at its
/// quadrature points and nodes.
///
/// # Errors
/// [`SolveError::EmptyModel`] for a model without elements, [`SolveError::Model`] for a
/// broken invariant, [`SolveError::Element`] naming the first inverted or degenerate element.
pub fn check_elements(model: &Model) -> Result<(), SolveError> {
    if model.mesh.elements.is_empty() {
        return Err(SolveError::EmptyModel);
    }
    model.check()?;
    (0..model.mesh.elements.len())
        .into_par_iter()
        .try_for_each(|e| {
            let coords = model.mesh.element_coords(e);
            el::check_jacobian(model.mesh.elements[e].kind.shape, &coords)
                .map(|_| ())
                .map_err(|s| element_error(model, e, s))
        })
}

/// External nodal forces of a step (concentrated loads, face pressures, gravity), full dof
/// vector.
///
/// # Errors
/// [`SolveError`] for a pressure on a face the element lacks, gravity without density, or a
/// load on a node that belongs to no element.
pub fn external_forces(model: &Model, step: &Step) -> Result<Vec<f64>, SolveError> {
    let dpn = model.dofs_per_node();
    let mesh = &model.mesh;
    let mut f = vec![0.0; mesh.num_nodes() * dpn];
    let mut used = vec![false; mesh.num_nodes()];
    for e in &mesh.elements {
        for &n in &e.nodes {
            used[n] = true;
        }
    }
    for l in &step.nodal_loads {
        if l.dof >= dpn {
            continue;
        }
        if !used[l.node] {
            return Err(SolveError::LoadOnUnusedNode {
                node: mesh.node_labels[l.node],
            });
        }
        f[l.node * dpn + l.dof] += l.value;
        if !f[l.node * dpn + l.dof].is_finite() {
            return Err(non_finite(
                step,
                format!(
                    "the concentrated load (*CLOAD) on node {}, dof {}",
                    mesh.node_labels[l.node],
                    l.dof + 1
                ),
            ));
        }
    }
    for p in &step.pressures {
        let elem = &mesh.elements[p.element];
        let coords = mesh.element_coords(p.element);
        let fe = el::pressure_load(
            elem.kind,
            &coords,
            p.face,
            p.magnitude,
            model.sections[p.element].thickness,
        )
        .ok_or_else(|| SolveError::BadFace {
            element: elem.label,
            face: p.face + 1,
            faces: faces::face_count(elem.kind.shape),
        })?;
        if fe.iter().any(|v| !v.is_finite()) {
            return Err(non_finite(
                step,
                format!(
                    "the pressure (*DLOAD P{}) on element {}",
                    p.face + 1,
                    elem.label
                ),
            ));
        }
        for (k, g) in assembly_dofs(&elem.nodes, dpn).into_iter().enumerate() {
            f[g] += fe[k];
        }
    }
    for g in &step.gravity {
        let elem = &mesh.elements[g.element];
        let mat = model.material_of(g.element);
        let rho = mat.density.ok_or_else(|| SolveError::NoDensity {
            element: elem.label,
            material: mat.name.clone(),
        })?;
        let b = [
            rho * g.magnitude * g.direction[0],
            rho * g.magnitude * g.direction[1],
            rho * g.magnitude * g.direction[2],
        ];
        let coords = mesh.element_coords(g.element);
        let fe = el::body_load(elem.kind, &coords, b, model.sections[g.element].thickness)
            .map_err(|s| element_error(model, g.element, s))?;
        if fe.iter().any(|v| !v.is_finite()) {
            return Err(non_finite(
                step,
                format!("the gravity load (*DLOAD GRAV) on element {}", elem.label),
            ));
        }
        for (k, gd) in assembly_dofs(&elem.nodes, dpn).into_iter().enumerate() {
            f[gd] += fe[k];
        }
    }
    if let Some(g) = f.iter().position(|v| !v.is_finite()) {
        return Err(non_finite(
            step,
            format!(
                "the total load on node {}, dof {}",
                mesh.node_labels[g / dpn],
                g % dpn + 1
            ),
        ));
    }
    Ok(f)
}

fn assembly_dofs(nodes: &[usize], dpn: usize) -> Vec<usize> {
    nodes
        .iter()
        .flat_map(|&n| (0..dpn).map(move |d| n * dpn + d))
        .collect()
}

/// The prescribed (node, dof, value) triples of a step, plane models keeping dofs 1-2.
pub fn prescribed_of(model: &Model, step: &Step) -> Vec<(usize, usize, f64)> {
    let dpn = model.dofs_per_node();
    step.prescribed
        .iter()
        .filter(|p| p.dof < dpn)
        .map(|p| (p.node, p.dof, p.value))
        .collect()
}

/// Builds the sparse solver for a model's free dofs: pattern, ordering, symbolic analysis.
/// Returns the solver and the (order, symbolic) times.
///
/// # Errors
/// [`SolveError::Sparse`] if the symbolic analysis fails.
///
/// With nested dissection the equations of `dofs` are renumbered in the elimination order,
/// so the matrix is assembled already permuted and factored in place.
pub fn analyse(
    model: &Model,
    dofs: &mut DofMap,
    options: &Options,
) -> Result<(CholeskySolver, String, f64, f64), SolveError> {
    let t = Instant::now();
    let graph = assembly::node_graph(&model.mesh);
    let nd = match options.ordering {
        OrderingChoice::NestedDissection => true,
        OrderingChoice::Amd => false,
        OrderingChoice::Auto => model.mesh.dim() == 3 && dofs.num_equations() > 3000,
    };
    let (ordering, name) = if nd {
        let node_order = ordering::nested_dissection(&graph);
        dofs.renumber(&assembly::expand_node_ordering(&node_order, dofs));
        (Ordering::Identity, "nested dissection (METIS)".to_string())
    } else {
        (Ordering::Amd, "approximate minimum degree".to_string())
    };
    let pattern = assembly::pattern(&graph, dofs);
    drop(graph);
    let t_order = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let solver =
        CholeskySolver::analyse(pattern, &ordering, options.threads).map_err(SolveError::Sparse)?;
    // The graph, the ordering's and the analysis' work arrays are gone: give their memory
    // back before the factor takes its share.
    crate::memory::release_free_memory();
    Ok((solver, name, t_order, t.elapsed().as_secs_f64()))
}

/// Maps a factorization failure to the node and dof it concerns.
pub fn singular_error(model: &Model, dofs: &DofMap, err: SparseError) -> SolveError {
    match err {
        SparseError::NotPositiveDefinite { equation } => {
            let g = dofs.equations.get(equation).copied().unwrap_or(0);
            SolveError::Singular {
                node: model
                    .mesh
                    .node_labels
                    .get(g / dofs.dpn)
                    .copied()
                    .unwrap_or(0),
                dof: g % dofs.dpn + 1,
            }
        }
        other => SolveError::Sparse(other),
    }
}

/// Solves a linear static step.
///
/// # Errors
/// [`SolveError`]: an inverted element, a material without elastic constants, a free
/// rigid-body motion, a singular stiffness, an invalid load, a load or displacement that is
/// not finite ([`SolveError::NonFinite`]), a model without elements, conjugate gradients
/// that did not converge when asked for explicitly ([`SolveError::IterativeStalled`]).
pub fn solve_static(
    model: &Model,
    step: &Step,
    options: &Options,
) -> Result<StaticSolution, SolveError> {
    solve_static_from(model, step, options, None)
}

/// [`solve_static`], conjugate gradients starting from `start` (the displacements of all
/// dofs: the previous step's, for a sequence of load cases), scaled to minimise the energy
/// norm of the error; the direct solver ignores it.
///
/// # Errors
/// As [`solve_static`].
pub fn solve_static_from(
    model: &Model,
    step: &Step,
    options: &Options,
    start: Option<&[f64]>,
) -> Result<StaticSolution, SolveError> {
    solve_static_reusing(model, step, options, start, &mut None, false)
}

/// [`solve_static_from`] for a sequence of linear steps of one model: conjugate gradients
/// take the stiffness and multigrid hierarchy of `cache` (the previous linear step's) when
/// the prescribed dofs and values are the same, assembling only the right-hand side; with
/// `keep`, this step's are left in `cache` for the next one (otherwise it is emptied, and
/// their memory freed before the results are recovered).
///
/// # Errors
/// As [`solve_static`].
pub fn solve_static_reusing(
    model: &Model,
    step: &Step,
    options: &Options,
    start: Option<&[f64]>,
    cache: &mut Option<LinearCache>,
    keep: bool,
) -> Result<StaticSolution, SolveError> {
    let dpn = model.dofs_per_node();
    check_elements(model)?;
    let prescribed = prescribed_of(model, step);
    let mut dofs = DofMap::new(&model.mesh, dpn, &prescribed);
    let fixed: Vec<usize> = dofs.fixed.iter().map(|&(g, _)| g).collect();
    if let Some(free) = rigid::free_rigid_motion(&model.mesh, dpn, &fixed) {
        return Err(SolveError::RigidBody {
            motions: free.motions.join(", "),
            node: free.node_label,
            part_nodes: free.part_nodes,
        });
    }
    let f_ext = external_forces(model, step)?;
    let mut note = String::new();
    let mut solved = None;
    if uses_iterative(model, dofs.num_equations(), options) {
        let auto = options.solver == SolverChoice::Auto;
        let cg_options = CgOptions {
            tolerance: ITERATIVE_TOLERANCE,
            max_iterations: if auto { AUTO_MAX_ITERATIONS } else { 10_000 },
            ..CgOptions::default()
        };
        let it = iterative::solve(model, &dofs, &f_ext, &cg_options, start, cache, keep)?;
        if it.outcome.converged {
            solved = Some((it.x, it.stats));
        } else if auto {
            *cache = None;
            note = format!(
                "conjugate gradients reached a relative residual of {:.1e} after {} iterations \
                 (target {ITERATIVE_TOLERANCE:.0e}); solved by the direct solver instead",
                it.outcome.residual, it.outcome.iterations
            );
        } else {
            return Err(SolveError::IterativeStalled {
                iterations: it.outcome.iterations,
                residual: it.outcome.residual,
                tolerance: ITERATIVE_TOLERANCE,
            });
        }
    }
    let (x, mut stats) = match solved {
        Some(s) => s,
        None => {
            *cache = None;
            direct::solve(model, &mut dofs, &f_ext, options)?
        }
    };
    stats.note = note;

    let t = Instant::now();
    let u = dofs.expand(&x);
    check_finite(model, step, &f_ext, "the displacement", &u)?;
    let reactions = reactions(model, &dofs, &u, &f_ext)?;
    check_finite(model, step, &f_ext, "the reaction force", &reactions)?;
    check_work(model, step, &f_ext, &reactions, &u)?;
    stats.timings.recover = t.elapsed().as_secs_f64();
    Ok(StaticSolution {
        dpn,
        u,
        reactions,
        stats,
    })
}

/// True when the options send a model with `equations` free dofs to conjugate gradients:
/// always for [`SolverChoice::Cg`]; for [`SolverChoice::Auto`], 3D models of first-order,
/// non-hybrid elements with at least [`Options::iterative_equations`] equations whose
/// small-strain materials are all compressible enough ([`effective_poisson`] at most
/// [`Options::iterative_poisson`]).
pub fn uses_iterative(model: &Model, equations: usize, options: &Options) -> bool {
    match options.solver {
        SolverChoice::Direct => false,
        SolverChoice::Cg => true,
        SolverChoice::Auto => {
            model.mesh.dim() == 3
                && equations >= options.iterative_equations
                && model
                    .mesh
                    .elements
                    .iter()
                    .all(|e| !e.kind.shape.is_quadratic() && e.kind.technique != Technique::Hybrid)
                && model
                    .materials
                    .iter()
                    .filter_map(|m| m.elastic.as_ref())
                    .all(|law| effective_poisson(&law.stiffness()) <= options.iterative_poisson)
        }
    }
}

/// The Poisson's ratio of the isotropic material with the same bulk modulus and mean
/// shear modulus as the stiffness `d` (Voigt notation, engineering shear strains):
/// K = sum of the normal block / 9, G = mean of the shear diagonal,
/// nu = (3K - 2G) / (6K + 2G). Exact for isotropic laws; for anisotropic ones the measure
/// of near-incompressibility the multigrid's convergence follows.
pub fn effective_poisson(d: &Matrix6<f64>) -> f64 {
    let bulk: f64 = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| d[(i, j)])
        .sum::<f64>()
        / 9.0;
    let shear = (d[(3, 3)] + d[(4, 4)] + d[(5, 5)]) / 3.0;
    (3.0 * bulk - 2.0 * shear) / (6.0 * bulk + 2.0 * shear)
}

/// Reaction forces K u - f at the prescribed dofs, from the elements that touch them.
fn reactions(
    model: &Model,
    dofs: &DofMap,
    u: &[f64],
    f_ext: &[f64],
) -> Result<Vec<f64>, SolveError> {
    let dpn = dofs.dpn;
    let touching: Vec<usize> = (0..model.mesh.elements.len())
        .filter(|&e| {
            model.mesh.elements[e]
                .nodes
                .iter()
                .any(|&n| (0..dpn).any(|d| matches!(dofs.dofs[n * dpn + d], Dof::Fixed(_))))
        })
        .collect();
    let parts: Vec<Result<(usize, Vec<f64>), SolveError>> = touching
        .par_iter()
        .map(|&e| {
            let k = element_stiffness(model, e)?;
            let g = assembly_dofs(&model.mesh.elements[e].nodes, dpn);
            let ue: Vec<f64> = g.iter().map(|&i| u[i]).collect();
            let fe = &k * nalgebra::DVector::from_vec(ue);
            Ok((e, fe.as_slice().to_vec()))
        })
        .collect();
    let mut r = vec![0.0; u.len()];
    for p in parts {
        let (e, fe) = p?;
        for (k, g) in assembly_dofs(&model.mesh.elements[e].nodes, dpn)
            .into_iter()
            .enumerate()
        {
            r[g] += fe[k];
        }
    }
    for (g, v) in r.iter_mut().enumerate() {
        if matches!(dofs.dofs[g], Dof::Fixed(_)) {
            *v -= f_ext[g];
        } else {
            *v = 0.0;
        }
    }
    Ok(r)
}

/// Nodal strain and stress (Voigt, 6 components each), averaged over the elements that
/// share each node. Nodes in no element get zeros.
///
/// # Errors
/// [`SolveError`] for a missing material or a non-positive Jacobian.
pub fn nodal_strain_stress(
    model: &Model,
    u: &[f64],
) -> Result<(Vec<[f64; 6]>, Vec<[f64; 6]>), SolveError> {
    let dpn = model.dofs_per_node();
    let nn = model.mesh.num_nodes();
    let per_element: Vec<Result<Vec<([f64; 6], [f64; 6])>, SolveError>> = (0..model
        .mesh
        .elements
        .len())
        .into_par_iter()
        .map(|e| {
            let elem = &model.mesh.elements[e];
            let d = element_material(model, e)?;
            let coords = model.mesh.element_coords(e);
            let ue: Vec<f64> = assembly_dofs(&elem.nodes, dpn)
                .into_iter()
                .map(|g| u[g])
                .collect();
            let mut v =
                el::nodal_strain_stress(elem.kind, &coords, &d, model.sections[e].thickness, &ue)
                    .map_err(|s| element_error(model, e, s))?;
            if elem.kind.analysis == Analysis::PlaneStress {
                // Out-of-plane strain from sigma_33 = 0.
                let s = d.try_inverse().unwrap_or_else(Matrix6::zeros);
                for (eps, sig) in v.iter_mut() {
                    eps[2] = (0..6).map(|k| s[(2, k)] * sig[k]).sum();
                }
            }
            Ok(v)
        })
        .collect();
    let mut strain = vec![[0.0; 6]; nn];
    let mut stress = vec![[0.0; 6]; nn];
    let mut count = vec![0usize; nn];
    for (e, r) in per_element.into_iter().enumerate() {
        for (a, (eps, sig)) in r?.into_iter().enumerate() {
            let n = model.mesh.elements[e].nodes[a];
            for k in 0..6 {
                strain[n][k] += eps[k];
                stress[n][k] += sig[k];
            }
            count[n] += 1;
        }
    }
    for n in 0..nn {
        if count[n] > 0 {
            for k in 0..6 {
                strain[n][k] /= count[n] as f64;
                stress[n][k] /= count[n] as f64;
            }
        }
    }
    Ok((strain, stress))
}

/// Von Mises equivalent stress of a Voigt stress.
pub fn von_mises(s: &[f64; 6]) -> f64 {
    let d = (s[0] - s[1]).powi(2) + (s[1] - s[2]).powi(2) + (s[2] - s[0]).powi(2);
    (0.5 * d + 3.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5])).sqrt()
}
