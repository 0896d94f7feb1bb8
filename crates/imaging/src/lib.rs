//! CT volumes and the surfaces in them.
//!
//! - [`Volume`]: a scalar CT volume (Hounsfield units) that knows its voxel-to-patient
//!   affine in DICOM LPS millimetres; every point this crate reports is in patient LPS mm.
//! - [`nifti`]: NIfTI-1 `.nii` / `.nii.gz` reading (sform, else qform; RAS converted to LPS)
//!   and writing.
//! - [`dicom`]: DICOM CT series reading (slices sorted along the slice normal, spacing and
//!   orientation checked, rescale applied, series selection) and writing.
//! - [`marching_cubes`]: watertight, consistently oriented iso-surfaces with shared vertices.
//! - [`TriMesh`] and its clean-up: connected components, cavity filling, Taubin smoothing,
//!   quadric decimation, and measures (area, enclosed volume, Euler characteristic).
//! - [`surface_io`]: STL, PLY, OBJ and VTP surface files.

pub mod decimate;
pub mod dicom;
mod error;
pub mod marching_cubes;
pub mod mesh;
pub mod nifti;
pub mod smooth;
pub mod surface_io;
mod volume;

pub use error::ImagingError;
pub use marching_cubes::marching_cubes;
pub use mesh::TriMesh;
pub use volume::{Affine, Volume};

/// Reads a CT volume from a NIfTI-1 file (`.nii`, `.nii.gz`) or a DICOM series folder.
///
/// `series` picks a DICOM series by SeriesInstanceUID when a folder holds several; it is
/// ignored for NIfTI files.
///
/// # Errors
/// Any [`ImagingError`] of [`nifti::read`] or [`dicom::read_series`].
pub fn read_volume(path: &std::path::Path, series: Option<&str>) -> Result<Volume, ImagingError> {
    if path.is_dir() {
        dicom::read_series(path, series)
    } else if !path.exists() {
        Err(ImagingError::NotFound {
            path: path.to_path_buf(),
        })
    } else {
        nifti::read(path)
    }
}
