//! Global matrices: assembly of element blocks into faer sparse (CSC) matrices, the split of the
//! DOFs into free and prescribed ones, and Cholesky factorizations that reuse one symbolic
//! analysis.
//!
//! Nodes are numbered left to right with 3 DOFs each, so every matrix is banded (half bandwidth
//! 5) and the sparse Cholesky costs O(n): no fill beyond the band.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Mat, Side};
use nalgebra::Matrix6;

/// Which global DOFs are unknowns and which are held at prescribed values.
#[derive(Debug, Clone, PartialEq)]
pub struct DofMap {
    /// Total DOF count, 3 per node.
    pub total: usize,
    /// For each global DOF, its index among the free DOFs, or `None` if prescribed.
    pub free_index: Vec<Option<usize>>,
    /// Global indices of the free DOFs, increasing.
    pub free: Vec<usize>,
    /// Prescribed DOFs with their values.
    pub prescribed: Vec<(usize, f64)>,
}

impl DofMap {
    /// A map of `total` DOFs with the given prescribed `(dof, value)` pairs.
    pub fn new(total: usize, prescribed: Vec<(usize, f64)>) -> Self {
        let mut free_index = vec![Some(0); total];
        for &(d, _) in &prescribed {
            free_index[d] = None;
        }
        let mut free = Vec::with_capacity(total);
        for (d, slot) in free_index.iter_mut().enumerate() {
            if slot.is_some() {
                *slot = Some(free.len());
                free.push(d);
            }
        }
        Self {
            total,
            free_index,
            free,
            prescribed,
        }
    }

    /// The free entries of a global vector.
    pub fn gather(&self, global: &[f64]) -> Vec<f64> {
        self.free.iter().map(|&d| global[d]).collect()
    }

    /// Write free entries into a global vector (prescribed entries untouched).
    pub fn scatter(&self, free: &[f64], global: &mut [f64]) {
        for (&d, &v) in self.free.iter().zip(free) {
            global[d] = v;
        }
    }

    /// A global vector holding the prescribed values and zeros elsewhere.
    pub fn prescribed_vector(&self) -> Vec<f64> {
        let mut v = vec![0.0; self.total];
        for &(d, x) in &self.prescribed {
            v[d] = x;
        }
        v
    }
}

/// A symmetric sparse matrix stored with both triangles, so products need no transposes.
#[derive(Debug, Clone)]
pub struct SymMatrix {
    inner: SparseColMat<usize, f64>,
}

impl SymMatrix {
    /// Assemble `blocks[e]` at the global DOFs `3e..3e+6`, keeping only the rows and columns
    /// `keep` maps to `Some` (renumbered, increasing). The CSC pattern is built directly from
    /// the mesh: column `g` (a DOF of node `i`) holds every row of nodes `i-1..=i+1`, explicit
    /// zeros included, so all matrices of one mesh and map share one pattern and assembly is
    /// O(elements) (no triplet sort).
    pub fn assemble(blocks: &[Matrix6<f64>], keep: &[Option<usize>], n: usize) -> Self {
        let total = keep.len();
        debug_assert_eq!(total, 3 * (blocks.len() + 1));
        // kept_before[g]: how many kept DOFs precede g.
        let mut kept_before = Vec::with_capacity(total + 1);
        let mut count = 0;
        for k in keep {
            kept_before.push(count);
            count += usize::from(k.is_some());
        }
        kept_before.push(count);
        debug_assert_eq!(count, n);
        let band = |g: usize| {
            let node = g / 3;
            let first = 3 * node.saturating_sub(1);
            let last = (3 * (node + 1) + 3).min(total);
            (first, last)
        };
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(9 * n);
        col_ptr.push(0);
        for (g, k) in keep.iter().enumerate() {
            if k.is_none() {
                continue;
            }
            let (first, last) = band(g);
            row_idx.extend(keep[first..last].iter().flatten());
            col_ptr.push(row_idx.len());
        }
        let mut val = vec![0.0; row_idx.len()];
        for (e, block) in blocks.iter().enumerate() {
            for b in 0..6 {
                let cg = 3 * e + b;
                let Some(c) = keep[cg] else { continue };
                let first = kept_before[band(cg).0];
                for a in 0..6 {
                    let rg = 3 * e + a;
                    if keep[rg].is_some() {
                        val[col_ptr[c] + kept_before[rg] - first] += block[(a, b)];
                    }
                }
            }
        }
        let pattern = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        Self {
            inner: SparseColMat::new(pattern, val),
        }
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.inner.nrows()
    }

