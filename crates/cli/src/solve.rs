//! `maxillo solve DECK.inp --out DIR`: solves every step of an Abaqus/CalculiX deck.
//!
//! Writes `displacements.csv` (node,ux,uy,uz with the deck's labels, full precision, last
//! step), `result.vtu` (displacement, reaction force, nodal-averaged strain and stress, von
//! Mises, element label/material/sets as cell data; `step-N.vtu` too when the deck has
//! several steps) and `summary.json` (sizes, time per phase, peak memory, maxima, solver).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use maxillo_fem::model::Procedure;
use maxillo_fem::solve::linear::{
    solve_static, Options, OrderingChoice, PrecisionChoice, StaticSolution,
};
use maxillo_fem::solve::SolveError;
use maxillo_io::deck::{self, Deck};
use serde_json::json;

use crate::output;
use crate::progress::Progress;
use crate::results;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The Abaqus/CalculiX input deck.
    pub deck: PathBuf,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Fill-reducing ordering: auto (nested dissection for 3D, minimum degree for 2D), amd, nd.
    #[arg(long, default_value = "auto")]
    pub ordering: String,
    /// Factorization arithmetic: auto (mixed for 100k equations and more), double, mixed
    /// (single-precision factor refined to double-precision accuracy).
    #[arg(long, default_value = "auto")]
    pub precision: String,
    /// Threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Adds the deck location of an element named in an engine error.
fn locate(deck: &Deck, err: SolveError) -> anyhow::Error {
    let label = match &err {
        SolveError::Element { element, .. }
        | SolveError::NoElastic { element, .. }
        | SolveError::NoDensity { element, .. }
        | SolveError::BadFace { element, .. } => Some(*element),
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
    solve_deck(args).map(|_| ())
}

/// Solves the deck and writes the outputs; returns the summary.
pub fn solve_deck(args: &Args) -> Result<serde_json::Value> {
    let t_start = Instant::now();
    let ordering = match args.ordering.to_ascii_lowercase().as_str() {
        "auto" => OrderingChoice::Auto,
        "amd" => OrderingChoice::Amd,
        "nd" | "metis" => OrderingChoice::NestedDissection,
        other => bail!("--ordering {other:?}: expected auto, amd or nd"),
    };
    let threads = args
        .threads
        .unwrap_or_else(rayon::current_num_threads)
        .max(1);
    let progress = Progress::new();

    progress.phase("reading deck");
    let t = Instant::now();
    let deck = deck::read(&args.deck)?;
    let t_read = t.elapsed().as_secs_f64();
    let model = &deck.model;
    if model.steps.is_empty() {
        bail!(
            "{}: the deck has no *STEP: nothing to solve",
            args.deck.display()
        );
    }
    let precision = match args.precision.to_ascii_lowercase().as_str() {
        "auto" => PrecisionChoice::Auto,
        "double" => PrecisionChoice::Double,
        "mixed" => PrecisionChoice::Mixed,
        other => bail!("--precision {other:?}: expected auto, double or mixed"),
    };
    let options = Options {
        ordering,
        precision,
        threads,
    };
    let mut solutions: Vec<StaticSolution> = Vec::new();
    for (i, step) in model.steps.iter().enumerate() {
        match &step.procedure {
            Procedure::Static(_) if !step.nlgeom => {}
            _ => bail!(
                "{}: step {} ({}) asks for large deformation (NLGEOM), which `maxillo solve` does not support yet",
                args.deck.display(),
                i + 1,
                step.name
            ),
        }
        progress.phase(&format!("solving step {} of {}", i + 1, model.steps.len()));
        solutions.push(solve_static(model, step, &options).map_err(|e| locate(&deck, e))?);
    }
    let last = solutions.last().ok_or_else(|| anyhow!("no step solved"))?;

    progress.phase("writing results");
    let t = Instant::now();
    output::ensure_dir(&args.out)?;
    let labels = &model.mesh.node_labels;
    let u3 = results::nodal_vectors(&last.u, last.dpn);
    maxillo_io::csv::write_displacements(&args.out.join("displacements.csv"), labels, &u3)
        .with_context(|| "cannot write displacements.csv")?;
    results::write_static_vtu(&args.out.join("result.vtu"), model, last)?;
    if solutions.len() > 1 {
        for (i, s) in solutions.iter().enumerate() {
            results::write_static_vtu(&args.out.join(format!("step-{}.vtu", i + 1)), model, s)?;
        }
    }
    let t_write = t.elapsed().as_secs_f64();
    progress.finish();

    let summary = summary(
        args,
        &deck,
        &solutions,
        t_read,
        t_write,
        t_start.elapsed().as_secs_f64(),
    );
    output::write_json(&args.out.join("summary.json"), &summary)?;
    Ok(summary)
}

fn summary(
    args: &Args,
    deck: &Deck,
    solutions: &[StaticSolution],
    t_read: f64,
    t_write: f64,
    total: f64,
) -> serde_json::Value {
    let model = &deck.model;
    let mut by_type = std::collections::BTreeMap::<String, usize>::new();
    for e in &model.mesh.elements {
        *by_type.entry(e.kind.name()).or_default() += 1;
    }
    let steps: Vec<serde_json::Value> = solutions
        .iter()
        .zip(&model.steps)
        .map(|(s, step)| {
            let st = &s.stats;
            let tm = &st.timings;
            let (umax, node) = results::max_displacement(model, s);
            json!({
                "name": step.name,
                "dofs": st.equations,
                "nonzeros": st.nonzeros,
                "factor_nonzeros": st.factor_nonzeros,
                "factor_gflop": st.factor_flops / 1e9,
                "precision": st.precision,
                "refinement_sweeps": st.refinements,
                "factor_gflop_per_s": if tm.factor > 0.0 { st.factor_flops / tm.factor / 1e9 } else { 0.0 },
                "max_displacement": umax,
                "max_displacement_node": node,
                "time_s": {
                    "assemble": tm.assemble, "order": tm.order, "symbolic": tm.symbolic,
                    "factor": tm.factor, "solve": tm.solve, "reactions": tm.recover,
                },
            })
        })
        .collect();
    let last = &solutions[solutions.len() - 1];
    let (umax, node) = results::max_displacement(model, last);
    json!({
        "deck": args.deck.display().to_string(),
        "heading": model.heading,
        "nodes": model.mesh.num_nodes(),
        "elements": model.mesh.elements.len(),
        "elements_by_type": by_type,
        "dofs": last.stats.equations,
        "nonzeros": last.stats.nonzeros,
        "solver": "sparse supernodal Cholesky (faer)",
        "ordering": last.stats.ordering,
        "threads": args.threads.unwrap_or_else(rayon::current_num_threads),
        "max_displacement": umax,
        "max_displacement_node": node,
        "steps": steps,
        "time_s": { "read": t_read, "write": t_write, "total": total },
        "peak_memory_mb": results::peak_memory_mb(),
        "ignored_keywords": deck.ignored,
        "units": "those of the deck",
        "outputs": ["displacements.csv", "result.vtu", "summary.json"],
    })
}
