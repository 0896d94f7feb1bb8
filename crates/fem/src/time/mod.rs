//! Time integration of structural dynamics, M u'' + C u' + f_int(u) = f_ext(t, u, u').
//!
//! The second-order system is handed to `diffsol` as the first-order system y = [u, v]:
//!
//! - explicit methods (Tsitouras 5(4), [`Method::Tsit45`]) integrate
//!   y' = [v, M^-1 (f_ext - C v - f_int(u))], one mass solve per right-hand side (a
//!   division for a lumped mass, a Cholesky solve for a consistent one);
//! - implicit methods ([`Method::Bdf`], [`Method::Esdirk34`]) integrate the mass-matrix form
//!   diag(I, M) y' = [v, f_ext - C v - f_int(u)], whose Jacobian [[0, I], [-K_t, -C]] keeps
//!   the sparsity of the stiffness. The Jacobian holds the structural part only: the
//!   dependence of f_ext on (u, v) (a follower or flow load) enters the residual, so Newton's
//!   method is a modified Newton for such loads.
//!
//! Loads may depend on the current solution: [`SecondOrderSystem::external_force`] is called
//! with (t, u, v) at every right-hand-side evaluation.

mod linear;

pub use linear::{LinearStructure, MassMatrix};

use std::cell::{Cell, RefCell};

use diffsol::error::{DiffsolError, OdeSolverError};
use diffsol::{
    FaerMat, FaerSparseLU, FaerSparseMat, OdeBuilder, OdeEquations, OdeSolverConfig,
    OdeSolverMethod, OdeSolverStopReason, Vector,
};
use thiserror::Error;

/// A structure whose motion obeys M u'' + C u' + f_int(u) = f_ext(t, u, u') on its free
/// dofs (prescribed dofs already eliminated). Vectors have [`Self::dofs`] entries.
pub trait SecondOrderSystem {
    /// Number of unknowns (free dofs).
    fn dofs(&self) -> usize;
    /// out = M x.
    fn mass_mul(&self, x: &[f64], out: &mut [f64]);
    /// x <- M^-1 x.
    fn mass_solve(&self, x: &mut [f64]);
    /// out = C(u) v, the damping force.
    fn damping_force(&self, u: &[f64], v: &[f64], out: &mut [f64]);
    /// out = f_int(u), the internal (elastic) force.
    fn internal_force(&self, u: &[f64], out: &mut [f64]);
    /// out = K_t(u) du, the tangent stiffness applied to a direction.
    fn tangent_mul(&self, u: &[f64], du: &[f64], out: &mut [f64]);
    /// out = d(C(u) v)/dv dv, the damping applied to a direction (C itself when it does not
    /// depend on u).
    fn damping_mul(&self, u: &[f64], dv: &[f64], out: &mut [f64]);
    /// out = f_ext(t, u, v); may depend on the current configuration.
    fn external_force(&self, t: f64, u: &[f64], v: &[f64], out: &mut [f64]);
    /// out = f_int(u) + C(u) v, with `scratch` (dofs entries) free to use. Systems that can
    /// fuse the two (K (u + beta v) under Rayleigh damping) override it.
    fn restoring_force(&self, u: &[f64], v: &[f64], out: &mut [f64], scratch: &mut [f64]) {
        self.internal_force(u, out);
        self.damping_force(u, v, scratch);
        for (o, s) in out.iter_mut().zip(scratch.iter()) {
            *o += s;
        }
    }
}

/// The integrator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Adaptive explicit Runge-Kutta, Tsitouras 5(4) with FSAL and PI step control.
    #[default]
    Tsit45,
    /// Adaptive variable-order BDF (orders 1-5), sparse LU of the iteration matrix.
    Bdf,
    /// Adaptive ESDIRK 3(4), L-stable, sparse LU.
    Esdirk34,
}

