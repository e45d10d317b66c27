//! The mass-loaded frequency that `check` prints and the free-vibration study reports, on every
//! mesh of the gleb scenes' beam: the closed form of the strip with the layer's mass spread on
//! it, within the Hermite elements' error.

use coordinator::registry::first_frequency;
use coordinator::{Scene, check};
use fem_solver::config::Support;
use std::f64::consts::PI;

/// beta_1 L of the first bending mode for the scene's ends.
fn first_root(ends: [Support; 2]) -> f64 {
    use Support::{Clamped as C, Free as F, Pinned as P};
    match ends {
        [C, C] | [F, F] => 4.730_040_745,
        [P, P] => PI,
        [C, P] | [P, C] => 3.926_602_312,
        [C, F] | [F, C] => 1.875_104_069,
        other => panic!("no closed form here for {other:?}"),
    }
}

/// Every element count from 10 to 120, each gleb scene, a layer mass from zero to five times the
/// beam's: the frequency is within (beta h)^4 / 720 (twice the asymptotic error of cubic
/// Hermite elements) plus 1e-7 above the closed form, never below it by more than 1e-7.
#[test]
fn the_prediction_is_the_closed_form_on_every_mesh() {
    for name in ["gleb-free-vibration", "gleb-settle", "gleb-bending"] {
        let scene = Scene::load(name, &[]).expect("scene");
        let (beam, _) = fem_solver::coupled_scene::beam_tables(&scene.source, &scene.table)
            .expect("a fem-solver beam");
        let mu = beam.density * beam.width * beam.thickness + beam.added_mass_per_length;
        let ei = beam.youngs_modulus * beam.width * beam.thickness.powi(3) / 12.0;
        let bl = first_root(beam.ends);
        for n in 10..=120 {
            let mut b = beam.clone();
            b.elements = n;
            for ratio in [0.0, 1.0, 5.0] {
                let added = ratio * mu;
                let f = first_frequency(&b, added).expect("frequency");
                let exact = bl * bl / (2.0 * PI * b.length.powi(2)) * (ei / (mu + added)).sqrt();
                let e = f / exact - 1.0;
                let bound = (bl / n as f64).powi(4) / 720.0 + 1e-7;
                assert!(
                    e > -1e-7 && e <= bound,
                    "{name}, {n} elements, added {added} kg/m: {f} Hz vs {exact} Hz ({e:.2e})"
                );
            }
        }
    }
}

