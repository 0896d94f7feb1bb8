//! Bad input to `maxillo ct surfaces`: one clear paragraph naming the file and what was
//! expected, exit code 2, nothing written in --out.

mod ct_support;

use std::path::Path;

use ct_support::{maxillo, ok, p};
use maxillo_imaging::{nifti, Affine, Volume};

fn expect_failure(input: &Path, out: &Path, extra: &[&str], needles: &[&str]) {
    let mut args = vec!["ct", "surfaces", p(input), "--out", p(out)];
    args.extend_from_slice(extra);
    let res = maxillo(&args);
    let err = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(2), "exit code; stderr: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one paragraph: {err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in {err:?}");
    }
    let written = std::fs::read_dir(out).map(|d| d.count()).unwrap_or(0);
    assert_eq!(written, 0, "nothing written in --out");
}

fn small_phantom(dir: &Path, seed: &str) -> std::path::PathBuf {
    let dcm = dir.join(format!("dicom{seed}"));
    ok(&[
        "ct",
        "phantom",
        "--dicom",
        p(&dcm),
        "--voxel",
        "6",
        "--truth-voxel",
        "4",
        "--seed",
        seed,
    ]);
    dcm
}

#[test]
fn truncated_and_corrupt_gzip() {
    let tmp = tempfile::tempdir().unwrap();
    let vol = Volume::new([8, 8, 8], vec![0.0; 512], Affine::IDENTITY).unwrap();
    let good = tmp.path().join("good.nii.gz");
    nifti::write(&good, &vol).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let truncated = tmp.path().join("truncated.nii.gz");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    expect_failure(
        &truncated,
        &tmp.path().join("o1"),
        &[],
        &["truncated.nii.gz", "gzip"],
    );
    let mut bad = bytes.clone();
    for b in bad.iter_mut().skip(20).take(40) {
        *b ^= 0x5a;
    }
    let corrupt = tmp.path().join("corrupt.nii.gz");
    std::fs::write(&corrupt, &bad).unwrap();
    expect_failure(&corrupt, &tmp.path().join("o2"), &[], &["corrupt.nii.gz"]);
    let junk = tmp.path().join("junk.nii");
    std::fs::write(&junk, b"hello, not a NIfTI").unwrap();
    expect_failure(&junk, &tmp.path().join("o3"), &[], &["junk.nii", "348"]);
}

#[test]
fn header_dimensions_disagree_with_data() {
    let tmp = tempfile::tempdir().unwrap();
    let vol = Volume::new([8, 8, 8], vec![0.0; 512], Affine::IDENTITY).unwrap();
    let mut bytes = nifti::encode(&vol);
    bytes[46..48].copy_from_slice(&16i16.to_le_bytes()); // dim[3] = 16, data for 8
    let path = tmp.path().join("dims.nii");
    std::fs::write(&path, &bytes).unwrap();
    expect_failure(
        &path,
        &tmp.path().join("o"),
        &[],
        &["dims.nii", "[8, 8, 16]", "bytes"],
    );
}

#[test]
fn folder_without_dicom() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("empty");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(dir.join("readme.txt"), "no images here").unwrap();
    expect_failure(
        &dir,
        &tmp.path().join("o"),
        &[],
        &["empty", "no DICOM file"],
    );
    expect_failure(
        &tmp.path().join("nowhere.nii"),
        &tmp.path().join("o2"),
        &[],
        &["nowhere.nii", "no such file"],
    );
}

#[test]
fn mixed_series_must_be_chosen_and_missing_slices_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let a = small_phantom(tmp.path(), "1");
    let b = small_phantom(tmp.path(), "2");
    let mixed = tmp.path().join("mixed");
    std::fs::create_dir(&mixed).unwrap();
    for (src, tag) in [(&a, "a"), (&b, "b")] {
        for e in std::fs::read_dir(src).unwrap() {
            let e = e.unwrap().path();
            if e.extension().is_some_and(|x| x == "dcm") {
                let name = format!("{tag}_{}", e.file_name().unwrap().to_string_lossy());
                std::fs::copy(&e, mixed.join(name)).unwrap();
            }
        }
    }
    expect_failure(
        &mixed,
        &tmp.path().join("o1"),
        &[],
        &["mixed", "2 DICOM series", "--series", "2.25."],
    );
    expect_failure(
        &mixed,
        &tmp.path().join("o2"),
        &["--series", "1.2.3"],
        &["no series with SeriesInstanceUID 1.2.3"],
    );
    // a slice removed from the middle
    let mut files: Vec<_> = std::fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "dcm"))
        .collect();
    files.sort();
    let gone = &files[files.len() / 2];
    std::fs::remove_file(gone).unwrap();
    expect_failure(
        &a,
        &tmp.path().join("o3"),
        &[],
        &["1 slice(s) missing between"],
    );
}

#[test]
fn no_voxel_above_the_bone_threshold() {
    let tmp = tempfile::tempdir().unwrap();
    let mut data = vec![-1000.0f32; 16 * 16 * 16];
    for k in 4..12 {
        for j in 4..12 {
            for i in 4..12 {
                data[i + 16 * (j + 16 * k)] = 40.0;
            }
        }
    }
    let vol = Volume::new([16; 3], data, Affine::IDENTITY).unwrap();
    let path = tmp.path().join("soft.nii.gz");
    nifti::write(&path, &vol).unwrap();
    expect_failure(
        &path,
        &tmp.path().join("o"),
        &[],
        &["soft.nii.gz", "threshold 300", "bone"],
    );
}
