//! The one CSV reader of the post processing: every file a run writes is numbers and bare words
//! under a header, without quoting.

use std::path::Path;

/// A CSV file with a header: cells as text, looked up by column name.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows with as many cells as there are columns.
    pub rows: Vec<Vec<String>>,
    /// Rows left out because their cell count did not match the header (a row cut short by a
    /// run that stopped while writing).
    pub malformed: usize,
}

impl Table {
    /// Parse CSV text without quoting (every file of a run is numbers and bare words).
    pub fn parse(text: &str) -> Table {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let Some(header) = lines.next() else {
            return Table::default();
        };
        let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
        let mut table = Table {
            columns,
            ..Table::default()
        };
        for line in lines {
            let cells: Vec<String> = line.split(',').map(|c| c.trim().to_string()).collect();
            if cells.len() == table.columns.len() {
                table.rows.push(cells);
            } else {
                table.malformed += 1;
            }
        }
        table
    }

    /// Read and parse `path`.
    pub fn read(path: &Path) -> std::io::Result<Table> {
        Ok(Table::parse(&std::fs::read_to_string(path)?))
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The column `name` as numbers (`NaN` where a cell is not a number), if present.
    pub fn numbers(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.index(name)?;
        Some(
            self.rows
                .iter()
                .map(|r| r[i].parse().unwrap_or(f64::NAN))
                .collect(),
        )
    }

    /// The sum of the numeric columns whose names match `pred`, row by row.
    pub fn sum_of(&self, pred: impl Fn(&str) -> bool) -> Vec<f64> {
        let idx: Vec<usize> = (0..self.columns.len())
            .filter(|&i| pred(&self.columns[i]))
            .collect();
        self.rows
            .iter()
            .map(|r| idx.iter().map(|&i| r[i].parse().unwrap_or(f64::NAN)).sum())
            .collect()
    }

    /// The column `name` as text, if present.
    pub fn words(&self, name: &str) -> Option<Vec<&str>> {
        let i = self.index(name)?;
        Some(self.rows.iter().map(|r| r[i].as_str()).collect())
    }
}
