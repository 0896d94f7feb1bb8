//! `maxillo face muscle`: muscles contracted on the atlas (the paper's Figure 4).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use maxillo_face::atlas::AtlasParams;
use maxillo_face::contraction::{solve_muscles, Deformation, MuscleRun};
use maxillo_face::muscles;
use serde::Deserialize;

use super::muscle_outputs::write_muscle_outputs;
use super::muscle_summary::{MeshCheck, MuscleSummary};
use super::Resolution;
use crate::output;
use crate::results;

#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct MuscleArgs {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Muscle (e.g. zygomaticus-major-left, ORBICULARIS_ORIS), or `all` with --activations.
    #[arg(long)]
    pub muscle: String,
    /// Force, N, along the fibres toward the bone insertion.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub force: f64,
    /// Activation, 0 (rest) ..= 1 (full): stiffens the fibres from 6.2 to 110 kPa.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub activation: f64,
    /// TOML file of per-muscle forces and activations (with --muscle all).
    #[arg(long)]
    pub activations: Option<PathBuf>,
    /// Large deformation (NLGEOM): total-Lagrangian Newton-Raphson with load increments.
    #[arg(long)]
    pub nonlinear: bool,
    /// Equal load increments of --nonlinear, 1 ..= 1000 (cut back when one fails).
    #[arg(long, default_value_t = 10, requires = "nonlinear")]
    pub increments: usize,
    /// Skip the mesh-sensitivity check (a second linear solve on the atlas refined twice in
    /// every direction; a change of the largest displacement over 10% is a warning).
    #[arg(long)]
    pub no_mesh_check: bool,
    #[command(flatten)]
    pub resolution: Resolution,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ActivationFile {
    muscle: Vec<MuscleEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MuscleEntry {
    name: String,
    #[serde(default)]
    force: f64,
    #[serde(default)]
    activation: f64,
}

/// Checked (muscle name, force N, activation) triples.
fn muscle_inputs(args: &MuscleArgs) -> Result<Vec<(String, f64, f64)>> {
    let check = |name: &str, force: f64, activation: f64, place: &str| -> Result<()> {
        muscles::resolve(name).with_context(|| place.to_string())?;
        if !(force.is_finite() && (0.0..=1000.0).contains(&force)) {
            bail!("{place}: force {force:?} N for {name} is invalid: expected 0 ..= 1000 N (it pulls along the fibres toward the bone insertion; facial muscles pull a few newtons)");
        }
        if !(0.0..=1.0).contains(&activation) {
            bail!("{place}: activation {activation} for {name} is invalid: expected 0 (rest) ..= 1 (full activation)");
        }
        Ok(())
    };
    if args.muscle.eq_ignore_ascii_case("all") {
        let Some(path) = &args.activations else {
            bail!("--muscle all needs --activations FILE.toml with the forces and activations of each muscle");
        };
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let file: ActivationFile = toml::from_str(&text).with_context(|| {
            format!(
                "{}: expected [[muscle]] tables with name, force (N), activation (0..1)",
                path.display()
            )
        })?;
        let mut out = Vec::new();
        for (k, m) in file.muscle.iter().enumerate() {
            check(
                &m.name,
                m.force,
                m.activation,
                &format!("{}: muscle entry {}", path.display(), k + 1),
            )?;
            out.push((m.name.clone(), m.force, m.activation));
        }
        if out.is_empty() {
            bail!("{}: no [[muscle]] entries", path.display());
        }
        Ok(out)
    } else {
        if args.activations.is_some() {
            bail!("--activations FILE is used with --muscle all");
        }
        check(
            &args.muscle,
            args.force,
            args.activation,
            "--muscle/--force/--activation",
        )?;
        Ok(vec![(args.muscle.clone(), args.force, args.activation)])
    }
}

/// `face muscle`: solves and writes; returns the summary.
pub fn muscle(args: &MuscleArgs) -> Result<MuscleSummary> {
    let params = args.resolution.params()?;
    let inputs = muscle_inputs(args)?;
    if !(1..=1000).contains(&args.increments) {
        bail!(
            "--increments {}: expected 1 ..= 1000 load increments for --nonlinear",
            args.increments
        );
    }
    let deformation = if args.nonlinear {
        Deformation::Large {
            increments: args.increments,
        }
    } else {
        Deformation::Small
    };
    let run = solve_muscles(&params, &inputs, deformation)?;
    output::check_finite("the muscle solve's displacements", run.solution.u())?;
    let check = if args.nonlinear || args.no_mesh_check || params.columns > 48 {
        None
    } else {
        Some(mesh_check(&params, &inputs, &run)?)
    };
    write_muscle_outputs(&args.out, &params, &inputs, &run, check)
}

/// The largest displacement magnitude of a solution, and its node label.
fn max_magnitude(model: &maxillo_fem::model::Model, u: &[f64]) -> (f64, u64) {
    results::nodal_vectors(u, 3)
        .iter()
        .zip(&model.mesh.node_labels)
        .map(|(v, &l)| ((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(), l))
        .fold((0.0, 0), |b, x| if x.0 > b.0 { x } else { b })
}

/// Mesh sensitivity: the same muscles on the atlas refined twice in every direction. Returns
/// the record for summary.json and, when the largest displacement changes by more than 10%,
/// a warning.
pub(super) fn mesh_check(
    params: &AtlasParams,
    inputs: &[(String, f64, f64)],
    run: &MuscleRun,
) -> Result<(MeshCheck, Option<String>)> {
    let fine = AtlasParams {
        columns: params.columns * 2,
        rows: params.rows * 2,
        layers: params.layers * 2,
        ..*params
    };
    let refined = solve_muscles(&fine, inputs, Deformation::Small)?;
    let (coarse_max, _) = max_magnitude(&run.atlas.model, run.solution.u());
    let (fine_max, _) = max_magnitude(&refined.atlas.model, refined.solution.u());
    let change = (coarse_max - fine_max).abs() / fine_max.max(1e-300);
    let warning = (change > 0.1).then(|| {
        format!(
            "the largest displacement changes by {:.0}% ({coarse_max:.4} -> {fine_max:.4} mm) on the atlas refined twice: the result is mesh-sensitive; use --refine 2 or more",
            100.0 * change
        )
    });
    let record = MeshCheck {
        refined_elements: refined.atlas.model.mesh.elements.len(),
        max_displacement_mm: coarse_max,
        refined_max_displacement_mm: fine_max,
        relative_change: change,
        mesh_sensitive: warning.is_some(),
    };
    Ok((record, warning))
}
