//! A patient's face model from the patient's CT surfaces: the generic atlas registered
//! onto the skin and the skull by Mesh-Matching ([`maxillo_registration`]).
//!
//! The model's `SKIN` nodes are matched to the skin surface and its bone-attached nodes
//! (`SKULL_FIXED`, with `MAXILLA` and `MANDIBLE` where the model has them) to the skull
//! surface, by one smooth transform (similarity, then B-spline levels of 40 to 5 mm); every
//! other node follows it, muscle fibres are mapped by its deformation gradient, and
//! elements that come out inverted or below half the model's smallest scaled Jacobian are
//! repaired (surface nodes slide on their surface). Any model of `C3D8*` / `C3D6*`
//! elements with the node sets `SKIN` and `SKULL_FIXED` can be matched
//! ([`match_model`]); [`match_atlas`] also carries the atlas's muscles, landmarks and
//! load step over to the patient.
//!
//! Distances alone leave the model free to slide along the skin, and a patient's lips
//! can sit higher or lower on a flat profile than the atlas's: given the generic head,
//! points of the mid-sagittal skin profile at the subnasale, labrale superius, stomion,
//! labrale inferius, soft pogonion and soft menton (2.5 mm up the chin's curve, off the
//! step to the neck) are paired with the patient's profile and fitted as
//! correspondences. Their heights are carried from one profile to the other through the
//! features both show ([`pair_by_features`]: nasal base, mouth slit, labiomental fold, soft
//! chin, menton), so a face that is longer, larger or has its jaws moved against each
//! other (class II and III, a longer or shorter mandible) keeps its lips where the
//! patient's are; 1D shape matching ([`match_profiles`]) is the fallback when fewer than
//! two features are shared. (The subnasale sits on the nearly straight slope of the upper
//! lip, where a local shape match is blind to shifts along the slope: it is placed
//! between the nasal base and the slit instead.) A pair is kept only when a first,
//! surface-only match agrees with it within [`PatientOptions::landmark_tolerance`]
//! (default 12 mm), so a failed pairing cannot pull the model away.
//!
//! Surfaces are triangle meshes in patient LPS mm, normals outward (as
//! `maxillo_imaging::marching_cubes` makes them); they may cover more than the model
//! (a whole head).

use std::collections::BTreeMap;

use maxillo_fem::element::Shape;
use maxillo_fem::material::Orientation;
use maxillo_fem::model::Model;
use maxillo_geometry::TriMesh;
use maxillo_registration::{
    boundary_triangles, mesh_matching, scaled_jacobian, surface, Cell, CellKind, Correspondence,
    ElasticTransform, Group, MatchError, MatchInput, MatchOptions, MatchReport, Similarity,
};
use serde::Serialize;

mod profile;
pub mod quality;

pub use profile::{
    features, head_profile, match_profiles, mesh_profile, pair_by_features, Features, Profile,
};

use crate::anatomy::Head;
use crate::atlas::Atlas;

/// Name of the outer-surface node set.
pub const SKIN_SET: &str = "SKIN";
/// Name of the node set attached to the fixed skull.
pub const SKULL_SET: &str = "SKULL_FIXED";
/// Further bone-attached node sets matched to the skull when present.
pub const BONE_SETS: [&str; 2] = ["MAXILLA", "MANDIBLE"];

/// Options of [`match_model`] and [`match_atlas`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PatientOptions {
    pub registration: MatchOptions,
    /// Relative weights of the skin and bone groups (> 0).
    pub skin_weight: f64,
    pub bone_weight: f64,
    /// Elements must end with a scaled Jacobian of at least this fraction of the model's
    /// smallest one (0 ..= 1; default 0.5), else they are repaired.
    pub quality_fraction: f64,
    /// Total weight (>= 0; 0 turns them off) of the mid-sagittal profile landmarks
    /// (subnasale, lips, stomion, soft pogonion) found on the generic head and on the
    /// patient's skin and fitted as point correspondences ([`match_atlas`] only).
    pub landmark_weight: f64,
    /// A profile landmark pair is used only when the surface-only match maps the generic
    /// point within this distance of the patient's, mm (> 0).
    pub landmark_tolerance: f64,
}

