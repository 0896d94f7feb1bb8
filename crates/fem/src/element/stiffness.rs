//! Small-strain element matrices: stiffness, strain and stress recovery, consistent loads.
//!
//! All elements share one kernel: at each quadrature point the strain operator `B`
//! (6 x ndof, Voigt order 11, 22, 33, 12, 13, 23, engineering shear) is built from the
//! shape-function derivatives, then modified by the element's [`Technique`]:
//!
//! * `Hybrid` (`H`): the volumetric part of `B` is replaced by its L2 projection onto an
//!   element-wise pressure space (B-bar). With an isotropic law this is exactly the mixed
//!   displacement-pressure element with a discontinuous, condensed pressure (Hughes 1980).
//!   Pressure space: constant for linear shapes and for Tri6/Tet10 (stable P2-P0), linear
//!   for Quad8, Hex20 and Wedge15.
//! * `Incompatible` (`I`): Wilson's bubble modes `1 - xi_k^2` in every displacement
//!   direction, with Taylor's correction (derivatives through the Jacobian at the element
//!   centre, scaled by det J0 / det J) so the element passes the patch test on distorted
//!   meshes; condensed per element.
//!
//! Plane elements carry 2 dofs per node; the out-of-plane strain rows are zero (plane
//! strain) and plane stress uses a reduced material matrix.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3};
use thiserror::Error;

use super::{faces, shape, Analysis, ElementType, Shape, Technique};
use crate::quadrature::{self, Point};

/// An element whose geometry cannot be integrated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ElementError {
    /// The Jacobian determinant is zero or negative at a point (inverted, degenerate or
    /// badly numbered element).
    #[error("non-positive Jacobian determinant {det:.6e} at {location}")]
    NonPositiveJacobian { det: f64, location: String },
}

/// Geometry at one quadrature point.
#[derive(Clone, Debug)]
pub struct PointGeometry {
    /// Shape function values.
    pub n: Vec<f64>,
    /// Physical derivatives dN_a/dx_j.
    pub dndx: Vec<[f64; 3]>,
    /// det J times the weight (times the thickness for plane elements).
    pub dv: f64,
    /// Physical position.
    pub x: [f64; 3],
    /// det J alone.
    pub detj: f64,
}

/// Jacobian J_ij = dx_j / dxi_i (rows: natural directions) for `dim` dimensions; for 2D the
/// third row/column is the identity.
fn jacobian(dn: &[[f64; 3]], coords: &[[f64; 3]], dim: usize) -> Matrix3<f64> {
    let mut j = Matrix3::zeros();
    for (d, x) in dn.iter().zip(coords) {
        for r in 0..dim {
            for c in 0..dim {
                j[(r, c)] += d[r] * x[c];
            }
        }
    }
    if dim == 2 {
        j[(2, 2)] = 1.0;
    }
    j
}

/// The centroid of an element's nodes and its size (largest node distance from it), the
/// frame of the hybrid pressure basis.
pub(crate) fn centre_and_size(coords: &[[f64; 3]]) -> ([f64; 3], f64) {
    let mut centre = [0.0; 3];
    for p in coords {
        for k in 0..3 {
            centre[k] += p[k] / coords.len() as f64;
        }
    }
    let size = coords
        .iter()
        .map(|p| {
            ((p[0] - centre[0]).powi(2) + (p[1] - centre[1]).powi(2) + (p[2] - centre[2]).powi(2))
                .sqrt()
        })
        .fold(0.0f64, f64::max)
        .max(1e-300);
    (centre, size)
}

/// The inverse Jacobian at the element centre and its determinant det J0 (the frame of the
/// incompatible modes).
///
/// # Errors
/// [`ElementError::NonPositiveJacobian`] when J0 is singular.
pub(crate) fn centre_jacobian(
    shape: Shape,
    coords: &[[f64; 3]],
) -> Result<(Matrix3<f64>, f64), ElementError> {
    let (_, dn) = shape::values_and_derivatives(shape, [0.0; 3]);
    let j0 = jacobian(&dn, coords, shape.dim());
    let det0 = j0.determinant();
    let inv = j0
        .try_inverse()
        .ok_or_else(|| ElementError::NonPositiveJacobian {
            det: det0,
            location: "element centre".into(),
        })?;
    Ok((inv, det0))
}

