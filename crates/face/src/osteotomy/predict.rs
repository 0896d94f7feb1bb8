//! The predicted face: each moved segment's rigid motion prescribed on its bone-attached
//! nodes, the rest of the bone fixed, the soft tissue solved (linear, or large deformation
//! in increments).
//!
//! A motion is a translation `t` and a rotation vector `w` (radians, about the pivot `p`):
//! a bone point `x` goes to `R(w) (x - p) + p + t`, with `R(w)` the rotation by `|w|` about
//! `w` ([`Kinematics::Exact`]), or to `x + t + w x (x - p)` ([`Kinematics::Linearised`],
//! what the planner superposes). The chin's motion is relative to the mandible: a chin
//! point first moves by the chin's motion, then with the mandible (linearised: the sum).
//! Hard landmarks move with their segment's rigid motion; soft landmarks by the solution
//! at their node.

use std::time::Instant;

use maxillo_fem::contact::{
    solve_static_contact_nonlinear, solve_static_contact_tied, ContactOptions,
};
use maxillo_fem::model::{Incrementation, Model, Prescribed, Procedure, Step};
use maxillo_fem::solve::linear::Options;
use maxillo_fem::solve::newton::{self, StepStart, System};
use serde::Serialize;

use super::landmarks::Landmarks;
use super::mucosa::{BoneSurface, MovedSurface};
use super::plan::{Pivot, Plan, PlanError, Segment};
use super::ratios::{self, RatioCheck};
use super::segments::{self, landmark_jaw, Jaw, Segments};
use super::OsteotomyError;
use crate::atlas::Atlas;

/// The deepest penetration of the sliding mucosa into bone and teeth accepted, mm.
pub const SLIDING_TOLERANCE: f64 = 0.05;

/// The contact settings of the sliding mucosa.
pub(crate) fn contact_options() -> ContactOptions {
    ContactOptions {
        tolerance: SLIDING_TOLERANCE,
        max_iterations: 200,
        ..ContactOptions::default()
    }
}

/// A node this far inside the bone and teeth surface at rest is beyond its border, not in
/// it, mm: [`SurgeryModel::penetration`] leaves it out.
const REST_INSIDE: f64 = 0.1;

/// How rotations act on bone points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Kinematics {
    /// Finite rotations.
    Exact,
    /// Small rotations linearised: `u = t + w x (x - p)`.
    Linearised,
}

/// Small or large deformation of the soft tissue.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Deformation {
    Linear,
    /// Total-Lagrangian Newton over `increments` equal increments of the bone motion
    /// (cut back automatically), neo-Hookean skin and the hyperelastic muscle law.
    Nonlinear {
        increments: usize,
    },
}

/// A segment's rigid motion, LPS mm and radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RigidMotion {
    pub segment: Segment,
    pub translation: [f64; 3],
    /// Rotation vector, radians.
    pub rotation: [f64; 3],
    pub pivot: [f64; 3],
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl RigidMotion {
    /// Where the motion takes point `x`.
    pub fn apply(&self, x: [f64; 3], kinematics: Kinematics) -> [f64; 3] {
        let r = [0, 1, 2].map(|k| x[k] - self.pivot[k]);
        let w = self.rotation;
        let turned = match kinematics {
            Kinematics::Linearised => {
                let c = cross(w, r);
                [0, 1, 2].map(|k| r[k] + c[k])
            }
            Kinematics::Exact => {
                // Rodrigues: r cos a + (k x r) sin a + k (k . r)(1 - cos a)
                let a = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
                if a == 0.0 {
                    r
                } else {
                    let k = w.map(|v| v / a);
                    let kr = cross(k, r);
                    let kd = k[0] * r[0] + k[1] * r[1] + k[2] * r[2];
                    let (s, c) = a.sin_cos();
                    [0, 1, 2].map(|i| r[i] * c + kr[i] * s + k[i] * kd * (1.0 - c))
                }
            }
        };
        [0, 1, 2].map(|k| turned[k] + self.pivot[k] + self.translation[k])
    }
}

