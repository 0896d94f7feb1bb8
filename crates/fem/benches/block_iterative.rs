//! The direct solver against conjugate gradients with smoothed-aggregation multigrid on a
//! C3D8 (or C3D8H) block of N^3 elements, bottom clamped, uniform pressure on top.
//!
//! Run: `cargo bench -p maxillo-fem --bench block_iterative -- 20 40 [--nu 0.3]
//! [--element C3D8H] [--cg-only]`; `-- --kernels 40` times the kernels of one CG
//! iteration on the assembled N = 40 matrix instead (both triangles against the upper
//! triangle's symmetric product, and the V-cycle with each), interleaved so that the
//! load of other programs falls on both alike.
//! Each (N, solver) pair runs in its own process so that each peak memory is its own.
//! Prints the host's vector extensions, dofs, CG iterations and residual, time per phase,
//! peak memory, the agreement of the two answers and the speed ratio. The whole-process
//! comparison with CalculiX, results written as compressed VTU, is the `block_vs_calculix`
//! example of the `maxillo` package (`-- 40 --solver cg`).

use std::process::Command;
use std::time::Instant;

use maxillo_fem::assembly::{self, DofMap};
use maxillo_fem::element::ElementType;
use maxillo_fem::generate;
use maxillo_fem::linalg::{
    Amg, AmgOptions, BlockSymmetric, CsrMatrix, LinearOperator, SymmetricCsr,
};
use maxillo_fem::material::Material;
use maxillo_fem::model::{ElementSection, FacePressure, Model, Prescribed, Step};
use maxillo_fem::solve::linear::{
    element_stiffness, prescribed_of, rigid_body_modes, solve_static, Options, SolverChoice,
};

fn block(n: usize, element: &str, nu: f64) -> Model {
    let kind = ElementType::from_abaqus(element).expect("a known element name");
    let mesh = generate::block(kind, [n, n, n], [1.0, 1.0, 1.0]);
    let mut step = Step::new_static("LOAD");
    for i in mesh.nodes_where(|p| p[2].abs() < 1e-12) {
        for dof in 0..3 {
            step.prescribed.push(Prescribed {
                node: i,
                dof,
                value: 0.0,
            });
        }
    }
    for (e, f) in mesh.faces_where(|p| (p[2] - 1.0).abs() < 1e-12) {
        step.pressures.push(FacePressure {
            element: e,
            face: f,
            magnitude: 1.0,
        });
    }
    let ne = mesh.elements.len();
    Model {
        mesh,
        materials: vec![Material::isotropic("M", 1000.0, nu).expect("a valid material")],
        sections: vec![
            ElementSection {
                material: 0,
                orientation: None,
                thickness: 1.0
            };
            ne
        ],
        steps: vec![step],
        ..Default::default()
    }
}

/// One solve in this process; prints a `RESULT` line for the parent.
fn one(n: usize, element: &str, nu: f64, solver: &str) {
    let t = Instant::now();
    let model = block(n, element, nu);
    let choice = match solver {
        "cg" => SolverChoice::Cg,
        "auto" => SolverChoice::Auto,
        _ => SolverChoice::Direct,
    };
    let options = Options {
        solver: choice,
        ..Options::default()
    };
    let sol = solve_static(&model, &model.steps[0], &options).expect("the block solves");
    let total = t.elapsed().as_secs_f64();
    let s = &sol.stats;
    let tm = &s.timings;
    let umax = sol.u.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    // The z displacement of the last node (a top corner), to compare the two answers.
    let corner = sol.u[sol.u.len() - 1];
    println!(
        "RESULT {} {} {} {:e} {:.3} {:.3} {:.3} {:.3} {:.3} {:.0} {:e} {:e} {}",
        s.equations,
        s.solver,
        s.iterations,
        s.residual,
        total,
        tm.assemble,
        tm.order + tm.symbolic + tm.factor + tm.precondition,
        tm.solve,
        tm.recover,
        maxillo_geometry::host::peak_memory_mb(),
        umax,
        corner,
        if s.note.is_empty() { "-" } else { "fallback" }
    );
}

