//! `maxillo ct surfaces`: the skin and the skull of a CT as closed surfaces.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use maxillo_imaging::extract::{self, ExtractOptions, Extracted, SurfaceInfo};
use maxillo_imaging::surface_io::SurfaceFormat;
use maxillo_imaging::Volume;
use serde::Serialize;

use super::write_surface;
use crate::output::write_json;
use crate::progress::{Progress, Timings};

#[derive(Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct SurfacesArgs {
    /// CT volume: a .nii / .nii.gz file or a folder of DICOM slices.
    pub ct: PathBuf,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// SeriesInstanceUID to read when the DICOM folder holds several series.
    #[arg(long)]
    pub series: Option<String>,
    /// Air/tissue threshold for the skin, HU.
    #[arg(long, default_value_t = -300.0, allow_negative_numbers = true)]
    pub skin_threshold: f64,
    /// Bone threshold for the skull, HU.
    #[arg(long, default_value_t = 300.0, allow_negative_numbers = true)]
    pub bone_threshold: f64,
    /// Number of largest connected components to keep per surface.
    #[arg(long, default_value_t = 1)]
    pub components: usize,
    /// Fill enclosed cavities (airway, sinuses) before extraction.
    #[arg(long)]
    pub fill_cavities: bool,
    /// Taubin smoothing iterations (0: none; 0 ..= 1000). Smoothing removes the voxel
    /// staircase and keeps the enclosed volume.
    #[arg(long, default_value_t = 10)]
    pub smooth: usize,
    /// Target triangle count per surface (quadric decimation; 0: none).
    #[arg(long, default_value_t = 0)]
    pub decimate: usize,
    /// Surface file format: stl, ply, obj or vtp.
    #[arg(long, default_value = "stl")]
    pub format: String,
}

/// Shows the stages of an extraction and records their times.
struct Stages<'a> {
    times: &'a mut Timings,
    progress: &'a Progress,
}

impl extract::Observer for Stages<'_> {
    fn stage(&mut self, name: &str) {
        self.progress.phase(name);
    }
    fn fraction(&mut self, fraction: f64, line: &str) {
        self.progress.fraction_quiet(fraction, line);
    }
    fn done(&mut self, name: &str, seconds: f64) {
        self.times.record(name, seconds);
    }
}

impl SurfacesArgs {
    fn extract_options(&self) -> ExtractOptions {
        ExtractOptions {
            components: self.components,
            fill_cavities: self.fill_cavities,
            smooth: self.smooth,
            decimate: self.decimate,
        }
    }
}

/// The surfaces of `ct surfaces`: reads the CT and extracts the skin and the skull with the
/// options of `a` (its output folder is not used).
pub(crate) fn read_and_extract(
    a: &SurfacesArgs,
    times: &mut Timings,
    progress: &Progress,
) -> Result<(Volume, Extracted, Extracted)> {
    let vol = times
        .time("read", progress, || {
            maxillo_imaging::read_volume(&a.ct, a.series.as_deref())
        })
        .with_context(|| format!("cannot read the CT {}", a.ct.display()))?;
    let options = a.extract_options();
    let mut stages = Stages { times, progress };
    let mut one = |iso: f64, name: &str, what: &str| {
        extract::extract_surface(&vol, iso, name, what, &options, &mut stages)
            .with_context(|| format!("{}: cannot extract the {name}", a.ct.display()))
    };
    let skin = one(
        a.skin_threshold,
        "skin",
        "soft tissue (values above the skin threshold)",
    )?;
    let skull = one(
        a.bone_threshold,
        "skull",
        "bone (values above the bone threshold)",
    )?;
    Ok((vol, skin, skull))
}

/// What `ct surfaces` writes into `summary.json` (and returns).
#[derive(Debug, Clone, Serialize)]
pub struct SurfacesSummary {
    pub units: &'static str,
    pub inputs: SurfacesInputs,
    pub volume: VolumeInfo,
    pub skin: SurfaceInfo,
    pub skull: SurfaceInfo,
    pub timings_s: BTreeMap<String, f64>,
}

/// The options the surfaces were extracted with.
#[derive(Debug, Clone, Serialize)]
pub struct SurfacesInputs {
    pub ct: String,
    pub series: Option<String>,
    pub skin_threshold_hu: f64,
    pub bone_threshold_hu: f64,
    pub components: usize,
    pub fill_cavities: bool,
    pub smooth_iterations: usize,
    pub decimate_target: usize,
    pub format: &'static str,
}

/// The CT volume read.
#[derive(Debug, Clone, Serialize)]
pub struct VolumeInfo {
    pub dims: [usize; 3],
    pub spacing_mm: [f64; 3],
    pub affine_lps_mm: [[f64; 4]; 3],
    pub value_range_hu: [f32; 2],
}

/// Runs `ct surfaces`; returns its summary. Nothing is written unless every step succeeds.
pub fn surfaces(a: &SurfacesArgs) -> Result<SurfacesSummary> {
    let Some(format) = SurfaceFormat::parse(&a.format) else {
        bail!("--format {}: expected stl, ply, obj or vtp", a.format);
    };
    if !a.skin_threshold.is_finite() || !a.bone_threshold.is_finite() {
        bail!("thresholds must be finite numbers of HU");
    }
    if a.components == 0 {
        bail!("--components must be at least 1");
    }
    if a.smooth > 1000 {
        bail!("--smooth {}: expected 0 ..= 1000 iterations", a.smooth);
    }
    let progress = Progress::new();
    let mut times = Timings::default();
    let (vol, skin, skull) = read_and_extract(a, &mut times, &progress)?;
    let ext = format.extension();
    times.time("write", &progress, || -> Result<()> {
        write_surface(&a.out.join(format!("skin.{ext}")), &skin.mesh, format)?;
        write_surface(&a.out.join(format!("skull.{ext}")), &skull.mesh, format)
    })?;
    let (lo, hi) = vol.range();
    let summary = SurfacesSummary {
        units: "mm, mm^2, mm^3, HU, s; coordinates DICOM LPS (x left, y posterior, z superior)",
        inputs: SurfacesInputs {
            ct: a.ct.display().to_string(),
            series: a.series.clone(),
            skin_threshold_hu: a.skin_threshold,
            bone_threshold_hu: a.bone_threshold,
            components: a.components,
            fill_cavities: a.fill_cavities,
            smooth_iterations: a.smooth,
            decimate_target: a.decimate,
            format: ext,
        },
        volume: VolumeInfo {
            dims: vol.dims,
            spacing_mm: vol.affine.spacing(),
            affine_lps_mm: vol.affine.m,
            value_range_hu: [lo, hi],
        },
        skin: skin.info,
        skull: skull.info,
        timings_s: times.map(),
    };
    write_json(&a.out.join("summary.json"), &summary)?;
    Ok(summary)
}