/// A face model ready for surgery: the deck, its landmarks and its segments.
#[derive(Debug, Clone)]
pub struct SurgeryModel {
    /// The model (linear materials) with the `SEG_*` node sets added.
    pub model: Model,
    /// The same with finite-strain materials, for [`Deformation::Nonlinear`].
    pub finite: Option<Model>,
    pub landmarks: Landmarks,
    pub segments: Segments,
    /// The model's own bone and teeth surface ([`super::mucosa`]).
    pub surface: BoneSurface,
    /// The Le Fort I segment's bone-attached nodes on the anterior maxilla above A point
    /// (in front of the coronal plane halfway from the upper incisor to the segment's back
    /// end): the soft tissue there is released from the bone by the surgical access
    /// (vestibular incision, subperiosteal degloving up to the piriform aperture) and
    /// slides on it (tied to its tangent plane, [`super::mucosa`]) instead of being moved
    /// with it.
    pub released: Vec<usize>,
    /// Whether the mucosa over the teeth and the released tissue slide in contact on the
    /// moving bone and teeth ([`super::mucosa`]) instead of the mucosa being free and the
    /// released tissue tied.
    pub sliding: bool,
    /// The fixed top nodes of the cap on the upper cut edge ([`super::boundary`]).
    pub cap_top: Vec<usize>,
    /// The soft-tissue nodes [`SurgeryModel::penetration`] measures, sorted: the skin, the
    /// mucosa over the teeth and the released tissue, less the nodes already inside the
    /// bone and teeth surface at rest (beyond its border, [`REST_INSIDE`]).
    pub touching: Vec<usize>,
    /// Why `finite` is `None` for a patient deck ([`super::twin`]).
    pub no_finite: Option<String>,
}

/// One landmark's motion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LandmarkMove {
    pub name: String,
    /// "hard" or "soft".
    pub kind: &'static str,
    /// Before surgery, LPS mm.
    pub position: [f64; 3],
    /// LPS mm.
    pub displacement: [f64; 3],
    /// The node a soft landmark sits on (index), or the segment a hard one moves with.
    pub node: Option<usize>,
    pub segment: Option<Segment>,
}

impl LandmarkMove {
    pub fn magnitude(&self) -> f64 {
        self.displacement.iter().map(|x| x * x).sum::<f64>().sqrt()
    }
}

/// What the solver did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolveRecord {
    pub deformation: Deformation,
    /// Whether the mucosa slid on the bone and teeth (contact), with its iterations.
    pub sliding: bool,
    pub contact_iterations: usize,
    /// Mucosa nodes in contact (over the teeth) and nodes tied to the bone's tangent
    /// plane (released by the Le Fort I access).
    pub contact_nodes: usize,
    pub tied_nodes: usize,
    /// The deepest penetration of a soft-tissue node (skin, free mucosa, released tissue)
    /// into the model's moved bone and teeth surface, mm.
    pub max_penetration_mm: Option<f64>,
    pub equations: usize,
    pub prescribed_nodes: usize,
    pub increments: usize,
    pub time_s: f64,
}

/// The predicted face.
#[derive(Debug, Clone)]
pub struct Prediction {
    pub motions: Vec<RigidMotion>,
    /// Displacement of every node, 3 per node, mm.
    pub u: Vec<f64>,
    pub landmarks: Vec<LandmarkMove>,
    pub ratios: Vec<RatioCheck>,
    pub solve: SolveRecord,
    /// The step solved (prescribed bone motions).
    pub step: Step,
}

/// The soft-tissue nodes that can touch the bone and teeth (`SKIN`, the mucosa over the
/// teeth, the released tissue), less those inside the surface at rest: they lie beyond its
/// border (the skin near the model's cut edges), not in the bone. Sorted.
fn touching(model: &Model, surface: &BoneSurface, released: &[usize]) -> Vec<usize> {
    let mut nodes: Vec<usize> = model
        .node_sets
        .get("SKIN")
        .into_iter()
        .flatten()
        .chain(&surface.teeth)
        .chain(released)
        .copied()
        .collect();
    nodes.sort_unstable();
    nodes.dedup();
    let rest = surface.moved_rest(model);
    let coords = &model.mesh.coords;
    nodes.retain(|&a| rest.gap(coords[a]).is_none_or(|g| g >= -REST_INSIDE));
    nodes
}

