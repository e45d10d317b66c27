//! The coupling loop and both transports, checked with the solver dummies against the closed form
//! of a two-mass oscillator (layer mass on a contact spring on a spring-supported plate).

use std::path::{Path, PathBuf};
use std::process::Command;

use coordinator::Mode;
use gleb_tests::{Series, check_restart, run_scene, temp_dir};

/// A fresh temporary folder (the runs create it; the stand-in executables need it first).
fn out_dir(name: &str) -> PathBuf {
    temp_dir(&format!("dummy-{name}"))
}

fn run_dummy(mode: Mode, out: &Path, sets: &[impl AsRef<str>]) -> serde_json::Value {
    run_scene("dummy-oscillator", mode, out, sets, None)
}

/// The linear two-mass system of the dummy scene: plate `big_m` on `k`; layer `m` on the contact
/// spring `kc`; gravity `g` on the layer; the layer starts at `h`, the plate at 0, both at rest.
#[derive(Debug, Clone, Copy)]
struct TwoMass {
    big_m: f64,
    k: f64,
    m: f64,
    kc: f64,
    g: f64,
    h: f64,
}

/// The dummy scene as written.
const SCENE: TwoMass = TwoMass {
    big_m: 1.0,
    k: 4.0e4,
    m: 0.5,
    kc: 1.0e5,
    g: -9.81,
    h: -3.75e-5,
};

/// A layer 50 times the plate's mass on a stiff contact: the added-mass instability of every
/// staggered scheme. The start `h` is the one (to 1e-7 m) that keeps the layer's contact
/// overlap largest over the run (9e-8 m at its smallest, of 4.9e-6 m at rest), so the system
/// stays linear.
const HEAVY: TwoMass = TwoMass {
    m: 50.0,
    kc: 1.0e8,
    h: -1.0e-7,
    ..SCENE
};

impl TwoMass {
    /// `--set`s that make the dummy scene this system.
    fn sets(&self) -> Vec<String> {
        vec![
            format!("dummy.plate_mass={:?}", self.big_m),
            format!("dummy.plate_stiffness={:?}", self.k),
            format!("dummy.layer_mass={:?}", self.m),
            format!("dummy.contact_stiffness={:?}", self.kc),
            format!("dummy.gravity={:?}", self.g),
            format!("dummy.height={:?}", self.h),
        ]
    }

    /// The exact plate displacement y1(t) and the contact overlap y1 - y2 + (rest gap 0).
    fn exact(&self, t: f64) -> (f64, f64) {
        let TwoMass {
            big_m,
            k,
            m,
            kc,
            g,
            h,
        } = *self;
        // Equilibrium: plate y1s = m g / K; layer y2s = y1s + m g / kc.
        let y1s = m * g / k;
        let y2s = y1s + m * g / kc;
        // Free vibration about equilibrium with x(0) = (0 - y1s, h - y2s), x'(0) = 0.
        let a = big_m * m;
        let b = -(big_m * kc + m * (k + kc));
        let c = k * kc;
        let disc = (b * b - 4.0 * a * c).sqrt();
        let mut y1 = y1s;
        let mut overlap = y1s - y2s;
        let x0 = [0.0 - y1s, h - y2s];
        // Mode shapes: (K + kc - M w^2) u1 = kc u2.
        let modes: Vec<(f64, [f64; 2])> = [(-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a)]
            .into_iter()
            .map(|w2| (w2.sqrt(), [1.0, (k + kc - big_m * w2) / kc]))
            .collect();
        // Modal amplitudes from x0 = q1 u + q2 v (2x2 solve).
        let (u, v) = (modes[0].1, modes[1].1);
        let det = u[0] * v[1] - v[0] * u[1];
        let q = [
            (x0[0] * v[1] - v[0] * x0[1]) / det,
            (u[0] * x0[1] - x0[0] * u[1]) / det,
        ];
        for (i, (w, shape)) in modes.iter().enumerate() {
            let c = q[i] * (w * t).cos();
            y1 += c * shape[0];
            overlap += c * (shape[0] - shape[1]);
        }
        (y1, overlap)
    }
}

