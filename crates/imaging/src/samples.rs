//! Shared pieces of the volume readers: voxel sample types and their decoding to f32,
//! the voxel-count bound, and gzip streams of any number of members.

use std::io::Read;
use std::path::Path;

use flate2::read::MultiGzDecoder;

use crate::ImagingError;

/// The largest number of voxels a reader accepts (2^31: 8 GiB of f32 values). Headers
/// claiming more are taken as corrupt rather than allocated.
pub const MAX_VOXELS: u128 = 1 << 31;

/// Deflate cannot expand data by more than about 1032:1, so a gzip stream of `n` bytes
/// holds at most this many times `n` bytes (plus a little for headers).
const MAX_DEFLATE_RATIO: u128 = 1032;

/// How voxel samples are stored in a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SampleType {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl SampleType {
    /// Bytes per sample.
    pub(crate) fn size(self) -> usize {
        match self {
            SampleType::I8 | SampleType::U8 => 1,
            SampleType::I16 | SampleType::U16 => 2,
            SampleType::I32 | SampleType::U32 | SampleType::F32 => 4,
            SampleType::I64 | SampleType::U64 | SampleType::F64 => 8,
        }
    }
}

/// The first sample whose decoded value is not finite: its linear index and value.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NonFinite {
    pub index: usize,
    pub value: f64,
}

impl NonFinite {
    /// The error naming the voxel `(i, j, k)` of a volume of dimensions `dims`.
    pub(crate) fn into_error(self, path: &Path, dims: [usize; 3]) -> ImagingError {
        let (nx, ny) = (dims[0].max(1), dims[1].max(1));
        let i = self.index;
        ImagingError::NonFiniteVoxel {
            path: path.to_path_buf(),
            voxel: [i % nx, (i / nx) % ny, i / (nx * ny)],
            value: self.value,
        }
    }
}

/// Decodes `src` (whole samples of type `ty`, big- or little-endian) to `x * slope + inter`
/// as f32. Fails on the first value that is NaN or infinite once converted to f32 (a float
/// sample that is NaN, or a float64 beyond the f32 range).
pub(crate) fn decode(
    src: &[u8],
    ty: SampleType,
    big_endian: bool,
    slope: f64,
    inter: f64,
) -> Result<Vec<f32>, NonFinite> {
    macro_rules! conv {
        ($t:ty, $n:expr) => {
            src.chunks_exact($n)
                .enumerate()
                .map(|(index, c)| {
                    let mut a = [0u8; $n];
                    a.copy_from_slice(c);
                    let x = if big_endian {
                        <$t>::from_be_bytes(a)
                    } else {
                        <$t>::from_le_bytes(a)
                    };
                    let value = x as f64 * slope + inter;
                    let v = value as f32;
                    if v.is_finite() {
                        Ok(v)
                    } else {
                        Err(NonFinite { index, value })
                    }
                })
                .collect()
        };
    }
    match ty {
        SampleType::I8 => conv!(i8, 1),
        SampleType::U8 => conv!(u8, 1),
        SampleType::I16 => conv!(i16, 2),
        SampleType::U16 => conv!(u16, 2),
        SampleType::I32 => conv!(i32, 4),
        SampleType::U32 => conv!(u32, 4),
        SampleType::I64 => conv!(i64, 8),
        SampleType::U64 => conv!(u64, 8),
        SampleType::F32 => conv!(f32, 4),
        SampleType::F64 => conv!(f64, 8),
    }
}

/// The number of voxels of `dims`, checked against [`MAX_VOXELS`].
///
/// # Errors
/// [`ImagingError::TooLarge`] when the product exceeds [`MAX_VOXELS`].
pub(crate) fn voxel_count(path: &Path, dims: &[usize]) -> Result<usize, ImagingError> {
    let voxels = dims
        .iter()
        .fold(1u128, |acc, &d| acc.saturating_mul(d as u128));
    if voxels > MAX_VOXELS {
        return Err(ImagingError::TooLarge {
            path: path.to_path_buf(),
            dims: dims.to_vec(),
            voxels,
            reason: format!("more than the {MAX_VOXELS} voxels this reader accepts"),
        });
    }
    Ok(voxels as usize)
}

/// Checks that `bytes` bytes can come out of a stored payload of `stored` bytes (raw when
/// `compressed` is false, else deflate at its largest ratio), before they are allocated.
///
/// # Errors
/// [`ImagingError::TooLarge`] when they cannot.
pub(crate) fn check_fits(
    path: &Path,
    dims: &[usize],
    bytes: usize,
    stored: usize,
    compressed: bool,
) -> Result<(), ImagingError> {
    let room = if compressed {
        (stored as u128 + 64) * MAX_DEFLATE_RATIO
    } else {
        stored as u128
    };
    if bytes as u128 > room {
        let voxels = dims
            .iter()
            .fold(1u128, |acc, &d| acc.saturating_mul(d as u128));
        return Err(ImagingError::TooLarge {
            path: path.to_path_buf(),
            dims: dims.to_vec(),
            voxels,
            reason: if compressed {
                format!(
                    "{bytes} bytes of samples cannot come out of {stored} bytes of gzip data \
                     (deflate expands at most {MAX_DEFLATE_RATIO}:1)"
                )
            } else {
                format!("{bytes} bytes of samples, but the file holds only {stored} bytes for them")
            },
        });
    }
    Ok(())
}

/// Whether `b` starts with the gzip magic bytes.
pub(crate) fn is_gzip(b: &[u8]) -> bool {
    b.len() >= 2 && b[0] == 0x1f && b[1] == 0x8b
}

/// Decompresses a gzip stream of one or more members (as `pigz` or `cat a.gz b.gz`
/// write), stopping after `limit` bytes so that a corrupt header cannot make it allocate
/// without bound.
///
/// # Errors
/// [`ImagingError::Gzip`] for a corrupt or truncated stream.
pub(crate) fn gunzip(path: &Path, src: &[u8], limit: usize) -> Result<Vec<u8>, ImagingError> {
    let mut out = Vec::with_capacity(limit.min(src.len().saturating_mul(4)));
    MultiGzDecoder::new(src)
        .take(limit as u64)
        .read_to_end(&mut out)
        .map_err(|e| ImagingError::Gzip {
            path: path.to_path_buf(),
            source: e,
        })?;
    Ok(out)
}
