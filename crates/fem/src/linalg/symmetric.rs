//! A symmetric matrix stored as its upper triangle by rows, multiplied by the symmetric
//! product (each stored entry read once, used for (i, j) and (j, i)): half the memory and
//! half the memory traffic of both triangles, for the conjugate-gradient iterations, whose
//! time is that of streaming the matrix.
//!
//! The rows are split into [`CHUNKS`] fixed ranges. A range computes its own rows and the
//! mirrored entries that fall inside it directly; those that fall below it (rows after
//! the range, within the matrix's bandwidth) go to the range's spill vector, added after
//! all ranges in range order, so results are bitwise identical for any thread count.

use rayon::prelude::*;

use super::csr::{CsrMatrix, LinearOperator};

/// Fixed row ranges of the product (block rows for [`super::block_symmetric`]).
pub(super) const CHUNKS: usize = 32;

/// The [`CHUNKS`] row ranges of an upper triangle with `n` rows (`row_ptr`, `col_idx`, by
/// row or by block row) and, for each, how many rows past its end its last columns reach
/// (the length of its spill vector, in rows).
pub(super) fn row_ranges(n: usize, row_ptr: &[usize], col_idx: &[u32]) -> (Vec<usize>, Vec<usize>) {
    let per = n.div_ceil(CHUNKS).max(1);
    let bounds: Vec<usize> = (0..=CHUNKS).map(|c| (c * per).min(n)).collect();
    let spill = (0..CHUNKS)
        .map(|c| {
            let end = bounds[c + 1];
            (bounds[c]..end)
                .filter_map(|i| col_idx[row_ptr[i]..row_ptr[i + 1]].last())
                .map(|&j| (j as usize + 1).saturating_sub(end))
                .max()
                .unwrap_or(0)
        })
        .collect();
    (bounds, spill)
}

/// The upper triangle (diagonal included) of a symmetric matrix, by rows; column indices
/// sorted within each row, the diagonal first.
#[derive(Clone, Debug, Default)]
pub struct SymmetricCsr {
    pub n: usize,
    row_ptr: Vec<usize>,
    col_idx: Vec<u32>,
    values: Vec<f64>,
    /// Row ranges: `bounds[c]..bounds[c + 1]`.
    bounds: Vec<usize>,
    /// Rows after its range that each range's mirrored entries reach.
    spill: Vec<usize>,
}