/// Median of the seconds of `f` over `reps` calls.
fn median_seconds(times: &mut [f64]) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// Times the products of one CG iteration on the assembled block.
fn kernels(n: usize, element: &str, nu: f64) {
    let model = block(n, element, nu);
    let step = &model.steps[0];
    let dofs = DofMap::new(&model.mesh, 3, &prescribed_of(&model, step));
    let graph = assembly::node_graph(&model.mesh);
    let pattern = assembly::pattern(&graph, &dofs);
    let mut values = vec![0.0; pattern.nnz()];
    let mut rhs = vec![0.0; dofs.num_equations()];
    assembly::assemble(&model.mesh, &dofs, &pattern, &mut values, &mut rhs, |e| {
        element_stiffness(&model, e).map(|k| (k, None))
    })
    .expect("the block assembles");
    let full = CsrMatrix::from_symmetric(&pattern, &values);
    let sym = SymmetricCsr::from_full(&full).expect("a block in node order has a narrow band");
    let blocked = BlockSymmetric::<f64>::from_full(&full).expect("three free dofs per node");
    let (blocks, null, modes) = rigid_body_modes(&model, &dofs);
    let amg = Amg::new(&full, blocks, null, modes, &AmgOptions::default()).expect("AMG");
    let m = full.rows;
    let x: Vec<f64> = (0..m).map(|i| ((i * 7) % 13) as f64 - 6.0).collect();
    let mut y = vec![0.0; m];
    let (mut t_full, mut t_sym, mut c_full, mut c_sym) = (vec![], vec![], vec![], vec![]);
    let (mut t_block, mut c_block) = (vec![], vec![]);
    for _ in 0..15 {
        let t = Instant::now();
        full.mul_into(&x, &mut y);
        t_full.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        LinearOperator::mul_into(&sym, &x, &mut y);
        t_sym.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        amg.apply(&full, &x, &mut y);
        c_full.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        amg.apply(&sym, &x, &mut y);
        c_sym.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        blocked.mul_into(&x, &mut y);
        t_block.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        amg.apply(&blocked, &x, &mut y);
        c_block.push(t.elapsed().as_secs_f64());
    }
    println!("host: {}", maxillo_geometry::host::describe());
    println!(
        "N = {n}: {m} equations, {} entries ({:.0} MB both triangles, {:.0} MB upper, \
         {:.0} MB upper in 3 x 3 blocks)",
        full.nnz(),
        full.bytes() as f64 / 1e6,
        sym.bytes() as f64 / 1e6,
        blocked.bytes() as f64 / 1e6
    );
    println!(
        "  product: both triangles {:.1} ms, symmetric {:.1} ms, symmetric blocks {:.1} ms \
         (medians of 15)",
        1e3 * median_seconds(&mut t_full),
        1e3 * median_seconds(&mut t_sym),
        1e3 * median_seconds(&mut t_block)
    );
    println!(
        "  V-cycle: both triangles {:.1} ms, symmetric {:.1} ms, symmetric blocks {:.1} ms; \
         levels {:?}",
        1e3 * median_seconds(&mut c_full),
        1e3 * median_seconds(&mut c_sym),
        1e3 * median_seconds(&mut c_block),
        amg.sizes()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let element = value("--element").unwrap_or_else(|| "C3D8".into());
    let nu: f64 = value("--nu").and_then(|v| v.parse().ok()).unwrap_or(0.3);
    if let Some(i) = args.iter().position(|a| a == "--kernels") {
        kernels(args[i + 1].parse().expect("N"), &element, nu);
        return;
    }
    if let Some(i) = args.iter().position(|a| a == "--one") {
        let n = args[i + 1].parse().expect("N");
        one(n, &element, nu, &args[i + 2]);
        return;
    }
    let cg_only = args.iter().any(|a| a == "--cg-only");
    let sizes: Vec<usize> = args
        .iter()
        .enumerate()
        .filter(|(i, _)| *i == 0 || !args[i - 1].starts_with("--"))
        .filter_map(|(_, a)| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![10, 20]
    } else {
        sizes
    };
    println!("host: {}", maxillo_geometry::host::describe());
    println!("{element} block, nu = {nu}, E = 1000, bottom clamped, pressure 1 on top");
    println!(
        "{:>4} {:>9} {:>7} {:>6} {:>9} {:>8} {:>8} {:>9} {:>8} {:>8} {:>8}",
        "N",
        "dofs",
        "solver",
        "iters",
        "residual",
        "total s",
        "assemble",
        "factor/AMG",
        "solve",
        "peak MB",
        "note"
    );
    let exe = std::env::current_exe().expect("the bench knows its path");
    for n in sizes {
        let mut rows = Vec::new();
        let solvers: &[&str] = if cg_only { &["cg"] } else { &["direct", "cg"] };
        for solver in solvers {
            let out = Command::new(&exe)
                .args(["--one", &n.to_string(), solver, "--element", &element])
                .args(["--nu", &nu.to_string()])
                .output()
                .expect("run a child");
            let text = String::from_utf8_lossy(&out.stdout);
            let Some(line) = text.lines().find(|l| l.starts_with("RESULT ")) else {
                println!(
                    "{n:>4} {solver}: failed: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
                continue;
            };
            let f: Vec<&str> = line.split_whitespace().skip(1).collect();
            println!(
                "{:>4} {:>9} {:>7} {:>6} {:>9} {:>8} {:>8} {:>10} {:>8} {:>8} {:>8}",
                n, f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[9], f[12]
            );
            rows.push((
                f[4].parse::<f64>().unwrap_or(0.0),
                f[10].parse::<f64>().unwrap_or(0.0),
                f[11].parse::<f64>().unwrap_or(0.0),
            ));
        }
        if let [d, c] = rows[..] {
            println!(
                "     direct/cg time {:.2}x; corner displacement differs by {:.1e} of the largest",
                d.0 / c.0,
                (d.2 - c.2).abs() / d.1
            );
        }
    }
}
