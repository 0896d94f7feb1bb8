//! `maxillo solve DECK.inp --out DIR`: solves every step of an Abaqus/CalculiX deck.
//!
//! Writes `displacements.csv` (node,ux,uy,uz with the deck's labels, full precision, last
//! step), `result.vtu` (displacement, reaction force, nodal-averaged strain and stress, von
//! Mises, element label/material/sets as cell data; `step-N.vtu` too when the deck has
//! several steps) and `summary.json` (sizes, time per phase, peak memory, maxima, solver).
//!
//! Nonlinear steps (`*STEP, NLGEOM` static, and `*DYNAMIC`) also write every converged
//! increment as it is reached: `step-N/increment-K.vtu` (displacement, reaction force,
//! velocity and acceleration in dynamics, Green-Lagrange strain and Cauchy stress at
//! element centres) indexed by `result.pvd` (time = the accumulated step time), and
//! `summary.json` lists each increment (size, iterations, residual and correction norms).
//! When an increment fails (no convergence at the minimum size, an inverted element, a
//! collapsing time step) the command stops with exit code 2; the increments already done
//! stay on disk and `summary.json` says `"completed": false` and where it stopped.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use maxillo_fem::model::Model;
use maxillo_fem::solve::analysis::{Analysis, IncrementLog, StepResult};
use maxillo_fem::solve::linear::StaticSolution;
use maxillo_fem::solve::SolveError;
use maxillo_io::deck::{self, Deck};
use maxillo_io::vtu::Values;

use crate::output;
use crate::progress::Progress;
use crate::results;

mod config;
mod run;
mod summary;
use run::Run;
use summary::summary;
pub(crate) use summary::write_nonlinear_vtu;

#[derive(clap::Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The Abaqus/CalculiX input deck.
    pub deck: PathBuf,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Linear solver of linear static steps: auto (conjugate gradients with algebraic
    /// multigrid for 3D models of first-order, non-hybrid elements from 20,000 equations
    /// whose materials have an effective Poisson's ratio of at most 0.45, falling back to
    /// the direct solver if they stall; direct otherwise), direct, cg.
    #[arg(long, default_value = "auto")]
    pub solver: String,
    /// Fill-reducing ordering: auto (nested dissection for 3D models of more than 3,000
    /// equations, approximate minimum degree otherwise), amd, nd.
    #[arg(long, default_value = "auto")]
    pub ordering: String,
    /// Factorization arithmetic: auto (mixed for 100k equations and more), double, mixed
    /// (single-precision factor refined to double-precision accuracy).
    #[arg(long, default_value = "auto")]
    pub precision: String,
    /// Threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Mass matrix of dynamic steps: consistent or lumped.
    #[arg(long, default_value = "consistent")]
    pub mass: String,
    /// How summary.json names the deck (default: its path).
    #[arg(skip)]
    pub deck_label: Option<String>,
    #[command(flatten)]
    pub guards: Guards,
}

/// Bounds on the work a deck may ask for.
#[derive(clap::Args, Debug, Default)]
pub struct Guards {
    /// The most increments of each nonlinear step (replaces the deck's *STEP, INC=, whose
    /// default is 100).
    #[arg(long)]
    pub max_increments: Option<usize>,
    /// Wall-clock limit in seconds for the whole solve, checked before each increment of a
    /// nonlinear step.
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// Safe mode for untrusted decks: *INCLUDE only reaches files inside the deck's folder.
    #[arg(long)]
    pub safe: bool,
}

/// Adds the deck location of an element named in an engine error.
fn locate(deck: &Deck, err: SolveError) -> anyhow::Error {
    let label = match &err {
        SolveError::Element { element, .. }
        | SolveError::NoElastic { element, .. }
        | SolveError::NoDensity { element, .. }
        | SolveError::BadFace { element, .. }
        | SolveError::Nonlinear { element, .. }
        | SolveError::Inverted { element, .. } => Some(*element),
        _ => None,
    };
    let place = label
        .and_then(|l| deck.model.mesh.elements.iter().position(|e| e.label == l))
        .and_then(|e| deck.element_location(e));
    match place {
        Some(p) => anyhow!("{p}: {err}"),
        None => anyhow!("{}: {err}", deck.files[0].display()),
    }
}

