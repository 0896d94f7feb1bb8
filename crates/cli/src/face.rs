//! `maxillo face ...`: the generic face model (atlas) and its muscles.
//!
//! `face atlas --out DIR` builds the atlas (the paper's section III, Figure 3) and writes
//! `atlas.vtu` (sets, materials, fibres, layers as cell data), `atlas.inp` (a complete linear
//! deck: mesh, sets, materials with per-element fibre orientations, bone-attached nodes fixed,
//! one step with the left zygomaticus major pulling with 1 N), PNG renders of the skin and
//! of the muscles (front and profile, with the visible element edges) and `summary.json`
//! (sizes, mesh quality). With `--calculix` the deck uses C3D8/C3D6 instead of the hybrid
//! C3D8H/C3D6H, which CalculiX 2.20 rejects.
//!
//! `face muscle --muscle NAME --force N --out DIR` contracts a muscle (the paper's Figure 4:
//! `--muscle zygomaticus-major-left --force 1`) with bone-attached nodes fixed, solves the
//! linear problem and writes `face.vtu`, `displacements.csv`, renders before and after
//! (displacement magnitude as colour, true scale, with the visible element edges) and
//! `summary.json` (maximum displacement, every landmark's displacement, solver figures).
//! `--muscle all --activations FILE.toml` takes per-muscle forces and activations:
//!
//! ```toml
//! [[muscle]]
//! name = "zygomaticus-major"   # both sides; "zygomaticus-major-left" for one
//! force = 1.0                   # N, along the fibres toward the bone insertion
//! activation = 0.5              # 0 (rest) ..= 1 (full)
//! ```
//!
//! With `--nonlinear` the problem is solved in large deformation (`NLGEOM`): total-Lagrangian
//! Newton-Raphson over `--increments` equal load increments (cut back automatically when one
//! does not converge), passive skin neo-Hookean and the muscles the hyperelastic
//! transversely isotropic muscle law about each element's fibre, with the linear laws'
//! small-strain moduli; the forces keep their reference directions. `summary.json` then
//! lists each increment's size, iterations and residuals.
//!
//! Units: mm, N, MPa; coordinates DICOM LPS.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use maxillo_face::atlas::{Atlas, AtlasParams};
use maxillo_face::contraction::{solve_muscles, Deformation, MuscleRun, MuscleSolution};
use maxillo_face::muscles;
use maxillo_face::quality;
use maxillo_fem::element::{Analysis, ElementType, Shape, Technique};
use maxillo_io::deck::write::WriteOptions;
use maxillo_io::vtu::Values;
use serde::Deserialize;
use serde_json::json;

use crate::output;
use crate::render::{self, Caption, View};

/// The per-vertex scalars of a surface (empty when uncoloured).
fn mag_of(s: &Surface) -> Vec<f64> {
    s.scalars.clone().unwrap_or_default()
}
use crate::results;
use crate::solve;

mod muscle_outputs;
mod pictures;
use muscle_outputs::write_muscle_outputs;
use pictures::{atlas_pictures, caption, save, surface, Surface};
pub(crate) use pictures::{profile_of_moving_side, view_name};

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Build the generic face model (atlas): mesh, sets, muscles, deck, pictures.
    Atlas(AtlasArgs),
    /// Contract facial muscles on the atlas and solve (the paper's Figure 4).
    Muscle(MuscleArgs),
    /// A patient's face model: the atlas matched to the skin and skull of a CT (Figure 5).
    Match(crate::patient::MatchArgs),
    /// Orthognathic surgery on the model: an osteotomy plan and the predicted face (Figure 6).
    Osteotomy(crate::osteotomy::Args),
    /// Factor a face model once and solve its unit responses, for real-time planning.
    Planner(crate::planner::Args),
}

