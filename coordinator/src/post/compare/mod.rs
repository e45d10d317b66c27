//! `coordinator compare A B`: how two runs' output folders differ, and whether the difference is
//! within a tolerance.
//!
//! Three parts, each read from the folder alone: the resolved scenes (`scene.toml`, the keys
//! that differ; shown, not judged: a comparison is usually of two scenes that differ on
//! purpose), the time series (`timeseries.csv`, every column matched by name) and the figures of
//! `summary.json`. A is the reference.
//!
//! Without a tolerance, everything must be identical to the bit (the text of `timeseries.csv` is
//! the shortest round-trip form of each float, so equal text is equal bits). With one, each
//! column of B must lie in a tube around A's curve, in the spirit of the FMI cross-check's
//! `csv-compare`: the tube is A's piecewise-linear curve swept by a rectangle of half-width
//! `REL x (A's time span)` in time and `ABS + REL x (A's range of values)` in value. With only
//! `--abs-tolerance` the tube has no width in time: `|B - A| <= ABS` at every time. The figures
//! of `summary.json` must satisfy `|B - A| <= ABS + REL |A|`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::Serialize;

mod series;
mod show;

use series::{compare_columns, compare_rows, read_series, tube_dt};
use show::overlay_plots;
pub use show::render;

/// What counts as agreeing. Neither set: identical to the bit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Tolerance {
    /// Relative tolerance (of A's time span and range of values for the time series, of the
    /// value itself for a figure).
    pub rel: Option<f64>,
    /// Absolute tolerance, in each column's own unit.
    pub abs: Option<f64>,
}

impl Tolerance {
    /// No tolerance: identical to the bit.
    pub fn exact(&self) -> bool {
        self.rel.is_none() && self.abs.is_none()
    }
    fn rel(&self) -> f64 {
        self.rel.unwrap_or(0.0)
    }
    fn abs(&self) -> f64 {
        self.abs.unwrap_or(0.0)
    }
}

/// How to compare.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// What counts as agreeing.
    pub tolerance: Tolerance,
    /// Only these columns of the time series (all if empty); `t` is always read.
    pub series: Vec<String>,
    /// Draw an overlay plot of each column that differs into `B/compare/`.
    pub plots: bool,
}

/// Input that cannot be compared: the file and the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareError {
    /// The file (or folder) at fault.
    pub file: PathBuf,
    /// What is wrong with it.
    pub reason: String,
}

impl std::fmt::Display for CompareError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.file.display(), self.reason)
    }
}

impl std::error::Error for CompareError {}

/// A resolved scene key whose value differs (`None`: absent on that side).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeyDiff {
    /// Dotted key, e.g. `dem.substeps`.
    pub key: String,
    /// A's value as TOML text.
    pub a: Option<String>,
    /// B's value as TOML text.
    pub b: Option<String>,
}

/// The verdict on one column or figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The same bits.
    Identical,
    /// Different bits, within the tolerance.
    Within,
    /// Outside the tolerance (or different bits when no tolerance is given).
    Outside,
}

/// A row of B where it leaves the tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Point {
    /// Row of `timeseries.csv` (0 is the first row after the header).
    pub row: usize,
    /// B's time at that row, s.
    pub t: f64,
    /// A's value there (interpolated in time if A has no row at that time).
    pub a: f64,
    /// B's value.
    pub b: f64,
}

/// One time-series column present in both folders.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Column {
    /// Column name.
    pub name: String,
    /// Identical, within the tube, or outside.
    pub verdict: Verdict,
    /// Largest `|B - A|` over B's rows within A's time span.
    pub max_abs: f64,
    /// Largest `|B - A| / |A|` over those rows where `A != 0` (infinite where `A = 0` and
    /// `B != 0`).
    pub max_rel: f64,
    /// The first row of B that differs (no tolerance) or leaves the tube.
    pub first_out: Option<Point>,
    /// How many rows of B do so.
    pub rows_out: usize,
    /// B's rows compared (those within A's time span).
    pub rows_compared: usize,
}

/// A column found on one side only.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Unmatched {
    /// In A, not in B.
    MissingInB {
        /// The column.
        name: String,
    },
    /// In B, not in A.
    ExtraInB {
        /// The column.
        name: String,
    },
    /// In A under one name and in B under another, with the same text in every row.
    Renamed {
        /// A's name.
        a: String,
        /// B's name.
        b: String,
    },
}

/// The rows of both time series.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rows {
    /// Rows in A.
    pub a: usize,
    /// Rows in B.
    pub b: usize,
    /// A's first and last time, s.
    pub a_span: Option<(f64, f64)>,
    /// B's first and last time, s.
    pub b_span: Option<(f64, f64)>,
    /// Rows cut short (a run that stopped while writing), left out: A, B.
    pub cut_short: (usize, usize),
    /// The first of the common rows where the times differ: (row, A's t, B's t).
    pub first_time_mismatch: Option<(usize, f64, f64)>,
}

