//! The beam-side conformance suite, instantiated for every beam participant and every transport.

use std::time::Duration;

use coordinator::launch::Fleet;
use coordinator::participants::{self, Role};
use coordinator::Scene;
use gleb_tests::conformance::{BeamCase, beam_side};
use gleb_tests::temp_dir;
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
        .launch(Role::Beam, "dummy-beam", &file, &dir, Duration::from_micros(30))
        .unwrap();
    let mut c = Client::new("beam", link);
    beam_side(&mut c, &dir, &dummy_case());
    drop(c);
    fleet.wait_all(Duration::from_secs(5));
}
