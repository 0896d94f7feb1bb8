//! Neo-Hookean and Mooney-Rivlin laws: finite-difference consistency of stress and tangent,
//! the deviatoric/volumetric split, objectivity, and closed-form homogeneous tests.
#![allow(non_snake_case)]

mod material_support;

use material_support::{assert_fd, fd_sweep, newton, objectivity_error, rel, Rng};
use maxillo_fem::material::hyperelastic::{Hyperelastic, HyperelasticLaw, MooneyRivlin, NeoHooke};
use maxillo_fem::material::MaterialError;
use nalgebra::{Matrix3, Vector1, Vector3};

fn nh(c10: f64, d1: f64) -> NeoHooke {
    NeoHooke::new("nh", c10, d1).unwrap()
}

fn mr(c10: f64, c01: f64, d1: f64) -> MooneyRivlin {
    MooneyRivlin::new("mr", c10, c01, d1).unwrap()
}

/// Compressible closed-form Cauchy stress of Mooney-Rivlin (neo-Hooke: `c01 = 0`) under
/// principal stretches `l`:
/// `sigma_i = 2/J [(C10 + C01 Ī1) b̄_i - C01 b̄_i^2 - (C10 Ī1 + 2 C01 Ī2)/3] + 2 (J - 1)/D1`.
fn mr_principal(c10: f64, c01: f64, d1: f64, l: Vector3<f64>) -> Vector3<f64> {
    let j = l.x * l.y * l.z;
    let b = l.map(|x| x * x * j.powf(-2.0 / 3.0));
    let i1 = b.sum();
    let i2 = b.x * b.y + b.y * b.z + b.z * b.x;
    let p = if d1 == 0.0 { 0.0 } else { 2.0 * (j - 1.0) / d1 };
    b.map(|bi| {
        2.0 / j * ((c10 + c01 * i1) * bi - c01 * bi * bi - (c10 * i1 + 2.0 * c01 * i2) / 3.0) + p
    })
}

fn diag(l: Vector3<f64>) -> Matrix3<f64> {
    Matrix3::from_diagonal(&l)
}

#[test]
fn neo_hooke_stress_and_tangent_match_finite_differences() {
    for (label, d1) in [
        ("NH compressible", 0.1),
        ("NH nearly incompressible", 1e-4),
        ("NH incompressible", 0.0),
    ] {
        let law = nh(1.0, d1);
        assert_fd(label, fd_sweep(&law, 1, 20, 1.0, &|_| false));
    }
}

#[test]
fn mooney_rivlin_stress_and_tangent_match_finite_differences() {
    for (label, d1) in [
        ("MR compressible", 0.1),
        ("MR nearly incompressible", 1e-4),
        ("MR incompressible", 0.0),
    ] {
        let law = mr(0.3, 0.2, d1);
        assert_fd(label, fd_sweep(&law, 2, 20, 1.0, &|_| false));
    }
    // The face model's skin in MPa: E = 15 kPa, nu = 0.49.
    let skin = NeoHooke::from_young_poisson("skin", 0.015, 0.49).unwrap();
    assert_fd("skin", fd_sweep(&skin, 3, 10, 0.015, &|_| false));
}

#[test]
fn stress_free_at_identity_with_the_initial_moduli() {
    let laws: Vec<Box<dyn Hyperelastic>> = vec![
        Box::new(nh(1.5, 0.2)),
        Box::new(mr(0.4, 0.3, 0.05)),
        Box::new(mr(0.0, 0.7, 0.05)),
    ];
    for law in &laws {
        let st = law.stress_tangent(&Matrix3::identity());
        assert_eq!(st.stress.amax(), 0.0, "{law:?}");
        let m = law.initial_moduli();
        let (k, mu) = (m.bulk, m.shear);
        // Small-strain isotropic stiffness: lambda = kappa - 2 mu / 3.
        let cc = &st.tangent;
        let tol = 1e-12 * (k + mu);
        assert!((cc[(0, 0)] - (k + 4.0 * mu / 3.0)).abs() < tol, "{law:?}");
        assert!((cc[(0, 1)] - (k - 2.0 * mu / 3.0)).abs() < tol, "{law:?}");
        assert!((cc[(3, 3)] - mu).abs() < tol, "{law:?}");
        assert!((cc[(5, 5)] - mu).abs() < tol, "{law:?}");
        assert!(cc[(0, 3)].abs() < tol, "{law:?}");
    }
    assert_eq!(nh(1.5, 0.2).initial_moduli().bulk, 10.0);
    assert_eq!(mr(0.4, 0.3, 0.05).initial_moduli().shear, 2.0 * (0.4 + 0.3));
}

