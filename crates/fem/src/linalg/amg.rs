//! Smoothed-aggregation algebraic multigrid (Vaněk, Mandel and Brezina) for symmetric
//! positive definite systems of elasticity, as a preconditioner of conjugate gradients.
//!
//! Setup, level by level: strength of connection between blocks (the dofs of one node on
//! the finest level, of one aggregate below) by the Frobenius norms of the matrix blocks;
//! greedy aggregation of the block graph; a tentative prolongator that interpolates the
//! near-null space exactly (the rigid-body modes on the finest level), from a QR
//! factorization per aggregate; one damped-Jacobi smoothing step of it; the Galerkin
//! coarse operator P^T A P. The coarsest level is factored by [`CholeskySolver`]. Each
//! level is smoothed by a Chebyshev polynomial in D^-1 A, the same before and after the
//! coarse correction, so the V-cycle is a symmetric positive definite preconditioner.

use std::time::Instant;

use rayon::prelude::*;

use super::block::{largest_block, BlockCsr};
use super::block_symmetric::BlockSymmetric;
use super::cholesky::{CholeskySolver, Ordering};
use super::csr::{CsrMatrix, LinearOperator};
use super::smoother::{largest_eigenvalue, Chebyshev};
use super::symmetric::SymmetricCsr;
use super::SparseError;

/// Settings of the hierarchy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AmgOptions {
    /// Strength threshold theta in [0, 1): blocks I, J are connected when
    /// ||A_IJ|| > theta sqrt(||A_II|| ||A_JJ||) (Frobenius norms); 0 aggregates on the
    /// whole node graph.
    pub strength: f64,
    /// A level with at most this many equations is factored directly.
    pub coarse_equations: usize,
    /// The most levels, the directly factored one included.
    pub max_levels: usize,
    /// Levels whose prolongator is smoothed (from the finest); below them the tentative
    /// prolongator is used as it is, which keeps the coarse operators sparse. Smoothing
    /// only the first level, the C3D8 block at N = 60 sets up in 14 s instead of 38 s but
    /// needs 26 iterations instead of 18 (45 s against 59 s in all), and the count grows
    /// by 35% from N = 10 to N = 24 (17 to 23) where smoothing every level keeps it flat.
    pub smoothed_levels: usize,
    /// Degree of the Chebyshev smoother (matrix products per smoothing). 2 is the fastest
    /// on the C3D8 block at N = 30 (21 iterations against 18 with 3, in 2/3 of the time).
    pub smoothing_degree: usize,
}

impl Default for AmgOptions {
    fn default() -> Self {
        AmgOptions {
            strength: 0.0,
            coarse_equations: 2000,
            max_levels: 10,
            smoothed_levels: usize::MAX,
            smoothing_degree: 2,
        }
    }
}

/// Size of one level.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LevelSize {
    pub equations: usize,
    pub nonzeros: usize,
}

/// The operator of a coarse level, in the leanest form its pattern allows: the upper
/// triangle of 6 x 6 aggregate blocks (six kept modes per aggregate), the upper triangle,
/// or both triangles.
enum CoarseOperator {
    Blocks(BlockSymmetric<f64, 6>),
    Upper(SymmetricCsr),
    Full(CsrMatrix),
}

impl CoarseOperator {
    fn new(a: CsrMatrix) -> Self {
        if let Some(b) = BlockSymmetric::<f64, 6>::from_full(&a) {
            CoarseOperator::Blocks(b)
        } else if let Some(u) = SymmetricCsr::from_full(&a) {
            CoarseOperator::Upper(u)
        } else {
            CoarseOperator::Full(a)
        }
    }

    fn bytes(&self) -> usize {
        match self {
            CoarseOperator::Blocks(b) => b.bytes(),
            CoarseOperator::Upper(u) => u.bytes(),
            CoarseOperator::Full(a) => a.bytes(),
        }
    }
}

struct Level {
    /// The operator of a coarse level (`None` on the finest, which stays the caller's).
    a: Option<CoarseOperator>,
    size: LevelSize,
    inv_diag: Vec<f64>,
    smoother: Chebyshev,
    /// The prolongator in blocks (rows `blocks`, columns `coarse_blocks`); the restriction
    /// is its transpose, applied without being stored.
    p: BlockCsr,
    blocks: Vec<usize>,
    coarse_blocks: Vec<usize>,
}

