//! Finite-strain (total Lagrangian) element kernels: internal force and consistent tangent.
//!
//! Every shape and analysis of [`super::ElementType`] is covered, with CalculiX's
//! integration rules. At a quadrature point, with reference gradients `g_a = dN_a/dX`,
//!
//! ```text
//! F = I + sum_a u_a ⊗ g_a,   C = F^T F,   E = (C - I) / 2,   S = S(C) (second Piola-Kirchhoff)
//! f_a   = integral F S g_a dV0
//! K_ab  = integral B_a^T CC B_b dV0 + (g_a . S g_b) I dV0        (material + geometric)
//! ```
//!
//! with `B_a` the variation of `E` (Voigt, engineering shear) with respect to `u_a`.
//!
//! * `Full`: the law's coupled `S`, `CC`.
//! * `Hybrid` (`H`): the three-field Hu-Washizu element of Simo, Taylor and Pister (1985):
//!   the dilatation `theta` and pressure `p` are element-wise fields in the same space as
//!   the small-strain hybrid element (constant for linear shapes, Tri6 and Tet10; linear for
//!   Quad8, Hex20, Wedge15), condensed per element:
//!   `M theta = integral psi J dV0`, `M p = integral psi U'(theta) dV0`,
//!   `S = S_dev(C) + p J C^-1`, with `M = integral psi psi^T dV0`. It is the gradient of
//!   `integral W_dev dV0 + integral U(theta) dV0`, so the tangent is symmetric; it reduces to
//!   the mean-dilatation element for a constant pressure and stays free of volumetric
//!   locking as the law becomes incompressible.
//! * `Incompatible` (`I`): Wilson's bubble modes (with Taylor's correction, as in the
//!   small-strain element) enter `F` as extra displacement gradients; their amplitudes are
//!   found per element by a local Newton iteration and condensed, so the force is a function
//!   of the nodal displacements alone and the tangent is its exact derivative.
//! * Plane strain has `F33 = 1`; plane stress finds `C33` from `S33 = 0` at each point (a
//!   local Newton iteration) and condenses the tangent. Plane elements integrate over the
//!   reference thickness.
//!
//! `*ELASTIC` under large deformation is the St. Venant-Kirchhoff law `S = D : E`
//! ([`StVenantKirchhoff`]), as in CalculiX. In a hybrid element it is used in decoupled form:
//! `W(C̄) + kappa (J - 1)^2 / 2` with `C̄ = J^(-2/3) C` and `kappa` the bulk modulus of `D`
//! (identical to `D` at small strain).

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3, Vector6};
use thiserror::Error;

use super::stiffness::{self, pressure_basis, pressure_functions, ElementError};
use super::{Analysis, ElementType, Shape, Technique};
use crate::material::hyperelastic::{
    inverse_spd, to_voigt, voigt_outer, voigt_sym_product, Hyperelastic, InitialModuli,
    StressTangent, Volumetric,
};
use crate::material::VOIGT;
use crate::quadrature;

mod centre;
pub use centre::{centre_strain_stress, hybrid_centre_pressure};

/// A finite-strain element that cannot be evaluated at the given displacements.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NonlinearError {
    /// The reference geometry is invalid.
    #[error(transparent)]
    Geometry(#[from] ElementError),
    /// `det F <= 0` at a quadrature point: the element is inverted.
    #[error("inverted: det F = {det_f:.4e} at quadrature point {point}")]
    Inverted { det_f: f64, point: usize },
    /// A local iteration (plane stress `S33 = 0`, incompatible modes) did not converge.
    #[error("the local iteration for {what} did not converge")]
    LocalIteration { what: &'static str },
    /// An incompressible law (`D1 = 0`) needs a pressure constraint this element lacks.
    #[error("an incompressible law (D1 = 0) is not supported in large deformation; give D1 > 0")]
    Incompressible,
}

/// Internal force and (optionally) tangent of one element.
#[derive(Clone, Debug)]
pub struct ElementResponse {
    /// Internal nodal forces (dof order node by node).
    pub force: DVector<f64>,
    /// Consistent tangent `d force / d u` (symmetric), when requested.
    pub tangent: Option<DMatrix<f64>>,
}

/// St. Venant-Kirchhoff: `S = D : E`, `E = (C - I) / 2`, `CC = D`, with `D` the small-strain
/// stiffness (Voigt, engineering shear) in global axes. Its volumetric energy, used only by
/// hybrid elements, is `kappa (J - 1)^2 / 2` with `kappa` the (Reuss) bulk modulus of `D`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StVenantKirchhoff {
    d: Matrix6<f64>,
    bulk: f64,
    shear: f64,
}

