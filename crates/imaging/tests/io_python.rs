//! Files written by the tools users have: NIfTI by nibabel, DICOM by pydicom. Read with
//! the right HU and the right patient (LPS) coordinates.
//!
//! Each check runs twice: on the files committed in `tests/fixtures/` (written once by the
//! scripts in `tests/py/`; always run), and on files the scripts write now (run when
//! `python3` has nibabel, pydicom and numpy; skipped with one line otherwise, and a failure
//! when `CI` is `true`).

use std::path::{Path, PathBuf};
use std::process::Command;

use maxillo_imaging::{dicom, nifti, ImagingError};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn read_json(path: &Path) -> serde_like::Json {
    serde_like::parse(&std::fs::read_to_string(path).unwrap())
}

/// Whether `python3` can import the packages the scripts need; when it cannot, prints one
/// line saying the live test is skipped, or fails when `CI` is `true`.
fn python_ready(test: &str) -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import nibabel, pydicom, numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "{test}: CI must have python3 with nibabel, pydicom and numpy \
             (python3 -m pip install nibabel pydicom numpy)"
        );
        println!("skipped {test}: python3 with nibabel, pydicom and numpy not found");
    }
    ok
}

/// Runs a script writing into `dir`; its one-line JSON output.
fn python(script: &str, dir: &Path, extra: &[&str]) -> serde_like::Json {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/py")
        .join(script);
    let out = Command::new("python3")
        .arg(&path)
        .arg(dir)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{script} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_like::parse(&String::from_utf8_lossy(&out.stdout))
}

/// A minimal JSON reader for the scripts' one-line outputs (numbers, arrays, objects).
mod serde_like {
    #[derive(Debug, Clone)]
    pub enum Json {
        Num(f64),
        Arr(Vec<Json>),
        Obj(Vec<(String, Json)>),
    }
    impl Json {
        pub fn get(&self, k: &str) -> &Json {
            match self {
                Json::Obj(v) => &v.iter().find(|(n, _)| n == k).expect("key").1,
                _ => panic!("not an object"),
            }
        }
        pub fn num(&self) -> f64 {
            match self {
                Json::Num(x) => *x,
                _ => panic!("not a number"),
            }
        }
        pub fn vec(&self) -> Vec<f64> {
            match self {
                Json::Arr(v) => v.iter().map(|x| x.num()).collect(),
                _ => panic!("not an array"),
            }
        }
        pub fn at(&self, i: usize) -> &Json {
            match self {
                Json::Arr(v) => &v[i],
                _ => panic!("not an array"),
            }
        }
    }
    pub fn parse(s: &str) -> Json {
        let b: Vec<char> = s.trim().chars().collect();
        let mut i = 0;
        value(&b, &mut i)
    }
    fn ws(b: &[char], i: &mut usize) {
        while *i < b.len() && b[*i].is_whitespace() {
            *i += 1;
        }
    }
    fn value(b: &[char], i: &mut usize) -> Json {
        ws(b, i);
        match b[*i] {
            '[' => {
                *i += 1;
                let mut v = Vec::new();
                loop {
                    ws(b, i);
                    if b[*i] == ']' {
                        *i += 1;
                        return Json::Arr(v);
                    }
                    v.push(value(b, i));
                    ws(b, i);
                    if b[*i] == ',' {
                        *i += 1;
                    }
                }
            }
            '{' => {
                *i += 1;
                let mut v = Vec::new();
                loop {
                    ws(b, i);
                    if b[*i] == '}' {
                        *i += 1;
                        return Json::Obj(v);
                    }
                    *i += 1; // opening quote
                    let start = *i;
                    while b[*i] != '"' {
                        *i += 1;
                    }
                    let key: String = b[start..*i].iter().collect();
                    *i += 1;
                    ws(b, i);
                    *i += 1; // colon
                    v.push((key, value(b, i)));
                    ws(b, i);
                    if b[*i] == ',' {
                        *i += 1;
                    }
                }
            }
            _ => {
                let start = *i;
                while *i < b.len() && !matches!(b[*i], ',' | ']' | '}') && !b[*i].is_whitespace() {
                    *i += 1;
                }
                Json::Num(
                    b[start..*i]
                        .iter()
                        .collect::<String>()
                        .parse()
                        .expect("number"),
                )
            }
        }
    }
}

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() < tol)
}

