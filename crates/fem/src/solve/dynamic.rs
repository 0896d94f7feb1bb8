//! Implicit dynamics with the HHT-alpha method, as CalculiX does it (`*DYNAMIC`), linear or
//! with large deformation.
//!
//! With `alpha` in [-1/3, 0], `beta = (1 - alpha)^2 / 4`, `gamma = 1/2 - alpha`, the
//! equation of motion at `t_{n+1}` is
//!
//! ```text
//! M a_{n+1} + (1 + alpha) (C v_{n+1} + f_int(u_{n+1})) - alpha (C v_n + f_int(u_n)) = f_ext
//! u_{n+1} = u_n + dt v_n + dt^2 ((1/2 - beta) a_n + beta a_{n+1})
//! v_{n+1} = v_n + dt ((1 - gamma) a_n + gamma a_{n+1})
//! ```
//!
//! solved for `u_{n+1}` by Newton-Raphson with the effective matrix
//! `M / (beta dt^2) + (1 + alpha) (gamma / (beta dt) C + K_T)`. `alpha = 0` is the
//! trapezoidal rule (energy-conserving for linear undamped systems); negative `alpha` damps
//! high frequencies.
//!
//! As in CalculiX, loads of a dynamic step act at full value from its start (step
//! amplitude), prescribed displacements take their values at the start too, and the
//! initial acceleration solves
//! `(M + beta (1 + alpha) (dt/10)^2 K) a_0 = f_ext - f_int(u_0) - C v_0`. Rayleigh damping `C = alpha_R M + beta_R K_0` (per material, `*DAMPING`) uses
//! the small-strain stiffness `K_0`. Inertia of prescribed dofs is not coupled to the free
//! ones (their accelerations are taken as zero).

use super::increment::Incrementer;
use super::linear;
use super::newton::{mean_force, newton, Failure, IncrementRecord, Residual, StepStart, System};
use super::SolveError;
use crate::element::mass::{mass, MassKind};
use crate::model::{Dynamic, Model, Step};

/// One converged time increment with its energies.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicRecord {
    pub increment: IncrementRecord,
    /// `v . M v / 2` on the free dofs.
    pub kinetic: f64,
    /// Internal (strain) energy, accumulated by the trapezoidal rule from the step start.
    pub internal: f64,
    /// Work of the external forces since the step start (trapezoidal rule).
    pub external_work: f64,
}

/// The state at the end of an increment (full dof vectors).
#[derive(Clone, Debug)]
pub struct DynamicState {
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
}

/// The result of a dynamic step.
#[derive(Clone, Debug)]
pub struct DynamicSolution {
    pub dpn: usize,
    pub state: DynamicState,
    pub f_ext: Vec<f64>,
    /// Reaction forces at the prescribed dofs at the end of the step (`f_int - f_ext`,
    /// without inertia).
    pub reactions: Vec<f64>,
    pub increments: Vec<DynamicRecord>,
}

struct Hht<'a> {
    m: &'a [f64],
    c: Option<&'a [f64]>,
    f_ext: &'a [f64],
    alpha: f64,
    beta: f64,
    gamma: f64,
    dt: f64,
    u_n: &'a [f64],
    v_n: &'a [f64],
    a_n: &'a [f64],
    /// `C v_n + f_int(u_n)` on the free equations.
    old: &'a [f64],
    eps: f64,
    last: Option<(Vec<f64>, Vec<f64>, Vec<f64>)>,
}

impl Hht<'_> {
    /// Acceleration and velocity (free equations) at `u`.
    fn kinematics(&self, sys: &System, u: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (b, g, dt) = (self.beta, self.gamma, self.dt);
        let mut a = Vec::with_capacity(sys.dofs.num_equations());
        let mut v = Vec::with_capacity(sys.dofs.num_equations());
        for (eq, &gd) in sys.dofs.equations.iter().enumerate() {
            let ai = (u[gd] - self.u_n[gd] - dt * self.v_n[gd]) / (b * dt * dt)
                - (0.5 / b - 1.0) * self.a_n[gd];
            let _ = eq;
            v.push(self.v_n[gd] + dt * ((1.0 - g) * self.a_n[gd] + g * ai));
            a.push(ai);
        }
        (a, v)
    }
}

