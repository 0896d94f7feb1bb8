//! Helpers shared by the integration tests: optional inputs and hand-made files.

#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};

/// An input that may be missing on a developer's machine: `Some(path)` when present; when
/// absent, prints one line saying the test is skipped, or fails when `CI` is `true`.
pub fn optional_input(path: &str, what: &str) -> Option<PathBuf> {
    let p = Path::new(path);
    if p.exists() {
        return Some(p.to_path_buf());
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "{what} is required on CI but {} is absent",
        p.display()
    );
    println!("skipped: {what} not found at {}", p.display());
    None
}

/// `bytes` compressed as one gzip member.
pub fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(bytes).unwrap();
    enc.finish().unwrap()
}

/// The bytes of a small NIfTI-1 image (4 x 3 x 2, int16, 0.5 x 0.75 x 2.5 mm, sform and
/// qform set; voxel `l` holds `10 l - 100`) as `nifti::encode` writes them.
pub fn nifti_image() -> Vec<u8> {
    use maxillo_imaging::{nifti, Affine, Volume};
    let data: Vec<f32> = (0..24).map(|l| 10.0 * l as f32 - 100.0).collect();
    let affine = Affine::from_axes(
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [0.5, 0.75, 2.5],
        [-10.0, 20.0, 30.0],
    );
    nifti::encode(&Volume::new([4, 3, 2], data, affine).unwrap())
}

pub fn put_i16(b: &mut [u8], at: usize, v: i16) {
    b[at..at + 2].copy_from_slice(&v.to_le_bytes());
}

pub fn put_f32(b: &mut [u8], at: usize, v: f32) {
    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

/// The header of `image` (352 bytes) with `samples` of NIfTI `datatype` as its data.
pub fn with_samples(image: &[u8], datatype: i16, bitpix: i16, samples: &[u8]) -> Vec<u8> {
    let mut b = image[..352].to_vec();
    put_i16(&mut b, 70, datatype);
    put_i16(&mut b, 72, bitpix);
    b.extend_from_slice(samples);
    b
}

/// Writes `bytes` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}
