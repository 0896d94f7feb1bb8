//! Element repair after a registration: nodes of cells that are inverted or below a
//! quality floor are moved, one at a time (Gauss-Seidel), to reduce a penalty of the
//! incident cells' corner scaled Jacobians and normalised integration-point determinants
//! below a target (an untangling objective in the spirit of Knupp 2001 and Escobar et al.
//! 2003, optimised by steepest descent with finite-difference gradients and backtracking).
//! Free nodes move freely; nodes constrained to a surface move and are projected back onto
//! it (they slide); fixed nodes never move. When a sweep makes no progress the set of
//! movable nodes grows by one ring of neighbouring cells.

use maxillo_geometry::vec3::{add, dist, scale, sub, V3};
use serde::Serialize;

use crate::elements::{jacobians, Cell, CellKind, CellQuality};

/// How a node may move during repair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum NodeConstraint {
    Free,
    /// On the surface of this group: moved, then projected onto it.
    OnSurface(usize),
    Fixed,
}

/// Options of [`repair`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RepairOptions {
    /// A cell is acceptable when det J > 0 at its corners and integration points and its
    /// smallest corner scaled Jacobian is at least this (0 ..= 0.9).
    pub floor: f64,
    /// Largest number of sweeps over the bad cells.
    pub sweeps: usize,
}

impl Default for RepairOptions {
    fn default() -> Self {
        RepairOptions {
            floor: 0.1,
            sweeps: 40,
        }
    }
}

/// What [`repair`] did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RepairReport {
    pub invalid_before: usize,
    pub invalid_after: usize,
    pub min_scaled_jacobian_before: f64,
    pub min_scaled_jacobian_after: f64,
    /// Nodes that moved.
    pub nodes_moved: usize,
    pub sweeps: usize,
}

/// Quality measures of a cell, each about 1 for a good cell and <= 0 inverted: the
/// corner scaled Jacobians and the Jacobian determinants normalised by the mean edge
/// length cubed (relative to a cube or right wedge).
fn measures(kind: CellKind, x: &[V3], out: &mut Vec<f64>) {
    let edges = kind.corner_edges();
    let mut total = 0.0;
    let mut count = 0.0;
    for &[c, a, b, d] in edges {
        let (u, v, w) = (sub(x[a], x[c]), sub(x[b], x[c]), sub(x[d], x[c]));
        let (lu, lv, lw) = (dist(x[a], x[c]), dist(x[b], x[c]), dist(x[d], x[c]));
        total += lu + lv + lw;
        count += 3.0;
        let l = lu * lv * lw;
        out.push(if l > 0.0 {
            maxillo_geometry::vec3::det3(u, v, w) / l
        } else {
            -1.0
        });
    }
    let l = total / count;
    let factor = match kind {
        CellKind::Hex8 => 8.0,
        CellKind::Wedge6 => 2.0,
    };
    let l3 = l * l * l;
    for d in jacobians(kind, x) {
        out.push(if l3 > 0.0 { factor * d / l3 } else { -1.0 });
    }
}

struct Mesh<'a> {
    points: &'a mut [V3],
    cells: &'a [Cell],
    node_cells: Vec<Vec<usize>>,
}

