//! Dense-block sparse matrices (block compressed rows) for the setup of the multigrid
//! hierarchy: the prolongator P and the products A P and P^T (A P) of the Galerkin
//! coarse operator, one column index per block and a fixed-size kernel per block.
//!
//! The equations come in consecutive blocks of varying size (the free dofs of a node,
//! the kept coarse modes of an aggregate); the blocks are padded with zeros to one size,
//! `r` rows by `c` columns, and the padding is dropped again when a result goes back to
//! scalar rows ([`BlockCsr::to_csr`]).
//!
//! Rows are computed in fixed chunks on the rayon pool and appended in chunk order, each
//! entry summed in one fixed order, so results are bitwise identical for any thread count.

use rayon::prelude::*;

use super::csr::CsrMatrix;

/// Block rows per parallel task.
const BLOCK_ROWS_PER_TASK: usize = 128;
/// Tasks computed together before their parts are appended to the result.
pub(super) const TASKS_PER_GROUP: usize = 32;

/// A sparse matrix of dense `r` x `c` blocks, each stored by rows; block columns sorted
/// within each block row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BlockCsr {
    /// Rows and columns of one block.
    pub r: usize,
    pub c: usize,
    /// Block rows and block columns.
    pub rows: usize,
    pub cols: usize,
    pub row_ptr: Vec<usize>,
    pub col_idx: Vec<u32>,
    pub values: Vec<f64>,
}

/// The block of each equation, for equations split into consecutive blocks by `blocks`.
pub fn block_of(blocks: &[usize]) -> Vec<u32> {
    let n = blocks.last().copied().unwrap_or(0);
    let mut of = vec![0u32; n];
    for i in 0..blocks.len().saturating_sub(1) {
        of[blocks[i]..blocks[i + 1]].fill(i as u32);
    }
    of
}

/// The largest block of `blocks`.
pub fn largest_block(blocks: &[usize]) -> usize {
    blocks.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0)
}

/// Block rows computed task by task in parallel, appended in order: `task(work, first,
/// last)` returns the lengths, block columns and values of block rows `first..last`;
/// `work` is made by `init` once per run of tasks on a thread (its accumulators' markers,
/// as long as the matrix's block columns, are not remade for each task).
fn by_tasks<S>(
    rows: usize,
    init: impl Fn() -> S + Sync,
    task: impl Fn(&mut S, usize, usize) -> (Vec<usize>, Vec<u32>, Vec<f64>) + Sync,
) -> (Vec<usize>, Vec<u32>, Vec<f64>) {
    rows_by_tasks(rows, BLOCK_ROWS_PER_TASK, init, task)
}

/// [`by_tasks`] with `per_task` rows a task (scalar or block rows); [`TASKS_PER_GROUP`]
/// tasks are computed together, so their own buffers never hold more than one group
/// beside the result.
pub(super) fn rows_by_tasks<S>(
    rows: usize,
    per_task: usize,
    init: impl Fn() -> S + Sync,
    task: impl Fn(&mut S, usize, usize) -> (Vec<usize>, Vec<u32>, Vec<f64>) + Sync,
) -> (Vec<usize>, Vec<u32>, Vec<f64>) {
    let starts: Vec<usize> = (0..rows).step_by(per_task).collect();
    let mut row_ptr = Vec::with_capacity(rows + 1);
    row_ptr.push(0);
    let (mut col_idx, mut values) = (Vec::new(), Vec::new());
    for group in starts.chunks(TASKS_PER_GROUP) {
        let parts: Vec<(Vec<usize>, Vec<u32>, Vec<f64>)> = group
            .par_iter()
            .map_init(&init, |work, &s| task(work, s, (s + per_task).min(rows)))
            .collect();
        for (lens, cols, vals) in parts {
            for l in lens {
                row_ptr.push(row_ptr.last().copied().unwrap_or(0) + l);
            }
            col_idx.extend_from_slice(&cols);
            values.extend_from_slice(&vals);
        }
    }
    col_idx.shrink_to_fit();
    values.shrink_to_fit();
    (row_ptr, col_idx, values)
}

