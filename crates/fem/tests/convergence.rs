//! Manufactured solutions: fitted convergence rates of the L2 error and the energy
//! (H1-seminorm) error under uniform refinement, linear and quadratic elements, 2D and 3D,
//! and locking-free convergence of the hybrid (H) elements at nu = 0.4999.
//!
//! The exact field is a sum of products of sines; the body force is -div sigma(u), computed
//! in closed form; the exact displacement is prescribed on the whole boundary.

mod common;

use common::*;
use maxillo_fem::assembly::{self, DofMap};
use maxillo_fem::element::shape;
use maxillo_fem::element::stiffness::{self as el, StrainOperator};
use maxillo_fem::generate;
use maxillo_fem::material::LinearElastic;
use maxillo_fem::quadrature;
use maxillo_fem::solve::linear::{analyse, Options};

const W: f64 = 1.3;

/// One term A * prod_k sin(W x_k + phase_k) of displacement component `comp`.
#[derive(Clone, Copy)]
struct Term {
    comp: usize,
    a: f64,
    phase: [f64; 3],
}

struct Field {
    dim: usize,
    terms: Vec<Term>,
}

impl Field {
    fn factors(&self, t: &Term, x: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let mut s = [1.0; 3];
        let mut c = [0.0; 3];
        for k in 0..self.dim {
            s[k] = (W * x[k] + t.phase[k]).sin();
            c[k] = W * (W * x[k] + t.phase[k]).cos();
        }
        (s, c)
    }
    fn u(&self, x: [f64; 3]) -> [f64; 3] {
        let mut u = [0.0; 3];
        for t in &self.terms {
            let (s, _) = self.factors(t, x);
            u[t.comp] += t.a * s[0] * s[1] * s[2];
        }
        u
    }
    fn grad(&self, x: [f64; 3]) -> [[f64; 3]; 3] {
        let mut g = [[0.0; 3]; 3];
        for t in &self.terms {
            let (s, c) = self.factors(t, x);
            for j in 0..self.dim {
                let mut v = t.a * c[j];
                for k in 0..3 {
                    if k != j {
                        v *= s[k];
                    }
                }
                g[t.comp][j] += v;
            }
        }
        g
    }
    /// Second derivatives d2 u_i / dx_j dx_l.
    fn hess(&self, x: [f64; 3]) -> [[[f64; 3]; 3]; 3] {
        let mut h = [[[0.0; 3]; 3]; 3];
        for t in &self.terms {
            let (s, c) = self.factors(t, x);
            for j in 0..self.dim {
                for l in 0..self.dim {
                    let mut v = t.a;
                    for k in 0..3 {
                        v *= if k == j && k == l {
                            -W * W * s[k]
                        } else if k == j || k == l {
                            c[k]
                        } else {
                            s[k]
                        };
                    }
                    h[t.comp][j][l] += v;
                }
            }
        }
        h
    }
    /// b = -(mu lap u + (lambda + mu) grad div u).
    fn body_force(&self, x: [f64; 3], lambda: f64, mu: f64) -> [f64; 3] {
        let h = self.hess(x);
        let mut b = [0.0; 3];
        for i in 0..self.dim {
            let lap: f64 = (0..self.dim).map(|j| h[i][j][j]).sum();
            let graddiv: f64 = (0..self.dim).map(|j| h[j][j][i]).sum();
            b[i] = -(mu * lap + (lambda + mu) * graddiv);
        }
        b
    }
}

fn general_field(dim: usize) -> Field {
    let p = |a: f64, b: f64, c: f64| [a, b, c];
    Field {
        dim,
        terms: vec![
            Term {
                comp: 0,
                a: 0.01,
                phase: p(0.3, 0.9, 0.2),
            },
            Term {
                comp: 1,
                a: -0.008,
                phase: p(1.1, 0.4, 0.7),
            },
            Term {
                comp: 2,
                a: 0.006,
                phase: p(0.5, 1.3, 0.1),
            },
        ]
        .into_iter()
        .filter(|t| t.comp < dim)
        .collect(),
    }
}

/// A divergence-free field (curl of a vector potential).
fn solenoidal_field(dim: usize) -> Field {
    let h = std::f64::consts::FRAC_PI_2;
    let a = 0.01 / W;
    let mut terms = vec![
        Term {
            comp: 0,
            a,
            phase: [0.3, 0.9 + h, 0.2],
        },
        Term {
            comp: 1,
            a: -a,
            phase: [0.3 + h, 0.9, 0.2],
        },
    ];
    if dim == 3 {
        terms.push(Term {
            comp: 1,
            a,
            phase: [0.6, 0.1, 0.8 + h],
        });
        terms.push(Term {
            comp: 2,
            a: -a,
            phase: [0.6, 0.1 + h, 0.8],
        });
    }
    Field { dim, terms }
}

