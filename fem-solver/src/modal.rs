//! Natural frequencies and mode shapes: `K phi = omega^2 M phi` over the free DOFs.
//!
//! Up to [`DENSE_LIMIT`] free DOFs the problem is reduced with the Cholesky factor of M,
//! `L^-1 K L^-T y = lambda y`, and solved densely (all modes, exact to round-off). Larger meshes
//! use subspace iteration (Bathe) with the sparse factorization of `K + sigma M`: the cost per
//! iteration is linear in the mesh, and only the lowest modes are wanted.

use crate::assembly::{SymMatrix, dot};
use crate::beam::{Beam, NODE_DOFS};
use crate::error::SolveError;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, Par, Side};

/// Free-DOF count up to which the dense solver is used (a 1000 x 1000 symmetric
/// eigenproblem takes a fraction of a second).
pub const DENSE_LIMIT: usize = 1000;

/// The lowest modes of a beam.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// Angular frequencies, rad/s, increasing.
    pub omega: Vec<f64>,
    /// Mode shapes as global DOF vectors, mass-normalized (`phi^T M phi = 1`), signed so the
    /// largest |w| is positive.
    pub shapes: Vec<Vec<f64>>,
}

impl Modes {
    /// Frequencies in Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega
            .iter()
            .map(|w| w / (2.0 * std::f64::consts::PI))
            .collect()
    }
}

/// The lowest `count` modes (fewer if the beam has fewer free DOFs).
pub fn solve(beam: &Beam, count: usize) -> Result<Modes, SolveError> {
    let n = beam.dofs().free.len();
    let count = count.min(n);
    let (lambda, vectors) = if n <= DENSE_LIMIT {
        dense_generalized(
            &beam.stiffness_free().to_dense(),
            &beam.mass_free().to_dense(),
        )?
    } else {
        subspace_iteration(beam, count)?
    };
    let mut modes = Modes {
        omega: Vec::with_capacity(count),
        shapes: Vec::with_capacity(count),
    };
    for i in 0..count {
        modes.omega.push(lambda[i].max(0.0).sqrt());
        let mut shape = vec![0.0; beam.dof_count()];
        let free: Vec<f64> = (0..n).map(|r| vectors[(r, i)]).collect();
        beam.dofs().scatter(&free, &mut shape);
        let peak = shape
            .iter()
            .skip(1)
            .step_by(NODE_DOFS)
            .copied()
            .fold(0.0_f64, |m, w| if w.abs() > m.abs() { w } else { m });
        if peak < 0.0 {
            shape.iter_mut().for_each(|x| *x = -*x);
        }
        modes.shapes.push(shape);
    }
    Ok(modes)
}

/// The highest angular frequency of the mesh, rad/s, and whether it is exact. Exact (dense
/// eigenvalues) up to [`DENSE_LIMIT`] free DOFs; beyond, the patch bound of [`patch_bound`],
/// which is never below the true value (safe for an explicit step) and 1-22 % above it.
pub fn max_frequency(beam: &Beam) -> (f64, bool) {
    let n = beam.dofs().free.len();
    if n == 0 {
        return (0.0, true);
    }
    if n <= DENSE_LIMIT
        && let Ok((a, _)) = reduce(
            &beam.stiffness_free().to_dense(),
            &beam.mass_free().to_dense(),
        )
        && let Ok(ev) = a.self_adjoint_eigenvalues(Side::Lower)
    {
        return (ev.last().copied().unwrap_or(0.0).max(0.0).sqrt(), true);
    }
    (patch_bound(beam, PATCH_ELEMENTS), false)
}

/// Elements per patch of [`patch_bound`]: at 20 the highest frequency of a uniform free-free
/// patch has converged to that of a long mesh with a free end to 1e-6 (5 elements: 2 % above,
/// 1 element: 53 % above for the reference strip).
pub const PATCH_ELEMENTS: usize = 20;

/// An upper bound of the highest angular frequency (rad/s) from overlapping patches of `size`
/// consecutive elements (a generalization of the Irons-Treharne element bound).
///
/// Split K and M into patch pieces: patch p (elements i..i+size) takes `K_e / c_e` and
/// `M_e / c_e` of each of its elements, `c_e` being the number of patches covering element e,
/// so the pieces sum to K and M. Then for any x, `x.Kx = sum x_p.K_p x_p <= max_p lambda_p
/// sum x_p.M_p x_p = max_p lambda_p x.Mx`, so `lambda_max <= max_p lambda_p`, each `lambda_p`
/// the largest eigenvalue of a small dense patch problem (with the mesh's constraints on its
/// nodes). All interior patches are equal and solved once.
pub fn patch_bound(beam: &Beam, size: usize) -> f64 {
    let n_el = beam.elements();
    let size = size.clamp(1, n_el);
    let patches = n_el - size + 1;
    let cover = |e: usize| (e + 1).min(size).min(n_el - e).min(patches);
    let (ke, me) = beam.element_matrices();
    let free = &beam.dofs().free_index;
    let mut interior: Option<f64> = None;
    let mut worst: f64 = 0.0;
    for p in 0..patches {
        let first_dof = 3 * p;
        let dofs = 3 * (size + 1);
        let uniform = (p..p + size).all(|e| cover(e) == size);
        let constrained = (first_dof..first_dof + dofs).any(|d| free[d].is_none());
        if uniform
            && !constrained
            && let Some(l) = interior
        {
            worst = worst.max(l);
            continue;
        }
        // Local numbering of the patch's free DOFs.
        let mut local = vec![None; dofs];
        let mut count = 0;
        for (i, slot) in local.iter_mut().enumerate() {
            if free[first_dof + i].is_some() {
                *slot = Some(count);
                count += 1;
            }
        }
        if count == 0 {
            continue;
        }
        let mut k = Mat::<f64>::zeros(count, count);
        let mut m = Mat::<f64>::zeros(count, count);
        for e in p..p + size {
            let w = 1.0 / cover(e) as f64;
            let base = 3 * (e - p);
            for a in 0..6 {
                let Some(r) = local[base + a] else { continue };
                for b in 0..6 {
                    let Some(c) = local[base + b] else { continue };
                    k[(r, c)] += w * ke[(a, b)];
                    m[(r, c)] += w * me[(a, b)];
                }
            }
        }
        let lambda = reduce(&k, &m)
            .ok()
            .and_then(|(a, _)| a.self_adjoint_eigenvalues(Side::Lower).ok())
            .and_then(|ev| ev.last().copied())
            .unwrap_or(f64::INFINITY);
        if uniform && !constrained {
            interior = Some(lambda);
        }
        worst = worst.max(lambda);
    }
    worst.max(0.0).sqrt()
}

