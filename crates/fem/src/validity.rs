//! Whether a small-strain answer is inside the validity of small-strain theory.
//!
//! A linear (small-strain, small-rotation) solve is exact only as the displacement gradient
//! H = du/dX tends to zero. [`small_strain_check`] measures, at every stiffness quadrature
//! point and every node of every element, the largest principal strain of
//! eps = (H + H^T)/2, the rotation |H - H^T|/2 (radians, for small values), and
//! det(I + H): a deformed configuration with det(I + H) <= 0 has turned the element inside
//! out, which no real tissue does. Callers warn when [`SmallStrainCheck::warnings`] is not
//! empty and suggest a large-deformation (NLGEOM) analysis.

use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::Matrix3;
use rayon::prelude::*;

use crate::element::{shape, stiffness};
use crate::model::Model;
use crate::quadrature;

/// Principal strain beyond which small-strain theory is not to be trusted (5%).
pub const STRAIN_LIMIT: f64 = 0.05;
/// Rotation beyond which linearised kinematics are not to be trusted (0.1 rad, 5.7 deg).
pub const ROTATION_LIMIT: f64 = 0.1;

/// The measures of one small-strain displacement field.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SmallStrainCheck {
    /// Largest absolute principal strain anywhere.
    pub max_strain: f64,
    /// Label of the element where it is.
    pub max_strain_element: u64,
    /// Largest rotation anywhere, radians.
    pub max_rotation: f64,
    /// Smallest det(I + H) anywhere (1 for a rigid translation).
    pub min_deformed_jacobian: f64,
    /// Labels of the elements whose deformed shape is inverted (det(I + H) <= 0).
    pub inverted_elements: Vec<u64>,
}

impl SmallStrainCheck {
    /// One sentence per violated assumption (empty when the answer is inside the theory).
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if !self.inverted_elements.is_empty() {
            let shown: Vec<String> = self
                .inverted_elements
                .iter()
                .take(5)
                .map(u64::to_string)
                .collect();
            w.push(format!(
                "{} element(s) are inverted in the deformed configuration (det(I + grad u) = {:.3} <= 0; elements {}{}): the displacements are impossible for a real body; solve with *STEP, NLGEOM",
                self.inverted_elements.len(),
                self.min_deformed_jacobian,
                shown.join(", "),
                if self.inverted_elements.len() > 5 { ", ..." } else { "" },
            ));
        }
        if self.max_strain > STRAIN_LIMIT {
            w.push(format!(
                "the largest principal strain is {:.1}% (element {}), beyond the {:.0}% where small-strain theory holds; solve with *STEP, NLGEOM",
                100.0 * self.max_strain,
                self.max_strain_element,
                100.0 * STRAIN_LIMIT
            ));
        }
        if self.max_rotation > ROTATION_LIMIT {
            w.push(format!(
                "material rotates by up to {:.2} rad ({:.0} deg), beyond the {ROTATION_LIMIT} rad where linearised kinematics hold; solve with *STEP, NLGEOM",
                self.max_rotation,
                self.max_rotation.to_degrees()
            ));
        }
        w
    }
}

/// Measures the displacement field `u` (the model's dofs per node) of a small-strain solve.
/// Elements whose reference geometry is invalid are skipped (the solve has refused them).
///
/// Only the largest principal strain and its element are reported, so the eigenvalues are
/// computed only where they can reach it: a point whose bound on them (see
/// [`strain_bound`]) is below a principal strain already found, in its element or in any
/// element (the largest found so far, shared between threads), cannot hold the largest
/// one. The result is the same whichever elements are reached first.
pub fn small_strain_check(model: &Model, u: &[f64]) -> SmallStrainCheck {
    let dpn = model.dofs_per_node();
    let found = AtomicU64::new(0.0f64.to_bits());
    let per_element: Vec<(f64, f64, f64)> = (0..model.mesh.elements.len())
        .into_par_iter()
        .map(|e| element_measures(model, e, u, dpn, &found))
        .collect();
    let mut check = SmallStrainCheck {
        max_strain: 0.0,
        max_strain_element: 0,
        max_rotation: 0.0,
        min_deformed_jacobian: 1.0,
        inverted_elements: Vec::new(),
    };
    for (e, &(strain, rotation, det)) in per_element.iter().enumerate() {
        let label = model.mesh.elements[e].label;
        if strain > check.max_strain {
            check.max_strain = strain;
            check.max_strain_element = label;
        }
        check.max_rotation = check.max_rotation.max(rotation);
        check.min_deformed_jacobian = check.min_deformed_jacobian.min(det);
        if det <= 0.0 {
            check.inverted_elements.push(label);
        }
    }
    check
}