/// Solves on an n-cell unit block and returns (L2 error, H1-seminorm error).
fn errors(name: &str, n: usize, poisson: f64, field: &Field) -> (f64, f64) {
    let kind = kind(name);
    let dim = kind.shape.dim();
    let young = 1.0;
    let mut lambda = young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
    let mu = young / (2.0 * (1.0 + poisson));
    if name.starts_with("CPS") {
        // Plane stress: the in-plane equations have lambda* = 2 lambda mu / (lambda + 2 mu).
        lambda = 2.0 * lambda * mu / (lambda + 2.0 * mu);
    }
    let mesh = generate::block(kind, [n, n, n], [1.0; 3]);
    let model = model_with(mesh, LinearElastic::Isotropic { young, poisson }, None);
    let d = LinearElastic::Isotropic { young, poisson }.stiffness();
    let mut prescribed = Vec::new();
    for (i, p) in model.mesh.coords.iter().enumerate() {
        if on_boundary(*p, dim) {
            let u = field.u(*p);
            for k in 0..dim {
                prescribed.push((i, k, u[k]));
            }
        }
    }
    let mut dofs = DofMap::new(&model.mesh, dim, &prescribed);
    let (mut solver, _, _, _) = analyse(&model, &mut dofs, &Options::default()).unwrap();
    let pattern = solver.pattern().clone();
    let mut values = vec![0.0; pattern.nnz()];
    let mut rhs = vec![0.0; dofs.num_equations()];
    assembly::assemble(&model.mesh, &dofs, &pattern, &mut values, &mut rhs, |e| {
        let c = model.mesh.element_coords(e);
        let k = el::stiffness(kind, &c, &d, 1.0)?;
        let f = el::body_load_with(kind, &c, 1.0, |x| field.body_force(x, lambda, mu))?;
        Ok::<_, el::ElementError>((k, Some(f)))
    })
    .unwrap();
    solver.factor(&values).unwrap();
    solver.solve_in_place(&mut rhs);
    let u = dofs.expand(&rhs);

    let rule = match kind.shape.dim() {
        2 if matches!(
            kind.shape,
            maxillo_fem::element::Shape::Tri3 | maxillo_fem::element::Shape::Tri6
        ) =>
        {
            quadrature::triangle(7)
        }
        2 => quadrature::gauss_box(4, 2),
        _ => match kind.shape {
            maxillo_fem::element::Shape::Tet4 | maxillo_fem::element::Shape::Tet10 => {
                quadrature::tetrahedron(15)
            }
            _ => quadrature::gauss_box(4, 3),
        },
    };
    let (mut l2, mut h1) = (0.0, 0.0);
    for e in 0..model.mesh.elements.len() {
        let c = model.mesh.element_coords(e);
        let ue: Vec<f64> = dofs
            .element_dofs(&model.mesh.elements[e].nodes)
            .iter()
            .map(|&g| u[g])
            .collect();
        let op = StrainOperator::new(kind, &c, 1.0).unwrap();
        for q in &rule {
            let (_, _, pg) = op.at(q.xi, q.weight).unwrap();
            let n = shape::values(kind.shape, q.xi);
            let exact = field.u(pg.x);
            let grad = field.grad(pg.x);
            for i in 0..dim {
                let uh: f64 = (0..n.len()).map(|a| n[a] * ue[a * dim + i]).sum();
                l2 += (uh - exact[i]).powi(2) * pg.dv;
                for j in 0..dim {
                    let gh: f64 = (0..n.len()).map(|a| pg.dndx[a][j] * ue[a * dim + i]).sum();
                    h1 += (gh - grad[i][j]).powi(2) * pg.dv;
                }
            }
        }
    }
    (l2.sqrt(), h1.sqrt())
}

/// Observed rates between the two finest of meshes with n, 2n, 4n cells:
/// log2(e(2n) / e(4n)).
fn rates(name: &str, n0: usize, poisson: f64, field: &Field) -> (f64, f64, Vec<(f64, f64)>) {
    let errs: Vec<(f64, f64)> = [n0, 2 * n0, 4 * n0]
        .iter()
        .map(|&n| errors(name, n, poisson, field))
        .collect();
    let rate = |a: f64, b: f64| (a / b).log2();
    (rate(errs[1].0, errs[2].0), rate(errs[1].1, errs[2].1), errs)
}

