//! Conjugate gradients preconditioned by smoothed-aggregation multigrid against the direct
//! solver: the residual reached, agreement of the displacements, meshes that are rotated,
//! stretched and graded, a 1000:1 stiffness jump, iteration counts that do not grow with
//! the mesh, and what the automatic choice does as the material nears incompressibility.

use maxillo_fem::element::ElementType;
use maxillo_fem::generate;
use maxillo_fem::material::Material;
use maxillo_fem::mesh::Mesh;
use maxillo_fem::model::{Controls, Incrementation, Procedure};
use maxillo_fem::model::{ElementSection, FacePressure, Model, Prescribed, Step};
use maxillo_fem::solve::linear::{solve_static, Options, SolverChoice, StaticSolution};
use maxillo_fem::solve::newton::{self, NonlinearSolution, SolveLog, StepStart, System};
use maxillo_fem::solve::SolveError;

/// A block of `kind` on [0,1]^3, `n` cells a side, through `map`; the nodes that started
/// at z = 0 clamped, a pressure on the faces that started at z = 1.
fn block(
    kind: &str,
    n: usize,
    materials: Vec<Material>,
    map: impl Fn([f64; 3]) -> [f64; 3],
) -> Model {
    let kind = ElementType::from_abaqus(kind).unwrap();
    let mut mesh: Mesh = generate::block(kind, [n, n, n], [1.0, 1.0, 1.0]);
    let mut step = Step::new_static("LOAD");
    for i in mesh.nodes_where(|p| p[2].abs() < 1e-9) {
        for dof in 0..3 {
            step.prescribed.push(Prescribed {
                node: i,
                dof,
                value: 0.0,
            });
        }
    }
    for (e, f) in mesh.faces_where(|p| (p[2] - 1.0).abs() < 1e-9) {
        step.pressures.push(FacePressure {
            element: e,
            face: f,
            magnitude: 1.0,
        });
    }
    // Two materials: the first for elements with centroid x < 0.5, the last beyond.
    let sections = (0..mesh.elements.len())
        .map(|e| {
            let c = mesh.elements[e]
                .nodes
                .iter()
                .map(|&a| mesh.coords[a][0])
                .sum::<f64>()
                / mesh.elements[e].nodes.len() as f64;
            ElementSection {
                material: if c < 0.5 { 0 } else { materials.len() - 1 },
                orientation: None,
                thickness: 1.0,
            }
        })
        .collect();
    generate::map_coords(&mut mesh, map);
    Model {
        mesh,
        materials,
        sections,
        steps: vec![step],
        ..Default::default()
    }
}

fn steel(nu: f64) -> Vec<Material> {
    vec![Material::isotropic("M", 1000.0, nu).unwrap()]
}

fn solve(model: &Model, solver: SolverChoice) -> Result<StaticSolution, SolveError> {
    let options = Options {
        solver,
        ..Options::default()
    };
    solve_static(model, &model.steps[0], &options)
}

/// Largest difference between the two answers over their largest displacement.
fn disagreement(a: &[f64], b: &[f64]) -> f64 {
    let umax = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
    diff / umax
}

fn check_against_direct(model: &Model) -> usize {
    let direct = solve(model, SolverChoice::Direct).unwrap();
    let cg = solve(model, SolverChoice::Cg).unwrap();
    assert_eq!(cg.stats.solver, "cg");
    assert!(cg.stats.residual <= 1e-10, "residual {}", cg.stats.residual);
    let d = disagreement(&direct.u, &cg.u);
    assert!(
        d < 1e-8,
        "CG differs from the direct solve by {d:e} of the largest displacement"
    );
    cg.stats.iterations
}

#[test]
fn cg_reaches_the_residual_and_agrees_with_the_direct_solve() {
    for (kind, n) in [("C3D8", 12), ("C3D8H", 10), ("C3D6", 8), ("C3D4", 8)] {
        let model = block(kind, n, steel(0.3), |p| p);
        let iterations = check_against_direct(&model);
        assert!(iterations < 60, "{kind}: {iterations} iterations");
    }
}

