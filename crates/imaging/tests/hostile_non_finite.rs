//! Regression: non-finite voxel values and non-finite or degenerate geometry are clear
//! errors: NaN/infinite float samples, float64 beyond the f32 range, a NaN `scl_slope`, a
//! NaN sform or quaternion, zero voxel sizes under a qform (not silently 1 mm), and a
//! `vox_offset` that would read the header's extensions as voxels.

mod common;

use maxillo_imaging::{nifti, nrrd};

fn read_err(name: &str, bytes: &[u8]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = common::write(dir.path(), name, bytes);
    match nifti::read(&path) {
        Ok(vol) => panic!("{name} was read, range {:?}", vol.range()),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.contains(name), "file not named: {msg}");
            msg
        }
    }
}

fn f32_samples(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

#[test]
fn nifti_float_nan_and_infinite_voxels_are_errors() {
    let image = common::nifti_image();
    for (bad, at) in [(f32::NAN, 5), (f32::INFINITY, 0), (f32::NEG_INFINITY, 23)] {
        let mut v = vec![1.0f32; 24];
        v[at] = bad;
        let b = common::with_samples(&image, 16, 32, &f32_samples(&v));
        let msg = read_err("nan.nii", &b);
        assert!(msg.contains("not a finite number"), "{msg}");
        let voxel = [at % 4, (at / 4) % 3, at / 12];
        assert!(
            msg.contains(&format!("{voxel:?}")),
            "{voxel:?} not in {msg}"
        );
    }
    // The same file with finite values reads.
    let dir = tempfile::tempdir().unwrap();
    let b = common::with_samples(&image, 16, 32, &f32_samples(&[2.5; 24]));
    let vol = nifti::read(&common::write(dir.path(), "ok.nii", &b)).unwrap();
    assert!(vol.data.iter().all(|&v| v == 2.5));
}

#[test]
fn nifti_float64_beyond_the_f32_range_is_an_error() {
    let image = common::nifti_image();
    let mut v = [0.0f64; 24];
    v[7] = 1e300;
    let s: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    let msg = read_err("big.nii", &common::with_samples(&image, 64, 64, &s));
    assert!(msg.contains("not a finite number"), "{msg}");
}

#[test]
fn nifti_nan_scl_slope_is_an_error() {
    let mut b = common::nifti_image();
    common::put_f32(&mut b, 112, f32::NAN);
    let msg = read_err("slope.nii", &b);
    assert!(msg.contains("scl_slope = NaN"), "{msg}");
}

#[test]
fn nifti_nan_sform_is_an_error() {
    let mut b = common::nifti_image();
    common::put_f32(&mut b, 280 + 4, f32::NAN);
    let msg = read_err("sform.nii", &b);
    assert!(msg.contains("sform") && msg.contains("non-finite"), "{msg}");
}

#[test]
fn nifti_nan_quaternion_is_an_error() {
    let mut b = common::nifti_image();
    common::put_i16(&mut b, 254, 0); // no sform: the qform decides
    common::put_f32(&mut b, 256, f32::NAN);
    let msg = read_err("quatern.nii", &b);
    assert!(msg.contains("qform") && msg.contains("non-finite"), "{msg}");
}

#[test]
fn nifti_zero_pixdim_under_a_qform_is_an_error_not_1_mm() {
    let mut b = common::nifti_image();
    common::put_i16(&mut b, 254, 0);
    common::put_f32(&mut b, 84, 0.0); // pixdim[2]
    let msg = read_err("pixdim.nii", &b);
    assert!(msg.contains("pixdim") && msg.contains("qform"), "{msg}");
    // Nor without any form (method 1).
    common::put_i16(&mut b, 252, 0);
    let msg = read_err("pixdim.nii", &b);
    assert!(msg.contains("pixdim"), "{msg}");
}

#[test]
fn nifti_vox_offset_inside_the_extensions_is_an_error() {
    let image = common::nifti_image();
    // vox_offset 348 while byte 348 flags an extension.
    let mut b = image[..348].to_vec();
    common::put_f32(&mut b, 108, 348.0);
    b.extend_from_slice(&[1, 0, 0, 0]);
    b.extend_from_slice(&32i32.to_le_bytes()); // esize
    b.extend_from_slice(&6i32.to_le_bytes()); // ecode: comment
    b.extend_from_slice(&[b'x'; 24]);
    b.extend_from_slice(&image[352..]);
    let msg = read_err("ext.nii", &b);
    assert!(
        msg.contains("vox_offset = 348") && msg.contains("extension"),
        "{msg}"
    );
    // vox_offset 368 with that 32-byte extension (ending at 384).
    common::put_f32(&mut b, 108, 368.0);
    let msg = read_err("ext.nii", &b);
    assert!(msg.contains("past vox_offset = 368"), "{msg}");
    // vox_offset 384: the extension ends where the voxels begin, which is right.
    common::put_f32(&mut b, 108, 384.0);
    let dir = tempfile::tempdir().unwrap();
    let vol = nifti::read(&common::write(dir.path(), "ok.nii", &b)).unwrap();
    let plain = nifti::read(&common::write(dir.path(), "plain.nii", &image)).unwrap();
    assert_eq!(vol.data, plain.data);
}

#[test]
fn nrrd_nan_float_sample_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = b"NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nendian: little\n\
        encoding: raw\nspacings: 1 1 1\n\n"
        .to_vec();
    let mut v = [0.0f32; 8];
    v[6] = f32::NAN;
    b.extend(f32_samples(&v));
    let msg = nrrd::read(&common::write(dir.path(), "nan.nrrd", &b))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("[0, 1, 1]") && msg.contains("not a finite number"),
        "{msg}"
    );
}
