//! The model's own bone and teeth surface, and the soft tissue sliding on it.
//!
//! The obstacle is the model's inner surface where it rests on bone or teeth: the element
//! faces whose nodes are all bone-attached (`SKULL_FIXED`, `MAXILLA`, `MANDIBLE`) or
//! `FREE_INNER` nodes over a tooth crown (the mucosa lies on the teeth at rest). Each of
//! its nodes moves with the rigid motion of the segment it belongs to ([`BoneSurface`]),
//! so the surface moves with the segments on the generic atlas and on a matched patient
//! alike; a face across an osteotomy line is stretched over the step. The `FREE_INNER`
//! nodes over the cheeks' oral cavity rest on nothing and are not part of it.
//!
//! Two ways of sliding on it ([`maxillo_fem::contact`]):
//! - **Ties** (bilateral, linear): the soft tissue over the anterior maxilla above A point,
//!   which a Le Fort I access releases from the bone (vestibular incision at the depth of
//!   the vestibule, subperiosteal degloving up to the piriform aperture), is held on the
//!   bone's tangent plane, free along it. Without contact: linear in the bone motion, so
//!   the planner superposes it exactly.
//! - **Contact** (unilateral, `--sliding`): the mucosa over the teeth (the lips' and
//!   cheeks' inner surface, Kim et al. 2017, 2021) and the released tissue stay outside the
//!   moved bone and teeth, frictionless (the released tissue may then leave the bone and
//!   follows its curvature instead of its tangent plane), instead of the mucosa being free
//!   to pass into them.

use std::collections::HashMap;

use maxillo_fem::contact::{Obstacle, Tie};
use maxillo_geometry::{Feature, SurfaceDistance, TriMesh};

use maxillo_fem::model::Model;

use super::boundary::{boundary_faces, centroid};
use super::predict::{Kinematics, RigidMotion, SurgeryModel};
use super::segments::Jaw;

/// How far from the surface a node may be for the obstacle to see it, mm.
const REACH: f64 = 15.0;
/// A node more than this inside the surface is beyond its edge, not in it, mm (the
/// tissue behind the surface patch's border).
const DEPTH: f64 = 5.0;

/// The model's bone and teeth surface at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct BoneSurface {
    /// Triangles (node indices), ordered so `(b - a) x (c - a)` points out of the bone
    /// into the soft tissue.
    pub triangles: Vec<[usize; 3]>,
    /// The jaw each node of the surface moves with (`None` off the surface).
    pub jaw: Vec<Option<Jaw>>,
    /// The `FREE_INNER` nodes over the teeth (they slide in contact), sorted.
    pub teeth: Vec<usize>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(v: [f64; 3]) -> Option<[f64; 3]> {
    let l = dot(v, v).sqrt();
    (l > 0.0 && l.is_finite()).then(|| v.map(|x| x / l))
}

impl BoneSurface {
    /// The surface of `model`: `bone` and `bone_jaw` its bone-attached nodes and their
    /// jaws, `teeth` the `FREE_INNER` nodes over a tooth crown with the jaw of that tooth.
    pub fn new(
        model: &Model,
        bone: &[usize],
        bone_jaw: &[Jaw],
        teeth: &[(usize, Jaw)],
    ) -> BoneSurface {
        let nn = model.mesh.num_nodes();
        let mut jaw = vec![None; nn];
        for (&a, &j) in bone.iter().zip(bone_jaw) {
            jaw[a] = Some(j);
        }
        for &(a, j) in teeth {
            if a < nn {
                jaw[a] = Some(j);
            }
        }
        let mesh = &model.mesh;
        let mut triangles = Vec::new();
        for (key, e, nodes) in boundary_faces(mesh) {
            if key.len() < 3 || key.iter().any(|&a| jaw[a].is_none()) {
                continue;
            }
            let inside = centroid(mesh, &mesh.elements[e].nodes);
            for k in 1..nodes.len() - 1 {
                let mut t = [nodes[0], nodes[k], nodes[k + 1]];
                let [a, b, c] = t.map(|i| mesh.coords[i]);
                let nrm = cross(sub(b, a), sub(c, a));
                // toward the tissue (the element's centre)
                if dot(nrm, sub(inside, a)) < 0.0 {
                    t.swap(1, 2);
                }
                triangles.push(t);
            }
        }
        let mut teeth: Vec<usize> = teeth.iter().map(|&(a, _)| a).collect();
        teeth.sort_unstable();
        teeth.dedup();
        BoneSurface {
            triangles,
            jaw,
            teeth,
        }
    }

    /// The surface moved by `motions`.
    pub fn moved(
        &self,
        surgery: &SurgeryModel,
        motions: &[RigidMotion],
        kinematics: Kinematics,
    ) -> MovedSurface {
        let coords = &surgery.model.mesh.coords;
        let mut at = vec![[0.0; 3]; coords.len()];
        for (a, j) in self.jaw.iter().enumerate() {
            if let Some(j) = j {
                let d = surgery.bone_displacement(*j, coords[a], motions, kinematics);
                at[a] = [0, 1, 2].map(|k| coords[a][k] + d[k]);
            }
        }
        self.at(&at)
    }

    /// The surface at rest in `model` (the one it was made from).
    pub fn moved_rest(&self, model: &Model) -> MovedSurface {
        self.at(&model.mesh.coords)
    }

