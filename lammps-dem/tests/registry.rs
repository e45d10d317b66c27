//! lammps-dem as a registered solver: `coordinator solvers` says the executable beside it was
//! built with LAMMPS, a scene chooses it by name (`dem.solver = "lammps-dem"`) and runs coupled
//! with the handshake's source check and the guard's overlap check, and the monolithic mode
//! refuses it naming the field. Needs the `lammps` feature and the coordinator executable
//! beside this test (`cargo build -p coordinator`).
#![cfg(feature = "lammps")]

mod common;

use std::process::{Command, Output};

const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../tests/scenes/small-layer.toml"
);

fn coordinator(args: &[&str]) -> Output {
    Command::new(common::coordinator_exe())
        .args(args)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn coordinator_solvers_lists_lammps_dem_built_with_lammps() {
    let o = coordinator(&["solvers"]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let at = out.find("lammps-dem ").expect("listed");
    let next = out[at..].lines().nth(1).unwrap();
    assert!(next.ends_with("lammps-dem: built with LAMMPS"), "{out}");
}

#[test]
fn a_scene_runs_lammps_dem_by_name_coupled_and_not_monolithic() {
    let dir = std::env::temp_dir().join(format!("lammps-dem-by-name-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("run");
    let out_s = out.to_str().unwrap();
    // 50 windows of the small layer without its rolling resistance.
    let set = [
        "--set",
        "dem.solver=\"lammps-dem\"",
        "--set",
        "dem.contact.rolling_friction=0.0",
        "--set",
        "duration=7.5e-3",
    ];
    let mut args = vec!["run", SCENE, "--quiet", "--out", out_s];
    args.extend(set);
    let o = coordinator(&args);
    assert!(o.status.success(), "{}", text(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let checks = &summary["stability"]["checks"];
    println!("guard checks on lammps-dem: {checks}");
    assert!(
        checks.as_array().unwrap().iter().any(|c| c == "overlap"),
        "{summary:#}"
    );
    let series = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let head = series.lines().next().unwrap();
    for c in ["dem.stored_energy", "dem.max_overlap_ratio"] {
        assert!(head.split(',').any(|h| h == c), "{c} missing: {head}");
    }
    // LAMMPS wrote its log into the participant's folder: it ran.
    assert!(
        std::fs::read_dir(&out)
            .unwrap()
            .flatten()
            .any(|e| { e.path().join("lammps.log").is_file() || e.file_name() == "lammps.log" })
    );

    let mono = dir.join("mono");
    let mut args = vec![
        "run",
        SCENE,
        "--quiet",
        "--mode",
        "monolithic",
        "--out",
        mono.to_str().unwrap(),
    ];
    args.extend(set);
    let o = coordinator(&args);
    let err = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for part in [
        "small-layer.toml",
        "dem.solver",
        "does not link LAMMPS",
        "--mode coupled",
    ] {
        assert!(err.contains(part), "{part}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
