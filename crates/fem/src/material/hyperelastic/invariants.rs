//! Stress and tangent of an energy written in the modified invariants.
//!
//! With `x = (I1, I2, I4, J)`, `I1 = tr C`, `I2 = (I1^2 - tr C^2) / 2`, `I4 = a0 . C a0`,
//! `J = sqrt(det C)`, and the modified invariants `y = (Ī1, Ī2, Ī4) = (J^(-2/3) I1,
//! J^(-4/3) I2, J^(-2/3) I4)`, a law `W = Ŵ(y) + U(J)` gives
//!
//! ```text
//! S  = 2 sum_a W_a G_a,                       G_a = dx_a/dC
//! CC = 4 sum_ab W_ab G_a ⊗ G_b + 4 sum_a W_a dG_a/dC
//! G_I1 = I, G_I2 = I1 I - C, G_I4 = a0 ⊗ a0, G_J = J C^-1 / 2
//! dG_I2/dC = I ⊗ I - I⊙I,  dG_J/dC = J (C^-1 ⊗ C^-1 / 4 - C^-1 ⊙ C^-1 / 2)
//! ```
//!
//! where `W_a`, `W_ab` follow from the law's derivatives in `y` by the scalar chain rule.
//! Laws then only supply `dŴ/dy` and `d2Ŵ/dy2`.

use nalgebra::{Matrix3, Matrix6, Vector3};

use super::{inverse_spd, voigt_outer, voigt_sym_product, StressTangent, Volumetric};

/// Invariants of `C` (and of the fibre `a0` when there is one).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Kinematics {
    pub c: Matrix3<f64>,
    pub fibre: Option<Vector3<f64>>,
    pub i1: f64,
    pub i2: f64,
    pub i4: f64,
    pub j: f64,
    /// `Ī1 = J^(-2/3) I1`.
    pub i1_bar: f64,
    /// `Ī2 = J^(-4/3) I2`.
    pub i2_bar: f64,
    /// `Ī4 = J^(-2/3) I4` (1 without a fibre).
    pub i4_bar: f64,
}

impl Kinematics {
    /// Invariants of a symmetric positive-definite `c`; `fibre` is a unit vector.
    pub fn new(c: &Matrix3<f64>, fibre: Option<&Vector3<f64>>) -> Self {
        let i1 = c.trace();
        let i2 = 0.5 * (i1 * i1 - (c * c).trace());
        let j = c.determinant().sqrt();
        let i4 = fibre.map_or(1.0, |a| a.dot(&(c * a)));
        let j23 = j.powf(-2.0 / 3.0);
        Kinematics {
            c: *c,
            fibre: fibre.copied(),
            i1,
            i2,
            i4,
            j,
            i1_bar: j23 * i1,
            i2_bar: j23 * j23 * i2,
            i4_bar: if fibre.is_some() { j23 * i4 } else { 1.0 },
        }
    }
}

/// First and second derivatives of the isochoric energy `Ŵ` with respect to
/// `(Ī1, Ī2, Ī4)`.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Derivatives {
    pub first: [f64; 3],
    pub second: [[f64; 3]; 3],
}

/// `S` and (when `tangent`) `CC` of `Ŵ(Ī1, Ī2, Ī4) + U(J)`; `vol = None` leaves `U` out
/// (the deviatoric part alone).
pub(crate) fn evaluate(
    k: &Kinematics,
    d: &Derivatives,
    vol: Option<&Volumetric>,
    tangent: bool,
) -> StressTangent {
    const IJ: usize = 3;
    let j = k.j;
    let j23 = j.powf(-2.0 / 3.0);
    let j53 = j23 / j;
    let j43 = j23 * j23;
    let j73 = j43 / j;

    // dy_p/dx_a, rows p = (Ī1, Ī2, Ī4), columns a = (I1, I2, I4, J).
    let dy = [
        [j23, 0.0, 0.0, -2.0 / 3.0 * k.i1 * j53],
        [0.0, j43, 0.0, -4.0 / 3.0 * k.i2 * j73],
        [0.0, 0.0, j23, -2.0 / 3.0 * k.i4 * j53],
    ];
    let (du, ddu) = vol.map_or((0.0, 0.0), |v| (v.first, v.second));

    let mut w1 = [0.0; 4];
    for a in 0..4 {
        w1[a] = (0..3).map(|p| d.first[p] * dy[p][a]).sum();
    }
    w1[IJ] += du;

    let ci = inverse_spd(&k.c);
    let g = [
        Matrix3::identity(),
        k.i1 * Matrix3::identity() - k.c,
        k.fibre.map_or(Matrix3::zeros(), |a| a * a.transpose()),
        0.5 * j * ci,
    ];
    let mut stress = Matrix3::zeros();
    for a in 0..4 {
        stress += 2.0 * w1[a] * g[a];
    }
    if !tangent {
        return StressTangent {
            stress,
            tangent: Matrix6::zeros(),
        };
    }

    // d2y_p/dx_a dx_b: only the (x_p, J) and (J, J) entries are non-zero.
    let mixed = [-2.0 / 3.0 * j53, -4.0 / 3.0 * j73, -2.0 / 3.0 * j53];
    let jj = [
        10.0 / 9.0 * k.i1 * j53 / j,
        28.0 / 9.0 * k.i2 * j73 / j,
        10.0 / 9.0 * k.i4 * j53 / j,
    ];
    let mut w2 = [[0.0; 4]; 4];
    for a in 0..4 {
        for b in 0..4 {
            let mut s = 0.0;
            for p in 0..3 {
                for q in 0..3 {
                    s += d.second[p][q] * dy[p][a] * dy[q][b];
                }
            }
            w2[a][b] = s;
        }
    }
    for p in 0..3 {
        w2[p][IJ] += d.first[p] * mixed[p];
        w2[IJ][p] += d.first[p] * mixed[p];
        w2[IJ][IJ] += d.first[p] * jj[p];
    }
    w2[IJ][IJ] += ddu;

    let mut cc = Matrix6::zeros();
    for a in 0..4 {
        for b in 0..4 {
            if w2[a][b] != 0.0 {
                cc += 4.0 * w2[a][b] * voigt_outer(&g[a], &g[b]);
            }
        }
    }
    let id = Matrix3::identity();
    cc += 4.0 * w1[1] * (voigt_outer(&id, &id) - voigt_sym_product(&id));
    cc += 4.0 * w1[IJ] * j * (0.25 * voigt_outer(&ci, &ci) - 0.5 * voigt_sym_product(&ci));
    StressTangent {
        stress,
        tangent: 0.5 * (cc + cc.transpose()),
    }
}
