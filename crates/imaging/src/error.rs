//! Typed errors of CT reading, writing and surface extraction.

use std::path::PathBuf;

/// What went wrong, with the file and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum ImagingError {
    /// The input path does not exist.
    #[error(
        "{path}: no such file or folder (expected a .nii/.nii.gz or .nrrd/.nhdr file or a DICOM \
         folder)"
    )]
    NotFound { path: PathBuf },
    /// An operating-system error while reading or writing.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A gzip stream that is truncated or corrupt.
    #[error("{path}: corrupt or truncated gzip stream ({source}); expected a complete gzip file")]
    Gzip {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A NIfTI header that is not what the format requires.
    #[error("{path}: invalid NIfTI-1 header: {reason}")]
    NiftiHeader { path: PathBuf, reason: String },
    /// Fewer voxel bytes than the header's dimensions call for.
    #[error(
        "{path}: the header declares {dims:?} voxels of {bytes_per_voxel} bytes ({expected} bytes \
         from offset {offset}), but the file holds only {found} bytes of voxel data"
    )]
    TooLittleData {
        path: PathBuf,
        dims: [usize; 3],
        bytes_per_voxel: usize,
        offset: usize,
        expected: usize,
        found: usize,
    },
    /// A NRRD header line that is not what the format requires.
    #[error("{path}: line {line}, field `{field}`: {reason}")]
    NrrdField {
        path: PathBuf,
        /// 1-based line number in the header.
        line: usize,
        field: String,
        reason: String,
    },
    /// A NRRD header lacking what a volume needs, or not a NRRD header at all.
    #[error("{path}: invalid NRRD header: {reason}")]
    NrrdHeader { path: PathBuf, reason: String },
    /// A header claiming more voxels than this reader accepts, or more data than the file
    /// can hold.
    #[error(
        "{path}: the header declares {dims:?} = {voxels} voxels; {reason} (a corrupt header, \
         or not the file it claims to be)"
    )]
    TooLarge {
        path: PathBuf,
        dims: Vec<usize>,
        voxels: u128,
        reason: String,
    },
    /// A voxel whose value is NaN or infinite (after rescaling and conversion to f32).
    #[error(
        "{path}: voxel {voxel:?} holds {value}, which is not a finite number (NaN and infinity \
         are not accepted as CT values; the file is corrupt or its rescale slope/intercept is)"
    )]
    NonFiniteVoxel {
        path: PathBuf,
        voxel: [usize; 3],
        value: f64,
    },
    /// A data type or encoding this reader does not handle.
    #[error("{path}: unsupported {what}")]
    Unsupported { path: PathBuf, what: String },
    /// A folder holding no readable DICOM file.
    #[error(
        "{dir}: no DICOM file found (expected a folder of DICOM CT slices with the DICM preamble)"
    )]
    NoDicom { dir: PathBuf },
    /// A DICOM file lacking an attribute or holding a malformed one.
    #[error("{path}: {reason}")]
    Dicom { path: PathBuf, reason: String },
    /// Several series in one folder; the user must pick one.
    #[error(
        "{dir}: the folder holds {} DICOM series; choose one with --series UID: {}",
        series.len(),
        series.join("; ")
    )]
    SeveralSeries { dir: PathBuf, series: Vec<String> },
    /// The requested series is not in the folder.
    #[error("{dir}: no series with SeriesInstanceUID {uid}; the folder holds: {}", available.join("; "))]
    SeriesNotFound {
        dir: PathBuf,
        uid: String,
        available: Vec<String>,
    },
    /// Slices that do not form one regular volume.
    #[error("{dir}: slices do not form a regular volume: {reason}")]
    IrregularSeries { dir: PathBuf, reason: String },
    /// A volume with no voxel on the inside of the requested iso-value.
    #[error(
        "no voxel is above the threshold {threshold} HU (the volume's values span {min} .. {max} HU); \
         expected a CT containing {what}"
    )]
    NothingAboveThreshold {
        threshold: f64,
        min: f64,
        max: f64,
        what: String,
    },
    /// Invalid parameters given to a library function.
    #[error("invalid {what}: {reason}")]
    InvalidParameter { what: String, reason: String },
}

impl ImagingError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}
