//! A run is private: a stray process of the same user that finds a run's shared-memory prefix
//! (it is on the participants' command lines) and tries to join it is refused and the run stops
//! cleanly; a participant started without the run's secret does not start; the run's files are
//! for its user only.

use std::os::unix::fs::PermissionsExt;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use gleb_tests::process::{children_of, eventually, processes_of_run, runs, shm_files};
use gleb_tests::temp_dir;

const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/small-layer.toml");

fn coordinator_exe() -> std::path::PathBuf {
    coordinator::launch::find_executable("coordinator").unwrap()
}

/// The value of `flag` on a NUL-separated command line.
fn flag(cmdline: &str, flag: &str) -> Option<String> {
    let args: Vec<&str> = cmdline.split('\0').collect();
    args.iter()
        .position(|a| *a == flag)
        .and_then(|i| args.get(i + 1))
        .map(|s| s.to_string())
}

/// A dummy granular participant started by hand into `domain` as `dem`, with `secret` in its
/// environment (or none).
fn stray(domain: &str, secret: Option<&str>, dir: &std::path::Path) -> Command {
    let scene = coordinator::Scene::load("dummy-oscillator", &[]).unwrap();
    let file = scene.write_to(dir).unwrap();
    let mut c = Command::new(coordinator_exe());
    c.args(["participant", "--kind", "dummy-layer", "--scene"])
        .arg(file)
        .args(["--domain", domain, "--name", "dem", "--out"])
        .arg(dir)
        .env_remove("GLEB_RUN_SECRET")
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if let Some(s) = secret {
        c.env("GLEB_RUN_SECRET", s);
    }
    c
}

#[test]
fn a_stray_process_that_tries_to_join_a_run_is_refused_and_the_run_stops_cleanly() {
    // The DEM builds and settles 2000 disks for many seconds: the window in which its services
    // exist and nobody has opened them yet, the one a stray could take.
    let out = temp_dir("privacy-run");
    let run = Command::new(coordinator_exe())
        // Settle afresh: the set-up's length is what the test needs.
        .env("GLEB_PACKING_CACHE", "off")
        .args([
            "run",
            SCENE,
            "--quiet",
            "--set",
            "dem.packing.layers=100",
            "--out",
        ])
        .arg(&out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = run.id();
    assert!(eventually(Duration::from_secs(30), || children_of(pid)
        .len()
        == 2));
    let (_, beam_cmd) = children_of(pid)
        .into_iter()
        .find(|(_, c)| runs(c, "fem-solver"))
        .unwrap();
    let domain = flag(&beam_cmd, "--domain").unwrap();
    // The secret is not on any command line.
    for (_, c) in children_of(pid) {
        assert!(!c.contains("SECRET") && !c.contains("secret"), "{c}");
    }
    // Every file of the run is its user's only.
    let files = shm_files(pid);
    assert!(!files.is_empty());
    for f in &files {
        let Ok(meta) = std::fs::metadata(f) else {
            continue;
        };
        let mode = meta.permissions().mode();
        assert_eq!(mode & 0o077, 0, "{f}: mode {mode:o}");
    }

    // Without the secret a participant does not start at all.
    let dir = temp_dir("privacy-stray");
    let o = stray(&domain, None, &dir).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("GLEB_RUN_SECRET is not set"), "{err}");

    // With a guessed secret it starts, opens the DEM's services before the real DEM does, and
    // is refused: the run stops at once, naming the stray's pid.
    let mut intruder = stray(&domain, Some("12345678"), &dir).spawn().unwrap();
    let started = Instant::now();
    let output = run.wait_with_output().unwrap();
    let took = started.elapsed();
    let err = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{err}");
    assert!(
        err.contains("a process outside the run joined its services (pid ")
            && err.contains("opened `gleb/dem/"),
        "{err}"
    );
    assert!(
        took < Duration::from_secs(5),
        "refused after {took:?}: {err}"
    );
    let _ = intruder.kill();
    let _ = intruder.wait();
    assert!(
        eventually(Duration::from_secs(2), || processes_of_run(&out).is_empty()),
        "processes left: {:?}",
        processes_of_run(&out)
    );
    assert!(
        eventually(Duration::from_secs(2), || shm_files(pid).is_empty()),
        "{:?}",
        shm_files(pid)
    );
}
