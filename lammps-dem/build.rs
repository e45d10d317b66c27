//! Links `liblammps` when the `lammps` feature is on (Debian's `liblammps-dev` puts it on the
//! default library path); nothing otherwise, so the workspace builds without LAMMPS.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_LAMMPS").is_some() {
        println!("cargo:rustc-link-lib=dylib=lammps");
    }
}
