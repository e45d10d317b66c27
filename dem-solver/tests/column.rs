//! Static equilibrium: settled packings carry their weight to the walls, and contact history
//! survives neighbour-list rebuilds.

mod common;
use common::*;
use dem_solver::packing::{self, LayerCount, LayerSpec, PackingKind, RadiusSpec, SettleSpec};

const G: f64 = 9.81;

#[test]
fn a_stacked_column_puts_its_weight_on_the_floor() {
    // Six disks of different radii stacked on x = 0: every force is vertical, the column stands.
    let radii = [1.0e-3, 0.8e-3, 1.2e-3, 0.9e-3, 1.1e-3, 0.7e-3];
    let mut y = 0.0;
    let disks: Vec<_> = radii
        .iter()
        .map(|&r| {
            let d = disk(0.0, y + r, r, 0.0, 0.0, 0.0);
            y += 2.0 * r;
            d
        })
        .collect();
    let mut s = sim(&disks, linear(1e4, 0.3, 0.5, 0.8), &FLOOR, [0.0, -G]);
    let dt = s.step_limits().default_step;
    s.advance((0.5 / dt) as usize, dt);
    let weight: f64 = radii.iter().map(|&r| mass(r) * G).sum();
    s.begin_averaging();
    s.advance((0.05 / dt) as usize, dt);
    let f = s.wall_forces_averaged()[0];
    // At rest after 0.5 s (damped, e = 0.3): the averaged floor force is the weight up to the
    // residual momentum change over the window, < 1e-9 relative.
    assert!(
        (-f[1] - weight).abs() < 1e-9 * weight,
        "floor {} vs weight {weight}",
        -f[1]
    );
    assert!(f[0].abs() < 1e-12 * weight);
    assert!(
        (-s.wall_forces()[0][1] - weight).abs() < 1e-9 * weight,
        "instantaneous"
    );
}

#[test]
fn a_settled_layer_puts_its_weight_on_the_walls() {
    let spec = LayerSpec {
        kind: PackingKind::Random,
        seed: 11,
        x0: 0.0,
        x1: 0.02,
        floor: 0.0,
        count: LayerCount::Layers(5),
        radius: RadiusSpec::Uniform(0.8e-3, 1.0e-3),
        density: RHO,
    };
    let placed = packing::generate(&spec);
    let model = linear(1e4, 0.3, 0.5, 0.8);
    let settled = packing::settle(
        &placed,
        &spec,
        DEPTH,
        [0.0, -G],
        model,
        &SettleSpec::default(),
    )
    .expect("settles");
    let walls = [
        ([0.0, 0.0], [0.02, 0.0]),
        ([0.0, 0.0], [0.0, 0.05]),
        ([0.02, 0.0], [0.02, 0.05]),
    ];
    let mut s = sim(&settled.disks, model, &walls, [0.0, -G]);
    let dt = s.step_limits().default_step;
    s.advance((0.05 / dt) as usize, dt);
    s.begin_averaging();
    s.advance((0.05 / dt) as usize, dt);
    let weight = s.disks.total_mass() * G;
    let f = s.wall_forces_averaged();
    let vertical: f64 = f.iter().map(|w| -w[1]).sum();
    let horizontal: f64 = f.iter().map(|w| w[0]).sum();
    // Floor plus side-wall friction carry the weight (Janssen); the side walls push equal and
    // opposite. Residual: the momentum change over the window of a layer that still creeps at
    // the settling threshold (kinetic energy 1e-6 m g r per disk): measured 1.5e-6, bound 1e-5.
    assert!(
        (vertical - weight).abs() < 1e-5 * weight,
        "{vertical} vs {weight}"
    );
    assert!(
        horizontal.abs() < 1e-5 * weight,
        "net horizontal {horizontal}"
    );
    assert!(-f[0][1] > 0.5 * weight, "the floor carries most of it");
}

#[test]
fn history_survives_neighbour_list_rebuilds() {
    // A pile on a slope is held by its tangential and rolling springs. Rebuilding the list every
    // step (which also reorders the disks) must not change the motion: if a rebuild reset the
    // springs the pile would slip down the slope.
    let alpha: f64 = 0.15;
    let g = [G * alpha.sin(), -G * alpha.cos()];
    let disks = [
        disk(0.0, 1e-3, 1e-3, 0.0, 0.0, 0.0),
        disk(2.0e-3, 1e-3, 1e-3, 0.0, 0.0, 0.0),
        disk(1.0e-3, 1e-3 + 3f64.sqrt() * 1e-3, 1e-3, 0.0, 0.0, 0.0),
    ];
    let model = with_rolling(linear(1e4, 0.3, 0.5, 0.8), 0.2);
    let run = |force_rebuild: bool| {
        let mut s = sim(&disks, model, &FLOOR, g);
        let dt = s.step_limits().default_step;
        for _ in 0..(0.2 / dt) as usize {
            if force_rebuild {
                s.broad.stale = true;
            }
            s.step(dt);
        }
        let slots = s.slots();
        (
            slots
                .iter()
                .map(|&k| s.disks.packed[k].x)
                .collect::<Vec<_>>(),
            s.broad.rebuilds,
        )
    };
    let (x_lazy, n_lazy) = run(false);
    let (x_eager, n_eager) = run(true);
    assert!(
        n_lazy < 5 && n_eager > 1000,
        "rebuilds {n_lazy} / {n_eager}"
    );
    for (a, b) in x_lazy.iter().zip(&x_eager) {
        // Only the summation order differs: round-off, < 1e-12 m.
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    // And the pile stays put (it is held, not sliding): < 1 um.
    assert!(x_lazy[0].abs() < 1e-6, "slid {} m", x_lazy[0]);
}
