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
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::plot::{self, LinePlot, Series};
use crate::report::Table;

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
    /// Dotted key, e.g. `coupling.dem_substeps`.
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
    let (rows, ga, gb) = compare_rows(&ta, &tb, tol, &mut problems);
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
// timeseries.csv

fn read_series(dir: &Path) -> Result<Table, CompareError> {
    let path = dir.join("timeseries.csv");
    let table = Table::read(&path).map_err(|e| unreadable(path.clone(), e))?;
    if table.columns.is_empty() {
        return Err(unreadable(path, "empty: no header"));
    }
    let Some(t) = table.numbers("t") else {
        return Err(unreadable(path, "no `t` column"));
    };
    if let Some(i) = t.iter().position(|v| !v.is_finite()) {
        return Err(unreadable(path, format!("row {i}: `t` is not a number")));
    }
    if let Some(i) = t.windows(2).position(|w| w[1] < w[0]) {
        return Err(unreadable(
            path,
            format!("row {}: `t` goes back in time", i + 1),
        ));
    }
    Ok(table)
}

fn tube_dt(ta: &[f64], tol: Tolerance) -> f64 {
    match (ta.first(), ta.last()) {
        (Some(t0), Some(t1)) => tol.rel() * (t1 - t0),
        _ => 0.0,
    }
}

fn span(t: &[f64]) -> Option<(f64, f64)> {
    Some((*t.first()?, *t.last()?))
}

/// Row counts, cut-short rows and the time grids; returns the rows and both `t` columns.
fn compare_rows(
    a: &Table,
    b: &Table,
    tol: Tolerance,
    problems: &mut Vec<String>,
) -> (Rows, Vec<f64>, Vec<f64>) {
    let ga = a.numbers("t").unwrap_or_default();
    let gb = b.numbers("t").unwrap_or_default();
    let (wa, wb) = (
        a.words("t").unwrap_or_default(),
        b.words("t").unwrap_or_default(),
    );
    let mismatch = wa
        .iter()
        .zip(&wb)
        .position(|(x, y)| x != y)
        .map(|i| (i, ga[i], gb[i]));
    let rows = Rows {
        a: ga.len(),
        b: gb.len(),
        a_span: span(&ga),
        b_span: span(&gb),
        cut_short: (a.malformed, b.malformed),
        first_time_mismatch: mismatch,
    };
    let end = |s: Option<(f64, f64)>| s.map_or("-".into(), |s| format!("t = {}", s.1));
    if rows.a != rows.b {
        let (short, long) = if rows.b < rows.a {
            ("B", "A")
        } else {
            ("A", "B")
        };
        problems.push(format!(
            "{short} stopped early: {} rows to {} against {long}'s {} rows to {}",
            rows.a.min(rows.b),
            end(if short == "B" {
                rows.b_span
            } else {
                rows.a_span
            }),
            rows.a.max(rows.b),
            end(if short == "B" {
                rows.a_span
            } else {
                rows.b_span
            }),
        ));
    }
    for (side, n) in [("A", a.malformed), ("B", b.malformed)] {
        if n > 0 {
            problems.push(format!(
                "{side}'s timeseries.csv has {n} row(s) cut short (the run stopped while \
                 writing), left out"
            ));
        }
    }
    if let Some((i, x, y)) = mismatch {
        let dt = tube_dt(&ga, tol);
        let off = ga.iter().zip(&gb).any(|(x, y)| (x - y).abs() > dt);
        if tol.exact() || off {
            problems.push(format!(
                "rows at different times from row {i} on (A t = {x}, B t = {y}); B is compared \
                 with A interpolated at B's times"
            ));
        }
    }
    (rows, ga, gb)
}

/// Range maximum and minimum in O(1) after an O(n log n) build (the tube's sweep in time).
struct RangeExtrema {
    max: Vec<Vec<f64>>,
    min: Vec<Vec<f64>>,
}