/// A smoothed-aggregation hierarchy, applied as one V-cycle per preconditioner call.
pub struct Amg {
    levels: Vec<Level>,
    coarse: CholeskySolver,
    coarse_size: LevelSize,
    /// Wall time of the setup, seconds.
    pub setup_seconds: f64,
}

impl std::fmt::Debug for Amg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Amg")
            .field("levels", &self.sizes())
            .finish()
    }
}

impl Amg {
    /// Builds the hierarchy of `a` (symmetric positive definite, both triangles stored);
    /// `a` is not kept, and is passed again to [`Self::apply`].
    /// `block_ptr` splits the equations into consecutive blocks (the free dofs of each
    /// node); `null_space` holds, row by row, `modes` values per equation (the rigid-body
    /// motions evaluated at each equation's dof).
    ///
    /// # Errors
    /// [`SparseError`] when the coarsest operator cannot be factored (it is not positive
    /// definite: the matrix is singular or indefinite).
    ///
    /// # Panics
    /// If `block_ptr` does not end at the number of equations, or `null_space` does not
    /// have `modes` entries per equation.
    pub fn new(
        fine: &CsrMatrix,
        block_ptr: Vec<usize>,
        null_space: Vec<f64>,
        modes: usize,
        options: &AmgOptions,
    ) -> Result<Amg, SparseError> {
        let t = Instant::now();
        assert_eq!(block_ptr.last().copied(), Some(fine.rows));
        assert_eq!(null_space.len(), fine.rows * modes);
        let mut levels = Vec::new();
        let (mut owned, mut blocks, mut b, k) = (None::<CsrMatrix>, block_ptr, null_space, modes);
        loop {
            let a = owned.as_ref().unwrap_or(fine);
            if a.rows <= options.coarse_equations || levels.len() + 1 >= options.max_levels {
                break;
            }
            let diag = a.diagonal();
            let inv_diag: Vec<f64> = diag
                .iter()
                .map(|&d| if d > 0.0 { 1.0 / d } else { 0.0 })
                .collect();
            // On the finest level, the products of the estimate run on the 3 x 3 node
            // blocks' upper triangle where the matrix has them (made for it and dropped).
            let blocked = match owned {
                None => BlockSymmetric::<f64>::from_full(a),
                Some(_) => None,
            };
            let largest = match &blocked {
                Some(blocked) => largest_eigenvalue(blocked, &inv_diag),
                None => largest_eigenvalue(a, &inv_diag),
            };
            drop(blocked);
            let (xadj, adj) = strength_graph(a, &blocks, options.strength);
            let (agg, n_agg) = aggregate(&xadj, &adj);
            if n_agg * 2 > blocks.len() - 1 {
                // Coarsening has stalled (a graph without connections): stop here.
                break;
            }
            let (t_prol, b_coarse, blocks_coarse) = tentative(&blocks, &agg, n_agg, &b, k);
            let (r, c) = (largest_block(&blocks), largest_block(&blocks_coarse));
            let t_blocks = BlockCsr::from_csr(&t_prol, &blocks, &blocks_coarse, r, c);
            drop(t_prol);
            let p_blocks = if levels.len() < options.smoothed_levels {
                smooth_prolongator(a, &blocks, &inv_diag, largest, &t_blocks)
            } else {
                t_blocks
            };
            let coarse = galerkin(a, &blocks, &blocks_coarse, &p_blocks);
            let smoother = Chebyshev::new(options.smoothing_degree, largest);
            let size = LevelSize {
                equations: a.rows,
                nonzeros: a.nnz(),
            };
            levels.push(Level {
                size,
                a: owned.take().map(CoarseOperator::new),
                inv_diag,
                smoother,
                p: p_blocks,
                blocks: std::mem::take(&mut blocks),
                coarse_blocks: blocks_coarse.clone(),
            });
            owned = Some(coarse);
            blocks = blocks_coarse;
            b = b_coarse;
        }
        let a = owned.as_ref().unwrap_or(fine);
        let coarse_size = LevelSize {
            equations: a.rows,
            nonzeros: a.nnz(),
        };
        let (pattern, values) = a.upper_pattern();
        drop(owned);
        let mut coarse = CholeskySolver::analyse(pattern, &Ordering::Amd, 1)?;
        coarse.factor(&values)?;
        Ok(Amg {
            levels,
            coarse,
            coarse_size,
            setup_seconds: t.elapsed().as_secs_f64(),
        })
    }