impl Method {
    /// Parses `tsit45`, `rk`, `bdf` or `esdirk34`.
    pub fn parse(name: &str) -> Option<Self> {
        match name.to_ascii_lowercase().as_str() {
            "tsit45" | "rk" | "rk45" | "explicit" => Some(Method::Tsit45),
            "bdf" | "implicit" => Some(Method::Bdf),
            "esdirk34" | "sdirk" => Some(Method::Esdirk34),
            _ => None,
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Method::Tsit45 => "tsit45",
            Method::Bdf => "bdf",
            Method::Esdirk34 => "esdirk34",
        }
    }

    pub fn is_implicit(&self) -> bool {
        !matches!(self, Method::Tsit45)
    }
}

/// Integration settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    pub method: Method,
    /// Relative tolerance of the local error.
    pub rtol: f64,
    /// Absolute tolerance of the local error, on u (length units of the model).
    pub atol_u: f64,
    /// Absolute tolerance on v (length per time).
    pub atol_v: f64,
    /// Most accepted steps before [`TimeError::MaxSteps`].
    pub max_steps: usize,
    /// Steps smaller than this end the run with [`TimeError::StepSizeCollapsed`].
    pub min_step: f64,
    /// Start time.
    pub t0: f64,
    /// Output times, increasing, after `t0`; the last one is the end time.
    pub output_times: Vec<f64>,
    /// First step size (0: chosen by the integrator).
    pub h0: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            method: Method::Tsit45,
            rtol: 1e-6,
            atol_u: 1e-9,
            atol_v: 1e-6,
            max_steps: 1_000_000,
            min_step: 1e-14,
            t0: 0.0,
            output_times: vec![1.0],
            h0: 0.0,
        }
    }
}

/// Counts of an integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Statistics {
    /// Right-hand-side evaluations (each one computes the external load).
    pub rhs_evaluations: usize,
    /// Accepted steps.
    pub steps: usize,
    /// Steps rejected by the error test.
    pub rejected_steps: usize,
    /// Jacobian (iteration matrix) evaluations and factorizations; 0 for explicit methods.
    pub jacobian_evaluations: usize,
    /// Newton iterations; 0 for explicit methods.
    pub newton_iterations: usize,
}

/// What the output callback asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    Continue,
    /// End the integration after this output (e.g. a closure was detected).
    Stop,
}

/// Why an integration failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TimeError {
    #[error("the time step collapsed below {min_step:e} at t = {t} (the problem is too stiff for the integrator, or the load is discontinuous)")]
    StepSizeCollapsed { t: f64, min_step: f64 },
    #[error("the integrator reached the maximum of {max_steps} steps at t = {t}")]
    MaxSteps { t: f64, max_steps: usize },
    #[error("the solution is not finite at t = {t} (dof {dof})")]
    NonFinite { t: f64, dof: usize },
    #[error("invalid integration options: {0}")]
    Options(String),
    #[error("the implicit integrator failed at t = {t}: {message}")]
    Solver { t: f64, message: String },
}

