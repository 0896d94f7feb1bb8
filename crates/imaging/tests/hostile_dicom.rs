//! Regression: hostile DICOM slices. Deeply nested sequences are refused before the
//! (recursive) parser sees them, so they cannot overflow the stack; a RescaleSlope or
//! RescaleIntercept that is not a number is an error naming the file and tag, not 1 or 0.

use std::path::Path;

use dicom_core::value::PrimitiveValue;
use dicom_core::{DataElement, VR};
use dicom_dictionary_std::tags;
use maxillo_imaging::dicom::{self, SeriesInfo, MAX_SEQUENCE_DEPTH};
use maxillo_imaging::{Affine, Volume};

fn series(dir: &Path) -> Volume {
    let data: Vec<f32> = (0..24).map(|l| 10.0 * l as f32 - 500.0).collect();
    let vol = Volume::new([4, 3, 2], data, Affine::IDENTITY).unwrap();
    dicom::write_series(dir, &vol, &SeriesInfo::synthetic(3, "hostile")).unwrap();
    vol
}

/// Inserts a ReferencedSeriesSequence nested `depth` sequences deep (undefined lengths,
/// explicit VR little endian) before PatientName in `path`.
fn nest(path: &Path, depth: usize) {
    let b = std::fs::read(path).unwrap();
    let at = b
        .windows(6)
        .position(|w| w == [0x10, 0x00, 0x10, 0x00, b'P', b'N'])
        .unwrap();
    let open = [
        0x08, 0x00, 0x15, 0x11, b'S', b'Q', 0, 0, 0xFF, 0xFF, 0xFF, 0xFF, // sequence
        0xFE, 0xFF, 0x00, 0xE0, 0xFF, 0xFF, 0xFF, 0xFF, // item
    ];
    let close = [
        0xFE, 0xFF, 0x0D, 0xE0, 0, 0, 0, 0, // item end
        0xFE, 0xFF, 0xDD, 0xE0, 0, 0, 0, 0, // sequence end
    ];
    let mut out = b[..at].to_vec();
    out.extend(open.repeat(depth));
    out.extend(close.repeat(depth));
    out.extend_from_slice(&b[at..]);
    std::fs::write(path, out).unwrap();
}

#[test]
fn shallow_nesting_reads_as_before() {
    let dir = tempfile::tempdir().unwrap();
    let vol = series(dir.path());
    nest(&dir.path().join("slice_0002.dcm"), 3);
    let back = dicom::read_series(dir.path(), None).unwrap();
    assert_eq!(back.data, vol.data);
    let dir = tempfile::tempdir().unwrap();
    series(dir.path());
    nest(&dir.path().join("slice_0001.dcm"), MAX_SEQUENCE_DEPTH);
    assert_eq!(dicom::read_series(dir.path(), None).unwrap().data, vol.data);
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    for depth in [MAX_SEQUENCE_DEPTH + 1, 200_000] {
        let dir = tempfile::tempdir().unwrap();
        series(dir.path());
        nest(&dir.path().join("slice_0002.dcm"), depth);
        let msg = dicom::read_series(dir.path(), None)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("slice_0002.dcm"), "{msg}");
        assert!(
            msg.contains(&format!("nested more than {MAX_SEQUENCE_DEPTH} deep")),
            "{msg}"
        );
    }
}

fn with_element(dir: &Path, el: DataElement<dicom_object::InMemDicomObject>) {
    let path = dir.join("slice_0001.dcm");
    let mut obj = dicom_object::open_file(&path).unwrap();
    obj.put(el);
    obj.write_to_file(&path).unwrap();
}

#[test]
fn rescale_slope_that_is_not_a_number_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    series(dir.path());
    with_element(
        dir.path(),
        DataElement::new(tags::RESCALE_SLOPE, VR::DS, PrimitiveValue::from("abc")),
    );
    let msg = dicom::read_series(dir.path(), None)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("slice_0001.dcm"), "{msg}");
    assert!(
        msg.contains("RescaleSlope (0028,1053)") && msg.contains("abc"),
        "{msg}"
    );
}

#[test]
fn rescale_intercept_that_is_not_finite_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    series(dir.path());
    with_element(
        dir.path(),
        DataElement::new(tags::RESCALE_INTERCEPT, VR::DS, PrimitiveValue::from("nan")),
    );
    let msg = dicom::read_series(dir.path(), None)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("RescaleIntercept (0028,1052)"), "{msg}");
}
