//! NRRD volumes (`.nrrd` with the data attached, `.nhdr` with the data in other files), the
//! format 3D Slicer writes.
//!
//! Read: magic `NRRD0001`..`NRRD0005`; `type` (8- to 64-bit integers, signed or not, float,
//! double, with all the aliases of the format: `short`, `unsigned char`, `uint16`,
//! `int16_t`, ...), `dimension` 3 (or 4 with one axis of size 1 and no space direction),
//! `sizes`, `endian`, `encoding` raw or gzip (every gzip member is read), `space`,
//! `space directions`, `space origin`, `spacings` (used when there are no space
//! directions), `byte skip` (-1 for raw: the data are the file's last bytes), `line skip`,
//! and `data file` (one file, a `%d` pattern with min, max and step, or `LIST` followed by
//! one file name a line; names are relative to the header's folder). Comments (`#`) and
//! `key:=value` pairs are skipped, as are fields that do not bear on the voxels and their
//! placement (`kinds`, `centerings`, `content`, ...).
//!
//! Space `left-posterior-superior` is patient LPS already; `right-anterior-superior` and
//! `left-anterior-superior` are converted to it. `scanner-xyz` and `3D-right-handed` carry
//! no anatomical meaning and are taken as LPS as they stand; left-handed and time spaces are
//! refused. Values are the stored numbers converted to f32, not rescaled: a NRRD holds no
//! rescale slope, so a scanner's numbers stay as they are.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use crate::samples::{self, SampleType};
use crate::{Affine, ImagingError, Volume};

/// Reads a NRRD volume: an attached `.nrrd` or a detached `.nhdr` header with its data
/// files. Positions are patient LPS mm; values are the stored samples as f32.
///
/// # Errors
/// [`ImagingError::Io`] when the header or a data file cannot be read,
/// [`ImagingError::NrrdHeader`] when the magic is missing or a required field (`type`,
/// `dimension`, `sizes`, `encoding`, the voxel size) is absent, [`ImagingError::NrrdField`]
/// naming the line and field of a malformed value, [`ImagingError::Unsupported`] for other
/// encodings, dimensions or spaces, [`ImagingError::TooLarge`] when the sizes exceed
/// [`crate::MAX_VOXELS`] or the file cannot hold them, [`ImagingError::TooLittleData`] when a
/// data file is shorter than the header implies, [`ImagingError::Gzip`] for a corrupt gzip
/// stream, and [`ImagingError::NonFiniteVoxel`] for a NaN or infinite sample.
pub fn read(path: &Path) -> Result<Volume, ImagingError> {
    let bytes = std::fs::read(path).map_err(|e| ImagingError::io(path, e))?;
    let h = parse_header(path, &bytes)?;
    let (dims, affine) = geometry(path, &h)?;
    let nvox = samples::voxel_count(path, &dims)?;
    let size = h.ty.size();
    let data = match &h.data {
        DataFiles::Attached => {
            samples::check_fits(path, &dims, nvox * size, bytes.len() - h.end, h.gzip)?;
            payload(path, &h, &bytes[h.end..], dims, nvox * size)?
        }
        DataFiles::Detached(files) => {
            let chunk_dims = chunk_dims(path, &h, dims, files.len())?;
            let chunk = chunk_dims.iter().product::<usize>() * size;
            let mut all = Vec::with_capacity(nvox * size);
            for f in files {
                let len = std::fs::metadata(f)
                    .map_err(|e| ImagingError::io(f, e))?
                    .len() as usize;
                samples::check_fits(f, &chunk_dims, chunk, len, h.gzip)?;
                let b = std::fs::read(f).map_err(|e| ImagingError::io(f, e))?;
                all.extend_from_slice(&payload(f, &h, &b, chunk_dims, chunk)?);
            }
            all
        }
    };
    let big = h.big_endian.unwrap_or(false);
    let values =
        samples::decode(&data, h.ty, big, 1.0, 0.0).map_err(|e| e.into_error(path, dims))?;
    Volume::new(dims, values, affine)
}

