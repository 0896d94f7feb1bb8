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
use maxillo_fem::element::mass::MassKind;
use maxillo_fem::model::Model;
use maxillo_fem::solve::analysis::{Analysis, Increment, IncrementLog, StepResult};
use maxillo_fem::solve::linear::{
    Options, OrderingChoice, PrecisionChoice, SolverChoice, StaticSolution,
};
use maxillo_fem::solve::SolveError;
use maxillo_io::deck::{self, Deck};
use maxillo_io::vtu::{self, Values};

use crate::output;
use crate::progress::Progress;
use crate::results;

mod summary;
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
    let ordering = match args.ordering.to_ascii_lowercase().as_str() {
        "auto" => OrderingChoice::Auto,
        "amd" => OrderingChoice::Amd,
        "nd" | "metis" => OrderingChoice::NestedDissection,
        other => bail!("--ordering {other:?}: expected auto, amd or nd"),
    };
    let threads = match args.threads {
        Some(0) => bail!("--threads 0: expected at least 1 thread"),
        Some(n) => {
            // Assembly and recovery run on rayon's pool, the factorization on faer's
            // threads: both get n. (Already built when called from `demo`: then it stays.)
            let _ = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build_global();
            n
        }
        None => rayon::current_num_threads(),
    };
    let solver = match args.solver.to_ascii_lowercase().as_str() {
        "auto" => SolverChoice::Auto,
        "direct" => SolverChoice::Direct,
        "cg" => SolverChoice::Cg,
        other => bail!("--solver {other:?}: expected auto, direct or cg"),
    };
    let precision = match args.precision.to_ascii_lowercase().as_str() {
        "auto" => PrecisionChoice::Auto,
        "double" => PrecisionChoice::Double,
        "mixed" => PrecisionChoice::Mixed,
        other => bail!("--precision {other:?}: expected auto, double or mixed"),
    };
    let mass = match args.mass.to_ascii_lowercase().as_str() {
        "consistent" => MassKind::Consistent,
        "lumped" => MassKind::Lumped,
        other => bail!("--mass {other:?}: expected consistent or lumped"),
    };
    let max_increments = match args.guards.max_increments {
        Some(0) => bail!("--max-increments 0: expected at least 1 increment"),
        n => n,
    };
    let deadline = match args.guards.time_limit {
        Some(s) if !(s.is_finite() && s > 0.0 && s < 1e9) => {
            bail!("--time-limit {s}: expected a positive number of seconds")
        }
        Some(s) => Some(t_start + std::time::Duration::from_secs_f64(s)),
        None => None,
    };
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
    let options = Options {
        solver,
        ordering,
        precision,
        threads,
        max_increments,
        deadline,
        ..Options::default()
    };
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
        let u3 = results::nodal_vectors(last.u(), model.dofs_per_node());
        maxillo_io::csv::write_displacements(&args.out.join("displacements.csv"), labels, &u3)
            .with_context(|| "cannot write displacements.csv")?;
        run.write_result_vtu(&args.out.join("result.vtu"), last)?;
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

/// What a run writes as it goes: every converged increment's VTU, indexed by the PVD.
struct Run<'m> {
    model: &'m Model,
    out: PathBuf,
    /// (time, file) of every increment written, for `result.pvd`.
    pvd: Vec<(f64, String)>,
    results: Vec<StepResult>,
    /// Increments of the step in progress (summary entries).
    current: Vec<IncrementLog>,
    stopped: Option<summary::Stopped>,
    /// The first failure to write an increment's file.
    write_failure: Option<anyhow::Error>,
    /// Small-strain checks of the linear steps, by step name.
    checks: std::collections::BTreeMap<String, maxillo_fem::validity::SmallStrainCheck>,
    /// Warnings for summary.json (also printed on stderr).
    warnings: Vec<String>,
}

impl<'m> Run<'m> {
    fn new(model: &'m Model, out: &std::path::Path) -> Self {
        Run {
            model,
            out: out.to_path_buf(),
            pvd: Vec::new(),
            results: Vec::new(),
            current: Vec::new(),
            stopped: None,
            write_failure: None,
            checks: Default::default(),
            warnings: Vec::new(),
        }
    }

    /// Shows a converged increment (a bar with the step's percentage and ETA on a terminal,
    /// one line on stderr otherwise) and writes it.
    fn increment(&mut self, inc: &Increment<'_>, progress: &Progress) {
        let step = &self.model.steps[inc.step];
        let r = inc.log;
        let fraction = if inc.step_total > 0.0 {
            r.time / inc.step_total
        } else {
            1.0
        };
        let line = format!(
            "step {} ({}) increment {}: time {:.4e} of {:.4e} ({:.0}%), {} iterations, {} cutbacks",
            inc.step + 1,
            step.name,
            r.increment,
            r.time,
            inc.step_total,
            100.0 * fraction,
            r.iterations,
            r.cutbacks
        );
        progress.fraction(fraction, &line);
        self.current.push(r.clone());
        if self.write_failure.is_none() {
            if let Err(e) = self.write_increment(inc) {
                self.write_failure = Some(e);
            }
        }
    }

    /// Writes one increment's VTU and rewrites the PVD index.
    fn write_increment(&mut self, inc: &Increment<'_>) -> Result<()> {
        let dir = self.out.join(format!("step-{}", inc.step + 1));
        output::ensure_dir(&dir)?;
        let name = format!("step-{}/increment-{}.vtu", inc.step + 1, inc.log.increment);
        write_nonlinear_vtu(&self.out.join(&name), self.model, inc.u, None, inc.va)?;
        self.pvd.push((inc.time_offset + inc.log.time, name));
        let entries: Vec<(f64, &str)> = self.pvd.iter().map(|(t, n)| (*t, n.as_str())).collect();
        vtu::write_pvd(&self.out.join("result.pvd"), &entries)?;
        Ok(())
    }

    fn write_result_vtu(&self, path: &std::path::Path, r: &StepResult) -> Result<()> {
        match r {
            StepResult::Linear(s) => results::write_static_vtu(path, self.model, s),
            StepResult::Nonlinear(s) => {
                let va = match (&s.velocity, &s.acceleration) {
                    (Some(v), Some(a)) => Some((v.as_slice(), a.as_slice())),
                    _ => None,
                };
                write_nonlinear_vtu(path, self.model, &s.u, Some(&s.reactions), va)
            }
        }
    }
}
