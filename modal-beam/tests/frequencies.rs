//! Natural frequencies against the classical characteristic equations, every end combination,
//! mode numbers 1..N.
//!
//! The reference roots come from the textbook equations (`cos x cosh x = 1`, `tan x = tanh x`,
//! ...) written in bounded form (divided by `cosh x`) and solved by bisection in brackets around
//! their asymptotic values: independent of the crate's determinant of the exponential basis.
//! Tolerance 1e-10 relative: both are bisected to the last bit, so the agreement is limited by
//! the rounding of the two functions near the root (observed below 1e-13).

mod common;

use common::*;
use modal_beam::End;
use modal_beam::modes::characteristic_roots;

/// A characteristic function and the asymptotic value of its root n (1-based).
type Equation = (fn(f64) -> f64, fn(usize) -> f64);

/// The classical characteristic function (bounded form) and the asymptotic root n (1-based).
fn classical(ends: [End; 2]) -> Equation {
    use End::*;
    use std::f64::consts::PI;
    let mut pair = [ends[0], ends[1]];
    pair.sort_by_key(|e| *e as u8);
    match (pair[0], pair[1]) {
        // cos x cosh x = 1
        (Clamped, Clamped) | (Free, Free) => {
            (|x| x.cos() - 1.0 / x.cosh(), |n| (n as f64 + 0.5) * PI)
        }
        // cos x cosh x = -1
        (Clamped, Free) => (|x| x.cos() + 1.0 / x.cosh(), |n| (n as f64 - 0.5) * PI),
        // tan x = tanh x
        (Clamped, Pinned) | (Pinned, Free) => {
            (|x| x.sin() - x.cos() * x.tanh(), |n| (n as f64 + 0.25) * PI)
        }
        // tan x = -tanh x
        (Clamped, Sliding) | (Free, Sliding) => {
            (|x| x.sin() + x.cos() * x.tanh(), |n| (n as f64 - 0.25) * PI)
        }
        // sin x = 0
        (Pinned, Pinned) | (Sliding, Sliding) => (|x| x.sin(), |n| n as f64 * PI),
        // cos x = 0
        (Pinned, Sliding) => (|x| x.cos(), |n| (n as f64 - 0.5) * PI),
        _ => unreachable!("sorted pairs"),
    }
}

fn bisect(f: fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let mut flo = f(lo);
    assert!(flo * f(hi) < 0.0, "no sign change in [{lo}, {hi}]");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        let fm = f(mid);
        if (fm < 0.0) == (flo < 0.0) {
            lo = mid;
            flo = fm;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn roots_match_the_classical_equations_for_every_end_pair_up_to_mode_200() {
    let n_modes = 200;
    let mut worst = 0.0_f64;
    for ends in all_ends() {
        let (f, guess) = classical(ends);
        let roots = characteristic_roots(ends, n_modes);
        for (i, &r) in roots.iter().enumerate() {
            let g = guess(i + 1);
            let want = bisect(f, g - 0.7, g + 0.7);
            let rel = (r - want).abs() / want;
            worst = worst.max(rel);
            assert!(
                rel < 1e-10,
                "{ends:?} mode {}: {r} vs {want} ({rel:.1e})",
                i + 1
            );
        }
    }
    eprintln!("largest relative root difference over 16 end pairs x 200 modes: {worst:.1e}");
}

#[test]
fn tabulated_roots() {
    // Blevins, Formulas for natural frequency and mode shape, table 8-1 (to the digits given).
    use End::*;
    let table: [([End; 2], [f64; 3]); 5] = [
        (
            [Clamped, Clamped],
            [4.730040744862704, 7.853204624095838, 10.99560783800167],
        ),
        (
            [Clamped, Free],
            [1.875104068711961, 4.694091132974175, 7.854757438237613],
        ),
        (
            [Clamped, Pinned],
            [3.926602312047919, 7.068582745628732, 10.21017612281303],
        ),
        (
            [Clamped, Sliding],
            [2.365020372431352, 5.497803919000836, 8.63937982869974],
        ),
        (
            [Free, Free],
            [4.730040744862704, 7.853204624095838, 10.99560783800167],
        ),
    ];
    for (ends, want) in table {
        let got = characteristic_roots(ends, 3);
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-12 * w, "{ends:?}: {g} vs {w}");
        }
    }
}

#[test]
fn frequencies_follow_the_roots_with_rigid_modes_at_zero() {
    use End::*;
    let c = (ei() / mu()).sqrt() / (LENGTH * LENGTH) / std::f64::consts::TAU;
    for ends in all_ends() {
        for modes in [1, 3, 12] {
            let b = beam(ends, modes, "");
            let f = b.natural_frequencies_hz(modes);
            let rigid = match ends {
                [Free, Free] => 2,
                [Free | Sliding, Free | Sliding] | [Pinned, Free] | [Free, Pinned] => 1,
                _ => 0,
            };
            let rigid = rigid.min(modes);
            assert!(f[..rigid].iter().all(|&x| x == 0.0), "{ends:?}: {f:?}");
            let roots = characteristic_roots(ends, modes - rigid);
            for (x, r) in f[rigid..].iter().zip(roots) {
                assert!(
                    (x - c * r * r).abs() <= 1e-14 * x,
                    "{ends:?}: {x} vs {}",
                    c * r * r
                );
            }
            assert_eq!(b.modes().len(), modes);
        }
    }
}
