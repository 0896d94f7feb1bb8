//! Finiteness checks of loads and results: a load too large for double precision, or a
//! result that overflowed, is a [`SolveError::NonFinite`] naming the step and the load or
//! node, never an answer.

use super::SolveError;
use crate::model::{Model, Step};

/// A [`SolveError::NonFinite`] for the load `what` of `step`.
pub(crate) fn non_finite(step: &Step, what: String) -> SolveError {
    SolveError::NonFinite {
        step: step.name.clone(),
        what,
        hint: String::new(),
    }
}

/// Checks that the work of the loads and reactions on the displacements (twice the strain
/// energy) is finite: when it overflows, so do the strains and stresses derived from `u`,
/// even where `u` itself is still a finite number.
///
/// # Errors
/// [`SolveError::NonFinite`] naming the step's largest load.
pub fn check_work(
    model: &Model,
    step: &Step,
    f_ext: &[f64],
    reactions: &[f64],
    u: &[f64],
) -> Result<(), SolveError> {
    let work: f64 = u
        .iter()
        .zip(f_ext.iter().zip(reactions))
        .map(|(x, (f, r))| x * (f + r))
        .sum();
    if work.is_finite() {
        return Ok(());
    }
    let mut err = check_finite(model, step, f_ext, "", &[f64::NAN]).err();
    if let Some(SolveError::NonFinite { what, .. }) = &mut err {
        *what = "the strain energy (the work of the loads on the displacements)".into();
    }
    Err(err.unwrap_or(SolveError::NonFinite {
        step: step.name.clone(),
        what: "the strain energy".into(),
        hint: String::new(),
    }))
}

/// Checks that a result vector (full dof vector, `what` says which) holds finite numbers.
///
/// # Errors
/// [`SolveError::NonFinite`] naming the first node and dof that is not, and the step's
/// largest load (the usual cause: loads too large for double precision).
pub fn check_finite(
    model: &Model,
    step: &Step,
    f_ext: &[f64],
    what: &str,
    values: &[f64],
) -> Result<(), SolveError> {
    let Some(g) = values.iter().position(|v| !v.is_finite()) else {
        return Ok(());
    };
    let dpn = model.dofs_per_node();
    let label = |g: usize| model.mesh.node_labels.get(g / dpn).copied().unwrap_or(0);
    let largest = f_ext
        .iter()
        .enumerate()
        .fold(None, |best: Option<(usize, f64)>, (i, &v)| match best {
            Some((_, b)) if b >= v.abs() => best,
            _ => Some((i, v.abs())),
        });
    let hint = match largest {
        Some((i, v)) if v > 0.0 => format!(
            "the largest load of the step is {v:.3e} on node {}, dof {}: loads this large overflow double precision",
            label(i),
            i % dpn + 1
        ),
        _ => String::new(),
    };
    Err(SolveError::NonFinite {
        step: step.name.clone(),
        what: format!("{what} of node {}, dof {}", label(g), g % dpn + 1),
        hint,
    })
}
