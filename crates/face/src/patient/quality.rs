//! How good a matched model is: the corner scaled Jacobians of its cells, the elements
//! still inverted, and the distances of its skin and bone nodes to the patient's surfaces.

use maxillo_fem::model::Model;
use maxillo_registration::{invalid_cells, scaled_jacobian, Cell, GroupStats};
use serde::Serialize;

use super::{cell_kind, SKULL_SET};

/// The hexahedra and wedges of a model as registration cells (other shapes left out).
pub fn cells(model: &Model) -> Vec<Cell> {
    model
        .mesh
        .elements
        .iter()
        .filter_map(|el| {
            cell_kind(el.kind.shape).map(|kind| Cell {
                kind,
                nodes: el.nodes.clone(),
            })
        })
        .collect()
}

/// Corner scaled Jacobian of every hexahedron and wedge (NaN for other shapes).
pub fn scaled_jacobians(model: &Model) -> Vec<f64> {
    model
        .mesh
        .elements
        .iter()
        .map(|el| match cell_kind(el.kind.shape) {
            Some(k) => {
                let x: Vec<[f64; 3]> = el.nodes.iter().map(|&n| model.mesh.coords[n]).collect();
                scaled_jacobian(k, &x)
            }
            None => f64::NAN,
        })
        .collect()
}

/// The smallest corner scaled Jacobian of the model's hexahedra and wedges.
pub fn min_scaled_jacobian(model: &Model) -> f64 {
    scaled_jacobians(model)
        .into_iter()
        .filter(|v| !v.is_nan())
        .fold(f64::INFINITY, f64::min)
}

/// Elements with a non-positive Jacobian at a corner or an integration point.
pub fn invalid_elements(model: &Model) -> usize {
    invalid_cells(&model.mesh.coords, &cells(model), 0.0)
        .0
        .len()
}

/// Counts of the scaled Jacobians in bins of 0.1 from -1 to 1 (`edges` has one more entry
/// than `counts`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Histogram {
    pub edges: Vec<f64>,
    pub counts: Vec<usize>,
}

/// The histogram of the model's corner scaled Jacobians.
pub fn scaled_jacobian_histogram(model: &Model) -> Histogram {
    let bins = 20;
    let edges: Vec<f64> = (0..=bins).map(|k| (k as f64 - 10.0) / 10.0).collect();
    let mut counts = vec![0; bins];
    for v in scaled_jacobians(model).into_iter().filter(|v| !v.is_nan()) {
        let k = (((v + 1.0) / 0.1).floor() as isize).clamp(0, bins as isize - 1);
        counts[k as usize] += 1;
    }
    Histogram { edges, counts }
}

/// Per node: skin nodes' distance to the skin surface, `SKULL_FIXED` nodes' to the skull,
/// else 0; taken from the registration's own distances of its groups (`groups[k]` over
/// `nodes[k]`: the skin, then the union of the bone sets) at the final node positions.
pub fn node_distances(model: &Model, groups: &[GroupStats], nodes: &[Vec<usize>]) -> Vec<f64> {
    let mut d = vec![0.0; model.mesh.num_nodes()];
    let mut skull = vec![false; d.len()];
    for &n in model.node_sets.get(SKULL_SET).into_iter().flatten() {
        skull[n] = true;
    }
    if let (Some(g), Some(ns)) = (groups.get(1), nodes.get(1)) {
        for (&n, &x) in ns.iter().zip(&g.distances) {
            if skull[n] {
                d[n] = x;
            }
        }
    }
    if let (Some(g), Some(ns)) = (groups.first(), nodes.first()) {
        for (&n, &x) in ns.iter().zip(&g.distances) {
            d[n] = x;
        }
    }
    d
}

/// Mean, 95th percentile and largest distance of a node set, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DistanceStats {
    pub nodes: usize,
    pub mean: f64,
    pub p95: f64,
    pub max: f64,
}

/// The distances `d` (per node) over the node set `set`; `None` where the set is empty.
pub fn distance_stats(model: &Model, set: &str, d: &[f64]) -> Option<DistanceStats> {
    let mut v: Vec<f64> = model
        .node_sets
        .get(set)
        .into_iter()
        .flatten()
        .map(|&n| d[n])
        .collect();
    v.sort_by(f64::total_cmp);
    let last = *v.last()?;
    let p95 = v[((0.95 * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
    Some(DistanceStats {
        nodes: v.len(),
        mean: v.iter().sum::<f64>() / v.len() as f64,
        p95,
        max: last,
    })
}

/// Unit fibre directions of a deck: the local 1 axis of each element's orientation.
pub fn deck_fibres(model: &Model) -> Vec<Option<[f64; 3]>> {
    model
        .sections
        .iter()
        .map(|s| {
            s.orientation.as_ref().map(|o| {
                let r = o.axes.row(0);
                [r[0], r[1], r[2]]
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use maxillo_fem::element::ElementType;
    use maxillo_fem::generate;

    fn cube() -> Model {
        let hex = ElementType::from_abaqus("C3D8").unwrap();
        Model {
            mesh: generate::block(hex, [2, 2, 2], [1.0, 1.0, 1.0]),
            ..Default::default()
        }
    }

    #[test]
    fn a_regular_block_has_unit_jacobians_and_no_invalid_element() {
        let m = cube();
        assert!((min_scaled_jacobian(&m) - 1.0).abs() < 1e-12);
        assert_eq!(invalid_elements(&m), 0);
        let h = scaled_jacobian_histogram(&m);
        assert_eq!(h.counts.iter().sum::<usize>(), 8);
        assert_eq!(h.counts[19], 8);
        assert_eq!(h.edges.len(), 21);
    }

    #[test]
    fn an_inverted_element_is_counted() {
        let mut m = cube();
        // pull one corner node through the element's opposite face
        let n = m.mesh.nodes_where(|p| p == [0.0, 0.0, 0.0])[0];
        m.mesh.coords[n] = [0.9, 0.9, 0.9];
        assert!(invalid_elements(&m) >= 1);
        assert!(min_scaled_jacobian(&m) < 0.0);
    }

    #[test]
    fn distance_stats_of_a_set() {
        let mut m = cube();
        m.node_sets.insert("S".into(), vec![0, 1, 2, 3]);
        let d: Vec<f64> = (0..m.mesh.num_nodes()).map(|i| i as f64).collect();
        let s = distance_stats(&m, "S", &d).unwrap();
        assert_eq!(s.nodes, 4);
        assert!((s.mean - 1.5).abs() < 1e-12);
        assert_eq!(s.max, 3.0);
        assert!(distance_stats(&m, "NONE", &d).is_none());
    }
}
