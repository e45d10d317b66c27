//! The report's pictures: line plots of histories and spectra, force-chain pictures of the
//! granular layer, and the speed-against-error front of a sweep.
//!
//! Every figure is written twice from the same drawing code: as SVG (sharp at any zoom, text
//! left to the viewer's fonts) and as PNG (for viewers that do not show SVG). The PNG's text is
//! rendered with DejaVu Sans embedded in the program, so no system font library is needed.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

/// Why a figure could not be drawn or written.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotError(pub String);

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "plot: {}", self.0)
    }
}

impl std::error::Error for PlotError {}

type Drawn = Result<(), String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Every plot's legend: the series labels in a light box at `position`.
fn legend<'a, DB, X, Y>(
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

static FONT: Once = Once::new();
const DEJAVU_SANS: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Make the embedded DejaVu Sans the "sans-serif" family that plotters lays text out with.
fn register_fonts() {
    FONT.call_once(|| {
        // The font is a known-good file compiled in; a failure here is a build defect.
        if register_font("sans-serif", FontStyle::Normal, DEJAVU_SANS).is_err() {
            panic!("the embedded DejaVu Sans font does not parse");
        }
    });
}

/// Something that can draw itself on any plotters backend at a fixed size in pixels.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn;
}

/// Write `stem.svg` and `stem.png` and return their paths.
fn render<F: Figure>(figure: &F, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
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
const PALETTE: [RGBColor; 10] = [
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
fn extent(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) }
}

/// A range that contains `values` with a small margin and never collapses to a point.
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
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
struct Stacked<'a>(&'a [LinePlot]);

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

/// A disk of the granular layer, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disk {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Radius.
    pub radius: f64,
}

/// What a contact touches besides its first disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactKind {
    /// Another disk.
    Particle,
    /// A rigid side wall.
    Wall,
    /// The beam surface (the coupled boundary).
    Boundary,
}

/// A contact as a segment: between two disk centres, or from a disk centre to the contact point
/// on a wall or the beam.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// First end, m.
    pub from: (f64, f64),
    /// Second end, m.
    pub to: (f64, f64),
    /// Normal force, N (compressive positive).
    pub normal_force: f64,
    /// What the contact touches.
    pub kind: ContactKind,
}

/// One picture of the force network.
#[derive(Debug, Clone, Default)]
pub struct ForceChains {
    /// Caption (e.g. the time of the frame).
    pub title: String,
    /// The disks, drawn as light outlines.
    pub disks: Vec<Disk>,
    /// The contacts, drawn weakest first so strong chains lie on top.
    pub contacts: Vec<Contact>,
    /// The beam's top surface, drawn as a polyline.
    pub beam: Vec<(f64, f64)>,
    /// The force that gets the full colour and width, N; share it across frames so pictures
    /// compare. Non-positive: the largest force in this frame.
    pub force_scale_n: f64,
}

const PICTURE_WIDTH: u32 = 1400;
const COLOUR_BAR_WIDTH: u32 = 130;
const PICTURE_MARGIN: u32 = 12;
const PICTURE_X_LABELS: u32 = 44;
const PICTURE_Y_LABELS: u32 = 80;
const PICTURE_CAPTION: u32 = 36;

impl ForceChains {
    fn scale(&self) -> f64 {
        if self.force_scale_n > 0.0 {
            return self.force_scale_n;
        }
        let max = self
            .contacts
            .iter()
            .map(|c| c.normal_force.abs())
            .fold(0.0, f64::max);
        if max > 0.0 { max } else { 1.0 }
    }