/// Checks the observed rates against theory: within 0.1 of `order` (energy) and
/// `order + 1` (L2); with `at_least`, only that they are no lower than 0.1 below.
fn check(name: &str, n0: usize, poisson: f64, solenoidal: bool, order: f64) -> Vec<(f64, f64)> {
    check_rates(name, n0, poisson, solenoidal, order, false)
}

fn check_rates(
    name: &str,
    n0: usize,
    poisson: f64,
    solenoidal: bool,
    order: f64,
    at_least: bool,
) -> Vec<(f64, f64)> {
    let dim = kind(name).shape.dim();
    let field = if solenoidal {
        solenoidal_field(dim)
    } else {
        general_field(dim)
    };
    let (rl2, rh1, errs) = rates(name, n0, poisson, &field);
    println!("{name} nu={poisson}: L2 rate {rl2:.3}, energy rate {rh1:.3}, errors {errs:?}");
    let ok = |r: f64, t: f64| {
        if at_least {
            r > t - 0.1
        } else {
            (r - t).abs() < 0.1
        }
    };
    assert!(
        ok(rl2, order + 1.0),
        "{name} nu={poisson}: L2 rate {rl2:.3}, expected {}",
        order + 1.0
    );
    assert!(
        ok(rh1, order),
        "{name} nu={poisson}: energy rate {rh1:.3}, expected {order}"
    );
    errs
}

#[test]
fn plane_linear_elements_converge_at_rates_2_and_1() {
    for name in ["CPE3", "CPE4", "CPE4I", "CPS4"] {
        check(name, 8, 0.3, false, 1.0);
    }
}

#[test]
fn plane_quadratic_elements_converge_at_rates_3_and_2() {
    for name in ["CPE6", "CPE8", "CPS8"] {
        check(name, 4, 0.3, false, 2.0);
    }
}

#[test]
fn solid_linear_elements_converge_at_rates_2_and_1() {
    for name in ["C3D8", "C3D8I", "C3D6", "C3D4"] {
        check(name, 4, 0.3, false, 1.0);
    }
}

#[test]
fn solid_quadratic_elements_converge_at_rates_3_and_2() {
    for name in ["C3D20", "C3D15", "C3D10"] {
        check(name, 3, 0.3, false, 2.0);
    }
}

/// At nu = 0.4999 the hybrid elements keep their rates and their accuracy: the error is
/// within a small factor of the compressible one. (The plain element's error is printed
/// for comparison; locking itself is asserted on Cook's membrane.) C3D10H pairs quadratic
/// displacements with a constant pressure (the stable P2-P0 pair), which is first order in
/// the energy norm by theory; it is checked for at least that.
#[test]
fn hybrid_elements_do_not_lock_at_nu_04999() {
    for (name, plain, n0, order) in [
        ("CPE4H", "CPE4", 8, 1.0),
        ("CPE8H", "CPE8", 4, 2.0),
        ("C3D8H", "C3D8", 4, 1.0),
        ("C3D20H", "C3D20", 3, 2.0),
    ] {
        let nearly = check(name, n0, 0.4999, true, order);
        let dim = kind(name).shape.dim();
        let compressible = errors(name, 4 * n0, 0.3, &solenoidal_field(dim));
        assert!(
            nearly[2].1 < 3.0 * compressible.1,
            "{name}: energy error {} at nu=0.4999 vs {} at 0.3",
            nearly[2].1,
            compressible.1
        );
        if order == 1.0 {
            let locked = errors(plain, 4 * n0, 0.4999, &solenoidal_field(dim));
            println!(
                "{plain} at nu=0.4999: energy error {:.3e} vs {name} {:.3e}",
                locked.1, nearly[2].1
            );
        }
    }
    let nearly = check_rates("C3D10H", 3, 0.4999, true, 1.0, true);
    let compressible = errors("C3D10H", 12, 0.3, &solenoidal_field(3));
    let plain = errors("C3D10", 12, 0.4999, &solenoidal_field(3));
    println!(
        "C3D10H energy error {:.3e} at nu=0.4999, {:.3e} at 0.3; C3D10 at 0.4999: {:.3e}",
        nearly[2].1, compressible.1, plain.1
    );
    assert!(nearly[2].1 < 5.0 * compressible.1);
}
