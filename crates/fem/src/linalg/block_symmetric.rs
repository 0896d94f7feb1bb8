//! A symmetric matrix of B x B blocks (3 x 3 node blocks by default, 6 x 6 aggregate blocks
//! of the multigrid hierarchy) stored as its upper block triangle, multiplied
//! by the symmetric product: one column index per block instead of per entry, and a
//! fixed 3 x 3 kernel, for the conjugate-gradient iterations and the finest level's
//! smoothing of a 3D stiffness whose free equations come three per node.
//!
//! The values may be stored in single precision (for the smoother of the multigrid
//! preconditioner, which need not be exact); products are summed in double precision.
//!
//! As in [`super::symmetric`], the block rows are split into [`CHUNKS`] fixed ranges; a
//! range computes its own rows and the mirrored blocks that fall inside it, those below it
//! go to its spill vector, added after all ranges in range order: results are bitwise
//! identical for any thread count.

use rayon::prelude::*;

use super::csr::{CsrMatrix, LinearOperator};
use super::symmetric::CHUNKS;

/// A stored value: double or single precision.
pub trait Value: Copy + Send + Sync + Into<f64> + 'static {
    fn from_f64(v: f64) -> Self;
}

impl Value for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
}

impl Value for f32 {
    fn from_f64(v: f64) -> Self {
        v as f32
    }
}

/// The upper block triangle (diagonal blocks included, stored whole and first in their
/// block row) of a symmetric matrix of B x B blocks, by block rows.
#[derive(Clone, Debug, Default)]
pub struct BlockSymmetric<T: Value, const B: usize = 3> {
    /// Block rows (equations / B).
    pub nb: usize,
    row_ptr: Vec<usize>,
    col_idx: Vec<u32>,
    /// B^2 values per block, by rows.
    values: Vec<T>,
    bounds: Vec<usize>,
    spill: Vec<usize>,
}

impl<T: Value, const B: usize> BlockSymmetric<T, B> {
    /// The upper block triangle of `a` (symmetric, both triangles stored) in blocks of B
    /// consecutive equations, or `None` when its rows are not a multiple of B (or B is
    /// over 8), the blocks of a block row do not all hold whole B x B blocks, or the mirrored
    /// blocks reach so far beyond their ranges (a matrix of large bandwidth) that the
    /// spill vectors would cost more than the triangle saves.
    pub fn from_full(a: &CsrMatrix) -> Option<Self> {
        let n = a.rows;
        if !n.is_multiple_of(B) || n == 0 || B > 8 {
            return None;
        }
        let nb = n / B;
        let mut row_ptr = Vec::with_capacity(nb + 1);
        row_ptr.push(0);
        let mut col_idx: Vec<u32> = Vec::new();
        let mut values: Vec<T> = Vec::new();
        let mut rows = [(0usize, 0usize); B];
        for bi in 0..nb {
            for (l, row) in rows.iter_mut().enumerate() {
                let eq = B * bi + l;
                let (s, e) = (a.row_ptr[eq], a.row_ptr[eq + 1]);
                // From the diagonal block on.
                let lo = a.col_idx[s..e].partition_point(|&c| (c as usize) < B * bi);
                *row = (s + lo, e);
            }
            let len = rows[0].1 - rows[0].0;
            if !len.is_multiple_of(B) || rows.iter().any(|&(s, e)| e - s != len) {
                return None;
            }
            for k in (0..len).step_by(B) {
                let c0 = a.col_idx[rows[0].0 + k] as usize;
                if !c0.is_multiple_of(B) {
                    return None;
                }
                for &(s, _) in &rows {
                    for m in 0..B {
                        if a.col_idx[s + k + m] as usize != c0 + m {
                            return None;
                        }
                    }
                }
                col_idx.push((c0 / B) as u32);
                for &(s, _) in &rows {
                    values.extend(a.values[s + k..s + k + B].iter().map(|&v| T::from_f64(v)));
                }
            }
            if col_idx.get(row_ptr[bi]).copied() != Some(bi as u32) {
                // No diagonal block.
                return None;
            }
            row_ptr.push(col_idx.len());
        }
        let (bounds, spill) = super::symmetric::row_ranges(nb, &row_ptr, &col_idx);
        // Each spill vector (B values a block) is written and read once per product; the
        // triangle saves the strictly lower blocks (B^2 values and an index each).
        let spilled: usize = spill.iter().sum();
        let lower = (a.nnz() / (B * B)).saturating_sub(nb) / 2;
        if spilled * B * 16 > lower * (B * B * std::mem::size_of::<T>() + 4) {
            return None;
        }
        col_idx.shrink_to_fit();
        values.shrink_to_fit();
        Some(BlockSymmetric {
            nb,
            row_ptr,
            col_idx,
            values,
            bounds,
            spill,
        })
    }

    /// Stored blocks.
    pub fn blocks(&self) -> usize {
        self.col_idx.len()
    }

