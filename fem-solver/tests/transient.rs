//! Time integration: energy, order of accuracy, stability limits, numerical dissipation, and
//! the free vibration of the reference strip against the modal series and CalculiX.

mod common;

use common::*;
use fem_solver::analysis::{self, History};
use fem_solver::config::{SchemeName, StartKind, TransientSettings};
use fem_solver::{Beam, Integrator, Scheme, SolveError, State, modal};
use nalgebra::Matrix3;

fn released_strip(elements: usize) -> fem_solver::BeamConfig {
    let mut c = strip(CC, elements);
    c.loads = vec![point(L / 2.0, 10.0)];
    c
}

fn settings(scheme: SchemeName, dt: f64, duration: f64) -> TransientSettings {
    TransientSettings {
        duration,
        dt,
        scheme,
        rho_inf: 0.8,
        output_every: 1,
        start: StartKind::Static,
    }
}

/// Newmark average acceleration conserves the energy of an undamped free vibration exactly
/// (the midpoint form's discrete energy balance has no error term): over 4000 steps the total
/// energy stays within 1e-10 of its start (round-off only; measured ~5e-12).
#[test]
fn newmark_conserves_energy() {
    let beam = Beam::new(&released_strip(40)).unwrap();
    let h =
        analysis::integrate(beam, &[L / 2.0], &settings(SchemeName::Newmark, 2e-5, 0.08)).unwrap();
    let e0 = h.kinetic[0] + h.elastic[0];
    let drift = h
        .kinetic
        .iter()
        .zip(&h.elastic)
        .map(|(k, e)| ((k + e) - e0).abs() / e0)
        .fold(0.0, f64::max);
    eprintln!("newmark energy drift over 4000 steps: {drift:.2e}");
    assert!(drift < 1e-10, "{drift}");
    // Kinetic energy really is exchanged: the test is not of a beam at rest.
    assert!(h.kinetic.iter().fold(0.0_f64, |m, &k| m.max(k)) > 0.5 * e0);
}

/// With Rayleigh damping the balance becomes E(t) + D(t) = E(0), D the damping work: also exact
/// for Newmark (tolerance 1e-10 of E(0)), and the energy really decays.
#[test]
fn newmark_energy_balance_with_damping() {
    let mut c = released_strip(40);
    c.damping.alpha = 20.0;
    c.damping.beta = 2e-5;
    let beam = Beam::new(&c).unwrap();
    let h: History =
        analysis::integrate(beam, &[L / 2.0], &settings(SchemeName::Newmark, 2e-5, 0.04)).unwrap();
    let e0 = h.kinetic[0] + h.elastic[0];
    for k in 0..h.t.len() {
        let balance = h.kinetic[k] + h.elastic[k] + h.dissipated[k] - e0;
        assert!(balance.abs() < 1e-10 * e0, "t={}: {balance}", h.t[k]);
    }
    let last = h.t.len() - 1;
    assert!(h.kinetic[last] + h.elastic[last] < 0.5 * e0);
}

/// Start in the first mode, whose exact discrete-in-space motion is `phi cos(omega t)`; the
/// largest deviation over one period (phase error, so measured along the path: at the turning
/// point the error would be of fourth order) against dt = T/16, T/32, T/64 has observed order 2
/// (accept 1.9-2.1) for Newmark and generalized-alpha.
#[test]
fn time_error_converges_at_second_order() {
    let beam = Beam::new(&strip(CC, 16)).unwrap();
    let modes = modal::solve(&beam, 1).unwrap();
    let (omega, phi) = (modes.omega[0], modes.shapes[0].clone());
    let period = 2.0 * std::f64::consts::PI / omega;
    let n = beam.dof_count();
    let zero = vec![0.0; n];
    let peak = phi.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    for scheme in [Scheme::Newmark, Scheme::GeneralizedAlpha { rho_inf: 0.8 }] {
        let errors: Vec<f64> = [16, 32, 64]
            .iter()
            .map(|&steps| {
                let mut integ =
                    Integrator::new(beam.clone(), scheme, 0.0, phi.clone(), zero.clone(), &zero)
                        .unwrap();
                let mut worst: f64 = 0.0;
                for _ in 0..steps {
                    integ.step(period / steps as f64, &zero, &zero).unwrap();
                    let s = integ.state();
                    let c = (omega * s.t).cos();
                    worst = (0..n)
                        .map(|i| (s.d[i] - c * phi[i]).abs())
                        .fold(worst, f64::max);
                }
                worst / peak
            })
            .collect();
        for w in errors.windows(2) {
            let order = (w[0] / w[1]).log2();
            eprintln!(
                "{}: error {:.3e} -> {:.3e}, order {order:.3}",
                scheme.name(),
                w[0],
                w[1]
            );
            assert!(
                (order - 2.0).abs() < 0.1,
                "{}: order {order}",
                scheme.name()
            );
        }
    }
}

