//! The forced-vibration study against closed forms: the bare strip's resonance curve against the
//! damped clamped-clamped beam's, and (ignored, long) the layer-loaded strip's resonance against
//! the mass-loaded beam.

use coordinator::Mode;
use gleb_tests::{run_scene, temp_dir};

const BARE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/bare-beam-forced.toml");

/// The symmetric modes (1, 3, 5; the antisymmetric ones have a node at midspan) of a
/// clamped-clamped beam (length `l`, mass per length `mu`, `ei`): `(phi_n(L/2)^2 / m_n, w_n)`.
fn midspan_modes(l: f64, mu: f64, ei: f64) -> Vec<(f64, f64)> {
    [4.730_040_745_f64, 10.995_607_838, 17.278_759_657]
        .iter()
        .map(|&bl| {
            let s = (bl.cosh() - bl.cos()) / (bl.sinh() - bl.sin());
            let phi =
                |z: f64| (bl * z).cosh() - (bl * z).cos() - s * ((bl * z).sinh() - (bl * z).sin());
            // Modal mass by Simpson's rule on 2000 intervals (a smooth shape; error < 1e-10).
            let n = 2000;
            let sum: f64 = (0..=n)
                .map(|k| {
                    let c = if k == 0 || k == n {
                        1.0
                    } else if k % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    c * phi(k as f64 / n as f64).powi(2)
                })
                .sum();
            let modal_mass = mu * l * sum / (3.0 * n as f64);
            (
                phi(0.5).powi(2) / modal_mass,
                (bl / l).powi(2) * (ei / mu).sqrt(),
            )
        })
        .collect()
}

/// The midspan displacement amplitude under a harmonic midspan force of amplitude `f` at `hz`,
/// Rayleigh damping `alpha`: `f |sum_n g_n / (w_n^2 - w^2 + i alpha w)|`.
fn closed_form(modes: &[(f64, f64)], alpha: f64, f: f64, hz: f64) -> f64 {
    let w = std::f64::consts::TAU * hz;
    let (mut re, mut im) = (0.0, 0.0);
    for &(g, wn) in modes {
        let (a, b) = (wn * wn - w * w, alpha * w);
        let d = g / (a * a + b * b);
        re += d * a;
        im -= d * b;
    }
    f * re.hypot(im)
}

/// The bare strip (the gleb scenes' aluminium strip, clamped, Rayleigh damping giving zeta_1 =
/// 0.05, the layer one disk out of reach): the stepped-sine study's resonance and peak against
/// the closed form's maximum. Tolerances: 0.3 % on the frequency (generalized-alpha with rho_inf
/// = 0 lengthens the period by about (omega dt)^2 / 2: 0.08 % at the test's 5e-5 s step, 0.75 %
/// at the scenes' 1.5e-4 s; the single-mode fit through 3 Hz steps adds less than 0.05 %), 1 % on
/// the peak (the integrator's numerical damping and the modes above the first, which the fit
/// folds into the first). Measured: -0.11 % and -0.06 %.
#[test]
fn the_bare_beams_resonance_is_the_damped_beams_closed_form() {
    check_bare_resonance("forced-bare", &[]);
}

/// The same drive on modal-beam (20 closed-form modes, each stepped by generalized-alpha with
/// rho_inf = 0 as the scene's `scheme` says, Rayleigh damping exact per mode): the modal force
/// of each mode is the mode shape at the load point times the stepped-sine load. Same closed
/// form, same tolerances and for the same reasons (the per-mode generalized-alpha has
/// fem-solver's period error).
#[test]
fn the_modal_beams_bare_resonance_is_the_damped_beams_closed_form() {
    let fig = check_bare_resonance("forced-bare-modal", &["beam.solver=\"modal-beam\""]);
    // The prediction is modal-beam's own (its closed-form modes), said so, as in the free
    // vibration study; the clamped-clamped strip's first frequency is 22.3733 / (2 pi L^2)
    // sqrt(EI / mu) = 130.85 Hz.
    let reference = fig["mass_loaded_reference"].as_str().unwrap_or_default();
    assert!(reference.contains("modal-beam"), "{reference:?}");
    let bare = fig["bare_beam_frequency_hz"].as_f64().unwrap();
    let (l, ei, mu): (f64, f64, f64) = (0.2, 70e9 * 0.01 * 1e-9 / 12.0, 2700.0 * 0.01 * 0.001);
    let exact = 4.730_040_745_f64.powi(2) / (std::f64::consts::TAU * l * l) * (ei / mu).sqrt();
    assert!(
        (bare / exact - 1.0).abs() < 1e-6,
        "{bare} Hz against {exact} Hz"
    );
    assert!(fig["mass_loaded_frequency_hz"].as_f64().unwrap() < bare);
}