/// Integrates from (u0, v0) at `options.t0` through the output times, calling
/// `callback(t, u, v)` at each one (interpolated, not a step end).
///
/// # Errors
/// [`TimeError`]: bad options, a collapsed step, too many steps, a non-finite state, or a
/// failure of the implicit solver. The callback has then seen the outputs before the failure.
pub fn integrate<S, F>(
    system: &S,
    u0: &[f64],
    v0: &[f64],
    options: &Options,
    mut callback: F,
) -> Result<Statistics, TimeError>
where
    S: SecondOrderSystem + ?Sized,
    F: FnMut(f64, &[f64], &[f64]) -> Control,
{
    let n = system.dofs();
    check_options(options, n, u0, v0)?;
    let counter = Cell::new(0usize);
    let scratch = RefCell::new(Scratch::new(n));
    let init = |_p: &[f64], _t: f64, y: &mut [f64]| {
        y[..n].copy_from_slice(u0);
        y[n..].copy_from_slice(v0);
    };
    let mut atol = vec![options.atol_u; 2 * n];
    for a in &mut atol[n..] {
        *a = options.atol_v;
    }
    let h0 = if options.h0 > 0.0 {
        options.h0
    } else {
        first_step(options)
    };
    let stats = match options.method {
        Method::Tsit45 => {
            let rhs = |y: &[f64], _p: &[f64], t: f64, out: &mut [f64]| {
                counter.set(counter.get() + 1);
                explicit_rhs(system, &mut scratch.borrow_mut(), t, y, out);
            };
            let problem = OdeBuilder::<FaerMat<f64>>::new()
                .rtol(options.rtol)
                .atol(atol)
                .t0(options.t0)
                .h0(h0)
                .rhs(rhs)
                .init(init, 2 * n)
                .build()
                .map_err(|e| solver_error(options.t0, options, e))?;
            let mut solver = problem
                .tsit45()
                .map_err(|e| solver_error(options.t0, options, e))?;
            configure(&mut solver, options);
            drive(&mut solver, n, options, &mut callback)?
        }
        Method::Bdf | Method::Esdirk34 => {
            let rhs = |y: &[f64], _p: &[f64], t: f64, out: &mut [f64]| {
                counter.set(counter.get() + 1);
                implicit_rhs(system, &mut scratch.borrow_mut(), t, y, out);
            };
            let jac = |y: &[f64], _p: &[f64], _t: f64, dy: &[f64], out: &mut [f64]| {
                let (u, _) = y.split_at(n);
                let (du, dv) = dy.split_at(n);
                let (o1, o2) = out.split_at_mut(n);
                o1.copy_from_slice(dv);
                let s = &mut scratch.borrow_mut();
                system.tangent_mul(u, du, o2);
                system.damping_mul(u, dv, &mut s.a);
                for i in 0..n {
                    o2[i] = -o2[i] - s.a[i];
                }
            };
            let mass = |x: &[f64], _p: &[f64], _t: f64, beta: f64, out: &mut [f64]| {
                let s = &mut scratch.borrow_mut();
                system.mass_mul(&x[n..], &mut s.a);
                for i in 0..n {
                    out[i] = x[i] + beta * out[i];
                    out[n + i] = s.a[i] + beta * out[n + i];
                }
            };
            let problem = OdeBuilder::<FaerSparseMat<f64>>::new()
                .rtol(options.rtol)
                .atol(atol)
                .t0(options.t0)
                .h0(h0)
                .rhs_implicit(rhs, jac)
                .mass(mass)
                .init(init, 2 * n)
                .build()
                .map_err(|e| solver_error(options.t0, options, e))?;
            if options.method == Method::Bdf {
                let mut solver = problem
                    .bdf::<FaerSparseLU<f64>>()
                    .map_err(|e| solver_error(options.t0, options, e))?;
                configure(&mut solver, options);
                drive(&mut solver, n, options, &mut callback)?
            } else {
                let mut solver = problem
                    .esdirk34::<FaerSparseLU<f64>>()
                    .map_err(|e| solver_error(options.t0, options, e))?;
                configure(&mut solver, options);
                drive(&mut solver, n, options, &mut callback)?
            }
        }
    };
    Ok(Statistics {
        rhs_evaluations: counter.get(),
        ..stats
    })
}

struct Scratch {
    a: Vec<f64>,
    b: Vec<f64>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Scratch {
            a: vec![0.0; n],
            b: vec![0.0; n],
        }
    }
}

/// Residual force r = f_ext - C v - f_int into `out`.
fn residual<S: SecondOrderSystem + ?Sized>(
    system: &S,
    s: &mut Scratch,
    t: f64,
    u: &[f64],
    v: &[f64],
    out: &mut [f64],
) {
    system.external_force(t, u, v, out);
    system.restoring_force(u, v, &mut s.a, &mut s.b);
    for i in 0..out.len() {
        out[i] -= s.a[i];
    }
}

