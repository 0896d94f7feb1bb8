//! The model's cut boundary: element faces on the outside of the mesh that are neither
//! skin, nor on the bone and teeth, nor the lips' free surfaces at the mouth. There the
//! modelled tissue is cut from tissue the model leaves out (the nose and infraorbital
//! cheeks above its upper edge, the neck below, the ears at its sides).
//!
//! Left traction-free, the upper edge below the nose lets the nearly incompressible lips
//! bulge upward out of the model when the jaw below them moves, and leaves subnasale free
//! to follow the maxilla as if no nose held it. The nose and infraorbital tissue hold
//! them: [`cap_upper_edge`] puts a layer of the neighbouring tissue, [`CAP_HEIGHT`] mm
//! high, on the upper cut edge, its top fixed (where that tissue meets bone and cartilage
//! that no osteotomy moves).

use std::collections::{BTreeMap, BTreeSet, HashMap};

use maxillo_fem::mesh::Mesh;

use maxillo_fem::element::{faces, ElementType, Shape};
use maxillo_fem::mesh::Element;
use maxillo_fem::model::Model;

/// A face of the upper cut edge has an outward normal within this angle of vertical
/// (cosine).
const UPWARD: f64 = 0.5;

/// The height of the tissue layer capping the upper cut edge, mm: about the height of the
/// nasal base (columella and alae) above subnasale.
pub const CAP_HEIGHT: f64 = 10.0;

/// Name of the element set of the cap and of the node set of its fixed top.
pub const CAP_ELEMENTS: &str = "UPPER_CAP";
pub const CAP_FIXED: &str = "UPPER_CAP_FIXED";

/// The faces of the upper cut edge (node lists, in the owning element's order) with the
/// element owning each.
/// The faces on the mesh's boundary (faces of one element only), sorted by their node
/// sets: (sorted nodes, element, the face's nodes in the element's order).
pub(crate) fn boundary_faces(mesh: &Mesh) -> Vec<(Vec<usize>, usize, Vec<usize>)> {
    // face key -> (count, element, nodes)
    let mut count: HashMap<Vec<usize>, (usize, usize, Vec<usize>)> = HashMap::new();
    for (e, el) in mesh.elements.iter().enumerate() {
        for f in 0..faces::face_count(el.kind.shape) {
            let Some(local) = faces::face_nodes(el.kind.shape, f) else {
                continue;
            };
            let nodes: Vec<usize> = local
                .iter()
                .filter_map(|&k| el.nodes.get(k).copied())
                .collect();
            let mut key = nodes.clone();
            key.sort_unstable();
            key.dedup();
            count.entry(key).or_insert((0, e, nodes)).0 += 1;
        }
    }
    let mut out: Vec<_> = count
        .into_iter()
        .filter(|(_, (n, _, _))| *n == 1)
        .map(|(key, (_, e, nodes))| (key, e, nodes))
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// The centroid of some of the mesh's nodes.
pub(crate) fn centroid(mesh: &Mesh, nodes: &[usize]) -> [f64; 3] {
    let mut c = [0.0; 3];
    for &a in nodes {
        for k in 0..3 {
            c[k] += mesh.coords[a][k] / nodes.len() as f64;
        }
    }
    c
}

pub fn upper_cut_faces(model: &Model) -> Vec<(usize, Vec<usize>)> {
    let set = |n: &str| -> BTreeSet<usize> {
        model
            .node_sets
            .get(n)
            .map(|v| v.iter().copied().collect())
            .unwrap_or_default()
    };
    let skin = set("SKIN");
    let inner = set("INNER");
    let lips: BTreeSet<usize> = set("UPPER_LIP").union(&set("LOWER_LIP")).copied().collect();
    let mesh = &model.mesh;
    let mut out = Vec::new();
    for (key, e, nodes) in &boundary_faces(mesh) {
        let all = |s: &BTreeSet<usize>| key.iter().all(|a| s.contains(a));
        if key.len() < 3 || all(&skin) || all(&inner) || key.iter().any(|a| lips.contains(a)) {
            continue;
        }
        // outward: from the element's centre through the face's
        let (fc, ec) = (
            centroid(mesh, nodes),
            centroid(mesh, &mesh.elements[*e].nodes),
        );
        let d = [0, 1, 2].map(|k| fc[k] - ec[k]);
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if len > 0.0 && d[2] / len > UPWARD {
            out.push((*e, nodes.clone()));
        }
    }
    out.sort();
    out
}

/// Caps the upper cut edge of `model` (and of its finite-strain twin `finite`, the same
/// mesh) with one layer of elements [`CAP_HEIGHT`] mm high, each of the material and
/// orientation of the element below it; new nodes and elements are appended (the model's
/// numbering is kept), the top nodes go in [`CAP_FIXED`], the elements in
/// [`CAP_ELEMENTS`]. Returns the top nodes.
pub fn cap_upper_edge(model: &mut Model, finite: Option<&mut Model>) -> Vec<usize> {
    let faces = upper_cut_faces(model);
    let mut lifted: BTreeMap<usize, usize> = BTreeMap::new();
    let mut next_label = model.mesh.node_labels.iter().copied().max().unwrap_or(0) + 1;
    let first_element = model
        .mesh
        .elements
        .iter()
        .map(|e| e.label)
        .max()
        .unwrap_or(0)
        + 1;
    let mut new_elements = Vec::new();
    for (i, (owner, face)) in faces.iter().enumerate() {
        for &a in face {
            lifted.entry(a).or_insert_with(|| {
                let p = model.mesh.coords[a];
                model.mesh.coords.push([p[0], p[1], p[2] + CAP_HEIGHT]);
                model.mesh.node_labels.push(next_label);
                next_label += 1;
                model.mesh.coords.len() - 1
            });
        }
        let kind = ElementType {
            shape: if face.len() == 4 {
                Shape::Hex8
            } else {
                Shape::Wedge6
            },
            ..model.mesh.elements[*owner].kind
        };
        let mut bottom = face.clone();
        let mut el = Element {
            kind,
            nodes: Vec::new(),
            label: first_element + i as u64,
        };
        for _ in 0..2 {
            el.nodes = bottom.iter().chain(bottom.iter()).copied().collect();
            let half = bottom.len();
            for k in 0..half {
                el.nodes[half + k] = lifted[&bottom[k]];
            }
            let coords: Vec<[f64; 3]> = el.nodes.iter().map(|&a| model.mesh.coords[a]).collect();
            if maxillo_fem::element::stiffness::volume(kind.shape, &coords, 1.0)
                .is_ok_and(|v| v > 0.0)
            {
                break;
            }
            bottom.reverse();
        }
        new_elements.push((*owner, el));
    }
    let top: Vec<usize> = lifted.values().copied().collect();
    let extend = |m: &mut Model, coords: &[[f64; 3]], labels: &[u64]| {
        let first = m.mesh.elements.len();
        for (owner, el) in &new_elements {
            m.sections.push(m.sections[*owner].clone());
            m.mesh.elements.push(el.clone());
        }
        m.element_sets.insert(
            CAP_ELEMENTS.to_string(),
            (first..m.mesh.elements.len()).collect(),
        );
        m.node_sets.insert(CAP_FIXED.to_string(), top.clone());
        if m.mesh.coords.len() < coords.len() {
            m.mesh.coords = coords.to_vec();
            m.mesh.node_labels = labels.to_vec();
        }
    };
    let (coords, labels) = (model.mesh.coords.clone(), model.mesh.node_labels.clone());
    extend(model, &coords, &labels);
    if let Some(f) = finite {
        extend(f, &coords, &labels);
    }
    top
}