/// A figure of `summary.json` that is not identical (or on one side only).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure {
    /// Dotted key, e.g. `final.beam.w_mid`.
    pub key: String,
    /// A's value as JSON text (`None`: absent).
    pub a: Option<String>,
    /// B's value.
    pub b: Option<String>,
    /// Within the tolerance or not.
    pub verdict: Verdict,
}

/// The whole comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The reference folder.
    pub a: PathBuf,
    /// The folder compared with it.
    pub b: PathBuf,
    /// The tolerance used.
    pub tolerance: Tolerance,
    /// The tube's half-widths: time (s), and value as a fraction of each column's range of A
    /// plus the absolute tolerance (`None` without a tolerance).
    pub tube: Option<(f64, f64, f64)>,
    /// Resolved scene keys that differ (informative: they do not make the comparison fail).
    pub scene: Vec<KeyDiff>,
    /// Scene keys on both sides.
    pub scene_keys: usize,
    /// The rows of the two time series.
    pub rows: Rows,
    /// Columns present in both (those asked for with `--series`, if any).
    pub columns: Vec<Column>,
    /// Columns on one side only.
    pub unmatched: Vec<Unmatched>,
    /// Figures of `summary.json` compared.
    pub figures_compared: usize,
    /// The figures that are not identical.
    pub figures: Vec<Figure>,
    /// Why the comparison fails, one line each (empty: it passes).
    pub problems: Vec<String>,
    /// Plots written (SVG and PNG of each differing column).
    pub plots: Vec<PathBuf>,
}

impl Comparison {
    /// Everything within the tolerance (identical when none was given).
    pub fn passes(&self) -> bool {
        self.problems.is_empty()
    }

    /// Identical to the bit (time series and figures).
    pub fn identical(&self) -> bool {
        self.passes()
            && self.columns.iter().all(|c| c.verdict == Verdict::Identical)
            && self.figures.is_empty()
    }
}

/// The parts of `summary.json` that are results. The rest describes the machine and the
/// transport (mode, wall time, placement, routing, timings, exchange counts) or restates the
/// scene, which the scene section shows.
const SUMMARY_RESULTS: [&str; 7] = [
    "steps",
    "first_step",
    "impulse_to_beam_ns",
    "impulse_from_dem_ns",
    "energy",
    "final",
    "figures",
];

/// At most this many overlay plots, the columns furthest out of the tube first.
pub const MAX_PLOTS: usize = 12;

fn unreadable(file: PathBuf, reason: impl std::fmt::Display) -> CompareError {
    CompareError {
        file,
        reason: reason.to_string(),
    }
}

/// Compare the output folders `a` (reference) and `b`.
pub fn compare(a: &Path, b: &Path, opts: &Options) -> Result<Comparison, CompareError> {
    for dir in [a, b] {
        if !dir.is_dir() {
            return Err(unreadable(dir.to_path_buf(), "not a folder"));
        }
    }
    let tol = opts.tolerance;
    for (flag, v) in [("--tolerance", tol.rel), ("--abs-tolerance", tol.abs)] {
        if v.is_some_and(|v| !(v.is_finite() && v >= 0.0)) {
            return Err(unreadable(
                PathBuf::from(flag),
                "takes a finite number >= 0",
            ));
        }
    }
    let mut problems = Vec::new();
    let (scene, scene_keys) = compare_scenes(a, b, &mut problems)?;
    let ta = read_series(a)?;
    let tb = read_series(b)?;
    let finished = |d: &Path| d.join("summary.json").is_file();
    let (rows, ga, gb) = compare_rows(&ta, &tb, tol, (finished(a), finished(b)), &mut problems);
    let (columns, unmatched) = compare_columns(&ta, &tb, &ga, &gb, opts, &mut problems);
    let (figures_compared, figures) = compare_summaries(a, b, tol, &mut problems)?;
    let tube = (!tol.exact()).then(|| (tube_dt(&ga, tol), tol.rel(), tol.abs()));
    let mut c = Comparison {
        a: a.to_path_buf(),
        b: b.to_path_buf(),
        tolerance: tol,
        tube,
        scene,
        scene_keys,
        rows,
        columns,
        unmatched,
        figures_compared,
        figures,
        problems,
        plots: Vec::new(),
    };
    if opts.plots {
        match overlay_plots(&c, &ta, &tb, &ga, &gb) {
            Ok(p) => c.plots = p,
            Err(e) => c.problems.push(format!("no overlay plots: {e}")),
        }
    }
    Ok(c)
}

// ---------------------------------------------------------------------------------------------
// scene.toml

