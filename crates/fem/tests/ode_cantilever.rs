//! A slender plane-strain cantilever (CPE8): its first bending period from free vibration,
//! integrated by the explicit adaptive Runge-Kutta (Tsit45) and the implicit BDF and ESDIRK
//! integrators, against the mesh's own first eigenperiod, Timoshenko beam theory and
//! Euler-Bernoulli theory with the plane-strain modulus E / (1 - nu^2):
//! `T = 2 pi / (1.875^2 sqrt(E' I / (m L^4)))`.

use maxillo_fem::element::mass::MassKind;
use maxillo_fem::element::ElementType;
use maxillo_fem::generate;
use maxillo_fem::material::{Material, Rayleigh};
use maxillo_fem::model::{ElementSection, Model};
use maxillo_fem::time::{
    integrate, Control, LinearStructure, Method, Options, SecondOrderSystem, Statistics,
};

use std::f64::consts::PI;

/// Span, depth (slenderness 12), Young's modulus, Poisson's ratio, density.
const LEN: f64 = 12.0;
const DEPTH: f64 = 1.0;
const YOUNG: f64 = 1000.0;
const POISSON: f64 = 0.3;
const RHO: f64 = 1.0;
const RTOL: f64 = 1e-6;

/// A CPE8 cantilever of `nx x ny` elements, clamped at x = 0; the (node, dof) pairs held.
fn cantilever(nx: usize, ny: usize) -> (Model, Vec<(usize, usize)>) {
    let kind = ElementType::from_abaqus("CPE8").unwrap();
    let mesh = generate::block(kind, [nx, ny, 1], [LEN, DEPTH, 0.0]);
    let mut mat = Material::isotropic("M", YOUNG, POISSON).unwrap();
    mat.density = Some(RHO);
    let sections = vec![
        ElementSection {
            material: 0,
            orientation: None,
            thickness: 1.0,
        };
        mesh.elements.len()
    ];
    let fixed: Vec<(usize, usize)> = mesh
        .nodes_where(|p| p[0] < 1e-9)
        .into_iter()
        .flat_map(|n| [(n, 0), (n, 1)])
        .collect();
    let model = Model {
        mesh,
        materials: vec![mat],
        sections,
        ..Model::default()
    };
    (model, fixed)
}

/// Euler-Bernoulli first period with `E' = E / (1 - nu^2)`, `m = rho h`, `I = h^3 / 12`.
fn euler_bernoulli_period() -> f64 {
    let ep = YOUNG / (1.0 - POISSON * POISSON);
    let omega = 1.875104f64.powi(2) * (ep * DEPTH * DEPTH / (12.0 * RHO)).sqrt() / (LEN * LEN);
    2.0 * PI / omega
}

/// Timoshenko first period (shear deformation and rotary inertia, shear coefficient 5/6)
/// from the clamped-free frequency equation (Huang 1961), in `b^2 = rho A L^4 omega^2 / (E'
/// I)`, `r^2 = I / (A L^2)`, `s^2 = E' I / (kappa G A L^2)`:
/// `2 + (b^2 (r^2 - s^2)^2 + 2) cosh(b alpha) cos(b beta)
///  - b (r^2 + s^2) / sqrt(1 - b^2 r^2 s^2) sinh(b alpha) sin(b beta) = 0`,
/// `alpha, beta = sqrt((-/+ (r^2 + s^2) + sqrt((r^2 - s^2)^2 + 4 / b^2)) / 2)`.
fn timoshenko_period() -> f64 {
    let ep = YOUNG / (1.0 - POISSON * POISSON);
    let shear = YOUNG / (2.0 * (1.0 + POISSON));
    let r2 = DEPTH * DEPTH / (12.0 * LEN * LEN);
    let s2 = ep * r2 / (5.0 / 6.0 * shear);
    let g = |b: f64| {
        let root = ((r2 - s2).powi(2) + 4.0 / (b * b)).sqrt();
        let alpha = ((-(r2 + s2) + root) / 2.0).sqrt();
        let beta = (((r2 + s2) + root) / 2.0).sqrt();
        2.0 + (b * b * (r2 - s2).powi(2) + 2.0) * (b * alpha).cosh() * (b * beta).cos()
            - b * (r2 + s2) / (1.0 - b * b * r2 * s2).sqrt() * (b * alpha).sinh() * (b * beta).sin()
    };
    // Bisection between 0.9 and 1.0 of the Euler-Bernoulli root b = 1.875^2.
    let (mut lo, mut hi) = (0.9 * 1.875104f64.powi(2), 1.875104f64.powi(2));
    assert!(g(lo).signum() != g(hi).signum(), "no root bracketed");
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if g(mid).signum() == g(lo).signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let b = 0.5 * (lo + hi);
    let omega = b * (ep * DEPTH * DEPTH / (12.0 * RHO)).sqrt() / (LEN * LEN);
    2.0 * PI / omega
}