fn explicit_rhs<S: SecondOrderSystem + ?Sized>(
    system: &S,
    s: &mut Scratch,
    t: f64,
    y: &[f64],
    out: &mut [f64],
) {
    let n = y.len() / 2;
    let (u, v) = y.split_at(n);
    let (o1, o2) = out.split_at_mut(n);
    o1.copy_from_slice(v);
    residual(system, s, t, u, v, o2);
    system.mass_solve(o2);
}

fn implicit_rhs<S: SecondOrderSystem + ?Sized>(
    system: &S,
    s: &mut Scratch,
    t: f64,
    y: &[f64],
    out: &mut [f64],
) {
    let n = y.len() / 2;
    let (u, v) = y.split_at(n);
    let (o1, o2) = out.split_at_mut(n);
    o1.copy_from_slice(v);
    residual(system, s, t, u, v, o2);
}

fn check_options(options: &Options, n: usize, u0: &[f64], v0: &[f64]) -> Result<(), TimeError> {
    let bad = |m: String| Err(TimeError::Options(m));
    if u0.len() != n || v0.len() != n {
        return bad(format!(
            "initial state has {} and {} entries, the system {n} dofs",
            u0.len(),
            v0.len()
        ));
    }
    if !(options.rtol > 0.0 && options.atol_u > 0.0 && options.atol_v > 0.0) {
        return bad("tolerances must be positive".into());
    }
    if options.output_times.is_empty() {
        return bad("no output times".into());
    }
    let mut prev = options.t0;
    for &t in &options.output_times {
        if !(t.is_finite() && t >= prev) {
            return bad(format!(
                "output times must be finite and increasing from t0 = {}",
                options.t0
            ));
        }
        prev = t;
    }
    if let Some(i) = u0.iter().chain(v0).position(|x| !x.is_finite()) {
        return Err(TimeError::NonFinite {
            t: options.t0,
            dof: i % n.max(1),
        });
    }
    Ok(())
}

fn first_step(options: &Options) -> f64 {
    let end = options
        .output_times
        .last()
        .copied()
        .unwrap_or(options.t0 + 1.0);
    ((end - options.t0) * 1e-6).max(options.min_step * 10.0)
}

fn configure<'a, Eqn, M>(solver: &mut M, options: &Options)
where
    Eqn: OdeEquations<T = f64> + 'a,
    M: OdeSolverMethod<'a, Eqn>,
{
    let c = solver.config_mut().as_base_mut();
    *c.maximum_number_timesteps = options.max_steps.saturating_add(1);
    *c.minimum_timestep = options.min_step;
}

fn solver_error(t: f64, options: &Options, e: DiffsolError) -> TimeError {
    match e {
        DiffsolError::OdeSolverError(OdeSolverError::StepSizeTooSmall { time }) => {
            TimeError::StepSizeCollapsed {
                t: time,
                min_step: options.min_step,
            }
        }
        DiffsolError::OdeSolverError(OdeSolverError::TooManyTimesteps { time, .. }) => {
            TimeError::MaxSteps {
                t: time,
                max_steps: options.max_steps,
            }
        }
        other => TimeError::Solver {
            t,
            message: other.to_string(),
        },
    }
}

