//! NIfTI-1 single-file volumes (`.nii`, `.nii.gz`).
//!
//! Reading follows the NIfTI-1 standard: the sform when `sform_code > 0`, else the qform
//! when `qform_code > 0`, else the voxel sizes alone (method 1); `scl_slope`/`scl_inter`
//! are applied when the slope is non-zero. NIfTI world space is RAS; it is converted to
//! DICOM LPS by negating x and y. Both byte orders are read, and gzip streams of several
//! members (as `pigz` writes) are read whole.
//!
//! Hostile headers are refused before anything is allocated: dimensions beyond
//! [`crate::MAX_VOXELS`] or beyond what the file can hold, non-finite or degenerate
//! geometry (NaN in the sform or quaternion, zero voxel sizes), a `vox_offset` inside the
//! header or its extensions, and non-finite rescaling or voxel values.

use std::path::Path;

use crate::samples::{self, SampleType};
use crate::{Affine, ImagingError, Volume};

const HEADER_SIZE: usize = 348;

/// Reads a NIfTI-1 file (gzip-compressed or not, detected from its first bytes).
///
/// # Errors
/// [`ImagingError::Io`] when the file cannot be read, [`ImagingError::Gzip`] for a corrupt
/// or truncated gzip stream, [`ImagingError::NiftiHeader`] for a header that is not
/// NIfTI-1, whose geometry is non-finite or degenerate, whose `scl_slope`/`scl_inter` are
/// not finite, or whose `vox_offset` falls inside the header or its extensions,
/// [`ImagingError::TooLarge`] when the dimensions exceed [`crate::MAX_VOXELS`] or what the
/// file can hold, [`ImagingError::TooLittleData`] when the data are shorter than the
/// header's dimensions, [`ImagingError::NonFiniteVoxel`] for a NaN or infinite voxel (or
/// one beyond the f32 range), [`ImagingError::Unsupported`] for data types other than
/// 8/16/32-bit integers and 32/64-bit floats, for NIfTI-2 and for two-file (`.hdr`/`.img`)
/// pairs.
pub fn read(path: &Path) -> Result<Volume, ImagingError> {
    let raw = std::fs::read(path).map_err(|e| ImagingError::io(path, e))?;
    let gz = samples::is_gzip(&raw);
    let head = if gz {
        samples::gunzip(path, &raw, HEADER_SIZE + 4)?
    } else {
        raw[..raw.len().min(HEADER_SIZE + 4)].to_vec()
    };
    let h = parse_header(path, &head)?;
    let nvox = samples::voxel_count(path, &h.dims)?;
    let expected = nvox * h.ty.size();
    let need = h.offset.saturating_add(expected);
    if gz {
        samples::check_fits(path, &h.dims, need, raw.len(), true)?;
    } else {
        let room = raw.len().saturating_sub(h.offset);
        samples::check_fits(path, &h.dims, expected, room, false)?;
    }
    let bytes = if gz {
        samples::gunzip(path, &raw, need)?
    } else {
        raw
    };
    check_extensions(path, &bytes, h.offset, h.swap)?;
    let found = bytes.len().saturating_sub(h.offset);
    if found < expected {
        return Err(ImagingError::TooLittleData {
            path: path.to_path_buf(),
            dims: h.dims,
            bytes_per_voxel: h.ty.size(),
            offset: h.offset,
            expected,
            found,
        });
    }
    let src = &bytes[h.offset..h.offset + expected];
    let data = samples::decode(src, h.ty, h.swap, h.slope, h.inter)
        .map_err(|e| e.into_error(path, h.dims))?;
    Volume::new(h.dims, data, h.affine)
}

