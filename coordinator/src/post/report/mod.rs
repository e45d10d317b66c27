//! `DIR/report.md`: one Markdown page that shows what a run found, with its plots in `DIR/plots/`.
//!
//! The report reads only the output folder (`scene.toml`, `summary.json`, `timeseries.csv`,
//! `frames/`), so it can be written for any run after the fact, including one that stopped early:
//! whatever is missing is listed at the top and the rest is still shown.

mod collection;
mod frames;
mod series;

use crate::post::plot::{self, Contact, ContactKind, Disk, ForceChains, LinePlot, Marker, Series};
use crate::post::signal::{self, DampedSine, LinearFit};
use crate::post::study::Study;
use crate::post::table::Table;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub use collection::{Group, groups_of, is_collection, mean_and_error, write_collection};
pub use frames::*;
use series::*;

/// Why no report could be written.
#[derive(Debug)]
pub enum ReportError {
    /// The folder holds none of the files a run writes.
    NotAnOutputFolder(PathBuf),
    /// A file could not be read or written.
    Io(String),
    /// A plot could not be drawn.
    Plot(plot::PlotError),
}

impl std::fmt::Display for ReportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReportError::NotAnOutputFolder(d) => write!(
                f,
                "{} holds no scene.toml, summary.json or timeseries.csv: not a run's output folder",
                d.display()
            ),
            ReportError::Io(m) => write!(f, "report: {m}"),
            ReportError::Plot(e) => write!(f, "report: {e}"),
        }
    }
}

impl std::error::Error for ReportError {}

impl From<plot::PlotError> for ReportError {
    fn from(e: plot::PlotError) -> Self {
        ReportError::Plot(e)
    }
}

/// At most this many force-chain pictures, evenly spaced over the frames.
pub const MAX_PICTURES: usize = 6;

/// Everything the report is made of, as it is gathered.
pub(super) struct Page {
    dir: PathBuf,
    notes: Vec<String>,
    body: String,
}

impl Page {
    fn section(&mut self, title: &str) {
        let _ = write!(self.body, "\n## {title}\n\n");
    }

    fn text(&mut self, text: &str) {
        let _ = writeln!(self.body, "{text}\n");
    }

    /// Embed a plot: the PNG shows everywhere, the SVG is linked for zooming.
    fn image(&mut self, caption: &str, files: &[PathBuf]) {
        let png = files
            .iter()
            .find(|p| p.extension().is_some_and(|e| e == "png"));
        let svg = files
            .iter()
            .find(|p| p.extension().is_some_and(|e| e == "svg"));
        if let Some(png) = png {
            let _ = write!(self.body, "![{caption}]({})", relative(&self.dir, png));
        }
        if let Some(svg) = svg {
            let _ = write!(self.body, " ([SVG]({}))", relative(&self.dir, svg));
        }
        let _ = write!(self.body, "\n\n*{caption}*\n\n");
    }

    fn table(&mut self, header: [&str; 2], rows: &[(String, String)]) {
        let _ = writeln!(self.body, "| {} | {} |\n|---|---|", header[0], header[1]);
        for (k, v) in rows {
            let _ = writeln!(self.body, "| {} | {} |", escape(k), escape(v));
        }
        self.body.push('\n');
    }

    fn plot_stem(&self, name: &str) -> PathBuf {
        self.dir.join("plots").join(name)
    }
}

/// A number for a legend: four significant digits.
pub(super) fn short(v: f64) -> String {
    let digits = if v == 0.0 {
        0
    } else {
        (3 - v.abs().log10().floor() as i32).max(0) as usize
    };
    format!("{v:.digits$}")
}

pub(super) fn escape(cell: &str) -> String {
    cell.replace('|', "\\|").replace('\n', " ")
}

/// A number as a table shows it: integers plain, others to five significant digits (more than
/// any figure here is known to, few enough to read).
pub(super) fn number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v:.0}")
    } else if v.is_finite() && v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e5) {
        format!("{v:.4e}")
    } else if v.is_finite() {
        let decimals = (4 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        v.to_string()
    }
}

/// Leaves of a TOML table as `dotted.key = value` rows; long arrays are summarised.
pub(super) fn flatten_toml(prefix: &str, value: &toml::Value, rows: &mut Vec<(String, String)>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten_toml(&key, v, rows);
            }
        }
        toml::Value::Array(a) if a.iter().all(|v| v.is_table()) => {
            for (i, v) in a.iter().enumerate() {
                flatten_toml(&format!("{prefix}[{i}]"), v, rows);
            }
        }
        toml::Value::Array(a) if a.len() > 8 => {
            rows.push((prefix.into(), format!("[{} values]", a.len())))
        }
        toml::Value::Float(f) => rows.push((prefix.into(), number(*f))),
        toml::Value::String(s) => rows.push((prefix.into(), s.clone())),
        other => rows.push((prefix.into(), other.to_string())),
    }
}

