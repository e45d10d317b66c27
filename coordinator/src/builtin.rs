//! Built-in scenes, runnable by name (`coordinator run NAME`) and listed by `coordinator scenes`.

/// A built-in scene: its name, a one-line description, and its TOML text.
pub struct Builtin {
    /// The name to run it by.
    pub name: &'static str,
    /// What it shows.
    pub about: &'static str,
    /// The scene file.
    pub toml: &'static str,
}

/// Every built-in scene.
pub const SCENES: &[Builtin] = &[Builtin {
    name: "dummy-oscillator",
    about: "solver dummies: a lumped mass on a spring-supported plate (two-mass oscillator with a closed form)",
    toml: include_str!("../scenes/dummy-oscillator.toml"),
}];

/// The TOML text of the built-in scene `name`.
pub fn find(name: &str) -> Option<&'static str> {
    SCENES.iter().find(|s| s.name == name).map(|s| s.toml)
}
