//! A multi-step analysis: the steps of a model solved in order, each starting where the
//! previous one ended (displacements, external loads, velocities), with one solver system
//! (and its symbolic factorization) kept for every run of steps with the same constraints.
//!
//! Linear static steps go to [`linear::solve_static`], `NLGEOM` static steps to
//! [`newton::solve_static_nonlinear`], `*DYNAMIC` steps to [`dynamic::solve_dynamic`]. Every
//! converged increment of a nonlinear step is handed to the caller as an [`Increment`] (to
//! write it, or show progress) while the step goes on.

use std::time::Instant;

use serde::Serialize;

use super::dynamic::{self, DynamicRecord};
use super::linear::{self, Options, StaticSolution};
use super::newton::IterativeRecord;
use super::newton::{self, IncrementRecord, NonlinearTimings, StepStart, System};
use super::SolveError;
use crate::element::mass::MassKind;
use crate::model::{Model, Procedure, Step};

/// One converged increment, as it is reached.
#[derive(Clone, Copy, Debug)]
pub struct Increment<'a> {
    /// 0-based step index.
    pub step: usize,
    /// The increment's log entry (numbers, sizes, norms, energies in dynamics).
    pub log: &'a IncrementLog,
    /// The step's total time.
    pub step_total: f64,
    /// The accumulated time of the nonlinear steps before this one.
    pub time_offset: f64,
    /// Full displacement vector.
    pub u: &'a [f64],
    /// Velocity and acceleration (dynamic steps).
    pub va: Option<(&'a [f64], &'a [f64])>,
}

/// What is logged of an increment.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IncrementLog {
    pub increment: usize,
    pub time: f64,
    pub size: f64,
    pub iterations: usize,
    pub cutbacks: usize,
    pub indefinite_tangents: usize,
    pub residual_norms: Vec<f64>,
    pub correction_norms: Vec<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kinetic_energy: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub internal_energy: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub external_work: Option<f64>,
}

impl From<&IncrementRecord> for IncrementLog {
    fn from(r: &IncrementRecord) -> Self {
        IncrementLog {
            increment: r.number,
            time: r.time,
            size: r.size,
            iterations: r.iterations,
            cutbacks: r.cutbacks,
            indefinite_tangents: r.indefinite,
            residual_norms: r.residuals.clone(),
            correction_norms: r.corrections.clone(),
            kinetic_energy: None,
            internal_energy: None,
            external_work: None,
        }
    }
}

impl From<&DynamicRecord> for IncrementLog {
    fn from(r: &DynamicRecord) -> Self {
        IncrementLog {
            kinetic_energy: Some(r.kinetic),
            internal_energy: Some(r.internal),
            external_work: Some(r.external_work),
            ..IncrementLog::from(&r.increment)
        }
    }
}

/// Wall time of a nonlinear step by phase, seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StepTimes {
    pub total: f64,
    pub order: f64,
    pub symbolic: f64,
    pub assemble: f64,
    pub factor: f64,
    pub solve: f64,
}

/// Size and cost of a nonlinear step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NonlinearStats {
    /// `static` or `dynamic`.
    pub procedure: &'static str,
    pub nlgeom: bool,
    pub dofs: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nonzeros: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub factor_nonzeros: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ordering: Option<String>,
    /// HHT alpha (dynamic steps).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// `consistent` or `lumped` (dynamic steps).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass: Option<&'static str>,
    /// Newton iterations over the step.
    pub iterations: usize,
    /// The solves by conjugate gradients, when the options chose them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cg: Option<CgCounts>,
    pub time_s: StepTimes,
}

/// What conjugate gradients did over a step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CgCounts {
    pub solves: usize,
    pub iterations: usize,
    pub hierarchy_builds: usize,
    pub direct_solves: usize,
}

