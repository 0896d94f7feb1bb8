//! Element mass matrices: consistent, and lumped by HRZ diagonal scaling (positive for
//! every shape, including serendipity elements whose row sums would be negative).

use nalgebra::DMatrix;

use super::stiffness::{point_geometry, ElementError};
use super::ElementType;
use crate::quadrature;

/// How the mass is distributed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MassKind {
    /// M = integral rho N^T N dV.
    Consistent,
    /// Diagonal, proportional to the consistent diagonal, same total mass (Hinton, Rock and
    /// Zienkiewicz 1976).
    Lumped,
}

/// The element mass matrix (ndof x ndof, dof order node by node) for density `rho` (mass
/// per unit volume); plane elements multiply by the thickness.
///
/// # Errors
/// [`ElementError`] when the Jacobian is not positive.
pub fn mass(
    kind: ElementType,
    coords: &[[f64; 3]],
    rho: f64,
    thickness: f64,
    how: MassKind,
) -> Result<DMatrix<f64>, ElementError> {
    let dpn = kind.dofs_per_node();
    let nn = coords.len();
    let mut scalar = DMatrix::<f64>::zeros(nn, nn);
    let mut total = 0.0;
    for q in quadrature::mass_rule(kind.shape) {
        let pg = point_geometry(kind.shape, coords, q.xi, q.weight, thickness)?;
        total += rho * pg.dv;
        for a in 0..nn {
            for b in 0..nn {
                scalar[(a, b)] += rho * pg.n[a] * pg.n[b] * pg.dv;
            }
        }
    }
    if how == MassKind::Lumped {
        let diag: f64 = (0..nn).map(|a| scalar[(a, a)]).sum();
        let c = if diag > 0.0 { total / diag } else { 0.0 };
        let d: Vec<f64> = (0..nn).map(|a| c * scalar[(a, a)]).collect();
        scalar.fill(0.0);
        for a in 0..nn {
            scalar[(a, a)] = d[a];
        }
    }
    let mut m = DMatrix::zeros(nn * dpn, nn * dpn);
    for a in 0..nn {
        for b in 0..nn {
            for k in 0..dpn {
                m[(a * dpn + k, b * dpn + k)] = scalar[(a, b)];
            }
        }
    }
    Ok(m)
}
