//! `DIR/report.md`: one Markdown page that shows what a run found, with its plots in `DIR/plots/`.
//!
//! The report reads only the output folder (`scene.toml`, `summary.json`, `timeseries.csv`,
//! `frames/`), so it can be written for any run after the fact, including one that stopped early:
//! whatever is missing is listed at the top and the rest is still shown.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::post::plot::{self, Contact, ContactKind, Disk, ForceChains, LinePlot, Marker, Series};
use crate::post::signal::{self, DampedSine, LinearFit};
use crate::post::study::Study;
use crate::post::table::Table;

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

/// One frame of the layer: disks, contacts and the beam surface.
#[derive(Debug, Clone, Default)]
pub struct Frame {
    /// Frame number.
    pub index: u64,
    /// Simulated time, s.
    pub t: f64,
    /// Disks (`frames/dem_particles_NNNNNN.csv`).
    pub disks: Vec<Disk>,
    /// Contacts (`frames/dem_contacts_NNNNNN.csv`).
    pub contacts: Vec<Contact>,
    /// Beam top-surface samples (`frames/beam_NNNNNN.csv`).
    pub beam: Vec<(f64, f64)>,
}

/// The frames `(number, time)` listed in `DIR/frames/index.csv`.
pub fn frame_index(dir: &Path) -> std::io::Result<Vec<(u64, f64)>> {
    let table = Table::read(&dir.join("frames").join("index.csv"))?;
    let numbers = table.numbers("frame").unwrap_or_default();
    let times = table.numbers("t").unwrap_or_default();
    Ok(numbers
        .into_iter()
        .zip(times)
        .filter(|(n, t)| n.is_finite() && *n >= 0.0 && t.is_finite())
        .map(|(n, t)| (n as u64, t))
        .collect())
}

fn frame_file(dir: &Path, stem: &str, index: u64) -> PathBuf {
    dir.join("frames").join(format!("{stem}_{index:06}.csv"))
}

fn columns<const N: usize>(table: &Table, names: [&str; N]) -> Option<[Vec<f64>; N]> {
    let mut out: [Vec<f64>; N] = std::array::from_fn(|_| Vec::new());
    for (slot, name) in out.iter_mut().zip(names) {
        *slot = table.numbers(name)?;
    }
    Some(out)
}

/// Disks from a `dem_particles` file (`x,y,radius,vx,vy,omega`; only position and radius used).
pub fn parse_particles(table: &Table) -> Option<Vec<Disk>> {
    let [x, y, r] = columns(table, ["x", "y", "radius"])?;
    Some(
        (0..x.len())
            .map(|i| Disk {
                x: x[i],
                y: y[i],
                radius: r[i],
            })
            .filter(|d| d.x.is_finite() && d.y.is_finite() && d.radius > 0.0)
            .collect(),
    )
}

/// Contacts from a `dem_contacts` file (`x1,y1,x2,y2,normal_force,tangential_force,kind`).
pub fn parse_contacts(table: &Table) -> Option<Vec<Contact>> {
    let [x1, y1, x2, y2, f] = columns(table, ["x1", "y1", "x2", "y2", "normal_force"])?;
    let kinds = table.words("kind")?;
    Some(
        (0..x1.len())
            .filter_map(|i| {
                let kind = match kinds[i] {
                    "particle" => ContactKind::Particle,
                    "wall" => ContactKind::Wall,
                    "boundary" => ContactKind::Boundary,
                    _ => return None,
                };
                let c = Contact {
                    from: (x1[i], y1[i]),
                    to: (x2[i], y2[i]),
                    normal_force: f[i],
                    kind,
                };
                [x1[i], y1[i], x2[i], y2[i], f[i]]
                    .iter()
                    .all(|v| v.is_finite())
                    .then_some(c)
            })
            .collect(),
    )
}

