//! The participant contract: scene keys, the surface at rest, save/restore bit-identical,
//! discards that leave the state unchanged, and refusals that name the problem.

mod common;

use common::*;
use interface::scene::SceneErrorKind;
use interface::{Field, Participant, StepOutcome};
use modal_beam::End;

fn field_error(text: &str) -> (String, String) {
    let table: toml::Table = text.parse().unwrap();
    match modal_beam::from_scene_table("test", &table, None) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => match e.kind {
            SceneErrorKind::Field(f) => (f.field, f.reason),
            other => panic!("not a field error: {other:?}"),
        },
    }
}

#[test]
fn unknown_and_impossible_keys_are_refused_by_name() {
    let ends = [End::Clamped, End::Clamped];
    for (extra, field) in [
        ("colour = \"red\"", "beam.colour"),
        ("prescribed = []", "beam.prescribed"),
        ("modes = 0", "beam.modes"),
        ("samples_per_element = 0", "beam.samples_per_element"),
        ("probes = [0.7]", "beam.probes[0]"),
        ("damping_ratio = -0.1", "beam.damping_ratio"),
        ("rho_inf = 2.0", "beam.rho_inf"),
        ("scheme = \"leapfrog\"", "beam.scheme"),
        (
            "[[beam.loads]]\nkind = \"point\"\nx = 0.1\nfx = 1.0",
            "beam.loads[0].fx",
        ),
        (
            "[[beam.loads]]\nkind = \"point\"\nx = 0.9\nfy = 1.0",
            "beam.loads[0].x",
        ),
    ] {
        // `modes` is in the base scene: replace it rather than repeat it.
        let text = if extra.starts_with("modes") {
            scene(ends, 5, "").replace("modes = 5", extra)
        } else {
            scene(ends, 5, extra)
        };
        let (got, reason) = field_error(&text);
        assert_eq!(got, field, "{extra}: {reason}");
        assert!(!reason.is_empty());
    }
    let (f, _) = field_error(&scene(ends, 5, "").replace(
        "ends = [\"clamped\", \"clamped\"]",
        "ends = [\"clamped\", \"glued\"]",
    ));
    assert!(f.starts_with("beam.ends"), "{f}");
}

#[test]
fn fem_solver_numerics_are_followed_or_said_to_be_ignored() {
    use modal_beam::config::Integration;
    let b = beam(
        [End::Clamped, End::Clamped],
        5,
        "scheme = \"generalized-alpha\"\nrho_inf = 0.0\nmass = \"lumped\"\nsamples_per_element = 4\nprobes = [0.1]",
    );
    // fem-solver's time scheme is followed, mode by mode; its mass matrix does not apply.
    let ignored: Vec<&str> = b.config().ignored_keys().iter().map(|(k, _)| *k).collect();
    assert_eq!(ignored, ["mass"]);
    assert_eq!(
        b.config().integration,
        Integration::GeneralizedAlpha { rho_inf: 0.0 }
    );
    let newmark = beam([End::Clamped, End::Clamped], 5, "scheme = \"newmark\"");
    assert_eq!(
        newmark.config().integration,
        Integration::GeneralizedAlpha { rho_inf: 1.0 }
    );
    // The modal beam's own integration wins, and then the scheme is ignored.
    let own = beam(
        [End::Clamped, End::Clamped],
        5,
        "scheme = \"generalized-alpha\"\nrho_inf = 0.0\nintegration = { kind = \"exact\" }",
    );
    assert_eq!(own.config().integration, Integration::Exact);
    let ignored: Vec<&str> = own
        .config()
        .ignored_keys()
        .iter()
        .map(|(k, _)| *k)
        .collect();
    assert_eq!(ignored, ["scheme", "rho_inf"]);
    assert_eq!(b.vertex_count(), 20 * 4 + 1);
    let d = b.declare();
    assert_eq!(
        d.observables,
        [
            "kinetic_energy",
            "elastic_energy",
            "interface_work",
            "external_work",
            "damping_dissipation",
            "w_mid",
            "w_at_0.1"
        ]
    );
}

#[test]
fn surface_at_rest_is_the_top_of_the_undeformed_strip() {
    let mut b = beam(
        [End::Pinned, End::Free],
        6,
        "origin = [0.1, -0.0015]\nsamples_per_element = 3",
    );
    let n = b.vertex_count();
    assert_eq!(n, 61);
    b.initialize(n).unwrap();
    assert!(b.initialize(n + 1).is_err());
    let mut x = vec![[0.0; 2]; n];
    b.write(Field::Position, &mut x).unwrap();
    for (i, p) in x.iter().enumerate() {
        let want = [0.1 + LENGTH * i as f64 / 60.0, -0.0015 + 0.5 * THICKNESS];
        assert!(
            (p[0] - want[0]).abs() < 1e-15 && (p[1] - want[1]).abs() < 1e-15,
            "{i}: {p:?}"
        );
    }
    assert_eq!(x[n - 1][0], 0.1 + LENGTH);
}

