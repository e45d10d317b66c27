//! The stability limit of central differences is real, not only enforced: stepping past it
//! without the check makes the highest mode grow.

use super::*;
use crate::config::{BeamConfig, MassKind, RayleighDamping, Strip, Support};
use crate::modal;

fn strip(elements: usize, damping: RayleighDamping, mass: MassKind) -> Beam {
    Beam::new(&BeamConfig {
        mass,
        damping,
        ..BeamConfig::strip(Strip::REFERENCE, elements, [Support::Clamped; 2])
    })
    .unwrap()
}

/// Growth of the highest mode over `steps` unchecked steps of `factor * dt_cr`.
fn growth(beam: Beam, factor: f64, steps: usize) -> f64 {
    let n_free = beam.dofs().free.len();
    let modes = modal::solve(&beam, n_free).unwrap();
    let phi = modes.shapes[n_free - 1].clone();
    let zero = vec![0.0; beam.dof_count()];
    let mut integ = Integrator::new(
        beam,
        Scheme::CentralDifference,
        0.0,
        phi.clone(),
        zero.clone(),
        &zero,
    )
    .unwrap();
    let dt = factor * integ.critical_step();
    let amplitude = |d: &[f64]| d.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let a0 = amplitude(&phi);
    let mut peak: f64 = 0.0;
    for _ in 0..steps {
        let next = integ.step_unchecked(dt, &zero, &zero).unwrap();
        integ.state = next.state;
        peak = peak.max(amplitude(&integ.state.d));
    }
    peak / a0
}

/// 2 % above the limit the highest mode grows by orders of magnitude in 300 steps (the
/// amplification factor is about 1.3 per step there); 0.1 % below it stays bounded (1 + round-off).
/// Lumped and consistent mass, undamped and with Rayleigh damping: with the damping in the
/// end-of-step equilibrium (gamma = 1/2) the limit stays 2 / omega_max.
#[test]
fn the_critical_step_is_the_stability_limit() {
    for mass in [MassKind::Consistent, MassKind::Lumped] {
        for damping in [
            RayleighDamping::default(),
            RayleighDamping {
                alpha: 50.0,
                beta: 1e-7,
            },
        ] {
            let below = growth(strip(10, damping, mass), 0.999, 3000);
            let above = growth(strip(10, damping, mass), 1.02, 300);
            assert!(
                below <= 1.0 + 1e-6,
                "{mass:?} {damping:?}: below the limit grew {below}"
            );
            assert!(
                above > 1e3,
                "{mass:?} {damping:?}: above the limit only {above}"
            );
        }
    }
}

/// Above the dense limit the critical step comes from the patch bound. The bound is never below
/// the true highest frequency and much closer to it than the single-element bound (1.83 times
/// too high for this strip): measured on 120 elements, 1.216 times for clamped ends with the
/// consistent mass (the free-free interior patch has a free-end mode the clamped mesh lacks),
/// 1.036 with a free end, 1.012-1.014 with the lumped mass. Checked against the exact value:
/// bound >= exact (1e-12 round-off) and bound <= 1.25 exact, also with an interior support.
#[test]
fn patch_bound_is_safe_and_tight() {
    use crate::config::PrescribedConfig;
    for mass in [MassKind::Consistent, MassKind::Lumped] {
        for ends in [
            [Support::Clamped, Support::Clamped],
            [Support::Free, Support::Free],
            [Support::Pinned, Support::Free],
        ] {
            let mut c = BeamConfig {
                ends,
                mass,
                ..strip(120, RayleighDamping::default(), mass)
                    .config()
                    .clone()
            };
            let beam = Beam::new(&c).unwrap();
            let (exact, is_exact) = modal::max_frequency(&beam);
            assert!(is_exact);
            let bound = modal::patch_bound(&beam, modal::PATCH_ELEMENTS);
            assert!(
                bound >= exact * (1.0 - 1e-12),
                "{mass:?} {ends:?}: {bound} < {exact}"
            );
            assert!(
                bound <= 1.25 * exact,
                "{mass:?} {ends:?}: {bound} vs {exact}"
            );
            eprintln!(
                "{mass:?} {ends:?}: patch bound / exact = {:.6}",
                bound / exact
            );
            let element = beam.element_max_frequency();
            assert!(element >= bound * (1.0 - 1e-12));
            // An interior prescribed DOF is handled (its patches are solved individually).
            c.prescribed = vec![PrescribedConfig {
                x: 0.25,
                dof: crate::config::Dof::W,
                value: 0.0,
            }];
            let beam = Beam::new(&c).unwrap();
            let (exact, _) = modal::max_frequency(&beam);
            let bound = modal::patch_bound(&beam, modal::PATCH_ELEMENTS);
            assert!(bound >= exact * (1.0 - 1e-12) && bound <= 1.25 * exact);
        }
    }
}

/// Changing the step size refactorizes: a run that switches from dt to dt/2 equals, bit for
/// bit, a run whose second half starts from the same state in an integrator that never saw dt.
#[test]
fn a_new_step_size_refactorizes() {
    let beam = strip(
        6,
        RayleighDamping {
            alpha: 3.0,
            beta: 1e-6,
        },
        MassKind::Consistent,
    );
    let n = beam.dof_count();
    let mut f = vec![0.0; n];
    f[3 * 3 + 1] = 2.0;
    for scheme in [Scheme::Newmark, Scheme::GeneralizedAlpha { rho_inf: 0.7 }] {
        let zero = vec![0.0; n];
        let mut a =
            Integrator::new(beam.clone(), scheme, 0.0, zero.clone(), zero.clone(), &f).unwrap();
        for _ in 0..10 {
            a.step(1e-4, &f, &f).unwrap();
        }
        let mid = a.state().clone();
        let mut b =
            Integrator::new(beam.clone(), scheme, 0.0, zero.clone(), zero.clone(), &f).unwrap();
        b.set_state(mid);
        for _ in 0..10 {
            a.step(5e-5, &f, &f).unwrap();
            b.step(5e-5, &f, &f).unwrap();
        }
        assert_eq!(a.state(), b.state(), "{}", scheme.name());
    }
}

/// Above the dense limit (400 elements, 1200 free DOFs) central differences run stably at the
/// patch-bound critical step: 2000 steps from the highest-frequency pattern stay bounded.
#[test]
fn central_differences_are_stable_at_the_patch_bound_step() {
    let beam = strip(400, RayleighDamping::default(), MassKind::Consistent);
    assert!(beam.dofs().free.len() > modal::DENSE_LIMIT);
    let n = beam.dof_count();
    // A zig-zag of w and theta excites the top of the spectrum.
    let d0: Vec<f64> = (0..n)
        .map(|i| if (i / 3) % 2 == 0 { 1e-6 } else { -1e-6 } * f64::from(i % 3 != 0))
        .collect();
    let zero = vec![0.0; n];
    let mut integ = Integrator::new(
        beam,
        Scheme::CentralDifference,
        0.0,
        d0,
        zero.clone(),
        &zero,
    )
    .unwrap();
    let dt = integ.critical_step();
    let e0 = integ.elastic_energy();
    for _ in 0..2000 {
        integ.step(dt, &zero, &zero).unwrap();
    }
    let e = integ.elastic_energy() + integ.kinetic_energy();
    assert!(e < 1.5 * e0, "{e} vs {e0}");
}
