//! Dense symmetric eigen-solvers for the modal analysis, and the workaround for a faer defect.
//!
//! faer 0.24.4's `self_adjoint_eigen` returns wrong eigenpairs from dimension 128 up, where it
//! switches from the tridiagonal QR algorithm to divide and conquer (`SelfAdjointEvdParams::
//! recursion_threshold`, 128 by default): on the Cholesky-reduced pencil of a clamped-clamped
//! frame the returned pairs have residuals of 2e-3 of the matrix norm while `U` stays
//! orthogonal, so eigenvalues are lost or invented (a 0 Hz first mode at 46 elements). The
//! eigenvalues-only path always uses QR and is right. Every dense solve here therefore asks for
//! the QR algorithm explicitly ([`symmetric_eigen`]); docs/fem-solver.md has the standalone
//! reproducer. The modal analysis checks every pair it returns whatever the solver.

use crate::error::SolveError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors, SelfAdjointEvdParams};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Auto, Mat, Par, Side};

/// All eigenpairs of the symmetric `a` (lower triangle read), eigenvalues increasing, by the
/// implicit QR algorithm on its tridiagonal form (never divide and conquer, see the module doc).
pub fn symmetric_eigen(a: &Mat<f64>) -> Result<(Vec<f64>, Mat<f64>), SolveError> {
    let n = a.nrows();
    let mut s = faer::diag::Diag::<f64>::zeros(n);
    let mut u = Mat::<f64>::zeros(n, n);
    let mut params = <SelfAdjointEvdParams as Auto<f64>>::auto();
    params.recursion_threshold = usize::MAX;
    let scratch =
        evd::self_adjoint_evd_scratch::<f64>(n, ComputeEigenvectors::Yes, Par::Seq, params.into());
    evd::self_adjoint_evd(
        a.as_ref(),
        s.as_mut(),
        Some(u.as_mut()),
        Par::Seq,
        MemStack::new(&mut MemBuffer::new(scratch)),
        params.into(),
    )
    .map_err(|_| SolveError::NoConvergence("the dense eigen solver did not converge".into()))?;
    Ok(((0..n).map(|i| s[i]).collect(), u))
}

/// The eigenvalues of the symmetric `a`, increasing (QR on the tridiagonal form).
pub fn symmetric_eigenvalues(a: &Mat<f64>) -> Result<Vec<f64>, SolveError> {
    a.self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| SolveError::NoConvergence("the dense eigen solver did not converge".into()))
}

/// `(L^-1 A L^-T, L)` with `B = L L^T` (`None` if `B` is not positive definite).
fn reduce(a: &Mat<f64>, b: &Mat<f64>) -> Option<(Mat<f64>, Mat<f64>)> {
    let l = b.llt(Side::Lower).ok()?.L().to_owned();
    let mut c = a.clone();
    solve_lower_triangular_in_place(l.as_ref(), c.as_mut(), Par::Seq);
    let mut c = c.transpose().to_owned();
    solve_lower_triangular_in_place(l.as_ref(), c.as_mut(), Par::Seq);
    // Symmetrize away the round-off of the two solves.
    let c = Mat::from_fn(c.nrows(), c.ncols(), |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    Some((c, l))
}

/// The largest eigenvalue of `K x = lambda M x` (`None` if M is not positive definite). The
/// reduction with the factor of M resolves the top of the spectrum to round-off.
pub fn largest_generalized(k: &Mat<f64>, m: &Mat<f64>) -> Option<f64> {
    let (a, _) = reduce(k, m)?;
    symmetric_eigenvalues(&a).ok()?.last().copied()
}

/// How the generalized problem is turned into a standard one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reduction {
    /// Shift and invert: with `S = K + sigma M = L L^T`, the pencil `L^-1 M L^-T y = nu y` has
    /// `nu = 1 / (lambda + sigma)`, so the lowest modes are its largest eigenvalues and carry an
    /// error of round-off relative to themselves rather than to the highest mode (about 1e10
    /// times the first on a fine beam mesh). The high modes lose that accuracy.
    ShiftInvert,
    /// With `M = L L^T`, `L^-1 K L^-T y = lambda y`: every pair is backward stable, the lowest
    /// eigenvalues accurate to round-off times `lambda_max / lambda`.
    Mass,
}

/// All eigenpairs of `K x = lambda M x`, increasing, with `X^T M X = I`. `sigma > 0`, far below
/// the first elastic eigenvalue, keeps `K + sigma M` positive definite when rigid-body modes are
/// free (shift and invert only).
pub fn generalized(
    k: &Mat<f64>,
    m: &Mat<f64>,
    sigma: f64,
    reduction: Reduction,
) -> Result<(Vec<f64>, Mat<f64>), SolveError> {
    let n = k.nrows();
    let not_definite = |what: &str| {
        SolveError::NoConvergence(format!("modal: the {what} matrix is not positive definite"))
    };
    match reduction {
        Reduction::Mass => {
            let (a, l) = reduce(k, m).ok_or_else(|| not_definite("mass"))?;
            let (lambda, mut x) = symmetric_eigen(&a)?;
            solve_upper_triangular_in_place(l.transpose(), x.as_mut(), Par::Seq);
            Ok((lambda, x))
        }
        Reduction::ShiftInvert => {
            let s = Mat::from_fn(n, n, |i, j| k[(i, j)] + sigma * m[(i, j)]);
            let (a, l) = reduce(m, &s).ok_or_else(|| not_definite("shifted stiffness"))?;
            let (nu, y) = symmetric_eigen(&a)?;
            // Largest nu first: lowest lambda first.
            let mut x = Mat::from_fn(n, n, |i, j| y[(i, n - 1 - j)]);
            solve_upper_triangular_in_place(l.transpose(), x.as_mut(), Par::Seq);
            // x^T S x = 1, so x^T M x = nu: rescale to unit modal mass.
            let lambda = (0..n)
                .map(|j| {
                    let v = nu[n - 1 - j].max(f64::MIN_POSITIVE);
                    let scale = 1.0 / v.sqrt();
                    for i in 0..n {
                        x[(i, j)] *= scale;
                    }
                    1.0 / v - sigma
                })
                .collect();
            Ok((lambda, x))
        }
    }
}
