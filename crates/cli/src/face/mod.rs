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

use anyhow::{bail, Result};
use clap::Subcommand;
use maxillo_face::atlas::AtlasParams;
use maxillo_fem::element::{Analysis, ElementType, Shape, Technique};
use maxillo_io::deck::write::WriteOptions;

mod atlas;
mod demo;
mod muscle;
mod muscle_outputs;
mod muscle_summary;
mod pictures;

pub use atlas::{atlas, AtlasArgs};
pub use demo::demo;
pub use muscle::{muscle, MuscleArgs};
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
    pub(crate) fn params(&self) -> Result<AtlasParams> {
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

pub fn run(cmd: &Command) -> Result<()> {
    match cmd {
        Command::Atlas(a) => {
            let s = atlas(a)?;
            println!(
                "face atlas: {} nodes, {} elements, {} muscles",
                s.nodes,
                s.elements,
                s.muscles.len()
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
                s.max_displacement, s.max_displacement_node, s.nodes, s.elements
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
