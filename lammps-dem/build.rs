//! Links `liblammps` (and Open MPI's `libmpi`) when the `lammps` feature is on (Debian's `liblammps-dev` puts it on the
//! default library path); nothing otherwise, so the workspace builds without LAMMPS.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_LAMMPS").is_some() {
        println!("cargo:rustc-link-lib=dylib=lammps");
        // The MPI LAMMPS is built with (Debian: Open MPI), for lammps-dem's own few calls.
        println!("cargo:rustc-link-lib=dylib=mpi");
    }
}
