use super::*;

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

const BEAM: [&str; 5] = [
    "kinetic_energy",
    "elastic_energy",
    "interface_work",
    "external_work",
    "damping_dissipation",
];
const DEM: [&str; 6] = [
    "kinetic_energy",
    "stored_energy",
    "dissipated_energy",
    "gravity_work",
    "boundary_work",
    "max_overlap_ratio",
];

fn context(beam_mass: f64) -> Context {
    Context {
        scheme: CouplingScheme::SerialDemFirst,
        dt: 1e-4,
        dem_substeps: Some(10),
        beam_mass: Some(beam_mass),
        beam_frequency_hz: Some(100.0),
        gravity: Some(9.81),
        beam_undamped: Some(false),
        layer_height: None,
        contact_gain: None,
    }
}

/// An interface that carried `mass` kg against gravity for `t` s.
fn carrying(mass: f64, t: f64) -> InterfaceState {
    let mut s = InterfaceState::new(3);
    s.impulse_to_beam = [0.0, -mass * 9.81 * t];
    s
}

/// The default thresholds without the grace steps (tested apart).
fn strict() -> GuardConfig {
    GuardConfig {
        grace_steps: 0,
        ..GuardConfig::default()
    }
}

fn guard(beam_mass: f64) -> Guard {
    Guard::new(strict(), context(beam_mass), &names(&BEAM), &names(&DEM))
}

/// A balanced exchange (the layer's work on the beam equals the boundary's on the layer, with
/// opposite sign) passes; an interface creating energy twice the system's scale is stopped,
/// and with a layer 50 times the beam's mass the diagnosis names the added-mass instability.
#[test]
fn energy_created_at_the_interface_is_stopped_with_the_mechanism() {
    let mut g = guard(0.004);
    let dem = [1e-3, 0.0, 0.0, 1e-3, -1e-4, 0.01];
    let ok = [0.0, 1e-4, 1e-4, 0.0, 0.0];
    assert!(g.check(1, 1e-4, &ok, &dem, &carrying(0.2, 1e-4)).is_ok());
    let bad = [1e-3, 2e-3, 3e-3, 0.0, 0.0];
    let v = g
        .check(2, 2e-4, &bad, &dem, &carrying(0.2, 2e-4))
        .unwrap_err();
    assert_eq!(v.metric, "interface-energy");
    assert!(v.value > 1.0, "{v:?}");
    assert!(v.diagnosis.contains("added-mass"), "{}", v.diagnosis);
    assert!(
        v.diagnosis.contains("50.0 times its own mass"),
        "{}",
        v.diagnosis
    );
    let s = g.summary();
    assert_eq!(s["verdict"], "unstable");
    assert_eq!(s["first_violation"]["step"], 2);
}

/// With the contacts' gain known, the added-mass diagnosis says what a shorter step does: the
/// delayed force's growth goes with `kc dt^2 / mu`, and the step for a gain of one is
/// `dt / sqrt(gain)`; without it, the rigid-contact picture (a shorter step does not cure it).
#[test]
fn the_added_mass_diagnosis_gives_the_contacts_gain_and_the_step_for_a_gain_of_one() {
    let bad = [1e-3, 2e-3, 3e-3, 0.0, 0.0];
    let dem = [1e-3, 0.0, 0.0, 1e-3, -1e-4, 0.01];
    let diagnose = |gain: Option<f64>| {
        let cx = Context {
            contact_gain: gain,
            ..context(0.004)
        };
        let mut g = Guard::new(strict(), cx, &names(&BEAM), &names(&DEM));
        g.check(1, 1e-4, &bad, &dem, &carrying(0.2, 1e-4))
            .unwrap_err()
            .diagnosis
    };
    let known = diagnose(Some(100.0));
    assert!(known.contains("added-mass"), "{known}");
    assert!(known.contains("kc dt^2 / mu = 100.000"), "{known}");
    // dt = 1e-4 s over sqrt(100).
    assert!(
        known.contains("coupling.dt = 1.000e-5 s for a gain of one"),
        "{known}"
    );
    assert!(!known.contains("does not cure"), "{known}");
    let rigid = diagnose(None);
    assert!(
        rigid.contains("a shorter coupling step does not cure it"),
        "{rigid}"
    );
}

/// A light layer gets no added-mass diagnosis: the advice is the coupling step.
#[test]
fn a_light_layer_is_not_blamed_on_added_mass() {
    let mut g = guard(1.0);
    let dem = [1e-3, 0.0, 0.0, 1e-3, -1e-4, 0.01];
    let bad = [1e-4, 1e-4, 5e-3, 0.0, 0.0];
    let v = g
        .check(1, 1e-4, &bad, &dem, &carrying(0.2, 1e-4))
        .unwrap_err();
    assert!(!v.diagnosis.contains("added-mass"), "{}", v.diagnosis);
    assert!(v.diagnosis.contains("coupling.dt"), "{}", v.diagnosis);
}

#[test]
fn non_finite_values_and_large_overlaps_are_stopped() {
    let mut g = guard(1.0);
    let beam = [0.0, 1e-4, 1e-4, 0.0, 0.0];
    let mut dem = [1e-3, 0.0, 0.0, 1e-3, -1e-4, f64::NAN];
    let v = g
        .check(1, 1e-4, &beam, &dem, &carrying(0.1, 1e-4))
        .unwrap_err();
    assert_eq!(v.metric, "non-finite");
    assert!(v.diagnosis.contains("max_overlap_ratio"), "{}", v.diagnosis);
    let mut g = guard(1.0);
    dem[5] = 0.35;
    let v = g
        .check(1, 1e-4, &beam, &dem, &carrying(0.1, 1e-4))
        .unwrap_err();
    assert_eq!(v.metric, "overlap");
    assert!(v.diagnosis.contains("dem.substeps"), "{}", v.diagnosis);
}

