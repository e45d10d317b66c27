//! The modal beam (`modal-beam` crate) through the conformance suite, in process and over
//! iceoryx2, and against fem-solver's modal analysis of the paper's strip.

use coordinator::Scene;
use coordinator::conform::{self, BeamCase, Status};
use gleb_tests::conformance::beam_side;
use gleb_tests::temp_dir;
use interface::{Client, LocalLink};

/// The conformance scene in the new format (every beam key in `[beam]`).
const SCENE: &str = include_str!("../../modal-beam/scenes/conform.toml");

fn modal_beam() -> modal_beam::ModalBeam {
    let scene = Scene::from_text("modal-beam/scenes/conform.toml", SCENE, &[]).expect("parses");
    modal_beam::from_scene_table("modal-beam/scenes/conform.toml", &scene.table, None)
        .expect("valid")
}

#[test]
fn modal_beam_in_process() {
    let mut c = Client::new("beam", LocalLink::new(modal_beam()));
    beam_side(&mut c, &temp_dir("conf-modal-local"), &BeamCase::new(1e-4));
}

#[test]
fn modal_beam_over_iceoryx2() {
    // Needs the binary: cargo build -p modal-beam (or --workspace).
    let exe = coordinator::launch::find_executable("modal-beam").expect("modal-beam built");
    let scene = Scene::from_text("modal-beam/scenes/conform.toml", SCENE, &[]).unwrap();
    let report = conform::beam_process(
        &exe.display().to_string(),
        &scene,
        &temp_dir("conf-modal-ipc"),
        &BeamCase::new(1e-4),
    )
    .expect("runs");
    assert!(report.passed(), "modal-beam over iceoryx2:\n{report}");
    for check in ["protocol.routed-equals-unrouted", "protocol.clean-exit"] {
        assert_eq!(
            report.get(check).map(|c| c.status),
            Some(Status::Pass),
            "{check}:\n{report}"
        );
    }
}

#[test]
fn modal_frequencies_bound_fem_solver_from_below_within_its_discretization_error() {
    // The paper's strip (gleb-base: 0.2 m x 1 mm aluminium, 40 elements, clamped-clamped, and
    // the hard-cantilever's clamped-free): consistent-mass Hermite elements converge from above
    // with error about (beta_n h)^4 / 1440 (docs/fem-solver.md), so fem-solver's first five
    // bending frequencies must lie above the closed form and within twice that bound.
    for ends in [
        ["clamped", "clamped"],
        ["clamped", "free"],
        ["pinned", "pinned"],
    ] {
        let text = format!(
            "duration = 0.01\n[coupling]\ndt = 1e-4\n[beam]\nlength = 0.2\nwidth = 0.01\nthickness = 0.001\nyoungs_modulus = 70e9\n\
             density = 2700.0\nelements = 40\nends = [\"{}\", \"{}\"]\n",
            ends[0], ends[1]
        );
        let table = Scene::from_text("strip", &text, &[]).unwrap().table;
        let fem: fem_solver::BeamConfig = table["beam"].clone().try_into().unwrap();
        let fem_beam = fem_solver::Beam::new(&fem).unwrap();
        let f_fem = fem_beam.natural_frequencies_hz(5).unwrap();
        let modal = modal_beam::from_scene_table("test", &table, None).unwrap();
        let f_modal = modal.natural_frequencies_hz(5);
        let h = 0.2 / 40.0;
        let rels: Vec<String> = f_fem
            .iter()
            .zip(&f_modal)
            .map(|(fe, mo)| format!("{:.1e}", (fe - mo) / mo))
            .collect();
        eprintln!("{ends:?}: fem-solver (40 elements) above the closed form by {rels:?}");
        for (n, (fe, mo)) in f_fem.iter().zip(&f_modal).enumerate() {
            let beta_h = modal.modes()[n].beta_l * h / 0.2;
            let bound = 2.0 * beta_h.powi(4) / 1440.0;
            let rel = (fe - mo) / mo;
            assert!(
                rel >= -1e-12 && rel <= bound,
                "{ends:?} mode {}: fem {fe} modal {mo} ({rel:e}, bound {bound:e})",
                n + 1
            );
        }
    }
}