/// The exact plate displacement of the scene as written.
fn exact_plate(t: f64) -> (f64, f64) {
    SCENE.exact(t)
}

#[test]
fn coupled_and_monolithic_runs_are_bit_identical() {
    // 2000 coupling steps with every scheme; the CSV holds Rust's round-trip float text, so equal
    // files mean equal bits in every observable at every step.
    for scheme in ["serial-dem-first", "serial-beam-first", "parallel"] {
        let set = [
            &format!("coupling.scheme=\"{scheme}\"") as &str,
            "duration=0.2",
            "output.interval=0.0",
        ];
        let a = out_dir(&format!("mono-{scheme}"));
        let b = out_dir(&format!("coup-{scheme}"));
        run_dummy(Mode::Monolithic, &a, &set);
        let summary = run_dummy(Mode::Coupled, &b, &set);
        let ta = std::fs::read(a.join("timeseries.csv")).unwrap();
        let tb = std::fs::read(b.join("timeseries.csv")).unwrap();
        assert_eq!(Series::read(&a).rows.len(), 2000);
        assert!(
            ta == tb,
            "{scheme}: coupled and monolithic time series differ"
        );
        assert_eq!(summary["mode"], "coupled");
        timing_adds_up(&summary, scheme);
    }
}

/// The coupled summary's timing is consistent: a round trip holds the participant's compute
/// and both deliveries, so the waiting (round trip less compute) is at least the two latencies;
/// and on a machine with two or more CPUs the processes were placed.
fn timing_adds_up(summary: &serde_json::Value, scheme: &str) {
    let wall = summary["wall_time_s"].as_f64().unwrap();
    for who in ["beam", "dem"] {
        let p = &summary["participants"][who];
        let f = |k: &str| p[k].as_f64().unwrap_or_else(|| panic!("{who}.{k} missing"));
        assert!(
            f("command_latency_s") + f("reply_latency_s") > 0.0,
            "{scheme}: {who} reports no delivery latency"
        );
        // 1 us per exchange for the two clocks' readings and the copies between them.
        let slack = 1e-6 * f("exchanges");
        // The participant's idle time holds the commands' way to it and its wait for inputs.
        let parts = f("command_latency_s") + f("input_wait_s");
        assert!(
            parts <= f("wait_time_s") + slack,
            "{scheme}: {who} command latency and input wait {parts} s exceed its waiting {} s",
            f("wait_time_s")
        );
        // It computes or waits, one at a time, within the run.
        let busy = f("compute_time_s") + f("wait_time_s");
        assert!(
            busy <= wall + slack,
            "{scheme}: {who} computed and waited {busy} s in a run of {wall} s"
        );
    }
    let cpus = coordinator::placement::available().len();
    assert_eq!(
        summary["placement"].is_object(),
        cpus >= 2,
        "{scheme}: placement {} on {cpus} CPUs",
        summary["placement"]
    );
}

