//! A coupled scene: the whole TOML table, plus the coordinator's own `[coupling]`, `[output]`
//! and `[guard]`.
//!
//! The coordinator parses only what it owns; each participant parses its own table from the same
//! resolved file (the DEM `[dem]`, the beam `[beam]`, both the shared `depth` and `gravity`), so a
//! scene is one file and the coordinator never needs to know a solver's fields. Which table owns
//! which key is [`layout`]'s.

mod coupling;
pub mod layout;

use std::path::{Path, PathBuf};

use interface::scene::{FieldError, SceneError, SceneErrorKind, non_negative, positive, sub_table};

pub use coupling::{CouplingConfig, CouplingScheme, OutputConfig, Placement, Routing};

use crate::builtin;
use crate::registry::Role;

/// A resolved scene: where it came from, its full table and the parts the coordinator owns.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The file or built-in name it came from (for messages).
    pub source: String,
    /// The whole table, after `--set` overrides: written to the output folder and read by the
    /// participants.
    pub table: toml::Table,
    /// Simulated duration, s (the top-level `duration`).
    pub duration: f64,
    /// `[coupling]`.
    pub coupling: CouplingConfig,
    /// `[output]`.
    pub output: OutputConfig,
    /// `[guard]`: the stability guard's thresholds (on by default).
    pub guard: crate::guard::GuardConfig,
}

fn parse_error(source: &str, message: String) -> SceneError {
    SceneError {
        source: source.to_string(),
        kind: SceneErrorKind::Parse(message),
    }
}

impl Scene {
    /// Load `name_or_path`: a built-in scene name or a TOML file; then apply `overrides`
    /// (`key.path=value`, the value in TOML syntax) and validate what the coordinator owns.
    pub fn load(name_or_path: &str, overrides: &[String]) -> Result<Scene, SceneError> {
        let (source, text) = match builtin::find(name_or_path) {
            Some(text) => (format!("built-in scene `{name_or_path}`"), text),
            None => {
                let path = Path::new(name_or_path);
                let text = std::fs::read_to_string(path).map_err(|e| SceneError {
                    source: name_or_path.to_string(),
                    kind: SceneErrorKind::Io(e),
                })?;
                (path.display().to_string(), text)
            }
        };
        Scene::from_text(&source, &text, overrides)
    }

    /// Parse a scene from TOML text; `source` names it in errors.
    pub fn from_text(source: &str, text: &str, overrides: &[String]) -> Result<Scene, SceneError> {
        let mut table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| parse_error(source, e.to_string()))?;
        for o in overrides {
            apply_override(&mut table, o).map_err(|e| SceneError::field(source, e))?;
        }
        Scene::from_table(source, table)
    }

    /// Validate and wrap a table.
    pub fn from_table(source: &str, table: toml::Table) -> Result<Scene, SceneError> {
        let field = |e: FieldError| SceneError::field(source, e);
        // The layout first: a file of the first layout hears where its keys went before
        // anything else.
        layout::check(&table).map_err(field)?;
        let duration = match table.get("duration") {
            Some(toml::Value::Float(d)) => *d,
            Some(toml::Value::Integer(d)) => *d as f64,
            Some(_) => return Err(field(FieldError::new("duration", "must be a number (s)"))),
            None => {
                return Err(field(FieldError::new(
                    "duration",
                    "missing (simulated time, s)",
                )));
            }
        };
        positive("duration", duration).map_err(field)?;
        let coupling: CouplingConfig = sub_table(source, &table, "coupling")?
            .ok_or_else(|| field(FieldError::new("coupling", "missing table [coupling]")))?;
        let output: OutputConfig = sub_table(source, &table, "output")?.unwrap_or_default();
        let guard: crate::guard::GuardConfig =
            sub_table(source, &table, "guard")?.unwrap_or_default();
        guard.validate().map_err(field)?;
        let scene = Scene {
            source: source.to_string(),
            table,
            duration,
            coupling,
            output,
            guard,
        };
        scene.validate().map_err(field)?;
        Ok(scene)
    }

    fn validate(&self) -> Result<(), FieldError> {
        let c = &self.coupling;
        positive("coupling.dt", c.dt)?;
        for role in [Role::Beam, Role::Dem] {
            match self.table.get(role.name()) {
                None => {}
                Some(toml::Value::Table(t)) => match t.get("solver") {
                    None | Some(toml::Value::String(_)) => {}
                    Some(other) => {
                        return Err(FieldError::new(
                            format!("{}.solver", role.name()),
                            format!(
                                "must be a solver's name or an executable's path (a string), \
                                 got {other}"
                            ),
                        ));
                    }
                },
                Some(_) => {
                    return Err(FieldError::new(role.name(), "must be a table"));
                }
            }
        }
        if c.dt > self.duration {
            return Err(FieldError::new(
                "coupling.dt",
                format!("{} s exceeds the duration {} s", c.dt, self.duration),
            ));
        }
        non_negative("coupling.spin_us", c.spin_us)?;
        c.validate_implicit()?;
        c.validate_adaptive()?;
        non_negative("output.interval", self.output.interval)?;
        non_negative("output.frame_interval", self.output.frame_interval)?;
        non_negative(
            "output.checkpoint_interval",
            self.output.checkpoint_interval,
        )?;
        Ok(())
    }

    /// The participant the scene chooses for `role` (`[beam] solver`, `[dem] solver`): a
    /// registered solver's name or an executable's path; the built-in solver when unset.
    pub fn solver(&self, role: Role) -> &str {
        self.table
            .get(role.name())
            .and_then(|t| t.get("solver"))
            .and_then(toml::Value::as_str)
            .unwrap_or(role.default_solver())
    }

    /// Choose `solver` for `role` (what `[beam] solver = ...` says).
    pub fn set_solver(&mut self, role: Role, solver: &str) {
        let own = self
            .table
            .entry(role.name())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let Some(t) = own.as_table_mut() {
            t.insert("solver".into(), toml::Value::String(solver.into()));
        }
    }

    /// Number of coupling steps to cover the duration.
    pub fn steps(&self) -> u64 {
        (self.duration / self.coupling.dt - 1e-9).ceil().max(1.0) as u64
    }

    /// The scene as TOML text (what the participants read).
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.table).expect("a parsed TOML table serializes")
    }

    /// Write the resolved scene to `dir/scene.toml` and return the path.
    pub fn write_to(&self, dir: &Path) -> std::io::Result<PathBuf> {
        let path = dir.join("scene.toml");
        std::fs::write(&path, self.to_toml())?;
        Ok(path)
    }
}

