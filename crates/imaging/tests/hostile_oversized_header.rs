//! Regression: a header claiming a volume far larger than its file (NIfTI dims, DICOM Rows
//! and Columns, NRRD sizes) is refused with a clear error before anything that size is
//! allocated: the implied size is checked against the file's size (for gzip, against what
//! deflate can expand to) and against `MAX_VOXELS`.

mod common;

use dicom_core::value::PrimitiveValue;
use dicom_core::{DataElement, VR};
use dicom_dictionary_std::tags;
use maxillo_imaging::dicom::{self, SeriesInfo};
use maxillo_imaging::{nifti, nrrd, Affine, Volume};

fn nifti_with_dims(dims: [i16; 3]) -> Vec<u8> {
    let mut b = common::nifti_image();
    for a in 0..3 {
        common::put_i16(&mut b, 42 + 2 * a, dims[a]);
    }
    b
}

#[test]
fn nifti_dims_beyond_the_voxel_bound() {
    let dir = tempfile::tempdir().unwrap();
    let b = nifti_with_dims([32767, 32767, 32767]);
    let msg = nifti::read(&common::write(dir.path(), "huge.nii", &b))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("huge.nii"), "{msg}");
    assert!(msg.contains("more than the 2147483648 voxels"), "{msg}");
}

#[test]
fn nifti_gz_dims_beyond_what_the_stream_can_hold() {
    let dir = tempfile::tempdir().unwrap();
    // 2e9 voxels of int16 (4 GB) claimed by a stream of a few hundred bytes.
    let b = common::gzip(&nifti_with_dims([2000, 2000, 500]));
    let msg = nifti::read(&common::write(dir.path(), "bomb.nii.gz", &b))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("bomb.nii.gz"), "{msg}");
    assert!(msg.contains("cannot come out of"), "{msg}");
}

#[test]
fn nifti_dims_beyond_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let b = nifti_with_dims([1000, 1000, 1000]);
    let msg = nifti::read(&common::write(dir.path(), "big.nii", &b))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("bytes of samples, but the file holds only"),
        "{msg}"
    );
}

/// A one-slice DICOM series with Rows and Columns replaced.
fn dicom_with_size(dir: &std::path::Path, rows: u16, cols: u16) {
    let vol = Volume::filled([4, 3, 1], Affine::IDENTITY, 0.0).unwrap();
    dicom::write_series(dir, &vol, &SeriesInfo::synthetic(7, "oversized")).unwrap();
    let path = dir.join("slice_0001.dcm");
    let mut obj = dicom_object::open_file(&path).unwrap();
    obj.put(DataElement::new(
        tags::ROWS,
        VR::US,
        PrimitiveValue::from(rows),
    ));
    obj.put(DataElement::new(
        tags::COLUMNS,
        VR::US,
        PrimitiveValue::from(cols),
    ));
    obj.write_to_file(&path).unwrap();
}

#[test]
fn dicom_rows_and_columns_beyond_the_file() {
    let dir = tempfile::tempdir().unwrap();
    dicom_with_size(dir.path(), 40000, 40000);
    let msg = dicom::read_series(dir.path(), None)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("slice_0001.dcm"), "{msg}");
    assert!(
        msg.contains("bytes of samples, but the file holds only"),
        "{msg}"
    );
}

#[test]
fn dicom_rows_and_columns_beyond_the_voxel_bound() {
    let dir = tempfile::tempdir().unwrap();
    dicom_with_size(dir.path(), 65535, 65535);
    let msg = dicom::read_series(dir.path(), None)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("more than the 2147483648 voxels"), "{msg}");
}

#[test]
fn dicom_element_longer_than_the_file() {
    // SeriesDescription (LO) rewritten as an unknown VR, which is read with a 4-byte length:
    // 2 GB claimed by a file of a few hundred bytes.
    let dir = tempfile::tempdir().unwrap();
    dicom_with_size(dir.path(), 3, 4);
    let path = dir.path().join("slice_0001.dcm");
    let mut b = std::fs::read(&path).unwrap();
    let at = b
        .windows(6)
        .position(|w| w == [0x08, 0x00, 0x3E, 0x10, b'L', b'O'])
        .unwrap();
    b[at + 4..at + 12].copy_from_slice(&[b'L', 0x7F, 0, 0, 0, 0, 0, 0x80]);
    std::fs::write(&path, b).unwrap();
    let msg = dicom::read_series(dir.path(), None)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("slice_0001.dcm"), "{msg}");
    assert!(
        msg.contains("(0008,103E)") && msg.contains("declares 2147483648 bytes"),
        "{msg}"
    );
}

#[test]
fn nrrd_sizes_beyond_the_bound_and_the_files() {
    let dir = tempfile::tempdir().unwrap();
    let head = |sizes: &str, encoding: &str, data: &str| {
        format!(
            "NRRD0004\ntype: short\ndimension: 3\nsizes: {sizes}\nendian: little\n\
             encoding: {encoding}\nspacings: 1 1 1\ndata file: {data}\n"
        )
    };
    common::write(dir.path(), "d.raw", &[0u8; 64]);
    common::write(dir.path(), "d.gz", &common::gzip(&[0u8; 64]));
    for (header, want) in [
        (
            head("100000 100000 100000", "raw", "d.raw"),
            "more than the 2147483648 voxels",
        ),
        (
            head("512 512 400", "raw", "d.raw"),
            "bytes of samples, but the file holds only 64 bytes",
        ),
        (head("512 512 400", "gzip", "d.gz"), "cannot come out of"),
    ] {
        let path = common::write(dir.path(), "v.nhdr", header.as_bytes());
        let msg = nrrd::read(&path).unwrap_err().to_string();
        assert!(msg.contains(want), "{want:?} not in {msg}");
    }
}
