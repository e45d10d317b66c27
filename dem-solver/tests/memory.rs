//! Memory between list builds is what the list needs: a layer that falls from a sparse lattice
//! onto the floor (its listed pairs grow from none to two per disk over two thousand list
//! builds) holds no more memory than a simulation built afresh from its final state,
//! on one thread and on two.

mod common;
use common::*;
use dem_solver::Simulation;

const WIDTH: f64 = 0.04;
/// Gravity, m/s^2: strong, so the bed packs in a short run.
const G: f64 = 50.0;
const WALLS: [([f64; 2], [f64; 2]); 3] = [
    ([0.0, 0.0], [WIDTH, 0.0]),
    ([0.0, 0.0], [0.0, 1.0]),
    ([WIDTH, 0.0], [WIDTH, 1.0]),
];

/// 300 disks of radii 0.8-1.0 mm, 3 mm apart (no pair listed at the start), falling.
fn layer() -> Vec<dem_solver::body::DiskInit> {
    (0..300)
        .map(|k| {
            let (i, j, f) = (k % 12, k / 12, k as f64);
            let r = 1.0e-3 * (0.9 + 0.1 * (2.3 * f).sin());
            disk(
                2e-3 + 3e-3 * i as f64,
                2e-3 + 3e-3 * j as f64,
                r,
                0.0,
                0.0,
                0.0,
            )
        })
        .collect()
}

/// The same disks (positions, velocities, spins) in a new simulation, after its first step.
fn afresh(s: &Simulation, dt: f64) -> Simulation {
    let disks: Vec<_> = s
        .disks
        .packed
        .iter()
        .map(|p| disk(p.x, p.y, p.radius, p.vx, p.vy, p.omega))
        .collect();
    let mut fresh = sim(&disks, linear(1e4, 0.5, 0.5, 2.0 / 7.0), &WALLS, [0.0, -G]);
    fresh.step(dt);
    fresh
}

#[test]
fn memory_after_thousands_of_list_builds_is_what_a_fresh_build_needs() {
    for threads in [1, 2] {
        let mut s = sim(
            &layer(),
            linear(1e4, 0.5, 0.5, 2.0 / 7.0),
            &WALLS,
            [0.0, -G],
        );
        s.set_threads(threads).unwrap();
        // Small enough that two threads really split the 300 disks.
        s.set_grain(32);
        let dt = s.step_limits().contact_duration / 25.0;
        let first = {
            s.step(dt);
            (s.memory_bytes(), s.broad.pairs.len())
        };
        s.advance((0.3 / dt) as usize, dt);
        // The log of ended contacts is the driver's to drain (the CLI into its report, the
        // participant each window), as is done here.
        s.completed = Vec::new();
        let (now, pairs) = (s.memory_bytes(), s.broad.pairs.len());
        let mut fresh = afresh(&s, dt);
        fresh.set_threads(threads).unwrap();
        fresh.set_grain(32);
        fresh.step(dt);
        let reference = fresh.memory_bytes();
        let n = s.disks.len() as f64;
        println!(
            "{threads} thread(s): {} builds, listed pairs {} -> {pairs}, {:.0} -> {:.0} B/disk, \
             built afresh {:.0} B/disk",
            s.broad.rebuilds,
            first.1,
            first.0 as f64 / n,
            now as f64 / n,
            reference as f64 / n
        );
        assert!(
            s.broad.rebuilds > 1000,
            "too few builds to test: {}",
            s.broad.rebuilds
        );
        assert!(
            pairs as f64 > 1.5 * n && first.1 < 10,
            "the bed did not pack: {} -> {pairs} pairs",
            first.1
        );
        // Both lists hold the same pairs to a few per cent (built at slightly different
        // reference positions); 5 % covers that, while a buffer kept from the builds or a
        // capacity doubled past the list adds a third or more.
        assert!(
            (now as f64) < 1.05 * reference as f64,
            "{threads} thread(s): {now} B held, {reference} B when built afresh"
        );
        assert!(now as f64 / n < 400.0, "{:.0} B/disk", now as f64 / n);
    }
}
