//! Built-in scenes, runnable by name (`coordinator run NAME`) and listed by `coordinator scenes`.
//!
//! The gleb-* scenes share one system (`scenes/gleb-base.toml`); each adds its own duration,
//! loads and `[study]`. A scene is its base merged with its own table (tables merge key by key,
//! arrays of tables such as `[[beam.loads]]` are appended), so the system is written once.

/// A built-in scene: its name, a one-line description, an optional base and its own TOML text.
pub struct Builtin {
    /// The name to run it by.
    pub name: &'static str,
    /// What it shows.
    pub about: &'static str,
    /// The shared system it builds on.
    pub base: Option<&'static str>,
    /// The scene's own keys.
    pub toml: &'static str,
}

const GLEB: &str = include_str!("../scenes/gleb-base.toml");

/// Every built-in scene.
pub const SCENES: &[Builtin] = &[
    Builtin {
        name: "gleb-settle",
        about: "a random polydisperse layer settles on a clamped aluminium strip; static deflection and wall load",
        base: Some(GLEB),
        toml: include_str!("../scenes/gleb-settle.toml"),
    },
    Builtin {
        name: "gleb-free-vibration",
        about: "the layer-loaded strip released from a push-up: first frequency against the mass-loaded beam (the default)",
        base: Some(GLEB),
        toml: include_str!("../scenes/gleb-free-vibration.toml"),
    },
    Builtin {
        name: "gleb-bending",
        about: "quasi-static push-up at midspan and release: force-deflection, bending stiffness, force chains",
        base: Some(GLEB),
        toml: include_str!("../scenes/gleb-bending.toml"),
    },
    Builtin {
        name: "gleb-forced-vibration",
        about: "the layer-loaded strip driven at midspan by a stepped sine across its first resonance, at three amplitudes: resonance curves against the mass-loaded beam",
        base: Some(GLEB),
        toml: include_str!("../scenes/gleb-forced-vibration.toml"),
    },
    Builtin {
        name: "hard-heavy-layer",
        about: "hard case: steel shot 50 times the strip's mass (added-mass instability of staggered coupling)",
        base: None,
        toml: include_str!("../scenes/hard-heavy-layer.toml"),
    },
    Builtin {
        name: "hard-stiff-contacts",
        about: "hard case: the paper's layer with 2e6 N/m contacts, 500 DEM substeps per coupling step",
        base: Some(GLEB),
        toml: include_str!("../scenes/hard-stiff-contacts.toml"),
    },
    Builtin {
        name: "hard-impact",
        about: "hard case: a 5 mm steel disk dropped at 3 m/s; the impact lasts about one coupling step",
        base: None,
        toml: include_str!("../scenes/hard-impact.toml"),
    },
    Builtin {
        name: "hard-thick-layer",
        about: "hard case: 30 rows of sand, about 39 times the strip's mass",
        base: Some(GLEB),
        toml: include_str!("../scenes/hard-thick-layer.toml"),
    },
    Builtin {
        name: "hard-undamped",
        about: "hard case: the default system with Newmark, no numerical dissipation in the beam",
        base: Some(GLEB),
        toml: include_str!("../scenes/hard-undamped.toml"),
    },
    Builtin {
        name: "hard-cantilever",
        about: "hard case: the layer on a clamped-free strip, grains sliding off its tip",
        base: None,
        toml: include_str!("../scenes/hard-cantilever.toml"),
    },
    Builtin {
        name: "dummy-oscillator",
        about: "solver dummies: a lumped mass on a spring-supported plate (two-mass oscillator with a closed form)",
        base: None,
        toml: include_str!("../scenes/dummy-oscillator.toml"),
    },
];

/// Merge `over` into `base`: tables key by key, arrays of tables appended, other values replaced.
pub fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (Some(toml::Value::Array(b)), toml::Value::Array(o))
                if o.iter().all(toml::Value::is_table) && b.iter().all(toml::Value::is_table) =>
            {
                b.extend(o)
            }
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// The full TOML text of the built-in scene `name`.
pub fn find(name: &str) -> Option<String> {
    let s = SCENES.iter().find(|s| s.name == name)?;
    let own: toml::Table = s.toml.parse().expect("built-in scenes are valid TOML");
    let mut table: toml::Table = match s.base {
        Some(base) => base.parse().expect("built-in scenes are valid TOML"),
        None => toml::Table::new(),
    };
    merge(&mut table, own);
    Some(toml::to_string(&table).expect("a table serializes"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses_and_merges() {
        for s in SCENES {
            let text = find(s.name).unwrap();
            let t: toml::Table = text.parse().unwrap();
            assert!(t.contains_key("duration"), "{}", s.name);
        }
        let fv: toml::Table = find("gleb-free-vibration").unwrap().parse().unwrap();
        assert_eq!(fv["beam"]["loads"].as_array().unwrap().len(), 1);
        assert_eq!(fv["beam"]["length"].as_float(), Some(0.2));
        assert_eq!(fv["dem"]["substeps"].as_integer(), Some(50));
    }
}
