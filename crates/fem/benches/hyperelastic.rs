//! Large-deformation benchmark: a C3D8H neo-Hookean block (nu = 0.49) compressed 30 %
//! between bonded platens, NLGEOM, against the linear solve of the same mesh and against
//! CalculiX on the same deck.
//!
//! Run: `cargo bench -p maxillo-fem --bench hyperelastic [-- CELLS] [ELEMENT]` (CELLS per
//! side, default 25: 48,672 dofs; ELEMENT C3D8H by default, C3D8 to run maxillo on
//! CalculiX's formulation and compare the platen forces).
//!
//! Prints the machine's load, the increments and Newton iterations, the time of each phase,
//! the time per Newton iteration relative to one linear solve (assemble + factor + solve;
//! the target is within 3x), and how often the ordering and symbolic factorization ran
//! (once, reused by every numeric factorization). When `ccx` is on the path, the same
//! problem is written as a CalculiX deck and run: CalculiX has no C3D8H, so its deck has
//! C3D8 on the same nodes, material, boundary conditions and incrementation. Its wall time,
//! increments, iterations and the platen force are printed beside maxillo's.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use maxillo_fem::element::ElementType;
use maxillo_fem::generate;
use maxillo_fem::material::hyperelastic::{HyperelasticLaw, NeoHooke};
use maxillo_fem::material::Material;
use maxillo_fem::model::{ElementSection, Incrementation, Model, Prescribed, Procedure, Step};
use maxillo_fem::solve::linear::{solve_static, Options};
use maxillo_fem::solve::newton::{self, IncrementRecord, StepStart, System};

/// The 1, 5 and 15 minute load averages.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "n/a".into())
}

