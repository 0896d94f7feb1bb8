//! Sparse linear algebra: the symmetric pattern, fill-reducing orderings, faer's
//! supernodal Cholesky with its symbolic analysis reused across factorizations, and the
//! iterative alternative: conjugate gradients preconditioned by smoothed-aggregation
//! algebraic multigrid.

pub mod amg;
pub mod block;
pub mod block_symmetric;
pub mod cg;
pub mod cholesky;
pub mod csr;
pub mod ordering;
pub mod pattern;
pub mod smoother;
pub mod symmetric;

pub use amg::{Amg, AmgOptions};
pub use block_symmetric::BlockSymmetric;
pub use cg::{CgOptions, CgOutcome};
pub use cholesky::{CholeskySolver, Ordering, Precision, SolveInfo};
pub use csr::{CsrMatrix, LinearOperator};
pub use pattern::SymmetricPattern;
pub use symmetric::SymmetricCsr;

/// A failure of the sparse factorization.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SparseError {
    /// The matrix is not positive definite: the pivot of equation `equation` (original
    /// numbering) was not positive.
    #[error("the matrix is not positive definite (pivot of equation {equation})")]
    NotPositiveDefinite { equation: usize },
    /// The indefinite (LDL^T) factorization met a zero pivot at equation `equation`
    /// (original numbering): the matrix is singular.
    #[error("the matrix is singular (zero pivot of equation {equation})")]
    Singular { equation: usize },
    #[error("symbolic factorization failed: {0}")]
    Symbolic(String),
}