/// Atlas resolution flags.
#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct Resolution {
    /// Refinement factor of the default atlas in every direction (1 = the paper's two
    /// layers, 24 columns, 14 rows).
    #[arg(long, default_value_t = 1)]
    pub refine: usize,
    /// Element columns ear to ear (even); overrides --refine's.
    #[arg(long)]
    pub columns: Option<usize>,
    /// Element rows from the mandible's lower border to the infraorbital level.
    #[arg(long)]
    pub rows: Option<usize>,
    /// Element layers per tissue (dermis, hypodermis).
    #[arg(long)]
    pub layers: Option<usize>,
}

impl Resolution {
    fn params(&self) -> Result<AtlasParams> {
        if !(1..=8).contains(&self.refine) {
            bail!("--refine {}: expected 1 ..= 8", self.refine);
        }
        let base = AtlasParams::refined(self.refine);
        let p = AtlasParams {
            columns: self.columns.unwrap_or(base.columns),
            rows: self.rows.unwrap_or(base.rows),
            layers: self.layers.unwrap_or(base.layers),
            ..base
        };
        p.validate()?;
        Ok(p)
    }
}

#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct AtlasArgs {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub resolution: Resolution,
    /// Write atlas.inp with element types CalculiX accepts (C3D8, C3D6).
    #[arg(long)]
    pub calculix: bool,
}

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

pub fn run(cmd: &Command) -> Result<()> {
    match cmd {
        Command::Atlas(a) => {
            let s = atlas(a)?;
            println!(
                "face atlas: {} nodes, {} elements, {} muscles",
                s["nodes"],
                s["elements"],
                s["muscles"].as_array().map_or(0, Vec::len)
            );
            Ok(())
        }
        Command::Match(a) => {
            let s = crate::patient::run(a)?;
            println!(
                "face match: skin nodes to the CT skin mean {:.3} mm (p95 {:.3}), bone nodes to the skull mean {:.3} mm; {} invalid elements after repair",
                s.skin_distance_mm.map_or(f64::NAN, |d| d.mean),
                s.skin_distance_mm.map_or(f64::NAN, |d| d.p95),
                s.skull_distance_mm.map_or(f64::NAN, |d| d.mean),
                s.elements_invalid_after_repair
            );
            Ok(())
        }
        Command::Osteotomy(a) => {
            let s = crate::osteotomy::run(a)?;
            println!("face osteotomy: ratios {}", s["ratios"]);
            Ok(())
        }
        Command::Planner(a) => {
            let s = crate::planner::run(a)?;
            println!(
                "face planner: {} unit responses, {} equations",
                s["responses"], s["equations"]
            );
            Ok(())
        }
        Command::Muscle(a) => {
            let s = muscle(a)?;
            println!(
                "face muscle: largest displacement {:.4} mm at node {}; {} nodes, {} elements",
                s["max_displacement"].as_f64().unwrap_or(f64::NAN),
                s["max_displacement_node"],
                s["nodes"],
                s["elements"]
            );
            Ok(())
        }
    }
}

pub(crate) fn hybrid_to_full() -> WriteOptions {
    let mut o = WriteOptions::default();
    for shape in [Shape::Hex8, Shape::Wedge6] {
        let h = ElementType {
            shape,
            analysis: Analysis::Solid,
            technique: Technique::Hybrid,
        };
        let full = ElementType {
            technique: Technique::Full,
            ..h
        };
        o.rename.insert(h, full.name());
    }
    o
}

