//! Soft-tissue landmarks of the mid-sagittal skin profile, found the same way on the
//! generic head (from its signed distance) and on a patient's skin surface (from the
//! triangle mesh, in the atlas frame after the initial similarity), so that they can be
//! paired by matching the shapes of the two profiles ([`match_profiles`]).
//!
//! The profile is the most anterior (smallest y; the face looks toward -y) skin point of
//! the plane x = 0 at each height z, in bins of [`DZ`] mm.

use maxillo_geometry::TriMesh;
use maxillo_registration::Similarity;

use crate::anatomy::{ray_crossing, Head, P3};

/// Profile bin height, mm.
pub const DZ: f64 = 0.25;

/// The anterior profile `y(z)` for `z` in `z0 + DZ * i`.
#[derive(Debug, Clone)]
pub struct Profile {
    pub z0: f64,
    pub y: Vec<Option<f64>>,
}

impl Profile {
    fn bin(&self, z: f64) -> Option<usize> {
        let i = ((z - self.z0) / DZ).round();
        (i >= 0.0 && (i as usize) < self.y.len()).then_some(i as usize)
    }

    /// `y` at height `z` (nearest bin), if the profile has it.
    fn at(&self, z: f64) -> Option<f64> {
        self.bin(z).and_then(|i| self.y[i])
    }
}

/// Mean squared misfit of `patient(a (z - zc) + zc + b) - generic(z) - m` over the generic
/// heights `zs`, with the best y offset `m`; `None` with too few samples.
fn misfit(
    generic: &Profile,
    patient: &Profile,
    zs: &[f64],
    zc: f64,
    a: f64,
    b: f64,
) -> Option<f64> {
    let mut d = Vec::with_capacity(zs.len());
    for &z in zs {
        if let (Some(g), Some(p)) = (generic.at(z), patient.at(a * (z - zc) + zc + b)) {
            d.push(p - g);
        }
    }
    if d.len() < zs.len() / 2 + 1 {
        return None;
    }
    let m = d.iter().sum::<f64>() / d.len() as f64;
    Some(d.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / d.len() as f64)
}

fn heights(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step).floor().max(0.0) as usize;
    (0..=n).map(|i| lo + step * i as f64).collect()
}

/// Pairs points of the generic profile with the patient's by 1D shape matching: first a
/// global stretch and shift of heights over `[lo, hi]` (about `zc`), then for each mark
/// (name, generic height, reach) a local shift of up to `reach` mm matching the profile
/// within 6 mm of it. Returns (name, generic point, patient point), both on the plane x = 0.
pub fn match_profiles(
    generic: &Profile,
    patient: &Profile,
    marks: &[(&'static str, f64, f64)],
    (lo, hi): (f64, f64),
    zc: f64,
) -> Vec<(&'static str, P3, P3)> {
    let zs = heights(lo, hi, 0.5);
    let mut best: Option<(f64, f64, f64)> = None;
    for ia in 0..=70 {
        let a = 0.85 + 0.005 * ia as f64;
        for ib in 0..=160 {
            let b = -20.0 + 0.25 * ib as f64;
            if let Some(c) = misfit(generic, patient, &zs, zc, a, b) {
                if best.is_none_or(|x| c < x.0) {
                    best = Some((c, a, b));
                }
            }
        }
    }
    let Some((_, a, b)) = best else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for &(name, z, reach) in marks {
        let window = heights(z - 6.0, z + 6.0, 0.25);
        let mut local: Option<(f64, f64)> = None;
        let steps = (reach / 0.25).round() as usize;
        for k in 0..=2 * steps {
            let db = -reach + 0.25 * k as f64;
            if let Some(c) = misfit(generic, patient, &window, zc, a, b + db) {
                if local.is_none_or(|x| c < x.0) {
                    local = Some((c, db));
                }
            }
        }
        let Some((_, db)) = local else { continue };
        let zp = a * (z - zc) + zc + b + db;
        if let (Some(g), Some(p)) = (generic.at(z), patient.at(zp)) {
            out.push((name, [0.0, g, z], [0.0, p, zp]));
        }
    }
    out
}

/// The generic head's profile over heights `[z0, z1]`, by casting rays toward +y.
pub fn head_profile(head: &Head, z0: f64, z1: f64) -> Profile {
    let n = ((z1 - z0) / DZ).ceil().max(0.0) as usize + 1;
    let f = |p: P3| head.skin_sdf(p);
    let y = (0..n)
        .map(|i| {
            let o = [0.0, -300.0, z0 + DZ * i as f64];
            ray_crossing(&f, o, [0.0, 1.0, 0.0], 450.0, false).map(|t| o[1] + t)
        })
        .collect();
    Profile { z0, y }
}

/// The profile of `mesh` in the frame `frame^-1` maps it to (the atlas frame), over
/// heights `[z0, z1]`: the plane x = 0 cut of every triangle, sampled finely.
pub fn mesh_profile(mesh: &TriMesh, frame: &Similarity, z0: f64, z1: f64) -> Profile {
    let n = ((z1 - z0) / DZ).ceil().max(0.0) as usize + 1;
    let mut y: Vec<Option<f64>> = vec![None; n];
    let r = frame.rotation;
    let inv = |p: P3| -> P3 {
        let d = [
            p[0] - frame.translation[0],
            p[1] - frame.translation[1],
            p[2] - frame.translation[2],
        ];
        // R^T d / s
        [0, 1, 2].map(|j| (r[0][j] * d[0] + r[1][j] * d[1] + r[2][j] * d[2]) / frame.scale)
    };
    let mut put = |p: P3| {
        let i = ((p[2] - z0) / DZ).round();
        if i >= 0.0 && (i as usize) < n {
            let slot = &mut y[i as usize];
            if slot.is_none_or(|v| p[1] < v) {
                *slot = Some(p[1]);
            }
        }
    };
    for t in &mesh.triangles {
        let q = t.map(|i| inv(mesh.vertices[i as usize]));
        let mut cut: Vec<P3> = Vec::with_capacity(2);
        for k in 0..3 {
            let (a, b) = (q[k], q[(k + 1) % 3]);
            if (a[0] <= 0.0) != (b[0] <= 0.0) {
                let s = a[0] / (a[0] - b[0]);
                cut.push([0.0, a[1] + s * (b[1] - a[1]), a[2] + s * (b[2] - a[2])]);
            }
        }
        if cut.len() == 2 {
            let steps = ((cut[1][2] - cut[0][2]).abs() / (0.5 * DZ)).ceil() as usize + 1;
            for s in 0..=steps {
                let u = s as f64 / steps as f64;
                put([
                    0.0,
                    cut[0][1] + u * (cut[1][1] - cut[0][1]),
                    cut[0][2] + u * (cut[1][2] - cut[0][2]),
                ]);
            }
        }
    }
    Profile { z0, y }
}
