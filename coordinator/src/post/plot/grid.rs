//! A grid of outcomes: one cell per (row, column), coloured by its outcome, with a short text.
//! The stability table as a picture: scenes down, schemes across.

use super::*;

/// How a cell ended, which sets its colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunEnd {
    /// Ended physical, well inside the guard's limits.
    Good,
    /// Ended physical, but a worst value came close to a limit.
    Close,
    /// Stopped as unphysical, with a diagnosis.
    Stopped,
    /// Did not finish (failed, timed out).
    Failed,
}

impl RunEnd {
    fn colour(self) -> RGBColor {
        match self {
            RunEnd::Good => RGBColor(170, 222, 167),
            RunEnd::Close => RGBColor(253, 218, 140),
            RunEnd::Stopped => RGBColor(244, 160, 150),
            RunEnd::Failed => RGBColor(205, 205, 205),
        }
    }

    fn name(self) -> &'static str {
        match self {
            RunEnd::Good => "stable",
            RunEnd::Close => "stable, close to a limit",
            RunEnd::Stopped => "stopped by the guard",
            RunEnd::Failed => "did not finish",
        }
    }
}

/// One cell: its outcome and up to a few short lines of text.
#[derive(Debug, Clone)]
pub struct GridCell {
    /// Colour.
    pub outcome: RunEnd,
    /// Text, one entry per line.
    pub lines: Vec<String>,
}

/// Rows by columns of cells (`cells[row][column]`; a missing cell is left blank).
#[derive(Debug, Clone, Default)]
pub struct OutcomeGrid {
    /// Caption.
    pub title: String,
    /// Row names (left).
    pub rows: Vec<String>,
    /// Column names (top).
    pub columns: Vec<String>,
    /// The cells.
    pub cells: Vec<Vec<Option<GridCell>>>,
}

const CELL_W: u32 = 190;
const CELL_H: u32 = 62;
const LEFT: u32 = 180;
const TOP: u32 = 86;
const LEGEND: u32 = 44;

impl Figure for OutcomeGrid {
    fn size(&self) -> (u32, u32) {
        let cols = self.columns.len().max(1) as u32;
        let rows = self.rows.len().max(1) as u32;
        (LEFT + cols * CELL_W + 20, TOP + rows * CELL_H + LEGEND + 20)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        let font = |size: u32| ("sans-serif", size).into_font();
        root.draw(&Text::new(self.title.clone(), (14, 12), font(20)))
            .map_err(err)?;
        let x = |c: usize| (LEFT + c as u32 * CELL_W) as i32;
        let y = |r: usize| (TOP + r as u32 * CELL_H) as i32;
        for (c, name) in self.columns.iter().enumerate() {
            root.draw(&Text::new(
                name.clone(),
                (x(c) + 8, TOP as i32 - 26),
                font(15),
            ))
            .map_err(err)?;
        }
        for (r, name) in self.rows.iter().enumerate() {
            root.draw(&Text::new(name.clone(), (12, y(r) + 22), font(15)))
                .map_err(err)?;
            for c in 0..self.columns.len() {
                let corner = [(x(c), y(r)), (x(c + 1) - 3, y(r + 1) - 3)];
                let Some(cell) = self
                    .cells
                    .get(r)
                    .and_then(|row| row.get(c))
                    .and_then(Option::as_ref)
                else {
                    root.draw(&Rectangle::new(corner, RGBColor(230, 230, 230)))
                        .map_err(err)?;
                    continue;
                };
                root.draw(&Rectangle::new(corner, cell.outcome.colour().filled()))
                    .map_err(err)?;
                for (k, line) in cell.lines.iter().enumerate() {
                    let at = (x(c) + 8, y(r) + 8 + 17 * k as i32);
                    root.draw(&Text::new(line.clone(), at, font(14)))
                        .map_err(err)?;
                }
            }
        }
        let legend_y = y(self.rows.len()) + 14;
        let mut lx = 14;
        for o in [RunEnd::Good, RunEnd::Close, RunEnd::Stopped, RunEnd::Failed] {
            root.draw(&Rectangle::new(
                [(lx, legend_y), (lx + 18, legend_y + 18)],
                o.colour().filled(),
            ))
            .map_err(err)?;
            root.draw(&Text::new(o.name(), (lx + 24, legend_y + 2), font(14)))
                .map_err(err)?;
            lx += 34 + 8 * o.name().len() as i32;
        }
        Ok(())
    }
}

/// Draw an outcome grid to `stem.svg` and `stem.png`.
pub fn outcome_grid(grid: &OutcomeGrid, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    render(grid, stem)
}