impl PatientOptions {
    /// The registrations to try in turn until one gives a valid model after repair: these
    /// options, then the same lattices five times stiffer, then the stiffer ones without the
    /// finest lattice, then without the two finest. A finer lattice follows the skin more
    /// closely but can fold the elements of a model far from the patient.
    pub fn escalation(&self) -> Vec<PatientOptions> {
        let e = &self.registration.elastic;
        let levels = e.spacings.len().min(e.lambda.len());
        let stiffer = |keep: usize| {
            let mut o = self.clone();
            o.registration.elastic.spacings = e.spacings[..keep].to_vec();
            o.registration.elastic.lambda = e.lambda[..keep].iter().map(|l| 5.0 * l).collect();
            o
        };
        let mut out = vec![self.clone()];
        for keep in [levels, levels.saturating_sub(1), levels.saturating_sub(2)] {
            if keep >= 1 {
                out.push(stiffer(keep));
            }
        }
        out
    }
}

impl Default for PatientOptions {
    fn default() -> Self {
        PatientOptions {
            registration: MatchOptions::default(),
            skin_weight: 1.0,
            bone_weight: 1.0,
            quality_fraction: 0.5,
            landmark_weight: 1.0,
            landmark_tolerance: 12.0,
        }
    }
}

/// Wall-clock seconds of the stages of [`match_model`] (the final registration's own
/// stages are in [`MatchReport::timings`]).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PatientTimings {
    /// Building the query structures of the two surfaces.
    pub surfaces_s: f64,
    /// The surface-only registration the landmark pairs are checked against.
    pub surface_only_s: f64,
    /// Profiles and their pairing.
    pub profile_s: f64,
    /// The final registration (with the pairs).
    pub final_s: f64,
    pub total_s: f64,
}

impl PatientOptions {
    /// Checks the weights, the tolerance and the quality fraction.
    ///
    /// # Errors
    /// [`PatientError::BadOption`] naming the first one out of range.
    pub fn validate(&self) -> Result<(), PatientError> {
        let checks = [
            (
                "skin_weight",
                self.skin_weight,
                self.skin_weight > 0.0,
                "> 0",
            ),
            (
                "bone_weight",
                self.bone_weight,
                self.bone_weight > 0.0,
                "> 0",
            ),
            (
                "landmark_weight",
                self.landmark_weight,
                self.landmark_weight >= 0.0,
                ">= 0",
            ),
            (
                "landmark_tolerance",
                self.landmark_tolerance,
                self.landmark_tolerance > 0.0,
                "> 0 mm",
            ),
            (
                "quality_fraction",
                self.quality_fraction,
                (0.0..=1.0).contains(&self.quality_fraction),
                "0 ..= 1",
            ),
        ];
        for (name, value, ok, expected) in checks {
            if !(ok && value.is_finite()) {
                return Err(PatientError::BadOption {
                    name,
                    value,
                    expected,
                });
            }
        }
        Ok(())
    }
}

