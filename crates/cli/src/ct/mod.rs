//! `maxillo ct ...`: synthetic head CT and surface extraction.
//!
//! - `maxillo ct phantom --out head.nii.gz [--dicom DIR]`: rasterises the parametric head
//!   into a CT volume (HU) and writes beside it the ground truth: `skin_truth.stl`,
//!   `skull_truth.stl` and `landmarks.json` (patient LPS mm).
//! - `maxillo ct surfaces CT --out DIR`: reads a NIfTI file or a DICOM folder and extracts
//!   the skin and the skull as closed, outward-oriented triangle surfaces in patient LPS mm:
//!   `skin.stl`, `skull.stl` (or `--format ply|obj|vtp`) and `summary.json`.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Subcommand;
use maxillo_imaging::surface_io::{self, SurfaceFormat};
use maxillo_imaging::TriMesh;

use crate::output::write_atomic;

mod args;
mod demo;
mod phantom;
mod surfaces;

pub use demo::demo;
pub use phantom::{phantom, ClassArg, Orientation, PhantomArgs};
pub(crate) use surfaces::read_and_extract;
pub use surfaces::{surfaces, SurfacesArgs};

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Rasterise a synthetic head into a CT volume with known surfaces.
    Phantom(PhantomArgs),
    /// Extract the skin and skull surfaces from a CT (NIfTI file or DICOM folder).
    Surfaces(SurfacesArgs),
    /// Phantom, surfaces and pictures into DIR/ct (the demo's CT stage).
    #[command(hide = true)]
    Demo {
        #[arg(long)]
        out: PathBuf,
    },
}

pub fn run(cmd: &Command) -> Result<()> {
    match cmd {
        Command::Phantom(args) => phantom(args).map(|_| ()),
        Command::Surfaces(args) => surfaces(args).map(|_| ()),
        Command::Demo { out } => {
            let summary = demo(out)?;
            println!("{}", serde_json::to_string_pretty(&summary)?);
            Ok(())
        }
    }
}

/// The last component of a path, as text.
fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into())
}

fn write_surface(path: &Path, mesh: &TriMesh, format: SurfaceFormat) -> Result<()> {
    write_atomic(path, |w| {
        surface_io::write_surface(w, mesh, format).map_err(Into::into)
    })
}
