//! Closed-form bending modes of a uniform Euler-Bernoulli strip.
//!
//! A mode of `EI w'''' = mu omega^2 w` is `w = c1 cos(bx) + c2 sin(bx) + c3 e^{-bx} +
//! c4 e^{-b(L-x)}` with `b^4 = mu omega^2 / EI`. The two decaying exponentials replace the usual
//! `cosh`/`sinh` pair: every basis function stays within [-1, 1] on the strip, so the four end
//! conditions form a 4x4 matrix of order-one entries whose determinant vanishes exactly at the
//! characteristic roots `bL`, and its null vector gives the shape to full precision at any mode
//! number (the `cosh - cos` form loses all digits beyond about mode 10, when `cosh(bL)` exceeds
//! `1e16`). Roots are bracketed by sign changes of the determinant on a grid finer than the
//! smallest root spacing and refined by bisection to the last bit.

use crate::ends::{End, RigidMotion, rigid_motions};
use crate::quadrature;

/// Smallest `bL` scanned: below every elastic root of every end combination (the lowest is
/// pinned-sliding's `pi/2`), above the spurious zero of the degenerate basis at `b = 0`.
const SCAN_START: f64 = 1.0;
/// Scan step in `bL`; consecutive elastic roots are at least 2 apart (pi asymptotically).
const SCAN_STEP: f64 = 0.05;

/// The strip's constants that set its modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strip {
    /// Length, m.
    pub length: f64,
    /// Bending stiffness `E I`, N m^2.
    pub ei: f64,
    /// Mass per length, kg/m.
    pub mu: f64,
    /// End conditions, left and right.
    pub ends: [End; 2],
}

/// The spatial form of one mode.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    /// `w = a + b x`.
    Rigid { a: f64, b: f64 },
    /// `w = sum c_k basis_k(beta x)` in the decaying-exponential basis.
    Elastic { beta: f64, c: [f64; 4] },
}

/// One mass-normalized mode: `integral mu w^2 dx = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// Circular natural frequency, rad/s (0 for a rigid-body mode).
    pub omega: f64,
    /// `beta L` of an elastic mode (its characteristic root), 0 for a rigid-body mode.
    pub beta_l: f64,
    shape: Shape,
    length: f64,
}

/// The basis functions (or their `order`-th derivative divided by `beta^order`) at `x`.
fn basis(beta: f64, length: f64, x: f64, order: usize) -> [f64; 4] {
    let (s, c) = (beta * x).sin_cos();
    let e1 = (-beta * x).exp();
    let e2 = (-beta * (length - x)).exp();
    match order % 4 {
        0 => [c, s, e1, e2],
        1 => [-s, c, -e1, e2],
        2 => [-c, -s, e1, e2],
        _ => [s, -c, -e1, e2],
    }
}

/// The end-condition matrix at `beta`: rows are the vanishing derivatives at `x = 0`, then at `L`.
fn end_matrix(strip: &Strip, beta: f64) -> [[f64; 4]; 4] {
    let [left, right] = strip.ends;
    let l = strip.length;
    let [a, b] = left.vanishing_derivatives();
    let [c, d] = right.vanishing_derivatives();
    [
        basis(beta, l, 0.0, a),
        basis(beta, l, 0.0, b),
        basis(beta, l, l, c),
        basis(beta, l, l, d),
    ]
}

/// Determinant by Gaussian elimination with partial pivoting.
fn det4(mut m: [[f64; 4]; 4]) -> f64 {
    let mut det = 1.0;
    for k in 0..4 {
        let p = (k..4)
            .max_by(|&i, &j| m[i][k].abs().total_cmp(&m[j][k].abs()))
            .unwrap_or(k);
        if m[p][k] == 0.0 {
            return 0.0;
        }
        if p != k {
            m.swap(p, k);
            det = -det;
        }
        det *= m[k][k];
        let pivot = m[k];
        for row in m.iter_mut().skip(k + 1) {
            let f = row[k] / pivot[k];
            for (r, p) in row.iter_mut().zip(pivot).skip(k) {
                *r -= f * p;
            }
        }
    }
    det
}

