//! Degrees of freedom, the global sparsity pattern and parallel element assembly.
//!
//! Global dof `node * dpn + d`. Each dof is free (an equation), fixed (a prescribed value,
//! eliminated keeping the system symmetric) or unused (its node belongs to no element).

use nalgebra::DMatrix;
use rayon::prelude::*;

use crate::linalg::ordering::Graph;
use crate::linalg::SymmetricPattern;
use crate::mesh::Mesh;

/// What a global dof is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dof {
    /// An unknown, with its equation number.
    Free(usize),
    /// A prescribed value, index into [`DofMap::fixed_values`].
    Fixed(usize),
    /// The node is in no element.
    Unused,
}

/// The numbering of all dofs.
#[derive(Clone, Debug)]
pub struct DofMap {
    pub dpn: usize,
    pub dofs: Vec<Dof>,
    /// Global dof of each equation.
    pub equations: Vec<usize>,
    /// Global dof and value of each fixed dof.
    pub fixed: Vec<(usize, f64)>,
}

impl DofMap {
    /// Numbers the dofs of `mesh`. `prescribed` lists (node, dof, value); a later entry for
    /// the same dof overrides an earlier one. Prescribed dofs of unused nodes are ignored.
    pub fn new(mesh: &Mesh, dpn: usize, prescribed: &[(usize, usize, f64)]) -> Self {
        let nn = mesh.num_nodes();
        let mut used = vec![false; nn];
        for e in &mesh.elements {
            for &n in &e.nodes {
                used[n] = true;
            }
        }
        let mut value: Vec<Option<f64>> = vec![None; nn * dpn];
        for &(n, d, v) in prescribed {
            if n < nn && d < dpn && used[n] {
                value[n * dpn + d] = Some(v);
            }
        }
        let mut dofs = vec![Dof::Unused; nn * dpn];
        let mut equations = Vec::new();
        let mut fixed = Vec::new();
        for n in 0..nn {
            if !used[n] {
                continue;
            }
            for d in 0..dpn {
                let g = n * dpn + d;
                dofs[g] = match value[g] {
                    Some(v) => {
                        fixed.push((g, v));
                        Dof::Fixed(fixed.len() - 1)
                    }
                    None => {
                        equations.push(g);
                        Dof::Free(equations.len() - 1)
                    }
                };
            }
        }
        DofMap {
            dpn,
            dofs,
            equations,
            fixed,
        }
    }

    pub fn num_equations(&self) -> usize {
        self.equations.len()
    }

    /// Renumbers the equations: equation `eq` becomes `new_index[eq]` (a permutation).
    pub fn renumber(&mut self, new_index: &[usize]) {
        let mut equations = vec![0; self.equations.len()];
        for (eq, &g) in self.equations.iter().enumerate() {
            equations[new_index[eq]] = g;
            self.dofs[g] = Dof::Free(new_index[eq]);
        }
        self.equations = equations;
    }

    /// Global dofs of an element's nodes, node by node.
    pub fn element_dofs(&self, nodes: &[usize]) -> Vec<usize> {
        let mut v = Vec::with_capacity(nodes.len() * self.dpn);
        for &n in nodes {
            for d in 0..self.dpn {
                v.push(n * self.dpn + d);
            }
        }
        v
    }

    /// Expands equation values to a full dof vector (fixed values filled in, unused zero).
    pub fn expand(&self, x: &[f64]) -> Vec<f64> {
        let mut u = vec![0.0; self.dofs.len()];
        for (eq, &g) in self.equations.iter().enumerate() {
            u[g] = x[eq];
        }
        for &(g, v) in &self.fixed {
            u[g] = v;
        }
        u
    }
}

/// Node adjacency (nodes sharing an element), without self loops.
pub fn node_graph(mesh: &Mesh) -> Graph {
    let nn = mesh.num_nodes();
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); nn];
    for e in &mesh.elements {
        for &a in &e.nodes {
            for &b in &e.nodes {
                if a != b {
                    adj[a].push(b);
                }
            }
        }
    }
    let mut xadj = Vec::with_capacity(nn + 1);
    let mut adjncy = Vec::new();
    xadj.push(0);
    for list in &mut adj {
        list.sort_unstable();
        list.dedup();
        adjncy.extend_from_slice(list);
        xadj.push(adjncy.len());
    }
    Graph { xadj, adjncy }
}

