//! The beam-side conformance suite, instantiated for every beam participant and every transport.

use std::time::Duration;

use coordinator::Scene;
use coordinator::launch::Fleet;
use coordinator::participants::{self, Role};
use gleb_tests::conformance::{BeamCase, beam_side};
use gleb_tests::temp_dir;
use interface::ipc::Wait;
use interface::{Client, LocalLink};

fn dummy_case() -> BeamCase {
    BeamCase {
        dt: 1e-4,
        steps: 500,
        force_per_sample: 1.0,
    }
}

#[test]
fn dummy_beam_in_process() {
    let scene = Scene::load("dummy-oscillator", &[]).unwrap();
    let p = participants::build(Role::Beam, &scene, None).unwrap();
    let mut c = Client::new("beam", LocalLink::new(p));
    beam_side(&mut c, &temp_dir("conf-dummy-local"), &dummy_case());
}

#[test]
fn dummy_beam_over_iceoryx2() {
    let dir = temp_dir("conf-dummy-ipc");
    let scene = Scene::load("dummy-oscillator", &[]).unwrap();
    let file = scene.write_to(&dir).unwrap();
    let mut fleet = Fleet::new();
    let link = fleet
        .launch(
            Role::Beam,
            "dummy-beam",
            &file,
            &dir,
            Wait::Poll {
                spin: Duration::from_micros(30),
            },
            Wait::Poll {
                spin: Duration::from_micros(30),
            },
        )
        .unwrap();
    let mut c = Client::new("beam", link);
    beam_side(&mut c, &dir, &dummy_case());
    drop(c);
    fleet.wait_all(Duration::from_secs(5));
}

/// The reference strip of the CalculiX data: 0.5 m aluminium, clamped at both ends.
const FEM_SCENE: &str = r#"
duration = 0.01
[beam]
length = 0.5
width = 0.05
thickness = 0.003
youngs_modulus = 70e9
density = 2700.0
elements = 20
ends = ["clamped", "clamped"]
[coupling]
dt = 1e-4
samples_per_element = 2
"#;

fn fem_case() -> BeamCase {
    BeamCase {
        dt: 1e-4,
        steps: 300,
        force_per_sample: 0.2,
    }
}

#[test]
fn fem_solver_in_process() {
    let scene = Scene::from_text("fem-conformance", FEM_SCENE, &[]).unwrap();
    let p = participants::build(Role::Beam, &scene, None).unwrap();
    let mut c = Client::new("beam", LocalLink::new(p));
    beam_side(&mut c, &temp_dir("conf-fem-local"), &fem_case());
}

#[test]
fn fem_solver_over_iceoryx2() {
    let dir = temp_dir("conf-fem-ipc");
    let scene = Scene::from_text("fem-conformance", FEM_SCENE, &[]).unwrap();
    let file = scene.write_to(&dir).unwrap();
    let mut fleet = Fleet::new();
    let link = fleet
        .launch(
            Role::Beam,
            "fem-solver",
            &file,
            &dir,
            // Both wait policies of the transport: the coordinator spins, the beam naps first.
            Wait::Spin {
                spin: Duration::from_micros(30),
            },
            Wait::Poll {
                spin: Duration::from_micros(30),
            },
        )
        .unwrap();
    let mut c = Client::new("beam", link);
    beam_side(&mut c, &dir, &fem_case());
    drop(c);
    fleet.wait_all(Duration::from_secs(5));
}

#[test]
fn fem_solver_with_generalized_alpha_is_passive() {
    // Numerical dissipation may only remove energy: the passivity check of the suite holds.
    let scene = Scene::from_text(
        "fem-conformance",
        FEM_SCENE,
        &[
            "coupling.beam_scheme=\"generalized-alpha\"".into(),
            "coupling.beam_rho_inf=0.0".into(),
        ],
    )
    .unwrap();
    let p = participants::build(Role::Beam, &scene, None).unwrap();
    let mut c = Client::new("beam", LocalLink::new(p));
    beam_side(&mut c, &temp_dir("conf-fem-ga"), &fem_case());
}
