//! The speed-against-error front of a sweep, with its Pareto set.

use super::*;

/// One configuration of a sweep: how wrong it is and how fast it runs.
#[derive(Debug, Clone)]
pub struct FrontPoint {
    /// Label drawn beside the point.
    pub label: String,
    /// Error against a reference (dimensionless or in the stated unit), > 0.
    pub error: f64,
    /// Throughput (e.g. simulated seconds per wall second), > 0.
    pub throughput: f64,
}

/// Throughput against error on log axes, with the Pareto front (no other point is both more
/// accurate and faster) joined by a line.
#[derive(Debug, Clone, Default)]
pub struct SpeedErrorFront {
    /// Caption.
    pub title: String,
    /// x-axis label (the error and its unit).
    pub x_label: String,
    /// y-axis label (the throughput and its unit).
    pub y_label: String,
    /// The configurations; those with a non-positive or non-finite value cannot sit on log axes
    /// and are left out.
    pub points: Vec<FrontPoint>,
    /// An error bound, drawn as a vertical line (none: not drawn).
    pub tolerance: Option<f64>,
    /// Points to single out: (the point's label, what it is, named in the legend), each with a
    /// marker of its own.
    pub marked: Vec<(String, String)>,
}

impl SpeedErrorFront {
    pub(super) fn drawable(&self) -> Vec<&FrontPoint> {
        self.points
            .iter()
            .filter(|p| p.error > 0.0 && p.throughput > 0.0)
            .filter(|p| p.error.is_finite() && p.throughput.is_finite())
            .collect()
    }
}

/// The points no other point dominates (lower-or-equal error and higher-or-equal throughput,
/// better in one), sorted by error.
pub fn pareto_front(points: &[FrontPoint]) -> Vec<usize> {
    let dominated = |i: usize| {
        points.iter().enumerate().any(|(j, q)| {
            let p = &points[i];
            j != i
                && q.error <= p.error
                && q.throughput >= p.throughput
                && (q.error < p.error || q.throughput > p.throughput)
        })
    };
    let mut front: Vec<usize> = (0..points.len()).filter(|&i| !dominated(i)).collect();
    front.sort_by(|&a, &b| points[a].error.total_cmp(&points[b].error));
    front
}

pub(super) fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return (0.1, 10.0);
    }
    (lo / 2.0, hi * 2.0)
}

impl Figure for SpeedErrorFront {
    fn size(&self) -> (u32, u32) {
        (900, 620)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        let points: Vec<FrontPoint> = self.drawable().into_iter().cloned().collect();
        let tolerance = self.tolerance.filter(|t| *t > 0.0 && t.is_finite());
        let (x0, x1) = log_range(points.iter().map(|p| p.error).chain(tolerance));
        let (y0, y1) = log_range(points.iter().map(|p| p.throughput));
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(86)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(236, 236, 236))
            .draw()
            .map_err(err)?;
        let front: Vec<(f64, f64)> = pareto_front(&points)
            .into_iter()
            .map(|i| (points[i].error, points[i].throughput))
            .collect();
        chart
            .draw_series(LineSeries::new(front, PALETTE[0].stroke_width(2)))
            .map_err(err)?
            .label("Pareto front")
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], PALETTE[0].stroke_width(2))
            });
        if let Some(tol) = tolerance {
            chart
                .draw_series(LineSeries::new(
                    [(tol, y0), (tol, y1)],
                    PALETTE[1].stroke_width(2),
                ))
                .map_err(err)?
                .label(format!("tolerance {}", tick_label(tol)))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22, y)], PALETTE[1].stroke_width(2))
                });
        }
        chart
            .draw_series(points.iter().map(|p| {
                EmptyElement::at((p.error, p.throughput))
                    + Circle::new((0, 0), 5, PALETTE[3].filled())
                    + Text::new(p.label.clone(), (8, -16), ("sans-serif", 14))
            }))
            .map_err(err)?;
        // The singled-out points: a square, then a triangle, each in its own colour.
        for (k, (label, what)) in self.marked.iter().enumerate() {
            let Some(p) = points.iter().find(|p| &p.label == label) else {
                continue;
            };
            let style = PALETTE[(4 + k) % PALETTE.len()].stroke_width(3);
            let at = (p.error, p.throughput);
            if k % 2 == 0 {
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(at) + Rectangle::new([(-8, -8), (8, 8)], style),
                    ))
                    .map_err(err)?
                    .label(what.clone())
                    .legend(move |(x, y)| Rectangle::new([(x + 4, y - 6), (x + 16, y + 6)], style));
            } else {
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(at) + TriangleMarker::new((0, 0), 11, style),
                    ))
                    .map_err(err)?
                    .label(what.clone())
                    .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 9, style));
            }
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        Ok(())
    }
}

/// Draw a speed-against-error front to `stem.svg` and `stem.png`.
pub fn speed_error_front(front: &SpeedErrorFront, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    render(front, stem)
}
