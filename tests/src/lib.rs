//! Cross-crate test support for gleb.
//!
//! [`conformance`] is the suite any beam-side participant must pass, written once against the
//! coordinator's view of a participant (a [`interface::Client`] over any link), so it runs the
//! same on an in-process solver and on a solver process behind iceoryx2.

pub mod conformance;
pub mod process;

use std::path::PathBuf;

/// A fresh, empty temporary folder for a test.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gleb-it-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A time series read back from `timeseries.csv`.
pub struct Series {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows of values.
    pub rows: Vec<Vec<f64>>,
}

impl Series {
    /// Read `dir/timeseries.csv`.
    pub fn read(dir: &std::path::Path) -> Series {
        let text = std::fs::read_to_string(dir.join("timeseries.csv")).expect("timeseries.csv");
        let mut lines = text.lines();
        let columns = lines
            .next()
            .expect("header")
            .split(',')
            .map(String::from)
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
            .collect();
        Series { columns, rows }
    }

    /// The values of column `name`.
    pub fn col(&self, name: &str) -> Vec<f64> {
        let i = self
            .columns
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.columns));
        self.rows.iter().map(|r| r[i]).collect()
    }
}