fn header_err(path: &Path, reason: impl Into<String>) -> ImagingError {
    ImagingError::NiftiHeader {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

struct Reader<'a> {
    b: &'a [u8],
    swap: bool,
}

impl Reader<'_> {
    fn bytes<const N: usize>(&self, at: usize) -> [u8; N] {
        let mut a = [0u8; N];
        a.copy_from_slice(&self.b[at..at + N]);
        if self.swap {
            a.reverse();
        }
        a
    }
    fn i16(&self, at: usize) -> i16 {
        i16::from_le_bytes(self.bytes::<2>(at))
    }
    fn i32(&self, at: usize) -> i32 {
        i32::from_le_bytes(self.bytes::<4>(at))
    }
    fn f32(&self, at: usize) -> f32 {
        f32::from_le_bytes(self.bytes::<4>(at))
    }
}

/// What the header says about the voxels and their placement.
struct Header {
    dims: [usize; 3],
    ty: SampleType,
    /// Whether the file's byte order is the reverse of little-endian (it is big-endian).
    swap: bool,
    /// `vox_offset`, bytes.
    offset: usize,
    slope: f64,
    inter: f64,
    /// Voxel to LPS mm.
    affine: Affine,
}

fn parse_header(path: &Path, b: &[u8]) -> Result<Header, ImagingError> {
    if b.len() < HEADER_SIZE {
        return Err(header_err(
            path,
            format!(
                "the file holds {} bytes, fewer than the 348-byte header",
                b.len()
            ),
        ));
    }
    let le = i32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    let swap = match le {
        348 => false,
        x if x.swap_bytes() == 348 => true,
        540 | 0x1C02_0000 => {
            return Err(ImagingError::Unsupported {
                path: path.to_path_buf(),
                what: "NIfTI-2 header (expected NIfTI-1)".into(),
            })
        }
        x => return Err(header_err(path, format!("sizeof_hdr is {x}, expected 348"))),
    };
    let r = Reader { b, swap };
    let magic = &b[344..348];
    if magic == b"ni1\0" {
        return Err(ImagingError::Unsupported {
            path: path.to_path_buf(),
            what: "two-file NIfTI (.hdr/.img); expected a single .nii file".into(),
        });
    }
    if magic != b"n+1\0" {
        return Err(header_err(path, "magic is not \"n+1\""));
    }
    let dims = dimensions(path, &r)?;
    let datatype = r.i16(70);
    let ty = match datatype {
        2 => SampleType::U8,
        256 => SampleType::I8,
        4 => SampleType::I16,
        512 => SampleType::U16,
        8 => SampleType::I32,
        768 => SampleType::U32,
        16 => SampleType::F32,
        64 => SampleType::F64,
        other => {
            return Err(ImagingError::Unsupported {
                path: path.to_path_buf(),
                what: format!(
                    "NIfTI datatype {other}; expected uint8, int8, int16, uint16, int32, \
                     uint32, float32 or float64"
                ),
            })
        }
    };
    let vox_offset = r.f32(108);
    if !vox_offset.is_finite() || vox_offset < HEADER_SIZE as f32 {
        return Err(header_err(
            path,
            format!("vox_offset = {vox_offset}, expected at least 352"),
        ));
    }
    let (slope, inter) = rescale(path, &r)?;
    Ok(Header {
        dims,
        ty,
        swap,
        offset: vox_offset as usize,
        slope,
        inter,
        affine: world(path, &r)?,
    })
}

/// `dim[1..=3]`, refusing further axes of more than one sample.
fn dimensions(path: &Path, r: &Reader) -> Result<[usize; 3], ImagingError> {
    let ndim = r.i16(40);
    if !(1..=7).contains(&ndim) {
        return Err(header_err(path, format!("dim[0] = {ndim}, expected 1..7")));
    }
    let mut dims = [1usize; 3];
    for a in 0..7usize {
        let d = if a < ndim as usize {
            r.i16(42 + 2 * a)
        } else {
            1
        };
        if d < 1 {
            return Err(header_err(
                path,
                format!("dim[{}] = {d}, expected a positive size", a + 1),
            ));
        }
        if a < 3 {
            dims[a] = d as usize;
        } else if d > 1 {
            return Err(ImagingError::Unsupported {
                path: path.to_path_buf(),
                what: format!(
                    "{ndim}-dimensional image with dim[{}] = {d}; expected one 3D volume",
                    a + 1
                ),
            });
        }
    }
    Ok(dims)
}

