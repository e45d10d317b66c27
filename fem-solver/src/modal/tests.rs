use super::*;
use crate::config::{BeamConfig, Strip, Support};

fn strip(ends: [Support; 2], elements: usize) -> Beam {
    Beam::new(&BeamConfig::strip(Strip::STEEL, elements, ends)).unwrap()
}

/// The meshes of the report that found faer's divide-and-conquer defect (46, 48 and 100
/// elements gave 0, 46.4 and 37.3 Hz): the first bending frequency is 75.80 Hz on all.
#[test]
fn the_meshes_that_exposed_the_defect_give_the_closed_form() {
    let cc = [Support::Clamped, Support::Clamped];
    for n in [40, 46, 47, 48, 49, 50, 80, 100, 333, 400] {
        let f = first_bending_frequency_hz(&strip(cc, n)).unwrap();
        assert!((f - 75.7994).abs() < 1e-3, "{n} elements: {f} Hz");
    }
}

/// The Sturm count equals the number of dense eigenvalues below shifts placed between them.
#[test]
fn sturm_count_matches_the_dense_spectrum() {
    for ends in [
        [Support::Clamped, Support::Pinned],
        [Support::Free, Support::Free],
    ] {
        let beam = strip(ends, 30);
        for p in family::split(&beam).unwrap() {
            let (k, m) = (p.k.to_dense(), p.m.to_dense());
            let (lambda, _) = eigen::generalized(&k, &m, p.shift, Reduction::Mass).unwrap();
            // Between distinct eigenvalues (not inside the free-free rigid-body cluster at 0).
            for j in (0..lambda.len() - 1).filter(|&j| lambda[j + 1] > 1e3 * p.shift) {
                let s = 0.5 * (lambda[j] + lambda[j + 1]);
                assert_eq!(
                    sturm::count_below(&p.k, &p.m, s),
                    Some(j + 1),
                    "{}",
                    p.family
                );
            }
        }
    }
}

/// The check refuses a pair that is not an eigenpair, and a set that misses a mode.
#[test]
fn verify_refuses_wrong_pairs_and_missed_modes() {
    let beam = strip([Support::Clamped, Support::Clamped], 20);
    let [p, _] = family::split(&beam).unwrap();
    let (k, m) = (p.k.to_dense(), p.m.to_dense());
    let (lambda, x) = eigen::generalized(&k, &m, p.shift, Reduction::ShiftInvert).unwrap();
    assert!(verify(&p, &lambda, &x, 5).is_ok());
    // An eigenvalue off by 1e-5: the backward error cannot see it, the Sturm bracket does.
    let mut wrong = lambda.clone();
    wrong[0] *= 1.0 + 1e-5;
    let err = verify(&p, &wrong, &x, 5).unwrap_err();
    assert!(err.to_string().contains("bracketed"), "{err}");
    // A vector mixing the first two modes (what the defective solver returned).
    let n = lambda.len();
    let mut mixed = x.clone();
    for i in 0..n {
        mixed[(i, 0)] = (x[(i, 0)] + x[(i, 1)]) / 2f64.sqrt();
    }
    let err = verify(&p, &lambda, &mixed, 5).unwrap_err();
    assert!(err.to_string().contains("backward error"), "{err}");
    // Drop the first mode: the remaining four are exact pairs, but one below them is missing.
    let skipped = Mat::from_fn(n, n - 1, |i, j| x[(i, j + 1)]);
    let err = verify(&p, &lambda[1..], &skipped, 4).unwrap_err();
    assert!(err.to_string().contains("Sturm"), "{err}");
}
