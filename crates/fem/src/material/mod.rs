//! Constitutive laws.
//!
//! Linear elasticity lives here; [`hyperelastic`] holds the finite-strain laws.
//! Voigt order everywhere in maxillo is Abaqus's: `[11, 22, 33, 12, 13, 23]`, with
//! engineering shear strains (gamma = 2 eps).

pub mod hyperelastic;
pub mod muscle;

use nalgebra::{Matrix3, Matrix6, Vector3};
use thiserror::Error;

/// The Voigt index pairs in Abaqus order.
pub const VOIGT: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

/// An invalid material constant.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MaterialError {
    #[error("material {material}: {what} = {value} is invalid ({expected})")]
    InvalidConstant {
        material: String,
        what: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error(
        "material {material}: the elastic constants do not give a positive-definite stiffness"
    )]
    NotPositiveDefinite { material: String },
}

/// Linear elastic constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LinearElastic {
    /// Young's modulus E > 0 and Poisson's ratio -1 < nu < 0.5.
    Isotropic { young: f64, poisson: f64 },
    /// `TYPE=ENGINEERING CONSTANTS`: E1 E2 E3 nu12 nu13 nu23 G12 G13 G23 in material axes.
    /// nu_ij is the contraction along j under stress along i (Abaqus convention).
    EngineeringConstants {
        e: [f64; 3],
        nu12: f64,
        nu13: f64,
        nu23: f64,
        g12: f64,
        g13: f64,
        g23: f64,
    },
    /// `TYPE=ORTHO`: D1111 D1122 D2222 D1133 D2233 D3333 D1212 D1313 D2323.
    Orthotropic { d: [f64; 9] },
}

impl LinearElastic {
    /// Checks the constants; `material` names the material in the error.
    ///
    /// # Errors
    /// [`MaterialError`] when a constant is out of range or the stiffness is not positive
    /// definite.
    pub fn validate(&self, material: &str) -> Result<(), MaterialError> {
        match *self {
            LinearElastic::Isotropic { young, poisson } => {
                hyperelastic::require(material, "E", young, young > 0.0, "E > 0")?;
                hyperelastic::require(
                    material,
                    "nu",
                    poisson,
                    poisson > -1.0 && poisson < 0.5,
                    "-1 < nu < 0.5",
                )?;
            }
            LinearElastic::EngineeringConstants {
                e, g12, g13, g23, ..
            } => {
                for (what, v) in [("E1", e[0]), ("E2", e[1]), ("E3", e[2])] {
                    hyperelastic::require(material, what, v, v > 0.0, "E > 0")?;
                }
                for (what, v) in [("G12", g12), ("G13", g13), ("G23", g23)] {
                    hyperelastic::require(material, what, v, v > 0.0, "G > 0")?;
                }
                if self.compliance().cholesky().is_none() {
                    return Err(MaterialError::NotPositiveDefinite {
                        material: material.to_string(),
                    });
                }
            }
            LinearElastic::Orthotropic { d } => {
                for v in d {
                    hyperelastic::require(material, "D", v, true, "a finite number")?;
                }
            }
        }
        if self.stiffness().cholesky().is_none() {
            return Err(MaterialError::NotPositiveDefinite {
                material: material.to_string(),
            });
        }
        Ok(())
    }

    /// The 6x6 compliance in material axes (Voigt, engineering shear).
    pub fn compliance(&self) -> Matrix6<f64> {
        match *self {
            LinearElastic::EngineeringConstants {
                e,
                nu12,
                nu13,
                nu23,
                g12,
                g13,
                g23,
            } => {
                let mut s = Matrix6::zeros();
                s[(0, 0)] = 1.0 / e[0];
                s[(1, 1)] = 1.0 / e[1];
                s[(2, 2)] = 1.0 / e[2];
                s[(0, 1)] = -nu12 / e[0];
                s[(1, 0)] = -nu12 / e[0];
                s[(0, 2)] = -nu13 / e[0];
                s[(2, 0)] = -nu13 / e[0];
                s[(1, 2)] = -nu23 / e[1];
                s[(2, 1)] = -nu23 / e[1];
                s[(3, 3)] = 1.0 / g12;
                s[(4, 4)] = 1.0 / g13;
                s[(5, 5)] = 1.0 / g23;
                s
            }
            _ => self
                .stiffness()
                .try_inverse()
                .unwrap_or_else(|| Matrix6::from_element(f64::NAN)),
        }
    }

    /// The 6x6 stiffness in material axes (Voigt, engineering shear).
    pub fn stiffness(&self) -> Matrix6<f64> {
        match *self {
            LinearElastic::Isotropic { young, poisson } => isotropic_stiffness(young, poisson),
            LinearElastic::EngineeringConstants { .. } => self
                .compliance()
                .try_inverse()
                .unwrap_or_else(|| Matrix6::from_element(f64::NAN)),
            LinearElastic::Orthotropic { d } => {
                let mut c = Matrix6::zeros();
                c[(0, 0)] = d[0];
                c[(0, 1)] = d[1];
                c[(1, 0)] = d[1];
                c[(1, 1)] = d[2];
                c[(0, 2)] = d[3];
                c[(2, 0)] = d[3];
                c[(1, 2)] = d[4];
                c[(2, 1)] = d[4];
                c[(2, 2)] = d[5];
                c[(3, 3)] = d[6];
                c[(4, 4)] = d[7];
                c[(5, 5)] = d[8];
                c
            }
        }
    }

