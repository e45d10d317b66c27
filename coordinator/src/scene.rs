//! A coupled scene: the whole TOML table, plus the coordinator's own `[coupling]` and `[output]`.
//!
//! The coordinator parses only what it owns; each participant parses its own tables from the same
//! resolved file (the beam `[beam]`, the DEM the top-level keys), so a scene is one file and the
//! coordinator never needs to know a solver's fields.

use std::path::{Path, PathBuf};

use interface::scene::{FieldError, SceneError, SceneErrorKind, non_negative, positive};
use serde::Deserialize;

use crate::builtin;
use crate::study::Study;

/// How the two participants take turns within a coupling step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// The DEM steps first against the beam's motion extrapolated from its last state
    /// (position + velocity * dt); then the beam steps under the DEM's window-averaged force.
    SerialDemFirst,
    /// The beam steps first under the previous window's force; the DEM then sees the beam's new
    /// motion, interpolated linearly in time over the window.
    SerialBeamFirst,
    /// Both step from the same state at once (the DEM on extrapolated motion, the beam on the
    /// previous force); in coupled mode they compute concurrently.
    Parallel,
}

impl Scheme {
    /// The name used in scenes and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::SerialDemFirst => "serial-dem-first",
            Scheme::SerialBeamFirst => "serial-beam-first",
            Scheme::Parallel => "parallel",
        }
    }
}

/// Whether the coordinator places the processes of a coupled run on CPUs (see
/// [`crate::placement`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Placement {
    /// Pin each process to the CPUs the plan for the scheme and the machine gives it.
    #[default]
    Auto,
    /// Leave the processes to the operating system's scheduler.
    Off,
}

/// How the interface values of a coupled run travel between the participants (see
/// [`crate::scheme`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Routing {
    /// Each participant's transport receives its partner's replies and takes its inputs from
    /// them; the coordinator sends commands ahead and keeps the accounts.
    #[default]
    Direct,
    /// Every value goes through the coordinator, which sends it on in the next command.
    Coordinator,
}

impl Routing {
    /// The routing's name in scenes and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Routing::Direct => "direct",
            Routing::Coordinator => "coordinator",
        }
    }
}

fn default_scheme() -> Scheme {
    Scheme::SerialDemFirst
}
fn default_samples() -> usize {
    2
}
fn default_substeps() -> usize {
    1
}
fn default_beam() -> String {
    "fem-solver".into()
}
fn default_dem() -> String {
    "dem-solver".into()
}
/// Polling past the predicted end of a wait catches a step that runs long (a Verlet rebuild, an
/// output step) without a wake-up. Measured with the solver dummies on 2 vCPUs (`cargo bench -p
/// coordinator --bench exchange`): 23 us per round trip with no budget, 6.6 us at 30 us, 6.5 us at
/// 1000 us. Waiters yield between polls, so a long budget costs a partner on the same core little.
fn default_spin_us() -> f64 {
    1000.0
}

/// `[coupling]`: the common time step and how the participants meet.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingConfig {
    /// Coupling step (the exchange window), s.
    pub dt: f64,
    /// DEM substeps per coupling step (the DEM step is `dt / dem_substeps`).
    #[serde(default = "default_substeps")]
    pub dem_substeps: usize,
    /// Coupling scheme.
    #[serde(default = "default_scheme")]
    pub scheme: Scheme,
    /// Interface sample points per beam element (the DEM's boundary polyline vertices).
    #[serde(default = "default_samples")]
    pub samples_per_element: usize,
    /// Beam-side participant: `fem-solver`, `dummy-beam`, or the path of another executable that
    /// speaks the participant protocol.
    #[serde(default = "default_beam")]
    pub beam_solver: String,
    /// Granular-side participant: `dem-solver`, `dummy-layer`, or an executable path.
    #[serde(default = "default_dem")]
    pub dem_solver: String,
    /// Beam time integration: `newmark` | `generalized-alpha` | `central-difference`
    /// (read by the beam participant).
    #[serde(default)]
    pub beam_scheme: Option<String>,
    /// Spectral radius at infinite frequency for `generalized-alpha` (read by the beam).
    #[serde(default)]
    pub beam_rho_inf: Option<f64>,
    /// Beam positions (m from the left end) whose deflection is observed as `beam.w_at_<x>`
    /// besides midspan (`beam.w_mid`), read by the beam participant.
    #[serde(default)]
    pub beam_probes: Vec<f64>,
    /// How long a waiting process busy-polls before it blocks, microseconds (coupled mode).
    #[serde(default = "default_spin_us")]
    pub spin_us: f64,
    /// CPU placement of the coupled run's processes: `auto` (default) or `off`.
    #[serde(default)]
    pub placement: Placement,
    /// How a coupled run's interface values travel: `direct` (default) or `coordinator`.
    #[serde(default)]
    pub routing: Routing,
}

/// `[output]`: what lands in the output folder and how often.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Interval between rows of `timeseries.csv`, s (0: every coupling step).
    #[serde(default)]
    pub interval: f64,
    /// Interval between ParaView frames, s (0: none; one frame at the start and end otherwise).
    #[serde(default)]
    pub frame_interval: f64,
    /// Interval between checkpoints, s (0: none).
    #[serde(default)]
    pub checkpoint_interval: f64,
}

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
    /// `[study]`: the experiment whose figures are computed after the run, if any.
    pub study: Option<Study>,
    /// `[beam]` as the built-in beam solver reads it, if the scene has a beam it understands
    /// (for the applied-load column and the studies' beam closed forms).
    pub beam: Option<fem_solver::BeamConfig>,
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
        let study: Option<Study> = sub_table(source, &table, "study")?;
        let guard: crate::guard::GuardConfig =
            sub_table(source, &table, "guard")?.unwrap_or_default();
        guard.validate().map_err(field)?;
        let beam = table.get("beam").and_then(|b| b.clone().try_into().ok());
        let scene = Scene {
            source: source.to_string(),
            table,
            duration,
            coupling,
            output,
            study,
            beam,
            guard,
        };
        scene.validate().map_err(field)?;
        Ok(scene)
    }

    fn validate(&self) -> Result<(), FieldError> {
        let c = &self.coupling;
        positive("coupling.dt", c.dt)?;
        if c.dem_substeps == 0 {
            return Err(FieldError::new(
                "coupling.dem_substeps",
                "must be at least 1",
            ));
        }
        if c.samples_per_element == 0 {
            return Err(FieldError::new(
                "coupling.samples_per_element",
                "must be at least 1",
            ));
        }
        if c.dt > self.duration {
            return Err(FieldError::new(
                "coupling.dt",
                format!("{} s exceeds the duration {} s", c.dt, self.duration),
            ));
        }
        non_negative("coupling.spin_us", c.spin_us)?;
        non_negative("output.interval", self.output.interval)?;
        non_negative("output.frame_interval", self.output.frame_interval)?;
        non_negative(
            "output.checkpoint_interval",
            self.output.checkpoint_interval,
        )?;
        Ok(())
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

fn sub_table<T: serde::de::DeserializeOwned>(
    source: &str,
    table: &toml::Table,
    key: &str,
) -> Result<Option<T>, SceneError> {
    match table.get(key) {
        None => Ok(None),
        // Type errors name the field (`study.settle_time`), not only the table.
        Some(v) => interface::scene::from_value(source, key, v.clone()).map(Some),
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
    let value = parsed["v"].clone();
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
        assert_eq!(s.coupling.scheme, Scheme::Parallel);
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
    fn step_count_covers_the_duration() {
        let s = Scene::from_text("t", MINIMAL, &[]).unwrap();
        assert_eq!(s.steps(), 100);
    }
}