pub fn run(args: &Args) -> Result<()> {
    let s = solve_deck(args)?;
    println!(
        "solve: {} nodes, {} elements, {} dofs; largest displacement {:.6e} at node {} (deck units)",
        s.nodes, s.elements, s.dofs, s.max_displacement, s.max_displacement_node
    );
    Ok(())
}

/// Solves the deck and writes the outputs; returns the summary.
pub fn solve_deck(args: &Args) -> Result<summary::SolveSummary> {
    let t_start = Instant::now();
    let (options, mass) = config::options(args, t_start)?;
    let progress = Progress::new();

    progress.phase("reading deck");
    let t = Instant::now();
    let read_options = deck::ReadOptions {
        safe: args.guards.safe,
        ..Default::default()
    };
    let deck = deck::read_with(&args.deck, &read_options)?;
    let t_read = t.elapsed().as_secs_f64();
    let model = &deck.model;
    if model.steps.is_empty() {
        bail!(
            "{}: the deck has no *STEP: nothing to solve",
            args.deck.display()
        );
    }
    output::ensure_dir(&args.out)?;
    let mut run = Run::new(model, &args.out);
    let mut analysis = Analysis::new(model);
    let mut failure: Option<anyhow::Error> = None;
    let mut numerical_failure = false;
    for (i, step) in model.steps.iter().enumerate() {
        progress.phase(&format!("solving step {} of {}", i + 1, model.steps.len()));
        run.current.clear();
        let outcome =
            analysis.solve_step(i, &options, mass, &mut |inc| run.increment(inc, &progress));
        if let Some(e) = run.write_failure.take() {
            progress.finish();
            return Err(e);
        }
        if let Ok(StepResult::Linear(s)) = &outcome {
            let what = format!("step {} ({})", i + 1, step.name);
            let (check, w) = results::small_strain_warnings(model, &s.u, &what);
            run.checks.insert(step.name.clone(), check);
            run.warnings.extend(w);
        }
        match outcome {
            Ok(r) => run.results.push(r),
            Err(e) => {
                // A failure of the computation itself (no convergence, an element inverting
                // under load) is reported in summary.json; bad input leaves nothing behind.
                // The increment and time limits stop a run that was going: what was done stays.
                numerical_failure = matches!(
                    e,
                    SolveError::NotConverged { .. }
                        | SolveError::Inverted { .. }
                        | SolveError::TooManyIncrements { .. }
                        | SolveError::TimeLimit { .. }
                );
                let err = locate(&deck, e);
                failure = Some(anyhow!(
                    "step {} ({}): {}",
                    i + 1,
                    step.name,
                    output::paragraph(&err)
                ));
                run.stopped = Some(summary::Stopped {
                    step: i + 1,
                    step_name: step.name.clone(),
                    increments_completed: analysis.increments_completed(),
                    message: output::paragraph(&err),
                });
                break;
            }
        }
    }

    if let Some(e) = &failure {
        if !numerical_failure {
            // Bad input or a failed write: the caller removes everything written.
            progress.finish();
            return Err(anyhow!("{e}"));
        }
    }
    if let Some(last) = run.results.last() {
        output::check_finite("the displacements", last.u())?;
    }
    progress.phase("writing results");
    let t = Instant::now();
    let labels = &model.mesh.node_labels;
    if let Some(last) = run.results.last() {
        // The table and the VTU are written side by side (the table's formatting is serial);
        // a failure of the table is reported first, as when they were written in turn.
        let (csv, vtu) = rayon::join(
            || {
                let u3 = results::nodal_vectors(last.u(), model.dofs_per_node());
                maxillo_io::csv::write_displacements(
                    &args.out.join("displacements.csv"),
                    labels,
                    &u3,
                )
                .with_context(|| "cannot write displacements.csv")
            },
            || run.write_result_vtu(&args.out.join("result.vtu"), last),
        );
        csv?;
        vtu?;
        if run.results.len() > 1 {
            for (i, s) in run.results.iter().enumerate() {
                run.write_result_vtu(&args.out.join(format!("step-{}.vtu", i + 1)), s)?;
            }
        }
    }
    let t_write = t.elapsed().as_secs_f64();
    progress.finish();

    let summary = summary(
        args,
        &deck,
        &run,
        t_read,
        t_write,
        t_start.elapsed().as_secs_f64(),
    );
    output::write_json(&args.out.join("summary.json"), &summary)?;
    match failure {
        Some(e) => Err(output::KeptFailure(output::paragraph(&e)).into()),
        None => Ok(summary),
    }
}