#[test]
fn each_scheme_converges_to_the_closed_form() {
    // One substep, an exchange every step. The layer never leaves the plate in this scene (checked
    // on the exact solution), so the system is linear and the closed form holds exactly.
    let t_end = 0.1;
    for t in (0..=1000).map(|i| i as f64 * t_end / 1000.0) {
        assert!(
            exact_plate(t).1 > 0.0,
            "the layer would separate at t = {t}"
        );
    }
    for scheme in ["serial-dem-first", "serial-beam-first", "parallel"] {
        let mut errors = Vec::new();
        for dt in [4e-4, 2e-4, 1e-4, 5e-5] {
            let out = out_dir(&format!("conv-{scheme}-{dt}"));
            run_dummy(
                Mode::Monolithic,
                &out,
                &[
                    &format!("coupling.scheme=\"{scheme}\""),
                    &format!("coupling.dt={dt:e}"),
                    "dem.substeps=1",
                    &format!("duration={t_end}"),
                    "output.interval=0.0",
                ],
            );
            let s = Series::read(&out);
            let err = s
                .col("t")
                .iter()
                .zip(s.col("beam.w_mid"))
                .map(|(t, w)| (w - exact_plate(*t).0).abs())
                .fold(0.0, f64::max);
            errors.push(err);
        }
        let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
        eprintln!("{scheme}: max errors {errors:?}, observed orders {orders:.2?}");
        // Observed (dt = 4e-4 .. 5e-5): serial-dem-first 1.98, 1.99, 2.00: the DEM moves the
        // boundary along the beam's own trapezoidal extrapolation and the beam takes the force
        // of the same window, so nothing lags. serial-beam-first and parallel 1.21, 1.01, 1.01:
        // the beam takes the previous window's force, a lag of one window, first order.
        // Thresholds leave room for round-off: 1.8 for the former, 0.85 for the latter.
        let expected = if scheme == "serial-dem-first" {
            1.8
        } else {
            0.85
        };
        for p in &orders {
            assert!(
                *p > expected,
                "{scheme}: order {p:.2} below {expected} ({errors:?})"
            );
        }
        // And the finest run is within 5% of the plate's amplitude (1.2e-4 m).
        assert!(
            errors[3] < 0.05 * 1.2e-4,
            "{scheme}: error {:.3e}",
            errors[3]
        );
    }
}

#[test]
fn impulse_handed_to_the_beam_is_what_the_granular_side_exerted() {
    for scheme in ["serial-dem-first", "serial-beam-first", "parallel"] {
        let out = out_dir(&format!("impulse-{scheme}"));
        let summary = run_dummy(
            Mode::Monolithic,
            &out,
            &[&format!("coupling.scheme=\"{scheme}\""), "duration=0.05"],
        );
        let to = summary["impulse_to_beam_ns"][1].as_f64().unwrap();
        let from = summary["impulse_from_dem_ns"][1].as_f64().unwrap();
        if scheme == "serial-dem-first" {
            // Each force is handed over in the window it was produced in: exactly equal.
            assert_eq!(to, from, "{scheme}");
        } else {
            // The beam takes the previous window's force, so the last window's impulse is still
            // in flight at the end: the difference is one window's worth, 1e-4 s * (a few N).
            assert!((to - from).abs() < 1e-4 * 10.0, "{scheme}: {to} vs {from}");
        }
        // The energy the boundary put into the layer matches what the layer did on the plate to
        // within the coupling error (work of a window force on the mismatch of the motions).
        let e = summary["energy"]["interface_energy_error_j"]
            .as_f64()
            .unwrap();
        let scale = summary["energy"]["beam_interface_work_j"]
            .as_f64()
            .unwrap()
            .abs();
        assert!(
            e.abs() < 0.05 * scale.max(1e-6),
            "{scheme}: interface energy error {e:e}"
        );
    }
}

#[test]
fn checkpoint_restart_continues_bit_identically() {
    // 400 coupling steps; the second half restarted, in process, from the coupled first half's
    // checkpoint (the checkpoint does not depend on the transport).
    check_restart(
        "dummy-ckpt",
        "dummy-oscillator",
        &["output.interval=0.0"],
        0.04,
        400,
        Mode::Monolithic,
    );
}

/// The coordinator executable beside the test binaries (built by `cargo test --workspace`; a
/// stale one would be refused by the handshake's source check).
fn coordinator_exe() -> PathBuf {
    coordinator::launch::find_executable("coordinator").expect("coordinator executable")
}

fn coordinator() -> Command {
    Command::new(coordinator_exe())
}

