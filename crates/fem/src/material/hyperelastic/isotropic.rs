//! Abaqus's isotropic polynomial laws: neo-Hookean and Mooney-Rivlin.

use nalgebra::Matrix3;

use super::{
    abaqus_bulk, abaqus_volumetric, evaluate, require, Derivatives, Hyperelastic, InitialModuli,
    Kinematics, StressTangent, Volumetric,
};
use crate::material::MaterialError;

/// Abaqus `*HYPERELASTIC, NEO HOOKE`:
/// `W = C10 (Ī1 - 3) + (J - 1)^2 / D1`, `Ī1 = J^(-2/3) I1`.
///
/// `C10 > 0` (stress unit; initial shear modulus `mu = 2 C10`), `D1 >= 0` (inverse stress
/// unit; initial bulk modulus `kappa = 2 / D1`). `D1 = 0` is the incompressible law: its
/// volumetric part is zero and [`Hyperelastic::is_incompressible`] is true, so it is only
/// meaningful in a mixed (`H`) element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeoHooke {
    c10: f64,
    d1: f64,
}

impl NeoHooke {
    /// A checked neo-Hookean law; `material` names the material in the error.
    ///
    /// # Errors
    /// [`MaterialError::InvalidConstant`] when `C10 <= 0`, `D1 < 0` or either is not finite.
    pub fn new(material: &str, c10: f64, d1: f64) -> Result<Self, MaterialError> {
        require(material, "C10", c10, c10 > 0.0, "C10 > 0")?;
        require(material, "D1", d1, d1 >= 0.0, "D1 >= 0")?;
        Ok(NeoHooke { c10, d1 })
    }

    /// The law with `mu = 2 C10` and `kappa = 2 / D1` matching small-strain `E` and `nu`
    /// (`E > 0`, `-1 < nu <= 0.5`; `nu = 0.5` gives `D1 = 0`).
    ///
    /// # Errors
    /// [`MaterialError::InvalidConstant`] for `E <= 0` or `nu` outside `(-1, 0.5]`.
    pub fn from_young_poisson(
        material: &str,
        young: f64,
        poisson: f64,
    ) -> Result<Self, MaterialError> {
        let (c10, d1) = c10_d1_from_young_poisson(material, young, poisson)?;
        Self::new(material, c10, d1)
    }

    /// `C10`.
    pub fn c10(&self) -> f64 {
        self.c10
    }

    /// `D1`.
    pub fn d1(&self) -> f64 {
        self.d1
    }

    fn isochoric(&self, k: &Kinematics) -> f64 {
        self.c10 * (k.i1_bar - 3.0)
    }

    fn derivatives(&self) -> Derivatives {
        Derivatives {
            first: [self.c10, 0.0, 0.0],
            ..Derivatives::default()
        }
    }
}

/// `C10 = E / (4 (1 + nu))`, `D1 = 6 (1 - 2 nu) / E`.
pub(crate) fn c10_d1_from_young_poisson(
    material: &str,
    young: f64,
    poisson: f64,
) -> Result<(f64, f64), MaterialError> {
    require(material, "E", young, young > 0.0, "E > 0")?;
    require(
        material,
        "nu",
        poisson,
        poisson > -1.0 && poisson <= 0.5,
        "-1 < nu <= 0.5",
    )?;
    Ok((
        young / (4.0 * (1.0 + poisson)),
        6.0 * (1.0 - 2.0 * poisson) / young,
    ))
}

/// Abaqus `*HYPERELASTIC, MOONEY-RIVLIN`:
/// `W = C10 (Ī1 - 3) + C01 (Ī2 - 3) + (J - 1)^2 / D1`, `Ī2 = J^(-4/3) I2`.
///
/// Initial shear modulus `mu = 2 (C10 + C01)`, bulk modulus `kappa = 2 / D1`.
/// Constants are accepted when `C10 >= 0`, `C01 >= 0` and `C10 + C01 > 0`: the law is
/// then polyconvex, hence Drucker-stable at every strain. Abaqus accepts a negative `C01`
/// and only warns where its stability check fails; maxillo rejects it so that no deck
/// can reach an unstable material. `D1 >= 0`, with `D1 = 0` incompressible as for
/// [`NeoHooke`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MooneyRivlin {
    c10: f64,
    c01: f64,
    d1: f64,
}

