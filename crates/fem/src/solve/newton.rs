//! Nonlinear static solver: load incrementation with automatic cutback, Newton-Raphson with
//! line search, geometric nonlinearity (`*STEP, NLGEOM`) through the total-Lagrangian
//! elements of [`crate::element::nonlinear`].
//!
//! **Incrementation** follows Abaqus's `*STATIC`: the step fraction advances by `initial`,
//! grows by `Controls::growth` after two consecutive increments that needed at most
//! `Controls::increase_below` iterations (never beyond `maximum`), and is cut back by
//! `Controls::cutback` when an increment fails (divergence, too many iterations, an inverted
//! element, a tangent that is not positive definite). Below `minimum` the step stops with
//! [`SolveError::NotConverged`] or [`SolveError::Inverted`]. `DIRECT` uses fixed increments
//! of `initial` and never cuts back. Prescribed displacements and loads move linearly from
//! their values at the start of the step to the step's values with the step fraction.
//!
//! **Newton.** Each iteration solves `K_T du = r` with `r = f_ext - f_int` on the free dofs;
//! the first iteration of an increment also applies the increment of the prescribed
//! displacements through `-K_fc du_c`. Convergence (see [`Controls`]): the largest residual
//! component `max |r| <= R_n q` and the largest correction `max |du| <= C_n max |Delta u|`,
//! where `q` is the mean magnitude of the nonzero nodal forces (time-averaged over the
//! increments of the step, as Abaqus does) and `Delta u` the displacement change of the
//! increment; when `max |r| <= epsilon q` the residual alone suffices. The divergence check
//! (after `I_0` iterations) fails an increment whose residual grew twice in a row.
//!
//! **Line search.** When the full correction raises the residual's projection on it
//! (`|du . r(u + du)| > 0.5 |du . r(u)|`) or inverts an element, the step length is found
//! by secant/backtracking search (at most 5 residual evaluations, `eta` in [0.05, 1]).
//!
//! The sparsity pattern, ordering and symbolic factorization are computed once per run
//! ([`System::new`]) and reused by every iteration, increment and step.

use std::time::Instant;

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::linear::{self, Options};
use super::rigid;
use super::SolveError;
use crate::assembly::{Dof, DofMap};
use crate::element::nonlinear::{self as nl, NonlinearError, StVenantKirchhoff};
use crate::linalg::{CholeskySolver, SymmetricPattern};
use crate::material::hyperelastic::{Hyperelastic, HyperelasticLaw};
use crate::model::{Controls, Incrementation, Model, Step};

mod iteration;
mod iterative;
mod static_step;
pub(crate) use iteration::{mean_force, newton, Residual};
pub use iterative::{IterativeRecord, SolveLog, REBUILD_RATIO};
pub(crate) use static_step::failure_error;
pub(crate) use static_step::increment_error;
pub use static_step::{solve_static_nonlinear, StepStart};

/// The finite-strain law of an element: its `*HYPERELASTIC` law, or St. Venant-Kirchhoff
/// from its `*ELASTIC` constants (rotated to the element's orientation).
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // built per element evaluation, never stored
pub enum ElementLaw<'a> {
    Hyperelastic(&'a HyperelasticLaw),
    StVenantKirchhoff(StVenantKirchhoff),
}

impl ElementLaw<'_> {
    /// The law as a trait object.
    pub fn law(&self) -> &dyn Hyperelastic {
        match self {
            ElementLaw::Hyperelastic(l) => *l,
            ElementLaw::StVenantKirchhoff(l) => l,
        }
    }
}

/// The finite-strain law of element `e`.
///
/// # Errors
/// [`SolveError::NoElastic`] when the material has neither `*HYPERELASTIC` nor `*ELASTIC`.
pub fn element_law(model: &Model, e: usize) -> Result<ElementLaw<'_>, SolveError> {
    let mat = model.material_of(e);
    match &mat.hyperelastic {
        Some(h) => Ok(ElementLaw::Hyperelastic(h)),
        None => Ok(ElementLaw::StVenantKirchhoff(StVenantKirchhoff::new(
            linear::element_material(model, e)?,
        ))),
    }
}

