//! Global matrices: assembly of element blocks into faer sparse (CSC) matrices, the split of the
//! DOFs into free and prescribed ones, and Cholesky factorizations that reuse one symbolic
//! analysis.
//!
//! Nodes are numbered left to right with 3 DOFs each, so every matrix is banded (half bandwidth
//! 5) and the sparse Cholesky costs O(n): no fill beyond the band.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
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
    /// `keep` maps to `Some` (renumbered). Every block entry is inserted, zeros included, so all
    /// matrices assembled over the same mesh and map share one sparsity pattern.
    pub fn assemble(blocks: &[Matrix6<f64>], keep: &[Option<usize>], n: usize) -> Self {
        let mut triplets = Vec::with_capacity(36 * blocks.len());
        for (e, block) in blocks.iter().enumerate() {
            for i in 0..6 {
                let Some(r) = keep[3 * e + i] else { continue };
                for j in 0..6 {
                    let Some(c) = keep[3 * e + j] else { continue };
                    triplets.push(Triplet::new(r, c, block[(i, j)]));
                }
            }
        }
        let inner = SparseColMat::try_new_from_triplets(n, n, &triplets)
            .expect("triplet indices are within the matrix by construction");
        Self { inner }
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