impl SurgeryModel {
    /// A model and its landmarks: cuts the segments and adds their node sets.
    ///
    /// # Errors
    /// As [`Segments::cut`].
    /// `teeth`: the `FREE_INNER` nodes over a tooth crown and their jaws
    /// ([`super::mucosa::teeth_of_atlas`]).
    pub fn new(
        mut model: Model,
        finite: Option<Model>,
        landmarks: Landmarks,
        teeth: &[(usize, Jaw)],
    ) -> Result<SurgeryModel, OsteotomyError> {
        let segments = Segments::cut(&model, &landmarks)?;
        segments.add_sets(&mut model);
        model.steps.clear();
        let mut finite = finite.map(|mut f| {
            segments.add_sets(&mut f);
            f.steps.clear();
            f
        });
        let cap_top = super::boundary::cap_upper_edge(&mut model, finite.as_mut());
        let surface = BoneSurface::new(&model, &segments.bone, &segments.jaw, teeth);
        // the anterior maxilla above A point: in front of the coronal plane halfway from
        // the upper incisor to the Le Fort I segment's back end
        let a_z = landmarks.hard("A")?[2];
        let front_y = 0.5 * (landmarks.hard("UI")?[1] + segments.cuts.le_fort_back_y);
        let released: Vec<usize> = segments.nodes[&Segment::Maxilla]
            .iter()
            .copied()
            .filter(|&a| model.mesh.coords[a][2] > a_z && model.mesh.coords[a][1] < front_y)
            .filter(|&a| surface.node_normal(&model.mesh.coords, a).is_some())
            .collect();
        let touching = touching(&model, &surface, &released);
        Ok(SurgeryModel {
            surface,
            released,
            sliding: false,
            cap_top,
            touching,
            no_finite: None,
            model,
            finite,
            landmarks,
            segments,
        })
    }

    /// The generic atlas as a surgery model (with its finite-strain twin).
    ///
    /// # Errors
    /// As [`Landmarks::of_atlas`] and [`SurgeryModel::new`].
    pub fn of_atlas(atlas: &Atlas) -> Result<SurgeryModel, OsteotomyError> {
        let finite = atlas.finite_strain_model().map_err(OsteotomyError::Atlas)?;
        SurgeryModel::new(
            atlas.model.clone(),
            Some(finite),
            Landmarks::of_atlas(atlas)?,
            &super::mucosa::teeth_of_atlas(atlas),
        )
    }

    /// A patient model from Mesh-Matching of the generic `atlas` (same node and element
    /// numbering): landmarks as [`Landmarks::of_patient`]; its finite-strain twin
    /// ([`super::twin`]) has the atlas's finite-strain materials, or laws from the deck's
    /// constants where it changed them (with the generic fibre directions), on the
    /// patient's nodes.
    ///
    /// # Errors
    /// As [`Landmarks::of_patient`]; [`OsteotomyError::Model`] when the element count
    /// differs from the atlas's.
    pub fn of_patient(
        atlas: &Atlas,
        model: Model,
        carried: Option<&std::collections::BTreeMap<String, [f64; 3]>>,
    ) -> Result<SurgeryModel, OsteotomyError> {
        if model.mesh.elements.len() != atlas.model.mesh.elements.len() {
            return Err(OsteotomyError::Model {
                what: format!(
                    "the model has {} elements, the generic atlas {}: a patient model must keep the atlas's numbering (a deck from `maxillo face match` of the default atlas)",
                    model.mesh.elements.len(),
                    atlas.model.mesh.elements.len()
                ),
            });
        }
        let landmarks = Landmarks::of_patient(atlas, &model, carried)?;
        let (finite, no_finite) = match super::twin::patient_twin(atlas, &model) {
            Ok(mut finite) => {
                finite.mesh.coords = model.mesh.coords.clone();
                finite.node_sets = model.node_sets.clone();
                (Some(finite), None)
            }
            Err(why) => (None, Some(why)),
        };
        let mut s = SurgeryModel::new(
            model,
            finite,
            landmarks,
            &super::mucosa::teeth_of_atlas(atlas),
        )?;
        s.no_finite = no_finite;
        Ok(s)
    }