#[test]
fn a_downward_force_moves_the_surface_down_with_consistent_velocities() {
    let mut b = beam([End::Clamped, End::Clamped], 8, "");
    let n = b.vertex_count();
    b.initialize(n).unwrap();
    b.read(Field::Force, &vec![[0.0, -0.2]; n]).unwrap();
    let dt = 1e-5;
    let mut x0 = vec![[0.0; 2]; n];
    b.write(Field::Position, &mut x0).unwrap();
    b.do_step(0.0, dt).unwrap();
    let (mut x1, mut v1) = (vec![[0.0; 2]; n], vec![[0.0; 2]; n]);
    b.write(Field::Position, &mut x1).unwrap();
    b.write(Field::Velocity, &mut v1).unwrap();
    let mid = n / 2;
    assert!(x1[mid][1] < x0[mid][1]);
    // From rest under a held force, x1 - x0 = v1 dt / 2 to O((omega dt)^2).
    let rel =
        ((x1[mid][1] - x0[mid][1]) - 0.5 * dt * v1[mid][1]).abs() / (0.5 * dt * v1[mid][1]).abs();
    assert!(rel < 1e-2, "{rel}");
}

#[test]
fn save_and_restore_continue_bit_identically() {
    for ends in [[End::Clamped, End::Free], [End::Free, End::Free]] {
        let mut a = beam(
            ends,
            12,
            "damping_ratio = 0.01\n[[beam.loads]]\nkind = \"point\"\nx = 0.3\nfy = 1.0\ntime = { kind = \"sine\", frequency = 40.0 }",
        );
        let n = a.vertex_count();
        a.initialize(n).unwrap();
        let f: Vec<[f64; 2]> = (0..n).map(|i| [0.001 * i as f64, -0.1]).collect();
        a.read(Field::Force, &f).unwrap();
        for k in 0..30 {
            a.do_step(k as f64 * 1e-4, 1e-4).unwrap();
        }
        let saved = a.save_state();
        let mut b = beam(
            ends,
            12,
            "damping_ratio = 0.01\n[[beam.loads]]\nkind = \"point\"\nx = 0.3\nfy = 1.0\ntime = { kind = \"sine\", frequency = 40.0 }",
        );
        b.initialize(n).unwrap();
        b.restore_state(&saved).unwrap();
        let run = |p: &mut modal_beam::ModalBeam| -> Vec<u64> {
            let mut bits = Vec::new();
            for k in 30..60 {
                p.do_step(k as f64 * 1e-4, 1e-4).unwrap();
                let mut x = vec![[0.0; 2]; n];
                p.write(Field::Position, &mut x).unwrap();
                let mut obs = vec![0.0; p.declare().observables.len()];
                p.observe(&mut obs);
                bits.extend(x.iter().flat_map(|v| [v[0].to_bits(), v[1].to_bits()]));
                bits.extend(obs.iter().map(|v| v.to_bits()));
            }
            bits
        };
        assert_eq!(run(&mut a), run(&mut b), "{ends:?}");
        // A state of another set-up is refused.
        let mut other = beam(ends, 7, "");
        assert!(other.restore_state(&saved).is_err());
        assert!(other.restore_state(b"not a snapshot").is_err());
    }
}

#[test]
fn impossible_steps_are_discarded_without_damage() {
    let mut b = beam([End::Clamped, End::Pinned], 6, "");
    let n = b.vertex_count();
    b.initialize(n).unwrap();
    b.read(Field::Force, &vec![[0.0, -1.0]; n]).unwrap();
    b.do_step(0.0, 1e-4).unwrap();
    let before = b.save_state();
    for dt in [0.0, -1e-4, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(b.do_step(1e-4, dt), Ok(StepOutcome::Discard(_))),
            "{dt}"
        );
        assert_eq!(b.save_state(), before);
    }
    // Out of step and non-finite inputs are errors, also without damage.
    assert!(b.do_step(5e-4, 1e-4).is_err());
    assert!(b.read(Field::Force, &vec![[f64::NAN, 0.0]; n]).is_err());
    assert!(b.read(Field::Position, &vec![[0.0, 0.0]; n]).is_err());
    assert_eq!(b.save_state(), before);
}

