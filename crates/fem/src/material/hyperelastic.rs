//! Finite-strain hyperelastic laws, at the material point.
//!
//! A law is a strain energy per unit reference volume `W(C)` of the right Cauchy-Green
//! tensor `C = F^T F`, written in Abaqus's decoupled form
//!
//! ```text
//! W(C) = W_dev(C̄) + U(J),    C̄ = J^(-2/3) C,   J = det F = sqrt(det C)
//! ```
//!
//! so that a deck gives the answer Abaqus and CalculiX give. The [`Hyperelastic`] trait is
//! what total-Lagrangian and mixed (`H`) elements call:
//!
//! * stresses are second Piola-Kirchhoff, `S = 2 dW/dC`, as symmetric 3x3 matrices;
//! * tangents are the material tangent `CC = 4 d2W/dC dC = 2 dS/dC` as 6x6 Voigt matrices in
//!   Abaqus order `[11, 22, 33, 12, 13, 23]`, acting on Green-Lagrange strain increments with
//!   engineering shear: `dS_voigt = CC * dE_voigt`, `dE_voigt = [dE11, dE22, dE33, 2 dE12,
//!   2 dE13, 2 dE23]`. Entry `(a, b)` is the tensor component `CC_ijkl` with `(i, j)` the
//!   pair of index `a` and `(k, l)` the pair of index `b` (see [`VOIGT`]); it is symmetric.
//!
//! Laws here: [`NeoHooke`] and [`MooneyRivlin`] (Abaqus's `*HYPERELASTIC, NEO HOOKE` and
//! `MOONEY-RIVLIN`); the transversely isotropic, activated muscle lives in
//! [`crate::material::muscle`].
//!
//! The engine is unit-agnostic: moduli (`C10`, `C01`, ...) are in the model's stress unit
//! (MPa for the face model), `D1` in its inverse.

mod invariants;
mod isotropic;

pub(crate) use invariants::{evaluate, Derivatives, Kinematics};
pub use isotropic::{MooneyRivlin, NeoHooke};

use nalgebra::{Matrix3, Matrix6, Vector6};

use super::{MaterialError, VOIGT};
use crate::material::muscle::TransverselyIsotropicMuscle;

/// Second Piola-Kirchhoff stress and material tangent at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StressTangent {
    /// `S = 2 dW/dC`, symmetric.
    pub stress: Matrix3<f64>,
    /// `CC = 2 dS/dC` in Voigt form (Abaqus order, engineering shear on the strain side),
    /// symmetric.
    pub tangent: Matrix6<f64>,
}

/// The volumetric energy `U(J)` and its derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Volumetric {
    /// `U(J)`, energy per unit reference volume.
    pub energy: f64,
    /// `U'(J)`; the hydrostatic pressure in tension-positive convention, `p = U'(J)`.
    pub first: f64,
    /// `U''(J)`; `J U''(J)` is the tangent bulk modulus.
    pub second: f64,
}

/// Small-strain moduli at the reference state `C = I`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialModuli {
    /// Bulk modulus `kappa = U''(1)` (`2 / D1`); `f64::INFINITY` for an incompressible law.
    pub bulk: f64,
    /// Shear modulus `mu` (`2 (C10 + C01)` for the isotropic laws).
    pub shear: f64,
}

/// A finite-strain hyperelastic law `W(C) = W_dev(C̄) + U(J)`.
///
/// Every method takes the right Cauchy-Green tensor `C = F^T F`, which must be symmetric
/// positive definite. `C` does not know the sign of `det F`: elements must reject
/// `det F <= 0` before calling. A singular `C` gives non-finite values; nothing panics.
///
/// Implementations are plain data (cheap to clone, `Send + Sync`), one instance per
/// material, or per element where a property such as the fibre direction varies.
pub trait Hyperelastic: Send + Sync + std::fmt::Debug {
    /// Strain energy per unit reference volume of the coupled law, `W(C)`.
    fn energy(&self, c: &Matrix3<f64>) -> f64;

    /// `S = 2 dW/dC` and `CC = 4 d2W/dC dC` of the coupled law (see the module docs for
    /// the Voigt convention).
    fn stress_tangent(&self, c: &Matrix3<f64>) -> StressTangent;