    /// The segments' rigid motions of a plan, pivots resolved on this model's landmarks.
    ///
    /// # Errors
    /// [`PlanError`] naming `file` and the pivot's line for a pivot that is no landmark.
    pub fn motions(&self, plan: &Plan, file: &str) -> Result<Vec<RigidMotion>, PlanError> {
        plan.moves
            .iter()
            .map(|m| {
                let pivot = match &m.pivot {
                    Pivot::Point(p) => *p,
                    Pivot::Default => {
                        segments::default_pivot(m.segment, &self.landmarks, &self.segments.cuts)
                            .map_err(|e| PlanError {
                                file: file.to_string(),
                                line: Some(m.pivot_line),
                                message: e.to_string(),
                            })?
                    }
                    Pivot::Landmark(name) => self
                        .landmarks
                        .position(&self.model, name)
                        .ok_or_else(|| PlanError {
                            file: file.to_string(),
                            line: Some(m.pivot_line),
                            message: format!(
                                "pivot \"{name}\" is no landmark of the model: expected \"default\", [x, y, z] in mm or one of {}",
                                self.landmarks.names().join(", ")
                            ),
                        })?,
                };
                Ok(RigidMotion {
                    segment: m.segment,
                    translation: m.translation(),
                    rotation: m.rotation(),
                    pivot,
                })
            })
            .collect()
    }

    /// The displacement of a bone point of `jaw` under the motions.
    pub fn bone_displacement(
        &self,
        jaw: Jaw,
        x: [f64; 3],
        motions: &[RigidMotion],
        kinematics: Kinematics,
    ) -> [f64; 3] {
        let of = |s: Segment| motions.iter().find(|m| m.segment == s);
        let cuts = &self.segments.cuts;
        let mut y = x;
        let mut sum = [0.0; 3];
        let mut move_by = |m: Option<&RigidMotion>, y: &mut [f64; 3]| {
            if let Some(m) = m {
                let from = if kinematics == Kinematics::Exact {
                    *y
                } else {
                    x
                };
                let to = m.apply(from, kinematics);
                for k in 0..3 {
                    sum[k] += to[k] - from[k];
                }
                *y = to;
            }
        };
        if cuts.contains(Segment::Chin, jaw, x) {
            move_by(of(Segment::Chin), &mut y);
        }
        for s in [Segment::Mandible, Segment::Maxilla] {
            if cuts.contains(s, jaw, x) {
                move_by(of(s), &mut y);
            }
        }
        sum
    }

    /// The step prescribing every bone-attached node's displacement but the released ones
    /// ([`SurgeryModel::released`], tied by [`SurgeryModel::ties`]), the top of the cap on
    /// the upper cut edge fixed ([`super::boundary`]).
    pub fn step(&self, name: &str, motions: &[RigidMotion], kinematics: Kinematics) -> Step {
        let mut step = Step::new_static(name);
        for &a in &self.cap_top {
            for dof in 0..3 {
                step.prescribed.push(Prescribed {
                    node: a,
                    dof,
                    value: 0.0,
                });
            }
        }
        for (&a, &jaw) in self.segments.bone.iter().zip(&self.segments.jaw) {
            if self.released.binary_search(&a).is_ok() {
                continue;
            }
            let u = self.bone_displacement(jaw, self.model.mesh.coords[a], motions, kinematics);
            for (dof, &value) in u.iter().enumerate() {
                step.prescribed.push(Prescribed {
                    node: a,
                    dof,
                    value: value + 0.0,
                });
            }
        }
        step
    }