impl From<&IterativeRecord> for CgCounts {
    fn from(r: &IterativeRecord) -> Self {
        CgCounts {
            solves: r.solves,
            iterations: r.iterations,
            hierarchy_builds: r.rebuilds,
            direct_solves: r.direct,
        }
    }
}

/// The end of a nonlinear step.
#[derive(Clone, Debug)]
pub struct NonlinearStep {
    pub u: Vec<f64>,
    pub reactions: Vec<f64>,
    /// Velocity and acceleration (dynamic steps).
    pub velocity: Option<Vec<f64>>,
    pub acceleration: Option<Vec<f64>>,
    pub increments: Vec<IncrementLog>,
    pub stats: NonlinearStats,
}

/// The result of one step.
#[derive(Clone, Debug)]
pub enum StepResult {
    Linear(StaticSolution),
    Nonlinear(NonlinearStep),
}

impl StepResult {
    /// The displacements at the end of the step.
    pub fn u(&self) -> &[f64] {
        match self {
            StepResult::Linear(s) => &s.u,
            StepResult::Nonlinear(s) => &s.u,
        }
    }
}

/// The state of a run across steps.
pub struct Analysis<'m> {
    model: &'m Model,
    system: Option<System<'m>>,
    start: StepStart,
    velocity: Option<Vec<f64>>,
    time_offset: f64,
    /// Increments of the step in progress (also when it fails).
    current: Vec<IncrementLog>,
    /// The stiffness and hierarchy of the last linear step solved by conjugate gradients,
    /// while the next step is a linear one too.
    linear_cache: Option<linear::LinearCache>,
    /// Multigrid hierarchies built by the linear steps.
    linear_builds: usize,
}

impl<'m> Analysis<'m> {
    pub fn new(model: &'m Model) -> Self {
        Analysis {
            model,
            system: None,
            start: StepStart::default(),
            velocity: None,
            time_offset: 0.0,
            current: Vec::new(),
            linear_cache: None,
            linear_builds: 0,
        }
    }

    /// Multigrid hierarchies the linear steps solved by conjugate gradients have built so
    /// far (load cases of one stiffness share one).
    pub fn linear_hierarchy_builds(&self) -> usize {
        self.linear_builds
    }

    /// Increments completed in the step solved last (all of them when it failed midway).
    pub fn increments_completed(&self) -> usize {
        self.current.len()
    }