/// Physical gradients of the incompatible modes `1 - xi_k^2` at `xi`, with Taylor's
/// correction det J0 / det J (the modes then integrate to zero, so the element passes the
/// patch test on distorted meshes; CalculiX's C3D8I omits it: the two agree exactly on
/// parallelepipeds, where det J is constant).
pub(crate) fn bubble_gradients(
    centre: &(Matrix3<f64>, f64),
    detj: f64,
    xi: [f64; 3],
    dim: usize,
) -> Vec<[f64; 3]> {
    let (j0inv, det0) = centre;
    let scale = det0 / detj;
    (0..dim)
        .map(|k| {
            let mut dnat = Vector3::zeros();
            dnat[k] = -2.0 * xi[k];
            let d = j0inv * dnat * scale;
            [d[0], d[1], if dim == 2 { 0.0 } else { d[2] }]
        })
        .collect()
}

/// Evaluates the geometry at a natural point.
///
/// # Errors
/// [`ElementError::NonPositiveJacobian`] when det J <= 0 there.
pub fn point_geometry(
    shape: Shape,
    coords: &[[f64; 3]],
    xi: [f64; 3],
    weight: f64,
    thickness: f64,
) -> Result<PointGeometry, ElementError> {
    let dim = shape.dim();
    let (n, dn) = shape::values_and_derivatives(shape, xi);
    let j = jacobian(&dn, coords, dim);
    let detj = j.determinant();
    let scale = coords
        .iter()
        .flat_map(|p| p.iter())
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1e-300);
    if detj.is_nan() || detj <= 1e-14 * scale.powi(dim as i32) {
        return Err(ElementError::NonPositiveJacobian {
            det: detj,
            location: format!("natural point ({:.4}, {:.4}, {:.4})", xi[0], xi[1], xi[2]),
        });
    }
    let jinv = j.try_inverse().unwrap_or_else(Matrix3::zeros);
    let dndx = dn
        .iter()
        .map(|d| {
            let g = jinv * Vector3::new(d[0], d[1], if dim == 2 { 0.0 } else { d[2] });
            [g[0], g[1], if dim == 2 { 0.0 } else { g[2] }]
        })
        .collect();
    let mut x = [0.0; 3];
    for (na, p) in n.iter().zip(coords) {
        for k in 0..3 {
            x[k] += na * p[k];
        }
    }
    let t = if dim == 2 { thickness } else { 1.0 };
    Ok(PointGeometry {
        n,
        dndx,
        dv: detj * weight * t,
        x,
        detj,
    })
}

/// The standard strain operator B (6 x nnode*dpn) from physical derivatives.
pub fn b_matrix(dndx: &[[f64; 3]], dpn: usize) -> DMatrix<f64> {
    let mut b = DMatrix::zeros(6, dndx.len() * dpn);
    for (a, d) in dndx.iter().enumerate() {
        let c = a * dpn;
        b[(0, c)] = d[0];
        b[(1, c + 1)] = d[1];
        b[(3, c)] = d[1];
        b[(3, c + 1)] = d[0];
        if dpn == 3 {
            b[(2, c + 2)] = d[2];
            b[(4, c)] = d[2];
            b[(4, c + 2)] = d[0];
            b[(5, c + 1)] = d[2];
            b[(5, c + 2)] = d[1];
        }
    }
    b
}

/// Number of pressure (volumetric projection) functions of a hybrid element, shared by the
/// small-strain and the finite-strain hybrid elements.
pub(crate) fn pressure_functions(shape: Shape) -> usize {
    match shape {
        Shape::Quad8 => 3,
        Shape::Hex20 | Shape::Wedge15 => 4,
        Shape::Tri3
        | Shape::Tri6
        | Shape::Quad4
        | Shape::Tet4
        | Shape::Tet10
        | Shape::Wedge6
        | Shape::Hex8 => 1,
    }
}

/// The pressure basis (1, then the coordinates about the centre scaled by the size).
pub(crate) fn pressure_basis(np: usize, x: &[f64; 3], centre: &[f64; 3], size: f64) -> Vec<f64> {
    let mut psi = vec![1.0];
    for k in 0..np - 1 {
        psi.push((x[k] - centre[k]) / size);
    }
    psi
}

