//! Means with error bars over numbered cases: a sweep collection's figures (each point the mean
//! over packings, its bar one standard error).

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
        for (panel, area) in self.panels.iter().zip(&areas) {
            let (y0, y1) = padded_range(
                panel
                    .points
                    .iter()
                    .flat_map(|&(_, m, e)| {
                        let e = if e.is_finite() { e } else { 0.0 };
                        [m - e, m + e]
                    })
                    .chain(panel.reference),
            );
            let mut chart = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(86)
                .build_cartesian_2d(0.5..(n as f64 + 0.5), y0..y1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(self.x_label.as_str())
                .y_desc(panel.y_label.as_str())
                .x_labels(n.clamp(1, 40))
                .x_label_formatter(&|v| {
                    if (v - v.round()).abs() < 1e-9 && *v >= 1.0 {
                        format!("{}", v.round() as usize)
                    } else {
                        String::new()
                    }
                })
                .y_label_formatter(&|v| tick_label(*v))
                .label_style(("sans-serif", 14))
                .axis_desc_style(("sans-serif", 16))
                .light_line_style(RGBColor(240, 240, 240))
                .draw()
                .map_err(err)?;
            if let Some(r) = panel.reference {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(0.5, r), (n as f64 + 0.5, r)],
                        8,
                        5,
                        RGBColor(127, 127, 127).stroke_width(1),
                    ))
                    .map_err(err)?;
            }
            let colour = PALETTE[0];
            for &(k, m, e) in &panel.points {
                let x = k as f64;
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
                                vec![(x - 0.15, y), (x + 0.15, y)],
                                colour.stroke_width(2),
                            )))
                            .map_err(err)?;
                    }
                }
                chart
                    .draw_series(std::iter::once(Circle::new((x, m), 4, colour.filled())))
                    .map_err(err)?;
            }
        }
        Ok(())
    }
}

/// Draw an error-bar plot to `stem.svg` and `stem.png`.
pub fn error_bar_plot(plot: &ErrorBarPlot, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    render(plot, stem)
}