/// Fixed block-row ranges of [`BlockCsr::mul_transpose_into`].
const TRANSPOSE_PARTS: usize = 8;

/// `x` (split by `blocks`) with each block padded with zeros to `c` entries.
fn pad(blocks: &[usize], x: &[f64], c: usize) -> Vec<f64> {
    let nb = blocks.len() - 1;
    let mut p = vec![0.0; nb * c];
    for j in 0..nb {
        p[j * c..j * c + blocks[j + 1] - blocks[j]].copy_from_slice(&x[blocks[j]..blocks[j + 1]]);
    }
    p
}

/// A dense accumulator of one block row: the blocks met so far, in the order met.
struct Accumulator {
    /// Slot of each block column in the current row (`u32::MAX`: none).
    marker: Vec<u32>,
    cols: Vec<u32>,
    values: Vec<f64>,
    size: usize,
}

impl Accumulator {
    fn new(cols: usize, size: usize) -> Self {
        Accumulator {
            marker: vec![u32::MAX; cols],
            cols: Vec::new(),
            values: Vec::new(),
            size,
        }
    }

    /// The slot of column `j`, its block zeroed when first met.
    #[inline(always)]
    fn slot(&mut self, j: u32) -> usize {
        let mut slot = self.marker[j as usize] as usize;
        if slot == u32::MAX as usize {
            slot = self.cols.len();
            self.marker[j as usize] = slot as u32;
            self.cols.push(j);
            self.values.resize(self.values.len() + self.size, 0.0);
        }
        slot
    }

    /// The block of column `j`, zeroed when first met.
    #[inline(always)]
    fn block(&mut self, j: u32) -> &mut [f64] {
        let slot = self.slot(j);
        &mut self.values[slot * self.size..(slot + 1) * self.size]
    }

    /// Forgets the row.
    fn clear(&mut self) {
        for &j in &self.cols {
            self.marker[j as usize] = u32::MAX;
        }
        self.cols.clear();
        self.values.clear();
    }

    /// Appends the row, block columns sorted, to `cols` and `values`; returns its length.
    fn flush(&mut self, cols: &mut Vec<u32>, values: &mut Vec<f64>) -> usize {
        let mut order: Vec<(u32, u32)> = self
            .cols
            .iter()
            .map(|&j| (j, self.marker[j as usize]))
            .collect();
        order.sort_unstable_by_key(|e| e.0);
        for &(j, slot) in &order {
            cols.push(j);
            let s = slot as usize * self.size;
            values.extend_from_slice(&self.values[s..s + self.size]);
            self.marker[j as usize] = u32::MAX;
        }
        self.cols.clear();
        self.values.clear();
        order.len()
    }
}

/// d += a b for dense blocks by rows: a is `r` x `k`, b `k` x `c`, d `r` x `c`.
#[inline(always)]
fn multiply_add(a: &[f64], b: &[f64], d: &mut [f64], r: usize, k: usize, c: usize) {
    let (a, b, d) = (&a[..r * k], &b[..k * c], &mut d[..r * c]);
    for l in 0..r {
        for m in 0..k {
            let w = a[l * k + m];
            for j in 0..c {
                d[l * c + j] += w * b[m * c + j];
            }
        }
    }
}

impl BlockCsr {
    /// Stored blocks.
    pub fn blocks(&self) -> usize {
        self.col_idx.len()
    }

    /// Bytes held by the arrays.
    pub fn bytes(&self) -> usize {
        self.row_ptr.len() * 8 + self.col_idx.len() * 4 + self.values.len() * 8
    }

