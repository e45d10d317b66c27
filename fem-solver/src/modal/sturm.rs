//! The Sturm count: how many eigenvalues of `K x = lambda M x` lie below a shift, from the
//! inertia of `K - s M` (Sylvester: the number of negative pivots of its LDL^T). It proves that
//! no mode below the shift was missed, whatever found the modes.

use crate::assembly::SymMatrix;

/// The number of eigenvalues below `s`, or `None` if the factorization breaks down at `s` and at
/// two neighbours 1e-9 and 2e-9 above it (a pivot that vanishes or overflows: `s` on an
/// eigenvalue, or within round-off of a rigid-body mode).
pub fn count_below(k: &SymMatrix, m: &SymMatrix, s: f64) -> Option<usize> {
    (0..3).find_map(|i| inertia(k, m, s + f64::from(i) * 1e-9 * s.abs()))
}

/// The negative pivots of the LDL^T of `K - s M`, without pivoting.
fn inertia(k: &SymMatrix, m: &SymMatrix, s: f64) -> Option<usize> {
    let n = k.dim();
    // Lower band of A = K - s M: band[i * (w + 1) + d] = A[i][i - d].
    let mut w = 0;
    k.for_each_entry(|i, j, _| w = w.max(i.abs_diff(j)));
    m.for_each_entry(|i, j, _| w = w.max(i.abs_diff(j)));
    let width = w + 1;
    let mut band = vec![0.0; n * width];
    k.for_each_entry(|i, j, v| {
        if i >= j {
            band[i * width + (i - j)] += v;
        }
    });
    m.for_each_entry(|i, j, v| {
        if i >= j {
            band[i * width + (i - j)] -= s * v;
        }
    });
    // LDL^T without pivoting, in place: band holds L below the diagonal and D on it.
    let mut negative = 0;
    for j in 0..n {
        let first = j.saturating_sub(w);
        let mut d = band[j * width];
        for k in first..j {
            let l = band[j * width + (j - k)];
            d -= l * l * band[k * width];
        }
        if d == 0.0 || !d.is_finite() {
            return None;
        }
        band[j * width] = d;
        negative += usize::from(d < 0.0);
        for i in j + 1..(j + width).min(n) {
            let mut a = band[i * width + (i - j)];
            for k in i.saturating_sub(w)..j {
                a -= band[i * width + (i - k)] * band[j * width + (j - k)] * band[k * width];
            }
            band[i * width + (i - j)] = a / d;
        }
    }
    Some(negative)
}
