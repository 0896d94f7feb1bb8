//! `maxillo ct phantom`: the parametric head rasterised into a CT volume, with its ground truth.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use maxillo_face::anatomy::{Head, HeadParams, LandmarkKind, SkeletalClass};
use maxillo_face::phantom::Phantom;
use maxillo_imaging::raster;
use maxillo_imaging::surface_io::SurfaceFormat;
use maxillo_imaging::{dicom, nifti, TriMesh, Volume};
use serde::Serialize;

pub use super::args::{ClassArg, Orientation, PhantomArgs};
use super::{file_name, write_surface};
use crate::output::{write_json, FileSet, Staged};
use crate::progress::{Progress, Timings};

fn head_params(a: &PhantomArgs) -> HeadParams {
    HeadParams {
        scale: a.scale,
        face_height: a.face_height,
        mandible_length: a.mandible_length,
        skeletal_class: match a.class {
            ClassArg::I => SkeletalClass::I,
            ClassArg::II => SkeletalClass::II,
            ClassArg::III => SkeletalClass::III,
        },
        chin_prominence: a.chin,
        soft_tissue_scale: a.soft_tissue,
    }
}

/// What `ct phantom` writes into `landmarks.json` (and returns).
#[derive(Debug, Clone, Serialize)]
pub struct PhantomSummary {
    pub units: &'static str,
    pub params: HeadParams,
    pub geometry: GridInfo,
    pub noise_hu: f64,
    pub seed: u64,
    pub blur_mm: f64,
    pub truth_voxel_mm: f64,
    pub landmarks: Vec<LandmarkEntry>,
    pub soft_tissue_depths: Vec<DepthEntry>,
    pub truth: Option<TruthInfo>,
    pub timings_s: BTreeMap<String, f64>,
}

/// The voxel grid of the written volume.
#[derive(Debug, Clone, Serialize)]
pub struct GridInfo {
    pub dims: [usize; 3],
    pub voxel_mm: f64,
    pub orientation: Orientation,
    pub affine_lps_mm: [[f64; 4]; 3],
}

/// A landmark of the head, LPS mm (0.1 um).
#[derive(Debug, Clone, Serialize)]
pub struct LandmarkEntry {
    pub name: &'static str,
    pub kind: LandmarkKind,
    pub position: [f64; 3],
    pub description: &'static str,
}

/// A tabulated soft-tissue depth: what the table asks for and what the head has.
#[derive(Debug, Clone, Serialize)]
pub struct DepthEntry {
    pub site: &'static str,
    pub bone_point: [f64; 3],
    pub target_mm: f64,
    pub measured_mm: Option<f64>,
}

/// The measures of the exact surfaces (with `--truth`).
#[derive(Debug, Clone, Serialize)]
pub struct TruthInfo {
    pub skin_triangles: usize,
    pub skull_triangles: usize,
    pub skin_area_mm2: f64,
    pub skin_volume_mm3: f64,
    pub skull_volume_mm3: f64,
}

fn round(x: f64, digits: i32) -> f64 {
    let f = 10f64.powi(digits);
    (x * f).round() / f
}

fn check(a: &PhantomArgs) -> Result<()> {
    if a.out.is_none() && a.dicom.is_none() {
        bail!("ct phantom needs --out FILE.nii[.gz] and/or --dicom DIR");
    }
    if !(0.2..=10.0).contains(&a.voxel) {
        bail!(
            "--voxel {} mm: the voxel size must be 0.2 ..= 10 mm",
            a.voxel
        );
    }
    if !(a.noise.is_finite() && a.noise >= 0.0) {
        bail!(
            "--noise {} HU: a standard deviation must be finite and >= 0",
            a.noise
        );
    }
    if !(a.blur.is_finite() && a.blur >= 0.0) {
        bail!(
            "--blur {} mm: a standard deviation must be finite and >= 0",
            a.blur
        );
    }
    if let Some(t) = a.truth_voxel {
        if !(0.2..=5.0).contains(&t) {
            bail!("--truth-voxel {t} mm: the truth resolution must be 0.2 ..= 5 mm");
        }
    }
    if let Some(out) = &a.out {
        let name = out.to_string_lossy().to_ascii_lowercase();
        if !(name.ends_with(".nii") || name.ends_with(".nii.gz")) {
            bail!("{}: expected a .nii or .nii.gz output name", out.display());
        }
    }
    Ok(())
}

/// The CT of the head and its exact surfaces.
struct Scan {
    head: Head,
    params: HeadParams,
    volume: Volume,
    truth: Option<(TriMesh, TriMesh)>,
    truth_h: f64,
}

/// Builds the head, rasterises it and, with `--truth`, its exact surfaces.
fn scan(a: &PhantomArgs, times: &mut Timings, progress: &Progress) -> Result<Scan> {
    let truth_h = a.truth_voxel.unwrap_or((a.voxel / 2.0).clamp(0.2, 0.75));
    let params = head_params(a);
    let head = times
        .time("anatomy", progress, || Head::new(params))
        .context("invalid head parameters")?;
    let mut bounds = head.bounds();
    if let Some(fov) = a.fov {
        let c = [0, 1, 2].map(|k| 0.5 * (bounds.0[k] + bounds.1[k]));
        bounds = (
            [0, 1, 2].map(|k| c[k] - 0.5 * fov[k]),
            [0, 1, 2].map(|k| c[k] + 0.5 * fov[k]),
        );
    }
    let (dims, affine) = raster::grid(bounds, a.voxel, a.orientation.into());
    let nvox = dims[0] * dims[1] * dims[2];
    if nvox > 400_000_000 {
        bail!("the phantom would hold {nvox} voxels ({dims:?}); use a larger --voxel or smaller --fov");
    }
    let opt = raster::Raster {
        noise_hu: a.noise,
        seed: a.seed,
        blur_mm: a.blur,
    };
    let volume = times.time("rasterise", progress, || {
        raster::rasterise(&Phantom(&head), dims, affine, opt)
    });
    // The exact surfaces only when asked for: at fine resolutions they take gigabytes.
    let truth_bounds = head.bounds();
    let truth = if a.truth {
        let skin = times.time("skin_truth", progress, || {
            raster::truth_surface(&|p| head.skin_sdf(p), truth_bounds, truth_h)
        });
        let skull = times.time("skull_truth", progress, || {
            raster::truth_surface(&|p| head.bone_sdf(p), truth_bounds, truth_h)
        });
        Some((skin, skull))
    } else {
        None
    };
    Ok(Scan {
        head,
        params,
        volume,
        truth,
        truth_h,
    })
}

