//! The report's pictures: line plots of histories and spectra, force-chain pictures of the
//! granular layer, the speed-against-error front of a sweep, and grids of outcomes.
//!
//! Every figure is written twice from the same drawing code: as SVG (sharp at any zoom, text
//! left to the viewer's fonts) and as PNG (for viewers that do not show SVG). The PNG's text is
//! rendered with DejaVu Sans embedded in the program, so no system font library is needed.

mod bars;
mod chains;
mod front;
mod grid;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Once;

pub use bars::*;
pub use chains::*;
pub use front::*;
pub use grid::*;

/// Why a figure could not be drawn or written.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotError(pub String);

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "plot: {}", self.0)
    }
}

impl std::error::Error for PlotError {}

pub(super) type Drawn = Result<(), String>;

pub(super) fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Every plot's legend: the series labels in a light box at `position`.
pub(super) fn legend<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    position: SeriesLabelPosition,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    X: Ranged,
    Y: Ranged,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(err)
}

pub(super) static FONT: Once = Once::new();
pub(super) const DEJAVU_SANS: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

/// Make the embedded DejaVu Sans the "sans-serif" family that plotters lays text out with.
pub(super) fn register_fonts() {
    FONT.call_once(|| {
        // The font is a known-good file compiled in; a failure here is a build defect.
        if register_font("sans-serif", FontStyle::Normal, DEJAVU_SANS).is_err() {
            panic!("the embedded DejaVu Sans font does not parse");
        }
    });
}

/// Something that can draw itself on any plotters backend at a fixed size in pixels.
pub(super) trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn;
}

/// Write `stem.svg` and `stem.png` and return their paths.
pub(super) fn render<F: Figure>(figure: &F, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    register_fonts();
    if let Some(dir) = stem.parent() {
        std::fs::create_dir_all(dir).map_err(|e| PlotError(format!("{}: {e}", dir.display())))?;
    }
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    let fail = |path: &Path, m: String| PlotError(format!("{}: {m}", path.display()));
    {
        let root = SVGBackend::new(&svg, figure.size()).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(&svg, err(e)))?;
        figure.draw(&root).map_err(|m| fail(&svg, m))?;
        root.present().map_err(|e| fail(&svg, err(e)))?;
    }
    {
        let root = BitMapBackend::new(&png, figure.size()).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(&png, err(e)))?;
        figure.draw(&root).map_err(|m| fail(&png, m))?;
        root.present().map_err(|e| fail(&png, err(e)))?;
    }
    Ok(vec![svg, png])
}

/// Ten colours that stay distinct for colour-blind readers (Tableau 10).
pub(super) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// A tick label with as few characters as the value needs: plain decimals for ordinary
/// magnitudes, scientific notation for the micrometres and microjoules a beam produces.
pub fn tick_label(v: f64) -> String {
    let a = v.abs();
    if a < 1e-12 {
        return "0".into();
    }
    if (1e-3..1e5).contains(&a) {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        return s.to_string();
    }
    let s = format!("{v:.3e}");
    match s.split_once('e') {
        Some((mantissa, exponent)) => {
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{mantissa}e{exponent}")
        }
        None => s,
    }
}

/// The smallest and largest finite value (`(0, 1)` if there are none).
pub(super) fn extent(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) }
}

/// A range that contains `values` with a small margin and never collapses to a point.
pub(super) fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.04 * span
    } else {
        (0.1 * lo.abs()).max(1e-12)
    };
    (lo - pad, hi + pad)
}

/// A named curve.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Points `(x, y)`; non-finite ones are left out.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A curve from matching abscissae and ordinates.
    pub fn new(name: impl Into<String>, x: &[f64], y: &[f64]) -> Series {
        Series {
            name: name.into(),
            points: x
                .iter()
                .zip(y)
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .map(|(a, b)| (*a, *b))
                .collect(),
        }
    }
}

/// A labelled vertical line, e.g. a predicted frequency on a spectrum.
#[derive(Debug, Clone)]
pub struct Marker {
    /// Where, in the x unit.
    pub x: f64,
    /// Legend entry.
    pub label: String,
}

