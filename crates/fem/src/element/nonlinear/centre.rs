//! Output at an element's centre: Green-Lagrange strain and Cauchy stress, and for hybrid
//! elements the element's own condensed pressure.

use super::*;

/// The hybrid element's condensed pressure coefficients `p_c` (in the pressure basis) at the
/// displacement `u`: the dilatation `theta = M^-1 int psi J dV`, then
/// `p_c = M^-1 int psi U'(theta) dV`, as the element's internal force uses them.
fn condensed_pressure(
    kind: ElementType,
    r: &Reference,
    law: &dyn Hyperelastic,
    u: &[f64],
) -> Result<DVector<f64>, NonlinearError> {
    let np = r.np;
    let mut m = DMatrix::<f64>::zeros(np, np);
    let mut gj = DVector::<f64>::zeros(np);
    for (ip, p) in r.points.iter().enumerate() {
        let det_f = deformation_gradient(kind, r, p, u).1;
        if not_positive(det_f) {
            return Err(NonlinearError::Inverted {
                det_f,
                point: ip + 1,
            });
        }
        for i in 0..np {
            for j in 0..np {
                m[(i, j)] += p.psi[i] * p.psi[j] * p.dv;
            }
            gj[i] += p.psi[i] * det_f * p.dv;
        }
    }
    Ok(dilatation_pressure(r, law, &m, &gj)?.1)
}

/// F and det F (the in-plane determinant for plane elements) at a reference point.
#[allow(non_snake_case)]
fn deformation_gradient(
    kind: ElementType,
    r: &Reference,
    p: &RefPoint,
    u: &[f64],
) -> (Matrix3<f64>, f64) {
    let mut F = Matrix3::identity();
    for a in 0..r.nodes + r.bubbles {
        let ga = &p.grads[a];
        for i in 0..r.dpn {
            for j in 0..3 {
                F[(i, j)] += u[a * r.dpn + i] * ga[j];
            }
        }
    }
    let det_f = if kind.shape.dim() == 2 {
        F[(0, 0)] * F[(1, 1)] - F[(0, 1)] * F[(1, 0)]
    } else {
        F.determinant()
    };
    (F, det_f)
}

/// The pressure (Cauchy, tension positive) of a hybrid element at its centre, from its own
/// condensed pressure field; `None` for other techniques.
///
/// # Errors
/// As [`response`].
pub fn hybrid_centre_pressure(
    kind: ElementType,
    coords: &[[f64; 3]],
    law: &dyn Hyperelastic,
    u: &[f64],
) -> Result<Option<f64>, NonlinearError> {
    if kind.technique != Technique::Hybrid {
        return Ok(None);
    }
    let r = reference(kind, coords, 1.0)?;
    let p_c = condensed_pressure(kind, &r, law, u)?;
    let pg = stiffness::point_geometry(kind.shape, coords, centre_point(kind.shape), 1.0, 1.0)?;
    let psi = pressure_basis(r.np, &pg.x, &r.centre, r.size);
    Ok(Some(psi.iter().zip(p_c.iter()).map(|(a, b)| a * b).sum()))
}

/// The natural coordinates of an element's centre.
fn centre_point(shape: Shape) -> [f64; 3] {
    match shape {
        Shape::Tri3 | Shape::Tri6 | Shape::Wedge6 | Shape::Wedge15 => [1. / 3., 1. / 3., 0.],
        Shape::Tet4 | Shape::Tet10 => [0.25; 3],
        Shape::Quad4 | Shape::Quad8 | Shape::Hex8 | Shape::Hex20 => [0.0; 3],
    }
}

/// Green-Lagrange strain and Cauchy stress (Voigt, tensor components) at the element's
/// centre, for output: `E = (F^T F - I) / 2`, `sigma = F S F^T / J`. For hybrid elements the
/// stress is the isochoric part at the centre plus the element's own condensed pressure
/// there (what the element's forces use), not the pressure of the law at the centre's J.
///
/// # Errors
/// As [`response`].
#[allow(non_snake_case)]
pub fn centre_strain_stress(
    kind: ElementType,
    coords: &[[f64; 3]],
    law: &dyn Hyperelastic,
    u: &[f64],
) -> Result<([f64; 6], [f64; 6]), NonlinearError> {
    let dpn = kind.dofs_per_node();
    let pg = stiffness::point_geometry(kind.shape, coords, centre_point(kind.shape), 1.0, 1.0)?;
    let mut F = Matrix3::identity();
    for (a, ga) in pg.dndx.iter().enumerate() {
        for i in 0..dpn {
            for j in 0..3 {
                F[(i, j)] += u[a * dpn + i] * ga[j];
            }
        }
    }
    let J = F.determinant();
    if not_positive(J) {
        return Err(NonlinearError::Inverted { det_f: J, point: 0 });
    }
    let C = F.transpose() * F;
    let pressure = hybrid_centre_pressure(kind, coords, law, u)?;
    let st = point_law(kind.analysis, law, &C, pressure.is_some(), true)?;
    let mut sigma = F * st.stress * F.transpose() / J;
    if let Some(p) = pressure {
        sigma += Matrix3::identity() * p;
    }
    let E = 0.5 * (C - Matrix3::identity());
    let e = to_voigt(&E);
    let s = to_voigt(&sigma);
    Ok((
        [e[0], e[1], e[2], e[3], e[4], e[5]],
        [s[0], s[1], s[2], s[3], s[4], s[5]],
    ))
}