#[test]
fn incompressible_closed_forms_uniaxial_equibiaxial_simple_shear() {
    // On isochoric deformations the volumetric term vanishes, so the stress differences
    // are the incompressible closed forms for any D1.
    let mut worst: f64 = 0.0;
    for (c10, c01) in [(0.5, 0.0), (0.3, 0.2), (0.1, 0.4)] {
        for d1 in [0.0, 1e-3, 0.5] {
            let law = mr(c10, c01, d1);
            for k in 0..=20 {
                let l = 0.5 + 0.1 * k as f64;
                // Uniaxial: sigma = 2 (l^2 - 1/l) (C10 + C01 / l).
                let s = law.cauchy(&diag(Vector3::new(l, l.powf(-0.5), l.powf(-0.5))));
                let exact = 2.0 * (l * l - 1.0 / l) * (c10 + c01 / l);
                worst = worst.max(((s[(0, 0)] - s[(1, 1)]) - exact).abs() / exact.abs().max(1.0));
                worst = worst.max((s[(1, 1)] - s[(2, 2)]).abs());
                // Equibiaxial: sigma = 2 (l^2 - l^-4) (C10 + C01 l^2).
                let s = law.cauchy(&diag(Vector3::new(l, l, l.powi(-2))));
                let exact = 2.0 * (l * l - l.powi(-4)) * (c10 + c01 * l * l);
                worst = worst.max(((s[(0, 0)] - s[(2, 2)]) - exact).abs() / exact.abs().max(1.0));
                // Simple shear: sigma12 = 2 g (C10 + C01), sigma11 - sigma22 = g sigma12.
                let g = l - 1.5;
                let mut f = Matrix3::identity();
                f[(0, 1)] = g;
                let s = law.cauchy(&f);
                let exact = 2.0 * g * (c10 + c01);
                worst = worst.max((s[(0, 1)] - exact).abs().max((s[(1, 0)] - exact).abs()));
                worst = worst.max(((s[(0, 0)] - s[(1, 1)]) - g * exact).abs());
                worst = worst.max(s[(0, 2)].abs().max(s[(1, 2)].abs()));
            }
        }
    }
    println!("incompressible closed forms: worst error {worst:.2e}");
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn compressible_uniaxial_and_equibiaxial_against_closed_forms() {
    let mut worst: f64 = 0.0;
    let mut worst_limit: f64 = 0.0;
    for (c10, c01) in [(0.5, 0.0), (0.3, 0.2)] {
        for d1 in [0.4, 0.05, 1e-5] {
            let law = mr(c10, c01, d1);
            // Residuals cannot fall below round-off of the pressure 2 (J - 1) / D1.
            let tol = 1e-14 * (1.0 + 2.0 / d1);
            for k in 0..=12 {
                let l = 0.6 + 0.1 * k as f64;
                // Uniaxial: lateral stretch m with sigma_22 = sigma_33 = 0.
                let m = newton(
                    Vector1::new(1.0 / l.sqrt()),
                    |m| Vector1::new(mr_principal(c10, c01, d1, Vector3::new(l, m[0], m[0])).y),
                    tol,
                )[0];
                let stretch = Vector3::new(l, m, m);
                let s = law.cauchy(&diag(stretch));
                let exact = mr_principal(c10, c01, d1, stretch);
                worst = worst
                    .max(rel(&s.diagonal(), &exact, 1.0))
                    .max(s[(1, 1)].abs() / (1.0 + 2.0 / d1));
                if d1 == 1e-5 {
                    let limit = 2.0 * (l * l - 1.0 / l) * (c10 + c01 / l);
                    worst_limit = worst_limit.max((s[(0, 0)] - limit).abs() / limit.abs().max(1.0));
                }
                // Equibiaxial: out-of-plane stretch m with sigma_33 = 0.
                let m = newton(
                    Vector1::new(l.powi(-2)),
                    |m| Vector1::new(mr_principal(c10, c01, d1, Vector3::new(l, l, m[0])).z),
                    tol,
                )[0];
                let stretch = Vector3::new(l, l, m);
                let s = law.cauchy(&diag(stretch));
                let exact = mr_principal(c10, c01, d1, stretch);
                worst = worst
                    .max(rel(&s.diagonal(), &exact, 1.0))
                    .max(s[(2, 2)].abs() / (1.0 + 2.0 / d1));
                if d1 == 1e-5 {
                    let limit = 2.0 * (l * l - l.powi(-4)) * (c10 + c01 * l * l);
                    worst_limit = worst_limit.max((s[(0, 0)] - limit).abs() / limit.abs().max(1.0));
                }
            }
        }
    }
    println!("compressible closed forms: worst {worst:.2e}; D1 = 1e-5 vs incompressible {worst_limit:.2e}");
    // At D1 = 1e-5 the pressure 2 (J - 1) / D1 carries round-off of order 1e-16 * 2 / D1.
    assert!(worst < 1e-9, "{worst}");
    assert!(worst_limit < 1e-4, "{worst_limit}");
}

#[test]
fn objective_and_isotropic() {
    let laws: Vec<Box<dyn Hyperelastic>> =
        vec![Box::new(nh(1.0, 0.01)), Box::new(mr(0.3, 0.2, 0.01))];
    let mut rng = Rng(7);
    for law in &laws {
        let e = objectivity_error(law.as_ref(), 11, 20, 1.0);
        println!("{law:?}: objectivity error {e:.2e}");
        assert!(e < 1e-12, "{e}");
        // Isotropy: S(Q^T C Q) = Q^T S(C) Q.
        for _ in 0..20 {
            let f = rng.large();
            let q = rng.rotation();
            let c = f.transpose() * f;
            let s = law.stress(&(q.transpose() * c * q));
            assert!(rel(&s, &(q.transpose() * law.stress(&c) * q), 1.0) < 1e-12);
        }
    }
}

#[test]
fn d1_zero_is_incompressible() {
    let law = nh(1.0, 0.0);
    assert!(law.is_incompressible());
    assert!(!nh(1.0, 0.1).is_incompressible());
    let v = law.volumetric(1.3);
    assert_eq!((v.energy, v.first, v.second), (0.0, 0.0, 0.0));
    assert_eq!(law.initial_moduli().bulk, f64::INFINITY);
    let c = diag(Vector3::new(1.2, 0.9, 1.1)).map(|x| x * x);
    assert_eq!(law.energy(&c), law.deviatoric_energy(&c));
    assert_eq!(law.stress_tangent(&c), law.deviatoric_stress_tangent(&c));
    let v = nh(1.0, 0.5).volumetric(1.2);
    assert!((v.energy - 0.04 / 0.5).abs() < 1e-15);
    assert!((v.first - 0.4 / 0.5).abs() < 1e-15);
    assert_eq!(v.second, 4.0);
}

#[test]
fn from_young_poisson_matches_small_strain() {
    let law = NeoHooke::from_young_poisson("skin", 0.015, 0.49).unwrap();
    let m = law.initial_moduli();
    let e = 9.0 * m.bulk * m.shear / (3.0 * m.bulk + m.shear);
    let nu = (3.0 * m.bulk - 2.0 * m.shear) / (2.0 * (3.0 * m.bulk + m.shear));
    assert!((e - 0.015).abs() < 1e-15 && (nu - 0.49).abs() < 1e-12);
    assert!(NeoHooke::from_young_poisson("skin", 0.015, 0.5)
        .unwrap()
        .is_incompressible());
}

#[test]
fn law_enum_delegates() {
    let law = HyperelasticLaw::MooneyRivlin(mr(0.3, 0.2, 0.1));
    let c = diag(Vector3::new(1.3, 0.8, 1.05)).map(|x| x * x);
    assert_eq!(law.stress_tangent(&c), mr(0.3, 0.2, 0.1).stress_tangent(&c));
    assert_eq!(law.energy(&c), mr(0.3, 0.2, 0.1).energy(&c));
}

fn invalid(e: MaterialError) -> (String, &'static str) {
    match e {
        MaterialError::InvalidConstant { material, what, .. } => (material, what),
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn bad_constants_are_typed_errors() {
    let cases: Vec<(Result<(), MaterialError>, &str)> = vec![
        (NeoHooke::new("skin", 0.0, 0.1).map(|_| ()), "C10"),
        (NeoHooke::new("skin", -1.0, 0.1).map(|_| ()), "C10"),
        (NeoHooke::new("skin", f64::NAN, 0.1).map(|_| ()), "C10"),
        (NeoHooke::new("skin", f64::INFINITY, 0.1).map(|_| ()), "C10"),
        (NeoHooke::new("skin", 1.0, -0.1).map(|_| ()), "D1"),
        (NeoHooke::new("skin", 1.0, f64::NAN).map(|_| ()), "D1"),
        (
            MooneyRivlin::new("skin", 0.0, 0.0, 0.1).map(|_| ()),
            "C10 + C01",
        ),
        (MooneyRivlin::new("skin", 0.5, -0.1, 0.1).map(|_| ()), "C01"),
        (MooneyRivlin::new("skin", -0.1, 0.5, 0.1).map(|_| ()), "C10"),
        (MooneyRivlin::new("skin", 0.5, 0.1, -1.0).map(|_| ()), "D1"),
        (
            MooneyRivlin::new("skin", 0.5, f64::NAN, 0.1).map(|_| ()),
            "C01",
        ),
        (
            NeoHooke::from_young_poisson("skin", 0.015, 0.6).map(|_| ()),
            "nu",
        ),
        (
            NeoHooke::from_young_poisson("skin", -1.0, 0.3).map(|_| ()),
            "E",
        ),
    ];
    for (r, what) in cases {
        let e = r.expect_err(what);
        let msg = e.to_string();
        assert_eq!(invalid(e), ("skin".to_string(), what));
        assert!(msg.contains("skin") && msg.contains(what), "{msg}");
    }
    // C10 = 0 is fine for Mooney-Rivlin when C01 > 0.
    assert!(MooneyRivlin::new("skin", 0.0, 0.2, 0.1).is_ok());
}