/// Whether `b` starts with the NRRD magic (`NRRD000` and a version digit).
pub(crate) fn has_magic(b: &[u8]) -> bool {
    b.len() >= 8 && &b[..7] == b"NRRD000" && b[7].is_ascii_digit()
}

/// Where the samples are.
enum DataFiles {
    /// After the header's blank line, in the same file.
    Attached,
    /// In these files, in order, each holding an equal share of the samples.
    Detached(Vec<PathBuf>),
}

/// The fields that bear on the voxels and their placement.
struct Header {
    ty: SampleType,
    sizes: Vec<usize>,
    big_endian: Option<bool>,
    gzip: bool,
    /// Sign flips taking the header's space to LPS (x, y, z).
    to_lps: [f64; 3],
    /// One entry per axis; `None` for an axis with direction `none`.
    directions: Option<(usize, Vec<Option<[f64; 3]>>)>,
    origin: Option<[f64; 3]>,
    spacings: Option<(usize, Vec<f64>)>,
    byte_skip: i64,
    line_skip: usize,
    /// With `data file`, its line and the number of axes per file (`subdim`), if given.
    data: DataFiles,
    subdim: Option<(usize, usize)>,
    /// Byte offset just after the header (the attached data).
    end: usize,
}

fn field_err(path: &Path, line: usize, field: &str, reason: impl Into<String>) -> ImagingError {
    ImagingError::NrrdField {
        path: path.to_path_buf(),
        line,
        field: field.to_string(),
        reason: reason.into(),
    }
}