    /// Equations and stored entries of each level, finest first.
    pub fn sizes(&self) -> Vec<LevelSize> {
        let mut v: Vec<LevelSize> = self.levels.iter().map(|l| l.size).collect();
        v.push(self.coarse_size);
        v
    }

    /// Stored entries of all levels over those of the finest.
    pub fn operator_complexity(&self) -> f64 {
        let s = self.sizes();
        let total: usize = s.iter().map(|l| l.nonzeros).sum();
        total as f64 / s[0].nonzeros.max(1) as f64
    }

    /// Bytes held by the hierarchy (the finest operator, the caller's, excluded).
    pub fn bytes(&self) -> usize {
        self.levels
            .iter()
            .map(|l| {
                l.a.as_ref().map_or(0, CoarseOperator::bytes)
                    + l.p.bytes()
                    + l.inv_diag.len() * 8
                    + (l.blocks.len() + l.coarse_blocks.len()) * 8
            })
            .sum::<usize>()
            + self.coarse.factor_nnz() * 8
    }

    /// z = M^-1 r: one V-cycle from a zero start, smoothing with `fine` on the finest
    /// level (the matrix of [`Self::new`], or a later one close to it: a tangent that
    /// changed a little keeps the hierarchy of the earlier one).
    ///
    /// # Panics
    /// If the lengths differ from the finest level's.
    pub fn apply(&self, fine: &impl LinearOperator, r: &[f64], z: &mut [f64]) {
        self.cycle(fine, 0, r, z);
    }

    fn cycle(&self, fine: &impl LinearOperator, l: usize, b: &[f64], x: &mut [f64]) {
        let Some(level) = self.levels.get(l) else {
            x.copy_from_slice(b);
            self.coarse.solve_in_place(x);
            return;
        };
        match &level.a {
            Some(CoarseOperator::Blocks(a)) => self.level_cycle(fine, level, a, l, b, x),
            Some(CoarseOperator::Upper(a)) => self.level_cycle(fine, level, a, l, b, x),
            Some(CoarseOperator::Full(a)) => self.level_cycle(fine, level, a, l, b, x),
            None => self.level_cycle(fine, level, fine, l, b, x),
        }
    }

    /// Smoothing with `a` (the operator of level `l`), the coarse correction, smoothing.
    fn level_cycle(
        &self,
        fine: &impl LinearOperator,
        level: &Level,
        a: &impl LinearOperator,
        l: usize,
        b: &[f64],
        x: &mut [f64],
    ) {
        let n = b.len();
        let (mut r, mut d) = (vec![0.0; n], vec![0.0; n]);
        x.iter_mut().for_each(|v| *v = 0.0);
        let g = &level.inv_diag;
        level.smoother.smooth(a, g, b, x, true, &mut r, &mut d);
        a.mul_into(x, &mut r);
        r.par_iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
        let (fb, cb) = (&level.blocks, &level.coarse_blocks);
        let mut rc = vec![0.0; cb[cb.len() - 1]];
        level.p.mul_transpose_into(fb, cb, &r, &mut rc);
        let mut xc = vec![0.0; rc.len()];
        self.cycle(fine, l + 1, &rc, &mut xc);
        level.p.mul_add(fb, cb, &xc, x);
        level.smoother.smooth(a, g, b, x, false, &mut r, &mut d);
    }
}

/// The Galerkin coarse operator P^T A P in blocks (node by aggregate on the finest
/// level): A P first, from the scalar rows of A, then P^T (A P) by coarse block rows,
/// without forming P^T; the coarse operator goes back to scalar rows.
fn galerkin(a: &CsrMatrix, blocks: &[usize], coarse_blocks: &[usize], p: &BlockCsr) -> CsrMatrix {
    let ap = p.left_multiply(a, blocks);
    let coarse = p.transpose_multiply(&ap);
    drop(ap);
    coarse.to_csr(coarse_blocks, coarse_blocks)
}

