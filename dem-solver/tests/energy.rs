//! Energy: conservation without damping or friction, and a balance that closes with every
//! dissipative mechanism on.

mod common;
use common::*;
use dem_solver::contact_law::ContactModel;
use dem_solver::packing::SplitMix64;

/// 30 disks of radii 0.7..1 mm with random velocities (0.5 m/s) in a closed 2 x 3 cm box.
fn gas(model: ContactModel, gravity: [f64; 2]) -> dem_solver::Simulation {
    let mut rng = SplitMix64::new(3);
    let mut disks = Vec::new();
    for row in 0..6 {
        for col in 0..5 {
            let r = 0.7e-3 + 0.3e-3 * rng.uniform();
            let (vx, vy) = (rng.uniform() - 0.5, rng.uniform() - 0.5);
            let w = 100.0 * (rng.uniform() - 0.5);
            disks.push(disk(
                2e-3 + 4e-3 * col as f64,
                2e-3 + 4e-3 * row as f64,
                r,
                vx,
                vy,
                w,
            ));
        }
    }
    let (w, h) = (0.02, 0.03);
    let walls = [
        ([0.0, 0.0], [w, 0.0]),
        ([w, 0.0], [w, h]),
        ([w, h], [0.0, h]),
        ([0.0, h], [0.0, 0.0]),
    ];
    sim(&disks, model, &walls, gravity)
}

/// Largest |balance error| over a run of `t` s at step `dt`, relative to the initial energy.
fn worst_balance(
    model: ContactModel,
    gravity: [f64; 2],
    dt: f64,
    t: f64,
) -> (f64, dem_solver::Simulation) {
    let mut s = gas(model, gravity);
    let e0 = s.energy().kinetic;
    let mut worst = 0.0_f64;
    let n = (t / dt).round() as usize;
    for _ in 0..n / 100 {
        s.advance(100, dt);
        worst = worst.max(s.energy().balance_error.abs());
    }
    (worst / e0, s)
}

#[test]
fn undamped_frictionless_collisions_conserve_energy_to_second_order() {
    let model = linear(1e4, 1.0, 0.0, 0.8);
    let tc = gas(model, [0.0, -9.81]).step_limits().contact_duration;
    let (e1, s) = worst_balance(model, [0.0, -9.81], tc / 25.0, 0.05);
    let (e2, _) = worst_balance(model, [0.0, -9.81], tc / 50.0, 0.05);
    assert!(
        s.completed.len() > 30,
        "only {} collisions",
        s.completed.len()
    );
    assert!(
        s.dissipation.total() == 0.0,
        "nothing may dissipate: {:?}",
        s.dissipation
    );
    // 25 steps per contact: the energy error during contacts is (omega dt)^2 / 8 ~ 2e-3 of the
    // contact energy; halving dt must divide it by about 4.
    eprintln!("conservative: worst balance {e1:.2e} (25 steps/contact), {e2:.2e} (50)");
    assert!(e1 < 5e-3, "relative error {e1}");
    let order = (e1 / e2).log2();
    assert!((order - 2.0).abs() < 0.3, "order {order} ({e1} -> {e2})");
}

#[test]
fn the_balance_closes_with_damping_friction_and_rolling() {
    let mut model = with_rolling(linear(1e4, 0.5, 0.5, 0.8), 0.1);
    model.tangential_damping = 0.5;
    let tc = gas(model, [0.0, -9.81]).step_limits().contact_duration;
    let (e1, s) = worst_balance(model, [0.0, -9.81], tc / 25.0, 0.1);
    let (e2, _) = worst_balance(model, [0.0, -9.81], tc / 50.0, 0.1);
    let d = s.dissipation;
    let e0 = gas(model, [0.0, -9.81]).energy().kinetic;
    // Every mechanism took part, and together they took most of the energy.
    assert!(
        d.damping > 0.0 && d.sliding > 0.0 && d.rolling > 0.0,
        "{d:?}"
    );
    assert!(d.total() > 0.5 * e0, "dissipated {} of {e0}", d.total());
    // The books close with the step: 5.2e-3 of the initial energy at 25 steps per contact,
    // 1.9e-3 at 50 (damping alone converges at order 2, friction with damping at about 1.5:
    // the Coulomb cap follows |F_n|, whose dashpot part switches slip on and off).
    eprintln!("dissipative: worst balance {e1:.2e} (25 steps/contact), {e2:.2e} (50), {d:?}");
    assert!(e1 < 1e-2, "relative error {e1}");
    assert!(e2 < e1 / 2.0, "not converging: {e1} -> {e2}");
}

#[test]
fn hertz_balance_closes_without_friction() {
    // Hertz with its Tsuji dashpot and no friction: the normal spring energy 2/5 K delta^(5/2)
    // and the trapezoidal dashpot booking close the balance at order 2. (With friction the
    // overlap-dependent tangential stiffness adds energy that is not booked; see the docs.)
    for e in [1.0, 0.5] {
        let model = hertz(1e7, 0.3, e, 0.0);
        let tc = gas(model, [0.0, -9.81]).step_limits().contact_duration;
        let (e1, s) = worst_balance(model, [0.0, -9.81], tc / 25.0, 0.05);
        let (e2, _) = worst_balance(model, [0.0, -9.81], tc / 50.0, 0.05);
        eprintln!("hertz e {e}: worst balance {e1:.2e} (25 steps/contact), {e2:.2e} (50)");
        assert!(
            s.completed.len() > 30,
            "only {} collisions",
            s.completed.len()
        );
        assert!(e1 < 1e-2, "relative error {e1}");
        assert!(e2 < e1 / 2.5, "not converging: {e1} -> {e2}");
    }
}
