//! Reference strips and scene builders shared by the validation tests.
#![allow(dead_code)]

use modal_beam::{End, ModalBeam};

/// The reference strip of the tests (fem-solver's: L = 0.5 m, b = 50 mm, h = 3 mm, aluminium).
pub const LENGTH: f64 = 0.5;
pub const WIDTH: f64 = 0.05;
pub const THICKNESS: f64 = 0.003;
pub const E: f64 = 70e9;
pub const RHO: f64 = 2700.0;

pub fn ei() -> f64 {
    E * WIDTH * THICKNESS.powi(3) / 12.0
}

pub fn mu() -> f64 {
    RHO * WIDTH * THICKNESS
}

/// Every ordered pair of end conditions.
pub fn all_ends() -> Vec<[End; 2]> {
    End::ALL
        .iter()
        .flat_map(|&l| End::ALL.iter().map(move |&r| [l, r]))
        .collect()
}

/// The `[beam]` table of the reference strip with `extra` lines appended.
pub fn scene(ends: [End; 2], modes: usize, extra: &str) -> String {
    format!(
        "[beam]\nsolver = \"modal-beam\"\nlength = {LENGTH}\nwidth = {WIDTH}\nthickness = {THICKNESS}\n\
         youngs_modulus = {E}\ndensity = {RHO}\nelements = 20\nends = [\"{}\", \"{}\"]\nmodes = {modes}\n{extra}\n",
        ends[0].name(),
        ends[1].name()
    )
}

pub fn build(text: &str) -> ModalBeam {
    let table: toml::Table = text.parse().expect("test scene parses");
    modal_beam::from_scene_table("test", &table, None).expect("test scene is valid")
}

pub fn beam(ends: [End; 2], modes: usize, extra: &str) -> ModalBeam {
    build(&scene(ends, modes, extra))
}