    /// y += M x for scalar vectors: rows split by `row_blocks`, columns by `col_blocks`
    /// (the splits the blocks were padded from).
    ///
    /// # Panics
    /// If the lengths do not match the matrix.
    pub fn mul_add(&self, row_blocks: &[usize], col_blocks: &[usize], x: &[f64], y: &mut [f64]) {
        assert_eq!(x.len(), col_blocks[self.cols]);
        assert_eq!(y.len(), row_blocks[self.rows]);
        match (self.r, self.c) {
            (3, 6) => self.mul_add_sized(row_blocks, col_blocks, x, y, 3, 6),
            (6, 6) => self.mul_add_sized(row_blocks, col_blocks, x, y, 6, 6),
            (r, c) => self.mul_add_sized(row_blocks, col_blocks, x, y, r, c),
        }
    }

    #[inline(always)]
    fn mul_add_sized(
        &self,
        row_blocks: &[usize],
        col_blocks: &[usize],
        x: &[f64],
        y: &mut [f64],
        r: usize,
        c: usize,
    ) {
        let padded = pad(col_blocks, x, c);
        let size = r * c;
        // Split y by block rows, in tasks of BLOCK_ROWS_PER_TASK block rows.
        let mut pieces: Vec<(usize, &mut [f64])> = Vec::new();
        let mut rest = y;
        for first in (0..self.rows).step_by(BLOCK_ROWS_PER_TASK) {
            let last = (first + BLOCK_ROWS_PER_TASK).min(self.rows);
            let (head, tail) = rest.split_at_mut(row_blocks[last] - row_blocks[first]);
            pieces.push((first, head));
            rest = tail;
        }
        pieces.into_par_iter().for_each(|(first, piece)| {
            let last = (first + BLOCK_ROWS_PER_TASK).min(self.rows);
            let base = row_blocks[first];
            for i in first..last {
                let mut acc = [0.0; 8];
                let acc = &mut acc[..r];
                for q in self.row_ptr[i]..self.row_ptr[i + 1] {
                    let j = self.col_idx[q] as usize;
                    let blk = &self.values[q * size..(q + 1) * size];
                    let xj = &padded[j * c..(j + 1) * c];
                    for (l, a) in acc.iter_mut().enumerate() {
                        let row = &blk[l * c..(l + 1) * c];
                        *a += row.iter().zip(xj).map(|(u, v)| u * v).sum::<f64>();
                    }
                }
                let out = &mut piece[row_blocks[i] - base..row_blocks[i + 1] - base];
                for (o, a) in out.iter_mut().zip(acc.iter()) {
                    *o += a;
                }
            }
        });
    }

    /// y = M^T x for scalar vectors (splits as in [`Self::mul_add`]): [`TRANSPOSE_PARTS`]
    /// fixed ranges of block rows, each summed into its own padded copy of y on the rayon
    /// pool, added in range order.
    ///
    /// # Panics
    /// If the lengths do not match the matrix.
    pub fn mul_transpose_into(
        &self,
        row_blocks: &[usize],
        col_blocks: &[usize],
        x: &[f64],
        y: &mut [f64],
    ) {
        assert_eq!(x.len(), row_blocks[self.rows]);
        assert_eq!(y.len(), col_blocks[self.cols]);
        match (self.r, self.c) {
            (3, 6) => self.mul_transpose_sized(row_blocks, col_blocks, x, y, 3, 6),
            (6, 6) => self.mul_transpose_sized(row_blocks, col_blocks, x, y, 6, 6),
            (r, c) => self.mul_transpose_sized(row_blocks, col_blocks, x, y, r, c),
        }
    }

