//! The face stage of `maxillo demo`.

use std::path::Path;

use anyhow::Result;
use maxillo_face::atlas::AtlasParams;
use maxillo_face::contraction::{solve_muscles, Deformation};
use serde_json::json;

use super::muscle::mesh_check;
use super::muscle_outputs::write_muscle_outputs;
use super::{atlas, AtlasArgs, Resolution};

/// The demo's face stage: the atlas and the left zygomaticus major pulling with 1 N
/// (Figures 3 and 4), written to `out/face/` (atlas files) and `out/face/zygomaticus/`.
///
/// # Errors
/// When the atlas cannot be built or solved, or a file cannot be written.
pub fn demo(out: &Path) -> Result<serde_json::Value> {
    let dir = out.join("face");
    let atlas_summary = atlas(&AtlasArgs {
        out: dir.clone(),
        resolution: Resolution {
            refine: 1,
            columns: None,
            rows: None,
            layers: None,
        },
        calculix: false,
    })?;
    let params = AtlasParams::default();
    let inputs = vec![("ZYGOMATICUS_MAJOR_L".to_string(), 1.0, 0.0)];
    let run = solve_muscles(&params, &inputs, Deformation::Small)?;
    let check = mesh_check(&params, &inputs, &run)?;
    let muscle_summary = write_muscle_outputs(
        &dir.join("zygomaticus"),
        &params,
        &inputs,
        &run,
        Some(check),
    )?;
    Ok(json!({ "atlas": atlas_summary, "zygomaticus_major_1n": muscle_summary }))
}