impl Mesh<'_> {
    fn coords(&self, c: usize) -> Vec<V3> {
        self.cells[c]
            .nodes
            .iter()
            .map(|&a| self.points[a])
            .collect()
    }

    fn quality(&self, c: usize) -> CellQuality {
        CellQuality::of(self.cells[c].kind, &self.coords(c))
    }

    /// Penalty of the cells around `node` with the node at `x`, and their worst measure.
    fn penalty(&self, node: usize, x: V3, target: f64) -> (f64, f64) {
        let mut f = 0.0;
        let mut worst = f64::INFINITY;
        let mut m = Vec::with_capacity(16);
        for &c in &self.node_cells[node] {
            let cell = &self.cells[c];
            let xs: Vec<V3> = cell
                .nodes
                .iter()
                .map(|&a| if a == node { x } else { self.points[a] })
                .collect();
            m.clear();
            measures(cell.kind, &xs, &mut m);
            for &s in &m {
                worst = worst.min(s);
                let short = (target - s).max(0.0);
                f += short * short;
            }
        }
        (f, worst)
    }

    fn edge_scale(&self, node: usize) -> f64 {
        let mut s = 0.0;
        let mut n = 0.0;
        for &c in &self.node_cells[node] {
            for &a in &self.cells[c].nodes {
                if a != node {
                    s += dist(self.points[a], self.points[node]);
                    n += 1.0;
                }
            }
        }
        if n > 0.0 {
            s / n
        } else {
            1.0
        }
    }

    /// Moves `node` downhill; returns whether it moved.
    fn relax(&mut self, node: usize, target: f64, place: &dyn Fn(V3) -> V3) -> bool {
        let h = 1e-4 * self.edge_scale(node);
        let mut x = self.points[node];
        let (mut f, _) = self.penalty(node, x, target);
        let start = x;
        for _ in 0..8 {
            if f <= 0.0 {
                break;
            }
            let mut g = [0.0; 3];
            for a in 0..3 {
                let (mut xp, mut xm) = (x, x);
                xp[a] += h;
                xm[a] -= h;
                g[a] = (self.penalty(node, xp, target).0 - self.penalty(node, xm, target).0)
                    / (2.0 * h);
            }
            let gn = maxillo_geometry::vec3::norm(g);
            if gn.is_nan() || gn <= 0.0 {
                break;
            }
            let mut step = 0.25 * self.edge_scale(node);
            let mut improved = false;
            for _ in 0..12 {
                let trial = place(add(x, scale(g, -step / gn)));
                let (ft, _) = self.penalty(node, trial, target);
                if ft < f {
                    x = trial;
                    f = ft;
                    improved = true;
                    break;
                }
                step *= 0.5;
            }
            if !improved {
                break;
            }
        }
        self.points[node] = x;
        x != start
    }
}

/// Repairs the cells of `points` (moved in place) so that every cell passes
/// [`CellQuality::is_valid`] with `opt.floor`, where the constrained nodes allow it.
/// `project(group, x)` is the closest point of group `group`'s target surface to `x`.
/// Node indices in `cells` must be valid for `points` and `constraints`.
pub fn repair(
    points: &mut [V3],
    cells: &[Cell],
    constraints: &[NodeConstraint],
    project: &dyn Fn(usize, V3) -> V3,
    opt: &RepairOptions,
) -> RepairReport {
    let mut node_cells = vec![Vec::new(); points.len()];
    for (c, cell) in cells.iter().enumerate() {
        for &a in &cell.nodes {
            node_cells[a].push(c);
        }
    }
    let mut mesh = Mesh {
        points,
        cells,
        node_cells,
    };
    let stats = |mesh: &Mesh| -> (Vec<usize>, f64) {
        let mut bad = Vec::new();
        let mut worst = f64::INFINITY;
        for c in 0..cells.len() {
            let q = mesh.quality(c);
            worst = worst.min(q.scaled_jacobian);
            if !q.is_valid(opt.floor) {
                bad.push(c);
            }
        }
        (bad, worst)
    };
    let (mut bad, min_before) = stats(&mesh);
    let invalid_before = bad.len();
    let original: Vec<V3> = mesh.points.to_vec();
    let target = (opt.floor + 0.1).min(0.95);
    let mut ring = 0;
    let mut sweeps = 0;
    let mut last = usize::MAX;
    while !bad.is_empty() && sweeps < opt.sweeps {
        sweeps += 1;
        let mut nodes: Vec<usize> = bad.iter().flat_map(|&c| cells[c].nodes.clone()).collect();
        nodes.sort_unstable();
        nodes.dedup();
        for _ in 0..ring {
            let more: Vec<usize> = nodes
                .iter()
                .flat_map(|&a| mesh.node_cells[a].iter())
                .flat_map(|&c| cells[c].nodes.iter().copied())
                .collect();
            nodes.extend(more);
            nodes.sort_unstable();
            nodes.dedup();
        }
        for a in nodes {
            match constraints.get(a).copied().unwrap_or(NodeConstraint::Free) {
                NodeConstraint::Fixed => {}
                NodeConstraint::Free => {
                    mesh.relax(a, target, &|x| x);
                }
                NodeConstraint::OnSurface(g) => {
                    mesh.relax(a, target, &|x| project(g, x));
                }
            }
        }
        let (now, _) = stats(&mesh);
        if now.len() >= last.min(bad.len()) {
            ring = (ring + 1).min(4);
        }
        last = bad.len();
        bad = now;
    }
    let (_, min_after) = stats(&mesh);
    let nodes_moved = mesh
        .points
        .iter()
        .zip(&original)
        .filter(|(a, b)| a != b)
        .count();
    RepairReport {
        invalid_before,
        invalid_after: bad.len(),
        min_scaled_jacobian_before: min_before,
        min_scaled_jacobian_after: min_after,
        nodes_moved,
        sweeps,
    }
}