/// Beam surface points from a `beam` file (`x,y`).
pub fn parse_beam(table: &Table) -> Option<Vec<(f64, f64)>> {
    let [x, y] = columns(table, ["x", "y"])?;
    Some(
        x.into_iter()
            .zip(y)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .collect(),
    )
}

/// Read frame `index` at time `t`; what is missing or unreadable is added to `notes`.
pub fn read_frame(dir: &Path, index: u64, t: f64, notes: &mut Vec<String>) -> Frame {
    let mut frame = Frame {
        index,
        t,
        ..Frame::default()
    };
    let mut load = |stem: &str, what: &str| -> Option<Table> {
        let path = frame_file(dir, stem, index);
        match Table::read(&path) {
            Ok(t) => Some(t),
            Err(_) => {
                notes.push(format!(
                    "frame {index}: no {what} (`{}`)",
                    relative(dir, &path)
                ));
                None
            }
        }
    };
    let particles = load("dem_particles", "particles");
    let contacts = load("dem_contacts", "contacts");
    let beam = load("beam", "beam surface");
    let mut unreadable =
        |what: &str| notes.push(format!("frame {index}: the {what} file lacks columns"));
    if let Some(t) = particles {
        frame.disks = parse_particles(&t).unwrap_or_else(|| {
            unreadable("particles");
            Vec::new()
        });
    }
    if let Some(t) = contacts {
        frame.contacts = parse_contacts(&t).unwrap_or_else(|| {
            unreadable("contacts");
            Vec::new()
        });
    }
    if let Some(t) = beam {
        frame.beam = parse_beam(&t).unwrap_or_else(|| {
            unreadable("beam surface");
            Vec::new()
        });
    }
    frame
}

fn relative(dir: &Path, path: &Path) -> String {
    path.strip_prefix(dir).unwrap_or(path).display().to_string()
}

/// Up to `max` of `n` items, evenly spaced and always including the first and the last.
pub fn evenly_spaced(n: usize, max: usize) -> Vec<usize> {
    if n <= max {
        return (0..n).collect();
    }
    match max {
        0 => return Vec::new(),
        1 => return vec![n - 1],
        _ => {}
    }
    let mut picks: Vec<usize> = (0..max)
        .map(|k| ((k * (n - 1)) as f64 / (max - 1) as f64).round() as usize)
        .collect();
    picks.dedup();
    picks
}