    /// Solves step `index` of the model, starting where the previous call ended.
    pub fn solve_step(
        &mut self,
        index: usize,
        options: &Options,
        mass: MassKind,
        on_increment: &mut dyn FnMut(&Increment<'_>),
    ) -> Result<StepResult, SolveError> {
        let step = &self.model.steps[index];
        self.current.clear();
        match &step.procedure {
            Procedure::Static(_) if !step.nlgeom => {
                let previous = self.start.u.as_deref();
                // Keep the hierarchy only for a linear step to follow.
                let keep = self
                    .model
                    .steps
                    .get(index + 1)
                    .is_some_and(|s| matches!(s.procedure, Procedure::Static(_)) && !s.nlgeom);
                let s = linear::solve_static_reusing(
                    self.model,
                    step,
                    options,
                    previous,
                    &mut self.linear_cache,
                    keep,
                );
                let s = s.inspect_err(|_| self.linear_cache = None)?;
                if s.stats.solver == "cg" && !s.stats.hierarchy_reused {
                    self.linear_builds += 1;
                }
                self.start = StepStart {
                    u: Some(s.u.clone()),
                    f_ext: None,
                };
                self.velocity = None;
                Ok(StepResult::Linear(s))
            }
            Procedure::Static(_) | Procedure::Dynamic(_) => {
                self.linear_cache = None;
                self.nonlinear_step(index, step, options, mass, on_increment)
                    .map(StepResult::Nonlinear)
            }
        }
    }

    fn nonlinear_step(
        &mut self,
        index: usize,
        step: &'m Step,
        options: &Options,
        mass: MassKind,
        on_increment: &mut dyn FnMut(&Increment<'_>),
    ) -> Result<NonlinearStep, SolveError> {
        let model = self.model;
        let mut sys = match self.system.take() {
            Some(s) if s.same_constraints(step) => s,
            _ => System::new(model, step, step.nlgeom, options)?,
        };
        sys.nlgeom = step.nlgeom;
        let start = std::mem::take(&mut self.start);
        let time_offset = self.time_offset;
        let current = &mut self.current;
        let t0 = Instant::now();
        let mut emit = |log: IncrementLog, u: &[f64], va: Option<(&[f64], &[f64])>, total: f64| {
            current.push(log);
            on_increment(&Increment {
                step: index,
                log: &current[current.len() - 1],
                step_total: total,
                time_offset,
                u,
                va,
            });
        };
        let result = match &step.procedure {
            Procedure::Static(inc) => {
                let mut cb = |r: &IncrementRecord, u: &[f64]| emit(r.into(), u, None, inc.total);
                newton::solve_static_nonlinear(&mut sys, step, inc, &start, &mut cb).map(|s| {
                    let stats = NonlinearStats {
                        procedure: "static",
                        nlgeom: step.nlgeom,
                        dofs: s.equations,
                        nonzeros: Some(s.nonzeros),
                        factor_nonzeros: Some(s.factor_nonzeros),
                        ordering: Some(s.ordering.clone()),
                        alpha: None,
                        mass: None,
                        iterations: s.increments.iter().map(|r| r.iterations).sum(),
                        cg: s.iterative.as_ref().map(CgCounts::from),
                        time_s: StepTimes::default(),
                    };
                    let next = StepStart {
                        u: Some(s.u.clone()),
                        f_ext: Some(s.f_ext.clone()),
                    };
                    ((s.u, s.reactions, None, None, stats), next, inc.total)
                })
            }
            Procedure::Dynamic(d) => {
                let v0 = self.velocity.take();
                let mut cb = |r: &DynamicRecord, st: &dynamic::DynamicState| {
                    let va = Some((st.v.as_slice(), st.a.as_slice()));
                    emit(r.into(), &st.u, va, d.total)
                };
                dynamic::solve_dynamic(&mut sys, step, d, &start, v0.as_deref(), mass, &mut cb).map(
                    |s| {
                        let stats = NonlinearStats {
                            procedure: "dynamic",
                            nlgeom: step.nlgeom,
                            dofs: sys.dofs.num_equations(),
                            nonzeros: None,
                            factor_nonzeros: None,
                            ordering: None,
                            alpha: Some(d.alpha),
                            mass: Some(match mass {
                                MassKind::Consistent => "consistent",
                                MassKind::Lumped => "lumped",
                            }),
                            iterations: s.increments.iter().map(|r| r.increment.iterations).sum(),
                            cg: None,
                            time_s: StepTimes::default(),
                        };
                        let next = StepStart {
                            u: Some(s.state.u.clone()),
                            f_ext: Some(s.f_ext.clone()),
                        };
                        let (u, v, a) = (s.state.u, s.state.v, s.state.a);
                        ((u, s.reactions, Some(v), Some(a), stats), next, d.total)
                    },
                )
            }
        };
        let timings: NonlinearTimings = sys.timings;
        self.system = Some(sys);
        let ((u, reactions, velocity, acceleration, mut stats), next, total) = result?;
        self.time_offset += total;
        self.start = next;
        self.velocity = velocity.clone();
        stats.time_s = StepTimes {
            total: t0.elapsed().as_secs_f64(),
            order: timings.order,
            symbolic: timings.symbolic,
            assemble: timings.assemble,
            factor: timings.factor,
            solve: timings.solve,
        };
        Ok(NonlinearStep {
            u,
            reactions,
            velocity,
            acceleration,
            increments: std::mem::take(&mut self.current),
            stats,
        })
    }
}