impl StVenantKirchhoff {
    /// The law of stiffness `d` (symmetric positive definite).
    pub fn new(d: Matrix6<f64>) -> Self {
        let s = d
            .try_inverse()
            .unwrap_or_else(|| Matrix6::from_element(f64::NAN));
        let mut sum = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                sum += s[(i, j)];
            }
        }
        StVenantKirchhoff {
            d,
            bulk: 1.0 / sum,
            shear: (d[(3, 3)] + d[(4, 4)] + d[(5, 5)]) / 3.0,
        }
    }

    fn strain(c: &Matrix3<f64>) -> Vector6<f64> {
        let e = 0.5 * (c - Matrix3::identity());
        Vector6::new(
            e[(0, 0)],
            e[(1, 1)],
            e[(2, 2)],
            2.0 * e[(0, 1)],
            2.0 * e[(0, 2)],
            2.0 * e[(1, 2)],
        )
    }
}

fn from_voigt(s: &Vector6<f64>) -> Matrix3<f64> {
    Matrix3::new(s[0], s[3], s[4], s[3], s[1], s[5], s[4], s[5], s[2])
}

impl Hyperelastic for StVenantKirchhoff {
    fn energy(&self, c: &Matrix3<f64>) -> f64 {
        let e = Self::strain(c);
        0.5 * e.dot(&(self.d * e))
    }

    fn stress_tangent(&self, c: &Matrix3<f64>) -> StressTangent {
        StressTangent {
            stress: from_voigt(&(self.d * Self::strain(c))),
            tangent: self.d,
        }
    }

    fn deviatoric_energy(&self, c: &Matrix3<f64>) -> f64 {
        let j23 = c.determinant().sqrt().powf(-2.0 / 3.0);
        self.energy(&(j23 * c))
    }

    fn deviatoric_stress_tangent(&self, c: &Matrix3<f64>) -> StressTangent {
        isochoric(c, |cb| self.stress_tangent(cb))
    }

    fn volumetric(&self, j: f64) -> Volumetric {
        Volumetric {
            energy: 0.5 * self.bulk * (j - 1.0).powi(2),
            first: self.bulk * (j - 1.0),
            second: self.bulk,
        }
    }

    fn is_incompressible(&self) -> bool {
        false
    }

    fn initial_moduli(&self) -> InitialModuli {
        InitialModuli {
            bulk: self.bulk,
            shear: self.shear,
        }
    }
}

