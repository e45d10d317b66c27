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

/// The same heavy layer under implicit coupling (IQN-ILS, the defaults) runs past the time the
/// staggered schemes are stopped at and stays physical: the midspan within three times the static
/// deflection of the weight it carries (a suddenly applied load reaches twice it), the interface
/// energy error within 1 % of the energy scale. Measured over the whole 0.1 s scene (release,
/// 33 s): 6.0 iterations per step, at most 41, largest |w_mid| 1.95 times the static deflection,
/// energy error 3.2e-8 J, 1.0e-6 of the scale.
#[test]
fn the_heavy_layer_stays_physical_under_implicit_coupling() {
    let out = temp_dir("stability-heavy-implicit");
    run(
        "hard-heavy-layer",
        Mode::Monolithic,
        &out,
        &["duration=0.025", "coupling.scheme=\"implicit\""],
    )
    .expect("the implicit scheme keeps it physical");
    let s = summary(&out);
    assert_eq!(s["stability"]["verdict"], "stable");
    assert_eq!(s["implicit"]["steps_not_converged"], 0, "{}", s["implicit"]);
    let rows = gleb_tests::Series::read(&out);
    let (t, impulse, w) = (
        rows.col("t"),
        rows.col("impulse_to_beam_y"),
        rows.col("beam.w_mid"),
    );
    // The weight carried over the last 5 ms, from the impulse handed to the beam.
    let n = t.len() - 1;
    let k = t.iter().position(|&x| x >= t[n] - 0.005).unwrap();
    let carried = -(impulse[n] - impulse[k]) / (t[n] - t[k]);
    // Clamped-clamped strip under that weight spread over its span: w = F L^3 / (384 E I).
    let (length, width, thickness, youngs): (f64, f64, f64, f64) = (0.15, 0.01, 0.001, 70e9);
    let inertia = width * thickness * thickness * thickness / 12.0;
    let static_w = carried * length.powi(3) / (384.0 * youngs * inertia);
    let largest = w.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
    eprintln!(
        "implicit heavy layer: carries {carried:.3} N, static {static_w:.3e} m, largest |w_mid| \
         {largest:.3e} m, {}",
        s["implicit"]
    );
    assert!(carried > 0.5, "the layer rests on the beam: {carried} N");
    assert!(
        largest < 3.0 * static_w,
        "{largest} against static {static_w}"
    );
    let error = s["energy"]["interface_energy_error_j"].as_f64().unwrap();
    let scale = s["stability"]["worst"]["energy_scale_j"].as_f64().unwrap();
    assert!(error.abs() < 0.01 * scale, "{error} J of a scale {scale} J");
}

/// Implicit coupling with the real solvers: the same bits coupled and monolithic.
#[test]
fn implicit_coupling_is_bit_identical_coupled_and_monolithic() {
    let mut rows = Vec::new();
    for (mode, name) in [(Mode::Monolithic, "mono"), (Mode::Coupled, "coup")] {
        let out = temp_dir(&format!("stability-implicit-{name}"));
        run(
            SMALL,
            mode,
            &out,
            &[
                "duration=0.01",
                "coupling.scheme=\"implicit\"",
                "output.interval=0.0",
            ],
        )
        .expect("stable");
        let s = summary(&out);
        assert!(s["implicit"]["iterations"].as_u64().unwrap() > s["steps"].as_u64().unwrap());
        rows.push(std::fs::read(out.join("timeseries.csv")).expect("rows"));
    }
    assert!(
        rows[0] == rows[1],
        "coupled and monolithic implicit runs differ"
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
