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

fn run_dummy(mode: Mode, out: &Path, sets: &[&str]) -> serde_json::Value {
    run_scene("dummy-oscillator", mode, out, sets, None)
}

/// The exact plate displacement y1(t) of the linear two-mass system of the dummy scene
/// (plate M on K; layer m on kc; gravity g on the layer; layer starts at `h`, all at rest).
fn exact_plate(t: f64) -> (f64, f64) {
    let (big_m, k, m, kc, g, h): (f64, f64, f64, f64, f64, f64) =
        (1.0, 4.0e4, 0.5, 1.0e5, -9.81, -3.75e-5);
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
