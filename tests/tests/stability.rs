//! The stability guard with the real solvers: an unphysical run stops with exit status 3 and a
//! diagnosis, at the same step and with the same output coupled and monolithic; a physical one
//! is reported stable.

use coordinator::{Mode, RunError, RunOptions, Scene};
use gleb_tests::temp_dir;

const SMALL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/small-layer.toml");

fn run(scene: &str, mode: Mode, out: &std::path::Path, sets: &[&str]) -> Result<(), RunError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scene = Scene::load(scene, &sets).expect("scene");
    let opts = RunOptions {
        mode,
        out: out.to_path_buf(),
        progress: false,
        restart: None,
    };
    coordinator::run(&scene, &opts).map(|_| ())
}

fn summary(out: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
        .expect("JSON")
}

/// The small test layer with the DEM first: its beam's first mode gets 3.2 coupling steps per
/// period and the staggered exchange creates energy, 6 times what the system was given by step
/// 11 (measured with the guard off: 7 times at the end, and 0.15 with the beam first). Both
/// modes stop there, with the same rows and the same diagnosis; with the beam first the same
/// scene is stable.
#[test]
fn an_unphysical_run_stops_identically_coupled_and_monolithic() {
    let set = "coupling.scheme=\"serial-dem-first\"";
    let mut stops = Vec::new();
    for (mode, name) in [(Mode::Monolithic, "mono"), (Mode::Coupled, "coup")] {
        let out = temp_dir(&format!("stability-{name}"));
        let err = run(SMALL, mode, &out, &[set]).expect_err("the guard stops it");
        let RunError::Unstable(v) = err else {
            panic!("{name}: not the guard: {err}")
        };
        assert_eq!(v.metric, "interface-energy", "{v}");
        assert!(v.diagnosis.contains("steps per period"), "{}", v.diagnosis);
        let s = summary(&out);
        assert_eq!(s["stability"]["verdict"], "unstable");
        assert_eq!(s["stability"]["first_violation"]["step"], v.step);
        assert_eq!(s["steps_done"], v.step);
        stops.push((v, std::fs::read(out.join("timeseries.csv")).expect("rows")));
    }
    assert_eq!(stops[0].0, stops[1].0, "the same violation in both modes");
    assert!(stops[0].1 == stops[1].1, "the same rows in both modes");
    let out = temp_dir("stability-beam-first");
    run(SMALL, Mode::Monolithic, &out, &["duration=0.03"]).expect("stable");
    let s = summary(&out);
    assert_eq!(s["stability"]["verdict"], "stable");
    assert!(
        s["stability"]["worst"]["interface_energy_error_over_scale"]
            .as_f64()
            .unwrap()
            < 0.3
    );
}

/// The heavy layer of the hard-case suite, with the paper's scheme (beam first,
/// generalized-alpha rho_inf = 0): stopped within a few milliseconds with the added-mass
/// diagnosis and the mass ratio (about 25), never run to the end.
#[test]
fn the_heavy_layer_is_stopped_with_the_added_mass_diagnosis() {
    let out = temp_dir("stability-heavy");
    let err = run(
        "hard-heavy-layer",
        Mode::Monolithic,
        &out,
        &[
            "coupling.scheme=\"serial-beam-first\"",
            "coupling.beam_scheme=\"generalized-alpha\"",
            "coupling.beam_rho_inf=0.0",
        ],
    )
    .expect_err("the guard stops it");
    let RunError::Unstable(v) = err else {
        panic!("not the guard: {err}")
    };
    assert!(v.t < 0.01, "stopped late: {v}");
    assert!(v.diagnosis.contains("added-mass"), "{}", v.diagnosis);
    assert!(
        v.diagnosis.contains("times its own mass"),
        "{}",
        v.diagnosis
    );
}

/// A guard threshold that is not positive is a bad scene, named.
#[test]
fn bad_guard_thresholds_are_refused_naming_the_field() {
    let err = Scene::load(SMALL, &["guard.max_overlap_ratio=-1".into()]).unwrap_err();
    assert!(err.to_string().contains("guard.max_overlap_ratio"), "{err}");
    let err = Scene::load(SMALL, &["guard.energy_tolerence=1".into()]).unwrap_err();
    assert!(err.to_string().contains("energy_tolerence"), "{err}");
}
