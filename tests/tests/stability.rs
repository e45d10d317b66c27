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

/// The impact of the hard-case suite: a 5 mm steel disk at 3 m/s, a contact lasting about one
/// coupling step; the exchange hands the strip far more work than the disk had (0.25 J from
/// 0.028 J, measured with the guard off). Both modes stop at the same step, with the same rows
/// and the same diagnosis.
#[test]
fn an_unphysical_run_stops_identically_coupled_and_monolithic() {
    let mut stops = Vec::new();
    for (mode, name) in [(Mode::Monolithic, "mono"), (Mode::Coupled, "coup")] {
        let out = temp_dir(&format!("stability-{name}"));
        let err = run("hard-impact", mode, &out, &[]).expect_err("the guard stops it");
        let RunError::Unstable(v) = err else {
            panic!("{name}: not the guard: {err}")
        };
        assert_eq!(v.metric, "interface-energy", "{v}");
        let s = summary(&out);
        assert_eq!(s["stability"]["verdict"], "unstable");
        assert_eq!(s["stability"]["first_violation"]["step"], v.step);
        assert_eq!(s["steps_done"], v.step);
        stops.push((v, std::fs::read(out.join("timeseries.csv")).expect("rows")));
    }
    assert_eq!(stops[0].0, stops[1].0, "the same violation in both modes");
    assert!(stops[0].1 == stops[1].1, "the same rows in both modes");
}

/// The small test layer is stable with every scheme against its potential-energy scale (worst
/// interface energy error 0.05 of it with the DEM first), and says so.
#[test]
fn a_physical_run_is_reported_stable() {
    for scheme in ["serial-beam-first", "serial-dem-first"] {
        let out = temp_dir(&format!("stability-small-{scheme}"));
        let set = format!("coupling.scheme=\"{scheme}\"");
        run(SMALL, Mode::Monolithic, &out, &["duration=0.03", &set]).expect("stable");
        let s = summary(&out);
        assert_eq!(s["stability"]["verdict"], "stable", "{scheme}");
        let worst = s["stability"]["worst"]["interface_energy_error_over_scale"]
            .as_f64()
            .unwrap();
        assert!(worst < 0.3, "{scheme}: {worst}");
    }
}

/// The heavy layer of the hard-case suite, with the paper's scheme (beam first,
/// generalized-alpha rho_inf = 0): stopped early with the added-mass diagnosis and the mass
/// ratio (about 50), never run to the end.
#[test]
fn the_heavy_layer_is_stopped_with_the_added_mass_diagnosis() {
    let out = temp_dir("stability-heavy");
    let err = run(
        "hard-heavy-layer",
        Mode::Monolithic,
        &out,
        &[
            "coupling.scheme=\"serial-beam-first\"",
            "beam.scheme=\"generalized-alpha\"",
            "beam.rho_inf=0.0",
        ],
    )
    .expect_err("the guard stops it");
    let RunError::Unstable(v) = err else {
        panic!("not the guard: {err}")
    };
    // Measured: stopped at 12.6 ms of 100, the interface error then 2.4 times the layer's
    // potential-energy scale and growing.
    assert!(v.t < 0.03, "stopped late: {v}");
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
