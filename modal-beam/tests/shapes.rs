//! Mode shapes: mass-orthonormal by quadrature, end conditions met, well scaled at high mode
//! numbers (where the `cosh - cos` form has lost every digit).

mod common;

use common::*;
use modal_beam::End;

/// Composite Simpson on equally spaced samples (an odd count) `h` apart: independent of the
/// crate's Gauss rule. With 40,000 intervals its error on the product of two modes of `beta L`
/// up to 160 is below 1e-10.
fn simpson(y: &[f64], h: f64) -> f64 {
    let n = y.len() - 1;
    let inner: f64 = y[1..n]
        .iter()
        .enumerate()
        .map(|(i, v)| if i % 2 == 0 { 4.0 * v } else { 2.0 * v })
        .sum();
    (y[0] + y[n] + inner) * h / 3.0
}

#[test]
fn shapes_are_mass_orthonormal_for_every_end_pair() {
    let n_modes = 50;
    let mut worst = 0.0_f64;
    for ends in all_ends() {
        let b = beam(ends, n_modes, "");
        let modes = b.modes();
        // Sample once, then all the products.
        let n = 40_000;
        let xs: Vec<f64> = (0..=n).map(|i| LENGTH * i as f64 / n as f64).collect();
        let values: Vec<Vec<f64>> = modes
            .iter()
            .map(|m| xs.iter().map(|&x| m.eval(x, 0)).collect())
            .collect();
        for i in 0..n_modes {
            for j in i..n_modes {
                let product: Vec<f64> = values[i]
                    .iter()
                    .zip(&values[j])
                    .map(|(a, b)| a * b)
                    .collect();
                let m_ij = mu() * simpson(&product, LENGTH / n as f64);
                let want = if i == j { 1.0 } else { 0.0 };
                worst = worst.max((m_ij - want).abs());
                assert!(
                    (m_ij - want).abs() < 1e-9,
                    "{ends:?} modes {} {}: {m_ij}",
                    i + 1,
                    j + 1
                );
            }
        }
    }
    eprintln!("largest |phi_i^T M phi_j - delta_ij| over 16 end pairs, 50 modes: {worst:.1e}");
    // The helper agrees with a closed form, so a broken Simpson cannot pass the test above.
    let exact = 2.0 / std::f64::consts::PI;
    let sine: Vec<f64> = (0..=1000)
        .map(|i| (std::f64::consts::PI * i as f64 / 1000.0).sin())
        .collect();
    assert!((simpson(&sine, 1e-3) - exact).abs() < 1e-12);
}

#[test]
fn end_conditions_hold_to_round_off_up_to_mode_400() {
    let n_modes = 400;
    for ends in all_ends() {
        let b = beam(ends, n_modes, "");
        for (k, m) in b.modes().iter().enumerate() {
            // Scale of the k-th derivative of a normalized shape: beta^k / sqrt(mu L).
            let beta = (m.beta_l / LENGTH).max(1.0 / LENGTH);
            let amplitude = 1.0 / (mu() * LENGTH).sqrt();
            for (x, end) in [(0.0, ends[0]), (LENGTH, ends[1])] {
                for order in end.vanishing_derivatives() {
                    let v = m.eval(x, order) / (beta.powi(order as i32) * amplitude);
                    assert!(
                        v.abs() < 1e-9,
                        "{ends:?} mode {}: order {order} at x = {x}: {v:e}",
                        k + 1
                    );
                }
            }
            // Bounded like sqrt(2 / (mu L)) times a small factor: no cosh blow-up.
            let peak = (0..=200)
                .map(|i| m.eval(LENGTH * i as f64 / 200.0, 0).abs())
                .fold(0.0, f64::max);
            assert!(
                peak < 2.5 * amplitude,
                "{ends:?} mode {}: peak {peak} vs {amplitude}",
                k + 1
            );
        }
    }
}

#[test]
fn derivatives_are_consistent_and_solve_the_beam_equation() {
    // Central differences of each derivative give the next one, and of the curvature give
    // beta^4 w (the beam equation): checks the derivative table of the basis.
    for ends in [
        [End::Clamped, End::Free],
        [End::Sliding, End::Pinned],
        [End::Free, End::Free],
    ] {
        let b = beam(ends, 12, "");
        for m in b.modes().iter().filter(|m| !m.is_rigid()) {
            let beta = m.beta_l / LENGTH;
            let h = 1e-3 / beta;
            let amplitude = 1.0 / (mu() * LENGTH).sqrt();
            for x in [0.1, 0.23, 0.37] {
                for order in 0..3 {
                    let fd = (m.eval(x + h, order) - m.eval(x - h, order)) / (2.0 * h);
                    let exact = m.eval(x, order + 1);
                    let scale = beta.powi(order as i32 + 1) * amplitude;
                    assert!(
                        (fd - exact).abs() < 1e-6 * scale,
                        "{ends:?} order {order}: {fd} vs {exact}"
                    );
                }
                let fd4 = (m.eval(x + h, 2) - 2.0 * m.eval(x, 2) + m.eval(x - h, 2)) / (h * h);
                let scale = beta.powi(4) * amplitude;
                assert!(
                    (fd4 - beta.powi(4) * m.eval(x, 0)).abs() < 1e-4 * scale,
                    "{ends:?}: {fd4}"
                );
            }
        }
    }
}
