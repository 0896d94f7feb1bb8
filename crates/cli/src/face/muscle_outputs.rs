//! What `face muscle` writes: the VTU, the displacements, the pictures and summary.json.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use maxillo_face::atlas::AtlasParams;
use maxillo_face::contraction::{MuscleRun, MuscleSolution};
use maxillo_face::muscles;

use super::muscle_summary::{
    solver_summary, LandmarkMotion, MeshCheck, MuscleLoad, MuscleSummary, MuscleTimes,
};
use super::pictures::{caption, profile_of_moving_side, save, surface, Surface};
use crate::output;
use crate::render::View;
use crate::results;
use crate::solve;

/// Writes the muscle solve's VTU, displacements, pictures and summary.json; returns the
/// summary.
pub(super) fn write_muscle_outputs(
    out: &Path,
    params: &AtlasParams,
    inputs: &[(String, f64, f64)],
    run: &MuscleRun,
    mesh: Option<(MeshCheck, Option<String>)>,
) -> Result<MuscleSummary> {
    let t = Instant::now();
    let atlas = &run.atlas;
    let model = &atlas.model;
    let u = run.solution.u();
    output::ensure_dir(out)?;
    match &run.solution {
        MuscleSolution::Linear(s) => results::write_static_vtu(&out.join("face.vtu"), model, s)?,
        MuscleSolution::Nonlinear(s) => {
            solve::write_nonlinear_vtu(&out.join("face.vtu"), model, u, Some(&s.reactions), None)?
        }
    }
    let u3 = results::nodal_vectors(u, 3);
    maxillo_io::csv::write_displacements(
        &out.join("displacements.csv"),
        &model.mesh.node_labels,
        &u3,
    )
    .context("cannot write displacements.csv")?;
    let mag: Vec<f64> = u3
        .iter()
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .collect();
    let side = profile_of_moving_side(&model.mesh.coords, &mag);
    let pictures = muscle_pictures(out, run, inputs, &mag, side)?;
    let (umax, node) =
        mag.iter()
            .zip(&model.mesh.node_labels)
            .fold(
                (0.0, 0u64),
                |best, (&m, &l)| if m > best.0 { (m, l) } else { best },
            );
    let landmarks = atlas
        .landmarks
        .iter()
        .map(|(name, &a)| {
            let motion = LandmarkMotion {
                node: model.mesh.node_labels[a],
                position: model.mesh.coords[a],
                displacement: u3[a],
                magnitude: mag[a],
            };
            (name.clone(), motion)
        })
        .collect();
    let (analysis, solver) = solver_summary(&run.solution);
    let mut warnings = Vec::new();
    let mut small_strain = None;
    if let MuscleSolution::Linear(s) = &run.solution {
        let (check, w) = results::small_strain_warnings(model, &s.u, "face muscle");
        small_strain = Some(check);
        warnings.extend(w);
    }
    let (mesh_record, mesh_warning) = mesh.unzip();
    if let Some(w) = mesh_warning.flatten() {
        eprintln!("warning: face muscle: {w}");
        warnings.push(w);
    }
    let summary = MuscleSummary {
        units: "mm, N, MPa; DICOM LPS coordinates (x left, y posterior, z superior)",
        analysis,
        force_distribution: "uniform body force along the fibres (toward the bone insertion) over the muscle volume, lumped equally on each element's nodes; magnitudes sum to the force",
        muscles: inputs
            .iter()
            .map(|(n, f, a)| MuscleLoad {
                name: n.clone(),
                sets: muscles::resolve(n).unwrap_or_default(),
                force_n: *f,
                activation: *a,
            })
            .collect(),
        params: *params,
        elements: model.mesh.elements.len(),
        nodes: model.mesh.num_nodes(),
        max_displacement: umax,
        max_displacement_node: node,
        profile_view: crate::face::view_name(side),
        landmarks,
        solver,
        small_strain_check: small_strain,
        mesh_check: mesh_record,
        warnings,
        time_s: MuscleTimes {
            generate: run.time_generate,
            solve: run.time_solve,
            write: t.elapsed().as_secs_f64(),
        },
        outputs: [
            vec!["face.vtu".to_string(), "displacements.csv".to_string()],
            pictures,
        ]
        .concat(),
    };
    output::write_json(&out.join("summary.json"), &summary)?;
    Ok(summary)
}

/// The per-vertex scalars of a surface (empty when uncoloured).
fn mag_of(s: &Surface) -> Vec<f64> {
    s.scalars.clone().unwrap_or_default()
}

/// The muscle run's pictures before and after, front and from the side that moves most.
fn muscle_pictures(
    out: &Path,
    run: &MuscleRun,
    inputs: &[(String, f64, f64)],
    mag: &[f64],
    side: View,
) -> Result<Vec<String>> {
    let atlas = &run.atlas;
    let model = &atlas.model;
    let u = run.solution.u();
    let faces = atlas.layer_outer_faces(2 * atlas.params.layers - 1);
    let before = surface(&model.mesh.coords, &faces, None, None);
    let after = surface(&model.mesh.coords, &faces, Some(u), Some(&|a| mag[a]));
    let umax_mm = mag.iter().copied().fold(0.0, f64::max);
    let note = Some(format!(
        "deformed at true scale (largest displacement {umax_mm:.3} mm); colour: displacement magnitude"
    ));
    let title = |what: &str| {
        format!(
            "{what}: {}",
            inputs
                .iter()
                .map(|(n, f, _)| format!("{n} {f} N"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    Ok(vec![
        save(
            out,
            "before_front.png",
            &before,
            View::Front,
            caption(&title("Before"), View::Front, None, None),
        )?,
        save(
            out,
            "after_front.png",
            &after,
            View::Front,
            caption(
                &title("After"),
                View::Front,
                Some((&mag_of(&after), "|u| (mm)")),
                note.clone(),
            ),
        )?,
        save(
            out,
            "before_profile.png",
            &before,
            side,
            caption(&title("Before"), side, None, None),
        )?,
        save(
            out,
            "after_profile.png",
            &after,
            side,
            caption(
                &title("After"),
                side,
                Some((&mag_of(&after), "|u| (mm)")),
                note,
            ),
        )?,
    ])
}