#[test]
fn rotated_stretched_graded_mesh() {
    // Graded towards x = 0 (cells 15:1), stretched 8:1:0.3, rotated about (1, 2, 3).
    let axis = [1.0, 2.0, 3.0_f64];
    let len = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let k = [axis[0] / len, axis[1] / len, axis[2] / len];
    let (s, c) = 0.7_f64.sin_cos();
    let map = move |p: [f64; 3]| {
        let q = [8.0 * p[0].powf(1.8), p[1], 0.3 * p[2]];
        // Rodrigues: q c + (k x q) s + k (k.q)(1 - c).
        let kq = k[0] * q[0] + k[1] * q[1] + k[2] * q[2];
        let cross = [
            k[1] * q[2] - k[2] * q[1],
            k[2] * q[0] - k[0] * q[2],
            k[0] * q[1] - k[1] * q[0],
        ];
        [0, 1, 2].map(|i| q[i] * c + cross[i] * s + k[i] * kq * (1.0 - c) + 100.0)
    };
    let model = block("C3D8", 12, steel(0.3), map);
    let iterations = check_against_direct(&model);
    assert!(iterations < 150, "{iterations} iterations");
}

#[test]
fn two_materials_with_a_1000_to_1_stiffness_jump() {
    let materials = vec![
        Material::isotropic("SOFT", 1.0, 0.3).unwrap(),
        Material::isotropic("HARD", 1000.0, 0.3).unwrap(),
    ];
    let model = block("C3D8", 12, materials, |p| p);
    let iterations = check_against_direct(&model);
    assert!(iterations < 60, "{iterations} iterations");
}

#[test]
fn iteration_counts_stay_flat_under_refinement() {
    let counts: Vec<usize> = [10, 16, 24]
        .iter()
        .map(|&n| {
            let model = block("C3D8", n, steel(0.3), |p| p);
            let cg = solve(&model, SolverChoice::Cg).unwrap();
            assert!(cg.stats.residual <= 1e-10);
            cg.stats.iterations
        })
        .collect();
    eprintln!("iterations at N = 10, 16, 24: {counts:?}");
    let (lo, hi) = (counts.iter().min().unwrap(), counts.iter().max().unwrap());
    assert!(
        *hi as f64 <= 1.3 * *lo as f64,
        "iterations grow with the mesh: {counts:?}"
    );
}

/// Nearly incompressible hybrid elements: conjugate gradients converge, with more
/// iterations as nu nears 0.5; the automatic choice leaves hybrid models to the direct
/// solver.
#[test]
fn iterations_grow_towards_incompressibility_and_auto_leaves_hybrid_elements_direct() {
    let mut counts = Vec::new();
    for nu in [0.3, 0.49, 0.499, 0.4999] {
        let model = block("C3D8H", 10, steel(nu), |p| p);
        let cg = solve(&model, SolverChoice::Cg).unwrap();
        let direct = solve(&model, SolverChoice::Direct).unwrap();
        assert!(cg.stats.residual <= 1e-10, "nu = {nu}");
        assert!(disagreement(&direct.u, &cg.u) < 1e-8, "nu = {nu}");
        counts.push(cg.stats.iterations);
        let auto = solve_static(
            &model,
            &model.steps[0],
            &Options {
                iterative_equations: 0,
                ..Options::default()
            },
        )
        .unwrap();
        assert_eq!(auto.stats.solver, "direct");
        assert!(auto.stats.note.is_empty());
    }
    eprintln!("C3D8H iterations at nu = 0.3, 0.49, 0.499, 0.4999: {counts:?}");
    assert!(counts.windows(2).all(|w| w[0] < w[1]), "{counts:?}");
}

