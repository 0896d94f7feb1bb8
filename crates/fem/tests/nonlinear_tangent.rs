//! Finite-strain elements: the consistent tangent equals the central finite-difference
//! derivative of the internal force, for every element type (plain, `H`, `I`), under random
//! large deformations, with neo-Hookean, Mooney-Rivlin and St. Venant-Kirchhoff laws.

use maxillo_fem::element::nonlinear::{self, NonlinearError, StVenantKirchhoff};
use maxillo_fem::element::{shape, ElementType};
use maxillo_fem::material::hyperelastic::{Hyperelastic, MooneyRivlin, NeoHooke};
use maxillo_fem::material::isotropic_stiffness;

/// A small deterministic generator (xorshift), values in [-1, 1].
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Reference coordinates: the natural nodes, mapped by an affine map and perturbed.
fn element_coords(kind: ElementType, rng: &mut Rng) -> Vec<[f64; 3]> {
    let dim = kind.shape.dim();
    shape::node_coords(kind.shape)
        .into_iter()
        .map(|xi| {
            let mut x = [0.0; 3];
            for i in 0..dim {
                x[i] = 1.3 * xi[i] + 0.2 * xi[(i + 1) % dim] + 0.04 * rng.next();
            }
            x
        })
        .collect()
}

/// Displacements u = (A - I) X + noise with A = I + `amount` * random, so F is far from I.
fn large_displacement(
    kind: ElementType,
    coords: &[[f64; 3]],
    amount: f64,
    rng: &mut Rng,
) -> Vec<f64> {
    let dim = kind.shape.dim();
    let mut a = [[0.0; 3]; 3];
    for row in a.iter_mut().take(dim) {
        for v in row.iter_mut().take(dim) {
            *v = amount * rng.next();
        }
    }
    let mut u = Vec::new();
    for x in coords {
        for i in 0..dim {
            let mut ui = 0.0;
            for j in 0..dim {
                ui += a[i][j] * x[j];
            }
            u.push(ui + 0.03 * rng.next());
        }
    }
    u
}

fn fd_error(kind: ElementType, law: &dyn Hyperelastic, seed: u64) -> Result<f64, NonlinearError> {
    let mut rng = Rng(seed);
    let coords = element_coords(kind, &mut rng);
    let u = large_displacement(kind, &coords, 0.3, &mut rng);
    let r = nonlinear::response(kind, &coords, 1.7, law, &u, true)?;
    let k = r.tangent.expect("tangent requested");
    let n = u.len();
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    let kmax = k.amax();
    for j in 0..n {
        let mut up = u.clone();
        let mut um = u.clone();
        up[j] += h;
        um[j] -= h;
        let fp = nonlinear::response(kind, &coords, 1.7, law, &up, false)?.force;
        let fm = nonlinear::response(kind, &coords, 1.7, law, &um, false)?.force;
        for i in 0..n {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            worst = worst.max((fd - k[(i, j)]).abs() / kmax);
        }
    }
    Ok(worst)
}

#[test]
fn tangent_matches_finite_differences_for_every_element() {
    let neo = NeoHooke::new("neo", 0.4, 0.5).unwrap();
    let mr = MooneyRivlin::new("mr", 0.3, 0.1, 0.2).unwrap();
    let svk = StVenantKirchhoff::new(isotropic_stiffness(2.0, 0.3));
    let laws: [(&str, &dyn Hyperelastic); 3] =
        [("neo-Hooke", &neo), ("Mooney-Rivlin", &mr), ("SVK", &svk)];
    let mut report = Vec::new();
    for (seed, name) in ElementType::NAMES.iter().enumerate() {
        let kind = ElementType::from_abaqus(name).unwrap();
        for (li, (lname, law)) in laws.iter().enumerate() {
            let err = fd_error(kind, *law, 1234 + 17 * seed as u64 + li as u64)
                .unwrap_or_else(|e| panic!("{name} {lname}: {e}"));
            report.push(format!("{name:7} {lname:14} {err:.2e}"));
            assert!(
                err < 1e-6,
                "{name} {lname}: relative tangent error {err:.3e}"
            );
        }
    }
    println!("{}", report.join("\n"));
}

#[test]
fn small_deformation_tangent_is_the_linear_stiffness() {
    // At u = 0, St. Venant-Kirchhoff and neo-Hooke tangents equal the small-strain stiffness
    // of the same element (plain and hybrid elements alike).
    let (e, nu) = (3.0, 0.3);
    let svk = StVenantKirchhoff::new(isotropic_stiffness(e, nu));
    let neo = NeoHooke::from_young_poisson("neo", e, nu).unwrap();
    for name in [
        "C3D8", "C3D8H", "C3D20", "C3D20H", "C3D10", "CPE4", "CPE8H", "C3D8I", "CPS4",
    ] {
        let kind = ElementType::from_abaqus(name).unwrap();
        let mut rng = Rng(99);
        let coords = element_coords(kind, &mut rng);
        let u = vec![0.0; coords.len() * kind.dofs_per_node()];
        let kl = maxillo_fem::element::stiffness::stiffness(
            kind,
            &coords,
            &isotropic_stiffness(e, nu),
            1.0,
        )
        .unwrap();
        for law in [&svk as &dyn Hyperelastic, &neo] {
            let k = nonlinear::response(kind, &coords, 1.0, law, &u, true)
                .unwrap()
                .tangent
                .unwrap();
            let err = (&k - &kl).amax() / kl.amax();
            assert!(err < 1e-10, "{name}: {err:.3e}");
        }
    }
}

#[test]
fn inverted_element_is_reported() {
    let kind = ElementType::from_abaqus("C3D8").unwrap();
    let coords = shape::node_coords(kind.shape);
    // Mirror x: F = diag(-1, 1, 1).
    let mut u = Vec::new();
    for x in &coords {
        u.extend_from_slice(&[-2.0 * x[0], 0.0, 0.0]);
    }
    let neo = NeoHooke::new("neo", 1.0, 0.1).unwrap();
    let err = nonlinear::response(kind, &coords, 1.0, &neo, &u, true).unwrap_err();
    assert!(matches!(err, NonlinearError::Inverted { .. }), "{err}");
}