/// `check` prints that prediction, on the meshes where the old solver failed (46, 48, 100).
#[test]
fn check_prints_the_study_prediction() {
    for n in [46, 48, 100] {
        let set = vec![format!("beam.elements={n}")];
        let scene = Scene::load("gleb-free-vibration", &set).expect("scene");
        let text = check::report(&scene).expect("valid scene");
        let line = text
            .lines()
            .find(|l| l.starts_with("mass-loaded beam"))
            .unwrap_or_else(|| panic!("no mass-loaded line:\n{text}"));
        let printed: f64 = line
            .split("first frequency ")
            .nth(1)
            .and_then(|r| r.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no frequency in {line}"));
        let per_length: f64 = line
            .split('(')
            .nth(1)
            .and_then(|r| r.split_whitespace().nth(2))
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no layer mass in {line}"));
        let (beam, _) =
            fem_solver::coupled_scene::beam_tables(&scene.source, &scene.table).expect("beam");
        let f = first_frequency(&beam, per_length).expect("frequency");
        // check prints three decimals of a mass per length printed to five digits.
        assert!((printed - f).abs() < 2e-3 + 1e-4 * f, "{n}: {line} vs {f}");
    }
}

/// The free-vibration study's prediction is the beam's own when its solver can compute one
/// (modal-beam's closed form, fem-solver's modal analysis), and says which it used; a beam that
/// cannot (the dummy plate, an outside executable) gets fem-solver's of the strip, saying so.
#[test]
fn the_study_uses_the_beam_s_own_mass_loaded_frequency_and_says_which() {
    use coordinator::registry::{self, Role};
    let layer_mass = 0.05;
    for (solver, own) in [
        ("fem-solver", true),
        ("modal-beam", true),
        ("dummy-beam", false),
    ] {
        let set = vec![format!("beam.solver=\"{solver}\"")];
        let scene = Scene::load("gleb-free-vibration", &set).expect("scene");
        // A finished run's folder: the layer's figures and a ringing midspan after the release.
        let dir =
            std::env::temp_dir().join(format!("gleb-mass-loaded-{}-{solver}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("summary.json"), "{}").unwrap();
        std::fs::write(
            dir.join("dem.json"),
            format!("{{\"total_mass\": {layer_mass}}}"),
        )
        .unwrap();
        let mut csv = String::from("t,beam.w_mid\n");
        for k in 0..1000 {
            let t = k as f64 * 7.5e-4;
            let w = if t < 0.45 {
                -1e-5
            } else {
                -1e-5 + 1e-5 * (-(t - 0.45) * 2.0).exp() * (2.0 * PI * 60.0 * (t - 0.45)).cos()
            };
            csv.push_str(&format!("{t},{w}\n"));
        }
        std::fs::write(dir.join("timeseries.csv"), csv).unwrap();
        let summary = coordinator::post::finish(&scene, &dir).expect("post processing");
        let f = &summary["figures"]["scene"];
        let loaded = f["mass_loaded_frequency_hz"]
            .as_f64()
            .expect("a prediction");
        let reference = f["mass_loaded_reference"].as_str().expect("its reference");
        let length = 0.2;
        if own {
            let hz = registry::entry(Role::Beam, &scene)
                .and_then(|e| e.mass_loaded_hz)
                .expect("it computes its own");
            assert_eq!(loaded, hz(&scene, layer_mass / length).unwrap(), "{solver}");
            assert_eq!(reference, format!("{solver}'s own model of [beam]"));
        } else {
            let (beam, _) = fem_solver::coupled_scene::beam_tables(&scene.source, &scene.table)
                .expect("the strip");
            assert_eq!(loaded, first_frequency(&beam, layer_mass / length).unwrap());
            assert!(
                reference.starts_with("fem-solver's modal analysis"),
                "{reference}"
            );
            assert!(reference.contains("cannot compute its own"), "{reference}");
        }
        println!("{solver}: {loaded} Hz ({reference})");
    }
}

/// A run whose output interval is not a multiple of its coupling step ends with a row off the
/// output grid; the free-vibration study fits the samples on the grid and reports the fitted
/// frequency and damping, not a fallback (once, the fit failed on that last row and the figure
/// silently became the coarse spectral peak).
#[test]
fn the_free_vibration_fit_survives_a_last_row_off_the_output_grid() {
    let scene = Scene::load("gleb-free-vibration", &[]).expect("scene");
    let dir = std::env::temp_dir().join(format!("gleb-off-grid-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("summary.json"), "{}").unwrap();
    std::fs::write(dir.join("dem.json"), "{\"total_mass\": 0.04}").unwrap();
    let (f0, zeta): (f64, f64) = (44.0, 0.01);
    let wave = |t: f64| {
        if t < 0.45 {
            -1e-4
        } else {
            let tau = t - 0.45;
            let wd = 2.0 * PI * f0 * (1.0 - zeta * zeta).sqrt();
            -1e-4 + 5e-5 * (-zeta * 2.0 * PI * f0 * tau).exp() * (wd * tau).cos()
        }
    };
    let mut csv = String::from("t,beam.w_mid\n");
    // Rows every 9e-4 s (every third step of 3e-4 s), then the run's end 3e-4 s later.
    for k in 0..833 {
        let t = k as f64 * 9e-4;
        csv.push_str(&format!("{t},{}\n", wave(t)));
    }
    csv.push_str(&format!("0.75,{}\n", wave(0.75)));
    std::fs::write(dir.join("timeseries.csv"), csv).unwrap();
    let summary = coordinator::post::finish(&scene, &dir).expect("post processing");
    let f = &summary["figures"]["scene"];
    assert!(f["fit_error"].is_null(), "{f}");
    let hz = f["first_frequency_hz"].as_f64().unwrap();
    let z = f["damping_ratio"].as_f64().unwrap();
    assert!((hz / f0 - 1.0).abs() < 1e-4, "{hz} Hz");
    assert!((z / zeta - 1.0).abs() < 1e-2, "damping {z}");
}
