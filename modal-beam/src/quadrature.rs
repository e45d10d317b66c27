//! Gauss-Legendre quadrature over panels short enough for oscillating mode products.

use std::sync::OnceLock;

/// Points per panel: exact for polynomials of degree 15.
const POINTS: usize = 8;

/// Nodes on [-1, 1] and weights, by Newton's method on the Legendre polynomial (computed once).
fn rule() -> &'static [(f64, f64); POINTS] {
    static RULE: OnceLock<[(f64, f64); POINTS]> = OnceLock::new();
    RULE.get_or_init(|| {
        let n = POINTS;
        let mut out = [(0.0, 0.0); POINTS];
        for (i, o) in out.iter_mut().enumerate() {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                // P_n(x) and P_n'(x) by the three-term recurrence.
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            *o = (x, 2.0 / ((1.0 - x * x) * dp * dp));
        }
        out
    })
}

/// `integral_a^b f(x) dx` for an integrand that oscillates like `sin(k x)` with `k (b - a)`
/// at most `2 * phase` (e.g. the product of two modes with `beta L` up to `phase`): panels of
/// at most a third of a radian of `k x` make the 8-point rule exact to round-off.
pub fn integrate(a: f64, b: f64, phase: f64, f: impl Fn(f64) -> f64) -> f64 {
    let panels = (6.0 * phase).ceil().max(4.0) as usize;
    let h = (b - a) / panels as f64;
    let mut sum = 0.0;
    for p in 0..panels {
        let mid = a + (p as f64 + 0.5) * h;
        let mut s = 0.0;
        for &(x, w) in rule() {
            s += w * f(mid + 0.5 * h * x);
        }
        sum += 0.5 * h * s;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_polynomials_and_oscillations() {
        // Degree 15 exactly on one panel's worth of rule.
        let exact = 1.0 / 16.0;
        assert!((integrate(0.0, 1.0, 0.0, |x| x.powi(15)) - exact).abs() < 1e-15);
        // sin^2(200 x) over [0, 1].
        let k: f64 = 200.0;
        let exact = 0.5 - (2.0 * k).sin() / (4.0 * k);
        let got = integrate(0.0, 1.0, k, |x| (k * x).sin().powi(2));
        assert!((got - exact).abs() < 1e-14, "{got} vs {exact}");
    }
}