fn header_err(path: &Path, reason: impl Into<String>) -> ImagingError {
    ImagingError::NrrdHeader {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Splits the header into lines: `(line number, text)`, and the offset after the header
/// (`None` when no blank line ends it before the end of the file).
fn header_lines(
    path: &Path,
    b: &[u8],
) -> Result<(Vec<(usize, String)>, Option<usize>), ImagingError> {
    let mut lines = Vec::new();
    let mut at = 0;
    let mut n = 0;
    while at < b.len() {
        let end = b[at..]
            .iter()
            .position(|&c| c == b'\n')
            .map_or(b.len(), |p| at + p);
        let raw = &b[at..end];
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        n += 1;
        at = (end + 1).min(b.len());
        if raw.is_empty() {
            return Ok((lines, Some(at)));
        }
        let text = std::str::from_utf8(raw)
            .map_err(|_| field_err(path, n, "(line)", "not text; expected `field: value`"))?;
        lines.push((n, text.to_string()));
    }
    Ok((lines, None))
}

fn parse_header(path: &Path, b: &[u8]) -> Result<Header, ImagingError> {
    if !has_magic(b) {
        return Err(header_err(
            path,
            "the file does not start with the magic NRRD0001..NRRD0005",
        ));
    }
    let (lines, end) = header_lines(path, b)?;
    let mut h = Header {
        ty: SampleType::U8,
        sizes: Vec::new(),
        big_endian: None,
        gzip: false,
        to_lps: [1.0; 3],
        directions: None,
        origin: None,
        spacings: None,
        byte_skip: 0,
        line_skip: 0,
        data: DataFiles::Attached,
        subdim: None,
        end: end.unwrap_or(b.len()),
    };
    let mut req = Required::default();
    let mut rest = lines.iter().skip(1);
    while let Some((n, text)) = rest.next() {
        let pair = text.find(":=");
        if text.starts_with('#') || pair.is_some_and(|p| text.find(':').is_none_or(|q| p <= q)) {
            continue;
        }
        let Some((key, value)) = text.split_once(':') else {
            return Err(field_err(path, *n, text, "expected `field: value`"));
        };
        let key = key.trim().to_ascii_lowercase();
        read_field(path, *n, &key, value.trim(), &mut h, &mut req, &mut rest)?;
    }
    let Required {
        ty,
        dimension,
        sizes,
        encoding,
    } = req;
    h.ty = ty.ok_or_else(|| header_err(path, "no `type` field"))?;
    let (dn, dimension) = dimension.ok_or_else(|| header_err(path, "no `dimension` field"))?;
    let (sn, sizes) = sizes.ok_or_else(|| header_err(path, "no `sizes` field"))?;
    if sizes.len() != dimension {
        return Err(field_err(
            path,
            sn,
            "sizes",
            format!(
                "{} sizes for `dimension: {dimension}` (line {dn})",
                sizes.len()
            ),
        ));
    }
    h.sizes = sizes;
    let (en, encoding) = encoding.ok_or_else(|| header_err(path, "no `encoding` field"))?;
    h.gzip = match encoding.as_str() {
        "raw" => false,
        "gzip" | "gz" => true,
        other => {
            return Err(ImagingError::Unsupported {
                path: path.to_path_buf(),
                what: format!("NRRD encoding `{other}` (line {en}); expected raw or gzip"),
            })
        }
    };
    if end.is_none() && matches!(h.data, DataFiles::Attached) {
        return Err(header_err(
            path,
            "no `data file` field, and no blank line ending the header before attached data",
        ));
    }
    if h.byte_skip == -1 && h.gzip {
        return Err(header_err(
            path,
            "`byte skip: -1` is only defined for raw encoding, not gzip",
        ));
    }
    if h.ty.size() > 1 && h.big_endian.is_none() {
        return Err(header_err(
            path,
            "no `endian` field, which samples of more than one byte need",
        ));
    }
    Ok(h)
}

/// The fields every header must have, with their line numbers.
#[derive(Default)]
struct Required {
    ty: Option<SampleType>,
    dimension: Option<(usize, usize)>,
    sizes: Option<(usize, Vec<usize>)>,
    encoding: Option<(usize, String)>,
}

/// Reads one `key: value` field (line `n`) into `h` or `req`; `data file: LIST` also takes
/// the remaining lines.
fn read_field<'a>(
    path: &Path,
    n: usize,
    key: &str,
    value: &str,
    h: &mut Header,
    req: &mut Required,
    rest: &mut impl Iterator<Item = &'a (usize, String)>,
) -> Result<(), ImagingError> {
    let err = |reason: String| field_err(path, n, key, reason);
    match key {
        "type" => req.ty = Some(sample_type(value).ok_or_else(|| err(type_reason(value)))?),
        "dimension" => req.dimension = Some((n, uint(value).ok_or_else(|| err(num(value)))?)),
        "sizes" => {
            let s = value
                .split_whitespace()
                .map(uint)
                .collect::<Option<Vec<_>>>();
            match s {
                Some(s) if !s.is_empty() && !s.contains(&0) => req.sizes = Some((n, s)),
                _ => return Err(err(format!("`{value}`: expected positive integers"))),
            }
        }
        "endian" => {
            h.big_endian = Some(match value {
                "little" => false,
                "big" => true,
                _ => return Err(err(format!("`{value}`: expected `little` or `big`"))),
            })
        }
        "encoding" => req.encoding = Some((n, value.to_string())),
        "space" => h.to_lps = space(path, n, value)?,
        "space dimension" if uint(value) != Some(3) => {
            return Err(ImagingError::Unsupported {
                path: path.to_path_buf(),
                what: format!("space dimension {value} (line {n}); expected 3"),
            })
        }
        "space directions" => h.directions = Some((n, directions(value).map_err(err)?)),
        "space origin" => h.origin = Some(vector(value).map_err(err)?),
        "spacings" => {
            let s: Option<Vec<f64>> = value.split_whitespace().map(float).collect();
            let s = s.ok_or_else(|| err(format!("`{value}`: expected numbers (nan allowed)")))?;
            h.spacings = Some((n, s));
        }
        "byte skip" => {
            h.byte_skip = value
                .parse::<i64>()
                .ok()
                .filter(|&s| s >= -1)
                .ok_or_else(|| err(format!("`{value}`: expected -1 or a byte count")))?
        }
        "line skip" => h.line_skip = uint(value).ok_or_else(|| err(num(value)))?,
        "data file" | "datafile" => {
            let (files, subdim) = data_files(path, n, value, rest)?;
            h.data = DataFiles::Detached(files);
            h.subdim = subdim.map(|s| (n, s));
        }
        _ => {}
    }
    Ok(())
}

fn num(value: &str) -> String {
    format!("`{value}`: expected a non-negative integer")
}

fn uint(s: &str) -> Option<usize> {
    s.trim().parse::<usize>().ok()
}

fn float(s: &str) -> Option<f64> {
    s.trim().parse::<f64>().ok()
}

fn type_reason(value: &str) -> String {
    format!(
        "`{value}`: expected a NRRD sample type (int8 .. uint64, float, double, or an alias \
         such as short, unsigned char, int16_t)"
    )
}

/// The sample type of a `type:` value, with every alias the format defines.
fn sample_type(value: &str) -> Option<SampleType> {
    let v = value.split_whitespace().collect::<Vec<_>>().join(" ");
    Some(match v.as_str() {
        "signed char" | "int8" | "int8_t" => SampleType::I8,
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => SampleType::U8,
        "short" | "short int" | "signed short" | "signed short int" | "int16" | "int16_t" => {
            SampleType::I16
        }
        "ushort" | "unsigned short" | "unsigned short int" | "uint16" | "uint16_t" => {
            SampleType::U16
        }
        "int" | "signed int" | "int32" | "int32_t" => SampleType::I32,
        "uint" | "unsigned int" | "uint32" | "uint32_t" => SampleType::U32,
        "longlong"
        | "long long"
        | "long long int"
        | "signed long long"
        | "signed long long int"
        | "int64"
        | "int64_t" => SampleType::I64,
        "ulonglong" | "unsigned long long" | "unsigned long long int" | "uint64" | "uint64_t" => {
            SampleType::U64
        }
        "float" => SampleType::F32,
        "double" => SampleType::F64,
        _ => return None,
    })
}

/// The per-axis sign flips taking a NRRD `space` to LPS.
fn space(path: &Path, line: usize, value: &str) -> Result<[f64; 3], ImagingError> {
    match value.to_ascii_lowercase().as_str() {
        "left-posterior-superior" | "lps" => Ok([1.0, 1.0, 1.0]),
        "right-anterior-superior" | "ras" => Ok([-1.0, -1.0, 1.0]),
        "left-anterior-superior" | "las" => Ok([1.0, -1.0, 1.0]),
        "scanner-xyz" | "3d-right-handed" => Ok([1.0, 1.0, 1.0]),
        _ => Err(ImagingError::Unsupported {
            path: path.to_path_buf(),
            what: format!(
                "NRRD space `{value}` (line {line}); expected left-posterior-superior, \
                 right-anterior-superior, left-anterior-superior, scanner-xyz or \
                 3D-right-handed"
            ),
        }),
    }
}

/// A vector `(x,y,z)` of finite numbers.
fn vector(s: &str) -> Result<[f64; 3], String> {
    let bad = || format!("`{s}`: expected a vector (x,y,z) of three finite numbers");
    let inner = s
        .trim()
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .ok_or_else(bad)?;
    let v: Vec<f64> = inner
        .split(',')
        .map(float)
        .collect::<Option<_>>()
        .ok_or_else(bad)?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([x, y, z]),
        _ => Err(bad()),
    }
}

