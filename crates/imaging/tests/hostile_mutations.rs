//! Regression: corrupted files never panic. Valid NIfTI, NRRD and DICOM files are
//! truncated and have bytes overwritten at positions drawn from a fixed-seed generator;
//! every reader must return (an error or a volume), never panic or abort.

mod common;

use std::path::Path;

use maxillo_imaging::dicom::{self, SeriesInfo};
use maxillo_imaging::{nifti, nrrd, Affine, Volume};

/// A fixed-seed xorshift generator, so every run tries the same files.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// `original` cut short, or with a few bytes overwritten by interesting values.
fn mutate(rng: &mut Rng, original: &[u8]) -> Vec<u8> {
    let mut b = original.to_vec();
    if rng.below(4) == 0 {
        b.truncate(rng.below(b.len()));
        return b;
    }
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(b.len());
        b[at] = match rng.below(5) {
            0 => 0,
            1 => 0xFF,
            2 => 0x7F,
            3 => b'\n',
            _ => rng.next() as u8,
        };
    }
    b
}

fn fuzz(original: &[u8], dir: &Path, name: &str, read: impl Fn(&Path) -> bool, tries: usize) {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ original.len() as u64);
    let path = dir.join(name);
    let mut read_ok = 0;
    for _ in 0..tries {
        std::fs::write(&path, mutate(&mut rng, original)).unwrap();
        read_ok += usize::from(read(&path));
    }
    println!("{name}: {read_ok} of {tries} mutated files still read");
}

fn volume() -> Volume {
    let data: Vec<f32> = (0..60).map(|l| 7.0 * l as f32 - 200.0).collect();
    let affine = Affine::from_axes(
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [0.8, 0.9, 2.0],
        [1.0, 2.0, 3.0],
    );
    Volume::new([5, 4, 3], data, affine).unwrap()
}

#[test]
fn mutated_nifti_files_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let plain = nifti::encode(&volume());
    fuzz(
        &plain,
        dir.path(),
        "m.nii",
        |p| nifti::read(p).is_ok(),
        3000,
    );
    let gz = common::gzip(&plain);
    fuzz(
        &gz,
        dir.path(),
        "m.nii.gz",
        |p| nifti::read(p).is_ok(),
        1000,
    );
}

#[test]
fn mutated_nrrd_files_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let header = "NRRD0004\ntype: short\ndimension: 3\nsizes: 5 4 3\nendian: little\n\
        encoding: raw\nspace: RAS\nspace directions: (0.8,0,0) (0,0.9,0) (0,0,2)\n\
        space origin: (1,2,3)\n\n";
    let mut b = header.as_bytes().to_vec();
    b.extend((0..60i16).flat_map(|v| (7 * v - 200).to_le_bytes()));
    fuzz(&b, dir.path(), "m.nrrd", |p| nrrd::read(p).is_ok(), 3000);
    let gz = header.replace("raw", "gzip");
    let mut g = gz.into_bytes();
    g.extend(common::gzip(&b[header.len()..]));
    fuzz(&g, dir.path(), "g.nrrd", |p| nrrd::read(p).is_ok(), 1000);
}

#[test]
fn mutated_dicom_slices_never_panic() {
    let src = tempfile::tempdir().unwrap();
    dicom::write_series(src.path(), &volume(), &SeriesInfo::synthetic(1, "fuzz")).unwrap();
    let slice = std::fs::read(src.path().join("slice_0002.dcm")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for k in [1, 3] {
        let name = format!("slice_{k:04}.dcm");
        std::fs::copy(src.path().join(&name), dir.path().join(&name)).unwrap();
    }
    let read = |_: &Path| dicom::read_series(dir.path(), None).is_ok();
    fuzz(&slice, dir.path(), "slice_0002.dcm", read, 1500);
}
