//! The centre stress a hybrid element reports is the stress it works with: its isochoric
//! part plus the element's own condensed pressure, not the law's pressure at the centre's J.

use maxillo_fem::element::nonlinear::{centre_strain_stress, hybrid_centre_pressure};
use maxillo_fem::element::ElementType;
use maxillo_fem::material::hyperelastic::{Hyperelastic, NeoHooke};

fn law() -> NeoHooke {
    // mu = 1, K = 50: nearly incompressible but with visible volume change.
    NeoHooke::new("TISSUE", 0.5, 2.0 / 50.0).unwrap()
}

/// Reference nodes of a unit cube (C3D8 order), slightly distorted.
fn hex8() -> Vec<[f64; 3]> {
    vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.1, 1.0, 0.0],
        [0.0, 0.9, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.1, 1.0],
        [1.0, 1.0, 1.1],
        [0.0, 1.0, 1.0],
    ]
}

/// Nodal dofs of the displacement `f(x)` at the nodes.
fn dofs(coords: &[[f64; 3]], f: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<f64> {
    coords.iter().flat_map(|&x| f(x)).collect()
}

fn hydrostatic(s: &[f64; 6]) -> f64 {
    (s[0] + s[1] + s[2]) / 3.0
}

#[test]
fn uniform_pressure_gives_the_law_pressure() {
    // Homogeneous compression by 3% in every direction: a uniform pressure state.
    let kind = ElementType::from_abaqus("C3D8H").unwrap();
    let x = hex8();
    let u = dofs(&x, |p| p.map(|c| -0.03 * c));
    let (_, s) = centre_strain_stress(kind, &x, &law(), &u).unwrap();
    let j = 0.97f64.powi(3);
    let expected = law().volumetric(j).first;
    let p = hybrid_centre_pressure(kind, &x, &law(), &u)
        .unwrap()
        .unwrap();
    assert!(
        (p - expected).abs() < 1e-12 * expected.abs(),
        "{p} vs {expected}"
    );
    assert!(
        (hydrostatic(&s) - p).abs() < 1e-12 * p.abs(),
        "{s:?} vs {p}"
    );
    assert!(s[3].abs() + s[4].abs() + s[5].abs() < 1e-12 * p.abs());
}

#[test]
fn non_uniform_dilatation_reports_the_element_pressure() {
    // Bending plus a volume change varying across the element: the law's pressure at the
    // centre's J differs from the element's condensed pressure, and the report must follow
    // the element.
    for name in ["C3D8H", "C3D6H", "C3D10H"] {
        let kind = ElementType::from_abaqus(name).unwrap();
        let x: Vec<[f64; 3]> = match name {
            "C3D8H" => hex8(),
            "C3D6H" => vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0, 0.1, 1.0],
                [0.0, 1.0, 1.1],
            ],
            _ => {
                let v = [
                    [0.0, 0.0, 0.0],
                    [1.0, 0.0, 0.0],
                    [0.0, 1.0, 0.0],
                    [0.0, 0.0, 1.0],
                ];
                let mid = |a: usize, b: usize| [0, 1, 2].map(|k| 0.5 * (v[a][k] + v[b][k]));
                vec![
                    v[0],
                    v[1],
                    v[2],
                    v[3],
                    mid(0, 1),
                    mid(1, 2),
                    mid(0, 2),
                    mid(0, 3),
                    mid(1, 3),
                    mid(2, 3),
                ]
            }
        };
        let u = dofs(&x, |p| {
            [
                0.08 * p[0] * p[0] + 0.05 * p[2] * p[0],
                -0.04 * p[1] * p[1],
                0.06 * p[0] * p[1],
            ]
        });
        let (_, s) = centre_strain_stress(kind, &x, &law(), &u).unwrap();
        let p = hybrid_centre_pressure(kind, &x, &law(), &u)
            .unwrap()
            .unwrap();
        assert!(
            (hydrostatic(&s) - p).abs() < 1e-10 * p.abs().max(1e-6),
            "{name}: centre hydrostatic stress {} vs the element's pressure {p}",
            hydrostatic(&s)
        );
        // The law's pressure at the centre's J is not what the element uses.
        let plain = ElementType::from_abaqus(&name[..name.len() - 1]).unwrap();
        let (_, s_plain) = centre_strain_stress(plain, &x, &law(), &u).unwrap();
        println!(
            "{name}: element pressure {p:.6e}, law pressure at the centre {:.6e}",
            hydrostatic(&s_plain)
        );
        // (C3D6H's two points lie on the centre's line: its mean dilatation is the centre's.)
        if name != "C3D6H" {
            assert!(
                (hydrostatic(&s_plain) - p).abs() > 1e-4 * p.abs(),
                "{name}: the test field must tell the two apart"
            );
        }
    }
}
