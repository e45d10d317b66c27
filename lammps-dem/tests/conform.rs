//! `coordinator conform --dem lammps-dem` on dem-solver's conformance scene without its rolling
//! resistance (which lammps-dem refuses), over iceoryx2 as a coupled run starts it. Needs the
//! `lammps` feature and the coordinator executable beside this test (`cargo build -p
//! coordinator`).
#![cfg(feature = "lammps")]

use std::path::PathBuf;
use std::process::Command;

fn coordinator_exe() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(|d| d.parent()).unwrap();
    let c = dir.join("coordinator");
    assert!(
        c.is_file(),
        "{} is missing: build it first (cargo build -p coordinator)",
        c.display()
    );
    c
}

#[test]
fn lammps_dem_passes_the_granular_conformance_suite() {
    let dir = std::env::temp_dir().join(format!("lammps-dem-conform-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text =
        dem_solver::CONFORMANCE_SCENE.replace("rolling_friction = 0.05", "rolling_friction = 0.0");
    let scene = dir.join("conformance.toml");
    std::fs::write(&scene, &text).unwrap();
    let plan = lammps_dem::translate::plan("conformance.toml", &text.parse().unwrap()).unwrap();
    let out = Command::new(coordinator_exe())
        .arg("conform")
        .arg("--dem")
        .arg(env!("CARGO_BIN_EXE_lammps-dem"))
        .arg("--scene")
        .arg(&scene)
        .arg("--layer-mass")
        .arg(plan.total_mass().to_string())
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "conform failed: {stdout}");
    assert!(stdout.contains(" 0 failed"), "{stdout}");
    assert!(!stdout.contains("FAIL"), "{stdout}");
    std::fs::remove_dir_all(&dir).ok();
}
