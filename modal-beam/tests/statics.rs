//! Static deflection under a midspan point load: the modal series against the closed forms,
//! with the truncation error shrinking at the rate of the series' tail, and the participant
//! settling, damped, onto the same deflection.

mod common;

use common::*;
use interface::Participant;
use modal_beam::End;

/// (ends, x of the measurement, closed-form deflection per unit load at midspan, m/N).
fn cases() -> Vec<([End; 2], f64, f64)> {
    let (l, ei) = (LENGTH, ei());
    vec![
        (
            [End::Clamped, End::Clamped],
            0.5 * l,
            l.powi(3) / (192.0 * ei),
        ),
        ([End::Pinned, End::Pinned], 0.5 * l, l.powi(3) / (48.0 * ei)),
        // Cantilever loaded at midspan: P a^3 / 3EI under the load, P a^2 (3L - a) / 6EI at the tip.
        ([End::Clamped, End::Free], 0.5 * l, l.powi(3) / (24.0 * ei)),
        ([End::Clamped, End::Free], l, 5.0 * l.powi(3) / (48.0 * ei)),
    ]
}

#[test]
fn midspan_load_converges_to_the_closed_forms_at_the_tail_rate() {
    let p = -1.0;
    for (ends, x, per_newton) in cases() {
        let want = p * per_newton;
        let mut errors = Vec::new();
        for modes in [5, 10, 20, 40, 80, 160] {
            let b = beam(ends, modes, "");
            let got = b
                .static_deflection(x, 0.5 * LENGTH, p)
                .expect("no rigid modes");
            errors.push((modes, ((got - want) / want).abs()));
        }
        let rates: Vec<f64> = errors
            .windows(2)
            .map(|w| (w[0].1 / w[1].1).log2())
            .collect();
        eprintln!("{ends:?} at x = {x}: relative errors {errors:?}, rates {rates:?}");
        // Under the load the terms fall like phi_n(a)^2 / omega_n^2 ~ n^-4 (tail n^-3); away
        // from it the shapes' phases alternate and the tail falls faster.
        let last = errors.last().unwrap().1;
        assert!(last < 1e-6, "{ends:?} x = {x}: {last:e} with 160 modes");
        for r in &rates[1..] {
            assert!(*r > 2.7, "{ends:?} x = {x}: rate {r} below the n^-3 tail");
        }
    }
}

#[test]
fn a_damped_beam_settles_on_the_static_deflection() {
    // The held load through [[beam.loads]] and the exact steps: after the transient has decayed
    // w_mid equals the static modal series of the same modes to round-off.
    for ends in [
        [End::Clamped, End::Clamped],
        [End::Pinned, End::Pinned],
        [End::Clamped, End::Free],
        [End::Sliding, End::Pinned],
    ] {
        let modes = 12;
        let b0 = beam(
            ends,
            modes,
            "damping_ratio = 0.5\n[[beam.loads]]\nkind = \"point\"\nx = 0.25\nfy = -2.0",
        );
        let want = b0
            .static_deflection(0.5 * LENGTH, 0.5 * LENGTH, -2.0)
            .unwrap();
        let mut b = b0;
        let declared = b.declare();
        b.initialize(declared.vertices.unwrap()).unwrap();
        let dt = 2e-4;
        // The first mode decays by e^{-zeta omega t}: 40 of its time constants.
        let omega1 = b.modes()[0].omega;
        let steps = (40.0 / (0.5 * omega1) / dt).ceil() as usize;
        for k in 0..steps {
            b.do_step(k as f64 * dt, dt).unwrap();
        }
        let mut obs = vec![0.0; declared.observables.len()];
        b.observe(&mut obs);
        let w_mid = obs[declared
            .observables
            .iter()
            .position(|n| n == "w_mid")
            .unwrap()];
        assert!(
            (w_mid - want).abs() < 1e-10 * want.abs(),
            "{ends:?}: {w_mid} vs {want}"
        );
    }
}
