//! Frictionless node-to-surface contact on its own: an elastic block pressed onto a rigid
//! plane (no penetration beyond the tolerance, the load carried by the contact), then
//! pressed and slid (no tangential resistance: the sliding answer is the pressed one
//! translated), and a block lifted off the plane (no adhesion).

mod common;

use maxillo_fem::contact::{solve_static_contact, ContactOptions, Plane};
use maxillo_fem::generate;
use maxillo_fem::material::LinearElastic;
use maxillo_fem::model::{Model, Prescribed, Step};
use maxillo_fem::solve::linear::{solve_static, Options};

const H: f64 = 5.0;

fn block() -> Model {
    let mesh = generate::block(common::kind("C3D8"), [4, 4, 2], [10.0, 10.0, H]);
    common::model_with(
        mesh,
        LinearElastic::Isotropic {
            young: 1.0,
            poisson: 0.3,
        },
        None,
    )
}

/// The top face moved by `(dx, 0, dz)`; the bottom nodes are the slaves.
fn top_moved(m: &Model, dx: f64, dz: f64) -> (Step, Vec<usize>) {
    let mut step = Step::new_static("PRESS");
    let mut bottom = Vec::new();
    for (a, p) in m.mesh.coords.iter().enumerate() {
        if (p[2] - H).abs() < 1e-9 {
            for (dof, value) in [(0, dx), (1, 0.0), (2, dz)] {
                step.prescribed.push(Prescribed {
                    node: a,
                    dof,
                    value,
                });
            }
        } else if p[2].abs() < 1e-9 {
            bottom.push(a);
        }
    }
    (step, bottom)
}

const PLANE: Plane = Plane {
    point: [0.0, 0.0, 0.0],
    normal: [0.0, 0.0, 1.0],
};

#[test]
fn pressed_block_does_not_penetrate() {
    let m = block();
    let (step, bottom) = top_moved(&m, 0.0, -0.5);
    let opts = ContactOptions {
        tolerance: 1e-4,
        ..ContactOptions::default()
    };
    let s = solve_static_contact(&m, &step, &bottom, &PLANE, &opts).unwrap();
    assert!(s.max_penetration <= 1e-4, "{}", s.max_penetration);
    assert!(s.active.iter().all(|&a| a), "every bottom node touches");
    for &a in &bottom {
        assert!(s.u[3 * a + 2] > -1e-4, "node {a} sinks {}", s.u[3 * a + 2]);
    }
    // all in contact and frictionless: the answer of a roller support (uz = 0 at the
    // bottom, free along the plane), the contact forces its reactions
    let mut roller = step.clone();
    for &a in &bottom {
        roller.prescribed.push(Prescribed {
            node: a,
            dof: 2,
            value: 0.0,
        });
    }
    let r = solve_static(&m, &roller, &Options::default()).unwrap();
    let scale = r.u.iter().fold(0.0f64, |x, v| x.max(v.abs()));
    for (x, y) in s.u.iter().zip(&r.u) {
        assert!((x - y).abs() < 1e-3 * scale, "{x} vs {y}");
    }
    for (i, &a) in bottom.iter().enumerate() {
        let reaction = r.reactions[3 * a + 2];
        assert!(
            (s.force[i] - reaction).abs() < 1e-3 * reaction.abs().max(1e-3),
            "{} vs {reaction}",
            s.force[i]
        );
    }
    // the bottom expands laterally, sliding outward from the centre
    let edge = bottom
        .iter()
        .copied()
        .find(|&a| m.mesh.coords[a][0] > 9.99 && (m.mesh.coords[a][1] - 5.0).abs() < 1e-9)
        .unwrap();
    assert!(s.u[3 * edge] > 1e-3, "{}", s.u[3 * edge]);
}