/// Leaves of a JSON object as `dotted.key = value` rows (nulls left out).
pub(super) fn flatten_json(
    prefix: &str,
    value: &serde_json::Value,
    rows: &mut Vec<(String, String)>,
) {
    use serde_json::Value;
    match value {
        Value::Object(m) => {
            for (k, v) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten_json(&key, v, rows);
            }
        }
        Value::Null => {}
        Value::Number(n) => rows.push((prefix.into(), n.as_f64().map_or(n.to_string(), number))),
        Value::String(s) => rows.push((prefix.into(), s.clone())),
        Value::Array(a) if a.len() > 8 => {
            rows.push((prefix.into(), format!("[{} values]", a.len())))
        }
        Value::Array(a) => rows.push((
            prefix.into(),
            a.iter()
                .map(|v| v.as_f64().map_or(v.to_string(), number))
                .collect::<Vec<_>>()
                .join(", "),
        )),
        Value::Bool(b) => rows.push((prefix.into(), b.to_string())),
    }
}

pub(super) fn scene_figure(summary: Option<&serde_json::Value>, key: &str) -> Option<f64> {
    summary?.get("figures")?.get("scene")?.get(key)?.as_f64()
}

/// Write `dir/report.md` and its plots in `dir/plots/`; returns the report's path. A folder that
/// holds no run but sweeps (subfolders with a `sweep.csv`) gets the collection's page
/// ([`write_collection`]).
pub fn write_report(dir: &Path) -> Result<PathBuf, ReportError> {
    let has = |name: &str| dir.join(name).is_file();
    if !has("scene.toml") && !has("summary.json") && !has("timeseries.csv") {
        if is_collection(dir) {
            return write_collection(dir);
        }
        return Err(ReportError::NotAnOutputFolder(dir.to_path_buf()));
    }
    let mut page = Page {
        dir: dir.to_path_buf(),
        notes: Vec::new(),
        body: String::new(),
    };
    let summary = read_summary(&mut page);
    scene_section(&mut page);
    figures_section(&mut page, summary.as_ref());
    match Table::read(&dir.join("timeseries.csv")) {
        Ok(series) => series_sections(&mut page, &series, summary.as_ref())?,
        Err(_) => page
            .notes
            .push("no `timeseries.csv`: no histories, spectra or fits".into()),
    }
    resonance_section(&mut page, summary.as_ref())?;
    arches_section(&mut page)?;
    settled_and_peak_section(&mut page, summary.as_ref())?;
    frames_section(&mut page)?;
    let path = dir.join("report.md");
    std::fs::write(&path, assemble(&page, summary.as_ref()))
        .map_err(|e| ReportError::Io(format!("{}: {e}", path.display())))?;
    Ok(path)
}

pub(super) fn assemble(page: &Page, summary: Option<&serde_json::Value>) -> String {
    let name = summary
        .and_then(|s| s.get("scene"))
        .and_then(|s| s.as_str())
        .unwrap_or("a run");
    let mut out = format!(
        "# Report: {name}\n\nOutput folder `{}`.\n",
        page.dir.display()
    );
    if let Some(stability) = summary.and_then(|s| s.get("stability")) {
        out.push_str(&stability_section(stability));
    }
    if !page.notes.is_empty() {
        out.push_str("\n## Missing or partial data\n\n");
        for n in &page.notes {
            let _ = writeln!(out, "- {n}");
        }
    }
    out.push_str(&page.body);
    out
}