/// Everything needed to evaluate an element's (modified) strain operator anywhere.
pub struct StrainOperator {
    kind: ElementType,
    coords: Vec<[f64; 3]>,
    dpn: usize,
    thickness: f64,
    /// Hybrid: projection P (np x ndof) mapping nodal displacements to pressure-space
    /// coefficients of the projected volumetric strain.
    projection: Option<(DMatrix<f64>, [f64; 3], f64)>,
    /// Incompatible modes: Jacobian inverse at the centre and det J0.
    centre_jacobian: Option<(Matrix3<f64>, f64)>,
}

impl StrainOperator {
    /// Prepares the operator for an element.
    ///
    /// # Errors
    /// [`ElementError`] when the Jacobian is not positive at a quadrature point.
    pub fn new(
        kind: ElementType,
        coords: &[[f64; 3]],
        thickness: f64,
    ) -> Result<Self, ElementError> {
        let dpn = kind.dofs_per_node();
        let mut op = StrainOperator {
            kind,
            coords: coords.to_vec(),
            dpn,
            thickness,
            projection: None,
            centre_jacobian: None,
        };
        match kind.technique {
            Technique::Full => {}
            Technique::Hybrid => {
                let np = pressure_functions(kind.shape);
                let nd = coords.len() * dpn;
                let (centre, size) = centre_and_size(coords);
                let mut m = DMatrix::<f64>::zeros(np, np);
                let mut g = DMatrix::<f64>::zeros(np, nd);
                for q in quadrature::stiffness_rule(kind.shape) {
                    let pg = point_geometry(kind.shape, coords, q.xi, q.weight, 1.0)?;
                    let psi = pressure_basis(np, &pg.x, &centre, size);
                    for i in 0..np {
                        for j in 0..np {
                            m[(i, j)] += psi[i] * psi[j] * pg.dv;
                        }
                        for (a, d) in pg.dndx.iter().enumerate() {
                            for k in 0..dpn {
                                g[(i, a * dpn + k)] += psi[i] * d[k] * pg.dv;
                            }
                        }
                    }
                }
                let minv = m
                    .try_inverse()
                    .ok_or_else(|| ElementError::NonPositiveJacobian {
                        det: 0.0,
                        location: "pressure projection (degenerate element)".into(),
                    })?;
                op.projection = Some((minv * g, centre, size));
            }
            Technique::Incompatible => {
                op.centre_jacobian = Some(centre_jacobian(kind.shape, coords)?);
            }
        }
        Ok(op)
    }

    /// Number of internal (incompatible-mode) parameters.
    pub fn internal_dofs(&self) -> usize {
        if self.centre_jacobian.is_some() {
            let d = self.kind.shape.dim();
            d * d
        } else {
            0
        }
    }

    /// The strain operator at natural point `xi`: (B, G, geometry) where G (6 x internal)
    /// is the incompatible-mode operator (empty otherwise).
    ///
    /// # Errors
    /// [`ElementError`] when the Jacobian is not positive there.
    pub fn at(
        &self,
        xi: [f64; 3],
        weight: f64,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>, PointGeometry), ElementError> {
        let pg = point_geometry(self.kind.shape, &self.coords, xi, weight, self.thickness)?;
        let mut b = b_matrix(&pg.dndx, self.dpn);
        if let Some((proj, centre, size)) = &self.projection {
            let np = proj.nrows();
            let psi = pressure_basis(np, &pg.x, centre, *size);
            let nd = b.ncols();
            for c in 0..nd {
                let mut bar = 0.0;
                for i in 0..np {
                    bar += psi[i] * proj[(i, c)];
                }
                let a = c / self.dpn;
                let k = c % self.dpn;
                let div = pg.dndx[a][k];
                let corr = (bar - div) / 3.0;
                for r in 0..3 {
                    b[(r, c)] += corr;
                }
            }
        }
        let ni = self.internal_dofs();
        let mut g = DMatrix::zeros(6, ni);
        if let Some(centre) = &self.centre_jacobian {
            let dim = self.kind.shape.dim();
            g = b_matrix(&bubble_gradients(centre, pg.detj, xi, dim), dim);
        }
        Ok((b, g, pg))
    }
}

/// The material matrix an element uses: plane stress reduces the 3D law.
pub fn element_material(kind: ElementType, d: &Matrix6<f64>) -> Matrix6<f64> {
    if kind.analysis == Analysis::PlaneStress {
        crate::material::plane_stress(d)
    } else {
        *d
    }
}