impl SymmetricCsr {
    /// The upper triangle of `a` (symmetric, both triangles stored), or `None` when the
    /// mirrored entries reach so far beyond their row ranges (a matrix of large
    /// bandwidth) that the spill vectors would cost more than the full matrix saves.
    pub fn from_full(a: &CsrMatrix) -> Option<SymmetricCsr> {
        let n = a.rows;
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0);
        let mut col_idx = Vec::with_capacity(a.nnz() / 2 + n);
        let mut values = Vec::with_capacity(a.nnz() / 2 + n);
        for i in 0..n {
            let (s, e) = (a.row_ptr[i], a.row_ptr[i + 1]);
            let lo = a.col_idx[s..e].partition_point(|&c| (c as usize) < i);
            col_idx.extend_from_slice(&a.col_idx[s + lo..e]);
            values.extend_from_slice(&a.values[s + lo..e]);
            row_ptr.push(col_idx.len());
        }
        let (bounds, spill) = row_ranges(n, &row_ptr, &col_idx);
        // Each spill vector is written and read once per product; the triangle saves the
        // strictly lower half of the entries (12 bytes each) per product.
        let spilled: usize = spill.iter().sum();
        if spilled * 16 > (a.nnz() - n) / 2 * 12 {
            return None;
        }
        Some(SymmetricCsr {
            n,
            row_ptr,
            col_idx,
            values,
            bounds,
            spill,
        })
    }

    /// Stored entries (one triangle with the diagonal).
    pub fn nnz(&self) -> usize {
        self.col_idx.len()
    }

    /// Bytes held by the arrays.
    pub fn bytes(&self) -> usize {
        self.row_ptr.len() * 8 + self.col_idx.len() * 4 + self.values.len() * 8
    }

    /// y = beta y + alpha A x.
    fn product(&self, alpha: f64, x: &[f64], beta: f64, y: &mut [f64]) {
        assert_eq!(x.len(), self.n);
        assert_eq!(y.len(), self.n);
        // Split y into the ranges (consecutive, so the split is by lengths).
        let mut pieces: Vec<&mut [f64]> = Vec::with_capacity(CHUNKS);
        let mut rest = &mut *y;
        for c in 0..CHUNKS {
            let (head, tail) = rest.split_at_mut(self.bounds[c + 1] - self.bounds[c]);
            pieces.push(head);
            rest = tail;
        }
        let spills: Vec<Vec<f64>> = pieces
            .into_par_iter()
            .enumerate()
            .map(|(c, piece)| {
                let (start, end) = (self.bounds[c], self.bounds[c + 1]);
                let mut local = vec![0.0; end - start];
                let mut spill = vec![0.0; self.spill[c]];
                for i in start..end {
                    let (a, b) = (self.row_ptr[i], self.row_ptr[i + 1]);
                    let xi = x[i];
                    let mut s = 0.0;
                    for p in a..b {
                        let j = self.col_idx[p] as usize;
                        let v = self.values[p];
                        s += v * x[j];
                        if j != i {
                            if j < end {
                                local[j - start] += v * xi;
                            } else {
                                spill[j - end] += v * xi;
                            }
                        }
                    }
                    local[i - start] += s;
                }
                if beta == 0.0 {
                    piece
                        .iter_mut()
                        .zip(&local)
                        .for_each(|(yi, l)| *yi = alpha * l);
                } else {
                    piece
                        .iter_mut()
                        .zip(&local)
                        .for_each(|(yi, l)| *yi = beta * *yi + alpha * l);
                }
                spill
            })
            .collect();
        for (c, spill) in spills.iter().enumerate() {
            let end = self.bounds[c + 1];
            y[end..end + spill.len()]
                .iter_mut()
                .zip(spill)
                .for_each(|(yi, s)| *yi += alpha * s);
        }
    }
}

impl LinearOperator for SymmetricCsr {
    fn size(&self) -> usize {
        self.n
    }

    fn mul_into(&self, x: &[f64], y: &mut [f64]) {
        self.product(1.0, x, 0.0, y);
    }

    fn mul_add(&self, alpha: f64, x: &[f64], y: &mut [f64]) {
        self.product(alpha, x, 1.0, y);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_product_matches_the_full_matrix() {
        // A banded symmetric matrix (bandwidth 40) of 5,000 rows.
        let n: usize = 5000;
        let mut row_ptr = vec![0];
        let (mut col_idx, mut values) = (Vec::new(), Vec::new());
        let entry = |i: usize, j: usize| {
            let (a, b) = (i.min(j), i.max(j));
            if a == b {
                50.0
            } else {
                1.0 + ((a * 13 + b * 7) % 17) as f64 / 9.0
            }
        };
        for i in 0..n {
            for j in i.saturating_sub(40)..(i + 41).min(n) {
                if (i + j) % 3 != 1 || i == j {
                    col_idx.push(j as u32);
                    values.push(entry(i, j));
                }
            }
            row_ptr.push(col_idx.len());
        }
        let full = CsrMatrix {
            rows: n,
            cols: n,
            row_ptr,
            col_idx,
            values,
        };
        let sym = SymmetricCsr::from_full(&full).expect("a banded matrix");
        assert_eq!(sym.nnz(), (full.nnz() + n) / 2);
        let x: Vec<f64> = (0..n).map(|i| ((i * 7) % 19) as f64 - 9.0).collect();
        let (mut y1, mut y2) = (vec![0.0; n], vec![3.0; n]);
        full.mul_into(&x, &mut y1);
        LinearOperator::mul_into(&sym, &x, &mut y2);
        for (a, b) in y1.iter().zip(&y2) {
            assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} {b}");
        }
        let mut z1 = vec![1.0; n];
        let mut z2 = z1.clone();
        full.mul_add(-0.5, &x, &mut z1);
        LinearOperator::mul_add(&sym, -0.5, &x, &mut z2);
        for (a, b) in z1.iter().zip(&z2) {
            assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} {b}");
        }
    }
}