/// Apply `key.path=value` to `table`; the value is TOML (`0.5`, `"parallel"`, `[1, 2]`).
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), FieldError> {
    let (key, value) = assignment
        .split_once('=')
        .ok_or_else(|| FieldError::new(assignment, "an override must look like key.path=value"))?;
    let key = key.trim();
    let parsed: toml::Table = format!("v = {}", value.trim())
        .parse()
        .map_err(|e| FieldError::new(key, format!("value `{}` is not TOML: {e}", value.trim())))?;
    set_path(table, key, parsed["v"].clone())
}

/// Put `value` at the dotted path `key` of `table`, creating the tables on the way.
pub fn set_path(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), FieldError> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts
        .pop()
        .filter(|s| !s.is_empty())
        .ok_or_else(|| FieldError::new(key, "empty key"))?;
    let mut current = table;
    for part in parts {
        current = current
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| FieldError::new(key, format!("`{part}` is not a table")))?;
    }
    current.insert(last.to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "duration = 0.01\n[coupling]\ndt = 1e-4\n";

    #[test]
    fn overrides_reach_nested_keys() {
        let s = Scene::from_text(
            "t",
            MINIMAL,
            &[
                "coupling.scheme=\"parallel\"".into(),
                "beam.length=0.3".into(),
            ],
        )
        .unwrap();
        assert_eq!(s.coupling.scheme, CouplingScheme::Parallel);
        assert_eq!(s.table["beam"]["length"].as_float(), Some(0.3));
    }

    #[test]
    fn errors_name_the_field() {
        let e = Scene::from_text("x.toml", MINIMAL, &["coupling.dt=-1.0".into()]).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("x.toml") && m.contains("coupling.dt"), "{m}");
        let e = Scene::from_text("x.toml", "duration = 1.0\n", &[]).unwrap_err();
        assert!(e.to_string().contains("coupling"), "{e}");
        let e = Scene::from_text(
            "x.toml",
            "duration = 1.0\n[coupling]\ndt=1e-3\nschem=1\n",
            &[],
        )
        .unwrap_err();
        assert!(e.to_string().contains("schem"), "{e}");
    }

    #[test]
    fn implicit_and_rejection_keys_are_refused_where_they_would_do_nothing() {
        let refused = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            Scene::from_text("x.toml", MINIMAL, &sets)
                .unwrap_err()
                .to_string()
        };
        let m = refused(&["coupling.acceleration=\"aitken\""]);
        assert!(
            m.contains("coupling.acceleration") && m.contains("implicit"),
            "{m}"
        );
        let m = refused(&["coupling.max_halvings=3"]);
        assert!(
            m.contains("coupling.max_halvings") && m.contains("adaptive"),
            "{m}"
        );
        let m = refused(&["coupling.scheme=\"implicit\"", "coupling.relaxation=2.5"]);
        assert!(m.contains("coupling.relaxation"), "{m}");
        let m = refused(&["coupling.scheme=\"implicit\"", "coupling.tolerance=0.0"]);
        assert!(m.contains("coupling.tolerance"), "{m}");
        let ok = Scene::from_text(
            "x.toml",
            MINIMAL,
            &[
                "coupling.scheme=\"implicit\"".into(),
                "coupling.acceleration=\"constant\"".into(),
                "coupling.adaptive=true".into(),
                "coupling.max_halvings=2".into(),
            ],
        )
        .unwrap();
        let c = ok.coupling.implicit().unwrap();
        assert_eq!(c.acceleration, crate::implicit::Acceleration::Constant);
        assert_eq!(ok.coupling.adaptive().unwrap().max_halvings, 2);
    }

    #[test]
    fn step_count_covers_the_duration() {
        let s = Scene::from_text("t", MINIMAL, &[]).unwrap();
        assert_eq!(s.steps(), 100);
    }
}
