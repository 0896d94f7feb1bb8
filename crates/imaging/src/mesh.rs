//! Triangle surface meshes and their measures: [`maxillo_geometry::mesh`], re-exported.

pub use maxillo_geometry::mesh::*;
pub(crate) use maxillo_geometry::vec3::{cross, dot, normalize, sub};