#[test]
fn two_coupled_runs_at_once_do_not_interfere() {
    let a = out_dir("par-a");
    let b = out_dir("par-b");
    let spawn = |out: &Path, scheme: &str| {
        coordinator()
            .args([
                "run",
                "dummy-oscillator",
                "--quiet",
                "--set",
                "duration=0.2",
                "--set",
            ])
            .arg(format!("coupling.scheme=\"{scheme}\""))
            .arg("--out")
            .arg(out)
            .spawn()
            .unwrap()
    };
    let mut pa = spawn(&a, "serial-dem-first");
    let mut pb = spawn(&b, "parallel");
    assert!(pa.wait().unwrap().success());
    assert!(pb.wait().unwrap().success());
    let ma = out_dir("par-a-mono");
    let mb = out_dir("par-b-mono");
    run_dummy(Mode::Monolithic, &ma, &["duration=0.2"]);
    run_dummy(
        Mode::Monolithic,
        &mb,
        &["duration=0.2", "coupling.scheme=\"parallel\""],
    );
    assert_eq!(
        std::fs::read(a.join("timeseries.csv")).unwrap(),
        std::fs::read(ma.join("timeseries.csv")).unwrap()
    );
    assert_eq!(
        std::fs::read(b.join("timeseries.csv")).unwrap(),
        std::fs::read(mb.join("timeseries.csv")).unwrap()
    );
}

#[test]
fn a_bad_scene_is_refused_with_file_field_and_reason() {
    let dir = out_dir("bad-scene");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    std::fs::write(
        &file,
        "duration = 0.1\n[coupling]\ndt = 1e-4\n[beam]\nsolver = \"dummy-beam\"\n[dem]\nsolver = \"dummy-layer\"\n[dummy]\nplate_mass = -1.0\nplate_stiffness = 1.0\nlayer_mass = 1.0\ncontact_stiffness = 1.0\n",
    )
    .unwrap();
    let out = coordinator().arg("check").arg(&file).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("dummy.plate_mass") && err.contains("positive"),
        "{err}"
    );
}

#[test]
fn a_participant_built_from_other_sources_is_refused() {
    use std::os::unix::fs::PermissionsExt;
    // A `fem-solver` that is really the beam dummy: it speaks the protocol, but its source hash
    // is not the beam solver's this coordinator links, as for an executable a partial build left
    // behind.
    let bin = out_dir("stale-bin");
    std::fs::create_dir_all(&bin).unwrap();
    let fake = bin.join("fem-solver");
    std::fs::write(
        &fake,
        format!(
            "#!/bin/bash\nexec {} participant --kind dummy-beam \"${{@:2}}\"\n",
            coordinator_exe().display()
        ),
    )
    .unwrap();
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let out = out_dir("stale-run");
    let run = coordinator()
        .args([
            "run",
            "dummy-oscillator",
            "--quiet",
            "--set",
            "duration=0.01",
        ])
        .args(["--set", "beam.solver=\"fem-solver\""])
        // What the coordinator validates for a fem-solver before it starts it (the fake
        // ignores it).
        .args([
            "--set",
            "beam={length=0.2,width=0.01,thickness=0.001,youngs_modulus=70e9,density=2700.0,\
             elements=4,ends=[\"clamped\",\"clamped\"]}",
            "--out",
        ])
        .arg(&out)
        .env("GLEB_BIN_DIR", &bin)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "a stale participant ran: {stderr}");
    assert!(
        stderr.contains("built from other sources") && stderr.contains(&fake.display().to_string()),
        "{stderr}"
    );
    assert!(stderr.contains("cargo build --workspace"), "{stderr}");
}

