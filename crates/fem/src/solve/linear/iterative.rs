//! The iterative linear static solve: the free-free stiffness in natural node order,
//! conjugate gradients preconditioned by smoothed-aggregation multigrid whose near-null
//! space is the rigid-body motions of the mesh.

use std::time::Instant;

use super::{element_stiffness, singular_error, Stats, Timings};
use crate::assembly::{self, DofMap};
use crate::linalg::csr::dot;
use crate::linalg::{
    cg, Amg, AmgOptions, BlockSymmetric, CgOptions, CgOutcome, CsrMatrix, LinearOperator,
    SymmetricCsr,
};
use crate::model::Model;
use crate::solve::SolveError;

/// The solution of the free equations and how it was reached.
pub(super) struct Iterative {
    pub x: Vec<f64>,
    pub outcome: CgOutcome,
    pub stats: Stats,
}

/// The consecutive equations of each node (`blocks`) and the rigid-body motions at every
/// equation, `modes` per equation row by row: translations, then rotations about axes
/// through the centroid of the nodes, in units of the model's extent.
pub fn rigid_body_modes(model: &Model, dofs: &DofMap) -> (Vec<usize>, Vec<f64>, usize) {
    let dpn = dofs.dpn;
    let coords = &model.mesh.coords;
    let nn = coords.len().max(1) as f64;
    let mut centre = [0.0; 3];
    for c in coords {
        for k in 0..3 {
            centre[k] += c[k] / nn;
        }
    }
    let extent = coords
        .iter()
        .map(|c| (0..3).map(|k| (c[k] - centre[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let modes = match dpn {
        3 => 6,
        2 => 3,
        other => other,
    };
    let mut blocks = Vec::new();
    let mut null = Vec::with_capacity(dofs.num_equations() * modes);
    let mut previous = usize::MAX;
    for (eq, &g) in dofs.equations.iter().enumerate() {
        let (node, d) = (g / dpn, g % dpn);
        if node != previous {
            blocks.push(eq);
            previous = node;
        }
        let x: Vec<f64> = (0..3)
            .map(|k| (coords[node][k] - centre[k]) / extent)
            .collect();
        let mut row = vec![0.0; modes];
        if d < modes {
            row[d] = 1.0;
        }
        match dpn {
            3 => {
                // Rotations about x, y, z: (0, -z, y), (z, 0, -x), (-y, x, 0).
                let rot = [[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]];
                for (m, r) in rot.iter().enumerate() {
                    row[3 + m] = r[d];
                }
            }
            2 => row[2] = [-x[1], x[0]][d],
            _ => {}
        }
        null.extend_from_slice(&row);
    }
    blocks.push(dofs.num_equations());
    (blocks, null, modes)
}

/// The free dofs of `u` times s = x . b / x . A x (the multiple of them closest to the
/// solution in the energy norm; zero when they are zero).
fn scaled_start(a: &impl LinearOperator, b: &[f64], dofs: &DofMap, u: &[f64]) -> Vec<f64> {
    let n = b.len();
    if u.len() != dofs.dofs.len() {
        return vec![0.0; n];
    }
    let mut x: Vec<f64> = dofs.equations.iter().map(|&g| u[g]).collect();
    let mut ax = vec![0.0; n];
    a.mul_into(&x, &mut ax);
    let xax = dot(&x, &ax);
    let s = if xax > 0.0 { dot(&x, b) / xax } else { 0.0 };
    x.iter_mut().for_each(|v| *v *= s);
    x
}

/// The free-free stiffness as the iterations stream it: its upper triangle alone,
/// multiplied symmetrically, is half the memory and half the traffic (kept in full for a
/// matrix of large bandwidth, where the symmetric product would not pay); in 3 x 3 node
/// blocks, where every node has three free dofs, one index per block instead of per
/// entry.
enum Stiffness {
    Blocks(BlockSymmetric<f64>),
    Upper(SymmetricCsr),
    Full(CsrMatrix),
}

impl Stiffness {
    fn new(a: CsrMatrix) -> Self {
        let s = if let Some(b) = BlockSymmetric::<f64>::from_full(&a) {
            Stiffness::Blocks(b)
        } else if let Some(u) = SymmetricCsr::from_full(&a) {
            Stiffness::Upper(u)
        } else {
            return Stiffness::Full(a);
        };
        drop(a);
        crate::memory::release_free_memory();
        s
    }
}

/// The stiffness and multigrid hierarchy of an iterative linear solve, kept for the next
/// linear step of the same model with the same prescribed dofs and values (load cases
/// that differ in their loads alone), whose solve then assembles only its right-hand side.
pub struct LinearCache {
    fixed: Vec<(usize, f64)>,
    equations: Vec<usize>,
    stiffness: Stiffness,
    amg: Amg,
    /// The right-hand side less the external forces on the free dofs: the share of the
    /// prescribed displacements.
    prescribed_rhs: Vec<f64>,
    nonzeros: usize,
    levels: usize,
    complexity: f64,
    /// Hierarchies built over the steps so far.
    builds: usize,
}

impl LinearCache {
    /// Hierarchies built over the linear steps so far (1 when every step reused the
    /// first step's).
    pub fn builds(&self) -> usize {
        self.builds
    }
}

/// Assembles the free-free stiffness, builds the hierarchy and runs conjugate gradients
/// from `start` (the displacements of all dofs, e.g. the previous step's), scaled to
/// minimise the energy norm of the error, or from zero. The stiffness and hierarchy of
/// `cache` are used instead when its prescribed dofs and values are those of `dofs`; with
/// `keep`, this solve's are left in `cache` for the next step (otherwise it is emptied).
///
/// # Errors
/// [`SolveError`] from the element stiffnesses, or a singular coarsest level.
pub(super) fn solve(
    model: &Model,
    dofs: &DofMap,
    f_ext: &[f64],
    cg_options: &CgOptions,
    start: Option<&[f64]>,
    cache: &mut Option<LinearCache>,
    keep: bool,
) -> Result<Iterative, SolveError> {
    let t = Instant::now();
    let n = dofs.num_equations();
    let f_free: Vec<f64> = dofs.equations.iter().map(|&g| f_ext[g]).collect();
    let reusable = cache
        .as_ref()
        .is_some_and(|c| c.fixed == dofs.fixed && c.equations == dofs.equations);
    let previous_builds = cache.as_ref().map_or(0, |c| c.builds);
    let (state, reused, rhs, t_assemble, t_setup) = if reusable {
        let state = cache.take().expect("a reusable cache");
        let rhs: Vec<f64> = f_free
            .iter()
            .zip(&state.prescribed_rhs)
            .map(|(f, p)| f + p)
            .collect();
        (state, true, rhs, t.elapsed().as_secs_f64(), 0.0)
    } else {
        *cache = None;
        let graph = assembly::node_graph(&model.mesh);
        let pattern = assembly::pattern(&graph, dofs);
        drop(graph);
        let mut values = vec![0.0; pattern.nnz()];
        let mut rhs = f_free.clone();
        assembly::assemble(&model.mesh, dofs, &pattern, &mut values, &mut rhs, |e| {
            element_stiffness(model, e).map(|k| (k, None))
        })?;
        let nonzeros = pattern.nnz();
        let a = CsrMatrix::from_symmetric(&pattern, &values);
        drop((pattern, values));
        crate::memory::release_free_memory();
        let t_assemble = t.elapsed().as_secs_f64();

        let t = Instant::now();
        let (blocks, null, modes) = rigid_body_modes(model, dofs);
        let amg = Amg::new(&a, blocks, null, modes, &AmgOptions::default())
            .map_err(|e| singular_error(model, dofs, e))?;
        let t_setup = t.elapsed().as_secs_f64();
        let prescribed_rhs = if keep {
            rhs.iter().zip(&f_free).map(|(r, f)| r - f).collect()
        } else {
            Vec::new()
        };
        let state = LinearCache {
            fixed: if keep { dofs.fixed.clone() } else { Vec::new() },
            equations: if keep {
                dofs.equations.clone()
            } else {
                Vec::new()
            },
            stiffness: Stiffness::new(a),
            levels: amg.sizes().len(),
            complexity: amg.operator_complexity(),
            amg,
            prescribed_rhs,
            nonzeros,
            builds: previous_builds + 1,
        };
        (state, false, rhs, t_assemble, t_setup)
    };
    drop(f_free);

    let t = Instant::now();
    let amg = &state.amg;
    let (x, outcome) = match &state.stiffness {
        Stiffness::Blocks(a) => cg_from(a, amg, &rhs, dofs, start, cg_options),
        Stiffness::Upper(a) => cg_from(a, amg, &rhs, dofs, start, cg_options),
        Stiffness::Full(a) => cg_from(a, amg, &rhs, dofs, start, cg_options),
    };
    let t_solve = t.elapsed().as_secs_f64();
    let preconditioner = format!(
        "smoothed-aggregation AMG, {} levels, operator complexity {:.2}{}",
        state.levels,
        state.complexity,
        if reused {
            ", the previous linear step's hierarchy"
        } else {
            ""
        }
    );
    let nonzeros = state.nonzeros;
    if keep {
        *cache = Some(state);
    } else {
        drop(state);
    }
    Ok(Iterative {
        x,
        outcome,
        stats: Stats {
            equations: n,
            nonzeros,
            ordering: "natural (node order)".into(),
            precision: "double".into(),
            solver: "cg".into(),
            preconditioner,
            iterations: outcome.iterations,
            residual: outcome.residual,
            hierarchy_reused: reused,
            timings: Timings {
                assemble: t_assemble,
                precondition: t_setup,
                solve: t_solve,
                ..Timings::default()
            },
            ..Stats::default()
        },
    })
}

/// Conjugate gradients on `a` preconditioned by one V-cycle of `amg` (smoothing with `a`)
/// from the scaled `start`, or from zero.
fn cg_from(
    a: &impl LinearOperator,
    amg: &Amg,
    rhs: &[f64],
    dofs: &DofMap,
    start: Option<&[f64]>,
    cg_options: &CgOptions,
) -> (Vec<f64>, CgOutcome) {
    let mut x = start.map_or_else(|| vec![0.0; rhs.len()], |u| scaled_start(a, rhs, dofs, u));
    let outcome = cg::solve(a, rhs, &mut x, |r, z| amg.apply(a, r, z), cg_options);
    (x, outcome)
}
