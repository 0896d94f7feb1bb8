//! Large deformation of the atlas (`NLGEOM`, [`Atlas::finite_strain_model`]): the
//! total-Lagrangian solve tends to the linear one as the force goes to zero, and at the
//! paper's 1 N (strains up to about 6 % in the zygomaticus major) agrees with it to a few
//! per cent. At ten times the force the tissue tethered to the bone turns toward the pull
//! and carries it in tension: the corner moves markedly less than the linear answer, and
//! more laterally, along the face rather than into it. Every increment converges
//! quadratically.

use maxillo_face::atlas::{Atlas, AtlasParams};
use maxillo_fem::model::Procedure;
use maxillo_fem::solve::linear::{solve_static, Options};
use maxillo_fem::solve::newton::{solve_static_nonlinear, NonlinearSolution, StepStart, System};

const MUSCLE: &str = "ZYGOMATICUS_MAJOR_L";

fn corner(atlas: &Atlas, u: &[f64]) -> [f64; 3] {
    let a = atlas.landmarks["Ch_L"];
    [u[3 * a], u[3 * a + 1], u[3 * a + 2]]
}

fn linear(atlas: &Atlas, force: f64) -> [f64; 3] {
    let step = atlas.muscle_step("zm", &[(MUSCLE, force)]).unwrap();
    let sol = solve_static(&atlas.model, &step, &Options::default()).unwrap();
    corner(atlas, &sol.u)
}

fn nonlinear(atlas: &Atlas, force: f64, increments: usize) -> ([f64; 3], NonlinearSolution) {
    let step = atlas
        .muscle_step_nlgeom("zm", &[(MUSCLE, force)], increments)
        .unwrap();
    let Procedure::Static(inc) = step.procedure else {
        panic!("static step expected");
    };
    let model = atlas.finite_strain_model().unwrap();
    let mut sys = System::new(&model, &step, true, &Options::default()).unwrap();
    let sol = solve_static_nonlinear(&mut sys, &step, &inc, &StepStart::default(), &mut |_, _| {})
        .unwrap();
    (corner(atlas, &sol.u), sol)
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    norm([a[0] - b[0], a[1] - b[1], a[2] - b[2]])
}

fn report(force: f64, lin: [f64; 3], nl: [f64; 3], sol: &NonlinearSolution) {
    let its: Vec<usize> = sol.increments.iter().map(|r| r.iterations).collect();
    println!(
        "{force} N: linear u(Ch_L) = {lin:?} ({:.4} mm), nonlinear {nl:?} ({:.4} mm), ratio {:.4}, difference {:.2}%; {} increments, iterations {its:?}",
        norm(lin),
        norm(nl),
        norm(nl) / norm(lin),
        100.0 * distance(lin, nl) / norm(lin),
        sol.increments.len(),
    );
}

#[test]
fn small_force_agrees_with_the_linear_solution() {
    let atlas = Atlas::generate(&AtlasParams::default()).unwrap();
    // the relative difference is first order in the force
    for f in [0.01, 0.1] {
        let lin = linear(&atlas, f);
        let (nl, sol) = nonlinear(&atlas, f, 1);
        report(f, lin, nl, &sol);
        let rel = distance(lin, nl) / norm(lin);
        assert!(rel < 0.05 * f, "{f} N: {rel}");
    }
    let lin = linear(&atlas, 1.0);
    let (nl, sol) = nonlinear(&atlas, 1.0, 2);
    report(1.0, lin, nl, &sol);
    assert!(distance(lin, nl) < 0.05 * norm(lin));
    assert!(sol.increments.iter().all(|r| r.cutbacks == 0));
}

#[test]
fn large_force_stiffens_and_converges() {
    let atlas = Atlas::generate(&AtlasParams::default()).unwrap();
    let force = 10.0;
    let lin = linear(&atlas, force);
    let (nl, sol) = nonlinear(&atlas, force, 10);
    report(force, lin, nl, &sol);
    assert!(
        norm(nl) < 0.9 * norm(lin),
        "the tissue carries the pull in tension"
    );
    assert!(
        nl[0] > 2.0 * lin[0],
        "the corner follows the face laterally"
    );
    assert!(nl[2] > 0.0, "and up");
    for r in &sol.increments {
        assert!(
            r.iterations <= 8,
            "increment {}: {} iterations",
            r.number,
            r.iterations
        );
        // quadratic convergence: the last residual is far below the one before
        let n = r.residuals.len();
        if n >= 2 {
            assert!(
                r.residuals[n - 1] < 0.1 * r.residuals[n - 2],
                "{:?}",
                r.residuals
            );
        }
    }
}
