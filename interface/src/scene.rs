//! Scene-file errors that name the file, the field and the reason.

use std::fmt;
use std::path::Path;

/// A scene value that is missing, malformed or physically impossible.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// Dotted path of the field, e.g. `beam.thickness` or `particles[3].radius`.
    pub field: String,
    /// Why it is wrong, with the numbers involved and, where possible, what would be accepted.
    pub reason: String,
}

impl FieldError {
    /// An error about `field`.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// Prefix the field path with a table name: `thickness` in `beam` becomes `beam.thickness`.
    pub fn within(mut self, table: &str) -> Self {
        self.field = if self.field.is_empty() {
            table.to_string()
        } else {
            format!("{table}.{}", self.field)
        };
        self
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "field `{}`: {}", self.field, self.reason)
    }
}

impl std::error::Error for FieldError {}

/// Require `value > 0` and finite.
pub fn positive(field: &str, value: f64) -> Result<(), FieldError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("must be positive and finite, got {value}"),
        ))
    }
}

/// Require `value >= 0` and finite.
pub fn non_negative(field: &str, value: f64) -> Result<(), FieldError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("must be non-negative and finite, got {value}"),
        ))
    }
}

/// Require `lo <= value <= hi`.
pub fn in_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), FieldError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("must lie in [{lo}, {hi}], got {value}"),
        ))
    }
}

/// A scene file that could not be used: the file, then the field and the reason.
#[derive(Debug)]
pub struct SceneError {
    /// The file (or built-in scene name) the error is about.
    pub source: String,
    /// What is wrong.
    pub kind: SceneErrorKind,
}

/// What is wrong with a scene.
#[derive(Debug)]
pub enum SceneErrorKind {
    /// The file could not be read.
    Io(std::io::Error),
    /// TOML syntax or a type/missing-key error; toml's message names the key, line and column.
    Parse(String),
    /// A value that parses but cannot be simulated.
    Field(FieldError),
}

impl SceneError {
    /// A field error in `source`.
    pub fn field(source: impl Into<String>, e: FieldError) -> Self {
        Self {
            source: source.into(),
            kind: SceneErrorKind::Field(e),
        }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.kind {
            SceneErrorKind::Io(e) => write!(f, "{}: cannot read: {e}", self.source),
            SceneErrorKind::Parse(m) => write!(f, "{}: {}", self.source, m.trim_end()),
            SceneErrorKind::Field(e) => write!(f, "{}: {e}", self.source),
        }
    }
}

impl std::error::Error for SceneError {}

/// Read and parse a TOML file into `T`, with errors naming the file.
pub fn load_toml<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, SceneError> {
    let source = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        source: source.clone(),
        kind: SceneErrorKind::Io(e),
    })?;
    parse_toml(&source, &text)
}

/// Parse TOML text into `T`; `source` names the text in errors.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    source: &str,
    text: &str,
) -> Result<T, SceneError> {
    toml::from_str(text).map_err(|e| SceneError {
        source: source.to_string(),
        kind: SceneErrorKind::Parse(e.to_string()),
    })
}