/// One converged increment.
#[derive(Clone, Debug, PartialEq)]
pub struct IncrementRecord {
    /// 1-based, over the step.
    pub number: usize,
    /// Step time (static: the step fraction times the step's total) at the end.
    pub time: f64,
    /// Size of the increment (same unit as `time`).
    pub size: f64,
    /// Newton iterations (linear solves).
    pub iterations: usize,
    /// Failed attempts cut back before this increment converged.
    pub cutbacks: usize,
    /// Iterations whose tangent was indefinite (factored as L D L^T instead of Cholesky).
    pub indefinite: usize,
    /// `max |r| / q` after each iteration.
    pub residuals: Vec<f64>,
    /// `max |du| / max |Delta u|` of each iteration.
    pub corrections: Vec<f64>,
}

/// Wall time by phase, seconds, summed over a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NonlinearTimings {
    pub order: f64,
    pub symbolic: f64,
    pub assemble: f64,
    pub factor: f64,
    pub solve: f64,
}

/// The result of a nonlinear static step. Vectors are indexed by global dof.
#[derive(Clone, Debug)]
pub struct NonlinearSolution {
    pub dpn: usize,
    pub u: Vec<f64>,
    /// Reaction forces `f_int - f_ext` at prescribed dofs (zero elsewhere).
    pub reactions: Vec<f64>,
    /// External forces at the end of the step (full dof vector).
    pub f_ext: Vec<f64>,
    pub increments: Vec<IncrementRecord>,
    pub equations: usize,
    pub nonzeros: usize,
    pub factor_nonzeros: usize,
    pub ordering: String,
    pub timings: NonlinearTimings,
    /// The iterative solves (`None` when every solve was direct by choice).
    pub iterative: Option<IterativeRecord>,
}

/// Why an increment attempt failed (internal; becomes a cutback or an error).
#[derive(Clone, Debug)]
pub(crate) enum Failure {
    Inverted { element: usize, det_f: f64 },
    Diverged,
    TooManyIterations(usize),
    NotPositiveDefinite,
    Fatal(SolveError),
}

impl Failure {
    pub(crate) fn describe(&self, model: &Model) -> String {
        match self {
            Failure::Inverted { element, det_f } => format!(
                "element {} inverted (det F = {det_f:.3e})",
                model.mesh.elements[*element].label
            ),
            Failure::Diverged => "the Newton iterations diverged".into(),
            Failure::TooManyIterations(n) => format!("no convergence in {n} iterations"),
            Failure::NotPositiveDefinite => {
                "the tangent stiffness is singular (a mechanism or an instability)".into()
            }
            Failure::Fatal(e) => e.to_string(),
        }
    }
}

/// The assembled state at one displacement.
pub(crate) struct Assembled {
    /// Internal forces, full dof vector.
    pub f_int: Vec<f64>,
    /// `K_fc du_c` on the free equations (the coupling to prescribed increments).
    pub kfix: Vec<f64>,
}

/// Everything reused across iterations, increments and steps: the dof numbering (one set of
/// prescribed dofs), the symbolic factorization and the element laws.
pub struct System<'m> {
    pub model: &'m Model,
    pub dofs: DofMap,
    pub(crate) solver: CholeskySolver,
    pub(crate) pattern: SymmetricPattern,
    pub(crate) values: Vec<f64>,
    /// Conjugate gradients instead of the factorization ([`linear::uses_iterative`]).
    pub(crate) cg: Option<iterative::NewtonCg>,
    pub nlgeom: bool,
    pub ordering: String,
    pub timings: NonlinearTimings,
    /// Replaces each step's `max_increments` when `Some` (from [`Options::max_increments`]).
    pub max_increments: Option<usize>,
    /// Wall-clock deadline (from [`Options::deadline`]).
    pub deadline: Option<Instant>,
    /// Frictionless contact planes on nodes ([`crate::contact`]), part of the internal
    /// forces and the tangent like an element.
    pub(crate) planes: Vec<MovingPlane>,
    /// The load fraction of the state assembled (where the planes are), 1 outside a
    /// static step.
    pub(crate) fraction: f64,
    /// The planes stay where they are at the end of the step whatever the fraction (a
    /// solve that starts from the step's end).
    pub(crate) planes_at_end: bool,
}