/// Linear stiffness matrix K_e (ndof x ndof) with CalculiX's integration rule, incompatible
/// modes condensed.
///
/// # Errors
/// [`ElementError`] when the Jacobian is not positive at a quadrature point.
pub fn stiffness(
    kind: ElementType,
    coords: &[[f64; 3]],
    d: &Matrix6<f64>,
    thickness: f64,
) -> Result<DMatrix<f64>, ElementError> {
    let op = StrainOperator::new(kind, coords, thickness)?;
    let (k, _) = stiffness_with(&op, kind, d)?;
    Ok(k)
}

/// K_e u without forming K_e: the sum over the quadrature points of B^T D B u dV (an order
/// of magnitude fewer operations than the matrix); incompatible-mode elements condense
/// their internal modes through the matrix.
///
/// # Errors
/// [`ElementError`] when the Jacobian is not positive at a quadrature point.
pub fn stiffness_apply(
    kind: ElementType,
    coords: &[[f64; 3]],
    d: &Matrix6<f64>,
    thickness: f64,
    u: &[f64],
) -> Result<Vec<f64>, ElementError> {
    let op = StrainOperator::new(kind, coords, thickness)?;
    if op.internal_dofs() > 0 {
        let (k, _) = stiffness_with(&op, kind, d)?;
        return Ok((k * DVector::from_column_slice(u)).as_slice().to_vec());
    }
    let d = element_material(kind, d);
    let u = DVector::from_column_slice(u);
    let mut f = DVector::zeros(u.len());
    for q in quadrature::stiffness_rule(kind.shape) {
        let (b, _, pg) = op.at(q.xi, q.weight)?;
        let strain = &b * &u;
        let stress = d * nalgebra::Vector6::from_column_slice(strain.as_slice()) * pg.dv;
        f += b.tr_mul(&DVector::from_column_slice(stress.as_slice()));
    }
    Ok(f.as_slice().to_vec())
}

/// Stiffness plus, for incompatible modes, the recovery matrix R (internal x ndof) with
/// alpha = R u.
fn stiffness_with(
    op: &StrainOperator,
    kind: ElementType,
    d: &Matrix6<f64>,
) -> Result<(DMatrix<f64>, Option<DMatrix<f64>>), ElementError> {
    let d = element_material(kind, d);
    let nd = op.coords.len() * op.dpn;
    let ni = op.internal_dofs();
    let mut kuu = DMatrix::zeros(nd, nd);
    let mut kua = DMatrix::zeros(nd, ni);
    let mut kaa = DMatrix::zeros(ni, ni);
    for q in quadrature::stiffness_rule(kind.shape) {
        let (b, g, pg) = op.at(q.xi, q.weight)?;
        let db = d * &b * pg.dv;
        kuu += b.transpose() * &db;
        if ni > 0 {
            let dg = d * &g * pg.dv;
            kua += b.transpose() * &dg;
            kaa += g.transpose() * &dg;
        }
    }
    if ni == 0 {
        return Ok((kuu, None));
    }
    let kaa_inv = kaa
        .try_inverse()
        .ok_or_else(|| ElementError::NonPositiveJacobian {
            det: 0.0,
            location: "incompatible modes (singular internal stiffness)".into(),
        })?;
    let r = -(&kaa_inv * kua.transpose());
    let k = &kuu + &kua * &r;
    Ok((0.5 * (&k + k.transpose()), Some(r)))
}

/// Strains and stresses at the element's nodes from its nodal displacements (dof order
/// node by node), evaluated with the element's own strain operator at each node's natural
/// coordinates. Returns (strain, stress) Voigt 6-vectors per node.
///
/// # Errors
/// [`ElementError`] when the Jacobian is not positive at a node.
pub fn nodal_strain_stress(
    kind: ElementType,
    coords: &[[f64; 3]],
    d: &Matrix6<f64>,
    thickness: f64,
    u: &[f64],
) -> Result<Vec<([f64; 6], [f64; 6])>, ElementError> {
    let op = StrainOperator::new(kind, coords, thickness)?;
    let r = if op.internal_dofs() > 0 {
        stiffness_with(&op, kind, d)?.1
    } else {
        // No internal modes to recover: the stiffness is not needed, only the check of the
        // Jacobian at its quadrature points that computing it makes.
        for q in quadrature::stiffness_rule(kind.shape) {
            point_geometry(kind.shape, coords, q.xi, q.weight, thickness)?;
        }
        None
    };
    let dmat = element_material(kind, d);
    let u = DVector::from_column_slice(u);
    let alpha = r.map(|r| r * &u);
    let mut out = Vec::with_capacity(coords.len());
    for xi in shape::node_coords(kind.shape) {
        // Evaluate just inside the element so degenerate corners stay integrable.
        let xi = shrink_to_interior(kind.shape, xi);
        let (b, g, _) = op.at(xi, 1.0)?;
        let mut eps = &b * &u;
        if let Some(a) = &alpha {
            eps += &g * a;
        }
        let sig = dmat * nalgebra::Vector6::from_iterator(eps.iter().copied());
        let mut e6 = [0.0; 6];
        let mut s6 = [0.0; 6];
        for k in 0..6 {
            e6[k] = eps[k];
            s6[k] = sig[k];
        }
        out.push((e6, s6));
    }
    Ok(out)
}