/// `scl_slope`, `scl_inter`: `(1, 0)` when the slope is 0 (no scaling).
fn rescale(path: &Path, r: &Reader) -> Result<(f64, f64), ImagingError> {
    let (slope, inter) = (r.f32(112) as f64, r.f32(116) as f64);
    if slope == 0.0 {
        return Ok((1.0, 0.0));
    }
    if !slope.is_finite() || !inter.is_finite() {
        return Err(header_err(
            path,
            format!(
                "scl_slope = {slope}, scl_inter = {inter}: not finite numbers, so every voxel \
                 would be non-finite; expected a finite slope (0 for no scaling) and intercept"
            ),
        ));
    }
    Ok((slope, inter))
}

/// The voxel-to-LPS affine: sform, else qform, else voxel sizes; non-finite or degenerate
/// geometry is an error.
fn world(path: &Path, r: &Reader) -> Result<Affine, ImagingError> {
    let pixdim: Vec<f64> = (0..8).map(|a| r.f32(76 + 4 * a) as f64).collect();
    let sizes = [pixdim[1], pixdim[2], pixdim[3]];
    let check_sizes = |form: &str| {
        if sizes.iter().all(|&d| d.is_finite() && d > 0.0) {
            Ok(())
        } else {
            Err(header_err(
                path,
                format!(
                    "pixdim[1..=3] = {sizes:?}: the {form} needs positive, finite voxel sizes \
                     in mm"
                ),
            ))
        }
    };
    let (qform_code, sform_code) = (r.i16(252), r.i16(254));
    let ras = if sform_code > 0 {
        let mut m = [[0.0; 4]; 3];
        for row in 0..3 {
            for c in 0..4 {
                m[row][c] = r.f32(280 + 16 * row + 4 * c) as f64;
            }
        }
        if m.iter().flatten().any(|x| !x.is_finite()) {
            return Err(header_err(
                path,
                format!("the sform (srow_x, srow_y, srow_z) {m:?} holds non-finite numbers"),
            ));
        }
        Affine { m }
    } else if qform_code > 0 {
        let q = [r.f32(256), r.f32(260), r.f32(264)].map(|x| x as f64);
        let off = [r.f32(268), r.f32(272), r.f32(276)].map(|x| x as f64);
        if q.iter().chain(&off).any(|x| !x.is_finite()) {
            return Err(header_err(
                path,
                format!(
                    "the qform (quatern_b/c/d {q:?}, qoffset {off:?}) holds non-finite numbers"
                ),
            ));
        }
        check_sizes("qform")?;
        let qfac = if pixdim[0] < 0.0 { -1.0 } else { 1.0 };
        quatern_to_affine(q, off, sizes, qfac)
    } else {
        check_sizes("voxel-size geometry (no sform or qform)")?;
        let mut m = [[0.0; 4]; 3];
        for a in 0..3 {
            m[a][a] = sizes[a];
        }
        Affine { m }
    };
    let mut affine = ras;
    for c in 0..4 {
        affine.m[0][c] = -affine.m[0][c];
        affine.m[1][c] = -affine.m[1][c];
    }
    if affine.inverse().is_none() {
        return Err(header_err(
            path,
            "the voxel-to-world matrix is singular (zero voxel size or parallel axes)",
        ));
    }
    Ok(affine)
}

/// Checks that the voxel data at `offset` do not begin inside the header's extensions:
/// with the extension flag (byte 348) set, each extension's `esize` (a multiple of 16) must
/// end at or before `vox_offset`.
fn check_extensions(path: &Path, b: &[u8], offset: usize, swap: bool) -> Result<(), ImagingError> {
    let flag = b.get(HEADER_SIZE).copied().unwrap_or(0);
    if flag == 0 {
        return Ok(());
    }
    if offset < HEADER_SIZE + 4 {
        return Err(header_err(
            path,
            format!(
                "vox_offset = {offset}, but byte 348 says extensions follow the header; \
                 expected vox_offset at least 352 plus the extensions"
            ),
        ));
    }
    let r = Reader { b, swap };
    let mut at = HEADER_SIZE + 4;
    while at + 8 <= offset && at + 8 <= b.len() {
        let esize = r.i32(at);
        if esize < 16 || esize % 16 != 0 {
            return Err(header_err(
                path,
                format!(
                    "the extension at byte {at} has esize {esize}; expected a multiple of 16, \
                     at least 16"
                ),
            ));
        }
        at += esize as usize;
        if at > offset {
            return Err(header_err(
                path,
                format!(
                    "the extension ends at byte {at}, past vox_offset = {offset}: the voxel \
                     data would begin inside it"
                ),
            ));
        }
    }
    Ok(())
}

