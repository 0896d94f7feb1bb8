//! The six facial muscles of the atlas: their names, anatomical paths and bone insertions,
//! and the force a contracting muscle applies.
//!
//! Each muscle is a set of inner-layer (hypodermis) elements around a fibre path: a polyline
//! on the mid-surface of the hypodermis that starts at the muscle's bone insertion and runs
//! to its insertion in the lips. The muscle ends at its bone insertion: elements beyond the
//! path's start are not part of it. An element's fibre direction is the unit tangent of the
//! closest path segment, pointing back toward the bone insertion. Five muscles are
//! bilateral (`_L`, `_R` sets); the orbicularis oris is a single ring around the mouth,
//! described by four half-arcs (upper and lower lip, each side) that start at the midline,
//! where its incisive bundles insert on the maxilla and the mandible.
//!
//! **Force distribution.** A muscle pulling with a force `F` (N) is applied as a uniform
//! body force along its fibres: the force density `F / V` (N/mm^3, `V` the muscle's
//! volume) times the element's fibre direction (toward the bone insertion) is lumped on
//! the element's nodes in equal shares, so that the magnitudes of all the nodal forces sum
//! to `F`. Nodes attached to bone carry no load (it would go straight into the support).

use serde::Serialize;

/// One of the atlas's muscles (both sides together for the bilateral ones).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum MuscleKind {
    Buccinator,
    Risorius,
    ZygomaticusMajor,
    ZygomaticusMinor,
    DepressorAnguliOris,
    OrbicularisOris,
}

/// Side of a bilateral muscle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum Side {
    /// The patient's left (+x).
    Left,
    /// The patient's right (-x).
    Right,
}

impl Side {
    /// Set-name suffix: `_L` or `_R`.
    pub fn suffix(self) -> &'static str {
        match self {
            Side::Left => "_L",
            Side::Right => "_R",
        }
    }
}

impl MuscleKind {
    pub const ALL: [MuscleKind; 6] = [
        MuscleKind::Buccinator,
        MuscleKind::Risorius,
        MuscleKind::ZygomaticusMajor,
        MuscleKind::ZygomaticusMinor,
        MuscleKind::DepressorAnguliOris,
        MuscleKind::OrbicularisOris,
    ];

    /// Upper-case base name, e.g. `ZYGOMATICUS_MAJOR`.
    pub fn base_name(self) -> &'static str {
        match self {
            MuscleKind::Buccinator => "BUCCINATOR",
            MuscleKind::Risorius => "RISORIUS",
            MuscleKind::ZygomaticusMajor => "ZYGOMATICUS_MAJOR",
            MuscleKind::ZygomaticusMinor => "ZYGOMATICUS_MINOR",
            MuscleKind::DepressorAnguliOris => "DEPRESSOR_ANGULI_ORIS",
            MuscleKind::OrbicularisOris => "ORBICULARIS_ORIS",
        }
    }

    /// Whether the muscle has a left and a right part.
    pub fn bilateral(self) -> bool {
        self != MuscleKind::OrbicularisOris
    }

    /// Element-set names of this muscle: `X_L`, `X_R` or `X`.
    pub fn set_names(self) -> Vec<String> {
        if self.bilateral() {
            [Side::Left, Side::Right]
                .iter()
                .map(|s| format!("{}{}", self.base_name(), s.suffix()))
                .collect()
        } else {
            vec![self.base_name().to_string()]
        }
    }

    /// Radius (mm, average head) of the tube around the fibre path whose elements belong to
    /// the muscle.
    pub(crate) fn radius(self) -> f64 {
        match self {
            MuscleKind::Buccinator => 8.0,
            MuscleKind::Risorius => 6.0,
            MuscleKind::ZygomaticusMajor => 7.0,
            MuscleKind::ZygomaticusMinor => 5.5,
            MuscleKind::DepressorAnguliOris => 7.0,
            MuscleKind::OrbicularisOris => 6.0,
        }
    }

    /// Guide points of the left path, bone insertion first, on the average head (LPS mm);
    /// the path follows the atlas's hypodermis through their directions from the fan
    /// centre. Empty for the orbicularis oris (its arcs are built from the lips).
    pub(crate) fn guide_left(self) -> &'static [[f64; 3]] {
        match self {
            // pterygomandibular raphe behind the molars, along the cheek to the modiolus
            MuscleKind::Buccinator => &[
                [46.0, -28.0, -64.0],
                [40.0, -55.0, -63.0],
                [31.0, -86.0, -65.0],
            ],
            // masseteric fascia over the ramus, horizontally to the modiolus
            MuscleKind::Risorius => &[
                [62.0, -2.0, -74.0],
                [52.0, -50.0, -71.0],
                [33.0, -88.0, -68.0],
            ],
            // lateral face of the zygomatic bone down to the modiolus
            MuscleKind::ZygomaticusMajor => &[
                [52.0, -62.0, -24.0],
                [42.0, -80.0, -44.0],
                [31.0, -91.0, -61.0],
            ],
            // zygomatic bone, medial to the major, to the upper lip
            MuscleKind::ZygomaticusMinor => &[
                [36.0, -78.0, -26.0],
                [27.0, -90.0, -42.0],
                [17.0, -99.0, -56.0],
            ],
            // oblique line of the mandible up to the modiolus
            MuscleKind::DepressorAnguliOris => &[
                [40.0, -70.0, -106.0],
                [35.0, -84.0, -88.0],
                [30.0, -92.0, -72.0],
            ],
            MuscleKind::OrbicularisOris => &[],
        }
    }
}