/// An upper bound of the largest absolute eigenvalue of the symmetric `eps` that the
/// computed eigenvalues cannot exceed: |tr|/3 + sqrt(2/3) |dev|_F (the deviator's
/// eigenvalues sum to zero, so none exceeds sqrt(2/3) of its norm), widened by 1e-9 of
/// itself and of |eps|_F, far beyond the rounding of either computation. NaN when `eps`
/// is not finite (no point is then passed over).
fn strain_bound(eps: &Matrix3<f64>) -> f64 {
    let mean = (eps[(0, 0)] + eps[(1, 1)] + eps[(2, 2)]) / 3.0;
    let mut dev = *eps;
    for k in 0..3 {
        dev[(k, k)] -= mean;
    }
    let bound = mean.abs() + (2.0f64 / 3.0).sqrt() * dev.norm();
    bound * (1.0 + 1e-9) + 1e-9 * eps.norm()
}

/// (largest principal strain, rotation, smallest det(I + H)) over the element's stiffness
/// points and nodes. The strain is exact when it is at least the largest principal strain
/// `found` so far in any element, and below that otherwise.
fn element_measures(
    model: &Model,
    e: usize,
    u: &[f64],
    dpn: usize,
    found: &AtomicU64,
) -> (f64, f64, f64) {
    let el = &model.mesh.elements[e];
    let shape_ = el.kind.shape;
    let coords = model.mesh.element_coords(e);
    let points = quadrature::stiffness_rule(shape_)
        .into_iter()
        .map(|q| q.xi)
        .chain(shape::node_coords(shape_));
    let mut out = (0.0f64, 0.0f64, f64::INFINITY);
    let mut strains: Vec<(f64, Matrix3<f64>)> = Vec::new();
    for xi in points {
        let Ok(g) = stiffness::point_geometry(shape_, &coords, xi, 1.0, 1.0) else {
            return (0.0, 0.0, 1.0);
        };
        let mut h = Matrix3::<f64>::zeros();
        for (a, &n) in el.nodes.iter().enumerate() {
            for i in 0..dpn.min(3) {
                for j in 0..3 {
                    h[(i, j)] += u[n * dpn + i] * g.dndx[a][j];
                }
            }
        }
        let eps = 0.5 * (h + h.transpose());
        let w = 0.5 * (h - h.transpose());
        let rotation = (w[(0, 1)].powi(2) + w[(0, 2)].powi(2) + w[(1, 2)].powi(2)).sqrt();
        let det = (Matrix3::identity() + h).determinant();
        out = (out.0, out.1.max(rotation), out.2.min(det));
        strains.push((strain_bound(&eps), eps));
    }
    // Largest bound first: the first eigenvalues computed are then likely the largest.
    strains.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (bound, eps) in &strains {
        let best = out.0.max(f64::from_bits(found.load(Ordering::Relaxed)));
        if *bound < best {
            continue;
        }
        // The eigenvalues alone (the same values as the full decomposition's, without
        // accumulating its eigenvectors).
        let strain = eps
            .symmetric_eigenvalues()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        out.0 = out.0.max(strain);
    }
    // Non-negative floats order as their bits do.
    found.fetch_max(out.0.to_bits(), Ordering::Relaxed);
    out
}