impl RangeExtrema {
    fn new(v: &[f64]) -> RangeExtrema {
        let (mut max, mut min) = (vec![v.to_vec()], vec![v.to_vec()]);
        let mut w = 1;
        while 2 * w <= v.len() {
            let (pm, pn) = (max.last().unwrap(), min.last().unwrap());
            let m = (0..=v.len() - 2 * w)
                .map(|i| pm[i].max(pm[i + w]))
                .collect();
            let n = (0..=v.len() - 2 * w)
                .map(|i| pn[i].min(pn[i + w]))
                .collect();
            max.push(m);
            min.push(n);
            w *= 2;
        }
        RangeExtrema { max, min }
    }

    /// `(min, max)` over `lo..hi` (non-empty).
    fn get(&self, lo: usize, hi: usize) -> (f64, f64) {
        let k = (hi - lo).ilog2() as usize;
        let w = 1 << k;
        (
            self.min[k][lo].min(self.min[k][hi - w]),
            self.max[k][lo].max(self.max[k][hi - w]),
        )
    }
}

/// A's value at `t`, exact at its own rows, linear between them; `None` outside its span.
fn value_at(ta: &[f64], va: &[f64], t: f64) -> Option<f64> {
    let i = ta.partition_point(|x| *x < t);
    if i < ta.len() && ta[i] == t {
        return Some(va[i]);
    }
    if i == 0 || i == ta.len() {
        return None;
    }
    let s = (t - ta[i - 1]) / (ta[i] - ta[i - 1]);
    Some(va[i - 1] + s * (va[i] - va[i - 1]))
}

/// The tube around A at `t`: A's extremes over `[t - dt, t + dt]`, widened by `dy`.
fn tube_at(ta: &[f64], va: &[f64], ext: &RangeExtrema, t: f64, dt: f64, dy: f64) -> (f64, f64) {
    let (lo, hi) = (t - dt, t + dt);
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    let (i, j) = (
        ta.partition_point(|x| *x < lo),
        ta.partition_point(|x| *x <= hi),
    );
    if i < j {
        (min, max) = ext.get(i, j);
    }
    for end in [lo, hi] {
        if let Some(v) = value_at(ta, va, end) {
            (min, max) = (min.min(v), max.max(v));
        }
    }
    (min - dy, max + dy)
}

/// The smallest and largest finite value; the range the tube's value width is relative to
/// (the magnitude for a constant column).
fn range_of(v: &[f64]) -> (f64, f64) {
    let (lo, hi) = v
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    let range = if hi > lo {
        hi - lo
    } else if lo.is_finite() {
        lo.abs()
    } else {
        0.0
    };
    (lo, range)
}

fn compare_column(
    name: &str,
    a: &Table,
    b: &Table,
    ga: &[f64],
    gb: &[f64],
    tol: Tolerance,
) -> Column {
    let (va, vb) = (a.numbers(name).unwrap(), b.numbers(name).unwrap());
    let (wa, wb) = (a.words(name).unwrap(), b.words(name).unwrap());
    let (wta, wtb) = (a.words("t").unwrap(), b.words("t").unwrap());
    // Same time and same text in the same row: the same bits.
    let same = |row: usize| row < wa.len() && wta[row] == wtb[row] && wa[row] == wb[row];
    let (lo, range) = range_of(&va);
    let (dt, dy) = (tube_dt(ga, tol), tol.abs() + tol.rel() * range);
    let finite: Vec<f64> = va
        .iter()
        .map(|v| if v.is_nan() { lo } else { *v })
        .collect();
    let ext = RangeExtrema::new(&finite);
    let mut col = Column {
        name: name.to_string(),
        verdict: Verdict::Identical,
        max_abs: 0.0,
        max_rel: 0.0,
        first_out: None,
        rows_out: 0,
        rows_compared: 0,
    };
    let mut all_same = true;
    for (row, (&t, &y)) in gb.iter().zip(&vb).enumerate() {
        let Some(x) = value_at(ga, &va, t) else {
            continue;
        };
        col.rows_compared += 1;
        if same(row) {
            continue;
        }
        all_same = false;
        let d = (y - x).abs();
        if d.is_finite() {
            col.max_abs = col.max_abs.max(d);
            col.max_rel = col
                .max_rel
                .max(if x != 0.0 { d / x.abs() } else { f64::INFINITY });
        }
        let out = if tol.exact() {
            true
        } else if !(x.is_finite() && y.is_finite()) {
            !(x == y || (x.is_nan() && y.is_nan()))
        } else {
            let (l, u) = tube_at(ga, &va, &ext, t, dt, dy);
            !(l <= y && y <= u)
        };
        if out {
            col.rows_out += 1;
            col.first_out.get_or_insert(Point { row, t, a: x, b: y });
        }
    }
    col.verdict = if all_same {
        Verdict::Identical
    } else if col.rows_out == 0 {
        Verdict::Within
    } else {
        Verdict::Outside
    };
    col
}

