//! Regression: a gzip file of several members (what `pigz` writes, or `cat a.gz b.gz`)
//! must be read whole, not stopped after its first member.

mod common;

use maxillo_imaging::{nifti, read_volume};

#[test]
fn nifti_gz_of_several_members_is_read_whole() {
    let dir = tempfile::tempdir().unwrap();
    let image = common::nifti_image();
    let plain = nifti::read(&common::write(dir.path(), "one.nii", &image)).unwrap();
    // Members cut inside the header, inside the data, and at the end.
    let mut gz = Vec::new();
    for part in [&image[..100], &image[100..360], &image[360..]] {
        gz.extend(common::gzip(part));
    }
    let path = common::write(dir.path(), "pigz.nii.gz", &gz);
    let vol = read_volume(&path, None).unwrap();
    assert_eq!(vol.dims, plain.dims);
    assert_eq!(vol.data, plain.data);
    assert_eq!(vol.affine, plain.affine);
}

#[test]
fn nrrd_gzip_of_several_members_is_read_whole() {
    let dir = tempfile::tempdir().unwrap();
    let samples: Vec<u8> = (0..24u8).collect();
    let mut b = b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nencoding: gzip\n\
        spacings: 1 1 1\n\n"
        .to_vec();
    b.extend(common::gzip(&samples[..7]));
    b.extend(common::gzip(&samples[7..]));
    let vol = read_volume(&common::write(dir.path(), "v.nrrd", &b), None).unwrap();
    let want: Vec<f32> = samples.iter().map(|&x| x as f32).collect();
    assert_eq!(vol.data, want);
}