/// A participant that fails or discards a step mid-run stops the run with its own reason (not
/// its partner's complaint about an input it could not have), at the step it failed, in every
/// scheme, routed directly or via the coordinator, with the same message as the monolithic run;
/// exit status 1, no process or shared-memory file left, the rows written so far readable.
#[test]
fn a_participant_that_fails_or_discards_stops_the_run_with_its_reason() {
    use gleb_tests::process::{processes_of_run, shm_files};
    // Mid-step, so the failing step is step 500 whatever the rounding of t = n dt.
    let at = 0.05005;
    let schemes = ["serial-dem-first", "serial-beam-first", "parallel"];
    for (i, scheme) in schemes.iter().enumerate() {
        for (side, dummy) in [("beam", "dummy-beam"), ("layer", "dummy-layer")] {
            // Both outcomes for both sides over the three schemes.
            let outcome = if (i + side.len()) % 2 == 0 {
                "error"
            } else {
                "discard"
            };
            let sets = [
                "duration=0.2".to_string(),
                format!("coupling.scheme=\"{scheme}\""),
                format!("dummy.fault={{in=\"{side}\",at={at},outcome=\"{outcome}\"}}"),
            ];
            let case = format!("{scheme}, {outcome} in {dummy}");
            let scene = coordinator::Scene::load("dummy-oscillator", &sets).unwrap();
            let opts = coordinator::RunOptions {
                mode: Mode::Monolithic,
                out: out_dir(&format!("fault-{i}-{side}-mono")),
                progress: false,
                restart: None,
            };
            let expected = match coordinator::run(&scene, &opts) {
                Err(e @ coordinator::RunError::Participant { step: 500, .. }) => e.to_string(),
                other => panic!("{case}, monolithic: {other:?}"),
            };
            let verb = if outcome == "error" {
                "failed"
            } else {
                "discarded the step"
            };
            assert!(
                expected.contains(&format!("`{dummy}` {verb}")) && expected.contains("t = 5"),
                "{case}: {expected}"
            );
            for routing in ["direct", "coordinator"] {
                let out = out_dir(&format!("fault-{i}-{side}-{routing}"));
                let mut cmd = coordinator();
                cmd.args(["run", "dummy-oscillator", "--quiet", "--out"])
                    .arg(&out);
                for s in sets
                    .iter()
                    .chain([&format!("coupling.routing=\"{routing}\"")])
                {
                    cmd.args(["--set", s]);
                }
                let child = cmd.stderr(std::process::Stdio::piped()).spawn().unwrap();
                let pid = child.id();
                let run = child.wait_with_output().unwrap();
                let err = String::from_utf8_lossy(&run.stderr);
                assert_eq!(run.status.code(), Some(1), "{case}, {routing}: {err}");
                assert_eq!(
                    err.trim(),
                    format!("error: {expected}"),
                    "{case}, {routing}"
                );
                assert!(
                    processes_of_run(&out).is_empty(),
                    "{case}, {routing}: processes left: {:?}",
                    processes_of_run(&out)
                );
                assert!(
                    shm_files(pid).is_empty(),
                    "{case}, {routing}: shared memory left"
                );
                let t = Series::read(&out).col("t");
                assert!(
                    t.len() >= 50 && t.iter().all(|&t| t <= at),
                    "{case}, {routing}: rows so far {t:?}"
                );
            }
        }
    }
}

