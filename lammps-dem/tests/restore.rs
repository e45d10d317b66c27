//! Save and restore through the window log: a layer resting on the boundary between walls,
//! restored again and again, gives the same bits (needs the `lammps` feature).
#![cfg(feature = "lammps")]

use interface::{Field, Participant, StepOutcome};
use lammps_dem::LammpsParticipant;

fn scene() -> toml::Table {
    let text =
        dem_solver::CONFORMANCE_SCENE.replace("rolling_friction = 0.05", "rolling_friction = 0.0");
    text.parse().unwrap()
}

fn boundary(lift: f64) -> Vec<[f64; 2]> {
    (0..41).map(|k| [1.25e-3 * k as f64, lift]).collect()
}

fn window(p: &mut LammpsParticipant, k: usize, lift: f64) -> Vec<u64> {
    let dt = 1.5e-4;
    p.read(Field::WindowStart, &boundary(lift * k as f64))
        .unwrap();
    p.read(Field::WindowEnd, &boundary(lift * (k + 1) as f64))
        .unwrap();
    assert_eq!(p.do_step(k as f64 * dt, dt).unwrap(), StepOutcome::Ok);
    let mut f = vec![[0.0; 2]; 41];
    p.write(Field::Force, &mut f).unwrap();
    let mut obs = vec![0.0; p.declare().observables.len()];
    p.observe(&mut obs);
    f.iter()
        .flatten()
        .chain(&obs)
        .map(|v| v.to_bits())
        .collect()
}

#[test]
fn restored_layer_continues_bit_identically() {
    let mut p = lammps_dem::from_scene_table("conformance.toml", &scene(), None).unwrap();
    p.initialize(41).unwrap();
    for k in 0..30 {
        window(&mut p, k, 0.0);
    }
    let mark = p.save_state();
    let first: Vec<Vec<u64>> = (30..40).map(|k| window(&mut p, k, 1e-7)).collect();
    assert!(first.iter().flatten().any(|&b| b != 0));
    for round in 0..3 {
        p.restore_state(&mark).unwrap();
        let again: Vec<Vec<u64>> = (30..40).map(|k| window(&mut p, k, 1e-7)).collect();
        assert_eq!(first, again, "round {round}");
    }
    // A foreign snapshot is refused.
    assert!(p.restore_state(b"not a state").is_err());
    let other = interface::snapshot::encode(&(1u32, 2u32));
    assert!(p.restore_state(&other).is_err());
}

/// A restore to the state the instance already holds (nothing taken since the snapshot, as
/// after a step the beam discarded before the DEM took it) replays nothing, and the run goes on
/// to the same bits as after a restore that replays the run.
#[test]
fn a_restore_to_the_present_replays_nothing() {
    let mut p = lammps_dem::from_scene_table("conformance.toml", &scene(), None).unwrap();
    p.initialize(41).unwrap();
    for k in 0..30 {
        window(&mut p, k, 0.0);
    }
    let mark = p.save_state();
    p.restore_state(&mark).unwrap();
    assert_eq!(p.windows_replayed(), 0);
    let on: Vec<Vec<u64>> = (30..40).map(|k| window(&mut p, k, 1e-7)).collect();
    p.restore_state(&mark).unwrap();
    assert_eq!(p.windows_replayed(), 30);
    let replayed: Vec<Vec<u64>> = (30..40).map(|k| window(&mut p, k, 1e-7)).collect();
    assert_eq!(on, replayed);
}

/// What a restore costs as the run grows, on the default free-vibration layer (`gleb-base`: 492
/// disks between the side walls, 161 vertices 1.25 mm apart, windows of 1.5e-4 s with 50
/// substeps), resting on a flat rigid surface at y = 0 where the beam's top is at rest (the
/// beam's sub-millimetre motion does not change what a window costs). After 100, 1000 and 5000
/// windows it saves (what a mark costs: the window log encoded), takes one window more and
/// restores (the replay of the run, as a rollback), and checks that the restored disks and
/// forces are the same bits as before that window. It prints the times and asserts
/// none; a minute or more, so ignored:
/// `cargo test -p lammps-dem --features lammps --test restore -- --ignored --nocapture`.
///
/// Measured (22 Dec 2026, the 2-CPU machine shared with other builds, 56 s): a window 5.0-5.5
/// ms (9 ms over the first 100); after 100, 1000, 5000 windows a save 1.2, 7.8, 42.5 ms (0.3,
/// 2.6, 13.0 MB) and a restore 0.49, 4.87, 25.52 s, 4.9-5.1 ms per window replayed: a restore
/// costs the run so far, a save about 8.5 us per window taken (24 us, 25.9 MB at 5000, while the
/// log kept every window's start and a save copied it before encoding).
#[test]
#[ignore = "a measurement of a minute or more; run it with --ignored --nocapture"]
fn restore_cost_grows_with_the_windows_taken() {
    use std::time::Instant;
    let table: toml::Table = include_str!("../../coordinator/scenes/gleb-base.toml")
        .parse()
        .unwrap();
    let mut p = lammps_dem::from_scene_table("gleb-base.toml", &table, None).unwrap();
    let surface: Vec<[f64; 2]> = (0..161).map(|k| [1.25e-3 * k as f64, 0.0]).collect();
    p.initialize(surface.len()).unwrap();
    let dt = 1.5e-4;
    let state = |p: &LammpsParticipant| -> Vec<u64> {
        let mut f = vec![[0.0; 2]; surface.len()];
        p.write(Field::Force, &mut f).unwrap();
        p.disks()
            .iter()
            .flatten()
            .chain(f.iter().flatten())
            .map(|v| v.to_bits())
            .collect()
    };
    let step = |p: &mut LammpsParticipant, k: usize| {
        p.read(Field::WindowStart, &surface).unwrap();
        p.read(Field::WindowEnd, &surface).unwrap();
        assert_eq!(p.do_step(k as f64 * dt, dt).unwrap(), StepOutcome::Ok);
    };
    let mut taken = 0;
    for n in [100, 1000, 5000] {
        let t0 = Instant::now();
        for k in taken..n {
            step(&mut p, k);
        }
        let per_window = t0.elapsed().as_secs_f64() / (n - taken) as f64;
        taken = n;
        let before = state(&p);
        let t0 = Instant::now();
        let snapshot = p.save_state();
        let save = t0.elapsed().as_secs_f64();
        // One window on and back, as the implicit scheme's iterations and a rejected step go:
        // the restore replays the n windows.
        step(&mut p, n);
        let replayed = p.windows_replayed();
        let t0 = Instant::now();
        p.restore_state(&snapshot).unwrap();
        let restore = t0.elapsed().as_secs_f64();
        assert_eq!(p.windows_replayed() - replayed, n as u64);
        assert_eq!(before, state(&p), "restore after {n} windows");
        println!(
            "after {n} windows: a window {:.2} ms, save {:.2} ms ({:.1} MB), restore {:.2} s \
             ({:.2} ms per window replayed)",
            1e3 * per_window,
            1e3 * save,
            snapshot.len() as f64 / 1e6,
            restore,
            1e3 * restore / n as f64
        );
    }
}