fn check_nibabel_files(dir: &Path, geo: &serde_like::Json) {
    for (file, key) in [("sform.nii.gz", "sform"), ("qform.nii", "qform")] {
        let vol = nifti::read(&dir.join(file)).unwrap();
        assert_eq!(vol.dims, [5, 4, 3], "{file}");
        let ras = geo.get(key);
        for (i, j, k) in [(0, 0, 0), (4, 0, 0), (0, 3, 0), (1, 2, 2), (4, 3, 2)] {
            let hu = 10.0 * i as f64 + 100.0 * j as f64 + 1000.0 * k as f64 - 1024.0;
            assert!(
                (vol.get(i, j, k) as f64 - hu).abs() < 1e-3,
                "{file} HU at {:?}",
                (i, j, k)
            );
            // nibabel's RAS position, converted to LPS
            let idx = [i as f64, j as f64, k as f64, 1.0];
            let r: Vec<f64> = (0..3)
                .map(|row| (0..4).map(|c| ras.at(row).at(c).num() * idx[c]).sum())
                .collect();
            let lps = [-r[0], -r[1], r[2]];
            let p = vol.position(i, j, k);
            assert!(close(p, lps, 1e-4), "{file}: {p:?} vs {lps:?}");
        }
    }
}

fn check_pydicom_series(dir: &Path, geo: &serde_like::Json) {
    let vol = dicom::read_series(dir, None).unwrap();
    assert_eq!(vol.dims, [5, 4, 3]);
    let (o, rd, cd, n) = (
        geo.get("origin").vec(),
        geo.get("row_dir").vec(),
        geo.get("col_dir").vec(),
        geo.get("normal").vec(),
    );
    let sp = geo.get("spacing").vec();
    let dz = geo.get("dz").num();
    for (c, r, k) in [(0, 0, 0), (4, 0, 0), (0, 3, 1), (2, 1, 2), (4, 3, 2)] {
        let hu = 10.0 * c as f64 + 100.0 * r as f64 + 1000.0 * k as f64 - 1024.0;
        assert!(
            (vol.get(c, r, k) as f64 - hu).abs() < 1e-3,
            "HU at column {c} row {r} slice {k}"
        );
        let want: Vec<f64> = (0..3)
            .map(|a| {
                o[a] + c as f64 * sp[1] * rd[a] + r as f64 * sp[0] * cd[a] + k as f64 * dz * n[a]
            })
            .collect();
        let p = vol.position(c, r, k);
        assert!(
            close(p, [want[0], want[1], want[2]], 1e-4),
            "{p:?} vs {want:?}"
        );
    }
}

fn check_two_series(dir: &Path) {
    match dicom::read_series(dir, None) {
        Err(ImagingError::SeveralSeries { series, .. }) => {
            assert_eq!(series.len(), 2);
            assert!(series
                .iter()
                .any(|s| s.contains("1.2.826.0.1.3680043.8.498.2")));
        }
        other => panic!("expected SeveralSeries, got {other:?}"),
    }
    let vol = dicom::read_series(dir, Some("1.2.826.0.1.3680043.8.498.2")).unwrap();
    assert!((vol.get(0, 0, 0) as f64 - (5.0 - 1024.0)).abs() < 1e-3);
    assert!(matches!(
        dicom::read_series(dir, Some("9.9")),
        Err(ImagingError::SeriesNotFound { .. })
    ));
}

fn check_missing_slice(dir: &Path) {
    let err = dicom::read_series(dir, None).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ImagingError::IrregularSeries { .. }), "{msg}");
    assert!(msg.contains("missing"), "{msg}");
}

#[test]
fn nibabel_sform_and_qform_fixtures() {
    let dir = fixture("nibabel");
    check_nibabel_files(&dir, &read_json(&dir.join("geometry.json")));
}

#[test]
fn pydicom_series_fixture_with_shuffled_files() {
    let dir = fixture("pydicom/series");
    check_pydicom_series(&dir, &read_json(&dir.join("geometry.json")));
}

#[test]
fn pydicom_fixture_with_two_series_must_be_chosen() {
    check_two_series(&fixture("pydicom/two_series"));
}

#[test]
fn pydicom_fixture_with_a_missing_slice_is_reported() {
    check_missing_slice(&fixture("pydicom/missing"));
}

#[test]
fn nibabel_live_sform_and_qform_files() {
    if !python_ready("nibabel_live_sform_and_qform_files") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let geo = python("write_nifti.py", dir.path(), &[]);
    check_nibabel_files(dir.path(), &geo);
}

#[test]
fn pydicom_live_series() {
    if !python_ready("pydicom_live_series") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let geo = python("write_dicom.py", dir.path(), &[]);
    check_pydicom_series(dir.path(), &geo);
    let two = tempfile::tempdir().unwrap();
    python("write_dicom.py", two.path(), &["--second-series"]);
    check_two_series(two.path());
    let missing = tempfile::tempdir().unwrap();
    python("write_dicom.py", missing.path(), &["--missing"]);
    check_missing_slice(missing.path());
}