/// Solves K x = b by conjugate gradients (K symmetric positive definite).
fn cg(s: &LinearStructure, b: &[f64]) -> Vec<f64> {
    let n = b.len();
    let bnorm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut x = vec![0.0; n];
    let mut r = b.to_vec();
    let mut p = r.clone();
    let mut rr: f64 = r.iter().map(|v| v * v).sum();
    let mut ap = vec![0.0; n];
    for _ in 0..20 * n {
        s.stiffness_mul(&p, &mut ap);
        let alpha = rr / p.iter().zip(&ap).map(|(a, b)| a * b).sum::<f64>();
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
        }
        let new: f64 = r.iter().map(|v| v * v).sum();
        if new.sqrt() < 1e-13 * bnorm {
            break;
        }
        for i in 0..n {
            p[i] = r[i] + new / rr * p[i];
        }
        rr = new;
    }
    x
}

/// The first mode shape, scaled to a tip deflection of 1 % of the span, and its period
/// from the Rayleigh quotient. Starts from the static shape under a uniform transverse
/// load and sweeps inverse iteration x <- K^-1 M x; each sweep divides the higher modes'
/// content by (omega_1 / omega_k)^2 <= 1 / 39.
fn first_mode(s: &LinearStructure, tip_eq: usize) -> (Vec<f64>, f64) {
    let n = s.dofs();
    let mut f = vec![0.0; n];
    for (eq, &g) in s.dof_map().equations.iter().enumerate() {
        if g % 2 == 1 {
            f[eq] = 1.0;
        }
    }
    let mut x = cg(s, &f);
    let mut mx = vec![0.0; n];
    for _ in 0..6 {
        s.mass_mul(&x, &mut mx);
        x = cg(s, &mx);
        let scale = 0.01 * LEN / x[tip_eq];
        x.iter_mut().for_each(|v| *v *= scale);
    }
    let mut kx = vec![0.0; n];
    s.stiffness_mul(&x, &mut kx);
    s.mass_mul(&x, &mut mx);
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
    let omega2 = dot(&x, &kx) / dot(&x, &mx);
    (x, 2.0 * PI / omega2.sqrt())
}

/// The tip history of free vibration from the first mode over 1.6 periods, and its period
/// from the interpolated zero crossings.
struct Run {
    period: f64,
    tip: Vec<f64>,
    stats: Statistics,
    seconds: f64,
}

fn free_vibration(
    s: &LinearStructure,
    u0: &[f64],
    tip_eq: usize,
    period: f64,
    method: Method,
) -> Run {
    let n = s.dofs();
    let options = Options {
        method,
        rtol: RTOL,
        atol_u: RTOL * 1e-2,
        atol_v: RTOL * 1e-2,
        output_times: (1..=400).map(|i| i as f64 * 1.3 * period / 400.0).collect(),
        ..Options::default()
    };
    let mut hist = vec![(0.0, u0[tip_eq])];
    let clock = std::time::Instant::now();
    let stats = integrate(s, u0, &vec![0.0; n], &options, |t, u, _| {
        hist.push((t, u[tip_eq]));
        Control::Continue
    })
    .unwrap();
    let seconds = clock.elapsed().as_secs_f64();
    let z: Vec<f64> = hist
        .windows(2)
        .filter(|w| w[0].1.signum() != w[1].1.signum() && w[1].1 != 0.0)
        .map(|w| w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1))
        .collect();
    assert!(
        z.len() >= 3,
        "{}: too few zero crossings {z:?}",
        method.name()
    );
    let measured = (z[z.len() - 1] - z[0]) / ((z.len() - 1) as f64 / 2.0);
    Run {
        period: measured,
        tip: hist.iter().map(|h| h.1).collect(),
        stats,
        seconds,
    }
}

