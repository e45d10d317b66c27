//! The real solvers, coupled over iceoryx2 and monolithic in one process, on a small layer with
//! contacts, friction, rolling resistance and a moving beam.

use std::path::Path;
use std::process::Command;

use coordinator::{Mode, Scene};
use std::time::Duration;

use gleb_tests::process::{children_of, eventually, processes_of_run, runs, shm_files};
use gleb_tests::{Series, check_restart, run_scene, temp_dir};

const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/small-layer.toml");

fn run_small(mode: Mode, out: &Path, sets: &[&str]) -> serde_json::Value {
    run_scene(SCENE, mode, out, sets, None)
}

#[test]
fn coupled_and_monolithic_agree_bit_for_bit_over_a_thousand_steps() {
    for scheme in ["serial-beam-first", "serial-dem-first", "parallel"] {
        let set = format!("coupling.scheme=\"{scheme}\"");
        let mono = temp_dir(&format!("cvm-mono-{scheme}"));
        let coup = temp_dir(&format!("cvm-coup-{scheme}"));
        let a = run_small(Mode::Monolithic, &mono, &[&set]);
        let b = run_small(Mode::Coupled, &coup, &[&set]);
        assert_eq!(a["steps"], 1000);
        assert_eq!(b["routing"], "direct", "the default routing");
        let series = Series::read(&mono);
        assert_eq!(series.rows.len(), 1000, "one row per coupling step");
        // The layer (about 75 disks) keeps many contacts and the beam moves: the comparison is
        // not vacuous. (With the DEM first or in parallel the layer is livelier, down to 45 and
        // 19 contacts: those schemes feed energy in through the interface, see energy.rs.)
        assert!(series.col("dem.contacts").iter().all(|c| *c > 10.0));
        assert!(series.col("beam.w_mid").iter().any(|w| w.abs() > 1e-6));
        let ta = std::fs::read(mono.join("timeseries.csv")).unwrap();
        let tb = std::fs::read(coup.join("timeseries.csv")).unwrap();
        assert!(
            ta == tb,
            "{scheme}: coupled and monolithic time series differ"
        );
        // The participants' final figures agree too.
        assert_eq!(a["final"], b["final"], "{scheme}");
        // And so do the frames (same bytes: positions, forces, the beam).
        for f in ["dem_particles_000003.vtp", "dem_contacts_000003.vtp"] {
            assert_eq!(
                std::fs::read(mono.join("frames").join(f)).unwrap(),
                std::fs::read(coup.join("frames").join(f)).unwrap(),
                "{scheme}: frame {f}"
            );
        }
        // Every value through the coordinator instead of routed between the participants
        // (commands one at a time, no command sent ahead): the same bits again.
        let via = temp_dir(&format!("cvm-via-{scheme}"));
        let c = run_small(
            Mode::Coupled,
            &via,
            &[&set, "coupling.routing=\"coordinator\""],
        );
        assert_eq!(c["routing"], "coordinator");
        assert!(
            ta == std::fs::read(via.join("timeseries.csv")).unwrap(),
            "{scheme}: routed through the coordinator, the time series differs"
        );
        // Routed inputs are what the participants waited for besides their commands.
        let waited = |s: &serde_json::Value| {
            s["participants"]["beam"]["input_wait_s"].as_f64().unwrap()
                + s["participants"]["dem"]["input_wait_s"].as_f64().unwrap()
        };
        assert!(waited(&b) > 0.0, "{scheme}: direct routing routed nothing");
        assert_eq!(
            waited(&c),
            0.0,
            "{scheme}: nothing is routed via the coordinator"
        );
    }
}

#[test]
fn restart_from_a_checkpoint_continues_bit_identically() {
    // 400 coupling steps; the second half restarted, in coupled mode, from the coupled first
    // half's checkpoint.
    check_restart(
        "ckpt-real",
        SCENE,
        &["output.frame_interval=0.0"],
        0.06,
        400,
        Mode::Coupled,
    );
}

/// Start a long coupled run of `scene` and wait until both participants run and 20 rows exist.
/// Start `coordinator run` of the small scene with a 100-row layer into `out`: its DEM spends
/// many seconds building and settling the packing, the set-up phase the kill tests aim at.
fn start_big_layer(out: &Path, stderr: std::process::Stdio) -> std::process::Child {
    let exe = coordinator::launch::find_executable("coordinator").unwrap();
    Command::new(&exe)
        // Settle afresh: the set-up's length is what the kill tests need.
        .env("GLEB_PACKING_CACHE", "off")
        .args([
            "run",
            SCENE,
            "--quiet",
            "--set",
            "dem.packing.layers=100",
            "--out",
        ])
        .arg(out)
        .stderr(stderr)
        .spawn()
        .unwrap()
}