#[test]
fn sliding_meets_no_tangential_resistance() {
    let m = block();
    let opts = ContactOptions {
        tolerance: 1e-6,
        ..ContactOptions::default()
    };
    let (press, bottom) = top_moved(&m, 0.0, -0.5);
    let (slide, _) = top_moved(&m, 1.0, -0.5);
    let a = solve_static_contact(&m, &press, &bottom, &PLANE, &opts).unwrap();
    let b = solve_static_contact(&m, &slide, &bottom, &PLANE, &opts).unwrap();
    for node in 0..m.mesh.num_nodes() {
        assert!((b.u[3 * node] - a.u[3 * node] - 1.0).abs() < 1e-6);
        for d in 1..3 {
            assert!((b.u[3 * node + d] - a.u[3 * node + d]).abs() < 1e-6);
        }
    }
    for (fa, fb) in a.force.iter().zip(&b.force) {
        assert!((fa - fb).abs() < 1e-6 * fa.abs().max(1.0));
    }
}

#[test]
fn lifted_block_leaves_the_plane() {
    let m = block();
    let (step, bottom) = top_moved(&m, 0.0, 0.5);
    let s = solve_static_contact(&m, &step, &bottom, &PLANE, &ContactOptions::default()).unwrap();
    assert!(s.active.iter().all(|&a| !a));
    assert!(s.force.iter().all(|&f| f == 0.0));
    assert!(s.gap.iter().all(|&g| g > 0.0));
}

/// A groove along y: two walls rising from the crease at `x = CREASE` with slope
/// `SLOPE`, the crease `DEPTH` below the block's bottom.
struct Groove;

const CREASE: f64 = 5.4;
const SLOPE: f64 = 1.0;
const DEPTH: f64 = 0.25;

impl Groove {
    fn height(x: f64) -> f64 {
        SLOPE * (x - CREASE).abs() - DEPTH
    }
}

impl maxillo_fem::contact::Obstacle for Groove {
    fn closest(&self, x: [f64; 3]) -> Option<([f64; 3], [f64; 3])> {
        // each wall is a half-plane ending at the crease line
        let len = (1.0 + SLOPE * SLOPE).sqrt();
        let mut best: Option<(f64, [f64; 3], [f64; 3])> = None;
        for side in [-1.0, 1.0] {
            let n = [-side * SLOPE / len, 0.0, 1.0 / len];
            let o = [CREASE, 0.0, -DEPTH];
            let g: f64 = (0..3).map(|k| n[k] * (x[k] - o[k])).sum();
            let mut c = [0, 1, 2].map(|k| x[k] - g * n[k]);
            if side * (c[0] - CREASE) < 0.0 {
                c = [CREASE, x[1], -DEPTH];
            }
            let d: f64 = (0..3).map(|k| (x[k] - c[k]).powi(2)).sum();
            if best.is_none_or(|b| d < b.0) {
                best = Some((d, c, n));
            }
        }
        best.map(|(_, c, n)| (c, n))
    }
}

/// Pressed into a groove and pushed sideways: no node enters either wall.
#[test]
fn pressed_into_a_groove_no_node_enters_a_wall() {
    let m = block();
    let (step, bottom) = top_moved(&m, 1.0, -0.6);
    let opts = ContactOptions {
        tolerance: 1e-4,
        ..ContactOptions::default()
    };
    let s = solve_static_contact(&m, &step, &bottom, &Groove, &opts).unwrap();
    assert!(s.max_penetration <= 1e-4, "{}", s.max_penetration);
    for &a in &bottom {
        let x = [0, 1, 2].map(|k| m.mesh.coords[a][k] + s.u[3 * a + k]);
        let inside = Groove::height(x[0]) - x[2];
        assert!(
            inside <= 1e-4,
            "node {a} {inside} inside a wall at x = {}",
            x[0]
        );
    }
    println!("{} iterations", s.iterations);
}

/// A pit: an upside-down square pyramid, four walls of slope `SLOPE` meeting at the
/// apex `(PIT[0], PIT[1], -DEPTH)`, each wall the wedge between two edges from the apex.
struct Pit;

const PIT: [f64; 2] = [5.4, 5.3];

impl Pit {
    fn height(x: f64, y: f64) -> f64 {
        SLOPE * (x - PIT[0]).abs().max((y - PIT[1]).abs()) - DEPTH
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| a[k] * b[k]).sum()
}