/// The summary of a scan (everything but the timings).
fn summary(a: &PhantomArgs, scan: &Scan) -> PhantomSummary {
    let head = &scan.head;
    let landmarks = head
        .landmarks()
        .iter()
        .map(|l| LandmarkEntry {
            name: l.name,
            kind: l.kind,
            position: l.position.map(|x| round(x, 4)),
            description: l.description,
        })
        .collect();
    let soft_tissue_depths = head
        .depth_controls()
        .iter()
        .filter(|c| c.tabulated)
        .map(|c| DepthEntry {
            site: c.name,
            bone_point: c.bone_point.map(|x| round(x, 4)),
            target_mm: c.target,
            measured_mm: head
                .depth_along(c.bone_point, c.normal)
                .map(|d| round(d, 3)),
        })
        .collect();
    PhantomSummary {
        units: "mm, HU; coordinates DICOM LPS (x left, y posterior, z superior)",
        params: scan.params,
        geometry: GridInfo {
            dims: scan.volume.dims,
            voxel_mm: a.voxel,
            orientation: a.orientation,
            affine_lps_mm: scan.volume.affine.m,
        },
        noise_hu: a.noise,
        seed: a.seed,
        blur_mm: a.blur,
        truth_voxel_mm: scan.truth_h,
        landmarks,
        soft_tissue_depths,
        truth: scan.truth.as_ref().map(|(skin, skull)| TruthInfo {
            skin_triangles: skin.triangles.len(),
            skull_triangles: skull.triangles.len(),
            skin_area_mm2: skin.area(),
            skin_volume_mm3: skin.volume(),
            skull_volume_mm3: skull.volume(),
        }),
        timings_s: BTreeMap::new(),
    }
}

/// Runs `ct phantom`; returns its summary (also written as `landmarks.json`).
pub fn phantom(a: &PhantomArgs) -> Result<PhantomSummary> {
    check(a)?;
    let progress = Progress::new();
    let mut times = Timings::default();
    let scan = scan(a, &mut times, &progress)?;
    let mut summary = summary(a, &scan);
    let truth_dir = match (&a.out, &a.dicom) {
        (Some(out), _) => out
            .parent()
            .map(|p| p.to_path_buf())
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or_else(|| PathBuf::from(".")),
        (None, Some(d)) => d.clone(),
        (None, None) => bail!("ct phantom needs --out FILE.nii[.gz] and/or --dicom DIR"),
    };
    // The DICOM folder is staged as a whole; the NIfTI file, the truth and landmarks.json go
    // into the NIfTI file's folder together (or into the DICOM folder when there is no NIfTI).
    let dicom_stage = a.dicom.as_deref().map(Staged::begin).transpose()?;
    let mut files = match &a.out {
        Some(_) => Some(FileSet::begin(&truth_dir)?),
        None => None,
    };
    let rename = |e: anyhow::Error, files: &Option<FileSet>| match (files, &dicom_stage) {
        (Some(f), _) => f.rename_error(e),
        (None, Some(d)) => d.rename_error(e),
        (None, None) => e,
    };
    let mut place = |name: &str| -> PathBuf {
        match (&mut files, &dicom_stage) {
            (Some(f), _) => f.path(name),
            (None, Some(d)) => d.path().join(name),
            (None, None) => PathBuf::from(name),
        }
    };
    let written = times.time("write", &progress, || -> Result<Vec<String>> {
        let mut written = Vec::new();
        if let Some(out) = &a.out {
            nifti::write(&place(&file_name(out)), &scan.volume)?;
            written.push(out.display().to_string());
        }
        if let (Some(dir), Some(stage)) = (&a.dicom, &dicom_stage) {
            let info = dicom::SeriesInfo::synthetic(a.seed, "maxillo head phantom");
            dicom::write_series(stage.path(), &scan.volume, &info)?;
            written.push(dir.display().to_string());
        }
        if let Some((skin, skull)) = &scan.truth {
            for (name, mesh) in [("skin_truth.stl", skin), ("skull_truth.stl", skull)] {
                write_surface(&place(name), mesh, SurfaceFormat::Stl)?;
                written.push(truth_dir.join(name).display().to_string());
            }
        }
        Ok(written)
    });
    let landmarks_path = place("landmarks.json");
    let written = written.map_err(|e| rename(e, &files))?;
    summary.timings_s = times.map();
    write_json(&landmarks_path, &summary).map_err(|e| rename(e, &files))?;
    if let Some(f) = files {
        f.commit()?;
    }
    if let Some(d) = dicom_stage {
        d.commit()?;
    }
    eprintln!(
        "wrote {} and {}",
        written.join(", "),
        truth_dir.join("landmarks.json").display()
    );
    Ok(summary)
}