fn det3(m: [[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// A null vector of a rank-3 matrix: the cofactors of the row whose cofactors are largest
/// (every row of cofactors of a singular matrix is a multiple of its null vector).
fn null_vector(m: &[[f64; 4]; 4]) -> [f64; 4] {
    let mut best = [0.0; 4];
    let mut best_norm = -1.0;
    for row in 0..4 {
        let mut v = [0.0; 4];
        for (col, vc) in v.iter_mut().enumerate() {
            let mut minor = [[0.0; 3]; 3];
            for (mi, i) in (0..4).filter(|&i| i != row).enumerate() {
                for (mj, j) in (0..4).filter(|&j| j != col).enumerate() {
                    minor[mi][mj] = m[i][j];
                }
            }
            let sign = if (row + col) % 2 == 0 { 1.0 } else { -1.0 };
            *vc = sign * det3(minor);
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>();
        if norm > best_norm {
            best_norm = norm;
            best = v;
        }
    }
    best
}

/// The lowest `count` characteristic roots `beta L` of the elastic modes of `ends` (the
/// zeros of the end-condition determinant), each to the last bit by bisection.
pub fn characteristic_roots(ends: [End; 2], count: usize) -> Vec<f64> {
    // The roots depend on bL only: scan a unit strip.
    let strip = Strip {
        length: 1.0,
        ei: 1.0,
        mu: 1.0,
        ends,
    };
    let f = |bl: f64| det4(end_matrix(&strip, bl));
    let mut roots = Vec::with_capacity(count);
    let mut a = SCAN_START;
    let mut fa = f(a);
    while roots.len() < count {
        let b = a + SCAN_STEP;
        let fb = f(b);
        if fa == 0.0 {
            roots.push(a);
        } else if fa * fb < 0.0 {
            let (mut lo, mut hi, mut flo) = (a, b, fa);
            loop {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                let fm = f(mid);
                if fm == 0.0 {
                    lo = mid;
                    hi = mid;
                    break;
                }
                if (fm < 0.0) == (flo < 0.0) {
                    lo = mid;
                    flo = fm;
                } else {
                    hi = mid;
                }
            }
            roots.push(0.5 * (lo + hi));
        }
        a = b;
        fa = fb;
    }
    roots
}

impl Mode {
    /// `w` (order 0), `w'` (1), `w''` (2) or `w'''` (3) of the mode at `x`, in m^k per
    /// generalized coordinate (the coordinate has units kg^{1/2} m).
    pub fn eval(&self, x: f64, order: usize) -> f64 {
        match self.shape {
            Shape::Rigid { a, b } => match order {
                0 => a + b * x,
                1 => b,
                _ => 0.0,
            },
            Shape::Elastic { beta, c } => {
                let v = basis(beta, self.length, x, order);
                let s: f64 = c.iter().zip(v).map(|(c, v)| c * v).sum();
                s * beta.powi(order as i32)
            }
        }
    }

    /// Whether the mode is a rigid-body motion.
    pub fn is_rigid(&self) -> bool {
        matches!(self.shape, Shape::Rigid { .. })
    }
}

impl Strip {
    /// `sqrt(EI / mu)`, m^2/s: `omega = (bL)^2 / L^2` times this.
    fn wave_constant(&self) -> f64 {
        (self.ei / self.mu).sqrt()
    }

    /// The lowest `count` modes, rigid-body modes first (at zero frequency), then the elastic
    /// ones by increasing frequency; each mass-normalized, signed so that the lowest
    /// non-vanishing derivative at the left end is positive.
    pub fn modes(&self, count: usize) -> Vec<Mode> {
        let l = self.length;
        let mut out: Vec<Mode> = rigid_motions(self.ends, l)
            .into_iter()
            .map(|m| {
                let (a, b) = match m {
                    RigidMotion::Translation => (1.0 / (self.mu * l).sqrt(), 0.0),
                    // w = b (x - p); mu b^2 integral (x - p)^2 = 1.
                    RigidMotion::Rotation { pivot } => {
                        let i2 = ((l - pivot).powi(3) + pivot.powi(3)) / 3.0;
                        let b = 1.0 / (self.mu * i2).sqrt();
                        (-b * pivot, b)
                    }
                };
                Mode {
                    omega: 0.0,
                    beta_l: 0.0,
                    shape: Shape::Rigid { a, b },
                    length: l,
                }
            })
            .take(count)
            .collect();
        let elastic = count - out.len();
        for bl in characteristic_roots(self.ends, elastic) {
            out.push(self.elastic_mode(bl));
        }
        out
    }

    fn elastic_mode(&self, bl: f64) -> Mode {
        let l = self.length;
        let beta = bl / l;
        let c = null_vector(&end_matrix(self, beta));
        let mut mode = Mode {
            omega: bl * bl / (l * l) * self.wave_constant(),
            beta_l: bl,
            shape: Shape::Elastic { beta, c },
            length: l,
        };
        // Sign: the lowest derivative that does not vanish by the left end's condition is
        // positive (the clamped end's curvature, the pinned end's slope, the free end's deflection).
        let lead = (0..4)
            .map(|k| {
                c.iter()
                    .zip(basis(beta, l, 0.0, k))
                    .map(|(c, b)| c * b)
                    .sum::<f64>()
            })
            .find(|v| v.abs() > 1e-8 * c.iter().fold(0.0_f64, |m, x| m.max(x.abs())))
            .unwrap_or(1.0);
        let norm = self.mu * quadrature::integrate(0.0, l, bl, |x| mode.eval(x, 0).powi(2));
        let scale = lead.signum() / norm.sqrt();
        if let Shape::Elastic { c, .. } = &mut mode.shape {
            for ck in c.iter_mut() {
                *ck *= scale;
            }
        }
        mode
    }
}