fn read_toml(dir: &Path) -> Result<Option<toml::Table>, CompareError> {
    let path = dir.join("scene.toml");
    match std::fs::read_to_string(&path) {
        Ok(text) => text
            .parse::<toml::Table>()
            .map(Some)
            .map_err(|e| unreadable(path, e.message())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(unreadable(path, e)),
    }
}

/// Every leaf of a TOML table as `dotted.key -> exact TOML text`.
fn toml_leaves(prefix: &str, value: &toml::Value, out: &mut BTreeMap<String, String>) {
    let key = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match value {
        toml::Value::Table(t) => t.iter().for_each(|(k, v)| toml_leaves(&key(k), v, out)),
        toml::Value::Array(a) if a.iter().any(|v| v.is_table()) => {
            for (i, v) in a.iter().enumerate() {
                toml_leaves(&format!("{prefix}[{i}]"), v, out);
            }
        }
        other => {
            out.insert(prefix.to_string(), other.to_string());
        }
    }
}

fn compare_scenes(
    a: &Path,
    b: &Path,
    problems: &mut Vec<String>,
) -> Result<(Vec<KeyDiff>, usize), CompareError> {
    let (sa, sb) = (read_toml(a)?, read_toml(b)?);
    let leaves = |t: &Option<toml::Table>| {
        let mut m = BTreeMap::new();
        if let Some(t) = t {
            toml_leaves("", &toml::Value::Table(t.clone()), &mut m);
        }
        m
    };
    for (side, dir, s) in [("A", a, &sa), ("B", b, &sb)] {
        if s.is_none() {
            problems.push(format!(
                "{side} has no scene.toml ({}): its scene is unknown",
                dir.display()
            ));
        }
    }
    let (la, lb) = (leaves(&sa), leaves(&sb));
    let keys: BTreeSet<&String> = la.keys().chain(lb.keys()).collect();
    let diffs = keys
        .into_iter()
        .filter(|k| la.get(*k) != lb.get(*k))
        .map(|k| KeyDiff {
            key: k.clone(),
            a: la.get(k).cloned(),
            b: lb.get(k).cloned(),
        })
        .collect();
    let both = la.keys().filter(|k| lb.contains_key(*k)).count();
    Ok((diffs, both))
}

// ---------------------------------------------------------------------------------------------
// summary.json

fn read_json(dir: &Path) -> Result<Option<serde_json::Value>, CompareError> {
    let path = dir.join("summary.json");
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| unreadable(path, e)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(unreadable(path, e)),
    }
}

fn json_leaves(
    prefix: &str,
    value: &serde_json::Value,
    out: &mut BTreeMap<String, serde_json::Value>,
) {
    use serde_json::Value;
    match value {
        Value::Object(m) => m
            .iter()
            .for_each(|(k, v)| json_leaves(&format!("{prefix}.{k}"), v, out)),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, v)| json_leaves(&format!("{prefix}[{i}]"), v, out)),
        leaf => {
            out.insert(prefix.trim_start_matches('.').to_string(), leaf.clone());
        }
    }
}

fn compare_summaries(
    a: &Path,
    b: &Path,
    tol: Tolerance,
    problems: &mut Vec<String>,
) -> Result<(usize, Vec<Figure>), CompareError> {
    let (sa, sb) = (read_json(a)?, read_json(b)?);
    let (Some(sa), Some(sb)) = (&sa, &sb) else {
        for (side, s) in [("A", &sa), ("B", &sb)] {
            if s.is_none() {
                problems.push(format!(
                    "{side} has no summary.json (the run did not finish): its figures are not \
                     compared"
                ));
            }
        }
        return Ok((0, Vec::new()));
    };
    let leaves = |s: &serde_json::Value| {
        let mut m = BTreeMap::new();
        for key in SUMMARY_RESULTS {
            if let Some(v) = s.get(key) {
                json_leaves(key, v, &mut m);
            }
        }
        m
    };
    let (la, lb) = (leaves(sa), leaves(sb));
    let keys: BTreeSet<&String> = la.keys().chain(lb.keys()).collect();
    let compared = keys.len();
    let mut figures = Vec::new();
    for k in keys {
        let (x, y) = (la.get(k), lb.get(k));
        if x == y {
            continue;
        }
        let within = match (x.and_then(|v| v.as_f64()), y.and_then(|v| v.as_f64())) {
            (Some(x), Some(y)) if !tol.exact() => (y - x).abs() <= tol.abs() + tol.rel() * x.abs(),
            _ => false,
        };
        figures.push(Figure {
            key: k.clone(),
            a: x.map(|v| v.to_string()),
            b: y.map(|v| v.to_string()),
            verdict: if within {
                Verdict::Within
            } else {
                Verdict::Outside
            },
        });
    }
    let out = figures
        .iter()
        .filter(|f| f.verdict == Verdict::Outside)
        .count();
    if out > 0 {
        let what = if tol.exact() {
            "differ"
        } else {
            "are outside the tolerance"
        };
        problems.push(format!("{out} figure(s) of summary.json {what}"));
    }
    Ok((compared, figures))
}