fn compare_columns(
    a: &Table,
    b: &Table,
    ga: &[f64],
    gb: &[f64],
    opts: &Options,
    problems: &mut Vec<String>,
) -> (Vec<Column>, Vec<Unmatched>) {
    let wanted = |c: &String| opts.series.is_empty() || opts.series.contains(c);
    let in_a: Vec<&String> = a.columns.iter().filter(|c| wanted(c)).collect();
    let in_b: Vec<&String> = b.columns.iter().filter(|c| wanted(c)).collect();
    for s in &opts.series {
        if !a.columns.contains(s) && !b.columns.contains(s) {
            problems.push(format!("--series {s}: no such column in A or B"));
        }
    }
    let mut only_a: Vec<&String> = in_a.iter().copied().filter(|c| !in_b.contains(c)).collect();
    let mut only_b: Vec<&String> = in_b.iter().copied().filter(|c| !in_a.contains(c)).collect();
    let mut unmatched = Vec::new();
    // A column on each side with the same text in every row is the same column renamed.
    only_a.retain(|ca| {
        let wa = a.words(ca);
        match only_b.iter().position(|cb| b.words(cb) == wa) {
            Some(k) => {
                unmatched.push(Unmatched::Renamed {
                    a: (*ca).clone(),
                    b: only_b.remove(k).clone(),
                });
                false
            }
            None => true,
        }
    });
    unmatched.extend(
        only_a
            .into_iter()
            .map(|n| Unmatched::MissingInB { name: n.clone() }),
    );
    unmatched.extend(
        only_b
            .into_iter()
            .map(|n| Unmatched::ExtraInB { name: n.clone() }),
    );
    for u in &unmatched {
        problems.push(match u {
            Unmatched::MissingInB { name } => format!("column `{name}` is in A, not in B"),
            Unmatched::ExtraInB { name } => format!("column `{name}` is in B, not in A"),
            Unmatched::Renamed { a, b } => {
                format!("column `{a}` of A is called `{b}` in B (same values)")
            }
        });
    }
    let columns: Vec<Column> = in_a
        .iter()
        .filter(|c| in_b.contains(c))
        .map(|c| compare_column(c, a, b, ga, gb, opts.tolerance))
        .collect();
    let out: Vec<&str> = columns
        .iter()
        .filter(|c| c.verdict == Verdict::Outside)
        .map(|c| c.name.as_str())
        .collect();
    if !out.is_empty() {
        let what = if opts.tolerance.exact() {
            "differ"
        } else {
            "leave the tolerance tube"
        };
        problems.push(format!(
            "{} column(s) {what}: {}",
            out.len(),
            out.join(", ")
        ));
    }
    (columns, unmatched)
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

// ---------------------------------------------------------------------------------------------
// plots

fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// An overlay of A and B and a plot of `B - A` with the tube's value half-width, for each
/// column that is not identical, in `B/compare/` (emptied first, so no stale plot remains).
fn overlay_plots(
    c: &Comparison,
    a: &Table,
    b: &Table,
    ga: &[f64],
    gb: &[f64],
) -> Result<Vec<PathBuf>, plot::PlotError> {
    let dir = c.b.join("compare");
    let _ = std::fs::remove_dir_all(&dir);
    let mut differing: Vec<&Column> = c
        .columns
        .iter()
        .filter(|col| col.verdict != Verdict::Identical)
        .collect();
    // Furthest out first: most rows out of the tube, then largest difference.
    differing.sort_by(|x, y| {
        y.rows_out
            .cmp(&x.rows_out)
            .then(y.max_abs.total_cmp(&x.max_abs))
    });
    let mut files = Vec::new();
    for col in differing.into_iter().take(MAX_PLOTS) {
        let (va, vb) = (a.numbers(&col.name).unwrap(), b.numbers(&col.name).unwrap());
        let (t_d, d): (Vec<f64>, Vec<f64>) = gb
            .iter()
            .zip(&vb)
            .filter_map(|(&t, &y)| value_at(ga, &va, t).map(|x| (t, y - x)))
            .unzip();
        let mut diff = vec![Series::new("B - A", &t_d, &d)];
        if let Some((_, rel, abs)) = c.tube {
            let dy = abs + rel * range_of(&va).1;
            let ends = [
                t_d.first().copied().unwrap_or(0.0),
                t_d.last().copied().unwrap_or(1.0),
            ];
            diff.push(Series::new("+ tube half-width", &ends, &[dy, dy]));
            diff.push(Series::new("- tube half-width", &ends, &[-dy, -dy]));
        }
        let panels = [
            LinePlot {
                title: format!("{}: A and B", col.name),
                x_label: "time (s)".into(),
                y_label: col.name.clone(),
                series: vec![Series::new("A", ga, &va), Series::new("B", gb, &vb)],
                markers: Vec::new(),
            },
            LinePlot {
                title: format!("{}: B - A", col.name),
                x_label: "time (s)".into(),
                y_label: "difference".into(),
                series: diff,
                markers: Vec::new(),
            },
        ];
        files.extend(plot::stacked_plot(
            &panels,
            &dir.join(file_stem(&col.name)),
        )?);
    }
    Ok(files)
}

// ---------------------------------------------------------------------------------------------
// the table

/// A time as the eye reads it: to the nanosecond, trailing zeros dropped.
fn time(t: f64) -> String {
    let s = format!("{t:.9}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A JSON figure with six significant digits if it is a number.
fn figure(v: &Option<String>) -> String {
    match v.as_deref().map(|x| (x, x.parse::<f64>())) {
        None => "(absent)".into(),
        Some((_, Ok(x))) if x.fract() != 0.0 => format!("{x:.6e}"),
        Some((x, _)) => x.to_string(),
    }
}

fn g(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        v.to_string()
    } else {
        format!("{v:.3e}")
    }
}

/// The comparison as a table for the terminal.
pub fn render(c: &Comparison) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "A (reference): {}\nB:             {}",
        c.a.display(),
        c.b.display()
    );
    let _ = match c.tube {
        None => writeln!(s, "tolerance:     none: identical to the bit"),
        Some((dt, rel, abs)) => writeln!(
            s,
            "tolerance:     tube of +-{} s in time, +-({} + {} x range of A) in value; \
             figures |B-A| <= {} + {} |A|",
            g(dt),
            g(abs),
            g(rel),
            g(abs),
            g(rel)
        ),
    };
    if c.scene.is_empty() {
        let _ = writeln!(s, "\nscene.toml:    identical ({} keys)", c.scene_keys);
    } else {
        let _ = writeln!(
            s,
            "\nscene.toml:    {} key(s) differ (shown, not judged)",
            c.scene.len()
        );
        let w = c.scene.iter().map(|d| d.key.len()).max().unwrap_or(0);
        for d in &c.scene {
            let side = |v: &Option<String>| v.clone().unwrap_or_else(|| "(absent)".into());
            let _ = writeln!(s, "  {:w$}  {}  ->  {}", d.key, side(&d.a), side(&d.b));
        }
    }
    let r = &c.rows;
    let span = |x: Option<(f64, f64)>| {
        x.map_or("no rows".into(), |(a, b)| {
            format!("t = {} .. {} s", time(a), time(b))
        })
    };
    let rows = if r.a == r.b && r.a_span == r.b_span {
        format!("{} rows in both, {}", r.a, span(r.a_span))
    } else {
        format!(
            "A {} rows, {}; B {} rows, {}",
            r.a,
            span(r.a_span),
            r.b,
            span(r.b_span)
        )
    };
    let _ = writeln!(
        s,
        "\ntimeseries.csv: {rows}; {} column(s) in both",
        c.columns.len()
    );
    let same: Vec<&str> = c
        .columns
        .iter()
        .filter(|x| x.verdict == Verdict::Identical)
        .map(|x| x.name.as_str())
        .collect();
    let rest: Vec<&Column> = c
        .columns
        .iter()
        .filter(|x| x.verdict != Verdict::Identical)
        .collect();
    if !rest.is_empty() {
        let w = rest.iter().map(|x| x.name.len()).max().unwrap_or(0).max(6);
        let _ = writeln!(
            s,
            "  {:w$}  {:8}  {:>10}  {:>10}  {:>9}  first out",
            "column", "verdict", "max |B-A|", "max rel", "rows out"
        );
        for x in rest {
            let verdict = match x.verdict {
                Verdict::Within => "within",
                _ if c.tube.is_none() => "DIFFERS",
                _ => "OUTSIDE",
            };
            let first = x.first_out.map_or("-".into(), |p| {
                format!("row {}, t = {} s: B-A = {}", p.row, time(p.t), g(p.b - p.a))
            });
            let out = format!("{}/{}", x.rows_out, x.rows_compared);
            let _ = writeln!(
                s,
                "  {:w$}  {verdict:8}  {:>10}  {:>10}  {out:>9}  {first}",
                x.name,
                g(x.max_abs),
                g(x.max_rel)
            );
        }
    }
    if !same.is_empty() {
        if same.len() == c.columns.len() {
            let _ = writeln!(s, "  all {} columns identical to the bit", same.len());
        } else {
            let _ = writeln!(
                s,
                "  {} column(s) identical to the bit: {}",
                same.len(),
                same.join(", ")
            );
        }
    }
    if c.figures.is_empty() {
        let _ = writeln!(
            s,
            "\nsummary.json:  {} figure(s), all identical",
            c.figures_compared
        );
    } else {
        let _ = writeln!(
            s,
            "\nsummary.json:  {} figure(s), {} not identical",
            c.figures_compared,
            c.figures.len()
        );
        let w = c.figures.iter().map(|f| f.key.len()).max().unwrap_or(0);
        for f in &c.figures {
            let v = match f.verdict {
                Verdict::Within => "within",
                _ if c.tube.is_none() => "DIFFERS",
                _ => "OUTSIDE",
            };
            let rel = match (f.a.as_deref(), f.b.as_deref()) {
                (Some(a), Some(b)) => match (a.parse::<f64>(), b.parse::<f64>()) {
                    (Ok(a), Ok(b)) if a != 0.0 => format!("  (rel {})", g((b - a).abs() / a.abs())),
                    _ => String::new(),
                },
                _ => String::new(),
            };
            let (a, b) = (figure(&f.a), figure(&f.b));
            let _ = writeln!(s, "  {:w$}  {v:8}  {a:>13}  ->  {b:>13}{rel}", f.key);
        }
    }
    if !c.plots.is_empty() {
        let _ = writeln!(
            s,
            "\nplots:         {} ({} file(s))",
            c.b.join("compare").display(),
            c.plots.len()
        );
    }
    let verdict = if c.identical() {
        "IDENTICAL".to_string()
    } else if c.passes() {
        "WITHIN TOLERANCE".to_string()
    } else {
        format!("DIFFERENT\n  {}", c.problems.join("\n  "))
    };
    let _ = writeln!(s, "\nverdict:       {verdict}");
    s
}