/// Stress and tangent of `W_dev(C) = W(C̄)`, `C̄ = J^(-2/3) C`, from a law's `S(C̄)`,
/// `CC(C̄)`: `S_dev = J^(-2/3) (S̄ - (S̄ : C) C^-1 / 3)` and the tangent of Holzapfel's
/// (6.168).
#[allow(non_snake_case)]
pub fn isochoric(c: &Matrix3<f64>, law: impl Fn(&Matrix3<f64>) -> StressTangent) -> StressTangent {
    let J = c.determinant().sqrt();
    let j23 = J.powf(-2.0 / 3.0);
    let cbar = j23 * c;
    let st = law(&cbar);
    let Ci = inverse_spd(c);
    let sb = st.stress;
    let tr = j23 * (sb.component_mul(c)).sum();
    let s_dev = j23 * sb - tr / 3.0 * Ci;
    // Q(A, P) = d C̄_A / d C_P (tensor components), Voigt weights w = [1, 1, 1, 2, 2, 2].
    let cv = to_voigt(c);
    let civ = to_voigt(&Ci);
    let w = [1.0, 1.0, 1.0, 2.0, 2.0, 2.0];
    let mut wq = Matrix6::zeros();
    for a in 0..6 {
        for p in 0..6 {
            let id = if a == p { 1.0 } else { 0.0 };
            // w_A Q(A, P): the weight turns the symmetric identity into the plain one.
            wq[(a, p)] = j23 * (id - w[a] * cv[a] * civ[p] / 3.0);
        }
    }
    let mut cc = wq.transpose() * st.tangent * wq;
    cc += 2.0
        * (-(voigt_outer(&s_dev, &Ci) + voigt_outer(&Ci, &(j23 * sb))) / 3.0
            + tr / 3.0 * voigt_sym_product(&Ci));
    StressTangent {
        stress: s_dev,
        tangent: 0.5 * (cc + cc.transpose()),
    }
}

/// True for zero, negative and NaN values.
fn not_positive(x: f64) -> bool {
    x.is_nan() || x <= 0.0
}

/// One quadrature point of the reference configuration.
struct RefPoint {
    /// Reference gradients of the nodes, then of the bubble modes.
    grads: Vec<[f64; 3]>,
    dv: f64,
    psi: Vec<f64>,
}

/// Reference data of an element.
struct Reference {
    points: Vec<RefPoint>,
    dpn: usize,
    nodes: usize,
    bubbles: usize,
    np: usize,
    /// Centre and size of the reference element (the frame of the pressure basis).
    centre: [f64; 3],
    size: f64,
}

fn reference(
    kind: ElementType,
    coords: &[[f64; 3]],
    thickness: f64,
) -> Result<Reference, ElementError> {
    let shape = kind.shape;
    let dim = shape.dim();
    let dpn = kind.dofs_per_node();
    let hybrid = kind.technique == Technique::Hybrid;
    let np = if hybrid { pressure_functions(shape) } else { 0 };
    let (centre, size) = stiffness::centre_and_size(coords);
    let centre_jacobian = if kind.technique == Technique::Incompatible {
        Some(stiffness::centre_jacobian(shape, coords)?)
    } else {
        None
    };
    let mut points = Vec::new();
    for q in quadrature::stiffness_rule(shape) {
        let pg = stiffness::point_geometry(shape, coords, q.xi, q.weight, thickness)?;
        let mut grads = pg.dndx.clone();
        if let Some(c) = &centre_jacobian {
            grads.extend(stiffness::bubble_gradients(c, pg.detj, q.xi, dim));
        }
        let psi = if hybrid {
            pressure_basis(np, &pg.x, &centre, size)
        } else {
            Vec::new()
        };
        points.push(RefPoint {
            grads,
            dv: pg.dv,
            psi,
        });
    }
    Ok(Reference {
        points,
        dpn,
        nodes: coords.len(),
        bubbles: if centre_jacobian.is_some() { dim } else { 0 },
        np,
        centre,
        size,
    })
}