/// Displacement elements at nu = 0.4999 lock, and conjugate gradients stall on them: the
/// automatic choice falls back to the direct solver and says so.
#[test]
fn auto_falls_back_to_direct_when_cg_stalls() {
    let model = block("C3D8", 10, steel(0.4999), |p| p);
    let options = Options {
        iterative_equations: 0,
        // Past the automatic Poisson limit: tried only because the limit is lifted.
        iterative_poisson: 0.5,
        ..Options::default()
    };
    let auto = solve_static(&model, &model.steps[0], &options).unwrap();
    eprintln!("{}", auto.stats.note);
    assert_eq!(auto.stats.solver, "direct");
    assert!(
        auto.stats.note.contains("conjugate gradients"),
        "{}",
        auto.stats.note
    );
    let direct = solve(&model, SolverChoice::Direct).unwrap();
    assert!(disagreement(&direct.u, &auto.u) < 1e-12);
}

fn nonlinear(model: &Model, solver: SolverChoice) -> NonlinearSolution {
    nonlinear_logged(model, solver, true, 40.0).0
}

/// The finite-strain solve, with or without warm starts, under `pressure`; with the log of
/// the iterative solves.
fn nonlinear_logged(
    model: &Model,
    solver: SolverChoice,
    warm: bool,
    pressure: f64,
) -> (NonlinearSolution, Vec<SolveLog>) {
    let mut step = model.steps[0].clone();
    step.nlgeom = true;
    step.procedure = Procedure::Static(Incrementation {
        initial: 0.25,
        maximum: 0.25,
        minimum: 1e-3,
        ..Incrementation::default()
    });
    step.controls = Controls {
        residual: 1e-9,
        correction: 1e-8,
        ..Controls::default()
    };
    for p in &mut step.pressures {
        p.magnitude = pressure;
    }
    let Procedure::Static(inc) = step.procedure else {
        unreachable!("a static step")
    };
    let options = Options {
        solver,
        ..Options::default()
    };
    let mut sys = System::new(model, &step, true, &options).unwrap();
    sys.set_warm_start(warm);
    let s = newton::solve_static_nonlinear(
        &mut sys,
        &step,
        &inc,
        &StepStart::default(),
        &mut |_, _| {},
    )
    .unwrap();
    (s, sys.iterative_log().to_vec())
}

/// Finite strain (4% under the load): every Newton iteration solved by conjugate
/// gradients, the hierarchy kept across iterations and increments while it works, and the
/// answer the direct solver's.
#[test]
fn newton_reuses_the_hierarchy_across_iterations() {
    let model = block("C3D8", 10, steel(0.3), |p| p);
    let direct = nonlinear(&model, SolverChoice::Direct);
    let cg = nonlinear(&model, SolverChoice::Cg);
    assert!(direct.iterative.is_none());
    let record = cg.iterative.unwrap();
    let iterations: usize = cg.increments.iter().map(|r| r.iterations).sum();
    eprintln!("{iterations} Newton iterations: {record:?}");
    assert_eq!(record.solves, iterations);
    assert_eq!(record.direct, 0);
    assert!(record.rebuilds < record.solves, "{record:?}");
    let d = disagreement(&direct.u, &cg.u);
    assert!(d < 1e-7, "{d:e}");
}

/// Warm starts: each Newton correction starts from the previous one, scaled to minimise the
/// energy norm of the error. They give the same answer, never more iterations in all, and
/// the log records the tangent's change since the hierarchy was built with each solve.
#[test]
fn warm_starts_save_iterations_and_the_log_measures_the_tangent_change() {
    let model = block("C3D8", 10, steel(0.3), |p| p);
    let (cold, cold_log) = nonlinear_logged(&model, SolverChoice::Cg, false, 40.0);
    let (warm, warm_log) = nonlinear_logged(&model, SolverChoice::Cg, true, 40.0);
    let total = |log: &[SolveLog]| log.iter().map(|l| l.iterations).sum::<usize>();
    for l in &warm_log {
        eprintln!(
            "change {:.2e} iterations {} fresh {} start residual {:.2e}",
            l.change, l.iterations, l.fresh, l.start_residual
        );
    }
    let record = warm.iterative.unwrap();
    eprintln!(
        "CG iterations: cold {} warm {} ({} solves); {record:?}",
        total(&cold_log),
        total(&warm_log),
        warm_log.len()
    );
    assert!(total(&warm_log) <= total(&cold_log));
    assert!(warm_log.iter().all(|l| l.start_residual <= 1.0));
    assert!(warm_log.iter().any(|l| !l.fresh && l.change > 0.0));
    assert!(disagreement(&cold.u, &warm.u) < 1e-8);
}