fn drive<'a, Eqn, M, F>(
    solver: &mut M,
    n: usize,
    options: &Options,
    callback: &mut F,
) -> Result<Statistics, TimeError>
where
    Eqn: OdeEquations<T = f64> + 'a,
    M: OdeSolverMethod<'a, Eqn>,
    F: FnMut(f64, &[f64], &[f64]) -> Control,
{
    let t_end = *options.output_times.last().unwrap_or(&options.t0);
    let mut next = 0;
    // Outputs at the start time are the initial state.
    while next < options.output_times.len() && options.output_times[next] <= options.t0 {
        let ys = solver.state().y.clone_as_vec();
        if callback(options.output_times[next], &ys[..n], &ys[n..]) == Control::Stop {
            return Ok(stats_of(solver));
        }
        next += 1;
    }
    if next == options.output_times.len() {
        return Ok(stats_of(solver));
    }
    solver
        .set_stop_time(t_end)
        .map_err(|e| solver_error(options.t0, options, e))?;
    loop {
        let t_now = solver.state().t;
        let reason = solver.step().map_err(|e| solver_error(t_now, options, e))?;
        let t = solver.state().t;
        if let Some(dof) = solver
            .state()
            .y
            .clone_as_vec()
            .iter()
            .position(|x| !x.is_finite())
        {
            return Err(TimeError::NonFinite { t, dof: dof % n });
        }
        if solver.get_statistics().number_of_steps > options.max_steps {
            return Err(TimeError::MaxSteps {
                t,
                max_steps: options.max_steps,
            });
        }
        let done = matches!(reason, OdeSolverStopReason::TstopReached);
        while next < options.output_times.len() && (options.output_times[next] <= t || done) {
            let to = options.output_times[next];
            let ys = if done && to >= t {
                solver.state().y.clone_as_vec()
            } else {
                solver
                    .interpolate(to)
                    .map_err(|e| solver_error(t, options, e))?
                    .clone_as_vec()
            };
            if let Some(dof) = ys.iter().position(|x| !x.is_finite()) {
                return Err(TimeError::NonFinite {
                    t: to,
                    dof: dof % n,
                });
            }
            next += 1;
            if callback(to, &ys[..n], &ys[n..]) == Control::Stop {
                return Ok(stats_of(solver));
            }
        }
        if done || next == options.output_times.len() {
            return Ok(stats_of(solver));
        }
    }
}

fn stats_of<'a, Eqn, M>(solver: &M) -> Statistics
where
    Eqn: OdeEquations<T = f64> + 'a,
    M: OdeSolverMethod<'a, Eqn>,
{
    let s = solver.get_statistics();
    Statistics {
        rhs_evaluations: 0,
        steps: s.number_of_steps,
        rejected_steps: s.number_of_error_test_failures,
        jacobian_evaluations: s.number_of_linear_solver_setups,
        newton_iterations: s.number_of_nonlinear_solver_iterations,
    }
}

/// A system with an external force added: f_ext = `load(t, u, v, out)` on top of the
/// structure's own (usually zero) external force.
pub struct Loaded<'a, S: ?Sized, L> {
    pub structure: &'a S,
    pub load: L,
}

impl<S, L> SecondOrderSystem for Loaded<'_, S, L>
where
    S: SecondOrderSystem + ?Sized,
    L: Fn(f64, &[f64], &[f64], &mut [f64]),
{
    fn dofs(&self) -> usize {
        self.structure.dofs()
    }
    fn mass_mul(&self, x: &[f64], out: &mut [f64]) {
        self.structure.mass_mul(x, out)
    }
    fn mass_solve(&self, x: &mut [f64]) {
        self.structure.mass_solve(x)
    }
    fn damping_force(&self, u: &[f64], v: &[f64], out: &mut [f64]) {
        self.structure.damping_force(u, v, out)
    }
    fn internal_force(&self, u: &[f64], out: &mut [f64]) {
        self.structure.internal_force(u, out)
    }
    fn restoring_force(&self, u: &[f64], v: &[f64], out: &mut [f64], scratch: &mut [f64]) {
        self.structure.restoring_force(u, v, out, scratch)
    }
    fn tangent_mul(&self, u: &[f64], du: &[f64], out: &mut [f64]) {
        self.structure.tangent_mul(u, du, out)
    }
    fn damping_mul(&self, u: &[f64], dv: &[f64], out: &mut [f64]) {
        self.structure.damping_mul(u, dv, out)
    }
    fn external_force(&self, t: f64, u: &[f64], v: &[f64], out: &mut [f64]) {
        self.structure.external_force(t, u, v, out);
        let mut extra = vec![0.0; out.len()];
        (self.load)(t, u, v, &mut extra);
        for i in 0..out.len() {
            out[i] += extra[i];
        }
    }
}