/// Energy appearing from nowhere (kinetic energy with no work to account for it) is stopped
/// even when the interface balances.
#[test]
fn energy_growing_with_no_input_is_stopped() {
    let mut g = guard(1.0);
    let beam = [0.0, 1e-4, 1e-4, 0.0, 0.0];
    let dem = [1e-3, 0.0, 0.0, 1e-3, -1e-4, 0.01];
    assert!(g.check(1, 1e-4, &beam, &dem, &carrying(0.1, 1e-4)).is_ok());
    let grown = [5e-3, 1e-4, 1e-4, 0.0, 0.0];
    let v = g
        .check(2, 2e-4, &grown, &dem, &carrying(0.1, 2e-4))
        .unwrap_err();
    assert_eq!(v.metric, "energy-created");
}

/// Energy created is held to `created_tolerance` (0.25), stricter than the interface error's
/// `energy_tolerance` (0.5): at about 0.4 of the scale the first is stopped, naming its key,
/// and the second passes.
#[test]
fn energy_created_has_its_own_stricter_limit() {
    let beam = [0.0, 1e-4, 1e-4, 0.0, 0.0];
    let dem = [1e-3, 0.0, 0.0, 1e-3, -1e-4, 0.01];
    let mut g = guard(1.0);
    assert!(g.check(1, 1e-4, &beam, &dem, &carrying(0.1, 1e-4)).is_ok());
    let created = [4.4e-4, 1e-4, 1e-4, 0.0, 0.0];
    let v = g
        .check(2, 2e-4, &created, &dem, &carrying(0.1, 2e-4))
        .unwrap_err();
    assert_eq!(v.metric, "energy-created");
    assert!(v.value > 0.25 && v.value < 0.5, "{}", v.value);
    assert!(
        v.diagnosis.contains("guard.created_tolerance = 0.25"),
        "{}",
        v.diagnosis
    );
    let mut lenient = Guard::new(
        GuardConfig {
            created_tolerance: 0.5,
            ..strict()
        },
        context(1.0),
        &names(&BEAM),
        &names(&DEM),
    );
    assert!(
        lenient
            .check(1, 1e-4, &beam, &dem, &carrying(0.1, 1e-4))
            .is_ok()
    );
    assert!(
        lenient
            .check(2, 2e-4, &created, &dem, &carrying(0.1, 2e-4))
            .is_ok()
    );
    // The same 4.4e-4 J as an interface error (the beam took more work than the layer gave).
    let mut g = guard(1.0);
    assert!(g.check(1, 1e-4, &beam, &dem, &carrying(0.1, 1e-4)).is_ok());
    let mismatch = [0.0, 1e-4, 1e-4 + 4.4e-4, 0.0, 0.0];
    assert!(
        g.check(2, 2e-4, &mismatch, &dem, &carrying(0.1, 2e-4))
            .is_ok()
    );
    let worst = &g.summary()["worst"];
    let r = worst["interface_energy_error_over_scale"].as_f64().unwrap();
    assert!(r > 0.25 && r < 0.5, "{r}");
}

/// Off, the guard stops nothing but still reports the worst values; without the energy
/// observables it says which checks it could run.
#[test]
fn a_disabled_guard_records_and_a_partial_one_says_what_it_checks() {
    let config = GuardConfig {
        enabled: false,
        ..strict()
    };
    let mut g = Guard::new(config, context(1.0), &names(&BEAM), &names(&DEM));
    let bad = [1e-4, 1e-4, 5e-3, 0.0, 0.0];
    let dem = [1e-3, 0.0, 0.0, 1e-3, -1e-4, 0.01];
    assert!(g.check(1, 1e-4, &bad, &dem, &carrying(0.1, 1e-4)).is_ok());
    let s = g.summary();
    assert_eq!(s["verdict"], "stable");
    assert!(
        s["worst"]["interface_energy_error_over_scale"]
            .as_f64()
            .unwrap()
            > 1.0
    );
    let g = Guard::new(
        strict(),
        context(1.0),
        &names(&["interface_work"]),
        &names(&["boundary_work"]),
    );
    assert_eq!(g.active_checks(), vec!["non-finite", "interface-energy"]);
}

#[test]
fn thresholds_must_be_positive() {
    let bad = GuardConfig {
        energy_tolerance: 0.0,
        ..GuardConfig::default()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("guard.energy_tolerance")
    );
}

/// The grace steps let the initial hand-over of the layer's weight pass, not what follows.
#[test]
fn the_grace_steps_pass_the_start_only() {
    let mut g = Guard::new(
        GuardConfig {
            grace_steps: 2,
            ..GuardConfig::default()
        },
        context(1.0),
        &names(&BEAM),
        &names(&DEM),
    );
    let dem = [1e-3, 0.0, 0.0, 1e-3, -1e-4, 0.01];
    let bad = [1e-4, 1e-4, 5e-3, 0.0, 0.0];
    // 4.1 times the scale: watched in the grace steps, stopped after them.
    assert!(g.check(1, 1e-4, &bad, &dem, &carrying(0.1, 1e-4)).is_ok());
    assert!(g.check(2, 2e-4, &bad, &dem, &carrying(0.1, 2e-4)).is_ok());
    assert!(g.check(3, 3e-4, &bad, &dem, &carrying(0.1, 3e-4)).is_err());
}
