//! `maxillo example ...`: the paper's worked examples.
//!
//! `square-block` reproduces Figures 1 and 2 of the paper (section II): a soft square of
//! 40 x 40 mm laid on a horizontal plane (lower nodes fixed) and loaded by vertical forces
//! on its top nodes, plane strain, small deformation. Figure 1 compares E = 60 kPa with
//! E = 6 kPa at nu = 0.49; Figure 2 compares nu = 0.49 with nu = 0.2 at E = 6 kPa.
//!
//! Run: `maxillo example square-block --out square-block`. Expect a top-centre deflection
//! about ten times larger at 6 kPa than at 60 kPa, and at nu = 0.2 a smaller lateral bulge
//! and a larger deflection than at nu = 0.49.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Result};
use clap::Subcommand;
use maxillo_fem::element::ElementType;
use maxillo_fem::generate;
use maxillo_fem::material::Material;
use maxillo_fem::model::{ElementSection, Model, NodalLoad, Prescribed, Step};
use maxillo_fem::solve::linear::{solve_static, Options};
use serde::Serialize;

use crate::output;
use crate::plot::{self, MeshPanel};
use crate::results;

#[derive(Subcommand, Debug)]
pub enum Example {
    /// The paper's Figures 1-2: a soft square on a plane under vertical forces.
    SquareBlock(SquareBlockArgs),
}

#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct SquareBlockArgs {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Side of the square, mm.
    #[arg(long, default_value_t = 40.0)]
    pub size: f64,
    /// Elements per side.
    #[arg(long, default_value_t = 20)]
    pub divisions: usize,
    /// Total downward force on the top edge, N (per mm of thickness); the default deforms
    /// the soft case by about 10%, the paper's small-deformation limit.
    #[arg(long, default_value_t = 0.035)]
    pub force: f64,
    /// Element type (plane strain): CPE4, CPE4H, CPE8, CPE8H, ...
    #[arg(long, default_value = "CPE4")]
    pub element: String,
}

pub fn run(ex: &Example) -> Result<()> {
    match ex {
        Example::SquareBlock(args) => {
            let s = square_block(args)?;
            for c in &s.cases {
                println!(
                    "square block {}: top centre u_y = {:.4} mm, largest strain {:.1}%",
                    c.case, c.top_centre_uy_mm, c.max_principal_strain_percent
                );
            }
            Ok(())
        }
    }
}

/// One case of the example.
struct Case {
    name: &'static str,
    young_kpa: f64,
    poisson: f64,
}

const CASES: [Case; 3] = [
    Case {
        name: "E60k_nu049",
        young_kpa: 60.0,
        poisson: 0.49,
    },
    Case {
        name: "E6k_nu049",
        young_kpa: 6.0,
        poisson: 0.49,
    },
    Case {
        name: "E6k_nu02",
        young_kpa: 6.0,
        poisson: 0.2,
    },
];

/// Builds the block model for one case (mm, N, MPa).
pub fn square_block_model(args: &SquareBlockArgs, young_mpa: f64, poisson: f64) -> Result<Model> {
    let Some(kind) = ElementType::from_abaqus(&args.element) else {
        bail!("unknown element type {:?}; plane strain types: CPE3 CPE4 CPE6 CPE8 (suffix H for hybrid, CPE4I)", args.element);
    };
    if kind.shape.dim() != 2 {
        bail!("--element {} is not a plane element", args.element);
    }
    if args.size.is_nan()
        || args.size <= 0.0
        || args.divisions == 0
        || args.divisions > 2000
        || !args.force.is_finite()
    {
        bail!("--size must be > 0 and --divisions between 1 and 2000, --force finite");
    }
    let n = args.divisions;
    let mesh = generate::block(kind, [n, n, 1], [args.size, args.size, 0.0]);
    let material = Material::isotropic("TISSUE", young_mpa, poisson)?;
    let ne = mesh.elements.len();
    let mut step = Step::new_static("LOAD");
    let top: Vec<usize> = (0..mesh.num_nodes())
        .filter(|&i| (mesh.coords[i][1] - args.size).abs() < 1e-9)
        .collect();
    for i in 0..mesh.num_nodes() {
        if mesh.coords[i][1].abs() < 1e-9 {
            for dof in 0..2 {
                step.prescribed.push(Prescribed {
                    node: i,
                    dof,
                    value: 0.0,
                });
            }
        }
    }
    for &i in &top {
        step.nodal_loads.push(NodalLoad {
            node: i,
            dof: 1,
            value: -args.force / top.len() as f64,
        });
    }
    let mut model = Model {
        heading: format!(
            "square block {} mm, {} {}x{}, E = {} MPa, nu = {}",
            args.size, kind, n, n, young_mpa, poisson
        ),
        mesh,
        materials: vec![material],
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
    };
    model.node_sets.insert("TOP".into(), top);
    Ok(model)
}