fn main() {
    println!("host: {}", maxillo_geometry::host::describe());
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.iter().find_map(|a| a.parse().ok()).unwrap_or(25);
    let kind = args
        .iter()
        .find_map(|a| ElementType::from_abaqus(a))
        .unwrap_or_else(|| ElementType::from_abaqus("C3D8H").expect("C3D8H"));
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
    let mut top = Vec::new();
    for (node, c) in mesh.coords.iter().enumerate() {
        let (bottom, is_top) = (c[2].abs() < 1e-12, (c[2] - 1.0).abs() < 1e-12);
        if is_top {
            top.push(node);
        }
        if bottom || is_top {
            for dof in 0..3 {
                let value = if is_top && dof == 2 { -0.3 } else { 0.0 };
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
    let options = Options::default();
    println!(
        "{kind} block {n}^3, neo-Hooke (E = {e}, nu = {nu}, C10 = {:.6e}, D1 = {:.6e}), 30 % \
         compression, {} threads, load average {} (1, 5, 15 min)",
        law.c10(),
        law.d1(),
        options.threads,
        load_average()
    );

    // The linear solve of the same mesh, for reference (0.3 % compression).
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
        "linear: {} dofs, nnz(K) {}, nnz(L) {}, {} ordering, {:.2} s (assemble {:.2}, order \
         {:.2}, symbolic {:.2}, factor {:.2}, solve {:.3})",
        lin.stats.equations,
        lin.stats.nonzeros,
        lin.stats.factor_nonzeros,
        lin.stats.ordering,
        t_linear,
        lt.assemble,
        lt.order,
        lt.symbolic,
        lt.factor,
        lt.solve
    );
    let per_linear = lt.assemble + lt.factor + lt.solve;

    let t = Instant::now();
    let mut sys = System::new(&model, &step, true, &options).expect("system");
    let Procedure::Static(inc) = step.procedure else {
        unreachable!("a static step")
    };
    let mut cb = |r: &IncrementRecord, _: &[f64]| {
        println!(
            "  increment {:2}: time {:.4} size {:.4}, {} iterations, {} cutbacks, residuals {:?}",
            r.number,
            r.time,
            r.size,
            r.iterations,
            r.cutbacks,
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
    let cutbacks: usize = sol.increments.iter().map(|r| r.cutbacks).sum();
    let tm = sol.timings;
    let other = total - tm.order - tm.symbolic - tm.assemble - tm.factor - tm.solve;
    println!(
        "NLGEOM: {} increments ({cutbacks} cutbacks), {iterations} Newton iterations, {total:.2} s \
         (order {:.2}, symbolic {:.2}, assemble {:.2}, factor {:.2}, solve {:.2}, other {other:.2})",
        sol.increments.len(),
        tm.order,
        tm.symbolic,
        tm.assemble,
        tm.factor,
        tm.solve
    );
    // Every Newton iteration factors once (System::factor), on the solver that
    // System::new analysed: one ordering and one symbolic factorization for the run.
    println!(
        "ordering and symbolic factorization: once ({:.2} s), reused by every numeric \
         factorization ({iterations} in converged iterations plus those of cut-back attempts, \
         {:.2} s in all)",
        tm.order + tm.symbolic,
        tm.factor
    );
    // Per converged iteration: the work of cut-back attempts and line searches included.
    let per_iteration = (total - tm.order - tm.symbolic) / iterations as f64;
    println!(
        "time per Newton iteration {per_iteration:.2} s (assemble {:.2}, factor {:.2}, solve \
         {:.3}; cut-back attempts and line searches included) = {:.2} x one linear solve ({per_linear:.2} s: \
         assemble {:.2} + factor {:.2} + solve {:.3}); target within 3x",
        tm.assemble / iterations as f64,
        tm.factor / iterations as f64,
        tm.solve / iterations as f64,
        per_iteration / per_linear,
        lt.assemble,
        lt.factor,
        lt.solve
    );
    let force: f64 = top.iter().map(|&node| sol.reactions[3 * node + 2]).sum();
    println!("platen force (sum of the top reactions, z): {force:.6e}");

    if Command::new("ccx").arg("-v").output().is_err() {
        println!("CalculiX: ccx is not on the path; skipped");
        return;
    }
    let dir = std::env::temp_dir().join(format!("maxillo-bench-hyperelastic-{n}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    write_ccx_deck(&dir.join("block.inp"), &model, &law, &top);
    let threads = options.threads.to_string();
    let t = Instant::now();
    let out = Command::new("ccx")
        .args(["-i", "block"])
        .current_dir(&dir)
        .env("OMP_NUM_THREADS", &threads)
        .env("CCX_NPROC_STIFFNESS", &threads)
        .env("CCX_NPROC_EQUATION_SOLVER", &threads)
        .output()
        .expect("run ccx");
    let wall = t.elapsed().as_secs_f64();
    if !out.status.success() {
        println!(
            "CalculiX failed after {wall:.2} s (deck {}):\n{}",
            dir.join("block.inp").display(),
            String::from_utf8_lossy(&out.stdout)
                .lines()
                .rev()
                .take(15)
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect::<Vec<_>>()
                .join("\n")
        );
        return;
    }
    let (ccx_increments, ccx_iterations) = ccx_status(&dir.join("block.sta"));
    let ccx_force = ccx_total_force(&dir.join("block.dat"));
    println!(
        "CalculiX (C3D8: no C3D8H in CalculiX; same nodes, material, boundary conditions, \
         incrementation), {threads} threads: whole process {wall:.2} s, {ccx_increments} \
         increments, {ccx_iterations} iterations, platen force {}",
        ccx_force.map_or("n/a".into(), |f| format!("{f:.6e}"))
    );
    println!(
        "maxillo NLGEOM solve {total:.2} s vs CalculiX {wall:.2} s: ratio {:.2}; per iteration \
         {per_iteration:.2} s vs {:.2} s; load average now {}",
        total / wall,
        wall / ccx_iterations.max(1) as f64,
        load_average()
    );
}

/// The same problem as a CalculiX deck (C3D8, neo-Hooke, NLGEOM), with the total force on
/// the top platen printed at every increment.
fn write_ccx_deck(path: &Path, model: &Model, law: &NeoHooke, top: &[usize]) {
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
    s.push_str("*NSET, NSET=TOP\n");
    for chunk in top.chunks(8) {
        let labels: Vec<String> = chunk
            .iter()
            .map(|&n| model.mesh.node_labels[n].to_string())
            .collect();
        let _ = writeln!(s, "{}", labels.join(", "));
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
    s.push_str("*NODE PRINT, NSET=TOP, TOTALS=ONLY\nRF\n*END STEP\n");
    std::fs::write(path, s).expect("write the deck");
}

/// Converged increments and their iterations from CalculiX's `.sta` file (columns STEP INC
/// ATT ITRS ...; one line per converged increment).
fn ccx_status(path: &Path) -> (usize, usize) {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut increments = 0;
    let mut iterations = 0;
    for line in text.lines() {
        let cols: Vec<&str> = line.split_whitespace().collect();
        if cols.len() >= 4 && cols[..4].iter().all(|c| c.parse::<usize>().is_ok()) {
            increments += 1;
            iterations += cols[3].parse::<usize>().unwrap_or(0);
        }
    }
    (increments, iterations)
}

/// The z component of the last total force printed for set TOP in CalculiX's `.dat` file.
fn ccx_total_force(path: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut lines = text.lines();
    let mut last = None;
    while let Some(line) = lines.next() {
        if line.contains("total force") {
            let values = lines.by_ref().find(|l| !l.trim().is_empty())?;
            last = values
                .split_whitespace()
                .nth(2)
                .and_then(|v| v.parse::<f64>().ok());
        }
    }
    last
}