impl Residual for Hht<'_> {
    fn evaluate(
        &mut self,
        sys: &mut System,
        u: &[f64],
        tangent: bool,
        dfix: Option<&[f64]>,
    ) -> Result<(Vec<f64>, f64), Failure> {
        let asm = sys.assemble(u, tangent, dfix)?;
        let (a, v) = self.kinematics(sys, u);
        let ma = sys.pattern.mul(self.m, &a);
        let cv = self.c.map(|c| sys.pattern.mul(c, &v));
        let k1 = 1.0 + self.alpha;
        let mut r = Vec::with_capacity(a.len());
        for (eq, &g) in sys.dofs.equations.iter().enumerate() {
            let damp = cv.as_ref().map_or(0.0, |c| c[eq]);
            r.push(
                self.f_ext[g] - ma[eq] - k1 * (damp + asm.f_int[g]) + self.alpha * self.old[eq]
                    - asm.kfix[eq],
            );
        }
        if tangent {
            let cm = 1.0 / (self.beta * self.dt * self.dt);
            let cc = k1 * self.gamma / (self.beta * self.dt);
            for (i, val) in sys.values.iter_mut().enumerate() {
                *val = k1 * *val + cm * self.m[i] + self.c.map_or(0.0, |c| cc * c[i]);
            }
        }
        let mut ma_full = vec![0.0; u.len()];
        for (eq, &g) in sys.dofs.equations.iter().enumerate() {
            ma_full[g] = ma[eq];
        }
        let q = mean_force(&sys.dofs, &asm.f_int, self.eps)
            .max(mean_force(&sys.dofs, self.f_ext, self.eps))
            .max(mean_force(&sys.dofs, &ma_full, self.eps));
        let dampv = cv.unwrap_or_else(|| vec![0.0; a.len()]);
        self.last = Some((asm.f_int, a, dampv));
        let _ = v;
        Ok((r, q))
    }
}