    /// The surface with its nodes at `at` (by node index).
    fn at(&self, at: &[[f64; 3]]) -> MovedSurface {
        // the surface's nodes numbered compactly; degenerate triangles left out
        let mut index: HashMap<usize, u32> = HashMap::new();
        let mut vertices = Vec::new();
        let mut triangles = Vec::with_capacity(self.triangles.len());
        for t in &self.triangles {
            let p = t.map(|i| at[i]);
            if unit(cross(sub(p[1], p[0]), sub(p[2], p[0]))).is_none() {
                continue;
            }
            triangles.push(t.map(|i| {
                *index.entry(i).or_insert_with(|| {
                    vertices.push(at[i]);
                    (vertices.len() - 1) as u32
                })
            }));
        }
        let mesh = TriMesh {
            vertices,
            triangles,
        };
        MovedSurface {
            distance: SurfaceDistance::new(&mesh).ok(),
        }
    }

    /// The outward unit normal at node `a` at rest (area-weighted over its triangles).
    pub fn node_normal(&self, coords: &[[f64; 3]], a: usize) -> Option<[f64; 3]> {
        let mut n = [0.0; 3];
        for t in self.triangles.iter().filter(|t| t.contains(&a)) {
            let [p, q, r] = t.map(|i| coords[i]);
            let c = cross(sub(q, p), sub(r, p));
            for k in 0..3 {
                n[k] += c[k];
            }
        }
        unit(n)
    }

    /// The ties holding `nodes` on the moved surface's tangent plane at their rest
    /// position: the plane through the node's own bone point moved, its normal rotated
    /// with it (at rest for [`Kinematics::Linearised`], what the planner superposes).
    pub fn ties(
        &self,
        surgery: &SurgeryModel,
        nodes: &[usize],
        motions: &[RigidMotion],
        kinematics: Kinematics,
    ) -> Vec<Tie> {
        let coords = &surgery.model.mesh.coords;
        nodes
            .iter()
            .filter_map(|&a| {
                let jaw = self.jaw.get(a).copied().flatten()?;
                let n0 = self.node_normal(coords, a)?;
                let x = coords[a];
                let d = surgery.bone_displacement(jaw, x, motions, kinematics);
                let point = [0, 1, 2].map(|k| x[k] + d[k]);
                let normal = match kinematics {
                    Kinematics::Linearised => n0,
                    Kinematics::Exact => {
                        let tip = [0, 1, 2].map(|k| x[k] + n0[k]);
                        let dt = surgery.bone_displacement(jaw, tip, motions, kinematics);
                        unit([0, 1, 2].map(|k| tip[k] + dt[k] - point[k])).unwrap_or(n0)
                    }
                };
                Some(Tie {
                    node: a,
                    point,
                    normal,
                })
            })
            .collect()
    }
}

/// The bone and teeth surface after the motions, with its closest-point queries.
#[derive(Debug, Clone)]
pub struct MovedSurface {
    /// `None` when no triangle is left.
    distance: Option<SurfaceDistance>,
}

impl MovedSurface {
    /// The signed distance of `x` to the surface (negative: inside the bone or teeth),
    /// `None` out of reach or beyond the surface's edge.
    pub fn gap(&self, x: [f64; 3]) -> Option<f64> {
        let (c, n) = self.closest(x)?;
        let g = dot(n, sub(x, c));
        (g > -DEPTH).then_some(g)
    }
}

impl Obstacle for MovedSurface {
    /// The closest point and the contact normal there: the face's normal inside a
    /// triangle; at an edge or a vertex the direction from the point to `x`, outward or
    /// inward as the feature's angle-weighted pseudo-normal says (Baerentzen and Aanaes
    /// 2005), so the gap is the signed distance to the surface itself and not to the
    /// plane of whichever triangle the edge was found on; on the surface's border, the
    /// border feature's pseudo-normal.
    fn closest(&self, x: [f64; 3]) -> Option<([f64; 3], [f64; 3])> {
        let surface = self.distance.as_ref()?;
        let c = surface.closest_within(x, REACH)?;
        let v = sub(x, c.point);
        let normal = match (c.feature, unit(v)) {
            (Feature::Face, _) | (_, None) => c.normal,
            // on the patch's border the point may lie beside the surface, not above it:
            // the feature's plane
            _ if surface.on_boundary(&c) => c.normal,
            (_, Some(d)) if dot(d, c.normal) < 0.0 => d.map(|k| -k),
            (_, Some(d)) => d,
        };
        Some((c.point, normal))
    }
}

/// The `FREE_INNER` nodes of the generic `atlas` that rest on a tooth crown (within
/// 1 mm of the head's teeth, as the atlas made them free), each with the jaw of the
/// nearer segment (the upper teeth belong to the maxilla, the lower to the mandible).
/// A matched patient keeps the atlas's numbering, so the same nodes are its teeth's.
pub fn teeth_of_atlas(atlas: &crate::atlas::Atlas) -> Vec<(usize, Jaw)> {
    use crate::anatomy::{BoneSegment, Head};
    let Ok(head) = Head::new(atlas.params.head) else {
        return Vec::new();
    };
    let coords = &atlas.model.mesh.coords;
    atlas
        .model
        .node_sets
        .get("FREE_INNER")
        .map(|v| {
            v.iter()
                .filter(|&&a| head.teeth_sdf(coords[a]) < 1.0)
                .map(|&a| {
                    let p = coords[a];
                    let up = head.segment_sdf(BoneSegment::Maxilla, p);
                    let lo = head.segment_sdf(BoneSegment::Mandible, p);
                    (a, if up <= lo { Jaw::Upper } else { Jaw::Lower })
                })
                .collect()
        })
        .unwrap_or_default()
}
