//! The paper's experiments, scaled down to run in CI: a 0.1 m strip with 3 to 6 rows of disks.
//!
//! Full-size runs are `coordinator run gleb-free-vibration`, `gleb-settle` and `gleb-bending`.

use coordinator::Mode;
use gleb_tests::{run_scene, temp_dir};

const SMALL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/gleb-small.toml");

fn run_small(name: &str, sets: &[String]) -> serde_json::Value {
    run_scene(SMALL, Mode::Monolithic, &temp_dir(name), sets, None)["figures"]["scene"].clone()
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("figure `{key}` missing in {v:#}"))
}

fn free_vibration(layers: u32, rolling: f64) -> serde_json::Value {
    // A 0.5 mm strip keeps the loaded frequency (60-90 Hz) as far below the layer's own contact
    // resonances as in the full-size scene. Settle 0.15 s, push up over 50 ms, hold, release at
    // 0.21 s, then 0.14 s (about 10 periods) of free vibration.
    let sets = vec![
        "duration=0.35".to_string(),
        "beam.thickness=0.0005".into(),
        "beam.origin=[0.0, -0.00025]".into(),
        format!("dem.packing.layers={layers}"),
        format!("dem.contact.rolling_friction={rolling}"),
        "beam.loads=[{kind=\"point\", x=0.05, fy=0.1, time={kind=\"table\", points=[[0.15, 0.0], [0.2, 1.0], [0.21, 1.0], [0.21015, 0.0]]}}]".into(),
        "study={kind=\"free-vibration\", settle_time=0.15, release_time=0.21}".into(),
    ];
    run_small(&format!("fv-{layers}-{rolling}"), &sets)
}

#[test]
fn free_vibration_is_that_of_the_mass_loaded_beam() {
    // The paper's finding: in free vibration the layer adds its mass and no stiffness, for any
    // thickness and with or without rolling resistance. Tolerance 5 %: the layer is not a rigid
    // added mass (its contacts are compliant, which lowers the frequency slightly, and the side
    // walls carry a little of it), and 10 periods with 2-3 % damping fix the frequency to about
    // 1 %.
    for layers in [3, 6] {
        for rolling in [0.0, 0.1] {
            let f = free_vibration(layers, rolling);
            let measured = num(&f, "first_frequency_hz");
            let loaded = num(&f, "mass_loaded_frequency_hz");
            let bare = num(&f, "bare_beam_frequency_hz");
            eprintln!(
                "layers {layers}, rolling {rolling}: f1 = {measured:.2} Hz, mass-loaded \
                 {loaded:.2} Hz (ratio {:.4}), bare {bare:.2} Hz, damping ratio {:.4}",
                measured / loaded,
                num(&f, "damping_ratio")
            );
            assert!(
                (measured / loaded - 1.0).abs() < 0.05,
                "layers {layers}, rolling {rolling}: {measured} Hz against {loaded} Hz"
            );
            // And clearly not the bare beam: the layer's mass matters.
            assert!(measured < 0.8 * bare);
        }
    }
}

#[test]
fn settled_deflection_is_the_uniformly_loaded_beam_less_the_wall_load() {
    let f = run_small(
        "settle",
        &[
            "duration=0.2".into(),
            "study={kind=\"settle\", settle_time=0.2}".into(),
        ],
    );
    let ratio = num(&f, "deflection_ratio");
    let walls = num(&f, "wall_load_fraction");
    let beam = num(&f, "beam_load_fraction");
    eprintln!(
        "settled: w = {:.4e} m, uniform-load {:.4e} m, corrected {:.4e} m, ratio {ratio:.4}, \
         walls carry {walls:.4}, the beam {beam:.4}",
        num(&f, "static_deflection_m"),
        num(&f, "uniform_load_deflection_m"),
        num(&f, "corrected_uniform_deflection_m")
    );
    // The weight is shared by the beam and the walls: the two shares add up to the weight
    // within the residual oscillation of the settling (2 %).
    assert!(
        (walls + beam - 1.0).abs() < 0.02,
        "walls {walls} + beam {beam}"
    );
    // A random layer does not load the beam exactly uniformly (the columns over the clamped
    // ends weigh on the stiff parts): 10 %.
    assert!((ratio - 1.0).abs() < 0.10, "deflection ratio {ratio}");
}

#[test]
fn bending_stiffness_is_measured_against_the_bare_beam_over_seeds() {
    // Quasi-static push-up (20 ms ramp up and down after settling, over 5 periods of the loaded
    // strip each) for three packings. The paper found a bending resistance from the reversal of
    // the force-chain arches; the sign and size are measured, not assumed.
    let mut ratios = Vec::new();
    for seed in [1, 2, 3] {
        let f = run_small(
            &format!("bend-{seed}"),
            &[
                "duration=0.24".into(),
                format!("dem.packing.seed={seed}"),
                "beam.loads=[{kind=\"point\", x=0.05, fy=0.5, time={kind=\"table\", points=[[0.1, 0.0], [0.17, 1.0], [0.24, 0.0]]}}]".into(),
                "study={kind=\"bending\", settle_time=0.1}".into(),
            ],
        );
        let bare = num(&f, "bare_beam_stiffness_n_per_m");
        // The bare clamped-clamped strip under a midspan load: 192 EI / L^3 (Hermite elements
        // are exact at the nodes for point loads, so only round-off remains).
        let ei = 70e9 * 0.01 * 1e-9 / 12.0;
        assert!(
            (bare / (192.0 * ei / 1e-3) - 1.0).abs() < 1e-9,
            "bare {bare}"
        );
        let k = num(&f, "bending_stiffness_n_per_m");
        assert!(k.is_finite() && k > 0.0, "stiffness {k}");
        ratios.push(k / bare);
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    let spread = ratios.iter().map(|r| (r - mean).abs()).fold(0.0, f64::max);
    eprintln!(
        "bending stiffness / bare beam over seeds 1-3: {ratios:.4?}, mean {mean:.4}, spread {spread:.4}"
    );
}
