//! Sparse matrices in compressed sparse rows, both triangles stored: the operators of the
//! multigrid hierarchy (stiffness, prolongation, restriction) and their products.
//!
//! Products and sums over rows run in fixed-size chunks on the rayon pool and are combined
//! in chunk order, so results are bitwise identical for any thread count.

use rayon::prelude::*;

use super::pattern::SymmetricPattern;

/// Rows per parallel task of the products.
const ROWS_PER_TASK: usize = 512;
/// Entries per parallel task of the vector reductions.
const ENTRIES_PER_TASK: usize = 8192;
/// Fixed row ranges of [`CsrMatrix::mul_transpose_into`].
const TRANSPOSE_CHUNKS: usize = 8;

/// What conjugate gradients and the smoothers need of a square matrix.
pub trait LinearOperator: Sync {
    /// Rows (= columns).
    fn size(&self) -> usize;
    /// y = A x.
    fn mul_into(&self, x: &[f64], y: &mut [f64]);
    /// y += alpha A x.
    fn mul_add(&self, alpha: f64, x: &[f64], y: &mut [f64]);
}

impl LinearOperator for CsrMatrix {
    fn size(&self) -> usize {
        self.rows
    }

    fn mul_into(&self, x: &[f64], y: &mut [f64]) {
        CsrMatrix::mul_into(self, x, y);
    }

    fn mul_add(&self, alpha: f64, x: &[f64], y: &mut [f64]) {
        CsrMatrix::mul_add(self, alpha, x, y);
    }
}

/// A general sparse matrix by rows; column indices sorted within each row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CsrMatrix {
    pub rows: usize,
    pub cols: usize,
    pub row_ptr: Vec<usize>,
    pub col_idx: Vec<u32>,
    pub values: Vec<f64>,
}