    /// True when the law is isotropic (orientation does not matter).
    pub fn is_isotropic(&self) -> bool {
        matches!(self, LinearElastic::Isotropic { .. })
    }
}

/// Isotropic stiffness from E and nu (Voigt, engineering shear).
pub fn isotropic_stiffness(young: f64, poisson: f64) -> Matrix6<f64> {
    let lambda = young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
    let mu = young / (2.0 * (1.0 + poisson));
    let mut c = Matrix6::zeros();
    for i in 0..3 {
        for j in 0..3 {
            c[(i, j)] = lambda;
        }
        c[(i, i)] += 2.0 * mu;
        c[(i + 3, i + 3)] = mu;
    }
    c
}

/// Material axes: the rows of `axes` are the local unit vectors e1, e2, e3 in global
/// coordinates (a proper rotation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orientation {
    pub axes: Matrix3<f64>,
}

impl Orientation {
    /// Abaqus `SYSTEM=RECTANGULAR`: local 1 along `a`, local 2 in the plane of `a` and `b`,
    /// local 3 = 1 x 2. Returns `None` when `a` and `b` are parallel or zero.
    pub fn rectangular(a: [f64; 3], b: [f64; 3]) -> Option<Self> {
        let a = Vector3::from(a);
        let b = Vector3::from(b);
        let e1 = a.try_normalize(1e-300)?;
        let e3 = e1.cross(&b).try_normalize(1e-12 * b.norm().max(1e-300))?;
        let e2 = e3.cross(&e1);
        Some(Orientation {
            axes: Matrix3::from_rows(&[e1.transpose(), e2.transpose(), e3.transpose()]),
        })
    }

    /// Axes with local 1 along the unit fibre direction `f` (the other two any orthonormal
    /// completion), for transversely isotropic laws where only the fibre matters.
    pub fn from_fibre(f: [f64; 3]) -> Option<Self> {
        let f = Vector3::from(f).try_normalize(1e-300)?;
        let helper = if f.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        Self::rectangular(f.into(), helper.into())
    }

    /// Voigt strain transformation T with eps_local = T eps_global (engineering shear).
    pub fn strain_transform(&self) -> Matrix6<f64> {
        let q = &self.axes;
        let mut t = Matrix6::zeros();
        for (a, &(i, j)) in VOIGT.iter().enumerate() {
            for (b, &(k, l)) in VOIGT.iter().enumerate() {
                t[(a, b)] = if k == l {
                    let v = q[(i, k)] * q[(j, k)];
                    if i == j {
                        v
                    } else {
                        2.0 * v
                    }
                } else {
                    let v = q[(i, k)] * q[(j, l)] + q[(i, l)] * q[(j, k)];
                    if i == j {
                        0.5 * v
                    } else {
                        v
                    }
                };
            }
        }
        t
    }

    /// Rotates a material-axes stiffness to global axes: D_g = T^T D_l T.
    pub fn rotate_stiffness(&self, local: &Matrix6<f64>) -> Matrix6<f64> {
        let t = self.strain_transform();
        t.transpose() * local * t
    }
}

/// Rayleigh damping `C = alpha M + beta K` (`*DAMPING, ALPHA=, BETA=`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rayleigh {
    /// Mass-proportional coefficient, 1/time.
    pub alpha: f64,
    /// Stiffness-proportional coefficient, time.
    pub beta: f64,
}

/// A named material.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Small-strain law (`*ELASTIC`).
    pub elastic: Option<LinearElastic>,
    /// Finite-strain law (`*HYPERELASTIC`, or a muscle).
    pub hyperelastic: Option<hyperelastic::HyperelasticLaw>,
    /// Mass density (`*DENSITY`), in the model's units.
    pub density: Option<f64>,
    pub damping: Option<Rayleigh>,
}

impl Material {
    pub fn new(name: &str) -> Self {
        Material {
            name: name.to_string(),
            elastic: None,
            hyperelastic: None,
            density: None,
            damping: None,
        }
    }

    /// A linear isotropic material, checked.
    ///
    /// # Errors
    /// [`MaterialError`] for E <= 0 or nu outside (-1, 0.5).
    pub fn isotropic(name: &str, young: f64, poisson: f64) -> Result<Self, MaterialError> {
        let law = LinearElastic::Isotropic { young, poisson };
        law.validate(name)?;
        Ok(Material {
            elastic: Some(law),
            ..Material::new(name)
        })
    }
}

/// Reduces a 3D stiffness to plane stress (sigma_33 = sigma_13 = sigma_23 = 0): the in-plane
/// block (11, 22, 12) of the compliance is inverted; rows and columns 33, 13, 23 are zero.
pub fn plane_stress(d: &Matrix6<f64>) -> Matrix6<f64> {
    let s = d
        .try_inverse()
        .unwrap_or_else(|| Matrix6::from_element(f64::NAN));
    let idx = [0usize, 1, 3];
    let sub = Matrix3::from_fn(|i, j| s[(idx[i], idx[j])]);
    let dsub = sub
        .try_inverse()
        .unwrap_or_else(|| Matrix3::from_element(f64::NAN));
    let mut out = Matrix6::zeros();
    for i in 0..3 {
        for j in 0..3 {
            out[(idx[i], idx[j])] = dsub[(i, j)];
        }
    }
    out
}