/// Why a model could not be matched.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PatientError {
    #[error("the model has no node set {name} (needed: {SKIN_SET} on the skin, {SKULL_SET} on the skull)")]
    MissingSet { name: &'static str },
    #[error("element {label} is a {kind}; Mesh-Matching handles C3D8 and C3D6 elements only")]
    UnsupportedElement { label: u64, kind: String },
    #[error("option {name} = {value} is invalid: expected {expected}")]
    BadOption {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error("no registration gave a valid patient model ({tries} tries, each leaving inverted elements after repair)")]
    NoValidModel { tries: usize },
    #[error(transparent)]
    Registration(#[from] MatchError),
}

/// A model matched to a patient: moved nodes, mapped fibres, the transform and the report.
#[derive(Debug, Clone)]
pub struct MatchedModel {
    pub model: Model,
    /// Per element, the mapped unit fibre (where the input had one).
    pub fibres: Vec<Option<[f64; 3]>>,
    pub transform: ElasticTransform,
    pub report: MatchReport,
    /// Smallest corner scaled Jacobian of the input model.
    pub model_min_scaled_jacobian: f64,
    /// The profile landmarks paired between the generic head and the patient.
    pub correspondences: Vec<Correspondence>,
    /// The nodes of each of `report.groups` (skin, then the union of the bone sets), in
    /// the order of their distances there.
    pub group_nodes: Vec<Vec<usize>>,
    pub timings: PatientTimings,
}

/// The patient's face model: the atlas with its nodes, fibres, muscle paths and
/// load step carried over, and how it was obtained.
#[derive(Debug, Clone)]
pub struct PatientModel {
    /// The moved atlas (landmarks are node indices, so they move with it).
    pub atlas: Atlas,
    /// The generic head's landmarks (hard and soft, by name) mapped by the transform,
    /// LPS mm: the predicted positions of the patient's landmarks. (The atlas's landmark
    /// nodes sit off these by up to the element size.)
    pub landmarks: BTreeMap<String, [f64; 3]>,
    pub transform: ElasticTransform,
    pub report: MatchReport,
    pub model_min_scaled_jacobian: f64,
    /// The profile landmarks paired between the generic head and the patient.
    pub correspondences: Vec<Correspondence>,
    /// The nodes of each of `report.groups` (skin, then the union of the bone sets), in
    /// the order of their distances there.
    pub group_nodes: Vec<Vec<usize>>,
    pub timings: PatientTimings,
}

/// The registration's cell for a mesh shape: linear hexahedra and wedges; `None` for the
/// shapes Mesh-Matching does not handle.
pub fn cell_kind(shape: Shape) -> Option<CellKind> {
    match shape {
        Shape::Hex8 => Some(CellKind::Hex8),
        Shape::Wedge6 => Some(CellKind::Wedge6),
        Shape::Tri3
        | Shape::Tri6
        | Shape::Quad4
        | Shape::Quad8
        | Shape::Tet4
        | Shape::Tet10
        | Shape::Wedge15
        | Shape::Hex20 => None,
    }
}

fn cells_of(model: &Model) -> Result<Vec<Cell>, PatientError> {
    model
        .mesh
        .elements
        .iter()
        .map(|el| {
            let Some(kind) = cell_kind(el.kind.shape) else {
                return Err(PatientError::UnsupportedElement {
                    label: el.label,
                    kind: el.kind.name(),
                });
            };
            Ok(Cell {
                kind,
                nodes: el.nodes.clone(),
            })
        })
        .collect()
}

/// Boundary triangles of `cells` whose three nodes are all in `set`.
fn set_surface(cells: &[Cell], set: &[usize], nodes: usize) -> Vec<[usize; 3]> {
    let mut inside = vec![false; nodes];
    for &a in set {
        if a < nodes {
            inside[a] = true;
        }
    }
    boundary_triangles(cells)
        .into_iter()
        .filter(|t| t.iter().all(|&a| inside[a]))
        .collect()
}

/// Matches any hexahedron/wedge model with node sets `SKIN` and `SKULL_FIXED` to a
/// patient's skin and skull surfaces (LPS mm). `fibres` holds one optional direction per
/// element (may be empty). With `generic_head` (the head the model was built on), profile
/// landmarks are paired as well (see [`PatientOptions::landmark_weight`]).
///
/// # Errors
/// [`PatientError::MissingSet`] without `SKIN` or `SKULL_FIXED`,
/// [`PatientError::UnsupportedElement`] for other element shapes,
/// [`PatientError::BadOption`], and [`PatientError::Registration`] for empty or malformed
/// surfaces or surfaces that do not overlap the model ([`MatchError::NoOverlap`]).
pub fn match_model(
    model: &Model,
    fibres: &[Option<[f64; 3]>],
    skin: &TriMesh,
    skull: &TriMesh,
    options: &PatientOptions,
    generic_head: Option<&Head>,
) -> Result<MatchedModel, PatientError> {
    options.validate()?;
    let skin_nodes = model
        .node_sets
        .get(SKIN_SET)
        .filter(|s| !s.is_empty())
        .ok_or(PatientError::MissingSet { name: SKIN_SET })?;
    let mut bone_nodes = model
        .node_sets
        .get(SKULL_SET)
        .filter(|s| !s.is_empty())
        .ok_or(PatientError::MissingSet { name: SKULL_SET })?
        .clone();
    for name in BONE_SETS {
        if let Some(s) = model.node_sets.get(name) {
            bone_nodes.extend(s);
        }
    }
    bone_nodes.sort_unstable();
    bone_nodes.dedup();
    let cells = cells_of(model)?;
    let n = model.mesh.num_nodes();
    let t0 = std::time::Instant::now();
    let mut timings = PatientTimings::default();
    let skin_sd = surface("skin", skin)?;
    let skull_sd = surface("skull", skull)?;
    let points = &model.mesh.coords;
    let model_min = cells
        .iter()
        .map(|c| {
            let x: Vec<[f64; 3]> = c.nodes.iter().map(|&a| points[a]).collect();
            scaled_jacobian(c.kind, &x)
        })
        .fold(f64::INFINITY, f64::min);
    let group_nodes = vec![skin_nodes.clone(), bone_nodes.clone()];
    let groups = vec![
        Group {
            name: SKIN_SET.to_string(),
            surface: set_surface(&cells, skin_nodes, n),
            nodes: skin_nodes.clone(),
            target: &skin_sd,
            weight: options.skin_weight,
        },
        Group {
            name: "BONE".to_string(),
            surface: set_surface(&cells, &bone_nodes, n),
            nodes: bone_nodes,
            target: &skull_sd,
            weight: options.bone_weight,
        },
    ];
    let mut reg = options.registration.clone();
    reg.repair.floor = (options.quality_fraction * model_min).max(0.0);
    let mut input = MatchInput {
        points,
        cells: &cells,
        groups,
        directions: fibres,
        correspondences: Vec::new(),
    };
    timings.surfaces_s = t0.elapsed().as_secs_f64();
    let mut out = mesh_matching(&input, &reg)?;
    timings.surface_only_s = out.report.timings.total_s;
    if let (Some(head), true) = (generic_head, options.landmark_weight > 0.0) {
        // pairs the surface-only match disagrees with by more than the tolerance are
        // taken as failed detections
        let sim = out.report.initial;
        let t = std::time::Instant::now();
        input.correspondences = profile_pairs(head, skin, &sim, options.landmark_weight)
            .into_iter()
            .filter(|c| {
                let q = out.transform.apply(c.source);
                let d = (0..3).map(|a| (q[a] - c.target[a]).powi(2)).sum::<f64>();
                d.sqrt() <= options.landmark_tolerance
            })
            .collect();
        if !input.correspondences.is_empty() {
            reg.initial = Some(sim);
            timings.profile_s = t.elapsed().as_secs_f64();
            out = mesh_matching(&input, &reg)?;
            timings.final_s = out.report.timings.total_s;
        }
    }
    let mut moved = model.clone();
    moved.mesh.coords = out.points;
    for (section, f) in moved.sections.iter_mut().zip(&out.directions) {
        if let (Some(f), Some(_)) = (f, section.orientation.as_ref()) {
            section.orientation = Orientation::from_fibre(*f);
        }
    }
    moved.heading = format!("{} matched to a patient (units mm, N, MPa)", model.heading);
    timings.total_s = t0.elapsed().as_secs_f64();
    Ok(MatchedModel {
        model: moved,
        fibres: out.directions,
        transform: out.transform,
        report: out.report,
        model_min_scaled_jacobian: model_min,
        correspondences: input.correspondences,
        group_nodes,
        timings,
    })
}

/// Matches the atlas to a patient's skin and skull surfaces (LPS mm) and carries its
/// muscles (paths and insertions mapped by the transform), fibres, landmarks and its
/// zygomaticus load step over to the patient.
///
/// # Errors
/// As [`match_model`].
pub fn match_atlas(
    atlas: &Atlas,
    skin: &TriMesh,
    skull: &TriMesh,
    options: &PatientOptions,
) -> Result<PatientModel, PatientError> {
    let head = Head::new(atlas.params.head).ok();
    let m = match_model(
        &atlas.model,
        &atlas.fibres,
        skin,
        skull,
        options,
        head.as_ref(),
    )?;
    let mut patient = atlas.clone();
    patient.model = m.model;
    patient.fibres = m.fibres;
    for info in &mut patient.muscles {
        for p in info.insertions.iter_mut() {
            *p = m.transform.apply(*p);
        }
        for path in info.paths.iter_mut() {
            for p in path.iter_mut() {
                *p = m.transform.apply(*p);
            }
        }
    }
    // loads follow the new fibres and element volumes
    let steps = std::mem::take(&mut patient.model.steps);
    for step in steps {
        let rebuilt = if step.name == "ZYGOMATICUS_MAJOR_L_1N" {
            patient
                .muscle_step(&step.name, &[("ZYGOMATICUS_MAJOR_L", 1.0)])
                .ok()
        } else {
            None
        };
        patient.model.steps.push(rebuilt.unwrap_or(step));
    }
    let landmarks = head
        .map(|h| {
            h.landmarks()
                .into_iter()
                .map(|l| (l.name.to_string(), m.transform.apply(l.position)))
                .collect()
        })
        .unwrap_or_default();
    Ok(PatientModel {
        atlas: patient,
        landmarks,
        transform: m.transform,
        report: m.report,
        model_min_scaled_jacobian: m.model_min_scaled_jacobian,
        correspondences: m.correspondences,
        group_nodes: m.group_nodes,
        timings: m.timings,
    })
}

/// The generic head's landmarks paired along the mid-sagittal profile by its features.
const PROFILE_MARKS: [&str; 6] = ["Sn", "Ls", "Sto", "Li", "Pg'", "Me'"];
/// The soft menton is paired this far (mm) up the chin's curve, off the step to the neck.
const MENTON_LIFT: f64 = 2.5;
/// Those paired by local shape matching when the profiles do not share two features.
const SHAPE_MARKS: [&str; 4] = ["Ls", "Sto", "Li", "Pg'"];

/// Profile landmarks of the generic head paired with points of the patient's skin profile
/// (in the atlas frame `sim^-1` maps the patient to): by the profiles' features
/// ([`pair_by_features`]), else by [`match_profiles`].
fn profile_pairs(
    head: &Head,
    skin: &TriMesh,
    sim: &Similarity,
    weight: f64,
) -> Vec<Correspondence> {
    let Some(sto) = head.landmarks().into_iter().find(|l| l.name == "Sto") else {
        return Vec::new();
    };
    let marks = |names: &[&str]| -> Vec<(&'static str, f64)> {
        head.landmarks()
            .into_iter()
            .filter(|l| names.contains(&l.name))
            .map(|l| {
                let lift = if l.name == "Me'" { MENTON_LIFT } else { 0.0 };
                (l.name, l.position[2] + lift)
            })
            .collect()
    };
    let z = sto.position[2];
    let (z0, z1) = (z - 90.0, z + 60.0);
    let generic = head_profile(head, z0, z1);
    let patient = mesh_profile(skin, sim, z0, z1);
    let mut pairs = pair_by_features(&generic, &patient, &marks(&PROFILE_MARKS), z);
    if pairs.is_empty() {
        // the global stretch over subnasale to soft pogonion
        let (lo, hi) = head
            .landmarks()
            .into_iter()
            .filter(|l| l.name == "Sn" || l.name == "Pg'")
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), m| {
                (l.min(m.position[2]), h.max(m.position[2]))
            });
        let reach: Vec<(&'static str, f64, f64)> = marks(&SHAPE_MARKS)
            .into_iter()
            .map(|(n, mz)| (n, mz, if n == "Pg'" { 10.0 } else { 6.0 }))
            .collect();
        pairs = match_profiles(&generic, &patient, &reach, (lo - 5.0, hi + 5.0), z);
    }
    let w = weight / pairs.len().max(1) as f64;
    pairs
        .into_iter()
        .map(|(name, g, p)| Correspondence {
            name,
            source: g,
            target: sim.apply(p),
            weight: w,
        })
        .collect()
}