/// Internal force and, when `tangent`, the consistent tangent of an element of `kind` with
/// reference nodal coordinates `coords` and nodal displacements `u` (dof order node by
/// node), for the law `law` (`thickness` of plane elements).
///
/// # Errors
/// [`NonlinearError::Geometry`] for an invalid reference element, [`NonlinearError::Inverted`]
/// where `det F <= 0`, [`NonlinearError::LocalIteration`] when plane stress or incompatible
/// modes do not converge, [`NonlinearError::Incompressible`] for a `D1 = 0` law.
pub fn response(
    kind: ElementType,
    coords: &[[f64; 3]],
    thickness: f64,
    law: &dyn Hyperelastic,
    u: &[f64],
    tangent: bool,
) -> Result<ElementResponse, NonlinearError> {
    if law.is_incompressible() {
        return Err(NonlinearError::Incompressible);
    }
    let r = reference(kind, coords, thickness)?;
    let nd = r.nodes * r.dpn;
    if r.bubbles == 0 {
        let (f, k) = evaluate(kind, &r, law, u, tangent)?;
        return Ok(ElementResponse {
            force: f,
            tangent: k,
        });
    }
    // Incompatible modes: solve f_alpha(u, alpha) = 0 for alpha, then condense.
    let ni = r.bubbles * r.dpn;
    let mut all = u.to_vec();
    all.extend(std::iter::repeat_n(0.0, ni));
    let mut converged = false;
    for _ in 0..30 {
        let (f, k) = evaluate(kind, &r, law, &all, true)?;
        let k = k.unwrap_or_else(|| DMatrix::zeros(nd + ni, nd + ni));
        let scale = f.amax().max(1e-300);
        let ra = f.rows(nd, ni).into_owned();
        if ra.amax() <= 1e-11 * scale || ra.amax() == 0.0 {
            converged = true;
            break;
        }
        let kaa = k.view((nd, nd), (ni, ni)).into_owned();
        let da = kaa.lu().solve(&ra).ok_or(NonlinearError::LocalIteration {
            what: "incompatible modes",
        })?;
        for i in 0..ni {
            all[nd + i] -= da[i];
        }
        if da.amax() <= 1e-15 * (1.0 + all[nd..].iter().fold(0.0f64, |m, v| m.max(v.abs()))) {
            converged = true;
        }
    }
    if !converged {
        return Err(NonlinearError::LocalIteration {
            what: "incompatible modes",
        });
    }
    let (f, k) = evaluate(kind, &r, law, &all, tangent)?;
    let force = f.rows(0, nd).into_owned();
    let tangent = match k {
        None => None,
        Some(k) => {
            let kuu = k.view((0, 0), (nd, nd));
            let kua = k.view((0, nd), (nd, ni));
            let kaa = k.view((nd, nd), (ni, ni)).into_owned();
            let x = kaa
                .lu()
                .solve(&kua.transpose())
                .ok_or(NonlinearError::LocalIteration {
                    what: "incompatible modes",
                })?;
            let kc = kuu - kua * x;
            Some(0.5 * (&kc + kc.transpose()))
        }
    };
    Ok(ElementResponse { force, tangent })
}

/// Stress and tangent at a point for the element's analysis: plane stress condenses
/// `S33 = 0` (and returns the `C` it used).
fn point_law(
    analysis: Analysis,
    law: &dyn Hyperelastic,
    c: &Matrix3<f64>,
    deviatoric: bool,
    tangent: bool,
) -> Result<StressTangent, NonlinearError> {
    let eval = |c: &Matrix3<f64>, t: bool| {
        if deviatoric {
            law.deviatoric_stress_tangent(c)
        } else if t {
            law.stress_tangent(c)
        } else {
            StressTangent {
                stress: law.stress(c),
                tangent: Matrix6::zeros(),
            }
        }
    };
    if analysis != Analysis::PlaneStress {
        return Ok(eval(c, tangent));
    }
    let mut c = *c;
    let det2 = c[(0, 0)] * c[(1, 1)] - c[(0, 1)] * c[(1, 0)];
    c[(2, 2)] = if det2 > 0.0 { 1.0 / det2 } else { 1.0 };
    for _ in 0..50 {
        let st = eval(&c, true);
        let s33 = st.stress[(2, 2)];
        let scale = st.stress.amax().max(1e-300);
        let d = st.tangent[(2, 2)] / 2.0;
        if s33.abs() <= 1e-13 * scale || s33 == 0.0 {
            let mut t = Matrix6::zeros();
            let idx = [0usize, 1, 3];
            for &a in &idx {
                for &b in &idx {
                    t[(a, b)] = st.tangent[(a, b)]
                        - st.tangent[(a, 2)] * st.tangent[(2, b)] / st.tangent[(2, 2)];
                }
            }
            let mut s = st.stress;
            s[(2, 2)] = 0.0;
            return Ok(StressTangent {
                stress: s,
                tangent: t,
            });
        }
        if not_positive(d) {
            break;
        }
        let mut next = c[(2, 2)] - s33 / d;
        if next <= 0.0 {
            next = 0.5 * c[(2, 2)];
        }
        c[(2, 2)] = next;
    }
    Err(NonlinearError::LocalIteration {
        what: "plane stress (S33 = 0)",
    })
}