/// The measurement behind the rebuild rule (`--nocapture` prints it): larger loads change
/// the tangent more since the hierarchy was built, and up to a change of about 12% the
/// iterations stay well below the 1.5 times the fresh count at which the hierarchy is
/// rebuilt, so one build serves the whole step.
#[test]
fn iterations_against_the_tangent_change() {
    let model = block("C3D8", 10, steel(0.3), |p| p);
    let mut largest = Vec::new();
    for pressure in [40.0, 150.0] {
        let (_, log) = nonlinear_logged(&model, SolverChoice::Cg, true, pressure);
        let mut first = 0;
        for l in &log {
            if l.fresh {
                first = l.iterations;
            }
            let ratio = l.iterations as f64 / first.max(1) as f64;
            eprintln!(
                "pressure {pressure}: change {:.3e} iterations {} ({ratio:.2} of the fresh count){}",
                l.change,
                l.iterations,
                if l.fresh { " built" } else { "" }
            );
            assert!(
                ratio < 1.3,
                "pressure {pressure}: {ratio:.2} of the fresh count"
            );
        }
        assert_eq!(log.iter().filter(|l| l.fresh).count(), 1, "one build");
        largest.push(log.iter().map(|l| l.change).fold(0.0, f64::max));
    }
    assert!(largest[1] > 1.5 * largest[0], "changes {largest:?}");
}

/// The automatic choice: conjugate gradients for a compressible block, the direct solver
/// for a nearly incompressible one (nu = 0.49, where CG needs nearly 4 times the
/// iterations) and for engineering constants of the same compressibility.
#[test]
fn auto_takes_cg_only_for_compressible_materials() {
    use maxillo_fem::solve::linear::{effective_poisson, ITERATIVE_POISSON};
    let options = Options {
        iterative_equations: 0,
        ..Options::default()
    };
    for (nu, expected) in [(0.3, "cg"), (0.45, "cg"), (0.49, "direct")] {
        let model = block("C3D8", 6, steel(nu), |p| p);
        let law = model.materials[0].elastic.unwrap();
        assert!((effective_poisson(&law.stiffness()) - nu).abs() < 1e-12);
        let s = solve_static(&model, &model.steps[0], &options).unwrap();
        assert_eq!(s.stats.solver, expected, "nu = {nu}");
    }
    let (e, nu) = (0.0062, 0.49);
    let muscle = maxillo_fem::material::LinearElastic::EngineeringConstants {
        e: [e; 3],
        nu12: nu,
        nu13: nu,
        nu23: nu,
        g12: e / (2.0 * (1.0 + nu)),
        g13: e / (2.0 * (1.0 + nu)),
        g23: e / (2.0 * (1.0 + nu)),
    };
    assert!(effective_poisson(&muscle.stiffness()) > ITERATIVE_POISSON);
}