/// `face atlas`: builds and writes the atlas; returns the summary.
pub fn atlas(args: &AtlasArgs) -> Result<serde_json::Value> {
    let params = args.resolution.params()?;
    let t = Instant::now();
    let atlas = Atlas::generate(&params)?;
    let t_generate = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let options = if args.calculix {
        hybrid_to_full()
    } else {
        WriteOptions::default()
    };
    let deck = maxillo_io::deck::write::to_string(&atlas.model, &options)?;
    output::ensure_dir(&args.out)?;
    output::write_bytes(&args.out.join("atlas.inp"), deck.as_bytes())?;
    write_atlas_vtu(&args.out.join("atlas.vtu"), &atlas)?;
    let pictures = atlas_pictures(&args.out, &atlas)?;
    let t_write = t.elapsed().as_secs_f64();
    let q = quality::quality(&atlas.model);
    let summary = json!({
        "units": "mm, N, MPa; DICOM LPS coordinates",
        "params": params,
        "elements": atlas.model.mesh.elements.len(),
        "nodes": atlas.model.mesh.num_nodes(),
        "dofs": 3 * atlas.model.mesh.num_nodes(),
        "deck_element_types": if args.calculix { "C3D8, C3D6 (for CalculiX)" } else { "C3D8H, C3D6H" },
        "quality": q,
        "landmarks": landmark_positions(&atlas),
        "muscles": atlas.muscles.iter().map(|m| json!({
            "name": m.name, "elements": m.elements.len(), "insertions": m.insertions,
        })).collect::<Vec<_>>(),
        "load_step": atlas.model.steps.first().map(|s| s.name.clone()),
        "outputs": ([vec!["atlas.inp".to_string(), "atlas.vtu".to_string()], pictures].concat()),
        "time_s": { "generate": t_generate, "write": t_write },
    });
    output::write_json(&args.out.join("summary.json"), &summary)?;
    Ok(summary)
}

fn landmark_positions(atlas: &Atlas) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for (name, &n) in &atlas.landmarks {
        m.insert(
            name.clone(),
            json!({ "node": atlas.model.mesh.node_labels[n], "position": atlas.model.mesh.coords[n] }),
        );
    }
    serde_json::Value::Object(m)
}

fn write_atlas_vtu(path: &Path, atlas: &Atlas) -> Result<()> {
    let model = &atlas.model;
    let fibres: Vec<[f64; 3]> = atlas.fibres.iter().map(|f| f.unwrap_or([0.0; 3])).collect();
    let layer: Vec<i64> = atlas.element_layer.iter().map(|&l| l as i64).collect();
    let mut muscle = vec![-1i64; model.mesh.elements.len()];
    for (mi, m) in atlas.muscles.iter().enumerate() {
        for &e in &m.elements {
            muscle[e] = mi as i64;
        }
    }
    let cells = results::cell_fields(model);
    let mut cell_data: Vec<(&str, Values)> = cells
        .iter()
        .map(|(n, v)| (n.as_str(), Values::Integers(v)))
        .collect();
    cell_data.push(("fibre", Values::Vectors(&fibres)));
    cell_data.push(("layer", Values::Integers(&layer)));
    cell_data.push(("muscle", Values::Integers(&muscle)));
    let node_sets: Vec<(String, Vec<i64>)> = model
        .node_sets
        .iter()
        .map(|(name, nodes)| {
            let mut v = vec![0i64; model.mesh.num_nodes()];
            for &a in nodes {
                v[a] = 1;
            }
            (format!("nset_{name}"), v)
        })
        .collect();
    let point_data: Vec<(&str, Values)> = node_sets
        .iter()
        .map(|(n, v)| (n.as_str(), Values::Integers(v)))
        .collect();
    crate::results::write_vtu(path, &model.mesh, &point_data, &cell_data)?;
    Ok(())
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
pub fn muscle(args: &MuscleArgs) -> Result<serde_json::Value> {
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
fn mesh_check(
    params: &AtlasParams,
    inputs: &[(String, f64, f64)],
    run: &MuscleRun,
) -> Result<(serde_json::Value, Option<String>)> {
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
    let record = json!({
        "refined_elements": refined.atlas.model.mesh.elements.len(),
        "max_displacement_mm": coarse_max,
        "refined_max_displacement_mm": fine_max,
        "relative_change": change,
        "mesh_sensitive": warning.is_some(),
    });
    Ok((record, warning))
}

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
