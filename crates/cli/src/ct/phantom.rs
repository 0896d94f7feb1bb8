//! Rasterising the parametric head into a CT volume, with ground-truth surfaces.
//!
//! Tissues and their Hounsfield units: air -1000; skin (first 1.5 mm) 30; subcutaneous fat
//! (to 5 mm) -90; muscle and other soft tissue 40; brain 30; cancellous bone 600 under a
//! 1.8 mm cortical shell of 1400; teeth 2000; the pharyngeal airway -1000. Partial volume is
//! modelled from the signed distances: a voxel of size h at distance d from an interface
//! takes the fraction clamp(1/2 - d/h, 0, 1) of the inner tissue (the box filter across a
//! plane), optionally followed by a Gaussian blur; noise is Gaussian, seeded, and the same
//! for any thread count.

use maxillo_face::anatomy::Head;
use maxillo_imaging::{Affine, TriMesh, Volume};
use rayon::prelude::*;

pub const AIR: f64 = -1000.0;
const SKIN: f64 = 30.0;
const FAT: f64 = -90.0;
const MUSCLE: f64 = 40.0;
const BRAIN: f64 = 30.0;
const CORTICAL: f64 = 1400.0;
const CANCELLOUS: f64 = 600.0;
const TEETH: f64 = 2000.0;
const SKIN_LAYER: f64 = 1.5;
const FAT_LAYER: f64 = 5.0;
const CORTEX: f64 = 1.8;

/// The grid orientation of the written volume.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum Orientation {
    /// Grid axes along +x (L), +y (P), +z (S).
    Identity,
    /// The first axis reversed (toward the patient's right): a left-handed grid.
    Flipped,
    /// Rotated 20 degrees about z and 12 degrees about x (a tilted gantry-like grid).
    Oblique,
}

/// The voxel-to-patient affine covering `bounds` with voxels of `h` mm.
pub fn grid(
    bounds: ([f64; 3], [f64; 3]),
    h: f64,
    orientation: Orientation,
) -> ([usize; 3], Affine) {
    let (lo, hi) = bounds;
    let centre = [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]));
    let half = [0, 1, 2].map(|a| 0.5 * (hi[a] - lo[a]));
    let axes: [[f64; 3]; 3] = match orientation {
        Orientation::Identity => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        Orientation::Flipped => [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        Orientation::Oblique => {
            let (a, b) = (20f64.to_radians(), 12f64.to_radians());
            let rz = |v: [f64; 3]| {
                [
                    a.cos() * v[0] - a.sin() * v[1],
                    a.sin() * v[0] + a.cos() * v[1],
                    v[2],
                ]
            };
            let rx = |v: [f64; 3]| {
                [
                    v[0],
                    b.cos() * v[1] - b.sin() * v[2],
                    b.sin() * v[1] + b.cos() * v[2],
                ]
            };
            [
                rx(rz([1.0, 0.0, 0.0])),
                rx(rz([0.0, 1.0, 0.0])),
                rx(rz([0.0, 0.0, 1.0])),
            ]
        }
    };
    // half-extent along each grid axis that covers the box
    let ext = axes.map(|ax| (0..3).map(|b| ax[b].abs() * half[b]).sum::<f64>());
    let dims = ext.map(|e| ((2.0 * e / h).ceil() as usize + 1).max(2));
    let mut origin = centre;
    for a in 0..3 {
        let len = (dims[a] - 1) as f64 * h;
        for b in 0..3 {
            origin[b] -= axes[a][b] * 0.5 * len;
        }
    }
    (dims, Affine::from_axes(axes, [h; 3], origin))
}

/// Fraction of the inner tissue in a voxel of size `h` at signed distance `d`.
#[inline]
fn inside_fraction(d: f64, h: f64) -> f64 {
    (0.5 - d / h).clamp(0.0, 1.0)
}

/// The signed distances the tissue model needs at one point.
#[derive(Clone, Copy)]
struct Fields {
    skin: f64,
    bone: f64,
    teeth: f64,
    brain: f64,
    airway: f64,
}

