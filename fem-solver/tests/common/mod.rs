//! Shared by the integration tests: the reference strip of `data/README.md` and CSV reading.
#![allow(dead_code)]

use fem_solver::config::{BeamConfig, LoadConfig, Strip, Support, TimeFunction};

/// L = 0.5 m, b = 0.05 m, h = 3 mm, E = 70 GPa, rho = 2700 kg/m^3: EI = 7.875 N m^2,
/// rho A = 0.405 kg/m.
pub const L: f64 = 0.5;
/// Bending stiffness of the strip, N m^2.
pub const EI: f64 = 7.875;
/// Mass per length of the strip, kg/m.
pub const RHO_A: f64 = 0.405;

/// The reference strip with the given ends and mesh, no loads.
pub fn strip(ends: [Support; 2], elements: usize) -> BeamConfig {
    BeamConfig::strip(Strip::REFERENCE, elements, ends)
}

/// A constant transverse point load.
pub fn point(x: f64, fy: f64) -> LoadConfig {
    LoadConfig::Point {
        x,
        fx: 0.0,
        fy,
        moment: 0.0,
        time: TimeFunction::Constant,
    }
}

/// A constant uniform transverse load over the whole beam.
pub fn uniform(q: f64) -> LoadConfig {
    LoadConfig::Distributed {
        fx: 0.0,
        fy: q,
        from: None,
        to: None,
        time: TimeFunction::Constant,
    }
}

pub const CC: [Support; 2] = [Support::Clamped, Support::Clamped];
pub const SS: [Support; 2] = [Support::Pinned, Support::Pinned];
pub const CANTILEVER: [Support; 2] = [Support::Clamped, Support::Free];

/// Rows of a CSV file in `tests/data` as (header, records of strings).
pub fn csv(name: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// A numeric column of a CSV file.
pub fn column(header: &[String], rows: &[Vec<String>], name: &str) -> Vec<f64> {
    let k = header.iter().position(|h| h == name).expect("column");
    rows.iter().map(|r| r[k].parse().expect("number")).collect()
}

/// Relative difference.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}
