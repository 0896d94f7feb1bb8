//! What `face match` writes besides its summary: the VTU, the landmarks, the pictures.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Result;
use maxillo_face::anatomy::{Head, LandmarkKind};
use maxillo_face::atlas::Atlas;
use maxillo_face::patient::{quality, SKIN_SET};
use maxillo_fem::model::Model;
use maxillo_geometry::TriMesh;
use maxillo_io::vtu::Values;
use serde::Serialize;

use crate::render::{self, Caption, View};

/// A landmark of the patient model, LPS mm (0.1 um); `kind` is empty where unknown.
#[derive(Debug, Clone, Serialize)]
pub struct PatientLandmark {
    pub name: String,
    pub kind: Option<LandmarkKind>,
    pub position: [f64; 3],
}

/// The model with its orientation axes rounded to 12 decimals, so that an `*ORIENTATION`
/// data line (six numbers) stays within CalculiX's 132 characters; the deck text is the
/// same on every run.
pub(super) fn short_orientations(model: &Model) -> Model {
    let mut m = model.clone();
    for s in &mut m.sections {
        if let Some(o) = s.orientation.as_mut() {
            o.axes = o.axes.map(|x| (x * 1e12).round() / 1e12);
        }
    }
    m
}

pub(super) fn write_vtu(path: &Path, model: &Model, distances: &[f64]) -> Result<()> {
    let sj = quality::scaled_jacobians(model);
    let cells = crate::results::cell_fields(model);
    let mut cell_data: Vec<(&str, Values)> = cells
        .iter()
        .map(|(n, v)| (n.as_str(), Values::Integers(v)))
        .collect();
    cell_data.push(("scaled_jacobian", Values::Scalars(&sj)));
    let point_data = [("distance_to_target_mm", Values::Scalars(distances))];
    crate::results::write_vtu(path, &model.mesh, &point_data, &cell_data)?;
    Ok(())
}

/// The landmarks of the patient model as `{name, kind, position}` (LPS mm): the generic
/// head's landmarks mapped by the registration, else the atlas's landmark nodes.
pub(super) fn landmark_list(
    mapped: &BTreeMap<String, [f64; 3]>,
    atlas: Option<&Atlas>,
    model: &Model,
) -> Vec<PatientLandmark> {
    let kinds: BTreeMap<String, LandmarkKind> = atlas
        .and_then(|at| Head::new(at.params.head).ok())
        .map(|h| {
            h.landmarks()
                .into_iter()
                .map(|l| (l.name.to_string(), l.kind))
                .collect()
        })
        .unwrap_or_default();
    let round = |p: [f64; 3]| p.map(|x| (x * 1e4).round() / 1e4);
    let mut out: Vec<PatientLandmark> = mapped
        .iter()
        .map(|(n, &p)| PatientLandmark {
            name: n.clone(),
            kind: kinds.get(n).copied(),
            position: round(p),
        })
        .collect();
    if out.is_empty() {
        if let Some(at) = atlas {
            out = at
                .landmarks
                .iter()
                .map(|(n, &i)| PatientLandmark {
                    name: n.clone(),
                    kind: Some(LandmarkKind::Soft),
                    position: round(model.mesh.coords[i]),
                })
                .collect();
        }
    }
    out
}

/// The patient model's outer skin over the CT skin, front and profile, coloured by distance.
pub(super) fn pictures(
    out: &Path,
    model: &Model,
    ct_skin: &TriMesh,
    distances: &[f64],
) -> Result<()> {
    let skin_nodes: std::collections::HashSet<usize> = model
        .node_sets
        .get(SKIN_SET)
        .into_iter()
        .flatten()
        .copied()
        .collect();
    // The model's boundary faces made only of SKIN nodes, as triangles.
    let cells = quality::cells(model);
    let tris: Vec<[usize; 3]> = maxillo_registration::boundary_triangles(&cells)
        .into_iter()
        .filter(|t| t.iter().all(|n| skin_nodes.contains(n)))
        .collect();
    let bbox =
        model
            .mesh
            .coords
            .iter()
            .fold(([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]), |(l, h), p| {
                (
                    [0, 1, 2].map(|k| l[k].min(p[k])),
                    [0, 1, 2].map(|k| h[k].max(p[k])),
                )
            });
    let margin = 15.0;
    let inside =
        |p: [f64; 3]| (0..3).all(|k| p[k] > bbox.0[k] - margin && p[k] < bbox.1[k] + margin);
    // The CT skin around the model, its vertices renumbered after the model's nodes.
    let mut remap = std::collections::HashMap::new();
    let mut ct_vertices = Vec::new();
    let nn = model.mesh.num_nodes() as u32;
    let mut ct_triangles = Vec::new();
    for t in &ct_skin.triangles {
        if t.iter().all(|&i| inside(ct_skin.vertices[i as usize])) {
            ct_triangles.push(t.map(|i| {
                *remap.entry(i).or_insert_with(|| {
                    ct_vertices.push(ct_skin.vertices[i as usize]);
                    nn + ct_vertices.len() as u32 - 1
                })
            }));
        }
    }
    let model_triangles: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|n| n as u32)).collect();
    let hi = distances.iter().copied().fold(0.0, f64::max);
    let mut scalars = distances.to_vec();
    scalars.extend(std::iter::repeat_n(f64::NAN, ct_vertices.len()));
    let triangles: Vec<[u32; 3]> = model_triangles
        .iter()
        .chain(&ct_triangles)
        .copied()
        .collect();
    for (view, name) in [
        (View::Front, "patient_front.png"),
        (View::Profile, "patient_profile.png"),
    ] {
        let caption = Caption {
            title: "Patient model over the CT skin: distance of the skin nodes to the CT skin".into(),
            view: crate::face::view_name(view),
            colours: Some((0.0, hi, "distance (mm)".into())),
            legend: Vec::new(),
            note: Some(
                "grey: the CT skin; coloured: the matched model's skin (drawn 2 mm toward the viewer)"
                    .into(),
            ),
        };
        // The model's nodes moved 2 mm toward the camera so they are not hidden where they
        // lie on the CT skin.
        let toward = match view {
            View::Front => [0.0, -2.0, 0.0],
            _ => [-2.0, 0.0, 0.0],
        };
        let mut vertices: Vec<[f64; 3]> = model
            .mesh
            .coords
            .iter()
            .map(|p| [0, 1, 2].map(|k| p[k] + toward[k]))
            .collect();
        vertices.extend_from_slice(&ct_vertices);
        let img = render::render_captioned(
            &vertices,
            &triangles,
            Some(&scalars),
            &[],
            view,
            (900, 900),
            &caption,
        );
        render::save_png(&img, &out.join(name))?;
    }
    Ok(())
}