impl MooneyRivlin {
    /// A checked Mooney-Rivlin law; `material` names the material in the error.
    ///
    /// # Errors
    /// [`MaterialError::InvalidConstant`] when `C10 < 0`, `C01 < 0`, `C10 + C01 <= 0`,
    /// `D1 < 0` or a constant is not finite.
    pub fn new(material: &str, c10: f64, c01: f64, d1: f64) -> Result<Self, MaterialError> {
        require(material, "C10", c10, c10 >= 0.0, "C10 >= 0")?;
        require(material, "C01", c01, c01 >= 0.0, "C01 >= 0")?;
        require(
            material,
            "C10 + C01",
            c10 + c01,
            c10 + c01 > 0.0,
            "C10 + C01 > 0",
        )?;
        require(material, "D1", d1, d1 >= 0.0, "D1 >= 0")?;
        Ok(MooneyRivlin { c10, c01, d1 })
    }

    /// `C10`.
    pub fn c10(&self) -> f64 {
        self.c10
    }

    /// `C01`.
    pub fn c01(&self) -> f64 {
        self.c01
    }

    /// `D1`.
    pub fn d1(&self) -> f64 {
        self.d1
    }

    fn isochoric(&self, k: &Kinematics) -> f64 {
        self.c10 * (k.i1_bar - 3.0) + self.c01 * (k.i2_bar - 3.0)
    }

    fn derivatives(&self) -> Derivatives {
        Derivatives {
            first: [self.c10, self.c01, 0.0],
            ..Derivatives::default()
        }
    }
}

/// The `Hyperelastic` impl shared by the isotropic laws, from their `isochoric` energy and
/// `derivatives`.
macro_rules! isotropic_law {
    ($t:ty) => {
        impl Hyperelastic for $t {
            fn energy(&self, c: &Matrix3<f64>) -> f64 {
                let k = Kinematics::new(c, None);
                self.isochoric(&k) + abaqus_volumetric(self.d1, k.j).energy
            }

            fn stress_tangent(&self, c: &Matrix3<f64>) -> StressTangent {
                let k = Kinematics::new(c, None);
                let vol = abaqus_volumetric(self.d1, k.j);
                evaluate(&k, &self.derivatives(), Some(&vol), true)
            }

            fn stress(&self, c: &Matrix3<f64>) -> Matrix3<f64> {
                let k = Kinematics::new(c, None);
                let vol = abaqus_volumetric(self.d1, k.j);
                evaluate(&k, &self.derivatives(), Some(&vol), false).stress
            }

            fn deviatoric_energy(&self, c: &Matrix3<f64>) -> f64 {
                self.isochoric(&Kinematics::new(c, None))
            }

            fn deviatoric_stress_tangent(&self, c: &Matrix3<f64>) -> StressTangent {
                evaluate(&Kinematics::new(c, None), &self.derivatives(), None, true)
            }

            fn volumetric(&self, j: f64) -> Volumetric {
                abaqus_volumetric(self.d1, j)
            }

            fn is_incompressible(&self) -> bool {
                self.d1 == 0.0
            }

            fn initial_moduli(&self) -> InitialModuli {
                InitialModuli {
                    bulk: abaqus_bulk(self.d1),
                    shear: {
                        let d = self.derivatives().first;
                        2.0 * (d[0] + d[1])
                    },
                }
            }
        }
    };
}

isotropic_law!(NeoHooke);
isotropic_law!(MooneyRivlin);