/// The strong connections between blocks, as adjacency lists without self loops.
fn strength_graph(a: &CsrMatrix, blocks: &[usize], theta: f64) -> (Vec<usize>, Vec<u32>) {
    let nb = blocks.len() - 1;
    let mut block_of = vec![0u32; a.rows];
    for i in 0..nb {
        block_of[blocks[i]..blocks[i + 1]].fill(i as u32);
    }
    // Squared Frobenius norms of the blocks of each block row.
    let mut marker = vec![usize::MAX; nb];
    let mut rows: Vec<Vec<(u32, f64)>> = Vec::with_capacity(nb);
    let mut self_norm = vec![0.0; nb];
    for i in 0..nb {
        let mut row: Vec<(u32, f64)> = Vec::new();
        for eq in blocks[i]..blocks[i + 1] {
            for p in a.row_ptr[eq]..a.row_ptr[eq + 1] {
                let j = block_of[a.col_idx[p] as usize] as usize;
                let v = a.values[p] * a.values[p];
                if marker[j] == usize::MAX {
                    marker[j] = row.len();
                    row.push((j as u32, v));
                } else {
                    row[marker[j]].1 += v;
                }
            }
        }
        for &(j, v) in &row {
            marker[j as usize] = usize::MAX;
            if j as usize == i {
                self_norm[i] = v.sqrt();
            }
        }
        rows.push(row);
    }
    let mut xadj = Vec::with_capacity(nb + 1);
    xadj.push(0);
    let mut adj = Vec::new();
    for (i, row) in rows.into_iter().enumerate() {
        let mut strong: Vec<u32> = row
            .into_iter()
            .filter(|&(j, v)| {
                j as usize != i && v.sqrt() > theta * (self_norm[i] * self_norm[j as usize]).sqrt()
            })
            .map(|(j, _)| j)
            .collect();
        strong.sort_unstable();
        adj.extend_from_slice(&strong);
        xadj.push(adj.len());
    }
    (xadj, adj)
}

const UNSET: u32 = u32::MAX;

/// Greedy aggregation: (1) a block whose neighbours are all free starts an aggregate with
/// them; (2) a block left over joins the aggregate of a neighbour from (1); (3) what
/// remains forms aggregates with its free neighbours. Returns the aggregate of each block
/// and the number of aggregates.
fn aggregate(xadj: &[usize], adj: &[u32]) -> (Vec<u32>, usize) {
    let nb = xadj.len() - 1;
    let mut agg = vec![UNSET; nb];
    let mut count = 0u32;
    let neighbours = |i: usize| &adj[xadj[i]..xadj[i + 1]];
    for i in 0..nb {
        if agg[i] == UNSET && neighbours(i).iter().all(|&j| agg[j as usize] == UNSET) {
            agg[i] = count;
            for &j in neighbours(i) {
                agg[j as usize] = count;
            }
            count += 1;
        }
    }
    let first = agg.clone();
    for i in 0..nb {
        if agg[i] == UNSET {
            if let Some(&j) = neighbours(i).iter().find(|&&j| first[j as usize] != UNSET) {
                agg[i] = first[j as usize];
            }
        }
    }
    for i in 0..nb {
        if agg[i] == UNSET {
            agg[i] = count;
            for &j in neighbours(i) {
                if agg[j as usize] == UNSET {
                    agg[j as usize] = count;
                }
            }
            count += 1;
        }
    }
    (agg, count as usize)
}

/// The tentative prolongator: per aggregate, the near-null space restricted to its dofs is
/// factored B_a = Q_a R_a (modified Gram-Schmidt, twice, dropping dependent columns); Q_a
/// is the aggregate's block of the prolongator, R_a its rows of the coarse near-null
/// space. Returns the prolongator, the coarse near-null space and the coarse blocks.
fn tentative(
    blocks: &[usize],
    agg: &[u32],
    n_agg: usize,
    b: &[f64],
    k: usize,
) -> (CsrMatrix, Vec<f64>, Vec<usize>) {
    let n = blocks[blocks.len() - 1];
    // Dofs of each aggregate, in block order.
    let mut agg_ptr = vec![0usize; n_agg + 1];
    for (i, &a) in agg.iter().enumerate() {
        agg_ptr[a as usize + 1] += blocks[i + 1] - blocks[i];
    }
    for a in 0..n_agg {
        agg_ptr[a + 1] += agg_ptr[a];
    }
    let mut next = agg_ptr.clone();
    let mut dofs = vec![0usize; n];
    for (i, &a) in agg.iter().enumerate() {
        for eq in blocks[i]..blocks[i + 1] {
            dofs[next[a as usize]] = eq;
            next[a as usize] += 1;
        }
    }
    let mut coarse_blocks = vec![0usize; n_agg + 1];
    let mut b_coarse = Vec::with_capacity(n_agg * k * k);
    // Per fine dof: first coarse column and the kept part of its Q row.
    let mut row_cols = vec![0usize; n];
    let mut row_vals: Vec<Vec<f64>> = vec![Vec::new(); n];
    for a in 0..n_agg {
        let members = &dofs[agg_ptr[a]..agg_ptr[a + 1]];
        let (q, r) = gram_schmidt(members, b, k);
        let kept = r.len() / k;
        coarse_blocks[a + 1] = coarse_blocks[a] + kept;
        b_coarse.extend_from_slice(&r);
        for (local, &eq) in members.iter().enumerate() {
            row_cols[eq] = coarse_blocks[a];
            row_vals[eq] = (0..kept).map(|c| q[c * members.len() + local]).collect();
        }
    }
    let mut row_ptr = Vec::with_capacity(n + 1);
    row_ptr.push(0);
    let mut col_idx = Vec::new();
    let mut values = Vec::new();
    for eq in 0..n {
        for (c, v) in row_vals[eq].iter().enumerate() {
            col_idx.push((row_cols[eq] + c) as u32);
            values.push(*v);
        }
        row_ptr.push(col_idx.len());
    }
    let t = CsrMatrix {
        rows: n,
        cols: coarse_blocks[n_agg],
        row_ptr,
        col_idx,
        values,
    };
    (t, b_coarse, coarse_blocks)
}