impl CsrMatrix {
    /// The full symmetric matrix whose lower triangle (by columns) `pattern` and `values`
    /// hold.
    ///
    /// # Panics
    /// If `values` does not match the pattern.
    pub fn from_symmetric(pattern: &SymmetricPattern, values: &[f64]) -> Self {
        assert_eq!(values.len(), pattern.nnz());
        let n = pattern.n;
        // Row r holds column r of the triangle (columns >= r) and the entries (r, c), c < r,
        // of the earlier columns.
        let mut count = vec![0usize; n];
        for j in 0..n {
            count[j] += pattern.col_ptr[j + 1] - pattern.col_ptr[j];
            for p in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
                let i = pattern.row_idx[p] as usize;
                if i != j {
                    count[i] += 1;
                }
            }
        }
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0);
        for c in &count {
            row_ptr.push(row_ptr.last().copied().unwrap_or(0) + c);
        }
        let nnz = row_ptr[n];
        let mut col_idx = vec![0u32; nnz];
        let mut vals = vec![0.0; nnz];
        let mut next: Vec<usize> = row_ptr[..n].to_vec();
        for j in 0..n {
            let (a, b) = (pattern.col_ptr[j], pattern.col_ptr[j + 1]);
            // The upper part of row j closes the row: it is column j of the triangle.
            let start = row_ptr[j + 1] - (b - a);
            col_idx[start..row_ptr[j + 1]].copy_from_slice(&pattern.row_idx[a..b]);
            vals[start..row_ptr[j + 1]].copy_from_slice(&values[a..b]);
            for p in a..b {
                let i = pattern.row_idx[p] as usize;
                if i != j {
                    col_idx[next[i]] = j as u32;
                    vals[next[i]] = values[p];
                    next[i] += 1;
                }
            }
        }
        CsrMatrix {
            rows: n,
            cols: n,
            row_ptr,
            col_idx,
            values: vals,
        }
    }

    /// Stored entries.
    pub fn nnz(&self) -> usize {
        self.col_idx.len()
    }

    /// Bytes held by the arrays.
    pub fn bytes(&self) -> usize {
        self.row_ptr.len() * 8 + self.col_idx.len() * 4 + self.values.len() * 8
    }

    /// The diagonal (zero where no entry is stored).
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.rows)
            .map(|i| {
                let (a, b) = (self.row_ptr[i], self.row_ptr[i + 1]);
                self.col_idx[a..b]
                    .binary_search(&(i as u32))
                    .map_or(0.0, |p| self.values[a + p])
            })
            .collect()
    }

    /// y = A x.
    ///
    /// # Panics
    /// If the lengths do not match the matrix.
    pub fn mul_into(&self, x: &[f64], y: &mut [f64]) {
        assert_eq!(x.len(), self.cols);
        assert_eq!(y.len(), self.rows);
        y.par_chunks_mut(ROWS_PER_TASK)
            .enumerate()
            .for_each(|(c, chunk)| {
                let start = c * ROWS_PER_TASK;
                for (k, yi) in chunk.iter_mut().enumerate() {
                    let i = start + k;
                    let (a, b) = (self.row_ptr[i], self.row_ptr[i + 1]);
                    let mut s = 0.0;
                    for p in a..b {
                        s += self.values[p] * x[self.col_idx[p] as usize];
                    }
                    *yi = s;
                }
            });
    }

    /// y += alpha A x.
    ///
    /// # Panics
    /// If the lengths do not match the matrix.
    pub fn mul_add(&self, alpha: f64, x: &[f64], y: &mut [f64]) {
        assert_eq!(x.len(), self.cols);
        assert_eq!(y.len(), self.rows);
        y.par_chunks_mut(ROWS_PER_TASK)
            .enumerate()
            .for_each(|(c, chunk)| {
                let start = c * ROWS_PER_TASK;
                for (k, yi) in chunk.iter_mut().enumerate() {
                    let i = start + k;
                    let mut s = 0.0;
                    for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                        s += self.values[p] * x[self.col_idx[p] as usize];
                    }
                    *yi += alpha * s;
                }
            });
    }

    /// y = A^T x, without forming the transpose: the rows are split into
    /// [`TRANSPOSE_CHUNKS`] fixed ranges, each summed into its own copy of y on the rayon
    /// pool, and the copies are added in range order (bitwise identical for any thread
    /// count). Meant for the restriction P^T of the multigrid hierarchy, whose result is
    /// the short coarse vector.
    ///
    /// # Panics
    /// If the lengths do not match the matrix.
    pub fn mul_transpose_into(&self, x: &[f64], y: &mut [f64]) {
        assert_eq!(x.len(), self.rows);
        assert_eq!(y.len(), self.cols);
        let per = self.rows.div_ceil(TRANSPOSE_CHUNKS).max(1);
        let parts: Vec<Vec<f64>> = (0..TRANSPOSE_CHUNKS)
            .into_par_iter()
            .map(|c| {
                let mut part = vec![0.0; self.cols];
                let (start, end) = ((c * per).min(self.rows), ((c + 1) * per).min(self.rows));
                for i in start..end {
                    let xi = x[i];
                    for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                        part[self.col_idx[p] as usize] += self.values[p] * xi;
                    }
                }
                part
            })
            .collect();
        y.iter_mut().for_each(|v| *v = 0.0);
        for part in parts {
            y.iter_mut().zip(part).for_each(|(yi, v)| *yi += v);
        }
    }

    /// The transpose.
    pub fn transpose(&self) -> CsrMatrix {
        let mut count = vec![0usize; self.cols + 1];
        for &c in &self.col_idx {
            count[c as usize + 1] += 1;
        }
        for j in 0..self.cols {
            count[j + 1] += count[j];
        }
        let row_ptr = count.clone();
        let mut next = count;
        let mut col_idx = vec![0u32; self.nnz()];
        let mut values = vec![0.0; self.nnz()];
        for i in 0..self.rows {
            for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                let j = self.col_idx[p] as usize;
                col_idx[next[j]] = i as u32;
                values[next[j]] = self.values[p];
                next[j] += 1;
            }
        }
        CsrMatrix {
            rows: self.cols,
            cols: self.rows,
            row_ptr,
            col_idx,
            values,
        }
    }

    /// The product A B (Gustavson's row-by-row algorithm, rows in parallel). The row
    /// chunks are computed [`super::block::TASKS_PER_GROUP`] at a time and appended to the
    /// result, so the chunks' own buffers never hold more than one group beside it.
    ///
    /// # Panics
    /// If the inner dimensions differ.
    pub fn multiply(&self, b: &CsrMatrix) -> CsrMatrix {
        assert_eq!(self.cols, b.rows);
        let (row_ptr, col_idx, values) = super::block::rows_by_tasks(
            self.rows,
            ROWS_PER_TASK,
            || vec![usize::MAX; b.cols],
            |marker, start, _| self.multiply_rows(b, marker, start),
        );
        CsrMatrix {
            rows: self.rows,
            cols: b.cols,
            row_ptr,
            col_idx,
            values,
        }
    }

    /// Rows `start..start + ROWS_PER_TASK` of A B: their lengths, columns and values.
    fn multiply_rows(
        &self,
        b: &CsrMatrix,
        marker: &mut [usize],
        start: usize,
    ) -> (Vec<usize>, Vec<u32>, Vec<f64>) {
        let end = (start + ROWS_PER_TASK).min(self.rows);
        let mut lens = Vec::with_capacity(end - start);
        let mut cols: Vec<u32> = Vec::new();
        let mut vals: Vec<f64> = Vec::new();
        let mut order: Vec<(u32, f64)> = Vec::new();
        for i in start..end {
            let row_start = cols.len();
            for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                let k = self.col_idx[p] as usize;
                let a = self.values[p];
                for q in b.row_ptr[k]..b.row_ptr[k + 1] {
                    let j = b.col_idx[q] as usize;
                    let m = marker[j];
                    if m != usize::MAX && m >= row_start {
                        vals[m] += a * b.values[q];
                    } else {
                        marker[j] = cols.len();
                        cols.push(j as u32);
                        vals.push(a * b.values[q]);
                    }
                }
            }
            order.clear();
            order.extend(
                cols[row_start..]
                    .iter()
                    .copied()
                    .zip(vals[row_start..].iter().copied()),
            );
            order.sort_unstable_by_key(|e| e.0);
            for (k, (c, v)) in order.iter().enumerate() {
                cols[row_start + k] = *c;
                vals[row_start + k] = *v;
                marker[*c as usize] = usize::MAX;
            }
            lens.push(cols.len() - row_start);
        }
        (lens, cols, vals)
    }

    /// Rows `first..last` of the transpose (columns `first..last` of this matrix), found
    /// by one pass over the rows: a slice of the transpose without forming all of it.
    pub fn transpose_rows(&self, first: usize, last: usize) -> CsrMatrix {
        let mut count = vec![0usize; last - first + 1];
        for &c in &self.col_idx {
            let c = c as usize;
            if c >= first && c < last {
                count[c - first + 1] += 1;
            }
        }
        for j in 0..last - first {
            count[j + 1] += count[j];
        }
        let row_ptr = count.clone();
        let mut next = count;
        let nnz = row_ptr[last - first];
        let mut col_idx = vec![0u32; nnz];
        let mut values = vec![0.0; nnz];
        for i in 0..self.rows {
            let (a, b) = (self.row_ptr[i], self.row_ptr[i + 1]);
            let cols = &self.col_idx[a..b];
            // Columns are sorted within a row: the range's entries are consecutive.
            let lo = cols.partition_point(|&c| (c as usize) < first);
            let hi = cols.partition_point(|&c| (c as usize) < last);
            for p in a + lo..a + hi {
                let j = self.col_idx[p] as usize - first;
                col_idx[next[j]] = i as u32;
                values[next[j]] = self.values[p];
                next[j] += 1;
            }
        }
        CsrMatrix {
            rows: last - first,
            cols: self.rows,
            row_ptr,
            col_idx,
            values,
        }
    }

    /// The lower triangle by columns (= the upper triangle by rows) of a symmetric matrix,
    /// for the direct solver.
    pub fn upper_pattern(&self) -> (SymmetricPattern, Vec<f64>) {
        let mut col_ptr = Vec::with_capacity(self.rows + 1);
        col_ptr.push(0);
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        for i in 0..self.rows {
            for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                if self.col_idx[p] as usize >= i {
                    row_idx.push(self.col_idx[p]);
                    values.push(self.values[p]);
                }
            }
            col_ptr.push(row_idx.len());
        }
        (
            SymmetricPattern {
                n: self.rows,
                col_ptr,
                row_idx,
            },
            values,
        )
    }
}