    /// The extent of everything drawn, m, with a margin of 4 % of the smaller side (a margin
    /// of the width would waste a strip's worth of a wide layer).
    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let xs = self
            .disks
            .iter()
            .flat_map(|d| [d.x - d.radius, d.x + d.radius])
            .chain(self.beam.iter().map(|p| p.0))
            .chain(self.contacts.iter().flat_map(|c| [c.from.0, c.to.0]));
        let ys = self
            .disks
            .iter()
            .flat_map(|d| [d.y - d.radius, d.y + d.radius])
            .chain(self.beam.iter().map(|p| p.1))
            .chain(self.contacts.iter().flat_map(|c| [c.from.1, c.to.1]));
        let ((x0, x1), (y0, y1)) = (extent(xs), extent(ys));
        let span = (x1 - x0).min(y1 - y0);
        let pad = if span > 0.0 {
            0.04 * span
        } else {
            0.04 * (x1 - x0).max(y1 - y0).max(1e-9)
        };
        ((x0 - pad, x1 + pad), (y0 - pad, y1 + pad))
    }

    /// Width of the plotting region in pixels (the picture width less the colour bar, margins
    /// and tick labels).
    fn plot_width() -> f64 {
        f64::from(PICTURE_WIDTH - COLOUR_BAR_WIDTH - 2 * PICTURE_MARGIN - PICTURE_Y_LABELS)
    }

    fn chart_on<'a, DB: DrawingBackend>(
        area: &'a DrawingArea<DB, Shift>,
        ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    ) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, String> {
        ChartBuilder::on(area)
            .margin(PICTURE_MARGIN)
            .x_label_area_size(PICTURE_X_LABELS)
            .y_label_area_size(PICTURE_Y_LABELS)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)
    }
}

/// The colour of a contact carrying `fraction` of the scale force: light grey for weak contacts
/// (the background network), through orange and red to near black for the strongest chains.
pub fn force_colour(fraction: f64) -> RGBColor {
    const STOPS: [(f64, (f64, f64, f64)); 4] = [
        (0.0, (205.0, 205.0, 205.0)),
        (0.35, (253.0, 174.0, 97.0)),
        (0.7, (215.0, 48.0, 39.0)),
        (1.0, (64.0, 0.0, 13.0)),
    ];
    let f = fraction.clamp(0.0, 1.0);
    let i = STOPS.iter().rposition(|s| s.0 <= f).unwrap_or(0).min(2);
    let ((f0, c0), (f1, c1)) = (STOPS[i], STOPS[i + 1]);
    let s = (f - f0) / (f1 - f0);
    let mix = |a: f64, b: f64| (a + s * (b - a)).round() as u8;
    RGBColor(mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2))
}

/// Stroke width in pixels for a contact carrying `fraction` of the scale force.
fn force_width(fraction: f64) -> u32 {
    1 + (6.0 * fraction.clamp(0.0, 1.0)).round() as u32
}

fn disk_outline(d: &Disk) -> Vec<(f64, f64)> {
    const SIDES: usize = 24;
    (0..=SIDES)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / SIDES as f64;
            (d.x + d.radius * a.cos(), d.y + d.radius * a.sin())
        })
        .collect()
}

/// A layer much wider than tall is cut into side-by-side strips stacked top to bottom, each at
/// most this many times wider than tall, so disks stay large enough to see.
const PANEL_ASPECT: f64 = 5.0;
const MAX_PANELS: usize = 4;

impl ForceChains {
    fn panels(&self) -> usize {
        let ((x0, x1), (y0, y1)) = self.bounds();
        let aspect = (x1 - x0) / (y1 - y0);
        ((aspect / PANEL_ASPECT).ceil() as usize).clamp(1, MAX_PANELS)
    }

    /// How far drawn items reach beyond their centres: a contact is at most a diameter long.
    fn reach(&self) -> f64 {
        2.5 * self.disks.iter().map(|d| d.radius).fold(0.0, f64::max)
    }