/// Solves a `*DYNAMIC` step from `start` (displacements, and velocities `v0`, zero when
/// `None`), with consistent or lumped mass. `on_increment` sees every converged increment.
///
/// # Errors
/// [`SolveError::NoDensity`] for an element without density; [`SolveError::NotConverged`] /
/// [`SolveError::Inverted`] when the time increment collapses below its minimum (or fails
/// with `DIRECT`); [`SolveError::TooManyIncrements`] when the step needs more than its
/// increment limit, [`SolveError::TimeLimit`] past the deadline, [`SolveError::NonFinite`]
/// when the state after an increment is not finite; other [`SolveError`]s for invalid loads
/// or materials.
#[allow(clippy::too_many_arguments)]
pub fn solve_dynamic(
    sys: &mut System,
    step: &Step,
    dynamic: &Dynamic,
    start: &StepStart,
    v0: Option<&[f64]>,
    mass_kind: MassKind,
    on_increment: &mut dyn FnMut(&DynamicRecord, &DynamicState),
) -> Result<DynamicSolution, SolveError> {
    let model: &Model = sys.model;
    let ndof = sys.dofs.dofs.len();
    let fatal = |f: Failure| at_start(f, model, dynamic);
    // Mass and damping, once.
    let (m, c) = mass_and_damping(sys, mass_kind).map_err(fatal)?;

    let alpha = dynamic.alpha;
    let beta = (1.0 - alpha).powi(2) / 4.0;
    let gamma = 0.5 - alpha;
    let f_ext = linear::external_forces(model, step)?;
    let (mut u, mut v) = start_state(sys, step, start, v0);

    // Initial acceleration.
    let (mut a, asm) = initial_acceleration(
        sys,
        &m,
        c.as_deref(),
        &f_ext,
        &u,
        &v,
        dt0_scale(dynamic, alpha, beta),
    )
    .map_err(fatal)?;
    let mut f_int_n = asm.f_int;

    let controls = step.controls;
    let total = dynamic.total;
    let dt0 = dynamic.initial.min(dynamic.total);
    let mut clock = Incrementer::new(
        total,
        dt0,
        (dynamic.minimum, dynamic.maximum),
        dynamic.direct,
        controls,
    );
    let mut increments: Vec<DynamicRecord> = Vec::new();
    let mut q_hist = (0.0, 0usize);
    let (mut internal, mut work) = (0.0, 0.0);
    let zero = vec![0.0; ndof];
    while clock.running() {
        sys.may_continue(step, increments.len(), clock.t, total)?;
        let (t, dt) = (clock.t, clock.next_size());
        let old = old_forces(sys, c.as_deref(), &v, &f_int_n);
        let mut problem = Hht {
            m: &m,
            c: c.as_deref(),
            f_ext: &f_ext,
            alpha,
            beta,
            gamma,
            dt,
            u_n: &u,
            v_n: &v,
            a_n: &a,
            old: &old,
            eps: controls.zero_flux,
            last: None,
        };
        let mut trial = u.clone();
        match newton(sys, &mut problem, &mut trial, &zero, &controls, q_hist) {
            Ok((mut record, q)) => {
                let (an, vn) = problem.kinematics(sys, &trial);
                let f_int_new = match problem.last.take() {
                    Some((f, _, _)) => f,
                    None => sys.assemble(&trial, false, None).map_err(fatal)?.f_int,
                };
                let (a_new, v_new) = (on_all_dofs(sys, &an), on_all_dofs(sys, &vn));
                let state: [&[f64]; 3] = [&trial, &v_new, &a_new];
                check_state(model, step, &f_ext, increments.len() + 1, t + dt, state)?;
                for g in 0..ndof {
                    let du = trial[g] - u[g];
                    internal += 0.5 * (f_int_n[g] + f_int_new[g]) * du;
                    work += f_ext[g] * du;
                }
                let mv = sys.pattern.mul(&m, &vn);
                let kinetic = 0.5 * mv.iter().zip(&vn).map(|(x, y)| x * y).sum::<f64>();
                record.cutbacks = clock.accept();
                u = trial;
                v = v_new;
                a = a_new;
                f_int_n = f_int_new;
                record.number = increments.len() + 1;
                record.time = clock.t;
                record.size = dt;
                q_hist = (q_hist.0 + q, q_hist.1 + 1);
                let rec = DynamicRecord {
                    increment: record,
                    kinetic,
                    internal,
                    external_work: work,
                };
                on_increment(
                    &rec,
                    &DynamicState {
                        u: u.clone(),
                        v: v.clone(),
                        a: a.clone(),
                    },
                );
                clock.adapt(rec.increment.iterations);
                increments.push(rec);
            }
            Err(Failure::Fatal(e)) => return Err(e),
            Err(failure) => clock.cut_back_or_fail(model, &failure, increments.len() + 1)?,
        }
    }
    let mut reactions = vec![0.0; ndof];
    for &(g, _) in &sys.dofs.fixed {
        reactions[g] = f_int_n[g] - f_ext[g];
    }
    Ok(DynamicSolution {
        dpn: sys.dofs.dpn,
        state: DynamicState { u, v, a },
        f_ext,
        reactions,
        increments,
    })
}

/// The assembled mass matrix (consistent or lumped) and, where a material has Rayleigh
/// damping, the damping matrix alpha M + beta K0, in the system's pattern.
fn mass_and_damping(
    sys: &System,
    mass_kind: MassKind,
) -> Result<(Vec<f64>, Option<Vec<f64>>), Failure> {
    let model: &Model = sys.model;
    let element_mass = |e: usize| -> Result<nalgebra::DMatrix<f64>, Failure> {
        let el = &model.mesh.elements[e];
        let mat = model.material_of(e);
        let rho = mat.density.ok_or_else(|| {
            Failure::Fatal(SolveError::NoDensity {
                element: el.label,
                material: mat.name.clone(),
            })
        })?;
        let coords = model.mesh.element_coords(e);
        mass(
            el.kind,
            &coords,
            rho,
            model.sections[e].thickness,
            mass_kind,
        )
        .map_err(|s| {
            Failure::Fatal(SolveError::Element {
                element: el.label,
                kind: el.kind.name(),
                source: s,
            })
        })
    };
    let m = sys.assemble_matrix(element_mass)?;
    let damped = model.materials.iter().any(|mm| mm.damping.is_some());
    let c = if damped {
        let sref: &System = sys;
        Some(sref.assemble_matrix(|e| {
            let d = model.material_of(e).damping.unwrap_or_default();
            let mut out = element_mass(e)? * d.alpha;
            if d.beta != 0.0 {
                out += sref.initial_stiffness(e)? * d.beta;
            }
            Ok(out)
        })?)
    } else {
        None
    };

    Ok((m, c))
}

