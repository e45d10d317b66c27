//! The beam participant driven purely through `interface::Participant`.

mod common;

use common::*;
use fem_solver::config::{BeamConfig, Support};
use fem_solver::{BeamCoupling, BeamParticipant, TimeScheme};
use interface::{Field, Participant, StepOutcome};

const H: f64 = 0.003;

fn participant(config: &BeamConfig, samples: usize, scheme: TimeScheme) -> Box<dyn Participant> {
    let p = BeamParticipant::new(config, &BeamCoupling::new(samples, scheme), None).unwrap();
    Box::new(p)
}

/// One coupling step: read the force, step, return the outcome.
fn step(p: &mut dyn Participant, force: &[[f64; 2]], t: f64, dt: f64) -> StepOutcome {
    p.read(Field::Force, force).unwrap();
    p.do_step(t, dt).unwrap()
}

fn observe(p: &dyn Participant) -> Vec<f64> {
    let mut out = vec![0.0; p.declare().observables.len()];
    p.observe(&mut out);
    out
}

fn index(p: &dyn Participant, name: &str) -> usize {
    p.declare()
        .observables
        .iter()
        .position(|o| o == name)
        .unwrap()
}

/// Closed-form clamped-clamped deflection at x under point loads P_i at a_i (superposed).
fn cc_point_loads(loads: &[(f64, f64)], x: f64) -> f64 {
    loads
        .iter()
        .map(|&(a, p)| {
            let b = L - a;
            let (a, b, x) = if x <= a { (a, b, x) } else { (b, a, L - x) };
            p * b * b * x * x * (3.0 * a * L - (3.0 * a + b) * x) / (6.0 * L.powi(3) * EI)
        })
        .sum()
}

/// The conformance test: a constant downward force on every surface sample, a heavily damped
/// beam (Rayleigh alpha = 800 1/s, beta = 1e-5 s: every mode decays by at least e^-40 in
/// 0.1 s). After 0.1 s the midspan deflection equals the closed form of the same point loads
/// (Hermite elements are nodally exact for work-equivalent loads): tolerance 1e-6 relative, for
/// Newmark, generalized-alpha and subcycled central differences. The surface sample above
/// midspan sits at y = h/2 + w; the energy balance closes for Newmark (1e-9 of the work).
#[test]
fn constant_force_field_settles_on_the_closed_form() {
    let mut c = strip(CC, 20);
    c.damping.alpha = 800.0;
    c.damping.beta = 1e-5;
    for scheme in [
        TimeScheme::Newmark,
        TimeScheme::GeneralizedAlpha { rho_inf: 0.5 },
        TimeScheme::CentralDifference,
    ] {
        let samples = 2;
        let mut p = participant(&c, samples, scheme);
        let n = p.declare().vertices.unwrap();
        assert_eq!(n, 20 * samples + 1);
        p.initialize(n).unwrap();
        let force = vec![[0.0, -0.5]; n];
        let dt = 1e-4;
        for k in 0..1000 {
            assert_eq!(step(p.as_mut(), &force, k as f64 * dt, dt), StepOutcome::Ok);
        }
        let loads: Vec<(f64, f64)> = (0..n)
            .map(|i| (L * i as f64 / (n - 1) as f64, -0.5))
            .collect();
        let exact = cc_point_loads(&loads, L / 2.0);
        let w_mid = observe(p.as_ref())[index(p.as_ref(), "w_mid")];
        assert!(
            rel(w_mid, exact) < 1e-6,
            "{}: {w_mid} vs {exact}",
            scheme.name()
        );
        let mut pos = vec![[0.0; 2]; n];
        p.write(Field::Position, &mut pos).unwrap();
        let mid = &pos[n / 2];
        assert!(
            (mid[0] - L / 2.0).abs() < 1e-15
                && (mid[1] - (H / 2.0 + exact)).abs() < 1e-6 * exact.abs()
        );
        if scheme == TimeScheme::Newmark {
            let o = observe(p.as_ref());
            let work = o[index(p.as_ref(), "interface_work")];
            let balance = o[0] + o[1] + o[4] - work - o[3];
            assert!(
                balance.abs() < 1e-9 * work.abs(),
                "balance {balance} of {work}"
            );
        }
    }
}