    /// Bytes held by the arrays.
    pub fn bytes(&self) -> usize {
        self.row_ptr.len() * 8
            + self.col_idx.len() * 4
            + self.values.len() * std::mem::size_of::<T>()
    }

    /// y = beta y + alpha A x.
    fn product(&self, alpha: f64, x: &[f64], beta: f64, y: &mut [f64]) {
        let n = B * self.nb;
        let bb = B * B;
        assert_eq!(x.len(), n);
        assert_eq!(y.len(), n);
        let mut pieces: Vec<&mut [f64]> = Vec::with_capacity(CHUNKS);
        let mut rest = &mut *y;
        for c in 0..CHUNKS {
            let (head, tail) = rest.split_at_mut(B * (self.bounds[c + 1] - self.bounds[c]));
            pieces.push(head);
            rest = tail;
        }
        let spills: Vec<Vec<f64>> = pieces
            .into_par_iter()
            .enumerate()
            .map(|(c, piece)| {
                let (start, end) = (self.bounds[c], self.bounds[c + 1]);
                let mut local = vec![0.0; B * (end - start)];
                let mut spill = vec![0.0; B * self.spill[c]];
                for i in start..end {
                    let (a, b) = (self.row_ptr[i], self.row_ptr[i + 1]);
                    let xi: [f64; B] = x[B * i..B * i + B].try_into().expect("a block");
                    // The diagonal block, whole.
                    let d = &self.values[bb * a..bb * a + bb];
                    let mut s = [0.0; B];
                    for l in 0..B {
                        for m in 0..B {
                            s[l] += d[B * l + m].into() * xi[m];
                        }
                    }
                    for p in a + 1..b {
                        let j = self.col_idx[p] as usize;
                        let blk = &self.values[bb * p..bb * p + bb];
                        let xj: [f64; B] = x[B * j..B * j + B].try_into().expect("a block");
                        let mut t = [0.0; B];
                        for l in 0..B {
                            for m in 0..B {
                                let v: f64 = blk[B * l + m].into();
                                s[l] += v * xj[m];
                                t[m] += v * xi[l];
                            }
                        }
                        let target = if j < end {
                            &mut local[B * (j - start)..B * (j - start) + B]
                        } else {
                            &mut spill[B * (j - end)..B * (j - end) + B]
                        };
                        for m in 0..B {
                            target[m] += t[m];
                        }
                    }
                    for l in 0..B {
                        local[B * (i - start) + l] += s[l];
                    }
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
            let end = B * self.bounds[c + 1];
            y[end..end + spill.len()]
                .iter_mut()
                .zip(spill)
                .for_each(|(yi, s)| *yi += alpha * s);
        }
    }
}

impl<T: Value, const B: usize> LinearOperator for BlockSymmetric<T, B> {
    fn size(&self) -> usize {
        B * self.nb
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
    fn block_symmetric_product_matches_the_full_matrix() {
        // A symmetric matrix of 2,000 node blocks, block bandwidth 30, dense blocks.
        let nb: usize = 2000;
        let n = 3 * nb;
        let entry = |i: usize, j: usize| {
            let (a, b) = (i.min(j), i.max(j));
            if a == b {
                80.0
            } else {
                1.0 + ((a * 13 + b * 7) % 17) as f64 / 9.0
            }
        };
        let mut row_ptr = vec![0];
        let (mut col_idx, mut values) = (Vec::new(), Vec::new());
        for i in 0..n {
            let bi = i / 3;
            for bj in bi.saturating_sub(30)..(bi + 31).min(nb) {
                if (bi + bj) % 4 == 1 && bi != bj {
                    continue;
                }
                for j in 3 * bj..3 * bj + 3 {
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
        let sym = BlockSymmetric::<f64>::from_full(&full).expect("3 x 3 blocks");
        let single = BlockSymmetric::<f32>::from_full(&full).expect("3 x 3 blocks");
        let six = BlockSymmetric::<f64, 6>::from_full(&full);
        assert!(six.is_none(), "node blocks are not 6 x 6 blocks");
        let x: Vec<f64> = (0..n).map(|i| ((i * 7) % 19) as f64 - 9.0).collect();
        let (mut y1, mut y2, mut y3) = (vec![0.0; n], vec![3.0; n], vec![0.0; n]);
        full.mul_into(&x, &mut y1);
        sym.mul_into(&x, &mut y2);
        single.mul_into(&x, &mut y3);
        for ((a, b), c) in y1.iter().zip(&y2).zip(&y3) {
            assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} {b}");
            assert!((a - c).abs() <= 1e-5 * a.abs().max(1.0), "{a} {c}");
        }
        let mut z1 = vec![1.0; n];
        let mut z2 = z1.clone();
        full.mul_add(-0.5, &x, &mut z1);
        sym.mul_add(-0.5, &x, &mut z2);
        for (a, b) in z1.iter().zip(&z2) {
            assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} {b}");
        }
        // Rows not in whole blocks.
        let mut broken = full.clone();
        broken.col_idx[1] = 2;
        assert!(BlockSymmetric::<f64>::from_full(&broken).is_none());
    }
}
