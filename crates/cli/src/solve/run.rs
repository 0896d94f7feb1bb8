//! What a `maxillo solve` run records as it goes: the steps' results, every converged
//! increment written as a VTU and indexed by `result.pvd`, the checks and warnings.

use std::path::PathBuf;

use anyhow::Result;
use maxillo_fem::model::Model;
use maxillo_fem::solve::analysis::{Increment, IncrementLog, StepResult};
use maxillo_io::vtu;

use super::summary::{self, write_nonlinear_vtu};
use crate::output;
use crate::progress::Progress;
use crate::results;

/// What a run writes as it goes: every converged increment's VTU, indexed by the PVD.
pub(super) struct Run<'m> {
    pub(super) model: &'m Model,
    pub(super) out: PathBuf,
    /// (time, file) of every increment written, for `result.pvd`.
    pub(super) pvd: Vec<(f64, String)>,
    pub(super) results: Vec<StepResult>,
    /// Increments of the step in progress (summary entries).
    pub(super) current: Vec<IncrementLog>,
    pub(super) stopped: Option<summary::Stopped>,
    /// The first failure to write an increment's file.
    pub(super) write_failure: Option<anyhow::Error>,
    /// Small-strain checks of the linear steps, by step name.
    pub(super) checks: std::collections::BTreeMap<String, maxillo_fem::validity::SmallStrainCheck>,
    /// Warnings for summary.json (also printed on stderr).
    pub(super) warnings: Vec<String>,
}

impl<'m> Run<'m> {
    pub(super) fn new(model: &'m Model, out: &std::path::Path) -> Self {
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
    pub(super) fn increment(&mut self, inc: &Increment<'_>, progress: &Progress) {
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

    pub(super) fn write_result_vtu(&self, path: &std::path::Path, r: &StepResult) -> Result<()> {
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
