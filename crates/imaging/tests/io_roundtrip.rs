//! Our own writers and readers agree, for identity, flipped and oblique grids.

use maxillo_imaging::dicom::{self, SeriesInfo};
use maxillo_imaging::surface_io::{read_stl, write_stl};
use maxillo_imaging::{marching_cubes, nifti, Affine, Volume};

fn rotated(theta: f64) -> [[f64; 3]; 3] {
    let (c, s) = (theta.cos(), theta.sin());
    [
        [c, s, 0.0],
        [-s * 0.9, c * 0.9, 0.43588989435],
        [s * 0.43588989435, -c * 0.43588989435, 0.9],
    ]
}

fn volumes() -> Vec<Volume> {
    let dims = [7, 6, 5];
    let data: Vec<f32> = (0..7 * 6 * 5)
        .map(|l| (l as f32 * 37.0) % 3000.0 - 1000.0)
        .collect();
    let id = Affine::from_axes(
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [0.7, 0.8, 1.5],
        [-10.0, 20.0, -30.0],
    );
    let flipped = Affine::from_axes(
        [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]],
        [0.5, 0.5, 2.0],
        [5.0, -5.0, 60.0],
    );
    let oblique = Affine::from_axes(rotated(0.3), [0.9, 0.9, 1.2], [12.0, -40.0, 7.0]);
    [id, flipped, oblique]
        .into_iter()
        .map(|a| Volume::new(dims, data.clone(), a).unwrap())
        .collect()
}

#[test]
fn nifti_round_trip_keeps_values_and_geometry() {
    let dir = tempfile::tempdir().unwrap();
    for (n, vol) in volumes().iter().enumerate() {
        for name in ["v.nii", "v.nii.gz"] {
            let path = dir.path().join(format!("{n}{name}"));
            nifti::write(&path, vol).unwrap();
            let back = nifti::read(&path).unwrap();
            assert_eq!(back.dims, vol.dims);
            assert_eq!(back.data, vol.data);
            for r in 0..3 {
                for c in 0..4 {
                    assert!((back.affine.m[r][c] - vol.affine.m[r][c]).abs() < 1e-4);
                }
            }
        }
    }
}

#[test]
fn dicom_round_trip_keeps_patient_positions() {
    for (n, vol) in volumes().iter().enumerate() {
        let dir = tempfile::tempdir().unwrap();
        dicom::write_series(dir.path(), vol, &SeriesInfo::synthetic(n as u64, "test")).unwrap();
        let back = dicom::read_series(dir.path(), None).unwrap();
        // The reader orders slices along the slice normal, which may reverse k; compare
        // voxel by voxel through patient coordinates.
        let inv = back.affine.inverse().unwrap();
        for k in 0..vol.dims[2] {
            for j in 0..vol.dims[1] {
                for i in 0..vol.dims[0] {
                    let p = vol.position(i, j, k);
                    let q = inv.apply(p);
                    let idx = q.map(|x| x.round());
                    assert!((0..3).all(|a| (q[a] - idx[a]).abs() < 1e-3), "{q:?}");
                    let v = back.get(idx[0] as usize, idx[1] as usize, idx[2] as usize);
                    assert_eq!(v, vol.get(i, j, k).round().max(-1024.0));
                }
            }
        }
    }
}

#[test]
fn stl_round_trip_shares_vertices() {
    let dims = [20, 20, 20];
    let a = Affine::from_axes(
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [1.0; 3],
        [-9.5; 3],
    );
    let mut data = Vec::new();
    for k in 0..20 {
        for j in 0..20 {
            for i in 0..20 {
                let p = a.apply([i as f64, j as f64, k as f64]);
                data.push((7.0 - (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()) as f32);
            }
        }
    }
    let m = marching_cubes(&Volume::new(dims, data, a).unwrap(), 0.0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.stl");
    let mut f = std::fs::File::create(&path).unwrap();
    write_stl(&mut f, &m).unwrap();
    drop(f);
    let back = read_stl(&path).unwrap();
    assert_eq!(back.triangles.len(), m.triangles.len());
    assert_eq!(back.vertices.len(), m.vertices.len());
    assert_eq!(back.edge_stats().boundary, 0);
}
