//! `dem-solver`: run a DEM scene, check it, or convert a LAMMPS bed into one.

use clap::Parser;
use dem_solver::cli::{Cli, execute};

fn main() {
    // Started by the coordinator: serve the layer over iceoryx2 (see `interface::ipc`).
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("participant") {
        if std::env::var(dem_solver::packing::PROGRESS_ENV).is_ok_and(|v| v == "1") {
            dem_solver::packing::PROGRESS.store(true, std::sync::atomic::Ordering::Relaxed);
        }
        let code = interface::ipc::participant_main(
            &args[1..],
            dem_solver::coupled_scene::from_scene_table,
        );
        std::process::exit(i32::from(code));
    }
    let cli = Cli::parse();
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    if let Err(e) = execute(&cli, &mut out) {
        drop(out);
        eprintln!("dem-solver: {e}");
        std::process::exit(e.code());
    }
}