    #[inline(always)]
    fn mul_transpose_sized(
        &self,
        row_blocks: &[usize],
        col_blocks: &[usize],
        x: &[f64],
        y: &mut [f64],
        r: usize,
        c: usize,
    ) {
        let size = r * c;
        let per = self.rows.div_ceil(TRANSPOSE_PARTS).max(1);
        let parts: Vec<Vec<f64>> = (0..TRANSPOSE_PARTS)
            .into_par_iter()
            .map(|t| {
                let mut part = vec![0.0; self.cols * c];
                let (first, last) = ((t * per).min(self.rows), ((t + 1) * per).min(self.rows));
                for i in first..last {
                    let mut xi = [0.0; 8];
                    let w = row_blocks[i + 1] - row_blocks[i];
                    xi[..w].copy_from_slice(&x[row_blocks[i]..row_blocks[i + 1]]);
                    for q in self.row_ptr[i]..self.row_ptr[i + 1] {
                        let j = self.col_idx[q] as usize;
                        let blk = &self.values[q * size..(q + 1) * size];
                        let out = &mut part[j * c..(j + 1) * c];
                        for (l, &xl) in xi[..r].iter().enumerate() {
                            for (o, v) in out.iter_mut().zip(&blk[l * c..(l + 1) * c]) {
                                *o += v * xl;
                            }
                        }
                    }
                }
                part
            })
            .collect();
        let mut sum = vec![0.0; self.cols * c];
        for part in parts {
            sum.iter_mut().zip(part).for_each(|(s, v)| *s += v);
        }
        for j in 0..self.cols {
            let w = col_blocks[j + 1] - col_blocks[j];
            y[col_blocks[j]..col_blocks[j + 1]].copy_from_slice(&sum[j * c..j * c + w]);
        }
    }

    /// The scalar matrix `m` in blocks: rows split by `row_blocks`, columns by
    /// `col_blocks`, padded to `r` x `c` (at least the largest blocks).
    ///
    /// # Panics
    /// If the blocks do not cover the matrix or are larger than `r` x `c`.
    pub fn from_csr(
        m: &CsrMatrix,
        row_blocks: &[usize],
        col_blocks: &[usize],
        r: usize,
        c: usize,
    ) -> BlockCsr {
        assert_eq!(row_blocks.last().copied(), Some(m.rows));
        assert_eq!(col_blocks.last().copied(), Some(m.cols));
        assert!(largest_block(row_blocks) <= r && largest_block(col_blocks) <= c);
        let rows = row_blocks.len() - 1;
        let cols = col_blocks.len() - 1;
        let col_of = block_of(col_blocks);
        let init = || Accumulator::new(cols, r * c);
        let (row_ptr, col_idx, values) = by_tasks(rows, init, |acc, first, last| {
            let (mut lens, mut out_cols, mut out_vals) = (Vec::new(), Vec::new(), Vec::new());
            for i in first..last {
                for (l, eq) in (row_blocks[i]..row_blocks[i + 1]).enumerate() {
                    for p in m.row_ptr[eq]..m.row_ptr[eq + 1] {
                        let col = m.col_idx[p] as usize;
                        let j = col_of[col];
                        let local = col - col_blocks[j as usize];
                        acc.block(j)[l * c + local] = m.values[p];
                    }
                }
                lens.push(acc.flush(&mut out_cols, &mut out_vals));
            }
            (lens, out_cols, out_vals)
        });
        BlockCsr {
            r,
            c,
            rows,
            cols,
            row_ptr,
            col_idx,
            values,
        }
    }