/// A force field that changes every step (a travelling bump), no damping: with Newmark the
/// balance kinetic + elastic = interface_work closes to round-off (1e-12 of the energy), and
/// interface_work equals the sum of F . dx over the samples computed from the written positions.
#[test]
fn energy_balance_closes_with_a_varying_force() {
    let c = strip(CC, 16);
    let mut p = participant(&c, 3, TimeScheme::Newmark);
    let n = p.declare().vertices.unwrap();
    p.initialize(n).unwrap();
    let dt = 5e-5;
    let mut before = vec![[0.0; 2]; n];
    let mut after = vec![[0.0; 2]; n];
    let mut work_from_positions = 0.0;
    for k in 0..400 {
        let centre = L * (0.2 + 0.6 * k as f64 / 400.0);
        let force: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let x = L * i as f64 / (n - 1) as f64;
                [
                    0.3 * (x - centre),
                    -2.0 * (-((x - centre) / 0.03).powi(2)).exp(),
                ]
            })
            .collect();
        p.write(Field::Position, &mut before).unwrap();
        step(p.as_mut(), &force, k as f64 * dt, dt);
        p.write(Field::Position, &mut after).unwrap();
        for i in 0..n {
            work_from_positions += force[i][0] * (after[i][0] - before[i][0])
                + force[i][1] * (after[i][1] - before[i][1]);
        }
    }
    let o = observe(p.as_ref());
    let (kinetic, elastic, work) = (o[0], o[1], o[2]);
    assert!(kinetic > 0.0 && elastic > 0.0);
    assert!(
        ((kinetic + elastic) - work).abs() < 1e-12 * work.abs(),
        "{kinetic} + {elastic} vs {work}"
    );
    // Positions are written rounded by adding the reference coordinates: 1e-9 relative.
    assert!(
        rel(work_from_positions, work) < 1e-9,
        "{work_from_positions} vs {work}"
    );
}

/// Save after 100 steps, run 100 more, restore, run the same 100: identical bits of positions,
/// velocities and observables, for the three schemes.
#[test]
fn restore_continues_bit_identically() {
    let mut c = strip(CC, 10);
    c.damping.alpha = 5.0;
    c.loads = vec![fem_solver::config::LoadConfig::Point {
        x: 0.2,
        fx: 0.0,
        fy: 3.0,
        moment: 0.0,
        time: fem_solver::config::TimeFunction::Sine {
            frequency: 40.0,
            phase: 0.0,
        },
    }];
    for scheme in [
        TimeScheme::Newmark,
        TimeScheme::GeneralizedAlpha { rho_inf: 0.8 },
        TimeScheme::CentralDifference,
    ] {
        let mut p = participant(&c, 2, scheme);
        let n = p.declare().vertices.unwrap();
        p.initialize(n).unwrap();
        let dt = 1e-4;
        let force = |k: usize| -> Vec<[f64; 2]> {
            (0..n)
                .map(|i| [0.0, ((k * 7 + i) % 5) as f64 * 0.1 - 0.2])
                .collect()
        };
        let run = |p: &mut dyn Participant, from: usize| -> Vec<u64> {
            let mut bits = Vec::new();
            let mut buf = vec![[0.0; 2]; n];
            for k in from..from + 100 {
                step(p, &force(k), k as f64 * dt, dt);
                for f in [Field::Position, Field::Velocity] {
                    p.write(f, &mut buf).unwrap();
                    bits.extend(buf.iter().flat_map(|v| [v[0].to_bits(), v[1].to_bits()]));
                }
                bits.extend(observe(p).iter().map(|x| x.to_bits()));
            }
            bits
        };
        run(p.as_mut(), 0);
        let saved = p.save_state();
        let first = run(p.as_mut(), 100);
        p.restore_state(&saved).unwrap();
        let second = run(p.as_mut(), 100);
        assert!(
            first == second,
            "{}: continuation differs after restore",
            scheme.name()
        );
        // And a fresh participant restored from the bytes continues identically too.
        let mut q = participant(&c, 2, scheme);
        q.initialize(n).unwrap();
        q.restore_state(&saved).unwrap();
        assert!(
            run(q.as_mut(), 100) == first,
            "{}: fresh restore differs",
            scheme.name()
        );
    }
}

