//! What the page draws and combines: the skin and the bone surface of the model, each
//! vertex's 18 unit responses, and the landmarks' unit responses (hard landmarks move
//! with their segment, linearised; soft ones with their node), so that the browser
//! predicts any plan with default pivots as the same combination `face osteotomy
//! --response` makes.

use std::collections::BTreeMap;

use maxillo_face::atlas::Atlas;
use maxillo_face::osteotomy::plan::{MAX_ROTATION, MAX_TRANSLATION};
use maxillo_face::osteotomy::ratios::{MIN_HARD_MOTION, RATIOS};
use maxillo_face::osteotomy::{Kinematics, RigidMotion};
use maxillo_geometry::TriMesh;
use serde_json::{json, Value};

use super::Loaded;

/// The surfaces drawn, as model nodes.
pub(crate) struct Scene {
    /// The model node of each vertex: the skin's first, in the order their faces first
    /// name them (the order of `face osteotomy`'s `skin_after.stl`), then the bone's.
    pub nodes: Vec<usize>,
    /// How many of `nodes` are the skin's.
    pub skin_vertices: usize,
    /// Triangles of the skin and of the bone surface, indices into `nodes`.
    pub skin: Vec<[u32; 3]>,
    pub bone: Vec<[u32; 3]>,
}

/// Adds the polygons' vertices to `nodes` (first appearance) and returns their fan
/// triangles.
fn triangulate(
    polygons: &[Vec<usize>],
    index: &mut BTreeMap<usize, u32>,
    nodes: &mut Vec<usize>,
) -> Vec<[u32; 3]> {
    let mut triangles = Vec::new();
    for f in polygons {
        let ids: Vec<u32> = f
            .iter()
            .map(|&a| {
                *index.entry(a).or_insert_with(|| {
                    nodes.push(a);
                    (nodes.len() - 1) as u32
                })
            })
            .collect();
        for k in 1..ids.len().saturating_sub(1) {
            triangles.push([ids[0], ids[k], ids[k + 1]]);
        }
    }
    triangles
}

impl Scene {
    /// The skin (outer faces of the outermost layer) and the bone surface (inner faces of
    /// the layer on the bone) of the atlas's numbering.
    pub fn new(atlas: &Atlas) -> Scene {
        let skin_faces = atlas.layer_outer_faces(2 * atlas.params.layers - 1);
        let bone_faces: Vec<Vec<usize>> = atlas
            .model
            .mesh
            .elements
            .iter()
            .zip(&atlas.element_layer)
            .filter(|(_, &layer)| layer == 0)
            .map(|(e, _)| e.nodes[..e.nodes.len() / 2].to_vec())
            .collect();
        let mut index = BTreeMap::new();
        let mut nodes = Vec::new();
        let skin = triangulate(&skin_faces, &mut index, &mut nodes);
        let skin_vertices = nodes.len();
        let bone = triangulate(&bone_faces, &mut index, &mut nodes);
        Scene {
            nodes,
            skin_vertices,
            skin,
            bone,
        }
    }

    /// The skin displaced by `u` (3 per model node, mm).
    pub fn skin_mesh(&self, coords: &[[f64; 3]], u: &[f64]) -> TriMesh {
        let vertices = self.nodes[..self.skin_vertices]
            .iter()
            .map(|&a| [0, 1, 2].map(|k| coords[a][k] + u[3 * a + k]))
            .collect();
        TriMesh {
            vertices,
            triangles: self.skin.clone(),
        }
    }

    /// A model field (3 per node) at the vertices, flat.
    pub fn at_vertices(&self, u: &[f64]) -> Vec<f64> {
        self.nodes
            .iter()
            .flat_map(|&a| [u[3 * a], u[3 * a + 1], u[3 * a + 2]])
            .collect()
    }
}

/// The unit motion `i` of the planner (segment `i / 6`; translation x, y, z, then
/// rotation about x, y, z through the default pivot).
fn unit_motion(l: &Loaded, i: usize) -> RigidMotion {
    let seg = i / 6;
    let mut m = RigidMotion {
        segment: l.planner.segments[seg],
        translation: [0.0; 3],
        rotation: [0.0; 3],
        pivot: l.planner.pivots[seg],
    };
    if i % 6 < 3 {
        m.translation[i % 6] = 1.0;
    } else {
        m.rotation[i % 6 - 3] = 1.0;
    }
    m
}

/// Each landmark with its unit responses (18 x 3, mm per unit motion, flat).
fn landmark_responses(l: &Loaded) -> Vec<Value> {
    let mut by_name: BTreeMap<String, (Value, Vec<f64>)> = BTreeMap::new();
    let mut order = Vec::new();
    for (i, r) in l.planner.responses.iter().enumerate() {
        let m = unit_motion(l, i);
        let moves = l.surgery.landmark_moves(&[m], Kinematics::Linearised, r);
        for lm in moves {
            let entry = by_name.entry(lm.name.clone()).or_insert_with(|| {
                order.push(lm.name.clone());
                (
                    json!({"name": lm.name, "kind": lm.kind, "position": lm.position}),
                    Vec::new(),
                )
            });
            entry.1.extend_from_slice(&lm.displacement);
        }
    }
    order
        .iter()
        .filter_map(|n| by_name.remove(n))
        .map(|(mut v, r)| {
            v["responses"] = json!(r);
            v
        })
        .collect()
}

/// The page's model: surfaces, responses, landmarks, ratios and limits (JSON).
pub(crate) fn model_json(l: &Loaded, scene: &Scene) -> Value {
    let coords = &l.surgery.model.mesh.coords;
    let positions: Vec<f64> = scene.nodes.iter().flat_map(|&a| coords[a]).collect();
    let responses: Vec<Vec<f64>> = l
        .planner
        .responses
        .iter()
        .map(|r| scene.at_vertices(r))
        .collect();
    let ratios: Vec<Value> = RATIOS
        .iter()
        .map(|r| json!({"name": r.name, "soft": r.soft, "hard": r.hard, "segment": r.segment, "range": [r.range.0, r.range.1], "source": r.source}))
        .collect();
    json!({
        "model": l.name,
        "responses_from": l.responses_from,
        "tissue": l.tissue,
        "sliding": l.surgery.sliding,
        "units": "mm, degrees; DICOM LPS coordinates (x left, y posterior, z superior)",
        "limits": {"translation_mm": MAX_TRANSLATION, "rotation_deg": MAX_ROTATION},
        "segments": l.planner.segments,
        "pivots_mm": l.planner.pivots,
        "layout": "responses: for each segment translations x, y, z (1 mm) then rotations about x, y, z (1 rad, linearised, about the default pivot); 3 values per vertex",
        "nodes": scene.nodes,
        "skin_vertices": scene.skin_vertices,
        "positions": positions,
        "skin": scene.skin.iter().flatten().collect::<Vec<_>>(),
        "bone": scene.bone.iter().flatten().collect::<Vec<_>>(),
        "responses": responses,
        "landmarks": landmark_responses(l),
        "ratios": ratios,
        "min_hard_motion_mm": MIN_HARD_MOTION,
    })
}