/// The NIfTI-1 qform: rotation from the quaternion (b, c, d), voxel sizes (mm, positive),
/// qfac. As in the reference implementation, a quaternion of norm above 1 is normalised.
fn quatern_to_affine(q: [f64; 3], off: [f64; 3], d: [f64; 3], qfac: f64) -> Affine {
    let [mut b, mut c, mut dd] = q;
    let mut a = 1.0 - (b * b + c * c + dd * dd);
    if a < 1e-7 {
        let s = 1.0 / (b * b + c * c + dd * dd).sqrt();
        (b, c, dd) = (b * s, c * s, dd * s);
        a = 0.0;
    } else {
        a = a.sqrt();
    }
    let r = [
        [
            a * a + b * b - c * c - dd * dd,
            2.0 * (b * c - a * dd),
            2.0 * (b * dd + a * c),
        ],
        [
            2.0 * (b * c + a * dd),
            a * a + c * c - b * b - dd * dd,
            2.0 * (c * dd - a * b),
        ],
        [
            2.0 * (b * dd - a * c),
            2.0 * (c * dd + a * b),
            a * a + dd * dd - c * c - b * b,
        ],
    ];
    let s = [d[0], d[1], qfac * d[2]];
    let mut m = [[0.0; 4]; 3];
    for row in 0..3 {
        for col in 0..3 {
            m[row][col] = r[row][col] * s[col];
        }
        m[row][3] = off[row];
    }
    Affine { m }
}

/// The qform of a (possibly improper) orthogonal-direction affine: quaternion (b, c, d),
/// qfac and voxel sizes, following `nifti_mat44_to_quatern`.
fn affine_to_quatern(ras: &Affine) -> ([f64; 3], f64, [f64; 3]) {
    let sp = ras.spacing();
    let mut r = [[0.0; 3]; 3];
    for row in 0..3 {
        for col in 0..3 {
            r[row][col] = ras.m[row][col] / sp[col];
        }
    }
    let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
        - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    let qfac = if det < 0.0 { -1.0 } else { 1.0 };
    if qfac < 0.0 {
        for row in r.iter_mut() {
            row[2] = -row[2];
        }
    }
    let trace = r[0][0] + r[1][1] + r[2][2];
    let [a, b, c, d] = if trace + 1.0 > 0.5 {
        let a = 0.5 * (trace + 1.0).sqrt();
        [
            a,
            0.25 * (r[2][1] - r[1][2]) / a,
            0.25 * (r[0][2] - r[2][0]) / a,
            0.25 * (r[1][0] - r[0][1]) / a,
        ]
    } else if 1.0 + r[0][0] - (r[1][1] + r[2][2]) > 1.0 {
        let b = 0.5 * (1.0 + r[0][0] - (r[1][1] + r[2][2])).sqrt();
        [
            0.25 * (r[2][1] - r[1][2]) / b,
            b,
            0.25 * (r[0][1] + r[1][0]) / b,
            0.25 * (r[0][2] + r[2][0]) / b,
        ]
    } else if 1.0 + r[1][1] - (r[0][0] + r[2][2]) > 1.0 {
        let c = 0.5 * (1.0 + r[1][1] - (r[0][0] + r[2][2])).sqrt();
        [
            0.25 * (r[0][2] - r[2][0]) / c,
            0.25 * (r[0][1] + r[1][0]) / c,
            c,
            0.25 * (r[1][2] + r[2][1]) / c,
        ]
    } else {
        let d = 0.5 * (1.0 + r[2][2] - (r[0][0] + r[1][1])).max(0.0).sqrt();
        [
            0.25 * (r[1][0] - r[0][1]) / d,
            0.25 * (r[0][2] + r[2][0]) / d,
            0.25 * (r[1][2] + r[2][1]) / d,
            d,
        ]
    };
    let sign = if a < 0.0 { -1.0 } else { 1.0 };
    ([b * sign, c * sign, d * sign], qfac, sp)
}