/// Q (kept columns, each of `members.len()` entries, one after the other) and R (kept
/// rows of `k` entries) of the near-null space's rows `members`.
fn gram_schmidt(members: &[usize], b: &[f64], k: usize) -> (Vec<f64>, Vec<f64>) {
    let m = members.len();
    let mut q: Vec<f64> = Vec::with_capacity(m * k);
    let mut r: Vec<f64> = Vec::with_capacity(k * k);
    let mut kept = 0;
    let mut v = vec![0.0; m];
    for c in 0..k {
        for (local, &eq) in members.iter().enumerate() {
            v[local] = b[eq * k + c];
        }
        let original = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut coefficients = vec![0.0; kept];
        for _ in 0..2 {
            for (j, h) in coefficients.iter_mut().enumerate() {
                let qj = &q[j * m..(j + 1) * m];
                let proj: f64 = qj.iter().zip(&v).map(|(a, b)| a * b).sum();
                v.iter_mut().zip(qj).for_each(|(x, qv)| *x -= proj * qv);
                *h += proj;
            }
        }
        let rest = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        for (j, h) in coefficients.iter().enumerate() {
            r[j * k + c] = *h;
        }
        if original > 0.0 && rest > 1e-8 * original {
            q.extend(v.iter().map(|x| x / rest));
            r.extend(std::iter::repeat_n(0.0, k));
            r[kept * k + c] = rest;
            kept += 1;
        }
    }
    (q, r)
}

/// P = (I - omega D^-1 A) T with omega = 4 / (3 lambda_max(D^-1 A)), in the blocks of `t`
/// (block rows `blocks`, one block per row: the aggregate of the block).
fn smooth_prolongator(
    a: &CsrMatrix,
    blocks: &[usize],
    inv_diag: &[f64],
    largest: f64,
    t: &BlockCsr,
) -> BlockCsr {
    let omega = 4.0 / (3.0 * largest);
    let mut p = t.left_multiply(a, blocks);
    let (r, c) = (p.r, p.c);
    let size = r * c;
    let (row_ptr, col_idx) = (&p.row_ptr, &p.col_idx);
    p.values
        .par_chunks_mut(size)
        .enumerate()
        .with_min_len(1024)
        .for_each(|(q, block)| {
            // The block row of block q (row_ptr is sorted: the last row starting at or
            // before q).
            let i = row_ptr.partition_point(|&s| s <= q) - 1;
            let j = col_idx[q];
            let tq = (t.row_ptr[i]..t.row_ptr[i + 1]).find(|&s| t.col_idx[s] == j);
            for l in 0..blocks[i + 1] - blocks[i] {
                let scale = omega * inv_diag[blocks[i] + l];
                let row = &mut block[l * c..(l + 1) * c];
                row.iter_mut().for_each(|v| *v *= -scale);
                if let Some(s) = tq {
                    let trow = &t.values[s * size + l * c..s * size + (l + 1) * c];
                    row.iter_mut().zip(trow).for_each(|(v, tv)| *v += tv);
                }
            }
        });
    p
}