/// A muscle name a user gave that matches no muscle.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown muscle {given:?}; valid names (case-insensitive, '-' or '_'; a bilateral name without side means both sides): {}", valid.join(", "))]
pub struct UnknownMuscle {
    pub given: String,
    pub valid: Vec<String>,
}

/// Every accepted muscle name in canonical form: the set names (`ZYGOMATICUS_MAJOR_L`, ...)
/// and the side-less names of the bilateral muscles (both sides).
pub fn valid_names() -> Vec<String> {
    let mut out = Vec::new();
    for k in MuscleKind::ALL {
        if k.bilateral() {
            out.push(k.base_name().to_string());
        }
        out.extend(k.set_names());
    }
    out
}

/// Resolves a user's muscle name to element-set names. Case-insensitive; `-`, `_` and
/// spaces are equivalent; a trailing `left`/`right` stands for `_L`/`_R`; a bilateral name
/// without side gives both sides. E.g. `zygomaticus-major-left` -> `[ZYGOMATICUS_MAJOR_L]`.
///
/// # Errors
/// [`UnknownMuscle`] listing the valid names.
pub fn resolve(name: &str) -> Result<Vec<String>, UnknownMuscle> {
    let mut n: String = name
        .trim()
        .chars()
        .map(|c| match c {
            '-' | ' ' => '_',
            c => c.to_ascii_uppercase(),
        })
        .collect();
    for (long, short) in [("_LEFT", "_L"), ("_RIGHT", "_R")] {
        if let Some(stem) = n.strip_suffix(long) {
            n = format!("{stem}{short}");
        }
    }
    for k in MuscleKind::ALL {
        if n == k.base_name() {
            return Ok(k.set_names());
        }
        if k.set_names().contains(&n) {
            return Ok(vec![n]);
        }
    }
    Err(UnknownMuscle {
        given: name.to_string(),
        valid: valid_names(),
    })
}

/// One muscle part of an atlas (one side of a bilateral muscle, or the orbicularis oris).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MuscleInfo {
    /// Element-set name, e.g. `ZYGOMATICUS_MAJOR_L`.
    pub name: String,
    pub kind: MuscleKind,
    pub side: Option<Side>,
    /// Its elements (0-based, sorted), all in the hypodermis.
    pub elements: Vec<usize>,
    /// The nodes of its elements (0-based, sorted).
    pub nodes: Vec<usize>,
    /// Bone insertion point(s), LPS mm, on the skull surface.
    pub insertions: Vec<[f64; 3]>,
    /// Fibre path(s) as polylines, LPS mm, each starting at its bone insertion end.
    pub paths: Vec<Vec<[f64; 3]>>,
    /// Material index of its elements in the model.
    pub material: usize,
    /// Activation in `[0, 1]` of its material.
    pub activation: f64,
}

/// Closest point on a polyline: (distance, segment index).
pub(crate) fn closest_segment(path: &[[f64; 3]], p: [f64; 3]) -> (f64, usize) {
    let mut best = (f64::INFINITY, 0);
    for s in 0..path.len().saturating_sub(1) {
        let (a, b) = (path[s], path[s + 1]);
        let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let ap = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
        let l2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
        let t = if l2 > 0.0 {
            ((ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2]) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = [ap[0] - t * ab[0], ap[1] - t * ab[1], ap[2] - t * ab[2]];
        let d = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
        if d < best.0 {
            best = (d, s);
        }
    }
    best
}

/// Whether `p` lies beyond the start of `path` (its projection on the first segment falls
/// before the segment's start).
pub(crate) fn beyond_start(path: &[[f64; 3]], p: [f64; 3]) -> bool {
    let (a, b) = match path {
        [a, b, ..] => (*a, *b),
        _ => return false,
    };
    let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let ap = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2] < 0.0
}

/// Unit tangent of segment `s` of `path`, pointing toward the path's start.
pub(crate) fn tangent_to_start(path: &[[f64; 3]], s: usize) -> [f64; 3] {
    let (a, b) = (path[s], path[s + 1]);
    let v = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_resolve() {
        assert_eq!(
            resolve("zygomaticus-major-left").unwrap(),
            vec!["ZYGOMATICUS_MAJOR_L"]
        );
        assert_eq!(
            resolve("Zygomaticus_Major").unwrap(),
            vec!["ZYGOMATICUS_MAJOR_L", "ZYGOMATICUS_MAJOR_R"]
        );
        assert_eq!(
            resolve("orbicularis oris").unwrap(),
            vec!["ORBICULARIS_ORIS"]
        );
        let e = resolve("masseter").unwrap_err();
        assert!(e.to_string().contains("RISORIUS_R"), "{e}");
    }
}
