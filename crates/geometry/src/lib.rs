//! Geometry shared by maxillo's imaging and registration: `[f64; 3]` vector helpers
//! ([`vec3`]), triangle meshes ([`TriMesh`]), the exact closest point on a triangle
//! ([`closest`]) and point-to-surface distance queries over a bounding-volume hierarchy
//! ([`SurfaceDistance`]).
//!
//! Units are the caller's (maxillo uses patient LPS millimetres throughout).

pub mod closest;
pub mod distance;
pub mod host;
pub mod mesh;
pub mod shapes;
pub mod vec3;

pub use closest::{closest_on_triangle, Feature, TriangleClosest};
pub use distance::{Closest, DistanceError, SurfaceDistance};
pub use mesh::{EdgeStats, TriMesh};