impl maxillo_fem::contact::Obstacle for Pit {
    fn closest(&self, x: [f64; 3]) -> Option<([f64; 3], [f64; 3])> {
        let apex = [PIT[0], PIT[1], -DEPTH];
        let len = (1.0 + SLOPE * SLOPE).sqrt();
        let mut best: Option<(f64, [f64; 3], [f64; 3])> = None;
        // wall k rises along the horizontal direction d; its edges run along d +- its
        // perpendicular, rising at SLOPE
        for d in [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]] {
            let n = [-d[0] * SLOPE / len, -d[1] * SLOPE / len, 1.0 / len];
            let r = sub(x, apex);
            let g = dot(n, r);
            let mut c = [0, 1, 2].map(|k| x[k] - g * n[k]);
            let (along, across) = (
                d[0] * (c[0] - apex[0]) + d[1] * (c[1] - apex[1]),
                -d[1] * (c[0] - apex[0]) + d[0] * (c[1] - apex[1]),
            );
            if across.abs() > along {
                // beyond the wall's wedge: the nearer of its two edges
                c = [-1.0, 1.0]
                    .map(|s| {
                        let e = [d[0] - s * d[1], d[1] + s * d[0], SLOPE];
                        let t = (dot(r, e) / dot(e, e)).max(0.0);
                        [0, 1, 2].map(|k| apex[k] + t * e[k])
                    })
                    .into_iter()
                    .min_by(|p, q| {
                        dot(sub(x, *p), sub(x, *p)).total_cmp(&dot(sub(x, *q), sub(x, *q)))
                    })
                    .unwrap();
            }
            let dist = dot(sub(x, c), sub(x, c));
            if best.is_none_or(|b| dist < b.0) {
                best = Some((dist, c, n));
            }
        }
        best.map(|(_, c, n)| (c, n))
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Pressed deep into a pit and pushed sideways: the nodes near the apex meet three or
/// four walls and their closest point goes round them in turn (held on one wall, then
/// the next, then back to the first); none enters a wall. Holding a node only on the two
/// walls it alternated between, it had not settled after 50 iterations (0.047 deep).
#[test]
fn pressed_into_a_pit_no_node_enters_a_wall() {
    let m = block();
    let (step, bottom) = top_moved(&m, 0.6, -2.0);
    let opts = ContactOptions {
        tolerance: 1e-4,
        ..ContactOptions::default()
    };
    let s = solve_static_contact(&m, &step, &bottom, &Pit, &opts).unwrap();
    assert!(s.max_penetration <= 1e-4, "{}", s.max_penetration);
    for &a in &bottom {
        let x = [0, 1, 2].map(|k| m.mesh.coords[a][k] + s.u[3 * a + k]);
        let inside = Pit::height(x[0], x[1]) - x[2];
        assert!(
            inside <= 1e-4 * (1.0 + SLOPE * SLOPE).sqrt(),
            "node {a} {inside} inside a wall at {x:?}"
        );
    }
    println!("{} iterations", s.iterations);
}

/// A large-deformation static step of the block with the top face's motion of `step`.
fn nonlinear(
    m: &Model,
    step: &Step,
    slaves: &[usize],
    obstacle: &dyn maxillo_fem::contact::Obstacle,
    shift: [f64; 3],
) -> maxillo_fem::contact::NonlinearContactSolution {
    use maxillo_fem::model::{Incrementation, Procedure};
    use maxillo_fem::solve::newton::System;
    let inc = Incrementation {
        initial: 0.1,
        maximum: 0.1,
        ..Incrementation::default()
    };
    let mut step = step.clone();
    step.nlgeom = true;
    step.procedure = Procedure::Static(inc);
    let mut sys = System::new(m, &step, true, &Options::default()).unwrap();
    let opts = ContactOptions {
        tolerance: 1e-5,
        ..ContactOptions::default()
    };
    let shifts = vec![shift; slaves.len()];
    maxillo_fem::contact::solve_static_contact_nonlinear(
        &mut sys, &step, &inc, slaves, &shifts, obstacle, &opts,
    )
    .unwrap()
}

/// In large deformation a small press (1% of the height) gives the linear contact answer,
/// and a press of 10% moved into the block by the obstacle rising under a fixed top (the
/// plane carried up with the load) gives the answer of the top pressed down onto a fixed
/// plane, shifted rigidly: the obstacle's motion counts, not which side moves.
#[test]
fn nonlinear_contact_small_as_linear_and_moving_obstacle_as_moving_body() {
    let m = block();
    let (step, bottom) = top_moved(&m, 0.0, -0.05);
    let lin = solve_static_contact(
        &m,
        &step,
        &bottom,
        &PLANE,
        &ContactOptions {
            tolerance: 1e-6,
            ..ContactOptions::default()
        },
    )
    .unwrap();
    let nl = nonlinear(&m, &step, &bottom, &PLANE, [0.0; 3]);
    let scale = lin.u.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let diff = lin
        .u
        .iter()
        .zip(&nl.solution.u)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    println!(
        "1% press: nonlinear - linear {diff:.2e} of {scale:.2e}, {} iterations",
        nl.iterations
    );
    assert!(diff <= 0.02 * scale, "{diff} of {scale}");
    assert!(nl.max_penetration <= 1e-5 && nl.iterations >= 2);

    let rise = 0.5;
    let (pressed, _) = top_moved(&m, 0.0, -rise);
    let a = nonlinear(&m, &pressed, &bottom, &PLANE, [0.0; 3]);
    let (fixed_top, _) = top_moved(&m, 0.0, 0.0);
    let raised = Plane {
        point: [0.0, 0.0, rise],
        normal: [0.0, 0.0, 1.0],
    };
    let b = nonlinear(&m, &fixed_top, &bottom, &raised, [0.0, 0.0, rise]);
    assert!(a.max_penetration <= 1e-5 && b.max_penetration <= 1e-5);
    let mut worst: f64 = 0.0;
    for node in 0..m.mesh.num_nodes() {
        for k in 0..3 {
            let shifted = a.solution.u[3 * node + k] + if k == 2 { rise } else { 0.0 };
            worst = worst.max((shifted - b.solution.u[3 * node + k]).abs());
        }
    }
    println!(
        "10% press: the raised obstacle differs by {worst:.2e} mm, {} and {} iterations, {} increments",
        a.iterations,
        b.iterations,
        b.solution.increments.len()
    );
    assert!(worst <= 1e-4, "{worst}");
    assert!(b.solution.increments.iter().all(|r| r.cutbacks == 0));
}

/// The condensed solve (the body factored once, each iteration a dense solve of the planes
/// held) gives the full solve's iterations and answer to round-off: pressed flat, pressed
/// and slid, into a groove and into a pit (nodes held on two and more planes).
#[test]
fn condensed_contact_equals_the_full_solve() {
    use maxillo_fem::contact::{flexibility, solve_contact_condensed, Obstacle};
    let m = block();
    let opts = ContactOptions {
        tolerance: 1e-4,
        ..ContactOptions::default()
    };
    let cases: [(&str, f64, f64, &dyn Obstacle); 4] = [
        ("pressed", 0.0, -0.5, &PLANE),
        ("pressed and slid", 1.0, -0.5, &PLANE),
        ("groove", 1.0, -0.6, &Groove),
        ("pit", 0.6, -2.0, &Pit),
    ];
    for (name, dx, dz, obstacle) in cases {
        let (step, bottom) = top_moved(&m, dx, dz);
        let full = solve_static_contact(&m, &step, &bottom, obstacle, &opts).expect("full");
        let (flex, u0) = flexibility(&m, &step, &bottom, &opts).expect("flexibility");
        let labels = &m.mesh.node_labels;
        let fast = solve_contact_condensed(&u0, &m.mesh.coords, labels, &flex, obstacle, &opts)
            .expect("condensed");
        let scale = full.u.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
        let diff = full
            .u
            .iter()
            .zip(&fast.u)
            .fold(0.0_f64, |a, (x, y)| a.max((x - y).abs()));
        println!(
            "{name}: {} / {} iterations, {} active, |u| {scale:.3}, difference {diff:.2e}",
            full.iterations,
            fast.iterations,
            full.active.iter().filter(|&&a| a).count()
        );
        assert_eq!(full.iterations, fast.iterations, "{name}");
        assert_eq!(full.active, fast.active, "{name}");
        assert!(diff <= 1e-9 * scale, "{name}: {diff:e} of {scale}");
        assert_eq!(full.penalty, fast.penalty, "{name}");
        assert!(fast.max_penetration <= opts.tolerance, "{name}");
    }
}