/// Load cases: a linear static step starts conjugate gradients from the previous step's
/// displacements (scaled to minimise the energy norm of the error) and reaches the same
/// answer as a cold start: in no iterations for a scaled load (the start is then the
/// answer), and in no more for a load on half the top (a start half as far from the
/// answer saves less than one iteration of a multigrid cycle's reduction).
#[test]
fn linear_steps_start_from_the_previous_step() {
    use maxillo_fem::element::mass::MassKind;
    use maxillo_fem::solve::analysis::{Analysis, StepResult};
    let mut model = block("C3D8", 12, steel(0.3), |p| p);
    let first = model.steps[0].clone();
    let mut scaled = first.clone();
    scaled.pressures.iter_mut().for_each(|p| p.magnitude = 1.5);
    let mut half = first.clone();
    let centre_x = |e: usize| {
        let nodes = &model.mesh.elements[e].nodes;
        nodes.iter().map(|&a| model.mesh.coords[a][0]).sum::<f64>() / nodes.len() as f64
    };
    half.pressures.retain(|p| centre_x(p.element) < 0.5);
    model.steps = vec![first, scaled, half];
    let options = Options {
        solver: SolverChoice::Cg,
        ..Options::default()
    };
    let mut analysis = Analysis::new(&model);
    for index in 0..3 {
        let StepResult::Linear(warm) = analysis
            .solve_step(index, &options, MassKind::Consistent, &mut |_| {})
            .unwrap()
        else {
            panic!("a linear step")
        };
        let cold = solve_static(&model, &model.steps[index], &options).unwrap();
        eprintln!(
            "step {index}: {} iterations from the previous step, {} from zero",
            warm.stats.iterations, cold.stats.iterations
        );
        assert!(warm.stats.residual <= 1e-10);
        assert!(disagreement(&cold.u, &warm.u) < 1e-8);
        match index {
            0 => assert_eq!(warm.stats.iterations, cold.stats.iterations),
            1 => assert!(warm.stats.iterations * 4 < cold.stats.iterations),
            _ => assert!(warm.stats.iterations <= cold.stats.iterations),
        }
    }
}

/// Three linear steps of one stiffness (the same prescribed dofs and values, a prescribed
/// displacement among them; other pressures) build one multigrid hierarchy: the second and
/// third steps take the first's and assemble only their loads, and every answer agrees
/// with the direct solve.
#[test]
fn linear_load_cases_of_one_stiffness_share_one_hierarchy() {
    use maxillo_fem::element::mass::MassKind;
    use maxillo_fem::solve::analysis::{Analysis, StepResult};
    let mut model = block("C3D8", 10, steel(0.3), |p| p);
    let mut first = model.steps[0].clone();
    // A top corner pulled up: a prescribed displacement whose share of the right-hand
    // side the later steps reuse.
    let corner = model
        .mesh
        .nodes_where(|p| (p[0] - 1.0).abs() < 1e-9 && (p[1] - 1.0).abs() < 1e-9 && p[2] > 0.999)[0];
    first.prescribed.push(Prescribed {
        node: corner,
        dof: 2,
        value: 1e-4,
    });
    let mut scaled = first.clone();
    scaled.pressures.iter_mut().for_each(|p| p.magnitude = 1.5);
    let mut half = first.clone();
    let centre_x = |e: usize| {
        let nodes = &model.mesh.elements[e].nodes;
        nodes.iter().map(|&a| model.mesh.coords[a][0]).sum::<f64>() / nodes.len() as f64
    };
    half.pressures.retain(|p| centre_x(p.element) < 0.5);
    model.steps = vec![first, scaled, half];
    let cg = Options {
        solver: SolverChoice::Cg,
        ..Options::default()
    };
    let direct = Options {
        solver: SolverChoice::Direct,
        ..Options::default()
    };
    let mut analysis = Analysis::new(&model);
    for index in 0..3 {
        let StepResult::Linear(s) = analysis
            .solve_step(index, &cg, MassKind::Consistent, &mut |_| {})
            .unwrap()
        else {
            panic!("a linear step")
        };
        let reference = solve_static(&model, &model.steps[index], &direct).unwrap();
        eprintln!(
            "step {index}: {} iterations, hierarchy reused {}, {}",
            s.stats.iterations, s.stats.hierarchy_reused, s.stats.preconditioner
        );
        assert_eq!(s.stats.solver, "cg");
        assert_eq!(s.stats.hierarchy_reused, index > 0);
        assert!(s.stats.residual <= 1e-10);
        assert!(disagreement(&reference.u, &s.u) < 1e-8);
    }
    assert_eq!(analysis.linear_hierarchy_builds(), 1);
}
