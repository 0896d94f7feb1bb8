//! Soft-tissue landmarks of the mid-sagittal skin profile, found the same way on the
//! generic head (from its signed distance) and on a patient's skin surface (from the
//! triangle mesh, in the atlas frame after the initial similarity), so that they can be
//! paired: subnasale, labrale superius, stomion, labrale inferius and soft pogonion.
//!
//! The profile is the most anterior (smallest y; the face looks toward -y) skin point of
//! the plane x = 0 at each height z, in bins of [`DZ`] mm. On it: stomion is the deepest
//! (largest y) point near the generic stomion's height (inside the mouth slit), the lips
//! the most anterior points within 15 mm above and below it, subnasale the deepest point
//! between the upper lip and the nose tip, soft pogonion the most anterior point 10 to
//! 40 mm below the lower lip.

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
    fn z(&self, i: usize) -> f64 {
        self.z0 + DZ * i as f64
    }

    fn bin(&self, z: f64) -> Option<usize> {
        let i = ((z - self.z0) / DZ).round();
        (i >= 0.0 && (i as usize) < self.y.len()).then_some(i as usize)
    }

    /// The bin in heights `[lo, hi]` with the largest (`deepest`) or smallest y.
    fn extreme(&self, lo: f64, hi: f64, deepest: bool) -> Option<P3> {
        let (a, b) = (
            self.bin(lo.max(self.z0))?,
            self.bin(hi.min(self.z(self.y.len() - 1)))?,
        );
        let mut best: Option<(f64, usize)> = None;
        for i in a..=b {
            let Some(y) = self.y[i] else { continue };
            let key = if deepest { y } else { -y };
            if best.is_none_or(|bb| key > bb.0) {
                best = Some((key, i));
            }
        }
        best.and_then(|(_, i)| self.y[i].map(|y| [0.0, y, self.z(i)]))
    }

    /// Sn, Ls, Sto, Li, Pg' on this profile, given the generic stomion height `z_sto`.
    pub fn landmarks(&self, z_sto: f64) -> Vec<(&'static str, P3)> {
        let mut out = Vec::new();
        let Some(sto) = self.extreme(z_sto - 12.0, z_sto + 12.0, true) else {
            return out;
        };
        out.push(("Sto", sto));
        let ls = self.extreme(sto[2] + 1.0, sto[2] + 15.0, false);
        let li = self.extreme(sto[2] - 15.0, sto[2] - 1.0, false);
        if let Some(ls) = ls {
            out.push(("Ls", ls));
            if let Some(prn) = self.extreme(ls[2] + 5.0, ls[2] + 45.0, false) {
                if let Some(sn) = self.extreme(ls[2] + 1.0, prn[2] - 1.0, true) {
                    out.push(("Sn", sn));
                }
            }
        }
        if let Some(li) = li {
            out.push(("Li", li));
            if let Some(pg) = self.extreme(li[2] - 40.0, li[2] - 10.0, false) {
                out.push(("Pg'", pg));
            }
        }
        out
    }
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
