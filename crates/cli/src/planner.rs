//! `maxillo face planner --model M --out DIR`: factors the face model once and solves the
//! soft tissue's response to each segment's six rigid unit motions (1 mm along x, y, z;
//! 1 rad about x, y, z through the segment's default pivot, linearised). `face osteotomy
//! --response DIR` then predicts any plan as their combination in about a microsecond per
//! thousand nodes, small rotations linearised.
//!
//! DIR holds `responses.bin` (the 18 fields, little-endian f64, response after response,
//! x, y, z per node, mm per unit motion), `response.json` (its layout, the segments and
//! pivots, the model it belongs to) and `summary.json`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use maxillo_face::osteotomy::{Planner, Segment, SurgeryModel};
use serde_json::{json, Value};

use crate::output;

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// A patient model from `maxillo face match`; without it, the generic atlas.
    #[arg(long)]
    pub model: Option<PathBuf>,
}

/// Version 2: the released subnasal tissue is tied to the bone (version 1 moved it with
/// the Le Fort I segment).
const FORMAT: &str = "maxillo unit responses 2";

/// A fingerprint of the model's node positions: node count and the sum of |coordinates|.
fn fingerprint(s: &SurgeryModel) -> (usize, f64) {
    let c = &s.model.mesh.coords;
    (c.len(), c.iter().flatten().map(|x| x.abs()).sum())
}

/// `face planner`: builds and writes the responses; returns the summary.
pub fn run(a: &Args) -> Result<Value> {
    if let Some(m) = &a.model {
        if !m.is_file() {
            bail!(
                "--model {}: no such file (expected a patient.inp from `maxillo face match`)",
                m.display()
            );
        }
    }
    let t = Instant::now();
    let (_, s, name, _) = crate::osteotomy::load_model(a.model.as_deref(), None)?;
    let t_model = t.elapsed().as_secs_f64();
    let planner = Planner::build(&s)?;
    output::ensure_dir(&a.out)?;
    let mut bytes = Vec::with_capacity(8 * planner.responses.iter().map(Vec::len).sum::<usize>());
    for r in &planner.responses {
        for x in r {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
    }
    output::write_bytes(&a.out.join("responses.bin"), &bytes)?;
    let (nodes, sum) = fingerprint(&s);
    let meta = json!({
        "format": FORMAT,
        "layout": "little-endian f64; for each segment translations x, y, z (1 mm) then rotations about x, y, z (1 rad, linearised, about the pivot); 3 values per node",
        "model": name,
        "nodes": nodes,
        "coordinate_sum_mm": sum,
        "segments": planner.segments,
        "pivots_mm": planner.pivots,
        "equations": planner.equations,
        "problem": "linear static: bone-attached nodes prescribed, the soft tissue over the anterior maxilla above A point tied to the bone's tangent plane at rest, the mucosa over the teeth free (no contact)",
    });
    output::write_json(&a.out.join("response.json"), &meta)?;
    let summary = json!({
        "units": "mm, N, MPa; DICOM LPS; rotations in radians",
        "model": name,
        "nodes": nodes,
        "dofs": 3 * nodes,
        "equations": planner.equations,
        "responses": planner.responses.len(),
        "time_s": {"model": t_model, "assemble": planner.time_assemble, "factor": planner.time_factor, "unit_solves": planner.time_solve},
        "outputs": ["responses.bin", "response.json", "summary.json"],
    });
    output::write_json(&a.out.join("summary.json"), &summary)?;
    Ok(summary)
}

/// Reads the responses in `dir` for the model `s`.
///
/// # Errors
/// When the files are missing or malformed, or belong to another model.
pub fn load(dir: &Path, s: &SurgeryModel) -> Result<Planner> {
    let meta_path = dir.join("response.json");
    let text = std::fs::read_to_string(&meta_path).with_context(|| {
        format!(
            "--response {}: no response.json (write it with `maxillo face planner`)",
            dir.display()
        )
    })?;
    let meta: Value = serde_json::from_str(&text)
        .with_context(|| format!("{}: not JSON", meta_path.display()))?;
    if meta["format"] != FORMAT {
        bail!(
            "{}: not a response file of this maxillo (format {})",
            meta_path.display(),
            meta["format"]
        );
    }
    let (nodes, sum) = fingerprint(s);
    let same = meta["nodes"].as_u64() == Some(nodes as u64)
        && meta["coordinate_sum_mm"]
            .as_f64()
            .is_some_and(|x| (x - sum).abs() <= 1e-9 * sum.max(1.0));
    if !same {
        bail!("{}: the responses belong to another model ({}, {} nodes): run `maxillo face planner` with this --model", meta_path.display(), meta["model"], meta["nodes"]);
    }
    let segments: Vec<Segment> = serde_json::from_value(meta["segments"].clone())
        .with_context(|| format!("{}: bad segments", meta_path.display()))?;
    let pivots: Vec<[f64; 3]> = serde_json::from_value(meta["pivots_mm"].clone())
        .with_context(|| format!("{}: bad pivots", meta_path.display()))?;
    let bin = dir.join("responses.bin");
    let bytes = std::fs::read(&bin).with_context(|| format!("cannot read {}", bin.display()))?;
    let len = 3 * nodes;
    let count = 6 * segments.len();
    if bytes.len() != 8 * len * count || pivots.len() != segments.len() {
        bail!(
            "{}: {} bytes, expected {} ({count} responses of {len} values)",
            bin.display(),
            bytes.len(),
            8 * len * count
        );
    }
    let values: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
        .collect();
    if values.iter().any(|x| !x.is_finite()) {
        bail!("{}: a response is not finite", bin.display());
    }
    Ok(Planner {
        segments,
        pivots,
        responses: values.chunks_exact(len).map(<[f64]>::to_vec).collect(),
        equations: meta["equations"].as_u64().unwrap_or(0) as usize,
        time_assemble: 0.0,
        time_factor: 0.0,
        time_solve: 0.0,
    })
}