/// The model to match: the generic atlas (its muscles, landmarks and load step are carried
/// over) or any deck of hexahedra and wedges with the node sets `SKIN` and `SKULL_FIXED`.
#[derive(Debug, Clone, Copy)]
pub enum Subject<'a> {
    Atlas(&'a Atlas),
    Deck(&'a Model),
}

impl Subject<'_> {
    /// The finite-element model being matched.
    pub fn model(&self) -> &Model {
        match self {
            Subject::Atlas(at) => &at.model,
            Subject::Deck(m) => m,
        }
    }
}

/// One registration of [`match_until_valid`]: its B-spline levels and what it left.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Attempt {
    pub spacings_mm: Vec<f64>,
    pub lambda: Vec<f64>,
    pub invalid_elements_after_repair: usize,
    /// Wall-clock time of the try, s.
    #[serde(skip)]
    pub seconds: f64,
}

/// A valid patient model and how it was reached.
#[derive(Debug, Clone)]
pub struct ValidMatch {
    pub model: Model,
    /// The moved atlas (for [`Subject::Atlas`]).
    pub atlas: Option<Atlas>,
    /// The generic head's landmarks mapped to the patient (atlas only; else empty).
    pub landmarks: BTreeMap<String, [f64; 3]>,
    pub report: MatchReport,
    /// Per node, the distance to its target surface ([`quality::node_distances`]).
    pub distances: Vec<f64>,
    pub attempts: Vec<Attempt>,
}

