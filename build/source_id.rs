//! Build script shared by the participant crates (`build = "../build/source_id.rs"`).
//!
//! It sets `GLEB_SOURCE_ID`, a hash of the sources the package is built from: its own `src/` and
//! `Cargo.toml`, and those of the `interface` crate beside it. A participant executable reports
//! the hash in the handshake, and the coordinator compares it with the hash of the solver code
//! it links itself, so an executable left over from older sources (one that `cargo test -p ...`
//! did not rebuild) is refused instead of silently running old code.

use std::hash::{DefaultHasher, Hash, Hasher};
use std::path::{Path, PathBuf};

fn collect(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_dir() {
        let Ok(entries) = std::fs::read_dir(path) else {
            return;
        };
        for entry in entries.flatten() {
            collect(&entry.path(), out);
        }
    } else if path.is_file() {
        out.push(path.to_path_buf());
    }
}

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let interface = manifest.join("../interface");
    let roots = [
        manifest.join("src"),
        manifest.join("Cargo.toml"),
        interface.join("src"),
        interface.join("Cargo.toml"),
    ];
    let mut files = Vec::new();
    for root in &roots {
        println!("cargo:rerun-if-changed={}", root.display());
        collect(root, &mut files);
    }
    // Paths relative to the workspace, so the hash does not depend on where it lives.
    let workspace = manifest.join("..").canonicalize().unwrap_or_default();
    let mut named: Vec<(String, PathBuf)> = files
        .into_iter()
        .filter_map(|f| {
            let canonical = f.canonicalize().ok()?;
            let relative = canonical
                .strip_prefix(&workspace)
                .ok()?
                .display()
                .to_string();
            Some((relative, canonical))
        })
        .collect();
    named.sort();
    named.dedup();
    let mut hasher = DefaultHasher::new();
    for (relative, path) in &named {
        relative.hash(&mut hasher);
        std::fs::read(path).unwrap_or_default().hash(&mut hasher);
    }
    println!("cargo:rustc-env=GLEB_SOURCE_ID={:016x}", hasher.finish());
}