/// A node held outside a plane that moves with the load: at load fraction `s` the plane
/// passes through `point - (1 - s) shift` with unit `normal`. Its normal force is
/// `p = lambda - penalty g >= 0`, `g` the node's distance from the plane (negative
/// inside); nothing acts when `p <= 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MovingPlane {
    pub node: usize,
    pub point: [f64; 3],
    pub normal: [f64; 3],
    pub shift: [f64; 3],
    pub penalty: f64,
    pub lambda: f64,
}

impl System<'_> {
    /// Refuses to start another increment of `step` when its increment limit or the
    /// deadline is reached; `done` increments brought the step to `time` of `total`.
    ///
    /// # Errors
    /// [`SolveError::TooManyIncrements`] or [`SolveError::TimeLimit`].
    pub(crate) fn may_continue(
        &self,
        step: &Step,
        done: usize,
        time: f64,
        total: f64,
    ) -> Result<(), SolveError> {
        if let Some(limit) = self.max_increments.or(step.max_increments) {
            if done >= limit {
                return Err(SolveError::TooManyIncrements {
                    step: step.name.clone(),
                    limit,
                    time,
                    total,
                });
            }
        }
        if self.deadline.is_some_and(|d| Instant::now() >= d) {
            return Err(SolveError::TimeLimit {
                step: step.name.clone(),
                increments: done,
                time,
                total,
            });
        }
        Ok(())
    }
}

const BATCH: usize = 2048;

impl<'m> System<'m> {
    /// Numbers the dofs (the prescribed dofs of `step`), checks the elements and rigid-body
    /// supports, and analyses the sparsity pattern once.
    ///
    /// # Errors
    /// [`SolveError`] for an invalid element, a free rigid-body motion or a failed symbolic
    /// analysis.
    pub fn new(
        model: &'m Model,
        step: &Step,
        nlgeom: bool,
        options: &Options,
    ) -> Result<Self, SolveError> {
        linear::check_elements(model)?;
        let dpn = model.dofs_per_node();
        let prescribed = linear::prescribed_of(model, step);
        let mut dofs = DofMap::new(&model.mesh, dpn, &prescribed);
        let fixed: Vec<usize> = dofs.fixed.iter().map(|&(g, _)| g).collect();
        if let Some(free) = rigid::free_rigid_motion(&model.mesh, dpn, &fixed) {
            return Err(SolveError::RigidBody {
                motions: free.motions.join(", "),
                node: free.node_label,
                part_nodes: free.part_nodes,
            });
        }
        let (solver, ordering, t_order, t_symbolic) = linear::analyse(model, &mut dofs, options)?;
        let pattern = solver.pattern().clone();
        let values = vec![0.0; pattern.nnz()];
        let cg = linear::uses_iterative(model, dofs.num_equations(), options).then(|| {
            let (blocks, null, modes) = linear::rigid_body_modes(model, &dofs);
            iterative::NewtonCg::new(blocks, null, modes)
        });
        Ok(System {
            model,
            dofs,
            solver,
            pattern,
            values,
            cg,
            nlgeom,
            ordering,
            timings: NonlinearTimings {
                order: t_order,
                symbolic: t_symbolic,
                ..NonlinearTimings::default()
            },
            max_increments: options.max_increments,
            deadline: options.deadline,
            planes: Vec::new(),
            fraction: 1.0,
            planes_at_end: false,
        })
    }

