//! Binary impacts against the closed forms of the contact laws and of rigid-body Coulomb theory.

mod common;
use common::*;
use dem_solver::contact_law::{Hertz, damping_ratio, linear_contact_duration};

/// One head-on impact of a disk (radius 1 mm, 1 m/s) on the floor; returns
/// (rebound ratio, measured duration, max normal force, dt).
fn wall_impact(
    model: dem_solver::contact_law::ContactModel,
    steps_per_contact: f64,
) -> (f64, f64, f64, f64) {
    let r = 1e-3;
    let mut s = sim(
        &[disk(0.0, r + 1e-5, r, 0.0, -1.0, 0.0)],
        model,
        &FLOOR,
        [0.0, 0.0],
    );
    let tc = s.step_limits().contact_duration;
    let dt = tc / steps_per_contact;
    run_until(&mut s, dt, 10_000_000, |s| !s.completed.is_empty());
    let c = s.completed[0];
    (
        s.disks.packed[0].vy / 1.0,
        c.end - c.start,
        c.max_normal_force,
        dt,
    )
}

#[test]
fn linear_disk_on_wall_rebounds_with_e_and_lasts_the_closed_form() {
    let kn = 1e6;
    let m = mass(1e-3);
    for e in [0.1, 0.3, 0.5, 0.7, 0.9, 1.0] {
        let (ratio, duration, _, dt) = wall_impact(linear(kn, e, 0.0, 0.8), 1000.0);
        let tc = linear_contact_duration(kn, m, damping_ratio(e));
        eprintln!(
            "wall e {e}: rebound {ratio:.6} (rel err {:.1e}), duration err {:.1e} of t_c",
            (ratio - e) / e,
            (duration - tc) / tc
        );
        // Rebound: the dashpot sees the half-step velocity, which lags by dt/2: a relative error
        // of order zeta omega dt (1.9e-3 at e = 0.1, zeta = 0.59, 1000 steps per contact).
        assert!((ratio - e).abs() < 3e-3 * e, "e {e}: ratio {ratio}");
        // Duration: measured from the first to the first non-overlapping step, +- 1 step each end.
        assert!(
            (duration - tc).abs() <= 2.0 * dt,
            "e {e}: {duration} vs {tc}"
        );
    }
}

#[test]
fn linear_disk_on_disk_rebounds_with_e_for_unequal_masses() {
    let kn = 1e6;
    let (r1, r2) = (1e-3, 0.6e-3);
    let (m1, m2) = (mass(r1), mass(r2));
    for e in [0.2, 0.5, 0.8, 1.0] {
        // Centre of mass at rest: v1 m1 = -v2 m2, approach speed 1 m/s.
        let (v1, v2) = (m2 / (m1 + m2), -m1 / (m1 + m2));
        let gap = 1e-5;
        let mut s = sim(
            &[
                disk(0.0, 0.0, r1, v1, 0.0, 0.0),
                disk(r1 + r2 + gap, 0.0, r2, v2, 0.0, 0.0),
            ],
            linear(kn, e, 0.0, 0.8),
            &[],
            [0.0, 0.0],
        );
        let tc = linear_contact_duration(kn, m1 * m2 / (m1 + m2), damping_ratio(e));
        let dt = tc / 1000.0;
        run_until(&mut s, dt, 10_000_000, |s| !s.completed.is_empty());
        let (a, b) = (slot(&s, 0), slot(&s, 1));
        let ratio = (s.disks.packed[b].vx - s.disks.packed[a].vx) / 1.0;
        let c = s.completed[0];
        eprintln!(
            "disk-disk e {e}: rebound {ratio:.6} (rel err {:.1e}), duration err {:.1e} of t_c",
            (ratio - e) / e,
            ((c.end - c.start) - tc) / tc
        );
        // Same tolerances and reasons as the wall impact.
        assert!((ratio - e).abs() < 3e-3 * e, "e {e}: ratio {ratio}");
        assert!(((c.end - c.start) - tc).abs() <= 2.0 * dt, "e {e}");
        // Momentum is conserved exactly up to round-off (Newton's third law in the kernel).
        let p = s.disks.mass[a] * s.disks.packed[a].vx + s.disks.mass[b] * s.disks.packed[b].vx;
        assert!(p.abs() < 1e-15, "momentum {p}");
    }
}

#[test]
fn hertz_duration_peak_force_and_restitution_match_the_closed_forms() {
    let (young, nu, r, v) = (70e9, 0.3, 1e-3, 1.0);
    let m = mass(r);
    let law = Hertz::from_material(young, nu, 1.0);
    // Elastic impact: duration 2.9432 delta_max / v and peak force K delta_max^(3/2).
    let (ratio, duration, peak, dt) = wall_impact(hertz(young, nu, 1.0, 0.0), 2000.0);
    let tc = law.contact_duration(m, r, v);
    assert!((ratio - 1.0).abs() < 1e-4, "elastic rebound {ratio}");
    // +- one step at each end of the contact.
    assert!(
        (duration - tc).abs() <= 2.0 * dt,
        "duration {duration} vs {tc}"
    );
    // The peak is sampled at steps; near the maximum F varies as (t - t_max)^2: < 1e-5.
    let f = law.peak_force(m, r, v);
    eprintln!(
        "hertz elastic: rebound {ratio:.7}, duration err {:.1e} of t_c (dt = {:.1e} t_c), peak force err {:.1e}",
        (duration - tc) / tc,
        dt / tc,
        (peak - f) / f
    );
    assert!((peak - f).abs() < 1e-5 * f, "peak {peak} vs {f}");
    // Damped: the calibrated Tsuji coefficient gives the requested restitution.
    for e in [0.3, 0.6, 0.9] {
        let (ratio, _, _, _) = wall_impact(hertz(young, nu, e, 0.0), 2000.0);
        eprintln!(
            "hertz e {e}: rebound {ratio:.6} (abs err {:.1e})",
            ratio - e
        );
        // Calibration to 1e-9 plus the time discretisation near delta = 0, where the dashpot
        // goes as delta^(1/4): < 2e-3.
        assert!((ratio - e).abs() < 2e-3, "e {e}: ratio {ratio}");
    }
}