/// Cells failing [`CellQuality::is_valid`] with `floor`, and the smallest corner scaled
/// Jacobian over all cells.
pub fn invalid_cells(points: &[V3], cells: &[Cell], floor: f64) -> (Vec<usize>, f64) {
    let mut bad = Vec::new();
    let mut worst = f64::INFINITY;
    for (c, cell) in cells.iter().enumerate() {
        let x: Vec<V3> = cell.nodes.iter().map(|&a| points[a]).collect();
        let q = CellQuality::of(cell.kind, &x);
        worst = worst.min(q.scaled_jacobian);
        if !q.is_valid(floor) {
            bad.push(c);
        }
    }
    (bad, worst)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3 x 3 x 3 block of unit cubes.
    fn block() -> (Vec<V3>, Vec<Cell>) {
        let n = 4;
        let id = |i: usize, j: usize, k: usize| i + n * (j + n * k);
        let mut p = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    p.push([i as f64, j as f64, k as f64]);
                }
            }
        }
        let mut cells = Vec::new();
        for k in 0..n - 1 {
            for j in 0..n - 1 {
                for i in 0..n - 1 {
                    let b = [
                        id(i, j, k),
                        id(i + 1, j, k),
                        id(i + 1, j + 1, k),
                        id(i, j + 1, k),
                    ];
                    let mut nodes = b.to_vec();
                    nodes.extend(b.iter().map(|&a| a + n * n));
                    cells.push(Cell {
                        kind: CellKind::Hex8,
                        nodes,
                    });
                }
            }
        }
        (p, cells)
    }

    #[test]
    fn a_tangled_node_is_untangled() {
        let (mut p, cells) = block();
        // push an interior node through its neighbours: 8 cells tangle
        let a = 1 + 4 * (1 + 4);
        p[a] = [2.6, 2.5, 2.4];
        let (bad, min) = invalid_cells(&p, &cells, 0.3);
        assert!(bad.len() >= 4 && min < 0.0, "{} {min}", bad.len());
        let mut cons = vec![NodeConstraint::Fixed; p.len()];
        cons[a] = NodeConstraint::Free;
        let rep = repair(
            &mut p,
            &cells,
            &cons,
            &|_, x| x,
            &RepairOptions {
                floor: 0.3,
                sweeps: 20,
            },
        );
        assert_eq!(rep.invalid_before, bad.len());
        assert_eq!(rep.invalid_after, 0, "{rep:?}");
        assert!(rep.min_scaled_jacobian_after >= 0.3);
        assert_eq!(rep.nodes_moved, 1);
    }

    #[test]
    fn surface_nodes_slide_on_their_surface() {
        let (mut p, cells) = block();
        // top-face node (on z = 3) pulled sideways over its neighbour: must stay on z = 3
        let a = 1 + 4 * (1 + 4 * 3);
        p[a] = [2.7, 1.2, 3.0];
        let mut cons = vec![NodeConstraint::Fixed; p.len()];
        cons[a] = NodeConstraint::OnSurface(0);
        let plane = |_: usize, x: V3| [x[0], x[1], 3.0];
        let rep = repair(&mut p, &cells, &cons, &plane, &RepairOptions::default());
        assert!(rep.invalid_before > 0);
        assert_eq!(rep.invalid_after, 0, "{rep:?}");
        assert!((p[a][2] - 3.0).abs() < 1e-12);
    }
}