    /// True when `step` prescribes exactly the dofs this system was numbered for.
    pub fn same_constraints(&self, step: &Step) -> bool {
        let dpn = self.dofs.dpn;
        let mut mine: Vec<usize> = self.dofs.fixed.iter().map(|&(g, _)| g).collect();
        let mut theirs: Vec<usize> = linear::prescribed_of(self.model, step)
            .iter()
            .map(|&(n, d, _)| n * dpn + d)
            .filter(|&g| !matches!(self.dofs.dofs[g], Dof::Unused))
            .collect();
        mine.sort_unstable();
        theirs.sort_unstable();
        theirs.dedup();
        mine == theirs
    }

    fn element_error(&self, e: usize, err: NonlinearError) -> Failure {
        match err {
            NonlinearError::Inverted { det_f, .. } => Failure::Inverted { element: e, det_f },
            other => {
                let el = &self.model.mesh.elements[e];
                Failure::Fatal(SolveError::Nonlinear {
                    element: el.label,
                    kind: el.kind.name(),
                    source: other,
                })
            }
        }
    }

    /// Element internal force and (optionally) tangent at the full displacement `u`.
    pub(crate) fn element(
        &self,
        e: usize,
        u: &[f64],
        tangent: bool,
    ) -> Result<(Vec<f64>, Option<DMatrix<f64>>), Failure> {
        let model = self.model;
        let el = &model.mesh.elements[e];
        let gd = self.dofs.element_dofs(&el.nodes);
        let ue: Vec<f64> = gd.iter().map(|&g| u[g]).collect();
        if self.nlgeom {
            let law = element_law(model, e).map_err(Failure::Fatal)?;
            let coords = model.mesh.element_coords(e);
            let r = nl::response(
                el.kind,
                &coords,
                model.sections[e].thickness,
                law.law(),
                &ue,
                tangent,
            )
            .map_err(|err| self.element_error(e, err))?;
            Ok((r.force.as_slice().to_vec(), r.tangent))
        } else {
            let k = linear::element_stiffness(model, e).map_err(Failure::Fatal)?;
            let f = &k * DVector::from_vec(ue);
            Ok((f.as_slice().to_vec(), tangent.then_some(k)))
        }
    }

    /// The element tangent at zero displacement (the small-strain stiffness).
    pub(crate) fn initial_stiffness(&self, e: usize) -> Result<DMatrix<f64>, Failure> {
        let u = vec![0.0; self.dofs.dofs.len()];
        self.element(e, &u, true)
            .map(|(_, k)| k.unwrap_or_else(|| DMatrix::zeros(0, 0)))
    }

    /// Assembles the internal forces at `u` (full dof vector) and, when `tangent`, the
    /// free-free tangent into `self.values`; `dfix` (full vector, or `None`) is an increment
    /// of the prescribed dofs whose coupling `K_fc dfix` is returned on the free equations.
    pub(crate) fn assemble(
        &mut self,
        u: &[f64],
        tangent: bool,
        dfix: Option<&[f64]>,
    ) -> Result<Assembled, Failure> {
        let t = Instant::now();
        let ne = self.model.mesh.elements.len();
        let mut f_int = vec![0.0; self.dofs.dofs.len()];
        let mut kfix = vec![0.0; self.dofs.num_equations()];
        let mut values = std::mem::take(&mut self.values);
        if tangent {
            values.iter_mut().for_each(|v| *v = 0.0);
        }
        let mut start = 0;
        let mut result = Ok(());
        while start < ne && result.is_ok() {
            let end = (start + BATCH).min(ne);
            let parts: Vec<Result<(Vec<f64>, Option<DMatrix<f64>>), Failure>> = (start..end)
                .into_par_iter()
                .map(|e| self.element(e, u, tangent))
                .collect();
            for (offset, part) in parts.into_iter().enumerate() {
                let (fe, ke) = match part {
                    Ok(p) => p,
                    Err(f) => {
                        result = Err(f);
                        break;
                    }
                };
                let e = start + offset;
                let gd = self.dofs.element_dofs(&self.model.mesh.elements[e].nodes);
                for (a, &g) in gd.iter().enumerate() {
                    f_int[g] += fe[a];
                }
                if let Some(k) = ke {
                    self.scatter(&gd, &k, dfix, &mut values, &mut kfix);
                }
            }
            start = end;
        }
        if result.is_ok() {
            self.add_planes(u, tangent, dfix, &mut f_int, &mut values, &mut kfix);
        }
        self.values = values;
        self.timings.assemble += t.elapsed().as_secs_f64();
        result.map(|_| Assembled { f_int, kfix })
    }