/// The kernel: force and tangent over all "nodes" (element nodes, then bubble modes).
#[allow(non_snake_case)]
fn evaluate(
    kind: ElementType,
    r: &Reference,
    law: &dyn Hyperelastic,
    u: &[f64],
    want_tangent: bool,
) -> Result<(DVector<f64>, Option<DMatrix<f64>>), NonlinearError> {
    let dpn = r.dpn;
    let nn = r.nodes + r.bubbles;
    let nd = nn * dpn;
    let hybrid = r.np > 0;
    // The tangent is needed for hybrid forces too (no: only for K), and always for
    // incompatible modes (handled by the caller).
    let mut f = DVector::zeros(nd);
    let mut k = if want_tangent {
        Some(DMatrix::zeros(nd, nd))
    } else {
        None
    };
    let np = r.np;
    let mut m = DMatrix::<f64>::zeros(np, np);
    let mut g = DMatrix::<f64>::zeros(np, nd);
    let mut gj = DVector::<f64>::zeros(np);
    // Hybrid: per point J, spatial gradients, for the pressure terms.
    let mut spatial: Vec<(f64, Vec<[f64; 3]>)> = Vec::new();
    let mut b = DMatrix::<f64>::zeros(6, nd);
    for (ip, p) in r.points.iter().enumerate() {
        let mut F = Matrix3::identity();
        for a in 0..nn {
            let ga = &p.grads[a];
            for i in 0..dpn {
                let ua = u[a * dpn + i];
                for j in 0..3 {
                    F[(i, j)] += ua * ga[j];
                }
            }
        }
        let det_f = if kind.shape.dim() == 2 {
            F[(0, 0)] * F[(1, 1)] - F[(0, 1)] * F[(1, 0)]
        } else {
            F.determinant()
        };
        if not_positive(det_f) {
            return Err(NonlinearError::Inverted {
                det_f,
                point: ip + 1,
            });
        }
        let C = F.transpose() * F;
        let st = point_law(kind.analysis, law, &C, hybrid, want_tangent || hybrid)?;
        let S = st.stress;
        let FS = F * S;
        for a in 0..nn {
            let ga = Vector3::from(p.grads[a]);
            let fa = FS * ga;
            for i in 0..dpn {
                f[a * dpn + i] += fa[i] * p.dv;
            }
        }
        if hybrid {
            let Finv_t = F.try_inverse().unwrap_or_else(Matrix3::zeros).transpose();
            let d: Vec<[f64; 3]> = p
                .grads
                .iter()
                .map(|ga| {
                    let v = Finv_t * Vector3::from(*ga);
                    [v[0], v[1], v[2]]
                })
                .collect();
            for i in 0..np {
                for j in 0..np {
                    m[(i, j)] += p.psi[i] * p.psi[j] * p.dv;
                }
                gj[i] += p.psi[i] * det_f * p.dv;
                for a in 0..nn {
                    for kk in 0..dpn {
                        g[(i, a * dpn + kk)] += p.psi[i] * det_f * d[a][kk] * p.dv;
                    }
                }
            }
            spatial.push((det_f, d));
        }
        if let Some(k) = k.as_mut() {
            for a in 0..nn {
                let ga = &p.grads[a];
                for kk in 0..dpn {
                    let col = a * dpn + kk;
                    for (row, &(i, j)) in VOIGT.iter().enumerate() {
                        b[(row, col)] = if i == j {
                            F[(kk, i)] * ga[i]
                        } else {
                            F[(kk, i)] * ga[j] + F[(kk, j)] * ga[i]
                        };
                    }
                }
            }
            let cb = st.tangent * &b;
            k.gemm_tr(p.dv, &b, &cb, 1.0);
            for a in 0..nn {
                let sa = S * Vector3::from(p.grads[a]);
                for bb in 0..nn {
                    let v = p.dv * Vector3::from(p.grads[bb]).dot(&sa);
                    for kk in 0..dpn {
                        k[(a * dpn + kk, bb * dpn + kk)] += v;
                    }
                }
            }
        }
    }
    if hybrid {
        condense_pressure(r, law, &m, &g, &gj, &spatial, &mut f, k.as_mut())?;
    }
    if let Some(k) = k.as_mut() {
        let sym = 0.5 * (&*k + k.transpose());
        *k = sym;
    }
    Ok((f, k))
}

