//! The mixed-precision static solve (single-precision factor, double-precision residuals
//! element by element) against the double-precision one, on a well-conditioned block and on
//! one too ill-conditioned for single precision (which falls back to double).

mod common;

use common::*;
use maxillo_fem::generate;
use maxillo_fem::material::LinearElastic;
use maxillo_fem::model::{FacePressure, Prescribed};
use maxillo_fem::solve::linear::{solve_static, Options, PrecisionChoice, StaticSolution};

/// A C3D8 block, bottom clamped, pressure on top, sides of length 1, 10 x 10 x n cells
/// stretched to height `height`.
fn solve_block(poisson: f64, height: f64, precision: PrecisionChoice) -> StaticSolution {
    let n = 10;
    let mut mesh = generate::block(kind("C3D8"), [n, n, n], [1.0, 1.0, 1.0]);
    // A curved, non-uniform mesh so that nothing is symmetric by accident.
    generate::map_coords(&mut mesh, |p| {
        [
            p[0] + 0.1 * p[2] * p[1],
            p[1] + 0.05 * (3.0 * p[0]).sin(),
            height * p[2] * (1.0 + 0.2 * p[0]),
        ]
    });
    let mut model = model_with(
        mesh,
        LinearElastic::Isotropic {
            young: 1000.0,
            poisson,
        },
        None,
    );
    let bottom = model.mesh.nodes_where(|p| p[2].abs() < 1e-12);
    for &nd in &bottom {
        for dof in 0..3 {
            model.steps[0].prescribed.push(Prescribed {
                node: nd,
                dof,
                value: 0.0,
            });
        }
    }
    for (e, el) in model.mesh.elements.iter().enumerate() {
        let top = |a: usize| model.mesh.coords[a][2] >= height * 0.999;
        if el.nodes[4..8].iter().all(|&a| top(a)) {
            model.steps[0].pressures.push(FacePressure {
                element: e,
                face: 1,
                magnitude: 1.0 + 0.5 * e as f64 / model.mesh.elements.len() as f64,
            });
        }
    }
    let options = Options {
        precision,
        ..Options::default()
    };
    solve_static(&model, &model.steps[0], &options).unwrap()
}

fn max_difference(a: &StaticSolution, b: &StaticSolution) -> (f64, f64) {
    let umax = b.u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let du =
        a.u.iter()
            .zip(&b.u)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    let rmax = b.reactions.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let dr = a
        .reactions
        .iter()
        .zip(&b.reactions)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    (du / umax, dr / rmax)
}

#[test]
fn mixed_precision_matches_double_precision() {
    let double = solve_block(0.3, 1.0, PrecisionChoice::Double);
    let mixed = solve_block(0.3, 1.0, PrecisionChoice::Mixed);
    assert!(mixed.stats.precision.starts_with("mixed"));
    assert!(mixed.stats.refinements >= 2);
    let (du, dr) = max_difference(&mixed, &double);
    println!(
        "{} equations: {} refinements, displacement difference {du:.2e}, reactions {dr:.2e} (of the largest)",
        mixed.stats.equations, mixed.stats.refinements
    );
    assert!(du < 1e-12 && dr < 1e-10, "{du} {dr}");
}

#[test]
fn too_ill_conditioned_for_single_precision_falls_back_to_double() {
    // A tall, nearly incompressible block: a condition number beyond what single-precision
    // refinement can recover, but not beyond double precision.
    let double = solve_block(0.49999, 40.0, PrecisionChoice::Double);
    let again = solve_block(0.49999, 40.0, PrecisionChoice::Double);
    let mixed = solve_block(0.49999, 40.0, PrecisionChoice::Mixed);
    let (scatter, _) = max_difference(&again, &double);
    let (du, _) = max_difference(&mixed, &double);
    println!(
        "precision used: {}, {} refinements, displacement difference {du:.2e} (two double-precision solves: {scatter:.2e}, the conditioning's share)",
        mixed.stats.precision, mixed.stats.refinements
    );
    assert_eq!(mixed.stats.precision, "double");
    // Parallel factorizations round differently from run to run; at this conditioning
    // that is ~1e-6 of the answer.
    assert!(du < 1e-5, "{du}");
}
