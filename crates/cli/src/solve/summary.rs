//! What `maxillo solve` writes besides the displacements: the VTU of a finite-strain state
//! and `summary.json`.

use std::collections::BTreeMap;

use maxillo_fem::solve::analysis::NonlinearStats;
use maxillo_fem::validity::SmallStrainCheck;
use serde::Serialize;

use super::*;

/// A VTU of a finite-strain state: displacement (and reaction, velocity, acceleration when
/// given) at the nodes; Green-Lagrange strain and Cauchy stress at element centres.
pub(crate) fn write_nonlinear_vtu(
    path: &std::path::Path,
    model: &Model,
    u: &[f64],
    reactions: Option<&[f64]>,
    va: Option<(&[f64], &[f64])>,
) -> Result<()> {
    let dpn = model.dofs_per_node();
    let uu = results::nodal_vectors(u, dpn);
    let rr = reactions.map(|r| results::nodal_vectors(r, dpn));
    let vv = va.map(|(v, a)| {
        (
            results::nodal_vectors(v, dpn),
            results::nodal_vectors(a, dpn),
        )
    });
    let mut point_data = vec![("displacement", Values::Vectors(&uu))];
    if let Some(r) = &rr {
        point_data.push(("reaction_force", Values::Vectors(r)));
    }
    if let Some((v, a)) = &vv {
        point_data.push(("velocity", Values::Vectors(v)));
        point_data.push(("acceleration", Values::Vectors(a)));
    }
    let (strain, stress): (Vec<[f64; 6]>, Vec<[f64; 6]>) =
        maxillo_fem::recover::centre_strain_stress(model, u)
            .into_iter()
            .unzip();
    let cells = results::cell_fields(model);
    let mut cell_data: Vec<(&str, Values)> = cells
        .iter()
        .map(|(n, v)| (n.as_str(), Values::Integers(v)))
        .collect();
    cell_data.push(("green_lagrange_strain", Values::SymTensors(&strain)));
    cell_data.push(("cauchy_stress", Values::SymTensors(&stress)));
    crate::results::write_vtu(path, &model.mesh, &point_data, &cell_data)?;
    Ok(())
}

/// What `maxillo solve` writes into `summary.json` (and returns).
#[derive(Debug, Clone, Serialize)]
pub struct SolveSummary {
    pub deck: String,
    pub heading: String,
    pub completed: bool,
    pub stopped: Option<Stopped>,
    pub nodes: usize,
    pub elements: usize,
    pub elements_by_type: BTreeMap<String, usize>,
    pub dofs: usize,
    pub nonzeros: usize,
    pub solver: &'static str,
    pub ordering: String,
    pub threads: usize,
    pub max_displacement: f64,
    pub max_displacement_node: u64,
    pub steps: Vec<StepSummary>,
    pub time_s: SolveTimes,
    pub peak_memory_mb: f64,
    pub ignored_keywords: Vec<String>,
    pub warnings: Vec<String>,
    pub units: &'static str,
    pub outputs: Vec<&'static str>,
}

/// Where a run stopped (a step that did not converge, a limit reached).
#[derive(Debug, Clone, Serialize)]
pub struct Stopped {
    pub step: usize,
    pub step_name: String,
    pub increments_completed: usize,
    pub message: String,
}

/// One step of the summary: a linear step, a nonlinear one, or the step that stopped.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum StepSummary {
    Linear(Box<LinearStep>),
    Nonlinear(Box<NonlinearStepSummary>),
    Stopped {
        name: String,
        completed: bool,
        increments: Vec<IncrementLog>,
    },
}

/// A linear static step: its system, solver and largest displacement.
#[derive(Debug, Clone, Serialize)]
pub struct LinearStep {
    pub name: String,
    pub completed: bool,
    pub procedure: &'static str,
    pub nlgeom: bool,
    pub dofs: usize,
    pub nonzeros: usize,
    pub factor_nonzeros: usize,
    pub factor_gflop: f64,
    pub factor_gflop_per_s: f64,
    pub precision: String,
    pub refinement_sweeps: usize,
    pub solver: String,
    pub preconditioner: String,
    pub cg_iterations: usize,
    pub relative_residual: f64,
    pub solver_note: String,
    pub max_displacement: f64,
    pub max_displacement_node: u64,
    pub small_strain_check: Option<SmallStrainCheck>,
    pub time_s: LinearTimes,
}

/// Time per phase of a linear step, s.
#[derive(Debug, Clone, Serialize)]
pub struct LinearTimes {
    pub assemble: f64,
    pub order: f64,
    pub symbolic: f64,
    pub factor: f64,
    pub precondition: f64,
    pub solve: f64,
    pub reactions: f64,
}

/// A nonlinear (static NLGEOM or dynamic) step: its statistics, increments and largest
/// displacement.
#[derive(Debug, Clone, Serialize)]
pub struct NonlinearStepSummary {
    pub name: String,
    pub completed: bool,
    #[serde(flatten)]
    pub stats: NonlinearStats,
    pub max_displacement: f64,
    pub max_displacement_node: u64,
    pub increments: Vec<IncrementLog>,
}