/// Newmark and central differences deliver exactly the impulse F dt of a force held over a
/// step: a free-free beam from rest gains the momentum (sum of F_y) dt (1e-12 relative).
#[test]
fn impulse_over_a_step_is_force_times_dt() {
    let c = strip([Support::Free, Support::Free], 8);
    for scheme in [TimeScheme::Newmark, TimeScheme::CentralDifference] {
        let mut q = BeamParticipant::new(&c, &BeamCoupling::new(2, scheme), None).unwrap();
        let n = q.vertex_count();
        let force: Vec<[f64; 2]> = (0..n).map(|i| [0.0, 0.1 * i as f64]).collect();
        let total: f64 = force.iter().map(|f| f[1]).sum();
        let dt = 2e-5;
        q.initialize(n).unwrap();
        q.read(Field::Force, &force).unwrap();
        q.do_step(0.0, dt).unwrap();
        // Momentum from the consistent mass: the rigid translation r (w = 1) times M v.
        let beam = q.beam();
        let r: Vec<f64> = (0..beam.dof_count())
            .map(|i| if i % 3 == 1 { 1.0 } else { 0.0 })
            .collect();
        let momentum = fem_solver::assembly::dot(&r, &beam.mass().mul(&q.integrator().state().v));
        assert!(
            rel(momentum, total * dt) < 1e-12,
            "{}: {momentum} vs {}",
            scheme.name(),
            total * dt
        );
    }
}

#[test]
fn impossible_steps_are_discarded_and_leave_the_state() {
    let c = strip(CC, 10);
    let mut p = participant(&c, 1, TimeScheme::Newmark);
    let n = p.declare().vertices.unwrap();
    assert!(
        p.initialize(n + 1).is_err(),
        "a wrong vertex count is refused"
    );
    p.initialize(n).unwrap();
    let force = vec![[0.0, 1.0]; n];
    step(p.as_mut(), &force, 0.0, 1e-4);
    let saved = p.save_state();
    for dt in [0.0, -1e-4, f64::NAN] {
        assert!(matches!(
            step(p.as_mut(), &force, 1e-4, dt),
            StepOutcome::Discard(_)
        ));
        assert_eq!(p.save_state(), saved);
    }
    let bad = vec![[f64::NAN, 0.0]; n];
    assert!(p.read(Field::Force, &bad).is_err());
}

/// Positions at rest: the top surface, `elements * s + 1` points left to right at
/// x = origin + k L / (elements s), y = origin + h / 2; velocities zero.
#[test]
fn vertices_sample_the_top_surface() {
    let mut c = strip(CC, 5);
    c.origin = [1.0, -2.0];
    let mut p = participant(&c, 4, TimeScheme::Newmark);
    let n = p.declare().vertices.unwrap();
    assert_eq!(n, 21);
    p.initialize(n).unwrap();
    let mut pos = vec![[0.0; 2]; n];
    p.write(Field::Position, &mut pos).unwrap();
    for (k, q) in pos.iter().enumerate() {
        assert!((q[0] - (1.0 + L * k as f64 / 20.0)).abs() < 1e-15);
        assert!((q[1] - (-2.0 + H / 2.0)).abs() < 1e-15);
    }
    let d = p.declare();
    assert_eq!(
        &d.observables[..6],
        [
            "kinetic_energy",
            "elastic_energy",
            "interface_work",
            "external_work",
            "damping_dissipation",
            "w_mid"
        ]
    );
}