    /// The strips' data ranges for a plotting region of `pixels`: strip `k` of `n` shows the
    /// core `[x0 + k s, x0 + (k + 1) s]` (`s` the step) with `reach` on either side, so items
    /// drawn from a core never leave their strip; heights are widened for an equal scale.
    fn strip(&self, k: usize, n: usize, (pw, ph): (f64, f64)) -> Strip {
        let ((x0, x1), (y0, y1)) = self.bounds();
        let reach = if n > 1 { self.reach() } else { 0.0 };
        let width = ((y1 - y0) * pw / ph).max(ForceChains::strip_width(x1 - x0, n, reach));
        let height = width * ph / pw;
        let step = width - 2.0 * reach;
        let start = if n == 1 {
            0.5 * (x0 + x1 - width)
        } else {
            x0 + k as f64 * step
        };
        // Core edges from one formula, so neighbouring cores meet exactly.
        let edge = |j: usize| x0 + j as f64 * step + reach;
        let core = (
            if k == 0 { f64::NEG_INFINITY } else { edge(k) },
            if k + 1 == n {
                f64::INFINITY
            } else {
                edge(k + 1)
            },
        );
        let mid_y = 0.5 * (y0 + y1);
        Strip {
            x: (start, start + width),
            y: (mid_y - 0.5 * height, mid_y + 0.5 * height),
            core,
        }
    }

    /// The narrowest strip width with which `n` strips overlapping by `2 reach` span `dx`.
    fn strip_width(dx: f64, n: usize, reach: f64) -> f64 {
        (dx + 2.0 * (n as f64 - 1.0) * reach) / n as f64
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        (k, n): (usize, usize),
        scale: f64,
    ) -> Result<(Range<i32>, Range<i32>), String> {
        // Building a chart draws nothing: the first one only measures the plotting region.
        let (px, py) = ForceChains::chart_on(area, self.bounds())?
            .plotting_area()
            .get_pixel_range();
        let pixels = (f64::from(px.end - px.start), f64::from(py.end - py.start));
        let strip = self.strip(k, n, pixels);
        let mut chart = ForceChains::chart_on(area, (strip.x, strip.y))?;
        let mut mesh = chart.configure_mesh();
        mesh.disable_mesh()
            .y_desc("y (m)")
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16));
        if k + 1 == n {
            mesh.x_desc("x (m)");
        }
        mesh.draw().map_err(err)?;
        let mine = |x: f64| x >= strip.core.0 && x < strip.core.1;
        let outline = RGBColor(170, 185, 205).stroke_width(1);
        chart
            .draw_series(
                self.disks
                    .iter()
                    .filter(|d| mine(d.x))
                    .map(|d| PathElement::new(disk_outline(d), outline)),
            )
            .map_err(err)?;
        let mut order: Vec<&Contact> = self
            .contacts
            .iter()
            .filter(|c| mine(0.5 * (c.from.0 + c.to.0)))
            .collect();
        order.sort_by(|a, b| a.normal_force.abs().total_cmp(&b.normal_force.abs()));
        chart
            .draw_series(order.into_iter().map(|c| {
                let f = c.normal_force.abs() / scale;
                PathElement::new(
                    vec![c.from, c.to],
                    force_colour(f).stroke_width(force_width(f)),
                )
            }))
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                clip_polyline(&self.beam, strip.x.0, strip.x.1),
                RGBColor(31, 80, 160).stroke_width(3),
            ))
            .map_err(err)?;
        Ok(chart.plotting_area().get_pixel_range())
    }
}

/// One strip of a force-chain picture.
struct Strip {
    /// Data range across, m.
    x: (f64, f64),
    /// Data range up, m.
    y: (f64, f64),
    /// The x range whose disks and contacts (by midpoint) this strip draws.
    core: (f64, f64),
}

