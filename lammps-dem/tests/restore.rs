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
