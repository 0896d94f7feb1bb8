//! Sparse symmetric positive-definite systems: the upper-triangular CSC pattern, built once
//! per mesh, and faer's supernodal Cholesky with its symbolic analysis done once and reused
//! whenever only the values change (Newton iterations, time steps, load cases).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use thiserror::Error;

/// A failure of the sparse factorization.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SparseError {
    /// The matrix is not positive definite: the pivot of equation `equation` (original
    /// numbering) was not positive.
    #[error("the matrix is not positive definite (pivot of equation {equation})")]
    NotPositiveDefinite { equation: usize },
    #[error("symbolic factorization failed: {0}")]
    Symbolic(String),
}

/// The upper triangle of a symmetric sparsity pattern in compressed sparse columns, with
/// sorted row indices.
#[derive(Clone, Debug, Default)]
pub struct SymmetricPattern {
    pub n: usize,
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
}

impl SymmetricPattern {
    /// Number of stored entries (upper triangle with diagonal).
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Position of entry (row, col), row <= col, in the value array.
    #[inline]
    pub fn position(&self, row: usize, col: usize) -> Option<usize> {
        let (a, b) = (self.col_ptr[col], self.col_ptr[col + 1]);
        self.row_idx[a..b].binary_search(&row).ok().map(|p| a + p)
    }

    /// y = A x for the symmetric matrix whose upper triangle `values` holds.
    pub fn mul(&self, values: &[f64], x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.n];
        for j in 0..self.n {
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                let i = self.row_idx[p];
                y[i] += values[p] * x[j];
                if i != j {
                    y[j] += values[p] * x[i];
                }
            }
        }
        y
    }
}

/// Which fill-reducing ordering the factorization uses.
#[derive(Clone, Debug, PartialEq)]
pub enum Ordering {
    /// faer's approximate minimum degree.
    Amd,
    /// A given permutation: `new_index[old_equation]`.
    Custom(Vec<usize>),
}

/// A Cholesky solver for one pattern: symbolic analysis at construction, numeric
/// factorization per set of values.
pub struct CholeskySolver {
    pattern: SymmetricPattern,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    factored: bool,
    par: Par,
}

impl std::fmt::Debug for CholeskySolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CholeskySolver")
            .field("n", &self.pattern.n)
            .field("nnz_a", &self.pattern.nnz())
            .field("nnz_l", &self.l_values.len())
            .finish()
    }
}

impl CholeskySolver {
    /// Orders and analyses the pattern.
    ///
    /// # Errors
    /// [`SparseError::Symbolic`] if faer rejects the pattern (out of memory).
    pub fn analyse(
        pattern: SymmetricPattern,
        ordering: &Ordering,
        threads: usize,
    ) -> Result<Self, SparseError> {
        let n = pattern.n;
        let sym =
            SymbolicSparseColMatRef::new_checked(n, n, &pattern.col_ptr, None, &pattern.row_idx);
        let (fwd, inv): (Vec<usize>, Vec<usize>) = match ordering {
            Ordering::Custom(new_index) => {
                let mut fwd = vec![0usize; n];
                for (old, &new) in new_index.iter().enumerate() {
                    fwd[new] = old;
                }
                (fwd, new_index.clone())
            }
            Ordering::Amd => (Vec::new(), Vec::new()),
        };
        let ord = match ordering {
            Ordering::Amd => SymmetricOrdering::Amd,
            Ordering::Custom(_) => SymmetricOrdering::Custom(PermRef::new_checked(&fwd, &inv, n)),
        };
        let symbolic =
            factorize_symbolic_cholesky(sym, Side::Upper, ord, CholeskySymbolicParams::default())
                .map_err(|e| SparseError::Symbolic(format!("{e:?}")))?;
        let l_values = vec![0.0; symbolic.len_val()];
        let par = if threads > 1 {
            Par::rayon(threads)
        } else {
            Par::Seq
        };
        Ok(CholeskySolver {
            pattern,
            symbolic,
            l_values,
            factored: false,
            par,
        })
    }

    pub fn pattern(&self) -> &SymmetricPattern {
        &self.pattern
    }

    /// Stored entries of the factor L.
    pub fn factor_nnz(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Floating-point operations of one numeric factorization (sum of squared column
    /// counts of L), for GFLOP/s reports.
    pub fn factor_flops(&self) -> f64 {
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => {
                let mut flops = 0.0;
                for k in 0..s.n_supernodes() {
                    let w = s.supernode_end()[k] - s.supernode_begin()[k];
                    let r = s.supernode(k).pattern().len();
                    for c in 0..w {
                        let cnt = (w - c + r) as f64;
                        flops += cnt * cnt;
                    }
                }
                flops
            }
            SymbolicCholeskyRaw::Simplicial(s) => {
                let cp = s.col_ptr();
                (0..s.ncols())
                    .map(|j| ((cp[j + 1] - cp[j]) as f64).powi(2))
                    .sum()
            }
        }
    }

    /// Factors the matrix whose upper triangle (in this solver's pattern) is `values`.
    ///
    /// # Errors
    /// [`SparseError::NotPositiveDefinite`] with the equation (original numbering) whose
    /// pivot failed.
    pub fn factor(&mut self, values: &[f64]) -> Result<(), SparseError> {
        let n = self.pattern.n;
        let sym = SymbolicSparseColMatRef::new_checked(
            n,
            n,
            &self.pattern.col_ptr,
            None,
            &self.pattern.row_idx,
        );
        let a = SparseColMatRef::new(sym, values);
        let req = self
            .symbolic
            .factorize_numeric_llt_scratch::<f64>(self.par, Default::default());
        let mut mem = MemBuffer::new(req);
        let stack = MemStack::new(&mut mem);
        self.factored = false;
        let result = self.symbolic.factorize_numeric_llt(
            &mut self.l_values,
            a,
            Side::Upper,
            LltRegularization::default(),
            self.par,
            stack,
            Default::default(),
        );
        match result {
            Ok(_) => {
                self.factored = true;
                Ok(())
            }
            Err(faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index }) => {
                let equation = match self.symbolic.perm() {
                    Some(p) => p.arrays().0.get(index).copied().unwrap_or(index),
                    None => index,
                };
                Err(SparseError::NotPositiveDefinite { equation })
            }
        }
    }

    /// Solves A x = b in place with the last factorization.
    ///
    /// # Panics
    /// If no factorization succeeded yet, or `rhs` has the wrong length.
    pub fn solve_in_place(&self, rhs: &mut [f64]) {
        assert!(self.factored, "solve before a successful factorization");
        let n = self.pattern.n;
        assert_eq!(rhs.len(), n);
        let llt = LltRef::new(&self.symbolic, &self.l_values);
        let req = self.symbolic.solve_in_place_scratch::<f64>(1, self.par);
        let mut mem = MemBuffer::new(req);
        let stack = MemStack::new(&mut mem);
        let rhs_mat = MatMut::from_column_major_slice_mut(rhs, n, 1);
        llt.solve_in_place_with_conj(Conj::No, rhs_mat, self.par, stack);
    }
}
