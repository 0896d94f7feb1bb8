//! The flags of `maxillo solve`, checked into the engine's options before the deck is read.

use std::time::Instant;

use anyhow::{bail, Result};
use maxillo_fem::element::mass::MassKind;
use maxillo_fem::solve::linear::{Options, OrderingChoice, PrecisionChoice, SolverChoice};

use super::Args;

/// The solver options and the mass matrix of dynamic steps; `t_start` dates `--time-limit`.
pub(super) fn options(args: &Args, t_start: Instant) -> Result<(Options, MassKind)> {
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
    let options = Options {
        solver,
        ordering,
        precision,
        threads,
        max_increments,
        deadline,
        ..Options::default()
    };
    Ok((options, mass))
}