/// The stability guard's verdict, first on the page: an unstable run's figures are not results.
pub(super) fn stability_section(s: &serde_json::Value) -> String {
    let mut out = String::from("\n## Stability\n\n");
    let verdict = s["verdict"].as_str().unwrap_or("unknown");
    if let Some(v) = s.get("first_violation").filter(|v| !v.is_null()) {
        let _ = writeln!(
            out,
            "**UNSTABLE: the run was stopped at t = {:.6e} s (coupling step {}); nothing below \
             is a physical result.**\n\n{}\n",
            v["t_s"].as_f64().unwrap_or(f64::NAN),
            v["step"],
            v["diagnosis"].as_str().unwrap_or("")
        );
    } else {
        if let Some(w) = s["warning"].as_str() {
            let _ = writeln!(out, "**Warning:** {w}.\n");
        }
        let _ = writeln!(
            out,
            "Verdict: **{verdict}** (guard {}, checks: {}).\n",
            s["guard"].as_str().unwrap_or("?"),
            s["checks"]
                .as_array()
                .map(|c| c
                    .iter()
                    .filter_map(|x| x.as_str())
                    .collect::<Vec<_>>()
                    .join(", "))
                .unwrap_or_default()
        );
    }
    let w = &s["worst"];
    let num = |k: &str| {
        w[k].as_f64()
            .map_or("-".to_string(), |x| format!("{x:.3e}"))
    };
    let t = &s["thresholds"];
    let _ = writeln!(
        out,
        "| worst over the run | value | limit |\n|---|---|---|\n\
         | interface energy error / energy scale | {} | {} |\n\
         | energy created / energy scale | {} | {} |\n\
         | largest overlap / radius | {} | {} |\n\
         | energy scale (J) | {} | |",
        num("interface_energy_error_over_scale"),
        t["energy_tolerance"],
        num("energy_created_over_scale"),
        t.get("created_tolerance").unwrap_or(&t["energy_tolerance"]),
        num("max_overlap_ratio"),
        t["max_overlap_ratio"],
        num("energy_scale_j"),
    );
    out
}

pub(super) fn read_summary(page: &mut Page) -> Option<serde_json::Value> {
    let path = page.dir.join("summary.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        page.notes.push(
            "no `summary.json`: the run did not finish (figures of merit, timing and final values \
             are unknown)"
                .into(),
        );
        return None;
    };
    match serde_json::from_str(&text) {
        Ok(v) => Some(v),
        Err(e) => {
            page.notes
                .push(format!("`summary.json` does not parse: {e}"));
            None
        }
    }
}

pub(super) fn scene_section(page: &mut Page) {
    let Ok(text) = std::fs::read_to_string(page.dir.join("scene.toml")) else {
        page.notes
            .push("no `scene.toml`: the scene's parameters are unknown".into());
        return;
    };
    match text.parse::<toml::Table>() {
        Ok(table) => {
            let mut rows = Vec::new();
            flatten_toml("", &toml::Value::Table(table), &mut rows);
            page.section("Scene");
            page.table(["parameter", "value"], &rows);
        }
        Err(e) => page.notes.push(format!("`scene.toml` does not parse: {e}")),
    }
}

pub(super) fn figures_section(page: &mut Page, summary: Option<&serde_json::Value>) {
    let Some(summary) = summary else { return };
    let mut rows = Vec::new();
    flatten_json("", summary, &mut rows);
    // The study's figures (the paper's numbers) first; the run's bookkeeping after.
    let (study, run): (Vec<_>, Vec<_>) = rows
        .into_iter()
        .partition(|(k, _)| k.starts_with("figures.scene."));
    page.section("Figures of merit (summary.json)");
    if study.is_empty() {
        page.text("The summary has no `figures.scene`: the scene defines no study figures.");
    } else {
        let study: Vec<(String, String)> = study
            .into_iter()
            .map(|(k, v)| (k["figures.scene.".len()..].to_string(), v))
            .collect();
        page.table(["figure (figures.scene)", "value"], &study);
    }
    page.section("Run details (summary.json)");
    page.table(["quantity", "value"], &run);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evenly_spaced_keeps_both_ends() {
        assert_eq!(evenly_spaced(3, 6), vec![0, 1, 2]);
        assert_eq!(evenly_spaced(11, 6), vec![0, 2, 4, 6, 8, 10]);
        assert_eq!(evenly_spaced(100, 1), vec![99]);
        assert_eq!(evenly_spaced(5, 0), Vec::<usize>::new());
    }

    #[test]
    fn numbers_show_five_significant_digits() {
        assert_eq!(number(1400.0000001), "1400.0");
        assert_eq!(number(0.99954321), "0.99954");
        assert_eq!(number(44.742419), "44.742");
        assert_eq!(number(2.5e-5), "2.5000e-5");
        assert_eq!(number(3.0), "3");
        assert_eq!(number(f64::NAN), "NaN");
    }

    #[test]
    fn a_cut_short_row_is_counted_not_parsed() {
        let t = Table::parse("a,b\n1,2\n3\n");
        assert_eq!(t.rows.len(), 1);
        assert_eq!(t.malformed, 1);
        assert_eq!(t.numbers("b"), Some(vec![2.0]));
        assert_eq!(t.numbers("c"), None);
    }
}