/// Several curves against a common abscissa.
#[derive(Debug, Clone, Default)]
pub struct LinePlot {
    /// Caption.
    pub title: String,
    /// x-axis label with its unit, e.g. "time (s)".
    pub x_label: String,
    /// y-axis label with its unit.
    pub y_label: String,
    /// The curves, drawn in palette order.
    pub series: Vec<Series>,
    /// Vertical markers, drawn dashed.
    pub markers: Vec<Marker>,
}

impl Figure for LinePlot {
    fn size(&self) -> (u32, u32) {
        (1000, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        let xs = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0));
        let (x0, x1) = padded_range(xs.chain(self.markers.iter().map(|m| m.x)));
        let (y0, y1) = padded_range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1)),
        );
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(86)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(240, 240, 240))
            .max_light_lines(2)
            .draw()
            .map_err(err)?;
        for (i, s) in self.series.iter().enumerate() {
            let colour = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    colour.stroke_width(2),
                ))
                .map_err(err)?
                .label(s.name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(2))
                });
        }
        for (i, m) in self.markers.iter().enumerate() {
            // Markers take the palette from its far end, away from the curves' colours.
            let style = PALETTE[(PALETTE.len() - 1 - i) % PALETTE.len()].stroke_width(2);
            chart
                .draw_series(DashedLineSeries::new([(m.x, y0), (m.x, y1)], 8, 5, style))
                .map_err(err)?
                .label(m.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
        }
        if !self.series.is_empty() || !self.markers.is_empty() {
            legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}

/// Draw a line plot to `stem.svg` and `stem.png`.
pub fn line_plot(plot: &LinePlot, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    render(plot, stem)
}

/// Line plots stacked one above the other, each with its own axes (a comparison's overlay above
/// its difference).
pub(super) struct Stacked<'a>(&'a [LinePlot]);

impl Figure for Stacked<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 420 * self.0.len().max(1) as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        let panels = root.split_evenly((self.0.len().max(1), 1));
        for (plot, area) in self.0.iter().zip(&panels) {
            plot.draw(area)?;
        }
        Ok(())
    }
}

