//! The flags of `maxillo ct phantom`.

use std::path::PathBuf;

use clap::Args;
use maxillo_imaging::raster;

/// The grid orientation of the written volume.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum Orientation {
    /// Grid axes along +x (L), +y (P), +z (S).
    Identity,
    /// The first axis reversed (toward the patient's right): a left-handed grid.
    Flipped,
    /// Rotated 20 degrees about z and 12 degrees about x (a tilted gantry-like grid).
    Oblique,
}

impl From<Orientation> for raster::Orientation {
    fn from(o: Orientation) -> Self {
        match o {
            Orientation::Identity => raster::Orientation::Identity,
            Orientation::Flipped => raster::Orientation::Flipped,
            Orientation::Oblique => raster::Orientation::Oblique,
        }
    }
}

/// Jaw relation on the command line (Angle's classes, in Roman numerals).
#[allow(clippy::upper_case_acronyms)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ClassArg {
    #[value(name = "I")]
    I,
    #[value(name = "II")]
    II,
    #[value(name = "III")]
    III,
}

#[derive(Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct PhantomArgs {
    /// NIfTI output (.nii or .nii.gz); ground truth is written in the same folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also (or instead) write a DICOM CT series into this folder.
    #[arg(long)]
    pub dicom: Option<PathBuf>,
    /// Voxel size, mm (isotropic).
    #[arg(long, default_value_t = 1.0)]
    pub voxel: f64,
    /// Field of view "X,Y,Z" in mm, centred on the head (default: the whole head).
    #[arg(long, value_parser = parse_triple)]
    pub fov: Option<[f64; 3]>,
    /// Gaussian noise standard deviation, HU.
    #[arg(long, default_value_t = 10.0)]
    pub noise: f64,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Extra Gaussian blur (standard deviation, mm) after the box-filter partial volume.
    #[arg(long, default_value_t = 0.0)]
    pub blur: f64,
    /// Grid orientation of the written volume.
    #[arg(long, value_enum, default_value_t = Orientation::Identity)]
    pub orientation: Orientation,
    /// Also write the ground-truth surfaces skin_truth.stl and skull_truth.stl (large: about
    /// 100 MB each at the default resolution).
    #[arg(long)]
    pub truth: bool,
    /// Ground-truth surface resolution, mm (default: min(voxel / 2, 0.75)).
    #[arg(long)]
    pub truth_voxel: Option<f64>,
    /// Overall head size factor.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Nasion-menton face height, mm.
    #[arg(long, default_value_t = maxillo_face::anatomy::BASE_FACE_HEIGHT)]
    pub face_height: f64,
    /// Mandible length factor.
    #[arg(long, default_value_t = 1.0)]
    pub mandible_length: f64,
    /// Skeletal class (jaw relation).
    #[arg(long = "class", value_enum, default_value_t = ClassArg::I)]
    pub class: ClassArg,
    /// Forward projection of the bony chin, mm.
    #[arg(long, default_value_t = 0.0)]
    pub chin: f64,
    /// Factor on all soft-tissue depths.
    #[arg(long, default_value_t = 1.0)]
    pub soft_tissue: f64,
}

fn parse_triple(s: &str) -> std::result::Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|e| format!("expected three numbers X,Y,Z in mm: {e}"))?;
    if v.len() != 3 || v.iter().any(|x| x.is_nan() || *x <= 0.0) {
        return Err("expected three positive numbers X,Y,Z in mm".into());
    }
    Ok([v[0], v[1], v[2]])
}