#[test]
fn cantilever_first_period_matches_beam_theory() {
    let t_eb = euler_bernoulli_period();
    let t_timo = timoshenko_period();
    println!(
        "Euler-Bernoulli period {t_eb:.5}, Timoshenko {t_timo:.5} (ratio {:.5})",
        t_timo / t_eb
    );
    // Slenderness 12: shear and rotary inertia lengthen the period by about
    // lambda^2 (r / L)^2 (1 + E' / (kappa G)) / 2 = 0.45 % (0.59 % from the frequency
    // equation; a 400-element Timoshenko beam gives the same to 1e-6).
    assert!(
        t_timo / t_eb > 1.004 && t_timo / t_eb < 1.008,
        "{t_eb} {t_timo}"
    );
    // The explicit method with both masses; the implicit ones where they are cheap (BDF
    // keeps low orders on this undamped problem and needs ~3e4 steps with the consistent
    // mass, so it runs with the lumped one only).
    let cases = [
        (
            MassKind::Lumped,
            vec![Method::Tsit45, Method::Bdf, Method::Esdirk34],
        ),
        (MassKind::Consistent, vec![Method::Tsit45, Method::Esdirk34]),
    ];
    for (mass, methods) in cases {
        let (model, fixed) = cantilever(24, 2);
        let s = LinearStructure::new(&model, &fixed, mass, Rayleigh::default()).unwrap();
        let tip = model
            .mesh
            .nodes_where(|p| (p[0] - LEN).abs() < 1e-9 && (p[1] - DEPTH / 2.0).abs() < 1e-9)[0];
        let tip_eq = s
            .dof_map()
            .equations
            .iter()
            .position(|&g| g == 2 * tip + 1)
            .unwrap();
        let (u0, t_fe) = first_mode(&s, tip_eq);
        println!(
            "{mass:?} mass: FE eigenperiod {t_fe:.5} = {:.5} x Timoshenko, {:.5} x Euler-Bernoulli",
            t_fe / t_timo,
            t_fe / t_eb
        );
        // Mesh-converged (96 x 8) the continuum's period is 1.0038 x Euler-Bernoulli, 0.2 %
        // below Timoshenko's: the clamped root section cannot warp. 24 x 2 CPE8 is 0.17 %
        // stiffer than that; the lumped mass adds 0.05 %. So within 0.5 % of Timoshenko,
        // and above Euler-Bernoulli by less than the 0.6 % shear correction plus the mesh.
        assert!(
            (t_fe / t_timo - 1.0).abs() < 0.005,
            "{mass:?}: {t_fe} vs {t_timo}"
        );
        assert!(
            t_fe > t_eb && t_fe < 1.01 * t_eb,
            "{mass:?}: {t_fe} vs {t_eb}"
        );
        let runs: Vec<(Method, Run)> = methods
            .into_iter()
            .map(|m| (m, free_vibration(&s, &u0, tip_eq, t_fe, m)))
            .collect();
        let amplitude = u0[tip_eq];
        for (method, run) in &runs {
            let diff = run
                .tip
                .iter()
                .zip(&runs[0].1.tip)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            println!(
                "  {:8} period {:.5} = {:.6} x FE, {:.5} x Euler-Bernoulli; tip differs from \
                 tsit45 by {:.1e} of the amplitude; {} steps, {} rhs, {:.2} s",
                method.name(),
                run.period,
                run.period / t_fe,
                run.period / t_eb,
                diff / amplitude,
                run.stats.steps,
                run.stats.rhs_evaluations,
                run.seconds
            );
            // Local errors of 1e-6 over 1e2 to 1e4 steps leave a phase error of order 1e-5
            // (the zero crossings of a pure mode are found exactly by linear interpolation,
            // where its curvature vanishes): the discrete mode's period to 1e-4.
            assert!(
                (run.period / t_fe - 1.0).abs() < 1e-4,
                "{method:?} {mass:?}"
            );
            assert!(
                (run.period / t_eb - 1.0).abs() < 0.01,
                "{method:?} {mass:?}"
            );
            // And the integrators with each other, over the whole history.
            assert!(diff < 2e-4 * amplitude, "{method:?} {mass:?}: {diff:.3e}");
        }
    }
}