/// Time to read, to write and in all, s.
#[derive(Debug, Clone, Serialize)]
pub struct SolveTimes {
    pub read: f64,
    pub write: f64,
    pub total: f64,
}

fn linear_step(
    model: &Model,
    name: &str,
    s: &StaticSolution,
    check: Option<SmallStrainCheck>,
) -> LinearStep {
    let st = &s.stats;
    let tm = &st.timings;
    let (umax, node) = results::max_displacement(model, s);
    LinearStep {
        name: name.to_string(),
        completed: true,
        procedure: "static",
        nlgeom: false,
        dofs: st.equations,
        nonzeros: st.nonzeros,
        factor_nonzeros: st.factor_nonzeros,
        factor_gflop: st.factor_flops / 1e9,
        factor_gflop_per_s: if tm.factor > 0.0 {
            st.factor_flops / tm.factor / 1e9
        } else {
            0.0
        },
        precision: st.precision.clone(),
        refinement_sweeps: st.refinements,
        solver: st.solver.clone(),
        preconditioner: st.preconditioner.clone(),
        cg_iterations: st.iterations,
        relative_residual: st.residual,
        solver_note: st.note.clone(),
        max_displacement: umax,
        max_displacement_node: node,
        small_strain_check: check,
        time_s: LinearTimes {
            assemble: tm.assemble,
            order: tm.order,
            symbolic: tm.symbolic,
            factor: tm.factor,
            precondition: tm.precondition,
            solve: tm.solve,
            reactions: tm.recover,
        },
    }
}

/// The largest displacement magnitude of a field and its node label.
fn max_u(model: &Model, u: &[f64]) -> (f64, u64) {
    results::nodal_vectors(u, model.dofs_per_node())
        .iter()
        .enumerate()
        .map(|(i, v)| {
            (
                (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(),
                model.mesh.node_labels[i],
            )
        })
        .fold((0.0, 0u64), |b, x| if x.0 > b.0 { x } else { b })
}

pub(super) fn summary(
    args: &Args,
    deck: &Deck,
    run: &Run,
    t_read: f64,
    t_write: f64,
    total: f64,
) -> SolveSummary {
    let model = &deck.model;
    let mut by_type = BTreeMap::<String, usize>::new();
    for e in &model.mesh.elements {
        *by_type.entry(e.kind.name()).or_default() += 1;
    }
    let mut steps: Vec<StepSummary> = run
        .results
        .iter()
        .zip(&model.steps)
        .map(|(r, step)| match r {
            StepResult::Linear(s) => {
                let check = run.checks.get(&step.name).cloned();
                StepSummary::Linear(Box::new(linear_step(model, &step.name, s, check)))
            }
            StepResult::Nonlinear(s) => {
                let (umax, node) = max_u(model, &s.u);
                StepSummary::Nonlinear(Box::new(NonlinearStepSummary {
                    name: step.name.clone(),
                    completed: true,
                    stats: s.stats.clone(),
                    max_displacement: umax,
                    max_displacement_node: node,
                    increments: s.increments.clone(),
                }))
            }
        })
        .collect();
    if run.stopped.is_some() {
        if let Some(step) = model.steps.get(run.results.len()) {
            steps.push(StepSummary::Stopped {
                name: step.name.clone(),
                completed: false,
                increments: run.current.clone(),
            });
        }
    }
    let (umax, node) = run.results.last().map_or((0.0, 0), |r| max_u(model, r.u()));
    let (dofs, nonzeros, ordering) = match run.results.last() {
        Some(StepResult::Linear(s)) => (
            s.stats.equations,
            s.stats.nonzeros,
            s.stats.ordering.clone(),
        ),
        Some(StepResult::Nonlinear(s)) => (
            s.stats.dofs,
            s.stats.nonzeros.unwrap_or(0),
            s.stats.ordering.clone().unwrap_or_default(),
        ),
        None => (0, 0, String::new()),
    };
    let mut outputs = vec!["displacements.csv", "result.vtu", "summary.json"];
    if !run.pvd.is_empty() {
        outputs.push("result.pvd");
    }
    SolveSummary {
        deck: args.deck_label.clone().unwrap_or_else(|| args.deck.display().to_string()),
        heading: model.heading.clone(),
        completed: run.stopped.is_none(),
        stopped: run.stopped.clone(),
        nodes: model.mesh.num_nodes(),
        elements: model.mesh.elements.len(),
        elements_by_type: by_type,
        dofs,
        nonzeros,
        solver: "sparse supernodal Cholesky (faer); Newton-Raphson with line search for nonlinear steps; HHT-alpha for *DYNAMIC",
        ordering,
        threads: args.threads.unwrap_or_else(rayon::current_num_threads),
        max_displacement: umax,
        max_displacement_node: node,
        steps,
        time_s: SolveTimes {
            read: t_read,
            write: t_write,
            total,
        },
        peak_memory_mb: results::peak_memory_mb(),
        ignored_keywords: deck.ignored.clone(),
        warnings: run.warnings.clone(),
        units: "those of the deck",
        outputs,
    }
}