fn fields(head: &Head, p: [f64; 3]) -> Fields {
    Fields {
        skin: head.skin_sdf(p),
        bone: head.bone_sdf(p),
        teeth: head.teeth_sdf(p),
        brain: head.brain_sdf(p),
        airway: head.airway_sdf(p),
    }
}

/// Hounsfield units of a voxel of size `h` with the given distances.
fn hounsfield(f: &Fields, h: f64) -> f64 {
    let depth = -f.skin;
    let soft = if depth < SKIN_LAYER {
        SKIN
    } else if depth < FAT_LAYER {
        FAT
    } else {
        MUSCLE
    };
    let mut v = AIR + inside_fraction(f.skin, h) * (soft - AIR);
    v += inside_fraction(f.brain, h) * (BRAIN - v);
    let bone = if f.teeth < 0.0 {
        TEETH
    } else if -f.bone < CORTEX {
        CORTICAL
    } else {
        CANCELLOUS
    };
    v += inside_fraction(f.bone, h) * (bone - v);
    v += inside_fraction(f.airway, h) * (AIR - v);
    v
}

/// Options of the rasteriser.
#[derive(Debug, Clone, Copy)]
pub struct Raster {
    pub noise_hu: f64,
    pub seed: u64,
    pub blur_mm: f64,
}

/// Block edge (voxels) of the sparse evaluation.
const BLOCK: usize = 4;

/// Rasterises `head` on the grid `(dims, affine)`. Fields far from their surfaces (by more
/// than the block radius plus the thickest tissue layer) are evaluated once per 4^3 block.
pub fn rasterise(head: &Head, dims: [usize; 3], affine: Affine, opt: Raster) -> Volume {
    let h = {
        let s = affine.spacing();
        (s[0] * s[1] * s[2]).cbrt()
    };
    let [nx, ny, nz] = dims;
    let radius =
        0.5 * (BLOCK as f64) * affine.spacing().iter().map(|s| s * s).sum::<f64>().sqrt() + h;
    let bz = nz.div_ceil(BLOCK);
    let slabs: Vec<Vec<f32>> = (0..bz)
        .into_par_iter()
        .map(|kb| {
            let k0 = kb * BLOCK;
            let k1 = (k0 + BLOCK).min(nz);
            let mut out = vec![0f32; nx * ny * (k1 - k0)];
            for jb in (0..ny).step_by(BLOCK) {
                for ib in (0..nx).step_by(BLOCK) {
                    let (i1, j1) = ((ib + BLOCK).min(nx), (jb + BLOCK).min(ny));
                    let c = affine.apply([
                        0.5 * (ib + i1 - 1) as f64,
                        0.5 * (jb + j1 - 1) as f64,
                        0.5 * (k0 + k1 - 1) as f64,
                    ]);
                    let fc = fields(head, c);
                    let far_skin = fc.skin > radius || fc.skin < -(radius + FAT_LAYER);
                    let air_block = fc.skin > radius;
                    let far_bone = fc.bone.abs() > radius + CORTEX;
                    let far_teeth = fc.teeth.abs() > radius;
                    let far_brain = fc.brain.abs() > radius;
                    let far_air = fc.airway.abs() > radius;
                    let uniform = far_skin && far_bone && far_teeth && far_brain && far_air;
                    let v_uniform = hounsfield(&fc, h) as f32;
                    for k in k0..k1 {
                        for j in jb..j1 {
                            for i in ib..i1 {
                                let l = i + nx * (j + ny * (k - k0));
                                if uniform || air_block {
                                    out[l] = if air_block { AIR as f32 } else { v_uniform };
                                    continue;
                                }
                                let p = affine.apply([i as f64, j as f64, k as f64]);
                                let f = Fields {
                                    skin: if far_skin { fc.skin } else { head.skin_sdf(p) },
                                    bone: if far_bone { fc.bone } else { head.bone_sdf(p) },
                                    teeth: if far_teeth {
                                        fc.teeth
                                    } else {
                                        head.teeth_sdf(p)
                                    },
                                    brain: if far_brain {
                                        fc.brain
                                    } else {
                                        head.brain_sdf(p)
                                    },
                                    airway: if far_air {
                                        fc.airway
                                    } else {
                                        head.airway_sdf(p)
                                    },
                                };
                                out[l] = hounsfield(&f, h) as f32;
                            }
                        }
                    }
                }
            }
            out
        })
        .collect();
    let mut data: Vec<f32> = Vec::with_capacity(nx * ny * nz);
    for s in slabs {
        data.extend(s);
    }
    if opt.blur_mm > 0.0 {
        let sp = affine.spacing();
        for a in 0..3 {
            gaussian_blur_axis(&mut data, dims, a, opt.blur_mm / sp[a]);
        }
    }
    if opt.noise_hu > 0.0 {
        data.par_iter_mut().enumerate().for_each(|(l, v)| {
            *v += (opt.noise_hu * gaussian(opt.seed, l as u64)) as f32;
        });
    }
    Volume { dims, data, affine }
}

