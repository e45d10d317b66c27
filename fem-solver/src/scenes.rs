//! Built-in scenes of the command line (`fem-solver scenes`, `fem-solver builtin NAME`): the
//! CalculiX reference strip of `tests/data/README.md` in its three analyses.

/// The `[beam]` table of the CalculiX reference strip (`tests/data/README.md`), 0.5 m x 50 mm x
/// 3 mm aluminium clamped at both ends, without its mesh (`elements`). A macro so that scene
/// texts can `concat!` it; every test and scene that needs the reference strip starts from it.
#[macro_export]
macro_rules! reference_strip {
    () => {
        "[beam]\nlength = 0.5\nwidth = 0.05\nthickness = 0.003\nyoungs_modulus = 70e9\n\
         density = 2700.0\nends = [\"clamped\", \"clamped\"]\n"
    };
}

/// The reference data's load: 10 N up at midspan.
macro_rules! MIDSPAN_LOAD {
    () => {
        "\n[[beam.loads]]\nkind = \"point\"\nx = 0.25\nfy = 10.0\n"
    };
}

/// The reference strip on 40 elements under the reference data's load.
macro_rules! LOADED_STRIP {
    () => {
        concat!(reference_strip!(), "elements = 40\n", MIDSPAN_LOAD!())
    };
}

/// [`reference_strip!`] on its 40 elements.
pub const REFERENCE_STRIP: &str = concat!(reference_strip!(), "elements = 40\n");

/// A built-in scene: name, one-line description and TOML text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BuiltinScene {
    /// The name on the command line.
    pub name: &'static str,
    /// What it shows.
    pub description: &'static str,
    /// The scene file.
    pub toml: &'static str,
}

/// Every built-in scene.
pub const SCENES: [BuiltinScene; 3] = [
    BuiltinScene {
        name: "cc-free-vibration",
        description: "clamped-clamped strip released from its deflection under 10 N at midspan; \
                      midspan w(t) over 0.08 s (compare transient_EB_modal_cc.csv)",
        toml: concat!(
            LOADED_STRIP!(),
            r#"
[analysis]
kind = "transient"
probes = [0.25]
duration = 0.08
dt = 2e-5
scheme = "newmark"
output_interval = 4e-4
start = "static"
"#
        ),
    },
    BuiltinScene {
        name: "cc-static-point",
        description: "clamped-clamped strip, 10 N up at midspan: w = PL^3/192EI = 0.8267 mm",
        toml: concat!(
            LOADED_STRIP!(),
            r#"
[analysis]
kind = "static"
probes = [0.125, 0.25]
"#
        ),
    },
    BuiltinScene {
        name: "cc-modal",
        description: "clamped-clamped strip, first five bending frequencies (62.81, 173.1, 339.4, \
                      561.1, 838.1 Hz in Euler-Bernoulli theory)",
        toml: concat!(
            reference_strip!(),
            r#"elements = 40

[analysis]
kind = "modal"
modes = 5
"#
        ),
    },
];

/// The scene named `name`.
pub fn find(name: &str) -> Option<&'static BuiltinScene> {
    SCENES.iter().find(|s| s.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SceneFile;

    #[test]
    fn every_builtin_scene_parses_and_validates() {
        for s in &SCENES {
            let scene: SceneFile = interface::scene::parse_toml(s.name, s.toml).unwrap();
            scene.validate().unwrap();
        }
    }
}
