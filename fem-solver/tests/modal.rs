//! Natural frequencies against the Euler-Bernoulli beta_n L roots and CalculiX.

mod common;

use common::*;
use fem_solver::config::{BeamConfig, MassKind, Support};
use fem_solver::{Beam, modal};
use std::f64::consts::PI;

/// beta_n L of the first five bending modes.
fn roots(ends: [Support; 2]) -> [f64; 5] {
    match ends {
        CC => [
            4.730_040_745,
            7.853_204_624,
            10.995_607_84,
            14.137_165_49,
            17.278_759_66,
        ],
        SS => [PI, 2.0 * PI, 3.0 * PI, 4.0 * PI, 5.0 * PI],
        CANTILEVER => [
            1.875_104_069,
            4.694_091_133,
            7.854_757_438,
            10.995_540_73,
            14.137_168_39,
        ],
        _ => unreachable!(),
    }
}

/// f_n = (beta_n L)^2 / (2 pi L^2) sqrt(EI / mu).
fn closed_form(ends: [Support; 2], mu: f64) -> [f64; 5] {
    roots(ends).map(|bl| bl * bl / (2.0 * PI * L * L) * (EI / mu).sqrt())
}

/// The first five frequencies of the bending modes (the axial ones, above 2.5 kHz for this
/// strip, are skipped by their shape: no transverse motion).
fn bending_frequencies(config: &BeamConfig) -> Vec<f64> {
    let beam = Beam::new(config).expect("valid beam");
    let modes = modal::solve(&beam, 12).expect("modes");
    let f = modes.frequencies_hz();
    modes
        .shapes
        .iter()
        .zip(f)
        .filter(|(phi, _)| {
            let w: f64 = phi.iter().skip(1).step_by(3).map(|x| x * x).sum();
            let u: f64 = phi.iter().step_by(3).map(|x| x * x).sum();
            w > u
        })
        .map(|(_, f)| f)
        .take(5)
        .collect()
}

/// 40 consistent-mass elements: the error grows as (beta_n h)^4 with the mode number (measured:
/// 1.4e-7 for mode 1 up to 2.4e-5 for mode 5, clamped-clamped); tolerance 1e-4 for all five
/// modes of the three support cases.
#[test]
fn first_five_frequencies_match_the_beta_l_roots() {
    for ends in [CC, SS, CANTILEVER] {
        let f = bending_frequencies(&strip(ends, 40));
        let exact = closed_form(ends, RHO_A);
        for n in 0..5 {
            let e = rel(f[n], exact[n]);
            eprintln!(
                "{ends:?} mode {}: {:.6} Hz vs {:.6} Hz, error {e:.2e}",
                n + 1,
                f[n],
                exact[n]
            );
            assert!(e < 1e-4, "{ends:?} mode {}: {e}", n + 1);
            // Rayleigh-Ritz with the consistent mass bounds the frequencies from above.
            assert!(f[n] > exact[n]);
        }
    }
}

/// Observed order of the frequency error under mesh halving, log2(e(h) / e(h/2)), for the
/// first and third mode of the clamped-clamped beam: 4 for the consistent mass (Hermite cubics:
/// eigenvalue error O(h^{2(p-1)}) = O(h^4)), 2 for the lumped mass. Accept 3.8-4.2 and 1.8-2.2.
#[test]
fn frequency_error_converges_at_fourth_order_with_consistent_mass() {
    for (mass, expected) in [(MassKind::Consistent, 4.0), (MassKind::Lumped, 2.0)] {
        let exact = closed_form(CC, RHO_A);
        let errors: Vec<[f64; 2]> = [8, 16, 32]
            .iter()
            .map(|&n| {
                let mut c = strip(CC, n);
                c.mass = mass;
                let f = bending_frequencies(&c);
                [rel(f[0], exact[0]), rel(f[2], exact[2])]
            })
            .collect();
        for w in errors.windows(2) {
            for m in 0..2 {
                let order = (w[0][m] / w[1][m]).log2();
                eprintln!(
                    "{mass:?} mode {}: errors {:.3e} -> {:.3e}, order {order:.3}",
                    [1, 3][m],
                    w[0][m],
                    w[1][m]
                );
                assert!((order - expected).abs() < 0.2, "{mass:?}: order {order}");
            }
        }
    }
}