    /// `S = 2 dW/dC` alone; cheaper than [`Hyperelastic::stress_tangent`] where a law
    /// overrides it.
    fn stress(&self, c: &Matrix3<f64>) -> Matrix3<f64> {
        self.stress_tangent(c).stress
    }

    /// The isochoric energy `W_dev(C̄)`, `C̄ = J^(-2/3) C`, as a function of `C`.
    fn deviatoric_energy(&self, c: &Matrix3<f64>) -> f64;

    /// `S_dev = 2 dW_dev/dC` and `CC_dev = 4 d2W_dev/dC dC`, derivatives with respect to
    /// `C` (the `J^(-2/3)` chain rule included), for mixed displacement-pressure elements.
    /// The coupled law is this plus [`volumetric_stress_tangent`] with `U'(J)`, `U''(J)`
    /// from [`Hyperelastic::volumetric`].
    fn deviatoric_stress_tangent(&self, c: &Matrix3<f64>) -> StressTangent;

    /// `U(J)`, `U'(J)`, `U''(J)` (for Abaqus's laws `U = (J - 1)^2 / D1`). An
    /// incompressible law (`D1 = 0`) returns zeros: the element supplies the constraint.
    fn volumetric(&self, j: f64) -> Volumetric;

    /// True when the law has no volumetric energy (`D1 = 0`) and needs a mixed element
    /// with an incompressibility constraint.
    fn is_incompressible(&self) -> bool;

    /// Small-strain bulk and shear moduli at `C = I`, for initial stiffness and stable
    /// time-step estimates.
    fn initial_moduli(&self) -> InitialModuli;

    /// Cauchy stress `sigma = J^-1 F S F^T`, `J = det F`, for a deformation gradient `F`
    /// with `det F > 0`.
    #[allow(non_snake_case)]
    fn cauchy(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        let S = self.stress(&(f.transpose() * f));
        f * S * f.transpose() / f.determinant()
    }

    /// First Piola-Kirchhoff stress `P = F S`.
    #[allow(non_snake_case)]
    fn first_piola(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        f * self.stress(&(f.transpose() * f))
    }
}

/// `S = p J C^-1` and its tangent `CC = 2 dS/dC` at fixed `p`:
/// `CC = p J (C^-1 ⊗ C^-1 - 2 C^-1 ⊙ C^-1)`, with `(A ⊙ A)_ijkl = (A_ik A_jl + A_il A_jk) / 2`.
///
/// This is the pressure term of a mixed element (`p` its independent pressure); with
/// `p = U'(J)` it is the volumetric stress of the coupled law, whose tangent adds
/// `J^2 U''(J) C^-1 ⊗ C^-1` (see [`volumetric_stress_tangent`]).
#[allow(non_snake_case)]
pub fn pressure_stress_tangent(c: &Matrix3<f64>, p: f64) -> StressTangent {
    let J = c.determinant().sqrt();
    let Ci = inverse_spd(c);
    StressTangent {
        stress: p * J * Ci,
        tangent: p * J * (voigt_outer(&Ci, &Ci) - 2.0 * voigt_sym_product(&Ci)),
    }
}

/// The volumetric part of the coupled law, `S_vol = J U' C^-1` and
/// `CC_vol = J (U' + J U'') C^-1 ⊗ C^-1 - 2 J U' C^-1 ⊙ C^-1`, from `U'(J)` and `U''(J)`.
#[allow(non_snake_case)]
pub fn volumetric_stress_tangent(c: &Matrix3<f64>, vol: &Volumetric) -> StressTangent {
    let J = c.determinant().sqrt();
    let Ci = inverse_spd(c);
    let mut out = pressure_stress_tangent(c, vol.first);
    out.tangent += J * J * vol.second * voigt_outer(&Ci, &Ci);
    out
}

