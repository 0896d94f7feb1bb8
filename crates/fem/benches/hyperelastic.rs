//! Large-deformation benchmark: a C3D8H neo-Hookean block (nu ~ 0.49) compressed 30 %
//! between bonded platens (~47k dofs), against the linear solve of the same mesh.
//!
//! Run: `cargo bench -p maxillo-fem --bench hyperelastic [-- CELLS]` (CELLS per side,
//! default 24). Prints the increments, Newton iterations, the time of each phase and the
//! time per Newton iteration relative to one linear solve. With `MAXILLO_BENCH_DECK=path`
//! it also writes the same problem as a CalculiX deck (C3D8, as CalculiX has no C3D8H).

use std::time::Instant;

use maxillo_fem::element::ElementType;
use maxillo_fem::generate;
use maxillo_fem::material::hyperelastic::{HyperelasticLaw, NeoHooke};
use maxillo_fem::material::Material;
use maxillo_fem::model::{ElementSection, Incrementation, Model, Prescribed, Procedure, Step};
use maxillo_fem::solve::linear::{solve_static, Options};
use maxillo_fem::solve::newton::{self, IncrementRecord, StepStart, System};

fn main() {
    let n: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(24);
    let kind = ElementType::from_abaqus("C3D8H").expect("C3D8H");
    let mesh = generate::block(kind, [n, n, n], [1.0, 1.0, 1.0]);
    let (e, nu) = (0.015, 0.49);
    let law = NeoHooke::from_young_poisson("SKIN", e, nu).expect("valid constants");
    let mut material = Material::isotropic("SKIN", e, nu).expect("valid constants");
    material.hyperelastic = Some(HyperelasticLaw::NeoHooke(law));
    let ne = mesh.elements.len();
    let mut step = Step {
        nlgeom: true,
        procedure: Procedure::Static(Incrementation {
            initial: 0.25,
            maximum: 0.5,
            ..Incrementation::default()
        }),
        ..Step::new_static("COMPRESS")
    };
    for (node, c) in mesh.coords.iter().enumerate() {
        let (bottom, top) = (c[2].abs() < 1e-12, (c[2] - 1.0).abs() < 1e-12);
        if bottom || top {
            for dof in 0..3 {
                let value = if top && dof == 2 { -0.3 } else { 0.0 };
                step.prescribed.push(Prescribed { node, dof, value });
            }
        }
    }
    let model = Model {
        mesh,
        materials: vec![material],
        sections: vec![
            ElementSection {
                material: 0,
                orientation: None,
                thickness: 1.0,
            };
            ne
        ],
        steps: vec![step.clone()],
        ..Model::default()
    };
    if let Ok(path) = std::env::var("MAXILLO_BENCH_DECK") {
        write_ccx_deck(&path, &model, &law);
    }
    let options = Options::default();
    println!(
        "C3D8H block {n}^3, neo-Hooke (E = {e}, nu = {nu}), 30 % compression, {} threads",
        options.threads
    );

    // The linear solve of the same mesh, for reference.
    let mut linear_step = step.clone();
    linear_step.nlgeom = false;
    for p in &mut linear_step.prescribed {
        p.value *= 0.01;
    }
    let t = Instant::now();
    let lin = solve_static(&model, &linear_step, &options).expect("linear solve");
    let t_linear = t.elapsed().as_secs_f64();
    let lt = lin.stats.timings;
    println!(
        "linear: {} dofs, {:.2} s (assemble {:.2}, order {:.2}, symbolic {:.2}, factor {:.2}, solve {:.3})",
        lin.stats.equations, t_linear, lt.assemble, lt.order, lt.symbolic, lt.factor, lt.solve
    );
    let per_linear = lt.assemble + lt.factor + lt.solve;

    let t = Instant::now();
    let mut sys = System::new(&model, &step, true, &options).expect("system");
    let Procedure::Static(inc) = step.procedure else {
        unreachable!()
    };
    let mut cb = |r: &IncrementRecord, _: &[f64]| {
        println!(
            "  increment {:2}: time {:.4} size {:.4}, {} iterations, residuals {:?}",
            r.number,
            r.time,
            r.size,
            r.iterations,
            r.residuals
                .iter()
                .map(|x| format!("{x:.1e}"))
                .collect::<Vec<_>>()
        );
    };
    let sol = newton::solve_static_nonlinear(&mut sys, &step, &inc, &StepStart::default(), &mut cb)
        .expect("nonlinear solve");
    let total = t.elapsed().as_secs_f64();
    let iterations: usize = sol.increments.iter().map(|r| r.iterations).sum();
    let tm = sol.timings;
    println!(
        "NLGEOM: {} increments, {iterations} Newton iterations, {total:.2} s (order {:.2}, symbolic {:.2}, assemble {:.2}, factor {:.2}, solve {:.2})",
        sol.increments.len(),
        tm.order,
        tm.symbolic,
        tm.assemble,
        tm.factor,
        tm.solve
    );
    let per_iteration = (total - tm.order - tm.symbolic) / iterations as f64;
    println!(
        "time per Newton iteration {per_iteration:.2} s = {:.2} x one linear solve ({per_linear:.2} s: assemble + factor + solve)",
        per_iteration / per_linear
    );
}

/// The same problem as a CalculiX deck (C3D8, neo-Hooke, NLGEOM).
fn write_ccx_deck(path: &str, model: &Model, law: &NeoHooke) {
    use std::fmt::Write;
    let mut s = String::from("*NODE, NSET=NALL\n");
    for (i, c) in model.mesh.coords.iter().enumerate() {
        let _ = writeln!(
            s,
            "{}, {:.9e}, {:.9e}, {:.9e}",
            model.mesh.node_labels[i], c[0], c[1], c[2]
        );
    }
    s.push_str("*ELEMENT, TYPE=C3D8, ELSET=EALL\n");
    for el in &model.mesh.elements {
        let nodes: Vec<String> = el
            .nodes
            .iter()
            .map(|&n| model.mesh.node_labels[n].to_string())
            .collect();
        let _ = writeln!(s, "{}, {}", el.label, nodes.join(", "));
    }
    let _ = writeln!(
        s,
        "*MATERIAL, NAME=SKIN\n*HYPERELASTIC, NEO HOOKE\n{:.9e}, {:.9e}\n*SOLID SECTION, ELSET=EALL, MATERIAL=SKIN\n*STEP, NLGEOM\n*STATIC\n0.25, 1.0, 1e-5, 0.5\n*BOUNDARY",
        law.c10(),
        law.d1()
    );
    for p in &model.steps[0].prescribed {
        let _ = writeln!(
            s,
            "{}, {}, {}, {:e}",
            model.mesh.node_labels[p.node],
            p.dof + 1,
            p.dof + 1,
            p.value
        );
    }
    s.push_str("*NODE PRINT, NSET=NALL\nU\n*END STEP\n");
    std::fs::write(path, s).expect("write the deck");
}
