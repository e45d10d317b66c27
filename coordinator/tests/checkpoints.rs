//! Output you can trust: a checkpoint is verified before anything is restored (a truncated,
//! corrupted or foreign one is refused with a reason naming the file, exit status 2, before a
//! participant starts); an output folder that cannot be written is refused before the run
//! starts; a full disk stops the run with the file and the reason and keeps the last good
//! checkpoint.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use coordinator::checkpoint::Checkpoint;
use coordinator::{Mode, RunOptions, Scene};

/// A fresh, empty temporary folder for a test.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gleb-ckpt-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn coordinator(args: &[&str]) -> (Option<i32>, String, Duration) {
    let exe = coordinator::launch::find_executable("coordinator").unwrap();
    let start = Instant::now();
    let o = Command::new(exe).args(args).output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        start.elapsed(),
    )
}

/// The dummy scene with a checkpoint every 10 ms of its first 20 ms.
const SETS: [&str; 2] = ["duration=0.02", "output.checkpoint_interval=0.01"];

fn scene(extra: &[&str]) -> Scene {
    let sets: Vec<String> = SETS.iter().chain(extra).map(|s| s.to_string()).collect();
    Scene::load("dummy-oscillator", &sets).unwrap()
}

/// A checkpoint of the dummy scene, written in process.
fn good_checkpoint(name: &str) -> PathBuf {
    let out = temp_dir(name);
    let opts = RunOptions {
        mode: Mode::Monolithic,
        out: out.clone(),
        progress: false,
        restart: None,
    };
    coordinator::run(&scene(&[]), &opts).unwrap();
    let dir = out.join("checkpoint");
    assert!(Checkpoint::open(&dir, &scene(&[])).is_ok());
    assert!(!out.join("checkpoint.partial").exists() && !out.join("checkpoint.previous").exists());
    dir
}

/// Copy checkpoint `from` to a new folder, changed by `change`.
fn altered(from: &Path, name: &str, change: impl FnOnce(&Path)) -> PathBuf {
    let dir = temp_dir(name).join("checkpoint");
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["beam.state", "dem.state", "coordinator.state"] {
        std::fs::copy(from.join(f), dir.join(f)).unwrap();
    }
    change(&dir);
    dir
}

fn edit(path: &Path, f: impl FnOnce(&mut Vec<u8>)) {
    let mut b = std::fs::read(path).unwrap();
    f(&mut b);
    std::fs::write(path, b).unwrap();
}

#[test]
fn a_bad_checkpoint_is_refused_naming_the_file_before_any_participant_starts() {
    let good = good_checkpoint("good");
    let cases: Vec<(PathBuf, &[&str], String)> = vec![
        (
            altered(&good, "truncated-beam", |d| {
                edit(&d.join("beam.state"), |b| {
                    b.pop();
                })
            }),
            &[],
            "beam.state: truncated or extended".into(),
        ),
        (
            altered(&good, "corrupted-dem", |d| {
                edit(&d.join("dem.state"), |b| {
                    let at = b.len() / 2;
                    b[at] ^= 0x10;
                })
            }),
            &[],
            "dem.state: corrupted".into(),
        ),
        (
            altered(&good, "truncated-coordinator", |d| {
                edit(&d.join("coordinator.state"), |b| b.truncate(b.len() / 2))
            }),
            &[],
            "coordinator.state: bad snapshot: truncated or extended".into(),
        ),
        (
            altered(&good, "corrupted-coordinator", |d| {
                edit(&d.join("coordinator.state"), |b| {
                    let at = b.len() - 3;
                    b[at] ^= 1;
                })
            }),
            &[],
            "coordinator.state: bad snapshot: corrupted".into(),
        ),
        (
            altered(&good, "not-a-snapshot", |d| {
                std::fs::write(d.join("coordinator.state"), "plate_mass = 1.0\n").unwrap()
            }),
            &[],
            "coordinator.state: bad snapshot: not a gleb snapshot".into(),
        ),
        (
            altered(&good, "missing", |d| {
                std::fs::remove_file(d.join("dem.state")).unwrap()
            }),
            &[],
            "dem.state: No such file".into(),
        ),
        // Another scene: the oscillator's model changed.
        (
            good.clone(),
            &["dummy.plate_mass=2.0"],
            "written for another scene: its `dummy` differ".into(),
        ),
        (
            good.clone(),
            &["coupling.dt=2e-4"],
            "written for another scene: its `coupling` differ".into(),
        ),
    ];
    for (dir, sets, reason) in &cases {
        for mode in ["coupled", "monolithic"] {
            let out = temp_dir("restart-out");
            let mut args = vec![
                "run",
                "dummy-oscillator",
                "--quiet",
                "--mode",
                mode,
                "--set",
                "duration=0.04",
                "--restart",
                dir.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ];
            for s in *sets {
                args.extend(["--set", s]);
            }
            let (code, err, took) = coordinator(&args);
            assert_eq!(code, Some(2), "{reason} ({mode}): {err}");
            assert!(err.contains(reason.as_str()), "{reason} ({mode}): {err}");
            // Refused before a participant started: nothing was written but scene.toml.
            assert!(!out.join("timeseries.csv").exists(), "{reason} ({mode})");
            assert!(took < Duration::from_secs(5), "{reason} ({mode}): {took:?}");
        }
    }
    // What a restart may change: the duration, the output, the transport.
    let out = temp_dir("restart-ok");
    let dir = good.to_str().unwrap();
    let (code, err, _) = coordinator(&[
        "run",
        "dummy-oscillator",
        "--quiet",
        "--set",
        "duration=0.03",
        "--set",
        "output.interval=2e-3",
        "--set",
        "coupling.routing=\"coordinator\"",
        "--restart",
        dir,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
}

/// A read-only mount at `dir` (root: tmpfs; another user: the folder's write bits off), and
/// how to undo it; `None` if neither can be arranged here.
fn read_only(dir: &Path) -> Option<Box<dyn Fn()>> {
    std::fs::create_dir_all(dir).unwrap();
    let root = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| o.stdout.starts_with(b"0\n"));
    if root {
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "ro,size=64k", "tmpfs"])
            .arg(dir)
            .status()
            .is_ok_and(|s| s.success());
        let d = dir.to_path_buf();
        return ok.then(|| {
            Box::new(move || {
                let _ = Command::new("umount").arg(&d).status();
            }) as Box<dyn Fn()>
        });
    }
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o555)).unwrap();
    let d = dir.to_path_buf();
    Some(Box::new(move || {
        let _ = std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o755));
    }))
}