fn shrink_to_interior(shape: Shape, xi: [f64; 3]) -> [f64; 3] {
    let centre = match shape {
        Shape::Tri3 | Shape::Tri6 => [1. / 3., 1. / 3., 0.],
        Shape::Tet4 | Shape::Tet10 => [0.25; 3],
        Shape::Wedge6 | Shape::Wedge15 => [1. / 3., 1. / 3., 0.],
        Shape::Quad4 | Shape::Quad8 | Shape::Hex8 | Shape::Hex20 => [0.0; 3],
    };
    let t = 1.0 - 1e-9;
    [
        centre[0] + t * (xi[0] - centre[0]),
        centre[1] + t * (xi[1] - centre[1]),
        centre[2] + t * (xi[2] - centre[2]),
    ]
}

/// Checks that det J is positive at every stiffness quadrature point and every node;
/// returns the smallest scaled value det J / (mean det J) seen.
///
/// # Errors
/// [`ElementError`] at the first non-positive point.
pub fn check_jacobian(shape: Shape, coords: &[[f64; 3]]) -> Result<f64, ElementError> {
    let mut dets = Vec::new();
    for q in quadrature::stiffness_rule(shape) {
        dets.push(point_geometry(shape, coords, q.xi, 1.0, 1.0)?.detj);
    }
    for (i, xi) in shape::node_coords(shape).into_iter().enumerate() {
        let g = point_geometry(shape, coords, xi, 1.0, 1.0).map_err(|e| match e {
            ElementError::NonPositiveJacobian { det, .. } => ElementError::NonPositiveJacobian {
                det,
                location: format!("local node {}", i + 1),
            },
        })?;
        dets.push(g.detj);
    }
    let mean = dets.iter().sum::<f64>() / dets.len() as f64;
    Ok(dets.iter().fold(f64::INFINITY, |m, &d| m.min(d / mean)))
}

/// Element volume (area times thickness for plane elements).
///
/// # Errors
/// [`ElementError`] when the Jacobian is not positive.
pub fn volume(shape: Shape, coords: &[[f64; 3]], thickness: f64) -> Result<f64, ElementError> {
    let mut v = 0.0;
    for q in quadrature::mass_rule(shape) {
        v += point_geometry(shape, coords, q.xi, q.weight, thickness)?.dv;
    }
    Ok(v)
}

/// Consistent nodal forces (ndof) of a uniform pressure `p` on face `face` (0-based,
/// Abaqus numbering): f = -p * integral N n dA with n the outward normal. Plane elements
/// multiply by the thickness. Returns `None` for a face the shape does not have.
pub fn pressure_load(
    kind: ElementType,
    coords: &[[f64; 3]],
    face: usize,
    p: f64,
    thickness: f64,
) -> Option<Vec<f64>> {
    surface_load_with(kind, coords, face, thickness, |_, n| {
        [-p * n[0], -p * n[1], -p * n[2]]
    })
}

