//! A kill in the phases the loop's kill tests do not reach: the handshake (`Initialize`),
//! writing a frame, writing a checkpoint (`Save`) and termination. The plate dummy stalls in the
//! call (`[dummy.stall]`) and says so; then the stalled participant, its idle partner or the
//! coordinator is SIGKILLed. A participant's death is reported within a second naming role,
//! executable and pid; a killed coordinator's participants are gone within a second; no process
//! and no shared-memory file is left.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use gleb_tests::process::{children_of, eventually, processes_of_run, runs, shm_files};
use gleb_tests::temp_dir;

/// Start a coupled run of the dummy scene whose plate stalls in `phase`; return it, its
/// stderr lines so far, once the stall has begun, and a receiver of the rest.
fn start_stalled(phase: &str, out: &std::path::Path) -> (Child, mpsc::Receiver<String>) {
    let exe = coordinator::launch::find_executable("coordinator").unwrap();
    let mut child = Command::new(exe)
        .args(["run", "dummy-oscillator", "--quiet"])
        .args(["--set", "duration=0.02"])
        .args(["--set", "output.frame_interval=0.01"])
        .args(["--set", "output.checkpoint_interval=0.01"])
        .args([
            "--set",
            &format!("dummy.stall={{during=\"{phase}\",seconds=60}}"),
        ])
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, rx) = mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let wanted = format!("dummy-beam: stalling in {}", capitalized(phase));
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let line = rx
            .recv_timeout(deadline.saturating_duration_since(Instant::now()))
            .unwrap_or_else(|_| panic!("{phase}: the plate never stalled"));
        if line.contains(&wanted) {
            break;
        }
    }
    (child, rx)
}

fn capitalized(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

fn kill(pid: u32) {
    Command::new("kill")
        .args(["-9", &pid.to_string()])
        .status()
        .unwrap();
}

fn assert_nothing_left(pid: u32, out: &std::path::Path, what: &str) {
    assert!(
        eventually(Duration::from_secs(2), || processes_of_run(out).is_empty()),
        "{what}: processes left: {:?}",
        processes_of_run(out)
    );
    assert!(
        eventually(Duration::from_secs(2), || shm_files(pid).is_empty()),
        "{what}: shared memory left: {:?}",
        shm_files(pid)
    );
}

#[test]
fn a_participant_killed_in_the_handshake_frame_checkpoint_or_termination_is_reported_at_once() {
    for phase in ["initialize", "frame", "save", "terminate"] {
        for (victim, role) in [("dummy-beam", "beam"), ("dummy-layer", "dem")] {
            let what = format!("{victim} killed in {phase}");
            let out = temp_dir(&format!("kill-{phase}-{victim}"));
            let (mut child, rx) = start_stalled(phase, &out);
            let pid = child.id();
            let (target, _) = children_of(pid)
                .into_iter()
                .find(|(_, c)| runs(c, victim))
                .unwrap_or_else(|| panic!("{what}: no {victim} process"));
            let killed = Instant::now();
            kill(target);
            let status = child.wait().unwrap();
            let noticed = killed.elapsed();
            // The rest of stderr: until the pipe closes (every writer has ended), at most 2 s.
            let until = Instant::now() + Duration::from_secs(2);
            let mut lines = Vec::new();
            while let Ok(l) = rx.recv_timeout(until.saturating_duration_since(Instant::now())) {
                lines.push(l);
            }
            let err = lines.join("\n");
            assert!(
                noticed < Duration::from_secs(1),
                "{what}: noticed after {noticed:?}\n{err}"
            );
            assert_eq!(status.code(), Some(1), "{what}: {err}");
            let expected = format!(
                "participant `{role}` ({victim}, pid {target}) was killed by SIGKILL (signal 9)"
            );
            assert!(err.contains(&expected), "{what}: {expected}\n{err}");
            assert_nothing_left(pid, &out, &what);
            eprintln!("{what}: reported after {noticed:?}");
        }
    }
}

#[test]
fn a_coordinator_killed_while_a_participant_writes_output_or_terminates_leaves_nothing() {
    for phase in ["initialize", "frame", "save", "terminate"] {
        let what = format!("coordinator killed in {phase}");
        let out = temp_dir(&format!("kill-coordinator-{phase}"));
        let (mut child, _rx) = start_stalled(phase, &out);
        let pid = child.id();
        assert_eq!(children_of(pid).len(), 2, "{what}");
        let killed = Instant::now();
        child.kill().unwrap();
        child.wait().unwrap();
        assert!(
            eventually(Duration::from_secs(2), || processes_of_run(&out).is_empty()),
            "{what}: orphans: {:?}",
            processes_of_run(&out)
        );
        let gone = killed.elapsed();
        assert!(
            gone < Duration::from_secs(1),
            "{what}: participants took {gone:?}"
        );
        assert_nothing_left(pid, &out, &what);
        eprintln!("{what}: participants gone after {gone:?}");
    }
}

/// A study killed outright (SIGKILL: it can pass nothing on) leaves no case running. Each
/// case's `coordinator run` watches the study that started it (`launch::watch_study`) and
/// stops as on Ctrl-C: its participants end and its shared memory goes, within seconds, where
/// before the case ran on, orphaned, to its end.
#[test]
fn a_killed_sweep_leaves_no_case_running() {
    let exe = coordinator::launch::find_executable("coordinator").unwrap();
    let out = temp_dir("killed-sweep");
    let mut sweep = Command::new(exe)
        .args(["sweep", "dummy-oscillator", "--param", "coupling.dt=1e-4"])
        // Long enough to be killed mid-case (about 14 s per 100 s simulated); the guard off,
        // as the dummies' staggered exchange is stopped by it within seconds.
        .args(["--set", "duration=1000", "--set", "output.interval=1.0"])
        .args(["--set", "guard.enabled=false"])
        .args(["--mode", "coupled", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // The case's run, once it has started its participants.
    let mut run = None;
    let started = eventually(Duration::from_secs(60), || {
        run = children_of(sweep.id())
            .into_iter()
            .find(|(pid, _)| children_of(*pid).len() >= 2);
        run.is_some()
    });
    assert!(started, "the sweep's case never started its participants");
    let (run_pid, _) = run.unwrap();
    let case_dir = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| {
            p.is_dir()
                && p.file_name()
                    .unwrap()
                    .to_string_lossy()
                    .starts_with("case000")
        })
        .expect("the case's folder");
    assert!(!processes_of_run(&case_dir).is_empty());
    sweep.kill().unwrap();
    sweep.wait().unwrap();
    let gone = eventually(Duration::from_secs(10), || {
        processes_of_run(&case_dir).is_empty() && shm_files(run_pid).is_empty()
    });
    assert!(
        gone,
        "left behind: {:?}, {:?}",
        processes_of_run(&case_dir),
        shm_files(run_pid)
    );
    let log = std::fs::read_to_string(case_dir.join("run.log")).unwrap_or_default();
    assert!(log.contains("is gone: stopping the run"), "{log}");
}