/// Matches `subject` to the skin and skull surfaces with the default options, and with
/// stiffer and coarser ones ([`PatientOptions::escalation`]) while elements stay inverted
/// after repair; `start` (from landmarks) replaces the automatic initial alignment.
///
/// # Errors
/// As [`match_model`], and [`PatientError::NoValidModel`] when every try leaves inverted
/// elements.
pub fn match_until_valid(
    subject: Subject,
    skin: &TriMesh,
    skull: &TriMesh,
    start: Option<Similarity>,
) -> Result<ValidMatch, PatientError> {
    let mut attempts = Vec::new();
    for mut options in PatientOptions::default().escalation() {
        options.registration.initial = start;
        let t = std::time::Instant::now();
        let (model, atlas, landmarks, report, group_nodes) = match subject {
            Subject::Atlas(at) => {
                let p = match_atlas(at, skin, skull, &options)?;
                (
                    p.atlas.model.clone(),
                    Some(p.atlas),
                    p.landmarks,
                    p.report,
                    p.group_nodes,
                )
            }
            Subject::Deck(model) => {
                let fibres = quality::deck_fibres(model);
                let m = match_model(model, &fibres, skin, skull, &options, None)?;
                (m.model, None, BTreeMap::new(), m.report, m.group_nodes)
            }
        };
        let invalid = quality::invalid_elements(&model);
        attempts.push(Attempt {
            spacings_mm: options.registration.elastic.spacings.clone(),
            lambda: options.registration.elastic.lambda.clone(),
            invalid_elements_after_repair: invalid,
            seconds: t.elapsed().as_secs_f64(),
        });
        if invalid == 0 {
            let distances = quality::node_distances(&model, &report.groups, &group_nodes);
            return Ok(ValidMatch {
                model,
                atlas,
                landmarks,
                report,
                distances,
                attempts,
            });
        }
    }
    Err(PatientError::NoValidModel {
        tries: attempts.len(),
    })
}
