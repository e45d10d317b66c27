//! `lammps-dem`: the granular participant on LAMMPS.
//!
//! ```text
//! lammps-dem participant --scene FILE --domain PREFIX --name NAME [--out DIR] ...
//! lammps-dem script SCENE.toml     # the LAMMPS commands the scene becomes (no LAMMPS needed)
//! lammps-dem check SCENE.toml      # the layer's mass, disks and largest substep (JSON)
//! lammps-dem --version             # and whether it was built with LAMMPS (`coordinator solvers`)
//! ```

use std::process::ExitCode;

fn usage() -> ExitCode {
    eprintln!(
        "usage: lammps-dem participant --scene FILE --domain PREFIX --name NAME [--out DIR] \
         | lammps-dem script SCENE.toml | lammps-dem check SCENE.toml | lammps-dem --version"
    );
    ExitCode::from(2)
}

fn load(path: &str) -> Result<lammps_dem::translate::Plan, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let table: toml::Table = text.parse().map_err(|e| format!("{path}: {e}"))?;
    lammps_dem::translate::plan(path, &table).map_err(|e| e.to_string())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match (args.first().map(String::as_str), args.get(1)) {
        (Some("participant"), _) => participant(&args[1..]),
        (Some("--version"), None) => {
            // `coordinator solvers` reads the last words to tell a usable binary.
            println!(
                "lammps-dem {}, built {} LAMMPS",
                env!("CARGO_PKG_VERSION"),
                if cfg!(feature = "lammps") {
                    "with"
                } else {
                    "without"
                }
            );
            ExitCode::SUCCESS
        }
        (Some(cmd @ ("script" | "check")), Some(path)) if args.len() == 2 => match load(path) {
            Ok(plan) => {
                if cmd == "script" {
                    print!(
                        "{}# (atoms: {} disks, then one boundary particle per interface vertex)\n{}",
                        plan.box_commands([0.0; 2], [1.0; 2]),
                        plan.disks.len(),
                        plan.model_commands(f64::NAN)
                    );
                } else {
                    println!(
                        "{}",
                        serde_json::json!({
                            "disks": plan.disks.len(),
                            "total_mass": plan.total_mass(),
                            "substeps": plan.substeps,
                            "lammps": cfg!(feature = "lammps"),
                        })
                    );
                }
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("{e}");
                ExitCode::from(2)
            }
        },
        _ => usage(),
    }
}

/// Under `mpirun` the parent is mpirun, not the coordinator, which the participant's own
/// watchdog (`interface::ipc::watch_coordinator`, the parent against `GLEB_COORDINATOR_PID`)
/// takes for the coordinator's death. Watch the coordinator's pid here instead (exiting and
/// removing the run's shared memory when it is gone, as that watchdog does), and let that one
/// watch mpirun: the run stops when either goes.
#[cfg(feature = "lammps")]
#[allow(unsafe_code)]
fn watch_coordinator_across_mpirun(args: &[String]) {
    let var = interface::ipc::COORDINATOR_PID_ENV;
    let Some(pid) = std::env::var(var).ok().and_then(|v| v.parse::<u32>().ok()) else {
        return;
    };
    let domain = args
        .iter()
        .position(|a| a == "--domain")
        .and_then(|i| args.get(i + 1))
        .and_then(|d| interface::ipc::Domain::of_participant(d).ok());
    // SAFETY: called before MPI (or anything else) starts a thread: no other thread reads the
    // environment.
    unsafe { std::env::set_var(var, std::os::unix::process::parent_id().to_string()) };
    let proc = std::path::PathBuf::from(format!("/proc/{pid}"));
    let spawned = std::thread::Builder::new()
        .name("coordinator-watch-mpirun".into())
        .spawn(move || {
            while proc.exists() {
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            eprintln!("lammps-dem: the coordinator (pid {pid}) is gone; exiting");
            if let Some(d) = &domain {
                d.remove_leftovers();
            }
            std::process::exit(1);
        });
    if let Err(e) = spawned {
        eprintln!("lammps-dem: cannot start the coordinator watchdog: {e}");
    }
}

/// Serve the protocol (rank 0, or the only process), or follow rank 0 under `mpirun`.
#[cfg(feature = "lammps")]
fn participant(args: &[String]) -> ExitCode {
    use lammps_dem::{mpi, ranks};
    if mpi::launched() {
        watch_coordinator_across_mpirun(args);
        mpi::init();
    }
    let (rank, size) = mpi::rank_size();
    let code = if rank == 0 {
        let code = interface::ipc::participant_main(args, |source, table, out| {
            lammps_dem::from_scene_table(source, table, out).map(ranks::Leader::new)
        });
        if size > 1 {
            ranks::release();
        }
        code
    } else {
        // The same scene, built the same way; no transport, no output folder.
        let scene = args
            .iter()
            .position(|a| a == "--scene")
            .and_then(|i| args.get(i + 1));
        let built = scene
            .ok_or_else(|| "--scene is required".to_string())
            .and_then(|path| {
                let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
                let table: toml::Table = text.parse().map_err(|e| format!("{path}: {e}"))?;
                lammps_dem::from_scene_table(path, &table, None).map_err(|e| e.to_string())
            });
        match built {
            Ok(p) => ranks::follow(p),
            Err(e) => {
                eprintln!("lammps-dem rank {rank}: {e}");
                2
            }
        }
    };
    lammps_dem::finalize();
    ExitCode::from(code)
}

#[cfg(not(feature = "lammps"))]
fn participant(_args: &[String]) -> ExitCode {
    eprintln!(
        "lammps-dem was built without LAMMPS: rebuild with `cargo build -p lammps-dem --features \
         lammps` (Debian: apt-get install liblammps-dev)"
    );
    ExitCode::from(2)
}
