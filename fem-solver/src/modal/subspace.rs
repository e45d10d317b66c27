//! Subspace iteration (Bathe) for the lowest modes of a large mesh: each iteration solves with
//! the sparse factorization of `K + sigma M`, so its cost is linear in the mesh.

use super::BACKWARD_TOLERANCE;
use super::eigen::{self, Reduction};
use crate::assembly::{SymMatrix, Symbolic, dot};
use crate::error::SolveError;
use faer::Mat;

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

/// The `q = max(2 count, count + 8)` Ritz pairs of `K x = lambda M x` after convergence of the
/// lowest `count`, increasing, `X^T M X = I`. `sigma > 0` keeps `K + sigma M` positive
/// definite with rigid-body modes free; it is undone in the Rayleigh quotients.
pub fn lowest(
    k: &SymMatrix,
    m: &SymMatrix,
    sigma: f64,
    count: usize,
) -> Result<(Vec<f64>, Mat<f64>), SolveError> {
    let n = k.dim();
    let q = (2 * count).max(count + 8).min(n);
    let k_sigma = SymMatrix::combine(&[(1.0, k), (sigma, m)]);
    let chol = Symbolic::new(&k_sigma)
        .factorize(&k_sigma)
        .map_err(|_| SolveError::Mechanism { analysis: "modal" })?;
    // Deterministic pseudo-random start (a linear congruential sequence).
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut x = Mat::from_fn(n, q, |_, _| {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    });
    let (k_norm, m_norm) = (k_sigma.norm_1(), m.norm_1());
    let mut previous = vec![f64::INFINITY; count];
    for _ in 0..500 {
        let b = sparse_times(m, &x);
        let mut y = b.clone();
        chol.solve_mat_in_place(&mut y);
        let k_r = y.transpose() * &b;
        let k_r = Mat::from_fn(q, q, |i, j| 0.5 * (k_r[(i, j)] + k_r[(j, i)]));
        let m_r = y.transpose() * sparse_times(m, &y);
        let m_r = Mat::from_fn(q, q, |i, j| 0.5 * (m_r[(i, j)] + m_r[(j, i)]));
        // K_r is positive definite; M_r only semi-definite once vectors of a small family
        // converge onto each other, so reduce with K_r.
        let (lambda, qv) = eigen::generalized(&k_r, &m_r, 0.0, Reduction::ShiftInvert)?;
        x = &y * &qv;
        // Relative to the highest wanted eigenvalue: rigid-body modes (lambda = sigma, tiny)
        // carry round-off of the order of the others and would never meet a relative test.
        let scale = lambda[count - 1].abs();
        let settled = (0..count).all(|i| (lambda[i] - previous[i]).abs() <= 1e-12 * scale);
        previous.copy_from_slice(&lambda[..count]);
        // The vectors converge as the square root of the eigenvalues: go on until every wanted
        // pair also meets the backward-error check with two decades to spare.
        let converged = settled
            && (0..count).all(|j| {
                let col: Vec<f64> = (0..n).map(|i| x[(i, j)]).collect();
                let mut r = k_sigma.mul(&col);
                m.mul_add(-lambda[j], &col, &mut r);
                let eta = dot(&r, &r).sqrt()
                    / ((k_norm + lambda[j].abs() * m_norm) * dot(&col, &col).sqrt());
                eta <= 1e-2 * BACKWARD_TOLERANCE
            });
        if converged {
            // The Ritz values are those of K + sigma M, found without a product with K (whose
            // round-off would be eps lambda_max, 25 rad^2/s^2 on a rigid-body mode of a fine
            // mesh): undo the shift.
            return Ok((lambda.into_iter().map(|l| l - sigma).collect(), x));
        }
    }
    Err(SolveError::NoConvergence(format!(
        "modal: subspace iteration for {count} modes did not converge in 500 iterations"
    )))
}