fn start_long_run(scene: &str, out: &Path) -> std::process::Child {
    let exe = coordinator::launch::find_executable("coordinator").unwrap();
    let child = Command::new(&exe)
        .args(["run", scene, "--quiet", "--set", "duration=1000.0", "--out"])
        .arg(out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    let rows = |d: &Path| {
        std::fs::read_to_string(d.join("timeseries.csv"))
            .map(|t| t.lines().count())
            .unwrap_or(0)
    };
    while children_of(child.id()).len() < 2 || rows(out) < 20 {
        assert!(start.elapsed().as_secs() < 60, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child
}

/// Kill `victim` mid-run of `scene` and check that the coordinator stops the run as promised:
/// noticed within a second, the message names the participant's role, executable and pid and
/// the simulated time, exit status 1, no orphan process, no shared-memory file, the output so
/// far readable.
fn kill_mid_run(scene: &str, victim: &str, role: &str) {
    let out = temp_dir(&format!("kill-{victim}"));
    let child = start_long_run(scene, &out);
    let pid = child.id();
    let (target, output, noticed) = kill_and_wait(child, victim);
    assert!(noticed < 1.0, "{victim}: noticed after {noticed} s");
    assert_eq!(output.status.code(), Some(1));
    let err = String::from_utf8_lossy(&output.stderr);
    let expected = format!(
        "participant `{role}` ({victim}, pid {target}) was killed by SIGKILL (signal 9) at \
         simulated time t = "
    );
    assert!(err.contains(&expected), "{expected}\n{err}");
    assert_nothing_left(pid, &out, victim);
}

/// SIGKILL the child of `child` that runs `victim`; wait for `child` to end. Returns the
/// victim's pid, `child`'s output and the seconds it took to end after the kill.
fn kill_and_wait(child: std::process::Child, victim: &str) -> (u32, std::process::Output, f64) {
    let (target, _) = children_of(child.id())
        .into_iter()
        .find(|(_, cmd)| runs(cmd, victim))
        .unwrap();
    let killed = std::time::Instant::now();
    Command::new("kill")
        .args(["-9", &target.to_string()])
        .status()
        .unwrap();
    let output = child.wait_with_output().unwrap();
    (target, output, killed.elapsed().as_secs_f64())
}

#[test]
fn a_participant_killed_while_its_partner_sets_up_is_reported_within_a_second() {
    // The DEM builds and settles 2000 disks (about 13 s unoptimized); the beam, set up long
    // ago, waits for its first command and is killed.
    let out = temp_dir("kill-in-set-up");
    let child = start_big_layer(&out, std::process::Stdio::piped());
    let pid = child.id();
    assert!(eventually(Duration::from_secs(30), || children_of(pid)
        .len()
        == 2));
    std::thread::sleep(Duration::from_millis(500));
    let (target, output, noticed) = kill_and_wait(child, "fem-solver");
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(noticed < 1.0, "noticed after {noticed} s: {err}");
    assert_eq!(output.status.code(), Some(1), "{err}");
    let expected = format!(
        "participant `beam` (fem-solver, pid {target}) was killed by SIGKILL (signal 9) while \
         the run was setting up"
    );
    assert!(err.contains(&expected), "{expected}\n{err}");
    assert!(
        eventually(Duration::from_secs(2), || processes_of_run(&out).is_empty()),
        "processes left: {:?}",
        processes_of_run(&out)
    );
    assert!(shm_files(pid).is_empty(), "{:?}", shm_files(pid));
}

/// After the coupled run `pid` into `out` stopped (after `what`): no orphan process, no
/// shared-memory file, and the output so far readable.
fn assert_nothing_left(pid: u32, out: &Path, what: &str) {
    assert!(children_of(pid).is_empty(), "{what}: children left");
    assert!(
        processes_of_run(out).is_empty(),
        "{what}: orphans left: {:?}",
        processes_of_run(out)
    );
    assert!(
        shm_files(pid).is_empty(),
        "{what}: stale shared memory: {:?}",
        shm_files(pid)
    );
    assert!(
        Series::read(out).rows.len() >= 19,
        "{what}: the output so far stays readable"
    );
}

#[test]
fn killing_either_solver_stops_the_run_cleanly() {
    kill_mid_run(SCENE, "dem-solver", "dem");
    kill_mid_run(SCENE, "fem-solver", "beam");
}

/// SIGKILL the coordinator `pid` of the run into `out` and check that within 2 s no process of
/// the run is left (its participants were adopted by init and must notice) and none of its
/// shared-memory files.
fn kill_coordinator_and_expect_nothing_left(
    mut child: std::process::Child,
    out: &Path,
    when: &str,
) {
    let pid = child.id();
    let participants = children_of(pid);
    assert_eq!(participants.len(), 2, "{when}: {participants:?}");
    let killed = std::time::Instant::now();
    child.kill().unwrap();
    child.wait().unwrap();
    let gone = eventually(Duration::from_secs(2), || processes_of_run(out).is_empty());
    assert!(
        gone,
        "{when}: orphans 2 s after the coordinator was killed: {:?}",
        processes_of_run(out)
    );
    let exited = killed.elapsed().as_secs_f64();
    assert!(
        exited < 1.0,
        "{when}: the participants took {exited:.2} s to exit"
    );
    let clean = eventually(Duration::from_secs(2), || shm_files(pid).is_empty());
    assert!(clean, "{when}: shared memory left: {:?}", shm_files(pid));
}

#[test]
fn a_killed_coordinator_leaves_nothing_behind_in_set_up_and_in_the_loop() {
    // During set-up: the DEM builds and settles a packing of 2000 disks (about 13 s unoptimized),
    // the beam has connected and waits for its first command.
    let out = temp_dir("kill-coordinator-setup");
    let child = start_big_layer(&out, std::process::Stdio::null());
    assert!(eventually(Duration::from_secs(30), || children_of(
        child.id()
    )
    .len()
        == 2));
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        !out.join("timeseries.csv").exists(),
        "the packing was built already: not set-up any more"
    );
    kill_coordinator_and_expect_nothing_left(child, &out, "set-up");
    // In the time loop.
    let out = temp_dir("kill-coordinator-loop");
    let child = start_long_run(SCENE, &out);
    kill_coordinator_and_expect_nothing_left(child, &out, "loop");
    assert!(
        Series::read(&out).rows.len() >= 19,
        "the rows so far stay readable"
    );
}

#[test]
fn ctrl_c_stops_the_whole_run_cleanly() {
    let out = temp_dir("ctrl-c");
    let child = start_long_run(SCENE, &out);
    let pid = child.id();
    // The participants run in their own process group: only the coordinator sees the signal.
    Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .status()
        .unwrap();
    let output = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{:?}: {err}", output.status);
    assert!(err.contains("interrupted") && err.contains("t = "), "{err}");
    assert_nothing_left(pid, &out, "Ctrl-C");
}

#[test]
fn killing_either_solver_dummy_stops_the_run_cleanly() {
    kill_mid_run("dummy-oscillator", "dummy-beam", "beam");
    kill_mid_run("dummy-oscillator", "dummy-layer", "dem");
}

#[test]
fn check_refuses_a_dem_step_above_the_stable_one_naming_the_field() {
    let ok = Scene::load(SCENE, &[]).unwrap();
    let text = coordinator::check::report(&ok).unwrap();
    assert!(
        text.contains("critical step") && text.contains("lowest frequencies"),
        "{text}"
    );
    // 150 us / 2 = 75 us, above the DEM's limit (a fraction of its 73 us critical step).
    let bad = Scene::load(SCENE, &["dem.substeps=2".into()]).unwrap();
    let e = coordinator::check::report(&bad).unwrap_err().to_string();
    assert!(
        e.contains("small-layer.toml") && e.contains("dem.substeps") && e.contains("exceeds"),
        "{e}"
    );
}

#[test]
fn dem_threads_give_the_bits_of_one_thread_coupled_and_monolithic() {
    // Eight rows (about 160 disks: three blocks of 64 rows) and a grain of 32 disks per thread,
    // so 2 and 3 threads really split the sweep (the default grain would keep this layer on
    // one thread). Contacts with friction and rolling resistance, the beam pushed up under it.
    let base = [
        "dem.packing.layers=8",
        "dem.thread_grain=32",
        "duration=0.045",
        "output.frame_interval=0.015",
    ];
    let run = |mode: Mode, threads: usize| {
        let name = format!("cvm-threads-{mode:?}-{threads}").to_lowercase();
        let out = temp_dir(&name);
        let mut sets: Vec<String> = base.iter().map(|s| s.to_string()).collect();
        sets.push(format!("dem.threads={threads}"));
        let summary = run_scene(SCENE, mode, &out, &sets, None);
        let dem: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("dem.json")).unwrap()).unwrap();
        assert_eq!(dem["threads"], threads, "{name}");
        assert_eq!(
            dem["threads_used"], threads,
            "{name}: the sweep did not split"
        );
        (out, summary, dem)
    };
    let (reference, sa, da) = run(Mode::Monolithic, 1);
    let series = Series::read(&reference);
    assert_eq!(series.rows.len(), 300);
    assert!(series.col("dem.contacts").iter().all(|c| *c > 100.0));
    assert!(series.col("beam.w_mid").iter().any(|w| w.abs() > 1e-6));
    assert!(
        da["particles"].as_u64().unwrap() > 128,
        "{}",
        da["particles"]
    );
    let ta = std::fs::read(reference.join("timeseries.csv")).unwrap();
    let frame =
        |d: &Path| std::fs::read(d.join("frames").join("dem_particles_000003.vtp")).expect("frame");
    let fa = frame(&reference);
    for (mode, threads) in [
        (Mode::Monolithic, 2),
        (Mode::Coupled, 1),
        (Mode::Coupled, 2),
        (Mode::Coupled, 3),
    ] {
        let (out, sb, db) = run(mode, threads);
        let what = format!("{mode:?}, {threads} DEM threads");
        assert!(
            ta == std::fs::read(out.join("timeseries.csv")).unwrap(),
            "{what}: the time series differs from one thread, monolithic"
        );
        assert!(fa == frame(&out), "{what}: the particle frame differs");
        for key in [
            "energy",
            "contacts",
            "contacts_completed",
            "walls",
            "steps",
            "rebuilds",
        ] {
            assert_eq!(da[key], db[key], "{what}: dem.json {key}");
        }
        assert_eq!(
            sa["final"]["beam"], sb["final"]["beam"],
            "{what}: the beam's figures"
        );
    }
}