    /// The contact planes' forces (into `f_int`) and, when `tangent`, their stiffness
    /// `penalty n n^T` where they push.
    fn add_planes(
        &self,
        u: &[f64],
        tangent: bool,
        dfix: Option<&[f64]>,
        f_int: &mut [f64],
        values: &mut [f64],
        kfix: &mut [f64],
    ) {
        let coords = &self.model.mesh.coords;
        let back = if self.planes_at_end {
            0.0
        } else {
            1.0 - self.fraction
        };
        for pl in &self.planes {
            let a = pl.node;
            let g: f64 = (0..3)
                .map(|k| {
                    pl.normal[k] * (coords[a][k] + u[3 * a + k] - pl.point[k] + back * pl.shift[k])
                })
                .sum();
            let p = pl.lambda - pl.penalty * g;
            if p <= 0.0 {
                continue;
            }
            for k in 0..3 {
                f_int[3 * a + k] -= p * pl.normal[k];
            }
            if tangent {
                let k = DMatrix::from_fn(3, 3, |i, j| pl.penalty * pl.normal[i] * pl.normal[j]);
                let gd = self.dofs.element_dofs(&[a]);
                self.scatter(&gd, &k, dfix, values, kfix);
            }
        }
    }

    fn scatter(
        &self,
        gd: &[usize],
        k: &DMatrix<f64>,
        dfix: Option<&[f64]>,
        values: &mut [f64],
        kfix: &mut [f64],
    ) {
        for (q, &gq) in gd.iter().enumerate() {
            match self.dofs.dofs[gq] {
                Dof::Free(col) => {
                    for (p, &gp) in gd.iter().enumerate() {
                        if let Dof::Free(row) = self.dofs.dofs[gp] {
                            if row <= col {
                                if let Some(pos) = self.pattern.position(row, col) {
                                    values[pos] += k[(p, q)];
                                }
                            }
                        }
                    }
                }
                Dof::Fixed(_) => {
                    let d = dfix.map_or(0.0, |d| d[gq]);
                    if d != 0.0 {
                        for (p, &gp) in gd.iter().enumerate() {
                            if let Dof::Free(row) = self.dofs.dofs[gp] {
                                kfix[row] += k[(p, q)] * d;
                            }
                        }
                    }
                }
                Dof::Unused => {}
            }
        }
    }

    /// Assembles a constant element matrix (mass, damping) over the free-free pattern.
    pub(crate) fn assemble_matrix(
        &self,
        element: impl Fn(usize) -> Result<DMatrix<f64>, Failure> + Sync,
    ) -> Result<Vec<f64>, Failure> {
        let mut values = vec![0.0; self.pattern.nnz()];
        let mut dummy = vec![0.0; self.dofs.num_equations()];
        let mats: Vec<Result<DMatrix<f64>, Failure>> = (0..self.model.mesh.elements.len())
            .into_par_iter()
            .map(&element)
            .collect();
        for (e, m) in mats.into_iter().enumerate() {
            let m = m?;
            let gd = self.dofs.element_dofs(&self.model.mesh.elements[e].nodes);
            self.scatter(&gd, &m, None, &mut values, &mut dummy);
        }
        Ok(values)
    }

    /// Free-equation values of a full dof vector.
    pub(crate) fn free(&self, full: &[f64]) -> Vec<f64> {
        self.dofs.equations.iter().map(|&g| full[g]).collect()
    }
}