    /// Every reported landmark's motion for the displacements `u` (3 per node).
    pub fn landmark_moves(
        &self,
        motions: &[RigidMotion],
        kinematics: Kinematics,
        u: &[f64],
    ) -> Vec<LandmarkMove> {
        let mut out = Vec::new();
        for name in super::landmarks::HARD {
            let (Some(p), Some(jaw)) = (self.landmarks.hard.get(name), landmark_jaw(name)) else {
                continue;
            };
            let segment = [Segment::Chin, Segment::Mandible, Segment::Maxilla]
                .into_iter()
                .find(|&s| self.segments.cuts.contains(s, jaw, *p));
            out.push(LandmarkMove {
                name: name.to_string(),
                kind: "hard",
                position: *p,
                displacement: self.bone_displacement(jaw, *p, motions, kinematics),
                node: None,
                segment,
            });
        }
        for name in super::landmarks::SOFT {
            let Some(&a) = self.landmarks.soft.get(name) else {
                continue;
            };
            out.push(LandmarkMove {
                name: name.to_string(),
                kind: "soft",
                position: self.model.mesh.coords[a],
                displacement: [u[3 * a], u[3 * a + 1], u[3 * a + 2]],
                node: Some(a),
                segment: None,
            });
        }
        out
    }

    /// The height between the incisor tips, separating upper from lower teeth, mm.
    pub fn occlusal_z(&self) -> f64 {
        let z = |n: &str| self.landmarks.hard.get(n).map_or(0.0, |p| p[2]);
        0.5 * (z("UI") + z("LI"))
    }

