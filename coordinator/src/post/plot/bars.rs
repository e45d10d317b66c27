//! Means with error bars: a sweep collection's figures (each point the mean over packings, its
//! bar one standard error), over numbered cases or, one knob per column, over the knob's value.

use super::*;

/// One panel: a figure's mean and error per case number.
#[derive(Debug, Clone, Default)]
pub struct BarPanel {
    /// y-axis label.
    pub y_label: String,
    /// `(case number, mean, standard error)`; a non-finite error draws the point alone.
    pub points: Vec<(usize, f64, f64)>,
    /// A dashed horizontal reference (e.g. 1 for a ratio to the bare beam).
    pub reference: Option<f64>,
}

/// Panels one above the other over the same numbered cases.
#[derive(Debug, Clone, Default)]
pub struct ErrorBarPlot {
    /// Caption.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// The panels, top to bottom.
    pub panels: Vec<BarPanel>,
}

/// One column of a [`KnobGrid`]: a knob's values along x, one panel per figure.
#[derive(Debug, Clone, Default)]
pub struct KnobColumn {
    /// x-axis label: the knob and its unit.
    pub x_label: String,
    /// Per figure (the grid's rows, top to bottom): `(knob value, mean, standard error)`.
    pub points: Vec<Vec<(f64, f64, f64)>>,
}

/// Small multiples: a column per knob, a row per figure, each panel the figure against the
/// knob's value with the other knobs at the collection's baseline.
#[derive(Debug, Clone, Default)]
pub struct KnobGrid {
    /// Caption.
    pub title: String,
    /// Per row: the figure's y-axis label and its dashed reference.
    pub rows: Vec<(String, Option<f64>)>,
    /// The columns, left to right.
    pub columns: Vec<KnobColumn>,
}

impl Figure for ErrorBarPlot {
    fn size(&self) -> (u32, u32) {
        (1200, 60 + 340 * self.panels.len().max(1) as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        let root = root.titled(&self.title, ("sans-serif", 22)).map_err(err)?;
        let n = self
            .panels
            .iter()
            .flat_map(|p| p.points.iter().map(|q| q.0))
            .max()
            .unwrap_or(0);
        let areas = root.split_evenly((self.panels.len().max(1), 1));
        let numbered = |v: &f64| {
            if (v - v.round()).abs() < 1e-9 && *v >= 1.0 {
                format!("{}", v.round() as usize)
            } else {
                String::new()
            }
        };
        for (panel, area) in self.panels.iter().zip(&areas) {
            let points: Vec<(f64, f64, f64)> = panel
                .points
                .iter()
                .map(|&(k, m, e)| (k as f64, m, e))
                .collect();
            bars(
                area,
                &Axes {
                    x: 0.5..(n as f64 + 0.5),
                    x_labels: n.clamp(1, 40),
                    x_format: &numbered,
                    x_label: &self.x_label,
                    y_label: &panel.y_label,
                },
                &points,
                panel.reference,
                0.15,
            )?;
        }
        Ok(())
    }
}

impl Figure for KnobGrid {
    fn size(&self) -> (u32, u32) {
        (
            40 + 360 * self.columns.len().max(1) as u32,
            60 + 300 * self.rows.len().max(1) as u32,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        let root = root.titled(&self.title, ("sans-serif", 22)).map_err(err)?;
        let areas = root.split_evenly((self.rows.len().max(1), self.columns.len().max(1)));
        for (r, (y_label, reference)) in self.rows.iter().enumerate() {
            for (c, column) in self.columns.iter().enumerate() {
                let points = column.points.get(r).map_or(&[][..], |p| &p[..]);
                // Wider than the y padding: the end points' caps stay inside.
                let (x0, x1) = padded_range(points.iter().map(|p| p.0));
                let width = x1 - x0;
                let (x0, x1) = (x0 - 0.06 * width, x1 + 0.06 * width);
                bars(
                    &areas[r * self.columns.len() + c],
                    &Axes {
                        x: x0..x1,
                        x_labels: 5,
                        x_format: &|v| tick_label(*v),
                        x_label: &column.x_label,
                        y_label: if c == 0 { y_label } else { "" },
                    },
                    points,
                    *reference,
                    0.015 * width,
                )?;
            }
        }
        Ok(())
    }
}

/// A panel's x axis and labels.
struct Axes<'a> {
    x: Range<f64>,
    x_labels: usize,
    x_format: &'a dyn Fn(&f64) -> String,
    x_label: &'a str,
    y_label: &'a str,
}

/// One panel: `(x, mean, error)` points with error bars capped `cap` wide either side, and a
/// dashed horizontal `reference`.
fn bars<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    axes: &Axes,
    points: &[(f64, f64, f64)],
    reference: Option<f64>,
    cap: f64,
) -> Drawn {
    let (y0, y1) = padded_range(
        points
            .iter()
            .flat_map(|&(_, m, e)| {
                let e = if e.is_finite() { e } else { 0.0 };
                [m - e, m + e]
            })
            .chain(reference),
    );
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(86)
        .build_cartesian_2d(axes.x.clone(), y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(axes.x_label)
        .y_desc(axes.y_label)
        .x_labels(axes.x_labels)
        .x_label_formatter(axes.x_format)
        .y_label_formatter(&|v| tick_label(*v))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()
        .map_err(err)?;
    if let Some(r) = reference {
        chart
            .draw_series(DashedLineSeries::new(
                [(axes.x.start, r), (axes.x.end, r)],
                8,
                5,
                RGBColor(127, 127, 127).stroke_width(1),
            ))
            .map_err(err)?;
    }
    let colour = PALETTE[0];
    for &(x, m, e) in points {
        if e.is_finite() {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(x, m - e), (x, m + e)],
                    colour.stroke_width(2),
                )))
                .map_err(err)?;
            for y in [m - e, m + e] {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(x - cap, y), (x + cap, y)],
                        colour.stroke_width(2),
                    )))
                    .map_err(err)?;
            }
        }
        chart
            .draw_series(std::iter::once(Circle::new((x, m), 4, colour.filled())))
            .map_err(err)?;
    }
    Ok(())
}

/// Draw an error-bar plot to `stem.svg` and `stem.png`.
pub fn error_bar_plot(plot: &ErrorBarPlot, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    render(plot, stem)
}

/// Draw a knob grid to `stem.svg` and `stem.png`.
pub fn knob_grid(plot: &KnobGrid, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    render(plot, stem)
}
