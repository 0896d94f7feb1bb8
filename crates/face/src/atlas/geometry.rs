//! The ray parametrisation of the face. A ray is named by its azimuth `theta` about a
//! vertical axis behind the lips (0 = straight forward, -y; positive toward the patient's
//! left, +x) and a signed vertical coordinate `s` (mm): above the lip line (`s >= 0`) the
//! ray is horizontal, at height `s` above the lip line; below it (`s < 0`) the rays fan out
//! from the axis point at lip height with elevation `s / FAN_RADIUS` radians, so they reach
//! under the chin. Each ray, cast from outside inward, crosses the skin and then the skull;
//! the soft tissue between the two crossings is the atlas's column at `(theta, s)`.
//!
//! Horizontal rays see the cheek under the zygoma, which the skin overhangs as seen from any
//! single centre; the fan sees the chin's lower border. The two families meet in the
//! horizontal ray on the lip line, so the mouth slit is the row `s = 0`. The axis lies in the
//! mid-sagittal plane, so the ray at `(-theta, s)` is the mirror image of the one at
//! `(theta, s)`.

use crate::anatomy::{ray_crossing, BoneSegment, Head, P3};

/// What the inner end of a ray rests on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Support {
    /// Bone of this segment: the node is attached.
    Bone(BoneSegment),
    /// A tooth crown: lips and cheeks are separated from it by the oral vestibule, so the
    /// node is free.
    Teeth,
    /// No bone within reach (the cheek over the oral cavity): free, at a capped depth.
    Cavity,
}

/// Radius (mm) that converts the fan's elevation angle into the vertical coordinate `s`.
pub const FAN_RADIUS: f64 = 60.0;

/// One ray.
#[derive(Debug, Clone, Copy)]
pub struct Ray {
    /// Where distances are measured from, on the axis.
    pub origin: P3,
    /// Unit direction, outward.
    pub dir: P3,
    /// Distance from the centre to the inner (skull) end, mm.
    pub t_inner: f64,
    /// Distance from the centre to the skin, mm.
    pub t_skin: f64,
    pub support: Support,
}

/// How deep (mm) a ray looks for bone below the skin; rays that find none are free
/// (the cheek over the oral cavity) and get their depth from their neighbours.
pub const MAX_DEPTH: f64 = 30.0;

/// A tooth within this distance (mm) of the inner end makes the node free.
const TEETH_GAP: f64 = 1.0;

/// The fan of rays for one head.
pub struct Fan<'h> {
    pub head: &'h Head,
    pub centre: P3,
}

impl<'h> Fan<'h> {
    /// The rays of `head`: the axis is mid-sagittal, 30 mm (times the head scale) behind
    /// nasion; the fan's centre is on it at the height of the lip line (the stomion).
    pub fn new(head: &'h Head, stomion_z: f64) -> Self {
        let s = head.params().scale;
        Fan {
            head,
            centre: [0.0, -30.0 * s, stomion_z],
        }
    }

    /// Origin and unit direction of the ray at `(theta, s)`.
    pub fn frame(&self, theta: f64, s: f64) -> (P3, P3) {
        let (st, ct) = theta.sin_cos();
        if s >= 0.0 {
            let o = [0.0, self.centre[1], self.centre[2] + s];
            (o, [st, -ct, 0.0])
        } else {
            let (sp, cp) = (s / FAN_RADIUS).sin_cos();
            (self.centre, [st * cp, -ct * cp, sp])
        }
    }

    /// Azimuth (radians) and vertical coordinate `s` (mm) of the ray through `p`.
    pub fn angles(&self, p: P3) -> (f64, f64) {
        let dx = p[0];
        let dy = p[1] - self.centre[1];
        let dz = p[2] - self.centre[2];
        let theta = dx.atan2(-dy);
        let s = if dz >= 0.0 {
            dz
        } else {
            FAN_RADIUS * dz.atan2(dx.hypot(dy))
        };
        (theta, s)
    }

    /// The point at distance `t` along a ray.
    pub fn at(r: &Ray, t: f64) -> P3 {
        [
            r.origin[0] + t * r.dir[0],
            r.origin[1] + t * r.dir[1],
            r.origin[2] + t * r.dir[2],
        ]
    }

    /// Casts the ray at `(theta, s)`; `None` when it misses the skin.
    pub fn cast(&self, theta: f64, s: f64) -> Option<Ray> {
        let (origin, d) = self.frame(theta, s);
        let far = 250.0;
        let start = [
            origin[0] + far * d[0],
            origin[1] + far * d[1],
            origin[2] + far * d[2],
        ];
        let back = [-d[0], -d[1], -d[2]];
        let skin = |q: P3| self.head.skin_sdf(q);
        let hit = ray_crossing(&skin, start, back, far, false)?;
        let mut ray = Ray {
            origin,
            dir: d,
            t_inner: 0.0,
            t_skin: far - hit,
            support: Support::Cavity,
        };
        let skin_point = Self::at(&ray, ray.t_skin);
        let bone = |q: P3| self.head.bone_sdf(q);
        let reach = MAX_DEPTH.min(ray.t_skin - 1.0);
        match ray_crossing(&bone, skin_point, back, reach, false) {
            Some(b) => {
                ray.t_inner = ray.t_skin - b;
                ray.support = self.support_at(Self::at(&ray, ray.t_inner));
            }
            None => ray.t_inner = ray.t_skin - reach,
        }
        Some(ray)
    }

    /// The bone segment (or tooth) nearest to a point on the skull surface.
    fn support_at(&self, p: P3) -> Support {
        if self.head.teeth_sdf(p) < TEETH_GAP {
            return Support::Teeth;
        }
        let mut best = (f64::INFINITY, BoneSegment::Cranium);
        for seg in BoneSegment::ALL {
            let d = self.head.segment_sdf(seg, p);
            if d < best.0 {
                best = (d, seg);
            }
        }
        Support::Bone(best.1)
    }
}
