//! maxillo-airway: the upper-airway model for sleep apnea (the paper's section IV), in SI
//! units (m, Pa, kg/m^3, s).
//!
//! - [`flow`]: quasi-steady 1D flow with flow separation ([`FlowSeparation`], eqs. 1-4);
//! - [`velum`]: the plane-strain FE velum after Figure 8 ([`Velum`], [`Geometry`]);
//! - [`coupling`]: the airflow load on the velum, recomputed from the current geometry
//!   ([`CoupledVelum`]);
//! - [`command`]: breathing commands (Figure 9);
//! - [`simulate`]: the time integration over a breath with its records and summary;
//! - [`clinical`]: critical closing pressure and CPAP level.

pub mod clinical;
pub mod command;
pub mod coupling;
pub mod flow;
pub mod simulate;
pub mod velum;

pub use command::Command;
pub use coupling::{CoupledVelum, Pressures};
pub use flow::FlowSeparation;
pub use simulate::{simulate, Setup, Simulation, Summary};
pub use velum::{Geometry, Resolution, Tissue, Velum};

use thiserror::Error;

/// Why an airway computation could not be done.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AirwayError {
    #[error("{0}")]
    Parameter(String),
    #[error("invalid velum geometry: {0}")]
    Geometry(String),
    #[error("invalid pressure trace: {0}")]
    Trace(String),
    #[error("the velum model cannot be built: {0}")]
    Model(String),
    #[error("the time integration failed: {0}")]
    Integrator(String),
    #[error("the quasi-static solution failed: {0}")]
    Static(String),
}

impl AirwayError {
    pub(crate) fn parameter(name: &str, value: f64, expected: &str) -> Self {
        AirwayError::Parameter(format!("{name} = {value} is invalid: expected {expected}"))
    }
}

/// Pascals per centimetre of water.
pub const PA_PER_CMH2O: f64 = 98.0665;