#[test]
fn frames_and_figures_are_written() {
    let dir = std::env::temp_dir().join(format!("modal-beam-test-{}", std::process::id()));
    let table: toml::Table = scene([End::Clamped, End::Clamped], 5, "mass = \"lumped\"")
        .parse()
        .unwrap();
    let mut b = modal_beam::from_scene_table("test", &table, Some(dir.clone())).unwrap();
    b.initialize(b.vertex_count()).unwrap();
    b.do_step(0.0, 1e-4).unwrap();
    b.write_frame(3).unwrap();
    b.terminate().unwrap();
    let csv = std::fs::read_to_string(dir.join("frames/beam_000003.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + b.vertex_count());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("modal-beam.json")).unwrap())
            .unwrap();
    assert_eq!(json["modes"], 5);
    assert!(json["ignored_keys"]["beam.mass"].is_string());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_step_the_closed_forms_cannot_take_is_an_error_naming_the_damping() {
    // Free-free: the rigid modes get c = alpha; alpha dt = 2 with omega = 0 is the refused case.
    let mut b = beam([End::Free, End::Free], 4, "damping = { alpha = 2e4 }");
    b.initialize(b.vertex_count()).unwrap();
    let before = b.save_state();
    let e = b.do_step(0.0, 1e-4).unwrap_err();
    assert!(
        e.message.contains("mode 1") && e.message.contains("beam.damping"),
        "{e}"
    );
    assert_eq!(b.save_state(), before);
    // A step short enough is taken.
    assert_eq!(b.do_step(0.0, 1e-5).unwrap(), StepOutcome::Ok);
}

fn random_forces(beam: &mut modal_beam::ModalBeam, steps: usize) {
    let n = beam.vertex_count();
    let mut seed = 99_u64;
    let mut rand = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for k in 0..steps {
        if k % 5 == 0 {
            let f: Vec<[f64; 2]> = (0..n).map(|_| [0.05 * rand(), rand()]).collect();
            beam.read(Field::Force, &f).unwrap();
        }
        let t = beam.time();
        beam.do_step(t, 1e-4).unwrap();
    }
}

#[test]
fn generalized_alpha_at_rho_one_closes_the_balance_and_below_dissipates() {
    // rho_inf = 1 is the trapezoidal rule: K + E + D = W to round-off, damped or not; rho_inf = 0
    // loses energy to the scheme (the residual is negative).
    let loads = "[[beam.loads]]\nkind = \"point\"\nx = 0.2\nfy = 1.0\ntime = { kind = \"sine\", frequency = 50.0 }";
    for ends in [[End::Clamped, End::Clamped], [End::Free, End::Free]] {
        for extra in ["", "damping_ratio = 0.03"] {
            let mut b = beam(
                ends,
                20,
                &format!(
                    "integration = {{ kind = \"generalized-alpha\", rho_inf = 1.0 }}\n{extra}\n{loads}"
                ),
            );
            b.initialize(b.vertex_count()).unwrap();
            random_forces(&mut b, 300);
            let scale = b.kinetic_energy() + b.elastic_energy();
            assert!(
                b.energy_balance_residual().abs() < 1e-11 * scale,
                "{ends:?} {extra}: {}",
                b.energy_balance_residual()
            );

            let mut d = beam(
                ends,
                20,
                &format!(
                    "integration = {{ kind = \"generalized-alpha\", rho_inf = 0.0 }}\n{extra}\n{loads}"
                ),
            );
            d.initialize(d.vertex_count()).unwrap();
            random_forces(&mut d, 300);
            let lost = -d.energy_balance_residual();
            assert!(
                lost > 1e-6 * scale,
                "{ends:?} {extra}: rho_inf = 0 lost {lost}"
            );
        }
    }
}

#[test]
fn generalized_alpha_restores_bit_identically_and_refuses_bad_values() {
    let extra = "integration = { kind = \"generalized-alpha\", rho_inf = 0.0 }";
    let mut a = beam([End::Clamped, End::Free], 8, extra);
    a.initialize(a.vertex_count()).unwrap();
    random_forces(&mut a, 20);
    let saved = a.save_state();
    let mut b = beam([End::Clamped, End::Free], 8, extra);
    b.restore_state(&saved).unwrap();
    random_forces(&mut a, 20);
    random_forces(&mut b, 20);
    assert_eq!(a.save_state(), b.save_state());

    let ends = [End::Clamped, End::Clamped];
    let (f, _) = field_error(&scene(
        ends,
        5,
        "integration = { kind = \"generalized-alpha\", rho_inf = 1.5 }",
    ));
    assert_eq!(f, "beam.integration.rho_inf");
    let (f, _) = field_error(&scene(ends, 5, "integration = { kind = \"leapfrog\" }"));
    assert!(f.starts_with("beam.integration"), "{f}");
}