/// Consistent nodal forces (ndof) of a traction `t(x, n)` (force per unit area, given the
/// point and the unit outward normal) on face `face` (0-based, Abaqus numbering), integrated
/// exactly for polynomial tractions up to the face's own degree. Plane elements multiply by
/// the thickness. Returns `None` for a face the shape does not have.
pub fn surface_load_with(
    kind: ElementType,
    coords: &[[f64; 3]],
    face: usize,
    thickness: f64,
    traction: impl Fn([f64; 3], [f64; 3]) -> [f64; 3],
) -> Option<Vec<f64>> {
    let shape = kind.shape;
    let local = faces::face_nodes(shape, face)?;
    let fshape = faces::face_shape(shape, face)?;
    let dpn = kind.dofs_per_node();
    let mut f = vec![0.0; coords.len() * dpn];
    let fc: Vec<[f64; 3]> = local.iter().map(|&i| coords[i]).collect();
    let mut centroid = [0.0; 3];
    for c in coords {
        for k in 0..3 {
            centroid[k] += c[k] / coords.len() as f64;
        }
    }
    let (surf, rule): (Shape, Vec<Point>) = match fshape {
        faces::FaceShape::Line2 => (Shape::Quad4, quadrature::gauss_box(3, 1)),
        faces::FaceShape::Line3 => (Shape::Quad8, quadrature::gauss_box(4, 1)),
        faces::FaceShape::Tri3 => (Shape::Tri3, quadrature::triangle(7)),
        faces::FaceShape::Tri6 => (Shape::Tri6, quadrature::triangle(7)),
        faces::FaceShape::Quad4 => (Shape::Quad4, quadrature::gauss_box(3, 2)),
        faces::FaceShape::Quad8 => (Shape::Quad8, quadrature::gauss_box(4, 2)),
    };
    for q in rule {
        let (n, dn) = match fshape {
            faces::FaceShape::Line2 => {
                let s = q.xi[0];
                (
                    vec![(1.0 - s) / 2.0, (1.0 + s) / 2.0],
                    vec![[-0.5, 0., 0.], [0.5, 0., 0.]],
                )
            }
            faces::FaceShape::Line3 => {
                let s = q.xi[0];
                (
                    vec![s * (s - 1.0) / 2.0, s * (s + 1.0) / 2.0, 1.0 - s * s],
                    vec![[s - 0.5, 0., 0.], [s + 0.5, 0., 0.], [-2.0 * s, 0., 0.]],
                )
            }
            faces::FaceShape::Tri3
            | faces::FaceShape::Tri6
            | faces::FaceShape::Quad4
            | faces::FaceShape::Quad8 => shape::values_and_derivatives(surf, q.xi),
        };
        let mut t1 = Vector3::zeros();
        let mut t2 = Vector3::zeros();
        let mut x = Vector3::zeros();
        for (a, p) in fc.iter().enumerate() {
            let pv = Vector3::from(*p);
            t1 += pv * dn[a][0];
            t2 += pv * dn[a][1];
            x += pv * n[a];
        }
        // Area-weighted normal, turned outward.
        let mut nrm = if shape.dim() == 2 {
            Vector3::new(t1[1], -t1[0], 0.0) * thickness
        } else {
            t1.cross(&t2)
        };
        if nrm.dot(&(x - Vector3::from(centroid))) < 0.0 {
            nrm = -nrm;
        }
        let da = nrm.norm();
        if da == 0.0 {
            continue;
        }
        let unit = nrm / da;
        let t = traction([x[0], x[1], x[2]], [unit[0], unit[1], unit[2]]);
        for (a, &li) in local.iter().enumerate() {
            for k in 0..dpn {
                f[li * dpn + k] += t[k] * n[a] * da * q.weight;
            }
        }
    }
    Some(f)
}

/// Consistent nodal forces of a uniform body force per unit volume `b` (e.g. rho g).
///
/// # Errors
/// [`ElementError`] when the Jacobian is not positive.
pub fn body_load(
    kind: ElementType,
    coords: &[[f64; 3]],
    b: [f64; 3],
    thickness: f64,
) -> Result<Vec<f64>, ElementError> {
    body_load_with(kind, coords, thickness, |_| b)
}

/// Consistent nodal forces of a body force per unit volume that varies in space, `b(x)`,
/// integrated with the element's mass rule.
///
/// # Errors
/// [`ElementError`] when the Jacobian is not positive.
pub fn body_load_with(
    kind: ElementType,
    coords: &[[f64; 3]],
    thickness: f64,
    b: impl Fn([f64; 3]) -> [f64; 3],
) -> Result<Vec<f64>, ElementError> {
    let dpn = kind.dofs_per_node();
    let mut f = vec![0.0; coords.len() * dpn];
    for q in quadrature::mass_rule(kind.shape) {
        let pg = point_geometry(kind.shape, coords, q.xi, q.weight, thickness)?;
        let bx = b(pg.x);
        for (a, &na) in pg.n.iter().enumerate() {
            for k in 0..dpn {
                f[a * dpn + k] += na * bx[k] * pg.dv;
            }
        }
    }
    Ok(f)
}