/// The dot product, summed in fixed chunks (deterministic for any thread count).
pub fn dot(x: &[f64], y: &[f64]) -> f64 {
    let parts: Vec<f64> = x
        .par_chunks(ENTRIES_PER_TASK)
        .zip(y.par_chunks(ENTRIES_PER_TASK))
        .map(|(a, b)| a.iter().zip(b).map(|(u, v)| u * v).sum())
        .collect();
    parts.iter().sum()
}

/// The Euclidean norm.
pub fn norm(x: &[f64]) -> f64 {
    dot(x, x).sqrt()
}

/// y = a x + b y, in parallel.
pub fn axpby(a: f64, x: &[f64], b: f64, y: &mut [f64]) {
    y.par_chunks_mut(ENTRIES_PER_TASK)
        .zip(x.par_chunks(ENTRIES_PER_TASK))
        .for_each(|(ys, xs)| {
            for (yi, xi) in ys.iter_mut().zip(xs) {
                *yi = a * xi + b * *yi;
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rectangular matrix with a deterministic irregular pattern.
    fn sample(rows: usize, cols: usize) -> CsrMatrix {
        let mut row_ptr = vec![0];
        let (mut col_idx, mut values) = (Vec::new(), Vec::new());
        for i in 0..rows {
            for j in 0..cols {
                if (i * 7 + j * 3) % 5 < 2 {
                    col_idx.push(j as u32);
                    values.push(1.0 + ((i * 31 + j * 17) % 13) as f64 / 7.0);
                }
            }
            row_ptr.push(col_idx.len());
        }
        CsrMatrix {
            rows,
            cols,
            row_ptr,
            col_idx,
            values,
        }
    }

    #[test]
    fn transposed_product_and_slices_of_the_transpose_match_the_transpose() {
        let a = sample(3000, 70);
        let t = a.transpose();
        let x: Vec<f64> = (0..a.rows).map(|i| (i % 11) as f64 - 5.0).collect();
        let (mut y, mut z) = (vec![0.0; a.cols], vec![1.0; a.cols]);
        t.mul_into(&x, &mut y);
        a.mul_transpose_into(&x, &mut z);
        for (u, v) in y.iter().zip(&z) {
            assert!((u - v).abs() <= 1e-12 * u.abs().max(1.0));
        }
        let mut joined = CsrMatrix {
            rows: 0,
            cols: a.rows,
            row_ptr: vec![0],
            ..CsrMatrix::default()
        };
        for first in (0..a.cols).step_by(16) {
            let s = a.transpose_rows(first, (first + 16).min(a.cols));
            let offset = joined.col_idx.len();
            joined.rows += s.rows;
            joined
                .row_ptr
                .extend(s.row_ptr[1..].iter().map(|q| q + offset));
            joined.col_idx.extend_from_slice(&s.col_idx);
            joined.values.extend_from_slice(&s.values);
        }
        assert_eq!(joined, t);
    }

    #[test]
    fn grouped_product_matches_the_dense_product() {
        // More rows than one group of chunks, so the groups are appended.
        let a = sample(
            ROWS_PER_TASK * super::super::block::TASKS_PER_GROUP + 777,
            40,
        );
        let b = sample(40, 25);
        let c = a.multiply(&b);
        assert_eq!(c.rows, a.rows);
        for i in (0..a.rows).step_by(97) {
            let mut dense = vec![0.0; b.cols];
            for p in a.row_ptr[i]..a.row_ptr[i + 1] {
                let k = a.col_idx[p] as usize;
                for q in b.row_ptr[k]..b.row_ptr[k + 1] {
                    dense[b.col_idx[q] as usize] += a.values[p] * b.values[q];
                }
            }
            let mut got = vec![0.0; b.cols];
            for p in c.row_ptr[i]..c.row_ptr[i + 1] {
                got[c.col_idx[p] as usize] = c.values[p];
            }
            assert_eq!(got, dense);
        }
    }
}