/// Draw line plots stacked vertically to `stem.svg` and `stem.png`.
pub fn stacked_plot(plots: &[LinePlot], stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    render(&Stacked(plots), stem)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(0.005), "0.005");
        assert_eq!(tick_label(1500.0), "1500");
        assert_eq!(tick_label(-1.5e-5), "-1.5e-5");
        assert_eq!(tick_label(2.0e6), "2e6");
    }

    #[test]
    fn strips_have_equal_scale_and_their_cores_tile_the_layer() {
        let disks: Vec<Disk> = (0..100)
            .map(|i| Disk {
                x: 0.002 * i as f64,
                y: 0.005,
                radius: 0.001,
            })
            .collect();
        let picture = ForceChains {
            disks,
            ..ForceChains::default()
        };
        let n = picture.panels();
        let pixels = (1100.0, 240.0);
        let strips: Vec<Strip> = (0..n).map(|k| picture.strip(k, n, pixels)).collect();
        for (k, s) in strips.iter().enumerate() {
            let (dx, dy) = (s.x.1 - s.x.0, s.y.1 - s.y.0);
            assert!((dx / pixels.0 - dy / pixels.1).abs() < 1e-12, "strip {k}");
            // What a strip draws from its core (at most `reach` from it) stays inside it; the
            // outer edges hold everything anyway.
            if k > 0 {
                assert!(s.core.0 - picture.reach() >= s.x.0 - 1e-12, "strip {k}");
                assert_eq!(s.core.0, strips[k - 1].core.1, "cores meet");
            }
            if k + 1 < n {
                assert!(s.core.1 + picture.reach() <= s.x.1 + 1e-12, "strip {k}");
            }
        }
        let ((x0, x1), _) = picture.bounds();
        assert!(
            strips[0].x.0 <= x0,
            "the first strip starts at the beginning"
        );
        assert!(strips[n - 1].x.1 >= x1, "the last strip reaches the end");
    }

    #[test]
    fn a_polyline_is_cut_exactly_at_the_strip_edges() {
        let line = [(0.0, 0.0), (1.0, 1.0), (2.0, 0.0), (3.0, 1.0)];
        assert_eq!(
            clip_polyline(&line, 0.5, 2.5),
            vec![(0.5, 0.5), (1.0, 1.0), (2.0, 0.0), (2.5, 0.5)]
        );
    }

    #[test]
    fn a_wide_layer_is_cut_into_strips() {
        let disk = |x: f64| Disk {
            x,
            y: 0.005,
            radius: 0.001,
        };
        let wide = ForceChains {
            disks: (0..100).map(|i| disk(0.002 * i as f64)).collect(),
            ..ForceChains::default()
        };
        assert_eq!(wide.panels(), MAX_PANELS);
        let square = ForceChains {
            disks: vec![disk(0.0), disk(0.004)],
            ..ForceChains::default()
        };
        assert_eq!(square.panels(), 1);
    }

    #[test]
    fn pictures_in_a_stack_keep_their_colour_bars_beside_their_own_plots() {
        let disk = |x: f64| Disk {
            x,
            y: 0.001,
            radius: 0.001,
        };
        let picture = ForceChains {
            title: "t".into(),
            disks: (0..30).map(|i| disk(0.002 * i as f64)).collect(),
            contacts: (0..29)
                .map(|i| Contact {
                    from: (0.002 * i as f64, 0.001),
                    to: (0.002 * (i + 1) as f64, 0.001),
                    normal_force: 0.1 * i as f64,
                    kind: ContactKind::Particle,
                })
                .collect(),
            ..ForceChains::default()
        };
        let stack = ChainsStack::on_one_scale(vec![picture.clone(), picture.clone()]);
        let stem = std::env::temp_dir().join(format!("gleb-stack-{}", std::process::id()));
        render(&stack, &stem).unwrap();
        let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
        // The bar's lowest level, once per picture: the same height, one picture apart.
        let c = force_colour(0.5 / 64.0);
        let fill = format!("fill=\"#{:02X}{:02X}{:02X}\"", c.0, c.1, c.2);
        let attr = |rect: &str, name: &str| -> i64 {
            let at = rect.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
            rect[at..].split('"').next().unwrap().parse().unwrap()
        };
        let bars: Vec<(i64, i64)> = svg
            .split("<rect")
            .filter(|r| r.contains(&fill))
            .map(|r| (attr(r, "y"), attr(r, "height")))
            .collect();
        assert_eq!(bars.len(), 2, "{bars:?}");
        let one = i64::from(stack.pictures[0].size().1);
        assert_eq!(bars[1].1, bars[0].1, "{bars:?}");
        assert_eq!(bars[1].0 - bars[0].0, one, "{bars:?}");
        let _ = std::fs::remove_file(stem.with_extension("svg"));
        let _ = std::fs::remove_file(stem.with_extension("png"));
    }

    #[test]
    fn force_colours_run_from_light_to_dark() {
        let lightness = |c: RGBColor| u32::from(c.0) + u32::from(c.1) + u32::from(c.2);
        let samples: Vec<u32> = (0..=10)
            .map(|i| lightness(force_colour(i as f64 / 10.0)))
            .collect();
        assert!(samples.windows(2).all(|w| w[1] <= w[0]), "{samples:?}");
        assert_eq!(force_colour(2.0), force_colour(1.0));
    }

    #[test]
    fn the_front_keeps_only_undominated_points() {
        let p = |e: f64, s: f64| FrontPoint {
            label: String::new(),
            error: e,
            throughput: s,
        };
        let points = [p(1e-3, 10.0), p(1e-2, 100.0), p(1e-2, 50.0), p(1e-4, 1.0)];
        assert_eq!(pareto_front(&points), vec![3, 0, 1]);
    }
}
