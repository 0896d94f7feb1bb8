//! Detects rigid-body motions the boundary conditions leave free, before factorizing, so
//! the error can say which motion is free instead of "singular matrix".

use nalgebra::{DMatrix, SymmetricEigen};

use crate::mesh::Mesh;

/// A free rigid-body motion of one connected part of the mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct FreeMotion {
    /// Human-readable names, e.g. `["translation along y", "rotation about z"]`.
    pub motions: Vec<String>,
    /// Label of a node in the unconstrained part.
    pub node_label: u64,
    /// Nodes in that part.
    pub part_nodes: usize,
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// Returns the first connected part of `mesh` whose rigid-body modes are not all removed by
/// the `fixed` dofs (global dof `node * dpn + d`), or `None` when every part is held.
pub fn free_rigid_motion(mesh: &Mesh, dpn: usize, fixed: &[usize]) -> Option<FreeMotion> {
    let nn = mesh.num_nodes();
    let mut parent: Vec<usize> = (0..nn).collect();
    let mut used = vec![false; nn];
    for e in &mesh.elements {
        let a = e.nodes[0];
        for &b in &e.nodes {
            used[b] = true;
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                parent[ra] = rb;
            }
        }
    }
    let mut parts: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for n in 0..nn {
        if used[n] {
            let r = find(&mut parent, n);
            parts.entry(r).or_default().push(n);
        }
    }
    let mut is_fixed = vec![false; nn * dpn];
    for &g in fixed {
        if g < is_fixed.len() {
            is_fixed[g] = true;
        }
    }
    let (names, nm): (&[&str], usize) = if dpn == 2 {
        (
            &[
                "translation along x",
                "translation along y",
                "rotation about z",
            ],
            3,
        )
    } else {
        (
            &[
                "translation along x",
                "translation along y",
                "translation along z",
                "rotation about x",
                "rotation about y",
                "rotation about z",
            ],
            6,
        )
    };
    for nodes in parts.values() {
        let mut c = [0.0; 3];
        for &n in nodes {
            for k in 0..3 {
                c[k] += mesh.coords[n][k] / nodes.len() as f64;
            }
        }
        let radius = nodes
            .iter()
            .map(|&n| {
                (0..3)
                    .map(|k| (mesh.coords[n][k] - c[k]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0f64, f64::max)
            .max(1e-300);
        // Rows: fixed dofs; columns: rigid modes evaluated there.
        let mut ata = DMatrix::<f64>::zeros(nm, nm);
        for &n in nodes {
            let x = [
                (mesh.coords[n][0] - c[0]) / radius,
                (mesh.coords[n][1] - c[1]) / radius,
                (mesh.coords[n][2] - c[2]) / radius,
            ];
            for d in 0..dpn {
                if !is_fixed[n * dpn + d] {
                    continue;
                }
                let row = mode_row(dpn, d, &x);
                for i in 0..nm {
                    for j in 0..nm {
                        ata[(i, j)] += row[i] * row[j];
                    }
                }
            }
        }
        let eig = SymmetricEigen::new(ata);
        let tol = 1e-9 * (1.0 + eig.eigenvalues.iter().fold(0.0f64, |m, v| m.max(v.abs())));
        let mut motions = Vec::new();
        for (k, &lam) in eig.eigenvalues.iter().enumerate() {
            if lam.abs() <= tol {
                let v = eig.eigenvectors.column(k);
                let (imax, vmax) = v.iter().enumerate().fold((0, 0.0f64), |(bi, bv), (i, x)| {
                    if x.abs() > bv {
                        (i, x.abs())
                    } else {
                        (bi, bv)
                    }
                });
                if vmax > 0.95 {
                    motions.push(names[imax].to_string());
                } else {
                    let parts: Vec<String> = v
                        .iter()
                        .enumerate()
                        .filter(|(_, x)| x.abs() > 0.2)
                        .map(|(i, _)| names[i].to_string())
                        .collect();
                    motions.push(format!("a combination of {}", parts.join(" and ")));
                }
            }
        }
        if !motions.is_empty() {
            motions.sort();
            return Some(FreeMotion {
                motions,
                node_label: mesh.node_labels[nodes[0]],
                part_nodes: nodes.len(),
            });
        }
    }
    None
}

/// Values of the rigid modes at dof `d` of a node at (scaled) position `x`.
fn mode_row(dpn: usize, d: usize, x: &[f64; 3]) -> Vec<f64> {
    if dpn == 2 {
        // u = t + theta e_z x r
        let mut r = vec![0.0; 3];
        r[d] = 1.0;
        r[2] = if d == 0 { -x[1] } else { x[0] };
        r
    } else {
        let mut r = vec![0.0; 6];
        r[d] = 1.0;
        // Rotation about axis a: u = e_a x r.
        let rot = |a: usize| -> [f64; 3] {
            match a {
                0 => [0.0, -x[2], x[1]],
                1 => [x[2], 0.0, -x[0]],
                _ => [-x[1], x[0], 0.0],
            }
        };
        for a in 0..3 {
            r[3 + a] = rot(a)[d];
        }
        r
    }
}
