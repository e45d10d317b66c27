//! Which table of a scene owns which key, and where the keys of the first layout went.
//!
//! A scene has one table per owner: `[coupling]`, `[output]` and `[guard]` are the coordinator's,
//! `[dem]` the granular participant's, `[beam]` the beam participant's, `[study]` the post
//! processing's, `[dummy]` the solver dummies'. The values both solvers need (`depth`, `gravity`)
//! and the simulated time (`duration`) are stated once, at the top. The first layout let the DEM
//! own the top of the file and the beam keep knobs in `[coupling]`; [`check`] refuses such a file
//! with every move listed, and [`migrate`] rewrites it.

use interface::scene::FieldError;

/// The top-level keys of a scene and what each is.
pub const ROOT_KEYS: [(&str, &str); 10] = [
    ("duration", "the simulated time, s"),
    ("depth", "the out-of-plane depth both solvers use, m"),
    ("gravity", "the gravity both solvers use, m/s^2"),
    (
        "coupling",
        "the coordinator's coupling step, scheme and transport",
    ),
    ("dem", "the granular participant's table"),
    ("beam", "the beam participant's table"),
    ("output", "what the output folder gets and how often"),
    ("guard", "the stability guard's thresholds"),
    (
        "study",
        "the experiment whose figures are computed after the run",
    ),
    ("dummy", "the solver dummies' parameters"),
];

/// Keys of the first layout (dotted paths) and where each lives now; `None`: removed.
const MOVED: [(&str, Option<&str>); 13] = [
    ("contact", Some("dem.contact")),
    ("packing", Some("dem.packing")),
    ("particles", Some("dem.particles")),
    ("walls", Some("dem.walls")),
    ("skin", Some("dem.skin")),
    ("coupling.dem_substeps", Some("dem.substeps")),
    ("coupling.dem_solver", Some("dem.solver")),
    ("coupling.beam_solver", Some("beam.solver")),
    (
        "coupling.samples_per_element",
        Some("beam.samples_per_element"),
    ),
    ("coupling.beam_scheme", Some("beam.scheme")),
    ("coupling.beam_rho_inf", Some("beam.rho_inf")),
    ("coupling.beam_probes", Some("beam.probes")),
    // A coupled DEM steps coupling.dt / dem.substeps; the first layout accepted a top-level
    // `dt`, checked it, and then did not use it.
    ("dt", None),
];

fn lookup<'a>(table: &'a toml::Table, path: &str) -> Option<&'a toml::Value> {
    let mut parts = path.split('.');
    let mut value = table.get(parts.next()?)?;
    for part in parts {
        value = value.as_table()?.get(part)?;
    }
    Some(value)
}

/// Refuse keys of the first layout (all of them in one message, each with its new place) and
/// unknown top-level keys.
pub fn check(table: &toml::Table) -> Result<(), FieldError> {
    let moved: Vec<(&str, Option<&str>)> = MOVED
        .iter()
        .copied()
        .filter(|(old, _)| lookup(table, old).is_some())
        .collect();
    if let Some((first, _)) = moved.first() {
        let list: Vec<String> = moved
            .iter()
            .map(|(old, new)| match new {
                Some(new) => format!("`{old}` is now `{new}`"),
                None => format!("`{old}` is gone (a coupled DEM steps coupling.dt / dem.substeps)"),
            })
            .collect();
        return Err(FieldError::new(
            *first,
            format!(
                "this scene uses the first layout, where the DEM owned the top of the file and \
                 the beam kept knobs in [coupling]; each participant now owns its table: {}. \
                 `coordinator migrate FILE` prints the file in the new layout",
                list.join("; ")
            ),
        ));
    }
    for key in table.keys() {
        if !ROOT_KEYS.iter().any(|(k, _)| k == key) {
            let known: Vec<&str> = ROOT_KEYS.iter().map(|(k, _)| *k).collect();
            return Err(FieldError::new(
                key.as_str(),
                format!(
                    "unknown top-level key; a scene has {} (a solver's own keys go in its \
                     table, [dem] or [beam])",
                    known.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

/// Move every key of the first layout to its new place (dropping the removed ones); returns
/// the new table and a line per move. A table already in the new layout comes back unchanged.
pub fn migrate(mut table: toml::Table) -> Result<(toml::Table, Vec<String>), FieldError> {
    let mut notes = Vec::new();
    for (old, new) in MOVED {
        let Some(value) = take(&mut table, old) else {
            continue;
        };
        match new {
            Some(new) => {
                if lookup(&table, new).is_some() {
                    return Err(FieldError::new(
                        old,
                        format!("moves to `{new}`, which the scene already has"),
                    ));
                }
                super::set_path(&mut table, new, value)?;
                notes.push(format!("{old} -> {new}"));
            }
            None => notes.push(format!(
                "{old} removed (a coupled DEM steps coupling.dt / dem.substeps)"
            )),
        }
    }
    Ok((table, notes))
}

fn take(table: &mut toml::Table, path: &str) -> Option<toml::Value> {
    match path.split_once('.') {
        None => table.remove(path),
        Some((head, rest)) => take(table.get_mut(head)?.as_table_mut()?, rest),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OLD: &str = r#"
duration = 0.1
depth = 0.01
dt = 1e-6
[contact]
law = "linear"
[[walls]]
from = [0.0, 0.0]
to = [0.0, 1.0]
[coupling]
dt = 1e-4
dem_substeps = 10
beam_scheme = "newmark"
samples_per_element = 4
[beam]
length = 0.2
"#;

    #[test]
    fn the_first_layout_is_refused_with_every_move() {
        let t: toml::Table = OLD.parse().unwrap();
        let e = check(&t).unwrap_err();
        assert_eq!(e.field, "contact");
        for part in [
            "`contact` is now `dem.contact`",
            "`walls` is now `dem.walls`",
            "`coupling.dem_substeps` is now `dem.substeps`",
            "`coupling.beam_scheme` is now `beam.scheme`",
            "`coupling.samples_per_element` is now `beam.samples_per_element`",
            "`dt` is gone",
            "coordinator migrate",
        ] {
            assert!(e.reason.contains(part), "{part}: {e}");
        }
    }

    #[test]
    fn migration_moves_every_key_and_the_result_passes() {
        let t: toml::Table = OLD.parse().unwrap();
        let (new, notes) = migrate(t).unwrap();
        check(&new).unwrap();
        assert_eq!(notes.len(), 6);
        assert_eq!(new["dem"]["substeps"].as_integer(), Some(10));
        assert_eq!(new["dem"]["contact"]["law"].as_str(), Some("linear"));
        assert_eq!(new["dem"]["walls"].as_array().map(Vec::len), Some(1));
        assert_eq!(new["beam"]["scheme"].as_str(), Some("newmark"));
        assert_eq!(new["beam"]["length"].as_float(), Some(0.2));
        assert_eq!(new["coupling"]["dt"].as_float(), Some(1e-4));
        assert!(new.get("dt").is_none());
        // Already migrated: nothing moves.
        let (again, notes) = migrate(new.clone()).unwrap();
        assert!(notes.is_empty());
        assert_eq!(again, new);
    }

    #[test]
    fn unknown_top_level_keys_are_refused() {
        let t: toml::Table = "duration = 1.0\n[bem]\nlength = 1.0\n".parse().unwrap();
        let e = check(&t).unwrap_err();
        assert_eq!(e.field, "bem");
        assert!(e.reason.contains("[dem] or [beam]"), "{e}");
    }
}