/// `space directions`: one `(x,y,z)` or `none` per axis.
fn directions(s: &str) -> Result<Vec<Option<[f64; 3]>>, String> {
    let mut out = Vec::new();
    let mut rest = s.trim();
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("none") {
            out.push(None);
            rest = r.trim_start();
        } else if rest.starts_with('(') {
            let close = rest
                .find(')')
                .ok_or_else(|| format!("`{s}`: unclosed `(`"))?;
            out.push(Some(vector(&rest[..=close])?));
            rest = rest[close + 1..].trim_start();
        } else {
            return Err(format!("`{s}`: expected vectors (x,y,z) or `none`"));
        }
    }
    Ok(out)
}

/// The files a `data file:` value names, and its `subdim`, if any. `LIST` takes the
/// remaining header lines as file names.
fn data_files<'a>(
    path: &Path,
    line: usize,
    value: &str,
    rest: &mut impl Iterator<Item = &'a (usize, String)>,
) -> Result<(Vec<PathBuf>, Option<usize>), ImagingError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let resolve = |name: &str| {
        let p = Path::new(name);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            dir.join(p)
        }
    };
    let err = |reason: String| field_err(path, line, "data file", reason);
    let words: Vec<&str> = value.split_whitespace().collect();
    let subdim = |w: Option<&&str>| -> Result<Option<usize>, ImagingError> {
        w.map(|s| uint(s).ok_or_else(|| err(format!("subdim `{s}`: expected an integer"))))
            .transpose()
    };
    if words.first() == Some(&"LIST") {
        let files: Vec<PathBuf> = rest.map(|(_, name)| resolve(name.trim())).collect();
        if files.is_empty() {
            return Err(err("`LIST` with no file names on the lines after it".into()));
        }
        return Ok((files, subdim(words.get(1))?));
    }
    if words.len() >= 4 && value.contains('%') {
        let bad = |w: &str| err(format!("`{w}`: expected an integer (format min max step)"));
        let int = |w: &str| w.parse::<i64>().map_err(|_| bad(w));
        let (min, max, step) = (int(words[1])?, int(words[2])?, int(words[3])?);
        if step == 0 || (max - min).signum() * step.signum() < 0 {
            return Err(err(format!(
                "min {min}, max {max}, step {step} never reach max"
            )));
        }
        let count = (max - min) / step + 1;
        if count > 1 << 20 {
            return Err(err(format!("{count} data files; expected fewer")));
        }
        let files = (0..count)
            .map(|i| format_index(words[0], min + i * step).map(|n| resolve(&n)))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| err(format!("`{}`: expected one %d in the name", words[0])))?;
        return Ok((files, subdim(words.get(4))?));
    }
    Ok((vec![resolve(value)], None))
}

