//! `maxillo ct phantom` then `maxillo ct surfaces`: the extracted skin and skull match the
//! ground truth, in patient coordinates, whether the phantom is read as NIfTI or DICOM and
//! whatever its grid orientation.

mod ct_support;

use ct_support::{distances, ok, p, stats};
use maxillo_imaging::surface_io::read_stl;

const VOXEL: f64 = 2.0;

fn check_against_truth(
    surf_dir: &std::path::Path,
    truth_dir: &std::path::Path,
    label: &str,
) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for name in ["skin", "skull"] {
        let got = read_stl(&surf_dir.join(format!("{name}.stl"))).unwrap();
        let truth = read_stl(&truth_dir.join(format!("{name}_truth.stl"))).unwrap();
        let s = got.edge_stats();
        assert_eq!(
            (s.boundary, s.non_manifold, s.misoriented),
            (0, 0, 0),
            "{label} {name}"
        );
        assert!(got.volume() > 0.0, "{label} {name}: normals point outward");
        let d = distances(&got.vertices, &truth, 1.6 * VOXEL);
        let (mean, p95, max) = stats(&d);
        println!(
            "{label:<16} {name:<6} mean {:.3} voxel, p95 {:.3} voxel, max {:.2} mm (capped at 1.6 voxel; {} vertices)",
            mean / VOXEL,
            p95 / VOXEL,
            max,
            got.vertices.len()
        );
        assert!(mean < 0.5 * VOXEL, "{label} {name}: mean {mean} mm");
        assert!(p95 < 1.5 * VOXEL, "{label} {name}: p95 {p95} mm");
        // and the truth is covered: truth vertices near the extracted surface
        let sample: Vec<[f64; 3]> = truth.vertices.iter().step_by(25).copied().collect();
        let back = distances(&sample, &got, 1.6 * VOXEL);
        let (bmean, bp95, _) = stats(&back);
        assert!(
            bmean < 0.5 * VOXEL && bp95 < 1.5 * VOXEL,
            "{label} {name}: truth to surface {bmean}, {bp95}"
        );
        out.push((mean, p95));
    }
    out
}

#[test]
fn surfaces_match_truth_for_nifti_dicom_and_orientations() {
    let tmp = tempfile::tempdir().unwrap();
    let v = VOXEL.to_string();
    for orientation in ["identity", "flipped", "oblique"] {
        let dir = tmp.path().join(orientation);
        let nii = dir.join("head.nii.gz");
        let dcm = dir.join("dicom");
        let mut args = vec![
            "ct",
            "phantom",
            "--out",
            p(&nii),
            "--voxel",
            &v,
            "--truth",
            "--truth-voxel",
            "1",
            "--orientation",
            orientation,
        ];
        if orientation == "identity" {
            args.extend(["--dicom", p(&dcm)]);
        }
        ok(&args);
        assert!(dir.join("landmarks.json").is_file());
        let s_nii = dir.join("surf_nii");
        ok(&["ct", "surfaces", p(&nii), "--out", p(&s_nii)]);
        check_against_truth(&s_nii, &dir, orientation);
        if orientation == "identity" {
            let s_dcm = dir.join("surf_dcm");
            ok(&["ct", "surfaces", p(&dcm), "--out", p(&s_dcm)]);
            check_against_truth(&s_dcm, &dir, "identity dicom");
            // Same voxels, same geometry: the same surfaces in patient coordinates.
            for name in ["skin", "skull"] {
                let a = read_stl(&s_nii.join(format!("{name}.stl"))).unwrap();
                let b = read_stl(&s_dcm.join(format!("{name}.stl"))).unwrap();
                assert_eq!(a.triangles.len(), b.triangles.len(), "{name}");
                assert!((a.area() - b.area()).abs() < 1e-6 * a.area(), "{name}");
                assert!(
                    (a.volume() - b.volume()).abs() < 1e-6 * a.volume(),
                    "{name}"
                );
            }
        }
    }
}

#[test]
fn summary_reports_closed_surfaces_and_options_work() {
    let tmp = tempfile::tempdir().unwrap();
    let nii = tmp.path().join("head.nii");
    ok(&[
        "ct",
        "phantom",
        "--out",
        p(&nii),
        "--voxel",
        "3",
        "--truth-voxel",
        "2",
        "--noise",
        "0",
    ]);
    let out = tmp.path().join("s");
    ok(&[
        "ct",
        "surfaces",
        p(&nii),
        "--out",
        p(&out),
        "--smooth",
        "5",
        "--decimate",
        "20000",
        "--components",
        "2",
        "--format",
        "ply",
    ]);
    assert!(out.join("skin.ply").is_file() && out.join("skull.ply").is_file());
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    for name in ["skin", "skull"] {
        let s = &summary[name];
        assert_eq!(s["boundary_edges"], 0, "{name}");
        assert_eq!(s["non_manifold_edges"], 0, "{name}");
        assert!(s["triangles"].as_u64().unwrap() <= 20_002 * 2, "{name}");
        assert!(s["enclosed_volume_mm3"].as_f64().unwrap() > 0.0);
    }
    // the airway is a closed cavity: a second skin component, gone when cavities are filled
    assert_eq!(summary["skin"]["components_kept"], 2);
    let filled = tmp.path().join("f");
    ok(&[
        "ct",
        "surfaces",
        p(&nii),
        "--out",
        p(&filled),
        "--fill-cavities",
        "--components",
        "2",
    ]);
    let f: serde_json::Value =
        serde_json::from_slice(&std::fs::read(filled.join("summary.json")).unwrap()).unwrap();
    assert_eq!(f["skin"]["components_found"], 1);
    assert_eq!(f["skin"]["euler_characteristic"], 2);
    assert!(summary["timings_s"]["skin_marching_cubes"]
        .as_f64()
        .is_some());
}

#[test]
fn demo_writes_pictures_and_summary() {
    let tmp = tempfile::tempdir().unwrap();
    ok(&["ct", "demo", "--out", p(tmp.path())]);
    for f in [
        "skin_front.png",
        "skin_profile.png",
        "skull_front.png",
        "skull_profile.png",
        "summary.json",
        "surfaces/skin.stl",
    ] {
        assert!(tmp.path().join("ct").join(f).is_file(), "{f}");
    }
}