/// Standard normal deviate from (seed, index) by hashing and Box-Muller.
fn gaussian(seed: u64, index: u64) -> f64 {
    let mix = |mut x: u64| {
        x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
        x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        x ^ (x >> 31)
    };
    let a = mix(seed ^ mix(index.wrapping_mul(2)));
    let b = mix(seed ^ mix(index.wrapping_mul(2) + 1));
    let u1 = ((a >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let u2 = (b >> 11) as f64 / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn gaussian_blur_axis(data: &mut [f32], dims: [usize; 3], axis: usize, sigma: f64) {
    if sigma <= 0.0 {
        return;
    }
    let r = (3.0 * sigma).ceil() as isize;
    let kernel: Vec<f64> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let sum: f64 = kernel.iter().sum();
    let kernel: Vec<f64> = kernel.iter().map(|k| k / sum).collect();
    let [nx, ny, nz] = dims;
    let stride = [1, nx, nx * ny][axis];
    let n = dims[axis];
    let lines: Vec<usize> = (0..nx * ny * nz)
        .filter(|&l| (l / stride) % n == 0)
        .collect();
    let src = data.to_vec();
    let results: Vec<(usize, Vec<f32>)> = lines
        .par_iter()
        .map(|&l0| {
            let line: Vec<f32> = (0..n)
                .map(|t| {
                    let mut acc = 0.0;
                    for (q, &w) in kernel.iter().enumerate() {
                        let s = (t as isize + q as isize - r).clamp(0, n as isize - 1) as usize;
                        acc += w * src[l0 + s * stride] as f64;
                    }
                    acc as f32
                })
                .collect();
            (l0, line)
        })
        .collect();
    for (l0, line) in results {
        for (t, v) in line.into_iter().enumerate() {
            data[l0 + t * stride] = v;
        }
    }
}

/// A fine ground-truth surface of the zero set of `sdf` (negative inside) over `bounds`,
/// by marching cubes on an axis-aligned grid of `h` mm; blocks far from the surface are
/// filled from one evaluation.
pub fn truth_surface(
    sdf: &(dyn Fn([f64; 3]) -> f64 + Sync),
    bounds: ([f64; 3], [f64; 3]),
    h: f64,
) -> TriMesh {
    let (dims, affine) = grid(bounds, h, Orientation::Identity);
    let [nx, ny, nz] = dims;
    let radius = 0.5 * BLOCK as f64 * h * 3f64.sqrt() + h;
    let bz = nz.div_ceil(BLOCK);
    let slabs: Vec<Vec<f32>> = (0..bz)
        .into_par_iter()
        .map(|kb| {
            let k0 = kb * BLOCK;
            let k1 = (k0 + BLOCK).min(nz);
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
                                let l = i + nx * (j + ny * (k - k0));
                                let v = if far {
                                    fc
                                } else {
                                    sdf(affine.apply([i as f64, j as f64, k as f64]))
                                };
                                out[l] = -v as f32;
                            }
                        }
                    }
                }
            }
            out
        })
        .collect();
    let data: Vec<f32> = slabs.into_iter().flatten().collect();
    let vol = Volume { dims, data, affine };
    maxillo_imaging::marching_cubes(&vol, 0.0).largest_components(1)
}