/// Writes a volume as NIfTI-1 (gzip-compressed when the name ends in `.gz`), int16 with
/// `scl_slope = 1`, values rounded and clamped to the int16 range, with both sform and
/// qform (code 1, scanner anatomical) set from the volume's affine, converted to RAS.
///
/// # Errors
/// [`ImagingError::Io`] when the file cannot be written.
pub fn write(path: &Path, vol: &Volume) -> Result<(), ImagingError> {
    let bytes = encode(vol);
    let gz = path
        .extension()
        .map(|e| e.eq_ignore_ascii_case("gz"))
        .unwrap_or(false);
    let out = if gz {
        use std::io::Write;
        let mut enc = flate2::write::GzEncoder::new(
            Vec::with_capacity(bytes.len() / 3),
            flate2::Compression::fast(),
        );
        enc.write_all(&bytes)
            .and_then(|_| enc.finish())
            .map_err(|e| ImagingError::io(path, e))?
    } else {
        bytes
    };
    std::fs::write(path, out).map_err(|e| ImagingError::io(path, e))
}

/// The bytes of a single-file NIfTI-1 image of `vol` (int16, RAS sform and qform).
pub fn encode(vol: &Volume) -> Vec<u8> {
    let mut h = vec![0u8; 352];
    let put_i16 =
        |h: &mut Vec<u8>, at: usize, v: i16| h[at..at + 2].copy_from_slice(&v.to_le_bytes());
    let put_f32 =
        |h: &mut Vec<u8>, at: usize, v: f32| h[at..at + 4].copy_from_slice(&v.to_le_bytes());
    h[0..4].copy_from_slice(&348i32.to_le_bytes());
    put_i16(&mut h, 40, 3);
    for a in 0..3 {
        put_i16(&mut h, 42 + 2 * a, vol.dims[a] as i16);
    }
    for a in 3..7 {
        put_i16(&mut h, 42 + 2 * a, 1);
    }
    put_i16(&mut h, 70, 4); // int16
    put_i16(&mut h, 72, 16);
    let mut ras = vol.affine;
    for c in 0..4 {
        ras.m[0][c] = -ras.m[0][c];
        ras.m[1][c] = -ras.m[1][c];
    }
    let (q, qfac, sp) = affine_to_quatern(&ras);
    put_f32(&mut h, 76, qfac as f32);
    for a in 0..3 {
        put_f32(&mut h, 80 + 4 * a, sp[a] as f32);
    }
    put_f32(&mut h, 108, 352.0);
    put_f32(&mut h, 112, 1.0);
    put_f32(&mut h, 116, 0.0);
    h[123] = 2 | 8; // xyzt_units: mm, s
    h[148..148 + 12].copy_from_slice(b"maxillo CT\0\0");
    put_i16(&mut h, 252, 1);
    put_i16(&mut h, 254, 1);
    for a in 0..3 {
        put_f32(&mut h, 256 + 4 * a, q[a] as f32);
        put_f32(&mut h, 268 + 4 * a, ras.m[a][3] as f32);
    }
    for row in 0..3 {
        for c in 0..4 {
            put_f32(&mut h, 280 + 16 * row + 4 * c, ras.m[row][c] as f32);
        }
    }
    h[344..348].copy_from_slice(b"n+1\0");
    h.reserve(vol.data.len() * 2);
    for &v in &vol.data {
        let x = v.round().clamp(i16::MIN as f32, i16::MAX as f32) as i16;
        h.extend_from_slice(&x.to_le_bytes());
    }
    h
}
