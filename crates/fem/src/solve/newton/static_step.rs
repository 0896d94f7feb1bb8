//! A static step by Newton-Raphson: Abaqus-style incrementation with cutbacks, the
//! residual of a static increment, and the errors of a failed increment.

use super::*;
use crate::solve::increment::Incrementer;

/// The static residual `f_ext(s) - f_int(u)` (minus the prescribed-increment coupling).
struct StaticResidual<'a> {
    f_ext: &'a [f64],
    eps: f64,
    last_f_int: Vec<f64>,
}

impl Residual for StaticResidual<'_> {
    fn evaluate(
        &mut self,
        sys: &mut System,
        u: &[f64],
        tangent: bool,
        dfix: Option<&[f64]>,
    ) -> Result<(Vec<f64>, f64), Failure> {
        let a = sys.assemble(u, tangent, dfix)?;
        let r: Vec<f64> = sys
            .dofs
            .equations
            .iter()
            .enumerate()
            .map(|(eq, &g)| self.f_ext[g] - a.f_int[g] - a.kfix[eq])
            .collect();
        let q = mean_force(&sys.dofs, &a.f_int, self.eps)
            .max(mean_force(&sys.dofs, self.f_ext, self.eps));
        self.last_f_int = a.f_int;
        Ok((r, q))
    }
}

/// Where a step starts: the displacements and external forces the previous step left
/// (zeros for the first step).
#[derive(Clone, Debug, Default)]
pub struct StepStart {
    pub u: Option<Vec<f64>>,
    pub f_ext: Option<Vec<f64>>,
}

/// Solves a static step with Newton-Raphson on `sys` (built for this step's constraints).
/// `on_increment` sees every converged increment and the displacements after it (e.g. to
/// write results as the step goes).
///
/// # Errors
/// [`SolveError::NotConverged`] or [`SolveError::Inverted`] when an increment fails at the
/// minimum size (or with `DIRECT`), naming the increment and step time;
/// [`SolveError::TooManyIncrements`] when the step needs more than its increment limit,
/// [`SolveError::TimeLimit`] past the deadline, [`SolveError::NonFinite`] when a load or
/// the displacements after an increment are not finite; other [`SolveError`]s for invalid
/// loads or materials.
pub fn solve_static_nonlinear(
    sys: &mut System,
    step: &Step,
    inc: &Incrementation,
    start: &StepStart,
    on_increment: &mut dyn FnMut(&IncrementRecord, &[f64]),
) -> Result<NonlinearSolution, SolveError> {
    let model = sys.model;
    let ndof = sys.dofs.dofs.len();
    let f_step = linear::external_forces(model, step)?;
    let f0 = start.f_ext.clone().unwrap_or_else(|| vec![0.0; ndof]);
    let mut u = start.u.clone().unwrap_or_else(|| vec![0.0; ndof]);
    let u0 = u.clone();
    let prescribed = linear::prescribed_of(model, step);
    let mut target = u0.clone();
    for &(n, d, v) in &prescribed {
        target[n * sys.dofs.dpn + d] = v;
    }
    let controls = step.controls;
    let total = inc.total;
    let mut clock = Incrementer::new(
        total,
        inc.initial.min(total),
        (inc.minimum, inc.maximum),
        inc.direct,
        controls,
    );
    let mut increments: Vec<IncrementRecord> = Vec::new();
    let mut q_hist = (0.0, 0usize);
    let mut f_ext = f0.clone();
    let mut last_f_int = vec![0.0; ndof];
    while clock.running() {
        sys.may_continue(step, increments.len(), clock.t, total)?;
        let (t, dt) = (clock.t, clock.next_size());
        let s1 = (t + dt) / total;
        let f_s: Vec<f64> = f0
            .iter()
            .zip(&f_step)
            .map(|(a, b)| a + s1 * (b - a))
            .collect();
        let mut dfix = vec![0.0; ndof];
        for &(g, _) in &sys.dofs.fixed {
            dfix[g] = u0[g] + s1 * (target[g] - u0[g]) - u[g];
        }
        let mut trial_u = u.clone();
        sys.fraction = s1;
        let mut problem = StaticResidual {
            f_ext: &f_s,
            eps: controls.zero_flux,
            last_f_int: Vec::new(),
        };
        let outcome = newton(sys, &mut problem, &mut trial_u, &dfix, &controls, q_hist);
        let f_int_now = std::mem::take(&mut problem.last_f_int);
        match outcome {
            Ok((mut record, q)) => {
                let what = format!(
                    "the displacement after increment {} (step time {:.6e})",
                    increments.len() + 1,
                    t + dt
                );
                crate::solve::finite::check_finite(model, step, &f_s, &what, &trial_u)?;
                record.cutbacks = clock.accept();
                u = trial_u;
                f_ext = f_s;
                last_f_int = f_int_now;
                record.number = increments.len() + 1;
                record.time = clock.t;
                record.size = dt;
                q_hist = (q_hist.0 + q, q_hist.1 + 1);
                on_increment(&record, &u);
                clock.adapt(record.iterations);
                increments.push(record);
            }
            Err(Failure::Fatal(e)) => return Err(e),
            Err(failure) => clock.cut_back_or_fail(model, &failure, increments.len() + 1)?,
        }
    }
    sys.fraction = 1.0;
    if last_f_int.iter().all(|&v| v == 0.0) && !increments.is_empty() {
        // Only possible when every increment converged without iterations.
        let mut p = StaticResidual {
            f_ext: &f_ext,
            eps: controls.zero_flux,
            last_f_int: Vec::new(),
        };
        p.evaluate(sys, &u, false, None)
            .map_err(|f| failure_error(model, f))?;
        last_f_int = p.last_f_int;
    }
    let mut reactions = vec![0.0; ndof];
    for &(g, _) in &sys.dofs.fixed {
        reactions[g] = last_f_int[g] - f_ext[g];
    }
    Ok(NonlinearSolution {
        dpn: sys.dofs.dpn,
        u,
        reactions,
        f_ext,
        increments,
        equations: sys.dofs.num_equations(),
        nonzeros: sys.pattern.nnz(),
        factor_nonzeros: sys.solver.factor_nnz(),
        ordering: sys.ordering.clone(),
        timings: sys.timings,
        iterative: sys.iterative_record(),
    })
}

pub(crate) fn failure_error(model: &Model, f: Failure) -> SolveError {
    match f {
        Failure::Fatal(e) => e,
        other => SolveError::NotConverged {
            increment: 0,
            time: 0.0,
            size: 0.0,
            minimum: 0.0,
            reason: other.describe(model),
        },
    }
}

/// The error for an increment that failed and may not be cut back further.
pub(crate) fn increment_error(
    model: &Model,
    failure: &Failure,
    increment: usize,
    time: f64,
    size: f64,
    minimum: f64,
    direct: bool,
) -> SolveError {
    let minimum = if direct { size } else { minimum };
    match failure {
        Failure::Inverted { element, det_f } => {
            let el = &model.mesh.elements[*element];
            SolveError::Inverted {
                element: el.label,
                kind: el.kind.name(),
                det_f: *det_f,
                increment,
                time,
                size,
                minimum,
            }
        }
        other => SolveError::NotConverged {
            increment,
            time,
            size,
            minimum,
            reason: other.describe(model),
        },
    }
}
