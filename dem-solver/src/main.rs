//! `dem-solver`: run a DEM scene, check it, or convert a LAMMPS bed into one.

use clap::Parser;
use dem_solver::cli::{Cli, execute};

fn main() {
    let cli = Cli::parse();
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    if let Err(e) = execute(&cli, &mut out) {
        drop(out);
        eprintln!("dem-solver: {e}");
        std::process::exit(e.code());
    }
}
