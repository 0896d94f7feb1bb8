//! The summary of `face muscle`: what it solved, the largest displacement, the landmarks'
//! displacements, the solver and the validity checks.

use std::collections::BTreeMap;

use maxillo_face::atlas::AtlasParams;
use maxillo_face::contraction::MuscleSolution;
use maxillo_fem::solve::analysis::IncrementLog;
use maxillo_fem::validity::SmallStrainCheck;
use serde::Serialize;

/// What `face muscle` writes into `summary.json` (and returns).
#[derive(Debug, Clone, Serialize)]
pub struct MuscleSummary {
    pub units: &'static str,
    pub analysis: &'static str,
    pub force_distribution: &'static str,
    pub muscles: Vec<MuscleLoad>,
    pub params: AtlasParams,
    pub elements: usize,
    pub nodes: usize,
    pub max_displacement: f64,
    pub max_displacement_node: u64,
    pub profile_view: String,
    pub landmarks: BTreeMap<String, LandmarkMotion>,
    pub solver: Solver,
    pub small_strain_check: Option<SmallStrainCheck>,
    pub mesh_check: Option<MeshCheck>,
    pub warnings: Vec<String>,
    pub time_s: MuscleTimes,
    pub outputs: Vec<String>,
}

/// A muscle pulling: its element sets, force and activation.
#[derive(Debug, Clone, Serialize)]
pub struct MuscleLoad {
    pub name: String,
    pub sets: Vec<String>,
    pub force_n: f64,
    pub activation: f64,
}

/// A landmark node's position and displacement, mm.
#[derive(Debug, Clone, Serialize)]
pub struct LandmarkMotion {
    pub node: u64,
    pub position: [f64; 3],
    pub displacement: [f64; 3],
    pub magnitude: f64,
}

/// The mesh-sensitivity check: the same muscles on the atlas refined twice.
#[derive(Debug, Clone, Serialize)]
pub struct MeshCheck {
    pub refined_elements: usize,
    pub max_displacement_mm: f64,
    pub refined_max_displacement_mm: f64,
    pub relative_change: f64,
    pub mesh_sensitive: bool,
}

/// The solver's figures: one factorisation (linear) or Newton over increments.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum Solver {
    Linear {
        method: &'static str,
        ordering: String,
        dofs: usize,
        nonzeros: usize,
        factor_nonzeros: usize,
        factor_gflop: f64,
        time_s: SolverTimes,
    },
    Nonlinear {
        method: &'static str,
        ordering: String,
        dofs: usize,
        nonzeros: usize,
        factor_nonzeros: usize,
        increments: usize,
        iterations: usize,
        cutbacks: usize,
        increment_log: Vec<IncrementLog>,
        time_s: SolverTimes,
    },
}

/// Time per solver phase, s.
#[derive(Debug, Clone, Serialize)]
pub struct SolverTimes {
    pub assemble: f64,
    pub order: f64,
    pub symbolic: f64,
    pub factor: f64,
    pub solve: f64,
}

/// Time to build the atlas, to solve and to write, s.
#[derive(Debug, Clone, Serialize)]
pub struct MuscleTimes {
    pub generate: f64,
    pub solve: f64,
    pub write: f64,
}

/// The summary's analysis line and solver record.
pub(super) fn solver_summary(solution: &MuscleSolution) -> (&'static str, Solver) {
    match solution {
        MuscleSolution::Linear(st) => {
            let tm = &st.stats.timings;
            let st = &st.stats;
            (
                "linear static, small deformation; bone-attached nodes fixed",
                Solver::Linear {
                    method: "sparse supernodal Cholesky (faer)",
                    ordering: st.ordering.to_string(),
                    dofs: st.equations,
                    nonzeros: st.nonzeros,
                    factor_nonzeros: st.factor_nonzeros,
                    factor_gflop: st.factor_flops / 1e9,
                    time_s: SolverTimes {
                        assemble: tm.assemble,
                        order: tm.order,
                        symbolic: tm.symbolic,
                        factor: tm.factor,
                        solve: tm.solve,
                    },
                },
            )
        }
        MuscleSolution::Nonlinear(s) => {
            let tm = &s.timings;
            (
                "nonlinear static, large deformation (NLGEOM, total Lagrangian); passive skin neo-Hookean, muscles transversely isotropic hyperelastic about each element's fibre, with the linear laws' small-strain moduli; forces keep their reference directions; bone-attached nodes fixed",
                Solver::Nonlinear {
                    method: "Newton-Raphson with line search over load increments, sparse supernodal Cholesky (faer) per iteration",
                    ordering: s.ordering.to_string(),
                    dofs: s.equations,
                    nonzeros: s.nonzeros,
                    factor_nonzeros: s.factor_nonzeros,
                    increments: s.increments.len(),
                    iterations: s.increments.iter().map(|r| r.iterations).sum(),
                    cutbacks: s.increments.iter().map(|r| r.cutbacks).sum(),
                    increment_log: s.increments.iter().map(IncrementLog::from).collect(),
                    time_s: SolverTimes {
                        assemble: tm.assemble,
                        order: tm.order,
                        symbolic: tm.symbolic,
                        factor: tm.factor,
                        solve: tm.solve,
                    },
                },
            )
        }
    }
}