#[test]
fn an_output_folder_that_cannot_be_written_is_refused_before_the_run_starts() {
    let base = temp_dir("unwritable");
    // A folder below a regular file cannot even be created.
    std::fs::write(base.join("file"), "").unwrap();
    let below_a_file = base.join("file").join("out");
    let mut folders = vec![below_a_file];
    let ro = base.join("read-only");
    let undo = read_only(&ro);
    match &undo {
        Some(_) => folders.push(ro.clone()),
        None => eprintln!("note: cannot make a read-only folder here; that case is skipped"),
    }
    for out in &folders {
        for mode in ["coupled", "monolithic"] {
            let (code, err, took) = coordinator(&[
                "run",
                "dummy-oscillator",
                "--quiet",
                "--mode",
                mode,
                "--out",
                out.to_str().unwrap(),
            ]);
            assert_eq!(code, Some(2), "{}: {err}", out.display());
            assert!(
                err.contains(&format!(
                    "output folder {}: cannot be written",
                    out.display()
                )),
                "{err}"
            );
            assert!(took < Duration::from_secs(2), "{took:?}");
        }
    }
    if let Some(undo) = undo {
        undo();
    }
}

#[test]
fn a_full_disk_stops_the_run_and_keeps_the_last_good_checkpoint() {
    let root = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| o.stdout.starts_with(b"0\n"));
    let out = temp_dir("full-disk");
    // A 96 KiB disk: the scene, the first checkpoints and the first rows fit, a long run not.
    let mounted = root
        && Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=96k", "tmpfs"])
            .arg(&out)
            .status()
            .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!(
            "note: cannot mount a small tmpfs here (needs root); the full-disk case is skipped"
        );
        return;
    }
    let unmount = || {
        let _ = Command::new("umount").arg(&out).status();
    };
    let sets = [
        "duration=100.0",
        "output.interval=1e-4",
        "output.checkpoint_interval=0.005",
    ];
    let mut args = vec!["run", "dummy-oscillator", "--quiet"];
    for s in sets {
        args.extend(["--set", s]);
    }
    args.extend(["--out", out.to_str().unwrap()]);
    let (code, err, took) = coordinator(&args);
    let result = std::panic::catch_unwind(|| {
        assert_eq!(code, Some(1), "{err}");
        assert!(err.contains("No space left on device"), "{err}");
        assert!(
            err.contains(out.to_str().unwrap()),
            "the message names the file: {err}"
        );
        assert!(took < Duration::from_secs(60), "{took:?}");
        let scene = Scene::load(
            "dummy-oscillator",
            &sets.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
        )
        .unwrap();
        let kept = Checkpoint::open(&out.join("checkpoint"), &scene)
            .unwrap_or_else(|e| panic!("the last good checkpoint is not usable: {e}\n{err}"));
        assert!(kept.state.step > 0);
        assert!(
            !out.join("checkpoint.partial").exists(),
            "a partial checkpoint is left: {err}"
        );
        // The rows written stay readable: every complete line parses.
        let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
        let complete = text.lines().count() - usize::from(!text.ends_with('\n'));
        assert!(complete > 1);
        for line in text.lines().take(complete).skip(1) {
            assert!(line.split(',').all(|v| v.parse::<f64>().is_ok()), "{line}");
        }
    });
    unmount();
    if let Err(p) = result {
        std::panic::resume_unwind(p);
    }
}