/// Everything the report is made of, as it is gathered.
struct Page {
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
fn short(v: f64) -> String {
    let digits = if v == 0.0 {
        0
    } else {
        (3 - v.abs().log10().floor() as i32).max(0) as usize
    };
    format!("{v:.digits$}")
}

fn escape(cell: &str) -> String {
    cell.replace('|', "\\|").replace('\n', " ")
}

/// A number as a table shows it: integers plain, others to five significant digits (more than
/// any figure here is known to, few enough to read).
fn number(v: f64) -> String {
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
fn flatten_toml(prefix: &str, value: &toml::Value, rows: &mut Vec<(String, String)>) {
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
fn flatten_json(prefix: &str, value: &serde_json::Value, rows: &mut Vec<(String, String)>) {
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

fn scene_figure(summary: Option<&serde_json::Value>, key: &str) -> Option<f64> {
    summary?.get("figures")?.get("scene")?.get(key)?.as_f64()
}

/// Write `dir/report.md` and its plots in `dir/plots/`; returns the report's path.
pub fn write_report(dir: &Path) -> Result<PathBuf, ReportError> {
    let has = |name: &str| dir.join(name).is_file();
    if !has("scene.toml") && !has("summary.json") && !has("timeseries.csv") {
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
    frames_section(&mut page)?;
    let path = dir.join("report.md");
    std::fs::write(&path, assemble(&page, summary.as_ref()))
        .map_err(|e| ReportError::Io(format!("{}: {e}", path.display())))?;
    Ok(path)
}

fn assemble(page: &Page, summary: Option<&serde_json::Value>) -> String {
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
fn stability_section(s: &serde_json::Value) -> String {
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
        t["energy_tolerance"],
        num("max_overlap_ratio"),
        t["max_overlap_ratio"],
        num("energy_scale_j"),
    );
    out
}

fn read_summary(page: &mut Page) -> Option<serde_json::Value> {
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

fn scene_section(page: &mut Page) {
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

fn figures_section(page: &mut Page, summary: Option<&serde_json::Value>) {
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

/// The time-series parts: histories, spectrum and fit, energy, force-deflection, wall share.
fn series_sections(
    page: &mut Page,
    series: &Table,
    summary: Option<&serde_json::Value>,
) -> Result<(), ReportError> {
    if series.malformed > 0 {
        page.notes.push(format!(
            "`timeseries.csv`: {} row(s) cut short were left out",
            series.malformed
        ));
    }
    let Some(t) = series.numbers("t") else {
        page.notes.push("`timeseries.csv` has no `t` column".into());
        return Ok(());
    };
    if t.len() < 2 {
        page.notes.push(format!(
            "`timeseries.csv` has {} row(s): too few for histories",
            t.len()
        ));
        return Ok(());
    }
    let mut derived = Vec::new();
    match series.numbers("beam.w_mid") {
        Some(w) => {
            let study = Phases::read(&page.dir);
            deflection_plots(page, &t, &w, &study, series, summary, &mut derived)?;
            if study.bends(series) {
                force_deflection(page, &t, &w, &study, series, summary, &mut derived)?;
            }
        }
        None => page
            .notes
            .push("no `beam.w_mid` column: no deflection history or spectrum".into()),
    }
    energy_plot(page, &t, series)?;
    wall_share(page, &t, series, summary, &mut derived)?;
    if !derived.is_empty() {
        page.section("Derived from the time series");
        page.table(["quantity", "value"], &derived);
    }
    Ok(())
}

/// Whether `beam.load` varies: without a `[study]`, a varying load means a quasi-static push-up
/// and a constant one a free vibration.
fn is_loaded(series: &Table) -> bool {
    series.numbers("beam.load").is_some_and(|load| {
        let finite = load.iter().filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
        hi > lo
    })
}

/// The phases of the run's `[study]` (the one [`Study`] of `scene.toml`), which decide which
/// rows each analysis uses: a free vibration is fitted only after the release, a bending record is
/// measured from the settled state. Without a study the record's load decides.
#[derive(Debug, Clone, Default)]
struct Phases {
    kind: Option<&'static str>,
    settle_time: Option<f64>,
    release_time: Option<f64>,
}

impl Phases {
    fn read(dir: &Path) -> Phases {
        let study: Option<Study> = std::fs::read_to_string(dir.join("scene.toml"))
            .ok()
            .and_then(|t| t.parse::<toml::Table>().ok())
            .and_then(|t| interface::scene::sub_table("scene.toml", &t, "study").ok())
            .flatten();
        Phases {
            kind: study.as_ref().map(Study::name),
            settle_time: study.as_ref().map(Study::settle_time),
            release_time: match study {
                Some(Study::FreeVibration { release_time, .. }) => Some(release_time),
                _ => None,
            },
        }
    }

    fn vibrates(&self, series: &Table) -> bool {
        match self.kind {
            Some(kind) => kind == "free-vibration",
            None => !is_loaded(series),
        }
    }

    fn bends(&self, series: &Table) -> bool {
        match self.kind {
            Some(kind) => kind == "bending",
            None => is_loaded(series),
        }
    }

    /// Phase boundaries as markers on a time axis.
    fn markers(&self) -> Vec<Marker> {
        let mut m = Vec::new();
        if let Some(t) = self.settle_time {
            m.push(Marker {
                x: t,
                label: format!("settled, {} s", short(t)),
            });
        }
        if let Some(t) = self.release_time {
            m.push(Marker {
                x: t,
                label: format!("released, {} s", short(t)),
            });
        }
        m
    }

    /// The first row of the free vibration: two rows after the release, since the load drops
    /// within one step and the row at the release still carries it.
    fn free_start(&self, t: &[f64]) -> usize {
        let Some(release) = self.release_time else {
            return 0;
        };
        t.iter()
            .position(|&x| x > release)
            .map_or(t.len(), |i| (i + 2).min(t.len()))
    }
}

fn deflection_plots(
    page: &mut Page,
    t: &[f64],
    w: &[f64],
    study: &Phases,
    series: &Table,
    summary: Option<&serde_json::Value>,
    derived: &mut Vec<(String, String)>,
) -> Result<(), ReportError> {
    let mm: Vec<f64> = w.iter().map(|v| v * 1e3).collect();
    page.section("Midspan deflection");
    let history = LinePlot {
        title: "Midspan deflection".into(),
        x_label: "time t (s)".into(),
        y_label: "midspan deflection w (mm)".into(),
        series: vec![Series::new("w_mid", t, &mm)],
        markers: study.markers(),
    };
    let files = plot::line_plot(&history, &page.plot_stem("w_mid"))?;
    page.image("Midspan deflection against time", &files);

    if study.kind == Some("bending") {
        return Ok(()); // a quasi-static push has no spectrum worth showing
    }
    let vibrates = study.vibrates(series);
    let start = if vibrates { study.free_start(t) } else { 0 };
    let (t, w) = (&t[start..], &w[start..]);
    let n = signal::uniform_prefix(t);
    if n < 16 {
        let after = if start > 0 { " after the release" } else { "" };
        page.notes.push(format!(
            "only {n} uniformly spaced rows{after}: no spectrum or fit of w_mid"
        ));
        return Ok(());
    }
    let (t, w) = (&t[..n], &w[..n]);
    let spectrum = signal::spectrum(w, t[1] - t[0], 8);
    let peak = signal::peak(&spectrum, None);
    let predicted = scene_figure(summary, "mass_loaded_frequency_hz");
    let bare = scene_figure(summary, "bare_beam_frequency_hz");
    let fit = vibrates.then(|| signal::fit_damped_sine(t, w));
    let window = if start > 0 {
        format!("from t = {} s (after the release)", short(t[0]))
    } else {
        "over the whole record".to_string()
    };
    spectrum_plot(
        page,
        &spectrum,
        peak,
        (predicted, bare),
        fit.as_ref().and_then(|f| f.as_ref().ok()),
        &window,
    )?;
    derived.push(("rows of w_mid analysed".into(), format!("{n}, {window}")));
    if let Some(p) = peak {
        derived.push(("spectral peak of w_mid (Hz)".into(), number(p.frequency_hz)));
    }
    match fit {
        Some(Ok(fit)) => vibration_figures(&fit, predicted, derived),
        Some(Err(e)) => page.notes.push(format!("no damped-sine fit of w_mid: {e}")),
        None => {}
    }
    Ok(())
}

fn vibration_figures(
    fit: &DampedSine,
    predicted: Option<f64>,
    derived: &mut Vec<(String, String)>,
) {
    derived.push((
        "fitted damped frequency (Hz)".into(),
        number(fit.frequency_hz),
    ));
    derived.push((
        "fitted natural frequency (Hz)".into(),
        number(fit.natural_frequency_hz),
    ));
    derived.push(("fitted damping ratio".into(), number(fit.damping_ratio)));
    derived.push(("fitted amplitude (m)".into(), number(fit.amplitude)));
    derived.push((
        "fitted equilibrium deflection (m)".into(),
        number(fit.offset),
    ));
    derived.push(("fit rms residual (m)".into(), number(fit.rms_residual)));
    if let Some(f) = predicted {
        derived.push((
            "fitted / mass-loaded prediction".into(),
            number(fit.natural_frequency_hz / f),
        ));
    }
}

fn spectrum_plot(
    page: &mut Page,
    spectrum: &signal::Spectrum,
    peak: Option<signal::Peak>,
    (predicted, bare): (Option<f64>, Option<f64>),
    fit: Option<&DampedSine>,
    window: &str,
) -> Result<(), ReportError> {
    let mut markers = Vec::new();
    if let Some(f) = predicted {
        markers.push(Marker {
            x: f,
            label: format!("mass-loaded beam {} Hz", short(f)),
        });
    }
    if let Some(f) = bare {
        markers.push(Marker {
            x: f,
            label: format!("bare beam {} Hz", short(f)),
        });
    }
    if let Some(fit) = fit {
        markers.push(Marker {
            x: fit.frequency_hz,
            label: format!("damped-sine fit {} Hz", short(fit.frequency_hz)),
        });
    }
    // Show the band around what matters, not every bin up to the Nyquist frequency.
    let focus = markers
        .iter()
        .map(|m| m.x)
        .chain(peak.map(|p| p.frequency_hz))
        .fold(0.0, f64::max);
    let top = if focus > 0.0 {
        1.5 * focus
    } else {
        f64::INFINITY
    };
    let caption = format!("Amplitude spectrum of w_mid {window} (mean removed, Hann window)");
    let files = band_plot(page, spectrum, (0.0, top), &markers, "w_mid_spectrum")?;
    page.image(&caption, &files);
    // The prediction and the measurement differ by a few per cent: a close-up tells them apart.
    if let Some(p) = peak {
        let band = (0.8 * p.frequency_hz, 1.2 * p.frequency_hz);
        let near: Vec<Marker> = markers
            .iter()
            .filter(|m| m.x >= band.0 && m.x <= band.1)
            .cloned()
            .collect();
        if !near.is_empty() {
            let files = band_plot(page, spectrum, band, &near, "w_mid_spectrum_zoom")?;
            page.image("Close-up of the spectrum within 20 % of its peak", &files);
        }
    }
    Ok(())
}

/// The spectrum between `lo` and `hi` Hz, amplitude in mm.
fn band_plot(
    page: &Page,
    spectrum: &signal::Spectrum,
    (lo, hi): (f64, f64),
    markers: &[Marker],
    name: &str,
) -> Result<Vec<PathBuf>, ReportError> {
    let (f, a): (Vec<f64>, Vec<f64>) = spectrum
        .frequency_hz
        .iter()
        .zip(&spectrum.amplitude)
        .filter(|(f, _)| **f >= lo && **f <= hi)
        .map(|(f, a)| (*f, a * 1e3))
        .unzip();
    let plot = LinePlot {
        title: "Spectrum of the midspan deflection".into(),
        x_label: "frequency f (Hz)".into(),
        y_label: "amplitude (mm)".into(),
        series: vec![Series::new("w_mid", &f, &a)],
        markers: markers.to_vec(),
    };
    Ok(plot::line_plot(&plot, &page.plot_stem(name))?)
}

/// The push-up record: rows after the settling, deflection gained since the settled state (the
/// mean over the last fifth of the settling), so the stiffness is the layer-on-beam response to
/// the push alone.
fn push_up(t: &[f64], w: &[f64], load: &[f64], study: &Phases) -> (Vec<f64>, Vec<f64>, f64) {
    let Some(settle) = study.settle_time else {
        return (w.to_vec(), load.to_vec(), 0.0);
    };
    let settled: Vec<f64> = t
        .iter()
        .zip(w)
        .filter(|(ti, wi)| **ti >= 0.8 * settle && **ti <= settle && wi.is_finite())
        .map(|(_, wi)| *wi)
        .collect();
    let reference = if settled.is_empty() {
        0.0
    } else {
        settled.iter().sum::<f64>() / settled.len() as f64
    };
    let (dw, p) = t
        .iter()
        .zip(w.iter().zip(load))
        .filter(|(ti, _)| **ti > settle)
        .map(|(_, (wi, li))| (wi - reference, *li))
        .unzip();
    (dw, p, reference)
}

fn force_deflection(
    page: &mut Page,
    t: &[f64],
    w_mid: &[f64],
    study: &Phases,
    series: &Table,
    summary: Option<&serde_json::Value>,
    derived: &mut Vec<(String, String)>,
) -> Result<(), ReportError> {
    let Some(load) = series.numbers("beam.load") else {
        page.notes
            .push("no `beam.load` column: no force-deflection curve".into());
        return Ok(());
    };
    let (w, load, reference) = push_up(t, w_mid, &load, study);
    if w.len() < 2 {
        page.notes
            .push("the run ended before the push-up: no force-deflection curve".into());
        return Ok(());
    }
    let w = w.as_slice();
    if reference != 0.0 {
        derived.push(("settled midspan deflection (m)".into(), number(reference)));
    }
    let mm: Vec<f64> = w.iter().map(|v| v * 1e3).collect();
    let mut curves = vec![Series::new("layer on beam", &mm, &load)];
    let fit = signal::fit_line(w, &load);
    let (lo, hi) = w
        .iter()
        .filter(|v| v.is_finite())
        .fold((0.0f64, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    if let Some(f) = fit {
        curves.push(Series::new(
            format!("line fit {} N/m", number(f.slope)),
            &[lo * 1e3, hi * 1e3],
            &[f.intercept + f.slope * lo, f.intercept + f.slope * hi],
        ));
    }
    if let Some(k) = scene_figure(summary, "bare_beam_stiffness_n_per_m") {
        curves.push(Series::new(
            format!("bare beam {} N/m", number(k)),
            &[lo * 1e3, hi * 1e3],
            &[k * lo, k * hi],
        ));
        if let Some(fit) = fit {
            derived.push(("stiffness / bare beam".into(), number(fit.slope / k)));
        }
    }
    if let Some(cycle) = signal::load_cycle(w, &load) {
        derived.push((
            "loading secant stiffness (N/m)".into(),
            number(cycle.loading_secant),
        ));
        if cycle.unloading_secant.is_finite() {
            derived.push((
                "unloading secant stiffness (N/m)".into(),
                number(cycle.unloading_secant),
            ));
        }
        derived.push((
            "net work of the load over the record (J)".into(),
            number(cycle.net_work),
        ));
    }
    if let Some(LinearFit {
        slope, r_squared, ..
    }) = fit
    {
        derived.push((
            "bending stiffness, line fit of load vs w_mid (N/m)".into(),
            number(slope),
        ));
        derived.push(("r^2 of that fit".into(), number(r_squared)));
    }
    page.section("Force against deflection");
    let x_label = if reference != 0.0 {
        "midspan deflection since the settled state w - w_settled (mm)"
    } else {
        "midspan deflection w (mm)"
    };
    let plot = LinePlot {
        title: "Push-up force against midspan deflection".into(),
        x_label: x_label.into(),
        y_label: "applied force F (N)".into(),
        series: curves,
        markers: Vec::new(),
    };
    let files = plot::line_plot(&plot, &page.plot_stem("force_deflection"))?;
    page.image("Applied push-up force against midspan deflection", &files);
    Ok(())
}

/// The energy terms of both sides, one plot per side (nine curves in one plot hide each other):
/// every `beam.*` and `dem.*` column named `*_energy`, `*_work` or `*_dissipation`.
fn energy_plot(page: &mut Page, t: &[f64], series: &Table) -> Result<(), ReportError> {
    let terms = |side: &str| -> Vec<Series> {
        series
            .columns
            .iter()
            .filter_map(|c| c.strip_prefix(side).map(|name| (c, name)))
            .filter(|(_, name)| {
                ["_energy", "_work", "_dissipation"]
                    .iter()
                    .any(|s| name.ends_with(s))
            })
            .filter_map(|(c, name)| series.numbers(c).map(|v| Series::new(name, t, &v)))
            .collect()
    };
    let sides = [
        ("beam.", "the beam", "energy_beam"),
        ("dem.", "the granular layer", "energy_dem"),
    ];
    let mut drawn = false;
    for (prefix, who, stem) in sides {
        let curves = terms(prefix);
        if curves.is_empty() {
            page.notes
                .push(format!("no `{prefix}*_energy` or `{prefix}*_work` columns"));
            continue;
        }
        if !drawn {
            page.section("Energy");
            drawn = true;
        }
        let plot = LinePlot {
            title: format!("Energy terms of {who}"),
            x_label: "time t (s)".into(),
            y_label: "energy (J)".into(),
            series: curves,
            markers: Vec::new(),
        };
        let files = plot::line_plot(&plot, &page.plot_stem(stem))?;
        page.image(&format!("Energy terms of {who} against time"), &files);
    }
    Ok(())
}

/// The share of the layer's weight the side walls carry: their upward support
/// `-sum_i F_wall i,y` (the columns hold the forces the disks exert on the walls) over the weight
/// `m g` when it is known, else over the support by walls and beam together, the beam's being
/// `-dI/dt` of the impulse handed to it. Arching moves weight from the beam to the walls.
pub fn wall_force_fraction(t: &[f64], series: &Table, weight: Option<f64>) -> Option<Vec<f64>> {
    let walls: Vec<Vec<f64>> = (0..)
        .map_while(|i| series.numbers(&format!("dem.wall{i}_fy")))
        .collect();
    if walls.is_empty() {
        return None;
    }
    let support = |k: usize| -walls.iter().map(|w| w[k]).sum::<f64>();
    if let Some(weight) = weight.filter(|w| *w > 0.0) {
        return Some((0..t.len()).map(|k| support(k) / weight).collect());
    }
    let beam = signal::rate(t, &series.numbers("impulse_to_beam_y")?);
    Some(
        (0..t.len())
            .map(|k| {
                let total = support(k) - beam[k];
                if total.abs() > 0.0 {
                    support(k) / total
                } else {
                    f64::NAN
                }
            })
            .collect(),
    )
}

/// The layer's weight, N: its mass from the study's or the DEM's figures, gravity from the scene.
fn layer_weight(dir: &Path, summary: Option<&serde_json::Value>) -> Option<f64> {
    let mass = scene_figure(summary, "layer_mass_kg").or_else(|| {
        summary?
            .pointer("/figures/dem/total_mass")
            .and_then(|v| v.as_f64())
    })?;
    let g = std::fs::read_to_string(dir.join("scene.toml"))
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .and_then(|t| t.get("gravity")?.as_array()?.get(1)?.as_float())
        .unwrap_or(-9.81);
    Some(mass * g.abs())
}

fn wall_share(
    page: &mut Page,
    t: &[f64],
    series: &Table,
    summary: Option<&serde_json::Value>,
    derived: &mut Vec<(String, String)>,
) -> Result<(), ReportError> {
    let weight = layer_weight(&page.dir, summary);
    let Some(fraction) = wall_force_fraction(t, series, weight) else {
        page.notes.push(
            "no `dem.wall<i>_fy` columns (or, without the layer's weight, no \
             `impulse_to_beam_y`): no wall force fraction"
                .into(),
        );
        return Ok(());
    };
    let tail: Vec<f64> = fraction[fraction.len() / 2..]
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    if !tail.is_empty() {
        derived.push((
            "wall force fraction, mean over the second half".into(),
            number(tail.iter().sum::<f64>() / tail.len() as f64),
        ));
    }
    let (name, caption) = match weight {
        Some(w) => (
            "walls / weight".to_string(),
            format!(
                "Upward force of the side walls over the layer's weight ({} N)",
                number(w)
            ),
        ),
        None => (
            "walls / (walls + beam)".to_string(),
            "Upward force of the side walls over that of walls and beam (weight unknown)".into(),
        ),
    };
    page.section("Load carried by the walls");
    let plot = LinePlot {
        title: "Share of the layer's weight carried by the side walls".into(),
        x_label: "time t (s)".into(),
        y_label: "wall force fraction (-)".into(),
        series: vec![Series::new(name, t, &fraction)],
        markers: Vec::new(),
    };
    let files = plot::line_plot(&plot, &page.plot_stem("wall_force_fraction"))?;
    page.image(&caption, &files);
    Ok(())
}

fn frames_section(page: &mut Page) -> Result<(), ReportError> {
    let index = match frame_index(&page.dir) {
        Ok(i) if !i.is_empty() => i,
        Ok(_) => {
            page.notes
                .push("`frames/index.csv` lists no frames: no force-chain pictures".into());
            return Ok(());
        }
        Err(_) => {
            page.notes
                .push("no `frames/index.csv`: no force-chain pictures".into());
            return Ok(());
        }
    };
    let dir = page.dir.clone();
    let mut notes = Vec::new();
    let frames: Vec<Frame> = evenly_spaced(index.len(), MAX_PICTURES)
        .into_iter()
        .map(|k| read_frame(&dir, index[k].0, index[k].1, &mut notes))
        .filter(|f| !f.disks.is_empty() || !f.contacts.is_empty() || !f.beam.is_empty())
        .collect();
    if frames.is_empty() {
        // One line rather than three per frame: the frames were written in another format.
        page.notes.push(format!(
            "`frames/index.csv` lists {} frame(s) but none of the chosen ones has CSV frame files \
             (`frames/dem_particles_NNNNNN.csv`, `dem_contacts_`, `beam_`): no force-chain \
             pictures",
            index.len()
        ));
        return Ok(());
    }
    page.notes.extend(notes);
    // One scale for all pictures, so line weights compare between frames.
    let scale = frames
        .iter()
        .flat_map(|f| f.contacts.iter().map(|c| c.normal_force.abs()))
        .fold(0.0, f64::max);
    page.section("Force chains");
    page.text(&format!(
        "{} of {} frames. Contacts are drawn centre to centre (to the contact point on a wall or \
         the beam); colour and width grow with the normal force, on one scale for all pictures \
         (full colour at {} N). The beam's top surface is the blue line.",
        frames.len(),
        index.len(),
        number(scale)
    ));
    let mut rows = Vec::new();
    for f in &frames {
        let picture = ForceChains {
            title: format!("Force chains at t = {} s (frame {})", number(f.t), f.index),
            disks: f.disks.clone(),
            contacts: f.contacts.clone(),
            beam: f.beam.clone(),
            force_scale_n: scale,
        };
        let files = plot::force_chains(
            &picture,
            &page.plot_stem(&format!("force_chains_{:06}", f.index)),
        )?;
        page.image(&picture.title, &files);
        rows.push((
            format!("frame {} (t = {} s)", f.index, number(f.t)),
            frame_counts(f),
        ));
    }
    page.table(
        [
            "frame",
            "disks; contacts (particle / wall / boundary); largest normal force",
        ],
        &rows,
    );
    Ok(())
}

fn frame_counts(f: &Frame) -> String {
    let mut counts = BTreeMap::new();
    for c in &f.contacts {
        *counts.entry(format!("{:?}", c.kind)).or_insert(0usize) += 1;
    }
    let get = |k: &str| counts.get(k).copied().unwrap_or(0);
    let max = f
        .contacts
        .iter()
        .map(|c| c.normal_force.abs())
        .fold(0.0, f64::max);
    format!(
        "{} disks; {} / {} / {}; {} N",
        f.disks.len(),
        get("Particle"),
        get("Wall"),
        get("Boundary"),
        number(max)
    )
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
