//! Synthetic patient surfaces: the zero sets of a head's skin and bone signed distances,
//! sampled on an axis-aligned grid and extracted by marching cubes (largest component),
//! as a CT segmentation would give them.

#![allow(dead_code)]

use maxillo_face::anatomy::{Head, HeadParams, SkeletalClass};
use maxillo_imaging::{marching_cubes, Affine, TriMesh, Volume};
use rayon::prelude::*;

const BLOCK: usize = 4;

/// The zero set of `sdf` (negative inside) over `bounds` at `h` mm; blocks of 4^3 voxels
/// far from the surface are filled from their centre's value.
pub fn surface(
    sdf: &(dyn Fn([f64; 3]) -> f64 + Sync),
    bounds: ([f64; 3], [f64; 3]),
    h: f64,
) -> TriMesh {
    let (lo, hi) = bounds;
    let dims = [0, 1, 2].map(|a| ((hi[a] - lo[a]) / h).ceil() as usize + 1);
    let affine = Affine::from_axes(
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [h; 3],
        lo,
    );
    let [nx, ny, nz] = dims;
    let radius = 0.5 * BLOCK as f64 * h * 3f64.sqrt() + h;
    let slabs: Vec<Vec<f32>> = (0..nz.div_ceil(BLOCK))
        .into_par_iter()
        .map(|kb| {
            let (k0, k1) = (kb * BLOCK, (kb * BLOCK + BLOCK).min(nz));
            let mut out = vec![0f32; nx * ny * (k1 - k0)];
            for jb in (0..ny).step_by(BLOCK) {
                for ib in (0..nx).step_by(BLOCK) {
                    let (i1, j1) = ((ib + BLOCK).min(nx), (jb + BLOCK).min(ny));
                    let c = affine.apply([
                        0.5 * (ib + i1 - 1) as f64,
                        0.5 * (jb + j1 - 1) as f64,
                        0.5 * (k0 + k1 - 1) as f64,
                    ]);
                    let fc = sdf(c);
                    let far = fc.abs() > radius;
                    for k in k0..k1 {
                        for j in jb..j1 {
                            for i in ib..i1 {
                                let v = if far {
                                    fc
                                } else {
                                    sdf(affine.apply([i as f64, j as f64, k as f64]))
                                };
                                out[i + nx * (j + ny * (k - k0))] = -v as f32;
                            }
                        }
                    }
                }
            }
            out
        })
        .collect();
    let vol = Volume {
        dims,
        data: slabs.into_iter().flatten().collect(),
        affine,
    };
    marching_cubes(&vol, 0.0).largest_components(1)
}

/// Skin and skull surfaces of `head` at `h` mm.
pub fn head_surfaces(head: &Head, h: f64) -> (TriMesh, TriMesh) {
    let b = head.bounds();
    let skin = surface(&|p| head.skin_sdf(p), b, h);
    let skull = surface(&|p| head.bone_sdf(p), b, h);
    (skin, skull)
}

/// Synthetic patients, each with one parameter well away from its default.
pub fn patients() -> Vec<(&'static str, HeadParams)> {
    let d = HeadParams::default();
    let class = |c| HeadParams {
        skeletal_class: c,
        ..d
    };
    vec![
        ("large", HeadParams { scale: 1.12, ..d }),
        ("small", HeadParams { scale: 0.88, ..d }),
        (
            "long face",
            HeadParams {
                face_height: 132.0,
                ..d
            },
        ),
        ("class II", class(SkeletalClass::II)),
        ("class III", class(SkeletalClass::III)),
        (
            "prominent chin",
            HeadParams {
                chin_prominence: 6.0,
                ..d
            },
        ),
    ]
}

/// Patients whose lips the matching places only within several mm.
pub fn hard_patients() -> Vec<(&'static str, HeadParams)> {
    let d = HeadParams::default();
    vec![
        (
            "long mandible",
            HeadParams {
                mandible_length: 1.1,
                ..d
            },
        ),
        (
            "thick tissue",
            HeadParams {
                soft_tissue_scale: 1.5,
                ..d
            },
        ),
    ]
}
