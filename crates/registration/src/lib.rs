//! Rigid and elastic registration of finite-element meshes to surfaces ("Mesh-Matching",
//! Couteau, Payan and Lavallee, J Biomech 2000), element-validity checks and repair.
//!
//! The crate knows points, node sets, cells (linear hexahedra and wedges) and surfaces,
//! not faces. Units are those of the input (maxillo: patient LPS millimetres).
//!
//! # Method
//!
//! 1. **Initial alignment** ([`matching::align`]): a similarity `S(x) = s R x + t`. Trimmed
//!    iterative closest points with scale ([`similarity::icp`], Umeyama's closed form each
//!    iteration, the worst 10 % of pairs dropped) from three starts: the identity, the
//!    centroid translation, and the principal axes ([`similarity::principal_alignment`],
//!    with the axis signs that give the rotation closest to the identity, so the result
//!    stays in the same patient frame); the lowest trimmed RMS wins. With landmark
//!    correspondences, [`similarity::umeyama`] gives `S` directly
//!    ([`matching::MatchOptions::initial`]).
//! 2. **Elastic registration** ([`matching::elastic`]): `T(x) = y + sum_l D_l(y)`,
//!    `y = S(x)`, with `D_l` cubic B-spline free-form deformations on lattices of spacing
//!    40, 20, 10, 5 mm fitted one after the other ([`ffd`]). Each level minimises the sum
//!    `sum_g w_g / N_g sum_{i in g} d_g(T(x_i))^2`, plus `sum_p w_p |T(s_p) - t_p|^2`,
//!    plus `lambda_l R(c_l)`, by Gauss-Newton with a backtracking line search ([`elastic`]);
//!    `d_g` is the exact distance to group `g`'s target surface (closest point on a
//!    bounding-volume hierarchy, [`maxillo_geometry::SurfaceDistance`]), whose gradient is
//!    the unit vector from the closest point; the optional point correspondences
//!    `(s_p, t_p)` ([`Correspondence`], e.g. landmarks found on the target) pin what
//!    distances leave free (sliding along the surface); `R` is the thin-plate bending
//!    energy of the control displacements (second differences, [`regulariser`]; a
//!    membrane energy is available), which leaves affine maps free so a face that is
//!    longer or wider than the model costs nothing. The normal equations are solved
//!    matrix-free by Jacobi-preconditioned conjugate gradients.
//! 3. **All nodes** follow `T`; cell directions (muscle fibres) are mapped by the analytic
//!    deformation gradient `F = (I + sum_l grad D_l) s R` at the cell centroid and
//!    renormalised.
//! 4. **Validity** ([`elements`]): det J at every corner and integration point and the
//!    corner scaled Jacobian of every cell; cells inverted or below a floor are repaired
//!    ([`repair`]) by moving their nodes (free nodes freely, group nodes sliding on their
//!    target surface).
//!
//! # Where this goes past Couteau et al.
//!
//! - Couteau's octree-spline transform is fitted to a precomputed distance map with
//!   Levenberg-Marquardt; here distances are exact point-to-triangle distances from a
//!   hierarchy (no map discretisation error, no map memory for a whole-head CT).
//! - Several node groups, each with its own target surface and weight (skin nodes to the
//!   skin, bone-attached nodes to the skull), are fitted by one smooth transform, so the
//!   inner layers between them follow consistently.
//! - Point correspondences are fitted with the surfaces by the same transform, so
//!   features the surfaces alone do not fix (the lips' height on a flat profile) can be
//!   pinned.
//! - A symmetric term (target samples near the deformed source surface pulled onto it,
//!   interior points only, normals compatible, reciprocal closest points) is implemented
//!   ([`ElasticOptions::symmetric_weight`]) but off by default: with a source surface of
//!   ~10 mm facets the chordal gap between the facets and a curved target biases it, and
//!   target regions next to the source's border (under the chin) drag the source; on the
//!   synthetic patients it made landmark errors worse (up to 14 mm) and took 10x longer.
//! - The initial similarity is estimated with scale and trimmed, robust to the target
//!   covering more than the source (a whole head against a face model).
//! - Element validity is checked at the integration points as well as the corners and
//!   inverted or poor elements are repaired, instead of only reported.

pub mod elastic;
pub mod elements;
pub mod ffd;
pub mod matching;
pub mod regulariser;
pub mod repair;
pub mod similarity;

pub use elastic::{Correspondence, ElasticOptions, Group, LevelReport};
pub use elements::{boundary_triangles, jacobians, scaled_jacobian, Cell, CellKind, CellQuality};
pub use ffd::{ElasticTransform, Lattice};
pub use matching::{
    align, mesh_matching, surface, GroupStats, MatchInput, MatchOptions, MatchReport, MeshMatch,
    Timings,
};
pub use regulariser::Smoothness;
pub use repair::{invalid_cells, repair, NodeConstraint, RepairOptions, RepairReport};
pub use similarity::{icp, umeyama, IcpOptions, Similarity};

/// Why a registration could not be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MatchError {
    #[error("no node group to match")]
    NoGroups,
    #[error("node group {group} is empty")]
    EmptyGroup { group: String },
    #[error("node group {group} names node {node}, but there are {nodes} nodes")]
    NodeOutOfRange {
        group: String,
        node: usize,
        nodes: usize,
    },
    #[error("node {node} has a non-finite coordinate")]
    NonFinite { node: usize },
    #[error("cell {cell} names node {node}, which does not exist")]
    CellNode { cell: usize, node: usize },
    #[error("cell {cell} has {found} nodes, expected {expected}")]
    CellArity {
        cell: usize,
        expected: usize,
        found: usize,
    },
    #[error("{directions} directions given for {cells} cells")]
    Directions { directions: usize, cells: usize },
    #[error("the target surfaces do not overlap the model: after the best initial alignment only {:.0} % of its matched nodes lie within {distance} mm of their surface ({:.0} % required)", 100.0 * fraction, 100.0 * required)]
    NoOverlap {
        fraction: f64,
        required: f64,
        distance: f64,
    },
    #[error("surface {name}: {source}")]
    Surface {
        name: String,
        source: maxillo_geometry::DistanceError,
    },
    #[error("option {name} = {value} is invalid: expected {expected}")]
    BadOption {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
}