    /// `y = A x`.
    pub fn mul(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.dim()];
        self.mul_add(1.0, x, &mut y);
        y
    }

    /// `y += s A x`.
    pub fn mul_add(&self, s: f64, x: &[f64], y: &mut [f64]) {
        let a = self.inner.as_ref();
        let (col_ptr, row_idx, val) = (a.col_ptr(), a.row_idx(), a.val());
        for (j, &xj) in x.iter().enumerate() {
            let sx = s * xj;
            if sx == 0.0 {
                continue;
            }
            for k in col_ptr[j]..col_ptr[j + 1] {
                y[row_idx[k]] += val[k] * sx;
            }
        }
    }

    /// `x^T A x / 2`.
    pub fn energy(&self, x: &[f64]) -> f64 {
        0.5 * dot(x, &self.mul(x))
    }

    /// `sum_i c_i A_i` of matrices sharing this pattern.
    pub fn combine(terms: &[(f64, &SymMatrix)]) -> SymMatrix {
        let first = terms[0].1;
        let mut val = vec![0.0; first.inner.val().len()];
        for (c, m) in terms {
            debug_assert_eq!(
                m.inner.symbolic().col_ptr(),
                first.inner.symbolic().col_ptr()
            );
            debug_assert_eq!(
                m.inner.symbolic().row_idx(),
                first.inner.symbolic().row_idx()
            );
            if *c != 0.0 {
                for (v, &x) in val.iter_mut().zip(m.inner.val()) {
                    *v += c * x;
                }
            }
        }
        SymMatrix {
            inner: SparseColMat::new(
                first.inner.symbolic().to_owned().expect("pattern copy"),
                val,
            ),
        }
    }

    /// A dense copy (for the dense eigensolver on small meshes).
    pub fn to_dense(&self) -> Mat<f64> {
        self.inner.to_dense()
    }

    /// Call `f(row, column, value)` for every stored entry (both triangles).
    pub fn for_each_entry(&self, mut f: impl FnMut(usize, usize, f64)) {
        let a = self.inner.as_ref();
        let (col_ptr, row_idx, val) = (a.col_ptr(), a.row_idx(), a.val());
        for j in 0..self.dim() {
            for k in col_ptr[j]..col_ptr[j + 1] {
                f(row_idx[k], j, val[k]);
            }
        }
    }

    /// The largest absolute column sum, an upper bound of the spectral norm.
    pub fn norm_1(&self) -> f64 {
        let mut sums = vec![0.0_f64; self.dim()];
        self.for_each_entry(|_, j, v| sums[j] += v.abs());
        sums.into_iter().fold(0.0, f64::max)
    }

    /// The diagonal.
    pub fn diagonal(&self) -> Vec<f64> {
        let a = self.inner.as_ref();
        let (col_ptr, row_idx, val) = (a.col_ptr(), a.row_idx(), a.val());
        (0..self.dim())
            .map(|j| {
                (col_ptr[j]..col_ptr[j + 1])
                    .find(|&k| row_idx[k] == j)
                    .map_or(0.0, |k| val[k])
            })
            .collect()
    }
}

/// The dot product.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A matrix that is not positive definite: the supports leave a rigid-body motion free, or the
/// data is not physical.
#[derive(Debug, Clone, PartialEq)]
pub struct NotPositiveDefinite;

/// A sparse Cholesky factorization `A = L L^T`.
#[derive(Debug, Clone)]
pub struct Cholesky {
    llt: Llt<usize, f64>,
}

/// The symbolic analysis (ordering and elimination tree) of a pattern, computed once per mesh and
/// shared by every numeric factorization on it.
#[derive(Debug, Clone)]
pub struct Symbolic {
    inner: SymbolicLlt<usize>,
}

impl Symbolic {
    /// Analyse the pattern of `a`.
    pub fn new(a: &SymMatrix) -> Self {
        let inner = SymbolicLlt::try_new(a.inner.symbolic(), Side::Lower)
            .expect("symbolic Cholesky of a banded pattern cannot fail");
        Self { inner }
    }

    /// Numeric factorization of `a` (which must have the analysed pattern).
    pub fn factorize(&self, a: &SymMatrix) -> Result<Cholesky, NotPositiveDefinite> {
        Llt::try_new_with_symbolic(self.inner.clone(), a.inner.as_ref(), Side::Lower)
            .map(|llt| Cholesky { llt })
            .map_err(|_| NotPositiveDefinite)
    }
}

impl Cholesky {
    /// Solve `A x = b` in place.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let col = faer::ColMut::from_slice_mut(b);
        self.llt.solve_in_place(col.as_mat_mut());
    }

    /// Solve `A X = B` for a dense block of right-hand sides in place.
    pub fn solve_mat_in_place(&self, b: &mut Mat<f64>) {
        self.llt.solve_in_place(b.as_mut());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The banded CSC assembly equals a plain dense assembly, with and without eliminated DOFs
    /// (exact: the same additions in the same order per entry).
    #[test]
    fn banded_assembly_matches_dense_assembly() {
        let blocks: Vec<Matrix6<f64>> = (0..4)
            .map(|e| {
                Matrix6::from_fn(|i, j| {
                    (1 + e * 36 + i * 6 + j) as f64 + if i == j { 100.0 } else { 0.0 }
                })
            })
            .map(|m| m + m.transpose())
            .collect();
        let total = 15;
        for removed in [vec![], vec![0, 1, 2, 13], vec![4, 7, 14]] {
            let map = DofMap::new(total, removed.iter().map(|&d| (d, 0.0)).collect());
            let n = map.free.len();
            let a = SymMatrix::assemble(&blocks, &map.free_index, n).to_dense();
            let mut full = vec![vec![0.0; total]; total];
            for (e, b) in blocks.iter().enumerate() {
                for i in 0..6 {
                    for j in 0..6 {
                        full[3 * e + i][3 * e + j] += b[(i, j)];
                    }
                }
            }
            for (r, &gr) in map.free.iter().enumerate() {
                for (c, &gc) in map.free.iter().enumerate() {
                    assert_eq!(a[(r, c)], full[gr][gc], "removed {removed:?}: ({gr}, {gc})");
                }
            }
        }
    }
}