/// Both beams read the stepped sine of one `[[beam.loads]]` table as the same function of time,
/// to the bit (the crates share no code), including across steps and sweeps and outside them.
#[test]
fn both_beams_read_the_stepped_sine_alike() {
    let (start, dwell) = (0.3, 0.13);
    let (freqs, amps) = ([36.0, 41.5, 44.0, 52.0], [0.002, 0.01, 0.03]);
    for k in 0..20_000 {
        let t = 0.25 + k as f64 * 1.7e-4;
        let fem = fem_solver::config::stepped_sine_state(start, dwell, &freqs, &amps, t);
        let modal = modal_beam::loads::stepped_sine_state(start, dwell, &freqs, &amps, t);
        assert_eq!(
            fem.map(|(k, a, f, p)| (k, a.to_bits(), f.to_bits(), p.to_bits())),
            modal.map(|(k, a, f, p)| (k, a.to_bits(), f.to_bits(), p.to_bits())),
            "t = {t}"
        );
    }
}

/// Run the bare strip's stepped sine (`sets` on top, output in `temp_dir(name)`) and hold its
/// resonance, peak, every step and the fitted damping to the closed form; returns the study's
/// figures.
fn check_bare_resonance(name: &str, sets: &[&str]) -> serde_json::Value {
    let s = run_scene(BARE, Mode::Monolithic, &temp_dir(name), sets, None);
    let fig = &s["figures"]["scene"];
    let sweep = &fig["sweeps"][0];
    let measured_f = sweep["resonance_frequency_hz"]
        .as_f64()
        .expect("a resonance");
    let measured_a = sweep["peak_amplitude_m"].as_f64().expect("a peak");
    let (l, b, h, e, rho, alpha, force) = (0.2, 0.01, 0.001, 70e9, 2700.0, 82.2, 0.01);
    let modes = midspan_modes(l, rho * b * h, e * b * h * h * h / 12.0);
    let (mut best_f, mut best_a) = (0.0, 0.0);
    for k in 0..=40_000 {
        let hz = 120.0 + 20.0 * k as f64 / 40_000.0;
        let a = closed_form(&modes, alpha, force, hz);
        if a > best_a {
            (best_f, best_a) = (hz, a);
        }
    }
    let (ef, ea) = (measured_f / best_f - 1.0, measured_a / best_a - 1.0);
    eprintln!("{name}: resonance {ef:+.2e}, peak {ea:+.2e} against the closed form");
    assert!(
        ef.abs() < 3e-3,
        "resonance {measured_f} Hz against the closed form's {best_f} Hz ({ef:.2e})"
    );
    assert!(
        ea.abs() < 1e-2,
        "peak {measured_a} m against the closed form's {best_a} m ({ea:.2e})"
    );
    // Each step's amplitude on the closed-form curve too, within 1.5 % (the steps off the peak
    // carry more of the transient: the dwell is 6 decay times).
    let csv =
        std::fs::read_to_string(temp_dir_path(name).join("resonance.csv")).expect("resonance.csv");
    for line in csv.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        let exact = closed_form(&modes, alpha, force, v[2]);
        assert!(
            (v[3] / exact - 1.0).abs() < 1.5e-2,
            "{} Hz: {} m against {exact} m",
            v[2],
            v[3]
        );
    }
    // The fitted damping ratio is the prescribed one.
    let zeta = sweep["damping_ratio"].as_f64().unwrap();
    assert!((zeta / 0.05 - 1.0).abs() < 0.02, "damping ratio {zeta}");
    fig.clone()
}

/// The folder `temp_dir(name)` made, without emptying it again.
fn temp_dir_path(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("gleb-it-{}-{name}", std::process::id()))
}

/// The layer-loaded strip at the smallest drive (2 mN, peak acceleration about 0.2 g, so the
/// layer stays in contact): the resonance within 5 % of the mass-loaded beam's first frequency.
/// About a minute of CPU (`cargo test --release -p gleb-tests --test forced_vibration --
/// --ignored`): too slow for CI.
#[test]
#[ignore]
fn the_layer_loaded_resonance_is_the_mass_loaded_beams() {
    let sets = [
        "duration=8.8",
        "beam.loads=[{kind=\"point\", x=0.1, fy=0.002, time={kind=\"stepped-sine\", start=0.3, dwell=0.5, frequencies=[36.0, 37.0, 38.0, 39.0, 40.0, 41.0, 42.0, 43.0, 44.0, 45.0, 46.0, 47.0, 48.0, 49.0, 50.0, 51.0, 52.0]}}]",
    ];
    let s = run_scene(
        "gleb-forced-vibration",
        Mode::Monolithic,
        &temp_dir("forced-layer"),
        &sets,
        None,
    );
    let fig = &s["figures"]["scene"];
    let ratio = fig["sweeps"][0]["resonance_ratio"]
        .as_f64()
        .unwrap_or_else(|| panic!("no resonance: {fig:#}"));
    assert!(
        (ratio - 1.0).abs() < 0.05,
        "resonance / mass-loaded = {ratio}"
    );
}
