//! What the LAMMPS tests that drive the coordinator share: its executable, and lammps-dem on two
//! MPI ranks as a scene names it (a two-line script that `exec`s `mpirun`).
#![allow(dead_code)] // each test file uses what it needs

use std::path::{Path, PathBuf};

/// The coordinator beside this test, whose lammps-dem is this test's (built with LAMMPS).
pub fn coordinator_exe() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(|d| d.parent()).unwrap();
    let c = dir.join("coordinator");
    assert!(
        c.is_file(),
        "{} is missing: build it first (cargo build -p coordinator)",
        c.display()
    );
    assert_eq!(
        dir.join("lammps-dem"),
        PathBuf::from(env!("CARGO_BIN_EXE_lammps-dem"))
    );
    c
}

/// `mpirun` on `PATH`, if there is one.
pub fn mpirun() -> Option<PathBuf> {
    std::env::var_os("PATH").and_then(|p| {
        std::env::split_paths(&p)
            .map(|d| d.join("mpirun"))
            .find(|m| m.is_file())
    })
}

/// Writes `dir/lammps-dem-np2`, lammps-dem on two ranks under `mpirun`, and returns its path.
pub fn two_rank_script(dir: &Path, mpirun: &Path) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let script = dir.join("lammps-dem-np2");
    std::fs::write(
        &script,
        format!(
            "#!/bin/sh\nexec {} --allow-run-as-root --oversubscribe --mca mpi_yield_when_idle 1 \
             -np 2 {} \"$@\"\n",
            mpirun.display(),
            env!("CARGO_BIN_EXE_lammps-dem")
        ),
    )
    .unwrap();
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    script
}