/// The hybrid element's pressure terms: the projected dilatation theta = psi . M^-1 (int
/// psi J), the pressure from the law's volumetric part at theta, its force G^T p and, with
/// `k`, its tangent (the condensed volumetric stiffness and the pressure's geometric term).
#[allow(non_snake_case)]
fn condense_pressure(
    r: &Reference,
    law: &dyn Hyperelastic,
    m: &DMatrix<f64>,
    g: &DMatrix<f64>,
    gj: &DVector<f64>,
    spatial: &[(f64, Vec<[f64; 3]>)],
    f: &mut DVector<f64>,
    k: Option<&mut DMatrix<f64>>,
) -> Result<(), NonlinearError> {
    let (dpn, nn) = (r.dpn, r.nodes + r.bubbles);
    let (minv, p_c, hh) = dilatation_pressure(r, law, m, gj)?;
    *f += g.transpose() * &p_c;
    if let Some(k) = k {
        let mg = &minv * g;
        *k += mg.transpose() * (&hh * &mg);
        for (p, (J, d)) in r.points.iter().zip(spatial) {
            let pr: f64 = p.psi.iter().zip(p_c.iter()).map(|(a, b)| a * b).sum();
            let s = pr * J * p.dv;
            for a in 0..nn {
                for bb in 0..nn {
                    for kk in 0..dpn {
                        for l in 0..dpn {
                            k[(a * dpn + kk, bb * dpn + l)] +=
                                s * (d[a][kk] * d[bb][l] - d[a][l] * d[bb][kk]);
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

/// The hybrid element's projected dilatation and pressure from the pressure mass `m` and
/// `gj = int psi J dV`: theta = psi . M^-1 gj at each point, the pressure coefficients
/// p_c = M^-1 int psi U'(theta) dV and the volumetric tangent int psi psi^T U''(theta) dV;
/// returns (M^-1, p_c, that tangent).
fn dilatation_pressure(
    r: &Reference,
    law: &dyn Hyperelastic,
    m: &DMatrix<f64>,
    gj: &DVector<f64>,
) -> Result<(DMatrix<f64>, DVector<f64>, DMatrix<f64>), NonlinearError> {
    let np = r.np;
    let minv = m
        .clone()
        .try_inverse()
        .ok_or(ElementError::NonPositiveJacobian {
            det: 0.0,
            location: "pressure projection (degenerate element)".into(),
        })?;
    let theta_c = &minv * gj;
    let mut h = DVector::<f64>::zeros(np);
    let mut hh = DMatrix::<f64>::zeros(np, np);
    for p in &r.points {
        let psi = DVector::from_column_slice(&p.psi);
        let theta = psi.dot(&theta_c);
        if not_positive(theta) {
            return Err(NonlinearError::Inverted {
                det_f: theta,
                point: 0,
            });
        }
        let vol = law.volumetric(theta);
        h += &psi * (vol.first * p.dv);
        hh += &psi * psi.transpose() * (vol.second * p.dv);
    }
    let p_c = &minv * &h;
    Ok((minv, p_c, hh))
}