/// Voigt form of `A ⊗ B` (entries `A_ij B_kl`), symmetric `A`, `B`.
pub fn voigt_outer(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix6<f64> {
    Matrix6::from_fn(|r, s| {
        let (i, j) = VOIGT[r];
        let (k, l) = VOIGT[s];
        a[(i, j)] * b[(k, l)]
    })
}

/// Voigt form of `A ⊙ A` (entries `(A_ik A_jl + A_il A_jk) / 2`), symmetric `A`. With
/// `A = I` it is the symmetric fourth-order identity (1 on the normal diagonal, 1/2 on
/// the shear diagonal).
pub fn voigt_sym_product(a: &Matrix3<f64>) -> Matrix6<f64> {
    Matrix6::from_fn(|r, s| {
        let (i, j) = VOIGT[r];
        let (k, l) = VOIGT[s];
        0.5 * (a[(i, k)] * a[(j, l)] + a[(i, l)] * a[(j, k)])
    })
}

/// A symmetric tensor as a Voigt 6-vector of tensor components (stress-like, no factor 2):
/// `[A11, A22, A33, A12, A13, A23]`.
pub fn to_voigt(a: &Matrix3<f64>) -> Vector6<f64> {
    Vector6::from_fn(|r, _| {
        let (i, j) = VOIGT[r];
        a[(i, j)]
    })
}

/// Inverse of a symmetric positive-definite 3x3 (NaN when singular), symmetrised.
pub(crate) fn inverse_spd(c: &Matrix3<f64>) -> Matrix3<f64> {
    let ci = c
        .try_inverse()
        .unwrap_or_else(|| Matrix3::from_element(f64::NAN));
    0.5 * (ci + ci.transpose())
}

/// One of the hyperelastic laws, for storing in a material without a trait object.
#[derive(Clone, Debug, PartialEq)]
pub enum HyperelasticLaw {
    /// `*HYPERELASTIC, NEO HOOKE`.
    NeoHooke(NeoHooke),
    /// `*HYPERELASTIC, MOONEY-RIVLIN`.
    MooneyRivlin(MooneyRivlin),
    /// The activated, transversely isotropic muscle.
    Muscle(TransverselyIsotropicMuscle),
}

impl HyperelasticLaw {
    fn law(&self) -> &dyn Hyperelastic {
        match self {
            HyperelasticLaw::NeoHooke(l) => l,
            HyperelasticLaw::MooneyRivlin(l) => l,
            HyperelasticLaw::Muscle(l) => l,
        }
    }
}

impl Hyperelastic for HyperelasticLaw {
    fn energy(&self, c: &Matrix3<f64>) -> f64 {
        self.law().energy(c)
    }
    fn stress_tangent(&self, c: &Matrix3<f64>) -> StressTangent {
        self.law().stress_tangent(c)
    }
    fn stress(&self, c: &Matrix3<f64>) -> Matrix3<f64> {
        self.law().stress(c)
    }
    fn deviatoric_energy(&self, c: &Matrix3<f64>) -> f64 {
        self.law().deviatoric_energy(c)
    }
    fn deviatoric_stress_tangent(&self, c: &Matrix3<f64>) -> StressTangent {
        self.law().deviatoric_stress_tangent(c)
    }
    fn volumetric(&self, j: f64) -> Volumetric {
        self.law().volumetric(j)
    }
    fn is_incompressible(&self) -> bool {
        self.law().is_incompressible()
    }
    fn initial_moduli(&self) -> InitialModuli {
        self.law().initial_moduli()
    }
}

/// Checks one constant: finite and `ok`.
pub(crate) fn require(
    material: &str,
    what: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), MaterialError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(MaterialError::InvalidConstant {
            material: material.to_string(),
            what,
            value,
            expected,
        })
    }
}

/// Abaqus's volumetric energy `U = (J - 1)^2 / D1`; zero when `D1 = 0` (incompressible).
pub(crate) fn abaqus_volumetric(d1: f64, j: f64) -> Volumetric {
    if d1 == 0.0 {
        Volumetric {
            energy: 0.0,
            first: 0.0,
            second: 0.0,
        }
    } else {
        Volumetric {
            energy: (j - 1.0).powi(2) / d1,
            first: 2.0 * (j - 1.0) / d1,
            second: 2.0 / d1,
        }
    }
}

/// Bulk modulus `2 / D1`, infinite for `D1 = 0`.
pub(crate) fn abaqus_bulk(d1: f64) -> f64 {
    if d1 == 0.0 {
        f64::INFINITY
    } else {
        2.0 / d1
    }
}