/// `printf`-style formatting of one integer into a name: `%d`, `%03d`, `%5d`.
fn format_index(pattern: &str, i: i64) -> Option<String> {
    let start = pattern.find('%')?;
    let spec = &pattern[start + 1..];
    let d = spec.find('d')?;
    let flags = &spec[..d];
    if !flags.chars().all(|c| c.is_ascii_digit()) {
        return None;
    }
    let width = flags.parse::<usize>().unwrap_or(0);
    let num = if flags.starts_with('0') {
        format!("{i:0width$}")
    } else {
        format!("{i:width$}")
    };
    let tail = &spec[d + 1..];
    if tail.contains('%') {
        return None;
    }
    Some(format!("{}{num}{tail}", &pattern[..start]))
}

/// The three spatial axes' sizes and the voxel-to-LPS affine.
fn geometry(path: &Path, h: &Header) -> Result<([usize; 3], Affine), ImagingError> {
    let nd = h.sizes.len();
    // Per axis: its step vector in the header's space, if it is spatial.
    let steps: Vec<Option<[f64; 3]>> = if let Some((line, d)) = &h.directions {
        if d.len() != nd {
            return Err(field_err(
                path,
                *line,
                "space directions",
                format!("{} entries for {nd} axes", d.len()),
            ));
        }
        d.clone()
    } else if let Some((line, s)) = &h.spacings {
        if s.len() != nd {
            return Err(field_err(
                path,
                *line,
                "spacings",
                format!("{} entries for {nd} axes", s.len()),
            ));
        }
        let mut spatial = 0;
        let mut steps = Vec::with_capacity(nd);
        for &x in s {
            if x.is_nan() {
                steps.push(None);
            } else if x.is_finite() && x > 0.0 && spatial < 3 {
                let mut v = [0.0; 3];
                v[spatial] = x;
                spatial += 1;
                steps.push(Some(v));
            } else {
                return Err(field_err(
                    path,
                    *line,
                    "spacings",
                    format!("{x}: expected a positive voxel size in mm (or nan)"),
                ));
            }
        }
        steps
    } else {
        return Err(header_err(
            path,
            "neither `space directions` nor `spacings`: the voxel size is unknown",
        ));
    };
    let spatial: Vec<usize> = (0..nd).filter(|&a| steps[a].is_some()).collect();
    let extra_ok = (0..nd).all(|a| steps[a].is_some() || h.sizes[a] == 1);
    if spatial.len() != 3 || !extra_ok {
        return Err(ImagingError::Unsupported {
            path: path.to_path_buf(),
            what: format!(
                "NRRD of {nd} axes with sizes {:?}, {} of them spatial; expected a 3D volume \
                 (a further axis is accepted when its size is 1)",
                h.sizes,
                spatial.len()
            ),
        });
    }
    let dims = [0, 1, 2].map(|c| h.sizes[spatial[c]]);
    let origin = h.origin.unwrap_or([0.0; 3]);
    let mut m = [[0.0; 4]; 3];
    for r in 0..3 {
        for c in 0..3 {
            m[r][c] = h.to_lps[r] * steps[spatial[c]].map_or(0.0, |v| v[r]);
        }
        m[r][3] = h.to_lps[r] * origin[r];
    }
    let affine = Affine { m };
    if affine.inverse().is_none() {
        let line = h.directions.as_ref().map_or(0, |d| d.0);
        return Err(field_err(
            path,
            line,
            "space directions",
            "the axes are degenerate (a zero vector, or two parallel axes)",
        ));
    }
    Ok((dims, affine))
}

