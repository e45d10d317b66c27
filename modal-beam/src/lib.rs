//! A modal model of gleb's elastic strip: a uniform Euler-Bernoulli beam described by its
//! closed-form bending modes, each integrated exactly over a coupling step (or, opt-in, by
//! generalized-alpha, which staggered couplings with a heavy layer need). A second beam
//! participant beside fem-solver, written against the `interface` crate only.
//!
//! Modules, one responsibility each: [`ends`] (supports and the rigid motions they allow),
//! [`modes`] (characteristic roots and stable mass-normalized shapes), [`propagator`] (the
//! exact step of one damped mode under a load linear in time, and the opt-in
//! generalized-alpha step), [`loads`] (the scene's
//! `[[beam.loads]]` on the modes), [`config`] (the `[beam]` table), [`participant`] (the
//! coupling contract), [`quadrature`] (Gauss-Legendre for oscillating mode products).
//!
//! ```
//! let scene: toml::Table = r#"
//! [beam]
//! solver = "modal-beam"
//! length = 0.2
//! width = 0.01
//! thickness = 0.001
//! youngs_modulus = 70e9
//! density = 2700.0
//! elements = 40
//! ends = ["clamped", "clamped"]
//! modes = 8
//! "#.parse().unwrap();
//! let beam = modal_beam::from_scene_table("example", &scene, None).unwrap();
//! let f1 = beam.natural_frequencies_hz(1)[0];
//! assert!((f1 - 130.85).abs() < 0.01, "{f1}");
//! ```

use std::path::PathBuf;

use interface::scene::SceneError;

pub mod config;
pub mod ends;
pub mod loads;
pub mod modes;
pub mod participant;
pub mod propagator;
pub mod quadrature;

pub use config::ModalBeamConfig;
pub use ends::End;
pub use participant::ModalBeam;

/// A hash of the sources this crate is built from (its own and `interface`'s), set by
/// `build/source_id.rs`: reported in the handshake, so a coordinator that links this crate can
/// refuse a stale `modal-beam` executable.
pub const SOURCE_ID: u64 = match u64::from_str_radix(env!("GLEB_SOURCE_ID"), 16) {
    Ok(id) => id,
    Err(_) => 0,
};

/// Build the modal beam from a resolved scene: reads `[beam]` only (every other table is left
/// to its owner); `source` names the scene in errors, which name the field (`beam.modes`).
/// Keys that set only fem-solver's numerics (`scheme`, `rho_inf`, `mass`) are accepted and
/// ignored, and said so on stderr; `out_dir` receives frames and `modal-beam.json`.
///
/// The coordinator's solver registry and `modal-beam participant` both call this, so the
/// monolithic and the coupled mode build the same beam.
pub fn from_scene_table(
    source: &str,
    scene: &toml::Table,
    out_dir: Option<PathBuf>,
) -> Result<ModalBeam, SceneError> {
    let config = ModalBeamConfig::from_scene_table(source, scene)?;
    for (key, why) in config.ignored_keys() {
        eprintln!("modal-beam: {source}: beam.{key} is ignored: {why}");
    }
    Ok(ModalBeam::new(&config, out_dir))
}