/// The pattern of the free-free block (lower triangle by columns, see [`SymmetricPattern`]).
pub fn pattern(graph: &Graph, dofs: &DofMap) -> SymmetricPattern {
    let n = dofs.num_equations();
    let dpn = dofs.dpn;
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::new();
    col_ptr.push(0);
    let mut rows: Vec<u32> = Vec::new();
    for (j, &g) in dofs.equations.iter().enumerate() {
        let node = g / dpn;
        rows.clear();
        let push_node = |m: usize, rows: &mut Vec<u32>| {
            for d in 0..dpn {
                if let Dof::Free(i) = dofs.dofs[m * dpn + d] {
                    if i >= j {
                        rows.push(i as u32);
                    }
                }
            }
        };
        push_node(node, &mut rows);
        for &m in graph.neighbours(node) {
            push_node(m, &mut rows);
        }
        rows.sort_unstable();
        row_idx.extend_from_slice(&rows);
        col_ptr.push(row_idx.len());
    }
    SymmetricPattern {
        n,
        col_ptr,
        row_idx,
    }
}

/// Dof-level permutation `new_index[equation]` from a node permutation
/// `node_new_index[node]`: nodes in their new order, each node's free dofs together.
pub fn expand_node_ordering(node_new_index: &[usize], dofs: &DofMap) -> Vec<usize> {
    let nn = node_new_index.len();
    let mut order: Vec<usize> = (0..nn).collect();
    order.sort_by_key(|&n| node_new_index[n]);
    let mut new_index = vec![0usize; dofs.num_equations()];
    let mut next = 0;
    for n in order {
        for d in 0..dofs.dpn {
            if let Dof::Free(eq) = dofs.dofs[n * dofs.dpn + d] {
                new_index[eq] = next;
                next += 1;
            }
        }
    }
    new_index
}

/// Elements per parallel batch: element matrices are computed in parallel, then scattered
/// in element order so the result is bitwise deterministic.
const BATCH: usize = 2048;

/// Assembles element matrices and vectors into the free-free stiffness `values` (one
/// triangle in `pattern`), and the right-hand side `rhs` (equations) which receives
/// `f_e - K_e u_fixed` for each element.
///
/// `element` returns the matrix (ndof x ndof, dof order node by node) and optionally a
/// vector of element forces, or an error that aborts the assembly.
///
/// # Errors
/// The first error `element` returns, in element order.
pub fn assemble<E, F>(
    mesh: &Mesh,
    dofs: &DofMap,
    pattern: &SymmetricPattern,
    values: &mut [f64],
    rhs: &mut [f64],
    element: F,
) -> Result<(), E>
where
    E: Send,
    F: Fn(usize) -> Result<(DMatrix<f64>, Option<Vec<f64>>), E> + Sync,
{
    values.iter_mut().for_each(|v| *v = 0.0);
    let ne = mesh.elements.len();
    let mut start = 0;
    while start < ne {
        let end = (start + BATCH).min(ne);
        let mats: Vec<Result<(DMatrix<f64>, Option<Vec<f64>>), E>> =
            (start..end).into_par_iter().map(&element).collect();
        for (offset, m) in mats.into_iter().enumerate() {
            let (k, f) = m?;
            let e = start + offset;
            let gdofs = dofs.element_dofs(&mesh.elements[e].nodes);
            scatter(dofs, pattern, &gdofs, &k, f.as_deref(), values, rhs);
        }
        start = end;
    }
    Ok(())
}

fn scatter(
    dofs: &DofMap,
    pattern: &SymmetricPattern,
    gdofs: &[usize],
    k: &DMatrix<f64>,
    f: Option<&[f64]>,
    values: &mut [f64],
    rhs: &mut [f64],
) {
    for (q, &gq) in gdofs.iter().enumerate() {
        match dofs.dofs[gq] {
            Dof::Free(col) => {
                if let Some(f) = f {
                    rhs[col] += f[q];
                }
                for (p, &gp) in gdofs.iter().enumerate() {
                    if let Dof::Free(row) = dofs.dofs[gp] {
                        if row <= col {
                            if let Some(pos) = pattern.position(row, col) {
                                values[pos] += k[(p, q)];
                            }
                        }
                    }
                }
            }
            Dof::Fixed(idx) => {
                let uc = dofs.fixed[idx].1;
                if uc != 0.0 {
                    for (p, &gp) in gdofs.iter().enumerate() {
                        if let Dof::Free(row) = dofs.dofs[gp] {
                            rhs[row] -= k[(p, q)] * uc;
                        }
                    }
                }
            }
            Dof::Unused => {}
        }
    }
}