/// The dimensions of the share of the volume each of `n` data files holds.
fn chunk_dims(
    path: &Path,
    h: &Header,
    dims: [usize; 3],
    n: usize,
) -> Result<[usize; 3], ImagingError> {
    let slices = dims[0] * dims[1];
    if n == 0 || (dims[2] / n) * n != dims[2] {
        return Err(header_err(
            path,
            format!(
                "{n} data files cannot hold equal shares of {} slices",
                dims[2]
            ),
        ));
    }
    let chunk = [dims[0], dims[1], dims[2] / n];
    if let Some((line, sub)) = h.subdim {
        let per_file: usize = h.sizes.iter().take(sub).product();
        if sub == 0 || sub > h.sizes.len() || per_file != slices * chunk[2] {
            return Err(field_err(
                path,
                line,
                "data file",
                format!(
                    "subdim {sub} means {per_file} samples per file, but {n} files share {} \
                     samples",
                    slices * dims[2]
                ),
            ));
        }
    }
    Ok(chunk)
}

/// The `bytes` bytes of samples in one data file's contents `b`, after `line skip`,
/// decompression and `byte skip`.
fn payload(
    path: &Path,
    h: &Header,
    b: &[u8],
    dims: [usize; 3],
    bytes: usize,
) -> Result<Vec<u8>, ImagingError> {
    let mut at = 0;
    for _ in 0..h.line_skip {
        match b[at..].iter().position(|&c| c == b'\n') {
            Some(p) => at += p + 1,
            None => {
                at = b.len();
                break;
            }
        }
    }
    let b = &b[at..];
    let short = |offset: usize, found: usize| ImagingError::TooLittleData {
        path: path.to_path_buf(),
        dims,
        bytes_per_voxel: h.ty.size(),
        offset,
        expected: bytes,
        found,
    };
    let skip = h.byte_skip.max(0) as usize;
    let data = if h.gzip {
        Cow::Owned(samples::gunzip(path, b, skip.saturating_add(bytes))?)
    } else {
        Cow::Borrowed(b)
    };
    let start = if h.byte_skip == -1 {
        data.len()
            .checked_sub(bytes)
            .ok_or_else(|| short(0, data.len()))?
    } else {
        skip
    };
    let found = data.len().saturating_sub(start);
    if found < bytes {
        return Err(short(at + start, found));
    }
    Ok(data[start..start + bytes].to_vec())
}