/// Central differences: the critical step of the 40-element strip is 2 / omega_max (exact,
/// dense eigenvalues); 4000 steps at 0.999 of it keep the energy within 1 % (explicit schemes
/// conserve a nearby "shadow" energy, not this one exactly), and a step 0.1 % above it is refused
/// with the limit in the message, leaving the state unchanged.
#[test]
fn central_difference_runs_below_the_limit_and_refuses_above() {
    let beam = Beam::new(&released_strip(40)).unwrap();
    let d0 = analysis::static_deflection(&beam).unwrap();
    let n = beam.dof_count();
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
    let limit = integ.critical_step();
    eprintln!("critical step of the 40-element strip: {limit:.6e} s");
    let e0 = integ.elastic_energy();
    let mut worst: f64 = 0.0;
    for _ in 0..4000 {
        integ.step(0.999 * limit, &zero, &zero).unwrap();
        worst = worst.max(((integ.elastic_energy() + integ.kinetic_energy()) - e0).abs() / e0);
    }
    eprintln!("central differences at 0.999 dt_cr: worst energy error {worst:.2e}");
    assert!(worst < 1e-2, "{worst}");
    let before: State = integ.state().clone();
    match integ.step(1.001 * limit, &zero, &zero) {
        Err(e @ SolveError::StepTooLarge { .. }) => {
            let message = e.to_string();
            assert!(message.contains(&format!("{limit:e}")), "{message}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    assert_eq!(integ.state(), &before);
    // The `solve` path refuses up front, before any step.
    let beam = Beam::new(&released_strip(40)).unwrap();
    let s = settings(SchemeName::CentralDifference, 1.001 * limit, 1e-3);
    assert!(matches!(
        analysis::integrate(beam, &[], &s),
        Err(SolveError::StepTooLarge { .. })
    ));
}

/// The amplification matrix of one mode (frequency omega) over one step: run one step from
/// unit modal displacement, velocity and acceleration and project back with phi^T M.
fn amplification(beam: &Beam, scheme: Scheme, phi: &[f64], dt: f64) -> Matrix3<f64> {
    let n = beam.dof_count();
    let zero = vec![0.0; n];
    let mut a = Matrix3::zeros();
    let project = |x: &[f64]| fem_solver::assembly::dot(phi, &beam.mass().mul(x));
    for j in 0..3 {
        let mut s = State {
            t: 0.0,
            d: zero.clone(),
            v: zero.clone(),
            a: zero.clone(),
        };
        [&mut s.d, &mut s.v, &mut s.a][j].copy_from_slice(phi);
        let mut integ =
            Integrator::new(beam.clone(), scheme, 0.0, zero.clone(), zero.clone(), &zero).unwrap();
        integ.set_state(s);
        integ.step(dt, &zero, &zero).unwrap();
        let out = integ.state();
        a[(0, j)] = project(&out.d);
        a[(1, j)] = project(&out.v);
        a[(2, j)] = project(&out.a);
    }
    a
}

fn spectral_radius(a: &Matrix3<f64>) -> f64 {
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// Generalized-alpha damps the highest modes as designed: for the highest mode of a 4-element
/// beam stepped at omega dt = 1e5 the spectral radius equals rho_inf (tolerance 2e-3: the
/// asymptote is approached as 1/(omega dt)^(2/3) for rho_inf = 0), while the lowest mode at
/// omega dt = 0.05 keeps a radius above 1 - 1e-4 (practically undamped). Newmark's radius is 1.
/// The radius is computed from a 3 x 3 matrix whose eigenvalues near 1 form a nearly defective
/// pair, so it carries ~1e-8 of round-off: the upper bound is 1 + 1e-6.
#[test]
fn generalized_alpha_spectral_radius_is_rho_inf() {
    let beam = Beam::new(&strip(CC, 4)).unwrap();
    let n_free = beam.dofs().free.len();
    let modes = modal::solve(&beam, n_free).unwrap();
    let (w_hi, phi_hi) = (modes.omega[n_free - 1], &modes.shapes[n_free - 1]);
    let (w_lo, phi_lo) = (modes.omega[0], &modes.shapes[0]);
    for rho in [0.0, 0.3, 0.6, 0.8, 1.0] {
        let scheme = Scheme::GeneralizedAlpha { rho_inf: rho };
        let r_hi = spectral_radius(&amplification(&beam, scheme, phi_hi, 1e5 / w_hi));
        let r_lo = spectral_radius(&amplification(&beam, scheme, phi_lo, 0.05 / w_lo));
        eprintln!("rho_inf {rho}: radius {r_hi:.5} at omega dt = 1e5, {r_lo:.7} at 0.05");
        assert!((r_hi - rho).abs() < 2e-3, "rho_inf {rho}: {r_hi}");
        assert!(
            r_lo > 1.0 - 1e-4 && r_lo <= 1.0 + 1e-6,
            "rho_inf {rho}: {r_lo}"
        );
    }
    // Newmark's midpoint form advances (d, v) without reading a, so its amplification is the
    // upper-left 2 x 2 block; its eigenvalues have modulus 1 at any step (a nearly defective
    // pair at -1 for omega dt = 1e5, hence the 1e-5 tolerance).
    let newmark_radius = |phi, dt| {
        let a = amplification(&beam, Scheme::Newmark, phi, dt);
        let block = a.fixed_view::<2, 2>(0, 0).into_owned();
        block
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    };
    let r = newmark_radius(phi_hi, 1e5 / w_hi);
    assert!((r - 1.0).abs() < 1e-5, "newmark: {r}");
    let r = newmark_radius(phi_lo, 0.05 / w_lo);
    assert!((r - 1.0).abs() < 1e-12, "newmark: {r}");
}

/// The free vibration of `data/transient_EB_modal_cc.csv` (release from 10 N at midspan): with
/// 40 elements and dt = 5 us the midspan history matches the modal series within 1e-3 of the
/// amplitude (measured 5.5e-4; at dt = 20 us it is 4.2e-3, the time error of the fifth mode).
/// CalculiX's own runs are farther from the exact series than we are (B32R nu = 0: 1.4 % of the
/// amplitude, coarse CPS8: 2.0 %, from their start offset and their integrator), so the test is
/// that we are no farther from each of them than the exact series is (+1e-3). B32R with
/// nu = 0.33 drifts by tens of percent over five periods (2 % stiff): the lesson, asserted.
#[test]
fn free_vibration_matches_modal_series_and_calculix() {
    let beam = Beam::new(&released_strip(40)).unwrap();
    let s = TransientSettings {
        output_every: 80,
        ..settings(SchemeName::Newmark, 5e-6, 0.08)
    };
    let h = analysis::integrate(beam, &[L / 2.0], &s).unwrap();
    let (head, rows) = csv("transient_EB_modal_cc.csv");
    let t_ref = column(&head, &rows, "t_s");
    let w_ref = column(&head, &rows, "w_mid_EB_m");
    assert_eq!(h.t.len(), t_ref.len());
    let amplitude = w_ref[0];
    let mut worst: f64 = 0.0;
    for k in 0..t_ref.len() {
        assert!((h.t[k] - t_ref[k]).abs() < 1e-12);
        worst = worst.max((h.w[0][k] - w_ref[k]).abs() / amplitude);
    }
    eprintln!("free vibration vs modal series: {worst:.2e} of the amplitude");
    assert!(worst < 1e-3, "{worst}");
    for file in [
        "transient_c5_cc_release_B32R_N50_nu0.csv",
        "transient_c5_cc_release_CPS8thin_coarse.csv",
        "transient_c5_cc_release_B32R_N50.csv",
    ] {
        let (head, rows) = csv(file);
        let w_ccx = column(&head, &rows, "w_mid_ccx_m");
        let w_eb = column(&head, &rows, "w_mid_EB_modal_m");
        let max_diff = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
                / amplitude
        };
        let ours = max_diff(&h.w[0], &w_ccx);
        let exact = max_diff(&w_eb, &w_ccx);
        eprintln!(
            "free vibration vs {file}: ours {ours:.2e}, exact series {exact:.2e} of the amplitude"
        );
        if file.contains("nu0") || file.contains("CPS8") {
            assert!(ours < exact + 1e-3, "{file}: {ours} vs {exact}");
        } else {
            assert!(ours > 0.2, "{file}: the nu = 0.33 lesson changed: {ours}");
        }
    }
}

/// Loads with time functions act during a transient from rest: a point load ramped over 0.05 s
/// on a damped beam (alpha = 300 1/s) settles on the static deflection of the full load
/// (tolerance 1e-6 relative at 0.2 s: after the ramp the slowest mode, xi omega = alpha/2 =
/// 150 1/s, has decayed by e^-22).
#[test]
fn a_ramped_load_settles_on_the_static_deflection() {
    let mut c = strip(CC, 20);
    c.damping.alpha = 300.0;
    c.loads = vec![fem_solver::config::LoadConfig::Point {
        x: 0.2,
        fx: 0.0,
        fy: -4.0,
        moment: 0.1,
        time: fem_solver::config::TimeFunction::Ramp {
            duration: 0.05,
            start: 0.0,
        },
    }];
    let beam = Beam::new(&c).unwrap();
    let d_static = analysis::static_deflection(&beam).unwrap();
    let w_static = beam.centreline(0.2, &d_static)[1];
    let s = TransientSettings {
        start: StartKind::Rest,
        output_every: 100,
        ..settings(SchemeName::GeneralizedAlpha, 1e-4, 0.2)
    };
    let h = analysis::integrate(beam, &[0.2], &s).unwrap();
    assert_eq!(h.w[0][0], 0.0, "starts at rest");
    let w_end = *h.w[0].last().unwrap();
    assert!(rel(w_end, w_static) < 1e-6, "{w_end} vs {w_static}");
}