/// The part of a polyline (sorted by x) between `xa` and `xb`, cut exactly at both.
fn clip_polyline(points: &[(f64, f64)], xa: f64, xb: f64) -> Vec<(f64, f64)> {
    let cut = |p: (f64, f64), q: (f64, f64), x: f64| {
        let s = (x - p.0) / (q.0 - p.0);
        (x, p.1 + s * (q.1 - p.1))
    };
    let mut out = Vec::new();
    for (i, &p) in points.iter().enumerate() {
        if p.0 >= xa && p.0 <= xb {
            if let Some(&prev) = i.checked_sub(1).and_then(|j| points.get(j))
                && prev.0 < xa
            {
                out.push(cut(prev, p, xa));
            }
            out.push(p);
            if let Some(&next) = points.get(i + 1)
                && next.0 > xb
            {
                out.push(cut(p, next, xb));
            }
        }
    }
    out
}

impl Figure for ForceChains {
    fn size(&self) -> (u32, u32) {
        let n = self.panels();
        let ((x0, x1), (y0, y1)) = self.bounds();
        let reach = if n > 1 { self.reach() } else { 0.0 };
        let width = ForceChains::strip_width(x1 - x0, n, reach);
        let ph = (ForceChains::plot_width() * (y1 - y0) / width).clamp(120.0, 1000.0);
        let panel = ph.round() as u32 + 2 * PICTURE_MARGIN + PICTURE_X_LABELS;
        (PICTURE_WIDTH, PICTURE_CAPTION + n as u32 * panel)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        let (main, bar) = root.split_horizontally(PICTURE_WIDTH - COLOUR_BAR_WIDTH);
        let main = main.titled(&self.title, ("sans-serif", 22)).map_err(err)?;
        let n = self.panels();
        let scale = self.scale();
        let mut rows = (i32::MAX, i32::MIN);
        for (k, area) in main.split_evenly((n, 1)).iter().enumerate() {
            let (_, py) = self.draw_panel(area, (k, n), scale)?;
            rows = (rows.0.min(py.start), rows.1.max(py.end));
        }
        let (_, root_height) = root.dim_in_pixel();
        let rows = (
            rows.0.max(0) as u32,
            root_height.saturating_sub(rows.1.max(0) as u32),
        );
        draw_colour_bar(&bar, scale, rows)
    }
}

/// The force scale: the colour ramp against normal force in N, with bars as wide as the lines.
/// `(top, bottom)` are the pixel rows above and below the picture's plotting region, so the bar
/// spans the same height.
fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: f64,
    (top, bottom): (u32, u32),
) -> Drawn {
    let mut chart = ChartBuilder::on(area)
        .margin_top(top)
        .margin_bottom(bottom)
        .margin_right(8)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..1.0, 0.0..scale)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("normal force (N)")
        .y_label_formatter(&|v| tick_label(*v))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(err)?;
    const LEVELS: usize = 64;
    chart
        .draw_series((0..LEVELS).map(|i| {
            let (a, b) = (i as f64 / LEVELS as f64, (i + 1) as f64 / LEVELS as f64);
            let mid = 0.5 * (a + b);
            let width = f64::from(force_width(mid)) / 7.0;
            Rectangle::new(
                [(0.0, a * scale), (width.max(0.15), b * scale)],
                force_colour(mid).filled(),
            )
        }))
        .map_err(err)?;
    Ok(())
}

/// Draw a force-chain picture to `stem.svg` and `stem.png`.
pub fn force_chains(picture: &ForceChains, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    render(picture, stem)
}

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
}

impl SpeedErrorFront {
    fn drawable(&self) -> Vec<&FrontPoint> {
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

fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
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
        let (x0, x1) = log_range(points.iter().map(|p| p.error));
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
        chart
            .draw_series(points.iter().map(|p| {
                EmptyElement::at((p.error, p.throughput))
                    + Circle::new((0, 0), 5, PALETTE[3].filled())
                    + Text::new(p.label.clone(), (8, -16), ("sans-serif", 14))
            }))
            .map_err(err)?;
        legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        Ok(())
    }
}

/// Draw a speed-against-error front to `stem.svg` and `stem.png`.
pub fn speed_error_front(front: &SpeedErrorFront, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    render(front, stem)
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