/// The surface moves with the section: under a uniform moment-free bending of a cantilever
/// (tip load), a surface point's x moves by -h/2 theta, matching a finite difference of the
/// centreline.
#[test]
fn surface_includes_the_rotation_of_the_section() {
    let mut c = strip(CANTILEVER, 10);
    c.loads = vec![point(L, 1.0)];
    let beam = fem_solver::Beam::new(&c).unwrap();
    let d = fem_solver::analysis::static_deflection(&beam).unwrap();
    let x = 0.33;
    let sp = fem_solver::surface::SurfacePoint::new(&beam, x);
    let [_, w, theta] = beam.centreline(x, &d);
    let u = sp.displacement(&beam, &d);
    assert!((u[0] - (-0.5 * H * theta)).abs() < 1e-15 && (u[1] - w).abs() < 1e-15);
    assert!(
        theta > 0.0,
        "an upward tip load rotates the section counter-clockwise"
    );
}

#[test]
fn frames_and_figures_are_written() {
    let dir = std::env::temp_dir().join(format!("fem-participant-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let c = strip(CC, 8);
    let mut p = BeamParticipant::new(
        &c,
        &BeamCoupling::new(2, TimeScheme::Newmark),
        Some(dir.clone()),
    )
    .unwrap();
    let n = p.vertex_count();
    p.initialize(n).unwrap();
    p.read(Field::Force, &vec![[0.0, -1.0]; n]).unwrap();
    p.do_step(0.0, 1e-4).unwrap();
    p.write_frame(3).unwrap();
    p.terminate().unwrap();
    let vtp = std::fs::read_to_string(dir.join("frames/fem_beam_000003.vtp")).unwrap();
    assert!(vtp.contains(r#"NumberOfPoints="9""#) && vtp.contains(r#"Name="velocity""#));
    let figures: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fem.json")).unwrap()).unwrap();
    assert!(rel(figures["total_mass_kg"].as_f64().unwrap(), RHO_A * L) < 1e-12);
    let f1 = figures["natural_frequencies_of_the_bare_beam_hz"][0]
        .as_f64()
        .unwrap();
    assert!(rel(f1, 62.806943) < 1e-4, "{f1}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// What the coordinator calls: the `[beam]` table of a whole scene (other tables ignored), the
/// scheme from its `beam.scheme` / `beam.rho_inf` strings, and errors with full paths.
#[test]
fn built_from_a_coordinator_scene() {
    let text = concat!(
        "duration = 0.1\n[coupling]\ndt = 1e-4\n[dem.contact]\nlaw = \"linear\"\n",
        fem_solver::reference_strip!(),
        "elements = 40\nsolver = \"fem-solver\"\nscheme = \"generalized-alpha\"\n",
        "[[beam.loads]]\nkind = \"distributed\"\nfy = -1.0\n",
    );
    let table: toml::Table = toml::from_str(text).unwrap();
    let (config, coupling) = fem_solver::coupled_scene::beam_tables("scene.toml", &table).unwrap();
    assert_eq!(config.elements, 40);
    assert_eq!(coupling.samples_per_element, 2);
    let scheme = TimeScheme::from_names(Some("generalized-alpha"), None).unwrap();
    assert_eq!(scheme, TimeScheme::GeneralizedAlpha { rho_inf: 0.8 });
    let p = BeamParticipant::new(&config, &BeamCoupling::new(3, scheme), None).unwrap();
    assert_eq!(p.vertex_count(), 121);
    assert!(rel(p.total_mass(), RHO_A * L) < 1e-12);
    assert!(rel(p.critical_time_step(), 1.415016e-6) < 1e-6);

    let e = TimeScheme::from_names(Some("verlet"), None).unwrap_err();
    assert_eq!(e.field, "beam.scheme");
    let e = TimeScheme::from_names(Some("newmark"), Some(0.5)).unwrap_err();
    assert_eq!(e.field, "beam.rho_inf");
    let e = BeamParticipant::new(&config, &BeamCoupling::new(0, scheme), None).unwrap_err();
    assert_eq!(e.field, "beam.samples_per_element");
    let mut bad = config.clone();
    bad.thickness = 0.0;
    let e = BeamParticipant::new(&bad, &BeamCoupling::new(2, scheme), None).unwrap_err();
    assert_eq!(e.field, "beam.thickness");
    // The same through the coordinator's builder: full paths, no doubled prefixes.
    let built = fem_solver::coupled_scene::from_scene_table("scene.toml", &table, None).unwrap();
    assert_eq!(built.vertex_count(), 81, "default: 2 samples per element");
    for (from, to, expected) in [
        (
            "scheme = \"generalized-alpha\"",
            "scheme = \"verlet\"",
            "beam.scheme",
        ),
        ("thickness = 0.003", "thickness = 0.0", "beam.thickness"),
        (
            "scheme = \"generalized-alpha\"",
            "samples_per_element = 0",
            "beam.samples_per_element",
        ),
        (
            "scheme = \"generalized-alpha\"",
            "probes = [0.7]",
            "beam.probes[0]",
        ),
    ] {
        let t: toml::Table = toml::from_str(&text.replace(from, to)).unwrap();
        let e = fem_solver::coupled_scene::from_scene_table("scene.toml", &t, None).unwrap_err();
        let message = e.to_string();
        assert!(
            message.contains(&format!("field `{expected}`")),
            "{to}: {message}"
        );
    }
    let text = text.replace(
        "thickness = 0.003",
        "thickness = 0.003\n        thicknes = 1.0",
    );
    let table: toml::Table = toml::from_str(&text).unwrap();
    let e = fem_solver::coupled_scene::beam_tables("scene.toml", &table).unwrap_err();
    assert!(e.to_string().contains("beam.thicknes"), "{e}");
}

/// A step whose result is not finite (here a force of 1e308 N, whose response overflows) is an
/// error, never a silent blow-up, and the beam keeps its last good state.
#[test]
fn a_non_finite_state_is_an_error_and_rolled_back() {
    let c = strip(CC, 10);
    let mut p = participant(&c, 1, TimeScheme::Newmark);
    let n = p.declare().vertices.unwrap();
    p.initialize(n).unwrap();
    step(p.as_mut(), &vec![[0.0, 1.0]; n], 0.0, 1e-4);
    let saved = p.save_state();
    let mut huge = vec![[0.0, 1e308]; n];
    huge[0] = [1e308, 1e308];
    p.read(Field::Force, &huge).unwrap();
    let e = p.do_step(1e-4, 1e-4).unwrap_err();
    assert!(e.message.contains("non-finite"), "{e}");
    // Only the held force differs from the saved state: the beam itself is where it was.
    p.read(Field::Force, &vec![[0.0, 1.0]; n]).unwrap();
    assert_eq!(p.save_state(), saved);
}

/// Generalized-alpha applies the load at its alpha_f point, so a force switched on and then held
/// does not deliver exactly F t: a free body's momentum settles at F t + (alpha_f - 1/2) F dt
/// (-0.056 F dt at rho_inf = 0.8; zero at rho_inf = 1). This pins the documented limitation
/// (Newmark is exact, see `impulse_over_a_step_is_force_times_dt`); tolerance 1e-9 F dt.
#[test]
fn generalized_alpha_impulse_offset_is_as_analysed() {
    let c = strip([Support::Free, Support::Free], 8);
    for rho in [0.8, 0.5, 1.0] {
        let scheme = TimeScheme::GeneralizedAlpha { rho_inf: rho };
        let mut q = BeamParticipant::new(&c, &BeamCoupling::new(2, scheme), None).unwrap();
        let n = q.vertex_count();
        q.initialize(n).unwrap();
        let force = vec![[0.0, 0.3]; n];
        let total: f64 = force.iter().map(|f| f[1]).sum();
        let dt = 2e-5;
        let steps = 200;
        for k in 0..steps {
            q.read(Field::Force, &force).unwrap();
            q.do_step(k as f64 * dt, dt).unwrap();
        }
        let beam = q.beam();
        let r: Vec<f64> = (0..beam.dof_count())
            .map(|i| if i % 3 == 1 { 1.0 } else { 0.0 })
            .collect();
        let momentum = fem_solver::assembly::dot(&r, &beam.mass().mul(&q.integrator().state().v));
        let alpha_f = rho / (rho + 1.0);
        let expected = total * dt * (steps as f64 + alpha_f - 0.5);
        assert!(
            (momentum - expected).abs() < 1e-9 * total * dt,
            "rho {rho}: {momentum} vs {expected}"
        );
    }
}
