//! Solvers: orderings, sparse Cholesky, rigid-body checks, the linear static driver.

pub mod linear;
pub mod ordering;
pub mod rigid;
pub mod sparse;

use thiserror::Error;

use crate::element::stiffness::ElementError;

/// Why a model could not be solved. Entities are named by their user labels.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolveError {
    #[error("element {element} ({kind}): {source}")]
    Element {
        element: u64,
        kind: String,
        source: ElementError,
    },
    #[error("element {element}: material {material} has no elastic constants (*ELASTIC)")]
    NoElastic { element: u64, material: String },
    #[error(
        "element {element}: gravity load needs a density, but material {material} has no *DENSITY"
    )]
    NoDensity { element: u64, material: String },
    #[error("element {element}: pressure on face {face}, but the element has faces 1 to {faces}")]
    BadFace {
        element: u64,
        face: usize,
        faces: usize,
    },
    #[error("a load is applied to node {node}, which belongs to no element")]
    LoadOnUnusedNode { node: u64 },
    #[error(
        "the model is not held against rigid-body motion: {motions} free (the part of {part_nodes} nodes containing node {node} needs more boundary conditions)"
    )]
    RigidBody {
        motions: String,
        node: u64,
        part_nodes: usize,
    },
    #[error("the stiffness matrix is singular at node {node}, dof {dof} (a mechanism or an unsupported part)")]
    Singular { node: u64, dof: usize },
    #[error("{0}")]
    Sparse(sparse::SparseError),
}
