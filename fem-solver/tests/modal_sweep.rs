//! The modal analysis on every mesh a user may pick: each element count from the smallest that
//! has five bending modes up to 400, and several large meshes, for the five end conditions a
//! strip can have with and without added mass, against the Euler-Bernoulli closed forms.

mod common;

use common::*;
use fem_solver::config::{BeamConfig, Support};
use fem_solver::{Beam, modal};
use std::f64::consts::PI;

const C: Support = Support::Clamped;
const P: Support = Support::Pinned;
const F: Support = Support::Free;

/// The end conditions, the rigid-body bending modes they leave free, and beta_n L of the first
/// five elastic modes (roots of the characteristic equations: cos cosh = 1 for clamped-clamped
/// and free-free, tan = tanh for clamped-pinned, cos cosh = -1 for clamped-free).
const CASES: [([Support; 2], usize, [f64; 5]); 5] = [
    (
        [C, C],
        0,
        [
            4.730_040_745,
            7.853_204_624,
            10.995_607_84,
            14.137_165_49,
            17.278_759_66,
        ],
    ),
    ([P, P], 0, [PI, 2.0 * PI, 3.0 * PI, 4.0 * PI, 5.0 * PI]),
    (
        [C, F],
        0,
        [
            1.875_104_069,
            4.694_091_133,
            7.854_757_438,
            10.995_540_73,
            14.137_168_39,
        ],
    ),
    (
        [C, P],
        0,
        [
            3.926_602_312,
            7.068_582_745,
            10.210_176_12,
            13.351_768_78,
            16.493_361_43,
        ],
    ),
    (
        [F, F],
        2,
        [
            4.730_040_745,
            7.853_204_624,
            10.995_607_84,
            14.137_165_49,
            17.278_759_66,
        ],
    ),
];

/// Cubic Hermite elements with the consistent mass overestimate omega_n by (beta_n h)^4 / 1440
/// to leading order on a uniform mesh (Rayleigh-Ritz: from above). The bound used is twice
/// that, plus the round-off floor of the problem as the solver states it (10 eps N^3.5, times
/// sqrt(500 / (beta_n L)^4) for modes below the clamped-clamped first one; at least 1e-7: 1e-7
/// up to 260 elements, 1.5e-6 at 400, 5e-5 at 1100, 6x that for a cantilever; measured: 2.5e-8
/// at 190 elements, 2e-7 at 600, 4.6e-7 for the cantilever at 229), and the frequency may not
/// fall below the closed form by more than that floor. Where beta_n h > 2 the
/// asymptotic term is no bound (the mesh barely resolves the mode): there the error must only
/// be positive and below 10 %, or below 60 % for the last discrete modes of a mesh with a
/// handful of DOFs.
fn check(config: &BeamConfig, rigid: usize, roots: &[f64; 5], worst: &mut f64) {
    let beam = Beam::new(config).expect("valid beam");
    let modes = modal::bending(&beam, rigid + 5).expect("modes");
    let f = modes.frequencies_hz();
    assert_eq!(f.len(), rigid + 5, "{config:?}");
    let mu = config.density * config.width * config.thickness + config.added_mass_per_length;
    let ei = config.youngs_modulus * config.width * config.thickness.powi(3) / 12.0;
    let l = config.length;
    for (k, &bl) in roots.iter().enumerate() {
        let exact = bl * bl / (2.0 * PI * l * l) * (ei / mu).sqrt();
        // Rigid-body modes: zero to round-off (omega^2 below 1e-6 of the first elastic one's).
        for &r in &f[..rigid] {
            assert!(r.abs() < 1e-3 * exact, "{config:?}: rigid mode at {r} Hz");
        }
        let e = f[rigid + k] / exact - 1.0;
        let bh = bl / config.elements as f64;
        let context = || {
            format!(
                "{:?} {} elements, m_a {}: mode {} {} Hz vs {exact} Hz, error {e:.3e}, beta h {bh:.3}",
                config.ends,
                config.elements,
                config.added_mass_per_length,
                k + 1,
                f[rigid + k]
            )
        };
        let scale = (500.0 / (bl.powi(4))).max(1.0).sqrt();
        let floor = (10.0 * f64::EPSILON * (config.elements as f64).powf(3.5) * scale).max(1e-7);
        assert!(e > -floor, "{}: below the closed form", context());
        if bh <= 2.0 {
            let bound = 2.0 * bh.powi(4) / 1440.0 + floor;
            *worst = worst.max(e / bound);
            assert!(e <= bound, "{}: above the bound {bound:.3e}", context());
        } else {
            let cap = if bh > 3.0 { 0.6 } else { 0.1 };
            assert!(e <= cap, "{}: more than {cap}", context());
        }
    }
}

/// The smallest element count that has five elastic bending modes (plus the rigid ones).
fn smallest(ends: [Support; 2], rigid: usize) -> usize {
    (1..)
        .find(|&n| {
            let beam = Beam::new(&strip(ends, n)).expect("valid beam");
            let bending = beam.dofs().free.iter().filter(|&&d| d % 3 != 0).count();
            bending >= rigid + 5
        })
        .expect("some mesh has the modes")
}

#[test]
fn every_mesh_and_end_condition_against_the_closed_forms() {
    std::thread::scope(|s| {
        let handles: Vec<_> = CASES
            .iter()
            .map(|&(ends, rigid, roots)| {
                s.spawn(move || {
                    let mut worst = 0.0_f64;
                    let first = smallest(ends, rigid);
                    let meshes = (first..=400).chain([600, 800, 1000, modal::max_elements()]);
                    for n in meshes {
                        for m_a in [0.0, 3.0 * RHO_A] {
                            let mut c = strip(ends, n);
                            c.added_mass_per_length = m_a;
                            check(&c, rigid, &roots, &mut worst);
                        }
                    }
                    eprintln!(
                        "{ends:?}: meshes {first}..=400 and 600..max_elements, largest error / bound {worst:.3}"
                    );
                })
            })
            .collect();
        for h in handles {
            h.join().expect("a sweep failed");
        }
    });
}

/// A mesh past the round-off limit is refused with the field to change, not answered.
#[test]
fn a_mesh_too_fine_for_double_precision_is_refused() {
    let beam = Beam::new(&strip([C, C], 5000)).expect("valid beam");
    let err = modal::bending(&beam, 1).unwrap_err().to_string();
    assert!(
        err.contains("beam.elements") && err.contains("at most"),
        "{err}"
    );
    let beam = Beam::new(&strip([C, C], modal::max_elements())).expect("valid beam");
    assert!(modal::bending(&beam, 1).is_ok());
}
