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

/// A count given as a TOML value: a whole number of at least 1 (`dem.substeps`, whichever
/// granular participant reads it).
pub fn count(field: &str, value: &toml::Value) -> Result<usize, FieldError> {
    match value {
        toml::Value::Integer(n) if *n >= 1 => Ok(*n as usize),
        other => Err(FieldError::new(
            field,
            format!("must be a whole number of at least 1, got {other}"),
        )),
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

/// Deserialize `value`, the table at dotted path `table` of a scene (`""` for the top level),
/// into `T`; a type error, a missing or an unknown key is reported as a field error naming the
/// full path of the offending field (`study.settle_time: invalid type: sequence, expected f64`).
///
/// On an error the value is written back to TOML text and parsed again, so the error carries a
/// position, which is mapped to the key at that position.
pub fn from_value<T: serde::de::DeserializeOwned>(
    source: &str,
    table: &str,
    value: toml::Value,
) -> Result<T, SceneError> {
    let error = match value.clone().try_into::<T>() {
        Ok(v) => return Ok(v),
        Err(e) => e,
    };
    let reason = error.message().trim().to_string();
    let located = match &value {
        toml::Value::Table(t) => {
            toml::to_string(t)
                .ok()
                .and_then(|text| match toml::from_str::<T>(&text) {
                    Err(e) => e.span().map(|span| key_path_at(&text, span.start)),
                    Ok(_) => None,
                })
        }
        _ => None,
    };
    let mut path: Vec<String> = table
        .split('.')
        .filter(|p| !p.is_empty())
        .map(str::to_string)
        .collect();
    let located = located.filter(|p| !p.is_empty()).or_else(|| {
        // No position (serde buffers an internally tagged enum such as `[study]`): find the
        // key whose removal turns the error into its absence.
        let toml::Value::Table(t) = &value else {
            return None;
        };
        // The kind of value the error found (`invalid type: sequence, expected f64`).
        let found = reason
            .strip_prefix("invalid type: ")
            .and_then(|r| r.split([',', ' ']).next())
            .unwrap_or("");
        let matches = |v: &toml::Value| match found {
            "sequence" => v.is_array(),
            "string" => v.is_str(),
            "integer" => v.is_integer(),
            "floating" => v.is_float(),
            "boolean" => v.is_bool(),
            "map" => v.is_table(),
            _ => true,
        };
        // A tag (`kind`) goes last: removing it also makes a field go missing.
        let mut candidates: Vec<&String> = t
            .iter()
            .filter(|(_, v)| matches(v))
            .map(|(k, _)| k)
            .collect();
        candidates.sort_by_key(|k| k.as_str() == "kind");
        candidates
            .into_iter()
            .find(|k| {
                let mut probe = t.clone();
                probe.remove(k.as_str());
                match toml::Value::Table(probe).try_into::<T>() {
                    Ok(_) => true,
                    Err(e) => e.message().trim() == format!("missing field `{k}`"),
                }
            })
            .map(|k| vec![k.clone()])
    });
    // A missing key is reported at its table: name it. The position toml gives for it may be
    // that of a plain key of the same table (`density`, when `ends` is missing), which is then
    // not part of the path; a sub-table's name is.
    match reason
        .strip_prefix("missing field `")
        .and_then(|rest| rest.split_once('`'))
    {
        Some((name, _)) => {
            let mut within = located.unwrap_or_default();
            if within
                .last()
                .is_some_and(|_| !names_a_table(&value, &within))
            {
                within.pop();
            }
            path.extend(within);
            path.push(name.to_string());
        }
        None => path.extend(located.unwrap_or_default()),
    }
    let field = if path.is_empty() {
        "(top level)".to_string()
    } else {
        path.join(".")
    };
    Err(SceneError::field(source, FieldError::new(field, reason)))
}

/// Whether `path` (keys, `name[i]` for an array's element) leads to a table in `value`.
fn names_a_table(value: &toml::Value, path: &[String]) -> bool {
    let mut v = value;
    for part in path {
        let (key, index) = match part.split_once('[') {
            Some((k, i)) => (k, i.trim_end_matches(']').parse::<usize>().ok()),
            None => (part.as_str(), None),
        };
        let Some(next) = v.get(key) else {
            return false;
        };
        v = match index {
            Some(i) => match next.get(i) {
                Some(e) => e,
                None => return false,
            },
            None => next,
        };
    }
    v.is_table()
}

/// The dotted path of the key whose line holds byte `offset` of TOML `text` (as written by
/// `toml::to_string`: one key per line, `[table]` and `[[array]]` headers).
fn key_path_at(text: &str, offset: usize) -> Vec<String> {
    let unquote = |k: &str| k.trim().trim_matches('"').to_string();
    let mut header: Vec<String> = Vec::new();
    let mut arrays: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    let mut key: Option<String> = None;
    // The last `[[array]]` header and its indexed path: a `[array.sub]` below it is in it.
    let mut last_array: Option<(String, Vec<String>)> = None;
    let mut start = 0;
    for line in text.split_inclusive('\n') {
        if start > offset {
            break;
        }
        let t = line.trim();
        if let Some(name) = t.strip_prefix("[[").and_then(|r| r.split_once("]]")) {
            let name = name.0.trim().to_string();
            let n = *arrays
                .entry(name.clone())
                .and_modify(|n| *n += 1)
                .or_insert(0);
            let mut parts: Vec<String> = name.split('.').map(unquote).collect();
            if let Some(last) = parts.last_mut() {
                *last = format!("{last}[{n}]");
            }
            header = parts.clone();
            last_array = Some((name, parts));
            key = None;
        } else if let Some(name) = t.strip_prefix('[').and_then(|r| r.split_once(']')) {
            let name = name.0.trim();
            header = match &last_array {
                Some((array, indexed)) if name.starts_with(&format!("{array}.")) => indexed
                    .iter()
                    .cloned()
                    .chain(name[array.len() + 1..].split('.').map(unquote))
                    .collect(),
                _ => name.split('.').map(unquote).collect(),
            };
            key = None;
        } else if let Some((k, _)) = t.split_once('=') {
            key = Some(unquote(k));
        }
        start += line.len();
    }
    header.extend(key);
    header
}

/// The table `key` of a scene's `table` as `T`, or `None` when the scene has no such key; errors
/// name the full path of the offending field (through [`from_value`]).
pub fn sub_table<T: serde::de::DeserializeOwned>(
    source: &str,
    table: &toml::Table,
    key: &str,
) -> Result<Option<T>, SceneError> {
    match table.get(key) {
        None => Ok(None),
        Some(v) => from_value(source, key, v.clone()).map(Some),
    }
}

/// Rewrite an "unknown field" error of a table whose keys a participant gathers from several
/// structs (or takes some of elsewhere) so that it lists the keys the table really accepts.
pub fn accepting(mut e: SceneError, keys: &[&str]) -> SceneError {
    if let SceneErrorKind::Field(f) = &mut e.kind
        && let Some(rest) = f.reason.strip_prefix("unknown field `")
        && let Some((name, _)) = rest.split_once('`')
    {
        let list: Vec<String> = keys.iter().map(|k| format!("`{k}`")).collect();
        f.reason = format!(
            "unknown field `{name}`, expected one of {}",
            list.join(", ")
        );
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Strip {
        length: f64,
        density: f64,
        ends: [String; 2],
        walls: Vec<Wall>,
    }

    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct Wall {
        from: f64,
        to: f64,
    }

    fn field_of(text: &str) -> String {
        let value: toml::Value = toml::Value::Table(text.parse().unwrap());
        match from_value::<Strip>("t", "beam", value).unwrap_err().kind {
            SceneErrorKind::Field(f) => f.field,
            other => panic!("{other:?}"),
        }
    }

    /// A missing key is named in its own table, never under a plain key beside it (found with
    /// a `[beam]` lacking `ends`: `beam.density.ends`).
    #[test]
    fn a_missing_key_is_named_in_its_table() {
        assert_eq!(
            field_of("length = 1.0\ndensity = 2.0\nwalls = []\n"),
            "beam.ends"
        );
        assert_eq!(
            field_of("length = 1.0\ndensity = 2.0\nends = [\"a\", \"b\"]\n[[walls]]\nfrom = 0.0\n"),
            "beam.walls[0].to"
        );
        assert_eq!(
            field_of("length = 1.0\ndensity = \"x\"\nends = [\"a\", \"b\"]\nwalls = []\n"),
            "beam.density"
        );
    }
}
