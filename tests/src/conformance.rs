//! The conformance suite for beam-side participants.
//!
//! What the coordinator relies on from any beam solver, checked through the wire contract only:
//! the declaration, ordered surface samples, a state at rest that stays at rest, a response to a
//! uniform load in the right direction, no energy created at the interface (passivity), a
//! bit-identical continuation after save/restore, refusal of impossible steps without damage,
//! and refusal of foreign snapshots.

use std::path::Path;

use interface::{CallError, Client, Field, FieldSet, Link};

/// Parameters of the suite for one solver.
#[derive(Debug, Clone)]
pub struct BeamCase {
    /// Step size to drive it with, s.
    pub dt: f64,
    /// Steps of the loaded run.
    pub steps: usize,
    /// Downward force applied on each surface sample, N (positive number).
    pub force_per_sample: f64,
}

fn kinematics() -> FieldSet {
    FieldSet::of(&[Field::Position, Field::Velocity])
}

fn observable(names: &[String], values: &[f64], name: &str) -> f64 {
    let i = names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("the beam must report observable `{name}`, it has {names:?}"));
    values[i]
}

/// Step `steps` times under `force`, returning the bits of every reply (fields and observables).
fn drive<L: Link>(
    c: &mut Client<L>,
    t0: f64,
    dt: f64,
    steps: usize,
    force: &[[f64; 2]],
) -> Result<Vec<u64>, CallError> {
    let mut bits = Vec::new();
    for k in 0..steps {
        c.start(
            true,
            t0 + k as f64 * dt,
            dt,
            &[(Field::Force, force)],
            kinematics(),
        )?;
        c.finish()?;
        for f in [Field::Position, Field::Velocity] {
            bits.extend(
                c.field(f)
                    .expect("requested field")
                    .iter()
                    .flat_map(|p| [p[0].to_bits(), p[1].to_bits()]),
            );
        }
        bits.extend(c.observables().iter().map(|v| v.to_bits()));
    }
    Ok(bits)
}

/// Run the suite on a fresh beam participant behind `c`; `scratch` is a folder for state files.
/// Panics with a message naming the broken property.
pub fn beam_side<L: Link>(c: &mut Client<L>, scratch: &Path, case: &BeamCase) {
    let hs = c.handshake().expect("handshake");
    let d = &hs.declaration;
    let n = d
        .vertices
        .expect("a beam side defines the interface vertices");
    assert!(n >= 2, "at least two surface samples, got {n}");
    assert!(
        d.provides.contains(Field::Position) && d.provides.contains(Field::Velocity),
        "a beam side provides position and velocity"
    );
    assert!(d.needs.contains(Field::Force), "a beam side needs force");
    let names = d.observables.clone();

    // Vertex counts are enforced.
    assert!(
        matches!(c.initialize(n + 1), Err(CallError::Failed { .. })),
        "initializing with the wrong vertex count must fail"
    );
    c.initialize(n).expect("initialize");

    // Samples ordered left to right; at rest at the start.
    c.start(false, 0.0, 0.0, &[], kinematics()).expect("sample");
    c.finish().expect("sample");
    let x0: Vec<[f64; 2]> = c.field(Field::Position).expect("position").to_vec();
    assert!(
        x0.windows(2).all(|w| w[1][0] > w[0][0]),
        "surface samples must be ordered left to right: {x0:?}"
    );
    assert!(
        c.field(Field::Velocity)
            .expect("velocity")
            .iter()
            .all(|v| v[0] == 0.0 && v[1] == 0.0),
        "a fresh beam is at rest"
    );

    // Unloaded, it stays at rest (no spurious loads or drift).
    let zero = vec![[0.0; 2]; n];
    drive(c, 0.0, case.dt, 10, &zero).expect("unloaded steps");
    let still = c.field(Field::Position).expect("position").to_vec();
    for (a, b) in still.iter().zip(&x0) {
        assert!(
            (a[1] - b[1]).abs() <= 1e-12 * (1.0 + b[1].abs()),
            "an unloaded beam at rest moved: {a:?} vs {b:?}"
        );
    }

    // A uniform downward load moves the surface down and creates no energy.
    let load = vec![[0.0, -case.force_per_sample]; n];
    let t1 = 10.0 * case.dt;
    drive(c, t1, case.dt, case.steps, &load).expect("loaded steps");
    let x1 = c.field(Field::Position).expect("position").to_vec();
    let mid = n / 2;
    assert!(
        x1[mid][1] < x0[mid][1],
        "a downward load must move the middle down: {} -> {}",
        x0[mid][1],
        x1[mid][1]
    );
    let obs = c.observables().to_vec();
    let stored =
        observable(&names, &obs, "kinetic_energy") + observable(&names, &obs, "elastic_energy");
    let input = observable(&names, &obs, "interface_work");
    assert!(
        input > 0.0,
        "a load moving its point of application does positive work: {input}"
    );
    // Passivity: the beam may dissipate (numerical or Rayleigh damping) but never create energy;
    // 1e-9 relative covers round-off of a few thousand steps.
    assert!(
        stored <= input * (1.0 + 1e-9),
        "energy created at the interface: stored {stored:e} J > work in {input:e} J"
    );

    // Save, continue; restore, continue again: the same bits.
    let state = scratch.join("beam-conformance.state");
    c.save(&state).expect("save");
    let t2 = t1 + case.steps as f64 * case.dt;
    let first = drive(c, t2, case.dt, 20, &load).expect("after save");
    c.restore(&state).expect("restore");
    let second = drive(c, t2, case.dt, 20, &load).expect("after restore");
    assert!(
        first == second,
        "restore did not give a bit-identical continuation"
    );

    // An impossible step is refused and changes nothing.
    let t3 = t2 + 20.0 * case.dt;
    c.save(&state).expect("save");
    let before = drive(c, t3, case.dt, 1, &load).expect("one step");
    c.restore(&state).expect("restore");
    for bad in [0.0, -case.dt, f64::NAN] {
        match c.start(true, t3, bad, &[(Field::Force, &load)], kinematics()) {
            Ok(()) => match c.finish() {
                Err(CallError::Discarded { .. } | CallError::Failed { .. }) => {}
                other => panic!("a step of {bad} must be discarded or fail, got {other:?}"),
            },
            Err(e) => panic!("sending failed: {e}"),
        }
    }
    let after = drive(c, t3, case.dt, 1, &load).expect("one step");
    assert!(before == after, "a refused step changed the state");

    // A snapshot of something else is refused.
    std::fs::write(&state, b"not a state").expect("write");
    assert!(
        matches!(c.restore(&state), Err(CallError::Failed { .. })),
        "restoring garbage must fail"
    );
    c.terminate().expect("terminate");
}
