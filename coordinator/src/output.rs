//! The output folder: `scene.toml`, `timeseries.csv`, ParaView frames and `summary.json`.
//!
//! Rows are flushed as they are written so that a run that stops early (a participant died,
//! Ctrl-C) leaves a readable file up to its last row.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The time-series CSV: a header line, then one row per output time. Floats are written in
/// Rust's shortest round-trip form, so two runs agree in the file exactly when they agree in
/// every bit.
pub struct TimeSeries {
    file: BufWriter<File>,
    columns: usize,
}

impl TimeSeries {
    /// Create `path` with the given column names.
    pub fn create(path: &Path, columns: &[String]) -> std::io::Result<TimeSeries> {
        let mut file = BufWriter::new(File::create(path)?);
        writeln!(file, "{}", columns.join(","))?;
        file.flush()?;
        Ok(TimeSeries {
            file,
            columns: columns.len(),
        })
    }

    /// Append a row (its length must match the header).
    pub fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        debug_assert_eq!(values.len(), self.columns);
        let mut line = String::with_capacity(24 * values.len());
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            line.push_str(&v.to_string());
        }
        writeln!(self.file, "{line}")?;
        self.file.flush()
    }
}

/// A ParaView collection (`frames.pvd`) listing each participant's frame files with their times.
#[derive(Debug, Default)]
pub struct FrameIndex {
    entries: Vec<(f64, String)>,
}

impl FrameIndex {
    /// Record that frame `index` at time `t` was written; lists the files that exist for it.
    pub fn add(&mut self, dir: &Path, index: u64, t: f64) {
        let frames = dir.join("frames");
        let suffix = format!("_{index:06}.vtp");
        let Ok(entries) = std::fs::read_dir(&frames) else {
            return;
        };
        let mut names: Vec<String> = entries
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(&suffix))
            .collect();
        names.sort();
        for n in names {
            self.entries.push((t, format!("frames/{n}")));
        }
    }

    /// Record frame `index` at time `t` in `dir/frames/index.csv` (`frame,t`), which the
    /// report reads; the file grows as frames are written, so a stopped run keeps its index.
    pub fn note(dir: &Path, index: u64, t: f64) -> std::io::Result<()> {
        let frames = dir.join("frames");
        std::fs::create_dir_all(&frames)?;
        let path = frames.join("index.csv");
        let fresh = !path.exists();
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)?;
        if fresh {
            writeln!(f, "frame,t")?;
        }
        writeln!(f, "{index},{t}")
    }

    /// Write `dir/frames.pvd`, grouping the `.vtp` files by their name stem as ParaView parts.
    pub fn write(&self, dir: &Path) -> std::io::Result<PathBuf> {
        let path = dir.join("frames.pvd");
        let mut f = BufWriter::new(File::create(&path)?);
        writeln!(f, "<?xml version=\"1.0\"?>")?;
        writeln!(
            f,
            "<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>"
        )?;
        let mut parts: Vec<String> = Vec::new();
        for (t, file) in &self.entries {
            let stem = file
                .rsplit_once('_')
                .map_or(file.as_str(), |(s, _)| s)
                .to_string();
            let part = match parts.iter().position(|p| *p == stem) {
                Some(i) => i,
                None => {
                    parts.push(stem);
                    parts.len() - 1
                }
            };
            writeln!(
                f,
                "    <DataSet timestep=\"{t}\" part=\"{part}\" file=\"{file}\"/>"
            )?;
        }
        writeln!(f, "  </Collection>\n</VTKFile>")?;
        f.flush()?;
        Ok(path)
    }
}

/// Read a participant's figures file `dir/<name>.json` if it wrote one.
pub fn participant_figures(dir: &Path, name: &str) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(dir.join(format!("{name}.json"))).ok()?;
    serde_json::from_str(&text).ok()
}