/// `(L^-1 K L^-T, L)` with `M = L L^T`.
fn reduce(k: &Mat<f64>, m: &Mat<f64>) -> Result<(Mat<f64>, Mat<f64>), SolveError> {
    let llt = m.llt(Side::Lower).map_err(|_| {
        SolveError::NoConvergence("the mass matrix is not positive definite".into())
    })?;
    let l = llt.L().to_owned();
    let mut b = k.clone();
    solve_lower_triangular_in_place(l.as_ref(), b.as_mut(), Par::Seq);
    let mut a = b.transpose().to_owned();
    solve_lower_triangular_in_place(l.as_ref(), a.as_mut(), Par::Seq);
    // Symmetrize away the round-off of the two solves.
    let a = Mat::from_fn(a.nrows(), a.ncols(), |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    Ok((a, l))
}

/// All eigenpairs of `K x = lambda M x`, increasing, with `X^T M X = I`.
fn dense_generalized(k: &Mat<f64>, m: &Mat<f64>) -> Result<(Vec<f64>, Mat<f64>), SolveError> {
    let (a, l) = reduce(k, m)?;
    let eig = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| SolveError::NoConvergence("the dense eigen solver did not converge".into()))?;
    let lambda: Vec<f64> = (0..a.nrows()).map(|i| eig.S()[i]).collect();
    let mut x = eig.U().to_owned();
    solve_upper_triangular_in_place(l.transpose(), x.as_mut(), Par::Seq);
    Ok((lambda, x))
}

/// Columnwise `A X` for a sparse `A`.
fn sparse_times(a: &SymMatrix, x: &Mat<f64>) -> Mat<f64> {
    let mut out = Mat::zeros(x.nrows(), x.ncols());
    let mut col = vec![0.0; x.nrows()];
    for j in 0..x.ncols() {
        for (i, c) in col.iter_mut().enumerate() {
            *c = x[(i, j)];
        }
        let y = a.mul(&col);
        for (i, v) in y.into_iter().enumerate() {
            out[(i, j)] = v;
        }
    }
    out
}

/// Lowest `count` eigenpairs by subspace iteration with `q = max(2 count, count + 8)` vectors.
/// A free-free beam has a singular K, so the iteration runs on `K + sigma M` with sigma =
/// EI / (mu L^4), far below the first elastic eigenvalue (about 500 times that).
fn subspace_iteration(beam: &Beam, count: usize) -> Result<(Vec<f64>, Mat<f64>), SolveError> {
    let n = beam.dofs().free.len();
    let q = (2 * count).max(count + 8).min(n);
    let s = beam.section();
    let mut sigma = 0.0;
    let chol = match beam.factorize(1.0, 0.0, 0.0) {
        Ok(c) => c,
        Err(_) => {
            sigma = s.ei / (s.mu * beam.length().powi(4));
            beam.factorize(1.0, sigma, 0.0)
                .map_err(|_| SolveError::Mechanism { analysis: "modal" })?
        }
    };
    let m = beam.mass_free();
    let k_sigma = SymMatrix::combine(&[(1.0, beam.stiffness_free()), (sigma, m)]);
    // Deterministic pseudo-random start (a linear congruential sequence).
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut x = Mat::from_fn(n, q, |_, _| {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    });
    let mut previous = vec![f64::INFINITY; count];
    for _ in 0..500 {
        let b = sparse_times(m, &x);
        let mut y = b.clone();
        chol.solve_mat_in_place(&mut y);
        let k_r = y.transpose() * &b;
        let k_r = Mat::from_fn(q, q, |i, j| 0.5 * (k_r[(i, j)] + k_r[(j, i)]));
        let m_r = y.transpose() * sparse_times(m, &y);
        let m_r = Mat::from_fn(q, q, |i, j| 0.5 * (m_r[(i, j)] + m_r[(j, i)]));
        let (lambda, qv) = dense_generalized(&k_r, &m_r)?;
        x = &y * &qv;
        // Relative to the highest wanted eigenvalue: rigid-body modes (lambda = sigma, tiny)
        // carry round-off of the order of the others and would never meet a relative test.
        let scale = lambda[count - 1].abs();
        let converged = (0..count).all(|i| (lambda[i] - previous[i]).abs() <= 1e-12 * scale);
        previous.copy_from_slice(&lambda[..count]);
        if converged {
            // Rayleigh quotients on the shifted matrix, then undo the shift.
            let lambda = (0..q)
                .map(|j| {
                    let col: Vec<f64> = (0..n).map(|i| x[(i, j)]).collect();
                    dot(&col, &k_sigma.mul(&col)) / dot(&col, &m.mul(&col)) - sigma
                })
                .collect();
            return Ok((lambda, x));
        }
    }
    Err(SolveError::NoConvergence(format!(
        "subspace iteration for {count} modes did not converge in 500 iterations"
    )))
}
