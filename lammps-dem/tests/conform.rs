//! `coordinator conform --dem lammps-dem` on dem-solver's conformance scene without its rolling
//! resistance (which lammps-dem refuses), over iceoryx2 as a coupled run starts it. Needs the
//! `lammps` feature and the coordinator executable beside this test (`cargo build -p
//! coordinator`).
#![cfg(feature = "lammps")]

mod common;

use std::process::Command;

/// Run the suite on `dem` (the registered name, or an executable's path, which needs the layer's
/// mass given) in a fresh folder `tag`; returns its stdout after checking it passed.
fn conform(tag: &str, dem: &std::path::Path) -> String {
    let dir = std::env::temp_dir().join(format!("lammps-dem-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text =
        dem_solver::CONFORMANCE_SCENE.replace("rolling_friction = 0.05", "rolling_friction = 0.0");
    let scene = dir.join("conformance.toml");
    std::fs::write(&scene, &text).unwrap();
    let plan = lammps_dem::translate::plan("conformance.toml", &text.parse().unwrap()).unwrap();
    let mut cmd = Command::new(common::coordinator_exe());
    cmd.arg("conform")
        .arg("--dem")
        .arg(dem)
        .arg("--scene")
        .arg(&scene);
    if dem.is_file() {
        cmd.arg("--layer-mass").arg(plan.total_mass().to_string());
    }
    let out = cmd.arg("--out").arg(dir.join("out")).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "conform failed: {stdout}");
    assert!(stdout.contains(" 0 failed"), "{stdout}");
    // The registry or --layer-mass told the suite the layer's mass.
    assert!(
        stdout.contains(&format!("layer mass {:.6e} kg", plan.total_mass())),
        "{stdout}"
    );
    assert!(!stdout.contains("FAIL"), "{stdout}");
    std::fs::remove_dir_all(&dir).ok();
    stdout.into_owned()
}

/// The number after `marker` on the line of `check`.
fn figure(out: &str, check: &str, marker: &str) -> f64 {
    let line = out.lines().find(|l| l.contains(check)).unwrap();
    let rest = &line[line.find(marker).unwrap() + marker.len()..];
    rest.split_whitespace().next().unwrap().parse().unwrap()
}

/// By name, as the registry starts it (the executable beside the coordinator, this test's).
#[test]
fn lammps_dem_passes_the_granular_conformance_suite() {
    conform("conform", std::path::Path::new("lammps-dem"));
}

/// On two MPI ranks (`mpirun -np 2`, started through a two-line script as a scene would name it)
/// the suite passes too, and the figures agree with one rank's: they differ only where the ranks
/// sum in another order, which the layer's dynamics amplify over the suite's 1300 windows
/// (measured: 0.3 % on the weight's offset, 6 % on the landing impulse's; bounds 5 % and 20 %).
#[test]
fn two_ranks_pass_and_agree_with_one() {
    let Some(mpirun) = common::mpirun() else {
        println!("two-rank conformance skipped: no mpirun on PATH (apt-get install openmpi-bin)");
        return;
    };
    let dir = std::env::temp_dir().join(format!("lammps-dem-np2-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let script = common::two_rank_script(&dir, &mpirun);
    let two = conform("conform-np2", &script);
    let one = conform(
        "conform-np1",
        std::path::Path::new(env!("CARGO_BIN_EXE_lammps-dem")),
    );
    for (check, marker, tol) in [
        ("physics.rest-force-balances-weight", "off by ", 0.05),
        ("physics.force-window-averaged", "times the time by ", 0.2),
    ] {
        let (a, b) = (figure(&one, check, marker), figure(&two, check, marker));
        println!("{check}: off by {a:e} on 1 rank, {b:e} on 2");
        assert!(
            (a - b).abs() <= tol * a.abs(),
            "{check}: {a:e} on 1 rank, {b:e} on 2"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
