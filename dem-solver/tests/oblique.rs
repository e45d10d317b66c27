//! Oblique impacts of a disk on a wall against rigid-body Coulomb theory.
//!
//! A disk (I = m r^2 / 2) hits a wall with normal speed v_n and tangential speed v_t, no spin.
//! The normal impulse is m (1 + e) v_n. If the contact slides throughout, the tangential impulse
//! is mu m (1 + e) v_n: v_t' = v_t - mu (1 + e) v_n and omega' r = -2 mu (1 + e) v_n; the slip
//! velocity v_t + omega r then drops by 3 mu (1 + e) v_n, so sliding lasts the whole contact iff
//! v_t / v_n > 3 mu (1 + e) (the boundary angle). Below it the contact point sticks: the slip
//! velocity ends at zero, v_t' = 2 v_t / 3 and omega' r = -2 v_t / 3 (the tangential velocity
//! loses a third, not two thirds: the disk's rotational inertia takes half of the translational).

mod common;
use common::*;

fn oblique(mu: f64, e: f64, vt: f64, ratio: f64, ct: f64) -> (f64, f64) {
    let r = 1e-3;
    let mut model = linear(1e6, e, mu, ratio);
    model.tangential_damping = ct;
    let mut s = sim(
        &[disk(0.0, r + 1e-6, r, vt, -1.0, 0.0)],
        model,
        &FLOOR,
        [0.0, 0.0],
    );
    let dt = s.step_limits().contact_duration / 2000.0;
    run_until(&mut s, dt, 10_000_000, |s| !s.completed.is_empty());
    (s.disks.packed[0].vx, s.disks.packed[0].omega * r)
}

/// Rigid-body Coulomb theory: (v_t', omega' r) for normal speed 1.
fn theory(mu: f64, e: f64, vt: f64) -> (f64, f64) {
    if vt > 3.0 * mu * (1.0 + e) {
        (vt - mu * (1.0 + e), -2.0 * mu * (1.0 + e))
    } else {
        (2.0 * vt / 3.0, -2.0 * vt / 3.0)
    }
}

/// `int |F_n| dt / int F_n dt` of the linear spring-dashpot impact with restitution `e`, from
/// its closed-form solution `delta = v / omega_d exp(-zeta omega_0 t) sin(omega_d t)`
/// (midpoint quadrature, 2e5 points: error < 1e-8). It exceeds 1 because the dashpot pulls at
/// the end of the contact, and the Coulomb cap uses |F_n|.
fn tension_factor(e: f64) -> f64 {
    let zeta = dem_solver::contact_law::damping_ratio(e);
    let (w0, wd) = (1.0, (1.0 - zeta * zeta).sqrt());
    let tc = std::f64::consts::PI / wd;
    let n = 200_000;
    let h = tc / n as f64;
    let (mut abs, mut net) = (0.0, 0.0);
    for k in 0..n {
        let t = (k as f64 + 0.5) * h;
        let ex = (-zeta * w0 * t).exp();
        let d = ex * (wd * t).sin() / wd;
        let v = ex * ((wd * t).cos() - zeta * w0 * (wd * t).sin() / wd);
        let f = w0 * w0 * d + 2.0 * zeta * w0 * v;
        abs += f.abs() * h;
        net += f * h;
    }
    abs / net
}

#[test]
fn gross_sliding_matches_coulomb_theory() {
    for (mu, e) in [(0.3_f64, 0.8_f64), (0.1, 0.5), (0.5, 0.9)] {
        let boundary = (3.0 * mu * (1.0 + e)).atan().to_degrees();
        let kappa = tension_factor(e);
        assert!(kappa > 1.0 && kappa < 1.1, "e {e}: {kappa}");
        for deg in [
            boundary + 4.0,
            boundary + 10.0,
            70.0_f64.max(boundary + 15.0),
            80.0,
        ] {
            let vt = deg.to_radians().tan();
            let (v, w) = oblique(mu, e, vt, 0.8, 0.0);
            let (v_rigid, w_rigid) = theory(mu, e, vt);
            // The friction impulse lies between mu int F_n (rigid theory) and mu int |F_n|
            // (kappa times it): after F_n crosses zero the spring reloads from zero and, when the
            // slip is slow, does not reach the cap again. Margin: time discretisation
            // (2000 steps per contact), 0.3 % of the change.
            let change = mu * (1.0 + e);
            eprintln!(
                "sliding mu {mu} e {e} {deg:.1} deg: vt' {v:.5} in [{:.5}, {:.5}], w r {w:.5} (rigid {w_rigid:.5})",
                vt - kappa * change,
                v_rigid
            );
            let margin = 3e-3 * change;
            let (v_lo, v_hi) = (vt - kappa * change - margin, v_rigid + margin);
            assert!(
                v > v_lo && v < v_hi,
                "mu {mu} e {e} {deg:.1} deg: vt' {v} not in [{v_lo}, {v_hi}]"
            );
            let (w_lo, w_hi) = (kappa * w_rigid - 2.0 * margin, w_rigid + 2.0 * margin);
            assert!(
                w > w_lo && w < w_hi,
                "mu {mu} e {e} {deg:.1} deg: w r {w} not in [{w_lo}, {w_hi}]"
            );
            // Fast slip keeps the spring on the cone: within 0.3 % of the kappa bound at 80 deg.
            if deg == 80.0 {
                assert!(
                    (v - (vt - kappa * change)).abs() < margin,
                    "80 deg: vt' {v}"
                );
            }
            // Still sliding at the end: the slip velocity has not reached zero.
            assert!(v + w > 0.0, "{deg}: slip ended");
        }
    }
}

#[test]
fn sticking_matches_coulomb_theory_with_a_stiff_damped_tangential_spring() {
    // Rigid theory assumes the contact point stops slipping for good. A stiff (kt = 4 kn),
    // strongly damped (c_t = 10 c_n, over-critical) tangential spring does that; the default
    // undamped spring instead rebounds tangentially (Maw, Barber and Fawcett 1976), which is
    // physics of a compliant contact, not an error.
    let (mu, e) = (0.3_f64, 0.8_f64);
    let boundary = (3.0 * mu * (1.0 + e)).atan().to_degrees();
    assert!((boundary - 58.3).abs() < 0.1);
    for deg in [10.0_f64, 20.0, 30.0, 40.0] {
        let vt = deg.to_radians().tan();
        let (v, w) = oblique(mu, e, vt, 4.0, 10.0);
        let (ve, we) = theory(mu, e, vt);
        eprintln!(
            "sticking {deg} deg: vt'/vt {:.5} (2/3), w r/vt {:.5} (-2/3)",
            v / vt,
            w / vt
        );
        // The spring's residual stretch and the slip before it locks: < 1 % of v_t.
        assert!((v - ve).abs() < 0.01 * vt, "{deg} deg: vt' {v} vs {ve}");
        assert!((w - we).abs() < 0.01 * vt, "{deg} deg: w r {w} vs {we}");
    }
    // Across the boundary angle the outcome switches from rolling (slip ~ 0) to sliding.
    let slip = |deg: f64| {
        let vt = deg.to_radians().tan();
        let (v, w) = oblique(mu, e, vt, 4.0, 10.0);
        (v + w) / vt
    };
    assert!(slip(boundary - 15.0).abs() < 0.01);
    assert!(slip(boundary + 5.0) > 0.02);
}