/// The largest plate-displacement error of a monolithic run against `system`'s closed form.
fn plate_error(out: &Path, system: &TwoMass) -> f64 {
    let s = Series::read(out);
    s.col("t")
        .iter()
        .zip(s.col("beam.w_mid"))
        .map(|(t, w)| (w - system.exact(*t).0).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_heavy_layer_stops_every_staggered_scheme_and_the_implicit_one_matches_the_closed_form() {
    let t_end = 0.1;
    for t in (0..=10_000).map(|i| i as f64 * t_end / 10_000.0) {
        assert!(
            HEAVY.exact(t).1 > 0.0,
            "the layer would separate at t = {t}"
        );
    }
    let duration = format!("duration={t_end}");
    let base: Vec<String> = HEAVY
        .sets()
        .into_iter()
        .chain(["output.interval=0.0".to_string(), duration])
        .collect();
    // Every staggered scheme: stopped by the guard, which names the added-mass instability and
    // the cure. From the scene's start, whose contact mode is excited (the layer starts 3.75e-5
    // m into the plate), the instability shows within 15 ms; from HEAVY's quiet start it would
    // need longer than this run to grow from round-off.
    let kicked = TwoMass {
        h: SCENE.h,
        ..HEAVY
    };
    for scheme in ["serial-dem-first", "serial-beam-first", "parallel"] {
        let mut sets = kicked.sets();
        sets.push(format!("duration={t_end}"));
        sets.push(format!("coupling.scheme=\"{scheme}\""));
        let scene = coordinator::Scene::load("dummy-oscillator", &sets).unwrap();
        let opts = coordinator::RunOptions {
            mode: Mode::Monolithic,
            out: out_dir(&format!("heavy-{scheme}")),
            progress: false,
            restart: None,
        };
        match coordinator::run(&scene, &opts) {
            Err(coordinator::RunError::Unstable(v)) => {
                assert!(
                    v.diagnosis.contains("added-mass")
                        && v.diagnosis.contains("coupling.scheme = \"implicit\""),
                    "{scheme}: {}",
                    v.diagnosis
                );
                eprintln!("{scheme}: stopped at t = {:.4e} s ({})", v.t, v.metric);
            }
            other => panic!("{scheme}: expected the guard to stop it, got {other:?}"),
        }
    }
    // The implicit scheme: stable, and converging to the closed form at second order in the step
    // (the beam's trapezoidal rule and the window-averaged force of a converged exchange).
    let mut errors = Vec::new();
    for dt in [4e-4, 2e-4, 1e-4] {
        let out = out_dir(&format!("heavy-implicit-{dt}"));
        let mut sets = base.clone();
        sets.extend([
            "coupling.scheme=\"implicit\"".to_string(),
            "coupling.tolerance=1e-10".to_string(),
            format!("coupling.dt={dt:e}"),
        ]);
        let summary = run_dummy(Mode::Monolithic, &out, &sets);
        assert_eq!(summary["stability"]["verdict"], "stable", "dt {dt}");
        assert_eq!(summary["implicit"]["steps_not_converged"], 0, "dt {dt}");
        errors.push(plate_error(&out, &HEAVY));
    }
    let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
    let amplitude = HEAVY.m * HEAVY.g.abs() / HEAVY.k;
    eprintln!(
        "implicit: max plate errors {errors:?} of an amplitude {amplitude:.3e} m, orders {orders:.2?}"
    );
    // Second order with room for round-off and the unresolved contact mode (1.6 kHz).
    for p in &orders {
        assert!(*p > 1.8, "implicit: order {p:.2} ({errors:?})");
    }
    assert!(errors[2] < 1e-3 * amplitude, "implicit: {errors:?}");
}

/// Iterations per step of the heavy system with each acceleration, at a tolerance that leaves
/// several iterations per step.
#[test]
fn aitken_and_quasi_newton_need_fewer_iterations_than_constant_relaxation() {
    let mut counts = Vec::new();
    for acceleration in ["constant", "aitken", "iqn-ils"] {
        let out = out_dir(&format!("accel-{acceleration}"));
        let mut sets = HEAVY.sets();
        sets.extend([
            "duration=0.05".to_string(),
            "coupling.scheme=\"implicit\"".to_string(),
            format!("coupling.acceleration=\"{acceleration}\""),
            "coupling.tolerance=1e-10".to_string(),
        ]);
        let summary = run_dummy(Mode::Monolithic, &out, &sets);
        assert_eq!(summary["implicit"]["steps_not_converged"], 0);
        counts.push(summary["implicit"]["iterations"].as_u64().unwrap());
    }
    eprintln!("iterations over 500 steps: constant, aitken, iqn-ils = {counts:?}");
    assert!(
        counts[1] < counts[0] && counts[2] < counts[0],
        "constant, aitken, iqn-ils: {counts:?}"
    );
}

#[test]
fn implicit_runs_are_bit_identical_coupled_and_monolithic_and_restart_exactly() {
    for acceleration in ["constant", "aitken", "iqn-ils"] {
        let mut sets = HEAVY.sets();
        sets.extend([
            "duration=0.03".to_string(),
            "output.interval=0.0".to_string(),
            "coupling.scheme=\"implicit\"".to_string(),
            format!("coupling.acceleration=\"{acceleration}\""),
            "coupling.tolerance=1e-9".to_string(),
        ]);
        let a = out_dir(&format!("imp-mono-{acceleration}"));
        let b = out_dir(&format!("imp-coup-{acceleration}"));
        let mono = run_dummy(Mode::Monolithic, &a, &sets);
        let coupled = run_dummy(Mode::Coupled, &b, &sets);
        assert!(
            std::fs::read(a.join("timeseries.csv")).unwrap()
                == std::fs::read(b.join("timeseries.csv")).unwrap(),
            "{acceleration}: coupled and monolithic time series differ"
        );
        assert_eq!(mono["implicit"], coupled["implicit"], "{acceleration}");
        assert!(
            coupled["routing_fallback"]
                .as_str()
                .is_some_and(|r| r.contains("implicit")),
            "{}",
            coupled["routing_fallback"]
        );
        assert!(
            mono["implicit"]["iterations"].as_u64().unwrap() > 300,
            "{acceleration}: the steps iterated ({})",
            mono["implicit"]
        );
    }
    // A restart keeps the quasi-Newton columns of the steps before it.
    let mut sets: Vec<String> = HEAVY.sets();
    sets.extend([
        "output.interval=0.0".to_string(),
        "coupling.scheme=\"implicit\"".to_string(),
        "coupling.tolerance=1e-9".to_string(),
    ]);
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    check_restart(
        "dummy-imp-ckpt",
        "dummy-oscillator",
        &sets,
        0.04,
        400,
        Mode::Coupled,
    );
}

/// Step rejection: a layer that discards every step longer than 6e-5 s from t = 0.02 s on (a
/// solver's own step limit, FMI's discard) is retried at two windows of 5e-5 s, the run
/// completes, and coupled equals monolithic bit for bit; with a limit below the finest window
/// allowed the run stops with the discard and says how far it was retried.
#[test]
fn a_discarded_step_is_retried_at_shorter_windows_identically_in_both_modes() {
    for scheme in [
        "serial-dem-first",
        "serial-beam-first",
        "parallel",
        "implicit",
    ] {
        let sets = [
            "duration=0.03".to_string(),
            "output.interval=0.0".to_string(),
            "coupling.adaptive=true".to_string(),
            format!("coupling.scheme=\"{scheme}\""),
            "dummy.fault={in=\"layer\",at=0.02,outcome=\"discard\",longer_than=6e-5}".to_string(),
        ];
        let a = out_dir(&format!("adaptive-mono-{scheme}"));
        let b = out_dir(&format!("adaptive-coup-{scheme}"));
        let mono = run_dummy(Mode::Monolithic, &a, &sets);
        let coupled = run_dummy(Mode::Coupled, &b, &sets);
        let adaptive = &mono["adaptive"];
        // 100 steps after the fault, each taken as two windows; after 4 calm steps the next one
        // is tried whole again and rejected: 100 / 4 rejections.
        assert_eq!(adaptive["refined_steps"], 100, "{scheme}: {adaptive}");
        assert_eq!(adaptive["rejections"], 25, "{scheme}: {adaptive}");
        assert_eq!(adaptive["smallest_dt_s"], 5e-5, "{scheme}: {adaptive}");
        assert_eq!(mono["steps_done"], 300);
        assert_eq!(mono["adaptive"], coupled["adaptive"], "{scheme}");
        assert!(
            std::fs::read(a.join("timeseries.csv")).unwrap()
                == std::fs::read(b.join("timeseries.csv")).unwrap(),
            "{scheme}: coupled and monolithic runs with rejections differ"
        );
        let windows = Series::read(&a);
        let w = windows.col("coupling.windows");
        assert_eq!(w[199], 1.0, "{scheme}: before the fault");
        assert_eq!(w[250], 2.0, "{scheme}: after it");
    }
    let sets = [
        "duration=0.05",
        "coupling.adaptive=true",
        "dummy.fault={in=\"layer\",at=0.02,outcome=\"discard\",longer_than=6e-6}",
    ]
    .map(String::from);
    let scene = coordinator::Scene::load("dummy-oscillator", &sets).unwrap();
    let opts = coordinator::RunOptions {
        mode: Mode::Monolithic,
        out: out_dir("adaptive-exhausted"),
        progress: false,
        restart: None,
    };
    match coordinator::run(&scene, &opts) {
        Err(e @ coordinator::RunError::Participant { step: 200, .. }) => {
            let m = e.to_string();
            assert!(
                m.contains("discarded the step") && m.contains("retried down to 16 windows"),
                "{m}"
            );
        }
        other => panic!("expected the discard after four halvings, got {other:?}"),
    }
}