/// The acceleration at the start of a step, from M a = f_ext - f_int - C v (with a small
/// stiffness share `s` K on the left so that massless directions stay solvable); returns it
/// with the assembly at `u`.
fn initial_acceleration(
    sys: &mut System,
    m: &[f64],
    c: Option<&[f64]>,
    f_ext: &[f64],
    u: &[f64],
    v: &[f64],
    s: f64,
) -> Result<(Vec<f64>, super::newton::Assembled), Failure> {
    let ndof = sys.dofs.dofs.len();
    let asm = sys.assemble(u, true, None)?;
    let mut lhs = sys.values.clone();
    for (i, val) in lhs.iter_mut().enumerate() {
        *val = m[i] + s * *val;
    }
    let vf = sys.free(v);
    let cv0 = c.map(|c| sys.pattern.mul(c, &vf));
    let mut rhs: Vec<f64> = sys
        .dofs
        .equations
        .iter()
        .enumerate()
        .map(|(eq, &g)| f_ext[g] - asm.f_int[g] - cv0.as_ref().map_or(0.0, |c| c[eq]))
        .collect();
    sys.factor(Some(&lhs))?;
    sys.solve(&mut rhs)?;
    let mut a = vec![0.0; ndof];
    for (eq, &g) in sys.dofs.equations.iter().enumerate() {
        a[g] = rhs[eq];
    }
    Ok((a, asm))
}

/// The stiffness share of the initial-acceleration system: beta (1 + alpha) (dt0 / 10)^2.
fn dt0_scale(dynamic: &Dynamic, alpha: f64, beta: f64) -> f64 {
    let dt0 = dynamic.initial.min(dynamic.total);
    beta * (1.0 + alpha) * (dt0 / 10.0).powi(2)
}

/// The last state's forces in the HHT balance, on the free dofs: f_int(u_n) + C v_n.
fn old_forces(sys: &System, c: Option<&[f64]>, v: &[f64], f_int_n: &[f64]) -> Vec<f64> {
    let vf = sys.free(v);
    let cv = c.map(|c| sys.pattern.mul(c, &vf));
    sys.dofs
        .equations
        .iter()
        .enumerate()
        .map(|(eq, &g)| f_int_n[g] + cv.as_ref().map_or(0.0, |c| c[eq]))
        .collect()
}

/// Checks that the displacement, velocity and acceleration after increment `number`
/// (ending at step time `time`) are finite.
fn check_state(
    model: &Model,
    step: &Step,
    f_ext: &[f64],
    number: usize,
    time: f64,
    [u, v, a]: [&[f64]; 3],
) -> Result<(), SolveError> {
    for (what, x) in [("displacement", u), ("velocity", v), ("acceleration", a)] {
        let after = format!("the {what} after increment {number} (step time {time:.6e})");
        super::finite::check_finite(model, step, f_ext, &after, x)?;
    }
    Ok(())
}

/// Values on the free dofs spread over all dofs (zero on the prescribed ones).
fn on_all_dofs(sys: &System, x: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; sys.dofs.dofs.len()];
    for (eq, &g) in sys.dofs.equations.iter().enumerate() {
        out[g] = x[eq];
    }
    out
}

/// A failure before the first increment (assembling the mass, the first solve) as an error.
fn at_start(f: Failure, model: &Model, dynamic: &Dynamic) -> SolveError {
    match f {
        Failure::Fatal(e) => e,
        other => SolveError::NotConverged {
            increment: 0,
            time: 0.0,
            size: dynamic.initial,
            minimum: dynamic.minimum,
            reason: other.describe(model),
        },
    }
}

/// The displacements (the step's prescribed values in place) and velocities (zero on the
/// prescribed dofs) the step starts from.
fn start_state(
    sys: &System,
    step: &Step,
    start: &StepStart,
    v0: Option<&[f64]>,
) -> (Vec<f64>, Vec<f64>) {
    let ndof = sys.dofs.dofs.len();
    let mut u = start.u.clone().unwrap_or_else(|| vec![0.0; ndof]);
    for &(n, d, val) in &linear::prescribed_of(sys.model, step) {
        u[n * sys.dofs.dpn + d] = val;
    }
    let mut v = v0.map_or_else(|| vec![0.0; ndof], <[f64]>::to_vec);
    for &(g, _) in &sys.dofs.fixed {
        v[g] = 0.0;
    }
    (u, v)
}
