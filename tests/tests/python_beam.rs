//! The Python beam participant of `examples/python-beam` (written from docs/protocol.md with the
//! iceoryx2 PyPI package) through the conformance suite and a short coupled run with the dummy
//! layer. Needs `python3` and the package: without them the test says on stderr that it is
//! skipped and why (it fails instead when `GLEB_REQUIRE_PYTHON=1`, as in CI).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use coordinator::conform::{self, BeamCase, Status};
use coordinator::{Mode, Scene};
use gleb_tests::{Series, run_scene, temp_dir};

fn example() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/python-beam")
}

/// Say it is skipped, where the test's output capture cannot hide it, or fail if required.
fn skip(why: &str) {
    if std::env::var("GLEB_REQUIRE_PYTHON").as_deref() == Ok("1") {
        panic!("the Python beam test is required (GLEB_REQUIRE_PYTHON=1) but: {why}");
    }
    let _ = writeln!(
        std::io::stderr(),
        "python_beam: SKIPPED: {why} (set GLEB_REQUIRE_PYTHON=1 to make this a failure)"
    );
}

/// The virtual environment with the example's requirements: `GLEB_PYTHON_BEAM_VENV`, or one
/// made (once) under the target folder.
fn venv() -> Result<PathBuf, String> {
    let dir = match std::env::var_os("GLEB_PYTHON_BEAM_VENV") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("python-beam-venv"),
    };
    let python = dir.join("bin/python");
    let works = |p: &Path| {
        Command::new(p)
            .args(["-c", "import iceoryx2"])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if works(&python) {
        return Ok(dir);
    }
    let made = Command::new("python3")
        .args(["-m", "venv"])
        .arg(&dir)
        .output()
        .map_err(|e| format!("no python3 ({e})"))?;
    if !made.status.success() {
        return Err(format!(
            "python3 -m venv failed: {}",
            String::from_utf8_lossy(&made.stderr).trim()
        ));
    }
    let installed = Command::new(dir.join("bin/pip"))
        .args(["install", "--quiet", "--disable-pip-version-check", "-r"])
        .arg(example().join("requirements.txt"))
        .output()
        .map_err(|e| format!("cannot run pip: {e}"))?;
    if !installed.status.success() || !works(&python) {
        let err = String::from_utf8_lossy(&installed.stderr);
        let tail: Vec<&str> = err.lines().rev().take(3).collect();
        return Err(format!(
            "pip install -r requirements.txt failed: {}",
            tail.join(" | ")
        ));
    }
    Ok(dir)
}

/// An executable that runs the example with the virtual environment `venv`.
fn launcher(venv: &Path, dir: &Path) -> PathBuf {
    let path = dir.join("python-beam");
    std::fs::write(
        &path,
        format!(
            "#!/bin/sh\nexec {} {} \"$@\"\n",
            venv.join("bin/python").display(),
            example().join("beam.py").display()
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

#[test]
fn the_python_beam_conforms_and_couples() {
    let venv = match venv() {
        Ok(v) => v,
        Err(why) => return skip(&why),
    };
    let dir = temp_dir("python-beam");
    let exe = launcher(&venv, &dir);
    let exe = exe.to_str().unwrap();

    let scene = Scene::from_text("python-conformance", conform::DEFAULT_BEAM_SCENE, &[]).unwrap();
    let report = conform::beam_process(exe, &scene, &dir.join("conform"), &BeamCase::new(1e-4))
        .expect("the suite runs");
    assert!(report.passed(), "python beam:\n{report}");
    assert_eq!(
        report
            .get("protocol.routed-equals-unrouted")
            .map(|c| c.status),
        Some(Status::Skip),
        "it declares no routes capability"
    );
    assert_eq!(
        report.get("protocol.clean-exit").map(|c| c.status),
        Some(Status::Pass)
    );

    // A short coupled run with the dummy layer pressed onto it.
    let file = dir.join("coupled.toml");
    let dummy = "[dummy]\nplate_mass = 1.0\nplate_stiffness = 4.0e4\nlayer_mass = 0.05\n\
                 contact_stiffness = 1.0e5\ngravity = -9.81\nheight = -1e-6\n";
    std::fs::write(&file, format!("{}{dummy}", conform::DEFAULT_BEAM_SCENE)).unwrap();
    let out = dir.join("run");
    let sets = [
        format!("beam.solver=\"{exe}\""),
        "dem.solver=\"dummy-layer\"".to_string(),
        "dem.substeps=10".to_string(),
    ];
    let s = run_scene(file.to_str().unwrap(), Mode::Coupled, &out, &sets, None);
    assert_eq!(s["steps"], 100);
    assert_eq!(s["routing"], "coordinator");
    assert!(
        s["routing_fallback"]
            .as_str()
            .is_some_and(|w| w.contains("python-beam")),
        "{}",
        s["routing_fallback"]
    );
    assert_eq!(s["participants"]["beam"]["solver"], "python-beam");
    let series = Series::read(&out);
    let w = series.col("beam.w_mid");
    assert_eq!(w.len(), 100);
    assert!(
        *w.last().unwrap() < 0.0,
        "the layer pushes the strip down: {w:?}"
    );
    // The impulse the beam took is the one the layer gave.
    assert_eq!(s["impulse_to_beam_ns"], s["impulse_from_dem_ns"]);
    assert!(
        s["figures"]["beam"]["first_frequency_hz"]
            .as_f64()
            .is_some(),
        "python-beam.json is read into the summary"
    );
}