    /// The scalar matrix, the padding dropped: rows split by `row_blocks`, columns by
    /// `col_blocks` (the splits of [`Self::from_csr`] or of the product's factors).
    pub fn to_csr(&self, row_blocks: &[usize], col_blocks: &[usize]) -> CsrMatrix {
        let n = row_blocks[self.rows];
        let (r, c) = (self.r, self.c);
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0);
        let (mut col_idx, mut values) = (Vec::new(), Vec::new());
        for i in 0..self.rows {
            for l in 0..row_blocks[i + 1] - row_blocks[i] {
                for q in self.row_ptr[i]..self.row_ptr[i + 1] {
                    let j = self.col_idx[q] as usize;
                    let block = &self.values[q * r * c + l * c..q * r * c + (l + 1) * c];
                    let width = col_blocks[j + 1] - col_blocks[j];
                    for (k, &v) in block[..width].iter().enumerate() {
                        col_idx.push((col_blocks[j] + k) as u32);
                        values.push(v);
                    }
                }
                row_ptr.push(col_idx.len());
            }
        }
        CsrMatrix {
            rows: n,
            cols: col_blocks[self.cols],
            row_ptr,
            col_idx,
            values,
        }
    }

    /// The product A B of the scalar matrix `a` (both triangles), whose rows and columns
    /// are split by `blocks` into blocks of at most `self.r`, and this matrix (block rows
    /// = `blocks`): each entry of A adds itself times one row of a block of B to the
    /// product's block, a fixed `c`-wide kernel.
    ///
    /// # Panics
    /// If the dimensions differ.
    pub fn left_multiply(&self, a: &CsrMatrix, blocks: &[usize]) -> BlockCsr {
        assert_eq!(a.rows, a.cols);
        assert_eq!(blocks.len(), self.rows + 1);
        assert_eq!(blocks[self.rows], a.rows);
        match (self.r, self.c) {
            (3, 6) => self.left_multiply_sized(a, blocks, 3, 6),
            (6, 6) => self.left_multiply_sized(a, blocks, 6, 6),
            (2, 3) => self.left_multiply_sized(a, blocks, 2, 3),
            (3, 3) => self.left_multiply_sized(a, blocks, 3, 3),
            (1, 1) => self.left_multiply_sized(a, blocks, 1, 1),
            (r, c) => self.left_multiply_sized(a, blocks, r, c),
        }
    }

    /// [`Self::left_multiply`] with the block size as arguments, inlined into each call
    /// with constants so the kernels are specialised to them. Each block row of A is
    /// gathered into `r` x `r` blocks first, then multiplied block by block.
    #[inline(always)]
    fn left_multiply_sized(&self, a: &CsrMatrix, blocks: &[usize], r: usize, c: usize) -> BlockCsr {
        let of = block_of(blocks);
        let (size_a, size) = (r * r, r * c);
        let init = || {
            (
                Accumulator::new(self.rows, size_a),
                Accumulator::new(self.cols, size),
            )
        };
        let (row_ptr, col_idx, values) = by_tasks(self.rows, init, |work, first, last| {
            let (row, acc) = work;
            let (mut lens, mut out_cols, mut out_vals) = (Vec::new(), Vec::new(), Vec::new());
            for i in first..last {
                for (l, eq) in (blocks[i]..blocks[i + 1]).enumerate() {
                    // Columns are sorted: the entries of one block come one after the
                    // other, so the block is looked up once per run of them.
                    let (mut current, mut slot) = (u32::MAX, 0);
                    for p in a.row_ptr[eq]..a.row_ptr[eq + 1] {
                        let col = a.col_idx[p] as usize;
                        let k = of[col];
                        if k != current {
                            current = k;
                            slot = row.slot(k);
                        }
                        row.values[slot * size_a + l * r + col - blocks[k as usize]] = a.values[p];
                    }
                }
                for (slot, &k) in row.cols.iter().enumerate() {
                    let ab = &row.values[slot * size_a..(slot + 1) * size_a];
                    let k = k as usize;
                    for q in self.row_ptr[k]..self.row_ptr[k + 1] {
                        let pb = &self.values[q * size..(q + 1) * size];
                        multiply_add(ab, pb, acc.block(self.col_idx[q]), r, r, c);
                    }
                }
                row.clear();
                lens.push(acc.flush(&mut out_cols, &mut out_vals));
            }
            (lens, out_cols, out_vals)
        });
        BlockCsr {
            r,
            c,
            rows: self.rows,
            cols: self.cols,
            row_ptr,
            col_idx,
            values,
        }
    }

    /// The Galerkin product P^T (A P) of this matrix P and `ap` = A P (the same block
    /// size): coarse block row I sums P_kI^T (A P)_kJ over the block rows k of P that
    /// hold a block in column I, found by one transpose of P's block pattern.
    ///
    /// # Panics
    /// If the dimensions differ.
    pub fn transpose_multiply(&self, ap: &BlockCsr) -> BlockCsr {
        assert_eq!((self.r, self.c, self.rows), (ap.r, ap.c, ap.rows));
        match (self.r, self.c) {
            (3, 6) => self.transpose_multiply_sized(ap, 3, 6),
            (6, 6) => self.transpose_multiply_sized(ap, 6, 6),
            (2, 3) => self.transpose_multiply_sized(ap, 2, 3),
            (3, 3) => self.transpose_multiply_sized(ap, 3, 3),
            (1, 1) => self.transpose_multiply_sized(ap, 1, 1),
            (r, c) => self.transpose_multiply_sized(ap, r, c),
        }
    }

    #[inline(always)]
    fn transpose_multiply_sized(&self, ap: &BlockCsr, r: usize, c: usize) -> BlockCsr {
        // The block pattern of P^T: for each column I, the (row k, block position) pairs
        // in row order.
        let mut t_ptr = vec![0usize; self.cols + 1];
        for &j in &self.col_idx {
            t_ptr[j as usize + 1] += 1;
        }
        for j in 0..self.cols {
            t_ptr[j + 1] += t_ptr[j];
        }
        let mut next = t_ptr.clone();
        let mut t_entries = vec![(0u32, 0usize); self.blocks()];
        for k in 0..self.rows {
            for q in self.row_ptr[k]..self.row_ptr[k + 1] {
                let j = self.col_idx[q] as usize;
                t_entries[next[j]] = (k as u32, q);
                next[j] += 1;
            }
        }
        drop(next);
        let (size_in, size_out) = (r * c, c * c);
        let init = || Accumulator::new(ap.cols, size_out);
        let (row_ptr, col_idx, values) = by_tasks(self.cols, init, |acc, first, last| {
            let (mut lens, mut out_cols, mut out_vals) = (Vec::new(), Vec::new(), Vec::new());
            for i in first..last {
                for &(k, q) in &t_entries[t_ptr[i]..t_ptr[i + 1]] {
                    let pb = &self.values[q * size_in..(q + 1) * size_in];
                    let k = k as usize;
                    for s in ap.row_ptr[k]..ap.row_ptr[k + 1] {
                        let apb = &ap.values[s * size_in..(s + 1) * size_in];
                        let dst = acc.block(ap.col_idx[s]);
                        for l in 0..r {
                            let arow = &apb[l * c..l * c + c];
                            for a in 0..c {
                                let w = pb[l * c + a];
                                for (d, x) in dst[a * c..a * c + c].iter_mut().zip(arow) {
                                    *d += w * x;
                                }
                            }
                        }
                    }
                }
                lens.push(acc.flush(&mut out_cols, &mut out_vals));
            }
            (lens, out_cols, out_vals)
        });
        BlockCsr {
            r: c,
            c,
            rows: self.cols,
            cols: ap.cols,
            row_ptr,
            col_idx,
            values,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric matrix with an irregular pattern and blocks of 1 to 3 rows.
    fn sample() -> (CsrMatrix, Vec<usize>) {
        let sizes = [3, 2, 3, 1, 3, 3, 2, 3, 3, 1, 3, 2];
        let mut blocks = vec![0];
        for s in sizes.iter().cycle().take(300) {
            blocks.push(blocks.last().unwrap() + s);
        }
        let n = *blocks.last().unwrap();
        let entry = |i: usize, j: usize| {
            let (a, b) = (i.min(j), i.max(j));
            if a == b {
                20.0
            } else if (a * 7 + b * 3) % 5 < 2 && b - a < 25 {
                1.0 + ((a * 31 + b * 17) % 13) as f64 / 7.0
            } else {
                0.0
            }
        };
        let mut row_ptr = vec![0];
        let (mut col_idx, mut values) = (Vec::new(), Vec::new());
        for i in 0..n {
            for j in 0..n {
                let v = entry(i, j);
                if v != 0.0 {
                    col_idx.push(j as u32);
                    values.push(v);
                }
            }
            row_ptr.push(col_idx.len());
        }
        let a = CsrMatrix {
            rows: n,
            cols: n,
            row_ptr,
            col_idx,
            values,
        };
        (a, blocks)
    }

    fn dense(m: &CsrMatrix) -> Vec<Vec<f64>> {
        let mut d = vec![vec![0.0; m.cols]; m.rows];
        for (i, row) in d.iter_mut().enumerate() {
            for p in m.row_ptr[i]..m.row_ptr[i + 1] {
                row[m.col_idx[p] as usize] = m.values[p];
            }
        }
        d
    }

    #[test]
    fn block_galerkin_product_matches_the_scalar_one() {
        let (a, blocks) = sample();
        // A prolongator of 20 coarse blocks of 1 to 6 columns, 2 blocks per fine row.
        let mut coarse = vec![0];
        for k in 0..20 {
            coarse.push(coarse.last().unwrap() + [6, 6, 4, 6, 1][k % 5]);
        }
        let nc = *coarse.last().unwrap();
        let mut row_ptr = vec![0];
        let (mut col_idx, mut values) = (Vec::new(), Vec::new());
        for b in 0..blocks.len() - 1 {
            for eq in blocks[b]..blocks[b + 1] {
                let (j1, j2) = ((b / 15).min(19), (b / 15 + 1).min(19));
                let mut js = vec![j1];
                if j2 != j1 {
                    js.push(j2);
                }
                for j in js {
                    for col in coarse[j]..coarse[j + 1] {
                        col_idx.push(col as u32);
                        values.push(((eq * 5 + col * 11) % 7) as f64 - 3.0);
                    }
                }
                row_ptr.push(col_idx.len());
            }
        }
        let p = CsrMatrix {
            rows: a.rows,
            cols: nc,
            row_ptr,
            col_idx,
            values,
        };
        let pb = BlockCsr::from_csr(&p, &blocks, &coarse, 3, 6);
        assert_eq!(pb.to_csr(&blocks, &coarse), p);
        let ap = pb.left_multiply(&a, &blocks);
        let ap_scalar = a.multiply(&p);
        let (d1, d2) = (dense(&ap.to_csr(&blocks, &coarse)), dense(&ap_scalar));
        for (r1, r2) in d1.iter().zip(&d2) {
            for (x, y) in r1.iter().zip(r2) {
                assert!((x - y).abs() <= 1e-12 * y.abs().max(1.0));
            }
        }
        let xc: Vec<f64> = (0..nc).map(|i| (i % 7) as f64 - 3.0).collect();
        let (mut y1, mut y2) = (vec![1.0; a.rows], vec![1.0; a.rows]);
        p.mul_add(1.0, &xc, &mut y1);
        pb.mul_add(&blocks, &coarse, &xc, &mut y2);
        assert_eq!(y1, y2);
        let xf: Vec<f64> = (0..a.rows).map(|i| (i % 5) as f64 - 2.0).collect();
        let (mut z1, mut z2) = (vec![0.0; nc], vec![1.0; nc]);
        p.mul_transpose_into(&xf, &mut z1);
        pb.mul_transpose_into(&blocks, &coarse, &xf, &mut z2);
        for (u, v) in z1.iter().zip(&z2) {
            assert!((u - v).abs() <= 1e-12 * u.abs().max(1.0));
        }
        let g = pb.transpose_multiply(&ap).to_csr(&coarse, &coarse);
        let g_scalar = p.transpose().multiply(&ap_scalar);
        let (d1, d2) = (dense(&g), dense(&g_scalar));
        for (r1, r2) in d1.iter().zip(&d2) {
            for (x, y) in r1.iter().zip(r2) {
                assert!((x - y).abs() <= 1e-10 * y.abs().max(1.0), "{x} {y}");
            }
        }
    }
}