/// What `example square-block` writes into `summary.json` (and returns).
#[derive(Debug, Clone, Serialize)]
pub struct SquareBlockSummary {
    pub example: &'static str,
    pub units: Units,
    pub inputs: Inputs,
    pub cases: Vec<CaseResult>,
    pub warnings: Vec<String>,
    pub picture: &'static str,
    pub wall_time_s: f64,
}

/// The units of the example.
#[derive(Debug, Clone, Serialize)]
pub struct Units {
    pub length: &'static str,
    pub force: &'static str,
    pub stress: &'static str,
}

/// The square, its mesh and its load.
#[derive(Debug, Clone, Serialize)]
pub struct Inputs {
    pub size_mm: f64,
    pub divisions: usize,
    pub force_n: f64,
    pub element: String,
    pub boundary: &'static str,
}

/// One material case of the figures.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    pub case: &'static str,
    pub young_kpa: f64,
    pub poisson: f64,
    pub vtu: String,
    pub top_centre_uy_mm: f64,
    pub top_corner_ux_mm: f64,
    pub max_displacement_mm: f64,
    pub max_displacement_node: u64,
    pub max_principal_strain_percent: f64,
    pub max_rotation_rad: f64,
    pub inverted_elements: usize,
}

/// Runs the example; returns the summary.
pub fn square_block(args: &SquareBlockArgs) -> Result<SquareBlockSummary> {
    let t0 = Instant::now();
    let mut solved = Vec::new();
    for case in &CASES {
        let model = square_block_model(args, case.young_kpa * 1e-3, case.poisson)?;
        let step = model.steps[0].clone();
        let sol = solve_static(&model, &step, &Options::default())?;
        solved.push((case, model, sol));
    }
    output::ensure_dir(&args.out)?;
    let mut cases = Vec::new();
    let mut warnings = Vec::new();
    for (case, model, sol) in &solved {
        let (check, w) = results::small_strain_warnings(model, &sol.u, case.name);
        warnings.extend(w);
        let file = format!("{}.vtu", case.name);
        results::write_static_vtu(&args.out.join(&file), model, sol)?;
        let centre = (0..model.mesh.num_nodes())
            .filter(|&i| (model.mesh.coords[i][1] - args.size).abs() < 1e-9)
            .min_by(|&a, &b| {
                let da = (model.mesh.coords[a][0] - args.size / 2.0).abs();
                let db = (model.mesh.coords[b][0] - args.size / 2.0).abs();
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        let (umax, node) = results::max_displacement(model, sol);
        let corner = (0..model.mesh.num_nodes())
            .find(|&i| {
                (model.mesh.coords[i][1] - args.size).abs() < 1e-9
                    && model.mesh.coords[i][0].abs() < 1e-9
            })
            .unwrap_or(0);
        cases.push(CaseResult {
            case: case.name,
            young_kpa: case.young_kpa,
            poisson: case.poisson,
            vtu: file,
            top_centre_uy_mm: sol.u[centre * 2 + 1],
            top_corner_ux_mm: sol.u[corner * 2],
            max_displacement_mm: umax,
            max_displacement_node: node,
            max_principal_strain_percent: 100.0 * check.max_strain,
            max_rotation_rad: check.max_rotation,
            inverted_elements: check.inverted_elements.len(),
        });
    }
    let panel = |i: usize, title: &str| {
        let (_, model, sol) = &solved[i];
        MeshPanel {
            title: title.to_string(),
            reference: results::edge_polylines(model, None),
            deformed: results::edge_polylines(model, Some(&sol.u)),
        }
    };
    let panels = [
        panel(0, "Fig. 1: E = 60 kPa, nu = 0.49"),
        panel(1, "Fig. 1: E = 6 kPa, nu = 0.49"),
        panel(1, "Fig. 2: nu = 0.49, E = 6 kPa"),
        panel(2, "Fig. 2: nu = 0.2, E = 6 kPa"),
    ];
    plot::mesh_panels(
        &args.out.join("square_block.png"),
        &panels,
        2,
        &format!(
            "Soft square on a plane: {}, {} N on top, true scale (grey: reference)",
            if args.element.to_ascii_uppercase().starts_with("CPS") {
                "plane stress"
            } else {
                "plane strain"
            },
            args.force
        ),
    )?;
    let summary = SquareBlockSummary {
        example: "square-block",
        units: Units {
            length: "mm",
            force: "N",
            stress: "MPa",
        },
        inputs: Inputs {
            size_mm: args.size,
            divisions: args.divisions,
            force_n: args.force,
            element: args.element.to_uppercase(),
            boundary: "bottom nodes fixed in x and y; equal downward forces on every top node",
        },
        cases,
        warnings,
        picture: "square_block.png",
        wall_time_s: t0.elapsed().as_secs_f64(),
    };
    output::write_json(&args.out.join("summary.json"), &summary)?;
    Ok(summary)
}