/// A non-structural mass m_a per length scales every frequency by sqrt(rho A / (rho A + m_a)):
/// m_a = 3 rho A halves them (the README's fourfold density). The matrices are linear in the
/// mass per length, so the ratio is exact to round-off: tolerance 1e-9.
#[test]
fn added_mass_scales_frequencies() {
    let bare = bending_frequencies(&strip(CC, 40));
    for m_a in [0.1, 3.0 * RHO_A] {
        let mut c = strip(CC, 40);
        c.added_mass_per_length = m_a;
        let loaded = bending_frequencies(&c);
        let factor = (RHO_A / (RHO_A + m_a)).sqrt();
        for n in 0..5 {
            assert!(
                rel(loaded[n], bare[n] * factor) < 1e-9,
                "m_a={m_a} mode {}",
                n + 1
            );
        }
    }
}

/// Against CalculiX (`data/frequencies.csv`) at 40 elements: CPS8thin and B32R_nu0 agree with
/// Euler-Bernoulli to 0.2 % (they include shear and rotary inertia, which lower the fifth mode by
/// about that), so tolerance 0.3 %; the mass-loaded cases (`c4_*massrho*`, density x4) compare
/// with the same mesh at 4 rho A. B32R with nu = 0.33 is 2-3 % stiff for clamped ends (the
/// brick expansion's clamped sections cannot contract sideways): asserted as a lesson.
#[test]
fn agrees_with_calculix_frequencies() {
    let (h, rows) = csv("frequencies.csv");
    let f_ccx = column(&h, &rows, "f_ccx_Hz");
    let cc = bending_frequencies(&strip(CC, 40));
    let ss = bending_frequencies(&strip(SS, 40));
    let mut heavy = strip(CC, 40);
    heavy.density *= 4.0;
    let cc_heavy = bending_frequencies(&heavy);
    for (r, f_ref) in rows.iter().zip(f_ccx) {
        let (deck, bc, model) = (&r[0], &r[1], &r[2]);
        if deck.contains("masspt") {
            continue; // point masses: not this model's load case
        }
        let n: usize = r[3].parse().unwrap();
        let ours = match (bc.as_str(), deck.contains("massrho")) {
            ("cc", false) => cc[n - 1],
            ("ss", false) => ss[n - 1],
            ("cc", true) => cc_heavy[n - 1],
            _ => unreachable!(),
        };
        let e = rel(ours, f_ref);
        match model.as_str() {
            "CPS8thin" | "B32R_N50_nu0" => {
                eprintln!("{deck} mode {n}: {ours:.4} Hz vs {f_ref:.4} Hz, {e:.2e}");
                assert!(e < 3e-3, "{deck} mode {n}: {e}");
            }
            m if m.starts_with("B32R") && bc == "cc" => {
                assert!(
                    (0.015..0.035).contains(&e),
                    "{deck} mode {n}: the lesson changed: {e}"
                )
            }
            _ => {}
        }
    }
}

/// The subspace iteration used above the dense limit agrees with the dense solver: a mesh just
/// above the limit against the closed form (the FE error at 400 elements is ~1e-9, so 1e-7
/// tests the solver, not the mesh). A free-free beam exercises the shifted factorization.
#[test]
fn subspace_iteration_for_large_meshes() {
    let n = modal::DENSE_LIMIT / 3 + 40;
    let f = bending_frequencies(&strip(CC, n));
    let exact = closed_form(CC, RHO_A);
    for m in 0..5 {
        assert!(
            rel(f[m], exact[m]) < 1e-7,
            "mode {}: {} vs {}",
            m + 1,
            f[m],
            exact[m]
        );
    }
    // Free-free: three rigid-body modes at 0, then beta L = 4.7300 like clamped-clamped. The
    // zero eigenvalues are only resolved to eps * lambda_max (the axial stiffness is ~1e10 N/m
    // per element), ~1e-3 rad^2/s^2 here: their frequencies come out ~0.01 Hz, tolerance 1e-3 of
    // the first elastic one.
    let beam = Beam::new(&strip([Support::Free, Support::Free], n)).unwrap();
    let modes = modal::solve(&beam, 4).unwrap();
    let f = modes.frequencies_hz();
    assert!(f[..3].iter().all(|x| x.abs() < 1e-3 * exact[0]), "{f:?}");
    assert!(rel(f[3], exact[0]) < 1e-7, "{} vs {}", f[3], exact[0]);
}