    /// The nodes that slide in contact with `sliding`: the mucosa over the teeth and the
    /// released tissue (which may then leave the bone and follows its curvature), sorted.
    pub fn slaves(&self) -> Vec<usize> {
        let mut v: Vec<usize> = self
            .surface
            .teeth
            .iter()
            .chain(&self.released)
            .copied()
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// The ties of the released nodes for the motions ([`BoneSurface::ties`]).
    pub fn ties(
        &self,
        motions: &[RigidMotion],
        kinematics: Kinematics,
    ) -> Vec<maxillo_fem::contact::Tie> {
        self.surface.ties(self, &self.released, motions, kinematics)
    }

    /// The deepest penetration of a soft-tissue node that can touch the bone and teeth
    /// (`SKIN`, the mucosa over the teeth, the released tissue) into the moved bone and
    /// teeth surface for displacements `u`, mm (0 when none penetrates). The cheeks'
    /// inner nodes over the oral cavity rest on nothing and are left out, and so is a node
    /// already inside the surface at rest (beyond its border, [`REST_INSIDE`]).
    pub fn penetration(&self, surface: &MovedSurface, u: &[f64]) -> f64 {
        let coords = &self.model.mesh.coords;
        self.touching
            .iter()
            .filter_map(|&a| {
                let x = [0, 1, 2].map(|k| coords[a][k] + u[3 * a + k]);
                surface.gap(x).map(|g| -g)
            })
            .fold(0.0, f64::max)
    }

    /// Landmark motions and ratios of a displacement field.
    pub fn assess(
        &self,
        motions: &[RigidMotion],
        kinematics: Kinematics,
        u: &[f64],
    ) -> (Vec<LandmarkMove>, Vec<RatioCheck>) {
        let landmarks = self.landmark_moves(motions, kinematics, u);
        let ratios = ratios::check(|n| {
            landmarks
                .iter()
                .find(|l| l.name == n)
                .map(|l| l.displacement)
        });
        (landmarks, ratios)
    }

    /// Solves the soft tissue for the motions.
    ///
    /// # Errors
    /// [`OsteotomyError::Solve`] when the solve fails; [`OsteotomyError::Model`] for a
    /// nonlinear solve without a finite-strain model or with an increment count outside
    /// 1 ..= 1000.
    pub fn predict(
        &self,
        motions: &[RigidMotion],
        kinematics: Kinematics,
        deformation: Deformation,
    ) -> Result<Prediction, OsteotomyError> {
        let t = Instant::now();
        let mut step = self.step("OSTEOTOMY", motions, kinematics);
        let options = Options::default();
        let moved = self.surface.moved(self, motions, Kinematics::Exact);
        let mut contact_iterations = 0;
        let (mut contact_nodes, mut tied_nodes) = (0, 0);
        // the increments of a large-deformation contact solve's first iteration
        let mut first_increments = None;
        let (u, equations, increments) = match deformation {
            Deformation::Linear => {
                // sliding: the released tissue in contact too (it may leave the bone and
                // follows its curvature); otherwise tied to the tangent plane (linear)
                let (slaves, ties) = if self.sliding {
                    (self.slaves(), Vec::new())
                } else {
                    (Vec::new(), self.ties(motions, kinematics))
                };
                let slaves = &slaves[..];
                let opts = contact_options();
                let c =
                    solve_static_contact_tied(&self.model, &step, slaves, &moved, &ties, &opts)?;
                contact_iterations = if slaves.is_empty() { 0 } else { c.iterations };
                contact_nodes = slaves.len();
                tied_nodes = ties.len();
                (c.u, c.equations, 1)
            }
            Deformation::Nonlinear { increments } => {
                if !(1..=1000).contains(&increments) {
                    return Err(OsteotomyError::Model {
                        what: format!("{increments} increments: expected 1 ..= 1000"),
                    });
                }
                let model = self.finite.as_ref().ok_or_else(|| OsteotomyError::Model {
                    what: format!(
                        "the model has no finite-strain materials for a nonlinear solve{}",
                        self.no_finite
                            .as_ref()
                            .map_or(String::new(), |why| format!(": {why}"))
                    ),
                })?;
                // sliding: the mucosa over the teeth and the released tissue in contact,
                // the obstacle carried with the bone over the increments; otherwise (no
                // ties in large deformation) the released tissue moves with its bone
                let slaves = if self.sliding {
                    self.slaves()
                } else {
                    Vec::new()
                };
                for (&a, &jaw) in self.segments.bone.iter().zip(&self.segments.jaw) {
                    if self.released.binary_search(&a).is_ok() && !self.sliding {
                        let d = self.bone_displacement(
                            jaw,
                            self.model.mesh.coords[a],
                            motions,
                            kinematics,
                        );
                        for (dof, &value) in d.iter().enumerate() {
                            step.prescribed.push(Prescribed {
                                node: a,
                                dof,
                                value,
                            });
                        }
                    }
                }
                let size = 1.0 / increments as f64;
                let inc = Incrementation {
                    initial: size,
                    maximum: size,
                    ..Incrementation::default()
                };
                step.nlgeom = true;
                step.procedure = Procedure::Static(inc);
                let mut sys = System::new(model, &step, true, &options)?;
                let s = if slaves.is_empty() {
                    newton::solve_static_nonlinear(
                        &mut sys,
                        &step,
                        &inc,
                        &StepStart::default(),
                        &mut |_, _| {},
                    )?
                } else {
                    let coords = &self.model.mesh.coords;
                    let shifts: Vec<[f64; 3]> = slaves
                        .iter()
                        .map(|&a| {
                            self.surface.jaw[a].map_or([0.0; 3], |jaw| {
                                self.bone_displacement(jaw, coords[a], motions, kinematics)
                            })
                        })
                        .collect();
                    let c = solve_static_contact_nonlinear(
                        &mut sys,
                        &step,
                        &inc,
                        &slaves,
                        &shifts,
                        &moved,
                        &contact_options(),
                    )?;
                    contact_iterations = c.iterations;
                    contact_nodes = slaves.len();
                    first_increments = Some(c.increments);
                    c.solution
                };
                let n = first_increments.unwrap_or(s.increments.len());
                (s.u, s.equations, n)
            }
        };
        let (landmarks, ratios) = self.assess(motions, kinematics, &u);
        let max_penetration_mm = Some(self.penetration(&moved, &u));
        Ok(Prediction {
            motions: motions.to_vec(),
            landmarks,
            ratios,
            solve: SolveRecord {
                deformation,
                sliding: self.sliding,
                contact_iterations,
                contact_nodes,
                tied_nodes,
                max_penetration_mm,
                equations,
                prescribed_nodes: step.prescribed.len() / 3,
                increments,
                time_s: t.elapsed().as_secs_f64(),
            },
            u,
            step,
        })
    }
}
