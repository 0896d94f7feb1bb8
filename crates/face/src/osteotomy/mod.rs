//! Orthognathic surgery on a face model (the paper's Figure 6): osteotomy plans
//! ([`plan`]), the bone segments they move, cut by planes placed on the model's
//! landmarks ([`segments`]), the clinical landmarks ([`landmarks`]), the predicted face
//! ([`predict`]) and the soft-to-hard tissue ratios checked against published ranges
//! ([`ratios`]).
//!
//! Units: mm, degrees in plans (radians inside), patient LPS coordinates.

pub mod boundary;
pub mod landmarks;
pub mod mucosa;
pub mod plan;
pub mod planner;
pub mod predict;
pub mod ratios;
pub mod segments;
mod twin;

pub use landmarks::Landmarks;
pub use plan::{Move, Pivot, Plan, PlanError, Segment};
pub use planner::Planner;
pub use predict::{Deformation, Kinematics, LandmarkMove, Prediction, RigidMotion, SurgeryModel};
pub use segments::Segments;

use maxillo_fem::solve::SolveError;

use crate::atlas::AtlasError;

/// Why a surgery could not be predicted.
#[derive(Debug, thiserror::Error)]
pub enum OsteotomyError {
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error("landmarks: {what}")]
    Landmark { what: String },
    #[error("the face model cannot be operated on: {what}")]
    Model { what: String },
    #[error(transparent)]
    Atlas(AtlasError),
    #[error(transparent)]
    Solve(#[from] SolveError),
    #[error(transparent)]
    Contact(#[from] maxillo_fem::contact::ContactError),
}
